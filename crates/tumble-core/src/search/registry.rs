//! Planners and samplers by name: the built-in ones, and any that code outside the search
//! registers. A planner is built from the common settings and its own settings table; its
//! sampler is built when a plan starts, for the problem's control space.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde_json::Value;

use super::sampler::AnySampler;
use super::{
    Adaptive, BestFirstPlanner, Cem, Choice, ControlSpace, Local, Mppi, Planner, Poses,
    PredictiveSampling, Primitives, Samcon, SearchError, Settings, Sst, UniformBox,
};

/// Builds a planner from a [`Setup`].
pub type PlannerFactory<S> =
    dyn Fn(Setup) -> Result<Box<dyn Planner<S>>, SearchError> + Send + Sync;

/// Builds a sampler for a control space from its own settings table.
pub type SamplerFactory =
    dyn Fn(&ControlSpace, &Value) -> Result<Box<dyn AnySampler>, SearchError> + Send + Sync;

type Samplers = BTreeMap<String, Arc<SamplerFactory>>;

/// What a planner factory gets.
pub struct Setup {
    /// The settings every planner takes.
    pub settings: Settings,
    /// The planner's own settings table, as given (decode it with
    /// [`own_settings`](super::own_settings)).
    pub own: Value,
    /// The sampler chosen for the plan.
    pub sampler: SamplerSpec,
}

/// A sampler chosen by name (or the control space's default: `uniform` for a continuous space,
/// `primitives` for a discrete one), built when a plan starts.
#[derive(Clone)]
pub struct SamplerSpec {
    choice: Option<Choice>,
    samplers: Arc<Samplers>,
}

impl Default for SamplerSpec {
    /// The control space's default among the built-in samplers.
    fn default() -> Self {
        SamplerSpec {
            choice: None,
            samplers: Arc::new(builtin_samplers()),
        }
    }
}

impl std::fmt::Debug for SamplerSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SamplerSpec")
            .field("choice", &self.choice)
            .finish_non_exhaustive()
    }
}

/// A sampler built for a plan, with the name it was chosen by.
pub struct ChosenSampler {
    pub name: String,
    pub sampler: Box<dyn AnySampler>,
}

impl SamplerSpec {
    /// The registry name of the sampler a space gets.
    pub fn name_for(&self, space: &ControlSpace) -> &str {
        match (&self.choice, space) {
            (Some(choice), _) => &choice.name,
            (None, ControlSpace::Continuous { .. }) => UniformBox::NAME,
            (None, ControlSpace::Discrete { .. }) => Primitives::NAME,
        }
    }

    /// Builds the sampler for the problem's control space.
    pub fn build(&self, space: &ControlSpace) -> Result<ChosenSampler, SearchError> {
        let name = self.name_for(space);
        let factory = self
            .samplers
            .get(name)
            .ok_or_else(|| unknown("sampler", name, self.samplers.keys()))?;
        let empty = Value::Object(Default::default());
        let settings = self.choice.as_ref().map_or(&empty, |c| &c.settings);
        Ok(ChosenSampler {
            name: name.to_string(),
            sampler: factory(space, settings)?,
        })
    }
}

/// Planners and samplers by name, for problems whose state is `S`.
pub struct Registry<S> {
    planners: BTreeMap<String, Box<PlannerFactory<S>>>,
    samplers: Arc<Samplers>,
}

impl<S: Clone + Send + Sync + 'static> Default for Registry<S> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Clone + Send + Sync + 'static> Registry<S> {
    /// The built-in planners (`best_first`, the paper's; the arena's baselines
    /// `predictive_sampling`, `cem`, `mppi`, `samcon`, `sst`) and samplers (`uniform`,
    /// `primitives`, `local`, `poses`, `adaptive`).
    pub fn new() -> Self {
        let mut registry = Self::empty();
        registry.register(BestFirstPlanner::NAME, |setup| {
            Ok(Box::new(BestFirstPlanner::build(setup)?) as Box<dyn Planner<S>>)
        });
        registry.register(PredictiveSampling::NAME, |setup| {
            Ok(Box::new(PredictiveSampling::build(setup.settings, &setup.own)?) as Box<dyn Planner<S>>)
        });
        registry.register(Cem::NAME, |setup| {
            Ok(Box::new(Cem::build(setup.settings, &setup.own)?) as Box<dyn Planner<S>>)
        });
        registry.register(Mppi::NAME, |setup| {
            Ok(Box::new(Mppi::build(setup.settings, &setup.own)?) as Box<dyn Planner<S>>)
        });
        registry.register(Samcon::NAME, |setup| {
            Ok(Box::new(Samcon::build(setup.settings, &setup.own, setup.sampler)?) as Box<dyn Planner<S>>)
        });
        registry.register(Sst::NAME, |setup| {
            Ok(Box::new(Sst::build(setup.settings, &setup.own)?) as Box<dyn Planner<S>>)
        });
        registry.samplers = Arc::new(builtin_samplers());
        registry
    }
}

