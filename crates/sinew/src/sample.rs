//! The runtime (playback) form of a [`Clip`], built once from the editable clip.
//!
//! Key times are stored once per distinct time line (soldier's 174 channels share 3), values
//! in flat arrays, constant channels folded to one value. A [`Cursor`] per instance remembers
//! the key segment of every time line, so advancing by a frame is O(1) and a random seek is a
//! binary search. Sampling gives the same results as the reference sampler of the tests (same
//! clamping, lerp, DirectXMath's shortest-arc slerp rule, STEP and CUBICSPLINE), with a
//! trig-free slerp accurate to about 1e-7; nothing allocates per frame.

use std::collections::HashMap;

use glam::{Quat, Vec3};

use crate::clip::{Channel, Clip, Interpolation};
use crate::compressed::CompressedClip;
use crate::error::{JobError, check_len};
use crate::interpolate::KeyValue;
use crate::transform::Transform;

/// Eberly's slerp polynomial coefficients ([`slerp_fast`]), `u_i` and `v_i`.
const MU: f32 = 1.901_107_5;
pub(crate) const SLERP_U: [f32; 8] = [
    1.0 / 3.0,
    1.0 / 10.0,
    1.0 / 21.0,
    1.0 / 36.0,
    1.0 / 55.0,
    1.0 / 78.0,
    1.0 / 105.0,
    MU / 136.0,
];
pub(crate) const SLERP_V: [f32; 8] = [
    1.0 / 3.0,
    2.0 / 5.0,
    3.0 / 7.0,
    4.0 / 9.0,
    5.0 / 11.0,
    6.0 / 13.0,
    7.0 / 15.0,
    MU * 8.0 / 17.0,
];

/// Shortest-arc slerp with DirectXMath's rule (plain weights when `cos >= 1 - 1e-5`), not
/// renormalised; for keys up to ~91° of rotation apart the sine ratios come from Eberly's
/// polynomial ("A Fast and Accurate Estimate for SLERP", 2011, error below 2e-8 there)
/// instead of `sin`/`atan2`; farther apart it is [`crate::interpolate::slerp`].
#[inline]
pub fn slerp_fast(a: Quat, b: Quat, s: f32) -> Quat {
    let mut x = a.dot(b);
    let sign = if x < 0.0 {
        x = -x;
        -1.0
    } else {
        1.0
    };
    if x >= 1.0 - 1e-5 {
        return a * (1.0 - s) + b * (s * sign);
    }
    if x < 0.7 {
        // Keys more than ~91° of rotation apart: the polynomial loses accuracy there.
        return crate::interpolate::slerp(a, b, s);
    }
    let xm1 = x - 1.0;
    let d = 1.0 - s;
    let (s2, d2) = (s * s, d * d);
    let mut ct = 1.0;
    let mut cd = 1.0;
    // Each term scales the tail by about v * (1 - x): for x >= 0.99 four terms leave < 1e-9.
    let terms = if x >= 0.99 { 4 } else { 8 };
    for i in (0..terms).rev() {
        ct = 1.0 + (SLERP_U[i] * s2 - SLERP_V[i]) * xm1 * ct;
        cd = 1.0 + (SLERP_U[i] * d2 - SLERP_V[i]) * xm1 * cd;
    }
    a * (d * cd) + b * (sign * s * ct)
}

/// How one channel of one bone is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// Not animated: the rest value.
    Rest,
    /// Every key holds the same value: `values[at]`.
    Constant,
    /// Keys on time line `line`, values from `at`.
    Keyed(u32, Interpolation),
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot {
    kind: Kind,
    at: u32,
}

/// A named point in a clip's time line, reported as an event each time playback passes it
/// (see [`crate::mixer`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// The event's name ("foot_down_l").
    pub name: String,
    /// Clip time in seconds (the clip's own time line).
    pub time: f32,
}

/// A clip in playback form (see the module note). Build with [`Animation::new`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Animation {
    /// The clip's name.
    pub name: String,
    /// Event markers, in any order (none from the loaders; add your own).
    pub markers: Vec<Marker>,
    /// Earliest key time (seconds).
    pub start: f32,
    /// Latest key time (seconds).
    pub end: f32,
    times: Vec<f32>,
    lines: Vec<(u32, u32)>,
    slots: Vec<[Slot; 3]>,
    vec3s: Vec<Vec3>,
    quats: Vec<Quat>,
    /// Set for an animation sampled from a compressed block (the key arrays are then empty).
    packed: Option<CompressedClip>,
}

