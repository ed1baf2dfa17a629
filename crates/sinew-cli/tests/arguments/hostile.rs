//! Hostile files and arguments, end to end through the `sinew` binary: each gets an error
//! that says what was expected (never a panic, a hang or an unbounded allocation), and no
//! file is lost, replaced unasked or read from outside the model's folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use sinew_offline::demo;

/// Runs `sinew` in `dir` with a time limit (a hang is a failure, not a stuck test).
fn sinew_in(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // Read the pipes on another thread (a full pipe must not stall the child).
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let Output {
        status,
        stdout,
        stderr,
    } = match rx.recv_timeout(Duration::from_secs(120)) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("sinew {args:?} still running after 120 s");
        }
    };
    let (out, err) = (
        String::from_utf8_lossy(&stdout).into_owned(),
        String::from_utf8_lossy(&stderr).into_owned(),
    );
    assert!(!err.contains("panicked"), "sinew {args:?} panicked: {err}");
    (status.success(), out, err)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn non_finite_and_malformed_arguments_name_the_flag() {
    let d = temp("args");
    for (args, expect) in [
        (&["sample", "--time", "NaN"][..], "'--time"),
        (&["sample", "--time", "-inf"][..], "finite"),
        (&["render", "--time=NaN", "--out", "x.png"][..], "finite"),
        (&["render", "--size", "16x", "--out", "x.png"][..], "--size"),
        (&["render", "--fps", "0", "--out", "x.gif"][..], "--fps"),
        (
            &["bench", "--instances", "18446744073709551615"][..],
            "--instances",
        ),
        (&["info", "noext"][..], "no extension"),
    ] {
        let (ok, _, err) = sinew_in(&d, args);
        assert!(!ok, "{args:?} succeeded");
        assert!(
            err.contains(expect),
            "{args:?}: expected '{expect}' in: {err}"
        );
    }
    // Nothing was written by any of them.
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
    let (ok, _, err) = sinew_in(&d, &["bench", "--instances", "100000000"]);
    assert!(!ok && err.contains("1..=1000000"), "{err}");
}

#[test]
fn gif_frame_counts_are_bounded() {
    let d = temp("frames");
    let (ok, _, err) = sinew_in(&d, &["render", "--out", "k.gif", "--frames", "20000"]);
    assert!(!ok && err.contains("1..=10000"), "{err}");
    let (ok, _, err) = sinew_in(&d, &["render", "--out", "k.gif", "--frames", "0"]);
    assert!(!ok && err.contains("1..=10000"), "{err}");
    assert!(!d.join("k.gif").exists());
}

