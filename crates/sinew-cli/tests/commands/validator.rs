//! Every GLB sinew writes validates with the Khronos glTF Validator (0 errors): the demo, the
//! soldier, each glTF asset of `../shared/data/gltf` and each FBX file of `../shared/data/fbx`
//! converted, all through `sinew convert`, each straight to GLB and through M3D; the GLBs
//! have no warning their glTF source did not have (other sources: none the straight GLB did
//! not have); motion capture retargeted onto each character validates too. The validator is
//! the npm package in `scripts/gltf-validator` (`npm ci` there;
//! `.ci/run` does it).

use sinew_reference::harness;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::{Outcome, Skip};

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    ("demo_glb_validates", demo_glb_validates),
    (
        "soldier_every_gltf_asset_and_every_fbx_exported_validate",
        soldier_every_gltf_asset_and_every_fbx_exported_validate,
    ),
    (
        "retargeted_motion_capture_validates",
        retargeted_motion_capture_validates,
    ),
];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `node` with the validator installed, or why not.
fn validator() -> Result<PathBuf, Skip> {
    let script = repo().join("scripts/gltf-validator/validate.mjs");
    let installed = repo().join("scripts/gltf-validator/node_modules/gltf-validator");
    if !installed.exists() {
        return Err(Skip(format!(
            "the glTF Validator is not installed ({}; run `npm ci` in scripts/gltf-validator)",
            installed.display()
        )));
    }
    match Command::new("node").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(script),
        _ => Err(Skip("node is not installed".into())),
    }
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-validator-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `input` (None: the demo) to `out` with `sinew convert`.
fn convert(input: Option<&Path>, out: &Path) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sinew"));
    c.arg("convert");
    if let Some(i) = input {
        c.arg(i);
    }
    let o = c.arg(out).output().unwrap();
    assert!(
        o.status.success(),
        "convert {input:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The validator's report of each file: its errors (first messages) and warning codes.
struct Report {
    errors: u64,
    messages: String,
    warnings: std::collections::BTreeSet<String>,
}

/// Validates the files, one report each.
fn reports(script: &Path, files: &[PathBuf]) -> Vec<Report> {
    let o = Command::new("node")
        .arg(script)
        .args(files)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "validator: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    let reports: Vec<Report> = text
        .lines()
        .map(|l| {
            let r: serde_json::Value = serde_json::from_str(l).unwrap();
            Report {
                errors: r["errors"].as_u64().unwrap(),
                messages: r["messages"].to_string(),
                warnings: r["warning_codes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_str().unwrap().to_string())
                    .collect(),
            }
        })
        .collect();
    assert_eq!(reports.len(), files.len(), "{text}");
    reports
}

/// Validates the files; fails naming each file with errors and its first messages.
fn validate(script: &Path, files: &[PathBuf]) {
    let bad: Vec<String> = files
        .iter()
        .zip(reports(script, files))
        .filter(|(_, r)| r.errors != 0)
        .map(|(f, r)| format!("{}: {} errors {}", f.display(), r.errors, r.messages))
        .collect();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

fn demo_glb_validates() -> Outcome {
    let script = validator()?;
    let d = temp("demo");
    let out = d.join("demo.glb");
    convert(None, &out);
    validate(&script, &[out]);
    Ok(())
}

fn soldier_every_gltf_asset_and_every_fbx_exported_validate() -> Outcome {
    let script = validator()?;
    let soldier = harness::shared_file("soldier/soldier.m3d")?;
    let gltf = harness::shared_file("gltf")?;
    let d = temp("assets");
    let mut inputs = vec![soldier];
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&gltf)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for dir in dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "glb" || e == "gltf"))
            .collect();
        files.sort();
        inputs.extend(files);
    }
    // Every FBX too (FBX -> GLB).
    let fbx = harness::shared_file("fbx")?;
    let mut fbx_files: Vec<PathBuf> = std::fs::read_dir(&fbx)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fbx"))
        .collect();
    fbx_files.sort();
    assert!(fbx_files.len() >= 7, "only {} FBX files", fbx_files.len());
    inputs.extend(fbx_files);
    // And the hand-made FBX with in-between shapes and vertex colours.
    inputs.push(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../sinew-formats/tests/data/in_between.fbx"),
    );
    assert!(inputs.len() >= 27, "only {} inputs", inputs.len());
    // Each input straight to GLB, and through M3D (what has a mesh).
    let mut outs = Vec::new();
    let mut sources = Vec::new();
    for (i, input) in inputs.iter().enumerate() {
        let stem = input.file_stem().unwrap().to_string_lossy().into_owned();
        let out = d.join(format!("{i}-{stem}.glb"));
        convert(Some(input), &out);
        outs.push((input.clone(), out));
        let m3d = d.join(format!("{i}-{stem}.m3d"));
        convert(Some(input), &m3d);
        let back = d.join(format!("{i}-{stem}-m3d.glb"));
        convert(Some(&m3d), &back);
        outs.push((input.clone(), back));
        let ext = input.extension().unwrap().to_string_lossy();
        if ext == "glb" || ext == "gltf" {
            sources.push(input.clone());
        }
    }
    let files: Vec<PathBuf> = outs.iter().map(|o| o.1.clone()).collect();
    validate(&script, &files);
    // No warning a glTF source did not have; other sources: none the direct GLB did not have.
    let source_warnings: std::collections::HashMap<PathBuf, _> = sources
        .iter()
        .cloned()
        .zip(reports(&script, &sources).into_iter().map(|r| r.warnings))
        .collect();
    let written = reports(&script, &files);
    let mut direct = std::collections::BTreeSet::new();
    let mut new_warnings = Vec::new();
    for ((input, out), r) in outs.iter().zip(written) {
        let allowed = match source_warnings.get(input) {
            Some(w) => w.clone(),
            None if out.to_string_lossy().ends_with("-m3d.glb") => direct.clone(),
            None => {
                direct = r.warnings.clone();
                continue;
            }
        };
        let extra: Vec<&String> = r.warnings.difference(&allowed).collect();
        if !extra.is_empty() {
            new_warnings.push(format!(
                "{}: {extra:?} (the source: {allowed:?})",
                out.display()
            ));
        }
    }
    assert!(new_warnings.is_empty(), "{}", new_warnings.join("\n"));
    Ok(())
}

fn retargeted_motion_capture_validates() -> Outcome {
    let script = validator()?;
    let d = temp("retargeted");
    let mut files = Vec::new();
    for source in ["bvh/cmu_131_02.bvh", "bvh/cmu_cc_005_01.bvh"] {
        let source = harness::shared_file(source)?;
        for (k, target) in [
            "gltf/CesiumMan/CesiumMan.glb",
            "gltf/RobotExpressive/RobotExpressive.glb",
            "fbx/maya_kenney_character_7700_binary.fbx",
            "soldier/soldier.m3d",
            "demo",
        ]
        .iter()
        .enumerate()
        {
            let target = if *target == "demo" {
                PathBuf::from("demo")
            } else {
                harness::shared_file(target)?
            };
            let stem = source.file_stem().unwrap().to_string_lossy().into_owned();
            let out = d.join(format!("{stem}-{k}.glb"));
            let o = Command::new(env!("CARGO_BIN_EXE_sinew"))
                .arg("retarget")
                .args([&source, &target, &out])
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "retarget {} onto {}: {}",
                source.display(),
                target.display(),
                String::from_utf8_lossy(&o.stderr)
            );
            files.push(out);
        }
    }
    validate(&script, &files);
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}
