//! `--pose SPEC.json`: a layer stack (normal layers with masks, additive layers, IK)
//! evaluated once into a [`Character`], for `sample` and `render`.
//!
//! ```json
//! {"threshold": 0.1,
//!  "layers":   [{"clip": "Walk", "time": 0.3, "weight": 0.5,
//!                "mask": {"default": 1.0, "bones": {"b_Neck_04": 0.0}}}],
//!  "additive": [{"clip": "Survey", "time": 1.2, "weight": 0.7, "reference": 0.0}],
//!  "ik": [{"type": "two_bone", "start": "A", "mid": "B", "end": "C",
//!          "target": [0, 0, 0], "pole": [0, 0, 1], "weight": 1.0},
//!         {"type": "aim", "joint": "D", "forward": [0, 0, 1], "up": [0, 1, 0],
//!          "pole": [0, 1, 0], "target": [0, 1, 2], "weight": 1.0}]}
//! ```
//! `clip` is a name or an index; `reference` a clip time or `"rest"` (default: the clip's
//! start); targets and poles are in model space.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use glam::Vec3;
use serde::Deserialize;
use sinew::blend::{DEFAULT_THRESHOLD, Layer, blend_layers};
use sinew::ik::{AimIk, TwoBoneIk, aim, two_bone};
use sinew::mask::build_mask;
use sinew::{Character, Model, Rig, Transform};
use sinew_offline::additive::Reference;

/// Largest spec file read (a layer stack is a few hundred bytes).
const MAX_SPEC_BYTES: u64 = 1 << 20;

/// Most layers (normal and additive together) and most IK jobs a spec may hold (each layer
/// holds a pose of the skeleton, each additive layer a delta clip).
const MAX_SPEC_LAYERS: usize = 64;

