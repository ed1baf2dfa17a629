//! Cross-fades: the ramp shapes and the settings [`crate::mixer::Mixer::cross_fade`] takes.

use crate::player::LoopMode;

/// How a fade's weight moves from its start to its end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ramp {
    /// Straight line.
    Linear,
    /// Smoothstep `3x² - 2x³` (no jerk at either end).
    #[default]
    Smooth,
}

impl Ramp {
    /// The ramp's value at `x` in `[0, 1]` (clamped).
    pub fn at(self, x: f32) -> f32 {
        let x = x.clamp(0.0, 1.0);
        match self {
            Ramp::Linear => x,
            Ramp::Smooth => x * x * (3.0 - 2.0 * x),
        }
    }
}

/// A cross-fade's settings (see [`crate::mixer::Mixer::cross_fade`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossFade {
    /// Seconds (wall clock) the fade takes; 0 switches at once.
    pub duration: f32,
    /// Shape of the weight ramps.
    pub ramp: Ramp,
    /// Start the new clip at the old one's normalised time and advance all synced layers by
    /// one normalised phase (walk → run keeps the foot phase).
    pub sync: bool,
    /// Loop mode of the new clip.
    pub mode: LoopMode,
}

impl CrossFade {
    /// A smooth, unsynced fade into a looping clip.
    pub fn new(duration: f32) -> Self {
        Self {
            duration,
            ramp: Ramp::Smooth,
            sync: false,
            mode: LoopMode::Loop,
        }
    }

    /// The same fade, phase-synced.
    pub fn synced(self) -> Self {
        Self { sync: true, ..self }
    }

    /// The same fade with a linear ramp.
    pub fn linear(self) -> Self {
        Self {
            ramp: Ramp::Linear,
            ..self
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Fade {
    pub from: f32,
    pub to: f32,
    pub elapsed: f32,
    pub duration: f32,
    pub ramp: Ramp,
    /// Remove the layer when the fade ends.
    pub remove: bool,
}
