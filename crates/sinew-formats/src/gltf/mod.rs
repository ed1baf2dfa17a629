//! glTF 2.0: import `.gltf` (embedded or external buffers) and `.glb`, export `.glb`.
//!
//! The skeleton holds every node (reordered parents-first; `Model::bone_nodes` maps back).
//! Each skin keeps its joints and inverse bind matrices (identity when absent). Each
//! triangle primitive of a mesh node becomes one [`sinew::Mesh`] placed at that node: its
//! skinned result is in the node's space, `inverse(meshWorld) * jointWorld * IBM * v`, as the
//! glTF spec defines (the mesh node's own transform cancels out). Animations keep their
//! samplers' interpolation (LINEAR, STEP, CUBICSPLINE). Morph targets (dense or sparse
//! accessors, with `targetNames`) and default weights go to [`sinew::Mesh::morph_targets`];
//! `weights` channels become [`sinew::Clip::morph`] channels of the node. The model is right-handed ([`sinew::Handedness::Right`]).

mod accessor;
mod animation;
mod export;
mod import;
mod materials;
mod mesh;
mod morph;
mod nodes;
mod parse;
mod repair;

pub use export::{write_glb, write_glb_file};
pub use import::{read_gltf, read_gltf_file};

/// What kind of glTF error (each carries the detail for the message).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GltfErrorKind {
    /// Not JSON or not a GLB container as the format lays it out.
    #[error("{0}")]
    Syntax(String),
    /// Valid JSON that breaks the glTF spec or what sinew needs of it.
    #[error("{0}")]
    Invalid(String),
    /// Larger or more than sinew reads (vertex, byte and count limits).
    #[error("{0}")]
    Limit(String),
    /// A feature sinew does not handle (yet), or a model glTF cannot hold.
    #[error("{0}")]
    Unsupported(String),
    /// A file reference that leaves the model's folder.
    #[error("{0}")]
    Outside(String),
    /// A file could not be read or written.
    #[error("{0}")]
    Io(#[source] crate::file::IoFailure),
    /// The model read or to write is inconsistent.
    #[error("{0}")]
    Model(Box<sinew::ModelError>),
}

/// A glTF error: the file, where in it (a JSON pointer such as `/accessors/3`, or a byte
/// offset), and what was expected.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("{}", crate::file::at_path(file, path, kind))]
pub struct GltfError {
    /// The file (or name) the data came from.
    pub file: String,
    /// JSON pointer or `byte N`; empty when not tied to a place.
    pub path: String,
    /// What is wrong.
    pub kind: GltfErrorKind,
}

impl GltfError {
    /// An [`GltfErrorKind::Invalid`] error at `path`.
    pub(crate) fn new(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        Self::of(file, path, GltfErrorKind::Invalid(message.into()))
    }

    /// An error of `kind` at `path`.
    pub(crate) fn of(file: &str, path: impl Into<String>, kind: GltfErrorKind) -> Self {
        Self {
            file: file.to_string(),
            path: path.into(),
            kind,
        }
    }
}
