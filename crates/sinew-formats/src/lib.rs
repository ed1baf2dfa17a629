//! File formats for sinew: the book's M3D text format ([`m3d`], read and written losslessly),
//! glTF 2.0 ([`gltf`]: `.gltf` and `.glb` read, `.glb` written), BVH motion capture ([`bvh`],
//! read and written), sinew's `.snw` runtime file ([`snw`], read in place and written), and
//! texture decoding (PNG, JPEG, DDS with BC1–BC7: [`texture`]) and a model's textures found
//! and decoded ([`load_textures`]), and pose specs, a layer stack
//! in JSON ([`pose_spec`]).
//!
//! One shape for every format: `read_X(file, input, …)` (the name errors give first, then the
//! bytes or text) and `read_X_file(path)`; `write_X(model, …)` returning the bytes or text,
//! with `notes: &mut Notes` where the format changes or leaves something out, and
//! `write_X_file(model, …, path)` writing atomically. [`load`] and [`save`] pick the format by
//! extension; a load's notes are the model's `warnings`, a save's are [`Saved::notes`].
//! Loaders produce a [`sinew::Model`] in the file's own coordinate system; nothing is
//! converted silently. Errors name the file and the place (line and column, byte offset or
//! JSON path) and what was expected, and keep their source error.
//!
//! ```
//! // Writing then reading gives the same keys and vertices back (M3D stores no bone names).
//! let model = sinew_offline::demo::build();
//! let text = sinew_formats::write_m3d(&model)?;
//! let back = sinew_formats::read_m3d("demo.m3d", text.as_bytes())?;
//! assert_eq!(back.skeleton.parents, model.skeleton.parents);
//! assert_eq!(back.clips, model.clips);
//! assert_eq!(*back.meshes[0].positions, *model.meshes[0].positions);
//! # Ok::<(), sinew_formats::M3dError>(())
//! ```
//! Files by path, the format picked by the extension ([`load`], [`save`]; textures and
//! buffers are read only from beside the file):
//! ```no_run
//! let fox = sinew_formats::load("Fox.glb")?;
//! let soldier = sinew_formats::load("soldier.m3d")?;
//! sinew_formats::save(&fox, "fox.m3d")?; // converted: winding, facing, files beside it
//! # Ok::<(), sinew_formats::FormatError>(())
//! ```
//!
//! Cargo features (all on by default): `gltf`, `bvh`, `snw` and `textures` (PNG, JPEG and
//! DDS decoding, [`texture`]); M3D is always built, so an M3D-only user builds neither glTF
//! nor image decoding (`default-features = false`).

#![warn(missing_docs)]

#[cfg(feature = "bvh")]
pub mod bvh;
pub mod convert;
#[cfg(feature = "fbx")]
pub mod fbx;
pub mod file;
pub mod format;
#[cfg(feature = "gltf")]
pub mod gltf;
pub mod graph_file;
pub mod m3d;
#[cfg(feature = "textures")]
pub mod model_textures;
pub mod pose_spec;
#[cfg(feature = "snw")]
pub mod snw;
mod temp_files;
#[cfg(feature = "textures")]
pub mod texture;

/// What a load or a save changed, computed or left out, one sentence each: every writer's
/// `notes`, [`Saved::notes`], `load_textures`'s notes; a load's are the model's `warnings`.
pub type Notes = Vec<String>;

#[cfg(feature = "bvh")]
pub use bvh::{BvhError, BvhErrorKind, read_bvh, read_bvh_file, write_bvh, write_bvh_file};
#[cfg(feature = "fbx")]
pub use fbx::{FbxError, FbxErrorKind, FbxOptions, read_fbx, read_fbx_file, read_fbx_with};
pub use format::{Format, FormatError, Saved, load, load_rig, save};
#[cfg(feature = "gltf")]
pub use gltf::{GltfError, GltfErrorKind, read_gltf, read_gltf_file, write_glb, write_glb_file};
pub use m3d::{M3dError, M3dErrorKind, read_m3d, read_m3d_file, write_m3d, write_m3d_file};
#[cfg(feature = "textures")]
pub use model_textures::load_textures;
#[cfg(feature = "snw")]
pub use snw::{Snw, SnwError, SnwErrorKind, read_snw, read_snw_file, write_snw, write_snw_file};
