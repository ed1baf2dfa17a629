//! Retargeting (an offline builder): a source model's clip put onto a target model's
//! skeleton, through a bone map, so that every mapped bone segment points the same way in
//! model space as the source's at every key time, whatever the two rest poses are.
//!
//! For a target bone `b` mapped to source bone `s`, with model-space rest rotations `Rs₀`,
//! `Rt₀` and the source's model-space rotation `Rs(t)`:
//! `Rt(t) = T · Rs(t) · Rs₀⁻¹ · T⁻¹ · A · Rt₀`. `T` turns the source's character frame
//! (its up axis and facing, [`character_frame`]) onto the target's, so that Y-up and Z-up files, and
//! M3D characters facing −Z and glTF ones facing +Z, meet. `A` takes the target's rest
//! segment (toward its first mapped child) onto the source's, turned by `T`, then twists
//! about it to best fit the segments toward its other mapped children. That turn is then
//! corrected at each key so that each bone's segment points as the source's joints do
//! (`retarget/aim.rs`), and the feet are levelled and pinned through the source's contacts
//! (`contact.rs`, `lock.rs`). Local rotations follow from the parents'
//! (`Rt_parent(t)⁻¹ · Rt(t)`); unmapped target bones keep their rest pose (or follow the
//! body joint they sit on, `follow.rs`); extra source bones are ignored. The root (the
//! source's hips) moves across the floor as the source's moved from its rest position,
//! turned by `T` and scaled (by default by the ratio of the two leg lengths), and its
//! height puts the target's lowest foot as high above its floor as the source's above
//! theirs (`ground.rs`); the other bones keep the target's own offsets (its bone lengths),
//! and animated scales carry over as ratios to the rest scale. Column vectors, right-handed
//! numbers in both models (an M3D file's numbers are; see `sinew_formats::convert`).

use glam::{Mat4, Quat, Vec3};
use thiserror::Error;

use sinew::clip::{Clip, Track};
use sinew::interpolate::sample_track;
use sinew::model::Model;
use sinew::pose::local_to_model;

mod aim;
mod contact;
mod follow;
mod frame;
mod ground;
mod lock;
mod map;

pub use contact::Contact;
pub use frame::{character_frame, facing};
pub use lock::Slide;
pub use map::BoneMap;

use aim::Aim;
use frame::{Landmarks, frame, hip_height};
use ground::Ground;

/// What retargeting could not do.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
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
    /// A skeleton is not recognised as a humanoid.
    #[error("the {side} is {reason}")]
    NotHumanoid {
        /// `source` or `target`.
        side: &'static str,
        /// What was looked for and not found.
        reason: String,
    },
    /// A skeleton lacks humanoid bones retargeting needs.
    #[error("the {side} has no {}", slots.join(", "))]
    Missing {
        /// `source` or `target`.
        side: &'static str,
        /// The slots not found (of [`crate::humanoid::REQUIRED`]).
        slots: Vec<String>,
    },
}

/// How the root's motion is scaled onto the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootScale {
    /// Scale of the displacement across the floor (across the target's up axis).
    pub horizontal: f32,
    /// Scale of the height above the floor (along the target's up axis).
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
fn model_rotations(parents: &[Option<usize>], locals: &[sinew::Transform], out: &mut [Quat]) {
    for (b, l) in locals.iter().enumerate() {
        let p = parents[b].map_or(Quat::IDENTITY, |p| out[p]);
        out[b] = (p * l.rotation).normalize();
    }
}

