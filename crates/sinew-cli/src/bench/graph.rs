//! The graph figures: each a graph built from the model's clips and updated by one 60 Hz
//! frame per call, then to-root and palettes (as `pose_ns`): one clip state, a cross-fade and
//! an inertialized transition held in progress, a 2D blend space of up to 5 clips with 3
//! active while a transition into it runs, and the graph's own evaluation (parameters,
//! transitions, weights and phases; no sampling).

use std::hint::black_box;

use anyhow::Result;
use glam::Vec2;
use sinew::fade::Ramp;
use sinew::graph::{
    BlendPoint, BlendSpace, Condition, Graph, GraphInstance, GraphLayer, GraphParts, LayerMode,
    Motion, Param, ParamKind, Source, SpaceKind, State, Transition, TransitionBlend,
};
use sinew::{Character, Model, Rig};

use super::median_ns;

/// A transition that stays in progress while it is measured.
const FOREVER: f32 = 1e5;

/// One graph figure: ns per frame, and its ratio to one clip's pose (the `pose_ns` work)
/// measured in alternation with it (the median of the rounds' ratios).
#[derive(Clone, Copy)]
pub(crate) struct Figure {
    pub ns: f64,
    pub over_pose: f64,
}

/// The graph figures.
pub(crate) struct GraphFigures {
    /// One clip state, no transition.
    pub clip: Figure,
    /// A cross-fade between two clips, in progress.
    pub cross_fade: Figure,
    /// An inertialized transition between two clips, in progress.
    pub inertialize: Figure,
    /// A 2D space (up to 5 clips, 3 active) while a cross-fade into it runs; `None` with
    /// fewer than 3 clips.
    pub space: Option<Figure>,
    /// [`GraphInstance::advance`] alone on the space graph (or the cross-fade's), ns.
    pub eval_ns: f64,
}

/// Rounds of a figure measured in alternation with the pose.
const ROUNDS: usize = 5;

/// `f` timed in alternation with one clip's pose of `rig` (a [`Character`] playing clip 0,
/// updated by a 60 Hz frame to its palettes).
fn paired(rig: &Rig, mut f: impl FnMut()) -> Result<Figure> {
    let mut pose = Character::playing(rig, 0, 0.0, 1.0, sinew::LoopMode::Loop)?;
    let mut rounds: Vec<(f64, f64)> = (0..ROUNDS)
        .map(|_| {
            let g = median_ns(&mut f);
            let p = median_ns(|| {
                pose.update(rig, 1.0 / 60.0).unwrap();
                black_box(&pose.palettes);
            });
            (g, g / p)
        })
        .collect();
    rounds.sort_by(|a, b| a.1.total_cmp(&b.1));
    let over_pose = rounds[ROUNDS / 2].1;
    rounds.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Figure {
        ns: rounds[ROUNDS / 2].0,
        over_pose,
    })
}

/// Measures the graph figures of `model` on `rig`.
pub(crate) fn measure(model: &Model, rig: &Rig) -> Result<GraphFigures> {
    let n = model.clips.len();
    let second = 1 % n;
    let clip = frame(rig, &two_states(rig, 0, second, None)?, false)?;
    let fade = two_states(
        rig,
        0,
        second,
        Some(TransitionBlend::CrossFade(Ramp::Smooth)),
    )?;
    let cross_fade = frame(rig, &fade, true)?;
    let inertial = two_states(rig, 0, second, Some(TransitionBlend::Inertialize))?;
    let inertialize = frame(rig, &inertial, true)?;
    let space_graph = if n >= 3 {
        Some(space_graph(rig, n.min(5))?)
    } else {
        None
    };
    let space = match &space_graph {
        Some(g) => Some(frame(rig, g, true)?),
        None => None,
    };
    let eval_ns = eval_ns(rig, space_graph.as_ref().unwrap_or(&fade))?;
    Ok(GraphFigures {
        clip,
        cross_fade,
        inertialize,
        space,
        eval_ns,
    })
}

fn param(name: &str, kind: ParamKind) -> Param {
    Param {
        name: name.into(),
        kind,
        default: 0.0,
    }
}

