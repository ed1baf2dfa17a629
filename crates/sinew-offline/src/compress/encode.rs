//! Encoding one channel: constant and rest detection, per-segment range reduction, the bit
//! count and the kept keys, then the whole block.

use glam::{Quat, Vec3};

use sinew::compressed::format::{
    MAX_BITS, SEGMENT_FRAMES, comp_index, dequant, dequant_rotation, mix, rotation_range,
    stored_comps,
};

/// Smallest magnitude a dropped rotation component may reach in its segment.
const MIN_DROPPED: f32 = 0.3;

/// One animated-or-not channel of one bone, with its reference values.
pub(crate) struct Chan {
    pub bone: usize,
    /// 0 translation, 1 rotation, 2 scale.
    pub kind: u32,
    pub step: bool,
    /// Model-space distance per unit of error in this channel (see [`Chan::error`]).
    pub weight: f32,
    /// Reference values at every evaluation time (frames and midpoints), rotations
    /// normalised and sign-continuous; xyz(w).
    pub values: Vec<[f32; 4]>,
    /// The rest value.
    pub rest: [f32; 4],
    /// Rotations: per segment the dropped component and its sign.
    pub drops: Vec<(u32, f32)>,
    /// Per component: clip min and extent of what segments store (as the sampler decodes
    /// them).
    pub range: [f32; 8],
    /// Rotations: the clip range as stored, min\[4\] and extent\[4\] in 255ths of [-1, 1].
    pub range_bytes: [u8; 8],
}

/// How a channel is stored.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Enc {
    Rest,
    Constant([f32; 4]),
    Animated(Vec<SegEnc>),
}

/// One channel in one segment.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SegEnc {
    pub mask: u32,
    /// Bit count per stored component (unused ones 0).
    pub bits: [u8; 4],
    /// The dropped rotation component (4: none; 0 for vectors).
    pub drop: u8,
    pub ranges: [u8; 8],
    /// Three integers per kept key.
    pub q: Vec<u32>,
}

impl Chan {
    /// Model-space error of value `v` against evaluation sample `e`.
    #[inline]
    pub fn error(&self, v: [f32; 4], e: usize) -> f32 {
        let r = self.values[e];
        if self.kind == 1 {
            // Unit quaternions q, r at angle θ: |q - r| = 2 sin(θ / 4), accurate in f32 for
            // tiny angles (where 1 - cos would round to 0); the point at distance `weight`
            // moves 2 sin(θ / 2) * weight ≈ 2 |q - r| * weight.
            let s = if v[0] * r[0] + v[1] * r[1] + v[2] * r[2] + v[3] * r[3] < 0.0 {
                -1.0
            } else {
                1.0
            };
            let d = Quat::from_array(v) - Quat::from_array(r) * s;
            2.0 * d.length() * self.weight
        } else {
            let d = Vec3::new(v[0] - r[0], v[1] - r[1], v[2] - r[2]);
            d.length() * self.weight
        }
    }

    fn comps(&self) -> usize {
        if self.kind == 1 { 4 } else { 3 }
    }

    /// The dropped component of segment `k` (0 for vectors; 4: none dropped).
    #[inline]
    fn drop_of(&self, k: usize) -> u32 {
        if self.kind == 1 { self.drops[k].0 } else { 0 }
    }

    /// Components segment `k` stores per key.
    #[inline]
    fn ncomp(&self, k: usize) -> usize {
        stored_comps(self.kind == 1, self.drop_of(k))
    }

    /// The stored component `c` of segment `k` and its index in xyzw.
    #[inline]
    fn stored(&self, k: usize, c: usize) -> usize {
        comp_index(self.kind == 1, self.drop_of(k), c)
    }