/// The length of `m`'s legs in the pose of model matrices `mats`: thigh plus shin (hip
/// socket to knee to ankle), the mean of both legs, by the bones' humanoid slots; `None`
/// without a whole leg. It does not depend on the pose (a CMU rest pose splays the legs).
fn leg_length(mats: &[Mat4], slots: &[Option<&'static str>]) -> Option<f32> {
    let find = |s: &str| slots.iter().position(|x| *x == Some(s));
    let pos = |b: usize| mats[b].w_axis.truncate();
    let legs: Vec<f32> = [
        ["upper_leg_l", "lower_leg_l", "foot_l"],
        ["upper_leg_r", "lower_leg_r", "foot_r"],
    ]
    .iter()
    .filter_map(|[a, b, c]| {
        let (a, b, c) = (find(a)?, find(b)?, find(c)?);
        Some(pos(a).distance(pos(b)) + pos(b).distance(pos(c)))
    })
    .collect();
    let mean = legs.iter().sum::<f32>() / legs.len().max(1) as f32;
    (!legs.is_empty() && mean > 1e-6 && mean.is_finite()).then_some(mean)
}

/// The ratio of the target's size to the source's: of their leg lengths (thigh plus shin)
/// where both have whole legs, else of their hip heights, each along its own up axis (1
/// where either is unknown).
pub fn hip_ratio(source: &Model, target: &Model, map: &BoneMap) -> f32 {
    let (rest_s, rest_t) = (rest_model(source), rest_model(target));
    let slots_s = map::canonical_joints(source);
    // The target's legs as the map pairs them with the source's, else its own.
    let mut slots_t = vec![None; target.skeleton.len()];
    for &(t, s) in &map.pairs {
        slots_t[t] = slots_s[s];
    }
    let slots_t = if leg_length(&rest_t, &slots_t).is_some() {
        slots_t
    } else {
        map::canonical_joints(target)
    };
    if let (Some(ls), Some(lt)) = (leg_length(&rest_s, &slots_s), leg_length(&rest_t, &slots_t)) {
        return lt / ls;
    }
    hip_height_ratio(source, target, map)
}

/// The ratio of the target's hip height to the source's, each along its own up axis (1
/// where either is unknown).
fn hip_height_ratio(source: &Model, target: &Model, map: &BoneMap) -> f32 {
    let Some((t, s)) = root_pair(source, None, target, map) else {
        return 1.0;
    };
    let (rest_s, rest_t) = (rest_model(source), rest_model(target));
    let (lm_s, lm_t) = (
        Landmarks::named(source),
        Landmarks::mapped(source, target, map),
    );
    let hs = hip_height(&rest_s, s, &lm_s, frame::up(&rest_s, &lm_s));
    let ht = hip_height(&rest_t, t, &lm_t, frame::up(&rest_t, &lm_t));
    match (hs, ht) {
        (Some(hs), Some(ht)) => ht / hs,
        _ => 1.0,
    }
}

/// The source's foot contacts in `clip` at its key times (see [`contact`]), and per foot
/// (left, right) the source's (ankle, toe) positions at the keys of its contacts: how the
/// source's foot stands when it is planted.
fn source_feet(
    source: &Model,
    clip: &Clip,
    slots_s: &[Option<&'static str>],
    up_s: Vec3,
) -> (Vec<Contact>, [Vec<(Vec3, Vec3)>; 2]) {
    let find = |slot: &str| slots_s.iter().position(|s| *s == Some(slot));
    let feet = [("foot_l", "toe_l"), ("foot_r", "toe_r")].map(|(a, t)| (find(a), find(t)));
    let mut planted = [Vec::new(), Vec::new()];
    let rest = rest_model(source);
    let Some(leg) = leg_length(&rest, slots_s) else {
        return (Vec::new(), planted);
    };
    let times = clip.key_times(None);
    let times = if times.is_empty() { vec![0.0] } else { times };
    let sk = &source.skeleton;
    let mut locals = sk.rest.clone();
    let mut mats = vec![Mat4::IDENTITY; sk.len()];
    let mut ankles: [Vec<Vec3>; 2] = [Vec::new(), Vec::new()];
    let mut toes: [Vec<Vec3>; 2] = [Vec::new(), Vec::new()];
    for &t in &times {
        for (b, l) in locals.iter_mut().enumerate() {
            *l = sample_track(&clip.tracks[b], t, &sk.rest[b]);
        }
        let _ = local_to_model(&sk.parents, &locals, Mat4::IDENTITY, &mut mats);
        for (k, (a, toe)) in feet.iter().enumerate() {
            if let Some(a) = a {
                ankles[k].push(mats[*a].w_axis.truncate());
            }
            if let Some(toe) = toe {
                toes[k].push(mats[*toe].w_axis.truncate());
            }
        }
    }
    let contacts = contact::find(&times, &ankles, up_s, leg);
    // A foot without a toe stands on its ankle.
    for c in &contacts {
        let (ankles, toes) = (&ankles[c.foot], &toes[c.foot]);
        for (k, &ankle) in ankles.iter().enumerate().take(c.last + 1).skip(c.first) {
            planted[c.foot].push((ankle, toes.get(k).copied().unwrap_or(ankle)));
        }
    }
    (contacts, planted)
}

/// The height (along `up`) of the source's planted feet: the median over the keys of its
/// contacts of the lower of the planted foot's ankle and toe; `None` without contacts.
fn planted_level(planted: &[Vec<(Vec3, Vec3)>; 2], up: Vec3) -> Option<f32> {
    let mut h: Vec<f32> = (planted.iter().flatten())
        .map(|(a, t)| a.dot(up).min(t.dot(up)))
        .filter(|h| h.is_finite())
        .collect();
    if h.is_empty() {
        return None;
    }
    h.sort_by(f32::total_cmp);
    Some(h[h.len() / 2])
}

/// The target's legs (left, right) through `map`, by the slots of the source's bones, with
/// the up axis in each ankle's rest frame (model matrices `rest_t`, up `up`).
fn legs_of(
    map: &BoneMap,
    slots_s: &[Option<&'static str>],
    rest_t: &[Mat4],
    up: Vec3,
) -> [Option<lock::Leg>; 2] {
    let find = |slot: &str| {
        (map.pairs.iter())
            .find(|(_, s)| slots_s.get(*s).copied().flatten() == Some(slot))
            .map(|p| p.0)
    };
    [
        ["upper_leg_l", "lower_leg_l", "foot_l"],
        ["upper_leg_r", "lower_leg_r", "foot_r"],
    ]
    .map(|[h, k, a]| {
        let ankle = find(a)?;
        let (_, turn, _) = rest_t[ankle].to_scale_rotation_translation();
        Some(lock::Leg {
            hip: find(h)?,
            knee: find(k)?,
            ankle,
            rest_up: turn.inverse() * up,
        })
    })
}

/// Whether source bone `s`'s translation keys in `clip` leave its rest translation (by more
/// than `tolerance`): such a bone's offset moves, and the target's follows it.
fn translation_moves(source: &Model, clip: &Clip, s: usize, tolerance: f32) -> bool {
    let rest = source.skeleton.rest[s].translation;
    clip.tracks[s]
        .translation
        .values
        .iter()
        .any(|v| (*v - rest).length() > tolerance)
}

/// The pair that carries the motion's root translation: the source's hips (by their
/// humanoid name) where mapped; else the shallowest target bone whose source translation
/// moves in `clip`; else the shallowest mapped target bone.
fn root_pair(
    source: &Model,
    clip: Option<&Clip>,
    target: &Model,
    map: &BoneMap,
) -> Option<(usize, usize)> {
    let canon = map::canonical_joints(source);
    if let Some(p) = map.pairs.iter().find(|(_, s)| canon[*s] == Some("hips")) {
        return Some(*p);
    }
    let depth = |mut b: usize| {
        let mut d = 0;
        while let Some(p) = target.skeleton.parents[b] {
            b = p;
            d += 1;
        }
        d
    };
    let shallowest = |it: &mut dyn Iterator<Item = &(usize, usize)>| {
        it.min_by_key(|p| (depth(p.0), p.0)).copied()
    };
    let size = source_size(source);
    clip.and_then(|c| {
        shallowest(
            &mut map
                .pairs
                .iter()
                .filter(|(_, s)| translation_moves(source, c, *s, 1e-4 * size)),
        )
    })
    .or_else(|| shallowest(&mut map.pairs.iter()))
}

/// The largest extent of `m`'s rest joints (1 for a single point).
fn source_size(m: &Model) -> f32 {
    let rest = rest_model(m);
    let (lo, hi) = rest.iter().map(|x| x.w_axis.truncate()).fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(a, b), p| (a.min(p), b.max(p)),
    );
    let e = (hi - lo).max_element();
    if e.is_finite() && e > 1e-6 { e } else { 1.0 }
}

/// `m` with its rest pose replaced by clip `clip`'s pose at `time`: the reference pose for
/// retargeting from files whose rest pose is not a pose (see
/// [`crate::humanoid::rest_is_degenerate`]) or that carry a T-pose frame.
pub fn rest_at(m: &Model, clip: usize, time: f32) -> Result<Model, RetargetError> {
    let c = m.clips.get(clip).ok_or(RetargetError::NoClip(clip))?;
    let mut out = m.clone();
    for (b, rest) in out.skeleton.rest.iter_mut().enumerate() {
        if let Some(track) = c.tracks.get(b) {
            *rest = sample_track(track, time, rest);
        }
    }
    Ok(out)
}

/// How to retarget. The default scales the root's motion by the leg-length ratio
/// ([`hip_ratio`]) and pins the feet during the source's contacts where the two skeletons
/// differ.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Options {
    /// The scale of the root's motion (default: both parts by [`hip_ratio`]).
    pub root: Option<RootScale>,
    /// No root motion across the floor (the root's height still follows the feet).
    pub in_place: bool,
    /// Pin each foot during the source's contacts ([`Contact`]); `None`: unless the target's
    /// skeleton is the source's.
    pub foot_lock: Option<bool>,
}

/// A retargeted clip and what was found on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Retargeted {
    /// The clip, keying every target bone at every key time of the source's clip.
    pub clip: Clip,
    /// The source's foot contacts.
    pub contacts: Vec<Contact>,
    /// Per contact, how far the target's foot slides before and after pinning (empty where
    /// the feet were not pinned).
    pub slides: Vec<Slide>,
    /// Whether the feet were pinned.
    pub foot_lock: bool,
    /// The root motion's scale used.
    pub root: RootScale,
}

