//! `sinew sample`'s formats and bone selection: CSV rows carry the same numbers as the
//! JSON, the text table lists the chosen bones, `--bone` narrows both, and a time past the
//! clip's end says it was clamped; `info` shows the copyright a conversion kept.

use crate::run;
use run::sinew;

use serde_json::Value;

#[test]
fn csv_rows_carry_the_json_numbers() {
    let args = [
        "sample", "--clip", "walk", "--time", "0.25", "--time", "0.6",
    ];
    let (ok, json, err) = sinew(&[&args[..], &["--format", "json"]].concat());
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&json).unwrap();
    let (ok, csv, err) = sinew(&[&args[..], &["--format", "csv"]].concat());
    assert!(ok, "{err}");
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("time,bone,name,parent,tx"));
    let frames = v["frames"].as_array().unwrap();
    let bones = frames[0]["bones"].as_array().unwrap().len();
    assert_eq!(rows.len(), 1 + 2 * bones);
    for (k, row) in rows[1..].iter().enumerate() {
        let (f, b) = (&frames[k / bones], &frames[k / bones]["bones"][k % bones]);
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(
            cells[0].parse::<f64>().unwrap(),
            f["time"].as_f64().unwrap()
        );
        assert_eq!(cells[2], format!("\"{}\"", b["name"].as_str().unwrap()));
        let local = &b["local"];
        let want: Vec<f64> = ["translation", "rotation", "scale"]
            .iter()
            .flat_map(|k| {
                local[k]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
            })
            .collect();
        let got: Vec<f64> = cells[4..14].iter().map(|c| c.parse().unwrap()).collect();
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-6, "row {k}: {got:?} vs {want:?}");
        }
        // The model-space position is the matrix's translation column.
        let m: Vec<f64> = b["model"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let p: Vec<f64> = cells[14..17].iter().map(|c| c.parse().unwrap()).collect();
        assert!(
            (p[0] - m[12]).abs() < 1e-5
                && (p[1] - m[13]).abs() < 1e-5
                && (p[2] - m[14]).abs() < 1e-5
        );
    }
}

#[test]
fn bone_picks_narrow_every_format() {
    let args = [
        "sample", "--clip", "wave", "--time", "0.5", "--bone", "hand_r", "--bone", "hips",
    ];
    let (ok, json, err) = sinew(&[&args[..], &["--json"]].concat());
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&json).unwrap();
    let names: Vec<&str> = v["frames"][0]["bones"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["hand_r", "hips"]);
    assert_eq!(v["frames"][0]["meshes"].as_array().unwrap().len(), 0);
    // Small: the point of picking bones.
    assert!(json.len() < 2000, "{} bytes", json.len());
    let (ok, text, err) = sinew(&[&args[..], &["--format", "text"]].concat());
    assert!(ok, "{err}");
    assert!(text.contains("demo at t = 0.5 s (clip 'wave')"), "{text}");
    assert!(text.contains("position (model space)"), "{text}");
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("hand_r") || l.contains("hips"))
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    // Without a terminal the default stays JSON, for scripts.
    let (_, plain, _) = sinew(&args);
    assert!(plain.starts_with('{'));
    let (ok, _, err) = sinew(&["sample", "--time", "0", "--bone", "nose"]);
    assert!(
        !ok && err.contains("no bone named 'nose'") && err.contains("hips"),
        "{err}"
    );
    let (ok, _, err) = sinew(&["sample", "--time", "0", "--json", "--format", "csv"]);
    assert!(!ok && err.contains("cannot be used with"), "{err}");
}

#[test]
fn a_time_past_the_end_says_it_was_clamped() {
    let (ok, _, err) = sinew(&["sample", "--clip", "walk", "--time", "99", "--bone", "hips"]);
    assert!(ok, "{err}");
    assert!(
        err.contains("--time 99 is outside clip 'walk' (0 to 1 s): clamped")
            && err.contains("last key"),
        "{err}"
    );
    let (_, _, err) = sinew(&[
        "sample", "--clip", "walk", "--time", "0.5", "--bone", "hips",
    ]);
    assert!(!err.contains("clamped"), "{err}");
}

#[test]
fn info_shows_the_copyright_a_conversion_kept() {
    // The demo with an attribution, saved as GLB, converted to M3D (the attribution goes to
    // `<stem>.asset.json`): `info` shows it for both, and `--json` carries it.
    let d = std::env::temp_dir().join(format!("sinew-info-copyright-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let mut m = sinew_offline::demo::build();
    m.asset.copyright = Some("CC-BY 4.0 the sinew tests".into());
    m.asset.extras = Some(r#"{"k":1}"#.into());
    let glb = d.join("demo.glb");
    sinew_formats::save(&m, &glb).unwrap();
    let m3d = d.join("demo.m3d");
    let (ok, _, err) = sinew(&["convert", glb.to_str().unwrap(), m3d.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(d.join("demo.asset.json").is_file(), "{err}");
    for p in [&glb, &m3d] {
        let (ok, text, err) = sinew(&["info", p.to_str().unwrap()]);
        assert!(ok, "{err}");
        assert!(
            text.contains("copyright  CC-BY 4.0 the sinew tests"),
            "{text}"
        );
        let (_, json, _) = sinew(&["info", p.to_str().unwrap(), "--json"]);
        let v: Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["copyright"], "CC-BY 4.0 the sinew tests");
        assert_eq!(v["extras"]["k"], 1);
    }
    let _ = std::fs::remove_dir_all(&d);
}
