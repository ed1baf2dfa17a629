//! The runtime animation form against the reference sampler, and the fast slerp against an
//! exact one.

use glam::{DQuat, Quat, Vec3};
use proptest::prelude::*;
use sinew::interpolate::slerp;
use sinew::sample::{Animation, slerp_fast};
use sinew::{Channel, Clip, Interpolation, Track, Transform};
use sinew_offline::demo;
use sinew_reference::sample::sample_clip;

fn exact(a: Quat, b: Quat, s: f32) -> DQuat {
    let (a, mut b) = (a.as_dquat(), b.as_dquat());
    let mut c = a.dot(b);
    if c < 0.0 {
        b = -b;
        c = -c;
    }
    let om = c.min(1.0).acos();
    if om < 1e-9 {
        return a;
    }
    let s = s as f64;
    a * (((1.0 - s) * om).sin() / om.sin()) + b * ((s * om).sin() / om.sin())
}

#[test]
fn fast_slerp_is_within_2e7_of_exact_slerp_at_any_angle() {
    let mut worst = 0f64;
    for deg in (1..=179).step_by(2) {
        let a = Quat::from_rotation_y(0.3) * Quat::from_rotation_x(0.1);
        let b = a * Quat::from_axis_angle(
            Vec3::new(1.0, 2.0, 3.0).normalize(),
            (deg as f32 * 2.0).to_radians(),
        );
        for k in 0..=20 {
            let s = k as f32 / 20.0;
            let f = slerp_fast(a, b, s).as_dquat();
            let e = exact(a, b, s);
            let d = (f - e).length().min((f + e).length());
            worst = worst.max(d);
        }
    }
    assert!(worst < 2e-7, "worst {worst}");
}

#[test]
fn fast_slerp_keeps_the_books_near_parallel_rule() {
    let a = Quat::from_rotation_z(0.3);
    let b = Quat::from_rotation_z(0.3005);
    for k in 0..=10 {
        let s = k as f32 / 10.0;
        assert!(slerp_fast(a, b, s).abs_diff_eq(slerp(a, b, s), 1e-7));
    }
}

fn compare(clip: &Clip, rest: &[Transform], times: &[f32]) {
    let anim = Animation::new(clip);
    let mut cursor = anim.cursor();
    let mut a = rest.to_vec();
    let mut b = rest.to_vec();
    for &t in times {
        sample_clip(clip, rest, t, &mut a);
        anim.sample(&mut cursor, rest, t, &mut b).unwrap();
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(
                x.translation
                    .abs_diff_eq(y.translation, 1e-5 * (1.0 + x.translation.length())),
                "t={t} bone {k}: {x:?} vs {y:?}"
            );
            assert!(x.scale.abs_diff_eq(y.scale, 1e-5), "t={t} bone {k}");
            assert!(
                x.rotation.abs_diff_eq(y.rotation, 3e-7),
                "t={t} bone {k}: {} vs {}",
                x.rotation,
                y.rotation
            );
        }
    }
}

#[test]
fn runtime_form_matches_the_reference_sampler_forwards_backwards_and_seeking() {
    let m = demo::build();
    for clip in &m.clips {
        let (s, e) = clip.time_range();
        let forward: Vec<f32> = (0..400)
            .map(|i| s - 0.2 + (e - s + 0.4) * i as f32 / 399.0)
            .collect();
        let backward: Vec<f32> = forward.iter().rev().copied().collect();
        let jumps: Vec<f32> = (0..200)
            .map(|i| s + (e - s) * ((i * 7919) % 200) as f32 / 199.0)
            .collect();
        compare(clip, &m.skeleton.rest, &forward);
        compare(clip, &m.skeleton.rest, &backward);
        compare(clip, &m.skeleton.rest, &jumps);
        let anim = Animation::new(clip);
        // The demo's 22 bones x 3 channels share two time lines per clip.
        assert!(anim.time_line_count() <= 2, "{}", anim.time_line_count());
    }
}

fn channel(interp: Interpolation, n: usize, f: impl Fn(usize) -> Vec3) -> Channel<Vec3> {
    let times: Vec<f32> = (0..n)
        .map(|i| 0.1 + i as f32 * 0.25 + (i * i) as f32 * 0.01)
        .collect();
    let per = if interp == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    Channel {
        interpolation: interp,
        times,
        values: (0..n * per).map(&f).collect(),
    }
}

proptest! {
    #[test]
    fn every_interpolation_matches(n in 2usize..9, seed in 0u32..1000, t in -1f32..4.0) {
        let f = |i: usize| Vec3::new((i as f32 * 1.7 + seed as f32).sin(), (i as f32 * 0.3).cos(), i as f32 * 0.1);
        let q = |i: usize| Quat::from_euler(glam::EulerRot::XYZ, (i as f32 + seed as f32).sin(), i as f32 * 0.4, 0.2);
        let rot = |interp: Interpolation| {
            let c = channel(interp, n, f);
            let per = if interp == Interpolation::CubicSpline { 3 } else { 1 };
            Channel { interpolation: interp, times: c.times, values: (0..n * per).map(q).collect() }
        };
        let tracks = vec![
            Track { translation: channel(Interpolation::Linear, n, f), rotation: rot(Interpolation::Linear), scale: channel(Interpolation::Step, n, f) },
            Track { translation: channel(Interpolation::CubicSpline, n, f), rotation: rot(Interpolation::CubicSpline), scale: Channel::default() },
            Track { translation: channel(Interpolation::Step, n, f), rotation: rot(Interpolation::Step), scale: channel(Interpolation::Linear, n, |_| Vec3::ONE) },
            Track::default(),
        ];
        let clip = Clip { name: "p".into(), tracks, morph: Vec::new(), frame_rate: None };
        let rest = vec![Transform { translation: Vec3::splat(9.0), ..Transform::IDENTITY }; 4];
        compare(&clip, &rest, &[t, t + 0.01, t - 0.5, 10.0, t]);
    }
}
