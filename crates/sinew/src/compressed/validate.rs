//! Validation of a whole block: every count, offset, mask, bit count and range checked once,
//! so that sampling never indexes out of range.

use super::codec::*;
use super::{BlockError, HEADER_WORDS, JITTER, Layout, MAX_BITS, PADDING, SEGMENT_FRAMES, UNIFORM};

fn invalid(word: usize, what: &'static str) -> BlockError {
    BlockError::Invalid { word, what }
}

/// Checks a whole block and returns where its arrays are.
pub(super) fn validate(w: &[u32]) -> Result<Layout, BlockError> {
    let mut at = read_header(w)?;
    place_arrays(w, &mut at)?;
    check_times(w, &mut at)?;
    // Every (bone, channel) at most once, as a constant or an animated channel.
    let mut seen = vec![false; 3 * at.bones];
    check_constants(w, &at, &mut seen)?;
    let channels = &w[at.channels..at.channels + at.animated];
    check_channel_words(channels, &at, &mut seen)?;
    check_clip_ranges(w, channels, &at)?;
    check_segments(w, channels, &at)?;
    Ok(at)
}

/// The header's counts, flags and times, checked against each other.
fn read_header(w: &[u32]) -> Result<Layout, BlockError> {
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
    let at = Layout {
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
    Ok(at)
}

/// The arrays' offsets from the counts, and the block's size against them.
fn place_arrays(w: &[u32], at: &mut Layout) -> Result<(), BlockError> {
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
    Ok(())
}

/// The frame times (stored or computed from the grid): finite, increasing, from the
/// header's start to its end; sets the inverse step of a grid.
fn check_times(w: &[u32], at: &mut Layout) -> Result<(), BlockError> {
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
    Ok(())
}

/// The constant channels: each names a bone and T, R or S once, with finite values.
fn check_constants(w: &[u32], at: &Layout, seen: &mut [bool]) -> Result<(), BlockError> {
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
    Ok(())
}

/// The animated channel words: each names a bone and T, R or S not stored before.
fn check_channel_words(channels: &[u32], at: &Layout, seen: &mut [bool]) -> Result<(), BlockError> {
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
    Ok(())
}

/// The animated channels' clip ranges: finite, with non-negative extents.
fn check_clip_ranges(w: &[u32], channels: &[u32], at: &Layout) -> Result<(), BlockError> {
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
    Ok(())
}

/// The segment offsets, from data byte 0 to the data length, then every segment.
fn check_segments(w: &[u32], channels: &[u32], at: &Layout) -> Result<(), BlockError> {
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
        check_segment(data, s0, s1, k, channels, at).map_err(|what| BlockError::Segment {
            segment: k,
            byte: s0,
            what,
        })?;
    }
    Ok(())
}

/// Segment `k` (data bytes `s0..s1`): its headers, one per animated channel, filling their
/// length, and room for the keys they keep. The error is what was expected.
fn check_segment(
    data: &[u8],
    s0: usize,
    s1: usize,
    k: usize,
    channels: &[u32],
    at: &Layout,
) -> Result<(), &'static str> {
    if s1 < s0 || s1 > at.data_bytes || s1 - s0 < 4 || !s0.is_multiple_of(4) {
        return Err("a 4-aligned segment holding its header length");
    }
    let seg = &data[s0..s1];
    let header_len = u32::from_le_bytes([seg[0], seg[1], seg[2], seg[3]]) as usize;
    if header_len > seg.len() - 4 {
        return Err("headers inside the segment");
    }
    let heads = &seg[4..4 + header_len];
    let n = (at.frames - k * (SEGMENT_FRAMES - 1)).min(SEGMENT_FRAMES);
    let mut bits_total = 0usize;
    let mut hpos = 0;
    for &c in channels {
        let rotation = (c >> 16) & 3 == 1;
        let Some(h) = head(&heads[hpos..], rotation, n) else {
            return Err("a header for every animated channel");
        };
        hpos += h.len;
        check_head(&h, rotation, n)?;
        bits_total += h.mask.count_ones() as usize * key_bits(h.bw);
    }
    if hpos != header_len {
        return Err("headers filling exactly their length");
    }
    if keys_start(header_len) + bits_total.div_ceil(8) > seg.len() {
        return Err("room for every kept key");
    }
    Ok(())
}

/// One channel's header in a segment of `n` frames: its mask, bit counts, dropped
/// component and segment range. The error is what was expected.
fn check_head(h: &Head, rotation: bool, n: usize) -> Result<(), &'static str> {
    let must = 1 | 1u32 << (n - 1);
    if h.mask & must != must || (n < 32 && h.mask >> n != 0) {
        return Err("masks keeping the first and last frame, none past the end");
    }
    let bw = h.bw;
    let drop = (bw >> 20) & 7;
    let comps = stored_comps(rotation, drop);
    let bits_ok = (0..4).all(|i| {
        let b = (bw >> (5 * i)) & 31;
        b <= MAX_BITS && (i < comps as u32 || b == 0)
    });
    if !bits_ok || drop > 4 || (!rotation && drop != 0) {
        return Err(
            "bit counts up to 24 (none for unused components) and a dropped component only on rotations",
        );
    }
    if h.ranges
        .chunks_exact(2)
        .any(|p| p[0] as u32 + p[1] as u32 > 255)
    {
        return Err("segment ranges inside the clip range");
    }
    Ok(())
}