/// Per-instance sampling state: the current key segment of each time line of an animation.
///
/// A cursor only speeds sampling up; it never changes the result. One cursor with room for
/// the most time lines of a set of animations ([`crate::Rig::cursor`]) can sample any of
/// them: after a switch the first sample just searches.
#[derive(Clone, Debug, Default)]
pub struct Cursor {
    keys: Vec<u32>,
    /// Per time line: key index and fraction; a negative fraction means "exactly this key".
    segs: Vec<(u32, f32)>,
}

impl Cursor {
    /// A cursor with room for `lines` time lines (fits any animation with at most that many).
    pub fn with_lines(lines: usize) -> Self {
        Self {
            keys: vec![0; lines],
            segs: vec![(0, -1.0); lines],
        }
    }

    /// Bytes this cursor holds on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.keys.capacity() * size_of::<u32>() + self.segs.capacity() * size_of::<(u32, f32)>()
    }

    /// How many time lines this cursor has room for.
    pub fn lines(&self) -> usize {
        self.keys.len()
    }
}

impl Animation {
    /// Builds the playback form of `clip` (validated with [`Clip::validate`] first).
    pub fn new(clip: &Clip) -> Self {
        let mut a = Animation {
            name: clip.name.clone(),
            start: clip.start_time(),
            end: clip.end_time(),
            ..Default::default()
        };
        let mut known: HashMap<Vec<u32>, u32> = HashMap::new();
        for track in &clip.tracks {
            let t = a.slot_vec3(&track.translation, &mut known);
            let r = a.slot_quat(&track.rotation, &mut known);
            let s = a.slot_vec3(&track.scale, &mut known);
            a.slots.push([t, r, s]);
        }
        a
    }

    /// An animation sampled from a compressed clip (see [`crate::compressed`]): the same
    /// sampling calls, cursors accepted and not needed.
    pub fn from_compressed(clip: CompressedClip) -> Self {
        Animation {
            name: clip.name.clone(),
            start: clip.start(),
            end: clip.end(),
            packed: Some(clip),
            ..Default::default()
        }
    }

    /// The compressed clip this animation samples, if it is one.
    pub fn compressed(&self) -> Option<&CompressedClip> {
        self.packed.as_ref()
    }

    /// Bytes of key data this animation holds (times, values, tables; or the compressed
    /// block).
    pub fn data_bytes(&self) -> usize {
        match &self.packed {
            Some(c) => c.byte_len(),
            None => {
                self.times.len() * 4
                    + self.lines.len() * 8
                    + self.slots.len() * size_of::<[Slot; 3]>()
                    + self.vec3s.len() * 12
                    + self.quats.len() * 16
            }
        }
    }

    fn line(&mut self, times: &[f32], known: &mut HashMap<Vec<u32>, u32>) -> u32 {
        let key: Vec<u32> = times.iter().map(|t| t.to_bits()).collect();
        *known.entry(key).or_insert_with(|| {
            self.lines
                .push((self.times.len() as u32, times.len() as u32));
            self.times.extend_from_slice(times);
            (self.lines.len() - 1) as u32
        })
    }

    fn kind<T: Copy + PartialEq>(
        &mut self,
        c: &Channel<T>,
        known: &mut HashMap<Vec<u32>, u32>,
    ) -> Option<Kind> {
        if c.is_empty() {
            return Some(Kind::Rest);
        }
        let constant = c.interpolation != Interpolation::CubicSpline
            && c.values.windows(2).all(|w| w[0] == w[1]);
        if constant || c.times.len() == 1 {
            return None;
        }
        Some(Kind::Keyed(self.line(&c.times, known), c.interpolation))
    }

    fn slot_vec3(&mut self, c: &Channel<Vec3>, known: &mut HashMap<Vec<u32>, u32>) -> Slot {
        let at = self.vec3s.len() as u32;
        match self.kind(c, known) {
            Some(Kind::Rest) => Slot {
                kind: Kind::Rest,
                at: 0,
            },
            None => {
                self.vec3s.push(c.value(0));
                Slot {
                    kind: Kind::Constant,
                    at,
                }
            }
            Some(kind) => {
                self.vec3s.extend_from_slice(&c.values);
                Slot { kind, at }
            }
        }
    }

