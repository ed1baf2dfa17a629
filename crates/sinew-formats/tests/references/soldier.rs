//! The book's soldier against the reference frame made by the book's own C++ code, and
//! against an independent double-precision recomputation at many times.

use sinew_reference::harness;

#[path = "../../../sinew-cli/src/book.rs"]
#[allow(dead_code)]
mod book;
use sinew_reference::chain as reference;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "soldier_counts_match_the_format_notes",
        soldier_counts_match_the_format_notes,
    ),
    (
        "soldier_matches_the_book_reference_frame",
        soldier_matches_the_book_reference_frame,
    ),
    (
        "soldier_stays_within_tolerance_at_any_time",
        soldier_stays_within_tolerance_at_any_time,
    ),
    (
        "soldier_rest_pose_skins_to_the_bind_pose",
        soldier_rest_pose_skins_to_the_bind_pose,
    ),
    (
        "soldier_round_trips_through_m3d_bit_for_bit",
        soldier_round_trips_through_m3d_bit_for_bit,
    ),
    (
        "soldier_skinned_bounds_match_the_notes",
        soldier_skinned_bounds_match_the_notes,
    ),
    (
        "book_port_and_runtime_paths_agree_with_the_reference_on_soldier",
        book_port_and_runtime_paths_agree_with_the_reference_on_soldier,
    ),
];

use glam::{DMat4, DQuat, DVec3, Mat4, Vec3};
use sinew::Character;
use sinew::skin::SkinnedVertices;
use sinew_formats::{read_m3d, read_m3d_file, write_m3d};

fn soldier() -> Result<sinew::Model, harness::Skip> {
    let p = harness::shared_file("soldier/soldier.m3d")?;
    Ok(read_m3d_file(&p).expect("soldier.m3d loads"))
}

fn soldier_counts_match_the_format_notes() -> Outcome {
    let m = soldier()?;
    assert_eq!(m.materials.len(), 5);
    assert_eq!(m.meshes[0].subsets.len(), 5);
    assert_eq!(m.vertex_count(), 13748);
    assert_eq!(m.triangle_count(), 22507);
    assert_eq!(m.skeleton.len(), 58);
    assert_eq!(m.clips.len(), 1);
    let c = &m.clips[0];
    assert_eq!(c.name, "Take1");
    assert_eq!(
        c.tracks.iter().map(|t| t.translation.len()).sum::<usize>(),
        4400
    );
    assert_eq!((c.start_time(), c.end_time()), (0.0, 1.25));
    assert_eq!(c.tracks[8].translation.len(), 73);
    assert_eq!(c.tracks[10].translation.len(), 75);
    assert_eq!(
        m.materials[3].normal_map.as_deref(),
        Some("upBody_norm.dds")
    );
    let tw_neg = m.meshes[0].tangents.iter().filter(|t| t.w == -1.0).count();
    assert_eq!(tw_neg, 12849);
    assert!(
        m.skeleton
            .parents
            .iter()
            .enumerate()
            .all(|(k, p)| p.is_none_or(|p| p < k))
    );
    Ok(())
}

fn soldier_matches_the_book_reference_frame() -> Outcome {
    let m = soldier()?;
    let rp = harness::shared_file("soldier/reference_t0.5.json")?;
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(rp).unwrap()).unwrap();
    let t = r["t"].as_f64().unwrap() as f32;
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame
        .evaluate(&frame_rig, m.find_clip("Take1"), t, false)
        .unwrap();
    let finals = r["final_transforms"].as_array().unwrap();
    assert_eq!(finals.len(), 58);
    let (mut e3, mut et) = (0f32, 0f32);
    for (k, f) in finals.iter().enumerate() {
        // The book returns transpose(final); its row-major numbers are our row-major numbers.
        let ours = frame.palettes[0][k].transpose().to_cols_array();
        for (i, v) in f.as_array().unwrap().iter().enumerate() {
            let d = (ours[i] - v.as_f64().unwrap() as f32).abs();
            if i % 4 == 3 {
                et = et.max(d)
            } else {
                e3 = e3.max(d)
            }
        }
    }
    assert!(e3 <= 1e-5, "3x3 error {e3}");
    assert!(et <= 1e-3, "translation error {et}");
    let pos = r["positions"].as_array().unwrap();
    let nrm = r["normals"].as_array().unwrap();
    let sk = &frame.skinned[0];
    let (mut ep, mut en) = (0f32, 0f32);
    for v in 0..13748 {
        let rp = Vec3::new(
            pos[3 * v].as_f64().unwrap() as f32,
            pos[3 * v + 1].as_f64().unwrap() as f32,
            pos[3 * v + 2].as_f64().unwrap() as f32,
        );
        let rn = Vec3::new(
            nrm[3 * v].as_f64().unwrap() as f32,
            nrm[3 * v + 1].as_f64().unwrap() as f32,
            nrm[3 * v + 2].as_f64().unwrap() as f32,
        );
        ep = ep.max((sk.positions[v] - rp).abs().max_element());
        en = en.max((sk.normals[v] - rn).abs().max_element());
    }
    assert!(ep <= 5e-4, "position error {ep}");
    assert!(en <= 5e-5, "normal error {en}");
    Ok(())
}

