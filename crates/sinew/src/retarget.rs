//! Retargeting (an offline builder): a source model's clip put onto a target model's
//! skeleton, through a bone map, so that every mapped bone segment points the same way in
//! model space as the source's at every key time, whatever the two rest poses are.
//!
//! For a target bone `b` mapped to source bone `s`, with model-space rest rotations `Rs₀`,
//! `Rt₀` and the source's model-space rotation `Rs(t)`:
//! `Rt(t) = F · Rs(t) · Rs₀⁻¹ · F⁻¹ · A · Rt₀`, where `F` turns the source's facing onto the
//! target's and `A` is the shortest rotation taking the target's rest segment direction
//! (toward its first mapped child) onto the source's, turned by `F`. Local rotations
//! follow from the parents' (`Rt_parent(t)⁻¹ · Rt(t)`); unmapped target bones keep their rest
//! pose; extra source bones are ignored. The root (the shallowest mapped bone) moves by the
//! source root's model-space displacement from its rest position, scaled horizontally and
//! vertically (by default both by the ratio of the two roots' rest heights); the other
//! bones keep the target's own offsets (its bone lengths), and animated scales carry over as
//! ratios to the rest scale. Models facing opposite ways by their conventions (−Z for left-handed M3D numbers,
//! +Z for glTF and BVH) have the motion turned 180° about +Y on the way.
//! Column vectors; +Y up in both models.

use glam::{Mat4, Quat, Vec3};
use thiserror::Error;

use crate::clip::{Clip, Track};
use crate::model::Model;
use crate::pose::local_to_model;
use crate::sample::sample_track;

/// What retargeting could not do.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RetargetError {
    /// The source has no such clip.
    #[error("the source has no clip {0}")]
    NoClip(usize),
    /// The map names a bone a skeleton lacks.
    #[error("the map names {side} bone '{name}', which the {side} skeleton does not have")]
    NoBone {
        /// `source` or `target`.
        side: &'static str,
        /// The bone's name.
        name: String,
    },
    /// Nothing could be mapped.
    #[error("no target bone could be mapped to a source bone")]
    Empty,
}

/// A bone map: `(target bone, source bone)` index pairs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoneMap {
    /// Target bone index and the source bone index it follows.
    pub pairs: Vec<(usize, usize)>,
}

impl BoneMap {
    /// The map from `{target name: source name}` pairs, checked against both skeletons (a
    /// name that several bones share means the one that is a skin joint, as glTF mesh nodes
    /// are often named like their joints).
    pub fn from_names(
        source: &Model,
        target: &Model,
        names: &[(String, String)],
    ) -> Result<Self, RetargetError> {
        let mut pairs = Vec::new();
        for (t, s) in names {
            let ti = find_joint(target, t).ok_or_else(|| RetargetError::NoBone {
                side: "target",
                name: t.clone(),
            })?;
            let si = find_joint(source, s).ok_or_else(|| RetargetError::NoBone {
                side: "source",
                name: s.clone(),
            })?;
            pairs.push((ti, si));
        }
        Ok(Self { pairs })
    }

    /// The map pairing bones whose names are the same after [`crate::humanoid::canonical`]
    /// (a built-in table of humanoid naming schemes).
    pub fn automatic(source: &Model, target: &Model) -> Self {
        // Where a model has skins, only their joints take part (glTF mesh nodes are bones
        // too, often named like the joints they hang from).
        let canon = |m: &Model| -> Vec<Option<&'static str>> {
            let joint =
                |b: usize| m.skins.is_empty() || m.skins.iter().any(|s| s.joints.contains(&b));
            m.skeleton
                .names
                .iter()
                .enumerate()
                .map(|(b, n)| crate::humanoid::canonical(n).filter(|_| joint(b)))
                .collect()
        };
        let (cs, ct) = (canon(source), canon(target));
        let mut pairs = Vec::new();
        for (ti, c) in ct.iter().enumerate() {
            let Some(c) = c else { continue };
            if let Some(si) = cs.iter().position(|x| x.as_ref() == Some(c)) {
                pairs.push((ti, si));
            }
        }
        Self { pairs }
    }

    /// The source bone target bone `t` follows, if mapped.
    pub fn source_of(&self, t: usize) -> Option<usize> {
        self.pairs.iter().find(|p| p.0 == t).map(|p| p.1)
    }
}

