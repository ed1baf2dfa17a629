//! The runtime form of a compressed clip: one validated block of little-endian 32-bit words,
//! sampled in place (no decoding pass, no per-instance state).
//!
//! Built offline by [`crate::compress`] and stored as is in a `.snw` file, so loading is a
//! bounds check of the block and sampling reads it directly. Layout (all offsets follow
//! from the counts in the header, so nothing in the block points anywhere):
//!
//! | words | what |
//! |---|---|
//! | 16 | header: bones, frames F, animated channels A, segments S, constant words C, flags, start, end, 1/step, data bytes, 6 reserved |
//! | F, ⌈F/2⌉ or 0 | frame times (f32 seconds, strictly increasing: the clip's key times); on a grid within a step of `start + i * step` (flag 2), 16-bit offsets from it in units of `step / 32768`; none on a uniform grid (flag 1) |
//! | C | constant channels: `bone \| channel << 16` (channel 0 T, 1 R, 2 S), then 3 values (4 for R) |
//! | A | animated channel: `bone \| channel << 16 \| step << 18` |
//! | 6 per T/S, 2 per R | per animated channel its clip range: for T and S min\[3\], extent\[3\] (f32); for R, bytes min\[4\], extent\[4\] in 255ths of \[-1, 1\] |
//! | S + 1 | byte offset of each segment in the data (the last is the data length) |
//! | ⌈(bytes + 8) / 4⌉ | data: the segments, then 8 bytes of padding for unaligned reads |
//!
//! Frames are cut into segments of up to [`SEGMENT_FRAMES`] frames, sharing their boundary
//! frame. A segment holds, per animated channel: a `u32` mask of the frames kept (the first
//! and last always), 4 × (min, extent) bytes narrowing the clip range, and 3 bytes holding
//! a bit count per component (5 bits each, 0..=24: each component of a segment gets the
//! bits its own range needs) and for rotations the dropped component (at bit 20; 4: none);
//! then the kept keys' components, bit-packed LSB first, channel after channel. Rotations are
//! stored as their three smallest components (the largest, made positive per segment, is
//! rebuilt).
//!
//! Sampling at any time finds the frame (O(1) on a uniform grid, a binary search otherwise),
//! then per channel finds the kept keys around it with two bit scans and a popcount: forward,
//! backward and random playback cost the same, and the [`crate::animation::Cursor`] is not
//! needed.

use std::sync::Arc;

use glam::{Quat, Vec3};
use thiserror::Error;

use crate::animation::slerp_fast;
use crate::clip::{Channel, Clip, Interpolation, Track};
use crate::error::{JobError, check_len};
use crate::transform::Transform;

/// Frames per segment at most (a segment's kept-frame mask is one `u32`).
pub const SEGMENT_FRAMES: usize = 32;
/// Largest bit count per component.
pub const MAX_BITS: u32 = 24;
/// Words in the block's header.
pub const HEADER_WORDS: usize = 16;
/// Bytes of padding after the data (bit reads fetch 4 bytes at a time).
pub const PADDING: usize = 8;

/// Grid flag: frames are evenly spaced.
pub(crate) const UNIFORM: u32 = 1;
/// Grid flag: frames are within a step of `start + i * step` and stored as 16-bit offsets
/// from it, in units of `step / 32768`.
pub(crate) const JITTER: u32 = 2;

/// What is wrong with a compressed clip's block, and where (a word or byte offset in it).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BlockError {
    /// The block is shorter or longer than its counts say.
    #[error("block of {got} words, its counts need {expected}")]
    Size {
        /// Words the counts imply (saturating).
        expected: usize,
        /// Words present.
        got: usize,
    },
    /// A count or value is out of range.
    #[error("word {word}: {what}")]
    Invalid {
        /// Word offset in the block.
        word: usize,
        /// What was expected.
        what: &'static str,
    },
    /// A segment's contents do not fit its size.
    #[error("segment {segment} (data byte {byte}): {what}")]
    Segment {
        /// Segment index.
        segment: usize,
        /// Byte offset of the segment in the data.
        byte: usize,
        /// What was expected.
        what: &'static str,
    },
}

/// Word offsets of the arrays in a validated block.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Layout {
    bones: usize,
    frames: usize,
    animated: usize,
    segments: usize,
    constants: usize,
    uniform: bool,
    jitter: bool,
    start: f32,
    end: f32,
    step: f32,
    inv_step: f32,
    data_bytes: usize,
    times: usize,
    consts: usize,
    channels: usize,
    ranges: usize,
    range_end: usize,
    segs: usize,
    data: usize,
}

/// A compressed clip (see the module note). Cloning shares the block.
#[derive(Clone, PartialEq)]
pub struct CompressedClip {
    /// The clip's name.
    pub name: String,
    /// The frame times: the block's, or computed once for a uniform grid (which stores none).
    grid: Arc<Vec<f32>>,
    words: Arc<Vec<u32>>,
    first: usize,
    len: usize,
    at: Layout,
}

