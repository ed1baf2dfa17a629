//! File formats for sinew: the book's M3D text format (read and write, lossless) and
//! glTF 2.0 (import `.gltf`/`.glb`, export `.glb`).
//!
//! Loaders produce a [`sinew::Model`] in the file's own coordinate system; nothing is
//! converted silently. Parse errors name the file, line and column and what was expected.

pub mod convert;
pub mod file;
pub mod gltf;
pub mod m3d;
pub mod texture;

pub use gltf::{GltfError, read_gltf, read_gltf_file, write_glb, write_glb_file};
pub use m3d::{M3dError, read_m3d, read_m3d_file, write_m3d, write_m3d_file};
