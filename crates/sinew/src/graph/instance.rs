//! One character's graph state: parameter values, each layer's active states (with their
//! phases and fade weights), the transition in progress, the inertialization offsets, and
//! the events of the last update. Made once per character; updates allocate nothing.

use glam::Vec2;

use super::def::{Condition, GraphLayer, LayerMode, Motion, ParamKind, State, TransitionBlend};
use super::inertia::JointOffset;
use super::space::{MAX_ACTIVE, Weights};
use super::{Graph, GraphError, MAX_ACTIVE_STATES, MAX_GRAPH_EVENTS, MAX_GRAPH_LAYERS};
use crate::blend::{DEFAULT_THRESHOLD, Layer, blend_layers};
use crate::error::{JobError, check_len};
use crate::events::marker_passes;
use crate::fade::Fade;
use crate::player::{LoopMode, Player, Step};
use crate::rig::{Rig, RigId};
use crate::root_motion::{Motion as Travel, MotionSum, RootMotion};
use crate::sample::Cursor;
use crate::transform::Transform;

/// Event room reserved up front (it grows, up to [`MAX_GRAPH_EVENTS`], only when an update
/// reports more at once).
const EVENTS_RESERVED: usize = 32;

/// Scratch poses of an instance: the clips of two blended states, each blending the most a
/// space blends, are blended in one pass.
const SCRATCH: usize = 2 * MAX_ACTIVE;

/// What happened in a layer during an update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraphEventKind {
    /// A state started playing.
    StateEntered {
        /// State index in the layer.
        state: usize,
    },
    /// A state stopped playing (its fade-out ended, or an inertialized transition left it).
    StateLeft {
        /// State index in the layer.
        state: usize,
    },
    /// A transition was taken.
    TransitionStarted {
        /// Transition index in the layer (in the order they are tried).
        transition: usize,
        /// The state it left.
        from: usize,
        /// The state it went to.
        to: usize,
    },
    /// A transition's blend ended.
    TransitionFinished {
        /// Transition index in the layer.
        transition: usize,
    },
    /// Playback passed a marker of an animation a state blends.
    Marker {
        /// State index in the layer.
        state: usize,
        /// Animation index in the rig.
        animation: usize,
        /// Marker index in the animation.
        marker: usize,
    },
}

/// One event of an update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphEvent {
    /// Layer index.
    pub layer: usize,
    /// What happened.
    pub kind: GraphEventKind,
    /// The weight of what it happened to (a marker's animation in the blend), for filtering.
    pub weight: f32,
}

/// The transition a layer is blending through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveTransition {
    /// Transition index in the layer.
    pub index: usize,
    /// The state it left.
    pub from: usize,
    /// The state it goes to.
    pub to: usize,
    /// Seconds since it started.
    pub elapsed: f32,
    /// Seconds it takes.
    pub duration: f32,
}

impl ActiveTransition {
    /// How far it is, in `[0, 1]`.
    pub fn progress(&self) -> f32 {
        if self.duration > 0.0 {
            (self.elapsed / self.duration).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }
}

/// One playing state of a layer.
#[derive(Clone, Debug)]
struct Slot {
    state: usize,
    /// Normalised phase since the state was entered (cycles; unwrapped).
    phase: f64,
    /// The phase before the last advance.
    before: f64,
    weight: f32,
    fade: Option<Fade>,
    weights: Weights,
    /// The triangle the last 2D lookup found the position in.
    hint: u16,
    /// The state plays once (its phase stops at 1).
    once: bool,
    cursors: [Cursor; MAX_ACTIVE],
    pose: Vec<Transform>,
}

impl Slot {
    /// The phase in `[0, 1]`: within the cycle, or 1 at the end of a state played once.
    fn normalized_phase(&self) -> f32 {
        if self.once {
            self.phase.clamp(0.0, 1.0) as f32
        } else {
            self.phase.rem_euclid(1.0) as f32
        }
    }

    fn new(rig: &Rig) -> Self {
        Self {
            state: 0,
            phase: 0.0,
            before: 0.0,
            weight: 0.0,
            fade: None,
            weights: Weights::default(),
            hint: 0,
            once: false,
            cursors: std::array::from_fn(|_| rig.cursor()),
            pose: rig.skeleton().rest.clone(),
        }
    }
}

/// A layer's playback state.
#[derive(Clone, Debug)]
struct LayerState {
    /// Active states, oldest first; the last is the current state.
    slots: Vec<Slot>,
    spare: Vec<Slot>,
    transition: Option<ActiveTransition>,
    /// The layer's pose when it is blended with others.
    pose: Vec<Transform>,
    /// The last two output poses (inertialized layers only) and the time between them.
    history: [Vec<Transform>; 2],
    history_len: u8,
    history_dt: f32,
    /// Inertialization offsets per joint, and the time since the switch.
    offsets: Vec<JointOffset>,
    inertia_elapsed: f32,
    inertia_end: f32,
    /// A synced cross-fade runs: every active state advances at one shared phase rate.
    synced: bool,
}

/// Per-character state of a [`Graph`] (see the module note).
#[derive(Clone, Debug)]
pub struct GraphInstance {
    values: Vec<f32>,
    layers: Vec<LayerState>,
    /// Poses of a blend space's clips before they are blended.
    scratch: [Vec<Transform>; SCRATCH],
    /// The incoming state at the switch and one frame before (inertialization).
    capture: [Vec<Transform>; 2],
    events: Vec<GraphEvent>,
    dropped: usize,
    /// Root motion extraction (from the first layer), off by default.
    pub root_motion: Option<RootMotion>,
    /// The character's placement, moved by root motion at each update.
    pub world: Travel,
    motion: Travel,
    /// The `dt` of the last advance.
    last_dt: f32,
    /// An advance has not been sampled yet: its markers, root motion and the output's
    /// history are taken at the next sample (once).
    stepped: bool,
    bones: usize,
    rig: RigId,
    graph: u64,
}

/// What sampling a state needs besides the state.
struct SampleCtx<'a> {
    rig: &'a Rig,
    base: &'a [Transform],
    root_motion: Option<&'a RootMotion>,
}

