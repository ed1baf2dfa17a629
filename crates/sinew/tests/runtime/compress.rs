//! Compression on clips built here: the tolerance met at 240 Hz against the reference
//! sampler (virtual vertices, through the whole chain), huge and tiny ranges, constant,
//! one-key and step channels, and blocks that are corrupted get errors, never panics.

use std::sync::Arc;

use glam::{Quat, Vec3};
use sinew::compressed::CompressedClip;
use sinew::skeleton::SkeletonBuilder;
use sinew::{Channel, Clip, Interpolation, Model, Track, Transform};
use sinew_offline::compress::{Settings, compress};
use sinew_offline::demo;

use sinew_reference::virtual_error;

/// The largest virtual-vertex error of `c` against the reference sampling of `clip`, at
/// 240 Hz.
fn worst_error(model: &Model, clip: &Clip, c: &CompressedClip, shell: f32) -> f32 {
    virtual_error::worst(model, clip, shell, |t, out| {
        c.sample(&model.skeleton.rest, t, out).unwrap()
    })
}

#[test]
fn demo_clips_meet_the_tolerance_at_240_hz() {
    let model = demo::build();
    let s = Settings::for_height(1.8);
    for i in 0..model.clips.len() {
        let (c, report) = compress(&model, i, &s).unwrap();
        let e = worst_error(&model, &model.clips[i], &c, s.shell);
        assert!(e <= s.tolerance, "clip {i}: {e} > {}", s.tolerance);
        assert!(report.compressed_bytes < report.raw_bytes / 4, "{report:?}");
        assert!(report.virtual_error.max <= s.tolerance);
        assert!(report.mesh_error.unwrap().max <= s.mesh_tolerance.unwrap());
    }
}

/// A chain root -> mid -> tip, 1 unit apart, with one clip of the given tracks.
fn chain(tracks: Vec<Track>) -> Model {
    let mut b = SkeletonBuilder::new();
    let t = |y: f32| Transform {
        translation: Vec3::new(0.0, y, 0.0),
        ..Transform::IDENTITY
    };
    let root = b.add("root", None, t(0.0));
    let mid = b.add("mid", Some(root), t(1.0));
    b.add("tip", Some(mid), t(1.0));
    let (skeleton, _) = b.build().unwrap();
    Model {
        skeleton,
        clips: vec![Clip {
            frame_rate: None,
            morph: Vec::new(),
            name: "test".into(),
            tracks,
        }],
        ..Default::default()
    }
}

fn times(n: usize, dt: f32) -> Vec<f32> {
    (0..n).map(|i| i as f32 * dt).collect()
}

#[test]
fn huge_and_tiny_ranges_constant_step_and_one_key_channels() {
    let n = 100;
    let ts = times(n, 1.0 / 30.0);
    // Root: a 100-unit translation (a million times the tolerance; at 1000 units f32 itself
    // rounds by 6e-5); mid: a 1e-5 rad wobble; tip: a constant rotation and
    // a step-interpolated scale; the tip's translation has one key.
    let root = Track {
        translation: Channel::linear(
            ts.clone(),
            ts.iter()
                .map(|t| Vec3::new(100.0 * t.sin(), 0.0, 10.0 * t))
                .collect(),
        ),
        ..Default::default()
    };
    let mid = Track {
        rotation: Channel::linear(
            ts.clone(),
            ts.iter()
                .map(|t| Quat::from_rotation_z(1e-5 * (7.0 * t).sin()))
                .collect(),
        ),
        ..Default::default()
    };
    let tip = Track {
        translation: Channel::linear(vec![0.5], vec![Vec3::new(0.0, 1.5, 0.0)]),
        rotation: Channel::linear(ts.clone(), vec![Quat::from_rotation_x(0.3); n]),
        scale: Channel {
            interpolation: Interpolation::Step,
            times: ts.clone(),
            values: ts
                .iter()
                .map(|t| Vec3::splat(1.0 + (*t * 3.0).floor() * 0.25))
                .collect(),
        },
    };
    let model = chain(vec![root, mid, tip]);
    let s = Settings {
        tolerance: 1e-4,
        shell: 0.03,
        mesh_tolerance: Some(2e-4),
    };
    let (c, report) = compress(&model, 0, &s).unwrap();
    let e = worst_error(&model, &model.clips[0], &c, s.shell);
    assert!(e <= s.tolerance, "{e}");
    // The tiny wobble (1e-5 rad at a 1-unit lever: below the tolerance) is the rest pose,
    // the constant rotation and the one-key translation are constants.
    assert!(report.constant_channels >= 2, "{report:?}");
    // Rest: root R and S, mid T and S (not keyed) and the wobble.
    assert_eq!(report.rest_channels, 5, "{report:?}");
    // The step channel holds exactly between its changes (no blending across a step).
    let mut out = model.skeleton.rest.clone();
    c.sample(&model.skeleton.rest, 0.3, &mut out).unwrap();
    assert!((out[2].scale.x - 1.0).abs() < 1e-3, "{}", out[2].scale.x);
    c.sample(&model.skeleton.rest, 0.34, &mut out).unwrap();
    assert!((out[2].scale.x - 1.25).abs() < 1e-3, "{}", out[2].scale.x);
}

