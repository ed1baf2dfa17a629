//! Animation graphs: parameters, layers of state machines, blend spaces and transitions
//! (cross-fades and inertialization), driven by a game and evaluated per character into a
//! local pose without allocating.
//!
//! A [`Graph`] is the immutable runtime form, built once for a rig from [`GraphParts`]
//! (written by hand or by `sinew_formats::graph_file`, which reads the JSON description)
//! and validated by [`Graph::new`]. Each character holds a [`GraphInstance`]: parameter
//! values, the active states of each layer, the transition in progress and the events of
//! the last update.
//!
//! Per layer, [`GraphInstance::update`]:
//! 1. advances the fades and the active states by `dt` (a state's clips share one
//!    normalised phase, advanced at the rate its weights blend; see [`space`]);
//! 2. takes the first transition (by priority) out of the current state whose conditions
//!    hold and whose exit time has come, unless a non-interruptible transition runs;
//!    triggers it tests are cleared;
//! 3. samples the active states and blends them into the layer's pose, adding the decaying
//!    offsets of an inertialized transition ([`inertia`]).
//!
//! The layers are then blended as the mixer blends its layers ([`crate::blend`]).
//!
//! ```
//! use sinew::graph::*;
//! use sinew::Rig;
//!
//! let model = sinew_offline::demo::build();
//! let rig = Rig::build(&model).unwrap();
//! let walk = model.find_clip("walk").unwrap();
//! let wave = model.find_clip("wave").unwrap();
//! let parts = GraphParts {
//!     params: vec![Param { name: "hello".into(), kind: ParamKind::Trigger, default: 0.0 }],
//!     layers: vec![GraphLayer {
//!         name: "base".into(),
//!         mode: LayerMode::Normal,
//!         weight: 1.0,
//!         mask: None,
//!         entry: 0,
//!         states: vec![
//!             State { name: "walk".into(), motion: Motion::Clip { animation: walk },
//!                     speed: 1.0, looping: true },
//!             State { name: "wave".into(), motion: Motion::Clip { animation: wave },
//!                     speed: 1.0, looping: false },
//!         ],
//!         transitions: vec![Transition {
//!             from: Source::State(0), to: 1,
//!             conditions: vec![Condition::Trigger { param: 0 }],
//!             exit_time: None, duration: 0.2, blend: TransitionBlend::Inertialize,
//!             sync: false, priority: 0, interruptible: false,
//!         }],
//!     }],
//! };
//! let graph = Graph::new(parts, &rig).unwrap();
//! let mut instance = GraphInstance::new(&graph, &rig);
//! let mut pose = model.skeleton.rest.clone();
//! instance.update(&graph, &rig, 1.0 / 60.0, &mut pose).unwrap();
//! instance.trigger(&graph, "hello").unwrap();
//! instance.update(&graph, &rig, 1.0 / 60.0, &mut pose).unwrap();
//! assert_eq!(graph.layers()[0].states[instance.current_state(0)].name, "wave");
//! ```

mod def;
pub mod inertia;
mod instance;
pub mod space;
mod validate;

use thiserror::Error;

pub use def::{
    BlendPoint, BlendSpace, Compare, Condition, GraphLayer, LayerMode, Motion, Param, ParamKind,
    Source, SpaceKind, State, Transition, TransitionBlend,
};
pub use instance::{ActiveTransition, GraphEvent, GraphEventKind, GraphInstance};

use crate::rig::{Rig, RigId};
use space::SpaceWeights;

/// Most layers a graph holds.
pub const MAX_GRAPH_LAYERS: usize = 8;

/// Most states a layer's machine holds (nested machines' states included).
pub const MAX_STATES: usize = 4096;

/// Most states a layer blends at once (a cross-fade interrupted by others); past it the
/// faintest fading state is dropped.
pub const MAX_ACTIVE_STATES: usize = 4;

/// Most events one update reports; more are counted in [`GraphInstance::dropped_events`].
pub const MAX_GRAPH_EVENTS: usize = 256;

