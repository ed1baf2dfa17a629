//! `sinew bench`: load, pose, skin and crowd timings with same-run baselines.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use glam::{Mat4, Vec3, Vec4};
use serde_json::json;
use sinew::crowd::{update_crowd, update_crowd_parallel};
use sinew::fast_skin::FastSkin;
use sinew::pose::{local_to_model, skinning_matrices};
use sinew::{Character, LoopMode};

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

fn cpu_name() -> String {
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

/// One two-bone and one aim IK job on the pose of `posed`, in ns; `None` without a chain of
/// three bones.
fn ik_bench(model: &sinew::Model, posed: &sinew::Character) -> Result<Option<f64>> {
    use sinew::ik::{AimIk, TwoBoneIk, aim, two_bone};
    let s = &model.skeleton;
    let Some(end) = (0..s.len())
        .filter(|&b| s.depth(b) >= 2)
        .max_by_key(|&b| (s.depth(b), b))
    else {
        return Ok(None);
    };
    let mid = s.parents[end].unwrap_or(0);
    let start = s.parents[mid].unwrap_or(0);
    let (mut locals, mut mats) = (posed.locals.clone(), posed.to_root.clone());
    let p = |b: usize| mats[b].w_axis.truncate();
    let (a, c) = (p(start), p(end));
    // A target a little closer than the end is now, bending toward an arbitrary side.
    let leg = TwoBoneIk::new(start, mid, end, a + (c - a) * 0.8, Vec3::new(0.3, 0.2, 1.0));
    let look = AimIk::new(
        start,
        Vec3::Z,
        Vec3::Y,
        Vec3::Y,
        a + Vec3::new(1.0, 0.5, 2.0),
    );
    let parents = &s.parents;
    two_bone(parents, &leg, &mut locals, &mut mats)?;
    aim(parents, &look, &mut locals, &mut mats)?;
    Ok(Some(median_ns(|| {
        two_bone(parents, black_box(&leg), &mut locals, &mut mats).unwrap();
        aim(parents, black_box(&look), &mut locals, &mut mats).unwrap();
        black_box(&mats);
    })))
}

/// Memory the crowd benchmark may use (2 GiB).
const MAX_CROWD_BYTES: u64 = 2 << 30;

/// `sinew bench [MODEL] [--instances N] [--json]`.
pub fn run(path: Option<&Path>, instances: usize, as_json: bool) -> Result<()> {
    let model = load(path)?;
    // Skinning covers every skinned mesh; the deformation job and the book's port run on
    // the largest.
    let skinned: Vec<usize> = (0..model.meshes.len())
        .filter(|&i| model.meshes[i].skin.is_some() && model.meshes[i].is_skinned())
        .collect();
    let Some(&mesh_index) = skinned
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
    let mesh = &model.meshes[mesh_index];
    let skin = mesh.skin.unwrap_or(0);

    // Load: the file as given (from the page cache), or the demo's M3D text from memory.
    let load_ns = match path.filter(|p| p.as_os_str() != "demo") {
        Some(p) => median_ns(|| {
            black_box(load(Some(p)).ok());
        }),
        None => {
            let text = sinew_formats::write_m3d(&model)?;
            median_ns(|| {
                black_box(sinew_formats::read_m3d("demo.m3d", text.as_bytes()).ok());
            })
        }
    };

    // Pose: runtime animation, advancing one 60 Hz frame per call, then to-root and palette.
    let rig = sinew::Rig::build(&model)?;
    let anims = &rig.animations();
    let mut inst = Character::playing(&rig, 0, 0.0, 1.0, LoopMode::Loop)?;
    let pose_ns = median_ns(|| {
        inst.update(&rig, 1.0 / 60.0).unwrap();
        black_box(&inst.palettes);
    });
    let palette = inst.palettes[skin].clone();
    // Layers: two normal layers (clip 0 and the second clip, or clip 0 at another phase)
    // and one additive layer (the second clip's delta from its start), sample to palette.
    let second = 1 % model.clips.len();
    let mut layered_rig = sinew::Rig::build(&model)?;
    let delta = sinew_offline::additive::add_to_rig(
        &mut layered_rig,
        &model,
        second,
        sinew_offline::additive::Reference::Start,
    )?;
    let mut layered = Character::playing(&layered_rig, 0, 0.0, 1.0, LoopMode::Loop)?;
    let options = |weight| sinew::mixer::LayerOptions {
        weight,
        ..Default::default()
    };
    let l = layered
        .mixer
        .add_layer(&layered_rig, second, options(0.5))?;
    if second == 0
        && let Some(layer) = layered.mixer.layer_mut(l)
    {
        layer
            .player
            .seek(0.5 * (layer.player.start() + layer.player.end()));
    }
    layered.mixer.add_layer(&layered_rig, delta, options(0.7))?;
    let blend2_ns = median_ns(|| {
        layered.update(&layered_rig, 1.0 / 60.0).unwrap();
        black_box(&layered.palettes);
    });
    // IK: a two-bone chain ending at the deepest bone and an aim at the same chain's start,
    // each re-running to-root from its first joint (on the last posed skeleton).
    let ik_ns = ik_bench(&model, &layered)?;
    // The three steps of a pose, alone (same buffers).
    let mut cursor = anims[0].cursor();
    let (start, end) = model.clips[0].time_range();
    let mut ts = start;
    let mut locals = model.skeleton.rest.clone();
    let sample_ns = median_ns(|| {
        ts += 1.0 / 60.0;
        if ts > end {
            ts = start;
        }
        anims[0]
            .sample(&mut cursor, &model.skeleton.rest, ts, &mut locals)
            .unwrap();
        black_box(&locals);
    });
    let mut mats = vec![Mat4::IDENTITY; model.skeleton.len()];
    let to_root_ns = median_ns(|| {
        local_to_model(
            &model.skeleton.parents,
            black_box(&locals),
            Mat4::IDENTITY,
            &mut mats,
        )
        .unwrap();
        black_box(&mats);
    });
    let sk = &model.skins[skin];
    let mut pal = vec![Mat4::IDENTITY; sk.joints.len()];
    let palette_ns = median_ns(|| {
        skinning_matrices(black_box(&mats), &sk.joints, &sk.inverse_binds, &mut pal).unwrap();
        black_box(&pal);
    });

    // Skinning (one thread), positions only and full, every skinned mesh by its skin's
    // palette.
    let fast = FastSkin::new(mesh);
    let all: Vec<(FastSkin, usize)> = skinned
        .iter()
        .map(|&i| {
            let m = &model.meshes[i];
            (FastSkin::new(m), m.skin.unwrap_or(0))
        })
        .collect();
    let mut outs: Vec<sinew::skin::SkinnedVertices> = all.iter().map(|(f, _)| f.output()).collect();
    let n: usize = all.iter().map(|(f, _)| f.len()).sum();
    let palettes = &inst.palettes;
    let skin_positions_ns = median_ns(|| {
        for ((f, s), o) in all.iter().zip(&mut outs) {
            f.skin_positions(&palettes[*s], 0, &mut o.positions)
                .unwrap();
        }
        black_box(&outs);
    });
    let skin_full_ns = median_ns(|| {
        for ((f, s), o) in all.iter().zip(&mut outs) {
            f.skin_full(
                &palettes[*s],
                0,
                &mut o.positions,
                &mut o.normals,
                &mut o.tangents,
            )
            .unwrap();
        }
        black_box(&outs);
    });
    // The deformation job in the mesh's order: linear, dual quaternion, and linear after
    // morph targets (every target at weight 0.5, each moving every vertex, where the mesh
    // has none of its own).
    let mut in_order = sinew::skin::SkinnedVertices::for_mesh(mesh);
    let mut deform_scratch = sinew::deform::DeformScratch::for_skin(&fast, palette.len());
    let mut deform_ns = |f: &FastSkin, w: &[f32], method: sinew::Skinning| {
        median_ns(|| {
            f.deform(&palette, w, method, &mut deform_scratch, &mut in_order)
                .unwrap();
            black_box(&in_order.positions);
        })
    };
    let lbs_ns = deform_ns(&fast, &[], sinew::Skinning::Linear);
    let dq_ns = deform_ns(&fast, &[], sinew::Skinning::DualQuaternion);
    let mut morphed = mesh.clone();
    if morphed.morph_targets.is_empty() {
        morphed.morph_targets = (0..4)
            .map(|k| sinew::morph::MorphTarget {
                name: format!("bench{k}"),
                positions: mesh.normals.iter().map(|n| *n * 0.01).collect(),
                normals: mesh.normals.iter().map(|n| *n * 0.1).collect(),
                tangents: Vec::new().into(),
            })
            .collect();
    }
    let morph_fast = FastSkin::new(&morphed);
    let morph_targets = morphed.morph_targets.len();
    let morph_ns = deform_ns(
        &morph_fast,
        &vec![0.5; morph_targets],
        sinew::Skinning::Linear,
    );
    // The same meshes split over rayon's threads (contiguous ranges of each mesh's sorted
    // order, all meshes' ranges in one parallel loop).
    let threads = rayon::current_num_threads();
    let skin_full_threads_ns = {
        use rayon::prelude::*;
        let chunk = n.div_ceil(threads).clamp(1, 4096);
        median_ns(|| {
            let mut jobs = Vec::new();
            for ((f, s), o) in all.iter().zip(&mut outs) {
                let parts = o
                    .positions
                    .chunks_mut(chunk)
                    .zip(o.normals.chunks_mut(chunk))
                    .zip(o.tangents.chunks_mut(chunk))
                    .enumerate();
                for (i, ((p, nn), t)) in parts {
                    jobs.push((f, *s, i * chunk, p, nn, t));
                }
            }
            jobs.into_par_iter()
                .for_each(|(f, s, at, p, nn, t)| f.skin_full(&palettes[s], at, p, nn, t).unwrap());
            black_box(&outs);
        })
    };

    // Baseline (a): a copy of as many bytes as the full skinning reads and writes.
    let (read, written) = FastSkin::bytes_per_vertex();
    let bytes = n * (read + written);
    let src = vec![1u8; bytes];
    let mut dst = vec![0u8; bytes];
    let memcpy_ns = median_ns(|| {
        dst.copy_from_slice(black_box(&src));
        black_box(&dst);
    });

    // Baseline (b): the book's algorithm, straightforwardly ported (M3D-shaped models).
    let (book_pose_ns, book_skin_full_ns) = if m3d_like
        && all.len() == 1
        && skin == 0
        && model.skins[0]
            .joints
            .iter()
            .copied()
            .eq(0..model.skeleton.len())
    {
        let clip = &model.clips[0];
        let (start, end) = clip.time_range();
        let mut t = start;
        let mut finals = Vec::new();
        let bp = median_ns(|| {
            t += 1.0 / 60.0;
            if t > end {
                t = start;
            }
            crate::book::final_transforms(
                clip,
                &model.skeleton.parents,
                &model.skins[0].inverse_binds,
                t,
                &mut finals,
            );
            black_box(&finals);
        });
        let (mut p, mut nn, mut tt) = (
            vec![Vec3::ZERO; n],
            vec![Vec3::ZERO; n],
            vec![Vec4::ZERO; n],
        );
        let bs = median_ns(|| {
            crate::book::skin(mesh, &palette, &mut p, &mut nn, &mut tt);
            black_box(&p);
        });
        (Some(bp), Some(bs))
    } else {
        (None, None)
    };

    // Crowd: N instances, each its own clip, start time and speed, one frame. Its memory is
    // known before anything is allocated: refuse a crowd past the budget, with the numbers.
    let bones = model.skeleton.len();
    let per_instance = std::mem::size_of::<Character>()
        + model
            .skins
            .iter()
            .map(|s| s.joints.len() * std::mem::size_of::<glam::Mat4>() + 24)
            .sum::<usize>()
        + bones * (std::mem::size_of::<sinew::Transform>() + std::mem::size_of::<glam::Mat4>())
        + model
            .meshes
            .iter()
            .map(|m| m.morph_targets.len() * 4 + 24)
            .sum::<usize>()
        + inst.mixer.heap_bytes();
    let need = per_instance as u64 * instances as u64;
    if need > MAX_CROWD_BYTES {
        bail!(
            "--instances {instances}: the crowd would need {need} bytes ({per_instance} per instance), more than the {MAX_CROWD_BYTES} bytes this benchmark allows"
        );
    }
    let mut crowd: Vec<Character> = (0..instances)
        .map(|i| {
            let c = i % anims.len();
            let (s, e) = model.clips[c].time_range();
            Character::playing(
                &rig,
                c,
                s + (e - s) * ((i * 7919) % 1000) as f32 / 1000.0,
                0.5 + (i % 5) as f32 * 0.25,
                LoopMode::Loop,
            )
        })
        .collect::<Result<_, _>>()?;
    let crowd_ns = median_ns(|| update_crowd_parallel(&rig, &mut crowd, 1.0 / 60.0).unwrap());
    let crowd_serial_ns = median_ns(|| update_crowd(&rig, &mut crowd, 1.0 / 60.0).unwrap());

    let snw = crate::bench_snw::run(&model, &rig)?;

    let ratio = |a: Option<f64>, b: f64| a.map(|a| a / b);
    let v = json!({
        "model": model_name(path),
        "cpu": cpu_name(),
        "bones": model.skeleton.len(),
        "vertices": n,
        "skinned_meshes": all.len(),
        "rigid_vertices": model.vertex_count() - n,
        "deform_mesh_vertices": fast.len(),
        "instances": instances,
        "threads": threads,
        "load_ns": load_ns,
        "pose_ns": pose_ns,
        "pose_sample_ns": sample_ns,
        "pose_to_root_ns": to_root_ns,
        "pose_palette_ns": palette_ns,
        "blend2_ns": blend2_ns,
        "blend2_over_pose": blend2_ns / pose_ns,
        "ik_ns": ik_ns,
        "skin_positions_ns": skin_positions_ns,
        "deform_lbs_ns": lbs_ns,
        "deform_dq_ns": dq_ns,
        "deform_dq_over_lbs": dq_ns / lbs_ns,
        "deform_morph_targets": morph_targets,
        "deform_morph_lbs_ns": morph_ns,
        "deform_morph_over_lbs": morph_ns / lbs_ns,
        "skin_full_ns": skin_full_ns,
        "skin_full_threads_ns": skin_full_threads_ns,
        "crowd_ns": crowd_ns,
        "crowd_serial_ns": crowd_serial_ns,
        "memcpy_ns": memcpy_ns,
        "memcpy_bytes": bytes,
        "book_pose_ns": book_pose_ns,
        "book_skin_full_ns": book_skin_full_ns,
        "skin_positions_ns_per_vertex": skin_positions_ns / n as f64,
        "skin_full_ns_per_vertex": skin_full_ns / n as f64,
        "skin_full_over_memcpy": skin_full_ns / memcpy_ns,
        "pose_speedup_over_book": ratio(book_pose_ns, pose_ns),
        "skin_speedup_over_book": ratio(book_skin_full_ns, skin_full_ns),
        "influence_groups": fast.group_ends,
        "raw_bytes": snw.raw_bytes,
        "compressed_bytes": snw.compressed_bytes,
        "compression_ratio": snw.raw_bytes as f64 / snw.compressed_bytes.max(1) as f64,
        "compress_s": snw.compress_s,
        "raw_sample_ns": snw.raw_sample_ns,
        "compressed_sample_ns": snw.compressed_sample_ns,
        "compressed_backward_ns": snw.compressed_backward_ns,
        "compressed_random_ns": snw.compressed_random_ns,
        "compressed_over_raw_sample": snw.compressed_sample_ns / snw.raw_sample_ns,
        "snw_bytes": snw.snw_bytes,
        "snw_load_ns": snw.snw_load_ns,
        "snw_load_over_load": snw.snw_load_ns / load_ns,
    });
    if as_json {
        println!("{}", serde_json::to_string(&v)?);
        return Ok(());
    }
    let us = |x: f64| format!("{:.2} µs", x / 1000.0);
    let opt = |x: Option<f64>| x.map_or("n/a (not M3D-shaped)".to_string(), us);
    let times = |x: Option<f64>| x.map_or(String::new(), |r| format!("  ({r:.1}x)"));
    println!(
        "sinew bench: {} on {} ({threads} threads)",
        model_name(path),
        cpu_name()
    );
    println!(
        "  bones {}, vertices {n} skinned in {} meshes (and {} rigid, moved by their nodes); the largest ({} vertices) has influence groups (1/2/3/4/8) ending at {:?}",
        model.skeleton.len(),
        all.len(),
        model.vertex_count() - n,
        fast.len(),
        fast.group_ends
    );
    println!("  load                      {}", us(load_ns));
    println!(
        "  pose (sample+root+palette) {}   book port {}{}",
        us(pose_ns),
        opt(book_pose_ns),
        times(ratio(book_pose_ns, pose_ns))
    );
    println!(
        "    sample {} + to-root {} + palette {}",
        us(sample_ns),
        us(to_root_ns),
        us(palette_ns)
    );
    println!(
        "  two layers + additive pose {}   ({:.2}x the pose)",
        us(blend2_ns),
        blend2_ns / pose_ns
    );
    match ik_ns {
        Some(ns) => println!("  IK two-bone + aim          {}", us(ns)),
        None => println!("  IK two-bone + aim          n/a (no chain of three bones)"),
    }
    println!(
        "  skin positions             {}   {:.2} ns/vertex",
        us(skin_positions_ns),
        skin_positions_ns / n as f64
    );
    println!(
        "  skin full (p+n+t)          {}   {:.2} ns/vertex, {:.2}x the memcpy of its {} bytes ({})",
        us(skin_full_ns),
        skin_full_ns / n as f64,
        skin_full_ns / memcpy_ns,
        bytes,
        us(memcpy_ns)
    );
    println!(
        "  skin full, {threads} threads       {}",
        us(skin_full_threads_ns)
    );
    println!(
        "  deform (largest mesh, its order): LBS {}, dual quaternion {} ({:.2}x), LBS + {morph_targets} morph targets {} ({:.2}x)",
        us(lbs_ns),
        us(dq_ns),
        dq_ns / lbs_ns,
        us(morph_ns),
        morph_ns / lbs_ns
    );
    println!(
        "  book port skin full        {}{}",
        opt(book_skin_full_ns),
        times(ratio(book_skin_full_ns, skin_full_ns))
    );
    println!(
        "  crowd of {instances}, one frame    {} on {threads} threads, {} on one",
        us(crowd_ns),
        us(crowd_serial_ns)
    );
    println!(
        "  compression (all clips)    {} -> {} bytes ({:.1}:1) in {:.3} s",
        snw.raw_bytes,
        snw.compressed_bytes,
        snw.raw_bytes as f64 / snw.compressed_bytes.max(1) as f64,
        snw.compress_s
    );
    println!(
        "  sample clip 0: raw {}, compressed {} ({:.2}x); backward {}, random {}",
        us(snw.raw_sample_ns),
        us(snw.compressed_sample_ns),
        snw.compressed_sample_ns / snw.raw_sample_ns,
        us(snw.compressed_backward_ns),
        us(snw.compressed_random_ns)
    );
    println!(
        "  .snw load ({} bytes)       {}  ({:.3}x the load above)",
        snw.snw_bytes,
        us(snw.snw_load_ns),
        snw.snw_load_ns / load_ns
    );
    Ok(())
}
