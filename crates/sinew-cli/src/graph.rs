//! `sinew graph check` and the graph playback `sample --graph` and `render --graph` share:
//! a graph and an optional drive played at a fixed step up to each asked time.

use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;
use sinew::graph::{
    Condition, Graph, GraphEvent, GraphEventKind, GraphInstance, LayerMode, Motion, Source,
    SpaceKind, TransitionBlend,
};
use sinew::{Model, Rig, Transform};
use sinew_formats::graph_file::{self, Drive};

/// Longest a graph is played (a day: 5 million updates at 60 Hz).
pub const MAX_PLAY_SECONDS: f64 = 86_400.0;

/// `--graph demo` / `--drive demo`: the demo character's built-in locomotion graph and drive.
const BUILT_IN: &str = "demo";

/// Loads `--graph` for `model` (additive layers' clips added to `rig`).
pub fn load_graph(path: &Path, model: &Model, rig: &mut Rig) -> Result<Graph> {
    if path == Path::new(BUILT_IN) && !path.exists() {
        let g = graph_file::parse(
            "demo graph",
            graph_file::DEMO_LOCOMOTION.as_bytes(),
            model,
            rig,
        )
        .context("the built-in demo graph is for the demo character (no MODEL)")?;
        return Ok(g);
    }
    Ok(graph_file::load(path, model, rig)?)
}

/// Loads `--drive` for `graph` (none: the parameters keep their defaults).
pub fn load_drive(path: Option<&Path>, graph: &Graph) -> Result<Drive> {
    Ok(match path {
        None => Drive::default(),
        Some(p) if p == Path::new(BUILT_IN) && !p.exists() => {
            graph_file::parse_drive("demo drive", graph_file::DEMO_DRIVE.as_bytes(), graph)?
        }
        Some(p) => graph_file::load_drive(p, graph)?,
    })
}

/// A graph played from time 0 by fixed steps, its drive applied on the way.
#[derive(Clone)]
pub struct Playback {
    pub graph: Graph,
    pub instance: GraphInstance,
    drive: Drive,
    step: f64,
    time: f64,
    started: bool,
    /// Events since the last [`Playback::take_events`].
    events: Vec<GraphEvent>,
}

impl Playback {
    pub fn new(graph: Graph, drive: Drive, rig: &Rig, fps: f32) -> Self {
        let instance = GraphInstance::new(&graph, rig);
        Self {
            graph,
            instance,
            drive,
            step: 1.0 / fps as f64,
            time: 0.0,
            started: false,
            events: Vec::new(),
        }
    }

    /// Seconds played.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Plays on to `t` (no change when `t` is not later) by steps of at most one frame,
    /// writing the pose into `locals`.
    pub fn play_to(&mut self, rig: &Rig, t: f64, locals: &mut [Transform]) -> Result<()> {
        if t.is_nan() || t > MAX_PLAY_SECONDS {
            anyhow::bail!(
                "{t} s: a graph is played from 0 by steps of {} s, up to {MAX_PLAY_SECONDS} s",
                self.step
            );
        }
        if !self.started {
            self.started = true;
            self.drive.apply_until(&self.graph, &mut self.instance, 0.0);
            self.instance.update(&self.graph, rig, 0.0, locals)?;
            self.events.extend_from_slice(self.instance.events());
        }
        while self.time < t {
            let dt = (t - self.time).min(self.step);
            self.time = if dt < self.step { t } else { self.time + dt };
            self.drive
                .apply_until(&self.graph, &mut self.instance, self.time);
            self.instance.update(&self.graph, rig, dt as f32, locals)?;
            self.events.extend_from_slice(self.instance.events());
        }
        Ok(())
    }

    /// The events since the last call.
    pub fn take_events(&mut self) -> Vec<GraphEvent> {
        std::mem::take(&mut self.events)
    }
}

/// What a frame of `sample --graph` reports about the graph.
#[derive(Serialize)]
pub struct GraphFrame {
    pub parameters: serde_json::Map<String, serde_json::Value>,
    pub layers: Vec<LayerFrame>,
    pub events: Vec<EventOut>,
}

#[derive(Serialize)]
pub struct LayerFrame {
    pub name: String,
    pub state: String,
    pub active: Vec<ActiveOut>,
    pub transition: Option<TransitionOut>,
}

#[derive(Serialize)]
pub struct ActiveOut {
    pub state: String,
    pub weight: f32,
    pub phase: f32,
    /// The current state's blend: clip names and weights.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub blend: Vec<(String, f32)>,
}