/// Why graph parts do not make a graph for a rig: what is wrong and where.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GraphError {
    /// A part is out of range or does not fit the rig.
    #[error("{what}: {message}")]
    Invalid {
        /// The part (`layers[0].states[2] 'run'`).
        what: String,
        /// What is wrong.
        message: String,
    },
    /// No parameter of that name (from the instance's by-name setters).
    #[error("no parameter named '{name}' of kind {kind:?}")]
    UnknownParam {
        /// The name asked for.
        name: String,
        /// The kind asked for.
        kind: ParamKind,
    },
}

/// An animation graph for one rig (see the module note): immutable, validated.
#[derive(Clone, Debug)]
pub struct Graph {
    params: Vec<Param>,
    layers: Vec<GraphLayer>,
    /// Per layer, per state: what evaluation reads besides the state.
    prepared: Vec<Vec<Prepared>>,
    has_inertia: bool,
    rig: RigId,
    /// Identifies this graph (and its clones) for the instances made from it.
    id: u64,
}

/// A state made ready for evaluation: its blend space's lookups (`None` for a clip), and
/// per point (or for the clip) the clip's length and its cycle at the point's playback rate
/// (`length / speed`), in seconds.
#[derive(Clone, Debug)]
struct Prepared {
    space: Option<SpaceWeights>,
    lengths: Vec<f32>,
    cycles: Vec<f32>,
}

/// The editable parts of a graph, indices resolved (see [`Graph::new`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GraphParts {
    /// The parameters.
    pub params: Vec<Param>,
    /// The layers, bottom first (the first is the base).
    pub layers: Vec<GraphLayer>,
}

impl Graph {
    /// Checks `parts` against `rig` (every index in range, values finite, additive layers
    /// playing additive animations, blend spaces well formed) and builds the graph.
    pub fn new(parts: GraphParts, rig: &Rig) -> Result<Self, GraphError> {
        validate::parts(&parts, rig)?;
        let mut parts = parts;
        for l in &mut parts.layers {
            // Stable: equal priorities keep their order.
            l.transitions.sort_by_key(|t| std::cmp::Reverse(t.priority));
        }
        let mut prepared = Vec::with_capacity(parts.layers.len());
        for (li, layer) in parts.layers.iter().enumerate() {
            let mut states = Vec::with_capacity(layer.states.len());
            for (si, s) in layer.states.iter().enumerate() {
                let len = |a: usize| rig.animation(a).map_or(0.0, |x| (x.end - x.start).max(0.0));
                states.push(match &s.motion {
                    Motion::Clip { animation } => Prepared {
                        space: None,
                        lengths: vec![len(*animation)],
                        cycles: vec![len(*animation)],
                    },
                    Motion::Space(bs) => {
                        let what = format!("layers[{li}].states[{si}] '{}'", s.name);
                        Prepared {
                            space: Some(SpaceWeights::new(bs, &what)?),
                            lengths: bs.points.iter().map(|p| len(p.animation)).collect(),
                            cycles: bs
                                .points
                                .iter()
                                .map(|p| len(p.animation) / p.speed)
                                .collect(),
                        }
                    }
                });
            }
            prepared.push(states);
        }
        let has_inertia = parts
            .layers
            .iter()
            .any(|l| (l.transitions.iter()).any(|t| t.blend == TransitionBlend::Inertialize));
        Ok(Self {
            params: parts.params,
            layers: parts.layers,
            prepared,
            has_inertia,
            rig: rig.id(),
            id: {
                // Ids only need to differ between graphs of one process.
                static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
                NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            },
        })
    }

    /// The parameters.
    pub fn params(&self) -> &[Param] {
        &self.params
    }

    /// The index of the parameter named `name`.
    pub fn param(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// The layers, bottom first.
    pub fn layers(&self) -> &[GraphLayer] {
        &self.layers
    }

    /// The index of state `name` in layer `layer`.
    pub fn state(&self, layer: usize, name: &str) -> Option<usize> {
        self.layers
            .get(layer)?
            .states
            .iter()
            .position(|s| s.name == name)
    }

    /// The blend-space lookups of state `state` of layer `layer` (`None` for a clip state).
    pub fn space_weights(&self, layer: usize, state: usize) -> Option<&SpaceWeights> {
        self.prepared.get(layer)?.get(state)?.space.as_ref()
    }

    /// The rig this graph was built for.
    pub fn rig(&self) -> RigId {
        self.rig
    }
}
