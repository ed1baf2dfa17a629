//! Inverse kinematics jobs on a posed skeleton: two-bone (legs, arms) and aim (heads, guns).
//!
//! Each job reads the model-space (to-root) matrices of the pose, changes the local
//! rotations of the joints it drives (translations and scales are kept, so bone lengths are
//! kept), then re-runs to-root for the changed subtree only
//! ([`crate::pose::local_to_model_from`]). Targets and poles are in model space; the pose's
//! roots are taken to sit at the model origin (`root = identity`, as [`crate::Character`] does).
//! A joint and its parent are assumed free of non-uniform scale (their rotations are read
//! from the matrices with one scale factor). Jobs allocate nothing.

use glam::{Mat4, Quat, Vec3};

use crate::error::JobError;
use crate::pose::local_to_model_from;
use crate::transform::Transform;

/// Two-bone IK: rotates `start` and `mid` so that `end` reaches `target`, bending in the
/// plane that holds the chain's base-to-target line and `pole`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneIk {
    /// First joint of the chain (hip, shoulder).
    pub start: usize,
    /// Middle joint (knee, elbow); a descendant of `start`.
    pub mid: usize,
    /// End effector (ankle, wrist); a descendant of `mid`.
    pub end: usize,
    /// Where `end` should be (model space).
    pub target: Vec3,
    /// Direction the middle joint bends toward (model space; only its part perpendicular to
    /// the base-to-target line counts).
    pub pole: Vec3,
    /// 0 keeps the pose, 1 solves fully; between, the joints' local rotations are slerped.
    pub weight: f32,
    /// In `(0, 1]`: beyond `soften * (l1 + l2)` of reach, the chain's extension eases in
    /// toward full reach exponentially (no snap at full extension); 1 turns it off.
    pub soften: f32,
}

impl TwoBoneIk {
    /// A fully weighted, unsoftened job.
    pub fn new(start: usize, mid: usize, end: usize, target: Vec3, pole: Vec3) -> Self {
        Self {
            start,
            mid,
            end,
            target,
            pole,
            weight: 1.0,
            soften: 1.0,
        }
    }
}

/// Aim IK: rotates `joint` so that the ray from `offset` along `forward` (both in the joint's
/// space) passes through `target`, with `up` turned toward `pole` around that ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimIk {
    /// The joint to rotate.
    pub joint: usize,
    /// The joint's aiming axis, in its own space.
    pub forward: Vec3,
    /// The joint's up axis, in its own space.
    pub up: Vec3,
    /// Direction `up` should point toward (model space).
    pub pole: Vec3,
    /// The point to aim at (model space).
    pub target: Vec3,
    /// Where the aiming ray starts, in the joint's space (eyes above a head joint, say).
    pub offset: Vec3,
    /// 0 keeps the pose, 1 aims fully; between, the local rotation is slerped.
    pub weight: f32,
}

impl AimIk {
    /// A fully weighted job without offset.
    pub fn new(joint: usize, forward: Vec3, up: Vec3, pole: Vec3, target: Vec3) -> Self {
        Self {
            joint,
            forward,
            up,
            pole,
            target,
            offset: Vec3::ZERO,
            weight: 1.0,
        }
    }
}

fn check_bone(what: &'static str, b: usize, n: usize) -> Result<(), JobError> {
    if b < n {
        Ok(())
    } else {
        Err(JobError::Index {
            what,
            index: b,
            len: n,
        })
    }
}

fn check_value(what: &'static str, ok: bool, value: f32) -> Result<(), JobError> {
    if ok {
        Ok(())
    } else {
        Err(JobError::Value { what, value })
    }
}

fn check_vec(what: &'static str, v: Vec3, nonzero: bool) -> Result<(), JobError> {
    if v.is_finite() && (!nonzero || v.length_squared() > 0.0) {
        Ok(())
    } else {
        Err(JobError::Value {
            what,
            value: v.length(),
        })
    }
}

