//! Root motion: the horizontal travel (and optionally the turning) of one bone taken out of
//! the pose and handed to the game as a motion delta per update.
//!
//! For a clip, let `h(t)` be the horizontal part (perpendicular to `up`) of the bone's
//! translation at clip time `t` and `Y(t)` its rotation's twist about `up` relative to the
//! clip's start (identity unless `yaw` is on). The motion from `a` to `b` is
//! `(conj(Y(a)) * (h(b) - h(a)), conj(Y(a)) * Y(b))`: a rigid step expressed in the
//! character's frame at `a`. These steps compose (`a→b` then `b→c` is `a→c`), so a step that
//! crosses loop ends is `a→end`, whole loops (`start→end` raised to their count, by
//! squaring), then `start→b`. The in-place pose holds `h(start)` and has `Y(t)` removed.

use glam::{Quat, Vec3, Vec4};

use crate::player::{LoopMode, Player, Step};
use crate::sample::Animation;
use crate::transform::Transform;

/// Which bone carries the motion and what of it is extracted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootMotion {
    /// The bone (usually the hips or a root bone); its parent is assumed not to move.
    pub bone: usize,
    /// The model's up axis (unit; +Y for glTF and M3D).
    pub up: Vec3,
    /// Also extract the turning about `up`.
    pub yaw: bool,
}

/// The bone that usually carries a clip's travel: the shallowest bone whose translation
/// `clip` animates (ties to the lower index; bone 0 when none moves or `clip` is out of
/// range).
pub fn default_bone(model: &crate::Model, clip: usize) -> usize {
    let Some(c) = model.clips.get(clip) else {
        return 0;
    };
    (0..model.skeleton.len().min(c.tracks.len()))
        .filter(|&b| {
            c.tracks[b]
                .translation
                .values
                .windows(2)
                .any(|w| w[0] != w[1])
        })
        .min_by_key(|&b| (model.skeleton.depth(b), b))
        .unwrap_or(0)
}

impl RootMotion {
    /// Horizontal translation of `bone`, up = +Y, no yaw.
    pub fn new(bone: usize) -> Self {
        Self {
            bone,
            up: Vec3::Y,
            yaw: false,
        }
    }
}

/// A rigid motion: a translation and a rotation, applied as `x -> rotation * x + translation`
/// (a delta in the mover's frame, or a world placement).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Translation.
    pub translation: Vec3,
    /// Rotation (unit quaternion).
    pub rotation: Quat,
}

impl Default for Motion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Motion {
    /// No motion.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
    };

    /// `self` then `next` (next expressed in the frame `self` ends in).
    #[inline]
    pub fn then(self, next: Motion) -> Motion {
        Motion {
            translation: self.translation + self.rotation * next.translation,
            rotation: (self.rotation * next.rotation).normalize(),
        }
    }

    /// The motion undone.
    pub fn inverse(self) -> Motion {
        let r = self.rotation.conjugate();
        Motion {
            translation: -(r * self.translation),
            rotation: r,
        }
    }

    /// `self` composed `n` times for a whole number `n` given as `f64`: a pure translation is
    /// scaled (exact for any count), anything that turns is composed by squaring with `n`
    /// saturated to the `i64` range.
    pub fn repeat_f64(self, n: f64) -> Motion {
        if self.rotation == Quat::IDENTITY {
            return Motion {
                translation: (self.translation.as_dvec3() * n).as_vec3(),
                rotation: Quat::IDENTITY,
            };
        }
        self.repeat(n.clamp(-(i64::MAX as f64), i64::MAX as f64) as i64)
    }

    /// `self` composed `n` times (by squaring: O(log n)); negative `n` repeats the inverse.
    pub fn repeat(self, n: i64) -> Motion {
        let (mut base, mut k) = if n < 0 {
            (self.inverse(), n.unsigned_abs())
        } else {
            (self, n as u64)
        };
        let mut out = Motion::IDENTITY;
        while k > 0 {
            if k & 1 == 1 {
                out = out.then(base);
            }
            base = base.then(base);
            k >>= 1;
        }
        out
    }
}

/// The twist of `q` about unit axis `up` (swing-twist decomposition); identity where it is
/// undefined (a half turn about an axis perpendicular to `up`).
#[inline]
pub fn twist(q: Quat, up: Vec3) -> Quat {
    let p = up * q.xyz().dot(up);
    glam::Vec4::new(p.x, p.y, p.z, q.w)
        .try_normalize()
        .map_or(Quat::IDENTITY, Quat::from_vec4)
}

