//! Offline builder: additive (delta) clips, to be layered on top of other animation.
//!
//! A delta key is the clip's key relative to a reference pose: `t - t_ref`,
//! `conj(q_ref) * q`, `s / s_ref` (ozz-animation's `AdditiveAnimationBuilder`), so that
//! applying it to the reference with weight 1 ([`sinew::blend::apply_additive`]) gives the
//! clip back: `t_ref + d_t`, `q_ref * d_q`, `s_ref * d_s`.

use glam::{Quat, Vec3};

use sinew::clip::{Channel, Clip, Interpolation, Track};
use sinew::interpolate::sample_track;
use sinew::transform::Transform;

/// The pose a delta clip is measured against.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Reference {
    /// The clip's own pose at its start time (the default).
    #[default]
    Start,
    /// The clip's own pose at this time (seconds, the clip's time line; clamped to its keys).
    Time(f32),
    /// The skeleton's rest pose.
    Rest,
}

/// Builds the delta clip of `clip` against `reference` (`rest` is the skeleton's rest pose,
/// one transform per track). Every channel of the result has keys: a channel the clip does
/// not animate becomes one identity key at the clip's start, so the delta clip samples to
/// identity there whatever rest pose it is sampled with.
pub fn make_additive(clip: &Clip, rest: &[Transform], reference: Reference) -> Clip {
    let start = clip.start_time();
    let at = match reference {
        Reference::Start => Some(start),
        Reference::Time(t) => Some(t),
        Reference::Rest => None,
    };
    let tracks = clip
        .tracks
        .iter()
        .zip(rest)
        .map(|(track, r)| {
            let base = match at {
                Some(t) => sample_track(track, t, r),
                None => *r,
            };
            Track {
                translation: delta(&track.translation, start, Vec3::ZERO, |v, tangent| {
                    if tangent { v } else { v - base.translation }
                }),
                rotation: delta(&track.rotation, start, Quat::IDENTITY, |q, _| {
                    base.rotation.conjugate() * q
                }),
                scale: delta(&track.scale, start, Vec3::ONE, |s, _| s / base.scale),
            }
        })
        .collect();
    Clip {
        frame_rate: clip.frame_rate,
        morph: Vec::new(),
        name: format!("{} (additive)", clip.name),
        tracks,
    }
}

/// Maps every value of `c` (`f(value, is_tangent)`); an empty channel becomes one
/// `identity` key at `start`.
fn delta<T: Copy>(c: &Channel<T>, start: f32, identity: T, f: impl Fn(T, bool) -> T) -> Channel<T> {
    if c.is_empty() {
        return Channel::linear(vec![start], vec![identity]);
    }
    let cubic = c.interpolation == Interpolation::CubicSpline;
    Channel {
        interpolation: c.interpolation,
        times: c.times.clone(),
        values: c
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| f(*v, cubic && i % 3 != 1))
            .collect(),
    }
}

/// Builds the delta clip of the model's clip `clip` against `reference` and adds it to `rig`
/// ([`sinew::Rig::add_additive`]); returns its animation index.
pub fn add_to_rig(
    rig: &mut sinew::Rig,
    model: &sinew::Model,
    clip: usize,
    reference: Reference,
) -> Result<usize, sinew::RigError> {
    let source = model.clips.get(clip).ok_or(sinew::JobError::Index {
        what: "clip",
        index: clip,
        len: model.clips.len(),
    })?;
    rig.add_additive(&make_additive(source, &model.skeleton.rest, reference))
}