impl<S: Send + Sync + 'static> Registry<S> {
    /// No planner, no sampler.
    pub fn empty() -> Self {
        Registry {
            planners: BTreeMap::new(),
            samplers: Arc::new(BTreeMap::new()),
        }
    }

    /// Adds (or replaces) a planner.
    pub fn register(
        &mut self,
        name: &str,
        factory: impl Fn(Setup) -> Result<Box<dyn Planner<S>>, SearchError> + Send + Sync + 'static,
    ) -> &mut Self {
        self.planners.insert(name.to_string(), Box::new(factory));
        self
    }

    /// Adds (or replaces) a sampler.
    pub fn register_sampler(
        &mut self,
        name: &str,
        factory: impl Fn(&ControlSpace, &Value) -> Result<Box<dyn AnySampler>, SearchError>
            + Send
            + Sync
            + 'static,
    ) -> &mut Self {
        Arc::make_mut(&mut self.samplers).insert(name.to_string(), Arc::new(factory));
        self
    }

    pub fn planner_names(&self) -> impl Iterator<Item = &str> {
        self.planners.keys().map(String::as_str)
    }

    pub fn sampler_names(&self) -> impl Iterator<Item = &str> {
        self.samplers.keys().map(String::as_str)
    }

    /// The sampler `choice` names (`None`: the control space's default), from this registry.
    pub fn sampler(&self, choice: Option<&Choice>) -> Result<SamplerSpec, SearchError> {
        if let Some(c) = choice {
            if !self.samplers.contains_key(&c.name) {
                return Err(unknown("sampler", &c.name, self.samplers.keys()));
            }
        }
        Ok(SamplerSpec {
            choice: choice.cloned(),
            samplers: self.samplers.clone(),
        })
    }

    /// Builds the planner `planner` names with its settings table, drawing with the sampler
    /// `sampler` names (`None`: the control space's default).
    pub fn planner(
        &self,
        planner: &Choice,
        sampler: Option<&Choice>,
        settings: &Settings,
    ) -> Result<Box<dyn Planner<S>>, SearchError> {
        let factory = self
            .planners
            .get(&planner.name)
            .ok_or_else(|| unknown("planner", &planner.name, self.planners.keys()))?;
        factory(Setup {
            settings: settings.clone(),
            own: planner.settings.clone(),
            sampler: self.sampler(sampler)?,
        })
    }
}

fn builtin_samplers() -> Samplers {
    fn entry<T: super::Sampler + Send + Sync + 'static>(
        build: fn(&ControlSpace, &Value) -> Result<T, SearchError>,
    ) -> Arc<SamplerFactory> {
        Arc::new(move |space: &ControlSpace, settings: &Value| {
            Ok(Box::new(build(space, settings)?) as Box<dyn AnySampler>)
        })
    }
    BTreeMap::from([
        (UniformBox::NAME.to_string(), entry(UniformBox::build)),
        (Primitives::NAME.to_string(), entry(Primitives::build)),
        (Local::NAME.to_string(), entry(Local::build)),
        (Poses::NAME.to_string(), entry(Poses::build)),
        (Adaptive::NAME.to_string(), entry(Adaptive::build)),
    ])
}

fn unknown<'a>(kind: &str, name: &str, known: impl Iterator<Item = &'a String>) -> SearchError {
    let known: Vec<&str> = known.map(String::as_str).collect();
    let hint = crate::error::suggest(name, known.iter().copied())
        .map(|k| format!("; did you mean {k:?}?"))
        .unwrap_or_default();
    SearchError::Unknown(format!(
        "no {kind} named {name:?} (known: {}){hint}",
        known.join(", ")
    ))
}
