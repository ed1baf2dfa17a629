//! Blending jobs: normal layers (weighted, with per-joint masks) and additive layers mixed
//! into one local pose, with ozz-animation's `BlendingJob` semantics.
//!
//! Per joint `j`, a normal layer of weight `w` and joint weights `m` contributes with
//! `e = w * m[j]` (layers with `e <= 0` are skipped there). Translations and scales are the
//! `e`-weighted sums; rotations are summed as 4-vectors, each negated when its dot with the
//! running sum is negative (so all lie in one hemisphere). When the summed weight `E` is
//! below the threshold, the rest pose is added with weight `threshold - E`. Then
//! translation and scale are divided by `max(E, threshold)` and the rotation normalised.
//!
//! Additive layers (deltas made offline by `sinew_offline::additive`) are applied after, in order, with
//! `e = w * m[j]`: `t += e * t_d`; `q = q * normalize(lerp(identity, q_d', |e|))` (its
//! conjugate for `e < 0`; `q_d'` sign-fixed to `w >= 0`); `s *= 1 + e * (s_d - 1)` (divided
//! by `1 + |e| * (s_d - 1)` for `e < 0`). A negative weight subtracts the delta.

use glam::{Quat, Vec3, Vec3A, Vec4};

use crate::error::{JobError, check_len};
use crate::interpolate::{lerp, slerp};
use crate::transform::Transform;

/// The blend threshold ozz-animation uses by default: below this total weight the rest pose
/// fills in.
pub const DEFAULT_THRESHOLD: f32 = 0.1;

/// One layer of a blend: a local pose (one transform per joint), its weight and optional
/// per-joint weights (a mask, see [`crate::mask`]).
#[derive(Clone, Copy, Debug)]
pub struct Layer<'a> {
    /// Local (to-parent) transforms, one per joint; for additive layers, deltas.
    pub pose: &'a [Transform],
    /// Layer weight: normal layers use `> 0`; additive layers may be negative (subtract).
    pub weight: f32,
    /// Per-joint weight multipliers (`None`: 1 for every joint).
    pub joint_weights: Option<&'a [f32]>,
}

impl<'a> Layer<'a> {
    /// A layer over every joint.
    pub fn new(pose: &'a [Transform], weight: f32) -> Self {
        Self {
            pose,
            weight,
            joint_weights: None,
        }
    }

    /// The same layer restricted by per-joint weights.
    pub fn masked(self, joint_weights: &'a [f32]) -> Self {
        Self {
            joint_weights: Some(joint_weights),
            ..self
        }
    }

    #[inline]
    fn effective(&self, j: usize) -> f32 {
        match self.joint_weights {
            Some(m) => self.weight * m[j],
            None => self.weight,
        }
    }
}

/// Blends `layers` (normal) and then `additive` layers into `out` (see the module note).
///
/// `rest` is the skeleton's rest pose (it fills in below `threshold`, which must be finite
/// and > 0). All poses and joint weights must have `rest.len()` entries. Checks inputs once,
/// then allocates nothing.
pub fn blend_layers(
    rest: &[Transform],
    layers: &[Layer],
    additive: &[Layer],
    threshold: f32,
    out: &mut [Transform],
) -> Result<(), JobError> {
    let n = rest.len();
    check_len("blend_layers output", n, out.len())?;
    if !(threshold.is_finite() && threshold > 0.0) {
        return Err(JobError::Value {
            what: "blend threshold (must be finite and > 0)",
            value: threshold,
        });
    }
    for l in layers.iter().chain(additive) {
        check_len("blend_layers layer pose", n, l.pose.len())?;
        if let Some(m) = l.joint_weights {
            check_len("blend_layers joint weights", n, m.len())?;
        }
        if !l.weight.is_finite() {
            return Err(JobError::Value {
                what: "layer weight (must be finite)",
                value: l.weight,
            });
        }
    }
    if layers
        .iter()
        .chain(additive)
        .all(|l| l.joint_weights.is_none())
    {
        blend_uniform(rest, layers, additive, threshold, out);
        return Ok(());
    }
    for j in 0..n {
        let mut acc = Acc::default();
        for l in layers {
            let e = l.effective(j);
            if e > 0.0 {
                acc.add(&l.pose[j], e);
            }
        }
        if acc.total < threshold {
            acc.add(&rest[j], threshold - acc.total);
        }
        let Acc { t, s, q, total } = acc;
        let inv = 1.0 / total;
        let mut r = Transform {
            translation: Vec3::from(t * inv),
            rotation: Quat::from_vec4(q).normalize(),
            scale: Vec3::from(s * inv),
        };
        for l in additive {
            let e = l.effective(j);
            if e != 0.0 {
                apply_additive(&mut r, &l.pose[j], e);
            }
        }
        out[j] = r;
    }
    Ok(())
}

