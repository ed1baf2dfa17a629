//! Loading and saving a model by its file name: the extension picks the format (`.m3d`,
//! `.gltf`/`.glb`, `.bvh`, `.snw`), and saving converts conventions where the format needs
//! them ([`crate::convert`]), writing each file through a temporary file and a rename.
//!
//! ```no_run
//! let fox = sinew_formats::load("Fox.glb")?;
//! let saved = sinew_formats::save(&fox, "fox.m3d")?;
//! for note in &saved.notes {
//!     eprintln!("note: {note}"); // what the conversion changed or computed
//! }
//! # Ok::<(), sinew_formats::FormatError>(())
//! ```
//!
//! Formats are cargo features of this crate (all on by default): `gltf`, `bvh`, `snw`, and
//! `textures` (image and DDS decoding); M3D is always there. A format left out is an error
//! naming the feature.

use std::path::{Path, PathBuf};

use sinew::{Handedness, Model};

use crate::M3dError;
use crate::convert::ConvertError;

/// A model file format, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// The book's text format (`.m3d`).
    M3d,
    /// glTF 2.0 (`.gltf` read, `.glb` read and written).
    Gltf,
    /// Biovision Hierarchy motion capture (`.bvh`).
    Bvh,
    /// sinew's binary runtime file (`.snw`).
    Snw,
    /// Autodesk FBX (`.fbx`, binary or ASCII; read only).
    Fbx,
}

impl Format {
    /// The format `path`'s extension names (case-insensitive).
    pub fn of(path: &Path) -> Result<Self, FormatError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let bad = |what: String| FormatError::Format {
            path: path.display().to_string(),
            what,
        };
        Ok(match ext.as_str() {
            "m3d" => Format::M3d,
            "gltf" | "glb" => Format::Gltf,
            "bvh" => Format::Bvh,
            "snw" => Format::Snw,
            "fbx" => Format::Fbx,
            "" => {
                return Err(bad(
                    "the file name has no extension to tell its format (expected .m3d, .gltf, .glb, .fbx, .snw or .bvh)".into(),
                ));
            }
            other => {
                return Err(bad(format!(
                    "unknown model format '.{other}' (expected .m3d, .gltf, .glb, .fbx, .snw or .bvh)"
                )));
            }
        })
    }
}

