//! `sinew compress IN OUT`: every clip compressed within a tolerance, written as a `.snw`
//! runtime file, with a report of sizes and errors.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use sinew::Model;
use sinew::compressed::CompressedClip;
use sinew_offline::compress::{Report, Settings, compress};

/// Options of `sinew compress`.
pub struct Args<'a> {
    pub input: &'a Path,
    pub output: &'a Path,
    pub tolerance: Option<f32>,
    pub shell: Option<f32>,
    pub force: bool,
    pub json: bool,
}

pub use sinew_offline::compress::{height, in_metres};

/// Settings for `model`: the metre defaults for metre-scale glTF; otherwise scaled to the
/// model's height as if it were 1.8 m tall (see [`in_metres`]).
pub fn settings(model: &Model, tolerance: Option<f32>, shell: Option<f32>) -> Settings {
    let mut s = Settings::for_model(model);
    if let Some(t) = tolerance {
        s.tolerance = t;
        s.mesh_tolerance = Some(2.0 * t);
    }
    if let Some(d) = shell {
        s.shell = d;
    }
    s
}

/// A clip's report and the seconds its compression took.
pub type Timed = (Report, f64);

/// Compresses every clip of `model` (settings from [`settings`]); with `quiet` unset,
/// prints the note about units. Returns the clips and a report (with seconds) per clip.
pub fn compress_all(
    model: &Model,
    tolerance: Option<f32>,
    shell: Option<f32>,
    note: Option<&Path>,
) -> Result<(Vec<CompressedClip>, Vec<Timed>)> {
    let settings = settings(model, tolerance, shell);
    if let Some(path) = note
        && !in_metres(model)
        && tolerance.is_none()
    {
        eprintln!(
            "note: {}: {} units tall and no unit (or not metres): the default tolerance and shell distance are scaled to that height as if it were 1.8 m",
            path.display(),
            height(model)
        );
    }
    let mut reports = Vec::new();
    let mut clips = Vec::new();
    for i in 0..model.clips.len() {
        let t = Instant::now();
        let (clip, report) = compress(model, i, &settings)
            .with_context(|| format!("clip {i} ('{}')", model.clips[i].name))?;
        reports.push((report, t.elapsed().as_secs_f64()));
        clips.push(clip);
    }
    Ok((clips, reports))
}

pub fn run(args: &Args) -> Result<()> {
    if crate::load::extension(args.output) != "snw" {
        bail!(
            "{}: the output of compress is a .snw file",
            args.output.display()
        );
    }
    crate::load::check_output(args.output, true, args.force)?;
    if args
        .input
        .canonicalize()
        .ok()
        .is_some_and(|c| args.output.canonicalize().ok() == Some(c))
        && !args.force
    {
        bail!(
            "{} is both the input and the output: pass --force to rewrite it in place",
            args.input.display()
        );
    }
    let model = crate::load::load(Some(args.input))?;
    if model.clips.is_empty() {
        bail!(
            "{}: the model has no clips to compress",
            args.input.display()
        );
    }
    let started = Instant::now();
    let (clips, reports) = compress_all(&model, args.tolerance, args.shell, Some(args.input))
        .with_context(|| args.input.display().to_string())?;
    let seconds = started.elapsed().as_secs_f64();
    print_report(
        &reports,
        &settings(&model, args.tolerance, args.shell),
        seconds,
        args.json,
    );
    let mut runtime = model.clone();
    runtime.clips.clear();
    sinew_formats::write_snw_file(&runtime, &clips, args.output)?;
    let size = std::fs::metadata(args.output).map(|m| m.len()).unwrap_or(0);
    if !args.json {
        println!(
            "wrote {} ({size} bytes: the model and {} compressed clips)",
            args.output.display(),
            clips.len()
        );
    }
    Ok(())
}

fn print_report(reports: &[Timed], s: &Settings, seconds: f64, json: bool) {
    warn_unmet(reports, s);
    let totals = Totals::of(reports);
    if json {
        print_json(reports, s, &totals, seconds);
    } else {
        print_table(reports, s, &totals, seconds);
    }
}

/// A warning for each clip whose tolerance was not met, saying why.
fn warn_unmet(reports: &[Timed], s: &Settings) {
    for (r, _) in reports {
        let mesh_over = r
            .mesh_error
            .zip(s.mesh_tolerance)
            .filter(|(e, m)| e.max > *m);
        if r.virtual_error.max <= s.tolerance && mesh_over.is_none() {
            continue;
        }
        let why = if r.unit_deviation > 1e-5 {
            format!(
                "its rotation keys are up to {:.1e} off unit length, and rotations are stored unit length",
                r.unit_deviation
            )
        } else {
            "it is finer than f32 keys of this model's size can hold".to_string()
        };
        eprintln!(
            "warning: clip '{}': the tolerance was not met (virtual-vertex error {:.3e} for {:.3e}, skinned {}): {why}",
            r.clip,
            r.virtual_error.max,
            s.tolerance,
            r.mesh_error
                .map_or("-".into(), |m| format!("{:.3e}", m.max)),
        );
    }
}

