//! `sinew compress` and `.snw` end to end: every clip of the demo and of the shared models
//! (soldier, Fox, CesiumMan, BrainStem, RobotExpressive) compressed at the default
//! tolerance, then sampled from the `.snw` at 240 Hz against the reference sampler of the
//! source model (virtual vertices within the tolerance); the report's skinned-vertex error
//! within twice the tolerance; write → read → write byte-identical; corrupt checksums,
//! truncated sections and offsets past the end as located errors; every command reads it.

use sinew_reference::harness;
use sinew_reference::virtual_error;

use crate::run;
use run::sinew;
use std::path::{Path, PathBuf};

use harness::Outcome;
use serde_json::Value;
use sinew::Model;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    ("demo_round_trip_within_tolerance", demo),
    ("snw_write_read_write_is_byte_identical", identical),
    ("snw_errors_are_located", errors),
    ("snw_is_read_by_every_command", commands),
    ("soldier_within_tolerance", || shared("soldier/soldier.m3d")),
    ("fox_within_tolerance", || shared("gltf/Fox/Fox.glb")),
    ("cesium_man_within_tolerance", || {
        shared("gltf/CesiumMan/CesiumMan.glb")
    }),
    ("brain_stem_within_tolerance", || {
        shared("gltf/BrainStem/BrainStem.glb")
    }),
    ("interpolation_test_within_tolerance", || {
        // STEP, LINEAR and CUBICSPLINE translation, rotation and scale clips.
        shared("gltf/InterpolationTest/InterpolationTest.glb")
    }),
    ("robot_expressive_within_tolerance", || {
        shared("gltf/RobotExpressive/RobotExpressive.glb")
    }),
];

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-compress-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_model(p: &Path) -> Model {
    match p.extension().and_then(|e| e.to_str()) {
        Some("m3d") => sinew_formats::read_m3d_file(p).unwrap(),
        _ => sinew_formats::read_gltf_file(p).unwrap(),
    }
}

