//! Loading and saving models by file extension.

use std::path::Path;

use anyhow::{Result, bail};
use sinew::{Model, demo};

/// What a MODEL argument names: a path, or the demo when absent (or literally "demo").
pub fn model_name(path: Option<&Path>) -> String {
    match path {
        None => "demo".into(),
        Some(p) => p.display().to_string(),
    }
}

pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Refuses to replace an existing `path` that the user did not name as the output
/// (`named`), unless `force`; what is written goes through a temporary file either way.
pub fn check_output(path: &Path, named: bool, force: bool) -> Result<()> {
    if path.exists() && !named && !force {
        bail!(
            "{} exists and was not named as the output: not replacing it (name it explicitly, or pass --force)",
            path.display()
        );
    }
    if path.is_dir() {
        bail!("{} is a folder, not a file to write", path.display());
    }
    Ok(())
}

/// A loaded model, with its compressed clips when it came from a `.snw` file (the model's
/// `clips` are then decoded from them).
pub struct Loaded {
    pub model: Model,
    pub compressed: Option<Vec<sinew::compressed::CompressedClip>>,
}

/// The runtime form of `model`: `compressed` clips sampled in place (from a `.snw`), or
/// the model's own keys.
pub fn rig(
    model: &Model,
    compressed: Option<Vec<sinew::compressed::CompressedClip>>,
) -> Result<sinew::Rig> {
    Ok(match compressed {
        Some(c) => sinew::Rig::with_compressed(model, c)?,
        None => sinew::Rig::new(model),
    })
}

/// Loads a model by extension, keeping a `.snw` file's compressed clips.
pub fn load_runtime(path: Option<&Path>) -> Result<Loaded> {
    if let Some(p) = path
        && extension(p) == "snw"
    {
        let snw = sinew_formats::read_snw_file(p)?;
        return Ok(Loaded {
            model: snw.model_with_clips(),
            compressed: Some(snw.clips),
        });
    }
    Ok(Loaded {
        model: load(path)?,
        compressed: None,
    })
}

/// Loads a model by extension; `None` or `demo` gives the built-in character.
pub fn load(path: Option<&Path>) -> Result<Model> {
    let Some(path) = path.filter(|p| p.as_os_str() != "demo") else {
        return Ok(demo::build());
    };
    match extension(path).as_str() {
        "snw" => Ok(sinew_formats::read_snw_file(path)?.model_with_clips()),
        "m3d" => Ok(sinew_formats::read_m3d_file(path)?),
        "bvh" => {
            let m = sinew_formats::read_bvh_file(path)?;
            for w in &m.warnings {
                eprintln!("note: {}: {w}", path.display());
            }
            Ok(m)
        }
        "gltf" | "glb" => {
            let m = sinew_formats::read_gltf_file(path)?;
            for w in &m.warnings {
                eprintln!("warning: {}: {w}", path.display());
            }
            Ok(m)
        }
        "" => bail!(
            "{}: the file name has no extension to tell its format (expected .m3d, .gltf, .glb, .snw or .bvh)",
            path.display()
        ),
        other => bail!(
            "{}: unknown model format '.{other}' (expected .m3d, .gltf, .glb, .snw or .bvh)",
            path.display()
        ),
    }
}

/// What a saved file holds: vertices, bones, clips.
pub struct Written {
    pub vertices: usize,
    pub bones: usize,
    pub clips: usize,
}

impl Written {
    fn of(m: &Model) -> Self {
        Self {
            vertices: m.vertex_count(),
            bones: m.skeleton.len(),
            clips: m.clips.len(),
        }
    }
}

/// Saves a model by extension, converting conventions where the format needs it; prints
/// what the conversion changed or dropped and returns what the file holds.
pub fn save(model: &Model, path: &Path) -> Result<Written> {
    match extension(path).as_str() {
        "m3d" => {
            let direct = model.handedness == sinew::Handedness::Left
                && sinew_formats::write_m3d(model).is_ok();
            if direct {
                sinew_formats::write_m3d_file(model, path)?;
                return Ok(Written::of(model));
            }
            let (m3d, notes) = sinew_formats::convert::prepare_for_m3d(model)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            eprintln!(
                "note: glTF (right-handed) -> M3D: triangle winding flipped (see sinew_formats::convert)"
            );
            for n in notes {
                eprintln!("note: {n}");
            }
            sinew_formats::write_m3d_file(&m3d, path)?;
            Ok(Written::of(&m3d))
        }
        "glb" => {
            if model.handedness == sinew::Handedness::Left {
                eprintln!(
                    "note: M3D (left-handed) -> glTF: triangle winding flipped (see sinew_formats::convert)"
                );
            }
            let right = sinew_formats::convert::to_right_handed(model);
            for w in sinew_formats::write_glb_file(&right, path)? {
                eprintln!("warning: {w}");
            }
            Ok(Written::of(&right))
        }
        "snw" => {
            let (clips, _) = crate::compress::compress_all(model, None, None, None)?;
            let mut runtime = model.clone();
            runtime.clips.clear();
            sinew_formats::write_snw_file(&runtime, &clips, path)?;
            Ok(Written::of(model))
        }
        "bvh" => {
            if model.clips.is_empty() {
                bail!(
                    "{}: BVH holds a motion: the model has no clip to write",
                    path.display()
                );
            }
            if model.clips.len() > 1 {
                eprintln!(
                    "note: BVH holds one motion: clip 0 ('{}') written, {} others left out",
                    model.clips[0].name,
                    model.clips.len() - 1
                );
            }
            if !model.meshes.is_empty() {
                eprintln!("note: BVH holds no mesh: the skeleton and its motion only");
            }
            let right = sinew_formats::convert::to_right_handed(model);
            for n in sinew_formats::write_bvh_file(&right, 0, None, path)? {
                eprintln!("note: {n}");
            }
            Ok(Written {
                vertices: 0,
                bones: model.skeleton.len(),
                clips: 1,
            })
        }
        other => bail!(
            "{}: cannot write format '.{other}' (expected .m3d, .glb, .snw or .bvh)",
            path.display()
        ),
    }
}

/// `sinew convert [INPUT] OUTPUT`: with one path (the demo character is written) an
/// existing file is replaced only with `force`; with two, OUTPUT is the user's choice.
pub fn convert(input: Option<&Path>, output: &Path, force: bool) -> Result<()> {
    check_output(output, input.is_some(), force)?;
    if let Some(i) = input
        && i.canonicalize()
            .ok()
            .is_some_and(|c| output.canonicalize().ok() == Some(c))
        && !force
    {
        bail!(
            "{} is both the input and the output: pass --force to rewrite it in place",
            i.display()
        );
    }
    let model = load(input)?;
    let w = save(&model, output)?;
    eprintln!(
        "wrote {} ({} vertices, {} bones, {} clips)",
        output.display(),
        w.vertices,
        w.bones,
        w.clips
    );
    Ok(())
}
