//! Player time keeping: loop, clamp, ping-pong, reset, negative speed, small and large steps.

use glam::{Quat, Vec3};
use proptest::prelude::*;
use sinew::{Channel, Clip, LoopMode, Player, Track};

fn clip(start: f32, end: f32) -> Clip {
    let times = vec![start, end];
    Clip {
        frame_rate: None,
        name: "c".into(),
        tracks: vec![Track {
            translation: Channel::linear(times.clone(), vec![Vec3::ZERO, Vec3::X]),
            rotation: Channel::linear(times.clone(), vec![Quat::IDENTITY; 2]),
            scale: Channel::linear(times, vec![Vec3::ONE; 2]),
        }],
        morph: Vec::new(),
    }
}

/// Independent model of each mode: where time t_total (seconds of play) lands.
fn expected(mode: LoopMode, start: f64, len: f64, played: f64) -> f64 {
    match mode {
        LoopMode::Loop => start + played.rem_euclid(len),
        LoopMode::Clamp => start + played.clamp(0.0, len),
        LoopMode::PingPong => {
            let p = played.rem_euclid(2.0 * len);
            start + if p <= len { p } else { 2.0 * len - p }
        }
        LoopMode::Reset => unreachable!(),
    }
}

#[test]
fn many_small_and_large_steps_agree_with_the_closed_form() {
    let c = clip(0.5, 2.0);
    for mode in [LoopMode::Loop, LoopMode::Clamp, LoopMode::PingPong] {
        for (dt, speed, steps) in [
            (1.0 / 60.0, 1.0, 1000),
            (0.37, -1.0, 100),
            (7.3, 2.5, 50),
            (1e-4, 1.0, 30000),
            (1.0 / 60.0, -0.5, 777),
        ] {
            let mut p = Player::new(std::slice::from_ref(&c), 0, mode).unwrap();
            p.speed = speed;
            let mut played = 0.0f64;
            for _ in 0..steps {
                p.advance(dt);
                played += dt as f64 * speed as f64;
                let e = expected(mode, 0.5, 1.5, played);
                assert!(
                    (p.time() as f64 - e).abs() < 1e-4,
                    "{mode:?} dt {dt} speed {speed}: {} vs {e}",
                    p.time()
                );
                assert!((0.5..=2.0).contains(&p.time()));
            }
        }
    }
}

#[test]
fn clamp_stops_at_the_end_and_at_the_start_backwards() {
    let c = clip(0.0, 1.0);
    let mut p = Player::new(std::slice::from_ref(&c), 0, LoopMode::Clamp).unwrap();
    p.advance(5.0);
    assert_eq!(p.time(), 1.0);
    assert!(p.is_finished());
    p.speed = -1.0;
    assert!(!p.is_finished());
    p.advance(0.25);
    assert!((p.time() - 0.75).abs() < 1e-6);
    p.advance(10.0);
    assert_eq!(p.time(), 0.0);
    assert!(p.is_finished());
}

#[test]
fn ping_pong_bounces() {
    let c = clip(0.0, 1.0);
    let mut p = Player::new(std::slice::from_ref(&c), 0, LoopMode::PingPong).unwrap();
    p.advance(1.25);
    assert!((p.time() - 0.75).abs() < 1e-6);
    p.advance(1.0);
    assert!((p.time() - 0.25).abs() < 1e-6);
    p.seek(0.4);
    assert!((p.time() - 0.4).abs() < 1e-6);
}

#[test]
fn reset_mode_is_the_books_jump_to_zero() {
    // The book: TimePos += dt; if TimePos > end: TimePos = 0 (leftover dropped).
    let c = clip(0.0, 1.25);
    let mut p = Player::new(std::slice::from_ref(&c), 0, LoopMode::Reset).unwrap();
    let mut book = 0.0f32;
    for _ in 0..500 {
        p.advance(0.1);
        book += 0.1;
        if book > 1.25 {
            book = 0.0;
        }
        assert!((p.time() - book).abs() < 1e-4, "{} vs {book}", p.time());
    }
}

#[test]
fn loop_keeps_precision_over_hours() {
    let c = clip(0.0, 1.0);
    let mut p = Player::new(std::slice::from_ref(&c), 0, LoopMode::Loop).unwrap();
    for _ in 0..(3600 * 60) {
        p.advance(1.0 / 60.0);
    }
    let t = p.time();
    assert!(!(1e-3..=1.0 - 1e-3).contains(&t), "{t}");
}

#[test]
fn zero_length_clip_stays_at_start() {
    let c = clip(2.0, 2.0);
    let mut p = Player::new(std::slice::from_ref(&c), 0, LoopMode::Loop).unwrap();
    p.advance(1.0);
    assert_eq!(p.time(), 2.0);
}

proptest! {
    #[test]
    fn seek_then_advance_matches_closed_form(t0 in -10f32..10.0, dt in -3f32..3.0, speed in -4f32..4.0) {
        let c = clip(0.25, 1.75);
        for mode in [LoopMode::Loop, LoopMode::Clamp, LoopMode::PingPong] {
            let mut p = Player::new(std::slice::from_ref(&c), 0, mode).unwrap();
            p.speed = speed;
            p.seek(t0);
            // Seeking means "as if played from the start for t0 - start seconds" (clamped for
            // Clamp), moving forward.
            let played = t0 as f64 - 0.25;
            let start = if mode == LoopMode::Clamp { played.clamp(0.0, 1.5) } else { played };
            p.advance(dt);
            let e = expected(mode, 0.25, 1.5, start + dt as f64 * speed as f64);
            prop_assert!((p.time() as f64 - e).abs() < 1e-4, "{:?}: {} vs {}", mode, p.time(), e);
        }
    }
}
