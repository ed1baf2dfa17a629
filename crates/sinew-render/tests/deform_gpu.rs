//! The GPU's deformation against the CPU's, on whatever adapter is there (Vulkan and GL in
//! CI): the compute pass vertex by vertex (linear and dual-quaternion blending, 8
//! influences, morph targets, non-uniform scale, world transforms), the vertex shader by
//! silhouettes of the same cases, and instanced drawing against single-instance pictures.

use sinew_reference::harness;
#[path = "support/pictures.rs"]
mod pictures;

use glam::{Mat4, Quat, Vec3};
use harness::{Outcome, Skip};
use pictures::{add_cpu_mask, cpu_mask, shoot};
use sinew::morph::MorphTarget;
use sinew::{Character, Model, Rig, Skinning};
use sinew_offline::demo;
use sinew_render::compute::ComputeSkinner;
use sinew_render::{Camera, RenderOptions, Renderer, Textures, bounds_over_clip, facing};

fn main() {
    harness::run(&[
        (
            "compute_matches_the_cpu_for_every_deformation",
            compute_matches_the_cpu_for_every_deformation,
        ),
        (
            "vertex_shader_silhouettes_match_the_cpu_for_every_deformation",
            vertex_shader_silhouettes_match_the_cpu_for_every_deformation,
        ),
        (
            "instanced_picture_equals_the_single_instance_pictures",
            instanced_picture_equals_the_single_instance_pictures,
        ),
    ])
}

fn renderer() -> Result<Renderer, Skip> {
    Renderer::headless().map_err(|e| Skip(e.to_string()))
}

/// The demo with two morph targets on its skinned mesh (an inflation of the upper half and a
/// lean), weights set.
fn morphed_demo() -> Model {
    let mut m = demo::build();
    let mesh = &mut m.meshes[0];
    let n = mesh.vertex_count();
    let top = mesh.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let inflate: Vec<Vec3> = (0..n)
        .map(|v| {
            if mesh.positions[v].y > 0.5 * top {
                mesh.normals[v] * 0.12
            } else {
                Vec3::ZERO
            }
        })
        .collect();
    let lean: Vec<Vec3> = (0..n)
        .map(|v| Vec3::new(0.1 * mesh.positions[v].y, 0.0, 0.0))
        .collect();
    let turn: Vec<Vec3> = (0..n).map(|v| mesh.normals[v] * -0.3).collect();
    mesh.morph_targets = vec![
        MorphTarget {
            name: "inflate".into(),
            positions: inflate.into(),
            normals: turn.into(),
            ..Default::default()
        },
        MorphTarget {
            name: "lean".into(),
            positions: lean.into(),
            ..Default::default()
        },
    ];
    mesh.morph_weights = vec![1.0, -0.6];
    m
}

/// The demo with each influence split in two (8 influences a vertex).
fn eight_influence_demo() -> Model {
    let mut m = demo::build();
    let joints = m.skins[0].joints.len() as u16;
    let mesh = &mut m.meshes[0];
    let (j, w): (Vec<[u16; 4]>, Vec<[f32; 4]>) = mesh
        .joints
        .iter()
        .zip(mesh.weights.iter())
        .map(|(j, w)| (j.map(|x| (x + 1) % joints), w.map(|x| x * 0.3)))
        .unzip();
    mesh.weights = mesh.weights.iter().map(|w| w.map(|x| x * 0.7)).collect();
    mesh.extra_joints = j.into();
    mesh.extra_weights = w.into();
    m
}

/// The demo with a non-uniformly scaled spine (a scale key on every key of the walk).
fn squashed_demo() -> Model {
    let mut m = demo::build();
    let spine = m.skeleton.find("spine").unwrap();
    for c in &mut m.clips {
        let times = c.tracks[spine].rotation.times.clone();
        let n = times.len();
        c.tracks[spine].scale = sinew::Channel::linear(times, vec![Vec3::new(1.4, 0.7, 1.1); n]);
    }
    m
}

/// Every case: name, model, and the shared models present (with a skip naming the absent).
fn cases() -> (Vec<(String, Model)>, Option<Skip>) {
    let mut v = vec![
        ("demo".to_string(), demo::build()),
        ("morphed demo".into(), morphed_demo()),
        ("8-influence demo".into(), eight_influence_demo()),
        ("squashed demo".into(), squashed_demo()),
    ];
    let mut missing = Vec::new();
    for rel in [
        "soldier/soldier.m3d",
        "gltf/CesiumMan/CesiumMan.glb",
        "gltf/RobotExpressive/RobotExpressive.glb",
        "gltf/AnimatedMorphCube/AnimatedMorphCube.glb",
    ] {
        match harness::shared_file(rel) {
            Ok(p) => {
                let mut m = if rel.ends_with(".m3d") {
                    sinew_formats::read_m3d_file(&p).unwrap()
                } else {
                    sinew_formats::read_gltf_file(&p).unwrap()
                };
                // The robot's face targets, set (its clips leave them at 0).
                for mesh in &mut m.meshes {
                    if !mesh.morph_targets.is_empty() && rel.contains("Robot") {
                        mesh.morph_weights = vec![0.9, 0.0, 0.6];
                    }
                }
                v.push((rel.to_string(), m));
            }
            Err(Skip(why)) => missing.push(why),
        }
    }
    let skip = (!missing.is_empty()).then(|| {
        Skip(format!(
            "the generated cases were checked; {}",
            missing.join("; ")
        ))
    });
    (v, skip)
}

