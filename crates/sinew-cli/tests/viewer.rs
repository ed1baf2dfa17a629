//! The viewer opens a real window (under Xvfb), runs frames, and shows the character.

use std::process::Command;
use std::time::{Duration, Instant};

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {cmd}"))
        .output()
        .is_ok_and(|o| o.status.success())
}

#[path = "../../test_support/harness.rs"]
mod harness;

use harness::{Outcome, Skip};

fn main() {
    harness::run(&[(
        "viewer_opens_under_xvfb_and_shows_the_character",
        viewer_opens_under_xvfb_and_shows_the_character,
    )])
}

fn viewer_opens_under_xvfb_and_shows_the_character() -> Outcome {
    if !have("xvfb-run") {
        return Err(Skip(
            "xvfb-run not found (apt-get install xvfb xauth; .ci/run installs it)".into(),
        ));
    }
    let dir = std::env::temp_dir().join(format!("sinew-viewer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("view.png");
    let mut child = Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            "-screen 0 1024x768x24",
            env!("CARGO_BIN_EXE_sinew"),
            "view",
            "--exit-after",
            "20",
            "--screenshot",
        ])
        .arg(&shot)
        .env("XDG_RUNTIME_DIR", &dir)
        .spawn()
        .expect("xvfb-run starts");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("the viewer did not finish 20 frames in 300 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "sinew view exited with {status}");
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