impl std::fmt::Debug for CompressedClip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CompressedClip")
            .field("name", &self.name)
            .field("bones", &self.at.bones)
            .field("frames", &self.at.frames)
            .field("animated", &self.at.animated)
            .field("bytes", &self.byte_len())
            .finish()
    }
}

/// `1 / (2^b - 1)` for each bit count `b` (0 unused).
const INV_LEVELS: [f32; 32] = {
    let mut t = [0.0f32; 32];
    let mut b = 1;
    while b < 32 {
        t[b] = 1.0 / ((1u64 << b) - 1) as f32;
        b += 1;
    }
    t
};

/// Frame times of a uniform grid: `start + i * step` (f32; builder and reader share it).
pub(crate) fn uniform_times(start: f32, step: f32, frames: usize) -> Vec<f32> {
    (0..frames).map(|i| start + i as f32 * step).collect()
}

/// Frame times of a jittered grid: `start + i * step + d[i] * step / 32768` (f32; builder
/// and reader share it).
pub(crate) fn jitter_times(start: f32, step: f32, d: impl Iterator<Item = i16>) -> Vec<f32> {
    let unit = step * (1.0 / 32768.0);
    d.enumerate()
        .map(|(i, d)| start + i as f32 * step + d as f32 * unit)
        .collect()
}

/// The 16-bit offsets of a jittered grid, two per word (low half first).
fn jitter_offsets(w: &[u32], frames: usize) -> impl Iterator<Item = i16> + '_ {
    (0..frames).map(move |i| (w[i / 2] >> (16 * (i % 2))) as u16 as i16)
}

/// The clip range and segment range of one component as the base and step of its values:
/// a stored integer `q` decodes to `base + step * q`. The builder and the sampler share it.
#[inline]
pub(crate) fn dequant(min: f32, extent: f32, smin: u8, sext: u8, bits: u32) -> (f32, f32) {
    let unit = extent * (1.0 / 255.0);
    if bits == 0 {
        return (min + unit * (smin as f32 + 0.5 * sext as f32), 0.0);
    }
    (
        min + unit * smin as f32,
        unit * sext as f32 * INV_LEVELS[bits as usize & 31],
    )
}

/// A rotation from its stored components: three and the index of the dropped (largest,
/// non-negative) one, or with `drop == 4` all four (normalised here).
#[inline]
pub(crate) fn rebuild(v: [f32; 4], drop: u32) -> Quat {
    if drop >= 4 {
        return Quat::from_array(v).normalize();
    }
    place(
        v,
        (1.0 - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
            .max(0.0)
            .sqrt(),
        drop,
    )
}

#[inline]
fn place(v: [f32; 4], w: f32, drop: u32) -> Quat {
    // Selects, not branches: the dropped component changes from segment to segment.
    let (d0, d1, d2) = (drop == 0, drop <= 1, drop <= 2);
    Quat::from_xyzw(
        if d0 { w } else { v[0] },
        if d0 {
            v[0]
        } else if d1 {
            w
        } else {
            v[1]
        },
        if d1 {
            v[1]
        } else if d2 {
            w
        } else {
            v[2]
        },
        if d2 { v[2] } else { w },
    )
}

/// [`rebuild`] of two keys at once (one SIMD square root for both); the same results.
#[inline]
pub(crate) fn rebuild2(k0: [f32; 4], k1: [f32; 4], drop: u32) -> (Quat, Quat) {
    if drop == 4 {
        return (rebuild(k0, 4), rebuild(k1, 4));
    }
    let d = |v: [f32; 4]| 1.0 - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    let w = glam::Vec4::new(d(k0), d(k1), 0.0, 0.0)
        .max(glam::Vec4::ZERO)
        .sqrt();
    (place(k0, w.x, drop), place(k1, w.y, drop))
}

/// Components stored per key: 3, or 4 for a rotation segment that keeps them all (`drop`
/// 4: no component keeps its sign through the segment, so none can be rebuilt).
#[inline]
pub(crate) fn stored_comps(rotation: bool, drop: u32) -> usize {
    if rotation && drop == 4 { 4 } else { 3 }
}

/// Bits of one key: the sum of the component bit counts in a bit-count word.
#[inline]
pub(crate) fn key_bits(bw: u32) -> usize {
    ((bw & 31) + ((bw >> 5) & 31) + ((bw >> 10) & 31) + ((bw >> 15) & 31)) as usize
}

/// Index in xyzw of stored component `c`.
#[inline]
pub(crate) fn comp_index(rotation: bool, drop: u32, c: usize) -> usize {
    c + (rotation && c as u32 >= drop) as usize
}

/// `bits` bits at bit `pos` of `data` (LSB first). `pos / 8 + 4 <= data.len()` and
/// `bits <= 24` hold in a validated block.
#[inline]
fn read_bits(data: &[u8], pos: usize, bits: u32) -> u32 {
    let b = pos >> 3;
    let w = u32::from_le_bytes([data[b], data[b + 1], data[b + 2], data[b + 3]]);
    (w >> (pos & 7)) & ((1u32 << bits) - 1)
}

/// Bit 23 of a bit-count word: every frame of the segment is kept (no mask stored).
pub(crate) const FULL: u32 = 1 << 23;

/// One channel's header in one segment: `[bit counts, dropped component, FULL: 3 bytes]
/// [kept-frame mask: 4 bytes, absent when FULL] [segment range: (min, extent) bytes per
/// stored component]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Head {
    pub bw: u32,
    pub mask: u32,
    pub ranges: [u8; 8],
    pub len: usize,
}

