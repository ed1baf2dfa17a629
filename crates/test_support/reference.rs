//! The reference chain, the tests' oracle: `sample_clip` (plain binary search, `sin`/`atan2`
//! slerp) → `local_to_model` → `skinning_matrices` → `skin_mesh` (one vertex at a time),
//! with no runtime forms ([`sinew::Rig`], cursors, `FastSkin`) involved.

#![allow(dead_code)]

use glam::Mat4;
use sinew::Model;
use sinew::pose::{local_to_model, skinning_matrices};
use sinew::sample::sample_clip;
use sinew::skin::{SkinnedVertices, skin_mesh};
use sinew::transform::Transform;

/// One evaluated pose of the reference chain.
pub struct Reference {
    /// Local transforms.
    pub locals: Vec<Transform>,
    /// To-root matrices.
    pub model: Vec<Mat4>,
    /// Palette per skin.
    pub palettes: Vec<Vec<Mat4>>,
    /// Skinned vertices per mesh (node-placed meshes in their node's space, as `Frame`).
    pub skinned: Vec<SkinnedVertices>,
}

/// Clip `clip` (or the rest pose) of `m` at `t`, through the reference chain.
pub fn evaluate(m: &Model, clip: Option<usize>, t: f32, normalize: bool) -> Reference {
    let mut locals = m.skeleton.rest.clone();
    if let Some(c) = clip {
        sample_clip(&m.clips[c], &m.skeleton.rest, t, &mut locals).unwrap();
    }
    from_locals(m, locals, normalize)
}

/// The reference chain from given local transforms.
pub fn from_locals(m: &Model, locals: Vec<Transform>, normalize: bool) -> Reference {
    let mut model = vec![Mat4::IDENTITY; locals.len()];
    local_to_model(&m.skeleton.parents, &locals, Mat4::IDENTITY, &mut model).unwrap();
    let palettes: Vec<Vec<Mat4>> = m
        .skins
        .iter()
        .map(|s| {
            let mut p = vec![Mat4::IDENTITY; s.joints.len()];
            skinning_matrices(&model, &s.joints, &s.inverse_binds, &mut p).unwrap();
            p
        })
        .collect();
    let skinned = m
        .meshes
        .iter()
        .map(|mesh| {
            let mut out = SkinnedVertices::for_mesh(mesh);
            let palette: Vec<Mat4> = match (mesh.skin, mesh.node) {
                (Some(s), Some(node)) => {
                    let to_mesh = model[node].inverse();
                    palettes[s].iter().map(|p| to_mesh * *p).collect()
                }
                (Some(s), None) => palettes[s].clone(),
                (None, _) => Vec::new(),
            };
            skin_mesh(&palette, mesh, normalize, &mut out).unwrap();
            out
        })
        .collect();
    Reference {
        locals,
        model,
        palettes,
        skinned,
    }
}