/// The bone named `name`, preferring a skin joint where several bones have the name.
fn find_joint(m: &Model, name: &str) -> Option<usize> {
    let named = |b: &usize| m.skeleton.names[*b] == name;
    let joint = (0..m.skeleton.len())
        .filter(named)
        .find(|b| m.skins.iter().any(|s| s.joints.contains(b)));
    joint.or_else(|| (0..m.skeleton.len()).find(named))
}

/// How the root's motion is scaled onto the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootScale {
    /// Scale of the horizontal (x, z) displacement.
    pub horizontal: f32,
    /// Scale of the vertical (y) displacement.
    pub vertical: f32,
}

/// Model-space rest matrices of `m`'s bones.
fn rest_model(m: &Model) -> Vec<Mat4> {
    let mut out = vec![Mat4::IDENTITY; m.skeleton.len()];
    let _ = local_to_model(
        &m.skeleton.parents,
        &m.skeleton.rest,
        Mat4::IDENTITY,
        &mut out,
    );
    out
}

/// Model-space rotations of `locals` composed down the hierarchy (scales left out, so that a
/// bone's model rotation is exactly its parent's times its local one).
fn model_rotations(parents: &[Option<usize>], locals: &[crate::Transform], out: &mut [Quat]) {
    for (b, l) in locals.iter().enumerate() {
        let p = parents[b].map_or(Quat::IDENTITY, |p| out[p]);
        out[b] = (p * l.rotation).normalize();
    }
}

/// The ratio of the target root's rest height to the source root's (1 where either is at
/// or below the ground).
pub fn hip_ratio(source: &Model, target: &Model, map: &BoneMap) -> f32 {
    let Some(&(t, s)) = root_pair(target, map) else {
        return 1.0;
    };
    let (hs, ht) = (
        rest_model(source)[s].w_axis.y,
        rest_model(target)[t].w_axis.y,
    );
    if hs > 1e-6 && ht > 1e-6 { ht / hs } else { 1.0 }
}

/// The mapped pair whose target bone is shallowest (the root of the motion).
fn root_pair<'a>(target: &Model, map: &'a BoneMap) -> Option<&'a (usize, usize)> {
    let depth = |mut b: usize| {
        let mut d = 0;
        while let Some(p) = target.skeleton.parents[b] {
            b = p;
            d += 1;
        }
        d
    };
    map.pairs.iter().min_by_key(|p| (depth(p.0), p.0))
}

/// The target bones mapped to the source's left and right upper legs and upper arms.
fn mapped_limbs(source: &Model, map: &BoneMap) -> Vec<(usize, usize)> {
    let find = |c: &str| {
        map.pairs
            .iter()
            .find(|(_, s)| crate::humanoid::canonical(&source.skeleton.names[*s]) == Some(c))
            .map(|p| p.0)
    };
    [
        ("upper_leg_l", "upper_leg_r"),
        ("upper_arm_l", "upper_arm_r"),
    ]
    .iter()
    .filter_map(|(l, r)| Some((find(l)?, find(r)?)))
    .collect()
}

/// [`facing`] of `m` posed by model matrices `mats`, from the bones `limbs` (left, right)
/// first, then its own names, then its convention.
fn facing_with(m: &Model, mats: &[Mat4], limbs: &[(usize, usize)]) -> Vec3 {
    for &(l, r) in limbs {
        let across = mats[l].w_axis.truncate() - mats[r].w_axis.truncate();
        let f = across.cross(Vec3::Y);
        let f = Vec3::new(f.x, 0.0, f.z);
        if f.length() > 1e-6 {
            return f.normalize();
        }
    }
    facing(m, mats)
}

/// The horizontal direction a humanoid faces in the pose of model matrices `rest`: across
/// its hips (or shoulders) from right to left, crossed with +Y; by its file's convention
/// where it has neither pair by name (−Z for left-handed M3D numbers, +Z for glTF and BVH).
pub fn facing(m: &Model, rest: &[Mat4]) -> Vec3 {
    let find = |c: &str| {
        m.skeleton
            .names
            .iter()
            .position(|n| crate::humanoid::canonical(n) == Some(c))
    };
    for (l, r) in [
        ("upper_leg_l", "upper_leg_r"),
        ("upper_arm_l", "upper_arm_r"),
    ] {
        if let (Some(l), Some(r)) = (find(l), find(r)) {
            let across = rest[l].w_axis.truncate() - rest[r].w_axis.truncate();
            let f = across.cross(Vec3::Y);
            let f = Vec3::new(f.x, 0.0, f.z);
            if f.length() > 1e-6 {
                return f.normalize();
            }
        }
    }
    match m.handedness {
        crate::Handedness::Left => -Vec3::Z,
        crate::Handedness::Right => Vec3::Z,
    }
}

