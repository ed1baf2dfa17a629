//! Crowds: every instance's pose equals the reference chain at its own time; threads agree.

use sinew::crowd::{Instance, Scratch, update_crowd, update_crowd_parallel};
use sinew::{Frame, LoopMode, demo};

#[test]
fn crowd_instances_match_the_reference_and_threads_agree() {
    let m = demo::build();
    let rig = sinew::Rig::new(&m);
    let make = || -> Vec<Instance> {
        (0..300)
            .map(|i| {
                let mode = [LoopMode::Loop, LoopMode::PingPong, LoopMode::Clamp][i % 3];
                Instance::new(
                    &m,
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
    let mut scratch = Scratch::default();
    let mut frame = Frame::new(&m);
    let frame_rig = sinew::Rig::new(&m);
    for _ in 0..30 {
        update_crowd(&m, &rig, &mut serial, 1.0 / 60.0, &mut scratch).unwrap();
        update_crowd_parallel(&m, &rig, &mut parallel, 1.0 / 60.0).unwrap();
    }
    for (i, (s, p)) in serial.iter().zip(&parallel).enumerate() {
        assert_eq!(s.palettes, p.palettes, "instance {i}");
        frame
            .pose(
                &m,
                &frame_rig,
                Some(s.mixer.layers()[0].player.clip()),
                s.mixer.layers()[0].player.time(),
            )
            .unwrap();
        for (a, b) in frame.palettes[0].iter().zip(&s.palettes[0]) {
            assert!(a.abs_diff_eq(*b, 1e-5), "instance {i}");
        }
    }
}