fn size(m: &Model) -> f32 {
    let (lo, hi) = bounds_over_clip(m, None);
    (hi - lo).max_element().max(1e-6)
}

/// Frames of `m` at 30 % and 75 % into clip 0 (or the rest pose), with `method`.
fn frames(m: &Model, rig: &Rig, method: Skinning) -> Vec<Character> {
    let clip = (!m.clips.is_empty()).then_some(0);
    let (t0, t1) = clip.map_or((0.0, 0.0), |c| m.clips[c].time_range());
    [0.3f32, 0.75]
        .iter()
        .map(|k| {
            let mut f = Character::new(rig);
            f.skinning = method;
            f.pose(rig, clip, t0 + k * (t1 - t0)).unwrap();
            // Keep the model's own (set) weights where the clip has no channel for them.
            for (w, mesh) in f.morph_weights.iter_mut().zip(&m.meshes) {
                if m.clips.first().is_none_or(|c| c.morph.is_empty()) {
                    sinew::morph::default_weights(mesh, w);
                }
            }
            f.skin(rig, false).unwrap();
            f
        })
        .collect()
}

fn compute_matches_the_cpu_for_every_deformation() -> Outcome {
    let r = renderer()?;
    let skinner = ComputeSkinner::new(&r.gpu);
    let (cases, skip) = cases();
    let worlds = [
        Mat4::IDENTITY,
        Mat4::from_scale_rotation_translation(
            Vec3::splat(1.5),
            Quat::from_rotation_y(0.7),
            Vec3::new(2.0, 0.0, -1.0),
        ),
    ];
    for (name, m) in &cases {
        let rig = Rig::build(m).unwrap();
        let model_size = size(m);
        let tol = 1e-4 * model_size;
        for method in [Skinning::Linear, Skinning::DualQuaternion] {
            let fs = frames(m, &rig, method);
            let mut job = skinner.prepare(&r.gpu, m, 2).unwrap();
            skinner.dispatch(&r.gpu, &mut job, m, &fs, &worlds).unwrap();
            let mut checked = 0;
            let mut worst = 0f32;
            for (mi, mesh) in m.meshes.iter().enumerate() {
                if mesh.vertex_count() == 0 {
                    continue;
                }
                let out = skinner.read(&r.gpu, &job, mi).unwrap();
                let n = mesh.vertex_count();
                for (i, (f, w)) in fs.iter().zip(&worlds).enumerate() {
                    let to_world = *w * mesh.node.map_or(Mat4::IDENTITY, |b| f.to_root[b]);
                    let normal_m = glam::Mat3::from_mat4(to_world).inverse().transpose();
                    let cpu = &f.skinned[mi];
                    for v in 0..n {
                        let g = &out[i * n + v];
                        let p = to_world.transform_point3(cpu.positions[v]);
                        worst = worst.max((g.pos() - p).abs().max_element() / model_size);
                        assert!(
                            (g.pos() - p).abs().max_element() <= tol,
                            "{name} {method:?} mesh {mi} instance {i} vertex {v}: GPU {} vs CPU {p}",
                            g.pos()
                        );
                        if let Some(cn) = cpu.normals.get(v) {
                            let c = (normal_m * *cn).normalize_or_zero();
                            let gn = g.nrm().normalize_or_zero();
                            assert!(
                                (gn - c).length() <= 2e-3 || c == Vec3::ZERO,
                                "{name} {method:?} mesh {mi} instance {i} vertex {v}: normal {gn} vs {c}"
                            );
                        }
                    }
                }
                checked += 1;
            }
            assert!(checked > 0, "{name}");
            eprintln!(
                "{name} {method:?}: largest position difference {worst:.2e} of the model's size"
            );
        }
    }
    harness_done(skip)
}

fn harness_done(skip: Option<Skip>) -> Outcome {
    skip.map_or(Ok(()), Err)
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    inter as f64 / union.max(1) as f64
}

