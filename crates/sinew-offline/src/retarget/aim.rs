//! Where each mapped target bone points: at the joint that continues its chain (a thigh at
//! its knee, the chest at the neck, the hips up the spine) and, for the hips and the chest,
//! across the body (thigh to thigh, shoulder to shoulder). Retargeting turns each bone at
//! each key so that these segments point as the source's do at that key, measured from the
//! source's joints, not from its rest pose: the source's extra joints in between (CMU's
//! `LHipJoint`, `lowerneck`) and its rest pose then do not show in the result.

use glam::{Mat4, Quat, Vec3};

use super::BoneMap;

/// The humanoid slots along each slot's chain, nearest first: a bone points at the first of
/// them that is mapped.
const CHAIN: [(&str, &[&str]); 16] = [
    ("hips", &["spine", "chest", "neck", "head"]),
    ("spine", &["chest", "neck", "head"]),
    ("chest", &["neck", "head"]),
    ("neck", &["head"]),
    ("shoulder_l", &["upper_arm_l"]),
    ("upper_arm_l", &["lower_arm_l"]),
    ("lower_arm_l", &["hand_l"]),
    ("shoulder_r", &["upper_arm_r"]),
    ("upper_arm_r", &["lower_arm_r"]),
    ("lower_arm_r", &["hand_r"]),
    ("upper_leg_l", &["lower_leg_l"]),
    ("lower_leg_l", &["foot_l", "toe_l"]),
    ("foot_l", &["toe_l"]),
    ("upper_leg_r", &["lower_leg_r"]),
    ("lower_leg_r", &["foot_r", "toe_r"]),
    ("foot_r", &["toe_r"]),
];

/// The left and right slots across the body from the hips and the chest, in order of
/// preference (joints that hang straight from the bone first).
const ACROSS: [(&str, &[(&str, &str)]); 2] = [
    ("hips", &[("upper_leg_l", "upper_leg_r")]),
    (
        "chest",
        &[("shoulder_l", "shoulder_r"), ("upper_arm_l", "upper_arm_r")],
    ),
];

/// A segment shorter than this share of a skeleton's size points nowhere (CMU's
/// `lowerback` sits on its hips).
const SHORT: f32 = 0.01;

/// Where one mapped target bone points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Aim {
    /// The target joint the bone points at (below it).
    pub target: usize,
    /// The source joint the source's segment ends at (the same slot, or the next along the
    /// chain where the source's is on top of its bone).
    pub source: usize,
    /// (target, source) left and right joints across the body, for the hips and the chest.
    pub across: Option<[(usize, usize); 2]>,
    /// The target's segment in the bone's own frame before its scale (its rest model
    /// matrix's inverse applied to the joints' rest positions).
    pub local: Vec3,
    /// The target's across vector (left joint less right) in the same frame.
    pub local_across: Vec3,
    /// Whether the across vector is matched exactly and the segment as near as it can be
    /// (the hips: the body's facing is read across them).
    pub across_first: bool,
    /// For the top of the spine (the bone that points at the neck or the head): the
    /// (target, source) hips, so that the whole spine from the hips to the neck's base
    /// leans as the source's, whatever the two spines' joints.
    pub spine_from: Option<(usize, usize)>,
    /// For a foot: how much higher its segment (ankle to toe) rises at rest than the
    /// source's does when planted (radians), and the target's up: the segment's rise is
    /// taken relative to a planted foot, so that a foot stands flat where the source's
    /// does whatever the two feet's shapes (see [`level_feet`]).
    pub rise: Option<(f32, Vec3)>,
}

