//! Drive files: a timeline of parameter changes for a graph, as a game would make them —
//! `[{"t": 0, "set": {"speed": 0}}, {"t": 1.5, "set": {"speed": 2.5}}, {"t": 3, "trigger": "jump"}]`.
//! `set` takes numbers for float parameters and `true`/`false` for bools; `trigger` one
//! trigger's name or a list of them.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use sinew::graph::{Graph, GraphInstance, ParamKind};

use super::{GraphFileError, from_json, read};

/// Most steps of a drive file.
pub const MAX_DRIVE_STEPS: usize = 1 << 16;

#[derive(Deserialize)]
#[serde(untagged)]
enum Triggers {
    One(String),
    Many(Vec<String>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StepSpec {
    t: f64,
    #[serde(default)]
    set: BTreeMap<String, serde_json::Value>,
    trigger: Option<Triggers>,
}

/// One step of a drive: at time `t`, parameter values set and triggers fired.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveStep {
    /// Seconds from the start.
    pub t: f64,
    /// Parameter index and value (bools as 0 or 1).
    pub set: Vec<(usize, f32)>,
    /// Trigger parameter indices.
    pub trigger: Vec<usize>,
}

/// A drive timeline resolved against one graph, sorted by time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drive {
    /// The steps, in time order (equal times in file order).
    pub steps: Vec<DriveStep>,
    next: usize,
}

impl Drive {
    /// Applies to `instance` every step at or before `time` not applied yet.
    pub fn apply_until(&mut self, graph: &Graph, instance: &mut GraphInstance, time: f64) {
        while let Some(s) = self.steps.get(self.next) {
            if s.t > time {
                break;
            }
            for &(p, v) in &s.set {
                // Indices and values were checked against this graph.
                let _ = instance.set(graph, p, v);
            }
            for &p in &s.trigger {
                let _ = instance.set(graph, p, 1.0);
            }
            self.next += 1;
        }
    }

    /// Starts over from the first step.
    pub fn rewind(&mut self) {
        self.next = 0;
    }
}

/// Reads drive file `path` (a regular file of at most [`super::MAX_GRAPH_BYTES`]) for `graph`.
pub fn load_drive(path: &Path, graph: &Graph) -> Result<Drive, GraphFileError> {
    parse_drive(path, &read(path)?, graph)
}

/// Parses drive `bytes` (named `file` in messages) for `graph`.
pub fn parse_drive(
    file: impl AsRef<Path>,
    bytes: &[u8],
    graph: &Graph,
) -> Result<Drive, GraphFileError> {
    let file = file.as_ref();
    let specs: Vec<StepSpec> = from_json(file, bytes)?;
    let invalid = |path: String, message: String| GraphFileError::Invalid {
        file: file.to_path_buf(),
        path,
        message,
    };
    if specs.len() > MAX_DRIVE_STEPS {
        return Err(invalid(
            String::new(),
            format!("{} steps: at most {MAX_DRIVE_STEPS}", specs.len()),
        ));
    }
    let param = |at: &str, name: &str, want: &[ParamKind]| -> Result<usize, GraphFileError> {
        match graph.param(name) {
            Some(i) if want.contains(&graph.params()[i].kind) => Ok(i),
            Some(i) => Err(invalid(
                at.to_string(),
                format!("'{name}' is a {:?} parameter", graph.params()[i].kind),
            )),
            None => {
                let names: Vec<&str> = graph.params().iter().map(|p| p.name.as_str()).collect();
                Err(invalid(
                    at.to_string(),
                    format!(
                        "no parameter named '{name}' (parameters: {})",
                        names.join(", ")
                    ),
                ))
            }
        }
    };
    let mut steps = Vec::with_capacity(specs.len());
    for (i, s) in specs.iter().enumerate() {
        if !(s.t.is_finite() && s.t >= 0.0) {
            return Err(invalid(
                format!("[{i}].t"),
                format!("{}: expected a time >= 0", s.t),
            ));
        }
        let mut set = Vec::with_capacity(s.set.len());
        for (name, v) in &s.set {
            let at = format!("[{i}].set.{name}");
            let p = param(&at, name, &[ParamKind::Float, ParamKind::Bool])?;
            let value = match (graph.params()[p].kind, v) {
                (ParamKind::Bool, serde_json::Value::Bool(b)) => *b as u8 as f32,
                (ParamKind::Float, v) => match v.as_f64() {
                    Some(x) if (x as f32).is_finite() => x as f32,
                    _ => return Err(invalid(at, format!("{v}: expected a finite number"))),
                },
                (_, v) => return Err(invalid(at, format!("{v}: expected true or false"))),
            };
            set.push((p, value));
        }
        let names: Vec<&String> = match &s.trigger {
            None => Vec::new(),
            Some(Triggers::One(n)) => vec![n],
            Some(Triggers::Many(v)) => v.iter().collect(),
        };
        let trigger = (names.iter())
            .map(|n| param(&format!("[{i}].trigger"), n, &[ParamKind::Trigger]))
            .collect::<Result<Vec<_>, _>>()?;
        steps.push(DriveStep {
            t: s.t,
            set,
            trigger,
        });
    }
    steps.sort_by(|a, b| a.t.total_cmp(&b.t));
    Ok(Drive { steps, next: 0 })
}
