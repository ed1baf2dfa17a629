//! `sinew render`: a PNG of one frame, an animation (GIF, APNG, a PNG sequence) or a sprite
//! sheet of a clip, on the GPU, with the camera, background and ground chosen.

mod camera;
mod crowd;
mod draw;
mod output;
mod plan;

use std::path::PathBuf;

use anyhow::Result;

/// How the camera frames the character.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Fit {
    /// The whole clip's motion (the picture does not move with the character).
    Clip,
    /// Each drawn pose on its own.
    Frame,
}

/// Arguments of `sinew render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file; the built-in demo character when absent.
    pub model: Option<PathBuf>,
    /// Clip name or index (default: the first clip; the rest pose if there is none).
    #[arg(long)]
    pub clip: Option<String>,
    /// Clip time of a single frame (PNG); default a third into the clip.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::finite_f32)]
    pub time: Option<f32>,
    /// Number of frames of an animation (GIF, at most 10000); default the whole clip at
    /// --fps.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Frames per second of an animation (0.1 to 1000).
    #[arg(long, default_value_t = 25.0, value_parser = crate::fps)]
    pub fps: f32,
    /// Image size, WIDTHxHEIGHT (default 800x800 for PNG, 400x400 for GIF).
    #[arg(long)]
    pub size: Option<String>,
    /// Output file: .png (one frame; several with --sequence or --sheet), .gif or .apng
    /// (the clip); default sinew.png, which is not
    /// replaced if it exists unless named here or with --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output file that was not named with --out.
    #[arg(long)]
    pub force: bool,
    /// Draw the bones over the mesh.
    #[arg(long)]
    pub skeleton: bool,
    /// Another folder to look for texture files in (names match without regard to case).
    #[arg(long)]
    pub textures: Option<PathBuf>,
    /// A still of a layer stack from a JSON spec (as `sample --pose`); PNG only.
    #[arg(long)]
    pub pose: Option<PathBuf>,
    /// Play an animation graph (JSON; `demo`: the demo character's locomotion graph) from
    /// time 0 instead of a clip; an animation then lasts --duration seconds.
    #[arg(long, conflicts_with_all = ["clip", "pose", "crowd"])]
    pub graph: Option<PathBuf>,
    /// A timeline of parameter changes for --graph (as `sample --drive`; `demo`: the demo
    /// graph's).
    #[arg(long, requires = "graph")]
    pub drive: Option<PathBuf>,
    /// Seconds of --graph drawn (default: the drive's last change plus 2 s, or 4 s).
    #[arg(long, requires = "graph", value_parser = crate::positive)]
    pub duration: Option<f32>,
    /// Skinning: 'lbs' (linear blend, the book's) or 'dq' (dual quaternion).
    #[arg(long, default_value = "lbs")]
    pub skinning: sinew::Skinning,
    /// Draw N instances on a grid, each at its own clip time (meshes uploaded once,
    /// one instanced draw).
    #[arg(long)]
    pub crowd: Option<u32>,
    /// Camera yaw in degrees around the character from its front, toward its left.
    #[arg(long, default_value_t = DEFAULT_YAW_DEGREES, allow_hyphen_values = true, value_parser = crate::finite_number)]
    pub yaw: f32,
    /// Camera pitch in degrees above the horizon (-89 to 89).
    #[arg(long, default_value_t = DEFAULT_PITCH_DEGREES, allow_hyphen_values = true, value_parser = crate::finite_number)]
    pub pitch: f32,
    /// Camera distance from the framed box's centre, in model units (default: fitted).
    #[arg(long, value_parser = crate::finite_number)]
    pub distance: Option<f32>,
    /// Vertical field of view in degrees.
    #[arg(long, default_value_t = 35.0, value_parser = crate::finite_number)]
    pub fov: f32,
    /// What the camera frames: the whole clip's motion, or each drawn pose (default: the
    /// pose for a still, the clip for an animation or sheet).
    #[arg(long, value_enum)]
    pub fit: Option<Fit>,
    /// Background: 'transparent' (PNG and APNG with alpha), #rrggbb[aa], or black,
    /// white, grey, default.
    #[arg(long, default_value = "default", value_parser = parse_background)]
    pub background: [f32; 4],
    /// Leave out the ground and the shadow (for compositing, thumbnails and sprites).
    #[arg(long)]
    pub no_ground: bool,
    /// With a .png --out: write each frame as its own PNG, OUT_0000.png, OUT_0001.png, ...
    #[arg(long)]
    pub sequence: bool,
    /// With a .png --out: a sprite sheet of COLSxROWS cells (frames in rows, direction
    /// after direction) and its JSON atlas beside it (OUT.json).
    #[arg(long, value_parser = parse_sheet)]
    pub sheet: Option<(u32, u32)>,
    /// With --sheet: this many directions, the camera turned 360/N degrees each time
    /// (8 for the 2D games' eight-way sprites).
    #[arg(long, default_value_t = 1)]
    pub directions: u32,
}

