//! `sinew render`'s composing options, each checked in its picture: a transparent
//! background (alpha present, the background clear, the figure opaque) and an exact
//! colour; the camera's yaw (a side view is narrower than the front one); APNG frame
//! counts (read back with the png crate); a numbered PNG sequence; a sprite sheet whose
//! atlas matches its pixels (each cell is the still drawn with the cell's camera); and the
//! refusals.

use sinew_reference::harness;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::{Outcome, Skip};
use serde_json::Value;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "a_transparent_background_leaves_only_the_figure",
        a_transparent_background_leaves_only_the_figure,
    ),
    (
        "the_background_colour_and_the_yaw_show",
        the_background_colour_and_the_yaw_show,
    ),
    (
        "apng_and_png_sequences_hold_every_frame",
        apng_and_png_sequences_hold_every_frame,
    ),
    (
        "a_sheet_atlas_matches_its_pixels",
        a_sheet_atlas_matches_its_pixels,
    ),
    (
        "wrong_combinations_are_refused_before_drawing",
        wrong_combinations_are_refused_before_drawing,
    ),
    (
        "a_graph_is_drawn_by_its_drive",
        a_graph_is_drawn_by_its_drive,
    ),
];

/// `render --graph demo --drive demo`: a sheet of one frame per second over 6 s, two
/// directions (the graph played again for the second): the atlas's times, and each cell a
/// figure; the standing (0 s), walking (2 s) and jumping (5 s) cells all differ, and the
/// two directions' first cells, at the same time, show the same pose from two sides.
fn a_graph_is_drawn_by_its_drive() -> Outcome {
    let d = temp("graph");
    let sheet = d.join("graph.png");
    let args = [
        "render",
        "--graph",
        "demo",
        "--drive",
        "demo",
        "--duration",
        "6",
        "--sheet",
        "6x2",
        "--directions",
        "2",
        "--size",
        "64x64",
        "--background",
        "transparent",
        "--no-ground",
        "--out",
        s(&sheet),
    ];
    gpu(&args)?;
    let atlas: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("graph.json")).unwrap()).unwrap();
    let frames = atlas["frames"].as_array().unwrap();
    let times: Vec<f64> = frames.iter().map(|f| f["time"].as_f64().unwrap()).collect();
    assert_eq!(
        times,
        [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    );
    let img = rgba(&sheet);
    let cell = |k: u32| {
        let (x, y) = ((k % 6) * 64, (k / 6) * 64);
        image::imageops::crop_imm(&img, x, y, 64, 64).to_image()
    };
    for k in 0..12 {
        assert!(covered(&cell(k), 255) > 100, "cell {k} holds the figure");
    }
    let differ = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0[3] != q.0[3])
            .count()
    };
    assert!(
        differ(&cell(0), &cell(2)) > 20,
        "standing and walking differ"
    );
    assert!(
        differ(&cell(2), &cell(5)) > 20,
        "walking and jumping differ"
    );
    // The second direction replays the graph: its figure at 0 s covers about as much as
    // the first direction's (a mirror-like turn of the same standing pose).
    let (a, b) = (covered(&cell(0), 255) as f64, covered(&cell(6), 255) as f64);
    assert!((a - b).abs() < 0.35 * a, "{a} vs {b}");
    std::fs::remove_dir_all(&d).ok();
    Ok(())
}

fn sinew(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8(out.stderr).unwrap())
}

