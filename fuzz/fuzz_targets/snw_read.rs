//! Fuzzes the `.snw` reader: any bytes must give a model or an error, never a panic; a file
//! it accepts must sample every clip at any time without panicking, decode to editable clips,
//! and write bytes that read back to the same model and rewrite identically.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// `data` with every in-bounds section's checksum recomputed, so that mutations reach the
/// section readers instead of stopping at the checksum.
fn with_checksums(data: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    if d.len() < 16 {
        return d;
    }
    let count = u32::from_le_bytes(d[8..12].try_into().unwrap()) as usize;
    for i in 0..count.min(1 << 16) {
        let row = 16 + 16 * i;
        if row + 16 > d.len() {
            break;
        }
        let word = |j: usize| u32::from_le_bytes(d[row + 4 * j..row + 4 * j + 4].try_into().unwrap()) as usize;
        let (offset, len) = (word(1), word(2));
        if let Some(end) = offset.checked_add(len).filter(|&e| e <= d.len()) {
            let crc = crc32fast::hash(&d[offset..end]);
            d[row + 12..row + 16].copy_from_slice(&crc.to_le_bytes());
        }
    }
    d
}

fuzz_target!(|data: &[u8]| {
    check(data);
    check(&with_checksums(data));
});

fn check(data: &[u8]) {
    if let Ok(snw) = sinew_formats::read_snw("fuzz.snw", data) {
        let rest = &snw.model.skeleton.rest;
        let mut out = rest.clone();
        for c in &snw.clips {
            for t in [f32::NAN, -1.0, c.start(), 0.5 * (c.start() + c.end()), c.end(), 1e9] {
                c.sample(rest, t, &mut out).expect("a clip the reader accepts fits its skeleton");
            }
            let _ = c.to_clip();
        }
        let bytes = sinew_formats::write_snw(&snw.model, &snw.clips).expect("an accepted file can be written");
        let back = sinew_formats::read_snw("fuzz-written.snw", &bytes).expect("written bytes read back");
        assert_eq!(back.model, snw.model);
        assert_eq!(sinew_formats::write_snw(&back.model, &back.clips).unwrap(), bytes);
    }
}