    /// Chooses each segment's dropped rotation component (largest smallest magnitude, made
    /// positive; none when no component stays clear of zero) and the clip ranges of what
    /// the segments store.
    pub fn prepare(&mut self, frames: usize) {
        let segments = segment_count(frames);
        if self.kind == 1 {
            self.drops = (0..segments)
                .map(|k| {
                    let (e0, e1) = eval_span(k, frames);
                    let mut best = (3, 1.0, f32::MIN);
                    for c in 0..4 {
                        for sign in [1.0f32, -1.0] {
                            let low = (e0..=e1)
                                .map(|e| sign * self.values[e][c])
                                .fold(f32::MAX, f32::min);
                            if low > best.2 {
                                best = (c as u32, sign, low);
                            }
                        }
                    }
                    // Rebuilding a component below ~0.3 loses precision (and at 0, its sign).
                    if best.2 < MIN_DROPPED {
                        (4, 1.0)
                    } else {
                        (best.0, best.1)
                    }
                })
                .collect();
        }
        let mut lo = [f32::MAX; 4];
        let mut hi = [f32::MIN; 4];
        for k in 0..segments {
            let (f0, n) = segment_frames(k, frames);
            for f in f0..f0 + n {
                for c in 0..self.ncomp(k) {
                    let i = self.stored(k, c);
                    let v = self.value(k, 2 * f, i);
                    lo[i] = lo[i].min(v);
                    hi[i] = hi[i].max(v);
                }
            }
        }
        for i in 0..4 {
            let (min, ext) = if lo[i] <= hi[i] {
                (lo[i], hi[i] - lo[i])
            } else {
                (0.0, 0.0)
            };
            if self.kind == 1 {
                // In 255ths of [-1, 1], widened to cover (what the sampler decodes).
                let m8 = ((min + 1.0) * 127.5).floor().clamp(0.0, 255.0);
                let top = if lo[i] <= hi[i] {
                    ((hi[i] + 1.0) * 127.5).ceil().clamp(m8, 255.0)
                } else {
                    m8
                };
                self.range_bytes[i] = m8 as u8;
                self.range_bytes[4 + i] = (top - m8) as u8;
                (self.range[i], self.range[4 + i]) = rotation_range(m8 as u8, (top - m8) as u8);
            } else {
                self.range[i] = min;
                self.range[4 + i] = ext;
            }
        }
    }

    /// Component `i` (xyzw) of sample `e` as segment `k` stores it (sign applied).
    #[inline]
    fn value(&self, k: usize, e: usize, i: usize) -> f32 {
        let s = if self.kind == 1 { self.drops[k].1 } else { 1.0 };
        s * self.values[e][i]
    }

    /// The channel's encoding with error budget `budgets[k]` in segment `k` (model units).
    pub fn encode(&self, times: &[f32], frames: usize, budgets: &[f32]) -> Enc {
        let n = self.comps();
        let tight = budgets.iter().copied().fold(f32::MAX, f32::min);
        // Constant: the middle of the value box (normalised for rotations).
        let mut lo = [f32::MAX; 4];
        let mut hi = [f32::MIN; 4];
        for v in &self.values {
            for c in 0..n {
                lo[c] = lo[c].min(v[c]);
                hi[c] = hi[c].max(v[c]);
            }
        }
        let mut mid = [0.0; 4];
        for c in 0..n {
            mid[c] = 0.5 * (lo[c] + hi[c]);
        }
        if n == 4 {
            mid = Quat::from_array(mid).normalize().to_array();
        }
        let within = |v: [f32; 4]| (0..self.values.len()).all(|e| self.error(v, e) <= tight);
        if within(self.rest) {
            return Enc::Rest;
        }
        if frames < 2 || within(mid) {
            return Enc::Constant(mid);
        }
        Enc::Animated(
            (0..segment_count(frames))
                .map(|k| self.encode_segment(times, k, frames, budgets[k]))
                .collect(),
        )
    }