#[test]
fn nothing_is_replaced_unless_named() {
    let d = temp("overwrite");
    std::fs::write(d.join("mine.m3d"), "keep").unwrap();
    // One path: the demo would replace the user's file.
    let (ok, _, err) = sinew_in(&d, &["convert", "mine.m3d"]);
    assert!(!ok && err.contains("not replacing"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("mine.m3d")).unwrap(), "keep");
    let (ok, _, err) = sinew_in(&d, &["convert", "mine.m3d", "--force"]);
    assert!(ok, "{err}");
    assert!(
        std::fs::read_to_string(d.join("mine.m3d"))
            .unwrap()
            .starts_with("***")
    );
    // An output the encoder cannot write is refused before the file is touched.
    std::fs::write(d.join("photo.jpg"), "keep").unwrap();
    let (ok, _, err) = sinew_in(&d, &["render", "--out", "photo.jpg"]);
    assert!(!ok && err.contains(".jpg"), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("photo.jpg")).unwrap(),
        "keep"
    );
    // The default output is not replaced.
    std::fs::write(d.join("sinew.png"), "keep").unwrap();
    let (ok, _, err) = sinew_in(&d, &["render"]);
    assert!(!ok && err.contains("not replacing"), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("sinew.png")).unwrap(),
        "keep"
    );
    // A failed conversion leaves the old output whole and no temporary file behind.
    std::fs::write(d.join("out.m3d"), "keep").unwrap();
    let (ok, _, _) = sinew_in(&d, &["convert", "missing.m3d", "out.m3d"]);
    assert!(!ok);
    assert_eq!(std::fs::read_to_string(d.join("out.m3d")).unwrap(), "keep");
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[cfg(unix)]
#[test]
fn devices_pipes_and_links_to_them_are_not_read() {
    let d = temp("devices");
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.m3d")).unwrap();
    assert!(
        Command::new("mkfifo")
            .arg(d.join("fifo.glb"))
            .status()
            .unwrap()
            .success()
    );
    for model in ["/dev/zero", "/dev/urandom", "zero.m3d", "fifo.glb"] {
        let name = if model.starts_with('/') {
            // A device named directly: give it a model extension through a link.
            let link = d.join(format!("dev{}.gltf", model.len()));
            let _ = std::os::unix::fs::symlink(model, &link);
            link.to_string_lossy().into_owned()
        } else {
            model.to_string()
        };
        let (ok, _, err) = sinew_in(&d, &["info", &name]);
        assert!(!ok && err.contains("not a regular file"), "{model}: {err}");
    }
    // A `.snw` (its reader opens the file itself), a bone map and a viewer script that are
    // pipes or devices: refused before they are opened, not waited on or read without end.
    assert!(
        Command::new("mkfifo")
            .arg(d.join("fifo.snw"))
            .status()
            .unwrap()
            .success()
    );
    std::os::unix::fs::symlink("/dev/zero", d.join("map.json")).unwrap();
    for args in [
        vec!["info", "fifo.snw"],
        vec!["retarget", "demo", "demo", "out.glb", "--map", "map.json"],
        vec!["retarget", "demo", "demo", "out.glb", "--map", "fifo.glb"],
        vec!["view", "--script", "fifo.glb", "--exit-after", "1"],
    ] {
        let (ok, _, err) = sinew_in(&d, &args);
        assert!(!ok && err.contains("not a regular file"), "{args:?}: {err}");
    }
}

/// The demo as GLB: its JSON and its binary chunk.
fn demo_glb_parts() -> (serde_json::Value, Vec<u8>) {
    let glb = sinew_formats::write_glb(
        &sinew_formats::convert::to_right_handed(&demo::build()),
        &mut Vec::new(),
    )
    .unwrap();
    let jlen = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    (
        serde_json::from_slice(&glb[20..20 + jlen]).unwrap(),
        glb[28 + jlen..].to_vec(),
    )
}

/// A glTF whose buffer is the demo's GLB binary chunk under `uri`.
fn gltf_with_buffer_uri(uri: &str, image_uri: Option<&str>) -> String {
    let (mut j, _) = demo_glb_parts();
    j["buffers"][0]["uri"] = serde_json::json!(uri);
    if let Some(img) = image_uri {
        j["images"] = serde_json::json!([{"uri": img, "mimeType": "image/png"}]);
        j["textures"] = serde_json::json!([{"source": 0}]);
        j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] =
            serde_json::json!({"index": 0});
    }
    serde_json::to_string(&j).unwrap()
}

#[test]
fn references_outside_the_model_folder_are_refused() {
    let d = temp("escape");
    let models = d.join("models");
    std::fs::create_dir_all(&models).unwrap();
    std::fs::write(d.join("secret.txt"), "TOP-SECRET-CONTENT").unwrap();
    for (uri, expect) in [
        ("/etc/passwd", "absolute path"),
        ("../secret.txt", "leads out of the model's folder"),
        ("%2E%2E/secret.txt", "leads out of the model's folder"),
    ] {
        std::fs::write(models.join("m.gltf"), gltf_with_buffer_uri(uri, None)).unwrap();
        let (ok, _, err) = sinew_in(&d, &["info", "models/m.gltf"]);
        assert!(!ok && err.contains(expect), "{uri}: {err}");
        assert!(
            !err.contains("TOP-SECRET") && !err.contains("root:"),
            "{err}"
        );
    }
    // An image outside the folder is a warning, and the GLB written embeds nothing of it.
    std::fs::write(models.join("buf.bin"), demo_glb_parts().1).unwrap();
    std::fs::write(
        models.join("img.gltf"),
        gltf_with_buffer_uri("buf.bin", Some("../secret.txt")),
    )
    .unwrap();
    let (ok, _, err) = sinew_in(&d, &["convert", "models/img.gltf", "out.glb"]);
    assert!(ok, "{err}");
    assert!(err.contains("../secret.txt"), "{err}");
    let out = std::fs::read(d.join("out.glb")).unwrap();
    assert!(
        !out.windows(10).any(|w| w == b"TOP-SECRET"),
        "the secret was embedded"
    );
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let d = temp("bom");
    let (ok, _, err) = sinew_in(&d, &["convert", "demo.m3d"]);
    assert!(ok, "{err}");
    let mut text = b"\xEF\xBB\xBF".to_vec();
    text.extend(std::fs::read(d.join("demo.m3d")).unwrap());
    std::fs::write(d.join("bom.m3d"), text).unwrap();
    let (ok, _, err) = sinew_in(&d, &["info", "bom.m3d"]);
    assert!(ok, "{err}");
    let mut json = b"\xEF\xBB\xBF".to_vec();
    json.extend(gltf_with_buffer_uri("buf.bin", None).into_bytes());
    std::fs::write(d.join("buf.bin"), demo_glb_parts().1).unwrap();
    std::fs::write(d.join("bom.gltf"), json).unwrap();
    let (ok, _, err) = sinew_in(&d, &["info", "bom.gltf"]);
    assert!(ok, "{err}");
}

