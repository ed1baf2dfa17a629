//! Times the compute skinning of N instances of a model per frame (default: soldier.m3d, or
//! the demo when `../shared/data` is absent, 1,000 instances), each at its own time:
//! `cargo run --release -p sinew-render --example compute_bench [MODEL] [INSTANCES]`.
//! Prints the adapter, the median wall-clock time of one frame (upload palettes, dispatch,
//! wait) over 30 frames, and the bytes the pass reads and writes.

use std::time::Instant;

use sinew::{Frame, Model};
use sinew_render::Gpu;
use sinew_render::compute::ComputeSkinner;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/data/soldier/soldier.m3d"
        )
        .to_string()
    });
    let instances: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let model: Model = if std::path::Path::new(&path).exists() {
        if path.ends_with(".m3d") {
            sinew_formats::read_m3d_file(path.as_ref()).unwrap()
        } else {
            sinew_formats::read_gltf_file(path.as_ref()).unwrap()
        }
    } else {
        eprintln!("{path} not found: using the demo character");
        sinew::demo::build()
    };
    let gpu = Gpu::headless().expect("a GPU adapter");
    let skinner = ComputeSkinner::new(&gpu);
    let mesh = model
        .meshes
        .iter()
        .find(|m| m.skin.is_some() && m.is_skinned())
        .expect("a skinned mesh");
    let joints = model.skins[mesh.skin.unwrap()].joints.len();
    // Batches of instances whose output fits one storage binding.
    let per_instance = mesh.vertex_count() as u64 * 48;
    let limit = gpu.device.limits().max_storage_buffer_binding_size;
    let batch = ((limit / per_instance).max(1) as u32).min(instances);
    let jobs: Vec<_> = (0..instances.div_ceil(batch))
        .map(|b| {
            skinner
                .prepare(&gpu, mesh, joints, batch.min(instances - b * batch))
                .unwrap()
        })
        .collect();
    // Palettes for every instance at its own time.
    let mut frame = Frame::new(&model);
    let frame_rig = sinew::Rig::new(&model);
    let (s, e) = model.clips.first().map_or((0.0, 0.0), |c| c.time_range());
    let mut palettes = Vec::with_capacity(instances as usize * joints);
    for i in 0..instances {
        frame
            .pose(
                &model,
                &frame_rig,
                (!model.clips.is_empty()).then_some(0),
                s + (e - s) * (i % 97) as f32 / 97.0,
            )
            .unwrap();
        palettes.extend_from_slice(&frame.palettes[mesh.skin.unwrap()]);
    }
    let mut times = Vec::new();
    for _ in 0..33 {
        let t = Instant::now();
        let mut at = 0usize;
        for job in &jobs {
            let n = job.instances as usize * joints;
            skinner.dispatch(&gpu, job, &palettes[at..at + n]);
            at += n;
        }
        gpu.wait().unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.drain(..3);
    times.sort_by(f64::total_cmp);
    // Each invocation reads its 80-byte bind-pose vertex and up to 4 palette matrices.
    let read = instances as u64 * (mesh.vertex_count() as u64 * 80 + joints as u64 * 64);
    println!("adapter: {}", gpu.describe());
    println!(
        "{instances} instances x {} vertices ({} batches of {batch}), median frame {:.3} ms (min {:.3}); writes {:.1} MB, reads ~{:.1} MB",
        mesh.vertex_count(),
        jobs.len(),
        times[times.len() / 2],
        times[0],
        (instances as u64 * per_instance) as f64 / 1e6,
        read as f64 / 1e6
    );
}