/// Parses the header at the start of `h` for a channel (`rotation` or not) in a segment of
/// `n` frames; `None` when it runs past `h`.
#[inline]
pub(crate) fn head(h: &[u8], rotation: bool, n: usize) -> Option<Head> {
    let b = h.get(..3)?;
    let bw = u32::from_le_bytes([b[0], b[1], b[2], 0]);
    let (mask, at) = if bw & FULL != 0 {
        (if n >= 32 { u32::MAX } else { (1u32 << n) - 1 }, 3)
    } else {
        let m = h.get(3..7)?;
        (u32::from_le_bytes([m[0], m[1], m[2], m[3]]), 7)
    };
    let comps = stored_comps(rotation, (bw >> 20) & 7);
    let r = h.get(at..at + 2 * comps)?;
    let mut ranges = [0u8; 8];
    ranges[..2 * comps].copy_from_slice(r);
    Some(Head {
        bw,
        mask,
        ranges,
        len: at + 2 * comps,
    })
}

/// Bytes of a channel's clip range: 8 for a rotation, 24 for a vector.
#[inline]
pub(crate) fn range_bytes(rotation: bool) -> usize {
    if rotation { 8 } else { 24 }
}

/// A rotation clip range component from its bytes: (min, extent) in 255ths of [-1, 1].
#[inline]
pub(crate) fn rotation_range(min: u8, extent: u8) -> (f32, f32) {
    (
        -1.0 + (2.0 / 255.0) * min as f32,
        (2.0 / 255.0) * extent as f32,
    )
}

/// Component `comp`'s clip range (min, extent) from a channel's range bytes `r`.
#[inline]
fn component_range(r: &[u8], rotation: bool, comp: usize) -> (f32, f32) {
    if rotation {
        rotation_range(r[comp], r[4 + comp])
    } else {
        let f = |i: usize| f32::from_le_bytes([r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]]);
        (f(comp), f(3 + comp))
    }
}

/// A channel's clip range (min\[4\], extent\[4\]) from its bytes at the start of `r`.
#[inline]
fn clip_range(r: &[u8], rotation: bool) -> [f32; 8] {
    let mut out = [0.0; 8];
    if rotation {
        for c in 0..4 {
            (out[c], out[4 + c]) = rotation_range(r[c], r[4 + c]);
        }
    } else {
        for (i, c) in [0, 1, 2, 4, 5, 6].into_iter().enumerate() {
            out[c] = f32::from_le_bytes([r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]]);
        }
    }
    out
}

/// Where a segment's key bits start: after its header length word and its headers, padded
/// to 4 bytes.
#[inline]
pub(crate) fn keys_start(header_len: usize) -> usize {
    4 + header_len.div_ceil(4) * 4
}

fn word(w: &[u32], i: usize) -> u32 {
    w.get(i).copied().unwrap_or(0)
}

impl CompressedClip {
    /// Validates `words[first..first + len]` as a block and wraps it (no copy). Every count,
    /// offset, mask and bit count is checked here, so sampling never indexes out of range.
    pub fn from_block(
        name: String,
        words: Arc<Vec<u32>>,
        first: usize,
        len: usize,
    ) -> Result<Self, BlockError> {
        let all = words
            .get(first..first.saturating_add(len))
            .ok_or(BlockError::Size {
                expected: first.saturating_add(len),
                got: words.len(),
            })?;
        let at = validate(all)?;
        let grid = if at.uniform {
            uniform_times(at.start, at.step, at.frames)
        } else if at.jitter {
            jitter_times(
                at.start,
                at.step,
                jitter_offsets(&all[at.times..], at.frames),
            )
        } else {
            bytemuck::cast_slice(&all[at.times..at.times + at.frames]).to_vec()
        };
        Ok(Self {
            name,
            grid: Arc::new(grid),
            words,
            first,
            len,
            at,
        })
    }

    /// The block as words (what a `.snw` file stores).
    pub fn block(&self) -> &[u32] {
        &self.words[self.first..self.first + self.len]
    }

    /// Size of the block in bytes (what the clip costs in memory and on disk).
    pub fn byte_len(&self) -> usize {
        self.len * 4
    }

    /// Number of bones (tracks).
    pub fn bone_count(&self) -> usize {
        self.at.bones
    }

    /// Number of frames (the clip's key times).
    pub fn frame_count(&self) -> usize {
        self.at.frames
    }

