//! Where a humanoid stands in its model space: which way is up (from its feet to its hips,
//! snapped to the nearest axis), which way it faces (across its hips from right to left,
//! crossed with up) and how high its hips are. Files differ in all three: M3D characters
//! face −Z and glTF ones +Z, and BVH files come +Y or +Z up.

use glam::{Mat3, Mat4, Quat, Vec3};

use super::BoneMap;
use super::map::canonical_joints;
use sinew::model::{Handedness, Model};

/// The bones a character's frame is read from (indices into its skeleton).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Landmarks {
    /// The hips (the root of the motion).
    pub hips: Option<usize>,
    /// Left and right feet.
    feet: [Option<usize>; 2],
    /// (left, right) pairs across the body: upper legs, then upper arms.
    sides: [Option<(usize, usize)>; 2],
}

const SIDES: [(&str, &str); 2] = [
    ("upper_leg_l", "upper_leg_r"),
    ("upper_arm_l", "upper_arm_r"),
];

impl Landmarks {
    /// `m`'s own bones, found by their humanoid names.
    pub fn named(m: &Model) -> Self {
        let c = canonical_joints(m);
        let find = |n: &str| c.iter().position(|x| *x == Some(n));
        Self {
            hips: find("hips"),
            feet: [find("foot_l"), find("foot_r")],
            sides: SIDES.map(|(l, r)| find(l).zip(find(r))),
        }
    }

    /// The target bones mapped to the source's bones of those names (a target's bones may
    /// be unnamed, as the book's soldier's are), else the target's own.
    pub fn mapped(source: &Model, target: &Model, map: &BoneMap) -> Self {
        let cs = canonical_joints(source);
        let find = |n: &str| {
            map.pairs
                .iter()
                .find(|(_, s)| cs[*s] == Some(n))
                .map(|p| p.0)
        };
        let own = Self::named(target);
        let mapped_feet = [find("foot_l"), find("foot_r")];
        Self {
            hips: find("hips").or(own.hips),
            feet: if mapped_feet.iter().any(Option::is_some) {
                mapped_feet
            } else {
                own.feet
            },
            sides: [0, 1].map(|k| find(SIDES[k].0).zip(find(SIDES[k].1)).or(own.sides[k])),
        }
    }
}

/// The axis (±X, ±Y or ±Z) nearest `v`, or `None` for a zero vector.
fn snap(v: Vec3) -> Option<Vec3> {
    if v.length_squared() < 1e-12 {
        return None;
    }
    let a = v.abs();
    Some(if a.x >= a.y && a.x >= a.z {
        Vec3::X * v.x.signum()
    } else if a.y >= a.z {
        Vec3::Y * v.y.signum()
    } else {
        Vec3::Z * v.z.signum()
    })
}

/// The character's up axis in the pose of model matrices `mats`: from its feet to its hips,
/// snapped to the nearest axis; +Y where it has no such bones.
pub(crate) fn up(mats: &[Mat4], lm: &Landmarks) -> Vec3 {
    let pos = |b: usize| mats[b].w_axis.truncate();
    let feet: Vec<Vec3> = lm.feet.iter().flatten().map(|&f| pos(f)).collect();
    match lm.hips {
        Some(h) if !feet.is_empty() => {
            let mean = feet.iter().sum::<Vec3>() / feet.len() as f32;
            snap(pos(h) - mean).unwrap_or(Vec3::Y)
        }
        _ => Vec3::Y,
    }
}

/// The rotation taking a character's own axes (+X its left, +Y its up, +Z the way it faces;
/// right-handed) to model space, in the pose of model matrices `mats`. Facing is read across
/// the hips (else the shoulders), and by the file's convention where neither pair is known
/// (−Z for M3D numbers, +Z for glTF and BVH).
pub(crate) fn frame(m: &Model, mats: &[Mat4], lm: &Landmarks) -> Quat {
    let pos = |b: usize| mats[b].w_axis.truncate();
    let up = up(mats, lm);
    let flat = |v: Vec3| {
        let f = v - up * v.dot(up);
        (f.length() > 1e-6).then(|| f.normalize())
    };
    let forward = lm
        .sides
        .iter()
        .flatten()
        .find_map(|&(l, r)| flat((pos(l) - pos(r)).cross(up)))
        .or_else(|| {
            flat(match m.handedness {
                Handedness::Left => Vec3::NEG_Z,
                Handedness::Right => Vec3::Z,
            })
        })
        .unwrap_or_else(|| up.any_orthonormal_vector());
    Quat::from_mat3(&Mat3::from_cols(up.cross(forward), up, forward)).normalize()
}

/// The rotation taking character axes (+X left, +Y up, +Z forward) to `m`'s model space in
/// the pose of model matrices `mats`, from `m`'s humanoid bone names (see the module note).
pub fn character_frame(m: &Model, mats: &[Mat4]) -> Quat {
    frame(m, mats, &Landmarks::named(m))
}

/// The horizontal direction (model space) a humanoid faces in the pose of model matrices
/// `mats`: [`character_frame`]'s +Z.
pub fn facing(m: &Model, mats: &[Mat4]) -> Vec3 {
    character_frame(m, mats) * Vec3::Z
}

/// The height of bone `hips` along `up`: above the origin where the model stands on it,
/// else above its feet.
pub(crate) fn hip_height(mats: &[Mat4], hips: usize, lm: &Landmarks, up: Vec3) -> Option<f32> {
    let pos = |b: usize| mats[b].w_axis.truncate();
    let above_origin = pos(hips).dot(up);
    if above_origin > 1e-6 {
        return Some(above_origin);
    }
    let feet: Vec<Vec3> = lm.feet.iter().flatten().map(|&f| pos(f)).collect();
    if feet.is_empty() {
        return None;
    }
    let mean = feet.iter().sum::<Vec3>() / feet.len() as f32;
    let h = (pos(hips) - mean).dot(up);
    (h > 1e-6).then_some(h)
}
