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

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Loads a model by extension; `None` or `demo` gives the built-in character.
pub fn load(path: Option<&Path>) -> Result<Model> {
    let Some(path) = path.filter(|p| p.as_os_str() != "demo") else {
        return Ok(demo::build());
    };
    match extension(path).as_str() {
        "m3d" => Ok(sinew_formats::read_m3d_file(path)?),
        "gltf" | "glb" => {
            let m = sinew_formats::read_gltf_file(path)?;
            for w in &m.warnings {
                eprintln!("warning: {}: {w}", path.display());
            }
            Ok(m)
        }
        other => bail!(
            "{}: unknown model format '.{other}' (expected .m3d, .gltf or .glb)",
            path.display()
        ),
    }
}

/// Saves a model by extension, converting conventions where the format needs it; prints
/// what the conversion changed or dropped.
pub fn save(model: &Model, path: &Path) -> Result<()> {
    match extension(path).as_str() {
        "m3d" => {
            let direct = model.handedness == sinew::Handedness::Left
                && sinew_formats::write_m3d(model).is_ok();
            if direct {
                return Ok(sinew_formats::write_m3d_file(model, path)?);
            }
            let (m3d, notes) = sinew_formats::convert::prepare_for_m3d(model)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            eprintln!(
                "note: glTF (right-handed) -> M3D: triangle winding flipped (see sinew_formats::convert)"
            );
            for n in notes {
                eprintln!("note: {n}");
            }
            Ok(sinew_formats::write_m3d_file(&m3d, path)?)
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
            Ok(())
        }
        other => bail!(
            "{}: cannot write format '.{other}' (expected .m3d or .glb)",
            path.display()
        ),
    }
}

/// `sinew convert`.
pub fn convert(input: Option<&Path>, output: &Path) -> Result<()> {
    let model = load(input)?;
    save(&model, output)?;
    eprintln!(
        "wrote {} ({} vertices, {} bones, {} clips)",
        output.display(),
        model.vertex_count(),
        model.skeleton.len(),
        model.clips.len()
    );
    Ok(())
}
