//! Default settings for a model: in metres where the model is plausibly in metres, else
//! scaled to its height.

use glam::Mat4;

use super::Settings;
use sinew::model::{Handedness, Model};

/// The model's height in its own units: the vertical (+Y) extent of its meshes in the rest
/// pose (skinned vertices placed by their first joint), or of the skeleton without a mesh;
/// 1.8 where there is nothing to measure.
pub fn height(model: &Model) -> f32 {
    let mut to_root = vec![Mat4::IDENTITY; model.skeleton.len()];
    let _ = sinew::pose::local_to_model(
        &model.skeleton.parents,
        &model.skeleton.rest,
        Mat4::IDENTITY,
        &mut to_root,
    );
    let (mut lo, mut hi) = (f32::MAX, f32::MIN);
    for m in &model.meshes {
        let skin = m.skin.and_then(|s| model.skins.get(s));
        for (v, p) in m.positions.iter().enumerate() {
            let place = match (skin, m.joints.get(v)) {
                (Some(s), Some(j)) => s
                    .joints
                    .get(j[0] as usize)
                    .and_then(|&b| Some(*to_root.get(b)? * *s.inverse_binds.get(j[0] as usize)?)),
                _ => m.node.and_then(|n| to_root.get(n).copied()),
            };
            let y = place.unwrap_or(Mat4::IDENTITY).transform_point3(*p).y;
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if lo > hi {
        for m in &to_root {
            lo = lo.min(m.w_axis.y);
            hi = hi.max(m.w_axis.y);
        }
    }
    if lo < hi { hi - lo } else { 1.8 }
}

/// Whether the model is taken to be in metres: glTF (which is) of a plausible height, 5 cm
/// to 20 m. M3D has no unit, and glTF models far outside that (Fox.glb is about 150 units
/// long: centimetres) are scaled by their height instead.
pub fn in_metres(model: &Model) -> bool {
    model.handedness == Handedness::Right && (0.05..=20.0).contains(&height(model))
}

impl Settings {
    /// The settings for `model`: the metre defaults where [`in_metres`], otherwise
    /// [`Settings::for_height`] of its [`height`] (as if it were 1.8 m tall).
    pub fn for_model(model: &Model) -> Self {
        if in_metres(model) {
            Self::default()
        } else {
            Self::for_height(height(model))
        }
    }
}
