//! Reading a plan's inputs from JSON for a task, each refusal naming the file, line and column.
//!
//! The format is the one plans and motion files write: an array with one input per stage,
//! `{"targets": [..]}` (one servo target per input joint, rad) for continuous control, or
//! `{"primitive": k}` (an index into the task's primitives) for discrete control.

use std::fmt;

use serde::de::{DeserializeSeed, Error as _, IgnoredAny, MapAccess, SeqAccess, Visitor};

use super::file::limits::MAX_STAGES;
use super::{Control, Task};
use crate::error::{suggest, ErrorKind, TumbleError};
use crate::search::Input;

/// Parse and check a plan's inputs for `task` from JSON: the array's syntax, its length (at most
/// MAX_STAGES), each input's kind (targets or primitive, as the task's control space takes),
/// the number of targets and their finiteness, and each primitive index. `file` names the
/// source in errors, which are `file:line:col: message`.
pub fn parse_inputs(task: &Task, json: &str, file: &str) -> Result<Vec<Input>, TumbleError> {
    TumbleError::check_source_size(ErrorKind::Motion, file, json)?;
    let mut de = serde_json::Deserializer::from_str(json);
    let inputs = InputsSeed { task }.deserialize(&mut de).and_then(|v| de.end().map(|_| v));
    inputs.map_err(|e| TumbleError::from_json(ErrorKind::Motion, file, &e))
}

struct InputsSeed<'a> {
    task: &'a Task,
}

impl<'de> DeserializeSeed<'de> for InputsSeed<'_> {
    type Value = Vec<Input>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Vec<Input>, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for InputsSeed<'_> {
    type Value = Vec<Input>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array of inputs, one per stage")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<Input>, A::Error> {
        let mut out = Vec::new();
        while let Some(input) = seq.next_element_seed(InputSeed { task: self.task, index: out.len() })? {
            if out.len() == MAX_STAGES {
                return Err(A::Error::custom(format!("more than {MAX_STAGES} inputs (the limit of stages in a motion)")));
            }
            out.push(input);
        }
        Ok(out)
    }
}

/// One input, the `index`-th.
struct InputSeed<'a> {
    task: &'a Task,
    index: usize,
}

impl<'de> DeserializeSeed<'de> for InputSeed<'_> {
    type Value = Input;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Input, D::Error> {
        d.deserialize_map(self)
    }
}

impl InputSeed<'_> {
    fn wanted(&self) -> &'static str {
        match self.task.control {
            Control::Continuous { .. } => "{\"targets\": [...]}",
            Control::Discrete { .. } => "{\"primitive\": k}",
        }
    }
}

impl<'de> Visitor<'de> for InputSeed<'_> {
    type Value = Input;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "input {} as an object {}", self.index, self.wanted())
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Input, A::Error> {
        let i = self.index;
        let Some(key) = map.next_key::<String>()? else {
            return Err(A::Error::custom(format!("input {i}: an empty object; expected {}", self.wanted())));
        };
        let input = match (key.as_str(), &self.task.control) {
            ("targets", Control::Continuous { joints, .. }) => {
                let names: Vec<&str> = joints.iter().map(|&j| self.task.figure.joints[j].name.as_str()).collect();
                Input::Targets(map.next_value_seed(TargetsSeed { index: i, names: &names })?)
            }
            ("primitive", Control::Discrete { primitives }) => {
                let k: u64 = map.next_value()?;
                if k >= primitives.len() as u64 {
                    return Err(A::Error::custom(format!(
                        "input {i}: primitive {k} does not exist (the task has {}, numbered from 0)",
                        primitives.len()
                    )));
                }
                Input::Primitive(k as usize)
            }
            ("targets", Control::Discrete { .. }) => {
                return Err(A::Error::custom(format!("input {i}: this task takes primitive inputs {{\"primitive\": k}}, not targets")))
            }
            ("primitive", Control::Continuous { .. }) => {
                return Err(A::Error::custom(format!("input {i}: this task takes target inputs {{\"targets\": [...]}}, not primitives")))
            }
            (other, _) => {
                let hint = suggest(other, ["targets", "primitive"].into_iter())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                return Err(A::Error::custom(format!("input {i}: unknown field `{other}`{hint}; expected {}", self.wanted())));
            }
        };
        if map.next_key::<IgnoredAny>()?.is_some() {
            return Err(A::Error::custom(format!("input {i}: an input has one field, {}", self.wanted())));
        }
        Ok(input)
    }
}

/// The targets of one input: exactly one finite number per input joint.
struct TargetsSeed<'a> {
    index: usize,
    names: &'a [&'a str],
}

impl<'de> DeserializeSeed<'de> for TargetsSeed<'_> {
    type Value = Vec<f64>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Vec<f64>, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for TargetsSeed<'_> {
    type Value = Vec<f64>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of {} target angles ({})", self.names.len(), self.names.join(", "))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
        let (i, n) = (self.index, self.names.len());
        let mut out = Vec::with_capacity(n);
        let mut count = 0usize;
        while let Some(v) = seq.next_element::<f64>()? {
            if !v.is_finite() {
                return Err(A::Error::custom(format!("input {i}: target {count} must be finite, got {v}")));
            }
            if out.len() < n {
                out.push(v);
            }
            count += 1;
        }
        if count != n {
            return Err(A::Error::custom(format!(
                "input {i}: expected {n} targets ({}), got {count}",
                self.names.join(", ")
            )));
        }
        Ok(out)
    }
}