/// Clip `clip` of `source` retargeted onto `target` through `map`, with the root motion
/// scaled by `root` (default: both by [`hip_ratio`]) and the feet left as the bones put
/// them ([`retarget_with`] pins them). The clip keys every target bone (translation,
/// rotation and scale) at every key time of the source clip.
pub fn retarget(
    source: &Model,
    target: &Model,
    clip: usize,
    map: &BoneMap,
    root: Option<RootScale>,
) -> Result<Clip, RetargetError> {
    let options = Options {
        root,
        in_place: false,
        foot_lock: Some(false),
    };
    Ok(retarget_with(source, target, clip, map, &options)?.clip)
}

/// Clip `clip` of `source` retargeted onto `target` through `map` as `options` say, with
/// the source's foot contacts and how the feet were pinned.
pub fn retarget_with(
    source: &Model,
    target: &Model,
    clip: usize,
    map: &BoneMap,
    options: &Options,
) -> Result<Retargeted, RetargetError> {
    let src_clip = source.clips.get(clip).ok_or(RetargetError::NoClip(clip))?;
    if map.pairs.is_empty() {
        return Err(RetargetError::Empty);
    }
    let plan = Plan::new(source, target, src_clip, map, options);
    let times = src_clip.key_times(None);
    let times = if times.is_empty() { vec![0.0] } else { times };
    let mut bufs = Buffers::new(source, target);
    let poses: Vec<Vec<sinew::Transform>> =
        times.iter().map(|&t| plan.pose_at(t, &mut bufs)).collect();
    let mut poses = poses;
    let contacts = plan.contacts.clone();
    let foot_lock = plan.foot_lock;
    let slides = if foot_lock && plan.legs_t.iter().any(Option::is_some) {
        let legs = (&plan.legs_t, &target.skeleton.parents[..], plan.up_t);
        lock::pin_feet(&mut poses, &times, &contacts, legs, &plan.followers)
    } else {
        Vec::new()
    };
    // Every bone keyed at every time with all three channels (mapped or at rest), so that
    // the clip suits every format (M3D keys every bone together).
    let mut tracks: Vec<Track> = vec![Track::default(); target.skeleton.len()];
    for (&time, locals) in times.iter().zip(&poses) {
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
    Ok(Retargeted {
        clip: Clip {
            frame_rate: src_clip.frame_rate,
            name: src_clip.name.clone(),
            tracks,
            morph: Vec::new(),
        },
        contacts,
        foot_lock: foot_lock && plan.legs_t.iter().any(Option::is_some),
        slides,
        root: plan.root,
    })
}

/// Whether `a` and `b` have one skeleton: the same bones (names and parents) with the same
/// rest offsets.
fn same_skeleton(a: &Model, b: &Model) -> bool {
    let (sa, sb) = (&a.skeleton, &b.skeleton);
    let tolerance = 1e-4 * source_size(a);
    sa.len() == sb.len()
        && sa.parents == sb.parents
        && sa.names == sb.names
        && (sa.rest.iter().zip(&sb.rest))
            .all(|(x, y)| (x.translation - y.translation).length() <= tolerance)
}

/// What retargeting one clip computes once, before posing the target at each key time.
struct Plan<'a> {
    source: &'a Model,
    target: &'a Model,
    clip: &'a Clip,
    map: &'a BoneMap,
    /// The hip ratio (see [`hip_ratio`]).
    ratio: f32,
    root: RootScale,
    /// Model-space rest matrices of the source's and the target's bones.
    rest_s: Vec<Mat4>,
    rest_t: Vec<Mat4>,
    /// The source's character frame onto the target's rest frame (`T`).
    turn: Quat,
    /// The target's rest frame onto its frame playing its own first clip (`G`).
    play: Quat,
    /// The target's up axis as it plays.
    up_t: Vec3,
    /// Per mapped target bone: `A · Rt₀` (the aligned rest).
    aligned: Vec<Quat>,
    /// Per mapped target bone: its source bone's `Rs₀⁻¹`.
    src_rest_inv: Vec<Quat>,
    /// The (target, source) pair that carries the root translation.
    root_pair: Option<(usize, usize)>,
    /// The source's up axis (model space, its reference pose).
    up_s: Vec3,
    /// The floors the root's height is measured from (none where a side has no feet).
    ground: Option<Ground>,
    /// Per target bone: whether it follows its source's moving offset from its parent.
    carries: Vec<bool>,
    /// Per target bone: where it points (see [`aim`]).
    aims: Vec<Option<Aim>>,
    /// The target's bones outside the body that follow a body joint (see [`follow`]).
    followers: Vec<follow::Follower>,
    /// The source's foot contacts at the clip's key times.
    contacts: Vec<Contact>,
    /// Whether the feet are pinned (and levelled) through them.
    foot_lock: bool,
    /// The target's legs, left and right.
    legs_t: [Option<lock::Leg>; 2],
}