impl GraphInstance {
    /// A new instance of `graph` for characters of `rig`: parameters at their defaults, each
    /// layer in its entry state at phase 0.
    pub fn new(graph: &Graph, rig: &Rig) -> Self {
        let bones = rig.bone_count();
        let rest = &rig.skeleton().rest;
        let layers = graph
            .layers
            .iter()
            .map(|l| {
                let mut spare: Vec<Slot> = (0..MAX_ACTIVE_STATES).map(|_| Slot::new(rig)).collect();
                let mut first = spare.pop().unwrap_or_else(|| Slot::new(rig));
                first.state = l.entry;
                first.once = !l.states[l.entry].looping;
                first.weight = 1.0;
                let mut slots = Vec::with_capacity(MAX_ACTIVE_STATES);
                slots.push(first);
                let inertial = graph.has_inertia;
                LayerState {
                    slots,
                    spare,
                    transition: None,
                    pose: rest.clone(),
                    history: [0, 1].map(|_| if inertial { rest.clone() } else { Vec::new() }),
                    history_len: 0,
                    history_dt: 0.0,
                    offsets: if inertial {
                        vec![JointOffset::default(); bones]
                    } else {
                        Vec::new()
                    },
                    inertia_elapsed: 0.0,
                    inertia_end: 0.0,
                    synced: false,
                }
            })
            .collect();
        Self {
            values: graph.params.iter().map(|p| p.default).collect(),
            layers,
            scratch: std::array::from_fn(|_| rest.clone()),
            capture: std::array::from_fn(|_| {
                if graph.has_inertia {
                    rest.clone()
                } else {
                    Vec::new()
                }
            }),
            events: Vec::with_capacity(EVENTS_RESERVED),
            dropped: 0,
            root_motion: None,
            world: Travel::IDENTITY,
            motion: Travel::IDENTITY,
            last_dt: 0.0,
            stepped: false,
            bones,
            rig: rig.id(),
            graph: graph.id,
        }
    }

    /// The parameter values, by index (bools and triggers as 0 or 1).
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Sets parameter `index` (bools and triggers: any value other than 0 is on); a
    /// non-finite value is refused.
    pub fn set(&mut self, graph: &Graph, index: usize, value: f32) -> Result<(), JobError> {
        let p = graph.params.get(index).ok_or(JobError::Index {
            what: "graph parameter",
            index,
            len: graph.params.len(),
        })?;
        if !value.is_finite() {
            return Err(JobError::Value {
                what: "graph parameter value (must be finite)",
                value,
            });
        }
        self.values[index] = match p.kind {
            ParamKind::Float => value,
            ParamKind::Bool | ParamKind::Trigger => (value != 0.0) as u8 as f32,
        };
        Ok(())
    }

    fn named(&self, graph: &Graph, name: &str, kind: ParamKind) -> Result<usize, GraphError> {
        graph
            .params
            .iter()
            .position(|p| p.name == name && p.kind == kind)
            .ok_or_else(|| GraphError::UnknownParam {
                name: name.to_string(),
                kind,
            })
    }

    /// Sets the float parameter `name` (a non-finite value is ignored).
    pub fn set_float(&mut self, graph: &Graph, name: &str, value: f32) -> Result<(), GraphError> {
        let i = self.named(graph, name, ParamKind::Float)?;
        if value.is_finite() {
            self.values[i] = value;
        }
        Ok(())
    }

    /// Sets the bool parameter `name`.
    pub fn set_bool(&mut self, graph: &Graph, name: &str, value: bool) -> Result<(), GraphError> {
        let i = self.named(graph, name, ParamKind::Bool)?;
        self.values[i] = value as u8 as f32;
        Ok(())
    }

    /// Sets the trigger `name` (cleared when a transition that tests it is taken).
    pub fn trigger(&mut self, graph: &Graph, name: &str) -> Result<(), GraphError> {
        let i = self.named(graph, name, ParamKind::Trigger)?;
        self.values[i] = 1.0;
        Ok(())
    }

    /// Clears the trigger `name` without taking a transition.
    pub fn reset_trigger(&mut self, graph: &Graph, name: &str) -> Result<(), GraphError> {
        let i = self.named(graph, name, ParamKind::Trigger)?;
        self.values[i] = 0.0;
        Ok(())
    }

    /// The current state of layer `layer` (the one the last transition went to).
    pub fn current_state(&self, layer: usize) -> usize {
        self.layers
            .get(layer)
            .and_then(|l| l.slots.last())
            .map_or(0, |s| s.state)
    }

