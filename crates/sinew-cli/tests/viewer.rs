//! The viewer opens a real window (under Xvfb), runs frames, and shows the character; and
//! a scripted session drives it as a user would (`sinew view --script`, egui input events):
//! a path typed with Enter (a wrong one, then one that opens), a file dropped, clip keys,
//! pause, frame steps, a loop point, a click on a bone (picked and drawn in the highlight
//! colour), zooming far in (stopped outside the character) and the help overlay.

use std::process::Command;
use std::time::{Duration, Instant};

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {cmd}"))
        .output()
        .is_ok_and(|o| o.status.success())
}

use sinew_reference::harness;

use harness::{Outcome, Skip};

fn main() {
    harness::run(&[
        (
            "viewer_opens_under_xvfb_and_shows_the_character",
            viewer_opens_under_xvfb_and_shows_the_character,
        ),
        (
            "a_scripted_session_opens_steps_picks_and_zooms",
            a_scripted_session_opens_steps_picks_and_zooms,
        ),
        (
            "a_graph_drives_the_character_from_the_keyboard",
            a_graph_drives_the_character_from_the_keyboard,
        ),
    ])
}

/// `view --graph demo`: W three times sets the speed to 1.5 (steps of 0.5), D twice the
/// strafe to 0.6, and Space fires the jump, which the next frame takes (the trigger cleared,
/// the state `jump`); the Graph panel is shown and the figure is drawn.
fn a_graph_drives_the_character_from_the_keyboard() -> Outcome {
    let dir = std::env::temp_dir().join(format!("sinew-viewer-graph-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (script, st, shot) = (
        dir.join("keys.txt"),
        dir.join("keys.json"),
        dir.join("keys.png"),
    );
    std::fs::write(
        &script,
        "3 key W\n4 key W\n5 key W\n6 key D\n7 key D\n12 key Space\n",
    )
    .unwrap();
    view(
        &dir,
        &[
            "--graph",
            "demo",
            "--exit-after",
            "16",
            "--script",
            &s(&script),
            "--state",
            &s(&st),
            "--screenshot",
            &s(&shot),
        ],
    )?;
    let v = state(&st);
    let params: std::collections::HashMap<String, f64> = v["graph_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_str().unwrap().to_string(), p[1].as_f64().unwrap()))
        .collect();
    assert_eq!(params["speed"], 1.5, "{v}");
    assert!((params["strafe"] - 0.6).abs() < 1e-5, "{v}");
    assert_eq!(params["jump"], 0.0, "the trigger was taken: {v}");
    assert_eq!(v["graph_state"], "jump", "{v}");
    assert!(
        v["status"]
            .as_str()
            .unwrap()
            .contains("graph demo drives demo"),
        "{v}"
    );
    let img = image::open(&shot).unwrap().to_rgba8();
    let blue = img
        .pixels()
        .filter(|p| p.0[2] as i32 > p.0[0] as i32 + 60 && p.0[2] as i32 > p.0[1] as i32 + 25)
        .count();
    assert!(blue > 500, "the figure is drawn: {blue} shirt pixels");
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// Runs `sinew view` under Xvfb with `args`; a machine without xvfb-run is a skip.
fn view(dir: &std::path::Path, args: &[&str]) -> Result<(), Skip> {
    if !have("xvfb-run") {
        return Err(Skip(
            "xvfb-run not found (apt-get install xvfb xauth; .ci/run installs it)".into(),
        ));
    }
    let mut child = Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            "-screen 0 1280x800x24",
            env!("CARGO_BIN_EXE_sinew"),
            "view",
        ])
        .args(args)
        .env("XDG_RUNTIME_DIR", dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("xvfb-run starts");
    // Read on its own thread so that a talkative viewer never blocks on a full pipe.
    let mut pipe = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut pipe, &mut text);
        text
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("the viewer did not finish in 300 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let stderr = reader.join().unwrap_or_default();
    eprint!("{stderr}");
    if !status.success() {
        // What the machine lacks (no adapter for a window, no window system) is a skip.
        let lacks = [
            "no GPU adapter can draw to the window",
            "cannot start the window system",
            "cannot create a surface for the window",
        ];
        if let Some(why) = lacks.iter().find(|w| stderr.contains(*w)) {
            return Err(Skip(format!(
                "this machine cannot open the viewer ({why}): {}",
                stderr.trim()
            )));
        }
    }
    assert!(
        status.success(),
        "sinew view {args:?} exited with {status}: {stderr}"
    );
    Ok(())
}

fn state(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn a_scripted_session_opens_steps_picks_and_zooms() -> Outcome {
    let dir = std::env::temp_dir().join(format!("sinew-viewer-script-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let glb = dir.join("demo.glb");
    let ok = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(["convert", "demo", &s(&glb)])
        .status()
        .unwrap();
    assert!(ok.success());
    // A path typed in the field and Enter, in a short session: its state at the end.
    let (script, st) = (dir.join("typed.txt"), dir.join("typed.json"));
    let typed = |path: &std::path::Path| -> Result<serde_json::Value, Skip> {
        std::fs::write(
            &script,
            format!("2 focus-path\n3 type {}\n4 key Enter\n", s(path)),
        )
        .unwrap();
        view(
            &dir,
            &[
                "--exit-after",
                "8",
                "--script",
                &s(&script),
                "--state",
                &s(&st),
            ],
        )?;
        Ok(state(&st))
    };
    // A wrong path: an error in the status line, the demo still shown.
    let v = typed(&dir.join("nothing.glb"))?;
    assert_eq!(v["model"], "demo");
    let status = v["status"].as_str().unwrap();
    assert!(
        status.contains("cannot open") && status.contains("nothing.glb"),
        "{status}"
    );
    // A right one opens the model.
    assert_eq!(typed(&glb)?["model"], s(&glb));
    // A dropped file, then keys, a pick and the zoom limit.
    let (script, st, shot) = (
        dir.join("session.txt"),
        dir.join("session.json"),
        dir.join("session.png"),
    );
    std::fs::write(
        &script,
        format!(
            "4 drop {}\n8 key 2\n9 key Space\n10 key Home\n11 key ArrowRight\n12 key ArrowRight\n13 key ArrowRight\n14 key [\n15 key S\n16 click-bone hand_l\n19 key F\n20 scroll 100000\n21 scroll 100000\n22 key F1\n",
            s(&glb)
        ),
    )
    .unwrap();
    view(
        &dir,
        &[
            "--exit-after",
            "26",
            "--script",
            &s(&script),
            "--state",
            &s(&st),
            "--screenshot",
            &s(&shot),
        ],
    )?;
    let v = state(&st);
    assert_eq!(v["model"], s(&glb), "{v}");
    assert_eq!(v["clip"], "wave", "{v}");
    assert_eq!(v["playing"], false, "{v}");
    let t = v["time"].as_f64().unwrap();
    assert!(
        (t - 3.0 / 30.0).abs() < 1e-5,
        "three frame steps from the start: {t}"
    );
    let range = v["loop_range"].as_array().unwrap();
    assert!((range[0].as_f64().unwrap() - t).abs() < 1e-6, "{v}");
    assert_eq!(v["selected"], "hand_l", "{v}");
    assert_eq!(v["help"], true);
    // Zoomed in as far as it goes: the eye stays outside 0.8 of the bounding radius.
    let (d, r) = (
        v["eye_distance"].as_f64().unwrap(),
        v["radius"].as_f64().unwrap(),
    );
    assert!(
        d >= 0.8 * r - 1e-4 && d < 1.2 * r,
        "eye {d} from the target, radius {r}"
    );
    // Framed on the picked bone (F), which is drawn in the highlight colour (cyan, sRGB
    // of linear 0.2, 0.95, 1.0) and the others in yellow (linear 1.0, 0.78, 0.1).
    let img = image::open(&shot).unwrap().to_rgba8();
    let near = |p: &image::Rgba<u8>, c: [u8; 3]| (0..3).all(|k| p.0[k].abs_diff(c[k]) < 30);
    let cyan = img.pixels().filter(|p| near(p, [124, 249, 255])).count();
    let yellow = img.pixels().filter(|p| near(p, [255, 229, 89])).count();
    assert!(
        cyan > 30 && yellow > 30,
        "{cyan} highlight and {yellow} bone pixels"
    );
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

fn viewer_opens_under_xvfb_and_shows_the_character() -> Outcome {
    let dir = std::env::temp_dir().join(format!("sinew-viewer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("view.png");
    view(
        &dir,
        &["--exit-after", "20", "--screenshot", shot.to_str().unwrap()],
    )?;
    let img = image::open(&shot)
        .expect("the viewer saved its 3D view")
        .to_rgba8();
    assert!(
        img.width() > 100 && img.height() > 100,
        "{}x{}",
        img.width(),
        img.height()
    );
    // The demo's shirt is blue: those pixels are the character, not the grey ground.
    let blue = img
        .pixels()
        .filter(|p| p.0[2] as i32 > p.0[0] as i32 + 60 && p.0[2] as i32 > p.0[1] as i32 + 25)
        .count();
    let share = blue as f64 / (img.width() * img.height()) as f64;
    assert!(
        share > 0.01,
        "only {:.2}% of the view shows the character's shirt",
        100.0 * share
    );
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
