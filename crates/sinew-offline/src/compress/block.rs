//! The block: channel encodings and frame times laid out as [`sinew::compressed`]
//! describes.

use super::encode::{Chan, Enc, SegEnc, segment_count, segment_frames};
use sinew::compressed::format::{
    FULL, HEADER_WORDS, JITTER, PADDING, UNIFORM, jitter_times, stored_comps, uniform_times,
};

/// The block of a clip with frame times `frames` and channel encodings `encs` (bone-major,
/// T R S per bone), in the layout [`sinew::compressed`] describes.
pub(crate) fn assemble(
    frames: &[f32],
    grid: &Grid,
    chans: &[Chan],
    encs: &[Enc],
    bones: usize,
) -> Vec<u32> {
    let arrays = Arrays::new(chans, encs);
    let a = arrays.animated.len();
    // Without animated channels only the clip's first and last times are kept.
    let ends: Vec<f32>;
    let (frames, grid) = if a == 0 && frames.len() > 2 {
        ends = vec![frames[0], frames[frames.len() - 1]];
        (&ends[..], &Grid::Explicit)
    } else {
        (frames, grid)
    };
    let segments = if a == 0 {
        0
    } else {
        segment_count(frames.len())
    };
    let (mut data, offsets) = segment_data(&arrays.animated, segments, frames.len());
    let data_bytes = data.len();
    data.resize((data_bytes + PADDING).div_ceil(4) * 4, 0);
    let mut w = header(bones, frames, grid, &arrays, segments, data_bytes);
    w.extend_from_slice(&arrays.consts);
    w.extend_from_slice(&arrays.channels);
    w.extend(
        arrays
            .ranges
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    );
    w.extend_from_slice(&offsets);
    w.extend(
        data.chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    );
    w
}

/// The block's per-channel arrays, in the order the block stores the channels.
struct Arrays<'a> {
    /// Constant channels: id, then the values' bits.
    consts: Vec<u32>,
    /// Animated channel words.
    channels: Vec<u32>,
    /// Animated channels' clip ranges, as bytes.
    ranges: Vec<u8>,
    /// Animated channels and their segments.
    animated: Vec<(&'a Chan, &'a Vec<SegEnc>)>,
}

impl<'a> Arrays<'a> {
    /// The arrays of channels `chans` encoded as `encs` (rest channels store nothing).
    fn new(chans: &'a [Chan], encs: &'a [Enc]) -> Self {
        let mut out = Self {
            consts: Vec::new(),
            channels: Vec::new(),
            ranges: Vec::new(),
            animated: Vec::new(),
        };
        // Animated channels grouped by kind (translations, rotations, scales): the sampler's
        // branches on the kind then run in long predictable stretches.
        let mut order: Vec<usize> = (0..chans.len()).collect();
        order.sort_by_key(|&i| (matches!(encs[i], Enc::Animated(_)), chans[i].kind, i));
        for (c, e) in order.iter().map(|&i| (&chans[i], &encs[i])) {
            let id = c.bone as u32 | c.kind << 16;
            match e {
                Enc::Rest => {}
                Enc::Constant(v) => {
                    out.consts.push(id);
                    out.consts.extend(
                        v[..if c.kind == 1 { 4 } else { 3 }]
                            .iter()
                            .map(|x| x.to_bits()),
                    );
                }
                Enc::Animated(segs) => {
                    out.channels.push(id | (c.step as u32) << 18);
                    if c.kind == 1 {
                        out.ranges.extend_from_slice(&c.range_bytes);
                    } else {
                        for i in [0, 1, 2, 4, 5, 6] {
                            out.ranges.extend_from_slice(&c.range[i].to_le_bytes());
                        }
                    }
                    out.animated.push((c, segs));
                }
            }
        }
        out
    }
}

/// The data of `segments` segments over `f` frames (unpadded) and the byte offset of each
/// segment, then the data length.
fn segment_data(
    animated: &[(&Chan, &Vec<SegEnc>)],
    segments: usize,
    f: usize,
) -> (Vec<u8>, Vec<u32>) {
    let mut data: Vec<u8> = Vec::new();
    let mut offsets = vec![0u32];
    for k in 0..segments {
        let heads = segment_headers(animated, k, segment_frames(k, f).1);
        data.extend_from_slice(&(heads.len() as u32).to_le_bytes());
        data.extend_from_slice(&heads);
        data.resize(data.len().div_ceil(4) * 4, 0);
        data.extend_from_slice(&segment_keys(animated, k));
        data.resize(data.len().div_ceil(4) * 4, 0);
        offsets.push(data.len() as u32);
    }
    if segments == 0 {
        offsets = vec![0];
    }
    (data, offsets)
}

