//! `sinew`: inspect, sample and convert skinned, animated models.
//!
//! Every MODEL argument is optional and defaults to the built-in demo character.

// The bench report is one json! object of many fields.
#![recursion_limit = "256"]

mod bench;
mod bench_gpu;
mod bench_snw;
mod book;
mod compress;
mod graph;
mod info;
mod load;
mod render;
mod retarget;
mod sample;
mod units;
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
enum GraphAction {
    /// Builds graph G for MODEL (the demo when absent) and prints its parameters, layers,
    /// states and transitions.
    Check {
        /// The graph file (`demo`: the demo character's locomotion graph).
        graph: PathBuf,
        /// Model file; the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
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
        /// Show the humanoid bones recognised (hips, legs, arms, head: how each was found),
        /// or why the skeleton is not taken as a humanoid.
        #[arg(long)]
        humanoid: bool,
        /// The unit of a BVH file (which carries none): m, cm, mm, in, cmu (the CMU
        /// database's 1/0.45 inch) or metres per unit; guessed from its height by default.
        #[arg(long, value_parser = units::parse)]
        units: Option<f32>,
    },
    /// Samples a clip (or a layer stack) at the given times: local transforms, bone matrices,
    /// skinning matrices, skinned vertices.
    Sample {
        /// Model file (.m3d, .gltf, .glb); the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Clip name or index; the rest pose when absent.
        #[arg(long)]
        clip: Option<String>,
        /// Evaluate a layer stack from a JSON spec (layers with masks, additive layers, IK)
        /// instead of one clip; see the README.
        #[arg(long)]
        pose: Option<PathBuf>,
        /// Play --clip from its start for each --time seconds, looping, and report the root
        /// motion accumulated (the bones are the in-place pose).
        #[arg(long)]
        root_motion: bool,
        /// The bone whose horizontal motion is extracted (default: the shallowest bone whose
        /// translation the clip animates).
        #[arg(long)]
        root_bone: Option<String>,
        /// Time in seconds on the clip's own time line (repeatable; finite).
        #[arg(long = "time", required_unless_present = "frames", allow_hyphen_values = true, value_parser = finite_f32)]
        times: Vec<f32>,
        /// Frame N of --clip, at N / the clip's frame rate (files that keep one: FBX, BVH;
        /// repeatable; after the --time values).
        #[arg(long = "frame")]
        frames: Vec<u32>,
        /// Print JSON (the same as --format json).
        #[arg(long, conflicts_with = "format")]
        json: bool,
        /// Output: json (everything), csv (bones: local and model-space transforms) or text
        /// (a bones table); default text on a terminal, JSON otherwise.
        #[arg(long, value_enum)]
        format: Option<sample::Format>,
        /// Only this bone (repeatable); JSON then leaves out the skins and meshes.
        #[arg(long = "bone")]
        bones: Vec<String>,
        /// Skinning: 'lbs' (linear blend, the book's) or 'dq' (dual quaternion).
        #[arg(long, default_value = "lbs")]
        skinning: sinew::Skinning,
        /// Play an animation graph (JSON; `demo`: the demo character's locomotion graph) from
        /// time 0 to each --time, reporting its states, transition and events per frame.
        #[arg(long, conflicts_with_all = ["clip", "pose"])]
        graph: Option<PathBuf>,
        /// A timeline of parameter changes for --graph (JSON: [{"t": 1.5, "set": {"speed":
        /// 2.5}}, {"t": 3, "trigger": "jump"}]; `demo`: the demo graph's).
        #[arg(long, requires = "graph")]
        drive: Option<PathBuf>,
        /// Updates per second when playing --graph (the step between updates).
        #[arg(long, default_value = "60", value_parser = fps, requires = "graph")]
        fps: f32,
    },
    /// Animation graphs: `sinew graph check G.json [MODEL]` builds one for a model and prints
    /// it, or its first error at its JSON path.
    Graph {
        #[command(subcommand)]
        action: GraphAction,
    },
    /// Renders a model on the GPU (software adapters work) to a PNG, an animation (GIF,
    /// APNG, a PNG sequence) or a sprite sheet.
    Render(render::Args),
    /// Opens the interactive viewer: orbit and zoom, clips and layers, a timeline with key
    /// ticks and a loop range, the bone tree with picking, keyboard shortcuts (F1); open
    /// models by path (Enter), the file dialog or a file dropped on the window.
    View(view::Args),
    /// Times load, pose, skinning and a crowd, with a memcpy and a book-port baseline.
    Bench {
        /// Model file; the built-in demo character when absent.
        model: Option<PathBuf>,
        /// Instances in the crowd figure (1 to 1,000,000; default 10,000, or 1,000 with --gpu).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
        instances: Option<u32>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Time the GPU instead: N instances skinned by the compute pass and drawn
        /// instanced, on the adapter found, against a GPU copy of the same bytes.
        #[arg(long)]
        gpu: bool,
    },
    /// Puts the source's clips onto the target model (bones mapped by a humanoid name table
    /// or --map) and writes the target with them (.glb, .m3d, .snw or .bvh by extension).
    Retarget {
        /// The model whose clips are played (any format, BVH included).
        source: PathBuf,
        /// The model that plays them.
        target: PathBuf,
        /// The output file (not with --print-map).
        #[arg(required_unless_present = "print_map")]
        output: Option<PathBuf>,
        /// One clip (name or index); every clip when absent.
        #[arg(long)]
        clip: Option<String>,
        /// A JSON map {"target bone": "source bone"} (or the objects --print-map writes)
        /// instead of the humanoids recognised in both skeletons.
        #[arg(long)]
        map: Option<PathBuf>,
        /// Print the bone map that would be used (JSON, editable, for --map) and stop.
        #[arg(long)]
        print_map: bool,
        /// Retarget even when a skeleton lacks some of the humanoid bones retargeting needs
        /// (they keep their rest pose).
        #[arg(long)]
        allow_partial: bool,
        /// Take frame N of the source's first clip as its rest pose (a T-pose frame); by
        /// default the file's rest pose, or frame 0 where that has every bone pointing one way.
        #[arg(long, value_name = "N")]
        source_rest_frame: Option<u32>,
        /// Keep the root from travelling across the floor (its height still follows).
        #[arg(long)]
        in_place: bool,
        /// Scale the root's motion by F instead of the leg-length ratio (target ÷ source).
        #[arg(long, value_name = "F", value_parser = root_scale)]
        root_scale: Option<f32>,
        /// Pin each foot during the source's foot contacts (two-bone IK over the leg): the
        /// default unless the target's skeleton is the source's.
        #[arg(long, conflicts_with = "no_foot_lock")]
        foot_lock: bool,
        /// Leave the feet where the retargeted bones put them.
        #[arg(long)]
        no_foot_lock: bool,
        /// Write what was found (map, units, scale, each foot contact and how far the foot
        /// slid before and after pinning) as JSON to FILE.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// The unit of a BVH source or target (which carry none): m, cm, mm, in, cmu
        /// (the CMU database's 1/0.45 inch) or metres per unit; guessed from its height
        /// by default.
        #[arg(long, value_parser = units::parse)]
        units: Option<f32>,
        /// Replace an existing output file.
        #[arg(long)]
        force: bool,
    },
    /// Compresses every clip of a model within an error bound and writes a .snw runtime
    /// file; prints sizes, ratio, errors (virtual and skinned vertices) and the time taken.
    Compress {
        /// Input model (.m3d, .gltf, .glb, .snw).
        input: PathBuf,
        /// Output .snw file.
        output: PathBuf,
        /// Largest error, model units (default 0.01 cm: 1e-4 for glTF's metres; for M3D the
        /// same fraction of the model's height as 0.01 cm of 1.8 m).
        #[arg(long, value_parser = model_distance)]
        tolerance: Option<f32>,
        /// Distance of the virtual vertices from each joint, model units (default 3 cm,
        /// scaled like the tolerance).
        #[arg(long = "shell-distance", value_parser = model_distance)]
        shell_distance: Option<f32>,
        /// Replace the output if it is the input.
        #[arg(long)]
        force: bool,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Converts a model; formats come from the extensions (.m3d, .gltf/.glb in, .m3d/.glb out).
    Convert {
        /// Input model, then output file; with one path, the demo character is written to it
        /// (an existing file is then replaced only with --force).
        #[arg(num_args = 1..=2, required = true)]
        paths: Vec<PathBuf>,
        /// Replace an existing file not named as the second path, or rewrite the input itself.
        #[arg(long)]
        force: bool,
    },
}

/// A finite number of seconds (NaN and infinities are refused by name).
fn finite_f32(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number of seconds, found '{s}'"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("expected a finite number of seconds, found '{s}'"))
    }
}