/// An M3D file with `bones` bones in one chain (or flat), no clips, one triangle.
fn many_bones(bones: usize, chain: bool, blend_index: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::with_capacity(bones * 80 + 1024);
    let _ = write!(
        s,
        "***************m3d-File-Header***************\n#Materials 1\n#Vertices 3\n#Triangles 1\n#Bones {bones}\n#AnimationClips 0\n\n***************Materials*********************\nName: m\nDiffuse: 1 1 1\nFresnel0: 0.1 0.1 0.1\nRoughness: 0.5\nAlphaClip: 0\nMaterialTypeName: Skinned\nDiffuseMap: none\nNormalMap: none\n\n***************SubsetTable*******************\nSubsetID: 0 VertexStart: 0 VertexCount: 3 FaceStart: 0 FaceCount: 1\n\n***************Vertices**********************\n"
    );
    for v in 0..3 {
        let _ = write!(
            s,
            "Position: {v} {} 0\nTangent: 1 0 0 1\nNormal: 0 0 -1\nTex-Coords: 0 0\nBlendWeights: 1 0 0 0\nBlendIndices: {blend_index} 0 0 0\n\n",
            v % 2
        );
    }
    s.push_str("***************Triangles*********************\n0 1 2\n\n***************BoneOffsets*******************\n");
    for b in 0..bones {
        let _ = writeln!(s, "BoneOffset{b} 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1");
    }
    s.push_str("\n***************BoneHierarchy*****************\n");
    for b in 0..bones {
        let p = if b == 0 {
            -1
        } else if chain {
            b as i64 - 1
        } else {
            0
        };
        let _ = writeln!(s, "ParentIndexOfBone{b}: {p}");
    }
    s.push_str("\n***************AnimationClips****************\n");
    s
}

#[test]
fn deep_and_wide_skeletons_print_in_linear_size() {
    let d = temp("bones");
    for (name, chain) in [("chain.m3d", true), ("flat.m3d", false)] {
        let n = if chain { 50_000 } else { 100_000 };
        std::fs::write(d.join(name), many_bones(n, chain, 0)).unwrap();
        let (ok, out, err) = sinew_in(&d, &["info", name]);
        assert!(ok, "{name}: {err}");
        assert!(
            out.contains(&format!("bone{} [{}]", n - 1, n - 1)),
            "{name}"
        );
        // Linear: a bounded number of bytes per bone, however deep.
        assert!(
            out.len() < 100 * n,
            "{name}: {} bytes for {n} bones",
            out.len()
        );
    }
}

#[test]
fn more_bones_than_sixteen_bit_indices_are_refused_with_the_reason() {
    let d = temp("wide");
    let text = many_bones(65_540, false, 65_537);
    std::fs::write(d.join("wide.m3d"), &text).unwrap();
    let (ok, _, err) = sinew_in(&d, &["info", "wide.m3d"]);
    assert!(!ok && err.contains("16-bit joint indices"), "{err}");
    // Located at the first vertex's first blend index ("BlendIndices: " is 14 bytes).
    let line = 1 + text
        .lines()
        .position(|l| l.starts_with("BlendIndices"))
        .unwrap();
    assert!(err.contains(&format!("wide.m3d:{line}:15:")), "{err}");
}

