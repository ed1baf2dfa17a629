//! Playback state of one character instance: which clip, where in it, how fast, how it loops.

use crate::clip::Clip;

/// What happens at the ends of a clip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LoopMode {
    /// Wrap around by modulo (the leftover time carries over), in either direction.
    #[default]
    Loop,
    /// Stop at the end (or at the start when playing backwards).
    Clamp,
    /// Bounce between start and end.
    PingPong,
    /// The book's `SkinnedModelInstance`: once time passes the end (strictly), jump to the
    /// start and drop the leftover; playing backwards past the start jumps to the end.
    Reset,
}

/// One instance's playback of a clip: plain data, advanced by [`Player::advance`].
///
/// Time is kept as an `f64` phase (seconds since the clip's start) so that hours of play do
/// not lose precision; [`Player::time`] is the clip-time to sample, always in `[start, end]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Player {
    /// Index of the clip in the model.
    pub clip: usize,
    /// Clip start time (seconds).
    pub start: f32,
    /// Clip end time (seconds).
    pub end: f32,
    /// Playback rate: 1 is real time, negative plays backwards.
    pub speed: f32,
    /// End behaviour.
    pub mode: LoopMode,
    phase: f64,
}

impl Player {
    /// A player at the start of `clip` (index `index`), speed 1.
    pub fn new(index: usize, clip: &Clip, mode: LoopMode) -> Self {
        let (start, end) = clip.time_range();
        Self {
            clip: index,
            start,
            end,
            speed: 1.0,
            mode,
            phase: 0.0,
        }
    }

    /// Clip length in seconds.
    pub fn duration(&self) -> f64 {
        (self.end as f64 - self.start as f64).max(0.0)
    }

    /// The clip time to sample now, in `[start, end]`.
    pub fn time(&self) -> f32 {
        let len = self.duration();
        let local = match self.mode {
            LoopMode::PingPong if self.phase > len => 2.0 * len - self.phase,
            _ => self.phase,
        };
        (self.start as f64 + local.clamp(0.0, len)) as f32
    }

    /// True when a clamped player has reached the end it is heading for.
    pub fn is_finished(&self) -> bool {
        self.mode == LoopMode::Clamp
            && ((self.speed >= 0.0 && self.phase >= self.duration())
                || (self.speed < 0.0 && self.phase <= 0.0))
    }

    /// Moves time forward by `dt * speed` seconds (wall-clock `dt`), applying the loop mode.
    /// A non-finite step (NaN or infinite `dt` or speed) leaves the time where it is.
    pub fn advance(&mut self, dt: f32) {
        let delta = dt as f64 * self.speed as f64;
        if !delta.is_finite() {
            return;
        }
        if self.mode == LoopMode::Reset {
            let len = self.duration();
            self.phase += delta;
            if self.phase > len {
                self.phase = 0.0;
            } else if self.phase < 0.0 {
                self.phase = len;
            }
        } else {
            self.set_phase(self.phase + delta);
        }
    }

    /// Jumps to clip time `t` (seconds, the clip's own time line), heading forward: as if
    /// played from the start for `t - start` seconds, then the loop mode applies. A
    /// non-finite `t` goes to the start.
    pub fn seek(&mut self, t: f32) {
        self.set_phase(t as f64 - self.start as f64);
    }

    fn set_phase(&mut self, phase: f64) {
        let len = self.duration();
        if len <= 0.0 || !phase.is_finite() {
            self.phase = 0.0;
            return;
        }
        self.phase = match self.mode {
            LoopMode::Loop => phase.rem_euclid(len),
            LoopMode::PingPong => phase.rem_euclid(2.0 * len),
            LoopMode::Clamp | LoopMode::Reset => phase.clamp(0.0, len),
        };
    }
}
