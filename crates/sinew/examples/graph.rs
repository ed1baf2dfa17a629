//! Drives a character by an animation graph built in code: a 1D blend space of idle, walk
//! and run by `speed`, and a jump on a trigger, inertialized. Gameplay sets the parameters;
//! each frame the graph's update poses the character and reports what happened.
//!
//! Run: `cargo run -p sinew --example graph`

use glam::Vec2;
use sinew::fade::Ramp;
use sinew::graph::{
    BlendPoint, BlendSpace, Condition, Graph, GraphEventKind, GraphInstance, GraphLayer,
    GraphParts, LayerMode, Motion, Param, ParamKind, Source, SpaceKind, State, Transition,
    TransitionBlend,
};
use sinew::{Character, Rig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = sinew_offline::demo::build();
    let rig = Rig::build(&model)?;
    let clip = |name: &str| model.find_clip(name).ok_or(format!("the demo has {name}"));
    let point = |name: &str, x: f32| -> Result<BlendPoint, String> {
        Ok(BlendPoint {
            animation: clip(name)?,
            at: Vec2::new(x, 0.0),
            speed: 1.0,
        })
    };
    let locomotion = State {
        name: "locomotion".into(),
        motion: Motion::Space(BlendSpace {
            kind: SpaceKind::Linear { param: 0 },
            points: vec![point("idle", 0.0)?, point("walk", 1.4)?, point("run", 3.5)?],
        }),
        speed: 1.0,
        looping: true,
    };
    let jump = State {
        name: "jump".into(),
        motion: Motion::Clip {
            animation: clip("jump")?,
        },
        speed: 1.0,
        looping: false,
    };
    let to = |from, to, conditions, exit_time, blend| Transition {
        from,
        to,
        conditions,
        exit_time,
        duration: 0.2,
        blend,
        sync: false,
        priority: 0,
        interruptible: false,
    };
    let parts = GraphParts {
        params: vec![
            Param {
                name: "speed".into(),
                kind: ParamKind::Float,
                default: 0.0,
            },
            Param {
                name: "jump".into(),
                kind: ParamKind::Trigger,
                default: 0.0,
            },
        ],
        layers: vec![GraphLayer {
            name: "base".into(),
            mode: LayerMode::Normal,
            weight: 1.0,
            mask: None,
            entry: 0,
            states: vec![locomotion, jump],
            transitions: vec![
                to(
                    Source::State(0),
                    1,
                    vec![Condition::Trigger { param: 1 }],
                    None,
                    TransitionBlend::Inertialize,
                ),
                to(
                    Source::State(1),
                    0,
                    vec![],
                    Some(0.95),
                    TransitionBlend::CrossFade(Ramp::Smooth),
                ),
            ],
        }],
    };
    // Built and checked once per rig; one instance per character.
    let graph = Graph::new(parts, &rig)?;
    let mut brain = GraphInstance::new(&graph, &rig);
    let mut hero = Character::posing_only(&rig);
    let head = model.skeleton.find("head").ok_or("the demo has a head")?;
    for frame in 0..=240 {
        let t = frame as f32 / 60.0;
        // Gameplay: speed up over two seconds, jump at 2.5 s.
        brain.set_float(&graph, "speed", (t * 1.75).min(3.5))?;
        if frame == 150 {
            brain.trigger(&graph, "jump")?;
        }
        brain.update(&graph, &rig, 1.0 / 60.0, &mut hero.locals)?;
        hero.pose_from_locals(&rig)?;
        for e in brain.events() {
            if let GraphEventKind::TransitionStarted { from, to, .. } = e.kind {
                let names = &graph.layers()[0].states;
                println!("t = {t:.2} s: {} -> {}", names[from].name, names[to].name);
            }
        }
        if frame % 30 == 0 {
            let current = brain.current_state(0);
            // The blend space's points, by name (a clip state has one entry).
            let blend: Vec<String> = brain
                .blend_weights(0)
                .iter()
                .map(|(p, w)| match current {
                    0 => format!("{} {w:.2}", ["idle", "walk", "run"][p]),
                    _ => format!("jump {w:.2}"),
                })
                .collect();
            let state = &graph.layers()[0].states[current].name;
            println!(
                "t = {t:.2} s: {state} [{}], head at {:.2} m",
                blend.join(", "),
                hero.to_root[head].w_axis.y
            );
        }
    }
    Ok(())
}