#[test]
fn convert_reports_what_it_wrote() {
    // A glTF with 10,000 extra nodes that no vertex uses: M3D keeps the joints only, and
    // the report says what the file holds.
    let d = temp("report");
    let mut m = sinew_formats::convert::to_right_handed(&demo::build());
    for i in 0..10_000 {
        m.skeleton.names.push(format!("extra{i}"));
        m.skeleton.parents.push(None);
        m.skeleton.rest.push(sinew::Transform::IDENTITY);
        for c in &mut m.clips {
            c.tracks.push(Default::default());
        }
    }
    m.bone_nodes = (0..m.skeleton.len()).collect();
    std::fs::write(
        d.join("big.glb"),
        sinew_formats::write_glb(&m, &mut Vec::new()).unwrap(),
    )
    .unwrap();
    let (ok, _, err) = sinew_in(&d, &["convert", "big.glb", "small.m3d"]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(d.join("small.m3d")).unwrap();
    let bones: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("#Bones "))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(err.contains(&format!("{bones} bones")), "{bones}: {err}");
    assert!(bones < 10_000);
}

#[test]
fn an_empty_mesh_exports_a_glb_that_reads_back() {
    let d = temp("empty");
    let mut m = sinew_formats::convert::to_right_handed(&demo::build());
    m.meshes.push(sinew::Mesh {
        name: "nothing".into(),
        ..Default::default()
    });
    let mut warnings = Vec::new();
    let glb = sinew_formats::write_glb(&m, &mut warnings).unwrap();
    assert!(
        warnings.iter().any(|w| w.contains("nothing")),
        "{warnings:?}"
    );
    std::fs::write(d.join("e.glb"), &glb).unwrap();
    let (ok, _, err) = sinew_in(&d, &["info", "e.glb"]);
    assert!(ok, "{err}");
}

/// A BVH file of `joints` joints in one chain, each rotating, with `frames` frames.
fn chain_bvh(joints: usize, frames: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
    );
    for j in 1..joints {
        let _ = write!(
            s,
            "JOINT j{j}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
        );
    }
    s.push_str("End Site\n{\nOFFSET 0 1 0\n}\n");
    s.push_str(&"}\n".repeat(joints));
    let _ = write!(s, "MOTION\nFrames: {frames}\nFrame Time: 0.033333\n");
    let values = 6 + 3 * (joints - 1);
    for f in 0..frames {
        s.push_str(&vec![(f % 3).to_string(); values].join(" "));
        s.push('\n');
    }
    s
}