/// Runs a GPU command; a machine without an adapter is a skip.
fn gpu(args: &[&str]) -> Result<String, Skip> {
    let (ok, err) = sinew(args);
    if !ok && err.contains("no GPU adapter") {
        return Err(Skip(err));
    }
    assert!(ok, "{args:?}: {err}");
    Ok(err)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-render-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn rgba(p: &Path) -> image::RgbaImage {
    image::open(p).unwrap().to_rgba8()
}

/// Pixels whose alpha is at least `a`.
fn covered(img: &image::RgbaImage, a: u8) -> usize {
    img.pixels().filter(|p| p.0[3] >= a).count()
}

fn a_transparent_background_leaves_only_the_figure() -> Outcome {
    let d = temp("alpha");
    let (t, g) = (d.join("t.png"), d.join("g.png"));
    let base = ["render", "--size", "160x160", "--time", "0.3"];
    gpu(&[
        &base[..],
        &["--background", "transparent", "--no-ground", "--out", s(&t)],
    ]
    .concat())?;
    gpu(&[&base[..], &["--background", "transparent", "--out", s(&g)]].concat())?;
    let img = rgba(&t);
    assert_eq!(img.dimensions(), (160, 160));
    // The corners are background: fully transparent.
    for (x, y) in [(0, 0), (159, 0), (0, 159), (159, 159)] {
        assert_eq!(img.get_pixel(x, y).0[3], 0, "corner ({x}, {y})");
    }
    // The figure is opaque and takes a sensible part of the picture; edges are soft.
    let (opaque, any) = (covered(&img, 255), covered(&img, 1));
    let n = 160 * 160;
    assert!(opaque > n / 40 && opaque < n / 2, "{opaque} opaque pixels");
    assert!(any > opaque, "no partly covered edge pixels");
    // With the ground, the floor is opaque too (and covers far more).
    let ground = covered(&rgba(&g), 255);
    assert!(ground > 2 * opaque, "ground {ground} vs figure {opaque}");
    Ok(())
}

fn the_background_colour_and_the_yaw_show() -> Outcome {
    let d = temp("colour");
    let (front, side) = (d.join("front.png"), d.join("side.png"));
    let base = [
        "render",
        "--size",
        "160x160",
        "--time",
        "0",
        "--clip",
        "wave",
        "--no-ground",
        "--pitch",
        "0",
        "--background",
        "#ff8000",
    ];
    gpu(&[&base[..], &["--yaw", "0", "--out", s(&front)]].concat())?;
    gpu(&[&base[..], &["--yaw", "90", "--out", s(&side)]].concat())?;
    let (f, sd) = (rgba(&front), rgba(&side));
    assert_eq!(f.get_pixel(0, 0).0, [255, 128, 0, 255]);
    // The character's width across the picture: from the front its arms reach out, from
    // the side it is a body's depth.
    let width = |img: &image::RgbaImage| {
        let cols: Vec<u32> = (0..img.width())
            .filter(|x| (0..img.height()).any(|y| img.get_pixel(*x, y).0 != [255, 128, 0, 255]))
            .collect();
        cols.last().unwrap() - cols.first().unwrap()
    };
    let (wf, ws) = (width(&f), width(&sd));
    assert!(ws * 3 < wf * 2, "front {wf} px wide, side {ws}");
    Ok(())
}

fn apng_and_png_sequences_hold_every_frame() -> Outcome {
    let d = temp("anim");
    let a = d.join("walk.apng");
    gpu(&[
        "render",
        "--clip",
        "walk",
        "--frames",
        "7",
        "--size",
        "64x64",
        "--background",
        "transparent",
        "--out",
        s(&a),
    ])?;
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&a).unwrap()));
    let mut r = dec.read_info().unwrap();
    let control = r
        .info()
        .animation_control()
        .copied()
        .expect("an acTL chunk");
    assert_eq!(control.num_frames, 7);
    assert_eq!(r.info().color_type, png::ColorType::Rgba);
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let mut frames = Vec::new();
    while let Ok(info) = r.next_frame(&mut buf) {
        frames.push(buf[..info.buffer_size()].to_vec());
    }
    assert_eq!(frames.len(), 7);
    assert!(
        frames.windows(2).any(|w| w[0] != w[1]),
        "the frames are all alike"
    );
    // Alpha survives: the first pixel is transparent.
    assert_eq!(frames[0][3], 0);
    let q = d.join("seq.png");
    let err = gpu(&[
        "render",
        "--frames",
        "4",
        "--sequence",
        "--size",
        "48x48",
        "--out",
        s(&q),
    ])?;
    for k in 0..4 {
        let p = d.join(format!("seq_{k:04}.png"));
        assert_eq!(rgba(&p).dimensions(), (48, 48), "{err}");
    }
    assert!(!d.join("seq_0004.png").exists());
    Ok(())
}

