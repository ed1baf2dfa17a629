//! glTF 2.0: import `.gltf` (embedded or external buffers) and `.glb`, export `.glb`.
//!
//! The skeleton holds every node (reordered parents-first; `Model::bone_nodes` maps back).
//! Each skin keeps its joints and inverse bind matrices (identity when absent). Each
//! triangle primitive of a mesh node becomes one [`sinew::Mesh`] placed at that node: its
//! skinned result is in the node's space, `inverse(meshWorld) * jointWorld * IBM * v`, as the
//! glTF spec defines (the mesh node's own transform cancels out). Animations keep their
//! samplers' interpolation (LINEAR, STEP, CUBICSPLINE); morph-weight channels are reported in
//! `Model::warnings` and skipped. The model is right-handed ([`sinew::Handedness::Right`]).

mod accessor;
mod export;
mod import;
mod parse;
mod repair;

use std::fmt;

pub use export::{write_glb, write_glb_file};
pub use import::{read_gltf, read_gltf_file};

/// A glTF error: the file, where in it (a JSON pointer such as `/accessors/3`, or a byte
/// offset), and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GltfError {
    /// The file (or name) the data came from.
    pub file: String,
    /// JSON pointer or `byte N`; empty when not tied to a place.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl GltfError {
    pub(crate) fn new(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            path: path.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for GltfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.path, self.message)
        }
    }
}

impl std::error::Error for GltfError {}