/// Sizes and worst errors over every clip.
struct Totals {
    raw: usize,
    packed: usize,
    consts: usize,
    removal: usize,
    virtual_max: f32,
    mesh_max: f32,
}

impl Totals {
    fn of(reports: &[Timed]) -> Self {
        let sum = |f: fn(&Report) -> usize| -> usize { reports.iter().map(|r| f(&r.0)).sum() };
        Totals {
            raw: sum(|r| r.raw_bytes),
            packed: sum(|r| r.compressed_bytes),
            consts: sum(|r| r.after_constants_bytes),
            removal: sum(|r| r.after_removal_bytes),
            virtual_max: (reports.iter().map(|r| r.0.virtual_error.max)).fold(0.0, f32::max),
            mesh_max: (reports.iter().filter_map(|r| r.0.mesh_error.map(|m| m.max)))
                .fold(0.0, f32::max),
        }
    }
}

/// The report as one JSON object on stdout.
fn print_json(reports: &[Timed], s: &Settings, t: &Totals, seconds: f64) {
    let clips: Vec<_> = reports
        .iter()
        .map(|(r, secs)| {
            serde_json::json!({
                "clip": r.clip, "frames": r.frames, "raw_bytes": r.raw_bytes,
                "compressed_bytes": r.compressed_bytes, "ratio": r.ratio(),
                "after_constants_bytes": r.after_constants_bytes,
                "after_removal_bytes": r.after_removal_bytes,
                "rest_channels": r.rest_channels, "constant_channels": r.constant_channels,
                "animated_channels": r.animated_channels, "keys_kept": r.keys_kept,
                "keys_before": r.keys_before,
                "virtual_max": r.virtual_error.max, "virtual_p99": r.virtual_error.p99,
                "mesh_max": r.mesh_error.map(|m| m.max), "mesh_p99": r.mesh_error.map(|m| m.p99),
                "rounds": r.rounds, "seconds": secs, "unit_deviation": r.unit_deviation,
            })
        })
        .collect();
    let v = serde_json::json!({
        "tolerance": s.tolerance, "shell_distance": s.shell, "mesh_tolerance": s.mesh_tolerance,
        "raw_bytes": t.raw, "compressed_bytes": t.packed,
        "ratio": t.raw as f64 / t.packed.max(1) as f64,
        "after_constants_bytes": t.consts, "after_removal_bytes": t.removal,
        "virtual_max": t.virtual_max, "mesh_max": t.mesh_max, "seconds": seconds, "clips": clips,
    });
    println!("{v}");
}

/// The report as a table, a row per clip and the totals.
fn print_table(reports: &[Timed], s: &Settings, t: &Totals, seconds: f64) {
    println!(
        "tolerance {:.3e}, shell distance {:.3e}, skinned vertices within {:.3e} (model units)",
        s.tolerance,
        s.shell,
        s.mesh_tolerance.unwrap_or(f32::NAN)
    );
    println!(
        "{:<24} {:>6} {:>10} {:>10} {:>7} {:>10} {:>10} {:>10} {:>10} {:>7}",
        "clip",
        "frames",
        "raw B",
        "packed B",
        "ratio",
        "virt max",
        "virt p99",
        "mesh max",
        "mesh p99",
        "s"
    );
    for (r, secs) in reports {
        let (mm, mp) = r
            .mesh_error
            .map(|m| (format!("{:.3e}", m.max), format!("{:.3e}", m.p99)))
            .unwrap_or(("-".into(), "-".into()));
        println!(
            "{:<24} {:>6} {:>10} {:>10} {:>6.1}x {:>10.3e} {:>10.3e} {:>10} {:>10} {:>7.3}",
            r.clip.chars().take(24).collect::<String>(),
            r.frames,
            r.raw_bytes,
            r.compressed_bytes,
            r.ratio(),
            r.virtual_error.max,
            r.virtual_error.p99,
            mm,
            mp,
            secs
        );
    }
    let (raw, packed) = (t.raw, t.packed);
    println!(
        "total: {raw} raw bytes -> {packed} bytes ({:.1}:1): constant/rest channels {:.1}x, key removal {:.1}x, quantisation {:.1}x; max error {:.3e} virtual, {:.3e} mesh; {:.3} s",
        raw as f64 / packed.max(1) as f64,
        raw as f64 / t.consts.max(1) as f64,
        t.consts as f64 / t.removal.max(1) as f64,
        t.removal as f64 / packed.max(1) as f64,
        t.virtual_max,
        t.mesh_max,
        seconds
    );
}