impl<'a> Plan<'a> {
    /// The frames, the rest alignment and the root of `clip` of `source` onto `target`.
    fn new(
        source: &'a Model,
        target: &'a Model,
        clip: &'a Clip,
        map: &'a BoneMap,
        options: &Options,
    ) -> Self {
        let ratio = hip_ratio(source, target, map);
        let mut root = options.root.unwrap_or(RootScale {
            horizontal: ratio,
            vertical: ratio,
        });
        if options.in_place {
            root.horizontal = 0.0;
        }
        let slots_s = map::canonical_joints(source);
        let (rest_s, rest_t) = (rest_model(source), rest_model(target));
        // Motion is turned from the source's character frame to the target's rest frame (T),
        // then to the target's frame when it plays its own first clip (G: a bind pose may face
        // away from the model's animations, as the book's soldier's does). The target's legs,
        // feet and arms are found through the map.
        let (lm_s, lm_t) = (
            Landmarks::named(source),
            Landmarks::mapped(source, target, map),
        );
        let frame_t = frame(target, &rest_t, &lm_t);
        let turn = (frame_t * frame(source, &rest_s, &lm_s).inverse()).normalize();
        // Relative to how the source's own clip faces against its rest pose: motion that
        // already faces away from its rest (a model's clip through BVH) is not turned twice.
        let frame_s = frame(source, &rest_s, &lm_s);
        let play = (play_turn(target, target.clips.first(), frame_t, &lm_t)
            * play_turn(source, Some(clip), frame_s, &lm_s).inverse())
        .normalize();
        let up_t = (play * frame_t) * Vec3::Y;
        let mut aims = aim::aims(
            &target.skeleton.parents,
            map,
            &slots_s,
            &rest_s,
            &rest_t,
            (source_size(source), source_size(target)),
        );
        let up_s = frame_s * Vec3::Y;
        let (contacts, planted) = source_feet(source, clip, &slots_s, up_s);
        aim::level_feet(
            &mut aims,
            map,
            &slots_s,
            &planted,
            (&rest_s, up_s),
            (&rest_t, frame_t * Vec3::Y),
        );
        let (aligned, src_rest_inv) =
            rest_alignment(source, target, map, (&rest_s, &rest_t), turn, &aims);

        let carries = carried_offsets(source, clip, target, map);
        let followers = follow::followers(target, map, &rest_t, source_size(target));
        let root_pair = root_pair(source, Some(clip), target, map);
        let mut ground = Ground::find(
            source,
            clip,
            &rest_s,
            up_s,
            source_size(source),
            target,
            &rest_t,
            frame_t * Vec3::Y,
            map,
        );
        // Where the clip does not stand on the rest pose's floor, the source's floor is where
        // its feet are planted: the lowest they go need not be (a toe dipping, a step down).
        if let (Some(g), Some(level)) = (ground.as_mut(), planted_level(&planted, up_s))
            && !g.at_rest
        {
            g.source = level;
        }
        // Onto its own skeleton, both floors are where its feet are at rest.
        if let Some(g) = ground.as_mut().filter(|_| same_skeleton(source, target)) {
            g.source = g.rest;
        }

        Self {
            source,
            target,
            clip,
            map,
            ratio,
            root,
            turn,
            play,
            up_t,
            aligned,
            src_rest_inv,
            root_pair,
            up_s,
            ground,
            aims: aims
                .into_iter()
                .map(|a| a.filter(|a| !a.follows(&carries)))
                .collect(),
            carries,
            followers,
            contacts,
            foot_lock: options
                .foot_lock
                .unwrap_or_else(|| !same_skeleton(source, target)),
            legs_t: legs_of(map, &slots_s, &rest_t, frame_t * Vec3::Y),
            rest_s,
            rest_t,
        }
    }