/// The headers of segment `k` (of `n` frames), one per animated channel: bit counts and
/// dropped component, the mask unless every frame is kept, the segment ranges.
fn segment_headers(animated: &[(&Chan, &Vec<SegEnc>)], k: usize, n: usize) -> Vec<u8> {
    let full = if n == 32 { u32::MAX } else { (1u32 << n) - 1 };
    let mut heads: Vec<u8> = Vec::new();
    for (c, segs) in animated {
        let s = &segs[k];
        let nc = stored_comps(c.kind == 1, s.drop as u32);
        let mut bw = s
            .bits
            .iter()
            .enumerate()
            .fold(0u32, |w, (c, &b)| w | (b as u32) << (5 * c))
            | (s.drop as u32) << 20;
        if s.mask == full {
            bw |= FULL;
        }
        heads.extend_from_slice(&bw.to_le_bytes()[..3]);
        if s.mask != full {
            heads.extend_from_slice(&s.mask.to_le_bytes());
        }
        heads.extend_from_slice(&s.ranges[..2 * nc]);
    }
    heads
}

/// The kept keys of segment `k`, bit-packed channel after channel.
fn segment_keys(animated: &[(&Chan, &Vec<SegEnc>)], k: usize) -> Vec<u8> {
    let mut bits = BitWriter::default();
    for (_, segs) in animated {
        let s = &segs[k];
        let nc = s.q.len() / s.mask.count_ones().max(1) as usize;
        for (i, &q) in s.q.iter().enumerate() {
            bits.push(q, s.bits[i % nc.max(1)] as u32);
        }
    }
    bits.finish()
}

/// The header words and the frame times as `grid` stores them.
fn header(
    bones: usize,
    frames: &[f32],
    grid: &Grid,
    arrays: &Arrays,
    segments: usize,
    data_bytes: usize,
) -> Vec<u32> {
    let f = frames.len();
    let mut w = vec![0u32; HEADER_WORDS];
    w[0] = bones as u32;
    w[1] = f as u32;
    w[2] = arrays.animated.len() as u32;
    w[3] = segments as u32;
    w[4] = arrays.consts.len() as u32;
    let (flags, step) = match grid {
        Grid::Explicit => (0, 0.0),
        Grid::Uniform(s) => (UNIFORM, *s),
        Grid::Jitter(s, _) => (JITTER, *s),
    };
    w[5] = flags;
    w[6] = frames[0].to_bits();
    w[7] = frames[f - 1].to_bits();
    w[8] = if flags == 0 { 0 } else { step.to_bits() };
    w[9] = data_bytes as u32;
    match grid {
        Grid::Explicit => w.extend(frames.iter().map(|t| t.to_bits())),
        Grid::Uniform(_) => {}
        Grid::Jitter(_, d) => w
            .extend(d.chunks(2).map(|p| {
                p[0] as u16 as u32 | (p.get(1).copied().unwrap_or(0) as u16 as u32) << 16
            })),
    }
    w
}

/// How a clip's frame times are stored (see [`sinew::compressed`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Grid {
    /// Every time as f32.
    Explicit,
    /// `start + i * step`: nothing stored.
    Uniform(f32),
    /// `start + i * step + d[i] * step / 32768`: 16 bits a frame.
    Jitter(f32, Vec<i16>),
}

/// The frame times the block will hold and how: a grid evenly spaced to within 1e-4 of a
/// step becomes exactly `start + i * step`; one within a step of it keeps each time to
/// 1/65536 of a step (16-bit offsets); otherwise the times as they are. With `exact` (a clip
/// with step channels, whose values change at the key times themselves) only a grid that
/// is exactly even is computed.
pub(crate) fn grid(frames: Vec<f32>, exact: bool) -> (Vec<f32>, Grid) {
    let f = frames.len();
    if f < 3 {
        return (frames, Grid::Explicit);
    }
    let step = (frames[f - 1] - frames[0]) / (f - 1) as f32;
    if !(step > 0.0 && step.is_finite()) {
        return (frames, Grid::Explicit);
    }
    let increasing = |v: &[f32]| v.windows(2).all(|w| w[0] < w[1]);
    let even = uniform_times(frames[0], step, f);
    if exact {
        return if even == frames {
            (even, Grid::Uniform(step))
        } else {
            (frames, Grid::Explicit)
        };
    }
    if increasing(&even)
        && even
            .iter()
            .zip(&frames)
            .all(|(g, t)| (g - t).abs() <= 1e-4 * step)
    {
        return (even, Grid::Uniform(step));
    }
    let unit = step * (1.0 / 32768.0);
    let d: Option<Vec<i16>> = even
        .iter()
        .zip(&frames)
        .map(|(g, t)| {
            let d = ((t - g) / unit).round();
            (d.abs() <= 32767.0).then_some(d as i16)
        })
        .collect();
    if let Some(d) = d {
        let times = jitter_times(frames[0], step, d.iter().copied());
        if increasing(&times) && times[0] == frames[0] {
            return (times, Grid::Jitter(step, d));
        }
    }
    (frames, Grid::Explicit)
}

/// Packs integers LSB first.
#[derive(Default)]
struct BitWriter {
    bytes: Vec<u8>,
    acc: u64,
    n: u32,
}

impl BitWriter {
    fn push(&mut self, v: u32, bits: u32) {
        if bits == 0 {
            return;
        }
        self.acc |= ((v & ((1u32 << bits) - 1)) as u64) << self.n;
        self.n += bits;
        while self.n >= 8 {
            self.bytes.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }

    fn finish(mut self) -> Vec<u8> {
        if self.n > 0 {
            self.bytes.push(self.acc as u8);
        }
        self.bytes
    }
}
