//! The pieces the sampler and the builder share: the arithmetic that turns stored integers
//! into values (so both compute the same floats), the segment headers, the grids, and the
//! [`Decoder`] that walks one segment's channels.

use glam::{Quat, Vec3};

use crate::sample::{SLERP_U, SLERP_V, slerp_fast};

/// `1 / (2^b - 1)` for each bit count `b` (0 unused).
pub(super) const INV_LEVELS: [f32; 32] = {
    let mut t = [0.0f32; 32];
    let mut b = 1;
    while b < 32 {
        t[b] = 1.0 / ((1u64 << b) - 1) as f32;
        b += 1;
    }
    t
};

/// Character times of a uniform grid: `start + i * step` (f32; builder and reader share it).
pub fn uniform_times(start: f32, step: f32, frames: usize) -> Vec<f32> {
    (0..frames).map(|i| start + i as f32 * step).collect()
}

/// Character times of a jittered grid: `start + i * step + d[i] * step / 32768` (f32; builder
/// and reader share it).
pub fn jitter_times(start: f32, step: f32, d: impl Iterator<Item = i16>) -> Vec<f32> {
    let unit = step * (1.0 / 32768.0);
    d.enumerate()
        .map(|(i, d)| start + i as f32 * step + d as f32 * unit)
        .collect()
}

/// The 16-bit offsets of a jittered grid, two per word (low half first).
pub(super) fn jitter_offsets(w: &[u32], frames: usize) -> impl Iterator<Item = i16> + '_ {
    (0..frames).map(move |i| (w[i / 2] >> (16 * (i % 2))) as u16 as i16)
}

/// [`dequant`] for a rotation component, whose clip range is bytes of [-1, 1]
/// (`min = -1 + 2 m / 255`, `extent = 2 e / 255`): the same quantities with integer products,
/// fewer float operations. The builder and the sampler share it.
#[inline]
pub fn dequant_rotation(m: u8, e: u8, smin: u8, sext: u8, bits: u32) -> (f32, f32) {
    const K: f32 = 2.0 / 65025.0;
    let (m, e) = (m as u32, e as u32);
    if bits == 0 {
        // Twice the position, to keep the half step an integer.
        let mid = 2 * (255 * m + e * smin as u32) + e * sext as u32;
        return (-1.0 + 0.5 * K * mid as f32, 0.0);
    }
    (
        -1.0 + K * (255 * m + e * smin as u32) as f32,
        K * (e * sext as u32) as f32 * INV_LEVELS[bits as usize & 31],
    )
}

