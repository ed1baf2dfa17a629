//! `sinew view`: the interactive viewer window.

use std::path::{Path, PathBuf};

use anyhow::Result;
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
) -> Result<()> {
    let initial = viewer_model(path, textures.as_deref())?;
    let extra = textures.clone();
    let loader: viewer::Loader = Box::new(move |p: &Path| {
        viewer_model(Some(p), extra.as_deref()).map_err(|e| format!("{e:#}"))
    });
    viewer::run(
        initial,
        loader,
        ViewerOptions {
            exit_after,
            screenshot,
        },
    )?;
    Ok(())
}
