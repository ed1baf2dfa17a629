//! Every conversion path on every model draws the same picture: M3D ⇄ glTF, glTF → glTF,
//! and through `.snw`, on the demo and each model of `../shared/data`. Each converted file
//! is rendered by `sinew render` as the source is (transparent background, no ground, the
//! same time and camera rule), and must match it:
//! - silhouettes (alpha ≥ 128): IoU ≥ 0.97;
//! - colours over the shared silhouette: the same within 2 of 255, or closer to the source's
//!   front than the source seen from behind is (the character faces the same way, and keeps
//!   its textures) and within 16.
//!
//! The models are the demo, the soldier and every glTF file of `../shared/data`. What M3D
//! cannot hold is said by each conversion and left out of the comparison, by name: a clip's
//! morph weights (AnimatedMorphCube), the rest pose of a model without clips whose rest is
//! not its bind pose (some AssetGenerator skins), and, for untextured meshes without
//! normals, the shading (glTF draws flat normals, and both sides of a double-sided material,
//! for which M3D has no flag; M3D stores smooth normals): their silhouettes are still
//! compared.
//!
//! The copyright (`asset.copyright`) survives every path, and textures come along: embedded
//! images are written beside an M3D and embedded again on the way back to glTF.
//!
//! BVH holds a motion without a mesh: its path is the first clip written as BVH, then put
//! back onto the model by `sinew retarget` with a map of the bones' own names; the picture
//! must match the source's in the same way (at the same time since the clip's start). A
//! clip that animates scale, which BVH cannot hold (BrainStem's), is left out of that path.

use sinew_reference::harness;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::{Outcome, Skip};

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[(
    "every_conversion_path_draws_the_same_picture",
    every_conversion_path_draws_the_same_picture,
)];

fn sinew(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8(out.stderr).unwrap())
}

/// Renders `model` at `time` to `out` (128×128, transparent, no ground); `yaw` in degrees.
fn render(
    dir: &Path,
    model: &str,
    time: f32,
    yaw: f32,
    out: &str,
) -> Result<image::RgbaImage, Skip> {
    let (t, y) = (time.to_string(), yaw.to_string());
    let (ok, err) = sinew(
        dir,
        &[
            "render",
            model,
            "--time",
            &t,
            "--yaw",
            &y,
            "--size",
            "128x128",
            "--background",
            "transparent",
            "--no-ground",
            "--fit",
            "clip",
            "--out",
            out,
            "--force",
        ],
    );
    if !ok && err.contains("no GPU adapter") {
        return Err(Skip(err));
    }
    assert!(ok, "render {model}: {err}");
    Ok(image::open(dir.join(out)).unwrap().to_rgba8())
}

/// Silhouette IoU and the mean colour difference (0..255, RGB) over the pixels both cover.
fn compare(a: &image::RgbaImage, b: &image::RgbaImage) -> (f64, f64) {
    let (mut inter, mut union, mut diff) = (0usize, 0usize, 0.0f64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (x, y) = (p.0[3] >= 128, q.0[3] >= 128);
        union += (x || y) as usize;
        if x && y {
            inter += 1;
            diff += (0..3).map(|c| p.0[c].abs_diff(q.0[c]) as f64).sum::<f64>() / 3.0;
        }
    }
    (
        inter as f64 / union.max(1) as f64,
        diff / inter.max(1) as f64,
    )
}

/// Colours match: within 2 of 255, or closer than the source seen from behind (by half) and
/// within 16.
fn colour_ok(colour: f64, behind: f64) -> bool {
    colour <= 2.0 || (colour < 0.5 * behind && colour < 16.0)
}

fn copyright(p: &Path) -> Option<String> {
    sinew_formats::load(p).unwrap().asset.copyright
}

