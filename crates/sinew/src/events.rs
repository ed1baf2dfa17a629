//! Events of playback: markers passed, loops wrapped, clamped clips finished — counted
//! exactly from a player's step (see [`crate::player::Step`]), whatever its size or
//! direction, so each pass is reported once.

use crate::player::{LoopMode, Player, Step};

/// What happened during an update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Playback passed marker `i` of the animation (`rig.animations()[a].markers[i]`).
    Marker(usize),
    /// The player wrapped around (loop, reset) or bounced (ping-pong).
    Looped,
    /// A clamped player reached its end.
    Finished,
}

/// One event of an update: which layer, which animation, what, and the layer's weight then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// Layer index at the time of the update.
    pub layer: usize,
    /// Animation index in the rig.
    pub animation: usize,
    /// What happened.
    pub kind: EventKind,
    /// The layer's weight during the update (filter out faded layers' events with it).
    pub weight: f32,
}

/// How many times the step passed clip time `time` (markers outside the clip never fire).
/// A marker exactly at the step's end fires now, at its start it fired the step before.
pub fn marker_passes(player: &Player, step: Step, time: f32) -> u64 {
    let len = player.duration();
    let pm = time as f64 - player.start() as f64;
    if !(0.0..=len).contains(&pm) || step.from == step.to {
        return 0;
    }
    let (u0, u1) = (step.from, step.to);
    // Passes of the points pm + k * period inside (u0, u1] (forward) or [u1, u0).
    let count = |pm: f64, period: f64| -> u64 {
        let n = if u1 > u0 {
            ((u1 - pm) / period).floor() - ((u0 - pm) / period).floor()
        } else {
            ((u0 - pm) / period).ceil() - ((u1 - pm) / period).ceil()
        };
        n.clamp(0.0, u64::MAX as f64) as u64
    };
    match player.mode {
        _ if len <= 0.0 => 0,
        LoopMode::Loop => count(pm, len),
        LoopMode::PingPong => {
            let there = count(pm, 2.0 * len);
            // The way back passes 2 * len - pm, unless that is the same turning point.
            let back = if pm == 0.0 || pm == len {
                0
            } else {
                count(2.0 * len - pm, 2.0 * len)
            };
            there + back
        }
        LoopMode::Clamp | LoopMode::Reset => {
            let inside = if u1 > u0 {
                u0 < pm && pm <= u1
            } else {
                u1 <= pm && pm < u0
            };
            inside as u64
        }
    }
}

/// How many loop wraps (or ping-pong bounces) the step made.
pub(crate) fn wraps(player: &Player, step: Step) -> u64 {
    let len = player.duration();
    if len <= 0.0 {
        return 0;
    }
    match player.mode {
        // Loop points k * len inside (from, to] forward, [to, from) backward.
        LoopMode::Loop | LoopMode::PingPong => {
            // Common case first: the step stays inside one loop (or ping-pong half).
            let lo = if step.from < len { 0.0 } else { len };
            if step.from >= 0.0 && step.to >= lo && step.to < lo + len {
                return 0;
            }
            let (u0, u1) = (step.from / len, step.to / len);
            let k = if u1 > u0 {
                u1.floor() - u0.floor()
            } else {
                u0.ceil() - u1.ceil()
            };
            k.clamp(0.0, u64::MAX as f64) as u64
        }
        LoopMode::Reset => {
            let forward = player.phase() == 0.0 && step.to >= len && step.from < len;
            let backward = player.phase() == len && step.to == 0.0 && step.from >= 0.0;
            (forward || backward) as u64
        }
        LoopMode::Clamp => 0,
    }
}
