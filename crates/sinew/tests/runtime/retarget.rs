//! Retargeting: onto its own model it is the identity; onto a copy with every offset
//! doubled, positions double; onto a copy with other rest rotations (an A-pose against the
//! demo's T-pose) and other bone lengths, every mapped segment points the source's way.

use glam::{Mat4, Quat, Vec3};
use sinew::{Model, Rig};
use sinew_offline::demo;
use sinew_offline::retarget::{BoneMap, retarget};

/// Model-space matrices of `m` posed by clip `c` at `t`.
fn pose(m: &Model, c: usize, t: f32) -> Vec<Mat4> {
    let rig = Rig::build(m).unwrap();
    let mut f = sinew::Character::posing_only(&rig);
    f.pose(&rig, Some(c), t).unwrap();
    f.to_root
}

fn same_names(source: &Model, target: &Model) -> BoneMap {
    let names: Vec<(String, String)> = target
        .skeleton
        .names
        .iter()
        .map(|n| (n.clone(), n.clone()))
        .collect();
    BoneMap::from_names(source, target, &names).unwrap()
}

/// `target` with `clip` as its only clip.
fn with_clip(target: &Model, clip: sinew::Clip) -> Model {
    let mut m = target.clone();
    m.clips = vec![clip];
    m
}

fn times(m: &Model, c: usize) -> Vec<f32> {
    let (t0, t1) = m.clips[c].time_range();
    (0..=12).map(|k| t0 + (t1 - t0) * k as f32 / 12.0).collect()
}

#[test]
fn onto_its_own_model_it_is_the_identity() {
    let m = demo::build();
    for c in 0..m.clips.len() {
        let clip = retarget(&m, &m, c, &same_names(&m, &m), None).unwrap();
        let r = with_clip(&m, clip);
        for t in times(&m, c) {
            let (a, b) = (pose(&m, c, t), pose(&r, 0, t));
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                let d = (x.w_axis - y.w_axis).length();
                assert!(d < 1e-5, "clip {c} t={t} bone {i}: moved {d}");
                // Axes agree too (columns of the model matrices).
                for k in 0..3 {
                    let e = (x.col(k) - y.col(k)).length();
                    assert!(e < 1e-4, "clip {c} t={t} bone {i} axis {k}: {e}");
                }
            }
        }
    }
}

#[test]
fn onto_a_skeleton_twice_the_size_positions_double() {
    let m = demo::build();
    let mut big = m.clone();
    for r in &mut big.skeleton.rest {
        r.translation *= 2.0;
    }
    big.clips.clear();
    let clip = retarget(&m, &big, 0, &same_names(&m, &big), None).unwrap();
    let r = with_clip(&big, clip);
    for t in times(&m, 0) {
        let (a, b) = (pose(&m, 0, t), pose(&r, 0, t));
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            let d = (2.0 * x.w_axis.truncate() - y.w_axis.truncate()).length();
            assert!(
                d < 1e-4,
                "t={t} bone {i}: {} vs twice {}",
                y.w_axis,
                x.w_axis
            );
        }
    }
}

