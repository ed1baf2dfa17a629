//! Criterion benches of the per-frame path on the built-in character: the runtime and
//! reference forms side by side, and the book's algorithm as a baseline.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Mat4, Vec3, Vec4};
use sinew::crowd::update_crowd;
use sinew::fast_skin::FastSkin;
use sinew::{Character, LoopMode};
use sinew_offline::demo;

#[path = "../../sinew-cli/src/book.rs"]
#[allow(dead_code)]
mod book;

fn benches(c: &mut Criterion) {
    let m = demo::build();
    let rig = sinew::Rig::build(&m).unwrap();
    let mut inst = Character::playing(&rig, 0, 0.0, 1.0, LoopMode::Loop).unwrap();
    c.bench_function("pose/runtime (sample+root+palette)", |b| {
        b.iter(|| inst.update(&rig, 1.0 / 60.0).unwrap())
    });
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    let mut t = 0.0f32;
    c.bench_function("pose/frame (sample+root+palettes)", |b| {
        b.iter(|| {
            t = (t + 1.0 / 60.0) % 1.0;
            frame.pose(&frame_rig, Some(0), t).unwrap()
        })
    });
    // Sampling one pose: raw keys (cursor, forward) against the compressed clip forward,
    // backward and at random times (the compressed clip needs no cursor state).
    let (walk, _) = sinew_offline::compress::compress(
        &m,
        0,
        &sinew_offline::compress::Settings::for_height(1.8),
    )
    .unwrap();
    let packed = sinew::sample::Animation::from_compressed(walk);
    let raw = &rig.animations()[0];
    let mut locals = m.skeleton.rest.clone();
    let mut cursor = rig.cursor();
    for (name, anim, step) in [
        ("sample/raw forward", raw, 1.0 / 60.0),
        ("sample/compressed forward", &packed, 1.0 / 60.0),
        ("sample/compressed backward", &packed, -1.0 / 60.0),
        ("sample/compressed random", &packed, 0.618_034),
    ] {
        let mut t = 0.5f32;
        c.bench_function(name, |b| {
            b.iter(|| {
                t = (t + step).rem_euclid(anim.end);
                anim.sample(&mut cursor, &m.skeleton.rest, black_box(t), &mut locals)
                    .unwrap()
            })
        });
    }
    let palette = inst.palettes[0].clone();
    let fast = FastSkin::new(&m.meshes[0]);
    let mut out = fast.output();
    c.bench_function("skin/fast positions", |b| {
        b.iter(|| {
            fast.skin_positions(black_box(&palette), 0, &mut out.positions)
                .unwrap()
        })
    });
    c.bench_function("skin/fast full", |b| {
        b.iter(|| {
            fast.skin_full(
                black_box(&palette),
                0,
                &mut out.positions,
                &mut out.normals,
                &mut out.tangents,
            )
            .unwrap()
        })
    });
    let mut portable = fast.clone();
    portable.force_portable();
    c.bench_function("skin/portable full", |b| {
        b.iter(|| {
            portable
                .skin_full(
                    black_box(&palette),
                    0,
                    &mut out.positions,
                    &mut out.normals,
                    &mut out.tangents,
                )
                .unwrap()
        })
    });
    frame.pose(&frame_rig, Some(0), 0.3).unwrap();
    c.bench_function("skin/reference full", |b| {
        b.iter(|| frame.skin(&frame_rig, false).unwrap())
    });
    let n = m.vertex_count();
    let (mut p, mut nn, mut tt) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![Vec4::ZERO; n],
    );
    c.bench_function("skin/book port full", |b| {
        b.iter(|| book::skin(&m.meshes[0], black_box(&palette), &mut p, &mut nn, &mut tt))
    });
    let mut finals: Vec<Mat4> = Vec::new();
    c.bench_function("pose/book port", |b| {
        b.iter(|| {
            book::final_transforms(
                &m.clips[0],
                &m.skeleton.parents,
                &m.skins[0].inverse_binds,
                black_box(0.37),
                &mut finals,
            )
        })
    });
    let (read, written) = FastSkin::bytes_per_vertex();
    let src = vec![1u8; n * (read + written)];
    let mut dst = vec![0u8; src.len()];
    c.bench_function("baseline/memcpy of the skin's bytes", |b| {
        b.iter(|| dst.copy_from_slice(black_box(&src)))
    });
    // Layers: walk + wave (upper body) + an additive nod, sampling to palettes.
    let mut layered_rig = sinew::Rig::build(&m).unwrap();
    let nod = sinew_offline::additive::add_to_rig(
        &mut layered_rig,
        &m,
        1,
        sinew_offline::additive::Reference::Start,
    )
    .unwrap();
    let mut layered = Character::playing(&layered_rig, 0, 0.0, 1.0, LoopMode::Loop).unwrap();
    let opts = |weight| sinew::mixer::LayerOptions {
        weight,
        ..Default::default()
    };
    layered.mixer.add_layer(&layered_rig, 1, opts(0.5)).unwrap();
    layered
        .mixer
        .add_layer(&layered_rig, nod, opts(0.7))
        .unwrap();
    c.bench_function(
        "pose/two layers + additive (sample+blend+root+palette)",
        |b| b.iter(|| layered.update(&layered_rig, 1.0 / 60.0).unwrap()),
    );
    let f = |n| m.skeleton.find(n).unwrap();
    inst.update(&rig, 1.0 / 60.0).unwrap();
    let (mut locals, mut mats) = (inst.locals.clone(), inst.to_root.clone());
    let leg = sinew::ik::TwoBoneIk::new(
        f("thigh_l"),
        f("shin_l"),
        f("foot_l"),
        Vec3::new(0.12, 0.25, 0.15),
        Vec3::Z,
    );
    let look = sinew::ik::AimIk::new(
        f("head"),
        Vec3::Z,
        Vec3::Y,
        Vec3::Y,
        Vec3::new(1.0, 1.5, 2.0),
    );
    c.bench_function("ik/two-bone + aim (with partial to-root)", |b| {
        b.iter(|| {
            sinew::ik::two_bone(&m.skeleton.parents, black_box(&leg), &mut locals, &mut mats)
                .unwrap();
            sinew::ik::aim(
                &m.skeleton.parents,
                black_box(&look),
                &mut locals,
                &mut mats,
            )
            .unwrap();
        })
    });
    let mut crowd: Vec<Character> = (0..1000)
        .map(|i| Character::playing(&rig, i % 2, 0.001 * i as f32, 1.0, LoopMode::Loop).unwrap())
        .collect();
    c.bench_function("crowd/1000 instances, one thread", |b| {
        b.iter(|| update_crowd(&rig, &mut crowd, 1.0 / 60.0).unwrap())
    });
}

criterion_group!(runtime, benches);
criterion_main!(runtime);
