//! The mixer: events fired exactly once per pass (forward, backward, across loops,
//! ping-pong), root motion over many loops equal to loops x stride (any step size, negative
//! speed, blends), cross-fades and phase sync.

use glam::{Quat, Vec3};
use sinew::mixer::{CrossFade, EventKind, LayerOptions, Mixer, marker_passes};
use sinew::root_motion::RootMotion;
use sinew::sample::Marker;
use sinew::{LoopMode, Model, Player, Rig};
use sinew_offline::demo;

/// The demo with its walk (1 s) moving the hips forward `stride` per loop along +Z, and its
/// wave (2 s) moving them `stride` sideways along +X.
fn walking(stride: f32) -> Model {
    let mut m = demo::build();
    for (c, dir) in [(0, Vec3::Z), (1, Vec3::X)] {
        let track = &mut m.clips[c].tracks[0].translation;
        let len = *track.times.last().unwrap();
        let times = track.times.clone();
        if times.len() == 2 {
            // The wave does not key the hips between its ends: key it along the clip.
            let n = 41;
            let (v0, v1) = (track.values[0], track.values[1]);
            track.times = (0..n).map(|i| len * i as f32 / (n - 1) as f32).collect();
            track.values = track
                .times
                .iter()
                .map(|t| v0.lerp(v1, t / len) + dir * stride * t / len)
                .collect();
        } else {
            for (v, t) in track.values.iter_mut().zip(&times) {
                *v += dir * stride * t / len;
            }
        }
    }
    m
}

fn events_of(mixer: &Mixer, kind: EventKind) -> usize {
    mixer.events().iter().filter(|e| e.kind == kind).count()
}

#[test]
fn markers_fire_once_per_pass_in_every_direction_and_mode() {
    let m = demo::build();
    let mut rig = Rig::build(&m).unwrap();
    rig.set_markers(
        0,
        vec![
            Marker {
                name: "step".into(),
                time: 0.5,
            },
            Marker {
                name: "start".into(),
                time: 0.0,
            },
        ],
    )
    .unwrap();
    let mut locals = m.skeleton.rest.clone();
    // (mode, speed, dt, steps, expected passes of 0.5, expected loop events); no run ends
    // on a loop point, where f32 steps would make the last pass a matter of rounding.
    for (mode, speed, dt, steps, want, loops) in [
        (LoopMode::Loop, 1.0, 1.0 / 60.0, 610, 10, 10),
        (LoopMode::Loop, -1.0, 1.0 / 60.0, 610, 10, 10),
        (LoopMode::Loop, 1.0, 0.37, 100, 37, 37),
        (LoopMode::Loop, 1.0, 3.5, 4, 14, 14),
        (LoopMode::PingPong, 1.0, 1.0 / 50.0, 510, 10, 10),
        (LoopMode::Clamp, 1.0, 1.0 / 60.0, 600, 1, 0),
        (LoopMode::Reset, 1.0, 0.1, 54, 5, 5),
    ] {
        let mut mixer = Mixer::new(&rig);
        mixer.play(&rig, 0, mode).unwrap();
        mixer.layer_mut(0).unwrap().player.speed = speed;
        let (mut passes, mut wraps, mut finished) = (0, 0, 0);
        for _ in 0..steps {
            mixer.update(&rig, dt, &mut locals).unwrap();
            passes += events_of(&mixer, EventKind::Marker(0));
            wraps += events_of(&mixer, EventKind::Looped);
            finished += events_of(&mixer, EventKind::Finished);
        }
        assert_eq!(passes, want, "{mode:?} speed {speed} dt {dt}");
        assert_eq!(wraps, loops, "{mode:?} speed {speed} dt {dt}: loops");
        assert_eq!(finished, (mode == LoopMode::Clamp) as usize, "{mode:?}");
    }
}