/// A finite number (an angle, a distance): NaN and infinities are refused by name.
fn finite_number(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number, found '{s}'"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("expected a finite number, found '{s}'"))
    }
}

/// A positive finite number.
fn positive(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a positive number, found '{s}'"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("expected a positive finite number, found '{s}'"))
    }
}

/// Largest distance `compress` takes, model units: errors measured at it stay finite in f32.
const MAX_MODEL_DISTANCE: f32 = 1e9;

/// A positive distance in model units, at most [`MAX_MODEL_DISTANCE`].
fn model_distance(s: &str) -> Result<f32, String> {
    let v = positive(s)?;
    if v <= MAX_MODEL_DISTANCE {
        Ok(v)
    } else {
        Err(format!(
            "expected a positive distance of at most {MAX_MODEL_DISTANCE:e} model units, found '{s}'"
        ))
    }
}

/// A root motion scale: positive, finite, at most 1e6.
fn root_scale(s: &str) -> Result<f32, String> {
    let v = positive(s)?;
    if v <= 1e6 {
        Ok(v)
    } else {
        Err(format!("expected a scale of at most 1e6, found '{s}'"))
    }
}

/// Frames per second for a GIF: 0.1 to 1000.
fn fps(s: &str) -> Result<f32, String> {
    let v = finite_f32(s).map_err(|_| format!("expected frames per second, found '{s}'"))?;
    if (0.1..=1000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("expected 0.1 to 1000 frames per second, found {v}"))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    remove_temp_files_on_signals();
    exit_code(dispatch(cli.command))
}