fn vertex_shader_silhouettes_match_the_cpu_for_every_deformation() -> Outcome {
    let mut r = renderer()?;
    let (w, h) = (512u32, 512u32);
    let (cases, skip) = cases();
    for (name, m) in &cases {
        let rig = Rig::build(m).unwrap();
        let clip = (!m.clips.is_empty()).then_some(0);
        let (lo, hi) = bounds_over_clip(m, clip);
        let camera = Camera::framing(lo, hi, 1.0, facing(m));
        let vp = camera.view_proj(1.0);
        for method in [Skinning::Linear, Skinning::DualQuaternion] {
            for f in frames(m, &rig, method) {
                let shot = shoot(&mut r, m, &f, &camera, w, h, false);
                let cpu = cpu_mask(m, &f, vp, w, h);
                let v = iou(&shot.covered, &cpu);
                assert!(v >= 0.97, "{name} {method:?}: IoU {v:.4}");
            }
        }
    }
    // The cases differ from the plain demo: the checks above see morphs, influences and
    // scale, not the rest of the character.
    let plain = demo::build();
    let bounds = bounds_over_clip(&plain, None);
    let camera = Camera::framing(bounds.0 * 1.4, bounds.1 * 1.4, 1.0, facing(&plain));
    let vp = camera.view_proj(1.0);
    let base = cpu_mask(
        &plain,
        &frames(&plain, &Rig::build(&plain).unwrap(), Skinning::Linear)[0],
        vp,
        w,
        h,
    );
    for (name, m) in cases
        .iter()
        .filter(|c| c.0.contains("morphed") || c.0.contains("squashed"))
    {
        let other = cpu_mask(
            m,
            &frames(m, &Rig::build(m).unwrap(), Skinning::Linear)[0],
            vp,
            w,
            h,
        );
        assert!(
            iou(&base, &other) < 0.95,
            "{name} looks like the plain demo"
        );
    }
    harness_done(skip)
}

fn instanced_picture_equals_the_single_instance_pictures() -> Outcome {
    let storage = renderer()?;
    let uniform = Renderer::with_uniform_palette(sinew_render::Gpu::headless().unwrap()).unwrap();
    let mut renderers = vec![("storage", storage), ("uniform", uniform)];
    if !renderers[0].1.uses_storage_palette() {
        renderers.remove(0);
    }
    let m = morphed_demo();
    let rig = Rig::build(&m).unwrap();
    let (w, h) = (1200u32, 600u32);
    // Four instances on a row, each at its own clip time, one with dual quaternions.
    let worlds: Vec<Mat4> = (0..4)
        .map(|i| {
            Mat4::from_rotation_translation(
                Quat::from_rotation_y(0.4 * i as f32),
                Vec3::new(1.3 * i as f32 - 1.95, 0.0, 0.0),
            )
        })
        .collect();
    let frames: Vec<Character> = (0..4)
        .map(|i| {
            let mut f = Character::new(&rig);
            f.skinning = if i == 2 {
                Skinning::DualQuaternion
            } else {
                Skinning::Linear
            };
            f.pose(&rig, Some(i % 2), 0.15 + 0.2 * i as f32).unwrap();
            f.morph_weights[0] = vec![0.3 * i as f32, 0.0];
            f.skin(&rig, false).unwrap();
            f
        })
        .collect();
    let (lo, hi) = (Vec3::new(-2.4, 0.0, -0.4), Vec3::new(2.4, 1.9, 0.4));
    let camera = Camera::framing(lo, hi, w as f32 / h as f32, facing(&m));
    let vp = camera.view_proj(w as f32 / h as f32);
    let opts = RenderOptions {
        width: w,
        height: h,
        skeleton: false,
        ground: false,
        facing_debug: true,
        wireframe: false,
        ..Default::default()
    };
    let covered = |img: &image::RgbaImage| -> Vec<bool> {
        img.pixels().map(|p| p.0[0] > 140 || p.0[1] > 140).collect()
    };
    for (path, r) in &mut renderers {
        let mut gpu = r.upload(&m, &Textures::new()).unwrap();
        r.update_instances(&mut gpu, &m, &frames, &worlds).unwrap();
        let all = covered(&r.render_instances(&gpu, &camera, (lo, hi), &opts).unwrap());
        let mut singles = vec![false; (w * h) as usize];
        let mut cpu = vec![false; (w * h) as usize];
        for (f, wm) in frames.iter().zip(&worlds) {
            r.update_instances(&mut gpu, &m, std::slice::from_ref(f), &[*wm])
                .unwrap();
            let one = covered(&r.render_instances(&gpu, &camera, (lo, hi), &opts).unwrap());
            let count = one.iter().filter(|x| **x).count();
            assert!(count > 500, "{path}: one instance covers {count} pixels");
            for (s, o) in singles.iter_mut().zip(one) {
                *s |= o;
            }
            add_cpu_mask(&m, f, *wm, vp, w, h, &mut cpu);
        }
        let same = iou(&all, &singles);
        assert!(
            same >= 0.995,
            "{path}: instanced vs single pictures IoU {same:.4}"
        );
        let v = iou(&all, &cpu);
        if std::env::var("SINEW_DEBUG_PICS").is_ok() {
            let img = image::RgbImage::from_fn(w, h, |x, y| {
                let i = (y * w + x) as usize;
                image::Rgb([
                    all[i] as u8 * 255,
                    cpu[i] as u8 * 255,
                    singles[i] as u8 * 255,
                ])
            });
            img.save(format!("/tmp/instanced-{path}.png")).unwrap();
        }
        assert!(v >= 0.97, "{path}: instanced vs CPU IoU {v:.4}");
    }
    Ok(())
}