/// DirectXMath's slerp switches to plain weights (1-s, s) at this cosine; the result is not
/// renormalised, which shrinks nearly parallel interpolated quaternions by up to ~3e-6. The
/// reference follows the book's semantics, so it uses the same rule (in f64).
const BOOK_LERP_COS: f64 = 1.0 - 1e-5;

/// The book's algorithm in f64: linear key scan, slerp in f64 (with the book's lerp rule),
/// f64 matrices.
fn reference_palette(m: &sinew::Model, t: f64) -> Vec<DMat4> {
    let clip = &m.clips[0];
    let mut to_root: Vec<DMat4> = Vec::new();
    for (k, track) in clip.tracks.iter().enumerate() {
        let times: Vec<f64> = track.translation.times.iter().map(|&x| x as f64).collect();
        let tr = |i: usize| track.translation.values[i].as_dvec3();
        let sc = |i: usize| track.scale.values[i].as_dvec3();
        let q = |i: usize| track.rotation.values[i].as_dquat();
        let n = times.len();
        let (t_, s_, r_) = if t <= times[0] {
            (tr(0), sc(0), q(0))
        } else if t >= times[n - 1] {
            (tr(n - 1), sc(n - 1), q(n - 1))
        } else {
            let i = (0..n - 1)
                .find(|&i| times[i] <= t && t <= times[i + 1])
                .unwrap();
            let s = (t - times[i]) / (times[i + 1] - times[i]);
            let (a, mut b) = (q(i), q(i + 1));
            let mut c = a.dot(b);
            if c < 0.0 {
                b = -b;
                c = -c;
            }
            let r = if c >= BOOK_LERP_COS {
                a * (1.0 - s) + b * s
            } else {
                let om = c.acos();
                a * (((1.0 - s) * om).sin() / om.sin()) + b * ((s * om).sin() / om.sin())
            };
            (
                tr(i) + (tr(i + 1) - tr(i)) * s,
                sc(i) + (sc(i + 1) - sc(i)) * s,
                r,
            )
        };
        let local = DMat4::from_scale_rotation_translation(
            s_,
            DQuat::from_xyzw(r_.x, r_.y, r_.z, r_.w),
            t_,
        );
        let root = match m.skeleton.parents[k] {
            Some(p) => to_root[p] * local,
            None => local,
        };
        to_root.push(root);
    }
    to_root
        .iter()
        .zip(&m.skins[0].inverse_binds)
        .map(|(r, o)| *r * o.as_dmat4())
        .collect()
}

fn soldier_stays_within_tolerance_at_any_time() -> Outcome {
    let m = soldier()?;
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    let mesh = &m.meshes[0];
    for step in 0..=60 {
        let t = -0.1 + step as f64 * (1.45 / 60.0);
        frame
            .evaluate(&frame_rig, Some(0), t as f32, false)
            .unwrap();
        let refp = reference_palette(&m, t as f32 as f64);
        for (k, (a, b)) in frame.palettes[0].iter().zip(&refp).enumerate() {
            let (a, b) = (a.to_cols_array(), b.to_cols_array());
            for i in 0..16 {
                let tol = if (12..15).contains(&i) { 1e-3 } else { 1e-5 };
                let d = (a[i] as f64 - b[i]).abs();
                assert!(
                    d <= tol,
                    "t={t} bone {k} element {i}: {} vs {} (off by {d:e})",
                    a[i],
                    b[i]
                );
            }
        }
        // Positions through the f64 palette, every 7th vertex.
        for v in (0..mesh.vertex_count()).step_by(7) {
            let mut p = DVec3::ZERO;
            for i in 0..4 {
                let w = mesh.weights[v][i] as f64;
                p += refp[mesh.joints[v][i] as usize]
                    .transform_point3(mesh.positions[v].as_dvec3())
                    * w;
            }
            let d = (frame.skinned[0].positions[v].as_dvec3() - p)
                .abs()
                .max_element();
            assert!(d <= 5e-4, "t={t} vertex {v}: off by {d}");
        }
    }
    Ok(())
}