#[test]
fn marker_passes_match_a_brute_force_count() {
    let m = demo::build();
    for mode in [LoopMode::Loop, LoopMode::PingPong, LoopMode::Clamp] {
        for marker in [0.25f32, 0.5, 0.9] {
            for delta in [2.6f64, -3.3, 0.05, -0.05, 7.77] {
                let mut p = Player::new(&m.clips, 0, mode).unwrap();
                p.seek(0.4);
                let step = p.advance_by(delta);
                // Brute force: walk the step in small increments and count crossings.
                let n = 200_000;
                let mut count = 0u64;
                let mut prev = p.time_at(step.from) as f64;
                for i in 1..=n {
                    let u = step.from + (step.to - step.from) * i as f64 / n as f64;
                    let t = p.time_at(u) as f64;
                    let mk = marker as f64;
                    // Interior markers: a loop wrap jumps between the ends, never across them.
                    if (t - prev).abs() < 0.5 {
                        count += ((prev < mk && mk <= t) || (t <= mk && mk < prev)) as u64;
                    }
                    prev = t;
                }
                let got = marker_passes(&p, step, marker);
                assert_eq!(got, count, "{mode:?} marker {marker} delta {delta}");
            }
        }
    }
}

#[test]
fn root_motion_over_many_loops_is_loops_times_the_stride() {
    let stride = 1.3;
    let m = walking(stride);
    let rig = Rig::build(&m).unwrap();
    let hips = m.skeleton.find("hips").unwrap();
    let mut locals = m.skeleton.rest.clone();
    let start_hips = rig.animations()[0]
        .sample_bone(hips, &m.skeleton.rest[hips], 0.0)
        .unwrap()
        .translation;
    for (speed, dt, steps) in [
        (1.0f32, 1.0 / 60.0, 60 * 7 + 15),
        (-1.0, 1.0 / 30.0, 30 * 5),
        (1.0, 1000.25, 1),
        (1.0, 1.0e9 + 0.5, 1),
    ] {
        let mut mixer = Mixer::new(&rig);
        mixer.root_motion = Some(RootMotion::new(hips));
        mixer.play(&rig, 0, LoopMode::Loop).unwrap();
        mixer.layer_mut(0).unwrap().player.speed = speed;
        for _ in 0..steps {
            mixer.update(&rig, dt, &mut locals).unwrap();
            // In place: the hips keep their horizontal start position.
            let h = locals[hips].translation;
            assert!((h.x - start_hips.x).abs() < 1e-5 && (h.z - start_hips.z).abs() < 1e-5);
        }
        let played = speed as f64 * dt as f64 * steps as f64;
        let want = Vec3::Z * (stride as f64 * played) as f32;
        let got = mixer.world.translation;
        assert!(
            got.abs_diff_eq(want, 2e-3 * want.length().max(1.0)),
            "speed {speed} dt {dt}: {got} vs {want}"
        );
        assert!(got.y.abs() < 1e-6, "vertical motion leaked: {got}");
    }
}

