//! Inertialization (Bollo, "Inertialization: High-Performance Animation Transitions in
//! Gears of War", GDC 2018): at a transition only the incoming state plays, and the
//! difference between the outgoing pose and it decays to zero.
//!
//! Per joint and per part (translation, rotation as the vector part of the short-arc offset
//! quaternion, `sin(θ/2) · axis`, and scale) the offset at the
//! switch has a direction, a size `x0 ≥ 0` and a rate `v0` along that direction (from the
//! last two output poses and the incoming state sampled at the same two times). It decays as
//! the quintic `x(t)` with `x(0) = x0`, `x'(0) = v0`, `x''(0) = a0` and `x = x' = x'' = 0` at
//! `t1`, where `t1` is the blend time, shortened to `-5 x0 / v0` when the offset already
//! closes fast, and `a0 = max(0, (-8 v0 t1 - 20 x0) / t1²)`. Bollo keeps only the rate along
//! the offset; here the rate across it also decays, by the same quintic from size 0, so that
//! the whole velocity is continuous. Output = incoming state + offset: the pose and its
//! velocity are continuous at the switch, and from `t1` on the output is the incoming state
//! exactly.

use glam::{Quat, Vec3};

use crate::transform::Transform;

/// Shortest decay kept, in seconds (below it the offset is dropped at once).
const MIN_TIME: f32 = 1e-6;

/// Longest decay, in seconds: `t1⁵` stays within f32.
pub const MAX_TIME: f32 = 1e6;

/// One decaying offset size `x(t)` (see the module note); zero from `t1` on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Decay {
    x0: f32,
    v0: f32,
    a0: f32,
    a: f32,
    b: f32,
    c: f32,
    t1: f32,
}

impl Decay {
    /// The decay of an offset of size `x0 ≥ 0` moving at `v0` over at most `blend` seconds.
    pub fn new(x0: f32, v0: f32, blend: f32) -> Self {
        let moving = x0 > 1e-9 || v0 > 1e-9;
        if !(moving && x0 >= 0.0 && x0.is_finite() && v0.is_finite() && blend > 0.0) {
            return Self::default();
        }
        let t1 = if v0 < 0.0 {
            blend.min(-5.0 * x0 / v0)
        } else {
            blend
        };
        if !(MIN_TIME..=MAX_TIME).contains(&t1) {
            // Closed within a microsecond (or a blend too long for f32's t1⁵): no offset.
            return Self::default();
        }
        let (t2, t3, t4, t5) = (t1 * t1, t1 * t1 * t1, t1.powi(4), t1.powi(5));
        let a0 = ((-8.0 * v0 * t1 - 20.0 * x0) / t2).max(0.0);
        Self {
            x0,
            v0,
            a0,
            a: -(a0 * t2 + 6.0 * v0 * t1 + 12.0 * x0) / (2.0 * t5),
            b: (3.0 * a0 * t2 + 16.0 * v0 * t1 + 30.0 * x0) / (2.0 * t4),
            c: -(3.0 * a0 * t2 + 12.0 * v0 * t1 + 20.0 * x0) / (2.0 * t3),
            t1,
        }
    }

    /// The offset size `t` seconds after the switch.
    #[inline]
    pub fn at(&self, t: f32) -> f32 {
        if t >= self.t1 {
            return 0.0;
        }
        if t <= 0.0 {
            return self.x0;
        }
        ((((self.a * t + self.b) * t + self.c) * t + 0.5 * self.a0) * t + self.v0) * t + self.x0
    }

    /// Seconds until the offset is zero.
    pub fn end(&self) -> f32 {
        self.t1
    }
}

/// A vector offset's decay: along the offset (its size and rate) and across it (its rate,
/// from size 0), each with its unit direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct VectorDecay {
    along: (Vec3, Decay),
    across: (Vec3, Decay),
    /// When both are zero (0 for no offset): applying skips the part from then on.
    end: f32,
}