/// Per target bone, where it points: by the humanoid slots of the source's bones
/// (`slots_s`), through `map`, at rest (`rest_s`, `rest_t`, sizes `size_s`, `size_t`);
/// `None` for unmapped bones and those with nothing to point at (a head, a hand).
pub(crate) fn aims(
    parents_t: &[Option<usize>],
    map: &BoneMap,
    slots_s: &[Option<&'static str>],
    rest_s: &[Mat4],
    rest_t: &[Mat4],
    (size_s, size_t): (f32, f32),
) -> Vec<Option<Aim>> {
    let pos = |m: &[Mat4], b: usize| m[b].w_axis.truncate();
    // The (target, source) pair of each slot the map pairs.
    let pair = |slot: &str| {
        map.pairs
            .iter()
            .find(|(_, s)| slots_s.get(*s).copied().flatten() == Some(slot))
            .copied()
    };
    let below = |t: usize, c: usize| {
        let mut p = parents_t[c];
        while let Some(q) = p {
            if q == t {
                return true;
            }
            p = parents_t[q];
        }
        false
    };
    let mut out = vec![None; parents_t.len()];
    for &(t, s) in &map.pairs {
        let Some(slot) = slots_s.get(s).copied().flatten() else {
            continue;
        };
        let Some((_, chain)) = CHAIN.iter().find(|(k, _)| *k == slot) else {
            continue;
        };
        // The target points at the first mapped joint of its chain below it; the source's
        // segment ends at that slot's joint, or the next one where that is on its bone.
        let mut slots = chain
            .iter()
            .enumerate()
            .filter_map(|(k, c)| Some((k, pair(c)?)));
        let Some((k, (tc, _))) = slots.find(|(_, (tc, _))| {
            below(t, *tc) && pos(rest_t, *tc).distance(pos(rest_t, t)) > SHORT * size_t
        }) else {
            continue;
        };
        let Some(mut sc) = chain[k..]
            .iter()
            .filter_map(|c| pair(c))
            .map(|p| p.1)
            .find(|&sc| pos(rest_s, sc).distance(pos(rest_s, s)) > SHORT * size_s)
        else {
            continue;
        };
        // Where other mapped bones lie between (a map that pairs every bone of two rigs of
        // one convention), the bone points at the nearest of them: what lies beyond turns
        // with them.
        let mut tc = tc;
        let mut p = parents_t[tc];
        while let Some(q) = p.filter(|&q| q != t) {
            if let Some(qs) = map.source_of(q)
                && pos(rest_t, q).distance(pos(rest_t, t)) > SHORT * size_t
                && pos(rest_s, qs).distance(pos(rest_s, s)) > SHORT * size_s
            {
                (tc, sc) = (q, qs);
            }
            p = parents_t[q];
        }
        let k = if map
            .source_of(tc)
            .is_some_and(|x| slots_s[x] == Some(chain[k]))
        {
            k
        } else {
            usize::MAX
        };
        let across = ACROSS
            .iter()
            .find(|(k, _)| *k == slot)
            .and_then(|(_, pairs)| {
                pairs.iter().find_map(|(l, r)| {
                    let (l, r) = (pair(l)?, pair(r)?);
                    (below(t, l.0) && below(t, r.0)).then_some([l, r])
                })
            });
        let inv = rest_t[t].inverse();
        let local = |b: usize| inv.transform_point3(pos(rest_t, b));
        let local_across = across.map_or(Vec3::ZERO, |[l, r]| local(l.0) - local(r.0));
        let top = matches!(slot, "spine" | "chest")
            && chain.get(k).is_some_and(|c| matches!(*c, "neck" | "head"));
        out[t] = Some(Aim {
            target: tc,
            source: sc,
            across,
            local: local(tc),
            local_across,
            across_first: slot == "hips",
            spine_from: pair("hips").filter(|&(h, _)| top && h != t && below(h, t)),
            rise: None,
        });
    }
    out
}

impl Aim {
    /// Whether the joints it points at follow the source's offsets (per target bone,
    /// `carries`): they are then where the source's are, whatever the bone's turn.
    pub fn follows(&self, carries: &[bool]) -> bool {
        carries[self.target]
            || self
                .across
                .is_some_and(|[l, r]| carries[l.0] || carries[r.0])
    }

    /// The model rotation of a target bone that points it as the source's segments point
    /// in source model matrices `src` (source bone `s`; turned into the target's space by
    /// `turn`), from `guess` (its rotation from the source bone's own turn): onto the
    /// segment and across the body where it has an across pair, else `guess` swung onto
    /// the segment (keeping its twist). `pose` is where the target stands so far: the
    /// bone's joint (model space), the target's model matrices, its parent's model matrix
    /// and model rotation, and its own local scale. The wanted directions are taken back
    /// through the parent's scale (which need not be uniform: a breathing chest), so the
    /// bone points exactly where the source's does.
    pub fn rotation(
        &self,
        s: usize,
        src: &[Mat4],
        turn: Quat,
        pose: (Vec3, &[Mat4], (Mat4, Quat), Vec3),
        guess: Quat,
    ) -> Quat {
        let (at, tgt, (parent, parent_rot), scale) = pose;
        let pos = |b: usize| src[b].w_axis.truncate();
        let (seg, across_t) = (self.local * scale, self.local_across * scale);
        let mut want = turn * (pos(self.source) - pos(s));
        if want.length_squared() < 1e-12 || seg.length_squared() < 1e-12 {
            return guess;
        }
        // The parent's linear part without its rotation, undone.
        let unscale = |v: Vec3| parent_rot * parent.inverse().transform_vector3(v);
        if let Some((ht, hs)) = self.spine_from {
            let lean = turn * (pos(self.source) - pos(hs));
            let length = parent
                .transform_vector3(parent_rot.inverse() * (guess * seg))
                .length();
            if let Some(p) = on_ray(tgt[ht].w_axis.truncate(), lean, at, length) {
                want = p - at;
            }
        }
        if let Some((rise, up)) = self.rise {
            want = raised(want, up, rise);
        }
        let want = unscale(want);
        let across = self
            .across
            .map(|[l, r]| unscale(turn * (pos(l.1) - pos(r.1))));
        if let Some(across) =
            across.filter(|a| a.length_squared() > 1e-12 && across_t.length_squared() > 1e-12)
        {
            let q = if self.across_first {
                super::align(across_t, across, &[(seg, want)])
            } else {
                super::align(seg, want, &[(across_t, across)])
            };
            return q.normalize();
        }
        let now = guess * seg;
        (Quat::from_rotation_arc(now.normalize(), want.normalize()) * guess).normalize()
    }
}

/// The feet's aims (slots `foot_l`, `foot_r` of the source's bones, through `map`) given
/// their rise against a planted foot: the target's rest segment's rise (rest matrices and up
/// of `target`) less the source's mean rise at the keys where its foot is planted
/// (`planted`: (ankle, toe) positions per foot; the source's rest where it never is).
pub(crate) fn level_feet(
    aims: &mut [Option<Aim>],
    map: &BoneMap,
    slots_s: &[Option<&'static str>],
    planted: &[Vec<(Vec3, Vec3)>; 2],
    (rest_s, up_s): (&[Mat4], Vec3),
    (rest_t, up_t): (&[Mat4], Vec3),
) {
    let pos = |m: &[Mat4], b: usize| m[b].w_axis.truncate();
    for &(t, s) in &map.pairs {
        let foot = match slots_s.get(s).copied().flatten() {
            Some("foot_l") => 0,
            Some("foot_r") => 1,
            _ => continue,
        };
        let Some(a) = aims[t].as_mut() else { continue };
        let source_rise = if planted[foot].is_empty() {
            rise(pos(rest_s, a.source) - pos(rest_s, s), up_s)
        } else {
            let all = &planted[foot];
            all.iter()
                .map(|(ankle, toe)| rise(*toe - *ankle, up_s))
                .sum::<f32>()
                / all.len() as f32
        };
        let target_rise = rise(pos(rest_t, a.target) - pos(rest_t, t), up_t);
        if source_rise.is_finite() && target_rise.is_finite() {
            a.rise = Some((target_rise - source_rise, up_t));
        }
    }
}

/// The angle (radians) `v` rises above the plane across `up`.
fn rise(v: Vec3, up: Vec3) -> f32 {
    let across = (v - up * v.dot(up)).length();
    v.dot(up).atan2(across)
}

/// `v` raised by `angle` (radians) in its vertical plane (about the axis across it), its
/// length kept; as it is where it points straight up or down.
fn raised(v: Vec3, up: Vec3, angle: f32) -> Vec3 {
    let across = v - up * v.dot(up);
    let Some(dir) = across.try_normalize() else {
        return v;
    };
    let e = rise(v, up) + angle;
    (dir * e.cos() + up * e.sin()) * v.length()
}

/// The point on the ray from `origin` along `dir` at distance `length` from `at` (the far
/// one), or the ray's nearest point to `at` where it does not come that near.
fn on_ray(origin: Vec3, dir: Vec3, at: Vec3, length: f32) -> Option<Vec3> {
    let dir = dir.try_normalize()?;
    let o = origin - at;
    let b = o.dot(dir);
    let disc = b * b - o.length_squared() + length * length;
    Some(origin + dir * (-b + disc.max(0.0).sqrt()))
}