/// Why a model could not be loaded or saved by path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FormatError {
    /// The extension names no format, or one this build leaves out.
    #[error("{path}: {what}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        what: String,
    },
    /// An M3D file's error.
    #[error(transparent)]
    M3d(#[from] M3dError),
    /// A glTF file's error.
    #[cfg(feature = "gltf")]
    #[error(transparent)]
    Gltf(#[from] crate::GltfError),
    /// A BVH file's error.
    #[cfg(feature = "bvh")]
    #[error(transparent)]
    Bvh(#[from] crate::BvhError),
    /// A `.snw` file's error.
    #[cfg(feature = "snw")]
    #[error(transparent)]
    Snw(#[from] crate::SnwError),
    /// An FBX file's error.
    #[cfg(feature = "fbx")]
    #[error(transparent)]
    Fbx(#[from] crate::FbxError),
    /// The model cannot be played: its parts do not fit together.
    #[error("{path}: {source}")]
    Rig {
        /// The file.
        path: String,
        /// Why.
        source: sinew::RigError,
    },
    /// The model does not fit the format, even converted.
    #[error("{path}: {source}")]
    Convert {
        /// The file.
        path: String,
        /// Why.
        source: ConvertError,
    },
    /// The model holds nothing the format can store (a BVH needs a clip).
    #[error("{path}: {what}")]
    Unsupported {
        /// The file.
        path: String,
        /// What is missing.
        what: String,
    },
}

/// What [`save`] wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Saved {
    /// Vertices in the file.
    pub vertices: usize,
    /// Bones in the file.
    pub bones: usize,
    /// Clips in the file.
    pub clips: usize,
    /// What the conversion changed, computed or left out, one line each.
    pub notes: crate::Notes,
    /// Files written beside it (an M3D file's textures and asset file).
    pub files: Vec<PathBuf>,
}

impl Saved {
    fn of(m: &Model) -> Self {
        Self {
            vertices: m.vertex_count(),
            bones: m.skeleton.len(),
            clips: m.clips.len(),
            ..Self::default()
        }
    }
}

fn missing(path: &Path, feature: &str) -> FormatError {
    FormatError::Format {
        path: path.display().to_string(),
        what: format!("this build of sinew-formats leaves out the '{feature}' feature"),
    }
}

/// Loads the model at `path`, by its extension; what the loader skipped or assumed is in
/// `model.warnings`. A `.snw` file's clips are decoded (use [`crate::read_snw_file`] to
/// keep them compressed).
pub fn load(path: impl AsRef<Path>) -> Result<Model, FormatError> {
    let path = path.as_ref();
    match Format::of(path)? {
        Format::M3d => Ok(crate::read_m3d_file(path)?),
        #[cfg(feature = "gltf")]
        Format::Gltf => Ok(crate::read_gltf_file(path)?),
        #[cfg(feature = "bvh")]
        Format::Bvh => Ok(crate::read_bvh_file(path)?),
        #[cfg(feature = "snw")]
        Format::Snw => Ok(crate::read_snw_file(path)?.model_with_clips()),
        #[cfg(feature = "fbx")]
        Format::Fbx => Ok(crate::read_fbx_file(path)?),
        #[allow(unreachable_patterns)]
        f => Err(missing(path, feature_of(f))),
    }
}

/// Loads the model at `path` (by extension, as [`load`]) and builds its runtime form: a
/// `.snw` file's rig samples its compressed clips in place (the model's clips are decoded from
/// them once, for their names and ranges); any other file's rig plays the model's keys.
pub fn load_rig(path: impl AsRef<Path>) -> Result<(Model, sinew::Rig), FormatError> {
    let path = path.as_ref();
    let rig_error = |source| FormatError::Rig {
        path: path.display().to_string(),
        source,
    };
    #[cfg(feature = "snw")]
    if Format::of(path)? == Format::Snw {
        let snw = crate::read_snw_file(path)?;
        let model = snw.model_with_clips();
        let rig = sinew::Rig::with_compressed(&model, snw.clips).map_err(rig_error)?;
        return Ok((model, rig));
    }
    let model = load(path)?;
    let rig = sinew::Rig::build(&model).map_err(rig_error)?;
    Ok((model, rig))
}

fn feature_of(f: Format) -> &'static str {
    match f {
        Format::M3d => "m3d",
        Format::Gltf => "gltf",
        Format::Bvh => "bvh",
        Format::Snw => "snw",
        Format::Fbx => "fbx",
    }
}

/// Notes the change of conventions when `from` is not `to` (M3D ⇄ glTF: winding and facing).
fn convention(from: Handedness, to: Handedness, notes: &mut Vec<String>) {
    if from != to {
        notes.push(format!(
            "{} -> {}: triangle winding flipped and the model turned 180° about +Y to face {} (see sinew_formats::convert)",
            if from == Handedness::Left { "M3D (left-handed)" } else { "glTF (right-handed)" },
            if to == Handedness::Left { "M3D" } else { "glTF" },
            if to == Handedness::Left { "-Z" } else { "+Z" },
        ));
    }
}

/// Saves `model` as M3D: as it is when M3D holds it, else prepared for M3D; embedded images
/// and the asset file written beside it.
fn save_m3d(model: &Model, path: &Path) -> Result<Saved, FormatError> {
    let mut notes = Vec::new();
    let direct = model.handedness == Handedness::Left && crate::write_m3d(model).is_ok();
    let m3d = if direct {
        model.clone()
    } else {
        convention(model.handedness, Handedness::Left, &mut notes);
        let (m, n) =
            crate::convert::prepare_for_m3d(model).map_err(|source| FormatError::Convert {
                path: path.display().to_string(),
                source,
            })?;
        notes.extend(n);
        m
    };
    let files = crate::m3d::write_m3d_with_files(&m3d, path)?;
    let images = files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e != "json"))
        .count();
    if images > 0 {
        notes.push(format!(
            "{images} embedded images written beside it as files its materials name"
        ));
    }
    if model.asset != sinew::Asset::default() {
        notes.push(format!(
            "the copyright and extras kept in {}",
            crate::m3d::asset_path(path).display()
        ));
    }
    Ok(Saved {
        notes,
        files,
        ..Saved::of(&m3d)
    })
}

