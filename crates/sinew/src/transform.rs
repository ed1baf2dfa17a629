//! Translation / rotation / scale transforms (a bone's local, to-parent transform).

use glam::{Mat4, Quat, Vec3};

/// A local (to-parent) transform; as a matrix it is `T * R * S` (column vectors).
///
/// The rotation is used as stored: it is not normalised (the book's and three.js's
/// behaviour), so a slightly non-unit quaternion gives a slightly scaled matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation, in the parent's space.
    pub translation: Vec3,
    /// Rotation (x, y, z, w), applied after scale.
    pub rotation: Quat,
    /// Scale along the bone's own axes, applied first.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// The matrix `T * R * S` (column vectors; maps bone space to parent space).
    ///
    /// Equal to the book's `XMMatrixAffineTransformation(S, 0, Q, T)` (row-vector `S · R · T`).
    #[inline]
    pub fn to_mat4(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// Decomposes an affine matrix `T * R * S` (no shear) into a transform.
    pub fn from_mat4(m: &Mat4) -> Self {
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        Self {
            translation,
            rotation,
            scale,
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.translation.is_finite() && self.rotation.is_finite() && self.scale.is_finite()
    }
}
