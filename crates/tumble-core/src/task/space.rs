//! A task's input space: the sampler its stages' inputs are drawn with (`[inputs] space` and
//! its settings, `[poses]` with the figure's), read from the file, and resolved for a plan into
//! the sampler's own settings: per-joint tables as vectors in `[inputs]` order, the start's
//! targets, the poses.

use indexmap::IndexMap;
use serde::Deserialize;
use serde_json::{json, Map, Value};
use toml::Spanned;

use super::file::{Ctx, Num};
use super::{Control, Task};
use crate::error::{show, suggest, TumbleError};
use crate::model::{Figure, Pair};
use crate::search::{Adaptive, Choice, Local, Poses, Registry, UniformBox};

/// The keys of `[inputs]` that are not joints: the space and its settings.
pub(super) const SPACE_KEYS: &[&str] = &["space", "spread", "elite", "batch", "smoothing", "min_spread", "patience", "hold"];

/// One value of `[inputs]`: a joint's range, the space's name, a number or a per-joint table.
pub(super) enum InputValue {
    Range(Pair),
    Text(String),
    Number(f64),
    Bool(bool),
    Table(IndexMap<String, Spanned<Num>>),
}

impl<'de> Deserialize<'de> for InputValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<InputValue, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = InputValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a joint's range [low, high], or a setting of the input space")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<InputValue, E> {
                Ok(InputValue::Number(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<InputValue, E> {
                Ok(InputValue::Number(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<InputValue, E> {
                Ok(InputValue::Number(v as f64))
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<InputValue, E> {
                Ok(InputValue::Bool(v))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<InputValue, E> {
                Ok(InputValue::Text(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<InputValue, A::Error> {
                Pair::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(InputValue::Range)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<InputValue, A::Error> {
                IndexMap::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(InputValue::Table)
            }
        }
        d.deserialize_any(Visit)
    }
}

/// The `[poses]` table: pose name to (joint name to target).
pub(super) type PosesFile = IndexMap<String, Spanned<IndexMap<String, Spanned<Num>>>>;

/// The input joints of a continuous task, as the space's settings see them.
pub(super) struct InputJoints<'a> {
    pub names: Vec<&'a str>,
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// the start's targets: the start angles of the input joints, clipped to their ranges
    pub start: Vec<f64>,
    /// an imported figure's map of each input joint from MuJoCo's angle (a task's poses are
    /// in MuJoCo's angles, as its inputs are)
    pub mjcf: Vec<Option<crate::model::MjcfJoint>>,
}

/// The sampler names a continuous `[inputs] space` may take.
fn continuous_spaces() -> Vec<String> {
    Registry::<()>::new()
        .sampler_names()
        .filter(|n| *n != crate::search::Primitives::NAME)
        .map(str::to_string)
        .collect()
}

/// Reads the space and its settings from `[inputs]` and the poses from the figure and
/// `[poses]`: the sampler choice (settings in `[inputs]` order) and the poses (name, targets),
/// the figure's first, a task's pose replacing the figure's of the same name.
pub(super) fn read(
    ctx: &Ctx<'_>,
    inputs: &Spanned<IndexMap<String, Spanned<InputValue>>>,
    joints: &InputJoints<'_>,
    figure: &Figure,
    poses: &PosesFile,
) -> Result<(Choice, Vec<(String, Vec<f64>)>), TumbleError> {
    let entries = inputs.get_ref();
    let name = match entries.get("space") {
        None => UniformBox::NAME.to_string(),
        Some(v) => match v.get_ref() {
            InputValue::Text(s) => {
                let known = continuous_spaces();
                if !known.contains(s) {
                    let hint = suggest(s, known.iter().map(String::as_str)).map(|k| format!("; did you mean '{k}'?")).unwrap_or_default();
                    return Err(ctx.err(v.span(), format!("inputs.space: no input space named '{s}' (known: {}){hint}", known.join(", "))));
                }
                s.clone()
            }
            _ => return Err(ctx.err(v.span(), "inputs.space must be a name such as \"local\"")),
        },
    };
    let mut settings = Map::new();
    for (key, v) in entries.iter().filter(|(k, _)| SPACE_KEYS.contains(&k.as_str()) && *k != "space") {
        let takes = match key.as_str() {
            "spread" => name == Local::NAME || name == Adaptive::NAME,
            "hold" => name == Poses::NAME,
            _ => name == Adaptive::NAME,
        };
        if !takes {
            let who = match key.as_str() {
                "spread" => "space \"local\" or \"adaptive\"",
                "hold" => "space \"poses\"",
                _ => "space \"adaptive\"",
            };
            return Err(ctx.err(v.span(), format!("inputs.{key} is a setting of {who}, not of space \"{name}\"")));
        }
        let value = match (key.as_str(), v.get_ref()) {
            ("spread" | "min_spread", InputValue::Number(x)) if x.is_finite() && *x >= 0.0 => json!(x),
            ("spread" | "min_spread", InputValue::Table(t)) => {
                let default = if key == "spread" { crate::search::default_spread } else { crate::search::default_min_spread };
                let mut each = default(joints.lo, joints.hi);
                for (joint, x) in t {
                    let Some(i) = joints.names.iter().position(|n| n == joint) else {
                        return Err(not_an_input(ctx, x.span(), &format!("inputs.{key}"), joint, &joints.names));
                    };
                    let x_v = ctx.num(x.get_ref(), x.span(), &format!("inputs.{key}.{joint}"))?;
                    if x_v < 0.0 {
                        return Err(ctx.err(x.span(), format!("inputs.{key}.{joint} must be at least 0, got {}", show(x_v))));
                    }
                    each[i] = x_v;
                }
                json!(each)
            }
            ("spread" | "min_spread", _) => {
                return Err(ctx.err(v.span(), format!("inputs.{key} must be a number of radians at least 0, or a table of them by joint")))
            }
            ("elite" | "batch", InputValue::Number(x)) if x.fract() == 0.0 && *x >= 1.0 && *x <= u32::MAX as f64 => json!(*x as u64),
            ("elite" | "batch", _) => return Err(ctx.err(v.span(), format!("inputs.{key} must be a whole number at least 1"))),
            ("patience", InputValue::Number(x)) if x.fract() == 0.0 && *x >= 0.0 && *x <= u32::MAX as f64 => json!(*x as u64),
            ("patience", _) => return Err(ctx.err(v.span(), "inputs.patience must be a whole number at least 0 (0: never restart)")),
            ("hold", InputValue::Bool(b)) => json!(b),
            ("hold", _) => return Err(ctx.err(v.span(), "inputs.hold must be true or false")),
            (_, InputValue::Number(x)) if (0.0..=1.0).contains(x) => json!(x),
            _ => return Err(ctx.err(v.span(), format!("inputs.{key} must be a number from 0 to 1"))),
        };
        settings.insert(key.clone(), value);
    }

    // poses: the figure's (its input joints, clipped to the task's ranges: a figure's key poses
    // are the figure's whole range of motion, a task may narrow it), then the task's (which must
    // fit: they are the task's own)
    let mut out: Vec<(String, Vec<f64>)> = Vec::new();
    for p in &figure.poses {
        let mut targets = joints.start.clone();
        for &(j, x) in &p.angles {
            if let Some(i) = joints.names.iter().position(|n| *n == figure.joints[j].name) {
                targets[i] = x.clamp(joints.lo[i], joints.hi[i]);
            }
        }
        out.push((p.name.clone(), targets));
    }
    for (pose, table) in poses {
        let mut targets = joints.start.clone();
        for (joint, x) in table.get_ref() {
            let Some(i) = joints.names.iter().position(|n| n == joint) else {
                return Err(not_an_input(ctx, x.span(), &format!("poses.{pose}"), joint, &joints.names));
            };
            let v = ctx.num(x.get_ref(), x.span(), &format!("poses.{pose}.{joint}"))?;
            let v = joints.mjcf[i].as_ref().map_or(v, |m| m.coordinate(v));
            let (lo, hi) = (joints.lo[i], joints.hi[i]);
            if !(lo..=hi).contains(&v) {
                return Err(ctx.err(
                    x.span(),
                    format!("poses.{pose}.{joint} = {} is outside its input range [{}, {}]", show(v), show(lo), show(hi)),
                ));
            }
            targets[i] = v;
        }
        match out.iter_mut().find(|(n, _)| n == pose) {
            Some(p) => p.1 = targets,
            None => out.push((pose.clone(), targets)),
        }
    }
    if name == Poses::NAME {
        let at = entries.get("space").map_or(inputs.span(), |v| v.span());
        if out.len() < 2 {
            return Err(ctx.err(at, format!("inputs.space = \"poses\" blends two poses and needs at least 2 in [poses] (or the figure's), got {}", out.len())));
        }
    }
    Ok((Choice::with_settings(name, Value::Object(settings)), out))
}

fn not_an_input(ctx: &Ctx<'_>, span: std::ops::Range<usize>, what: &str, joint: &str, names: &[&str]) -> TumbleError {
    let hint = suggest(joint, names.iter().copied()).map(|n| format!("; did you mean '{n}'?")).unwrap_or_default();
    ctx.err(span, format!("{what}: '{joint}' is not an input joint (inputs: {}){hint}", names.join(", ")))
}

impl Task {
    /// The start's targets for the input joints: their start angles, clipped to their ranges
    /// (continuous control), else empty.
    pub fn start_targets(&self) -> Vec<f64> {
        match &self.control {
            Control::Continuous { joints, lo, hi, .. } => {
                let hold = self.hold_targets();
                joints.iter().zip(lo.iter().zip(hi)).map(|(&j, (&lo, &hi))| hold[j].clamp(lo, hi)).collect()
            }
            Control::Discrete { .. } => Vec::new(),
        }
    }

    /// The sampler a plan draws with: `name` (default the task's space) with the task's settings
    /// when it is the task's space, `overrides` over them, resolved into the sampler's own
    /// terms: a per-joint table (`spread`, `min_spread`, a pose) as a vector in `[inputs]`
    /// order (a joint left out takes its default: the range's fraction, or its start angle),
    /// `start` for `local` and `adaptive`, the task's poses for `poses`.
    pub fn sampler_choice(&self, name: Option<&str>, overrides: Option<&Value>) -> Result<Choice, String> {
        let name = name.unwrap_or(&self.input_space.name);
        let mut settings = match (&self.input_space.settings, name == self.input_space.name) {
            (Value::Object(m), true) => m.clone(),
            _ => Map::new(),
        };
        match overrides {
            None | Some(Value::Null) => {}
            Some(Value::Object(m)) => settings.extend(m.clone()),
            Some(other) => return Err(format!("space settings must be a table of names and values, got {other}")),
        }
        let Control::Continuous { lo, hi, .. } = &self.control else {
            return Ok(Choice::with_settings(name, Value::Object(settings)));
        };
        let names = self.input_joints();
        let start = self.start_targets();
        let by_joint = |what: &str, table: &Map<String, Value>, default: Vec<f64>| -> Result<Value, String> {
            let mut v = default;
            for (joint, x) in table {
                let i = names.iter().position(|n| n == joint).ok_or_else(|| {
                    let hint = suggest(joint, names.iter().map(String::as_str)).map(|n| format!("; did you mean '{n}'?")).unwrap_or_default();
                    format!("{what}: '{joint}' is not an input joint (inputs: {}){hint}", names.join(", "))
                })?;
                v[i] = x.as_f64().ok_or_else(|| format!("{what}.{joint} must be a number, got {x}"))?;
            }
            Ok(json!(v))
        };
        for key in ["spread", "min_spread"] {
            if let Some(Value::Object(table)) = settings.get(key) {
                let default = if key == "spread" { crate::search::default_spread(lo, hi) } else { crate::search::default_min_spread(lo, hi) };
                let v = by_joint(key, table, default)?;
                settings.insert(key.to_string(), v);
            }
        }
        if let Some(Value::Object(poses)) = settings.get("poses") {
            let mut resolved = Map::new();
            for (pose, p) in poses {
                let v = match p {
                    Value::Object(table) => by_joint(&format!("poses.{pose}"), table, start.clone())?,
                    other => other.clone(),
                };
                resolved.insert(pose.clone(), v);
            }
            settings.insert("poses".into(), Value::Object(resolved));
        }
        if (name == Local::NAME || name == Adaptive::NAME) && !settings.contains_key("start") {
            settings.insert("start".into(), json!(start));
        }
        if name == Poses::NAME && !settings.contains_key("poses") {
            let poses: Map<String, Value> = self.poses.iter().map(|(n, t)| (n.clone(), json!(t))).collect();
            settings.insert("poses".into(), Value::Object(poses));
        }
        Ok(Choice::with_settings(name, Value::Object(settings)))
    }
}
