//! The reference sampler: a raw clip at a time `t` to local transforms, by a linear scan for
//! the key pair and an f64 slerp from `acos`/`sin`.
//!
//! Semantics (the book's `BoneAnimation::Interpolate`, generalised to glTF samplers): before
//! the first key the first key's value holds, after the last key the last one; between keys
//! translation and scale are lerped and rotation is slerped along the shortest arc, not
//! renormalised; when the two rotations are within `1 - cos < 1e-5` plain weights
//! `(1 - s, s)` are used (DirectXMath's rule). STEP holds the last key at or before `t`;
//! CUBICSPLINE is glTF's Hermite spline (rotations normalised after it).

use glam::{DQuat, DVec4, Quat, Vec3};
use sinew::clip::{Channel, Interpolation, Track};
use sinew::{Clip, Transform};

/// Where `t` falls among a channel's key times: key `i` alone, or keys `i`, `i + 1` at `s`.
enum Keys {
    One(usize),
    Pair(usize, f64),
}

/// The keys around `t`, by a scan from the start (NaN holds the first key).
fn keys_at(times: &[f32], t: f32) -> Keys {
    let n = times.len();
    if n == 1 || t.is_nan() || t <= times[0] {
        return Keys::One(0);
    }
    if t >= times[n - 1] {
        return Keys::One(n - 1);
    }
    let mut i = 0;
    while times[i + 1] <= t {
        i += 1;
    }
    let (a, b) = (f64::from(times[i]), f64::from(times[i + 1]));
    Keys::Pair(i, (f64::from(t) - a) / (b - a))
}

/// Shortest-arc slerp in f64, not renormalised.
pub fn slerp(a: DQuat, b: DQuat, s: f64) -> DQuat {
    let (va, mut vb) = (DVec4::from(a), DVec4::from(b));
    let mut cos = va.dot(vb);
    if cos < 0.0 {
        cos = -cos;
        vb = -vb;
    }
    let (wa, wb) = if cos < 1.0 - 1e-5 {
        let angle = cos.min(1.0).acos();
        let sin = angle.sin();
        (((1.0 - s) * angle).sin() / sin, (s * angle).sin() / sin)
    } else {
        (1.0 - s, s)
    };
    DQuat::from_vec4(va * wa + vb * wb)
}

/// glTF's cubic Hermite basis at `s` for a key interval of `dt` seconds.
fn hermite(s: f64, dt: f64) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        (s3 - 2.0 * s2 + s) * dt,
        -2.0 * s3 + 3.0 * s2,
        (s3 - s2) * dt,
    ]
}

/// One channel's value at `t` as four f64 components (xyz or xyzw), or `None` when empty.
fn channel_at<T: Copy>(
    c: &Channel<T>,
    t: f32,
    get: impl Fn(T) -> DVec4,
    between: impl Fn(DVec4, DVec4, f64) -> DVec4,
) -> Option<DVec4> {
    if c.times.is_empty() {
        return None;
    }
    let spline = c.interpolation == Interpolation::CubicSpline;
    // A spline stores (in-tangent, value, out-tangent) per key.
    let value = |i: usize| get(c.values[if spline { 3 * i + 1 } else { i }]);
    Some(match keys_at(&c.times, t) {
        Keys::One(i) => value(i),
        Keys::Pair(i, s) => match c.interpolation {
            Interpolation::Step => value(i),
            Interpolation::Linear => between(value(i), value(i + 1), s),
            Interpolation::CubicSpline => {
                let dt = f64::from(c.times[i + 1]) - f64::from(c.times[i]);
                let h = hermite(s, dt);
                let out_i = get(c.values[3 * i + 2]);
                let in_next = get(c.values[3 * i + 3]);
                value(i) * h[0] + out_i * h[1] + value(i + 1) * h[2] + in_next * h[3]
            }
        },
    })
}

fn vec3_at(c: &Channel<Vec3>, t: f32, rest: Vec3) -> Vec3 {
    let lerp = |a: DVec4, b: DVec4, s: f64| a + (b - a) * s;
    channel_at(c, t, |v| v.as_dvec3().extend(0.0), lerp).map_or(rest, |v| v.truncate().as_vec3())
}

fn quat_at(c: &Channel<Quat>, t: f32, rest: Quat) -> Quat {
    let to4 = |q: Quat| DVec4::new(q.x.into(), q.y.into(), q.z.into(), q.w.into());
    let between = |a: DVec4, b: DVec4, s: f64| {
        DVec4::from(slerp(DQuat::from_vec4(a), DQuat::from_vec4(b), s))
    };
    match channel_at(c, t, to4, between) {
        None => rest,
        Some(v) => {
            let v = if c.interpolation == Interpolation::CubicSpline
                && matches!(keys_at(&c.times, t), Keys::Pair(..))
            {
                v / v.length()
            } else {
                v
            };
            Quat::from_xyzw(v.x as f32, v.y as f32, v.z as f32, v.w as f32)
        }
    }
}

/// One bone's track at `t`; channels without keys keep `rest`'s component.
pub fn sample_track(track: &Track, t: f32, rest: &Transform) -> Transform {
    Transform {
        translation: vec3_at(&track.translation, t, rest.translation),
        rotation: quat_at(&track.rotation, t, rest.rotation),
        scale: vec3_at(&track.scale, t, rest.scale),
    }
}

/// Every bone of `clip` at `t` into `out` (one transform per bone; `rest` is the skeleton's
/// rest pose, which channels without keys keep). Panics when the lengths differ.
pub fn sample_clip(clip: &Clip, rest: &[Transform], t: f32, out: &mut [Transform]) {
    assert_eq!(
        clip.tracks.len(),
        rest.len(),
        "sample_clip: tracks and rest pose"
    );
    assert_eq!(out.len(), rest.len(), "sample_clip: output and rest pose");
    for ((o, track), r) in out.iter_mut().zip(&clip.tracks).zip(rest) {
        *o = sample_track(track, t, r);
    }
}

/// Every bone of `clip` at `t`, as a new pose.
pub fn pose_at(clip: &Clip, rest: &[Transform], t: f32) -> Vec<Transform> {
    let mut out = rest.to_vec();
    sample_clip(clip, rest, t, &mut out);
    out
}