/// True when `ancestor` is `bone` or one of its ancestors.
fn is_ancestor(parents: &[Option<usize>], ancestor: usize, mut bone: usize) -> bool {
    // Parents precede children, so the walk ends after at most `bone` steps.
    loop {
        if bone == ancestor {
            return true;
        }
        match parents[bone] {
            Some(p) if p < bone => bone = p,
            _ => return false,
        }
    }
}

fn check_pose(
    parents: &[Option<usize>],
    locals: &[Transform],
    model: &[Mat4],
) -> Result<(), JobError> {
    crate::error::check_len("IK locals", parents.len(), locals.len())?;
    crate::error::check_len("IK model matrices", parents.len(), model.len())
}

/// The rotation part of a model-space matrix: its 3x3 divided by the first column's length
/// (the uniform scale the jobs assume; no mirroring or shear).
#[inline]
fn rotation_of(m: &Mat4) -> Quat {
    let x = m.x_axis.truncate();
    let len2 = x.length_squared();
    if len2 <= 0.0 {
        return Quat::IDENTITY;
    }
    let inv = len2.sqrt().recip();
    let c = glam::Mat3::from_cols(
        x * inv,
        m.y_axis.truncate() * inv,
        m.z_axis.truncate() * inv,
    );
    // Orthonormal columns give a unit quaternion (`turned` normalises its result anyway).
    Quat::from_mat3(&c)
}

/// The model rotation of `bone`'s parent (identity for a root).
#[inline]
fn parent_rotation(parents: &[Option<usize>], model: &[Mat4], bone: usize) -> Quat {
    parents[bone].map_or(Quat::IDENTITY, |p| rotation_of(&model[p]))
}

/// `bone`'s local rotation after turning it by `r` in model space (about its own origin),
/// given its parent's model rotation `qp`: `qp⁻¹ · r · qp · q`.
#[inline]
fn turned(local: Quat, qp: Quat, r: Quat) -> Quat {
    unit_quat(qp.conjugate() * r * qp * local)
}