    /// The target's local pose at `time`: the source sampled, then the target bones in
    /// order (parents first), their model rotations, then their locals.
    fn pose_at(&self, time: f32, bufs: &mut Buffers) -> Vec<sinew::Transform> {
        let (sk_s, sk_t) = (&self.source.skeleton, &self.target.skeleton);
        for (b, l) in bufs.src_local.iter_mut().enumerate() {
            *l = sample_track(&self.clip.tracks[b], time, &sk_s.rest[b]);
        }
        let _ = local_to_model(
            &sk_s.parents,
            &bufs.src_local,
            Mat4::IDENTITY,
            &mut bufs.src_model,
        );
        model_rotations(&sk_s.parents, &bufs.src_local, &mut bufs.src_rot);
        let mut locals = sk_t.rest.clone();
        for (b, local) in locals.iter_mut().enumerate() {
            let parent_rot = sk_t.parents[b].map_or(Quat::IDENTITY, |p| bufs.tgt_model_rot[p]);
            if let Some(s) = self.map.source_of(b) {
                self.mapped_local(b, s, parent_rot, bufs, local);
                self.level_foot(b, time, parent_rot, local);
            }
            bufs.tgt_model_rot[b] = (parent_rot * local.rotation).normalize();
            let parent = sk_t.parents[b].map_or(Mat4::IDENTITY, |p| bufs.tgt_model[p]);
            bufs.tgt_model[b] = parent * local.to_mat4();
        }
        // The root raised or lowered so that the feet stand as the source's do.
        if let (Some(g), Some((root, _))) = (&self.ground, self.root_pair) {
            let lift = g.lift(
                &bufs.src_model,
                self.up_s,
                &bufs.tgt_model,
                self.up_t,
                self.root.vertical,
            );
            let parent = sk_t.parents[root].map_or(Mat4::IDENTITY, |p| bufs.tgt_model[p]);
            locals[root].translation += parent.inverse().transform_vector3(self.up_t * lift);
        }
        if !self.followers.is_empty() {
            let _ = local_to_model(&sk_t.parents, &locals, Mat4::IDENTITY, &mut bufs.tgt_model);
            follow::place(
                &self.followers,
                &sk_t.parents,
                &mut locals,
                &mut bufs.tgt_model,
            );
        }
        locals
    }

