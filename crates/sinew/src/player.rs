//! Playback state of one character instance: which clip, where in it, how fast, how it loops.

use crate::clip::Clip;
use crate::error::JobError;
use crate::sample::Animation;

/// Something with a time range a [`Player`] can play: a [`Clip`] or an [`Animation`].
pub trait Timeline {
    /// `(start, end)` in seconds.
    fn time_range(&self) -> (f32, f32);
}

impl Timeline for Clip {
    fn time_range(&self) -> (f32, f32) {
        Clip::time_range(self)
    }
}

impl Timeline for Animation {
    fn time_range(&self) -> (f32, f32) {
        (self.start, self.end)
    }
}

/// What one [`Player::advance`] did, as *unwrapped* phases (seconds since the clip's start):
/// with [`LoopMode::Loop`] and [`LoopMode::PingPong`] the phase runs on past the end (and
/// below 0 backwards) instead of wrapping, so the step says how many loops it crossed; with
/// [`LoopMode::Clamp`] it stops at the ends; with [`LoopMode::Reset`] a wrap ends the step at
/// the end it wrapped from (`duration` forward, 0 backward).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    /// Unwrapped phase before the step.
    pub from: f64,
    /// Unwrapped phase after the step.
    pub to: f64,
}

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
    clip: usize,
    /// Clip start time (seconds).
    start: f32,
    /// Clip end time (seconds).
    end: f32,
    /// Playback rate: 1 is real time, negative plays backwards.
    pub speed: f32,
    /// End behaviour.
    pub mode: LoopMode,
    phase: f64,
}

impl Player {
    /// A player at the start of `clips[index]`, speed 1; an error when there is no such clip.
    pub fn new<T: Timeline>(clips: &[T], index: usize, mode: LoopMode) -> Result<Self, JobError> {
        let mut p = Self {
            clip: 0,
            start: 0.0,
            end: 0.0,
            speed: 1.0,
            mode,
            phase: 0.0,
        };
        p.set_clip(clips, index)?;
        Ok(p)
    }

    /// Switches to `clips[index]` from its start (an error, and no change, when there is no
    /// such clip). Sampling cursors need no reset (see [`crate::sample::Cursor`]).
    pub fn set_clip<T: Timeline>(&mut self, clips: &[T], index: usize) -> Result<(), JobError> {
        let clip = clips.get(index).ok_or(JobError::Index {
            what: "clip",
            index,
            len: clips.len(),
        })?;
        (self.start, self.end) = clip.time_range();
        self.clip = index;
        self.phase = 0.0;
        Ok(())
    }

    /// Index of the clip being played.
    pub fn clip(&self) -> usize {
        self.clip
    }

    /// Clip start time (seconds).
    pub fn start(&self) -> f32 {
        self.start
    }

    /// Clip end time (seconds).
    pub fn end(&self) -> f32 {
        self.end
    }

    /// Seconds since the clip's start, in `[0, duration]` (`[0, 2 * duration)` ping-ponging).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Position in the clip as a fraction of its length, in `[0, 1]` (for synchronising
    /// clips of different lengths).
    pub fn normalized_time(&self) -> f32 {
        let len = self.duration();
        if len <= 0.0 {
            0.0
        } else {
            ((self.time() as f64 - self.start as f64) / len).clamp(0.0, 1.0) as f32
        }
    }

    /// The clip time shown at unwrapped phase `phase` (see [`Step`]) under this player's
    /// loop mode.
    pub fn time_at(&self, phase: f64) -> f32 {
        let len = self.duration();
        if len <= 0.0 || !phase.is_finite() {
            return self.start;
        }
        let local = match self.mode {
            LoopMode::Loop if phase >= len || phase < 0.0 => phase.rem_euclid(len),
            LoopMode::PingPong => {
                let v = phase.rem_euclid(2.0 * len);
                if v > len { 2.0 * len - v } else { v }
            }
            _ => phase.clamp(0.0, len),
        };
        (self.start as f64 + local) as f32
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

    /// Moves time forward by `dt * speed` seconds (wall-clock `dt`), applying the loop mode,
    /// and says what the step covered. A non-finite step (NaN or infinite `dt` or speed)
    /// leaves the time where it is.
    pub fn advance(&mut self, dt: f32) -> Step {
        self.advance_by(dt as f64 * self.speed as f64)
    }

    /// Moves the phase by `delta` seconds of clip time (speed not applied); see
    /// [`Player::advance`].
    pub fn advance_by(&mut self, delta: f64) -> Step {
        let from = self.phase;
        if !delta.is_finite() {
            return Step { from, to: from };
        }
        let len = self.duration();
        let raw = from + delta;
        let to = match self.mode {
            LoopMode::Reset => {
                if raw > len {
                    self.phase = 0.0;
                    len.max(from)
                } else if raw < 0.0 {
                    self.phase = len;
                    0.0
                } else {
                    self.phase = raw;
                    raw
                }
            }
            LoopMode::Clamp => {
                self.set_phase(raw);
                self.phase
            }
            LoopMode::Loop | LoopMode::PingPong => {
                self.set_phase(raw);
                if len > 0.0 { raw } else { 0.0 }
            }
        };
        Step { from, to }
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
