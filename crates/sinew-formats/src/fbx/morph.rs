//! FBX blend shapes as morph targets: one target per shape of each blend channel (in-between
//! shapes included, weighted from the channel's weight as FBX blends them), offsets per
//! polygon corner from the shape's control-point offsets.

use glam::{Mat3, Vec3};
use sinew::morph::MorphTarget;

use super::mesh::Corners;
use super::scene::vec3;

/// A mesh's morph targets (one per blend shape, in-between shapes included), their
/// default weights and where each target's weight comes from.
pub(super) struct Morphs {
    /// One per shape of each blend channel.
    pub targets: Vec<MorphTarget>,
    /// Each target's weight at its channel's saved weight.
    pub weights: Vec<f32>,
    /// Each target's channel and place among the channel's shapes.
    pub sources: Vec<TargetSource>,
}

/// Where a morph target's weight comes from: a blend channel's weight (0 to 1, `DeformPercent`
/// / 100) spread over the channel's shapes as FBX in-between shapes blend.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct TargetSource {
    /// The blend channel's element id (its baked `DeformPercent` curve).
    pub channel: u32,
    /// The channel's full weights (0 to 1, increasing), one per shape.
    pub full: Vec<f32>,
    /// This target's shape among them.
    pub shape: usize,
}

impl TargetSource {
    /// The target's weight when its channel's weight is `w`: shapes blend piecewise
    /// linearly, from the base shape at 0 through each shape at its full weight (past the
    /// ends the nearest segment goes on).
    pub fn weight(&self, w: f32) -> f32 {
        in_between_weight(&self.full, self.shape, w)
    }
}

/// The weight of shape `k` of a channel whose shapes sit at the increasing positive
/// `full` weights, at channel weight `w` (the base shape sits at 0).
pub(super) fn in_between_weight(full: &[f32], k: usize, w: f32) -> f32 {
    let Some(last) = full.len().checked_sub(1) else {
        return 0.0;
    };
    let s = full.partition_point(|&t| t < w).min(last);
    let lo = if s == 0 { 0.0 } else { full[s - 1] };
    let u = (w - lo) / (full[s] - lo);
    if k == s {
        u
    } else if k + 1 == s {
        1.0 - u
    } else {
        0.0
    }
}

/// The shapes of `channel` with their full weights (0 to 1), increasing: its keyframes
/// with a positive finite weight (one per weight, the last given), else its target shape
/// at full weight.
fn shapes_of(channel: &ufbx::BlendChannel) -> Vec<(&ufbx::BlendShape, f32)> {
    let mut shapes: Vec<(&ufbx::BlendShape, f32)> = (channel.keyframes.iter())
        .map(|k| (&*k.shape, k.target_weight as f32))
        .filter(|(_, t)| t.is_finite() && *t > 0.0)
        .collect();
    shapes.sort_by(|a, b| a.1.total_cmp(&b.1));
    shapes.dedup_by(|later, earlier| {
        let same = later.1 <= earlier.1;
        if same {
            earlier.0 = later.0;
        }
        same
    });
    if shapes.is_empty()
        && let Some(shape) = channel.target_shape.as_ref()
    {
        shapes.push((shape, 1.0));
    }
    shapes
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
        sources: Vec::new(),
    };
    for deformer in mesh.blend_deformers.iter() {
        for channel in deformer.channels.iter() {
            let shapes = shapes_of(channel);
            let full: Vec<f32> = shapes.iter().map(|s| s.1).collect();
            for (k, (shape, _)) in shapes.iter().enumerate() {
                let name = if shapes.len() == 1 {
                    channel.element.name.to_string()
                } else {
                    format!("{} {}", channel.element.name, shape.element.name)
                };
                out.targets
                    .push(target(mesh, corners, shape, linear, normal_matrix, &name));
                let source = TargetSource {
                    channel: channel.element.element_id,
                    full: full.clone(),
                    shape: k,
                };
                out.weights.push(source.weight(channel.weight as f32));
                out.sources.push(source);
            }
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
