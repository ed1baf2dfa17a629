//! `sinew`: inspect, sample and convert skinned, animated models.
//!
//! Every MODEL argument is optional and defaults to the built-in demo character.

mod bench;
mod info;
mod load;
mod render;
mod sample;
mod view;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "sinew",
    version,
    about = "Skeletal animation with skinned meshes: inspect, sample, convert"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Counts, bone tree, clips, materials and subsets of a model.
    Info {
        /// Model file (.m3d, .gltf, .glb); the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Samples a clip at the given times: bone matrices, skinning matrices, skinned vertices.
    Sample {
        /// Model file (.m3d, .gltf, .glb); the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Clip name or index; the rest pose when absent.
        #[arg(long)]
        clip: Option<String>,
        /// Time in seconds on the clip's own time line (repeatable).
        #[arg(long = "time", required = true, allow_negative_numbers = true)]
        times: Vec<f32>,
        /// Print JSON (the only output format; accepted for clarity in scripts).
        #[arg(long)]
        json: bool,
    },
    /// Renders a model on the GPU (software adapters work) to a PNG or an animated GIF.
    Render {
        /// Model file; the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Clip name or index (default: the first clip; the rest pose if there is none).
        #[arg(long)]
        clip: Option<String>,
        /// Clip time of a single frame (PNG); default a third into the clip.
        #[arg(long, allow_negative_numbers = true)]
        time: Option<f32>,
        /// Number of frames of an animation (GIF); default the whole clip at --fps.
        #[arg(long)]
        frames: Option<usize>,
        /// Frames per second of an animation.
        #[arg(long, default_value_t = 25.0)]
        fps: f32,
        /// Image size, WIDTHxHEIGHT (default 800x800 for PNG, 400x400 for GIF).
        #[arg(long)]
        size: Option<String>,
        /// Output file: .png (one frame) or .gif (the clip).
        #[arg(long, default_value = "sinew.png")]
        out: PathBuf,
        /// Draw the bones over the mesh.
        #[arg(long)]
        skeleton: bool,
        /// Another folder to look for texture files in (names match without regard to case).
        #[arg(long)]
        textures: Option<PathBuf>,
    },
    /// Opens the interactive viewer (orbit, clips, play/pause, speed, scrubber, loop mode,
    /// skeleton and wireframe; drop a file on the window or type a path to open another).
    View {
        /// Model file; the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Another folder to look for texture files in.
        #[arg(long)]
        textures: Option<PathBuf>,
        /// Close after this many frames (scripts and tests).
        #[arg(long)]
        exit_after: Option<u32>,
        /// With --exit-after: save the 3D view to this PNG before closing.
        #[arg(long)]
        screenshot: Option<PathBuf>,
    },
    /// Times load, pose, skinning and a crowd, with a memcpy and a book-port baseline.
    Bench {
        /// Model file; the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Instances in the crowd figure.
        #[arg(long, default_value_t = 10_000)]
        instances: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Converts a model; formats come from the extensions (.m3d, .gltf/.glb in, .m3d/.glb out).
    Convert {
        /// Input model, then output file; with one path, the demo character is written to it.
        #[arg(num_args = 1..=2, required = true)]
        paths: Vec<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info { model, json } => info::run(model.as_deref(), json),
        Command::View {
            model,
            textures,
            exit_after,
            screenshot,
        } => view::run(model.as_deref(), textures, exit_after, screenshot),
        Command::Render {
            model,
            clip,
            time,
            frames,
            fps,
            size,
            out,
            skeleton,
            textures,
        } => render::run(render::Args {
            model,
            clip,
            time,
            frames,
            fps,
            size,
            out,
            skeleton,
            textures,
        }),
        Command::Sample {
            model,
            clip,
            times,
            json: _,
        } => sample::run(model.as_deref(), clip.as_deref(), &times),
        Command::Bench {
            model,
            instances,
            json,
        } => bench::run(model.as_deref(), instances, json),
        Command::Convert { paths } => {
            let (input, output) = match paths.as_slice() {
                [out] => (None, out.clone()),
                [inp, out] => (Some(inp.clone()), out.clone()),
                _ => unreachable!("clap checks 1..=2 paths"),
            };
            load::convert(input.as_deref(), &output)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`sinew sample ... | head`) is the reader's choice, not a failure.
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            ExitCode::SUCCESS
        }
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<serde_json::Error>()
                    .is_some_and(|j| j.io_error_kind() == Some(std::io::ErrorKind::BrokenPipe))
            }) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("sinew: {e:#}");
            ExitCode::FAILURE
        }
    }
}