fn state(name: &str, motion: Motion) -> State {
    State {
        name: name.into(),
        motion,
        speed: 1.0,
        looping: true,
    }
}

/// On trigger `go` (parameter 0): state 0 → state 1, blended by `blend` for ever.
fn go(blend: TransitionBlend) -> Transition {
    Transition {
        from: Source::State(0),
        to: 1,
        conditions: vec![Condition::Trigger { param: 0 }],
        exit_time: None,
        duration: FOREVER,
        blend,
        sync: false,
        priority: 0,
        interruptible: false,
    }
}

fn graph(
    rig: &Rig,
    params: Vec<Param>,
    states: Vec<State>,
    transitions: Vec<Transition>,
) -> Result<Graph> {
    let parts = GraphParts {
        params,
        layers: vec![GraphLayer {
            name: "base".into(),
            mode: LayerMode::Normal,
            weight: 1.0,
            mask: None,
            entry: 0,
            states,
            transitions,
        }],
    };
    Ok(Graph::new(parts, rig)?)
}

/// Clip `a`, and on `go` clip `b` by `blend` (no transition when `None`).
fn two_states(rig: &Rig, a: usize, b: usize, blend: Option<TransitionBlend>) -> Result<Graph> {
    let clip = |animation| Motion::Clip { animation };
    graph(
        rig,
        vec![param("go", ParamKind::Trigger)],
        vec![state("a", clip(a)), state("b", clip(b))],
        blend.map(go).into_iter().collect(),
    )
}

/// Clip 0, and on `go` a 2D space of clips `0..n` at a locomotion layout (centre, forward
/// twice, the sides), entered at a point where three clips blend.
fn space_graph(rig: &Rig, n: usize) -> Result<Graph> {
    let layout = [
        Vec2::ZERO,
        Vec2::new(0.0, 1.4),
        Vec2::new(1.2, 0.0),
        Vec2::new(0.0, 3.5),
        Vec2::new(-1.2, 0.0),
    ];
    let points: Vec<BlendPoint> = (0..n)
        .map(|i| BlendPoint {
            animation: i,
            at: layout[i],
            speed: 1.0,
        })
        .collect();
    let triangles = sinew_offline::triangulate::delaunay(&layout[..n])?;
    let space = Motion::Space(BlendSpace {
        kind: SpaceKind::Triangles {
            params: [1, 2],
            triangles,
        },
        points,
    });
    let mut p = vec![
        param("go", ParamKind::Trigger),
        param("x", ParamKind::Float),
        param("y", ParamKind::Float),
    ];
    p[1].default = 0.3;
    p[2].default = 0.6;
    graph(
        rig,
        p,
        vec![
            state("clip", Motion::Clip { animation: 0 }),
            state("space", space),
        ],
        vec![go(TransitionBlend::CrossFade(Ramp::Smooth))],
    )
}

/// One frame of `g` (update, then to-root and palettes), after `go` when `start`.
fn frame(rig: &Rig, g: &Graph, start: bool) -> Result<Figure> {
    let mut inst = GraphInstance::new(g, rig);
    let mut c = Character::posing_only(rig);
    for _ in 0..3 {
        inst.update(g, rig, 1.0 / 60.0, &mut c.locals)?;
    }
    if start {
        inst.trigger(g, "go")?;
        inst.update(g, rig, 1.0 / 60.0, &mut c.locals)?;
    }
    paired(rig, || {
        inst.update(g, rig, 1.0 / 60.0, &mut c.locals).unwrap();
        c.pose_from_locals(rig).unwrap();
        black_box(&c.palettes);
    })
}

/// [`GraphInstance::advance`] alone, a transition in progress.
fn eval_ns(rig: &Rig, g: &Graph) -> Result<f64> {
    let mut inst = GraphInstance::new(g, rig);
    let mut pose = rig.skeleton().rest.clone();
    inst.update(g, rig, 1.0 / 60.0, &mut pose)?;
    inst.trigger(g, "go")?;
    inst.update(g, rig, 1.0 / 60.0, &mut pose)?;
    Ok(median_ns(|| {
        inst.advance(g, rig, 1.0 / 60.0).unwrap();
        black_box(inst.values());
    }))
}