fn soldier_rest_pose_skins_to_the_bind_pose() -> Outcome {
    let m = soldier()?;
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, None, 0.0, false).unwrap();
    for p in &frame.palettes[0] {
        assert!(p.abs_diff_eq(Mat4::IDENTITY, 1e-4), "{p}");
    }
    let d = frame.skinned[0]
        .positions
        .iter()
        .zip(&m.meshes[0].positions)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0f32, f32::max);
    assert!(d < 1e-3, "rest pose moved a vertex by {d}");
    Ok(())
}

fn soldier_round_trips_through_m3d_bit_for_bit() -> Outcome {
    let m = soldier()?;
    let text = write_m3d(&m).unwrap();
    let back = read_m3d("soldier-written.m3d", text.as_bytes()).unwrap();
    assert_eq!(back, m);
    assert_eq!(write_m3d(&back).unwrap(), text, "second write differs");
    // Every float the reader kept came back with the same bits (PartialEq treats -0 == 0).
    let bits = |m: &sinew::Model| -> Vec<u32> {
        let mesh = &m.meshes[0];
        mesh.positions
            .iter()
            .flat_map(|v| v.to_array())
            .chain(mesh.tangents.iter().flat_map(|v| v.to_array()))
            .chain(mesh.weights.iter().flatten().copied())
            .map(f32::to_bits)
            .collect()
    };
    assert_eq!(bits(&back), bits(&m));
    Ok(())
}

fn soldier_skinned_bounds_match_the_notes() -> Outcome {
    let m = soldier()?;
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, Some(0), 0.0, false).unwrap();
    let SkinnedVertices { positions, .. } = &frame.skinned[0];
    let (lo, hi) = positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
    assert!(
        (lo.y + 0.6).abs() < 0.5 && (hi.y - 72.3).abs() < 0.5,
        "height {lo} {hi}"
    );
    assert!(lo.x > -15.0 && hi.x < 15.0, "x {lo} {hi}");
    Ok(())
}

fn book_port_and_runtime_paths_agree_with_the_reference_on_soldier() -> Outcome {
    let m = soldier()?;
    let anim = sinew::sample::Animation::new(&m.clips[0]);
    let mut cursor = anim.cursor();
    let fast = sinew::fast_skin::FastSkin::new(&m.meshes[0]);
    let mut out = fast.output();
    let mut file = vec![Vec3::ZERO; fast.len()];
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    let mut book = Vec::new();
    let n = m.vertex_count();
    let (mut bp, mut bn, mut bt) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![glam::Vec4::ZERO; n],
    );
    for step in 0..=40 {
        let t = -0.05 + step as f32 * 0.035;
        frame.evaluate(&frame_rig, Some(0), t, false).unwrap();
        let reference = reference::evaluate(&m, Some(0), t, false);
        book::final_transforms(
            &m.clips[0],
            &m.skeleton.parents,
            &m.skins[0].inverse_binds,
            t,
            &mut book,
        );
        anim.sample(&mut cursor, &m.skeleton.rest, t, &mut frame.locals)
            .unwrap();
        let mut model = vec![Mat4::IDENTITY; 58];
        sinew::pose::local_to_model(
            &m.skeleton.parents,
            &frame.locals,
            Mat4::IDENTITY,
            &mut model,
        )
        .unwrap();
        let mut fast_palette = vec![Mat4::IDENTITY; 58];
        sinew::pose::skinning_matrices(
            &model,
            &m.skins[0].joints,
            &m.skins[0].inverse_binds,
            &mut fast_palette,
        )
        .unwrap();
        for k in 0..58 {
            let (r, b, f) = (
                reference.palettes[0][k].to_cols_array(),
                book[k].to_cols_array(),
                fast_palette[k].to_cols_array(),
            );
            for i in 0..16 {
                let tol = if (12..15).contains(&i) { 1e-3 } else { 1e-5 };
                assert!(
                    (r[i] - b[i]).abs() <= tol && (r[i] - f[i]).abs() <= tol,
                    "t={t} bone {k} [{i}]: ref {} book {} fast {}",
                    r[i],
                    b[i],
                    f[i]
                );
            }
        }
        book::skin(&m.meshes[0], &book, &mut bp, &mut bn, &mut bt);
        fast.skin_full(
            &fast_palette,
            0,
            &mut out.positions,
            &mut out.normals,
            &mut out.tangents,
        )
        .unwrap();
        fast.scatter(&out.positions, &mut file);
        for v in 0..n {
            let r = reference.skinned[0].positions[v];
            let runtime = frame.skinned[0].positions[v];
            assert!(
                (r - bp[v]).abs().max_element() <= 5e-4
                    && (r - file[v]).abs().max_element() <= 5e-4
                    && (r - runtime).abs().max_element() <= 5e-4,
                "t={t} v{v}"
            );
        }
    }
    Ok(())
}