fn a_sheet_atlas_matches_its_pixels() -> Outcome {
    let d = temp("sheet");
    let sheet = d.join("sheet.png");
    let common = [
        "--size",
        "72x72",
        "--background",
        "transparent",
        "--no-ground",
        "--clip",
        "walk",
    ];
    gpu(&[
        &[
            "render",
            "--sheet",
            "3x2",
            "--directions",
            "2",
            "--out",
            s(&sheet),
        ][..],
        &common[..],
    ]
    .concat())?;
    let atlas: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sheet.json")).unwrap()).unwrap();
    let img = rgba(&sheet);
    assert_eq!(atlas["size"], serde_json::json!([216, 144]));
    assert_eq!(img.dimensions(), (216, 144));
    assert_eq!(atlas["directions"], 2);
    let frames = atlas["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 6);
    // Three frames per direction, the second direction turned 180°.
    let dirs: Vec<u64> = frames
        .iter()
        .map(|f| f["direction"].as_u64().unwrap())
        .collect();
    assert_eq!(dirs, [0, 0, 0, 1, 1, 1]);
    for (k, f) in frames.iter().enumerate() {
        let n = |key: &str| f[key].as_f64().unwrap();
        let (x, y, w, h) = (n("x") as u32, n("y") as u32, n("w") as u32, n("h") as u32);
        assert_eq!(
            (x, y, w, h),
            ((k as u32 % 3) * 72, (k as u32 / 3) * 72, 72, 72)
        );
        // The cell is the still drawn at its time with its camera.
        let still = d.join(format!("still{k}.png"));
        let (time, yaw) = (f["time"].to_string(), f["yaw_degrees"].to_string());
        let dist = f["camera"]["distance"].to_string();
        gpu(&[
            &[
                "render",
                "--time",
                &time,
                "--yaw",
                &yaw,
                "--distance",
                &dist,
                "--fit",
                "clip",
                "--out",
                s(&still),
            ][..],
            &common[..],
        ]
        .concat())?;
        let one = rgba(&still);
        let mut worst = 0u8;
        for yy in 0..h {
            for xx in 0..w {
                let (a, b) = (one.get_pixel(xx, yy).0, img.get_pixel(x + xx, y + yy).0);
                for c in 0..4 {
                    worst = worst.max(a[c].abs_diff(b[c]));
                }
            }
        }
        assert!(worst <= 2, "cell {k}: differs from its still by {worst}");
        assert!(covered(&one, 255) > 100, "cell {k} is empty");
    }
    // The two directions differ (front and back).
    let cell = |k: u32| img.view((k % 3) * 72, (k / 3) * 72, 72, 72).to_image();
    assert_ne!(cell(0).as_raw(), cell(3).as_raw());
    Ok(())
}

use image::GenericImageView;

fn wrong_combinations_are_refused_before_drawing() -> Outcome {
    let d = temp("refuse");
    let out = d.join("x.png");
    for (args, says) in [
        (
            vec!["--sheet", "3x3", "--directions", "2"],
            "do not split into 2 directions",
        ),
        (vec!["--directions", "4"], "needs --sheet"),
        (vec!["--sheet", "0x3"], "expected 1 to"),
        (vec!["--background", "mauve-ish"], "#rrggbb"),
        (vec!["--fov", "0"], "--fov 0"),
        (
            vec!["--sheet", "100x100", "--size", "8192x8192"],
            "is a 819200x819200 image: at most 16384 pixels a side",
        ),
        (
            vec!["--fov", "nan"],
            "expected a finite number, found 'nan'",
        ),
        (
            vec!["--distance", "inf"],
            "expected a finite number, found 'inf'",
        ),
        (vec!["--clip", "7"], "clips: [0] walk, [1] wave"),
        (vec!["--sequence", "--sheet", "2x2"], "pick one"),
    ] {
        let (ok, err) = sinew(&[&["render", "--out", s(&out)][..], &args[..]].concat());
        assert!(!ok, "{args:?} was accepted");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    let (ok, err) = sinew(&["render", "--out", s(&d.join("x.webp"))]);
    assert!(!ok && err.contains(".apng"), "{err}");
    // Files beside the output that exist are not replaced without --force.
    let atlas = d.join("mine.json");
    std::fs::write(&atlas, "{\"the user's\": true}").unwrap();
    let (ok, err) = sinew(&["render", "--sheet", "2x1", "--out", s(&d.join("mine.png"))]);
    assert!(!ok && err.contains("mine.json exists"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&atlas).unwrap(),
        "{\"the user's\": true}"
    );
    let frame = d.join("walk_0001.png");
    std::fs::write(&frame, b"mine").unwrap();
    let (ok, err) = sinew(&[
        "render",
        "--sequence",
        "--frames",
        "3",
        "--out",
        s(&d.join("walk.png")),
    ]);
    assert!(!ok && err.contains("walk_0001.png exists"), "{err}");
    assert_eq!(std::fs::read(&frame).unwrap(), b"mine");
    Ok(())
}