    /// Segment `k`'s encoding within `budget`: over a ladder of bit counts, the one whose
    /// kept keys cost the fewest bits.
    fn encode_segment(&self, times: &[f32], k: usize, frames: usize, budget: f32) -> SegEnc {
        let (f0, n) = segment_frames(k, frames);
        let nc = self.ncomp(k);
        let drop = self.drop_of(k);
        let ranges = self.segment_ranges(k, f0, n);
        let mut best: Option<SegEnc> = None;
        let mut best_cost = usize::MAX;
        let mut q = vec![[0u32; 4]; n];
        let mut dk = vec![[0.0f32; 4]; n];
        // Each component's value range in this segment, and the widest.
        let mut widths = [0.0f32; 4];
        for (c, w) in widths.iter_mut().enumerate().take(nc) {
            let i = self.stored(k, c);
            *w = self.range[4 + i] * (1.0 / 255.0) * ranges[2 * c + 1] as f32;
        }
        let widest = widths.iter().copied().fold(0.0, f32::max);
        // A ladder of quantisation steps, one per bit count of the widest component; each
        // component takes the fewest bits whose step is no coarser.
        for level in (0..=MAX_BITS).chain(std::iter::once(MAX_BITS)) {
            let last = best.is_none() && level == MAX_BITS;
            let bits = level_bits(&widths[..nc], widest, level, last);
            let per_key: usize = bits.iter().map(|&b| b as usize).sum();
            if 2 * per_key >= best_cost && !last {
                if level > 0 {
                    break;
                }
                continue;
            }
            self.quantise(k, f0, &ranges, &bits, &mut q, &mut dk);
            let mask = match self.reduce(times, f0, n, &dk, drop, budget) {
                Some(m) => m,
                // Nothing met the budget (it is below f32 precision): every key, full bits.
                None if last => {
                    if n == 32 {
                        u32::MAX
                    } else {
                        (1u32 << n) - 1
                    }
                }
                None => continue,
            };
            let cost = mask.count_ones() as usize * per_key;
            if cost < best_cost || last {
                best_cost = cost;
                best = Some(SegEnc {
                    mask,
                    bits: bits.map(|b| b as u8),
                    drop: drop as u8,
                    ranges,
                    q: (0..n)
                        .filter(|j| mask >> j & 1 == 1)
                        .flat_map(|j| q[j].into_iter().take(nc))
                        .collect(),
                });
            }
            if last {
                break;
            }
        }
        best.expect("the last bit count always gives an encoding")
    }

    /// Segment `k`'s range (frames `f0..f0 + n`) per stored component: (min, extent) bytes
    /// in 255ths of the clip range, widened to cover.
    fn segment_ranges(&self, k: usize, f0: usize, n: usize) -> [u8; 8] {
        let mut ranges = [0u8; 8];
        for c in 0..self.ncomp(k) {
            let i = self.stored(k, c);
            let (min, ext) = (self.range[i], self.range[4 + i]);
            if ext > 0.0 {
                let (mut a, mut b) = (f32::MAX, f32::MIN);
                for f in f0..f0 + n {
                    let v = self.value(k, 2 * f, i);
                    a = a.min(v);
                    b = b.max(v);
                }
                let s0 = (((a - min) / ext) * 255.0).floor().clamp(0.0, 255.0);
                let s1 = (((b - min) / ext) * 255.0).ceil().clamp(s0, 255.0);
                ranges[2 * c] = s0 as u8;
                ranges[2 * c + 1] = (s1 - s0) as u8;
            }
        }
        ranges
    }

    /// Quantises segment `k`'s frames (from `f0`, one per entry of `q`) with `bits` per
    /// stored component: the integers into `q`, the values they decode to into `dk`.
    fn quantise(
        &self,
        k: usize,
        f0: usize,
        ranges: &[u8; 8],
        bits: &[u32; 4],
        q: &mut [[u32; 4]],
        dk: &mut [[f32; 4]],
    ) {
        let nc = self.ncomp(k);
        let mut base = [(0.0, 0.0); 4];
        for (c, bc) in base.iter_mut().enumerate().take(nc) {
            let i = self.stored(k, c);
            *bc = if self.kind == 1 {
                let r = &self.range_bytes;
                dequant_rotation(r[i], r[4 + i], ranges[2 * c], ranges[2 * c + 1], bits[c])
            } else {
                dequant(
                    self.range[i],
                    self.range[4 + i],
                    ranges[2 * c],
                    ranges[2 * c + 1],
                    bits[c],
                )
            };
        }
        for j in 0..q.len() {
            for c in 0..nc {
                let (b0, st) = base[c];
                let levels = if bits[c] == 0 {
                    0.0
                } else {
                    ((1u64 << bits[c]) - 1) as f32
                };
                let v = self.value(k, 2 * (f0 + j), self.stored(k, c));
                let qi = if st > 0.0 {
                    ((v - b0) / st).round().clamp(0.0, levels)
                } else {
                    0.0
                };
                q[j][c] = qi as u32;
                dk[j][c] = b0 + st * qi;
            }
        }
    }

