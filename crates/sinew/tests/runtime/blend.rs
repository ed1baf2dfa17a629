//! Blending job (ozz semantics), joint masks and additive layers against closed forms and
//! straightforward recomputations of the formulas in `blend.rs`'s module note.

use glam::{Quat, Vec3, Vec4};
use proptest::prelude::*;
use sinew::Transform;
use sinew::blend::{DEFAULT_THRESHOLD, Layer, apply_additive, blend_layers};
use sinew::mask::{MaskError, build_mask};
use sinew_offline::additive::{Reference, make_additive};
use sinew_offline::demo;
use sinew_reference::sample::sample_clip;

fn close(a: &Transform, b: &Transform, tol: f32) -> bool {
    a.translation.abs_diff_eq(b.translation, tol)
        && a.scale.abs_diff_eq(b.scale, tol)
        && (a.rotation.dot(b.rotation).abs() - 1.0).abs() <= tol
}

fn pose(clip: usize, t: f32) -> Vec<Transform> {
    let m = demo::build();
    let mut out = m.skeleton.rest.clone();
    sample_clip(&m.clips[clip], &m.skeleton.rest, t, &mut out);
    out
}

#[test]
fn one_full_layer_reproduces_the_clip_and_a_zero_mask_reproduces_the_other_layer() {
    let m = demo::build();
    let (walk, wave) = (pose(0, 0.3), pose(1, 0.9));
    let mut out = m.skeleton.rest.clone();
    blend_layers(
        &m.skeleton.rest,
        &[Layer::new(&walk, 1.0)],
        &[],
        0.1,
        &mut out,
    )
    .unwrap();
    for (a, b) in out.iter().zip(&walk) {
        assert!(close(a, b, 1e-6), "{a:?} vs {b:?}");
    }
    let zero = build_mask(&m.skeleton, 0.0, &[]).unwrap();
    let layers = [Layer::new(&walk, 1.0).masked(&zero), Layer::new(&wave, 0.7)];
    blend_layers(&m.skeleton.rest, &layers, &[], 0.1, &mut out).unwrap();
    for (a, b) in out.iter().zip(&wave) {
        assert!(close(a, b, 1e-6));
    }
    // Upper body from the wave, the rest from the walk.
    let upper = build_mask(&m.skeleton, 0.0, &[("spine", 1.0)]).unwrap();
    let lower = build_mask(&m.skeleton, 1.0, &[("spine", 0.0)]).unwrap();
    let layers = [
        Layer::new(&walk, 1.0).masked(&lower),
        Layer::new(&wave, 1.0).masked(&upper),
    ];
    blend_layers(&m.skeleton.rest, &layers, &[], 0.1, &mut out).unwrap();
    for b in 0..m.skeleton.len() {
        let from = if upper[b] == 1.0 { &wave[b] } else { &walk[b] };
        assert!(close(&out[b], from, 1e-6), "bone {}", m.skeleton.names[b]);
    }
}

#[test]
fn masks_weight_whole_subtrees_and_deeper_names_override() {
    let m = demo::build();
    let s = &m.skeleton;
    let mask = build_mask(s, 0.25, &[("spine", 1.0), ("neck", 0.5)]).unwrap();
    let w = |n: &str| mask[s.find(n).unwrap()];
    assert_eq!(
        [w("hips"), w("thigh_l"), w("spine"), w("chest"), w("hand_r")],
        [0.25, 0.25, 1.0, 1.0, 1.0]
    );
    assert_eq!([w("neck"), w("head"), w("jaw")], [0.5, 0.5, 0.5]);
    assert!(matches!(
        build_mask(s, 1.0, &[("tail", 1.0)]),
        Err(MaskError::UnknownBone { .. })
    ));
    assert!(matches!(
        build_mask(s, f32::NAN, &[]),
        Err(MaskError::Weight { .. })
    ));
}

/// The module note's formulas, written out once more per joint, plainly.
fn expected(rest: &Transform, layers: &[(&Transform, f32)], threshold: f32) -> Transform {
    let (mut t, mut s, mut q, mut total) = (Vec3::ZERO, Vec3::ZERO, Vec4::ZERO, 0.0);
    let mut terms: Vec<(&Transform, f32)> = layers.iter().copied().filter(|l| l.1 > 0.0).collect();
    let sum: f32 = terms.iter().map(|l| l.1).sum();
    if sum < threshold {
        terms.push((rest, threshold - sum));
    }
    for (x, e) in terms {
        t += x.translation * e;
        s += x.scale * e;
        let r = Vec4::from(x.rotation);
        q += if q.dot(r) < 0.0 { -r } else { r } * e;
        total += e;
    }
    Transform {
        translation: t / total,
        rotation: Quat::from_vec4(q).normalize(),
        scale: s / total,
    }
}