#[test]
fn root_motion_blends_the_layers_deltas_and_turns_with_yaw() {
    let stride = 1.0;
    let m = walking(stride);
    let rig = Rig::build(&m).unwrap();
    let hips = m.skeleton.find("hips").unwrap();
    let mut locals = m.skeleton.rest.clone();
    let mut mixer = Mixer::new(&rig);
    mixer.root_motion = Some(RootMotion::new(hips));
    let opts = |w| LayerOptions {
        weight: w,
        ..Default::default()
    };
    mixer.add_layer(&rig, 0, opts(0.75)).unwrap();
    mixer.add_layer(&rig, 1, opts(0.25)).unwrap();
    for _ in 0..120 {
        mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
    }
    // 2 s: the walk (1 s) made 2 strides forward, the wave (2 s) half... one stride sideways.
    let want = Vec3::Z * (0.75 * 2.0 * stride) + Vec3::X * (0.25 * stride);
    assert!(
        mixer.world.translation.abs_diff_eq(want, 2e-3),
        "{}",
        mixer.world.translation
    );

    // A clip that turns a quarter per loop about +Y while walking forward in its own frame:
    // with yaw on, four loops come back to the start and face the same way.
    let mut turning = demo::build();
    let track = &mut turning.clips[0].tracks[0];
    let times = track.rotation.times.clone();
    for (i, t) in times.iter().enumerate() {
        let yaw = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2 * t);
        track.rotation.values[i] = yaw * track.rotation.values[i];
        let p = track.translation.values[i];
        // Along an arc of a quarter circle of radius r: chord in the clip's frame.
        let r = 1.0;
        let a = std::f32::consts::FRAC_PI_2 * t;
        track.translation.values[i] = Vec3::new(p.x + r * (1.0 - a.cos()), p.y, p.z + r * a.sin());
    }
    let rig = Rig::build(&turning).unwrap();
    let mut mixer = Mixer::new(&rig);
    mixer.root_motion = Some(RootMotion {
        yaw: true,
        ..RootMotion::new(hips)
    });
    mixer.play(&rig, 0, LoopMode::Loop).unwrap();
    for _ in 0..240 {
        mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
    }
    assert!(
        mixer.world.translation.length() < 2e-3,
        "{}",
        mixer.world.translation
    );
    assert!(mixer.world.rotation.dot(Quat::IDENTITY).abs() > 1.0 - 1e-5);
    // After one loop: a quarter turn and the chord (1, 0, 1).
    let mut one = Mixer::new(&rig);
    one.root_motion = mixer.root_motion;
    one.play(&rig, 0, LoopMode::Loop).unwrap();
    one.update(&rig, 1.0, &mut locals).unwrap();
    assert!(
        one.world
            .translation
            .abs_diff_eq(Vec3::new(1.0, 0.0, 1.0), 1e-3),
        "{}",
        one.world.translation
    );
    let q = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    assert!(one.world.rotation.dot(q).abs() > 1.0 - 1e-5);
}

#[test]
fn cross_fades_ramp_weights_and_synced_fades_keep_the_phase() {
    let m = demo::build();
    let rig = Rig::build(&m).unwrap();
    let mut locals = m.skeleton.rest.clone();
    let mut mixer = Mixer::new(&rig);
    mixer.play(&rig, 0, LoopMode::Loop).unwrap();
    for _ in 0..18 {
        mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
    }
    let phase = mixer.layers()[0].player.normalized_time();
    let new = mixer
        .cross_fade(&rig, 1, CrossFade::new(0.5).synced().linear())
        .unwrap();
    assert_eq!(new, 1);
    let started = mixer.layers()[1].player.normalized_time();
    assert!((started - phase).abs() < 1e-5, "{started} vs {phase}");
    let mut last = 0.0;
    for k in 1..30 {
        mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
        let l = mixer.layers();
        assert_eq!(l.len(), 2);
        let (out, into) = (l[0].weight, l[1].weight);
        assert!((out + into - 1.0).abs() < 1e-5);
        assert!((into - k as f32 / 30.0).abs() < 1e-4, "{into} at {k}");
        assert!(into > last);
        last = into;
        // Synced: both advance by the same normalised phase.
        let (a, b) = (l[0].player.normalized_time(), l[1].player.normalized_time());
        assert!((a - b).abs() < 1e-4, "phases {a} {b}");
    }
    // The 30th frame ends the fade: the walk reaches 0 and is removed.
    mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
    assert_eq!(mixer.layers().len(), 1);
    assert_eq!(mixer.layers()[0].player.clip(), 1);
    assert_eq!(mixer.layers()[0].weight, 1.0);
    // A zero-length fade switches at once.
    mixer.cross_fade(&rig, 0, CrossFade::new(0.0)).unwrap();
    assert_eq!(mixer.layers().len(), 1);
    assert!(mixer.cross_fade(&rig, 7, CrossFade::new(0.2)).is_err());
    assert!(mixer.cross_fade(&rig, 0, CrossFade::new(f32::NAN)).is_err());
}

