//! Bones that hang outside the body but go where a body joint goes: a rig's IK controls
//! (RobotExpressive's feet hang from its armature's root and its own clips keep them on the
//! ankles). Retargeting poses the body; such a bone would stay at rest and leave its mesh
//! behind, so it follows the joint it sits on, keeping its rest offset from it.

use glam::Mat4;

use sinew::clip::Clip;
use sinew::interpolate::sample_track;
use sinew::model::Model;
use sinew::pose::local_to_model;

use super::BoneMap;

/// A bone within this share of the target's size of a mapped joint, at rest and in most
/// of the target's own clips, sits on it.
const ON_JOINT: f32 = 0.02;
/// The share of the sampled times of the target's clips it must sit on the joint at (an
/// IK control leaves it where the clip reaches beyond the leg: RobotExpressive's Punch).
const MOSTLY: f32 = 0.8;
/// Times sampled in each of the target's clips.
const SAMPLES: usize = 16;

/// One target bone that follows a mapped joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Follower {
    /// The bone.
    pub bone: usize,
    /// The mapped target bone it sits on.
    pub joint: usize,
    /// Its rest model matrix relative to the joint's (`joint⁻¹ · bone`).
    pub offset: Mat4,
}

/// The target's bones with no mapped bone above or below them that sit on a mapped joint at rest
/// (`rest_t`) and at most sampled times of the target's clips (none where it has no clips:
/// nothing shows that they go with the body), of size `size_t`.
pub(crate) fn followers(
    target: &Model,
    map: &BoneMap,
    rest_t: &[Mat4],
    size_t: f32,
) -> Vec<Follower> {
    let sk = &target.skeleton;
    if target.clips.is_empty() {
        return Vec::new();
    }
    let mapped: Vec<bool> = (0..sk.len()).map(|b| map.source_of(b).is_some()).collect();
    // Bones above a mapped bone (Kenney's `HipsCtrl` holds its hips) move the body if moved.
    let mut holds_body = vec![false; sk.len()];
    for b in (0..sk.len()).filter(|&b| mapped[b]) {
        let mut p = sk.parents[b];
        while let Some(q) = p {
            holds_body[q] = true;
            p = sk.parents[q];
        }
    }
    let free = |b: usize| {
        let mut p = Some(b);
        while let Some(q) = p {
            if mapped[q] {
                return false;
            }
            p = sk.parents[q];
        }
        true
    };
    let pos = |m: &[Mat4], b: usize| m[b].w_axis.truncate();
    let near = ON_JOINT * size_t;
    // Per free bone: the nearest mapped joint at rest, if it sits on it.
    let candidates: Vec<(usize, usize)> = (0..sk.len())
        .filter(|&b| free(b) && !holds_body[b])
        .filter_map(|b| {
            let (j, d) = (0..sk.len())
                .filter(|&j| mapped[j])
                .map(|j| (j, pos(rest_t, j).distance(pos(rest_t, b))))
                .min_by(|x, y| x.1.total_cmp(&y.1))?;
            (d <= near).then_some((b, j))
        })
        .collect();
    let mut locals = sk.rest.clone();
    let mut mats = vec![Mat4::IDENTITY; sk.len()];
    let mut on = vec![0usize; candidates.len()];
    let mut samples = 0;
    for clip in &target.clips {
        for t in sample_times(clip) {
            for (b, l) in locals.iter_mut().enumerate() {
                *l = clip
                    .tracks
                    .get(b)
                    .map_or(sk.rest[b], |tr| sample_track(tr, t, &sk.rest[b]));
            }
            let _ = local_to_model(&sk.parents, &locals, Mat4::IDENTITY, &mut mats);
            for (n, &(b, j)) in on.iter_mut().zip(&candidates) {
                *n += usize::from(pos(&mats, b).distance(pos(&mats, j)) <= near);
            }
            samples += 1;
        }
    }
    (candidates.into_iter().zip(on))
        .filter(|(_, n)| *n as f32 >= MOSTLY * samples as f32)
        .map(|(c, _)| c)
        .map(|(bone, joint)| Follower {
            bone,
            joint,
            offset: rest_t[joint].inverse() * rest_t[bone],
        })
        .collect()
}

/// `SAMPLES` times across `clip`.
fn sample_times(clip: &Clip) -> impl Iterator<Item = f32> {
    let (t0, t1) = clip.time_range();
    (0..SAMPLES).map(move |k| t0 + (t1 - t0) * k as f32 / (SAMPLES - 1) as f32)
}

/// Sets the locals of `followers` (in `locals`, with the target's parents `parents` and
/// its model matrices `mats` of the posed body) so that each keeps its rest offset from
/// its joint; `mats` is updated for them.
pub(crate) fn place(
    followers: &[Follower],
    parents: &[Option<usize>],
    locals: &mut [sinew::Transform],
    mats: &mut [Mat4],
) {
    for f in followers {
        let want = mats[f.joint] * f.offset;
        let parent = parents[f.bone].map_or(Mat4::IDENTITY, |p| mats[p]);
        let (scale, rotation, translation) =
            (parent.inverse() * want).to_scale_rotation_translation();
        if !(scale.is_finite() && rotation.is_finite() && translation.is_finite()) {
            continue;
        }
        locals[f.bone] = sinew::Transform {
            translation,
            rotation: rotation.normalize(),
            scale,
        };
        mats[f.bone] = want;
    }
}
