//! Pose jobs: local transforms to model-space (to-root) matrices, then skinning matrices.

use glam::Mat4;

use crate::error::{JobError, check_len};
use crate::transform::Transform;

/// Model-space (to-root) matrices from local transforms: `out[k] = out[parent] * local[k]`.
///
/// Column vectors; `out[k]` maps bone k's space to model space. `parents` must list parents
/// before children (as [`crate::Skeleton`] guarantees); roots get `root * local`.
/// Allocates nothing.
pub fn local_to_model(
    parents: &[Option<usize>],
    locals: &[Transform],
    root: Mat4,
    out: &mut [Mat4],
) -> Result<(), JobError> {
    check_len("local_to_model locals", parents.len(), locals.len())?;
    check_len("local_to_model output", parents.len(), out.len())?;
    for k in 0..parents.len() {
        let local = locals[k].to_mat4();
        out[k] = match parents[k] {
            None => root * local,
            Some(p) if p < k => out[p] * local,
            Some(p) => {
                return Err(JobError::Index {
                    what: "parent (must precede its child)",
                    index: p,
                    len: k,
                });
            }
        };
    }
    Ok(())
}

/// Skinning matrices `out[j] = model[joints[j]] * inverse_binds[j]` (column vectors).
///
/// `inverse_binds[j]` maps bind-pose model space to joint j's bone space (the M3D
/// "offset"); the product maps a bind-pose vertex to its posed model-space position. This is
/// the book's row-vector `offset · toRoot`. Allocates nothing.
pub fn skinning_matrices(
    model: &[Mat4],
    joints: &[usize],
    inverse_binds: &[Mat4],
    out: &mut [Mat4],
) -> Result<(), JobError> {
    check_len(
        "skinning_matrices inverse binds",
        joints.len(),
        inverse_binds.len(),
    )?;
    check_len("skinning_matrices output", joints.len(), out.len())?;
    for ((o, &j), ib) in out.iter_mut().zip(joints).zip(inverse_binds) {
        let m = model.get(j).ok_or(JobError::Index {
            what: "skin joint",
            index: j,
            len: model.len(),
        })?;
        *o = *m * *ib;
    }
    Ok(())
}