/// Runs a two-bone IK job on a posed skeleton (see [`TwoBoneIk`]); returns whether the end
/// reached the target (false when it is out of reach or softened, the chain then points at
/// it). `locals` and `model` are the pose's local transforms and to-root matrices; both are
/// updated. Allocates nothing.
pub fn two_bone(
    parents: &[Option<usize>],
    job: &TwoBoneIk,
    locals: &mut [Transform],
    model: &mut [Mat4],
) -> Result<bool, JobError> {
    check_pose(parents, locals, model)?;
    let n = parents.len();
    check_bone("two-bone IK start joint", job.start, n)?;
    check_bone("two-bone IK mid joint", job.mid, n)?;
    check_bone("two-bone IK end joint", job.end, n)?;
    if job.mid == job.start || !is_ancestor(parents, job.start, job.mid) {
        return Err(JobError::NotInChain {
            what: "two-bone IK mid joint (start, mid and end joints must be a chain from the root outwards)",
            bone: job.mid,
            ancestor: job.start,
        });
    }
    if job.end == job.mid || !is_ancestor(parents, job.mid, job.end) {
        return Err(JobError::NotInChain {
            what: "two-bone IK end joint (start, mid and end joints must be a chain from the root outwards)",
            bone: job.end,
            ancestor: job.mid,
        });
    }

    check_vec("two-bone IK target (must be finite)", job.target, false)?;
    check_vec("two-bone IK pole (must be finite)", job.pole, false)?;
    check_value(
        "two-bone IK weight (must be in [0, 1])",
        (0.0..=1.0).contains(&job.weight),
        job.weight,
    )?;
    check_value(
        "two-bone IK soften (must be in (0, 1])",
        job.soften > 0.0 && job.soften <= 1.0,
        job.soften,
    )?;

    let a = model[job.start].w_axis.truncate();
    let b = model[job.mid].w_axis.truncate();
    let c = model[job.end].w_axis.truncate();
    let (l1, l2) = (a.distance(b), b.distance(c));
    let to_target = job.target - a;
    let d = to_target.length();
    let reach = l1 + l2;
    let eps = 1e-6 * reach.max(1e-30);
    if l1 <= eps || l2 <= eps || d <= eps || job.weight == 0.0 {
        return Ok(job.weight > 0.0 && c.distance(job.target) <= 1e-5 * reach);
    }
    let u = to_target / d;
    // Softened distance: eases toward full reach instead of snapping straight.
    let soft_start = job.soften * reach;
    let ds = if job.soften < 1.0 && d > soft_start {
        let span = reach - soft_start;
        soft_start + span * (1.0 - (-(d - soft_start) / span).exp())
    } else {
        d
    };
    let dc = ds.clamp((l1 - l2).abs(), reach);
    let cos_a = ((l1 * l1 + dc * dc - l2 * l2) / (2.0 * l1 * dc)).clamp(-1.0, 1.0);
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let perp = |v: Vec3| v - u * v.dot(u);
    let bend = [job.pole, b - a]
        .into_iter()
        .map(perp)
        .find(|v| v.length_squared() > eps * eps)
        .map_or_else(|| u.any_orthonormal_vector(), Vec3::normalize);
    // Unit directions by construction (u ⊥ bend, both unit; every segment keeps its
    // length), so no normalisation is needed below.
    let upper = u * cos_a + bend * sin_a;
    let mid_to = a + upper * l1;
    let end_to = a + u * dc;
    let (inv_l1, inv_l2) = (l1.recip(), l2.recip());
    let r1 = arc((b - a) * inv_l1, upper);
    // r1 takes the mid joint onto `mid_to`, so the turned lower bone is r1 (c - b).
    let r2 = arc((r1 * (c - b)) * inv_l2, (end_to - mid_to) * inv_l2);

    let qp_start = parent_rotation(parents, model, job.start);
    // The mid joint's parent turns with the start joint's subtree; when that parent is the
    // start joint, its model rotation is the start's parent's times its local one.
    let qm_start = qp_start * locals[job.start].rotation;
    let qp_mid = r1
        * if parents[job.mid] == Some(job.start) {
            qm_start
        } else {
            parent_rotation(parents, model, job.mid)
        };
    // qp⁻¹ · r1 · qm: the start's new local rotation.
    let start_full = unit_quat(qp_start.conjugate() * (r1 * qm_start));
    let mid_full = turned(locals[job.mid].rotation, qp_mid, r2);
    let w = job.weight;
    locals[job.start].rotation = weighted(locals[job.start].rotation, start_full, w);
    locals[job.mid].rotation = weighted(locals[job.mid].rotation, mid_full, w);
    local_to_model_from(parents, locals, Mat4::IDENTITY, job.start, model)?;
    let end = model[job.end].w_axis.truncate();
    Ok(end.distance_squared(job.target) <= (1e-5 * reach) * (1e-5 * reach))
}

/// `1 / sqrt(x)`.
#[inline]
fn rsqrt(x: f32) -> f32 {
    x.sqrt().recip()
}

/// `q` scaled to unit length (identity for a zero quaternion).
#[inline]
fn unit_quat(q: Quat) -> Quat {
    let l2 = q.length_squared();
    if l2 > 0.0 {
        q * rsqrt(l2)
    } else {
        Quat::IDENTITY
    }
}

/// The shortest rotation taking unit vector `from` to unit vector `to` (glam's
/// `from_rotation_arc`, with the half-turn case answered without trigonometry).
#[inline]
fn arc(from: Vec3, to: Vec3) -> Quat {
    let d = from.dot(to);
    if d > 1.0 - 2.0 * f32::EPSILON {
        return Quat::IDENTITY;
    }
    if d < -1.0 + 2.0 * f32::EPSILON {
        let a = from.any_orthonormal_vector();
        return Quat::from_xyzw(a.x, a.y, a.z, 0.0);
    }
    let c = from.cross(to);
    let w = 1.0 + d;
    // |q|² is 2 (1 + d) for exactly unit inputs; measured, so that inputs a rounding away
    // from unit do not get amplified near a half turn (where 1 + d is small).
    Quat::from_xyzw(c.x, c.y, c.z, w) * rsqrt(c.length_squared() + w * w)
}

