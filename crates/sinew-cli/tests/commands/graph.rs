//! `sinew graph check` and `sample --graph --drive`: the demo's graph printed, played by its
//! drive through every state with the transitions and events it reports, the pose at a
//! blend-space point equal to that clip's own `sample`, and bad graphs refused at their JSON
//! path.

use std::path::PathBuf;

use serde_json::Value;
use sinew_reference::harness::{self, Outcome};

use crate::run::sinew;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "graph_check_prints_the_demo_graph",
        graph_check_prints_the_demo_graph,
    ),
    (
        "sample_plays_a_graph_by_its_drive",
        sample_plays_a_graph_by_its_drive,
    ),
    (
        "graph_pose_at_a_point_is_that_clip",
        graph_pose_at_a_point_is_that_clip,
    ),
    (
        "bad_graphs_are_refused_with_their_path",
        bad_graphs_are_refused_with_their_path,
    ),
];

fn graph_check_prints_the_demo_graph() -> Outcome {
    let (ok, out, err) = sinew(&["graph", "check", "demo"]);
    assert!(ok, "{err}");
    assert!(out.contains("a valid graph for demo"), "{out}");
    assert!(
        out.contains("state 'move': 2D blend space, 4 triangles"),
        "{out}"
    );
    assert!(
        out.contains("* -> jump when jump (inertialize 0.2 s"),
        "{out}"
    );
    let (ok, out, err) = sinew(&["graph", "check", "demo", "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["layers"][0]["entry"], "move");
    assert_eq!(v["parameters"].as_array().unwrap().len(), 4);
    Ok(())
}

fn frames(args: &[&str]) -> Vec<Value> {
    let (ok, out, err) = sinew(args);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    v["frames"].as_array().unwrap().clone()
}

fn sample_plays_a_graph_by_its_drive() -> Outcome {
    let times = ["0.5", "1.8", "3.2", "4.1", "4.3", "6.0", "7.9"];
    let mut args = vec![
        "sample", "--graph", "demo", "--drive", "demo", "--bone", "hips", "--json",
    ];
    for t in &times {
        args.extend(["--time", t]);
    }
    let f = frames(&args);
    assert_eq!(f.len(), times.len());
    let state = |i: usize| {
        f[i]["graph"]["layers"][0]["state"]
            .as_str()
            .unwrap()
            .to_string()
    };
    let states: Vec<String> = (0..f.len()).map(state).collect();
    assert_eq!(
        states,
        ["move", "move", "move", "jump", "jump", "move", "wave"]
    );
    // Speed 0 → idle; 1.4 → walk; 3.5 → run: the blend at those times.
    let blend = |i: usize| f[i]["graph"]["layers"][0]["active"][0]["blend"].clone();
    assert_eq!(blend(0), serde_json::json!([["idle", 1.0]]));
    assert_eq!(blend(1), serde_json::json!([["walk", 1.0]]));
    assert_eq!(blend(2), serde_json::json!([["run", 1.0]]));
    // The jump's trigger at 4 s: inertialized over 0.2 s, so at 4.1 s the transition runs.
    let t = &f[3]["graph"]["layers"][0]["transition"];
    assert_eq!(
        (t["from"].as_str(), t["to"].as_str()),
        (Some("move"), Some("jump"))
    );
    let progress = t["progress"].as_f64().unwrap();
    assert!((0.4..0.6).contains(&progress), "{progress}");
    let events: Vec<String> = f[3]["graph"]["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            format!(
                "{} {}",
                e["event"].as_str().unwrap(),
                e["name"].as_str().unwrap()
            )
        })
        .collect();
    assert!(
        events.contains(&"transition_started move -> jump".to_string()),
        "{events:?}"
    );
    assert!(
        events.contains(&"state_entered jump".to_string()),
        "{events:?}"
    );
    assert!(f[4]["graph"]["layers"][0]["transition"].is_null());
    // Parameters as the drive left them.
    assert_eq!(f[6]["graph"]["parameters"]["speed"].as_f64(), Some(0.0));
    assert_eq!(f[2]["graph"]["parameters"]["speed"].as_f64(), Some(3.5));
    Ok(())
}

/// With speed 1.4 (the walk's point) from the start, the graph plays the walk: at 0.25 s
/// the bones are `sample --clip walk --time 0.25`'s.
fn graph_pose_at_a_point_is_that_clip() -> Outcome {
    let dir = std::env::temp_dir().join(format!("sinew-graph-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let drive = dir.join("walk.json");
    std::fs::write(&drive, r#"[{"t": 0, "set": {"speed": 1.4}}]"#).unwrap();
    let g = frames(&[
        "sample",
        "--graph",
        "demo",
        "--drive",
        drive.to_str().unwrap(),
        "--time",
        "0.25",
        "--fps",
        "100",
        "--json",
    ]);
    let c = frames(&["sample", "--clip", "walk", "--time", "0.25", "--json"]);
    for (a, b) in g[0]["bones"]
        .as_array()
        .unwrap()
        .iter()
        .zip(c[0]["bones"].as_array().unwrap())
    {
        for k in ["translation", "rotation"] {
            let (x, y) = (&a["local"][k], &b["local"][k]);
            for (p, q) in x.as_array().unwrap().iter().zip(y.as_array().unwrap()) {
                let d = (p.as_f64().unwrap() - q.as_f64().unwrap()).abs();
                assert!(d < 1e-4, "{}: {k} {x} vs {y}", a["name"]);
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

fn bad_graphs_are_refused_with_their_path() -> Outcome {
    let corpus =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../sinew-formats/tests/malformed_graph");
    let bad = corpus.join("unknown_clip.json");
    let (ok, _, err) = sinew(&["graph", "check", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains(
            "unknown_clip.json: states.run.blend_space.points[2].clip: no clip named 'Runn'"
        ),
        "{err}"
    );
    let (ok, _, err) = sinew(&["sample", "--graph", bad.to_str().unwrap(), "--time", "1"]);
    assert!(!ok && err.contains("no clip named 'Runn'"), "{err}");
    let (ok, _, err) = sinew(&["sample", "--graph", "demo", "--clip", "walk", "--time", "1"]);
    assert!(!ok && err.contains("cannot be used with"), "{err}");
    let (ok, _, err) = sinew(&["sample", "--graph", "demo", "--time", "-1"]);
    assert!(!ok && err.contains("times are >= 0"), "{err}");
    let (ok, _, err) = sinew(&["graph", "check", "no-such-graph.json"]);
    assert!(!ok && err.contains("no-such-graph.json"), "{err}");
    Ok(())
}
