//! Interpolating a raw clip's keys: [`lerp`], [`slerp`] (DirectXMath's rule), key segments by
//! binary search, and one channel or one bone's track at a time `t`. The runtime sampler that
//! plays whole clips with cursors is [`crate::sample`]; offline builders (additive clips,
//! compression, retargeting, exporters) read editable clips through these.
//!
//! Semantics (the book's `BoneAnimation::Interpolate`, generalised to glTF samplers):
//! before the first key the first key's value holds, after the last key the last one;
//! between keys translation and scale are lerped and rotation is slerped along the shortest
//! arc, *without* renormalising (as the book and three.js do). STEP holds the last key with
//! `time <= t`; CUBICSPLINE is glTF's Hermite spline (rotations normalised after it).

use glam::{Quat, Vec3};

use crate::clip::{Channel, Interpolation, Track};
use crate::transform::Transform;

/// `a + (b - a) * s`, componentwise (DirectXMath's `XMVectorLerp`).
#[inline]
pub fn lerp(a: Vec3, b: Vec3, s: f32) -> Vec3 {
    a + (b - a) * s
}

/// Spherical interpolation along the shorter arc, not renormalised (`XMQuaternionSlerp`).
///
/// When the quaternions are nearly parallel (`|cos| >= 1 - 1e-5`) plain weights `(1-s, s)`
/// are used, exactly as DirectXMath does.
#[inline]
pub fn slerp(a: Quat, b: Quat, s: f32) -> Quat {
    let mut cos = a.dot(b);
    let sign = if cos < 0.0 {
        cos = -cos;
        -1.0
    } else {
        1.0
    };
    let (w0, w1) = if cos < 1.0 - 1e-5 {
        let sin = (1.0 - cos * cos).sqrt();
        let omega = sin.atan2(cos);
        let inv = 1.0 / sin;
        (((1.0 - s) * omega).sin() * inv, (s * omega).sin() * inv)
    } else {
        (1.0 - s, s)
    };
    a * w0 + b * (w1 * sign)
}

/// Where `t` falls among strictly increasing key times.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// At or before the first key (also the only key of a one-key channel).
    First,
    /// At or after the last key.
    Last,
    /// Between key `i` and key `i + 1`, at fraction `s` in `[0, 1)`.
    Between(usize, f32),
}

/// Finds the key segment of `t` by binary search (`times` must be non-empty). A NaN `t`
/// holds the first key; infinities hold the first or last key.
#[inline]
pub fn find_segment(times: &[f32], t: f32) -> Segment {
    let n = times.len();
    // NaN would otherwise fall through every comparison into the search.
    if n <= 1 || t.is_nan() || t <= times[0] {
        return Segment::First;
    }
    if t >= times[n - 1] {
        return Segment::Last;
    }
    // First index with times[i] > t, minus one: times[i] <= t < times[i + 1].
    let i = times.partition_point(|&k| k <= t) - 1;
    let s = (t - times[i]) / (times[i + 1] - times[i]);
    Segment::Between(i, s)
}

/// A value type keys can hold: translation/scale (`Vec3`) or rotation (`Quat`).
pub trait KeyValue: Copy {
    /// Linear interpolation (lerp for vectors, shortest-arc slerp for rotations).
    fn interpolate(a: Self, b: Self, s: f32) -> Self;
    /// `v[0] * w[0] + v[1] * w[1] + v[2] * w[2] + v[3] * w[3]`, componentwise (for splines).
    fn combine(v: [Self; 4], w: [f32; 4]) -> Self;
    /// Final touch after a spline (normalisation for rotations).
    fn finish_spline(self) -> Self;
}

impl KeyValue for Vec3 {
    #[inline]
    fn interpolate(a: Self, b: Self, s: f32) -> Self {
        lerp(a, b, s)
    }
    #[inline]
    fn combine(v: [Self; 4], w: [f32; 4]) -> Self {
        v[0] * w[0] + v[1] * w[1] + v[2] * w[2] + v[3] * w[3]
    }
    #[inline]
    fn finish_spline(self) -> Self {
        self
    }
}

impl KeyValue for Quat {
    #[inline]
    fn interpolate(a: Self, b: Self, s: f32) -> Self {
        slerp(a, b, s)
    }
    #[inline]
    fn combine(v: [Self; 4], w: [f32; 4]) -> Self {
        let v = v.map(glam::Vec4::from);
        Quat::from_vec4(v[0] * w[0] + v[1] * w[1] + v[2] * w[2] + v[3] * w[3])
    }
    #[inline]
    fn finish_spline(self) -> Self {
        self.normalize()
    }
}

/// Samples one channel at `t`; an empty channel gives `rest`.
#[inline]
pub fn sample_channel<T: KeyValue>(channel: &Channel<T>, t: f32, rest: T) -> T {
    if channel.times.is_empty() {
        return rest;
    }
    let last = channel.times.len() - 1;
    match find_segment(&channel.times, t) {
        Segment::First => channel.value(0),
        Segment::Last => channel.value(last),
        Segment::Between(i, s) => match channel.interpolation {
            Interpolation::Linear => T::interpolate(channel.values[i], channel.values[i + 1], s),
            Interpolation::Step => channel.values[i],
            Interpolation::CubicSpline => {
                let dt = channel.times[i + 1] - channel.times[i];
                let v = &channel.values;
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = (s3 - 2.0 * s2 + s) * dt;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = (s3 - s2) * dt;
                // Key i: (in, value, out) at 3i..3i+3; use value_i, out_i, value_i+1, in_i+1.
                T::combine(
                    [v[3 * i + 1], v[3 * i + 2], v[3 * i + 4], v[3 * i + 3]],
                    [h00, h10, h01, h11],
                )
                .finish_spline()
            }
        },
    }
}

/// Samples one bone's track at `t`; channels without keys keep the `rest` component.
#[inline]
pub fn sample_track(track: &Track, t: f32, rest: &Transform) -> Transform {
    Transform {
        translation: sample_channel(&track.translation, t, rest.translation),
        rotation: sample_channel(&track.rotation, t, rest.rotation),
        scale: sample_channel(&track.scale, t, rest.scale),
    }
}