proptest! {
    #[test]
    fn random_weights_give_the_weighted_formula(
        w in prop::collection::vec(-0.2f32..1.5, 3),
        times in prop::collection::vec(0.0f32..2.0, 3),
        threshold in 0.01f32..0.5,
    ) {
        let m = demo::build();
        let poses = [pose(0, times[0]), pose(1, times[1]), pose(0, times[2] * 0.5)];
        let layers: Vec<Layer> = poses.iter().zip(&w).map(|(p, w)| Layer::new(p, *w)).collect();
        let mut out = m.skeleton.rest.clone();
        blend_layers(&m.skeleton.rest, &layers, &[], threshold, &mut out).unwrap();
        for b in 0..m.skeleton.len() {
            let per: Vec<(&Transform, f32)> = poses.iter().zip(&w).map(|(p, w)| (&p[b], *w)).collect();
            let want = expected(&m.skeleton.rest[b], &per, threshold);
            prop_assert!(close(&out[b], &want, 2e-5), "bone {b}: {:?} vs {want:?}", out[b]);
        }
    }

    #[test]
    fn an_additive_delta_and_its_negative_cancel(e in 0.0f32..1.0, t in 0.0f32..2.0) {
        let m = demo::build();
        let delta_clip = make_additive(&m.clips[1], &m.skeleton.rest, Reference::Start);
        let identity = vec![Transform::IDENTITY; m.skeleton.len()];
        let mut delta = identity.clone();
        sample_clip(&delta_clip, &identity, t, &mut delta);
        let base = pose(0, 0.4);
        for (b, d) in base.iter().zip(&delta) {
            let mut x = *b;
            apply_additive(&mut x, d, e);
            apply_additive(&mut x, d, -e);
            prop_assert!(close(&x, b, 1e-5), "{x:?} vs {b:?}");
        }
        // The same through the blending job: unmasked (weights found once) and masked with
        // all-ones masks (weights per joint) agree, and +e then -e leaves the base.
        let ones = vec![1.0; m.skeleton.len()];
        let mut unmasked = base.clone();
        let mut masked = base.clone();
        let add = [Layer::new(&delta, e), Layer::new(&delta, -e)];
        let add_masked = [add[0].masked(&ones), add[1].masked(&ones)];
        blend_layers(&m.skeleton.rest, &[Layer::new(&base, 1.0)], &add, 0.1, &mut unmasked).unwrap();
        blend_layers(&m.skeleton.rest, &[Layer::new(&base, 1.0).masked(&ones)], &add_masked, 0.1, &mut masked).unwrap();
        for ((u, k), b) in unmasked.iter().zip(&masked).zip(&base) {
            prop_assert!(close(u, k, 1e-5), "{u:?} vs {k:?}");
            prop_assert!(close(u, b, 1e-5), "{u:?} vs {b:?}");
        }
    }
}

#[test]
fn below_the_threshold_the_rest_pose_fills_in() {
    let m = demo::build();
    let walk = pose(0, 0.3);
    let mut out = m.skeleton.rest.clone();
    blend_layers(
        &m.skeleton.rest,
        &[Layer::new(&walk, 0.04)],
        &[],
        0.1,
        &mut out,
    )
    .unwrap();
    for b in 0..m.skeleton.len() {
        let (x, r) = (&walk[b], &m.skeleton.rest[b]);
        let t = (x.translation * 0.04 + r.translation * 0.06) / 0.1;
        assert!(out[b].translation.abs_diff_eq(t, 1e-6));
    }
    // No layer at all: the rest pose.
    blend_layers(&m.skeleton.rest, &[], &[], DEFAULT_THRESHOLD, &mut out).unwrap();
    for (a, b) in out.iter().zip(&m.skeleton.rest) {
        assert!(close(a, b, 1e-6));
    }
}

#[test]
fn an_additive_clip_on_its_own_reference_reproduces_the_clip() {
    let m = demo::build();
    let rest = &m.skeleton.rest;
    let identity = vec![Transform::IDENTITY; m.skeleton.len()];
    for (reference, base_time) in [
        (Reference::Start, Some(0.0)),
        (Reference::Time(0.7), Some(0.7)),
        (Reference::Rest, None),
    ] {
        let clip = &m.clips[1];
        let delta_clip = make_additive(clip, rest, reference);
        let base = base_time.map_or_else(|| rest.clone(), |t| pose(1, t));
        for k in 0..=20 {
            let t = k as f32 * 0.1;
            let mut delta = identity.clone();
            sample_clip(&delta_clip, &identity, t, &mut delta);
            let mut out = rest.clone();
            blend_layers(
                rest,
                &[Layer::new(&base, 1.0)],
                &[Layer::new(&delta, 1.0)],
                0.1,
                &mut out,
            )
            .unwrap();
            let want = pose(1, t);
            for b in 0..m.skeleton.len() {
                assert!(
                    close(&out[b], &want[b], 1e-5),
                    "{reference:?} t={t} bone {b}: {:?} vs {:?}",
                    out[b],
                    want[b]
                );
            }
        }
    }
}

#[test]
fn bad_inputs_are_errors() {
    let m = demo::build();
    let walk = pose(0, 0.3);
    let mut out = m.skeleton.rest.clone();
    let short = &walk[..3];
    assert!(
        blend_layers(
            &m.skeleton.rest,
            &[Layer::new(short, 1.0)],
            &[],
            0.1,
            &mut out
        )
        .is_err()
    );
    assert!(
        blend_layers(
            &m.skeleton.rest,
            &[Layer::new(&walk, 1.0)],
            &[],
            0.0,
            &mut out
        )
        .is_err()
    );
    assert!(
        blend_layers(
            &m.skeleton.rest,
            &[Layer::new(&walk, f32::NAN)],
            &[],
            0.1,
            &mut out
        )
        .is_err()
    );
    let mask = [1.0; 2];
    assert!(
        blend_layers(
            &m.skeleton.rest,
            &[Layer::new(&walk, 1.0).masked(&mask)],
            &[],
            0.1,
            &mut out
        )
        .is_err()
    );
}