    fn slot_quat(&mut self, c: &Channel<Quat>, known: &mut HashMap<Vec<u32>, u32>) -> Slot {
        let at = self.quats.len() as u32;
        match self.kind(c, known) {
            Some(Kind::Rest) => Slot {
                kind: Kind::Rest,
                at: 0,
            },
            None => {
                self.quats.push(c.value(0));
                Slot {
                    kind: Kind::Constant,
                    at,
                }
            }
            Some(kind) => {
                self.quats.extend_from_slice(&c.values);
                Slot { kind, at }
            }
        }
    }

    /// Number of bones (tracks).
    pub fn bone_count(&self) -> usize {
        match &self.packed {
            Some(c) => c.bone_count(),
            None => self.slots.len(),
        }
    }

    /// Number of distinct key time lines.
    pub fn time_line_count(&self) -> usize {
        self.lines.len()
    }

    /// A cursor for sampling this animation (one per playing instance).
    pub fn cursor(&self) -> Cursor {
        Cursor::with_lines(self.lines.len())
    }

    /// Samples every bone at time `t` into `out` (local transforms), moving `cursor`.
    /// Allocates nothing.
    pub fn sample(
        &self,
        cursor: &mut Cursor,
        rest: &[Transform],
        t: f32,
        out: &mut [Transform],
    ) -> Result<(), JobError> {
        if let Some(c) = &self.packed {
            return c.sample(rest, t, out);
        }
        check_len("Animation::sample rest", self.slots.len(), rest.len())?;
        check_len("Animation::sample output", self.slots.len(), out.len())?;
        if cursor.keys.len() < self.lines.len() || cursor.segs.len() < self.lines.len() {
            return Err(JobError::Length {
                what: "Animation::sample cursor (time lines, at least)",
                expected: self.lines.len(),
                got: cursor.keys.len().min(cursor.segs.len()),
            });
        }
        for (l, &(off, len)) in self.lines.iter().enumerate() {
            let ts = &self.times[off as usize..(off + len) as usize];
            cursor.segs[l] = segment(ts, t, &mut cursor.keys[l]);
        }
        for ((o, slots), r) in out.iter_mut().zip(&self.slots).zip(rest) {
            o.translation = self.eval(&self.vec3s, slots[0], r.translation, cursor);
            o.rotation = self.eval_quat(slots[1], r.rotation, cursor);
            o.scale = self.eval(&self.vec3s, slots[2], r.scale, cursor);
        }
        Ok(())
    }

    /// Samples one bone at `t` without a cursor (a binary search per time line it uses);
    /// `rest` is that bone's rest transform. `None` when `bone` is out of range.
    pub fn sample_bone(&self, bone: usize, rest: &Transform, t: f32) -> Option<Transform> {
        if let Some(c) = &self.packed {
            return c.sample_bone(bone, rest, t);
        }
        let slots = self.slots.get(bone)?;
        let mut keys = [0u32; 3];
        let mut segs = [(0u32, -1.0f32); 3];
        for (c, slot) in slots.iter().enumerate() {
            if let Kind::Keyed(line, _) = slot.kind {
                let (off, len) = self.lines[line as usize];
                let ts = &self.times[off as usize..(off + len) as usize];
                segs[c] = segment(ts, t, &mut keys[c]);
            }
        }
        let one = |c: usize| match slots[c].kind {
            Kind::Keyed(line, interp) => {
                let (i, s) = segs[c];
                (line, interp, i, s)
            }
            _ => (0, Interpolation::Linear, 0, -1.0),
        };
        let vec3 = |c: usize, rest: Vec3| match slots[c].kind {
            Kind::Rest => rest,
            Kind::Constant => self.vec3s[slots[c].at as usize],
            Kind::Keyed(..) => {
                let (line, interp, i, s) = one(c);
                keyed(
                    &self.vec3s[slots[c].at as usize..],
                    i as usize,
                    s,
                    interp,
                    || self.dt(line, i),
                )
            }
        };
        let rotation = match slots[1].kind {
            Kind::Rest => rest.rotation,
            Kind::Constant => self.quats[slots[1].at as usize],
            Kind::Keyed(..) => {
                let (line, interp, i, s) = one(1);
                let v = &self.quats[slots[1].at as usize..];
                match interp {
                    Interpolation::Linear if s >= 0.0 => {
                        slerp_fast(v[i as usize], v[i as usize + 1], s)
                    }
                    _ => keyed(v, i as usize, s, interp, || self.dt(line, i)),
                }
            }
        };
        Some(Transform {
            translation: vec3(0, rest.translation),
            rotation,
            scale: vec3(2, rest.scale),
        })
    }