/// The clip range and segment range of one component as the base and step of its values:
/// a stored integer `q` decodes to `base + step * q`. The builder and the sampler share it.
#[inline]
pub fn dequant(min: f32, extent: f32, smin: u8, sext: u8, bits: u32) -> (f32, f32) {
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
pub(super) fn place(v: [f32; 4], w: f32, drop: u32) -> Quat {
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
pub fn stored_comps(rotation: bool, drop: u32) -> usize {
    if rotation && drop == 4 { 4 } else { 3 }
}

/// Bits of one key: the sum of the component bit counts in a bit-count word.
#[inline]
pub(crate) fn key_bits(bw: u32) -> usize {
    ((bw & 31) + ((bw >> 5) & 31) + ((bw >> 10) & 31) + ((bw >> 15) & 31)) as usize
}

/// Index in xyzw of stored component `c`.
#[inline]
pub fn comp_index(rotation: bool, drop: u32, c: usize) -> usize {
    c + (rotation && c as u32 >= drop) as usize
}

/// `bits` bits at bit `pos` of `data` (LSB first). `pos / 8 + 4 <= data.len()` and
/// `bits <= 24` hold in a validated block.
#[inline]
pub(super) fn read_bits(data: &[u8], pos: usize, bits: u32) -> u32 {
    let b = pos >> 3;
    let w = u32::from_le_bytes([data[b], data[b + 1], data[b + 2], data[b + 3]]);
    (w >> (pos & 7)) & ((1u32 << bits) - 1)
}

/// Bit 23 of a bit-count word: every frame of the segment is kept (no mask stored).
pub const FULL: u32 = 1 << 23;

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
pub fn rotation_range(min: u8, extent: u8) -> (f32, f32) {
    (
        -1.0 + (2.0 / 255.0) * min as f32,
        (2.0 / 255.0) * extent as f32,
    )
}

/// Component `comp`'s clip range (min, extent) from a channel's range bytes `r`.
#[inline]
pub(super) fn component_range(r: &[u8], rotation: bool, comp: usize) -> (f32, f32) {
    if rotation {
        rotation_range(r[comp], r[4 + comp])
    } else {
        let f = |i: usize| f32::from_le_bytes([r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]]);
        (f(comp), f(3 + comp))
    }
}

/// A channel's clip range (min\[4\], extent\[4\]) from its bytes at the start of `r`.
#[inline]
pub(super) fn clip_range(r: &[u8], rotation: bool) -> [f32; 8] {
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

pub(super) fn word(w: &[u32], i: usize) -> u32 {
    w.get(i).copied().unwrap_or(0)
}

/// Walks one segment's channels in order, decoding each at one time.
pub(super) struct Decoder<'a> {
    pub(super) t: f32,
    /// The fraction between the frame and the next.
    pub(super) s: f32,
    pub(super) j: u32,
    /// The mask of a segment keeping every frame.
    pub(super) full: u32,
    pub(super) times: &'a [f32],
    pub(super) heads: &'a [u8],
    pub(super) hpos: usize,
    pub(super) keys: &'a [u8],
    pub(super) pos: usize,
    pub(super) ranges: &'a [u8],
    pub(super) rpos: usize,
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
    pub(super) fn skip(&mut self, ch: u32) {
        let (bw, mask, _) = self.head(ch);
        self.pos += mask.count_ones() as usize * key_bits(bw);
        self.rpos += range_bytes((ch >> 16) & 3 == 1);
    }

    /// Channel `ch` at the decoder's time, as xyz(w).
    #[inline]
    pub(super) fn next(&mut self, ch: u32) -> [f32; 4] {
        let (k0, k1, u, drop) = self.keys(ch);
        mix((ch >> 16) & 3 == 1, k0, k1, u, drop)
    }

    /// Channel `ch`'s two keys around the decoder's time (stored components), the fraction
    /// between them and the dropped component.
    #[inline]
    pub(super) fn keys(&mut self, ch: u32) -> ([f32; 4], [f32; 4], f32, u32) {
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
        // Component c's bit count and its base and step (clip range then segment range).
        let param = |c: usize| {
            let b = (bw >> (5 * c)) & 31;
            let comp = comp_index(rotation, drop, c);
            let (base, step) = if rotation {
                dequant_rotation(rr[comp], rr[4 + comp], sr[2 * c], sr[2 * c + 1], b)
            } else {
                let (min, extent) = component_range(rr, false, comp);
                dequant(min, extent, sr[2 * c], sr[2 * c + 1], b)
            };
            (b, base, step)
        };
        let mut k0 = [0.0; 4];
        let mut k1 = [0.0; 4];
        if stride <= 57 {
            // One 8-byte read per key holds all its components.
            let (mut w0, mut w1) = (
                read_u64(self.keys, at) >> (at & 7),
                read_u64(self.keys, at + stride) >> ((at + stride) & 7),
            );
            for c in 0..comps {
                let (b, base, step) = param(c);
                let low = (1u64 << b) - 1;
                k0[c] = base + step * (w0 & low) as f32;
                k1[c] = base + step * (w1 & low) as f32;
                w0 >>= b;
                w1 >>= b;
            }
        } else {
            let mut off = 0;
            for c in 0..comps {
                let (b, base, step) = param(c);
                k0[c] = base + step * read_bits(self.keys, at + off, b) as f32;
                k1[c] = base + step * read_bits(self.keys, at + stride + off, b) as f32;
                off += b as usize;
            }
        }
        (k0, k1, u, drop)
    }
}

/// 8 bytes from bit `pos`'s byte of `data` (little-endian); in bounds in a validated block
/// thanks to the padding after the data.
#[inline]
pub(super) fn read_u64(data: &[u8], pos: usize) -> u64 {
    let b = pos >> 3;
    match data.get(b..b + 8) {
        Some(s) => u64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]),
        None => 0,
    }
}

