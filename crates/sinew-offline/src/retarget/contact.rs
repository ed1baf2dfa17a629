//! Foot contacts of the source's motion: the runs of key times where a foot's ankle is down
//! (near the lowest it goes in the clip) and still (it hardly moves across the floor). The
//! retargeted feet are pinned there (see [`super::lock`]), since a target with other
//! proportions slides its feet where the source's stand.

use glam::Vec3;

/// An ankle within this share of the leg's length above the lowest it goes is down.
const DOWN: f32 = 0.05;
/// An ankle moving across the floor slower than this share of the leg's length a second is
/// still.
const STILL: f32 = 0.25;
/// Runs shorter than this (seconds) are not contacts (a foot passing its lowest point).
const SHORTEST: f32 = 0.1;
/// How long (seconds) what is done to a planted foot takes to blend in before its contact
/// and out after it.
pub(crate) const BLEND: f32 = 0.15;

/// One foot contact of the source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// 0 for the left foot, 1 for the right.
    pub foot: usize,
    /// The first key (an index into the retargeted clip's key times).
    pub first: usize,
    /// The last key.
    pub last: usize,
    /// The first key's time (seconds, on the clip's time line).
    pub start: f32,
    /// The last key's time.
    pub end: f32,
}

/// The contacts of each foot whose ankle positions (source model space, one per key time
/// of `times`) are in `ankles[foot]`, with the source's up `up` and leg length `leg`.
pub(crate) fn find(times: &[f32], ankles: &[Vec<Vec3>; 2], up: Vec3, leg: f32) -> Vec<Contact> {
    let mut out = Vec::new();
    if times.len() < 3 || !(leg.is_finite() && leg > 0.0) {
        return out;
    }
    for (foot, p) in ankles.iter().enumerate() {
        if p.len() != times.len() {
            continue;
        }
        let height = |k: usize| p[k].dot(up);
        let lowest = (0..p.len()).map(height).fold(f32::INFINITY, f32::min);
        let flat = |v: Vec3| v - up * v.dot(up);
        let planted = |k: usize| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(p.len() - 1));
            let dt = times[b] - times[a];
            let speed = if dt > 0.0 {
                flat(p[b] - p[a]).length() / dt
            } else {
                0.0
            };
            height(k) - lowest <= DOWN * leg && speed <= STILL * leg
        };
        let mut k = 0;
        while k < p.len() {
            if !planted(k) {
                k += 1;
                continue;
            }
            let first = k;
            while k + 1 < p.len() && planted(k + 1) {
                k += 1;
            }
            if times[k] - times[first] >= SHORTEST {
                out.push(Contact {
                    foot,
                    first,
                    last: k,
                    start: times[first],
                    end: times[k],
                });
            }
            k += 1;
        }
    }
    out.sort_by(|a, b| a.start.total_cmp(&b.start).then(a.foot.cmp(&b.foot)));
    out
}

/// How much foot `foot` is planted at time `t`, by `contacts`: 1 inside one, falling to 0
/// over [`BLEND`] before and after; with the index of the contact that weighs most, `None`
/// where the foot is free.
pub(crate) fn weight_at(contacts: &[Contact], foot: usize, t: f32) -> Option<(f32, usize)> {
    (contacts.iter().enumerate())
        .filter(|(_, c)| c.foot == foot)
        .map(|(k, c)| {
            let w = if t < c.start {
                1.0 - (c.start - t) / BLEND
            } else if t > c.end {
                1.0 - (t - c.end) / BLEND
            } else {
                1.0
            };
            (w, k)
        })
        .filter(|(w, _)| *w > 0.0)
        .max_by(|a, b| a.0.total_cmp(&b.0))
}