    /// The states layer `layer` plays, oldest first, with their weights and normalised
    /// phases (in `[0, 1]`).
    pub fn active_states(&self, layer: usize) -> impl Iterator<Item = (usize, f32, f32)> + '_ {
        self.layers.get(layer).into_iter().flat_map(|l| {
            l.slots
                .iter()
                .map(|s| (s.state, s.weight, s.normalized_phase()))
        })
    }

    /// The blend weights of the current state of layer `layer` at the last update.
    pub fn blend_weights(&self, layer: usize) -> Weights {
        self.layers
            .get(layer)
            .and_then(|l| l.slots.last())
            .map_or_else(Weights::default, |s| s.weights)
    }

    /// The transition layer `layer` is blending through, if any.
    pub fn transition(&self, layer: usize) -> Option<ActiveTransition> {
        self.layers.get(layer).and_then(|l| l.transition)
    }

    /// Events of the last update.
    pub fn events(&self) -> &[GraphEvent] {
        &self.events
    }

    /// Events the last update could not report (past [`MAX_GRAPH_EVENTS`]).
    pub fn dropped_events(&self) -> usize {
        self.dropped
    }

    /// Root motion of the last update (identity when off), in the character's frame.
    pub fn motion(&self) -> Travel {
        self.motion
    }

    /// Bytes this instance holds on the heap (poses, cursors, offsets, event room).
    pub fn heap_bytes(&self) -> usize {
        let pose = |p: &Vec<Transform>| p.capacity() * size_of::<Transform>();
        let slot =
            |s: &Slot| pose(&s.pose) + s.cursors.iter().map(Cursor::heap_bytes).sum::<usize>();
        let layer = |l: &LayerState| {
            pose(&l.pose)
                + l.history.iter().map(pose).sum::<usize>()
                + l.offsets.capacity() * size_of::<JointOffset>()
                + (l.slots.capacity() + l.spare.capacity()) * size_of::<Slot>()
                + l.slots.iter().chain(&l.spare).map(slot).sum::<usize>()
        };
        self.values.capacity() * 4
            + self.layers.iter().map(layer).sum::<usize>()
            + self
                .scratch
                .iter()
                .chain(&self.capture)
                .map(pose)
                .sum::<usize>()
            + self.events.capacity() * size_of::<GraphEvent>()
    }

    /// Advances the graph by `dt` seconds (wall clock; a negative or non-finite `dt` counts
    /// as 0) and poses it into `out` (local transforms, one per bone):
    /// [`GraphInstance::advance`] then [`GraphInstance::sample`]. Allocates nothing.
    pub fn update(
        &mut self,
        graph: &Graph,
        rig: &Rig,
        dt: f32,
        out: &mut [Transform],
    ) -> Result<(), JobError> {
        self.advance(graph, rig, dt)?;
        self.sample(graph, rig, out)
    }

    /// Steps 1 and 2 of the module note for every layer: fades, phases and blend weights
    /// moved by `dt`, transitions taken (an inertialized one samples its incoming state
    /// twice, at the switch). Clears the events. Call [`GraphInstance::sample`] after it.
    pub fn advance(&mut self, graph: &Graph, rig: &Rig, dt: f32) -> Result<(), JobError> {
        self.check(graph, rig)?;
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        self.events.clear();
        self.dropped = 0;
        self.last_dt = dt;
        self.stepped = true;
        let Self {
            values,
            layers,
            scratch,
            capture,
            events,
            dropped,
            root_motion,
            ..
        } = self;
        for (li, st) in layers.iter_mut().enumerate() {
            let mut ev = Events {
                list: events,
                dropped,
                layer: li,
            };
            let work = Work {
                rig,
                root_motion: root_motion.as_ref(),
                scratch,
                capture,
            };
            advance_layer(graph, li, st, dt, values, work, &mut ev)?;
        }
        Ok(())
    }

    /// Step 3 for every layer, then the layers blended into `out`: the active states sampled
    /// at their phases, markers reported, root motion (from the first layer) moved.
    pub fn sample(
        &mut self,
        graph: &Graph,
        rig: &Rig,
        out: &mut [Transform],
    ) -> Result<(), JobError> {
        self.check(graph, rig)?;
        check_len("GraphInstance::sample output", self.bones, out.len())?;
        let mut motion = MotionSum::default();
        let base = &graph.layers[0];
        let direct =
            graph.layers.len() == 1 && base.mask.is_none() && base.weight >= DEFAULT_THRESHOLD;
        let stepped = std::mem::take(&mut self.stepped);
        let Self {
            layers,
            scratch,
            capture,
            events,
            dropped,
            root_motion,
            last_dt,
            ..
        } = self;
        for (li, st) in layers.iter_mut().enumerate() {
            let mut ev = Events {
                list: events,
                dropped,
                layer: li,
            };
            let work = Work {
                rig,
                root_motion: root_motion.as_ref(),
                scratch,
                capture,
            };
            sample_layer(
                graph,
                li,
                st,
                stepped.then_some(*last_dt),
                direct,
                out,
                &mut motion,
                work,
                &mut ev,
            )?;
        }
        if self.root_motion.is_some() {
            self.motion = motion.average(DEFAULT_THRESHOLD);
            self.world = self.world.then(self.motion);
        } else {
            self.motion = Travel::IDENTITY;
        }
        if direct {
            return Ok(());
        }
        self.blend_layers(graph, rig, out)
    }

    /// The rig, the graph's shape and the root motion bone.
    fn check(&self, graph: &Graph, rig: &Rig) -> Result<(), JobError> {
        rig.check_handle("GraphInstance", self.rig)?;
        rig.check_handle("Graph", graph.rig)?;
        if graph.id != self.graph {
            return Err(JobError::WrongRig {
                what: "GraphInstance (made for another graph)",
            });
        }
        if let Some(rm) = &self.root_motion
            && rm.bone >= self.bones
        {
            return Err(JobError::Index {
                what: "root motion bone",
                index: rm.bone,
                len: self.bones,
            });
        }
        Ok(())
    }

    /// Blends the layers' poses into `out` (normal by weight and mask, then additive).
    fn blend_layers(
        &self,
        graph: &Graph,
        rig: &Rig,
        out: &mut [Transform],
    ) -> Result<(), JobError> {
        let empty = Layer::new(&[], 0.0);
        let mut normal = [empty; MAX_GRAPH_LAYERS];
        let mut additive = [empty; MAX_GRAPH_LAYERS];
        let (mut n, mut a) = (0, 0);
        for (l, st) in graph.layers.iter().zip(&self.layers) {
            let mut layer = Layer::new(&st.pose, l.weight);
            if let Some(m) = &l.mask {
                layer = layer.masked(m);
            }
            match l.mode {
                LayerMode::Normal => {
                    normal[n] = layer;
                    n += 1;
                }
                LayerMode::Additive => {
                    additive[a] = layer;
                    a += 1;
                }
            }
        }
        let rest = &rig.skeleton().rest;
        blend_layers(rest, &normal[..n], &additive[..a], DEFAULT_THRESHOLD, out)
    }
}

