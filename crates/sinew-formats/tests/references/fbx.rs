//! FBX import against the tools that made the files: for every FBX in `shared/data/fbx`,
//! each frame that has an OBJ exported by the same tool (3ds Max, Maya, Blender) is sampled,
//! skinned and placed in world space, and its vertices must match the OBJ's within the
//! file's tolerance (compared as point sets both ways: sinew keeps a vertex per polygon
//! corner, the OBJ one per control point). The same positions come back through GLB.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3, Vec4Swizzles};
use sinew::{Character, Model, Rig};
use sinew_formats::{FbxOptions, read_fbx_with, read_gltf, write_glb};
use sinew_reference::harness;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "every_fbx_matches_the_objs_its_tool_exported",
        every_fbx_matches_the_objs_its_tool_exported,
    ),
    (
        "fbx_through_glb_keeps_the_skinned_positions",
        fbx_through_glb_keeps_the_skinned_positions,
    ),
    ("fbx_axes_are_turned_to_y_up", fbx_axes_are_turned_to_y_up),
];

/// One OBJ reference: its frame (none: the scene as saved), hints and positions.
struct Obj {
    path: PathBuf,
    frame: Option<u32>,
    tolerance: f32,
    /// `position_scale`: distances are compared after both sides are scaled by it.
    scale: f32,
    /// `transform_skin`: Maya wrote the skinned mesh moved by its node's transform since
    /// the bind (see [`maya_skin_transform`]).
    transform_skin: bool,
    positions: Vec<Vec3>,
}

/// Reads an OBJ's `v` lines and the `# ufbx:` hints at its top.
fn read_obj(path: &Path, frame: Option<u32>) -> Obj {
    let text = std::fs::read_to_string(path).unwrap();
    let mut obj = Obj {
        path: path.to_path_buf(),
        frame,
        tolerance: 0.001,
        scale: 1.0,
        transform_skin: false,
        positions: Vec::new(),
    };
    for line in text.lines() {
        if let Some(t) = line.strip_prefix("# ufbx:tolerance=") {
            obj.tolerance = t.trim().parse().unwrap();
        } else if let Some(s) = line.strip_prefix("# ufbx:position_scale=") {
            obj.scale = s.trim().parse().unwrap();
        } else if line.trim() == "# ufbx:transform_skin" {
            obj.transform_skin = true;
        } else if let Some(v) = line.strip_prefix("v ") {
            let n: Vec<f32> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
            obj.positions.push(Vec3::new(n[0], n[1], n[2]));
        }
    }
    obj
}

/// The frame rate of each FBX, from the table in the data's README (`time = N / fps`).
fn frame_rates(readme: &str) -> Vec<(String, f32)> {
    let mut out = Vec::new();
    for row in readme.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let fps: Option<f32> = cells.get(4).and_then(|c| c.parse().ok());
        for name in cells[1].split('`').filter(|n| n.ends_with(".fbx")) {
            out.push((name.to_string(), fps.unwrap_or(0.0)));
        }
    }
    out
}

/// The OBJs of `fbx`: `NAME_N.obj` for frame N, `NAME.obj` for the scene as saved, where NAME
/// is the FBX's name without its version suffix (`_7700_binary`).
fn objs_of(dir: &Path, fbx: &str) -> Vec<Obj> {
    let stem = fbx.trim_end_matches(".fbx");
    let base: Vec<&str> = stem.split('_').collect();
    // Drop the trailing version and encoding (`7700`, `binary` / `ascii`).
    let name = base[..base.len().saturating_sub(2)].join("_");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let file = entry.unwrap().file_name().to_string_lossy().to_string();
        let Some(rest) = file.strip_suffix(".obj") else {
            continue;
        };
        if rest == name {
            out.push(read_obj(&dir.join(&file), None));
        } else if let Some(n) = rest.strip_prefix(&format!("{name}_"))
            && let Ok(frame) = n.parse()
        {
            out.push(read_obj(&dir.join(&file), Some(frame)));
        }
    }
    out.sort_by_key(|o| o.frame);
    out
}

