//! The compression part of `sinew bench`: sizes, sampling a compressed pose forward,
//! backward and at random times against the raw runtime in the same run, and `.snw` load.

use std::hint::black_box;
use std::time::Instant;

use anyhow::Result;
use sinew::sample::Animation;
use sinew::{Model, Rig};

use crate::bench::median_ns;

/// What the compression benchmark measured.
pub struct Figures {
    pub raw_bytes: usize,
    pub compressed_bytes: usize,
    pub compress_s: f64,
    pub raw_sample_ns: f64,
    pub compressed_sample_ns: f64,
    pub compressed_backward_ns: f64,
    pub compressed_random_ns: f64,
    pub snw_bytes: usize,
    pub snw_load_ns: f64,
}

/// Compresses every clip at the default tolerance, then times clip 0 raw and compressed at
/// the same 60 Hz times, and a `.snw` of the model read from a temporary file.
pub fn run(model: &Model, rig: &Rig) -> Result<Figures> {
    let t = Instant::now();
    let (clips, reports) = crate::compress::compress_all(model, None, None, None)?;
    let compress_s = t.elapsed().as_secs_f64();
    let raw = &rig.animations()[0];
    let packed = Animation::from_compressed(clips[0].clone());
    let rest = &model.skeleton.rest;
    let (start, end) = (raw.start, raw.end);
    let mut locals = rest.clone();
    let step = 1.0 / 60.0;
    let forward = |anim: &Animation, locals: &mut Vec<sinew::Transform>| {
        let mut cursor = rig.cursor();
        let mut ts = start;
        median_ns(|| {
            ts += step;
            if ts > end {
                ts = start;
            }
            anim.sample(&mut cursor, rest, ts, locals).unwrap();
            black_box(&*locals);
        })
    };
    let raw_sample_ns = forward(raw, &mut locals);
    let compressed_sample_ns = forward(&packed, &mut locals);
    let mut cursor = rig.cursor();
    let mut ts = end;
    let compressed_backward_ns = median_ns(|| {
        ts -= step;
        if ts < start {
            ts = end;
        }
        packed.sample(&mut cursor, rest, ts, &mut locals).unwrap();
        black_box(&locals);
    });
    let mut seed = 0x9e37_79b9u32;
    let compressed_random_ns = median_ns(|| {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        let t = start + (end - start) * (seed as f32 / u32::MAX as f32);
        packed.sample(&mut cursor, rest, t, &mut locals).unwrap();
        black_box(&locals);
    });
    let mut runtime = model.clone();
    runtime.clips.clear();
    let bytes = sinew_formats::write_snw(&runtime, &clips)?;
    let path = std::env::temp_dir().join(format!("sinew-bench-{}.snw", std::process::id()));
    sinew_formats::file::write_atomic(&path, &bytes)?;
    let snw_load_ns = median_ns(|| {
        black_box(sinew_formats::read_snw_file(&path).ok());
    });
    let _ = std::fs::remove_file(&path);
    Ok(Figures {
        raw_bytes: reports.iter().map(|r| r.0.raw_bytes).sum(),
        compressed_bytes: reports.iter().map(|r| r.0.compressed_bytes).sum(),
        compress_s,
        raw_sample_ns,
        compressed_sample_ns,
        compressed_backward_ns,
        compressed_random_ns,
        snw_bytes: bytes.len(),
        snw_load_ns,
    })
}
