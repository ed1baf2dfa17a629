//! Blending jobs: mixing local poses (e.g. cross-fading two clips).

use crate::error::{JobError, check_len};
use crate::sample::{lerp, slerp};
use crate::transform::Transform;

/// `out = (1 - w) * a + w * b` per bone: lerp translation and scale, shortest-arc slerp
/// rotation, renormalised. Local (to-parent) poses of the same skeleton. Allocates nothing.
pub fn blend_poses(
    a: &[Transform],
    b: &[Transform],
    w: f32,
    out: &mut [Transform],
) -> Result<(), JobError> {
    check_len("blend_poses b", a.len(), b.len())?;
    check_len("blend_poses output", a.len(), out.len())?;
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = Transform {
            translation: lerp(x.translation, y.translation, w),
            rotation: slerp(x.rotation, y.rotation, w).normalize(),
            scale: lerp(x.scale, y.scale, w),
        };
    }
    Ok(())
}