/// Saves `model` as a `.glb` (`.gltf` is refused), right-handed.
#[cfg(feature = "gltf")]
fn save_glb(model: &Model, path: &Path) -> Result<Saved, FormatError> {
    let mut notes = Vec::new();
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        return Err(FormatError::Format {
            path: path.display().to_string(),
            what: "sinew writes glTF as .glb (one binary file)".into(),
        });
    }
    convention(model.handedness, Handedness::Right, &mut notes);
    let right = crate::convert::to_right_handed(model);
    notes.extend(crate::write_glb_file(&right, path)?);
    Ok(Saved {
        notes,
        ..Saved::of(&right)
    })
}

/// Saves `model`'s skeleton and first clip as BVH, right-handed.
#[cfg(feature = "bvh")]
fn save_bvh(model: &Model, path: &Path) -> Result<Saved, FormatError> {
    let mut notes = Vec::new();
    if model.clips.is_empty() {
        return Err(FormatError::Unsupported {
            path: path.display().to_string(),
            what: "BVH holds a motion: the model has no clip to write".into(),
        });
    }
    if model.clips.len() > 1 {
        notes.push(format!(
            "BVH holds one motion: clip 0 ('{}') written, {} others left out",
            model.clips[0].name,
            model.clips.len() - 1
        ));
    }
    if !model.meshes.is_empty() {
        notes.push("BVH holds no mesh: the skeleton and its motion only".into());
    }
    convention(model.handedness, Handedness::Right, &mut notes);
    let right = crate::convert::to_right_handed(model);
    notes.extend(crate::write_bvh_file(&right, 0, None, path)?);
    Ok(Saved {
        vertices: 0,
        bones: model.skeleton.len(),
        clips: 1,
        notes,
        files: Vec::new(),
    })
}

/// Saves `model` as a `.snw` file, its clips compressed with the model's settings.
#[cfg(feature = "snw")]
fn save_snw(model: &Model, path: &Path) -> Result<Saved, FormatError> {
    let settings = sinew_offline::compress::Settings::for_model(model);
    let mut clips = Vec::with_capacity(model.clips.len());
    for i in 0..model.clips.len() {
        let (c, _) = sinew_offline::compress::compress(model, i, &settings).map_err(|e| {
            FormatError::Unsupported {
                path: path.display().to_string(),
                what: format!("clip {i} ('{}'): {e}", model.clips[i].name),
            }
        })?;
        clips.push(c);
    }
    let mut runtime = model.clone();
    runtime.clips.clear();
    crate::write_snw_file(&runtime, &clips, path)?;
    Ok(Saved {
        notes: Vec::new(),
        ..Saved::of(model)
    })
}

/// Saves `model` at `path` in the format its extension names (`.m3d`, `.glb`, `.bvh`,
/// `.snw`), converting conventions where needed (M3D ⇄ glTF: winding and facing;
/// anything → M3D: [`crate::convert::prepare_for_m3d`], with embedded images written beside
/// it as files). Replaces `path` (through a temporary file) but no other existing file.
pub fn save(model: &Model, path: impl AsRef<Path>) -> Result<Saved, FormatError> {
    let path = path.as_ref();
    match Format::of(path)? {
        Format::M3d => save_m3d(model, path),
        #[cfg(feature = "gltf")]
        Format::Gltf => save_glb(model, path),
        #[cfg(feature = "bvh")]
        Format::Bvh => save_bvh(model, path),
        #[cfg(feature = "snw")]
        Format::Snw => save_snw(model, path),
        Format::Fbx => Err(FormatError::Format {
            path: path.display().to_string(),
            what: "FBX is read, not written: save as .glb, .m3d, .snw or .bvh".into(),
        }),
        #[allow(unreachable_patterns)]
        f => Err(missing(path, feature_of(f))),
    }
}
