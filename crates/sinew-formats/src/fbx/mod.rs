//! FBX import (binary and ASCII, FBX 5.0 through 7.7) through [ufbx](https://ufbx.github.io),
//! the parser made for it, into a [`sinew::Model`].
//!
//! - **Nodes and bones.** Every node of the scene is a bone, parents first, with ufbx's root
//!   node as bone 0 (it carries the axis conversion). Maya's segment-scale compensation and
//!   scale inheritance become plain TRS nodes (ufbx's helper nodes), so that to-root is the
//!   product of local transforms. The rest pose is each node's transform as saved.
//! - **Meshes.** Each mesh is placed once per node that instances it ([`sinew::Mesh::node`]),
//!   triangulated, one vertex per polygon corner (positions, normals, UVs with V flipped to
//!   the top-left origin, tangents computed where there are UVs), its faces grouped by
//!   material into subsets. A rigid mesh's positions include the node's geometry transform
//!   (pivot offsets); a skinned one keeps its geometry-space vertices.
//! - **Skins** come from each skin deformer's clusters: a joint per cluster, its inverse
//!   bind the cluster's geometry-to-bone matrix (the bind pose the file records, not the
//!   current one), up to eight influences a vertex.
//! - **Materials**: base colour, roughness, metalness, base-colour and normal textures;
//!   embedded images go to [`sinew::Model::images`], external ones are named by their file
//!   name, found beside the model (never outside its folder).
//! - **Animation**: every animation stack becomes a clip, baked by ufbx at the file's frame
//!   rate with key reduction that keeps the file's pose at every frame.
//! - **Units and axes**: the model is right-handed and Y up ([`sinew::Handedness::Right`]);
//!   a Z-up file is turned on its root node. Lengths stay in the file's unit, said in
//!   [`sinew::Model::warnings`] with the file's axes and frame rate. [`FbxOptions`] keeps
//!   the file's axes instead.
//!
//! ```no_run
//! let model = sinew_formats::read_fbx_file(std::path::Path::new("character.fbx"))?;
//! println!("{} bones, {} clips", model.skeleton.len(), model.clips.len());
//! # Ok::<(), sinew_formats::FbxError>(())
//! ```

mod animation;
mod locate;
mod materials;
mod mesh;
mod morph;
mod nodes;
mod scene;

use std::path::Path;

pub use scene::{FbxOptions, parse_fbx_only, read_fbx, read_fbx_file, read_fbx_with};

/// Most vertices (polygon corners, counting each instance) one FBX model may hold.
pub const MAX_FBX_VERTICES: usize = 1 << 25;

/// Most nodes (bones) one FBX model may hold.
pub const MAX_FBX_NODES: usize = 1 << 16;

/// What kind of FBX error (each carries the detail for the message).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FbxErrorKind {
    /// ufbx could not parse the file (its message, with the place it gives).
    #[error("{0}")]
    Parse(String),
    /// Larger or more than sinew reads (file size, vertex, node and influence limits).
    #[error("{0}")]
    Limit(String),
    /// The scene breaks what sinew needs of it.
    #[error("{0}")]
    Invalid(String),
    /// The file could not be read.
    #[error("{0}")]
    Io(#[source] crate::file::IoFailure),
    /// The model read is inconsistent.
    #[error("{0}")]
    Model(Box<sinew::ModelError>),
}

/// An FBX error: the file, where in it (a node path such as `RootNode/Hips/Spine`, a mesh
/// or an animation stack; empty for the whole file), and what was expected.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("{}", crate::file::at_path(file, path, kind))]
pub struct FbxError {
    /// The file (or name) the data came from.
    pub file: String,
    /// Where in the scene; empty when not tied to a place.
    pub path: String,
    /// What is wrong.
    pub kind: FbxErrorKind,
}

impl FbxError {
    /// An error of `kind` at `path` of `file`.
    pub(crate) fn of(file: &str, path: impl Into<String>, kind: FbxErrorKind) -> Self {
        Self {
            file: file.to_string(),
            path: path.into(),
            kind,
        }
    }

    /// A [`FbxErrorKind::Limit`] error at `path`.
    pub(crate) fn limit(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        Self::of(file, path, FbxErrorKind::Limit(message.into()))
    }

    /// A [`FbxErrorKind::Invalid`] error at `path`.
    pub(crate) fn invalid(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        Self::of(file, path, FbxErrorKind::Invalid(message.into()))
    }
}

/// The name of `path`'s file, for messages.
fn display(path: &Path) -> String {
    path.display().to_string()
}