/// The instance's buffers and settings a layer's steps borrow.
struct Work<'a> {
    rig: &'a Rig,
    root_motion: Option<&'a RootMotion>,
    scratch: &'a mut [Vec<Transform>; SCRATCH],
    capture: &'a mut [Vec<Transform>; 2],
}

impl<'a> Work<'a> {
    /// What sampling layer `li` needs besides its states (root motion from the first layer
    /// only).
    fn ctx(&self, li: usize, layer: &GraphLayer) -> SampleCtx<'a> {
        SampleCtx {
            rig: self.rig,
            base: base_pose(self.rig, layer),
            root_motion: if li == 0 { self.root_motion } else { None },
        }
    }
}

/// Steps 1 and 2 for one layer.
fn advance_layer(
    graph: &Graph,
    li: usize,
    st: &mut LayerState,
    dt: f32,
    values: &mut [f32],
    work: Work,
    ev: &mut Events,
) -> Result<(), JobError> {
    let layer = &graph.layers[li];
    st.advance(graph, li, values, dt, ev);
    let Some(ti) = st.choose(layer, values) else {
        return Ok(());
    };
    for c in &layer.transitions[ti].conditions {
        if let Condition::Trigger { param } = *c {
            values[param] = 0.0;
        }
    }
    let ctx = work.ctx(li, layer);
    st.start(
        graph,
        li,
        ti,
        values,
        dt,
        &ctx,
        work.scratch,
        work.capture,
        ev,
    )
}

/// Step 3 for one layer, into `out` (when `direct`) or the layer's own pose; `stepped` is
/// the last advance's `dt` when it has not been sampled yet (markers, root motion and the
/// output's history are then taken).
#[allow(clippy::too_many_arguments)]
fn sample_layer(
    graph: &Graph,
    li: usize,
    st: &mut LayerState,
    stepped: Option<f32>,
    direct: bool,
    out: &mut [Transform],
    motion: &mut MotionSum,
    work: Work,
    ev: &mut Events,
) -> Result<(), JobError> {
    let ctx = work.ctx(li, &graph.layers[li]);
    let mut pose = std::mem::take(&mut st.pose);
    let target: &mut [Transform] = if direct { out } else { &mut pose };
    let done = st.evaluate(
        graph,
        li,
        &ctx,
        work.scratch,
        target,
        stepped.map(|_| (motion, ev)),
    );
    if let (Ok(()), Some(dt)) = (&done, stepped) {
        st.remember(graph.has_inertia, dt, target);
    }
    st.pose = pose;
    done
}

/// The pose a layer's animations are sampled over: the rest pose, or identity deltas for an
/// additive layer.
fn base_pose<'a>(rig: &'a Rig, layer: &GraphLayer) -> &'a [Transform] {
    match layer.mode {
        LayerMode::Normal => &rig.skeleton().rest,
        LayerMode::Additive => rig.identity(),
    }
}

/// The event list of an update, for one layer.
struct Events<'a> {
    list: &'a mut Vec<GraphEvent>,
    dropped: &'a mut usize,
    layer: usize,
}

impl Events<'_> {
    /// Reports `kind` `times` times; past [`MAX_GRAPH_EVENTS`] the rest is counted, not
    /// looped over (a huge step can pass a marker billions of times).
    fn push(&mut self, kind: GraphEventKind, weight: f32, times: u64) {
        let room = (MAX_GRAPH_EVENTS - self.list.len().min(MAX_GRAPH_EVENTS)) as u64;
        for _ in 0..times.min(room) {
            self.list.push(GraphEvent {
                layer: self.layer,
                kind,
                weight,
            });
        }
        let over = usize::try_from(times.saturating_sub(room)).unwrap_or(usize::MAX);
        *self.dropped = self.dropped.saturating_add(over);
    }
}

