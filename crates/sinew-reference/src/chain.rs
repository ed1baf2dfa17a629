//! The whole reference chain for a model at a time: [`crate::sample`] → [`crate::pose`] →
//! [`crate::skin`], every step in f64 and none from the runtime, with results rounded to f32
//! for comparison with a runtime `Character`.

use glam::{DMat4, Mat4};
use sinew::{Model, Transform};

use crate::pose::{palettes, to_root};
use crate::sample::pose_at;
use crate::skin::{Skinned, skin_mesh};

/// One evaluated pose of the reference chain.
pub struct Reference {
    /// Local transforms, one per bone.
    pub locals: Vec<Transform>,
    /// To-root (model-space) matrices, one per bone.
    pub to_root: Vec<Mat4>,
    /// Skinning matrices per skin, one per joint.
    pub palettes: Vec<Vec<Mat4>>,
    /// Skinned vertices per mesh (node-placed meshes in their node's space, as a runtime
    /// `Character` gives them).
    pub skinned: Vec<Skinned>,
}

/// Clip `clip` of `m` (or the rest pose) at `t`, through the reference chain.
pub fn evaluate(m: &Model, clip: Option<usize>, t: f32, normalize: bool) -> Reference {
    let locals = match clip {
        Some(c) => pose_at(&m.clips[c], &m.skeleton.rest, t),
        None => m.skeleton.rest.clone(),
    };
    from_locals(m, locals, normalize)
}

/// The reference chain from given local transforms.
pub fn from_locals(m: &Model, locals: Vec<Transform>, normalize: bool) -> Reference {
    let model = to_root(&m.skeleton.parents, &locals);
    let pal = palettes(m, &model);
    let skinned = m
        .meshes
        .iter()
        .map(|mesh| {
            let palette: Vec<DMat4> = match (mesh.skin, mesh.node) {
                (Some(s), Some(node)) => {
                    let to_mesh = model[node].inverse();
                    pal[s].iter().map(|p| to_mesh * *p).collect()
                }
                (Some(s), None) => pal[s].clone(),
                (None, _) => Vec::new(),
            };
            skin_mesh(&palette, mesh, normalize)
        })
        .collect();
    Reference {
        locals,
        to_root: model.iter().map(DMat4::as_mat4).collect(),
        palettes: pal
            .iter()
            .map(|p| p.iter().map(DMat4::as_mat4).collect())
            .collect(),
        skinned,
    }
}