    /// Number of animated (not rest, not constant) channels.
    pub fn animated_count(&self) -> usize {
        self.at.animated
    }

    /// Earliest key time (seconds).
    pub fn start(&self) -> f32 {
        self.at.start
    }

    /// Latest key time (seconds).
    pub fn end(&self) -> f32 {
        self.at.end
    }

    /// The frame times (seconds).
    pub fn times(&self) -> &[f32] {
        &self.grid
    }

    /// The constant channels: (bone, channel 0 T / 1 R / 2 S, values).
    fn constants(&self) -> Constants<'_> {
        Constants {
            w: &self.block()[self.at.consts..self.at.consts + self.at.constants],
        }
    }

    fn channels(&self) -> &[u32] {
        &self.block()[self.at.channels..self.at.channels + self.at.animated]
    }

    fn ranges(&self) -> &[u8] {
        bytemuck::cast_slice(&self.block()[self.at.ranges..self.at.range_end])
    }

    fn segs(&self) -> &[u32] {
        &self.block()[self.at.segs..self.at.segs + self.at.segments + 1]
    }

    fn data(&self) -> &[u8] {
        bytemuck::cast_slice(&self.block()[self.at.data..])
    }

    /// The segment and fraction of `t`: frame `f` in `0..frames - 1` and `s` in `[0, 1]`.
    #[inline]
    fn frame(&self, t: f32) -> (usize, f32) {
        let ts = self.times();
        let n = ts.len();
        if n < 2 || t.is_nan() || t <= ts[0] {
            return (0, 0.0);
        }
        if t >= ts[n - 1] {
            return (n - 2, 1.0);
        }
        let mut f = if self.at.uniform || self.at.jitter {
            (((t - ts[0]) * self.at.inv_step) as usize).min(n - 2)
        } else {
            ts.partition_point(|&k| k <= t).saturating_sub(1).min(n - 2)
        };
        while f > 0 && ts[f] > t {
            f -= 1;
        }
        while f + 2 < n && ts[f + 1] <= t {
            f += 1;
        }
        (f, (t - ts[f]) / (ts[f + 1] - ts[f]))
    }

    /// Samples every bone at time `t` (seconds, clamped to the keys) into `out` (local
    /// transforms); channels the clip does not animate take `rest`. Allocates nothing.
    pub fn sample(
        &self,
        rest: &[Transform],
        t: f32,
        out: &mut [Transform],
    ) -> Result<(), JobError> {
        check_len("CompressedClip::sample rest", self.at.bones, rest.len())?;
        check_len("CompressedClip::sample output", self.at.bones, out.len())?;
        out.copy_from_slice(rest);
        for (bone, channel, v) in self.constants() {
            set_constant(&mut out[bone], channel, v);
        }
        if self.at.animated == 0 {
            return Ok(());
        }
        let mut decoder = self.decoder(t);
        for &ch in self.channels() {
            let v = decoder.next(ch);
            let o = &mut out[(ch & 0xffff) as usize];
            match (ch >> 16) & 3 {
                0 => o.translation = Vec3::new(v[0], v[1], v[2]),
                1 => o.rotation = Quat::from_array(v),
                _ => o.scale = Vec3::new(v[0], v[1], v[2]),
            }
        }
        Ok(())
    }

    /// Samples one bone at `t` (its rest transform `rest`); `None` when `bone` is out of range.
    pub fn sample_bone(&self, bone: usize, rest: &Transform, t: f32) -> Option<Transform> {
        if bone >= self.at.bones {
            return None;
        }
        let mut o = *rest;
        for (b, channel, v) in self.constants() {
            if b == bone {
                set_constant(&mut o, channel, v);
            }
        }
        if self
            .channels()
            .iter()
            .any(|&c| (c & 0xffff) as usize == bone)
        {
            let mut decoder = self.decoder(t);
            for &ch in self.channels() {
                if (ch & 0xffff) as usize != bone {
                    decoder.skip(ch);
                    continue;
                }
                let v = decoder.next(ch);
                match (ch >> 16) & 3 {
                    0 => o.translation = Vec3::new(v[0], v[1], v[2]),
                    1 => o.rotation = Quat::from_array(v),
                    _ => o.scale = Vec3::new(v[0], v[1], v[2]),
                }
            }
        }
        Some(o)
    }

    /// The editable form: per channel, linear (or step) keys at the frames this clip kept,
    /// with the decoded values; constant channels get one key, rest channels none. Sampling
    /// it gives this clip's values at those keys (and, between them, the reference slerp
    /// instead of the runtime's approximation of it, within about 1e-7).
    pub fn to_clip(&self) -> Clip {
        let mut tracks = vec![Track::default(); self.at.bones];
        let t0 = self.at.start;
        for (bone, channel, v) in self.constants() {
            let mut t = Transform::IDENTITY;
            set_constant(&mut t, channel, v);
            set_channel(
                &mut tracks[bone],
                channel,
                Interpolation::Linear,
                vec![t0],
                |_| t,
            );
        }
        let times = self.times();
        let segs = self.segs();
        let data = self.data();
        for (a, &ch) in self.channels().iter().enumerate() {
            let mut keys: Vec<f32> = Vec::new();
            for k in 0..self.at.segments {
                let seg = &data[segs[k] as usize..];
                let header_len = u32::from_le_bytes([seg[0], seg[1], seg[2], seg[3]]) as usize;
                let first = k * (SEGMENT_FRAMES - 1);
                let n = (self.at.frames - first).min(SEGMENT_FRAMES);
                let mut at = 4;
                let mut mask = 0;
                for &c in &self.channels()[..=a] {
                    let h = head(&seg[at..4 + header_len], (c >> 16) & 3 == 1, n).unwrap_or(Head {
                        bw: 0,
                        mask: 0,
                        ranges: [0; 8],
                        len: 0,
                    });
                    at += h.len;
                    mask = h.mask;
                }
                for j in 0..SEGMENT_FRAMES {
                    if mask >> j & 1 == 1 && keys.last() != Some(&times[first + j]) {
                        keys.push(times[first + j]);
                    }
                }
            }
            let bone = (ch & 0xffff) as usize;
            let interpolation = if ch & (1 << 18) != 0 {
                Interpolation::Step
            } else {
                Interpolation::Linear
            };
            let value = |t: f32| {
                self.sample_bone(bone, &Transform::IDENTITY, t)
                    .unwrap_or_default()
            };
            set_channel(
                &mut tracks[bone],
                (ch >> 16) & 3,
                interpolation,
                keys,
                value,
            );
        }
        Clip {
            name: self.name.clone(),
            tracks,
        }
    }

    fn decoder(&self, t: f32) -> Decoder<'_> {
        // NaN is held at the first key, as the raw sampler does.
        let t = if t.is_nan() { self.at.start } else { t };
        let (f, s) = self.frame(t);
        let k = (f / (SEGMENT_FRAMES - 1)).min(self.at.segments - 1);
        let first = k * (SEGMENT_FRAMES - 1);
        let segs = self.segs();
        let data = &self.data()[segs[k] as usize..];
        let header_len = u32::from_le_bytes([data[0], data[1], data[2], data[3]]) as usize;
        Decoder {
            t: if s >= 1.0 { self.times()[f + 1] } else { t },
            s: if s >= 1.0 { 1.0 } else { s.clamp(0.0, 1.0) },
            j: (f - first) as u32,
            full: {
                let n = (self.at.frames - first).min(SEGMENT_FRAMES);
                if n >= 32 { u32::MAX } else { (1u32 << n) - 1 }
            },
            times: &self.times()[first..],
            heads: &data[4..4 + header_len],
            hpos: 0,
            keys: &data[keys_start(header_len)..],
            pos: 0,
            ranges: self.ranges(),
            rpos: 0,
        }
    }
}

