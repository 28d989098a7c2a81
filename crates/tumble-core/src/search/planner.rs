//! The planner seam: the object-safe trait every planner implements, and the record of which
//! planner (and sampler) made a plan with which settings.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{Control, PlanResult, Problem, SearchError, Settings};

/// A planner: searches a problem until complete, infeasible, out of budget or interrupted.
/// "No plan" is a result: every ending is a [`PlanResult`] with a status; an `Err` means the
/// settings or the control space cannot start a plan.
pub trait Planner<S: Send + Sync> {
    /// The planner's registry name (recorded in the result).
    fn name(&self) -> &str;

    /// The planner's own settings, defaults filled in (recorded in the result).
    fn settings(&self) -> Value;

    fn plan(
        &mut self,
        problem: &mut dyn Problem<State = S>,
        control: &mut Control<'_>,
    ) -> Result<PlanResult, SearchError>;
}

/// A planner or a sampler chosen by name, with its own settings (a table: missing keys take
/// their defaults, unknown keys are errors).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    pub name: String,
    #[serde(default)]
    pub settings: Value,
}

impl Choice {
    /// `name` with every setting at its default.
    pub fn new(name: impl Into<String>) -> Self {
        Choice {
            name: name.into(),
            settings: Value::Object(Default::default()),
        }
    }

    pub fn with_settings(name: impl Into<String>, settings: Value) -> Self {
        Choice {
            name: name.into(),
            settings,
        }
    }
}

/// Which planner made a plan, and with what: its name and own settings as resolved, the common
/// settings, and the sampler its inputs were drawn with.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannerRecord {
    pub name: String,
    /// The planner's own settings, defaults filled in.
    pub settings: Value,
    /// The settings every planner takes.
    pub common: Settings,
    /// The sampler and its resolved settings; `None` for a planner that draws no inputs this way.
    pub sampler: Option<Choice>,
}