    /// The local of target bone `b`, mapped to source bone `s`, under a parent whose model
    /// rotation is `parent_rot`: its rotation, its scale where the source's is animated,
    /// and the translation of the root or of a bone that carries its source's offset.
    fn mapped_local(
        &self,
        b: usize,
        s: usize,
        parent_rot: Quat,
        bufs: &Buffers,
        local: &mut sinew::Transform,
    ) {
        let (sk_s, sk_t) = (&self.source.skeleton, &self.target.skeleton);
        let (play, turn) = (self.play, self.turn);
        let animated = self.carries[b];
        if !self.clip.tracks[s].scale.is_empty() {
            local.scale = sk_t.rest[b].scale * bufs.src_local[s].scale / sk_s.rest[s].scale;
        }
        let src_model = &bufs.src_model;
        if Some((b, s)) == self.root_pair {
            let want = self.root_position(b, src_model[s].w_axis.truncate());
            let parent = sk_t.parents[b].map_or(Mat4::IDENTITY, |p| bufs.tgt_model[p]);
            local.translation = parent.inverse().transform_point3(want);
        } else if animated
            && let (Some(pt), Some(ps)) = (
                sk_t.parents[b],
                sk_t.parents[b].and_then(|p| self.map.source_of(p)),
            )
        {
            let v = src_model[s].w_axis.truncate() - src_model[ps].w_axis.truncate();
            let want = play * turn * v * self.ratio;
            local.translation = bufs.tgt_model[pt].inverse().transform_vector3(want);
        }
        // The rotation last: where the bone's joint is placed is what its aim starts from.
        let d = turn * bufs.src_rot[s] * self.src_rest_inv[b] * turn.inverse();
        let mut model_rot = (play * d * self.aligned[b]).normalize();
        if let Some(a) = &self.aims[b] {
            let parent = sk_t.parents[b].map_or(Mat4::IDENTITY, |p| bufs.tgt_model[p]);
            let at = parent.transform_point3(local.translation);
            let pose = (at, &bufs.tgt_model[..], (parent, parent_rot), local.scale);
            model_rot = a.rotation(s, src_model, play * turn, pose, model_rot);
        }
        local.rotation = (parent_rot.inverse() * model_rot).normalize();
    }
}

