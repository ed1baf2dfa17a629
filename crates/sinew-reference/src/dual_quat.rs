//! A straightforward f64 dual-quaternion skinning, written from Kavan et al. 2007 for the
//! tests (independent of `sinew::dual_quat`): each skinning matrix is split by an unscaled
//! Newton polar iteration into rotation R and stretch S = Rᵀ A, the rotation and translation
//! become a unit dual quaternion, dual quaternions are blended with hemisphere correction
//! and normalised, stretches are blended linearly and applied first.

use glam::{DMat3, DMat4, DQuat, DVec3};

/// Polar decomposition by the plain Newton iteration X ← (X + X⁻ᵀ) / 2.
pub fn polar(a: DMat3) -> (DMat3, DMat3) {
    let mut x = a;
    for _ in 0..100 {
        let next = (x + x.inverse().transpose()) * 0.5;
        let done = (next - x)
            .to_cols_array()
            .iter()
            .map(|v| v.abs())
            .sum::<f64>()
            < 1e-15;
        x = next;
        if done {
            break;
        }
    }
    if x.determinant() < 0.0 {
        x = -x;
    }
    (x, x.transpose() * a)
}

/// One joint: rotation, translation, stretch.
pub struct Joint {
    /// The rotation (unit quaternion).
    pub q: DQuat,
    /// The dual part: half the translation times the rotation.
    pub d: DQuat,
    /// The stretch applied before the rigid motion.
    pub s: DMat3,
}

/// One skinning matrix as a rotation, translation and stretch.
pub fn joint(m: &DMat4) -> Joint {
    let a = DMat3::from_mat4(*m);
    let (r, s) = polar(a);
    let q = DQuat::from_mat3(&r).normalize();
    let t = m.w_axis.truncate();
    let d = DQuat::from_xyzw(t.x, t.y, t.z, 0.0) * q * 0.5;
    Joint { q, d, s }
}

/// The skinned position, normal and tangent of one vertex.
pub fn skin(
    joints: &[Joint],
    influences: &[(usize, f64)],
    p: DVec3,
    n: DVec3,
    t: DVec3,
) -> (DVec3, DVec3, DVec3) {
    let sum: f64 = influences.iter().map(|x| x.1).sum();
    let q0 = joints[influences[0].0].q;
    let (mut bq, mut bd) = (
        DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
    );
    let mut s = DMat3::ZERO;
    for &(j, w) in influences {
        let w = w / sum;
        let jt = &joints[j];
        let sign = if jt.q.dot(q0) < 0.0 { -1.0 } else { 1.0 };
        bq += jt.q * (w * sign);
        bd += jt.d * (w * sign);
        s += jt.s * w;
    }
    let len = bq.length();
    let (q, d) = (bq * (1.0 / len), bd * (1.0 / len));
    let tr = d * q.conjugate() * 2.0;
    let tr = DVec3::new(tr.x, tr.y, tr.z);
    let c = s.determinant().cbrt();
    let nm = s.inverse().transpose() * (c * c);
    (q * (s * p) + tr, q * (nm * n), q * (s * t))
}