/// Walks one segment's channels in order, decoding each at one time.
struct Decoder<'a> {
    t: f32,
    /// The fraction between the frame and the next.
    s: f32,
    j: u32,
    /// The mask of a segment keeping every frame.
    full: u32,
    times: &'a [f32],
    heads: &'a [u8],
    hpos: usize,
    keys: &'a [u8],
    pos: usize,
    ranges: &'a [u8],
    rpos: usize,
}

impl Decoder<'_> {
    /// The next channel's header (channel word `ch`): bit counts, mask, and where its
    /// segment ranges are in `heads`. The block was validated, so it is there.
    #[inline]
    fn head(&mut self, ch: u32) -> (u32, u32, usize) {
        let h = &self.heads[self.hpos..];
        let bw = u32::from_le_bytes([h[0], h[1], h[2], 0]);
        let (mask, at) = if bw & FULL != 0 {
            (self.full, 3)
        } else {
            (u32::from_le_bytes([h[3], h[4], h[5], h[6]]), 7)
        };
        let comps = stored_comps((ch >> 16) & 3 == 1, (bw >> 20) & 7);
        let r = self.hpos + at;
        self.hpos = r + 2 * comps;
        (bw, mask, r)
    }

    #[inline]
    fn skip(&mut self, ch: u32) {
        let (bw, mask, _) = self.head(ch);
        self.pos += mask.count_ones() as usize * key_bits(bw);
        self.rpos += range_bytes((ch >> 16) & 3 == 1);
    }

    /// Channel `a` (word `ch`) at the decoder's time, as xyz(w).
    #[inline]
    fn next(&mut self, ch: u32) -> [f32; 4] {
        let (bw, m, r_at) = self.head(ch);
        let below = m & ((2u32 << self.j) - 1);
        let lo = 31 - below.leading_zeros();
        let hi = (m & !((2u32 << self.j) - 1)).trailing_zeros().min(31);
        let u = if ch & (1 << 18) != 0 {
            if self.t >= self.times[hi as usize] {
                1.0
            } else {
                0.0
            }
        } else if lo == self.j && hi == self.j + 1 {
            // Both neighbouring frames kept: the frame's own fraction (the same arithmetic).
            self.s
        } else {
            let (t0, t1) = (self.times[lo as usize], self.times[hi as usize]);
            ((self.t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        };
        let rotation = (ch >> 16) & 3 == 1;
        let drop = (bw >> 20) & 7;
        let comps = stored_comps(rotation, drop);
        let stride = key_bits(bw);
        let at = self.pos + (below.count_ones() as usize - 1) * stride;
        self.pos += m.count_ones() as usize * stride;
        let rr = &self.ranges[self.rpos..self.rpos + range_bytes(rotation)];
        self.rpos += range_bytes(rotation);
        let sr = &self.heads[r_at..r_at + 2 * comps];
        let mut k0 = [0.0; 4];
        let mut k1 = [0.0; 4];
        if stride <= 57 {
            // One 8-byte read per key holds all its components.
            let (mut w0, mut w1) = (
                read_u64(self.keys, at) >> (at & 7),
                read_u64(self.keys, at + stride) >> ((at + stride) & 7),
            );
            for c in 0..comps {
                let b = (bw >> (5 * c)) & 31;
                let comp = comp_index(rotation, drop, c);
                let (min, extent) = component_range(rr, rotation, comp);
                let (base, step) = dequant(min, extent, sr[2 * c], sr[2 * c + 1], b);
                let low = (1u64 << b) - 1;
                k0[c] = base + step * (w0 & low) as f32;
                k1[c] = base + step * (w1 & low) as f32;
                w0 >>= b;
                w1 >>= b;
            }
        } else {
            let mut off = 0;
            for c in 0..comps {
                let b = (bw >> (5 * c)) & 31;
                let comp = comp_index(rotation, drop, c);
                let (min, extent) = component_range(rr, rotation, comp);
                let (base, step) = dequant(min, extent, sr[2 * c], sr[2 * c + 1], b);
                k0[c] = base + step * read_bits(self.keys, at + off, b) as f32;
                k1[c] = base + step * read_bits(self.keys, at + stride + off, b) as f32;
                off += b as usize;
            }
        }
        mix(rotation, k0, k1, u, drop)
    }
}

/// 8 bytes from bit `pos`'s byte of `data` (little-endian); in bounds in a validated block
/// thanks to the padding after the data.
#[inline]
fn read_u64(data: &[u8], pos: usize) -> u64 {
    let b = pos >> 3;
    match data.get(b..b + 8) {
        Some(s) => u64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]),
        None => 0,
    }
}