/// The names of bones, meshes and materials survive a path: every bone of `out` has a
/// source bone's name (M3D drops the bones no vertex depends on), and the meshes (by their
/// glTF mesh name: the name less a primitive's `#k`) and materials are named as the
/// source's, as sets (M3D gives each subset its own material).
fn names_kept(label: &str, src: &sinew::Model, out: &sinew::Model, notes: &str) {
    use std::collections::BTreeSet;
    let base = |n: &str| match n.rsplit_once('#') {
        Some((b, k)) if !k.is_empty() && k.bytes().all(|c| c.is_ascii_digit()) => b.to_string(),
        _ => n.to_string(),
    };
    // glTF places a mesh in model space on a node of its own, named after it; a skin whose
    // joints hang from several roots gets a common root named `root`.
    let mut known: BTreeSet<String> = src.skeleton.names.iter().cloned().collect();
    known.extend(src.meshes.iter().map(|m| m.name.clone()));
    known.extend(src.meshes.iter().map(|m| base(&m.name)));
    known.insert("root".into());
    let strange: Vec<&String> = out
        .skeleton
        .names
        .iter()
        .filter(|n| !known.contains(n.as_str()))
        .collect();

    assert!(strange.is_empty(), "{label}: bones renamed: {strange:?}");
    let meshes = |m: &sinew::Model| -> BTreeSet<String> {
        m.meshes
            .iter()
            .filter(|x| x.triangle_count() > 0)
            .map(|x| base(&x.name))
            .collect()
    };
    if !notes.contains("meshes dropped") {
        assert_eq!(meshes(out), meshes(src), "{label}: mesh names");
    }
    let used: BTreeSet<usize> = src
        .meshes
        .iter()
        .flat_map(|m| {
            m.draw_subsets()
                .iter()
                .map(|s| s.material)
                .collect::<Vec<_>>()
        })
        .collect();
    let src_materials: BTreeSet<&str> = used
        .iter()
        .filter_map(|i| src.materials.get(*i))
        .map(|m| m.name.as_str())
        .collect();
    let out_materials: BTreeSet<&str> = out.materials.iter().map(|m| m.name.as_str()).collect();
    assert!(
        out_materials.is_subset(&src_materials) || src_materials.is_empty(),
        "{label}: material names {out_materials:?}, the source's {src_materials:?}"
    );
}

