//! Reference to-root and palettes in f64, written out from the definitions: a bone's local
//! matrix is `T * R * S` (column vectors), its to-root `to_root[parent] * local`, a skinning
//! matrix `to_root[joint] * inverse_bind`.

use glam::{DMat3, DMat4, DQuat, DVec3};
use sinew::{Model, Transform};

/// The local matrix `T * R * S` of `t`, built column by column from the quaternion's
/// rotation matrix (not normalised, as the runtime uses stored quaternions as they are).
pub fn local_matrix(t: &Transform) -> DMat4 {
    let q = DQuat::from_xyzw(
        t.rotation.x.into(),
        t.rotation.y.into(),
        t.rotation.z.into(),
        t.rotation.w.into(),
    );
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    // The rotation matrix of a unit quaternion, in the form that stays linear in each
    // column's products (the same as glam's for |q| = 1).
    let r = DMat3::from_cols(
        DVec3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ),
        DVec3::new(
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ),
        DVec3::new(
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ),
    );
    let s = t.scale.as_dvec3();
    DMat4::from_cols(
        (r.x_axis * s.x).extend(0.0),
        (r.y_axis * s.y).extend(0.0),
        (r.z_axis * s.z).extend(0.0),
        t.translation.as_dvec3().extend(1.0),
    )
}

/// Model-space (to-root) matrices of `locals` under `parents` (parents before children).
pub fn to_root(parents: &[Option<usize>], locals: &[Transform]) -> Vec<DMat4> {
    let mut out: Vec<DMat4> = Vec::with_capacity(locals.len());
    for (k, l) in locals.iter().enumerate() {
        let local = local_matrix(l);
        let m = match parents[k] {
            Some(p) => out[p] * local,
            None => local,
        };
        out.push(m);
    }
    out
}

/// The skinning matrices of every skin of `model` from its to-root matrices.
pub fn palettes(model: &Model, to_root: &[DMat4]) -> Vec<Vec<DMat4>> {
    model
        .skins
        .iter()
        .map(|s| {
            s.joints
                .iter()
                .zip(&s.inverse_binds)
                .map(|(&j, ib)| to_root[j] * ib.as_dmat4())
                .collect()
        })
        .collect()
}