/// The value between two decoded keys at fraction `u`: lerp, or for rotations the runtime's
/// slerp ([`slerp_fast`]) between the rebuilt keys. The builder and the sampler share it.
#[inline]
pub(crate) fn mix(rotation: bool, k0: [f32; 4], k1: [f32; 4], u: f32, drop: u32) -> [f32; 4] {
    if rotation {
        let (q0, q1) = rebuild2(k0, k1, drop);
        if u <= 0.0 {
            q0.to_array()
        } else if u >= 1.0 {
            q1.to_array()
        } else {
            slerp_fast(q0, q1, u).to_array()
        }
    } else {
        let v = Vec3::new(k0[0], k0[1], k0[2]).lerp(Vec3::new(k1[0], k1[1], k1[2]), u);
        [v.x, v.y, v.z, 0.0]
    }
}

/// Walks the constant channels of a validated block.
struct Constants<'a> {
    w: &'a [u32],
}

impl<'a> Iterator for Constants<'a> {
    type Item = (usize, u32, &'a [f32]);

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        let (&id, rest) = self.w.split_first()?;
        let n = if (id >> 16) & 3 == 1 { 4 } else { 3 };
        let (v, rest) = rest.split_at(n.min(rest.len()));
        self.w = rest;
        Some((
            (id & 0xffff) as usize,
            (id >> 16) & 3,
            bytemuck::cast_slice(v),
        ))
    }
}

#[inline]
fn set_constant(o: &mut Transform, channel: u32, v: &[f32]) {
    match (channel, v) {
        (0, &[x, y, z, ..]) => o.translation = Vec3::new(x, y, z),
        (1, &[x, y, z, w, ..]) => o.rotation = Quat::from_xyzw(x, y, z, w),
        (_, &[x, y, z, ..]) => o.scale = Vec3::new(x, y, z),
        _ => {}
    }
}

/// Sets channel `c` of `track` to keys at `times` with values from `value`.
fn set_channel(
    track: &mut Track,
    c: u32,
    interpolation: Interpolation,
    times: Vec<f32>,
    value: impl Fn(f32) -> Transform,
) {
    match c {
        0 => {
            track.translation = Channel {
                interpolation,
                values: times.iter().map(|&t| value(t).translation).collect(),
                times,
            }
        }
        1 => {
            track.rotation = Channel {
                interpolation,
                values: times.iter().map(|&t| value(t).rotation).collect(),
                times,
            }
        }
        _ => {
            track.scale = Channel {
                interpolation,
                values: times.iter().map(|&t| value(t).scale).collect(),
                times,
            }
        }
    }
}