/// The blend weights of `state` for parameter values `values`.
fn weights_of(
    graph: &Graph,
    li: usize,
    si: usize,
    state: &State,
    values: &[f32],
    hint: &mut u16,
) -> Weights {
    use super::def::SpaceKind;
    let Motion::Space(bs) = &state.motion else {
        return Weights::single(0);
    };
    let Some(sw) = graph.space_weights(li, si) else {
        return Weights::single(0);
    };
    let p = match &bs.kind {
        SpaceKind::Linear { param } => Vec2::new(values[*param], 0.0),
        SpaceKind::Triangles { params, .. } | SpaceKind::Directional { params } => {
            Vec2::new(values[params[0]], values[params[1]])
        }
    };
    sw.weights_near(p, hint)
}

/// The animation and playback rate of blend entry `point` of `state`.
fn point_of(state: &State, point: usize) -> (usize, f32) {
    match &state.motion {
        Motion::Clip { animation } => (*animation, 1.0),
        Motion::Space(bs) => (bs.points[point].animation, bs.points[point].speed),
    }
}

/// Normalised phase per second for `weights` of state `si` (0 when its clips have no
/// length): `speed / Σ wᵢ · lenᵢ / speedᵢ`, so each clip keeps its own rate at its point.
fn phase_rate(graph: &Graph, li: usize, si: usize, state: &State, w: &Weights) -> f64 {
    let cycles = &graph.prepared[li][si].cycles;
    let mut cycle = 0.0f32;
    for k in 0..w.n {
        cycle += w.weight[k] * cycles[w.point[k] as usize];
    }
    if cycle > 0.0 {
        state.speed as f64 / cycle as f64
    } else {
        0.0
    }
}

/// The clip-local time (seconds from the clip's start) at normalised phase `phase`.
fn local_time(phase: f64, len: f32, looping: bool) -> f64 {
    let x = if looping {
        phase.rem_euclid(1.0)
    } else {
        phase.clamp(0.0, 1.0)
    };
    x * len as f64
}

impl LayerState {
    /// Step 1: fades, the transition's progress and inertia time, the states' phases.
    fn advance(&mut self, graph: &Graph, li: usize, values: &[f32], dt: f32, ev: &mut Events) {
        let layer = &graph.layers[li];
        for s in &mut self.slots {
            if let Some(f) = &mut s.fade {
                f.elapsed += dt;
                let x = if f.duration > 0.0 {
                    f.elapsed / f.duration
                } else {
                    1.0
                };
                s.weight = f.from + (f.to - f.from) * f.ramp.at(x);
                if x >= 1.0 {
                    s.weight = f.to;
                    if !f.remove {
                        s.fade = None;
                    }
                }
            }
        }
        let mut i = 0;
        while i < self.slots.len() {
            let s = &self.slots[i];
            if s.fade.is_some_and(|f| f.remove && s.weight == f.to) {
                ev.push(GraphEventKind::StateLeft { state: s.state }, 0.0, 1);
                let s = self.slots.remove(i);
                self.spare.push(s);
            } else {
                i += 1;
            }
        }
        if let Some(t) = &mut self.transition {
            t.elapsed += dt;
            if t.elapsed >= t.duration {
                self.synced = false;
                ev.push(
                    GraphEventKind::TransitionFinished {
                        transition: t.index,
                    },
                    1.0,
                    1,
                );
                self.transition = None;
            }
        }
        self.inertia_elapsed += dt;
        let mut rates = [0.0f64; MAX_ACTIVE_STATES];
        for (s, r) in self.slots.iter_mut().zip(&mut rates) {
            let state = &layer.states[s.state];
            s.weights = weights_of(graph, li, s.state, state, values, &mut s.hint);
            *r = phase_rate(graph, li, s.state, state, &s.weights);
        }
        let shared = self.synced.then(|| shared_rate(&self.slots, &rates));
        for (s, r) in self.slots.iter_mut().zip(rates) {
            s.before = s.phase;
            let rate = shared.unwrap_or(r);
            s.phase += dt as f64 * rate;
            if !layer.states[s.state].looping {
                // A state played once without length is over as soon as time moves.
                let over = rate == 0.0 && dt > 0.0;
                s.phase = if over { 1.0 } else { s.phase.min(1.0) };
            }
        }
    }

    /// Step 2: the first transition that can be taken now, if any.
    fn choose(&self, layer: &GraphLayer, values: &[f32]) -> Option<usize> {
        if let Some(t) = &self.transition
            && !layer.transitions[t.index].interruptible
        {
            return None;
        }
        let cur = self.slots.last()?;
        let looping = layer.states[cur.state].looping;
        layer.transitions.iter().position(|t| {
            t.from.matches(cur.state)
                && (t.to != cur.state || matches!(t.from, super::def::Source::State(_)))
                && t.conditions.iter().all(|c| c.holds(values))
                && t.exit_time
                    .is_none_or(|e| exit_reached(e, cur.before, cur.phase, looping))
        })
    }