/// [`blend_layers`] without masks: every joint has the same weights, so the rest pose's share
/// and the normalising factor are found once.
fn blend_uniform(
    rest: &[Transform],
    layers: &[Layer],
    additive: &[Layer],
    threshold: f32,
    out: &mut [Transform],
) {
    let total: f32 = layers.iter().map(|l| l.weight).filter(|w| *w > 0.0).sum();
    let rest_weight = (threshold - total).max(0.0);
    let inv = 1.0 / (total + rest_weight);
    for (j, o) in out.iter_mut().enumerate() {
        let mut acc = Acc::default();
        for l in layers {
            if l.weight > 0.0 {
                acc.add(&l.pose[j], l.weight);
            }
        }
        if rest_weight > 0.0 {
            acc.add(&rest[j], rest_weight);
        }
        let (mut t, mut s) = (acc.t * inv, acc.s * inv);
        // One normalisation at the end: |a * b| = |a| |b|, so normalising the product of the
        // unnormalised factors gives the product of the normalised ones.
        let mut q = Quat::from_vec4(acc.q);
        for l in additive {
            if l.weight != 0.0 {
                let d = &l.pose[j];
                let (part, ds) = additive_parts(d, l.weight.abs());
                t += Vec3A::from(d.translation) * l.weight;
                if l.weight > 0.0 {
                    q *= part;
                    s *= ds;
                } else {
                    q *= part.conjugate();
                    s /= ds;
                }
            }
        }
        *o = Transform {
            translation: Vec3::from(t),
            rotation: q.normalize(),
            scale: Vec3::from(s),
        };
    }
}

/// Running weighted sums of one joint's normal layers.
#[derive(Default)]
struct Acc {
    t: Vec3A,
    s: Vec3A,
    q: Vec4,
    total: f32,
}

impl Acc {
    #[inline]
    fn add(&mut self, x: &Transform, e: f32) {
        self.t += Vec3A::from(x.translation) * e;
        self.s += Vec3A::from(x.scale) * e;
        let r = Vec4::from(x.rotation);
        // Keep every rotation in the running sum's hemisphere.
        self.q += if self.q.dot(r) < 0.0 { -r * e } else { r * e };
        self.total += e;
    }
}

/// The rotation `lerp(identity, q_d', a)` (not normalised; `q_d'` sign-fixed to `w >= 0`)
/// and the scale factor `1 + a * (s_d - 1)` of a delta applied with weight magnitude `a`.
#[inline]
fn additive_parts(d: &Transform, a: f32) -> (Quat, Vec3A) {
    let qd = if d.rotation.w < 0.0 {
        -d.rotation
    } else {
        d.rotation
    };
    let part = if a == 1.0 {
        qd
    } else {
        Quat::from_vec4(lerp4(Vec4::from(Quat::IDENTITY), Vec4::from(qd), a))
    };
    (part, Vec3A::ONE + (Vec3A::from(d.scale) - Vec3A::ONE) * a)
}

/// Applies one additive delta `d` with weight `e` to `x` (the module note's formulas).
#[inline]
pub fn apply_additive(x: &mut Transform, d: &Transform, e: f32) {
    let a = e.abs();
    let (part, ds) = additive_parts(d, a);
    let (part, ds) = (part.normalize(), Vec3::from(ds));
    x.translation += d.translation * e;
    if e > 0.0 {
        x.rotation *= part;
        x.scale *= ds;
    } else {
        x.rotation *= part.conjugate();
        x.scale /= ds;
    }
}

#[inline]
fn lerp4(a: Vec4, b: Vec4, s: f32) -> Vec4 {
    a + (b - a) * s
}

/// `out = (1 - w) * a + w * b` per bone: lerp translation and scale, shortest-arc slerp
/// rotation, renormalised. Local (to-parent) poses of the same skeleton. Allocates nothing.
pub fn blend_poses(
    a: &[Transform],
    b: &[Transform],
    w: f32,
    out: &mut [Transform],
) -> Result<(), JobError> {
    check_len("blend_poses b", a.len(), b.len())?;
    check_len("blend_poses output", a.len(), out.len())?;
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = Transform {
            translation: lerp(x.translation, y.translation, w),
            rotation: slerp(x.rotation, y.rotation, w).normalize(),
            scale: lerp(x.scale, y.scale, w),
        };
    }
    Ok(())
}