impl VectorDecay {
    /// The decay of offset `now`, which was `before` `dt` seconds earlier.
    fn new(now: Vec3, before: Vec3, dt: f32, blend: f32) -> Self {
        let x0 = now.length();
        let velocity = if dt > 0.0 {
            (now - before) / dt
        } else {
            Vec3::ZERO
        };
        if !(x0.is_finite() && velocity.is_finite()) {
            return Self::default();
        }
        let dir = if x0 > 1e-9 { now / x0 } else { Vec3::ZERO };
        let v0 = velocity.dot(dir);
        let side = velocity - dir * v0;
        let speed = side.length();
        let across = if speed > 1e-9 {
            (side / speed, Decay::new(0.0, speed, blend))
        } else {
            (Vec3::ZERO, Decay::default())
        };
        let along = (dir, Decay::new(x0, v0, blend));
        Self {
            end: along.1.end().max(across.1.end()),
            along,
            across,
        }
    }

    /// The offset vector `t` seconds after the switch (`None` once it is zero).
    #[inline]
    fn at(&self, t: f32) -> Option<Vec3> {
        (t < self.end)
            .then(|| self.along.0 * self.along.1.at(t) + self.across.0 * self.across.1.at(t))
    }

    fn end(&self) -> f32 {
        self.end
    }
}

/// One joint's offsets: translation, rotation (as a rotation vector) and scale.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointOffset {
    translation: VectorDecay,
    rotation: VectorDecay,
    scale: VectorDecay,
}

/// The vector part of unit quaternion `q` on the short arc (`w ≥ 0`): `sin(θ/2) · axis`.
fn rotation_vector(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let v = Vec3::new(q.x, q.y, q.z) / q.length();
    if v.is_finite() { v } else { Vec3::ZERO }
}

/// The unit quaternion with vector part `v` (`|v| ≤ 1`, clamped) and `w ≥ 0`.
#[inline]
fn from_vector(v: Vec3) -> Quat {
    let n = v.length_squared();
    if n >= 1.0 {
        let v = v / n.sqrt();
        Quat::from_xyzw(v.x, v.y, v.z, 0.0)
    } else {
        Quat::from_xyzw(v.x, v.y, v.z, (1.0 - n).sqrt())
    }
}

impl JointOffset {
    /// The offsets from the incoming pose to the outgoing one: `out` is the outgoing pose
    /// now and `out_before` `dt` seconds earlier; `inc` and `inc_before` the incoming state
    /// at the same two times.
    pub fn new(
        out: &Transform,
        out_before: &Transform,
        inc: &Transform,
        inc_before: &Transform,
        dt: f32,
        blend: f32,
    ) -> Self {
        let rot = |o: &Transform, i: &Transform| {
            // The rotation that takes the incoming one to the outgoing one (applied on the
            // left), on the short arc.
            let d = o.rotation * i.rotation.conjugate();
            rotation_vector(d)
        };
        Self {
            translation: VectorDecay::new(
                out.translation - inc.translation,
                out_before.translation - inc_before.translation,
                dt,
                blend,
            ),
            rotation: VectorDecay::new(rot(out, inc), rot(out_before, inc_before), dt, blend),
            scale: VectorDecay::new(
                out.scale - inc.scale,
                out_before.scale - inc_before.scale,
                dt,
                blend,
            ),
        }
    }

    /// Adds the offsets `t` seconds after the switch to the incoming pose `x`.
    #[inline]
    pub fn apply(&self, t: f32, x: &mut Transform) {
        if let Some(d) = self.translation.at(t) {
            x.translation += d;
        }
        if let Some(r) = self.rotation.at(t) {
            x.rotation = from_vector(r) * x.rotation;
        }

        if let Some(d) = self.scale.at(t) {
            x.scale += d;
        }
    }

    /// Seconds until every offset of the joint is zero.
    pub fn end(&self) -> f32 {
        self.translation
            .end()
            .max(self.rotation.end())
            .max(self.scale.end())
    }
}