/// Each mesh's name and skinned vertices at clip time `t` (the first clip; the rest pose
/// without one, or for `None`), in world (model) space; skinned meshes then moved by
/// `skin_fix`.
fn mesh_positions(model: &Model, t: Option<f32>, skin_fix: Mat4) -> Vec<(String, Vec<Vec3>)> {
    let rig = Rig::build(model).unwrap();
    let mut c = Character::new(&rig);
    let clip = t.and((!model.clips.is_empty()).then_some(0));
    c.pose(&rig, clip, t.unwrap_or(0.0)).unwrap();
    c.skin(&rig, false).unwrap();
    let mut out = Vec::new();
    for (mesh, skinned) in model.meshes.iter().zip(&c.skinned) {
        let mut to_world = mesh.node.map_or(Mat4::IDENTITY, |n| c.to_root[n]);
        if mesh.skin.is_some() {
            to_world = skin_fix * to_world;
        }
        let points = (skinned.positions.iter())
            .map(|p| (to_world * p.extend(1.0)).xyz())
            .collect();
        out.push((mesh.name.clone(), points));
    }
    out
}

/// Every mesh's vertices of [`mesh_positions`], together.
fn world_positions(model: &Model, t: Option<f32>, skin_fix: Mat4) -> Vec<Vec3> {
    (mesh_positions(model, t, skin_fix).into_iter())
        .flat_map(|(_, p)| p)
        .collect()
}

/// The meshes the importer says a geometry cache deforms (the caches are external files
/// the shared data does not hold; the tool's OBJ has them applied).
fn cached_meshes(model: &Model) -> Vec<String> {
    (model.warnings.iter())
        .filter(|w| w.contains("geometry caches"))
        .filter_map(|w| w.split('\'').nth(1).map(str::to_string))
        .collect()
}

/// Maya's OBJ export draws a skinned mesh whose node moved after it was bound moved by that
/// much again (the FBX's skinning, as every engine and the FBX SDK apply it, does not): the
/// mesh's geometry-to-world at `t` times the inverse of its geometry-to-world at the bind
/// (the skin cluster's bind pose times its geometry-to-bone), evaluated by ufbx itself.
fn maya_skin_transform(bytes: &[u8], t: f64) -> Mat4 {
    let scene = ufbx::load_memory(bytes, ufbx::LoadOpts::default()).unwrap();
    let m = |m: &ufbx::Matrix| {
        Mat4::from_cols_array(
            &[
                m.m00, m.m10, m.m20, 0.0, m.m01, m.m11, m.m21, 0.0, m.m02, m.m12, m.m22, 0.0,
                m.m03, m.m13, m.m23, 1.0,
            ]
            .map(|x| x as f32),
        )
    };
    let mesh = (scene.meshes.iter())
        .position(|m| !m.skin_deformers.is_empty())
        .unwrap();
    let cluster = &scene.meshes[mesh].skin_deformers[0].clusters[0];
    let bind = m(&cluster.bind_to_world) * m(&cluster.geometry_to_bone);
    let anim = &scene.anim_stacks[0].anim;
    let at_t = ufbx::evaluate_scene(&scene, anim, t, ufbx::EvaluateOpts::default()).unwrap();
    m(&at_t.meshes[mesh].element.instances[0].geometry_to_world) * bind.inverse()
}

