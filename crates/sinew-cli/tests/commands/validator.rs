//! Every GLB sinew writes validates with the Khronos glTF Validator (0 errors): the demo, the
//! soldier, and each glTF asset of `../shared/data/gltf` re-exported, all through `sinew
//! convert`. The validator is the npm package in `scripts/gltf-validator` (`npm ci` there;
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

/// Validates the files; fails naming each file with errors and its first messages.
fn validate(script: &Path, files: &[PathBuf]) {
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
    let reports: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(reports.len(), files.len(), "{text}");
    let bad: Vec<String> = reports
        .iter()
        .filter(|r| r["errors"].as_u64() != Some(0))
        .map(|r| format!("{}: {} errors {}", r["file"], r["errors"], r["messages"]))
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
    assert!(inputs.len() >= 27, "only {} inputs", inputs.len());
    let mut outs = Vec::new();
    for (i, input) in inputs.iter().enumerate() {
        let out = d.join(format!(
            "{i}-{}.glb",
            input.file_stem().unwrap().to_string_lossy()
        ));
        convert(Some(input), &out);
        outs.push(out);
    }
    validate(&script, &outs);
    Ok(())
}