/// `--background`: `transparent`, `#rrggbb`, `#rrggbbaa` (or without the `#`), or a name
/// (`black`, `white`, `grey`/`gray`, `default`).
pub fn parse_background(s: &str) -> Result<[f32; 4], String> {
    let t = s.trim().to_ascii_lowercase();
    let named = match t.as_str() {
        "transparent" | "none" => Some([0.0, 0.0, 0.0, 0.0]),
        "default" => Some(sinew_render::renderer::BACKGROUND),
        "black" => Some([0.0, 0.0, 0.0, 1.0]),
        "white" => Some([1.0, 1.0, 1.0, 1.0]),
        "grey" | "gray" => Some([0.5, 0.5, 0.5, 1.0]),
        _ => None,
    };
    if let Some(c) = named {
        return Ok(c);
    }
    let hex = t.strip_prefix('#').unwrap_or(&t);
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
    let parsed = match hex.len() {
        6 | 8 if hex.is_ascii() => {
            let b: Option<Vec<u8>> = (0..hex.len() / 2).map(|k| byte(2 * k)).collect();
            b.map(|b| {
                let c = |k: usize| b.get(k).map_or(1.0, |v| *v as f32 / 255.0);
                [c(0), c(1), c(2), c(3)]
            })
        }
        _ => None,
    };
    parsed.ok_or_else(|| {
        format!("expected 'transparent', a colour name (black, white, grey, default) or #rrggbb[aa], found '{s}'")
    })
}

/// `--sheet COLSxROWS`.
pub fn parse_sheet(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("expected COLSxROWS (such as 8x4), found '{s}'");
    let (c, r) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (c, r): (u32, u32) = (
        c.trim().parse().map_err(|_| bad())?,
        r.trim().parse().map_err(|_| bad())?,
    );
    if c == 0 || r == 0 || c * r > plan::MAX_FRAMES as u32 {
        return Err(format!("{c}x{r}: expected 1 to {} cells", plan::MAX_FRAMES));
    }
    Ok((c, r))
}

pub use crowd::MAX_CROWD;

/// `sinew render`: checks everything that can be refused, loads the model, then draws and
/// writes each frame.
pub fn run(a: Args) -> Result<()> {
    let plan = plan::Plan::check(&a)?;
    let (model, mut rig) = crate::load::load_rig(a.model.as_deref())?;
    let mut spec = match &a.pose {
        Some(p) => Some(sinew_formats::pose_spec::load(p, &model, &mut rig)?),
        None => None,
    };
    let graph = match &a.graph {
        Some(g) => {
            let graph = crate::graph::load_graph(g, &model, &mut rig)?;
            let drive = crate::graph::load_drive(a.drive.as_deref(), &graph)?;
            Some((graph, drive))
        }
        None => None,
    };
    let duration = graph.as_ref().map(|(_, d)| {
        a.duration
            .unwrap_or_else(|| d.steps.last().map_or(4.0, |s| s.t as f32 + 2.0))
    });
    let plan = plan.for_model(&a, &model, duration)?;
    let mut scene = draw::Scene::open(&a, &plan, &model, &rig, spec.as_mut(), graph)?;

    let mut outputs = output::Outputs::create(&plan, &a)?;
    let bar = draw::progress_bar(&plan);
    for d in 0..a.directions {
        for i in 0..plan.per_direction {
            let t = plan.time_of(i);
            let (img, camera) = scene.draw(&plan, &rig, spec.as_mut(), t, d)?;
            outputs.add(&plan, img, t, d, scene.framing.yaw_of(d), camera)?;
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    outputs.finish(&plan, &a, &model, &scene.renderer.gpu.describe())
}

/// The default `--pitch` in degrees.
pub const DEFAULT_PITCH_DEGREES: f32 = 12.0;
/// The default `--yaw` in degrees.
pub const DEFAULT_YAW_DEGREES: f32 = 20.0;