fn every_conversion_path_draws_the_same_picture() -> Outcome {
    let d = std::env::temp_dir().join(format!("sinew-conversions-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let mut sources: Vec<(String, PathBuf)> = vec![("demo".into(), PathBuf::from("demo"))];
    let mut missing = Vec::new();
    // The soldier and every glTF model of ../shared/data.
    let mut rels = vec!["soldier/soldier.m3d".to_string()];
    if let Ok(gltf) = harness::shared_file("gltf") {
        let mut found: Vec<String> = std::fs::read_dir(&gltf)
            .unwrap()
            .filter_map(Result::ok)
            .flat_map(|dir| {
                std::fs::read_dir(dir.path())
                    .into_iter()
                    .flatten()
                    .filter_map(Result::ok)
            })
            .map(|f| f.path())
            .filter(|f| f.extension().is_some_and(|e| e == "glb" || e == "gltf"))
            .map(|f| format!("gltf/{}", f.strip_prefix(&gltf).unwrap().display()))
            .collect();
        found.sort();
        rels.extend(found);
    }
    for rel in &rels {
        match harness::shared_file(rel) {
            Ok(p) => sources.push((rel.to_string(), p)),
            Err(Skip(why)) => missing.push(why),
        }
    }
    let mut report = Vec::new();
    let mut failures: Vec<String> = Vec::new();
    for (k, (name, src)) in sources.iter().enumerate() {
        let src_s = src.to_str().unwrap();
        let is_m3d = src_s.ends_with(".m3d");
        // A third into the first clip (the demo's: its walk).
        let model = if src_s == "demo" {
            sinew_offline::demo::build()
        } else {
            sinew_formats::load(src).unwrap()
        };
        let (t0, t1) = model.clips.first().map_or((0.0, 0.0), |c| c.time_range());
        let time = t0 + (t1 - t0) / 3.0;
        let want_copyright = model.asset.copyright.clone();
        let textured = model.materials.iter().any(|m| m.diffuse_map.is_some());
        let base = render(&d, src_s, time, 20.0, &format!("{k}_src.png"))?;
        let back = render(&d, src_s, time, 200.0, &format!("{k}_back.png"))?;
        let (_, behind) = compare(&base, &back);
        let own = if is_m3d { "m3d" } else { "glb" };
        let other = if is_m3d { "glb" } else { "m3d" };
        // Each path: the files written in turn from the source.
        let paths: Vec<Vec<&str>> = vec![
            vec![own],
            vec![other],
            vec![other, own],
            vec!["snw"],
            vec!["snw", other],
        ];
        // What M3D cannot hold, by what the model is (each conversion says so in its notes).
        let no_normals = model.meshes.iter().any(|m| m.normals.is_empty());
        // The drawn clip moves morph weights (by more than 0.05 over the clip).
        let morphs = model.clips.first().is_some_and(|c| {
            c.morph.iter().any(|ch| {
                (0..ch.targets).any(|t| {
                    let w: Vec<f32> = ch
                        .values
                        .iter()
                        .skip(t)
                        .step_by(ch.targets.max(1))
                        .copied()
                        .collect();
                    let (lo, hi) = w
                        .iter()
                        .fold((f32::MAX, f32::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
                    hi - lo > 0.05
                })
            })
        });
        for path in paths {
            let mut from = src_s.to_string();
            let mut label = name.clone();
            let mut notes = String::new();
            for (step, ext) in path.iter().enumerate() {
                let to = format!("{k}_{}_{step}.{ext}", path.join("_"));
                let (ok, err) = sinew(&d, &["convert", &from, &to, "--force"]);
                assert!(ok, "{label} -> {to}: {err}");
                label = format!("{label} -> .{ext}");
                from = d.join(&to).to_str().unwrap().to_string();
                notes.push_str(&err);
            }
            let through_m3d = path.contains(&"m3d") && !is_m3d;
            // A model without clips is drawn in its rest pose; M3D keeps only the bind pose.
            let bind_only =
                model.clips.is_empty() && notes.contains("rest pose differs from the bind pose");
            if through_m3d && (bind_only || morphs) {
                let why = if morphs {
                    "its clip animates morph weights, and M3D holds no morph targets (the default weights are baked in)"
                } else {
                    "it has no clip and its rest pose is not its bind pose, the only pose M3D keeps"
                };
                report.push(format!("{label}: not compared: {why}"));
                continue;
            }
            let out = render(
                &d,
                &from,
                time,
                20.0,
                &format!("{k}_{}.png", path.join("_")),
            )?;
            let (iou, colour) = compare(&base, &out);
            report.push(format!(
                "{label}: IoU {iou:.4}, colour {colour:.1} (from behind {behind:.1})"
            ));
            if iou < 0.97 {
                failures.push(format!("{label}: silhouette IoU {iou:.4}"));
            }
            // Without normals in the source, glTF draws flat ones (and lights both sides of a
            // double-sided material) and M3D stores smooth ones: only the silhouette is
            // compared on those paths.
            let shading_differs = through_m3d && no_normals && !textured;
            if !shading_differs && !colour_ok(colour, behind) {
                failures.push(format!(
                    "{label}: colours differ by {colour:.1} (the source from behind: {behind:.1})"
                ));
            }
            assert_eq!(
                copyright(Path::new(&from)),
                want_copyright,
                "{label}: the copyright"
            );
            let converted = sinew_formats::load(&from).unwrap();
            names_kept(&label, &model, &converted, &notes);

            if textured {
                let m = sinew_formats::load(&from).unwrap();
                let named = m.materials.iter().filter_map(|x| x.diffuse_map.as_ref());
                let found = named
                    .clone()
                    .filter(|n| {
                        m.images.iter().any(|i| &&i.name == n)
                            || Path::new(&from).with_file_name(n).is_file()
                    })
                    .count();
                // The soldier's DDS files are not in ../shared/data; everything else comes along.
                if !name.contains("soldier") {
                    assert!(
                        found > 0 && found == named.count(),
                        "{label}: textures lost"
                    );
                }
            }
        }
        // Through BVH: the motion out and back onto the model (a model without a clip has
        // none to write).
        if model.clips.is_empty() {
            continue;
        }
        if morphs {
            report.push(format!(
                "{name} -> .bvh: not compared: its clip animates morph weights, which BVH does not hold"
            ));
            continue;
        }
        let bvh = format!("{k}_motion.bvh");
        let (ok, err) = sinew(&d, &["convert", src_s, &bvh, "--force"]);
        assert!(ok, "{name} -> .bvh: {err}");
        // BVH has no scale: a clip that animates scale (BrainStem's) cannot come back whole,
        // and the converter says so.
        if err.contains("scale keys other than 1 not written") {
            report.push(format!(
                "{name} -> .bvh: skipped, its clip animates scale ({err:?})"
            ));
            continue;
        }
        let names: serde_json::Map<String, serde_json::Value> = model
            .skeleton
            .names
            .iter()
            .filter(|n| !n.is_empty())
            .map(|n| (n.clone(), serde_json::Value::String(n.clone())))
            .collect();
        let map = d.join(format!("{k}_map.json"));
        std::fs::write(&map, serde_json::to_string(&names).unwrap()).unwrap();
        let back = format!("{k}_from_bvh.{own}");
        let (ok, err) = sinew(
            &d,
            &[
                "retarget",
                &bvh,
                src_s,
                &back,
                "--map",
                map.to_str().unwrap(),
                "--force",
            ],
        );
        assert!(ok, "{name} -> .bvh -> retarget: {err}");
        let out = render(&d, &back, time - t0, 20.0, &format!("{k}_bvh.png"))?;
        let (iou, colour) = compare(&base, &out);
        let label = format!("{name} -> .bvh -> retarget onto itself");
        report.push(format!(
            "{label}: IoU {iou:.4}, colour {colour:.1} (from behind {behind:.1})"
        ));
        if iou < 0.97 || !colour_ok(colour, behind) {
            failures.push(format!("{label}: IoU {iou:.4}, colour {colour:.1}"));
        }
    }
    println!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&d);
    if missing.is_empty() {
        Ok(())
    } else {
        Err(Skip(format!(
            "the demo was checked; {}",
            missing.join("; ")
        )))
    }
}
