//! `sinew view`: the interactive viewer window.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use sinew_render::viewer::{self, ViewerModel, ViewerOptions};

use crate::load::{load, model_name};
use crate::textures::load_textures;

fn viewer_model(path: Option<&Path>, textures: Option<&Path>) -> Result<ViewerModel> {
    let model = load(path)?;
    let textures = load_textures(&model, path, textures);
    Ok(ViewerModel {
        name: model_name(path),
        model,
        textures,
    })
}

/// `sinew view [MODEL]`.
pub fn run(
    path: Option<&Path>,
    textures: Option<PathBuf>,
    exit_after: Option<u32>,
    screenshot: Option<PathBuf>,
    skinning: sinew::Skinning,
) -> Result<()> {
    if let Some(p) = &screenshot
        && !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        anyhow::bail!("--screenshot {}: expected a .png file", p.display());
    }
    let initial = viewer_model(path, textures.as_deref())?;
    let extra = textures.clone();
    let loader: viewer::Loader = Box::new(move |p: &Path| {
        viewer_model(Some(p), extra.as_deref()).map_err(|e| format!("{e:#}"))
    });
    let shot = viewer::run(
        initial,
        loader,
        ViewerOptions {
            exit_after,
            screenshot: screenshot.is_some(),
            dual_quaternion: skinning == sinew::Skinning::DualQuaternion,
        },
    )?;
    if let (Some(p), Some(img)) = (&screenshot, shot) {
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        sinew_formats::file::write_atomic(p, &png)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