/// Every key time of the clip's channels, sorted, without repeats.
fn key_times(clip: &Clip) -> Vec<f32> {
    let mut t: Vec<f32> = clip
        .tracks
        .iter()
        .flat_map(|k| {
            k.translation
                .times
                .iter()
                .chain(&k.rotation.times)
                .chain(&k.scale.times)
        })
        .copied()
        .collect();
    t.sort_by(f32::total_cmp);
    t.dedup();
    t
}

/// Clip `clip` of `source` retargeted onto `target` through `map`, with the root motion
/// scaled by `root` (default: both by [`hip_ratio`]). The clip keys every target bone
/// (translation, rotation and scale) at every key time of the source clip.
pub fn retarget(
    source: &Model,
    target: &Model,
    clip: usize,
    map: &BoneMap,
    root: Option<RootScale>,
) -> Result<Clip, RetargetError> {
    let src_clip = source.clips.get(clip).ok_or(RetargetError::NoClip(clip))?;
    if map.pairs.is_empty() {
        return Err(RetargetError::Empty);
    }
    let ratio = hip_ratio(source, target, map);
    let root = root.unwrap_or(RootScale {
        horizontal: ratio,
        vertical: ratio,
    });
    let (sk_s, sk_t) = (&source.skeleton, &target.skeleton);
    let (rest_s, rest_t) = (rest_model(source), rest_model(target));
    let mut rest_rot_s = vec![Quat::IDENTITY; sk_s.len()];
    let mut rest_rot_t = vec![Quat::IDENTITY; sk_t.len()];
    model_rotations(&sk_s.parents, &sk_s.rest, &mut rest_rot_s);
    model_rotations(&sk_t.parents, &sk_t.rest, &mut rest_rot_t);
    // The first mapped child of each target bone, for its segment direction.
    let child_of = |t: usize| {
        map.pairs
            .iter()
            .filter(|(c, _)| {
                let mut p = sk_t.parents[*c];
                while let Some(q) = p {
                    if q == t {
                        return true;
                    }
                    if map.source_of(q).is_some() {
                        return false;
                    }
                    p = sk_t.parents[q];
                }
                false
            })
            .min_by_key(|(c, _)| *c)
            .copied()
    };
    // Motion is turned (about +Y) from the way the source faces to the way the target's
    // rest pose does (F), then to the way the target faces when it plays its own first clip
    // (G: a bind pose may face away from the model's animations, as the book's soldier's
    // does). The target's legs and arms are found through the map.
    let around_y = |a: Vec3, b: Vec3| {
        if a.dot(b) < -0.999 {
            Quat::from_rotation_y(std::f32::consts::PI)
        } else {
            Quat::from_rotation_arc(a, b)
        }
    };
    let limbs = mapped_limbs(source, map);
    let fs = facing(source, &rest_s);
    let ft = facing_with(target, &rest_t, &limbs);
    let turn = around_y(fs, ft);
    let play = match target.clips.first() {
        Some(c) => {
            let mut locals = sk_t.rest.clone();
            for (b, l) in locals.iter_mut().enumerate() {
                *l = sample_track(&c.tracks[b], c.start_time(), &sk_t.rest[b]);
            }
            let mut m = vec![Mat4::IDENTITY; sk_t.len()];
            let _ = local_to_model(&sk_t.parents, &locals, Mat4::IDENTITY, &mut m);
            around_y(ft, facing_with(target, &m, &limbs))
        }
        None => Quat::IDENTITY,
    };
    // Per mapped bone: A · Rt₀ (the aligned rest) and Rs₀⁻¹.
    let mut aligned = vec![Quat::IDENTITY; sk_t.len()];
    let mut src_rest_inv = vec![Quat::IDENTITY; sk_t.len()];
    for &(t, s) in &map.pairs {
        let mut a = Quat::IDENTITY;
        if let Some((ct, cs)) = child_of(t) {
            let dt = rest_t[ct].w_axis.truncate() - rest_t[t].w_axis.truncate();
            let ds = rest_s[cs].w_axis.truncate() - rest_s[s].w_axis.truncate();
            if dt.length_squared() > 1e-12 && ds.length_squared() > 1e-12 {
                a = Quat::from_rotation_arc(dt.normalize(), (turn * ds).normalize());
            }
        }
        aligned[t] = (a * rest_rot_t[t]).normalize();
        src_rest_inv[t] = rest_rot_s[s].inverse();
    }
    let root_pair = root_pair(target, map).copied();
    // Only the root's translation moves; the other bones keep the target's own offsets
    // (its bone lengths): source translation keys are in the source's units and frames
    // (an IK rig's feet hang from its root), which do not carry over.
    let carries = vec![false; sk_t.len()];
    let times = key_times(src_clip);
    let times = if times.is_empty() { vec![0.0] } else { times };
    let mut src_local = sk_s.rest.clone();
    let mut src_model = vec![Mat4::IDENTITY; sk_s.len()];
    let mut src_rot = vec![Quat::IDENTITY; sk_s.len()];
    let mut tgt_model_rot = vec![Quat::IDENTITY; sk_t.len()];
    let mut tgt_model = vec![Mat4::IDENTITY; sk_t.len()];
    let mut tracks: Vec<Track> = vec![Track::default(); sk_t.len()];
    for &time in &times {
        for (b, l) in src_local.iter_mut().enumerate() {
            *l = sample_track(&src_clip.tracks[b], time, &sk_s.rest[b]);
        }
        let _ = local_to_model(&sk_s.parents, &src_local, Mat4::IDENTITY, &mut src_model);
        model_rotations(&sk_s.parents, &src_local, &mut src_rot);
        // Target bones in order (parents first): model rotations, then locals.
        let mut locals = sk_t.rest.clone();
        for b in 0..sk_t.len() {
            let parent_rot = sk_t.parents[b].map_or(Quat::IDENTITY, |p| tgt_model_rot[p]);
            if let Some(s) = map.source_of(b) {
                let d = turn * src_rot[s] * src_rest_inv[b] * turn.inverse();
                let model_rot = (play * d * aligned[b]).normalize();
                locals[b].rotation = (parent_rot.inverse() * model_rot).normalize();
                let animated = carries[b];
                if !src_clip.tracks[s].scale.is_empty() {
                    locals[b].scale = sk_t.rest[b].scale * src_local[s].scale / sk_s.rest[s].scale;
                }
                if Some((b, s)) == root_pair {
                    let disp = play
                        * turn
                        * (src_model[s].w_axis.truncate() - rest_s[s].w_axis.truncate());
                    let disp = Vec3::new(
                        disp.x * root.horizontal,
                        disp.y * root.vertical,
                        disp.z * root.horizontal,
                    );
                    let want = rest_t[b].w_axis.truncate() + disp;
                    let parent = sk_t.parents[b].map_or(Mat4::IDENTITY, |p| tgt_model[p]);
                    locals[b].translation = parent.inverse().transform_point3(want);
                } else if animated {
                    // In each bone's own units: scaled by the ratio of the two rest offsets.
                    let d = src_local[s].translation - sk_s.rest[s].translation;
                    let (ls, lt) = (
                        sk_s.rest[s].translation.length(),
                        sk_t.rest[b].translation.length(),
                    );
                    let k = if ls > 1e-6 { lt / ls } else { ratio };
                    locals[b].translation = sk_t.rest[b].translation + d * k;
                }
            }
            tgt_model_rot[b] = (parent_rot * locals[b].rotation).normalize();
            let parent = sk_t.parents[b].map_or(Mat4::IDENTITY, |p| tgt_model[p]);
            tgt_model[b] = parent * locals[b].to_mat4();
        }
        // Every bone keyed at every time with all three channels (mapped or at rest), so
        // that the clip suits every format (M3D keys every bone together).
        for (b, l) in locals.iter().enumerate() {
            let tr = &mut tracks[b];
            tr.translation.times.push(time);
            tr.translation.values.push(l.translation);
            tr.rotation.times.push(time);
            tr.rotation.values.push(l.rotation);
            tr.scale.times.push(time);
            tr.scale.values.push(l.scale);
        }
    }
    Ok(Clip {
        name: src_clip.name.clone(),
        tracks,
        morph: Vec::new(),
    })
}
