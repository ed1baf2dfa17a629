//! Closed-form checks of sampling, to-root and skinning matrices.

use std::f32::consts::FRAC_PI_2;

use glam::{Mat4, Quat, Vec3};
use sinew::interpolate::{sample_channel, slerp};
use sinew::pose::{local_to_model, skinning_matrices};
use sinew::skeleton::SkeletonBuilder;
use sinew::{Channel, Clip, Interpolation, SkeletonError, Track, Transform};
use sinew_reference::sample::sample_clip;

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-6
}

#[test]
fn one_bone_rotated_90_degrees_about_each_axis() {
    // (axis, point, expected image) for a +90° rotation (right-hand rule, column vectors).
    let cases = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::Z, Vec3::X, Vec3::Y),
    ];
    for (axis, p, expected) in cases {
        let local = [Transform {
            rotation: Quat::from_axis_angle(axis, FRAC_PI_2),
            ..Transform::IDENTITY
        }];
        let mut model = [Mat4::ZERO];
        local_to_model(&[None], &local, Mat4::IDENTITY, &mut model).unwrap();
        assert!(
            close(model[0].transform_point3(p), expected),
            "{axis}: {}",
            model[0].transform_point3(p)
        );
    }
}

#[test]
fn two_bone_chain_composes_parent_then_child() {
    // Root at (0,1,0) rotated +90° about Z; child 2 units along the root's +X.
    let locals = [
        Transform {
            translation: Vec3::new(0.0, 1.0, 0.0),
            rotation: Quat::from_rotation_z(FRAC_PI_2),
            scale: Vec3::ONE,
        },
        Transform {
            translation: Vec3::new(2.0, 0.0, 0.0),
            ..Transform::IDENTITY
        },
    ];
    let mut model = [Mat4::ZERO; 2];
    local_to_model(&[None, Some(0)], &locals, Mat4::IDENTITY, &mut model).unwrap();
    // The child's origin: root's +X is world +Y, so (0, 1 + 2, 0).
    assert!(close(
        model[1].transform_point3(Vec3::ZERO),
        Vec3::new(0.0, 3.0, 0.0)
    ));
    // Skinning: the child's bind pose was at (2, 0, 0) unrotated; a vertex at (3, 0, 0) bound
    // to it lands 1 unit along the child's +X, which is world +Y: (0, 4, 0).
    let inverse_binds = [
        Mat4::IDENTITY,
        Mat4::from_translation(Vec3::new(-2.0, 0.0, 0.0)),
    ];
    let mut palette = [Mat4::ZERO; 2];
    skinning_matrices(&model, &[0, 1], &inverse_binds, &mut palette).unwrap();
    assert!(close(
        palette[1].transform_point3(Vec3::new(3.0, 0.0, 0.0)),
        Vec3::new(0.0, 4.0, 0.0)
    ));
}

#[test]
fn scale_applies_before_rotation_and_translation() {
    let t = Transform {
        translation: Vec3::new(1.0, 2.0, 3.0),
        rotation: Quat::from_rotation_y(FRAC_PI_2),
        scale: Vec3::new(2.0, 3.0, 4.0),
    };
    // T*R*S: (1,0,0) -> S (2,0,0) -> R_y(90°) (0,0,-2) -> T (1,2,1).
    assert!(close(
        t.to_mat4().transform_point3(Vec3::X),
        Vec3::new(1.0, 2.0, 1.0)
    ));
    // Parent scale scales the child's offset.
    let locals = [
        Transform {
            scale: Vec3::splat(2.0),
            ..Transform::IDENTITY
        },
        Transform {
            translation: Vec3::X,
            ..Transform::IDENTITY
        },
    ];
    let mut model = [Mat4::ZERO; 2];
    local_to_model(&[None, Some(0)], &locals, Mat4::IDENTITY, &mut model).unwrap();
    assert!(close(
        model[1].transform_point3(Vec3::ZERO),
        Vec3::new(2.0, 0.0, 0.0)
    ));
}

fn two_key_clip() -> Clip {
    let times = vec![1.0, 3.0];
    Clip {
        frame_rate: None,
        morph: Vec::new(),
        name: "c".into(),
        tracks: vec![Track {
            translation: Channel::linear(times.clone(), vec![Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0)]),
            rotation: Channel::linear(
                times.clone(),
                vec![Quat::IDENTITY, Quat::from_rotation_z(FRAC_PI_2)],
            ),
            scale: Channel::linear(times, vec![Vec3::ONE, Vec3::splat(3.0)]),
        }],
    }
}

#[test]
fn sampling_clamps_at_both_ends_and_interpolates_between() {
    let clip = two_key_clip();
    assert_eq!((clip.start_time(), clip.end_time()), (1.0, 3.0));
    let rest = [Transform::IDENTITY];
    let mut out = [Transform::IDENTITY];
    for t in [-100.0, 0.0, 1.0] {
        sample_clip(&clip, &rest, t, &mut out);
        assert_eq!(out[0].translation, Vec3::ZERO);
        assert_eq!(out[0].rotation, Quat::IDENTITY);
        assert_eq!(out[0].scale, Vec3::ONE);
    }
    for t in [3.0, 3.5, 1e9] {
        sample_clip(&clip, &rest, t, &mut out);
        assert_eq!(out[0].translation, Vec3::new(4.0, 0.0, 0.0));
        assert_eq!(out[0].scale, Vec3::splat(3.0));
        assert_eq!(out[0].rotation, Quat::from_rotation_z(FRAC_PI_2));
    }
    sample_clip(&clip, &rest, 1.5, &mut out);
    assert!(close(out[0].translation, Vec3::new(1.0, 0.0, 0.0)));
    assert!(close(out[0].scale, Vec3::splat(1.5)));
    // A quarter of the way through a 90° turn is 22.5°.
    assert!(
        out[0]
            .rotation
            .abs_diff_eq(Quat::from_rotation_z(FRAC_PI_2 / 4.0), 1e-6)
    );
}

