//! The reference vertex blending job (one vertex at a time, the tests' oracle for
//! [`crate::fast_skin::FastSkin`], which is the runtime path): bind-pose vertices and
//! skinning matrices to posed vertices.
//!
//! For each vertex, with up to 4 influences `(j_i, w_i)` and skinning matrices `M`:
//! `p' = Σ w_i · M[j_i] · (p, 1)` with `M = Σ w_i · M[j_i]`; `n' = upper3x3(M) · n` when every
//! palette matrix is a rotation times a uniform scale (the book's case), else
//! `n' = ∛det(A)² · A⁻ᵀ · n` for `A = upper3x3(M)` (the inverse transpose, at the same length
//! scale); tangents, which lie in the surface, go by `A` with their w kept. Weights whose sum is off by more than [`WEIGHT_SUM_TOLERANCE`]
//! are L1-normalised; an all-zero set binds the vertex to its first joint.

use glam::{Mat4, Vec3, Vec4};

use crate::error::{JobError, check_len};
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

/// The weighted sum of a vertex's skinning matrices.
#[inline]
pub fn blend_matrix(palette: &[Mat4], joints: [u16; 4], weights: [f32; 4]) -> Mat4 {
    let w = effective_weights(weights);
    palette[joints[0] as usize] * w[0]
        + palette[joints[1] as usize] * w[1]
        + palette[joints[2] as usize] * w[2]
        + palette[joints[3] as usize] * w[3]
}

/// The weighted sum of up to 8 influences, L1-normalised over all 8 when the sum is off.
#[inline]
pub fn blend_matrix8(palette: &[Mat4], joints: [[u16; 4]; 2], weights: [[f32; 4]; 2]) -> Mat4 {
    let sum: f32 = weights[0].iter().chain(&weights[1]).sum();
    let scale = if (sum - 1.0).abs() <= WEIGHT_SUM_TOLERANCE {
        1.0
    } else if sum > 0.0 {
        1.0 / sum
    } else {
        return palette[joints[0][0] as usize];
    };
    let mut m = Mat4::ZERO;
    for (js, ws) in joints.iter().zip(&weights) {
        for (j, w) in js.iter().zip(ws) {
            m += palette[*j as usize] * (w * scale);
        }
    }
    m
}

/// Skins `mesh` with `palette` (one skinning matrix per joint of the mesh's skin) into `out`.
///
/// With `normalize`, normals and tangents (xyz) are renormalised after blending. A rigid
/// mesh (no joints) is copied through. Checks sizes and joint ranges once, then allocates
/// nothing.
pub fn skin_mesh(
    palette: &[Mat4],
    mesh: &Mesh,
    normalize: bool,
    out: &mut SkinnedVertices,
) -> Result<(), JobError> {
    let n = mesh.positions.len();
    check_len("skin_mesh output positions", n, out.positions.len())?;
    check_len(
        "skin_mesh output normals",
        mesh.normals.len(),
        out.normals.len(),
    )?;
    check_len(
        "skin_mesh output tangents",
        mesh.tangents.len(),
        out.tangents.len(),
    )?;
    if !mesh.is_skinned() {
        out.positions.copy_from_slice(&mesh.positions);
        out.normals.copy_from_slice(&mesh.normals);
        out.tangents.copy_from_slice(&mesh.tangents);
        return Ok(());
    }
    check_len("skin_mesh joints", n, mesh.joints.len())?;
    check_len("skin_mesh weights", n, mesh.weights.len())?;
    let eight = !mesh.extra_joints.is_empty();
    if eight {
        check_len("skin_mesh extra joints", n, mesh.extra_joints.len())?;
        check_len("skin_mesh extra weights", n, mesh.extra_weights.len())?;
    }
    let max = mesh
        .joints
        .iter()
        .chain(&mesh.extra_joints)
        .flatten()
        .copied()
        .max()
        .unwrap_or(0) as usize;
    if max >= palette.len() {
        return Err(JobError::Index {
            what: "vertex joint",
            index: max,
            len: palette.len(),
        });
    }
    let finish = |v: Vec3| if normalize { v.normalize_or_zero() } else { v };
    let exact = crate::dual_quat::palette_is_similarity(palette);
    let normal = |m: &Mat4, n: Vec3| {
        if exact {
            return m.transform_vector3(n);
        }
        let a = glam::Mat3::from_mat4(*m);
        let det = a.determinant();
        if det.abs() < 1e-30 {
            return a * n;
        }
        a.inverse().transpose() * n * (det.cbrt() * det.cbrt())
    };
    for v in 0..n {
        let m = if eight {
            blend_matrix8(
                palette,
                [mesh.joints[v], mesh.extra_joints[v]],
                [mesh.weights[v], mesh.extra_weights[v]],
            )
        } else {
            blend_matrix(palette, mesh.joints[v], mesh.weights[v])
        };
        out.positions[v] = m.transform_point3(mesh.positions[v]);
        if let Some(nrm) = mesh.normals.get(v) {
            out.normals[v] = finish(normal(&m, *nrm));
        }
        if let Some(t) = mesh.tangents.get(v) {
            out.tangents[v] = finish(m.transform_vector3(t.truncate())).extend(t.w);
        }
    }
    Ok(())
}
