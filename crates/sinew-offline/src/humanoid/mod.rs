//! Humanoids in any skeleton, found by structure with names as hints: the hips (where two
//! legs and the spine part), the legs (chains hanging from the hips away from the chest),
//! the chest (where the arms and the neck part), the arms and the head; left and right from
//! the pose's up (feet to hips) and facing (heel to toe), not from names. Bone names then
//! refine what structure cannot tell (which of the neck's bones is the head, twist bones
//! inside a chain), each only inside the limb structure put it in. A skeleton whose legs do
//! not hang from its spine (a four-legged one, as the Fox) is not a humanoid.
//!
//! ```
//! let demo = sinew_offline::demo::build();
//! let h = sinew_offline::humanoid::recognise(&demo).unwrap();
//! let thigh = h.bone("upper_leg_l").unwrap();
//! assert_eq!(demo.skeleton.names[thigh], "thigh_l");
//! assert!(h.missing().is_empty());
//! ```

mod names;
mod refine;
mod structure;

pub use names::canonical;

use glam::{Mat4, Vec3};
use sinew::interpolate::sample_track;
use sinew::model::Model;
use sinew::pose::local_to_model;

/// Every humanoid bone slot, in the order maps and listings give them.
pub const SLOTS: [&str; 21] = [
    "hips",
    "spine",
    "chest",
    "neck",
    "head",
    "upper_leg_l",
    "lower_leg_l",
    "foot_l",
    "toe_l",
    "upper_leg_r",
    "lower_leg_r",
    "foot_r",
    "toe_r",
    "shoulder_l",
    "upper_arm_l",
    "lower_arm_l",
    "hand_l",
    "shoulder_r",
    "upper_arm_r",
    "lower_arm_r",
    "hand_r",
];

/// The slots retargeting needs on both sides (the rest are used where present).
pub const REQUIRED: [&str; 15] = [
    "hips",
    "spine",
    "head",
    "upper_leg_l",
    "lower_leg_l",
    "foot_l",
    "upper_leg_r",
    "lower_leg_r",
    "foot_r",
    "upper_arm_l",
    "lower_arm_l",
    "hand_l",
    "upper_arm_r",
    "lower_arm_r",
    "hand_r",
];

/// How a humanoid bone was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Found {
    /// From the skeleton's shape.
    Structure,
    /// From its name, inside the limb the structure gave.
    Name,
    /// Given by the user (a bone map).
    Given,
}

impl Found {
    /// `"structure"`, `"name"` or `"given"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Found::Structure => "structure",
            Found::Name => "name",
            Found::Given => "given",
        }
    }
}

/// One recognised bone: its slot (one of [`SLOTS`]), bone index and how it was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HumanoidBone {
    /// The slot, e.g. `"upper_leg_l"`.
    pub slot: &'static str,
    /// The bone's index in the skeleton.
    pub bone: usize,
    /// How it was found.
    pub found: Found,
}

/// The humanoid bones of a skeleton.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Humanoid {
    /// The bones found, in [`SLOTS`] order.
    pub bones: Vec<HumanoidBone>,
    /// What was ambiguous or guessed, one line each.
    pub notes: Vec<String>,
}

impl Humanoid {
    /// The bone in `slot`, if found.
    pub fn bone(&self, slot: &str) -> Option<usize> {
        self.bones.iter().find(|b| b.slot == slot).map(|b| b.bone)
    }

    /// The slot bone `bone` fills, if any.
    pub fn slot_of(&self, bone: usize) -> Option<&'static str> {
        self.bones.iter().find(|b| b.bone == bone).map(|b| b.slot)
    }

    /// The [`REQUIRED`] slots not found.
    pub fn missing(&self) -> Vec<&'static str> {
        REQUIRED
            .into_iter()
            .filter(|s| self.bone(s).is_none())
            .collect()
    }

    /// Puts `bone` in `slot` (replacing what was there), found as `found`.
    pub fn set(&mut self, slot: &'static str, bone: usize, found: Found) {
        self.bones.retain(|b| b.slot != slot && b.bone != bone);
        self.bones.push(HumanoidBone { slot, bone, found });
        let order = |s: &str| SLOTS.iter().position(|x| *x == s).unwrap_or(SLOTS.len());
        self.bones.sort_by_key(|b| order(b.slot));
    }
}

/// Why a skeleton is not taken as a humanoid.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum HumanoidError {
    /// The skeleton's shape is not a humanoid's (what was looked for and not found).
    #[error("not a humanoid: {0}")]
    NotHumanoid(String),
}

/// Most bones between a skeleton's root and any bone that recognition walks.
pub const MAX_DEPTH: usize = 256;

/// The humanoid of `m` in its rest pose, or in its first clip's first frame where the rest
/// pose cannot be read (every bone pointing one way, as in the zero pose of some BVH files)
/// or reads as less of a humanoid than that frame.
pub fn recognise(m: &Model) -> Result<Humanoid, HumanoidError> {
    let rest = model_matrices(m, None);
    let at_rest =
        (!structure::degenerate(&m.skeleton.parents, &rest)).then(|| recognise_in(m, &rest));
    if let Some(Ok(h)) = &at_rest
        && h.missing().is_empty()
    {
        return Ok(h.clone());
    }
    let Some(clip) = m.clips.first() else {
        return at_rest.unwrap_or_else(|| recognise_in(m, &rest));
    };
    let posed = recognise_in(m, &model_matrices(m, Some(clip))).map(|mut h| {
        h.notes.push(format!(
            "recognised in clip '{}' at its start (the rest pose {})",
            clip.name,
            if at_rest.is_some() {
                "gives less"
            } else {
                "has every bone pointing one way"
            }
        ));
        h
    });
    match (at_rest, posed) {
        (Some(Ok(r)), Ok(p)) if r.missing().len() <= p.missing().len() => Ok(r),
        (_, Ok(p)) => Ok(p),
        (Some(r), Err(_)) => r,
        (None, Err(e)) => Err(e),
    }
}

/// Whether `m`'s rest pose has no shape to read: three in five bone segments pointing one way
/// (the zero pose of the Character Creator BVH files stacks every bone along +Y). Such a
/// pose cannot serve as a reference for retargeting either; a frame of the motion can.
pub fn rest_is_degenerate(m: &Model) -> bool {
    structure::degenerate(&m.skeleton.parents, &model_matrices(m, None))
}

/// The humanoid of `m` in the pose of model-space matrices `mats` (one per bone).
pub fn recognise_in(m: &Model, mats: &[Mat4]) -> Result<Humanoid, HumanoidError> {
    let positions: Vec<Vec3> = mats.iter().map(|x| x.w_axis.truncate()).collect();
    let found = structure::Body::find(m, &positions)?;
    let structure = found.humanoid();
    let mut h = structure.clone();
    refine::by_names(m, &found, &mut h);
    refine::keep_chain_order(m, &structure, &mut h);
    Ok(h)
}

/// Model-space matrices of `m`'s bones at rest, or in `clip` at its start.
fn model_matrices(m: &Model, clip: Option<&sinew::Clip>) -> Vec<Mat4> {
    let sk = &m.skeleton;
    let locals: Vec<sinew::Transform> = match clip {
        Some(c) => (0..sk.len())
            .map(|b| match c.tracks.get(b) {
                Some(t) => sample_track(t, c.start_time(), &sk.rest[b]),
                None => sk.rest[b],
            })
            .collect(),
        None => sk.rest.clone(),
    };
    let mut out = vec![Mat4::IDENTITY; sk.len()];
    let _ = local_to_model(&sk.parents, &locals, Mat4::IDENTITY, &mut out);
    out
}
