//! Crowds: every instance's pose equals the reference chain at its own time; threads agree.

use sinew::crowd::{update_crowd, update_crowd_parallel};
use sinew::{Character, LoopMode};
use sinew_offline::demo;

use sinew_reference::chain as reference;

#[test]
fn crowd_instances_match_the_reference_and_threads_agree() {
    let m = demo::build();
    let rig = sinew::Rig::build(&m).unwrap();
    let make = || -> Vec<Character> {
        (0..300)
            .map(|i| {
                let mode = [LoopMode::Loop, LoopMode::PingPong, LoopMode::Clamp][i % 3];
                Character::playing(
                    &rig,
                    i % 2,
                    i as f32 * 0.013,
                    0.5 + (i % 7) as f32 * 0.25 - 1.0,
                    mode,
                )
                .unwrap()
            })
            .collect()
    };
    let (mut serial, mut parallel) = (make(), make());
    for _ in 0..30 {
        update_crowd(&rig, &mut serial, 1.0 / 60.0).unwrap();
        update_crowd_parallel(&rig, &mut parallel, 1.0 / 60.0).unwrap();
    }
    for (i, (s, p)) in serial.iter().zip(&parallel).enumerate() {
        assert_eq!(s.palettes, p.palettes, "instance {i}");
        let player = &s.mixer.layers()[0].player;
        let r = reference::evaluate(&m, Some(player.clip()), player.time(), false);
        for (a, b) in r.palettes[0].iter().zip(&s.palettes[0]) {
            assert!(a.abs_diff_eq(*b, 1e-5), "instance {i}");
        }
    }
}

#[test]
fn layered_crowds_with_fades_and_root_motion_agree_across_threads() {
    let m = demo::build();
    let rig = sinew::Rig::build(&m).unwrap();
    let make = || -> Vec<Character> {
        (0..200)
            .map(|i| {
                let mut inst =
                    Character::playing(&rig, i % 2, i as f32 * 0.01, 1.0, LoopMode::Loop).unwrap();
                inst.mixer.root_motion = Some(sinew::root_motion::RootMotion::new(0));
                inst
            })
            .collect()
    };
    let (mut serial, mut parallel) = (make(), make());
    for frame in 0..40 {
        if frame == 10 {
            for (i, inst) in serial.iter_mut().chain(parallel.iter_mut()).enumerate() {
                let to = (i + 1) % 2;
                let fade = sinew::mixer::CrossFade::new(0.3).synced();
                inst.mixer.cross_fade(&rig, to, fade).unwrap();
            }
        }
        update_crowd(&rig, &mut serial, 1.0 / 60.0).unwrap();
        update_crowd_parallel(&rig, &mut parallel, 1.0 / 60.0).unwrap();
        if frame == 20 {
            // Mid-fade every instance blends two layers.
            assert!(serial.iter().all(|s| s.mixer.layers().len() == 2));
        }
    }
    for (i, (s, p)) in serial.iter().zip(&parallel).enumerate() {
        assert_eq!(s.palettes, p.palettes, "instance {i}");
        assert_eq!(s.mixer.world, p.mixer.world, "instance {i}");
        assert_eq!(s.mixer.layers().len(), 1);
    }
}