#[test]
fn an_a_pose_character_follows_a_t_pose_clip_segment_by_segment() {
    let m = demo::build();
    let mut a_pose = m.clone();
    a_pose.clips.clear();
    // Arms 40° down and legs 10° apart (the limbs' segments turned in their parents'
    // frames, as an A-pose model is built), other rest rotations on the spine and the
    // clavicles, and every bone 1.3× as long.
    let sk = &mut a_pose.skeleton;
    let limbs = [
        ("upperarm_l", -40f32),
        ("upperarm_r", 40.0),
        ("thigh_l", 10.0),
        ("thigh_r", -10.0),
    ];
    for (name, angle) in limbs {
        let b = sk.find(name).unwrap();
        for c in (0..sk.len()).filter(|c| sk.parents[*c] == Some(b)) {
            // About an axis across the segment, so that it really turns.
            let o = sk.rest[c].translation;
            let turn = Quat::from_axis_angle(o.any_orthonormal_vector(), angle.to_radians());
            sk.rest[c].translation = turn * o;
        }
    }
    for (name, angle) in [("spine", 8f32), ("clavicle_l", 15.0), ("clavicle_r", -15.0)] {
        let b = sk.find(name).unwrap();
        sk.rest[b].rotation = Quat::from_rotation_z(angle.to_radians()) * sk.rest[b].rotation;
    }
    // The chest twisted 30° about its own segment (toward the neck): the shoulders' rest
    // segments turn with it, and only the twist about the neck segment brings them back.
    let chest = sk.find("chest").unwrap();
    sk.rest[chest].rotation *= Quat::from_rotation_y(30f32.to_radians());
    for r in &mut sk.rest {
        r.translation *= 1.3;
    }
    // Automatic map (the demo's names are in the humanoid table), plus the jaw by hand.
    let mut map = BoneMap::automatic(&m, &a_pose);
    assert!(map.pairs.len() >= 20, "{} bones mapped", map.pairs.len());
    map.pairs.push((
        a_pose.skeleton.find("jaw").unwrap(),
        m.skeleton.find("jaw").unwrap(),
    ));
    let clip = retarget(&m, &a_pose, 0, &map, None).unwrap();
    let r = with_clip(&a_pose, clip);
    let mapped = |b: usize| map.source_of(b).is_some();
    let mut checked = 0;
    for t in times(&m, 0) {
        let (src, tgt) = (pose(&m, 0, t), pose(&r, 0, t));
        for b in 0..a_pose.skeleton.len() {
            // A segment: a mapped bone to its mapped child.
            for c in (0..a_pose.skeleton.len()).filter(|c| a_pose.skeleton.parents[*c] == Some(b)) {
                if !mapped(b) || !mapped(c) {
                    continue;
                }
                let (sb, sc) = (map.source_of(b).unwrap(), map.source_of(c).unwrap());
                let ds: Vec3 = (src[sc].w_axis - src[sb].w_axis).truncate();
                let dt: Vec3 = (tgt[c].w_axis - tgt[b].w_axis).truncate();
                if ds.length() < 1e-6 || dt.length() < 1e-6 {
                    continue;
                }
                let angle = ds.angle_between(dt).to_degrees();
                // Every segment, the first child's (aligned exactly) and its siblings' (by
                // the twist about it), as the copy's bones keep the demo's proportions.
                assert!(angle < 1.0, "t={t} segment {b}->{c}: {angle:.3}°");
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked} segment checks");
    // Unlike the unaligned copy: without retargeting, the arms point elsewhere.
    let hand = a_pose.skeleton.find("forearm_l").unwrap();
    let up = a_pose.skeleton.find("upperarm_l").unwrap();
    let rest_dir = |m: &Model| {
        let p = pose(m, 0, 0.0);
        (p[hand].w_axis - p[up].w_axis).truncate()
    };
    // The source clip played as it is, its non-root translation keys (the source's bone
    // lengths) left out so that the A-pose offsets show.
    let mut plain = a_pose.clone();
    plain.clips = m.clips.clone();
    for t in plain.clips[0].tracks.iter_mut().skip(1) {
        t.translation = Default::default();
    }
    let off = rest_dir(&plain).angle_between(rest_dir(&m)).to_degrees();
    assert!(
        off > 20.0,
        "played as it is, the arm is only {off}° off (dirs {} {})",
        rest_dir(&plain),
        rest_dir(&m)
    );
}

#[test]
fn a_character_facing_the_other_way_walks_its_own_way() {
    let m = demo::build();
    let mut turned = m.clone();
    turned.clips.clear();
    let half = Quat::from_rotation_y(std::f32::consts::PI);
    turned.skeleton.rest[0].rotation = half * turned.skeleton.rest[0].rotation;
    let map = same_names(&m, &turned);
    let r = with_clip(&turned, retarget(&m, &turned, 0, &map, None).unwrap());
    for t in times(&m, 0) {
        let (src, tgt) = (pose(&m, 0, t), pose(&r, 0, t));
        for b in 1..m.skeleton.len() {
            let p = m.skeleton.parents[b].unwrap();
            let ds = half * (src[b].w_axis - src[p].w_axis).truncate();
            let dt = (tgt[b].w_axis - tgt[p].w_axis).truncate();
            let angle = ds.angle_between(dt).to_degrees();
            assert!(
                angle < 1.0,
                "t={t} bone {b}: {angle:.3}° from the source's, turned"
            );
        }
        // The root's motion turns too: the hips move along the turned path.
        let ds = half * (src[0].w_axis - pose(&m, 0, 0.0)[0].w_axis).truncate();
        let dt = (tgt[0].w_axis - pose(&r, 0, 0.0)[0].w_axis).truncate();
        assert!(
            (ds - dt).length() < 1e-4,
            "t={t}: root moved {dt}, the turned source {ds}"
        );
    }
}

/// The demo turned so that +Z is up (as some BVH and Blender exports are): its roots' rest
/// transforms and root keys turned by `r`.
fn turned_copy(m: &Model, r: Quat) -> Model {
    let mut z = m.clone();
    for b in 0..z.skeleton.len() {
        if z.skeleton.parents[b].is_some() {
            continue;
        }
        let rest = &mut z.skeleton.rest[b];
        rest.translation = r * rest.translation;
        rest.rotation = (r * rest.rotation).normalize();
        for c in &mut z.clips {
            let t = &mut c.tracks[b];
            for v in &mut t.translation.values {
                *v = r * *v;
            }
            for q in &mut t.rotation.values {
                *q = (r * *q).normalize();
            }
        }
    }
    z
}

#[test]
fn a_z_up_file_and_a_y_up_one_meet() {
    let m = demo::build();
    let r = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    assert!((r * Vec3::Y - Vec3::Z).length() < 1e-6);
    let zup = turned_copy(&m, r);
    let mut zup_target = zup.clone();
    zup_target.clips.clear();
    let mut y_target = m.clone();
    y_target.clips.clear();
    for c in 0..m.clips.len() {
        // Y-up onto Z-up: the same motion, turned.
        let onto_z = with_clip(
            &zup_target,
            retarget(&m, &zup_target, c, &same_names(&m, &zup_target), None).unwrap(),
        );
        // Z-up onto Y-up: the demo's own motion.
        let onto_y = with_clip(
            &y_target,
            retarget(&zup, &y_target, c, &same_names(&zup, &y_target), None).unwrap(),
        );
        for t in times(&m, c) {
            let (src, a, b) = (pose(&m, c, t), pose(&onto_z, 0, t), pose(&onto_y, 0, t));
            for i in 0..m.skeleton.len() {
                let want = src[i].w_axis.truncate();
                let d = (r * want - a[i].w_axis.truncate()).length();
                assert!(d < 1e-4, "clip {c} t={t} bone {i} onto Z-up: off by {d}");
                let d = (want - b[i].w_axis.truncate()).length();
                assert!(d < 1e-4, "clip {c} t={t} bone {i} onto Y-up: off by {d}");
            }
        }
    }
}

#[test]
fn handedness_conventions_and_unnamed_bones_keep_the_motion() {
    // The demo's numbers are M3D's (left-handed convention); the same numbers as a glTF
    // model (as `sinew_formats::convert` leaves them), with its bones renamed `bone0`… and
    // mapped by a map (as the book's soldier's are), take the motion as it is.
    let m = demo::build();
    assert_eq!(m.handedness, sinew::Handedness::Left);
    let mut gltf = m.clone();
    gltf.handedness = sinew::Handedness::Right;
    gltf.clips.clear();
    for (i, n) in gltf.skeleton.names.iter_mut().enumerate() {
        *n = format!("bone{i}");
    }
    let map = BoneMap {
        pairs: (0..m.skeleton.len()).map(|i| (i, i)).collect(),
    };
    for c in 0..m.clips.len() {
        let r = with_clip(&gltf, retarget(&m, &gltf, c, &map, None).unwrap());
        for t in times(&m, c) {
            let (a, b) = (pose(&m, c, t), pose(&r, 0, t));
            for i in 0..m.skeleton.len() {
                let d = (a[i].w_axis - b[i].w_axis).length();
                assert!(d < 1e-4, "clip {c} t={t} bone {i}: off by {d}");
            }
        }
    }
    // And the frame read from names agrees with the one read through the map.
    let rest = pose(&m, 0, 0.0);
    let f = sinew_offline::retarget::character_frame(&m, &rest);
    assert!(
        (f * Vec3::Y - Vec3::Y).length() < 1e-6,
        "up {}",
        f * Vec3::Y
    );
}
