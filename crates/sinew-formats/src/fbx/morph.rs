//! FBX blend shapes as morph targets: one target per blend channel (its full-weight shape),
//! offsets per polygon corner from the shape's control-point offsets.

use glam::{Mat3, Vec3};
use sinew::morph::MorphTarget;

use super::mesh::Corners;
use super::scene::vec3;

/// A mesh's morph targets, their default weights and the blend channels (by element id)
/// whose `DeformPercent` animates each.
pub(super) struct Morphs {
    /// One per blend channel.
    pub targets: Vec<MorphTarget>,
    /// Each channel's weight as saved (0 to 1).
    pub weights: Vec<f32>,
    /// Each channel's element id, for its baked weight curve.
    pub channels: Vec<u32>,
    /// Channels with in-between shapes (only the full-weight shape is kept).
    pub in_betweens: usize,
}

/// The blend shapes of `mesh` for its corners; offsets taken to the mesh's placed space by
/// `linear` (normals by `normal_matrix`).
pub(super) fn read_morphs(
    mesh: &ufbx::Mesh,
    corners: &Corners,
    linear: Mat3,
    normal_matrix: Mat3,
) -> Morphs {
    let mut out = Morphs {
        targets: Vec::new(),
        weights: Vec::new(),
        channels: Vec::new(),
        in_betweens: 0,
    };
    for deformer in mesh.blend_deformers.iter() {
        for channel in deformer.channels.iter() {
            let shape =
                (channel.target_shape.as_ref()).or(channel.keyframes.last().map(|k| &k.shape));
            let Some(shape) = shape else { continue };
            out.in_betweens += usize::from(channel.keyframes.len() > 1);
            out.targets.push(target(
                mesh,
                corners,
                shape,
                linear,
                normal_matrix,
                &channel.element.name,
            ));
            out.weights.push(channel.weight as f32);
            out.channels.push(channel.element.element_id);
        }
    }
    out
}

/// One shape's offsets per corner (zero where the shape leaves a control point alone).
fn target(
    mesh: &ufbx::Mesh,
    corners: &Corners,
    shape: &ufbx::BlendShape,
    linear: Mat3,
    normal_matrix: Mat3,
    name: &str,
) -> MorphTarget {
    let points = mesh.num_vertices;
    let mut positions = vec![Vec3::ZERO; points];
    let mut normals = vec![Vec3::ZERO; points];
    let offsets: &[ufbx::Vec3] = &shape.position_offsets;
    let normal_offsets: &[ufbx::Vec3] = &shape.normal_offsets;
    for (k, &cp) in shape.offset_vertices.iter().enumerate() {
        let Some(p) = positions.get_mut(cp as usize) else {
            continue;
        };
        if let Some(o) = offsets.get(k) {
            *p = linear * vec3(*o);
        }
        if let Some(n) = normal_offsets.get(k) {
            normals[cp as usize] = normal_matrix * vec3(*n);
        }
    }
    let per_corner = |values: &[Vec3]| -> Vec<Vec3> {
        (corners.index.iter())
            .map(|&ix| values[mesh.vertex_indices[ix as usize] as usize])
            .collect()
    };
    MorphTarget {
        name: name.to_string(),
        positions: per_corner(&positions).into(),
        normals: per_corner(&normals).into(),
        tangents: Vec::new().into(),
    }
}