#[derive(Deserialize)]
#[serde(untagged)]
enum ClipRef {
    Index(usize),
    Name(String),
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RefSpec {
    Time(f32),
    Named(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaskSpec {
    #[serde(default = "one")]
    default: f32,
    #[serde(default)]
    bones: BTreeMap<String, f32>,
}

fn one() -> f32 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LayerSpec {
    clip: ClipRef,
    #[serde(default)]
    time: f32,
    #[serde(default = "one")]
    weight: f32,
    mask: Option<MaskSpec>,
    /// Additive layers only.
    reference: Option<RefSpec>,
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum IkSpec {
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    threshold: Option<f32>,
    #[serde(default)]
    layers: Vec<LayerSpec>,
    #[serde(default)]
    additive: Vec<LayerSpec>,
    #[serde(default)]
    ik: Vec<IkSpec>,
}

/// A parsed spec, its names resolved against one model.
pub struct PoseSpec {
    threshold: f32,
    /// (animation, time, weight, mask) per normal layer, then per additive layer.
    layers: Vec<(usize, f32, f32, Option<Vec<f32>>)>,
    additive: Vec<(usize, f32, f32, Option<Vec<f32>>)>,
    two_bone: Vec<TwoBoneIk>,
    aim: Vec<AimIk>,
    /// Order of the IK jobs: true for two-bone (index into `two_bone`), false for aim.
    ik_order: Vec<(bool, usize)>,
    /// Whether each IK job reached its target, after [`PoseSpec::evaluate`].
    pub ik_reached: Vec<bool>,
    /// The spec file, for messages.
    file: String,
}

/// Reads and resolves `path` for `model`, adding the additive animations to `rig`.
pub fn load(path: &Path, model: &Model, rig: &mut Rig) -> Result<PoseSpec> {
    let bytes = sinew_formats::file::read_regular(path, MAX_SPEC_BYTES)
        .with_context(|| format!("reading {}", path.display()))?;
    let spec: Spec = serde_json::from_slice(&bytes).map_err(|e| {
        anyhow!(
            "{}:{}:{}: {}",
            path.display(),
            e.line(),
            e.column(),
            e.to_string()
                .rsplit_once(" at line")
                .map_or(e.to_string(), |(m, _)| m.to_string())
        )
    })?;
    let at = |what: String| format!("{}: {what}", path.display());
    if spec.layers.len() + spec.additive.len() > MAX_SPEC_LAYERS || spec.ik.len() > MAX_SPEC_LAYERS
    {
        bail!(at(format!(
            "{} layers and {} IK jobs: at most {MAX_SPEC_LAYERS} layers (normal and additive) and {MAX_SPEC_LAYERS} IK jobs",
            spec.layers.len() + spec.additive.len(),
            spec.ik.len()
        )));
    }
    let threshold = spec.threshold.unwrap_or(DEFAULT_THRESHOLD);
    if !(threshold.is_finite() && threshold > 0.0) {
        bail!(at(format!("threshold {threshold}: expected a number > 0")));
    }
    let clip = |c: &ClipRef, where_: &str| -> Result<usize> {
        let found = match c {
            ClipRef::Index(i) => (*i < model.clips.len()).then_some(*i),
            ClipRef::Name(n) => model.find_clip(n),
        };
        found.ok_or_else(|| {
            let names: Vec<_> = model.clips.iter().map(|c| c.name.as_str()).collect();
            let asked = match c {
                ClipRef::Index(i) => i.to_string(),
                ClipRef::Name(n) => format!("'{n}'"),
            };
            anyhow!(at(format!(
                "{where_}.clip: no clip {asked} (clips: {})",
                names.join(", ")
            )))
        })
    };
    let mask = |m: &Option<MaskSpec>, where_: &str| -> Result<Option<Vec<f32>>> {
        m.as_ref()
            .map(|m| {
                let bones: Vec<(&str, f32)> =
                    m.bones.iter().map(|(k, v)| (k.as_str(), *v)).collect();
                build_mask(&model.skeleton, m.default, &bones)
                    .map_err(|e| anyhow!(at(format!("{where_}.mask: {e}"))))
            })
            .transpose()
    };
    let finite = |v: f32, what: String| -> Result<f32> {
        if v.is_finite() {
            Ok(v)
        } else {
            bail!(at(format!("{what}: expected a finite number")))
        }
    };
    let mut layers = Vec::new();
    for (i, l) in spec.layers.iter().enumerate() {
        let w = format!("layers[{i}]");
        if l.reference.is_some() {
            bail!(at(format!("{w}.reference: only additive layers have one")));
        }
        layers.push((
            clip(&l.clip, &w)?,
            finite(l.time, format!("{w}.time"))?,
            finite(l.weight, format!("{w}.weight"))?,
            mask(&l.mask, &w)?,
        ));
    }
    let mut additive = Vec::new();
    for (i, l) in spec.additive.iter().enumerate() {
        let w = format!("additive[{i}]");
        let reference = match &l.reference {
            None => Reference::Start,
            Some(RefSpec::Time(t)) => Reference::Time(finite(*t, format!("{w}.reference"))?),
            Some(RefSpec::Named(n)) if n == "rest" => Reference::Rest,
            Some(RefSpec::Named(n)) => bail!(at(format!(
                "{w}.reference: expected a clip time or \"rest\", found \"{n}\""
            ))),
        };
        let c = clip(&l.clip, &w)?;
        let anim = sinew_offline::additive::add_to_rig(rig, model, c, reference)?;
        additive.push((
            anim,
            finite(l.time, format!("{w}.time"))?,
            finite(l.weight, format!("{w}.weight"))?,
            mask(&l.mask, &w)?,
        ));
    }
    let bone = |name: &str, what: String| -> Result<usize> {
        model.skeleton.find(name).ok_or_else(|| {
            anyhow!(at(format!(
                "{what}: no bone named '{name}' (bones: {})",
                model.skeleton.name_list(12)
            )))
        })
    };
    let (mut two, mut aims, mut order) = (Vec::new(), Vec::new(), Vec::new());
    for (i, j) in spec.ik.iter().enumerate() {
        let w = format!("ik[{i}]");
        match j {
            IkSpec::TwoBone {
                start,
                mid,
                end,
                target,
                pole,
                weight,
                soften,
            } => {
                let mut job = TwoBoneIk::new(
                    bone(start, format!("{w}.start"))?,
                    bone(mid, format!("{w}.mid"))?,
                    bone(end, format!("{w}.end"))?,
                    Vec3::from(*target),
                    Vec3::from(*pole),
                );
                if !(0.0..=1.0).contains(weight) {
                    bail!(at(format!("{w}.weight: {weight}, expected 0 to 1")));
                }
                if !(*soften > 0.0 && *soften <= 1.0) {
                    bail!(at(format!(
                        "{w}.soften: {soften}, expected above 0, at most 1"
                    )));
                }
                job.weight = *weight;
                job.soften = *soften;
                order.push((true, two.len()));
                two.push(job);
            }
            IkSpec::Aim {
                joint,
                forward,
                up,
                pole,
                target,
                offset,
                weight,
            } => {
                let mut job = AimIk::new(
                    bone(joint, format!("{w}.joint"))?,
                    Vec3::from(*forward),
                    Vec3::from(*up),
                    Vec3::from(*pole),
                    Vec3::from(*target),
                );
                if !(0.0..=1.0).contains(weight) {
                    bail!(at(format!("{w}.weight: {weight}, expected 0 to 1")));
                }
                job.offset = Vec3::from(*offset);
                job.weight = *weight;
                order.push((false, aims.len()));
                aims.push(job);
            }
        }
    }
    Ok(PoseSpec {
        threshold,
        layers,
        additive,
        two_bone: two,
        aim: aims,
        ik_order: order,
        ik_reached: Vec::new(),
        file: path.display().to_string(),
    })
}

type LayerList = [(usize, f32, f32, Option<Vec<f32>>)];

/// Blend layers over sampled poses, with their weights and masks.
fn layers<'a>(list: &'a LayerList, poses: &'a [Vec<Transform>]) -> Vec<Layer<'a>> {
    list.iter()
        .zip(poses)
        .map(|((_, _, w, m), p)| {
            let l = Layer::new(p, *w);
            match m {
                Some(m) => l.masked(m),
                None => l,
            }
        })
        .collect()
}

impl PoseSpec {
    /// Samples every layer, blends them, runs the IK jobs in order and computes the palettes
    /// into `frame`.
    pub fn evaluate(&mut self, rig: &Rig, frame: &mut Character) -> Result<()> {
        let skeleton = rig.skeleton();
        let sample = |list: &LayerList, additive: bool| {
            list.iter()
                .map(|(a, t, _, _)| -> Result<Vec<Transform>> {
                    let rest: &[Transform] = if additive {
                        rig.identity()
                    } else {
                        &skeleton.rest
                    };
                    let mut out = rest.to_vec();
                    let anim = rig.animation(*a)?;
                    anim.sample(&mut rig.cursor(), rest, *t, &mut out)?;
                    Ok(out)
                })
                .collect::<Result<Vec<_>>>()
        };
        let (normal_poses, additive_poses) =
            (sample(&self.layers, false)?, sample(&self.additive, true)?);
        let normal = layers(&self.layers, &normal_poses);
        let additive = layers(&self.additive, &additive_poses);
        blend_layers(
            &skeleton.rest,
            &normal,
            &additive,
            self.threshold,
            &mut frame.locals,
        )?;
        frame.pose_from_locals(rig)?;
        self.ik_reached.clear();
        let parents = &skeleton.parents;
        for &(is_two, i) in &self.ik_order {
            let reached = if is_two {
                two_bone(
                    parents,
                    &self.two_bone[i],
                    &mut frame.locals,
                    &mut frame.to_root,
                )
            } else {
                aim(parents, &self.aim[i], &mut frame.locals, &mut frame.to_root)
            }
            .with_context(|| format!("{}: ik[{}]", self.file, self.ik_reached.len()))?;
            self.ik_reached.push(reached);
        }
        if !self.ik_order.is_empty() {
            frame.pose_from_locals(rig)?;
        }
        Ok(())
    }
}