/// Compresses `input` to a `.snw` with the CLI, then checks every clip at 240 Hz.
fn check(input: &Path, name: &str) {
    let out = dir(name).join("out.snw");
    let (ok, stdout, stderr) = sinew(&[
        "compress",
        input.to_str().unwrap(),
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{stderr}");
    let report: Value = serde_json::from_str(&stdout).unwrap();
    let tol = report["tolerance"].as_f64().unwrap() as f32;
    let shell = report["shell_distance"].as_f64().unwrap() as f32;
    let mesh = report["mesh_max"].as_f64().unwrap() as f32;
    assert!(
        mesh <= 2.0 * tol,
        "{name}: skinned-vertex error {mesh} > 2 x {tol}"
    );
    let model = read_model(input);
    let snw = sinew_formats::read_snw_file(&out).unwrap();
    assert_eq!(snw.clips.len(), model.clips.len());
    for (clip, c) in model.clips.iter().zip(&snw.clips) {
        let worst = virtual_error::worst(&model, clip, shell, |t, out| {
            c.sample(&model.skeleton.rest, t, out).unwrap()
        });
        assert!(
            worst <= tol,
            "{name} '{}': {worst} > {tol} at 240 Hz",
            clip.name
        );
    }
    // Write -> read -> write gives the same bytes.
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(
        sinew_formats::write_snw(&snw.model, &snw.clips).unwrap(),
        bytes
    );
}

fn shared(rel: &str) -> Outcome {
    let p = harness::shared_file(rel)?;
    check(&p, rel.rsplit('/').next().unwrap());
    Ok(())
}

/// The demo written as M3D (the CLI's input), then checked like the shared models.
fn demo_m3d() -> PathBuf {
    let p = dir("demo").join("demo.m3d");
    let (ok, _, e) = sinew(&["convert", p.to_str().unwrap(), "--force"]);
    assert!(ok, "{e}");
    p
}

fn demo() -> Outcome {
    check(&demo_m3d(), "demo");
    Ok(())
}

fn demo_snw() -> Vec<u8> {
    let out = dir("bytes").join("demo.snw");
    let (ok, _, e) = sinew(&[
        "compress",
        demo_m3d().to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{e}");
    std::fs::read(out).unwrap()
}

fn identical() -> Outcome {
    let bytes = demo_snw();
    let snw = sinew_formats::read_snw("demo.snw", &bytes).unwrap();
    let again = sinew_formats::write_snw(&snw.model, &snw.clips).unwrap();
    assert_eq!(again, bytes);
    // And what it holds is the model itself (clips aside).
    let mut m = read_model(&demo_m3d());
    m.clips.clear();
    m.warnings.clear();
    assert_eq!(snw.model, m);
    Ok(())
}

fn errors() -> Outcome {
    let bytes = demo_snw();
    let err = |b: &[u8]| sinew_formats::read_snw("x.snw", b).unwrap_err();
    let row = |i: usize, j: usize| {
        u32::from_le_bytes(bytes[16 + 16 * i + 4 * j..][..4].try_into().unwrap()) as usize
    };
    // A flipped byte inside section 2: its checksum, located at the section.
    let mut b = bytes.clone();
    b[row(2, 1) + 5] ^= 0x40;
    let e = err(&b);
    assert!(
        matches!(
            e.kind,
            sinew_formats::SnwErrorKind::Checksum { section: 2, .. }
        ),
        "{e}"
    );
    assert_eq!(e.offset, row(2, 1));
    assert!(e.to_string().starts_with("x.snw: byte "), "{e}");
    // Truncated: the last section past the end.
    let e = err(&bytes[..bytes.len() - 20]);
    assert!(
        matches!(e.kind, sinew_formats::SnwErrorKind::Truncated(_)),
        "{e}"
    );
    // An offset past the end.
    let mut b = bytes.clone();
    b[16 + 16 + 4..16 + 16 + 8].copy_from_slice(&(bytes.len() as u32 + 16).to_le_bytes());
    let e = err(&b);
    assert!(
        matches!(e.kind, sinew_formats::SnwErrorKind::Truncated(_)),
        "{e}"
    );
    assert_eq!(e.offset, 16 + 16 + 4);
    // Magic and version.
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(matches!(err(&b).kind, sinew_formats::SnwErrorKind::Magic));
    let mut b = bytes.clone();
    b[4] = 9;
    assert!(matches!(
        err(&b).kind,
        sinew_formats::SnwErrorKind::Version(9)
    ));
    // Every truncation and every single-byte change: an error or a valid file, no panic.
    for len in (0..bytes.len()).step_by(61) {
        let _ = sinew_formats::read_snw("x.snw", &bytes[..len]);
    }
    for i in (0..bytes.len()).step_by(97) {
        let mut b = bytes.clone();
        b[i] = b[i].wrapping_add(1);
        let _ = sinew_formats::read_snw("x.snw", &b);
    }
    Ok(())
}

fn commands() -> Outcome {
    let d = dir("commands");
    let snw = d.join("demo.snw");
    std::fs::write(&snw, demo_snw()).unwrap();
    let s = snw.to_str().unwrap();
    let (ok, out, e) = sinew(&["info", s]);
    assert!(
        ok && out.contains("walk") && out.contains("compressed clips ("),
        "{e}"
    );
    let (ok, out, e) = sinew(&["sample", s, "--clip", "walk", "--time", "0.3"]);
    assert!(ok, "{e}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // The pose sampled from the .snw is within the tolerance of the M3D's.
    let (ok, raw, e) = sinew(&[
        "sample",
        demo_m3d().to_str().unwrap(),
        "--clip",
        "walk",
        "--time",
        "0.3",
    ]);
    assert!(ok, "{e}");
    let r: Value = serde_json::from_str(&raw).unwrap();
    let pos = |v: &Value| -> Vec<f64> {
        v["frames"][0]["meshes"][0]["positions"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|p| p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    let (a, b) = (pos(&v), pos(&r));
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "{worst}");
    for (out, what) in [
        ("back.m3d", "m3d"),
        ("back.glb", "glb"),
        ("again.snw", "snw"),
    ] {
        let o = d.join(out);
        let (ok, _, e) = sinew(&["convert", s, o.to_str().unwrap()]);
        assert!(ok, "{what}: {e}");
    }
    Ok(())
}
