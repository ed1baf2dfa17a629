//! Pose jobs: local transforms to model-space (to-root) matrices, then skinning matrices.
//!
//! Every to-root job here — whole skeleton, a subtree after IK, to-root fused with the
//! palette — computes each bone with the same step, [`to_root_step`], so they agree exactly.

use glam::{Affine3A, Mat4};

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
        out[k] = match parents[k] {
            None => to_root_step(&root, &locals[k]),
            Some(p) if p < k => to_root_step(&out[p], &locals[k]),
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

/// Bones a partial to-root tracks exactly (a bitset on the stack); past this many bones
/// after `from`, it also recomputes bones outside the subtree (same results, more work).
const SUBTREE_BITS: usize = 1024;

/// [`local_to_model`] for the subtree of bone `from` only, after its locals changed (IK):
/// bones before `from` and bones outside its subtree are left as they are in `out`, which
/// must hold the model-space matrices of the rest of the skeleton already.
///
/// With parents before children, a bone is in the subtree when its parent is; one pass over
/// `from..n` marks and recomputes exactly those. Allocates nothing.
pub fn local_to_model_from(
    parents: &[Option<usize>],
    locals: &[Transform],
    root: Mat4,
    from: usize,
    out: &mut [Mat4],
) -> Result<(), JobError> {
    check_len("local_to_model_from locals", parents.len(), locals.len())?;
    check_len("local_to_model_from output", parents.len(), out.len())?;
    if from >= parents.len() {
        return Err(JobError::Index {
            what: "local_to_model_from first bone",
            index: from,
            len: parents.len(),
        });
    }
    let mut marked = [0u64; SUBTREE_BITS / 64];
    let exact = parents.len() - from <= SUBTREE_BITS;
    let is_marked = |m: &[u64], i: usize| !exact || m[i / 64] & (1 << (i % 64)) != 0;
    for k in from..parents.len() {
        let update = match parents[k] {
            Some(p) if p >= k => {
                return Err(JobError::Index {
                    what: "parent (must precede its child)",
                    index: p,
                    len: k,
                });
            }
            _ if k == from => true,
            Some(p) => p >= from && is_marked(&marked, p - from),
            None => false,
        };
        if !update {
            continue;
        }
        if exact {
            let i = k - from;
            marked[i / 64] |= 1 << (i % 64);
        }
        out[k] = match parents[k] {
            Some(p) => to_root_step(&out[p], &locals[k]),
            None => to_root_step(&root, &locals[k]),
        };
    }
    Ok(())
}

/// One joint's skinning matrix `to_root * inverse_bind` (the one palette step every job uses).
#[inline]
pub fn palette_step(to_root: &Mat4, inverse_bind: &Mat4) -> Mat4 {
    *to_root * *inverse_bind
}

/// One bone's to-root matrix: `parent * (T * R * S)` of its local transform, in 3x4 affine
/// arithmetic (the bottom row stays (0, 0, 0, 1); `parent` is a model or world transform).
#[inline]
pub fn to_root_step(parent: &Mat4, local: &Transform) -> Mat4 {
    let l =
        Affine3A::from_scale_rotation_translation(local.scale, local.rotation, local.translation);
    Mat4::from(Affine3A::from_mat4(*parent) * l)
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
        *o = palette_step(m, ib);
    }
    Ok(())
}

/// [`local_to_model`] and [`skinning_matrices`] in one pass, for a skin whose joints are the
/// bones in order (M3D's, the demo's): `model[k] = model[parent] * local[k]`,
/// `palette[k] = model[k] * inverse_binds[k]`. Allocates nothing.
pub fn model_and_palette(
    parents: &[Option<usize>],
    locals: &[Transform],
    inverse_binds: &[Mat4],
    model: &mut [Mat4],
    palette: &mut [Mat4],
) -> Result<(), JobError> {
    let n = parents.len();
    check_len("model_and_palette locals", n, locals.len())?;
    check_len("model_and_palette inverse binds", n, inverse_binds.len())?;
    check_len("model_and_palette model", n, model.len())?;
    check_len("model_and_palette palette", n, palette.len())?;
    for k in 0..n {
        let m = match parents[k] {
            None => to_root_step(&Mat4::IDENTITY, &locals[k]),
            Some(p) if p < k => to_root_step(&model[p], &locals[k]),
            Some(p) => {
                return Err(JobError::Index {
                    what: "parent (must precede its child)",
                    index: p,
                    len: k,
                });
            }
        };
        model[k] = m;
        palette[k] = palette_step(&m, &inverse_binds[k]);
    }
    Ok(())
}