#[derive(Serialize)]
pub struct TransitionOut {
    pub from: String,
    pub to: String,
    pub progress: f32,
}

#[derive(Serialize)]
pub struct EventOut {
    pub layer: usize,
    pub event: &'static str,
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weight: Option<f32>,
}

/// The graph's state after the last update, with `events`, for a sampled frame.
pub fn frame(p: &Playback, model: &Model, rig: &Rig, events: &[GraphEvent]) -> GraphFrame {
    let g = &p.graph;
    let i = &p.instance;
    let parameters = (g.params().iter().zip(i.values()))
        .map(|(par, &v)| {
            let value = match par.kind {
                sinew::graph::ParamKind::Float => serde_json::json!(v),
                _ => serde_json::json!(v != 0.0),
            };
            (par.name.clone(), value)
        })
        .collect();
    let layers = (g.layers().iter().enumerate())
        .map(|(li, l)| {
            let current = i.current_state(li);
            let blend: Vec<(String, f32)> = i
                .blend_weights(li)
                .iter()
                .map(|(pt, w)| (clip_of(model, rig, &l.states[current].motion, pt), w))
                .collect();
            LayerFrame {
                name: l.name.clone(),
                state: l.states[current].name.clone(),
                active: i
                    .active_states(li)
                    .map(|(s, w, ph)| ActiveOut {
                        state: l.states[s].name.clone(),
                        weight: w,
                        phase: ph,
                        blend: if s == current {
                            blend.clone()
                        } else {
                            Vec::new()
                        },
                    })
                    .collect(),
                transition: i.transition(li).map(|t| TransitionOut {
                    from: l.states[t.from].name.clone(),
                    to: l.states[t.to].name.clone(),
                    progress: t.progress(),
                }),
            }
        })
        .collect();
    GraphFrame {
        parameters,
        layers,
        events: events.iter().map(|e| event_out(g, rig, e)).collect(),
    }
}

/// The name of the clip at blend entry `point` of a state's motion.
fn clip_of(model: &Model, rig: &Rig, m: &Motion, point: usize) -> String {
    let a = match m {
        Motion::Clip { animation } => *animation,
        Motion::Space(bs) => bs.points[point].animation,
    };
    (rig.animations().get(a).map(|x| x.name.clone()))
        .or_else(|| model.clips.get(a).map(|c| c.name.clone()))
        .unwrap_or_default()
}

fn event_out(g: &Graph, rig: &Rig, e: &GraphEvent) -> EventOut {
    let states = &g.layers()[e.layer].states;
    let (event, name, weight) = match e.kind {
        GraphEventKind::StateEntered { state } => {
            ("state_entered", states[state].name.clone(), None)
        }
        GraphEventKind::StateLeft { state } => ("state_left", states[state].name.clone(), None),
        GraphEventKind::TransitionStarted { from, to, .. } => (
            "transition_started",
            format!("{} -> {}", states[from].name, states[to].name),
            None,
        ),
        GraphEventKind::TransitionFinished { transition } => {
            let t = &g.layers()[e.layer].transitions[transition];
            (
                "transition_finished",
                format!("-> {}", states[t.to].name),
                None,
            )
        }
        GraphEventKind::Marker {
            animation, marker, ..
        } => {
            let name = (rig.animations().get(animation))
                .and_then(|a| a.markers.get(marker))
                .map_or_else(String::new, |m| m.name.clone());
            ("marker", name, Some(e.weight))
        }
    };
    EventOut {
        layer: e.layer,
        event,
        name,
        weight,
    }
}

/// `sinew graph check G.json [MODEL] [--json]`: builds the graph for the model and prints
/// it (parameters, layers, states, transitions), or the first error at its JSON path.
pub fn check(graph: &Path, model_path: Option<&Path>, json: bool) -> Result<()> {
    let (model, mut rig) = crate::load::load_rig(model_path)?;
    let g = load_graph(graph, &model, &mut rig)?;
    let summary = describe(&g, &model, &rig);
    if json {
        println!("{}", serde_json::to_string(&summary)?);
        return Ok(());
    }
    println!(
        "{}: a valid graph for {}",
        graph.display(),
        crate::load::model_name(model_path)
    );
    for p in &summary.parameters {
        println!("  parameter {} ({}, default {})", p.name, p.kind, p.default);
    }
    for l in &summary.layers {
        println!(
            "  layer '{}' ({}, weight {}{}), entry '{}'",
            l.name,
            l.mode,
            l.weight,
            if l.masked { ", masked" } else { "" },
            l.entry
        );
        for s in &l.states {
            println!("    state '{}': {}", s.name, s.plays);
        }
        for t in &l.transitions {
            println!("    {t}");
        }
    }
    Ok(())
}

