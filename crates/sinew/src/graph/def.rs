//! The parts of an animation graph as plain data: parameters, layers, states, what a state
//! plays, transitions and their conditions. Indices point into the graph's own vectors
//! (parameters, a layer's states) and the rig's animations.

use std::sync::Arc;

use glam::Vec2;

use crate::fade::Ramp;

/// What kind of value a parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// A number (speed, direction).
    Float,
    /// On or off (grounded); stored as 0 or 1.
    Bool,
    /// A one-shot flag (jump): set by the game, cleared when a transition that tests it is
    /// taken; stored as 0 or 1.
    Trigger,
}

/// A named input of the graph.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The name conditions and blend spaces use.
    pub name: String,
    /// What it holds.
    pub kind: ParamKind,
    /// Its value in a new instance (0 or 1 for bools and triggers).
    pub default: f32,
}

/// A comparison of a float parameter with a constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compare {
    /// `<`
    Less,
    /// `<=`
    LessEq,
    /// `>`
    Greater,
    /// `>=`
    GreaterEq,
    /// `==`
    Equal,
    /// `!=`
    NotEqual,
}

impl Compare {
    /// `a op b`.
    pub fn holds(self, a: f32, b: f32) -> bool {
        match self {
            Compare::Less => a < b,
            Compare::LessEq => a <= b,
            Compare::Greater => a > b,
            Compare::GreaterEq => a >= b,
            Compare::Equal => a == b,
            Compare::NotEqual => a != b,
        }
    }

    /// The operator as written in a graph file.
    pub fn symbol(self) -> &'static str {
        match self {
            Compare::Less => "<",
            Compare::LessEq => "<=",
            Compare::Greater => ">",
            Compare::GreaterEq => ">=",
            Compare::Equal => "==",
            Compare::NotEqual => "!=",
        }
    }
}

/// One condition of a transition (all of a transition's conditions must hold).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Condition {
    /// Float parameter `param` compared with `value`.
    Compare {
        /// Parameter index.
        param: usize,
        /// The comparison.
        op: Compare,
        /// The constant.
        value: f32,
    },
    /// Bool parameter `param` is `value`.
    Bool {
        /// Parameter index.
        param: usize,
        /// The value it must have.
        value: bool,
    },
    /// Trigger parameter `param` is set (and is cleared when the transition is taken).
    Trigger {
        /// Parameter index.
        param: usize,
    },
}

impl Condition {
    /// The parameter the condition reads.
    pub fn param(&self) -> usize {
        match *self {
            Condition::Compare { param, .. }
            | Condition::Bool { param, .. }
            | Condition::Trigger { param } => param,
        }
    }

    /// Whether it holds for parameter values `values` (indexed by parameter).
    #[inline]
    pub fn holds(&self, values: &[f32]) -> bool {
        match *self {
            Condition::Compare { param, op, value } => op.holds(values[param], value),
            Condition::Bool { param, value } => (values[param] != 0.0) == value,
            Condition::Trigger { param } => values[param] != 0.0,
        }
    }
}

/// How a transition moves from the outgoing pose to the incoming state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransitionBlend {
    /// Both states play; weights ramp over the duration (as [`crate::Mixer::cross_fade`]).
    CrossFade(Ramp),
    /// Only the incoming state plays; the offset and velocity between the outgoing pose and
    /// it decay to zero over the duration (see [`super::inertia`]).
    Inertialize,
}

/// Which states a transition leaves from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Any state of the layer (but never into the current state: into a state still fading
    /// out, yes). A [`Source::Group`] follows the same rule.
    Any,
    /// One state (index in the layer's states).
    State(usize),
    /// Any state of a nested state machine: states `first..end` of the layer.
    Group {
        /// First state of the group.
        first: usize,
        /// One past the last.
        end: usize,
    },
}