/// On SIGINT or SIGTERM, the temporary files of outputs not yet complete are removed before
/// the process ends as the signal would end it (the old outputs stay whole). SIGHUP is left
/// as it is, so that `nohup sinew …` keeps running.
fn remove_temp_files_on_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            sinew_formats::file::remove_temp_files();
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(128 + signal);
        }
    });
}

/// Runs one command.
fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Info {
            model,
            json,
            humanoid,
            units,
        } => info::run(model.as_deref(), json, humanoid, units),
        Command::View(args) => view::run(args),
        Command::Graph {
            action: GraphAction::Check { graph, model, json },
        } => graph::check(&graph, model.as_deref(), json),
        Command::Render(args) => render::run(args),
        Command::Sample {
            model,
            clip,
            pose,
            root_motion,
            root_bone,
            times,
            frames,
            json,
            format,
            bones,
            skinning,
            graph,
            drive,
            fps,
        } => sample::run(&sample::Args {
            graph: graph.as_deref(),
            drive: drive.as_deref(),
            fps,
            format: if json {
                Some(sample::Format::Json)
            } else {
                format
            },
            bones: &bones,
            skinning,
            model: model.as_deref(),
            clip: clip.as_deref(),
            times: &times,
            frames: &frames,
            pose: pose.as_deref(),
            root_motion,
            root_bone: root_bone.as_deref(),
        }),
        Command::Bench {
            model,
            instances,
            json,
            gpu: true,
        } => bench_gpu::run(model.as_deref(), instances.unwrap_or(1000) as usize, json),
        Command::Bench {
            model,
            instances,
            json,
            gpu: false,
        } => bench::run(model.as_deref(), instances.unwrap_or(10_000) as usize, json),
        Command::Compress {
            input,
            output,
            tolerance,
            shell_distance,
            force,
            json,
        } => compress::run(&compress::Args {
            input: &input,
            output: &output,
            tolerance,
            shell: shell_distance,
            force,
            json,
        }),
        Command::Retarget {
            source,
            target,
            output,
            clip,
            map,
            print_map,
            allow_partial,
            source_rest_frame,
            in_place,
            root_scale,
            foot_lock,
            no_foot_lock,
            report,
            units,
            force,
        } => retarget::run(&retarget::Args {
            source: &source,
            target: &target,
            output: output.as_deref(),
            clip: clip.as_deref(),
            map: map.as_deref(),
            print_map,
            allow_partial,
            source_rest_frame,
            in_place,
            root_scale,
            foot_lock: if foot_lock {
                Some(true)
            } else if no_foot_lock {
                Some(false)
            } else {
                None
            },
            report: report.as_deref(),
            units,
            force,
        }),
        Command::Convert { paths, force } => {
            let (input, output) = match paths.as_slice() {
                [out] => (None, out.clone()),
                [inp, out] => (Some(inp.clone()), out.clone()),
                _ => unreachable!("clap checks 1..=2 paths"),
            };
            load::convert(input.as_deref(), &output, force)
        }
    }
}

/// Success, or the error printed with its causes and failure; a closed pipe (`sinew sample
/// ... | head`) is the reader's choice, not a failure.
fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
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
