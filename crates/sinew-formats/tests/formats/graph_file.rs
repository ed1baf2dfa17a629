//! Graph and drive files: the malformed corpus (`tests/malformed_graph`) refused with the
//! JSON path or line and column of what is wrong and the expected message, nothing
//! panicking; the shipped demo graph and its drive; the file's syntax (conditions, nested
//! machines, additive and masked layers) against what the runtime graph holds.

use std::path::PathBuf;

use sinew::Rig;
use sinew::graph::{
    Compare, Condition, GraphInstance, LayerMode, Motion, Source, SpaceKind, TransitionBlend,
};
use sinew_formats::graph_file::{self, GraphFileError};
use sinew_offline::demo;

use crate::corpus;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed_graph")
}

fn parse(json: &str) -> Result<sinew::graph::Graph, GraphFileError> {
    let model = demo::build();
    let mut rig = Rig::build(&model).unwrap();
    graph_file::parse("graph.json", json.as_bytes(), &model, &mut rig)
}

#[test]
fn every_malformed_graph_file_gets_a_located_error() {
    let model = demo::build();
    let mut checked = 0;
    for (name, place, fragment) in corpus::expected(&dir()) {
        let path = dir().join(&name);
        let mut rig = Rig::build(&model).unwrap();
        let (err, _) = corpus::refused(&name, || graph_file::load(&path, &model, &mut rig));
        let msg = err.to_string();
        let located = if place.contains(':') {
            format!("{}:{place}: ", path.display())
        } else {
            format!("{}: {place}: ", path.display())
        };
        assert!(
            msg.starts_with(&located),
            "{name}: expected it at '{located}': {msg}"
        );
        assert!(
            msg.contains(&fragment),
            "{name}: expected '{fragment}' in: {msg}"
        );
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} cases in EXPECTED");
    assert_eq!(
        corpus::files(&dir(), "json", &[]),
        checked,
        "every corpus file has an expectation"
    );
}

#[test]
fn the_issue_example_reads_as_documented() {
    let err = parse(
        r#"{"parameters": {"speed": "float"}, "entry": "run",
            "states": {"run": {"blend_space": {"type": "1d", "parameter": "speed", "points": [
              {"at": 0, "clip": "idle"}, {"at": 1, "clip": "walk"}, {"at": 2, "clip": "Runn"}]}}}}"#,
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with("graph.json: states.run.blend_space.points[2].clip: no clip named 'Runn' (clips: 'walk', 'wave'"),
        "{msg}"
    );
}

#[test]
fn the_demo_graph_and_drive_build_for_the_demo() {
    let model = demo::build();
    let mut rig = Rig::build(&model).unwrap();
    let g = graph_file::parse(
        "demo",
        graph_file::DEMO_LOCOMOTION.as_bytes(),
        &model,
        &mut rig,
    )
    .unwrap();
    let l = &g.layers()[0];
    let names: Vec<&str> = l.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["jump", "move", "wave"]);
    assert_eq!(l.states[l.entry].name, "move");
    let Motion::Space(bs) = &l.states[1].motion else {
        panic!("move is a blend space")
    };
    assert!(matches!(&bs.kind, SpaceKind::Triangles { triangles, .. } if triangles.len() == 4));
    // The jump transition has the highest priority, so it is tried first.
    assert_eq!(l.transitions[0].blend, TransitionBlend::Inertialize);
    assert_eq!(l.transitions[0].from, Source::Any);
    let mut drive =
        graph_file::parse_drive("drive", graph_file::DEMO_DRIVE.as_bytes(), &g).unwrap();
    assert!(drive.steps.windows(2).all(|w| w[0].t <= w[1].t));
    let mut inst = GraphInstance::new(&g, &rig);
    let mut pose = model.skeleton.rest.clone();
    let mut visited = std::collections::BTreeSet::new();
    for k in 0..=600 {
        drive.apply_until(&g, &mut inst, k as f64 / 60.0);
        inst.update(&g, &rig, 1.0 / 60.0, &mut pose).unwrap();
        visited.insert(l.states[inst.current_state(0)].name.clone());
        assert!(
            pose.iter()
                .all(|t| t.translation.is_finite() && t.rotation.is_finite())
        );
    }
    assert_eq!(
        visited.into_iter().collect::<Vec<_>>(),
        ["jump", "move", "wave"]
    );
}