    /// Takes transition `ti`: the new state's slot (at phase 0, or the current one's phase
    /// when synced), fades or inertialization offsets, events.
    #[allow(clippy::too_many_arguments)]
    fn start(
        &mut self,
        graph: &Graph,
        li: usize,
        ti: usize,
        values: &[f32],
        dt: f32,
        ctx: &SampleCtx,
        scratch: &mut [Vec<Transform>; SCRATCH],
        capture: &mut [Vec<Transform>; 2],
        ev: &mut Events,
    ) -> Result<(), JobError> {
        let layer = &graph.layers[li];
        let t = &layer.transitions[ti];
        let from = self.slots.last().map_or(layer.entry, |s| s.state);
        // Synced: the incoming state takes the outgoing one's phase (before this update's
        // step, the time an inertialized switch starts from).
        let (phase0, src_phase) = match self.slots.last() {
            Some(s) if t.sync => {
                let whole = s.before.floor();
                (s.before - whole, Some(s.phase - whole))
            }
            _ => (0.0, None),
        };
        // An interrupted transition ends as the new one starts.
        if let Some(old) = self.transition.take() {
            ev.push(
                GraphEventKind::TransitionFinished {
                    transition: old.index,
                },
                1.0,
                1,
            );
        }
        ev.push(
            GraphEventKind::TransitionStarted {
                transition: ti,
                from,
                to: t.to,
            },
            1.0,
            1,
        );
        let inertialize = t.blend == TransitionBlend::Inertialize && t.duration > 0.0;
        let immediate = t.duration <= 0.0 || inertialize;
        if immediate {
            self.drop_all(false, ev);
        } else if self.slots.len() >= MAX_ACTIVE_STATES {
            self.drop_faintest(ev);
        }
        let mut slot = self
            .spare
            .pop()
            .expect("a layer keeps MAX_ACTIVE_STATES slots");
        let state = &layer.states[t.to];
        slot.state = t.to;
        slot.once = !state.looping;
        slot.hint = 0;
        slot.weights = weights_of(graph, li, t.to, state, values, &mut slot.hint);
        slot.fade = None;
        slot.weight = 1.0;
        let rate = phase_rate(graph, li, t.to, state, &slot.weights);
        slot.before = phase0;
        slot.phase = match src_phase {
            // A synced cross-fade: both states at one phase from the start.
            Some(p) if !immediate => p,
            _ => phase0 + dt as f64 * rate,
        };
        self.synced = src_phase.is_some() && !immediate;
        if !state.looping {
            // A state played once starts within its cycle (a synced phase past a cycle's
            // end wraps), and one without length is over at once.
            if slot.phase > 1.0 {
                slot.phase = slot.phase.rem_euclid(1.0);
            }
            if rate == 0.0 {
                slot.phase = 1.0;
            }
        }
        if inertialize {
            let captured =
                self.capture_offsets(state, &mut slot, rate, t.duration, ctx, scratch, capture);
            if captured.is_err() {
                // The state still plays (without offsets); the layer keeps a current state.
                self.inertia_end = 0.0;
                self.slots.push(slot);
                return captured;
            }
            self.inertia_elapsed = dt;
        }
        if let TransitionBlend::CrossFade(ramp) = t.blend
            && !immediate
        {
            let x = (dt / t.duration).min(1.0);
            for s in &mut self.slots {
                s.fade = Some(Fade {
                    from: s.weight,
                    to: 0.0,
                    elapsed: dt,
                    duration: t.duration,
                    ramp,
                    remove: true,
                });
                s.weight *= 1.0 - ramp.at(x);
            }
            slot.fade = Some(Fade {
                from: 0.0,
                to: 1.0,
                elapsed: dt,
                duration: t.duration,
                ramp,
                remove: false,
            });
            slot.weight = ramp.at(x);
        }
        ev.push(GraphEventKind::StateEntered { state: t.to }, 1.0, 1);
        self.slots.push(slot);
        self.transition = Some(ActiveTransition {
            index: ti,
            from,
            to: t.to,
            elapsed: dt,
            duration: t.duration,
        });
        if t.duration <= dt {
            ev.push(
                GraphEventKind::TransitionFinished { transition: ti },
                1.0,
                1,
            );
            self.transition = None;
            if !inertialize {
                self.drop_all(true, ev);
                if let Some(s) = self.slots.last_mut() {
                    s.fade = None;
                    s.weight = 1.0;
                }
            }
        }
        Ok(())
    }

    /// Removes every slot (but the newest, with `keep_last`).
    fn drop_all(&mut self, keep_last: bool, ev: &mut Events) {
        let keep = usize::from(keep_last).min(self.slots.len());
        while self.slots.len() > keep {
            let s = self.slots.remove(0);
            ev.push(GraphEventKind::StateLeft { state: s.state }, 0.0, 1);
            self.spare.push(s);
        }
    }

    /// Removes the faintest slot that is fading out (the oldest when none is), to make
    /// room for a new one.
    fn drop_faintest(&mut self, ev: &mut Events) {
        let fading = (0..self.slots.len())
            .filter(|&i| self.slots[i].fade.is_some_and(|f| f.remove))
            .min_by(|&a, &b| self.slots[a].weight.total_cmp(&self.slots[b].weight));
        if let Some(i) = fading.or((!self.slots.is_empty()).then_some(0)) {
            let s = self.slots.remove(i);
            ev.push(GraphEventKind::StateLeft { state: s.state }, 0.0, 1);
            self.spare.push(s);
        }
    }