/// BVH work is bounded by channels x frames: joints without channels are not visited per
/// frame (30,000 of them and a million frames read at once), a 65,531-deep chain is written
/// back as BVH in text linear in its size (indentation stops deepening), and `compress`
/// refuses chains deeper than it measures instead of working for minutes.
#[test]
fn bvh_work_is_bounded_by_channels_and_frames() {
    use std::fmt::Write as _;
    let d = temp("bvh-work");
    let mut wide = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n");
    for j in 0..30_000 {
        let _ = write!(
            wide,
            "JOINT a{j}\n{{\nOFFSET 0 1 0\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"
        );
    }
    wide.push_str("}\nMOTION\nFrames: 1000000\nFrame Time: 0.033333\n");
    std::fs::write(d.join("wide.bvh"), wide).unwrap();
    let (ok, out, err) = sinew_in(&d, &["info", "wide.bvh"]);
    assert!(ok, "{err}");
    assert!(out.contains("bones      60001"), "{out}");

    let joints = 65_531;
    std::fs::write(d.join("deep.bvh"), chain_bvh(joints, 2)).unwrap();
    let (ok, _, err) = sinew_in(&d, &["convert", "deep.bvh", "back.bvh"]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(d.join("back.bvh")).unwrap();
    let indent = text
        .lines()
        .map(|l| l.len() - l.trim_start().len())
        .max()
        .unwrap();
    // 32 levels of two spaces at most, and a joint's own lines two more.
    assert!(indent <= 66, "indented by {indent}");

    assert!(
        text.len() < 1000 * joints,
        "{} bytes for {joints} joints and 2 frames",
        text.len()
    );
    let (ok, _, err) = sinew_in(&d, &["compress", "deep.bvh", "deep.snw"]);
    assert!(
        !ok && err.contains("bones deep") && err.contains("up to 128"),
        "{err}"
    );
    assert!(!d.join("deep.snw").exists());
}

/// `compress` takes distances it can measure at: a shell distance of 1e30 is refused by
/// name instead of reporting an error of `inf`.
#[test]
fn compress_distances_are_bounded() {
    let d = temp("compress-distance");
    for flag in ["--shell-distance", "--tolerance"] {
        let (ok, _, err) = sinew_in(&d, &["compress", "demo", "d.snw", flag, "1e30"]);
        assert!(
            !ok && err.contains(flag) && err.contains("at most"),
            "{err}"
        );
    }
    assert!(!d.join("d.snw").exists());
}

/// A bone map that maps one target bone twice is refused where the second one is, not
/// taken silently with the last one winning.
#[test]
fn a_bone_map_with_a_key_twice_is_refused() {
    let d = temp("map-twice");
    std::fs::write(
        d.join("map.json"),
        "{\n  \"hips\": \"hips\",\n  \"hips\": \"spine\"\n}\n",
    )
    .unwrap();
    let (ok, _, err) = sinew_in(
        &d,
        &["retarget", "demo", "demo", "out.glb", "--map", "map.json"],
    );
    assert!(
        !ok && err.contains("\"hips\" is mapped twice") && err.contains("line 3"),
        "{err}"
    );
    assert!(!d.join("out.glb").exists());
}

/// A process id that no running process has (for a temporary file a killed process left).
#[cfg(target_os = "linux")]
fn dead_pid() -> u32 {
    (400_000..)
        .find(|p| !Path::new(&format!("/proc/{p}")).exists())
        .unwrap()
}

/// Temporary files never outlive the process: SIGTERM during `render --out a.gif` removes
/// the half-written one and keeps the old `a.gif` whole; and one a killed process left
/// (no handler runs on SIGKILL) is removed when the same output is written again, once it
/// is ten minutes old.
#[cfg(target_os = "linux")]
#[test]
fn temporary_files_do_not_outlive_the_process() {
    let d = temp("signals");
    std::fs::write(d.join("a.gif"), "old").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args([
            "render", "--out", "a.gif", "--frames", "2000", "--size", "64x64", "--force",
        ])
        .current_dir(&d)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let temp_of = |d: &Path| {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .find(|n| n.starts_with(".a.gif.") && n.ends_with(".tmp"))
    };
    let start = std::time::Instant::now();
    while temp_of(&d).is_none() {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            let _ = std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err);
            if err.contains("adapter") && std::env::var("CI").as_deref() != Ok("true") {
                eprintln!("skipped: no GPU adapter to render with: {err}");
                return;
            }
            panic!("render ended ({status}) before writing: {err}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no temporary file"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert!(!status.success(), "render was ended by the signal");
    assert_eq!(temp_of(&d), None, "the temporary file was removed");
    assert_eq!(std::fs::read_to_string(d.join("a.gif")).unwrap(), "old");

    // A dead process's temporary file beside an output is cleaned when it is written again;
    // another name's is left alone.
    // A recent one is left: its writer may be a process this machine cannot see.
    let pid = dead_pid();
    let stale = d.join(format!(".out.glb.{pid}-0.tmp"));
    let recent = d.join(format!(".out.glb.{pid}-1.tmp"));
    let other = d.join(format!(".other.glb.{pid}-0.tmp"));
    let hour_ago = std::time::SystemTime::now() - Duration::from_secs(3600);
    for (p, old) in [(&stale, true), (&recent, false), (&other, true)] {
        std::fs::write(p, "half").unwrap();
        if old {
            let f = std::fs::File::options().write(true).open(p).unwrap();
            f.set_modified(hour_ago).unwrap();
        }
    }
    let (ok, _, err) = sinew_in(&d, &["convert", "demo", "out.glb"]);
    assert!(ok, "{err}");
    assert!(!stale.exists(), "the stale temporary file was removed");
    assert!(recent.exists(), "a recent one is left");
    assert!(other.exists(), "another output's is not touched");
}
