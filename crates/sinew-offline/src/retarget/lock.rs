//! Feet pinned during the source's contacts: where the source's foot stands, the target's
//! ankle is held (across the floor; its height is the retargeted one) at the mean of where
//! it would be over the contact, by two-bone IK over the thigh and the shin, the foot keeping
//! its turn (posing has already levelled it: [`super::Plan`]). The pin blends in before
//! each contact and out after it, so the leg does not snap.

use glam::{Mat4, Vec3};

use sinew::Transform;
use sinew::ik::{TwoBoneIk, two_bone};
use sinew::pose::local_to_model;

use super::contact::{Contact, weight_at};
use super::follow::{self, Follower};

/// A target leg's joints: hip (the thigh's), knee and ankle, with the up axis in the
/// ankle's rest frame (the foot's level).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Leg {
    /// The thigh's joint.
    pub hip: usize,
    /// The shin's joint.
    pub knee: usize,
    /// The foot's joint.
    pub ankle: usize,
    /// The up axis in the ankle's rest frame.
    pub rest_up: Vec3,
}

/// How far a foot slid across the floor during one contact, before and after pinning
/// (target units: the largest distance from where it was at the contact's first key).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slide {
    /// As retargeted.
    pub before: f32,
    /// Pinned.
    pub after: f32,
}

/// The target's poses (`poses`, one per key time of `times`; parents `parents`, up `up`)
/// with the feet of `legs` pinned during `contacts`, then `followers` placed again; the
/// slide of each contact.
pub(crate) fn pin_feet(
    poses: &mut [Vec<Transform>],
    times: &[f32],
    contacts: &[Contact],
    (legs, parents, up): (&[Option<Leg>; 2], &[Option<usize>], Vec3),
    followers: &[Follower],
) -> Vec<Slide> {
    let flat = |v: Vec3| v - up * v.dot(up);
    let mut mats = vec![Mat4::IDENTITY; parents.len()];
    let mut ankles = |poses: &[Vec<Transform>]| -> [Vec<Vec3>; 2] {
        let mut out = [Vec::new(), Vec::new()];
        for pose in poses {
            let _ = local_to_model(parents, pose, Mat4::IDENTITY, &mut mats);
            for (foot, leg) in legs.iter().enumerate() {
                out[foot].push(leg.map_or(Vec3::ZERO, |l| mats[l.ankle].w_axis.truncate()));
            }
        }
        out
    };
    let free = ankles(poses);
    let pins: Vec<Vec3> = (contacts.iter())
        .map(|c| {
            let run = &free[c.foot][c.first..=c.last];
            run.iter().sum::<Vec3>() / run.len() as f32
        })
        .collect();
    let mut mats = vec![Mat4::IDENTITY; parents.len()];
    for (k, pose) in poses.iter_mut().enumerate() {
        let mut changed = false;
        for (foot, leg) in legs.iter().enumerate() {
            let Some(leg) = leg else { continue };
            let Some((w, c)) = weight_at(contacts, foot, times[k]) else {
                continue;
            };
            let pin = pins[c];
            if !changed {
                let _ = local_to_model(parents, pose, Mat4::IDENTITY, &mut mats);
                changed = true;
            }
            let here = mats[leg.ankle].w_axis.truncate();
            let hip = mats[leg.hip].w_axis.truncate();
            // The knee bends the way it points off the hip-to-ankle line; a straight leg
            // the way the body faces (across the hips, crossed with up).
            let knee = mats[leg.knee].w_axis.truncate() - 0.5 * (hip + here);
            let facing = match legs {
                [Some(l), Some(r)] => {
                    (mats[l.hip].w_axis.truncate() - mats[r.hip].w_axis.truncate()).cross(up)
                }
                _ => Vec3::ZERO,
            };
            let knee = if knee.length_squared() > 1e-6 * hip.distance_squared(here) {
                knee
            } else {
                facing
            };
            let target = here + flat(pin - here) * w;
            let foot_before = mats[leg.ankle];
            let job = TwoBoneIk::new(leg.hip, leg.knee, leg.ankle, target, knee);
            if two_bone(parents, &job, pose, &mut mats).is_err() {
                continue;
            }
            // The foot keeps the turn it had (levelled as it was posed): only the leg above
            // it bends.
            let parent = parents[leg.ankle].map_or(Mat4::IDENTITY, |p| mats[p]);
            let (_, rotation, _) = (parent.inverse() * foot_before).to_scale_rotation_translation();
            if rotation.is_finite() {
                pose[leg.ankle].rotation = rotation.normalize();
            }
            let _ = local_to_model(parents, pose, Mat4::IDENTITY, &mut mats);
        }
        if changed {
            follow::place(followers, parents, pose, &mut mats);
        }
    }
    let fixed = ankles(poses);
    let slide = |p: &[Vec3], c: &Contact| {
        (c.first..=c.last)
            .map(|k| flat(p[k] - p[c.first]).length())
            .fold(0.0, f32::max)
    };
    (contacts.iter())
        .map(|c| Slide {
            before: slide(&free[c.foot], c),
            after: slide(&fixed[c.foot], c),
        })
        .collect()
}
