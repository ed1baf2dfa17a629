//! Dual-quaternion skinning (Kavan, Collins, Žára and O'Sullivan 2007): each skinning matrix
//! is split into a stretch (scale and shear, applied first and blended linearly) and a rigid
//! motion (blended as a unit dual quaternion), the scheme the paper recommends for scaled
//! joints. A rigid palette blends without the candy-wrapper collapse and volume loss of
//! linear blending; a palette without stretch skips that part.
//!
//! Column vectors: a skinning matrix `M = [A | t]` maps bind-pose model space to posed model
//! space; `A = R · S` is its polar decomposition (`R` a rotation, `S` symmetric), so
//! `M·p = R·(S·p) + t`. Vertices: `p' = DQB(q_i)(Σ w_i S_i · p)`.

use glam::{Mat3A, Mat4, Quat, Vec3, Vec3A, Vec4};

use crate::error::{JobError, check_len};

/// One joint of a dual-quaternion palette (`repr(C)`: real then dual, 32 bytes, which the
/// SIMD kernel loads as one 256-bit value).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct DqJoint {
    /// Rotation part (unit quaternion, x y z w).
    pub real: Vec4,
    /// Dual part: `0.5 · t · real` for the translation `t`.
    pub dual: Vec4,
    /// Stretch `S` (scale and shear), bind-pose model space; identity for rigid joints.
    pub stretch: Mat3A,
}

impl Default for DqJoint {
    fn default() -> Self {
        Self {
            real: Vec4::W,
            dual: Vec4::ZERO,
            stretch: Mat3A::IDENTITY,
        }
    }
}

/// Relative tolerance under which a 3×3 counts as a similarity (rotation times one scale):
/// `|AᵀA − s²I| ≤ TOL · s²` entry by entry. Below it, a normal transformed by the matrix
/// itself is within about 0.06° (1e-3 rad) of the inverse transpose's direction.
pub const SIMILARITY_TOLERANCE: f32 = 1e-3;

/// A stretch whose entries are all within this of the identity's is taken as the identity.
pub const STRETCH_IDENTITY: f32 = 1e-5;

/// True when the 3×3 part of `m` is a rotation times a uniform scale (within
/// [`SIMILARITY_TOLERANCE`]): its normals then transform by `m` itself.
#[inline]
pub fn is_similarity(m: &Mat4) -> bool {
    is_similarity_within(m, SIMILARITY_TOLERANCE)
}

/// [`is_similarity`] with another relative tolerance.
#[inline]
pub fn is_similarity_within(m: &Mat4, tolerance: f32) -> bool {
    let (a, b, c) = (
        m.x_axis.truncate(),
        m.y_axis.truncate(),
        m.z_axis.truncate(),
    );
    let s2 = (a.length_squared() + b.length_squared() + c.length_squared()) / 3.0;
    let tol = tolerance * s2;
    (a.length_squared() - s2).abs() <= tol
        && (b.length_squared() - s2).abs() <= tol
        && (c.length_squared() - s2).abs() <= tol
        && a.dot(b).abs() <= tol
        && b.dot(c).abs() <= tol
        && a.dot(c).abs() <= tol
}

/// True when every matrix of `palette` is a similarity ([`is_similarity`]): the fast
/// normal path is exact. Checked once per palette.
pub fn palette_is_similarity(palette: &[Mat4]) -> bool {
    palette.iter().all(is_similarity)
}

/// The matrix normals transform by under `a`: the inverse transpose, scaled by `∛det(a)²` so
/// that a similarity `s·R` gives itself (the same lengths as the fast path). Falls back to
/// `a` when it is singular.
#[inline]
pub fn normal_matrix(a: &Mat3A) -> Mat3A {
    let cof = Mat3A::from_cols(
        a.y_axis.cross(a.z_axis),
        a.z_axis.cross(a.x_axis),
        a.x_axis.cross(a.y_axis),
    );
    let det = a.x_axis.dot(cof.x_axis);
    if det.abs() <= f32::MIN_POSITIVE * 1e6 || !det.is_finite() {
        return *a;
    }
    cof * (1.0 / det.cbrt())
}

/// Polar decomposition `a = r · s` (`r` a rotation, `s` symmetric), by Higham's scaled Newton
/// iteration; a reflection (`det a < 0`) is put in `s` so that `r` stays a rotation.
pub fn polar(a: Mat3A) -> (Mat3A, Mat3A) {
    let mut x = a;
    for _ in 0..24 {
        let inv_t = x.inverse().transpose();
        if !inv_t.is_finite() {
            return (Mat3A::IDENTITY, a);
        }
        // Frobenius-norm scaling makes the iteration converge in a few steps.
        let fx =
            (x.x_axis.length_squared() + x.y_axis.length_squared() + x.z_axis.length_squared())
                .sqrt();
        let fi = (inv_t.x_axis.length_squared()
            + inv_t.y_axis.length_squared()
            + inv_t.z_axis.length_squared())
        .sqrt();
        let g = (fi / fx).sqrt();
        let next = (x * g + inv_t * (1.0 / g)) * 0.5;
        let d = next - x;
        x = next;
        if d.x_axis.length_squared() + d.y_axis.length_squared() + d.z_axis.length_squared() < 1e-14
        {
            break;
        }
    }
    if x.determinant() < 0.0 {
        x = -x;
    }
    (x, x.transpose() * a)
}

