//! Non-finite times from a caller are held at a key (NaN and -inf at the first, +inf at the
//! last), never an index panic; a non-finite player step leaves the time where it is.

use sinew::interpolate::{Segment, find_segment};
use sinew::sample::Animation;
use sinew::{Character, LoopMode, Player};
use sinew_offline::demo;
use sinew_reference::sample::sample_clip;

#[test]
fn find_segment_holds_nan_and_infinities() {
    let times = [0.0, 0.5, 1.0];
    assert_eq!(find_segment(&times, f32::NAN), Segment::First);
    assert_eq!(find_segment(&times, f32::NEG_INFINITY), Segment::First);
    assert_eq!(find_segment(&times, f32::INFINITY), Segment::Last);
}

#[test]
fn both_samplers_hold_non_finite_times_at_the_ends() {
    let m = demo::build();
    let clip = &m.clips[0];
    let (start, end) = clip.time_range();
    let anim = Animation::new(clip);
    let mut cursor = anim.cursor();
    let mut got = m.skeleton.rest.clone();
    let mut want = m.skeleton.rest.clone();
    for (t, at) in [
        (f32::NAN, start),
        (f32::NEG_INFINITY, start),
        (f32::INFINITY, end),
    ] {
        sample_clip(clip, &m.skeleton.rest, at, &mut want);
        sample_clip(clip, &m.skeleton.rest, t, &mut got);
        assert_eq!(got, want, "reference sampler at {t}");
        anim.sample(&mut cursor, &m.skeleton.rest, t, &mut got)
            .unwrap();
        for (g, w) in got.iter().zip(&want) {
            assert!(
                g.to_mat4().abs_diff_eq(w.to_mat4(), 1e-5),
                "runtime sampler at {t}"
            );
        }
    }
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, Some(0), f32::NAN, true).unwrap();
    assert!(frame.skinned[0].positions.iter().all(|p| p.is_finite()));
}

#[test]
fn a_non_finite_step_leaves_every_player_where_it_is() {
    let m = demo::build();
    for mode in [
        LoopMode::Loop,
        LoopMode::Clamp,
        LoopMode::PingPong,
        LoopMode::Reset,
    ] {
        let mut p = Player::new(&m.clips, 0, mode).unwrap();
        p.advance(0.3);
        let before = p.time();
        for dt in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            p.advance(dt);
            assert_eq!(p.time(), before, "{mode:?} after dt = {dt}");
        }
        p.speed = f32::NAN;
        p.advance(0.1);
        assert_eq!(p.time(), before, "{mode:?} with NaN speed");
        p.seek(f32::NAN);
        assert!(p.time().is_finite());
    }
}

#[test]
fn key_times_beyond_the_limit_are_refused() {
    let mut m = demo::build();
    m.clips[0].tracks[1].rotation.times[0] = -3e38;
    let err = m.validate().unwrap_err().to_string();
    assert!(err.contains("outside"), "{err}");
}

/// Inverse bind matrices so large that palettes made from them overflow (3e38: NaN poses
/// from a file that read) are refused by the model's validation, naming the joint.
#[test]
fn inverse_binds_too_large_for_f32_palettes_are_refused() {
    let mut m = sinew_offline::demo::build();
    m.skins[0].inverse_binds[3].w_axis.x = 3e38;
    let err = m.validate().unwrap_err().to_string();
    assert!(
        err.contains("inverse bind matrix 3 has an entry of 3e38"),
        "{err}"
    );
    m.skins[0].inverse_binds[3].w_axis.x = sinew::model::MAX_BIND_ENTRY;
    assert!(m.validate().is_ok());
}