impl Source {
    /// Whether state `s` is one this transition leaves from.
    #[inline]
    pub fn matches(self, s: usize) -> bool {
        match self {
            Source::Any => true,
            Source::State(x) => x == s,
            Source::Group { first, end } => (first..end).contains(&s),
        }
    }
}

/// A transition of a layer's state machine.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// Where it leaves from.
    pub from: Source,
    /// The state it goes to (index in the layer's states).
    pub to: usize,
    /// All must hold (none: the exit time alone decides).
    pub conditions: Vec<Condition>,
    /// Normalised time of the source state it waits for (`0.9`: 90 % through a cycle; for a
    /// looping state below 1 it is reached once per cycle, from 1 on it counts cycles since
    /// the state was entered).
    pub exit_time: Option<f32>,
    /// Seconds (wall clock) the blend takes; 0 switches at once.
    pub duration: f32,
    /// Cross-fade or inertialization.
    pub blend: TransitionBlend,
    /// Start the incoming state at the outgoing one's normalised phase.
    pub sync: bool,
    /// Higher is tried first (ties: the order in the file).
    pub priority: i32,
    /// While this transition runs, transitions out of its destination may interrupt it.
    pub interruptible: bool,
}

/// One sample point of a blend space: an animation at a position of the parameter space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlendPoint {
    /// Animation index in the rig.
    pub animation: usize,
    /// Position (1D spaces use `x` only).
    pub at: Vec2,
    /// Playback rate of the animation at this point.
    pub speed: f32,
}

/// How a blend space turns parameter values into weights.
#[derive(Clone, Debug, PartialEq)]
pub enum SpaceKind {
    /// Linear between the two neighbouring points (points sorted by `at.x`).
    Linear {
        /// The parameter read.
        param: usize,
    },
    /// Barycentric weights in a triangulation of the points (Delaunay, made offline);
    /// outside it, the nearest point of its boundary.
    Triangles {
        /// The parameters read as x and y.
        params: [usize; 2],
        /// Triangles as point indices, counter-clockwise.
        triangles: Vec<[u16; 3]>,
    },
    /// Direction × speed: the two directions next to the input's angle, each blended along
    /// its radius (from the centre point, if any); opposite directions never blend through
    /// the centre.
    Directional {
        /// The parameters read as x and y.
        params: [usize; 2],
    },
}

/// A blend space: points and how weights are found between them.
#[derive(Clone, Debug, PartialEq)]
pub struct BlendSpace {
    /// How weights are found.
    pub kind: SpaceKind,
    /// The sample points.
    pub points: Vec<BlendPoint>,
}

/// What a state plays.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// One animation of the rig.
    Clip {
        /// Animation index.
        animation: usize,
    },
    /// Several animations weighted by parameters, sharing one normalised phase.
    Space(BlendSpace),
}

/// A state of a layer's state machine.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Its name (`"locomotion/walk"` for a state of a nested machine).
    pub name: String,
    /// What it plays.
    pub motion: Motion,
    /// Playback rate of the whole state.
    pub speed: f32,
    /// Loop (true) or stop at the end (false).
    pub looping: bool,
}

/// How a layer's pose joins the layers below it (as the mixer's layers do).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LayerMode {
    /// Blended by weight (and mask) with the normal layers below.
    Normal,
    /// Its animations are deltas added on top (see [`crate::blend`]).
    Additive,
}

/// A layer of the graph: a state machine whose pose is blended over the layers below.
#[derive(Clone, Debug, PartialEq)]
pub struct GraphLayer {
    /// Its name.
    pub name: String,
    /// Normal or additive.
    pub mode: LayerMode,
    /// Layer weight.
    pub weight: f32,
    /// Per-bone weights (see [`crate::mask::build_mask`]).
    pub mask: Option<Arc<[f32]>>,
    /// The state a new instance starts in.
    pub entry: usize,
    /// The states (a nested machine's states are consecutive).
    pub states: Vec<State>,
    /// The transitions, in the order they are tried (priority, then file order).
    pub transitions: Vec<Transition>,
}
