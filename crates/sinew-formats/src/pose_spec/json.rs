//! The pose spec's JSON schema, as serde reads it (names unresolved).

use std::collections::BTreeMap;

use serde::Deserialize;

/// A clip by index or by name.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum ClipRef {
    Index(usize),
    Name(String),
}

/// An additive layer's reference pose: a clip time or `"rest"`.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RefSpec {
    Time(f32),
    Named(String),
}

/// A per-bone weight mask: `default` for every bone, `bones` for the named ones (and their
/// descendants, as [`sinew::mask::build_mask`] reads it).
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

/// One normal or additive layer.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LayerSpec {
    pub clip: ClipRef,
    #[serde(default)]
    pub time: f32,
    #[serde(default = "one")]
    pub weight: f32,
    pub mask: Option<MaskSpec>,
    /// Additive layers only.
    pub reference: Option<RefSpec>,
}

/// One IK job; targets and poles in model space.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum IkSpec {
    TwoBone {
        start: String,
        mid: String,
        end: String,
        target: [f32; 3],
        pole: [f32; 3],
        #[serde(default = "one")]
        weight: f32,
        #[serde(default = "one")]
        soften: f32,
    },
    Aim {
        joint: String,
        forward: [f32; 3],
        up: [f32; 3],
        pole: [f32; 3],
        target: [f32; 3],
        #[serde(default)]
        offset: [f32; 3],
        #[serde(default = "one")]
        weight: f32,
    },
}

/// The whole file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Spec {
    pub threshold: Option<f32>,
    #[serde(default)]
    pub layers: Vec<LayerSpec>,
    #[serde(default)]
    pub additive: Vec<LayerSpec>,
    #[serde(default)]
    pub ik: Vec<IkSpec>,
}
