//! Reference vertex blending in f64, one vertex at a time: the blended matrix
//! `M = Σ wᵢ · palette[jᵢ]` over up to 8 influences (L1-normalised when the sum is off by more
//! than 1e-5; an all-zero set binds to the first joint), `p' = M · (p, 1)`; normals by `M`
//! itself when every palette matrix is a rotation times a uniform scale, else by the
//! cofactor matrix `∛det(A)² · A⁻ᵀ` of `A = upper3x3(M)`; tangents by `A`, w kept.

use glam::{DMat3, DMat4, DVec3, Vec4};
use sinew::Mesh;

/// Skinned vertex buffers of one mesh (f32, to compare with the runtime's).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skinned {
    /// Positions.
    pub positions: Vec<glam::Vec3>,
    /// Normals (normalised when asked).
    pub normals: Vec<glam::Vec3>,
    /// Tangents (xyz normalised when asked), w copied.
    pub tangents: Vec<Vec4>,
}

/// True when `m`'s upper 3×3 is a rotation times a uniform scale (relative tolerance 1e-3
/// on the squared column lengths and their dot products).
pub fn is_similarity(m: &DMat4) -> bool {
    let a = DMat3::from_mat4(*m);
    let cols = [a.x_axis, a.y_axis, a.z_axis];
    let mean = cols.iter().map(|c| c.length_squared()).sum::<f64>() / 3.0;
    let tol = 1e-3 * mean;
    let lengths = cols
        .iter()
        .all(|c| (c.length_squared() - mean).abs() <= tol);
    let dots = (0..3).all(|i| cols[i].dot(cols[(i + 1) % 3]).abs() <= tol);
    lengths && dots
}

/// The influences of vertex `v`: `(joint, weight)` pairs, weights as the runtime uses them.
pub fn influences(mesh: &Mesh, v: usize) -> Vec<(usize, f64)> {
    let mut all: Vec<(usize, f64)> = (0..4)
        .map(|i| (mesh.joints[v][i] as usize, f64::from(mesh.weights[v][i])))
        .collect();
    if !mesh.extra_joints.is_empty() {
        all.extend((0..4).map(|i| {
            (
                mesh.extra_joints[v][i] as usize,
                f64::from(mesh.extra_weights[v][i]),
            )
        }));
    }
    // The runtime's tolerance is on the f32 sum of the stored weights.
    let sum32: f32 = all.iter().map(|w| w.1 as f32).sum();
    let sum: f64 = all.iter().map(|w| w.1).sum();
    if (sum32 - 1.0).abs() <= 1e-5 {
        all
    } else if sum > 0.0 {
        all.into_iter().map(|(j, w)| (j, w / sum)).collect()
    } else {
        vec![(all[0].0, 1.0)]
    }
}

/// Skins `mesh` with `palette` (f64, one matrix per joint of its skin); a rigid mesh is
/// copied through.
pub fn skin_mesh(palette: &[DMat4], mesh: &Mesh, normalize: bool) -> Skinned {
    if !mesh.is_skinned() {
        return Skinned {
            positions: mesh.positions.to_vec(),
            normals: mesh.normals.to_vec(),
            tangents: mesh.tangents.to_vec(),
        };
    }
    let similar = palette.iter().all(is_similarity);
    let finish = |v: DVec3| {
        if normalize && v.length() > 0.0 {
            v.normalize()
        } else {
            v
        }
    };
    let mut out = Skinned::default();
    for v in 0..mesh.positions.len() {
        let m = influences(mesh, v)
            .iter()
            .fold(DMat4::ZERO, |acc, &(j, w)| acc + palette[j] * w);
        let a = DMat3::from_mat4(m);
        let p = mesh.positions[v].as_dvec3();
        out.positions.push((a * p + m.w_axis.truncate()).as_vec3());
        if let Some(n) = mesh.normals.get(v) {
            let det = a.determinant();
            let nm = if similar || det.abs() < 1e-30 {
                a
            } else {
                a.inverse().transpose() * det.cbrt().powi(2)
            };
            out.normals.push(finish(nm * n.as_dvec3()).as_vec3());
        }
        if let Some(t) = mesh.tangents.get(v) {
            out.tangents
                .push(finish(a * t.truncate().as_dvec3()).as_vec3().extend(t.w));
        }
    }
    out
}
