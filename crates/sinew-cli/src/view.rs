//! `sinew view`: the interactive viewer window.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use sinew_viewer::{self as viewer, ViewerModel, ViewerOptions};

use crate::load::load_textures;
use crate::load::{load, model_name};

fn viewer_model(path: Option<&Path>, textures: Option<&Path>) -> Result<ViewerModel> {
    let model = load(path)?;
    let textures = load_textures(&model, path, textures);
    Ok(ViewerModel {
        name: model_name(path),
        model,
        textures,
    })
}

/// What `sinew view` was asked for.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file; the built-in demo character when absent.
    pub model: Option<PathBuf>,
    /// Another folder to look for texture files in.
    #[arg(long)]
    pub textures: Option<PathBuf>,
    /// Close after this many frames (scripts and tests).
    #[arg(long)]
    pub exit_after: Option<u32>,
    /// With --exit-after: save the 3D view to this PNG before closing.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Scripted input: lines of 'FRAME ACTION', actions focus-path, type TEXT, key NAME,
    /// click-view X Y, click-bone NAME, scroll DY, drop PATH (for tests and demos).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// With --exit-after: write the viewer's state (model, clip, time, selected bone,
    /// zoom, loop range, status) to this JSON file when it closes.
    #[arg(long)]
    pub state: Option<PathBuf>,
    /// Start with 'lbs' (linear blend) or 'dq' (dual quaternion) skinning; the panel
    /// toggles it.
    #[arg(long, default_value = "lbs")]
    pub skinning: sinew::Skinning,
    /// Drive the character by an animation graph (JSON; `demo`: the demo's locomotion
    /// graph): a Graph panel replaces the Layers panel; W/S speed, A/D direction, Space jump.
    #[arg(long)]
    pub graph: Option<PathBuf>,
}

/// `sinew view [MODEL]`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        model,
        textures,
        exit_after,
        screenshot,
        skinning,
        script,
        state,
        graph,
    } = a;
    let graph = graph.map(|g| viewer::GraphSource {
        name: g.display().to_string(),
        build: std::sync::Arc::new(move |model: &sinew::Model, rig: &mut sinew::Rig| {
            crate::graph::load_graph(&g, model, rig).map_err(|e| format!("{e:#}"))
        }),
    });
    let path = model.as_deref();
    let script = match &script {
        Some(p) => {
            let text = crate::load::read_text(p)?;
            viewer::script::parse(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
        }
        None => Vec::new(),
    };
    if let Some(p) = &screenshot
        && !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        anyhow::bail!("--screenshot {}: expected a .png file", p.display());
    }
    let initial = viewer_model(path, textures.as_deref())?;
    let extra = textures.clone();
    let loader: viewer::Loader = Box::new(move |p: &Path| {
        viewer_model(Some(p), extra.as_deref()).map_err(viewer::LoadError::from)
    });
    let done = viewer::run(
        initial,
        loader,
        ViewerOptions {
            exit_after,
            screenshot: screenshot.is_some(),
            dual_quaternion: skinning == sinew::Skinning::DualQuaternion,
            script,
            graph,
        },
    )?;
    if let Some(p) = &state {
        let v = serde_json::json!({
            "model": done.model,
            "clip": done.clip,
            "playing": done.playing,
            "time": done.time,
            "selected": done.selected,
            "zoom": done.zoom,
            "loop_range": done.loop_range,
            "help": done.help,
            "graph_state": done.graph_state,
            "graph_parameters": done.graph_parameters,
            "status": done.status,
            "frames": done.frames,
            "eye_distance": done.eye_distance,
            "radius": done.radius,
        });
        sinew_formats::file::write_atomic(p, (serde_json::to_string_pretty(&v)? + "\n").as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let (Some(p), Some(img)) = (&screenshot, done.screenshot) {
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        sinew_formats::file::write_atomic(p, &png)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
