//! Per-instance data of a model on the GPU: one block of vec4s per instance (world matrix,
//! flags, every skin's palette, rigid meshes' node matrices, morph weights), laid out once
//! per model and written from a [`Character`] each frame. The layout is in
//! `shaders/deform.wgsl`; the vertex shader and the compute pass read it the same way.

use glam::{Mat4, Vec4};
use sinew::dual_quat::{DqJoint, is_similarity, palette_is_similarity};
use sinew::{Character, Model, Skinning};

/// vec4s a joint (or rigid mesh) slot takes: a matrix's 4 columns, or a dual quaternion's
/// real and dual parts and the stretch's 3 columns.
pub const SLOT: u32 = 5;
/// vec4s before the first slot: world matrix and flags.
pub const HEADER: u32 = 5;

/// Where each part of a model's instance block lies (offsets in vec4s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BlockLayout {
    /// vec4s per instance.
    pub stride: u32,
    /// First slot of each skin's palette.
    pub skin_base: Vec<u32>,
    /// First slot of each mesh's matrices (its skin's palette, or its own rigid slot).
    pub palette_base: Vec<u32>,
    /// Whether each mesh is drawn with one matrix (rigid).
    pub rigid: Vec<bool>,
    /// Each mesh's morph weight list (0 for a mesh without morph targets).
    pub morph_base: Vec<u32>,
}

impl BlockLayout {
    /// The layout for `model`.
    pub fn new(model: &Model) -> Self {
        let mut at = HEADER;
        let skin_base: Vec<u32> = model
            .skins
            .iter()
            .map(|s| {
                let b = at;
                at += SLOT * s.joints.len() as u32;
                b
            })
            .collect();
        let mut palette_base = Vec::new();
        let mut rigid = Vec::new();
        for m in &model.meshes {
            match m.skin.filter(|_| m.is_skinned()) {
                Some(s) => {
                    palette_base.push(skin_base[s]);
                    rigid.push(false);
                }
                None => {
                    palette_base.push(at);
                    rigid.push(true);
                    at += SLOT;
                }
            }
        }
        let morph_base = model
            .meshes
            .iter()
            .map(|m| {
                if m.morph_targets.is_empty() {
                    0
                } else {
                    let b = at;
                    at += 1 + (m.morph_targets.len() as u32).div_ceil(2);
                    b
                }
            })
            .collect();
        Self {
            stride: at,
            skin_base,
            palette_base,
            rigid,
            morph_base,
        }
    }

    /// Writes one instance's block: `frame` (posed `model`, with its skinning method and
    /// morph weights) placed by `world` (column vectors, model → world). `out` must hold
    /// [`BlockLayout::stride`] vec4s. Allocates nothing.
    pub fn write(&self, model: &Model, frame: &Character, world: Mat4, out: &mut [Vec4]) {
        let dq = frame.skinning == Skinning::DualQuaternion;
        let mut uniform = is_similarity(&world);
        let mut stretched = false;
        for ((skin, base), palette) in model.skins.iter().zip(&self.skin_base).zip(&frame.palettes)
        {
            let n = skin.joints.len().min(palette.len());
            for (j, m) in palette[..n].iter().enumerate() {
                let o = (*base + SLOT * j as u32) as usize;
                if dq {
                    let d = DqJoint::from_matrix(m);
                    stretched |= d.stretch != glam::Mat3A::IDENTITY;
                    out[o] = d.real;
                    out[o + 1] = d.dual;
                    out[o + 2] = d.stretch.x_axis.extend(0.0);
                    out[o + 3] = d.stretch.y_axis.extend(0.0);
                    out[o + 4] = d.stretch.z_axis.extend(0.0);
                } else {
                    out[o..o + 4].copy_from_slice(&m.to_cols_array_2d().map(Vec4::from));
                }
            }
            if !dq {
                uniform &= palette_is_similarity(&palette[..n]);
            }
        }
        for (mi, mesh) in model.meshes.iter().enumerate() {
            if self.rigid[mi] {
                let m = mesh
                    .node
                    .and_then(|n| frame.to_root.get(n))
                    .copied()
                    .unwrap_or(Mat4::IDENTITY);
                let o = self.palette_base[mi] as usize;
                out[o..o + 4].copy_from_slice(&m.to_cols_array_2d().map(Vec4::from));
            }
            if !mesh.morph_targets.is_empty() {
                let o = self.morph_base[mi] as usize;
                let weights = frame.morph_weights.get(mi).map_or(&[][..], Vec::as_slice);
                let mut k = 0usize;
                for (t, w) in weights.iter().enumerate() {
                    if *w != 0.0 && t < mesh.morph_targets.len() {
                        let slot = &mut out[o + 1 + k / 2];
                        if k.is_multiple_of(2) {
                            slot.x = t as f32;
                            slot.y = *w;
                        } else {
                            slot.z = t as f32;
                            slot.w = *w;
                        }
                        k += 1;
                    }
                }
                out[o] = Vec4::new(k as f32, 0.0, 0.0, 0.0);
            }
        }
        out[..4].copy_from_slice(&world.to_cols_array_2d().map(Vec4::from));
        out[4] = Vec4::new(
            dq as u32 as f32,
            (!uniform) as u32 as f32,
            stretched as u32 as f32,
            0.0,
        );
    }
}