    /// The inertialization offsets from the last two outputs to the incoming state sampled
    /// at the same two times (the phase it starts at, and one frame before).
    #[allow(clippy::too_many_arguments)]
    fn capture_offsets(
        &mut self,
        state: &State,
        slot: &mut Slot,
        rate: f64,
        blend: f32,
        ctx: &SampleCtx,
        scratch: &mut [Vec<Transform>; SCRATCH],
        capture: &mut [Vec<Transform>; 2],
    ) -> Result<(), JobError> {
        if self.history_len == 0 || self.offsets.is_empty() {
            self.inertia_end = 0.0;
            return Ok(());
        }
        let dt = if self.history_len >= 2 {
            self.history_dt
        } else {
            0.0
        };
        let weights = slot.weights;
        let [now, before] = capture;
        sample_state(
            state,
            &weights,
            slot.before,
            &mut slot.cursors,
            ctx,
            scratch,
            now,
            ctx.root_motion,
        )?;
        let back = slot.before - dt as f64 * rate;
        sample_state(
            state,
            &weights,
            back,
            &mut slot.cursors,
            ctx,
            scratch,
            before,
            ctx.root_motion,
        )?;
        let (out, out_before) = (
            &self.history[0],
            &self.history[if self.history_len >= 2 { 1 } else { 0 }],
        );
        let mut end = 0.0f32;
        for j in 0..self.offsets.len() {
            let o = JointOffset::new(&out[j], &out_before[j], &now[j], &before[j], dt, blend);
            end = end.max(o.end());
            self.offsets[j] = o;
        }
        self.inertia_end = end;
        Ok(())
    }

    /// Step 3: samples the active states and blends them into `target`, adds inertia
    /// offsets; reports markers; adds root motion (first layer) to `motion`.
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        graph: &Graph,
        li: usize,
        ctx: &SampleCtx,
        scratch: &mut [Vec<Transform>; SCRATCH],
        target: &mut [Transform],
        step: Option<(&mut MotionSum, &mut Events)>,
    ) -> Result<(), JobError> {
        let layer = &graph.layers[li];
        if let Some((motion, ev)) = step {
            for s in &self.slots {
                let state = &layer.states[s.state];
                let lengths = &graph.prepared[li][s.state].lengths;
                report_markers(ctx.rig, state, s, lengths, ev);
                if let Some(rm) = ctx.root_motion {
                    let mask = layer.mask.as_ref().map_or(1.0, |m| m[rm.bone]);
                    add_motion(ctx, rm, state, s, lengths, s.weight * mask, motion);
                }
            }
        }
        let entries: usize = self.slots.iter().map(|s| s.weights.n).sum();
        if let [s] = self.slots.as_mut_slice() {
            let state = &layer.states[s.state];
            sample_state(
                state,
                &s.weights,
                s.phase,
                &mut s.cursors,
                ctx,
                scratch,
                target,
                ctx.root_motion,
            )?;
        } else if entries <= SCRATCH {
            // Every clip of every state in one blend, weighted by state and blend weight.
            let mut k = 0;
            for s in &mut self.slots {
                let state = &layer.states[s.state];
                for e in 0..s.weights.n {
                    sample_entry(
                        state,
                        &s.weights,
                        e,
                        s.phase,
                        &mut s.cursors[e],
                        ctx,
                        &mut scratch[k],
                        ctx.root_motion,
                    )?;
                    k += 1;
                }
            }
            let empty = Layer::new(&[], 0.0);
            let mut layers = [empty; SCRATCH];
            let mut k = 0;
            for s in &self.slots {
                for e in 0..s.weights.n {
                    layers[k] = Layer::new(&scratch[k], s.weight * s.weights.weight[e]);
                    k += 1;
                }
            }
            blend_layers(ctx.base, &layers[..k], &[], DEFAULT_THRESHOLD, target)?;
        } else {
            for s in &mut self.slots {
                let state = &layer.states[s.state];
                sample_state(
                    state,
                    &s.weights,
                    s.phase,
                    &mut s.cursors,
                    ctx,
                    scratch,
                    &mut s.pose,
                    ctx.root_motion,
                )?;
            }
            let empty = Layer::new(&[], 0.0);
            let mut layers = [empty; MAX_ACTIVE_STATES];
            for (l, s) in layers.iter_mut().zip(&self.slots) {
                *l = Layer::new(&s.pose, s.weight);
            }
            blend_layers(
                ctx.base,
                &layers[..self.slots.len()],
                &[],
                DEFAULT_THRESHOLD,
                target,
            )?;
        }
        if self.inertia_elapsed < self.inertia_end {
            for (x, o) in target.iter_mut().zip(&self.offsets) {
                o.apply(self.inertia_elapsed, x);
            }
        }
        Ok(())
    }

    /// Keeps `pose` as the last output (inertialized graphs only).
    fn remember(&mut self, keep: bool, dt: f32, pose: &[Transform]) {
        if !keep || self.history[0].len() != pose.len() {
            return;
        }
        self.history.swap(0, 1);
        self.history[0].copy_from_slice(pose);
        self.history_len = (self.history_len + 1).min(2);
        self.history_dt = dt;
    }
}

