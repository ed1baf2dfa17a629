//! The runtime form of a compressed clip: one validated block of little-endian 32-bit words,
//! sampled in place (no decoding pass, no per-instance state).
//!
//! Built offline by `sinew_offline::compress` and stored as is in a `.snw` file, so loading is a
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
//! backward and random playback cost the same, and the [`crate::sample::Cursor`] is not
//! needed.

use std::sync::Arc;

use glam::{Quat, Vec3};
use thiserror::Error;

use crate::clip::{Channel, Clip, Interpolation, Track};
use crate::error::{JobError, check_len};
use crate::transform::Transform;

mod codec;
mod validate;

use codec::*;
/// The block layout's constants and quantisation rules, shared by this decoder and the
/// offline encoder (`sinew_offline::compress`), so both read one definition of the format.
pub mod format {
    pub use super::codec::{
        FULL, comp_index, dequant, dequant_rotation, jitter_times, mix, rotation_range,
        stored_comps, uniform_times,
    };
    pub use super::{HEADER_WORDS, JITTER, MAX_BITS, PADDING, SEGMENT_FRAMES, UNIFORM};
}
use validate::validate;

/// Frames per segment at most (a segment's kept-frame mask is one `u32`).
pub const SEGMENT_FRAMES: usize = 32;
/// Largest bit count per component.
pub const MAX_BITS: u32 = 24;
/// Words in the block's header.
pub const HEADER_WORDS: usize = 16;
/// Bytes of padding after the data (bit reads fetch 4 bytes at a time).
pub const PADDING: usize = 8;

/// Grid flag: frames are evenly spaced.
pub const UNIFORM: u32 = 1;
/// Grid flag: frames are within a step of `start + i * step` and stored as 16-bit offsets
/// from it, in units of `step / 32768`.
pub const JITTER: u32 = 2;

/// What is wrong with a compressed clip's block, and where (a word or byte offset in it).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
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
    /// The clip's morph-weight channels, kept as they are beside the block (a few weights a
    /// key; see [`crate::morph`]).
    pub morph: Vec<crate::morph::MorphChannel>,
    /// Frames per second of the file the clip came from, where it keeps one (FBX, BVH).
    pub frame_rate: Option<f32>,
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
            morph: Vec::new(),
            frame_rate: None,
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
        let mut rotations = Rotations::default();
        for &ch in self.channels() {
            let bone = (ch & 0xffff) as usize;
            if (ch >> 16) & 3 == 1 {
                rotations.push(bone, decoder.keys(ch), out);
                continue;
            }
            let v = decoder.next(ch);
            let o = &mut out[bone];
            match (ch >> 16) & 3 {
                0 => o.translation = Vec3::new(v[0], v[1], v[2]),
                _ => o.scale = Vec3::new(v[0], v[1], v[2]),
            }
        }
        rotations.flush(out);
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
            frame_rate: self.frame_rate,
            morph: self.morph.clone(),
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
