//! The graph file's JSON schema, as serde reads it (names unresolved).

use std::collections::BTreeMap;

use serde::Deserialize;

/// A clip by index or by name.
#[derive(Deserialize, Clone)]
#[serde(untagged)]
pub(super) enum ClipRef {
    Index(usize),
    Name(String),
}

/// A parameter: its kind alone (`"float"`) or with a default.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum ParamSpec {
    Kind(String),
    Full(ParamFull),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ParamFull {
    #[serde(rename = "type")]
    pub kind: String,
    pub default: Option<serde_json::Value>,
}

/// A per-bone weight mask (as in pose specs).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MaskSpec {
    #[serde(default = "one")]
    pub default: f32,
    #[serde(default)]
    pub bones: BTreeMap<String, f32>,
}

fn one() -> f32 {
    1.0
}

fn yes() -> bool {
    true
}

/// A point's position: a number (1D) or `[x, y]`.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum At {
    One(f32),
    Two([f32; 2]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PointSpec {
    pub at: At,
    pub clip: ClipRef,
    #[serde(default = "one")]
    pub speed: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SpaceSpec {
    /// `1d`, `2d` or `directional`.
    #[serde(rename = "type")]
    pub kind: String,
    pub parameter: Option<String>,
    pub parameters: Option<[String; 2]>,
    pub points: Vec<PointSpec>,
}

/// A state: exactly one of `clip`, `blend_space`, `machine`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StateSpec {
    pub clip: Option<ClipRef>,
    pub blend_space: Option<SpaceSpec>,
    pub machine: Option<Box<MachineSpec>>,
    #[serde(default = "one")]
    pub speed: f32,
    #[serde(rename = "loop", default = "yes")]
    pub looping: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TransitionSpec {
    pub from: String,
    pub to: String,
    #[serde(default)]
    pub when: Vec<String>,
    pub exit_time: Option<f32>,
    pub duration: Option<f32>,
    pub blend: Option<String>,
    pub ramp: Option<String>,
    #[serde(default)]
    pub sync: bool,
    #[serde(default)]
    pub priority: i32,
    #[serde(default)]
    pub interruptible: bool,
}

/// A state machine: its entry state, states and transitions.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MachineSpec {
    pub entry: Option<String>,
    pub states: BTreeMap<String, StateSpec>,
    #[serde(default)]
    pub transitions: Vec<TransitionSpec>,
}

/// A layer above the base: a machine with a name, mode, weight and mask.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LayerSpec {
    pub name: Option<String>,
    pub mode: Option<String>,
    #[serde(default = "one")]
    pub weight: f32,
    pub mask: Option<MaskSpec>,
    pub entry: Option<String>,
    pub states: BTreeMap<String, StateSpec>,
    #[serde(default)]
    pub transitions: Vec<TransitionSpec>,
}

/// The whole file: parameters, the base layer's machine at the top, further layers.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GraphSpec {
    #[serde(default)]
    pub parameters: BTreeMap<String, ParamSpec>,
    pub mask: Option<MaskSpec>,
    pub entry: Option<String>,
    pub states: BTreeMap<String, StateSpec>,
    #[serde(default)]
    pub transitions: Vec<TransitionSpec>,
    #[serde(default)]
    pub layers: Vec<LayerSpec>,
}