impl RootMotion {
    fn bone_at(&self, anim: &Animation, rest: &Transform, t: f32) -> Transform {
        anim.sample_bone(self.bone, rest, t).unwrap_or(*rest)
    }

    fn horizontal(&self, v: Vec3) -> Vec3 {
        v - self.up * v.dot(self.up)
    }

    /// `Y(t)` and `h(t)` of the module note, given the bone's transform at the clip start.
    fn frame(&self, at: &Transform, start: &Transform) -> (Quat, Vec3) {
        let yaw = if self.yaw {
            twist(at.rotation, self.up) * twist(start.rotation, self.up).conjugate()
        } else {
            Quat::IDENTITY
        };
        (yaw, self.horizontal(at.translation))
    }

    /// The motion from clip time `a` to clip time `b` of `anim` (`rest`: the bone's rest).
    pub fn between(&self, anim: &Animation, rest: &Transform, a: f32, b: f32) -> Motion {
        let start = self.bone_at(anim, rest, anim.start);
        let (ya, ha) = self.frame(&self.bone_at(anim, rest, a), &start);
        let (yb, hb) = self.frame(&self.bone_at(anim, rest, b), &start);
        let inv = ya.conjugate();
        Motion {
            translation: inv * (hb - ha),
            rotation: (inv * yb).normalize(),
        }
    }

    /// The motion of one player step over `anim` (loop wraps, backward play and ping-pong
    /// included; see the module note).
    pub fn step(&self, anim: &Animation, rest: &Transform, player: &Player, step: Step) -> Motion {
        let len = player.duration();
        if len <= 0.0 || step.from == step.to {
            return Motion::IDENTITY;
        }
        let (ta, tb) = (player.time_at(step.from), player.time_at(step.to));
        if player.mode != LoopMode::Loop {
            // Ping-pong, clamp and reset steps are continuous in clip time (reset ends its
            // step at the end it wrapped from).
            return self.between(anim, rest, ta, tb);
        }
        let (ka, kb) = ((step.from / len).floor(), (step.to / len).floor());
        if ka == kb {
            return self.between(anim, rest, ta, tb);
        }
        let (start, end) = (player.start(), player.end());
        let whole = self.between(anim, rest, start, end);
        let wraps = kb - ka;
        if wraps > 0.0 {
            self.between(anim, rest, ta, end)
                .then(whole.repeat_f64(wraps - 1.0))
                .then(self.between(anim, rest, start, tb))
        } else {
            self.between(anim, rest, ta, start)
                .then(whole.repeat_f64(wraps + 1.0))
                .then(self.between(anim, rest, end, tb))
        }
    }

    /// Puts a sampled pose of `anim` in place: the bone keeps its horizontal position of the
    /// clip's start, and (with `yaw`) loses its turning since the start.
    pub fn in_place(&self, anim: &Animation, rest: &Transform, pose: &mut [Transform]) {
        let Some(x) = pose.get_mut(self.bone) else {
            return;
        };
        let start = self.bone_at(anim, rest, anim.start);
        let (yaw, h) = self.frame(x, &start);
        x.translation = x.translation - h + self.horizontal(start.translation);
        if self.yaw {
            x.rotation = (yaw.conjugate() * x.rotation).normalize();
        }
    }
}

/// Root motion steps of one update (a mixer's layers, a graph's clips), summed by weight (rotations kept in one
/// hemisphere).
#[derive(Default)]
pub(crate) struct MotionSum {
    translation: Vec3,
    rotation: Vec4,
    weight: f32,
}

impl MotionSum {
    /// Adds step `d` at weight `e`.
    #[inline]
    pub(crate) fn add(&mut self, d: Motion, e: f32) {
        self.translation += d.translation * e;
        let q = Vec4::from(d.rotation);
        self.rotation += if self.rotation.dot(q) < 0.0 {
            -q * e
        } else {
            q * e
        };
        self.weight += e;
    }

    /// The weighted mean step.
    #[inline]
    pub(crate) fn average(mut self, threshold: f32) -> Motion {
        // The layers' deltas blended as their poses are: below the threshold, no motion
        // fills in.
        if self.weight < threshold {
            self.rotation += Vec4::from(Quat::IDENTITY) * (threshold - self.weight);
            self.weight = threshold;
        }
        Motion {
            translation: self.translation / self.weight,
            rotation: Quat::from_vec4(self.rotation).normalize(),
        }
    }
}
