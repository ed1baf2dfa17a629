//! A whole character: skeleton, skins, meshes, materials and clips, as loaders produce it.

use glam::{Mat4, Vec3, Vec4};
use thiserror::Error;

use crate::clip::{Clip, ClipError};
use crate::mesh::Mesh;
use crate::mesh::MeshError;
use crate::skeleton::{Skeleton, SkeletonError};

/// The coordinate system a model's numbers are in (loaders never convert silently).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Handedness {
    /// Left-handed, +Y up: M3D / Direct3D, drawn as the book draws it.
    #[default]
    Left,
    /// Right-handed, +Y up, metres: glTF.
    Right,
}

/// Surface description (the book's material, with glTF's extras mapped onto it).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Material name.
    pub name: String,
    /// Diffuse albedo (rgb, a); M3D stores rgb and a is 1.
    pub diffuse: Vec4,
    /// Fresnel reflectance at normal incidence (R0).
    pub fresnel_r0: Vec3,
    /// Roughness in [0, 1].
    pub roughness: f32,
    /// Alpha-tested ("clip") material.
    pub alpha_clip: bool,
    /// The M3D `MaterialTypeName` (informational; "Skinned" in the book).
    pub kind: String,
    /// Diffuse (base colour) texture file name, as written in the file.
    pub diffuse_map: Option<String>,
    /// Tangent-space normal map file name, as written in the file.
    pub normal_map: Option<String>,
    /// glTF metalness in [0, 1] (0 for M3D).
    pub metallic: f32,
    /// glTF metallic-roughness texture (blue = metal, green = roughness).
    pub metallic_roughness_map: Option<String>,
    /// Alpha below this is discarded when `alpha_clip` is set (glTF MASK cutoff).
    pub alpha_cutoff: f32,
    /// Alpha-blended (glTF BLEND).
    pub alpha_blend: bool,
    /// Draw both faces.
    pub double_sided: bool,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            name: String::new(),
            diffuse: Vec4::ONE,
            fresnel_r0: Vec3::splat(0.05),
            roughness: 0.5,
            alpha_clip: false,
            kind: "Skinned".into(),
            diffuse_map: None,
            normal_map: None,
            metallic: 0.0,
            metallic_roughness_map: None,
            alpha_cutoff: 0.5,
            alpha_blend: false,
            double_sided: false,
        }
    }
}

/// What a file says about itself, which conversions must keep: the attribution a licence
/// such as CC-BY requires, and free-form data for other tools.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Asset {
    /// Copyright and attribution (glTF `asset.copyright`).
    pub copyright: Option<String>,
    /// Application data (glTF `asset.extras`), as JSON text.
    pub extras: Option<String>,
}

/// An encoded image carried inside the model file (glTF); materials name it by `name`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Image {
    /// The name materials use for it (the glTF URI or a generated `imageN.ext`).
    pub name: String,
    /// MIME type: `image/png` or `image/jpeg`.
    pub mime: String,
    /// The encoded file bytes.
    pub bytes: Vec<u8>,
}

/// A decoded texture, ready for a GPU: RGBA8 rows, top to bottom; optionally also its
/// BC-compressed blocks, for adapters that sample BC textures as they are.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DecodedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
    /// `(1 | 3 | 5, blocks)`: the BC1/BC3/BC5 blocks of the same image.
    pub bc: Option<(u8, Vec<u8>)>,
    /// BC blocks of mip levels 1, 2, … as the file stores them (empty: none stored).
    pub bc_mips: Vec<Vec<u8>>,
}

/// Decoded textures by the name materials use (`diffuse_map`, `normal_map`); images shared
/// by several names are decoded once and shared.
pub type Textures = std::collections::HashMap<String, std::sync::Arc<DecodedImage>>;

/// A skin: the joints (bones) a mesh's vertex joint indices refer to, and their inverse binds.
///
/// `inverse_binds[j]` maps bind-pose model space to the bone space of `joints[j]` (column
/// vectors): the M3D "BoneOffset", glTF's inverseBindMatrices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skin {
    /// Skin name.
    pub name: String,
    /// Bone index (into the skeleton) of each joint.
    pub joints: Vec<usize>,
    /// Inverse bind matrix of each joint.
    pub inverse_binds: Vec<Mat4>,
}

/// What is wrong with a skin.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SkinError {
    /// Joint and inverse-bind counts differ.
    #[error("{joints} joints but {inverse_binds} inverse bind matrices")]
    Counts {
        /// Joints.
        joints: usize,
        /// Inverse bind matrices.
        inverse_binds: usize,
    },
    /// A joint names a bone past the skeleton's end.
    #[error("joint bone {joint} >= bone count {bones}")]
    JointOutOfRange {
        /// The joint's bone.
        joint: usize,
        /// Bones in the skeleton.
        bones: usize,
    },
    /// An inverse bind matrix has NaN or infinite entries.
    #[error("an inverse bind matrix is not finite")]
    NotFinite,
    /// An inverse bind matrix has an entry so large that palettes made from it overflow.
    #[error(
        "inverse bind matrix {joint} has an entry of {entry:e} (at most {MAX_BIND_ENTRY:e} in size)"
    )]
    TooLarge {
        /// The matrix's joint (index in the skin).
        joint: usize,
        /// The entry.
        entry: f32,
    },
}