#[test]
fn slerp_takes_the_shortest_arc() {
    let a = Quat::IDENTITY;
    let b = Quat::from_rotation_y(0.5);
    // -b is the same rotation; the midpoint must still be the 0.25 rad rotation, not the long way.
    let mid = slerp(a, -b, 0.5);
    let expected = Quat::from_rotation_y(0.25);
    assert!(
        mid.abs_diff_eq(expected, 1e-6) || mid.abs_diff_eq(-expected, 1e-6),
        "{mid}"
    );
    // 170° and -170° about X are 20° apart through 180°.
    let (p, q) = (
        Quat::from_rotation_x(170f32.to_radians()),
        Quat::from_rotation_x(-170f32.to_radians()),
    );
    let m = slerp(p, q, 0.5);
    let r = Quat::from_rotation_x(180f32.to_radians());
    assert!(m.abs_diff_eq(r, 1e-5) || m.abs_diff_eq(-r, 1e-5), "{m}");
    // Angle grows linearly with s.
    for i in 0..=10 {
        let s = i as f32 / 10.0;
        let q = slerp(Quat::IDENTITY, Quat::from_rotation_z(1.2), s);
        let angle = 2.0 * q.xyz().length().atan2(q.w);
        assert!((angle - 1.2 * s).abs() < 1e-5, "{angle} at {s}");
    }
}

#[test]
fn step_and_cubic_spline_channels() {
    let step = Channel {
        interpolation: Interpolation::Step,
        times: vec![0.0, 1.0, 2.0],
        values: vec![Vec3::X, Vec3::Y, Vec3::Z],
    };
    assert_eq!(sample_channel(&step, 0.99, Vec3::ZERO), Vec3::X);
    assert_eq!(sample_channel(&step, 1.0, Vec3::ZERO), Vec3::Y);
    assert_eq!(sample_channel(&step, 5.0, Vec3::ZERO), Vec3::Z);
    // Hermite with zero tangents at values 0 and 1 is smoothstep: 3s² - 2s³.
    let flat = Channel {
        interpolation: Interpolation::CubicSpline,
        times: vec![0.0, 2.0],
        values: vec![
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ZERO,
        ],
    };
    for s in [0.25f32, 0.5, 0.75] {
        let v = sample_channel(&flat, 2.0 * s, Vec3::ZERO);
        assert!((v.x - (3.0 * s * s - 2.0 * s * s * s)).abs() < 1e-6);
    }
    // Tangent 1 per second at both ends of values 0 and 2 over 2 s reproduces the line v = t.
    let line = Channel {
        interpolation: Interpolation::CubicSpline,
        times: vec![0.0, 2.0],
        values: vec![
            Vec3::ONE,
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ONE,
            Vec3::splat(2.0),
            Vec3::ONE,
        ],
    };
    assert!(close(
        sample_channel(&line, 0.7, Vec3::ZERO),
        Vec3::splat(0.7)
    ));
    // An empty channel holds the rest value.
    let empty: Channel<Vec3> = Channel::default();
    assert_eq!(
        sample_channel(&empty, 1.0, Vec3::splat(7.0)),
        Vec3::splat(7.0)
    );
}

#[test]
fn builder_reorders_children_before_parents_and_rejects_cycles() {
    let mut b = SkeletonBuilder::new();
    b.add("hand", Some(2), Transform::IDENTITY);
    b.add("root", None, Transform::IDENTITY);
    b.add("arm", Some(1), Transform::IDENTITY);
    let (s, remap) = b.build().unwrap();
    assert_eq!(s.names, ["root", "arm", "hand"]);
    assert_eq!(s.parents, [None, Some(0), Some(1)]);
    assert_eq!(remap, [2, 0, 1]);
    s.validate().unwrap();

    let mut c = SkeletonBuilder::new();
    c.add("root", None, Transform::IDENTITY);
    c.add("a", Some(2), Transform::IDENTITY);
    c.add("b", Some(1), Transform::IDENTITY);
    c.add("leaf", Some(2), Transform::IDENTITY);
    match c.build() {
        Err(SkeletonError::Cycle { bone, .. }) => assert!(bone == 1 || bone == 2),
        other => panic!("{other:?}"),
    }
    let mut d = SkeletonBuilder::new();
    d.add("x", Some(5), Transform::IDENTITY);
    assert!(matches!(
        d.build(),
        Err(SkeletonError::ParentOutOfRange { parent: 5, .. })
    ));
    let mut e = SkeletonBuilder::new();
    e.add("self", Some(0), Transform::IDENTITY);
    assert!(matches!(
        e.build(),
        Err(SkeletonError::Cycle { bone: 0, .. })
    ));
}

#[test]
fn several_roots_and_bad_order_are_handled() {
    let locals = [
        Transform {
            translation: Vec3::X,
            ..Transform::IDENTITY
        },
        Transform {
            translation: Vec3::Y,
            ..Transform::IDENTITY
        },
    ];
    let mut model = [Mat4::ZERO; 2];
    local_to_model(&[None, None], &locals, Mat4::IDENTITY, &mut model).unwrap();
    assert!(close(model[1].transform_point3(Vec3::ZERO), Vec3::Y));
    assert!(local_to_model(&[Some(1), None], &locals, Mat4::IDENTITY, &mut model).is_err());
    assert!(local_to_model(&[None], &locals, Mat4::IDENTITY, &mut model).is_err());
}