/// The value between two decoded keys at fraction `u`: lerp, or for rotations the runtime's
/// slerp ([`slerp_fast`]) between the rebuilt keys. The builder and the sampler share it.
#[inline]
pub fn mix(rotation: bool, k0: [f32; 4], k1: [f32; 4], u: f32, drop: u32) -> [f32; 4] {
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

/// Up to four rotation channels' keys, interpolated together (SIMD across the channels).
#[derive(Default)]
pub(super) struct Rotations {
    bones: [usize; 4],
    k0: [[f32; 4]; 4],
    k1: [[f32; 4]; 4],
    u: [f32; 4],
    drop: [u32; 4],
    n: usize,
}

impl Rotations {
    /// Adds a channel's keys; interpolates and writes all four into `out` when full.
    #[inline]
    pub(super) fn push(
        &mut self,
        bone: usize,
        keys: ([f32; 4], [f32; 4], f32, u32),
        out: &mut [crate::Transform],
    ) {
        let i = self.n;
        (self.k0[i], self.k1[i], self.u[i], self.drop[i]) = keys;
        self.bones[i] = bone;
        self.n += 1;
        if self.n == 4 {
            self.flush(out);
        }
    }

    /// Interpolates and writes the channels held.
    pub(super) fn flush(&mut self, out: &mut [crate::Transform]) {
        let n = std::mem::take(&mut self.n);
        if n == 4 && self.drop.iter().all(|&d| d < 4) {
            let q = self.four();
            for (lane, &b) in self.bones.iter().enumerate() {
                out[b].rotation = q[lane];
            }
            return;
        }
        for i in 0..n {
            let v = mix(true, self.k0[i], self.k1[i], self.u[i], self.drop[i]);
            out[self.bones[i]].rotation = Quat::from_array(v);
        }
    }

    /// Four rotations at once: rebuilt (three stored components each) and slerped with
    /// [`slerp_fast`]'s polynomial, lane by lane.
    fn four(&self) -> [Quat; 4] {
        use glam::{BVec4A, Vec4};
        let lanes = |k: &[[f32; 4]; 4], c: usize| Vec4::new(k[0][c], k[1][c], k[2][c], k[3][c]);
        let d = |f: fn(u32) -> bool| {
            BVec4A::new(
                f(self.drop[0]),
                f(self.drop[1]),
                f(self.drop[2]),
                f(self.drop[3]),
            )
        };
        let (d0, d1, d2) = (d(|x| x == 0), d(|x| x <= 1), d(|x| x <= 2));
        let rebuild = |k: &[[f32; 4]; 4]| {
            let (v0, v1, v2) = (lanes(k, 0), lanes(k, 1), lanes(k, 2));
            let w = (Vec4::ONE - (v0 * v0 + v1 * v1 + v2 * v2))
                .max(Vec4::ZERO)
                .sqrt();
            [
                Vec4::select(d0, w, v0),
                Vec4::select(d0, v0, Vec4::select(d1, w, v1)),
                Vec4::select(d1, v1, Vec4::select(d2, w, v2)),
                Vec4::select(d2, v2, w),
            ]
        };
        let (a, b) = (rebuild(&self.k0), rebuild(&self.k1));
        let u = Vec4::from_array(self.u);
        let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
        let sign = Vec4::ONE.copysign(dot);
        let x = dot.abs();
        let near = x.cmpge(Vec4::splat(1.0 - 1e-5));
        let far = x.cmplt(Vec4::splat(0.7));
        let terms = if x.cmpge(Vec4::splat(0.99)).all() {
            4
        } else {
            8
        };
        let xm1 = x - Vec4::ONE;
        let s = u;
        let dd = Vec4::ONE - s;
        let (s2, d2s) = (s * s, dd * dd);
        let mut ct = Vec4::ONE;
        let mut cd = Vec4::ONE;
        for i in (0..terms).rev() {
            let (ui, vi) = (Vec4::splat(SLERP_U[i]), Vec4::splat(SLERP_V[i]));
            ct = Vec4::ONE + (ui * s2 - vi) * xm1 * ct;
            cd = Vec4::ONE + (ui * d2s - vi) * xm1 * cd;
        }
        let w0 = Vec4::select(near, dd, dd * cd);
        let w1 = Vec4::select(near, s * sign, sign * s * ct);
        let mut out = [Quat::IDENTITY; 4];
        for (lane, o) in out.iter_mut().enumerate() {
            let qa = Quat::from_xyzw(a[0][lane], a[1][lane], a[2][lane], a[3][lane]);
            let qb = Quat::from_xyzw(b[0][lane], b[1][lane], b[2][lane], b[3][lane]);
            let ul = self.u[lane];
            *o = if ul <= 0.0 {
                qa
            } else if ul >= 1.0 {
                qb
            } else if far.test(lane) {
                crate::interpolate::slerp(qa, qb, ul)
            } else {
                qa * w0[lane] + qb * w1[lane]
            };
        }
        out
    }
}