#[test]
fn constant_and_one_key_clips_have_no_animated_channels() {
    let ts = times(40, 0.05);
    for (name, tracks) in [
        (
            "constant",
            vec![
                Track {
                    rotation: Channel::linear(
                        ts.clone(),
                        vec![Quat::from_rotation_y(1.0); ts.len()],
                    ),
                    translation: Channel::linear(
                        ts.clone(),
                        vec![Vec3::new(1.0, 2.0, 3.0); ts.len()],
                    ),
                    ..Default::default()
                },
                Track::default(),
                Track::default(),
            ],
        ),
        (
            "one key",
            vec![
                Track {
                    rotation: Channel::linear(vec![0.25], vec![Quat::from_rotation_y(1.0)]),
                    ..Default::default()
                },
                Track {
                    scale: Channel::linear(vec![0.25], vec![Vec3::splat(2.0)]),
                    ..Default::default()
                },
                Track::default(),
            ],
        ),
    ] {
        let model = chain(tracks);
        let (c, report) = compress(&model, 0, &Settings::default()).unwrap();
        assert_eq!(report.animated_channels, 0, "{name}: {report:?}");
        assert_eq!(c.animated_count(), 0, "{name}");
        let e = worst_error(&model, &model.clips[0], &c, 0.03);
        assert!(e <= 1e-6, "{name}: {e}");
    }
}

#[test]
fn corrupted_blocks_are_refused_or_sample_safely() {
    let model = demo::build();
    let (c, _) = compress(&model, 0, &Settings::for_height(1.8)).unwrap();
    let block = c.block().to_vec();
    let rest = &model.skeleton.rest;
    let mut out = rest.clone();
    let (mut refused, mut accepted) = (0, 0);
    for i in 0..block.len() {
        for flip in [1u32, 0x80, 0x8000_0000, u32::MAX] {
            let mut w = block.clone();
            w[i] ^= flip;
            let len = w.len();
            match CompressedClip::from_block("x".into(), Arc::new(w), 0, len) {
                Err(_) => refused += 1,
                Ok(c) => {
                    accepted += 1;
                    for t in [-1.0, 0.0, 0.33, 0.5, 0.99, 5.0, f32::NAN] {
                        // A changed bone count is a length error (the .snw reader checks
                        // it against the skeleton); anything else samples.
                        let r = c.sample(rest, t, &mut out);
                        assert_eq!(r.is_ok(), c.bone_count() == rest.len());
                    }
                }
            }
        }
    }
    assert!(
        refused > 0 && accepted > 0,
        "{refused} refused, {accepted} accepted"
    );
    // Truncated and over-long blocks.
    for len in [0, 1, 15, 16, block.len() - 1] {
        assert!(
            CompressedClip::from_block("x".into(), Arc::new(block[..len].to_vec()), 0, len)
                .is_err()
        );
    }
    let mut longer = block.clone();
    longer.push(0);
    let n = longer.len();
    assert!(CompressedClip::from_block("x".into(), Arc::new(longer), 0, n).is_err());
}

#[test]
fn forward_backward_and_random_sampling_agree() {
    // No cursor state: the same time gives the same pose whatever came before.
    let model = demo::build();
    let (c, _) = compress(&model, 1, &Settings::for_height(1.8)).unwrap();
    let rest = &model.skeleton.rest;
    let (s, e) = (c.start(), c.end());
    let ts: Vec<f32> = (0..200).map(|i| s + (e - s) * i as f32 / 199.0).collect();
    let sample = |t: f32| {
        let mut out = rest.clone();
        c.sample(rest, t, &mut out).unwrap();
        out
    };
    let forward: Vec<_> = ts.iter().map(|&t| sample(t)).collect();
    for (i, &t) in ts.iter().enumerate().rev() {
        assert_eq!(sample(t), forward[i]);
    }
    for k in 0..200 {
        let i = (k * 7919) % 200;
        assert_eq!(sample(ts[i]), forward[i]);
        let one = c
            .sample_bone(k % rest.len(), &rest[k % rest.len()], ts[i])
            .unwrap();
        // One bone alone interpolates its rotation on its own rather than four at a time in
        // SIMD: the same polynomial, so within a few ulps.
        let all = forward[i][k % rest.len()];
        assert_eq!(one.translation, all.translation);
        assert_eq!(one.scale, all.scale);
        assert!(
            one.rotation.abs_diff_eq(all.rotation, 1e-6),
            "{one:?} {all:?}"
        );
    }
}