#[test]
fn conditions_read_as_written() {
    let g = parse(
        r#"{"parameters": {"speed": {"type": "float", "default": 1.5}, "on": {"type": "bool", "default": true}, "go": "trigger"},
            "entry": "a", "states": {"a": {"clip": "walk"}, "b": {"clip": "run"}},
            "transitions": [{"from": "a", "to": "b", "when": ["speed >= 2", "speed!=3.5", "on", "!on", "on == false", "go"]}]}"#,
    )
    .unwrap();
    assert_eq!(g.params()[g.param("speed").unwrap()].default, 1.5);
    assert_eq!(g.params()[g.param("on").unwrap()].default, 1.0);
    let (s, on, go) = (
        g.param("speed").unwrap(),
        g.param("on").unwrap(),
        g.param("go").unwrap(),
    );
    assert_eq!(
        g.layers()[0].transitions[0].conditions,
        [
            Condition::Compare {
                param: s,
                op: Compare::GreaterEq,
                value: 2.0
            },
            Condition::Compare {
                param: s,
                op: Compare::NotEqual,
                value: 3.5
            },
            Condition::Bool {
                param: on,
                value: true
            },
            Condition::Bool {
                param: on,
                value: false
            },
            Condition::Bool {
                param: on,
                value: false
            },
            Condition::Trigger { param: go },
        ]
    );
    let t = &g.layers()[0].transitions[0];
    assert_eq!(
        (t.duration, t.blend, t.sync, t.priority),
        (
            graph_file::DEFAULT_DURATION,
            TransitionBlend::CrossFade(sinew::fade::Ramp::Smooth),
            false,
            0
        )
    );
}

#[test]
fn nested_machines_are_flattened_with_their_entries_and_groups() {
    let g = parse(
        r#"{"parameters": {"go": "trigger", "land": "trigger"}, "entry": "ground",
            "states": {"ground": {"clip": "walk"},
                       "air": {"machine": {"entry": "rise", "states": {"rise": {"clip": "jump", "loop": false}, "fall": {"clip": "idle"}},
                                           "transitions": [{"from": "rise", "to": "fall", "exit_time": 1}, {"from": "*", "to": "rise", "when": ["go"]}]}}},
            "transitions": [{"from": "ground", "to": "air", "when": ["go"]}, {"from": "air", "to": "ground", "when": ["land"]}]}"#,
    )
    .unwrap();
    let l = &g.layers()[0];
    let names: Vec<&str> = l.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["air/fall", "air/rise", "ground"]);
    let (fall, rise, ground) = (0, 1, 2);
    let find = |from: Source, to: usize| l.transitions.iter().any(|t| t.from == from && t.to == to);
    // Into the machine: its entry. Out of it: from any of its states.
    assert!(find(Source::State(ground), rise));
    assert!(find(
        Source::Group {
            first: fall,
            end: rise + 1
        },
        ground
    ));
    assert!(find(Source::State(rise), fall));
    // The outer machine's transitions come first (tried first at equal priority).
    assert_eq!(l.transitions[0].from, Source::State(ground));
    assert_eq!(l.transitions[1].to, ground);
    // "*" inside the machine: any of its own states.
    assert!(find(
        Source::Group {
            first: fall,
            end: rise + 1
        },
        rise
    ));
    // Played: go → rise → (exit) fall → land → ground.
    let model = demo::build();
    let mut rig = Rig::build(&model).unwrap();
    let g = graph_file::parse(
        "g.json",
        br#"{"parameters": {"go": "trigger", "land": "trigger"}, "entry": "ground",
            "states": {"ground": {"clip": "walk"},
                       "air": {"machine": {"entry": "rise", "states": {"rise": {"clip": "jump", "loop": false}, "fall": {"clip": "idle"}},
                                           "transitions": [{"from": "rise", "to": "fall", "exit_time": 1, "duration": 0}]}}},
            "transitions": [{"from": "ground", "to": "air", "when": ["go"], "duration": 0}, {"from": "air", "to": "ground", "when": ["land"], "duration": 0}]}"#,
        &model,
        &mut rig,
    )
    .unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    let mut pose = model.skeleton.rest.clone();
    let name = |inst: &GraphInstance| g.layers()[0].states[inst.current_state(0)].name.clone();
    inst.trigger(&g, "go").unwrap();
    inst.update(&g, &rig, 0.1, &mut pose).unwrap();
    assert_eq!(name(&inst), "air/rise");
    for _ in 0..12 {
        inst.update(&g, &rig, 0.1, &mut pose).unwrap();
    }
    assert_eq!(name(&inst), "air/fall", "the 1.2 s jump ended");
    inst.trigger(&g, "land").unwrap();
    inst.update(&g, &rig, 0.1, &mut pose).unwrap();
    assert_eq!(name(&inst), "ground");
}