fn invalid(word: usize, what: &'static str) -> BlockError {
    BlockError::Invalid { word, what }
}

/// Checks a whole block and returns where its arrays are.
fn validate(w: &[u32]) -> Result<Layout, BlockError> {
    if cfg!(target_endian = "big") {
        return Err(invalid(
            0,
            "a little-endian machine (blocks are little-endian words)",
        ));
    }
    if w.len() < HEADER_WORDS {
        return Err(BlockError::Size {
            expected: HEADER_WORDS,
            got: w.len(),
        });
    }
    let f32_at = |i: usize| f32::from_bits(word(w, i));
    let mut at = Layout {
        bones: w[0] as usize,
        frames: w[1] as usize,
        animated: w[2] as usize,
        segments: w[3] as usize,
        constants: w[4] as usize,
        uniform: w[5] & UNIFORM != 0,
        jitter: w[5] & JITTER != 0,
        start: f32_at(6),
        end: f32_at(7),
        step: f32_at(8),
        data_bytes: w[9] as usize,
        ..Default::default()
    };
    if at.bones > 0xffff {
        return Err(invalid(0, "at most 65535 bones"));
    }
    if at.frames == 0 {
        return Err(invalid(1, "at least one frame"));
    }
    let expected_segments = if at.animated == 0 {
        0
    } else {
        (at.frames.saturating_sub(1)).div_ceil(SEGMENT_FRAMES - 1)
    };
    if at.animated > 0 && at.frames < 2 {
        return Err(invalid(2, "no animated channels in a one-frame clip"));
    }
    // Without animated channels only the first and last times matter (and the segment
    // count bounds the frames otherwise: nothing is allocated past the block's size).
    if at.animated == 0 && at.frames > 2 {
        return Err(invalid(1, "at most 2 frames without animated channels"));
    }
    if at.segments != expected_segments {
        return Err(invalid(3, "one segment per 31 frame intervals"));
    }
    if w[5] & !(UNIFORM | JITTER) != 0
        || w[5] == UNIFORM | JITTER
        || w[10..HEADER_WORDS].iter().any(|&x| x != 0)
    {
        return Err(invalid(5, "known flags and zero reserved words"));
    }
    // Array offsets, saturating: a wrong count shows as a size mismatch, never an overflow.
    let mut o = HEADER_WORDS;
    let mut next = |n: usize| {
        let here = o;
        o = o.saturating_add(n);
        here
    };
    at.times = next(if at.uniform {
        0
    } else if at.jitter {
        at.frames.div_ceil(2)
    } else {
        at.frames
    });
    at.consts = next(at.constants);
    at.channels = next(at.animated);
    // The range words follow from the channel kinds, which are checked below.
    if at.animated > w.len() {
        return Err(BlockError::Size {
            expected: at.animated,
            got: w.len(),
        });
    }
    let rotations = (0..at.animated)
        .filter(|&a| w.get(at.channels + a).is_some_and(|c| (c >> 16) & 3 == 1))
        .count();
    at.ranges = next(rotations * 2 + (at.animated - rotations) * 6);
    at.range_end = at.ranges + rotations * 2 + (at.animated - rotations) * 6;
    at.segs = next(at.segments.saturating_add(1));
    at.data = next(at.data_bytes.saturating_add(PADDING).div_ceil(4));
    if o != w.len() {
        return Err(BlockError::Size {
            expected: o,
            got: w.len(),
        });
    }
    let stored: Vec<f32>;
    let times: &[f32] = if at.uniform {
        // No times stored: start, step and the computed end must agree.
        if !(at.step.is_finite() && at.step > 0.0 && at.start.is_finite()) {
            return Err(invalid(8, "a positive step on a uniform grid"));
        }
        stored = uniform_times(at.start, at.step, at.frames);
        at.inv_step = 1.0 / at.step;
        &stored
    } else if at.jitter {
        if !(at.step.is_finite() && at.step > 0.0 && at.start.is_finite()) {
            return Err(invalid(8, "a positive step on a jittered grid"));
        }
        stored = jitter_times(at.start, at.step, jitter_offsets(&w[at.times..], at.frames));
        at.inv_step = 1.0 / at.step;
        &stored
    } else {
        bytemuck::cast_slice(&w[at.times..at.times + at.frames])
    };
    for (i, t) in times.iter().enumerate() {
        if !t.is_finite() || (i > 0 && *t <= times[i - 1]) {
            return Err(invalid(
                at.times + i,
                "finite, strictly increasing frame times",
            ));
        }
    }
    if at.start != times[0] || at.end != times[at.frames - 1] {
        return Err(invalid(
            6,
            "start and end equal to the first and last frame times",
        ));
    }
    if !at.uniform && !at.jitter && w[8] != 0 {
        return Err(invalid(8, "no step without a uniform grid"));
    }
    // Every (bone, channel) at most once, as a constant or an animated channel.
    let mut seen = vec![false; 3 * at.bones];
    let mut i = 0;
    while i < at.constants {
        let id = w[at.consts + i];
        let (bone, channel) = ((id & 0xffff) as usize, (id >> 16) & 3);
        let n = if channel == 1 { 4 } else { 3 };
        if id >> 18 != 0 || channel > 2 || bone >= at.bones || i + 1 + n > at.constants {
            return Err(invalid(
                at.consts + i,
                "a constant naming a bone and T, R or S, with its values",
            ));
        }
        if std::mem::replace(&mut seen[3 * bone + channel as usize], true) {
            return Err(invalid(at.consts + i, "each bone's channel stored once"));
        }
        let v: &[f32] = bytemuck::cast_slice(&w[at.consts + i + 1..at.consts + i + 1 + n]);
        if v.iter().any(|x| !x.is_finite()) {
            return Err(invalid(at.consts + i + 1, "finite constant values"));
        }
        i += 1 + n;
    }
    let channels = &w[at.channels..at.channels + at.animated];
    for (a, &c) in channels.iter().enumerate() {
        let (bone, channel) = ((c & 0xffff) as usize, (c >> 16) & 3);
        if c >> 19 != 0 || channel > 2 || bone >= at.bones {
            return Err(invalid(
                at.channels + a,
                "a channel word naming a bone and T, R or S",
            ));
        }
        if std::mem::replace(&mut seen[3 * bone + channel as usize], true) {
            return Err(invalid(at.channels + a, "each bone's channel stored once"));
        }
    }
    let ranges: &[u8] = bytemuck::cast_slice(&w[at.ranges..at.range_end]);
    let mut rpos = 0;
    for &c in channels {
        let rotation = (c >> 16) & 3 == 1;
        let r = &ranges[rpos..rpos + range_bytes(rotation)];
        let ok = if rotation {
            (0..4).all(|i| r[i] as u32 + r[4 + i] as u32 <= 255)
        } else {
            let v = clip_range(r, false);
            v.iter().all(|x| x.is_finite()) && v[4..].iter().all(|&e| e >= 0.0)
        };
        if !ok {
            return Err(invalid(
                at.ranges + rpos / 4,
                "clip ranges: finite, non-negative extents (rotations inside [-1, 1])",
            ));
        }
        rpos += range_bytes(rotation);
    }
    let segs = &w[at.segs..at.segs + at.segments + 1];
    if at.segments > 0 && (segs[0] != 0 || segs[at.segments] as usize != at.data_bytes) {
        return Err(invalid(
            at.segs,
            "segments from data byte 0 to the data length",
        ));
    }
    let data: &[u8] = bytemuck::cast_slice(&w[at.data..]);
    for k in 0..at.segments {
        let (s0, s1) = (segs[k] as usize, segs[k + 1] as usize);
        let err = |what| BlockError::Segment {
            segment: k,
            byte: s0,
            what,
        };
        if s1 < s0 || s1 > at.data_bytes || s1 - s0 < 4 || s0 % 4 != 0 {
            return Err(err("a 4-aligned segment holding its header length"));
        }
        let seg = &data[s0..s1];
        let header_len = u32::from_le_bytes([seg[0], seg[1], seg[2], seg[3]]) as usize;
        if header_len > seg.len() - 4 {
            return Err(err("headers inside the segment"));
        }
        let heads = &seg[4..4 + header_len];
        let n = (at.frames - k * (SEGMENT_FRAMES - 1)).min(SEGMENT_FRAMES);
        let mut bits_total = 0usize;
        let mut hpos = 0;
        for &c in channels {
            let rotation = (c >> 16) & 3 == 1;
            let Some(h) = head(&heads[hpos..], rotation, n) else {
                return Err(err("a header for every animated channel"));
            };
            hpos += h.len;
            let must = 1 | 1u32 << (n - 1);
            if h.mask & must != must || (n < 32 && h.mask >> n != 0) {
                return Err(err(
                    "masks keeping the first and last frame, none past the end",
                ));
            }
            let bw = h.bw;
            let drop = (bw >> 20) & 7;
            let comps = stored_comps(rotation, drop);
            let bits_ok = (0..4).all(|i| {
                let b = (bw >> (5 * i)) & 31;
                b <= MAX_BITS && (i < comps as u32 || b == 0)
            });
            if !bits_ok || drop > 4 || (!rotation && drop != 0) {
                return Err(err(
                    "bit counts up to 24 (none for unused components) and a dropped component only on rotations",
                ));
            }
            if h.ranges
                .chunks_exact(2)
                .any(|p| p[0] as u32 + p[1] as u32 > 255)
            {
                return Err(err("segment ranges inside the clip range"));
            }
            bits_total += h.mask.count_ones() as usize * key_bits(bw);
        }
        if hpos != header_len {
            return Err(err("headers filling exactly their length"));
        }
        if keys_start(header_len) + bits_total.div_ceil(8) > seg.len() {
            return Err(err("room for every kept key"));
        }
    }
    Ok(at)
}