#[derive(Serialize)]
struct Summary {
    parameters: Vec<ParamOut>,
    layers: Vec<LayerOut>,
}

#[derive(Serialize)]
struct ParamOut {
    name: String,
    kind: &'static str,
    default: f32,
}

#[derive(Serialize)]
struct LayerOut {
    name: String,
    mode: &'static str,
    weight: f32,
    masked: bool,
    entry: String,
    states: Vec<StateOut>,
    transitions: Vec<String>,
}

#[derive(Serialize)]
struct StateOut {
    name: String,
    plays: String,
}

fn describe(g: &Graph, model: &Model, rig: &Rig) -> Summary {
    let parameters = (g.params().iter())
        .map(|p| ParamOut {
            name: p.name.clone(),
            kind: match p.kind {
                sinew::graph::ParamKind::Float => "float",
                sinew::graph::ParamKind::Bool => "bool",
                sinew::graph::ParamKind::Trigger => "trigger",
            },
            default: p.default,
        })
        .collect();
    let layers = (g.layers().iter())
        .map(|l| LayerOut {
            name: l.name.clone(),
            mode: if l.mode == LayerMode::Additive {
                "additive"
            } else {
                "normal"
            },
            weight: l.weight,
            masked: l.mask.is_some(),
            entry: l.states[l.entry].name.clone(),
            states: (l.states.iter())
                .map(|s| StateOut {
                    name: s.name.clone(),
                    plays: plays(g, model, rig, s),
                })
                .collect(),
            transitions: (l.transitions.iter())
                .map(|t| transition_text(g, l, t))
                .collect(),
        })
        .collect();
    Summary { parameters, layers }
}

fn plays(_g: &Graph, model: &Model, rig: &Rig, s: &sinew::graph::State) -> String {
    let how = format!(
        "speed {}{}",
        s.speed,
        if s.looping { ", loops" } else { ", once" }
    );
    match &s.motion {
        Motion::Clip { .. } => format!("clip '{}' ({how})", clip_of(model, rig, &s.motion, 0)),
        Motion::Space(bs) => {
            let kind = match bs.kind {
                SpaceKind::Linear { .. } => "1D blend space".to_string(),
                SpaceKind::Triangles { ref triangles, .. } => {
                    format!("2D blend space, {} triangles", triangles.len())
                }
                SpaceKind::Directional { .. } => "directional blend space".to_string(),
            };
            let points: Vec<String> = (bs.points.iter().enumerate())
                .map(|(i, p)| {
                    let at = if matches!(bs.kind, SpaceKind::Linear { .. }) {
                        format!("{}", p.at.x)
                    } else {
                        format!("[{}, {}]", p.at.x, p.at.y)
                    };
                    format!("'{}' at {at}", clip_of(model, rig, &s.motion, i))
                })
                .collect();
            format!("{kind} of {} ({how})", points.join(", "))
        }
    }
}

fn transition_text(
    g: &Graph,
    l: &sinew::graph::GraphLayer,
    t: &sinew::graph::Transition,
) -> String {
    let name = |s: usize| l.states[s].name.as_str();
    let from = match t.from {
        Source::Any => "*".to_string(),
        Source::State(s) => name(s).to_string(),
        Source::Group { first, end } => format!("any of {}..{}", name(first), name(end - 1)),
    };
    let param = |p: usize| g.params()[p].name.as_str();
    let mut when: Vec<String> = (t.conditions.iter())
        .map(|c| match *c {
            Condition::Compare {
                param: p,
                op,
                value,
            } => format!("{} {} {value}", param(p), op.symbol()),
            Condition::Bool {
                param: p,
                value: true,
            } => param(p).to_string(),
            Condition::Bool {
                param: p,
                value: false,
            } => format!("!{}", param(p)),
            Condition::Trigger { param: p } => param(p).to_string(),
        })
        .collect();
    if let Some(e) = t.exit_time {
        when.push(format!("exit time {e}"));
    }
    let blend = match t.blend {
        TransitionBlend::CrossFade(r) => format!("cross-fade ({r:?})"),
        TransitionBlend::Inertialize => "inertialize".into(),
    };
    format!(
        "{from} -> {} when {} ({blend} {} s{}{}, priority {})",
        name(t.to),
        when.join(" and "),
        t.duration,
        if t.sync { ", synced" } else { "" },
        if t.interruptible {
            ", interruptible"
        } else {
            ""
        },
        t.priority
    )
}