#[test]
fn additive_and_masked_layers_are_built() {
    let model = demo::build();
    let mut rig = Rig::build(&model).unwrap();
    let before = rig.animations().len();
    let g = graph_file::parse(
        "g.json",
        br#"{"entry": "walk", "states": {"walk": {"clip": "walk"}},
             "layers": [{"name": "upper", "mask": {"default": 0, "bones": {"spine": 1}}, "entry": "wave", "states": {"wave": {"clip": "wave"}}},
                        {"name": "breath", "mode": "additive", "weight": 0.5, "entry": "idle", "states": {"idle": {"clip": "idle"}, "again": {"clip": "idle"}}}]}"#,
        &model,
        &mut rig,
    )
    .unwrap();
    // One additive animation for the idle, shared by both states that play it.
    assert_eq!(rig.animations().len(), before + 1);
    let [base, upper, breath] = g.layers() else {
        panic!("three layers")
    };
    assert_eq!(
        (base.mode, upper.mode, breath.mode),
        (LayerMode::Normal, LayerMode::Normal, LayerMode::Additive)
    );
    let mask = upper.mask.as_ref().unwrap();
    let spine = model.skeleton.find("spine").unwrap();
    let thigh = model.skeleton.find("thigh_l").unwrap();
    assert_eq!((mask[spine], mask[thigh]), (1.0, 0.0));
    let Motion::Clip { animation } = breath.states[0].motion else {
        panic!()
    };
    assert!(rig.is_additive(animation));
    let mut inst = GraphInstance::new(&g, &rig);
    let mut pose = model.skeleton.rest.clone();
    inst.update(&g, &rig, 0.3, &mut pose).unwrap();
    assert!(pose.iter().all(|t| t.rotation.is_finite()));
}

#[test]
fn drive_files_are_resolved_against_the_graph() {
    let g = parse(r#"{"parameters": {"speed": "float", "on": "bool", "go": "trigger"}, "entry": "a", "states": {"a": {"clip": "walk"}}}"#).unwrap();
    let d = graph_file::parse_drive(
        "d.json",
        br#"[{"t": 2, "trigger": ["go"]}, {"t": 0, "set": {"speed": 1.5, "on": true}}, {"t": 1, "trigger": "go"}]"#,
        &g,
    )
    .unwrap();
    let times: Vec<f64> = d.steps.iter().map(|s| s.t).collect();
    assert_eq!(times, [0.0, 1.0, 2.0]);
    assert_eq!(
        d.steps[0].set,
        [
            (g.param("on").unwrap(), 1.0),
            (g.param("speed").unwrap(), 1.5)
        ]
    );
    for (bad, fragment) in [
        (
            r#"[{"t": 0, "set": {"sped": 1}}]"#,
            "[0].set.sped: no parameter named 'sped'",
        ),
        (
            r#"[{"t": 0, "set": {"on": 3}}]"#,
            "[0].set.on: 3: expected true or false",
        ),
        (
            r#"[{"t": 0, "set": {"go": 1}}]"#,
            "[0].set.go: 'go' is a Trigger parameter",
        ),
        (r#"[{"t": -1}]"#, "[0].t: -1: expected a time >= 0"),
        (
            r#"[{"t": 0, "trigger": "speed"}]"#,
            "[0].trigger: 'speed' is a Float parameter",
        ),
        (r#"{"t": 0}"#, "d.json:1:1: invalid type: map"),
    ] {
        let msg = graph_file::parse_drive("d.json", bad.as_bytes(), &g)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(fragment),
            "{bad}: expected '{fragment}' in {msg}"
        );
    }
}

/// The graph file example of `docs/graph.md` builds for the demo, as written there.
#[test]
fn the_documented_example_builds() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/graph.md"))
        .unwrap();
    let start = doc
        .find("## The graph file\n\n```json\n")
        .expect("the example's heading")
        + "## The graph file\n\n```json\n".len();
    let json = &doc[start..start + doc[start..].find("```").unwrap()];
    let g = parse(json).unwrap();
    let names: Vec<&str> = g.layers()[0]
        .states
        .iter()
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(names, ["air/fall", "air/rise", "move"]);
    assert_eq!(g.layers()[1].name, "upper");
}