impl Plan<'_> {
    /// Target bone `b` (local `local` under a parent of model rotation `parent_rot`), where
    /// it is an ankle the feet are pinned at and its source foot is planted at `time`:
    /// turned level as at its rest, keeping its heading, blending in and out with the
    /// contact. A foot standing flat in the source then stands flat in the target whatever
    /// the two feet's shapes and rest poses (CMU's rest pose points its feet 10° down, and
    /// its feet turn 10–20° between one step and the next).
    fn level_foot(&self, b: usize, time: f32, parent_rot: Quat, local: &mut sinew::Transform) {
        if !self.foot_lock {
            return;
        }
        for (foot, leg) in self.legs_t.iter().enumerate() {
            let Some(leg) = leg.filter(|l| l.ankle == b) else {
                continue;
            };
            let Some((w, _)) = contact::weight_at(&self.contacts, foot, time) else {
                continue;
            };
            let q = (parent_rot * local.rotation).normalize();
            let level = Quat::from_rotation_arc((q * leg.rest_up).normalize(), self.up_t) * q;
            local.rotation = (parent_rot.inverse() * q.slerp(level, w)).normalize();
        }
    }

    /// Where target root `b` goes when the source root is at `src` (model space): moved
    /// horizontally as the source's moved from its rest position, and as high above the
    /// target's floor as the source's is above its own, each scaled ([`RootScale`]). Without
    /// feet on both sides, moved as the source's moved from its rest position.
    fn root_position(&self, b: usize, src: Vec3) -> Vec3 {
        let (play, turn, up_t) = (self.play, self.turn, self.up_t);
        let rest = self.rest_t[b].w_axis.truncate();
        let Some(g) = &self.ground else {
            let disp = play
                * turn
                * (src
                    - self.rest_s[self.root_pair.map_or(0, |p| p.1)]
                        .w_axis
                        .truncate());
            let v = disp.dot(up_t);
            return rest + (disp - up_t * v) * self.root.horizontal + up_t * v * self.root.vertical;
        };
        let rest_s = self.rest_s[self.root_pair.map_or(0, |p| p.1)]
            .w_axis
            .truncate();
        let moved = src - rest_s;
        let across = moved - self.up_s * moved.dot(self.up_s);
        let height = src.dot(self.up_s) - g.source;
        let horizontal = rest - up_t * rest.dot(up_t);
        horizontal
            + play * turn * across * self.root.horizontal
            + up_t * (g.target + height * self.root.vertical)
    }
}

/// The working poses of one key time, kept between times.
struct Buffers {
    /// The source's locals, model matrices and model rotations.
    src_local: Vec<sinew::Transform>,
    src_model: Vec<Mat4>,
    src_rot: Vec<Quat>,
    /// The target's model rotations and matrices so far.
    tgt_model_rot: Vec<Quat>,
    tgt_model: Vec<Mat4>,
}

impl Buffers {
    /// Buffers for `source`'s and `target`'s skeletons.
    fn new(source: &Model, target: &Model) -> Self {
        let (sk_s, sk_t) = (&source.skeleton, &target.skeleton);
        Self {
            src_local: sk_s.rest.clone(),
            src_model: vec![Mat4::IDENTITY; sk_s.len()],
            src_rot: vec![Quat::IDENTITY; sk_s.len()],
            tgt_model_rot: vec![Quat::IDENTITY; sk_t.len()],
            tgt_model: vec![Mat4::IDENTITY; sk_t.len()],
        }
    }
}

/// The turn from `target`'s rest frame `frame_t` to its frame at the start of `clip`
/// (identity without one). `G` is the target's first clip's turn after the inverse of the
/// source clip's own.
fn play_turn(target: &Model, clip: Option<&Clip>, frame_t: Quat, lm_t: &Landmarks) -> Quat {
    let sk_t = &target.skeleton;
    match clip {
        Some(c) => {
            let mut locals = sk_t.rest.clone();
            for (b, l) in locals.iter_mut().enumerate() {
                *l = sample_track(&c.tracks[b], c.start_time(), &sk_t.rest[b]);
            }
            let mut m = vec![Mat4::IDENTITY; sk_t.len()];
            let _ = local_to_model(&sk_t.parents, &locals, Mat4::IDENTITY, &mut m);
            (frame(target, &m, lm_t) * frame_t.inverse()).normalize()
        }
        None => Quat::IDENTITY,
    }
}

