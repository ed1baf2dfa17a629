//! IK jobs against closed-form properties: the end on a reachable target, bone lengths kept,
//! the bend in the pole's plane, full reach toward far targets, aim rays through targets, and
//! the partial to-root equal to a full one.

use glam::{Mat4, Vec3};
use proptest::prelude::*;
use sinew::ik::{AimIk, TwoBoneIk, aim, two_bone};
use sinew::pose::local_to_model;
use sinew::{Model, Transform};
use sinew_offline::demo;

fn posed(m: &Model) -> (Vec<Transform>, Vec<Mat4>) {
    let locals = m.skeleton.rest.clone();
    let mut model = vec![Mat4::IDENTITY; locals.len()];
    local_to_model(&m.skeleton.parents, &locals, Mat4::IDENTITY, &mut model).unwrap();
    (locals, model)
}

fn pos(model: &[Mat4], b: usize) -> Vec3 {
    model[b].w_axis.truncate()
}

fn full_to_root(m: &Model, locals: &[Transform]) -> Vec<Mat4> {
    let mut out = vec![Mat4::IDENTITY; locals.len()];
    local_to_model(&m.skeleton.parents, locals, Mat4::IDENTITY, &mut out).unwrap();
    out
}

fn leg(m: &Model) -> (usize, usize, usize) {
    let f = |n| m.skeleton.find(n).unwrap();
    (f("thigh_l"), f("shin_l"), f("foot_l"))
}

proptest! {
    #[test]
    fn two_bone_reaches_reachable_targets_in_the_pole_plane(
        dir in (-1.0f32..1.0, -1.0f32..0.2, -1.0f32..1.0),
        reach in 0.3f32..0.97,
        pole in (-1.0f32..1.0, -1.0f32..1.0, 0.2f32..1.0),
    ) {
        let m = demo::build();
        let (a, b, c) = leg(&m);
        let (mut locals, mut model) = posed(&m);
        let (pa, pb, pc) = (pos(&model, a), pos(&model, b), pos(&model, c));
        let (l1, l2) = (pa.distance(pb), pb.distance(pc));
        let dir = Vec3::new(dir.0, dir.1, dir.2);
        prop_assume!(dir.length() > 0.2);
        let lo = (l1 - l2).abs() / (l1 + l2);
        let target = pa + dir.normalize() * (l1 + l2) * reach.max(lo + 0.05);
        let pole = Vec3::new(pole.0, pole.1, pole.2);
        let u = (target - pa).normalize();
        prop_assume!((pole - u * pole.dot(u)).length() > 0.1);
        let job = TwoBoneIk::new(a, b, c, target, pole);
        let reached = two_bone(&m.skeleton.parents, &job, &mut locals, &mut model).unwrap();
        let (qa, qb, qc) = (pos(&model, a), pos(&model, b), pos(&model, c));
        let chain = l1 + l2;
        prop_assert!(reached);
        prop_assert!(qc.distance(target) <= 1e-5 * chain, "end {qc} target {target}");
        prop_assert!((qa.distance(qb) - l1).abs() <= 1e-5 * chain);
        prop_assert!((qb.distance(qc) - l2).abs() <= 1e-5 * chain);
        prop_assert!(qa.abs_diff_eq(pa, 1e-6));
        // The knee lies in the plane of the base-target line and the pole, on the pole's side.
        let n = u.cross(pole).normalize();
        prop_assert!((qb - qa).dot(n).abs() <= 1e-4 * chain, "off plane {}", (qb - qa).dot(n));
        let side = pole - u * pole.dot(u);
        prop_assert!((qb - qa).dot(side) > 0.0);
        // The partial to-root left every matrix as a full to-root computes it.
        for (x, y) in model.iter().zip(&full_to_root(&m, &locals)) {
            prop_assert!(x.abs_diff_eq(*y, 1e-5));
        }
    }
}