impl DqJoint {
    /// The joint for skinning matrix `m` (affine, column vectors).
    pub fn from_matrix(m: &Mat4) -> Self {
        let a = Mat3A::from_mat4(*m);
        let t = m.w_axis.truncate();
        // Within STRETCH_IDENTITY of a similarity (f32 noise of a rigid or uniformly scaled
        // joint): rotation and scale directly; anything more goes through the polar
        // decomposition, so that the stretch keeps its scale and shear.
        let (r, stretch) = if is_similarity_within(m, STRETCH_IDENTITY) {
            let mut s = ((a.x_axis.length_squared()
                + a.y_axis.length_squared()
                + a.z_axis.length_squared())
                / 3.0)
                .sqrt();
            if a.determinant() < 0.0 {
                s = -s;
            }
            if s == 0.0 {
                (Mat3A::IDENTITY, a)
            } else if (s - 1.0).abs() <= STRETCH_IDENTITY {
                (a, Mat3A::IDENTITY)
            } else {
                (a * (1.0 / s), Mat3A::from_diagonal(Vec3::splat(s)))
            }
        } else {
            polar(a)
        };
        // A stretch within f32 noise of the identity is the identity: the stretch blend and
        // its normal matrix are then skipped (the position moves by under 1e-5 of its
        // distance from the joint).
        let off = stretch - Mat3A::IDENTITY;
        let stretch = if off
            .x_axis
            .abs()
            .max_element()
            .max(off.y_axis.abs().max_element())
            .max(off.z_axis.abs().max_element())
            <= STRETCH_IDENTITY
        {
            Mat3A::IDENTITY
        } else {
            stretch
        };
        let q = Quat::from_mat3a(&r).normalize();
        let d = Quat::from_xyzw(t.x, t.y, t.z, 0.0) * q * 0.5;
        Self {
            real: Vec4::from(q),
            dual: Vec4::from(d),
            stretch,
        }
    }
}

/// Builds the dual-quaternion palette of a matrix palette; returns whether any joint has a
/// stretch (else the stretch blend is skipped). Allocates nothing.
pub fn dq_palette(palette: &[Mat4], out: &mut [DqJoint]) -> Result<bool, JobError> {
    check_len("dq_palette output", palette.len(), out.len())?;
    let mut stretched = false;
    for (m, o) in palette.iter().zip(out.iter_mut()) {
        *o = DqJoint::from_matrix(m);
        stretched |= o.stretch != Mat3A::IDENTITY;
    }
    Ok(stretched)
}

/// A vertex's blended transform: a unit dual quaternion and, with stretch, the blended
/// stretch and its normal matrix.
#[derive(Clone, Copy, Debug)]
pub struct DqBlend {
    real: Vec4,
    dual: Vec4,
    stretch: Option<(Mat3A, Mat3A)>,
}

/// Blends joints `j` with weights `w` (which should sum to 1), taking each quaternion on
/// the first one's hemisphere.
#[inline]
pub fn blend(palette: &[DqJoint], j: &[u16], w: &[f32], stretched: bool) -> DqBlend {
    let q0 = palette[j[0] as usize].real;
    let mut real = Vec4::ZERO;
    let mut dual = Vec4::ZERO;
    let mut s = Mat3A::ZERO;
    for (ji, wi) in j.iter().zip(w) {
        let p = &palette[*ji as usize];
        let sw = if p.real.dot(q0) < 0.0 { -*wi } else { *wi };
        real += p.real * sw;
        dual += p.dual * sw;
        if stretched {
            s += p.stretch * *wi;
        }
    }
    let inv = 1.0 / real.length();
    let (real, dual) = if inv.is_finite() {
        (real * inv, dual * inv)
    } else {
        (Vec4::W, Vec4::ZERO)
    };
    DqBlend {
        real,
        dual,
        stretch: stretched.then(|| (s, normal_matrix(&s))),
    }
}

impl DqBlend {
    #[inline]
    fn rotate(&self, v: Vec3A) -> Vec3A {
        let q = Vec3A::from_vec4(self.real);
        let t = 2.0 * q.cross(v);
        v + self.real.w * t + q.cross(t)
    }

    /// The blended translation `2 · dual · conj(real)`.
    #[inline]
    fn translation(&self) -> Vec3A {
        let (q, d) = (Vec3A::from_vec4(self.real), Vec3A::from_vec4(self.dual));
        2.0 * (self.real.w * d - self.dual.w * q + q.cross(d))
    }

    /// Transforms a bind-pose point.
    #[inline]
    pub fn point(&self, p: Vec3A) -> Vec3A {
        let p = self.stretch.map_or(p, |(s, _)| s * p);
        self.rotate(p) + self.translation()
    }

    /// Transforms a normal (by the stretch's normal matrix, then the rotation).
    #[inline]
    pub fn normal(&self, n: Vec3A) -> Vec3A {
        self.rotate(self.stretch.map_or(n, |(_, nm)| nm * n))
    }

    /// Transforms a tangent direction (by the stretch, then the rotation).
    #[inline]
    pub fn tangent(&self, t: Vec3A) -> Vec3A {
        self.rotate(self.stretch.map_or(t, |(s, _)| s * t))
    }
}