/// Per mapped target bone: `A · Rt₀` (its rest segments aligned onto the source's, turned
/// by `turn`, the segment it aims along exactly) and its source bone's `Rs₀⁻¹`; identity
/// for the other bones.
fn rest_alignment(
    source: &Model,
    target: &Model,
    map: &BoneMap,
    (rest_s, rest_t): (&[Mat4], &[Mat4]),
    turn: Quat,
    aims: &[Option<Aim>],
) -> (Vec<Quat>, Vec<Quat>) {
    let (sk_s, sk_t) = (&source.skeleton, &target.skeleton);
    let mut rest_rot_s = vec![Quat::IDENTITY; sk_s.len()];
    let mut rest_rot_t = vec![Quat::IDENTITY; sk_t.len()];
    model_rotations(&sk_s.parents, &sk_s.rest, &mut rest_rot_s);
    model_rotations(&sk_t.parents, &sk_t.rest, &mut rest_rot_t);
    let seg = |m: &[Mat4], a: usize, b: usize| m[b].w_axis.truncate() - m[a].w_axis.truncate();
    let mut aligned = vec![Quat::IDENTITY; sk_t.len()];
    let mut own: Vec<Option<Quat>> = vec![None; sk_t.len()];
    let mut src_rest_inv = vec![Quat::IDENTITY; sk_t.len()];
    for &(t, s) in &map.pairs {
        let mut children = mapped_children(&sk_t.parents, map, t);
        if let Some(a) = &aims[t] {
            children.retain(|c| c.0 != a.target);
            children.insert(0, (a.target, a.source));
        }
        let dirs: Vec<(Vec3, Vec3)> = children
            .iter()
            .map(|&(ct, cs)| (seg(rest_t, t, ct), turn * seg(rest_s, s, cs)))
            .filter(|(dt, ds)| dt.length_squared() > 1e-12 && ds.length_squared() > 1e-12)
            .collect();
        own[t] = dirs
            .split_first()
            .map(|(&(dt, ds), rest)| align(dt, ds, rest));
        src_rest_inv[t] = rest_rot_s[s].inverse();
    }
    // A bone with no mapped child to point at (a head, a hand) turns as the nearest mapped
    // bone above it was turned: it keeps its rest pose against its parent, whatever the
    // source's rest pose does there (CMU's rest pose does not hold the head upright).
    for &(t, _) in &map.pairs {
        let mut a = own[t];
        let mut p = sk_t.parents[t];
        while a.is_none()
            && let Some(q) = p
        {
            a = own[q];
            p = sk_t.parents[q];
        }
        aligned[t] = (a.unwrap_or(Quat::IDENTITY) * rest_rot_t[t]).normalize();
    }
    (aligned, src_rest_inv)
}

/// The mapped children of target bone `t` (through unmapped bones between), for its
/// segment directions; the first (smallest index) is aligned exactly.
fn mapped_children(parents: &[Option<usize>], map: &BoneMap, t: usize) -> Vec<(usize, usize)> {
    let mut c: Vec<(usize, usize)> = map
        .pairs
        .iter()
        .filter(|(c, _)| {
            let mut p = parents[*c];
            while let Some(q) = p {
                if q == t {
                    return true;
                }
                if map.source_of(q).is_some() {
                    return false;
                }
                p = parents[q];
            }
            false
        })
        .copied()
        .collect();
    c.sort_unstable();
    c
}

/// Per target bone: whether it follows its source's offset from its parent. The root moves
/// by its displacement. Other bones keep the target's own offsets (its bone lengths), except
/// where the source's offset moves in the clip (keys that leave its rest translation, as M3D
/// clips whose bind pose is not their rest do): there the target joint follows the source's
/// model-space offset from its parent, scaled by the hip ratio.
fn carried_offsets(source: &Model, clip: &Clip, target: &Model, map: &BoneMap) -> Vec<bool> {
    let sk_t = &target.skeleton;
    let size = source_size(source);
    (0..sk_t.len())
        .map(|b| {
            let (Some(s), Some(p)) = (map.source_of(b), sk_t.parents[b]) else {
                return false;
            };
            map.source_of(p).is_some() && translation_moves(source, clip, s, 1e-4 * size)
        })
        .collect()
}

/// The rotation taking direction `dt` onto `ds` (the shortest arc), then twisting about `ds`
/// so that the other pairs' first directions best fit their second (the weighted mean angle
/// about `ds`, as seen across it).
/// The identity where either direction is zero.
fn align(dt: Vec3, ds: Vec3, others: &[(Vec3, Vec3)]) -> Quat {
    let (Some(dt), Some(n)) = (dt.try_normalize(), ds.try_normalize()) else {
        return Quat::IDENTITY;
    };
    let arc = Quat::from_rotation_arc(dt, n);
    let (mut sin, mut cos) = (0.0, 0.0);
    for &(t, s) in others {
        let t = arc * t;
        let (t, s) = (t - n * t.dot(n), s - n * s.dot(n));
        sin += n.dot(t.cross(s));
        cos += t.dot(s);
    }
    if sin.abs() + cos.abs() < 1e-12 {
        return arc;
    }
    (Quat::from_axis_angle(n, f32::atan2(sin, cos)) * arc).normalize()
}