#[test]
fn far_targets_straighten_the_chain_toward_them_and_weight_zero_keeps_the_pose() {
    let m = demo::build();
    let (a, b, c) = leg(&m);
    let (mut locals, mut model) = posed(&m);
    let pa = pos(&model, a);
    let chain = pa.distance(pos(&model, b)) + pos(&model, b).distance(pos(&model, c));
    let target = pa + Vec3::new(0.3, -1.0, 0.4).normalize() * chain * 3.0;
    let before = (locals.clone(), model.clone());
    let mut job = TwoBoneIk::new(a, b, c, target, Vec3::Z);
    job.weight = 0.0;
    two_bone(&m.skeleton.parents, &job, &mut locals, &mut model).unwrap();
    assert_eq!((locals.clone(), model.clone()), before);
    job.weight = 1.0;
    let reached = two_bone(&m.skeleton.parents, &job, &mut locals, &mut model).unwrap();
    assert!(!reached);
    let (qa, qc) = (pos(&model, a), pos(&model, c));
    assert!((qa.distance(qc) - chain).abs() < 1e-4 * chain);
    let along = (qc - qa).normalize().dot((target - qa).normalize());
    assert!(along > 1.0 - 1e-6, "{along}");
    // Softened: the end stops short of full reach, still toward the target.
    let (mut locals, mut model) = posed(&m);
    let near = pa + Vec3::new(0.3, -1.0, 0.4).normalize() * chain * 0.99;
    let mut soft = TwoBoneIk::new(a, b, c, near, Vec3::Z);
    soft.soften = 0.8;
    assert!(!two_bone(&m.skeleton.parents, &soft, &mut locals, &mut model).unwrap());
    let d = pos(&model, a).distance(pos(&model, c));
    assert!(d < 0.99 * chain && d > 0.8 * chain, "{d} of {chain}");
    // Bad chains and weights are errors.
    let mut bad = TwoBoneIk::new(c, b, a, target, Vec3::Z);
    assert!(two_bone(&m.skeleton.parents, &bad, &mut locals, &mut model).is_err());
    bad = TwoBoneIk::new(a, b, c, target, Vec3::Z);
    bad.weight = 1.5;
    assert!(two_bone(&m.skeleton.parents, &bad, &mut locals, &mut model).is_err());
}

#[test]
fn aim_puts_the_target_on_the_forward_ray_with_up_toward_the_pole() {
    let m = demo::build();
    let head = m.skeleton.find("head").unwrap();
    let forward = Vec3::Z;
    let up = Vec3::Y;
    for (target, offset, pole) in [
        (Vec3::new(1.0, 2.0, -3.0), Vec3::ZERO, Vec3::Y),
        (
            Vec3::new(-2.0, 1.0, 2.0),
            Vec3::new(0.0, 0.08, 0.05),
            Vec3::new(0.2, 1.0, 0.0),
        ),
        (
            Vec3::new(0.5, -1.0, 0.5),
            Vec3::new(0.03, 0.0, 0.0),
            Vec3::X,
        ),
    ] {
        let (mut locals, mut model) = posed(&m);
        let mut job = AimIk::new(head, forward, up, pole, target);
        job.offset = offset;
        assert!(aim(&m.skeleton.parents, &job, &mut locals, &mut model).unwrap());
        let mh = model[head];
        let origin = mh.transform_point3(offset);
        let fwd = mh.transform_vector3(forward).normalize();
        let to = (target - origin).normalize();
        assert!(fwd.dot(to) > 1.0 - 1e-5, "{} for {target}", fwd.dot(to));
        let u = mh.transform_vector3(up).normalize();
        let axis = (target - pos(&model, head)).normalize();
        let plane = axis.cross(pole).normalize();
        assert!(
            u.dot(plane).abs() < 1e-4,
            "up off the pole plane: {}",
            u.dot(plane)
        );
        assert!(u.dot(pole - axis * pole.dot(axis)) > 0.0);
        for (x, y) in model.iter().zip(&full_to_root(&m, &locals)) {
            assert!(x.abs_diff_eq(*y, 1e-5));
        }
    }
}