/// Whether the step `before → now` (normalised, unwrapped) reached exit time `e`.
fn exit_reached(e: f32, before: f64, now: f64, looping: bool) -> bool {
    let e = e as f64;
    if !looping {
        return now >= e.min(1.0);
    }
    if e >= 1.0 {
        return now >= e;
    }
    // Crossed k + e for some whole k (once per cycle).
    (now - e).floor() > (before - e).floor()
}

/// Samples blend entry `k` of `state` (its clip at normalised phase `phase`) into `out`;
/// with root motion, its root is put in place.
#[allow(clippy::too_many_arguments)]
fn sample_entry(
    state: &State,
    weights: &Weights,
    k: usize,
    phase: f64,
    cursor: &mut Cursor,
    ctx: &SampleCtx,
    out: &mut [Transform],
    root_motion: Option<&RootMotion>,
) -> Result<(), JobError> {
    let (a, _) = point_of(state, weights.point[k] as usize);
    let anim = ctx.rig.animation(a)?;
    let t = anim.start as f64 + local_time(phase, anim.end - anim.start, state.looping);
    anim.sample(cursor, ctx.base, t as f32, out)?;
    if let Some(rm) = root_motion {
        rm.in_place(anim, &ctx.rig.skeleton().rest[rm.bone], out);
    }
    Ok(())
}

/// Samples `state` blended by `weights` at normalised phase `phase` into `out` (its clips
/// sampled into `scratch` first when it blends several).
#[allow(clippy::too_many_arguments)]
fn sample_state(
    state: &State,
    weights: &Weights,
    phase: f64,
    cursors: &mut [Cursor; MAX_ACTIVE],
    ctx: &SampleCtx,
    scratch: &mut [Vec<Transform>],
    out: &mut [Transform],
    root_motion: Option<&RootMotion>,
) -> Result<(), JobError> {
    if weights.n <= 1 {
        return sample_entry(
            state,
            weights,
            0,
            phase,
            &mut cursors[0],
            ctx,
            out,
            root_motion,
        );
    }
    let empty = Layer::new(&[], 0.0);
    let mut layers = [empty; MAX_ACTIVE];
    for k in 0..weights.n {
        sample_entry(
            state,
            weights,
            k,
            phase,
            &mut cursors[k],
            ctx,
            &mut scratch[k],
            root_motion,
        )?;
    }
    for k in 0..weights.n {
        layers[k] = Layer::new(&scratch[k], weights.weight[k]);
    }
    blend_layers(ctx.base, &layers[..weights.n], &[], DEFAULT_THRESHOLD, out)
}

/// A player over animation `anim` alone, for the marker and root-motion helpers that read
/// one.
fn player_for(anim: &crate::sample::Animation, looping: bool) -> Option<Player> {
    let mode = if looping {
        LoopMode::Loop
    } else {
        LoopMode::Clamp
    };
    Player::new(std::slice::from_ref(anim), 0, mode).ok()
}

/// Reports the markers the last advance of slot `s` passed, in each clip it blends.
fn report_markers(rig: &Rig, state: &State, s: &Slot, lengths: &[f32], ev: &mut Events) {
    if s.before == s.phase {
        return;
    }
    for (p, w) in s.weights.iter() {
        let (a, _) = point_of(state, p);
        let Ok(anim) = rig.animation(a) else { continue };
        if anim.markers.is_empty() {
            continue;
        }
        let Some(player) = player_for(anim, state.looping) else {
            continue;
        };
        let len = lengths[p] as f64;
        let step = Step {
            from: s.before * len,
            to: s.phase * len,
        };
        for (m, marker) in anim.markers.iter().enumerate() {
            let n = marker_passes(&player, step, marker.time);
            let kind = GraphEventKind::Marker {
                state: s.state,
                animation: a,
                marker: m,
            };
            ev.push(kind, w * s.weight, n);
        }
    }
}

/// Adds slot `s`'s root travel over its last advance, at weight `weight`, to `motion`.
fn add_motion(
    ctx: &SampleCtx,
    rm: &RootMotion,
    state: &State,
    s: &Slot,
    lengths: &[f32],
    weight: f32,
    motion: &mut MotionSum,
) {
    if weight <= 0.0 {
        return;
    }
    let rest = &ctx.rig.skeleton().rest[rm.bone];
    for (p, w) in s.weights.iter() {
        let (a, _) = point_of(state, p);
        let Ok(anim) = ctx.rig.animation(a) else {
            continue;
        };
        let Some(player) = player_for(anim, state.looping) else {
            continue;
        };
        let len = lengths[p] as f64;
        let d = rm.step(
            anim,
            rest,
            &player,
            Step {
                from: s.before * len,
                to: s.phase * len,
            },
        );
        motion.add(d, weight * w);
    }
}

/// The phase rate of states advancing together: one over their cycle lengths (`1 / rate`)
/// averaged by weight (as the mixer's synced layers).
fn shared_rate(slots: &[Slot], rates: &[f64]) -> f64 {
    let (mut w, mut cycle) = (0.0f64, 0.0f64);
    for (s, &r) in slots.iter().zip(rates) {
        if r > 0.0 && s.weight > 0.0 {
            w += s.weight as f64;
            cycle += s.weight as f64 / r;
        }
    }
    if w > 0.0 && cycle > 0.0 {
        w / cycle
    } else {
        0.0
    }
}
