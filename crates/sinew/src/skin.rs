//! What skinning writes and the weight rule every skinning job follows; the jobs themselves
//! are [`crate::fast_skin::FastSkin`] (linear blending) and [`crate::deform`] (morphs, then
//! linear or dual-quaternion blending).
//!
//! For each vertex, with up to 4 influences `(j_i, w_i)` and skinning matrices `M`:
//! `p' = Σ w_i · M[j_i] · (p, 1)` with `M = Σ w_i · M[j_i]`; `n' = upper3x3(M) · n` when every
//! palette matrix is a rotation times a uniform scale (the book's case), else
//! `n' = ∛det(A)² · A⁻ᵀ · n` for `A = upper3x3(M)` (the inverse transpose, at the same length
//! scale); tangents, which lie in the surface, go by `A` with their w kept. Weights whose sum is off by more than [`WEIGHT_SUM_TOLERANCE`]
//! are L1-normalised; an all-zero set binds the vertex to its first joint.

use glam::{Vec3, Vec4};

use crate::mesh::Mesh;

/// A weight set whose sum differs from 1 by more than this is renormalised before blending.
pub const WEIGHT_SUM_TOLERANCE: f32 = 1e-5;

/// Posed vertex buffers owned by the caller; sized once with [`SkinnedVertices::for_mesh`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinnedVertices {
    /// Skinned positions (model space of the palette).
    pub positions: Vec<Vec3>,
    /// Skinned normals (normalised if the job was asked to).
    pub normals: Vec<Vec3>,
    /// Skinned tangents, w copied from the input.
    pub tangents: Vec<Vec4>,
}

impl SkinnedVertices {
    /// Buffers of the right sizes for `mesh` (zero-filled).
    pub fn for_mesh(mesh: &Mesh) -> Self {
        Self {
            positions: vec![Vec3::ZERO; mesh.positions.len()],
            normals: vec![Vec3::ZERO; mesh.normals.len()],
            tangents: vec![Vec4::ZERO; mesh.tangents.len()],
        }
    }
}

/// The weights a vertex is blended with: as stored when they sum to 1, else L1-normalised.
#[inline]
pub fn effective_weights(w: [f32; 4]) -> [f32; 4] {
    let sum = w[0] + w[1] + w[2] + w[3];
    if (sum - 1.0).abs() <= WEIGHT_SUM_TOLERANCE {
        w
    } else if sum > 0.0 {
        let inv = 1.0 / sum;
        [w[0] * inv, w[1] * inv, w[2] * inv, w[3] * inv]
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}