    #[inline]
    fn eval(&self, values: &[Vec3], slot: Slot, rest: Vec3, cursor: &Cursor) -> Vec3 {
        match slot.kind {
            Kind::Rest => rest,
            Kind::Constant => values[slot.at as usize],
            Kind::Keyed(line, interp) => {
                let (i, s) = cursor.segs[line as usize];
                let v = &values[slot.at as usize..];
                keyed(v, i as usize, s, interp, || self.dt(line, i))
            }
        }
    }

    #[inline]
    fn eval_quat(&self, slot: Slot, rest: Quat, cursor: &Cursor) -> Quat {
        match slot.kind {
            Kind::Rest => rest,
            Kind::Constant => self.quats[slot.at as usize],
            Kind::Keyed(line, interp) => {
                let (i, s) = cursor.segs[line as usize];
                let v = &self.quats[slot.at as usize..];
                let i = i as usize;
                match interp {
                    Interpolation::Linear if s >= 0.0 => slerp_fast(v[i], v[i + 1], s),
                    _ => keyed(v, i, s, interp, || self.dt(line, i as u32)),
                }
            }
        }
    }

    #[inline]
    fn dt(&self, line: u32, i: u32) -> f32 {
        let (off, len) = self.lines[line as usize];
        let k = (off + i) as usize;
        if i + 1 < len {
            self.times[k + 1] - self.times[k]
        } else {
            0.0
        }
    }
}

/// A keyed value at segment `(i, s)` (`s < 0`: exactly key `i`).
#[inline]
fn keyed<T: KeyValue>(v: &[T], i: usize, s: f32, interp: Interpolation, dt: impl Fn() -> f32) -> T {
    let cubic = interp == Interpolation::CubicSpline;
    if s < 0.0 {
        return if cubic { v[3 * i + 1] } else { v[i] };
    }
    match interp {
        Interpolation::Linear => T::interpolate(v[i], v[i + 1], s),
        Interpolation::Step => v[i],
        Interpolation::CubicSpline => {
            let dt = dt();
            let (s2, s3) = (s * s, s * s * s);
            T::combine(
                [v[3 * i + 1], v[3 * i + 2], v[3 * i + 4], v[3 * i + 3]],
                [
                    2.0 * s3 - 3.0 * s2 + 1.0,
                    (s3 - 2.0 * s2 + s) * dt,
                    -2.0 * s3 + 3.0 * s2,
                    (s3 - s2) * dt,
                ],
            )
            .finish_spline()
        }
    }
}

/// The segment of `t` in `ts` (at least 2 keys), starting the search at `*key`: O(1) when
/// `t` moved to the same or the next segment, binary search otherwise.
#[inline]
fn segment(ts: &[f32], t: f32, key: &mut u32) -> (u32, f32) {
    let n = ts.len();
    // NaN is held at the first key, as `find_segment` does.
    if t.is_nan() || t <= ts[0] {
        *key = 0;
        return (0, -1.0);
    }
    if t >= ts[n - 1] {
        *key = (n - 2) as u32;
        return ((n - 1) as u32, -1.0);
    }
    let mut i = (*key as usize).min(n - 2);
    if !(ts[i] <= t && t < ts[i + 1]) {
        if i + 2 < n && ts[i + 1] <= t && t < ts[i + 2] {
            i += 1;
        } else {
            i = ts.partition_point(|&k| k <= t) - 1;
        }
    }
    *key = i as u32;
    (i as u32, (t - ts[i]) / (ts[i + 1] - ts[i]))
}
