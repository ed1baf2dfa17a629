//! `sinew bench --gpu`: N instances of a model, each at its own clip time, skinned by the
//! compute pass and drawn by the instanced vertex-shader path, on the adapter found; with a
//! GPU buffer copy of the same bytes as the baseline measured in the same run.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use glam::{Mat4, Vec3};
use serde_json::json;
use sinew::{Character, Rig};
use sinew_render::compute::{ComputeSkinner, SkinJob};
use sinew_render::wgpu;
use sinew_render::{Camera, RenderOptions, Renderer, Textures, bounds_over_clip, facing};

use crate::load::model_name;

/// Median of `runs` wall-clock timings of `f` in milliseconds (after one warm-up call).
fn median_ms(runs: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    let mut t = Vec::with_capacity(runs);
    for _ in 0..runs {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(f64::total_cmp);
    Ok(t[t.len() / 2])
}

/// Timing runs per measurement (the median is reported).
const RUNS: usize = 9;

/// `sinew bench --gpu [MODEL] [--instances N] [--json]`.
pub fn run(path: Option<&Path>, instances: usize, as_json: bool) -> Result<()> {
    let (model, rig): (_, Rig) = crate::load::load_rig(path)?;
    if model.vertex_count() == 0 {
        bail!("{} has no vertices to skin", model_name(path));
    }
    let mut renderer = Renderer::headless()?;
    let skinner = ComputeSkinner::new(&renderer.gpu);
    let clip = (!model.clips.is_empty()).then_some(0);
    let bounds = bounds_over_clip(&model, clip);
    let (mut frames, worlds) = posed_crowd(&model, &rig, clip, bounds, instances)?;
    let jobs = prepare_jobs(&renderer, &skinner, &model, instances)?;
    let compute = time_compute(&renderer, &skinner, &model, jobs, &mut frames, &worlds)?;
    let copy_ms = copy_baseline_ms(&renderer, compute.moved)?;
    let draw_ms = time_draw(&mut renderer, &model, &frames, &worlds, bounds)?;
    let adapter = renderer.gpu.describe();
    let v = json!({
        "model": model_name(path),
        "adapter": adapter,
        "instances": instances,
        "vertices_per_instance": model.vertex_count(),
        "dispatch_batches": compute.batches,
        "gpu_compute_ms": compute.ms,
        "gpu_compute_dq_ms": compute.dq_ms,
        "gpu_dq_over_lbs": compute.dq_ms / compute.ms,
        "gpu_upload_compute_ms": compute.upload_ms,
        "gpu_bytes_moved": compute.moved,
        "gpu_copy_same_bytes_ms": copy_ms,
        "gpu_compute_over_copy": compute.ms / copy_ms,
        "gpu_draw_ms": draw_ms,
        "gpu_compute_and_draw_ms": compute.upload_ms + draw_ms,
    });
    if as_json {
        println!("{}", serde_json::to_string(&v)?);
        return Ok(());
    }
    println!(
        "{} on {adapter}: {instances} instances x {} vertices ({} dispatch batches)",
        model_name(path),
        model.vertex_count(),
        compute.batches
    );
    let (ms, dq_ms) = (compute.ms, compute.dq_ms);
    println!(
        "  compute skinning          {ms:.3} ms ({:.1} MB moved; a GPU copy of the same bytes: {copy_ms:.3} ms, {:.2}x)",
        compute.moved as f64 / 1e6,
        ms / copy_ms
    );
    println!(
        "  compute, dual quaternion  {dq_ms:.3} ms ({:.2}x linear)",
        dq_ms / ms
    );
    println!("  palettes uploaded + skin  {:.3} ms", compute.upload_ms);
    println!("  drawn (instanced, 720p)   {draw_ms:.3} ms");
    Ok(())
}

/// `instances` characters each at its own time of `clip` (spread by the golden ratio), on
/// a grid spaced by the clip's `bounds`.
fn posed_crowd(
    model: &sinew::Model,
    rig: &Rig,
    clip: Option<usize>,
    (lo, hi): (Vec3, Vec3),
    instances: usize,
) -> Result<(Vec<Character>, Vec<Mat4>)> {
    let (t0, t1) = clip.map_or((0.0, 0.0), |c| model.clips[c].time_range());
    let step = 1.25 * (hi - lo).max_element();
    let side = (instances as f32).sqrt().ceil() as usize;
    let mut frames = Vec::with_capacity(instances);
    let mut worlds = Vec::with_capacity(instances);
    for i in 0..instances {
        let mut f = Character::posing_only(rig);
        f.pose(rig, clip, t0 + (t1 - t0) * (i as f32 * 0.618_034).fract())?;
        frames.push(f);
        worlds.push(Mat4::from_translation(Vec3::new(
            (i % side) as f32 * step,
            0.0,
            (i / side) as f32 * step,
        )));
    }
    Ok((frames, worlds))
}

/// Skinning jobs in batches whose output fits one storage binding: (first instance, job).
fn prepare_jobs(
    renderer: &Renderer,
    skinner: &ComputeSkinner,
    model: &sinew::Model,
    instances: usize,
) -> Result<Vec<(usize, SkinJob)>> {
    let gpu = &renderer.gpu;
    let per_instance = model.vertex_count() as u64 * 48;
    let limit = gpu.device.limits().max_storage_buffer_binding_size;
    let batch = ((limit / per_instance).max(1) as usize).min(instances);
    let mut jobs = Vec::new();
    for at in (0..instances).step_by(batch) {
        let n = batch.min(instances - at);
        jobs.push((at, skinner.prepare(gpu, model, n as u32)?));
    }
    Ok(jobs)
}

/// The compute pass's timings.
struct ComputeTimes {
    /// The pass alone, linear blend skinning.
    ms: f64,
    /// The pass alone, dual quaternions.
    dq_ms: f64,
    /// Blocks written (palettes, world transforms, morph weights), dispatched, waited for.
    upload_ms: f64,
    /// Bytes the pass reads and writes.
    moved: u64,
    /// Dispatch batches.
    batches: usize,
}

/// Times the compute pass: with its uploads, alone, and alone with dual quaternions.
fn time_compute(
    renderer: &Renderer,
    skinner: &ComputeSkinner,
    model: &sinew::Model,
    mut jobs: Vec<(usize, SkinJob)>,
    frames: &mut [Character],
    worlds: &[Mat4],
) -> Result<ComputeTimes> {
    let gpu = &renderer.gpu;
    // Writes every batch's blocks and dispatches them.
    let upload = |jobs: &mut [(usize, SkinJob)], frames: &[Character]| -> Result<()> {
        for (at, job) in jobs {
            let n = job.instances as usize;
            let (f, w) = (&frames[*at..*at + n], &worlds[*at..*at + n]);
            skinner.dispatch(gpu, job, model, f, w)?;
        }
        Ok(())
    };
    // The pass alone (blocks already on the GPU), waited for.
    let pass = |jobs: &[(usize, SkinJob)]| -> Result<()> {
        for (_, job) in jobs {
            skinner.encode_and_submit(gpu, job);
        }
        Ok(gpu.wait()?)
    };
    let upload_ms = median_ms(RUNS, || {
        upload(&mut jobs, frames)?;
        Ok(gpu.wait()?)
    })?;
    let ms = median_ms(RUNS, || pass(&jobs))?;
    // The same with dual quaternions (blocks rewritten once, then the pass alone).
    for f in frames.iter_mut() {
        f.skinning = sinew::Skinning::DualQuaternion;
    }
    upload(&mut jobs, frames)?;
    let dq_ms = median_ms(RUNS, || pass(&jobs))?;
    for f in frames.iter_mut() {
        f.skinning = sinew::Skinning::Linear;
    }
    Ok(ComputeTimes {
        ms,
        dq_ms,
        upload_ms,
        moved: jobs.iter().map(|j| j.1.bytes_moved()).sum(),
        batches: jobs.len(),
    })
}

/// Baseline: a GPU copy of half the bytes the pass moves (read + write = the same total).
fn copy_baseline_ms(renderer: &Renderer, moved: u64) -> Result<f64> {
    let gpu = &renderer.gpu;
    let half = (moved / 2).div_ceil(4) * 4;
    let chunk = half.min(gpu.device.limits().max_buffer_size / 4 * 4).max(4);
    let mk = |usage| {
        gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bandwidth baseline"),
            size: chunk,
            usage,
            mapped_at_creation: false,
        })
    };
    let src = mk(wgpu::BufferUsages::COPY_SRC);
    let dst = mk(wgpu::BufferUsages::COPY_DST);
    let copies = half.div_ceil(chunk);
    median_ms(RUNS, || {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        for _ in 0..copies {
            enc.copy_buffer_to_buffer(&src, 0, &dst, 0, chunk);
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        Ok(())
    })
}

/// Every instance drawn by the instanced vertex-shader path, 1280x720, no read-back.
fn time_draw(
    renderer: &mut Renderer,
    model: &sinew::Model,
    frames: &[Character],
    worlds: &[Mat4],
    (lo, hi): (Vec3, Vec3),
) -> Result<f64> {
    let mut model_gpu = renderer.upload(model, &Textures::new())?;
    renderer.update_instances(&mut model_gpu, model, frames, worlds)?;
    let far = worlds.last().map_or(Vec3::ZERO, |w| w.w_axis.truncate());
    let bounds = (lo, hi + far);
    let camera = Camera::framing(bounds.0, bounds.1, 16.0 / 9.0, facing(model));
    let opts = RenderOptions {
        width: 1280,
        height: 720,
        ..Default::default()
    };
    median_ms(RUNS, || {
        renderer.draw_offscreen(&model_gpu, &camera, bounds, &opts);
        renderer.gpu.wait()?;
        Ok(())
    })
}
