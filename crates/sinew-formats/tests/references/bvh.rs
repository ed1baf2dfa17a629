//! BVH: a hand-written file with unusual channel orders against closed-form joint positions,
//! byte-order mark and CRLF, export → import round trips (the demo, the soldier, CesiumMan),
//! (the malformed corpus is `malformed_bvh.rs`).

use sinew_reference::harness;

use glam::{Mat4, Vec3};
use harness::Outcome;
use sinew::{Model, Rig};
use sinew_formats::{read_bvh, write_bvh};

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "unusual_channel_orders_match_closed_form_positions",
        unusual_channel_orders_match_closed_form_positions,
    ),
    (
        "export_then_import_gives_the_same_motion",
        export_then_import_gives_the_same_motion,
    ),
    (
        "the_cmu_unit_guessed_agrees_with_the_metres_release",
        the_cmu_unit_guessed_agrees_with_the_metres_release,
    ),
];

/// The shared data holds one CMU take twice: as released (no unit, about 24 units tall) and
/// scaled by its publisher to metres. The unit guessed for the first, times its lengths,
/// gives the second's (within 1 %); the metres file is taken as metres, the Character
/// Creator files (in centimetres, as their rig is) as centimetres.
fn the_cmu_unit_guessed_agrees_with_the_metres_release() -> Outcome {
    let raw = sinew_formats::read_bvh_file(&harness::shared_file("bvh/cmu_131_02.bvh")?).unwrap();
    let metres =
        sinew_formats::read_bvh_file(&harness::shared_file("bvh/cmu_131_02_metres.bvh")?).unwrap();
    let cc = sinew_formats::read_bvh_file(&harness::shared_file("bvh/cmu_cc_005_01.bvh")?).unwrap();
    let unit = raw.unit_meters.expect("a unit guessed for the CMU file");
    assert_eq!(metres.unit_meters, Some(1.0));
    assert_eq!(cc.unit_meters, Some(0.01));
    // A thigh's length (hip to knee) in metres, from each file's own offsets.
    let thigh = |m: &Model| {
        let knee = m.skeleton.find("LeftKnee").unwrap();
        m.skeleton.rest[knee].translation.length()
    };
    let (a, b) = (thigh(&raw) * unit, thigh(&metres));
    assert!(
        (a / b - 1.0).abs() < 0.01,
        "the CMU thigh is {a} m by the guessed unit, {b} m in the metres release"
    );
    Ok(())
}

/// Model-space position of every bone of `m` posed by clip 0 at `t`.
fn joints(m: &Model, t: f32) -> Vec<Vec3> {
    let rig = Rig::build(m).unwrap();
    let mut f = sinew::Character::posing_only(&rig);
    f.pose(&rig, (!m.clips.is_empty()).then_some(0), t).unwrap();
    f.to_root
        .iter()
        .map(|x: &Mat4| x.w_axis.truncate())
        .collect()
}

const UNUSUAL: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Zrotation Xposition Yrotation Yposition Xrotation Zposition
  JOINT Left Leg
  {
    OFFSET 0 1 0
    CHANNELS 6 Yposition Xrotation Xposition Zrotation Zposition Yrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 1 90 2 0 3   0 90 0.5 90 0 0
0 0 0 0 0 0    0 0 0 0 0 0
";

fn unusual_channel_orders_match_closed_form_positions() -> Outcome {
    for (what, text) in [
        ("plain", UNUSUAL.to_string()),
        (
            "BOM and CRLF",
            format!("\u{feff}{}", UNUSUAL.replace('\n', "\r\n")),
        ),
    ] {
        let m = read_bvh("unusual.bvh", &text).unwrap();
        assert_eq!(
            m.skeleton.names,
            ["Hips", "Left Leg", "Left Leg End"],
            "{what}"
        );
        assert_eq!(m.clips[0].duration(), 0.5);
        // Character 0, by hand: the root at (1, 2, 3) turned 90° about y; the leg at its offset
        // (0, 1, 0) plus its position channels (0.5, 0, 0), turned by the root; the end site
        // (1, 0, 0) turned by the leg's Rx(90)·Rz(90) (written X then Z), then the root's
        // Ry(90): Rz(90) x = y, Rx(90) y = z, Ry(90) z = x.
        let ry = |v: Vec3| Vec3::new(v.z, v.y, -v.x);
        let root = Vec3::new(1.0, 2.0, 3.0);
        let leg = root + ry(Vec3::new(0.5, 1.0, 0.0));
        let end = leg + ry(Vec3::Z);
        let got = joints(&m, 0.0);
        for (k, (g, e)) in got.iter().zip([root, leg, end]).enumerate() {
            assert!(
                (*g - e).length() < 1e-5,
                "{what} frame 0 joint {k}: {g} vs {e}"
            );
        }
        // Frame 1: the rest pose.
        let got = joints(&m, 0.5);
        for (k, (g, e)) in got
            .iter()
            .zip([Vec3::ZERO, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)])
            .enumerate()
        {
            assert!(
                (*g - e).length() < 1e-5,
                "{what} frame 1 joint {k}: {g} vs {e}"
            );
        }
        assert!(
            m.warnings.iter().any(|w| w.contains("BVH has no unit")),
            "{:?}",
            m.warnings
        );
    }
    Ok(())
}

fn size(m: &Model) -> f32 {
    let (mut lo, mut hi) = (Vec3::MAX, Vec3::MIN);
    for p in joints(m, m.clips[0].start_time()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    (hi - lo).max_element().max(1e-6)
}

fn export_then_import_gives_the_same_motion() -> Outcome {
    let mut models = vec![("demo".to_string(), sinew_offline::demo::build())];
    let mut skip = None;
    for rel in [
        "soldier/soldier.m3d",
        "gltf/CesiumMan/CesiumMan.glb",
        "gltf/Fox/Fox.glb",
    ] {
        match harness::shared_file(rel) {
            Ok(p) => models.push((
                rel.to_string(),
                if rel.ends_with(".m3d") {
                    sinew_formats::read_m3d_file(&p).unwrap()
                } else {
                    sinew_formats::read_gltf_file(&p).unwrap()
                },
            )),
            Err(s) => skip = Some(s),
        }
    }
    for (name, m) in &models {
        let text = write_bvh(m, 0, None, &mut Vec::new()).unwrap();
        let back = read_bvh(&format!("{name}.bvh"), &text).unwrap();
        assert_eq!(back.skeleton.len(), m.skeleton.len(), "{name}");
        let tol = 1e-5 * size(m);
        let (t0, t1) = m.clips[0].time_range();
        let key = |s: &str| s.split_whitespace().collect::<Vec<_>>().join("_");
        for k in 0..=8 {
            let t = t0 + (t1 - t0) * k as f32 / 8.0;
            let a = joints(m, t);
            let b = joints(&back, t - t0);
            for (i, n) in m.skeleton.names.iter().enumerate() {
                let j = back
                    .skeleton
                    .names
                    .iter()
                    .position(|x| key(x) == key(n))
                    .unwrap_or_else(|| panic!("{name}: bone '{n}' not in the BVH"));
                // The BVH's frames fall on the clip's keys (its shortest key interval), so
                // between them it interpolates the same poses.
                assert!(
                    (a[i] - b[j]).length() <= tol.max(1e-5),
                    "{name} t={t} bone '{n}': {} vs {}",
                    a[i],
                    b[j]
                );
            }
        }
    }
    skip.map_or(Ok(()), Err)
}