#[test]
fn partial_to_root_equals_a_full_one_on_random_hierarchies() {
    // Parents before children but subtrees interleaved; 5000 bones also takes the path
    // past the exact bitset (1024 bones after `from`).
    for (n, seed) in [(300usize, 7u64), (5000, 11)] {
        let mut x = seed;
        let mut rnd = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let parents: Vec<Option<usize>> = (0..n)
            .map(|k| (k > 0).then(|| (rnd() as usize) % k))
            .collect();
        let mut locals: Vec<Transform> = (0..n)
            .map(|k| Transform {
                translation: Vec3::new(0.1, (k % 7) as f32 * 0.01, 0.0),
                rotation: glam::Quat::from_rotation_z(0.01 * (k % 5) as f32),
                scale: Vec3::ONE,
            })
            .collect();
        let mut model = vec![Mat4::IDENTITY; n];
        local_to_model(&parents, &locals, Mat4::IDENTITY, &mut model).unwrap();
        for from in [1usize, n / 3, n - 1] {
            locals[from].rotation = glam::Quat::from_rotation_x(0.3) * locals[from].rotation;
            sinew::pose::local_to_model_from(&parents, &locals, Mat4::IDENTITY, from, &mut model)
                .unwrap();
            let mut full = vec![Mat4::IDENTITY; n];
            local_to_model(&parents, &locals, Mat4::IDENTITY, &mut full).unwrap();
            for (k, (a, b)) in model.iter().zip(&full).enumerate() {
                assert!(a.abs_diff_eq(*b, 1e-4), "n {n} from {from} bone {k}");
            }
        }
        assert!(
            sinew::pose::local_to_model_from(&parents, &locals, Mat4::IDENTITY, n, &mut model)
                .is_err()
        );
    }
}

#[test]
fn two_bone_works_through_an_intermediate_twist_bone() {
    // root → upper → twist (rotated, offset) → lower → end: the mid joint's parent is not
    // the start joint.
    let parents = vec![None, Some(0), Some(1), Some(2), Some(3)];
    let t = |x: f32, y: f32, z: f32, q: glam::Quat| Transform {
        translation: Vec3::new(x, y, z),
        rotation: q,
        scale: Vec3::ONE,
    };
    let mut locals = vec![
        t(0.0, 1.0, 0.0, glam::Quat::IDENTITY),
        t(0.2, 0.0, 0.0, glam::Quat::from_rotation_z(-0.3)),
        t(0.25, 0.0, 0.0, glam::Quat::from_rotation_x(0.7)),
        t(0.25, 0.0, 0.0, glam::Quat::from_rotation_z(0.4)),
        t(0.45, 0.0, 0.0, glam::Quat::IDENTITY),
    ];
    let mut model = vec![Mat4::IDENTITY; 5];
    local_to_model(&parents, &locals, Mat4::IDENTITY, &mut model).unwrap();
    let (a, b, c) = (pos(&model, 1), pos(&model, 3), pos(&model, 4));
    let (l1, l2) = (a.distance(b), b.distance(c));
    let target = a + Vec3::new(0.3, -0.5, 0.2).normalize() * (l1 + l2) * 0.7;
    let job = TwoBoneIk::new(1, 3, 4, target, Vec3::new(0.0, 0.0, 1.0));
    assert!(two_bone(&parents, &job, &mut locals, &mut model).unwrap());
    let (qa, qb, qc) = (pos(&model, 1), pos(&model, 3), pos(&model, 4));
    assert!(qc.distance(target) < 1e-5 * (l1 + l2), "{qc} vs {target}");
    assert!((qa.distance(qb) - l1).abs() < 1e-5 && (qb.distance(qc) - l2).abs() < 1e-5);
    let mut full = vec![Mat4::IDENTITY; 5];
    local_to_model(&parents, &locals, Mat4::IDENTITY, &mut full).unwrap();
    for (x, y) in model.iter().zip(&full) {
        assert!(x.abs_diff_eq(*y, 1e-5));
    }
}

/// Joints given in the wrong order (the end first) are refused by naming the chain they
/// break, not as an index out of range.
#[test]
fn a_reversed_chain_is_refused_as_a_chain() {
    let m = demo::build();
    let (thigh, shin, foot) = leg(&m);
    let (mut locals, mut model) = posed(&m);
    let before = locals.clone();
    let job = TwoBoneIk::new(foot, shin, thigh, Vec3::ZERO, Vec3::Z);
    let err = two_bone(&m.skeleton.parents, &job, &mut locals, &mut model).unwrap_err();
    assert_eq!(
        err,
        sinew::JobError::NotInChain {
            what: "two-bone IK mid joint (start, mid and end joints must be a chain from the root outwards)",
            bone: shin,
            ancestor: foot,
        }
    );
    assert!(
        err.to_string()
            .contains(&format!("bone {shin} does not descend from bone {foot}"))
    );
    assert_eq!(locals, before, "nothing was changed");
}