#[test]
fn a_single_layer_mixer_reproduces_the_clip_exactly() {
    let m = demo::build();
    let rig = Rig::build(&m).unwrap();
    let mut locals = m.skeleton.rest.clone();
    let mut mixer = Mixer::new(&rig);
    mixer.play(&rig, 1, LoopMode::Loop).unwrap();
    let mut want = m.skeleton.rest.clone();
    for _ in 0..50 {
        mixer.update(&rig, 0.03, &mut locals).unwrap();
        let t = mixer.layers()[0].player.time();
        sinew_reference::sample::sample_clip(&m.clips[1], &m.skeleton.rest, t, &mut want);
        for (a, b) in locals.iter().zip(&want) {
            assert!(a.translation.abs_diff_eq(b.translation, 1e-6));
            assert!(a.rotation.abs_diff_eq(b.rotation, 1e-6));
            assert!(a.scale.abs_diff_eq(b.scale, 1e-6));
        }
    }
}

#[test]
fn cross_fades_faster_than_they_end_never_run_out_of_layers() {
    let m = demo::build();
    let rig = Rig::build(&m).unwrap();
    let mut locals = m.skeleton.rest.clone();
    let mut mixer = Mixer::new(&rig);
    mixer.play(&rig, 0, LoopMode::Loop).unwrap();
    for i in 0..100 {
        mixer.cross_fade(&rig, i % 2, CrossFade::new(10.0)).unwrap();
        mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
        assert!(mixer.layers().len() <= sinew::mixer::MAX_LAYERS);
        let total: f32 = mixer.layers().iter().map(|l| l.weight).sum();
        assert!(total > 0.0 && total.is_finite());
    }
}

#[test]
fn a_huge_step_reports_what_fits_and_counts_the_rest_at_once() {
    let m = demo::build();
    let mut rig = Rig::build(&m).unwrap();
    rig.set_markers(
        0,
        vec![Marker {
            name: "step".into(),
            time: 0.5,
        }],
    )
    .unwrap();
    let mut locals = m.skeleton.rest.clone();
    let mut mixer = Mixer::new(&rig);
    mixer.play(&rig, 0, LoopMode::Loop).unwrap();
    // 1e12 s of a 1 s loop in one update: passes are counted, not looped over.
    mixer.update(&rig, 1.0e12, &mut locals).unwrap();
    assert_eq!(mixer.events().len(), sinew::mixer::MAX_EVENTS);
    let passes = mixer.dropped_events() + mixer.events().len();
    // Markers and loop points, about 1e12 of each.
    assert!(
        passes as f64 > 1.9e12 && (passes as f64) < 2.1e12,
        "{passes}"
    );
}

#[test]
fn a_mask_of_the_wrong_length_set_later_is_an_error_not_a_panic() {
    let m = demo::build();
    let rig = Rig::build(&m).unwrap();
    let mut locals = m.skeleton.rest.clone();
    let mut mixer = Mixer::new(&rig);
    mixer.root_motion = Some(RootMotion::new(5));
    mixer.play(&rig, 0, LoopMode::Loop).unwrap();
    mixer.layer_mut(0).unwrap().mask = Some(vec![1.0f32; 3].into());
    assert!(mixer.update(&rig, 0.1, &mut locals).is_err());
    // Another rig (here of a smaller model) is refused by name, not indexed into.
    let mut other = m.clone();
    other.skeleton.names.pop();
    other.skeleton.parents.pop();
    other.skeleton.rest.pop();
    other.clips.iter_mut().for_each(|c| {
        c.tracks.pop();
    });
    other.skins[0].joints.pop();
    other.skins[0].inverse_binds.pop();
    other.meshes.clear();
    let other_rig = Rig::build(&other).unwrap();
    mixer.layer_mut(0).unwrap().mask = None;
    assert_eq!(
        mixer.update(&other_rig, 0.1, &mut locals[..21]),
        Err(sinew::JobError::WrongRig { what: "Mixer" })
    );
    assert!(mixer.update(&rig, 0.1, &mut locals).is_ok());
}