/// `v` itself when it is unit length already (no square root), else normalised.
#[inline]
fn unit(v: Vec3) -> Vec3 {
    if (v.length_squared() - 1.0).abs() <= 1e-6 {
        v
    } else {
        v.normalize()
    }
}

/// `from` slerped toward `to` by `w` (exactly `to` at 1).
#[inline]
fn weighted(from: Quat, to: Quat, w: f32) -> Quat {
    if w >= 1.0 {
        to
    } else {
        from.slerp(to, w).normalize()
    }
}

/// Runs an aim IK job on a posed skeleton (see [`AimIk`]); returns false when the target is
/// too close to be aimed at from the offset (the pose is then left as it was). Updates
/// `locals` and `model`. Allocates nothing.
pub fn aim(
    parents: &[Option<usize>],
    job: &AimIk,
    locals: &mut [Transform],
    model: &mut [Mat4],
) -> Result<bool, JobError> {
    check_pose(parents, locals, model)?;
    check_bone("aim IK joint", job.joint, parents.len())?;
    check_vec(
        "aim IK forward axis (must be finite, non-zero)",
        job.forward,
        true,
    )?;
    check_vec("aim IK up axis (must be finite, non-zero)", job.up, true)?;
    check_vec("aim IK pole (must be finite)", job.pole, false)?;
    check_vec("aim IK target (must be finite)", job.target, false)?;
    check_vec("aim IK offset (must be finite)", job.offset, false)?;
    check_value(
        "aim IK weight (must be in [0, 1])",
        (0.0..=1.0).contains(&job.weight),
        job.weight,
    )?;
    if job.weight == 0.0 {
        return Ok(true);
    }
    let m = model[job.joint];
    let j = m.w_axis.truncate();
    let qp = parent_rotation(parents, model, job.joint);
    let qm = qp * locals[job.joint].rotation;
    let forward = qm * unit(job.forward);
    let forward = forward * rsqrt(forward.length_squared());
    let to_target = job.target - j;
    let dist = to_target.length();
    if dist <= 1e-12 {
        return Ok(false);
    }
    let aimed = if job.offset == Vec3::ZERO {
        forward
    } else {
        // The point on the offset ray at the target's distance from the joint: turning it
        // onto the target puts the target on the turned ray.
        let offset = m.transform_vector3(job.offset);
        let of = offset.dot(forward);
        let disc = of * of - offset.length_squared() + dist * dist;
        if disc < 0.0 {
            return Ok(false);
        }
        let along = -of + disc.sqrt();
        let Some(aimed) = (offset + forward * along).try_normalize() else {
            return Ok(false);
        };
        aimed
    };
    let axis = to_target / dist;
    let r1 = arc(aimed, axis);
    // Twist about the aiming line so that `up` turns toward the pole.
    let up = r1 * (qm * unit(job.up));
    let perp = |v: Vec3| v - axis * v.dot(axis);
    let (up_p, pole_p) = (perp(up), perp(job.pole));
    let r = match (up_p.try_normalize(), pole_p.try_normalize()) {
        (Some(u), Some(p)) => {
            // Both lie across the aiming line: the arc between them turns about that line
            // (a half turn about it where they are opposite).
            let twist = if u.dot(p) < -1.0 + 1e-6 {
                Quat::from_xyzw(axis.x, axis.y, axis.z, 0.0)
            } else {
                arc(u, p)
            };
            twist * r1
        }
        _ => r1,
    };
    // The new local rotation: qp⁻¹ · r · qm (qm = qp · q, the model rotation now).
    let full = unit_quat(qp.conjugate() * (r * qm));
    locals[job.joint].rotation = weighted(locals[job.joint].rotation, full, job.weight);
    local_to_model_from(parents, locals, Mat4::IDENTITY, job.joint, model)?;
    Ok(true)
}
