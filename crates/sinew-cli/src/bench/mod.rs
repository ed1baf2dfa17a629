//! `sinew bench`: load, pose, skin and crowd timings with same-run baselines, one
//! measurement per function: the pose steps ([`pose`]), skinning and the deformation job
//! ([`skinning`]), the baselines (a memcpy and the book's port, [`baseline`]), the crowd
//! ([`crowd`]), then one report ([`report`]) as JSON or text.

mod baseline;
mod crowd;
mod graph;
mod pose;
mod report;
mod skinning;

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use sinew::Model;

use crate::load::{load, model_name};

/// Median time of one call of `f`, in ns: batches of calls sized to ~2 ms, 21 batches.
pub fn median_ns(mut f: impl FnMut()) -> f64 {
    f();
    let t = Instant::now();
    let mut reps = 0u64;
    while t.elapsed().as_micros() < 2000 || reps < 1 {
        f();
        reps += 1;
    }
    let mut samples: Vec<f64> = (0..21)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_nanos() as f64 / reps as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

pub(crate) fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// What the benchmark runs on: the skinned meshes, the largest of them (the deformation job
/// and the book's port run on it) and its skin, and whether the model is M3D-shaped.
pub(crate) struct Subject {
    /// Indices of the skinned meshes.
    pub skinned: Vec<usize>,
    /// The largest skinned mesh.
    pub mesh: usize,
    /// Its skin.
    pub skin: usize,
    /// Every track of clip 0 keyed together, one skin, one root (the book's port applies).
    pub m3d_like: bool,
}

impl Subject {
    fn of(model: &Model, path: Option<&Path>) -> Result<Self> {
        let skinned: Vec<usize> = (0..model.meshes.len())
            .filter(|&i| model.meshes[i].skin.is_some() && model.meshes[i].is_skinned())
            .collect();
        let Some(&mesh) = skinned
            .iter()
            .max_by_key(|&&i| (model.meshes[i].vertex_count(), std::cmp::Reverse(i)))
        else {
            bail!("{} has no skinned mesh to benchmark", model_name(path));
        };
        if model.clips.is_empty() {
            bail!("{} has no clip to benchmark", model_name(path));
        }
        let m3d_like = model.clips[0]
            .tracks
            .iter()
            .all(|t| t.is_keyframed_together() && !t.translation.is_empty())
            && model.skins.len() == 1
            && model.skeleton.parents.first() == Some(&None);
        Ok(Self {
            skin: model.meshes[mesh].skin.unwrap_or(0),
            skinned,
            mesh,
            m3d_like,
        })
    }
}

/// `sinew bench [MODEL] [--instances N] [--json]`.
pub fn run(path: Option<&Path>, instances: usize, as_json: bool) -> Result<()> {
    let model = load(path)?;
    let subject = Subject::of(&model, path)?;
    let load_ns = measure_load(path, &model)?;
    let fbx = measure_fbx(path)?;
    let rig = sinew::Rig::build(&model)?;
    let pose = pose::measure(&model, &rig, subject.skin)?;
    let skinning = skinning::measure(&model, &subject, &pose)?;
    let baseline = baseline::measure(&model, &subject, &pose, &skinning);
    let crowd = crowd::measure(&model, &rig, instances, pose.mixer_heap_bytes)?;
    let graph = graph::measure(&model, &rig)?;
    let snw = crate::bench_snw::run(&model, &rig)?;
    let figures = report::Figures {
        model: model_name(path),
        bones: model.skeleton.len(),
        rigid_vertices: model.vertex_count() - skinning.vertices,
        instances,
        load_ns,
        fbx,
        pose,
        skinning,
        baseline,
        crowd,
        graph,
        snw,
    };

    if as_json {
        println!("{}", serde_json::to_string(&report::json(&figures))?);
    } else {
        report::text(&figures);
    }
    Ok(())
}

/// For an FBX: its load by sinew and its parse by ufbx alone, both from memory, `(load_ns,
/// parse_ns)`.
fn measure_fbx(path: Option<&Path>) -> Result<Option<(f64, f64)>> {
    let Some(p) = path.filter(|p| crate::load::extension(p) == "fbx") else {
        return Ok(None);
    };
    let name = p.display().to_string();
    let bytes = sinew_formats::file::read_regular(p, sinew_formats::file::MAX_MODEL_BYTES)?;
    let opts = sinew_formats::FbxOptions::default();
    let load_ns = median_ns(|| {
        black_box(sinew_formats::read_fbx_with(&name, &bytes, &opts).ok());
    });
    let parse_ns = median_ns(|| {
        black_box(sinew_formats::fbx::parse_fbx_only(&name, &bytes, &opts).ok());
    });
    Ok(Some((load_ns, parse_ns)))
}

/// Load: the file as given (from the page cache), or the demo's M3D text from memory.
fn measure_load(path: Option<&Path>, model: &Model) -> Result<f64> {
    Ok(match path.filter(|p| p.as_os_str() != "demo") {
        Some(p) => median_ns(|| {
            black_box(load(Some(p)).ok());
        }),
        None => {
            let text = sinew_formats::write_m3d(model)?;
            median_ns(|| {
                black_box(sinew_formats::read_m3d("demo.m3d", text.as_bytes()).ok());
            })
        }
    })
}