    /// Greedy key removal over decoded keys `dk`: from each kept key, the farthest next key
    /// whose interpolation meets `budget` at every sample between (frames and midpoints).
    /// `None` when even neighbouring keys miss it (too few bits).
    fn reduce(
        &self,
        times: &[f32],
        f0: usize,
        n: usize,
        dk: &[[f32; 4]],
        drop: u32,
        budget: f32,
    ) -> Option<u32> {
        let span_ok = |a: usize, z: usize| -> bool {
            let (ta, tz) = (times[2 * (f0 + a)], times[2 * (f0 + z)]);
            (2 * (f0 + a)..=2 * (f0 + z)).all(|e| {
                let t = times[e];
                let u = if self.step {
                    if t >= tz { 1.0 } else { 0.0 }
                } else {
                    ((t - ta) / (tz - ta)).clamp(0.0, 1.0)
                };
                let v = mix(self.kind == 1, dk[a], dk[z], u, drop);
                self.error(v, e) <= budget
            })
        };
        let mut mask = 1u32;
        let mut a = 0;
        while a + 1 < n {
            if !span_ok(a, a + 1) {
                return None;
            }
            let mut z = a + 1;
            while z + 1 < n && span_ok(a, z + 1) {
                z += 1;
            }
            mask |= 1 << z;
            a = z;
        }
        Some(mask)
    }
}

/// The bit count of each component of value range `widths` at rung `level` of the ladder
/// (steps of the `widest` range over `level` bits): the fewest bits whose step is no
/// coarser; on the `last` rung, every component at full bits.
fn level_bits(widths: &[f32], widest: f32, level: u32, last: bool) -> [u32; 4] {
    let step = if level == 0 {
        widest
    } else {
        widest / ((1u64 << level) - 1) as f32
    };
    let mut bits = [0u32; 4];
    for (c, &w) in widths.iter().enumerate() {
        bits[c] = if last {
            MAX_BITS
        } else {
            (0..=level)
                .find(|&b| {
                    let s = if b == 0 {
                        w
                    } else {
                        w / ((1u64 << b) - 1) as f32
                    };
                    s <= step
                })
                .unwrap_or(level)
        };
    }
    bits
}

/// Number of segments for `frames` frames (0 for a single frame).
pub(crate) fn segment_count(frames: usize) -> usize {
    frames.saturating_sub(1).div_ceil(SEGMENT_FRAMES - 1)
}

/// First frame and frame count of segment `k`.
pub(crate) fn segment_frames(k: usize, frames: usize) -> (usize, usize) {
    let f0 = k * (SEGMENT_FRAMES - 1);
    (f0, (frames - f0).min(SEGMENT_FRAMES))
}

/// First and last evaluation sample (frames at even indices, midpoints at odd) of segment `k`.
pub(crate) fn eval_span(k: usize, frames: usize) -> (usize, usize) {
    let (f0, n) = segment_frames(k, frames);
    (2 * f0, 2 * (f0 + n - 1))
}

/// The segment that sampling uses at evaluation sample `e`.
pub(crate) fn segment_of(e: usize, frames: usize) -> usize {
    (e / 2).min(frames.saturating_sub(2)) / (SEGMENT_FRAMES - 1)
}