/// Largest size of an inverse bind matrix entry: its products with poses stay finite in f32.
pub const MAX_BIND_ENTRY: f32 = 1e12;

/// Why a model's parts do not fit together.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// The skeleton is invalid.
    #[error("skeleton: {0}")]
    Skeleton(#[from] SkeletonError),
    /// A skin is inconsistent.
    #[error("skin {index} ('{name}'): {problem}")]
    Skin {
        /// Skin index.
        index: usize,
        /// Skin name.
        name: String,
        /// What is wrong.
        problem: SkinError,
    },
    /// A mesh is inconsistent.
    #[error("mesh {index} ('{name}'): {problem}")]
    Mesh {
        /// Mesh index.
        index: usize,
        /// Mesh name.
        name: String,
        /// What is wrong, and where in the mesh.
        problem: MeshError,
    },
    /// A clip is inconsistent.
    #[error("clip {index}: {problem}")]
    Clip {
        /// Clip index.
        index: usize,
        /// What is wrong, and where in the clip.
        problem: ClipError,
    },
}

/// A character: one skeleton, the skins binding meshes to it, materials and clips.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Model {
    /// The coordinate system of every position, normal and matrix in the model.
    pub handedness: Handedness,
    /// The bone hierarchy (for glTF: every node).
    pub skeleton: Skeleton,
    /// Skins (M3D: exactly one, over every bone, with the file's offsets).
    pub skins: Vec<Skin>,
    /// Meshes in bind pose (M3D: exactly one).
    pub meshes: Vec<Mesh>,
    /// Materials referenced by mesh subsets.
    pub materials: Vec<Material>,
    /// Animation clips, in file order (a name may repeat; lookups take the last, as the book).
    pub clips: Vec<Clip>,
    /// Images embedded in the file (glTF), referenced by material map names.
    pub images: Vec<Image>,
    /// glTF node index of each bone (empty for formats without nodes).
    pub bone_nodes: Vec<usize>,
    /// What the loader skipped or changed, one line each (shown by `sinew info`).
    pub warnings: Vec<String>,
    /// What the file says about itself (attribution), kept through conversions.
    pub asset: Asset,
    /// Metres per model unit where the file says (glTF: 1; FBX: its unit scale, e.g. 0.01
    /// for centimetres); `None` where the format does not say (M3D, BVH).
    pub unit_meters: Option<f32>,
}

impl Model {
    /// Checks that every part fits the others: skeleton order, skin joints, mesh ranges,
    /// clip track counts and key times.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.skeleton.validate()?;
        let bones = self.skeleton.len();
        for (index, s) in self.skins.iter().enumerate() {
            let err = |problem: SkinError| ModelError::Skin {
                index,
                name: s.name.clone(),
                problem,
            };
            if s.joints.len() != s.inverse_binds.len() {
                return Err(err(SkinError::Counts {
                    joints: s.joints.len(),
                    inverse_binds: s.inverse_binds.len(),
                }));
            }
            if let Some(j) = s.joints.iter().find(|j| **j >= bones) {
                return Err(err(SkinError::JointOutOfRange { joint: *j, bones }));
            }
            if !s.inverse_binds.iter().all(|m| m.is_finite()) {
                return Err(err(SkinError::NotFinite));
            }
            for (joint, m) in s.inverse_binds.iter().enumerate() {
                let entry = m
                    .to_cols_array()
                    .into_iter()
                    .fold(0.0f32, |a, x| if x.abs() > a.abs() { x } else { a });
                if entry.abs() > MAX_BIND_ENTRY {
                    return Err(err(SkinError::TooLarge { joint, entry }));
                }
            }
        }
        for (index, m) in self.meshes.iter().enumerate() {
            let err = |problem: MeshError| ModelError::Mesh {
                index,
                name: m.name.clone(),
                problem,
            };
            let joint_count = match m.skin {
                Some(s) => self
                    .skins
                    .get(s)
                    .ok_or_else(|| err(MeshError::NoSuchSkin(s)))?
                    .joints
                    .len(),
                None if m.is_skinned() => return Err(err(MeshError::JointsWithoutSkin)),
                None => 0,
            };
            if let Some(node) = m.node.filter(|&n| n >= bones) {
                return Err(err(MeshError::NodeOutOfRange { node, bones }));
            }
            m.validate(joint_count, self.materials.len()).map_err(err)?;
        }
        for (index, c) in self.clips.iter().enumerate() {
            c.validate(bones)
                .map_err(|problem| ModelError::Clip { index, problem })?;
        }
        Ok(())
    }

    /// Index of a clip by name (the last one with that name, as the book's hash map keeps),
    /// or by a decimal index.
    pub fn find_clip(&self, name_or_index: &str) -> Option<usize> {
        if let Some(i) = self.clips.iter().rposition(|c| c.name == name_or_index) {
            return Some(i);
        }
        name_or_index
            .parse::<usize>()
            .ok()
            .filter(|i| *i < self.clips.len())
    }

    /// Total vertex count over all meshes.
    pub fn vertex_count(&self) -> usize {
        self.meshes.iter().map(Mesh::vertex_count).sum()
    }

    /// Total triangle count over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(Mesh::triangle_count).sum()
    }
}