/// The largest distance from a point of `a` to the nearest point of `b`.
fn one_way(a: &[Vec3], b: &[Vec3]) -> f32 {
    a.iter()
        .map(|p| {
            b.iter()
                .map(|q| p.distance(*q))
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
}

fn fbx_dir() -> Result<PathBuf, harness::Skip> {
    harness::shared_file("fbx/README.md").map(|p| p.parent().unwrap().to_path_buf())
}

fn every_fbx_matches_the_objs_its_tool_exported() -> Outcome {
    let dir = fbx_dir()?;
    let rates = frame_rates(&std::fs::read_to_string(dir.join("README.md")).unwrap());
    assert!(rates.len() >= 7, "{rates:?}");
    let (mut report, mut failed, mut partial) = (Vec::new(), Vec::new(), Vec::new());
    for (fbx, fps) in &rates {
        let bytes = std::fs::read(dir.join(fbx)).unwrap();
        let keep = FbxOptions {
            convert_axes: false,
        };
        let model = read_fbx_with(fbx, &bytes, &keep).unwrap_or_else(|e| panic!("{e}"));
        // Maya's OBJ export says when its (and the FBX's) unit is the centimetre (the data's
        // README; 3ds Max's OBJs say so of files in inches too, so only Maya's count).
        let in_cm = fbx.starts_with("maya_")
            && objs_of(&dir, fbx).iter().any(|o| {
                let text = std::fs::read_to_string(&o.path).unwrap();
                text.lines()
                    .take(10)
                    .any(|l| l.starts_with('#') && l.contains("uses centimeters as units"))
            });
        if in_cm {
            assert_eq!(model.unit_meters, Some(0.01), "{fbx}: its unit");
        }
        if *fps > 0.0 {
            for clip in &model.clips {
                assert_eq!(clip.frame_rate, Some(*fps), "{fbx}: clip '{}'", clip.name);
            }
        }
        let objs = objs_of(&dir, fbx);
        assert!(!objs.is_empty(), "{fbx}: no OBJ");
        for obj in objs {
            let t = obj.frame.map(|n| n as f32 / fps);
            let skin_fix = if obj.transform_skin {
                maya_skin_transform(&bytes, t.unwrap_or(0.0) as f64)
            } else {
                Mat4::IDENTITY
            };
            // Both sides scaled by `position_scale`: the tolerance is in those units.
            let scaled = |v: &[Vec3]| -> Vec<Vec3> { v.iter().map(|p| *p * obj.scale).collect() };
            let theirs = scaled(&obj.positions);
            let meshes = mesh_positions(&model, t, skin_fix);
            let cached = cached_meshes(&model);
            let at_rest = obj.frame.is_none_or(|f| f == 0);
            let worst = if cached.is_empty() || at_rest {
                let ours = scaled(&meshes.into_iter().flat_map(|(_, p)| p).collect::<Vec<_>>());
                one_way(&ours, &theirs).max(one_way(&theirs, &ours))
            } else {
                // A cache moves its meshes' vertices, which the OBJ then holds; every other
                // mesh's vertices must still lie on the OBJ's.
                let others: Vec<Vec3> = (meshes.into_iter())
                    .filter(|(name, _)| !cached.contains(name))
                    .flat_map(|(_, p)| p)
                    .collect();
                partial.push(format!("{fbx} frame {:?}: {cached:?} left out", obj.frame));
                one_way(&scaled(&others), &theirs)
            };
            report.push(format!(
                "{fbx} {}: worst {worst:.3e} = {:.3} of the tolerance {}",
                obj.path.file_name().unwrap().to_string_lossy(),
                worst / obj.tolerance,
                obj.tolerance
            ));
            if worst.is_nan() || worst > obj.tolerance {
                failed.push(format!(
                    "{fbx} at {t:?} s against {}: a vertex is {worst} away (tolerance {})",
                    obj.path.display(),
                    obj.tolerance
                ));
            }
        }
    }
    eprintln!("{}\npartial: {partial:?}", report.join("\n"));
    assert!(failed.is_empty(), "{}", failed.join("\n"));
    Ok(())
}

fn fbx_through_glb_keeps_the_skinned_positions() -> Outcome {
    let dir = fbx_dir()?;
    for fbx in [
        "maya_kenney_character_7700_binary.fbx",
        "max7_skin_5000_binary.fbx",
    ] {
        let model = sinew_formats::read_fbx_file(&dir.join(fbx)).unwrap();
        let mut notes = Vec::new();
        let glb = write_glb(&model, &mut notes).unwrap();
        let back = read_gltf("back.glb", &glb, None).unwrap();
        let (_, end) = model.clips[0].time_range();
        for t in [0.0, 0.37 * end, end] {
            let (a, b) = (
                world_positions(&model, Some(t), Mat4::IDENTITY),
                world_positions(&back, Some(t), Mat4::IDENTITY),
            );
            let size = a.iter().fold(0.0f32, |m, p| m.max(p.length()));
            let worst = one_way(&a, &b).max(one_way(&b, &a));
            assert!(worst <= 1e-4 * size, "{fbx} at {t}: {worst} (size {size})");
        }
    }
    Ok(())
}

fn fbx_axes_are_turned_to_y_up() -> Outcome {
    // 3ds Max is Z up: its cube animates in the XY plane; turned, that plane is XZ.
    let dir = fbx_dir()?;
    let fbx = "max2009_cube_anim_6100_binary.fbx";
    let bytes = std::fs::read(dir.join(fbx)).unwrap();
    let kept = read_fbx_with(
        fbx,
        &bytes,
        &FbxOptions {
            convert_axes: false,
        },
    )
    .unwrap();
    let turned = read_fbx_with(fbx, &bytes, &FbxOptions::default()).unwrap();
    let (a, b) = (
        world_positions(&kept, Some(0.5), Mat4::IDENTITY),
        world_positions(&turned, Some(0.5), Mat4::IDENTITY),
    );
    // Z up to Y up, right-handed: (x, y, z) -> (x, z, -y).
    let expected: Vec<Vec3> = a.iter().map(|p| Vec3::new(p.x, p.z, -p.y)).collect();
    let worst = one_way(&expected, &b).max(one_way(&b, &expected));
    assert!(worst < 1e-3, "{worst}");
    assert!(
        turned.warnings.iter().any(|w| w.contains("up axis +Z")),
        "{:?}",
        turned.warnings
    );
    Ok(())
}
