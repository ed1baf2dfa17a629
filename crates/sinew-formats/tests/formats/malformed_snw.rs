//! The malformed `.snw` corpus: each case is a valid file (the demo with its clips
//! compressed) changed in one place, with the error it must give — kind, byte offset and
//! words of the message. Cases past the header recompute the section checksums, so they
//! reach the section readers rather than stopping at a checksum.

use sinew_formats::{SnwErrorKind, read_snw, write_snw};
use sinew_offline::compress::{Settings, compress};

fn demo_snw() -> Vec<u8> {
    let mut model = sinew_offline::demo::build();
    let clips: Vec<_> = (0..model.clips.len())
        .map(|i| compress(&model, i, &Settings::for_height(1.8)).unwrap().0)
        .collect();
    model.clips.clear();
    write_snw(&model, &clips).unwrap()
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn set(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// (kind, byte offset, byte length) of section `i`.
fn section(b: &[u8], i: usize) -> (u32, usize, usize) {
    let row = 16 + 16 * i;
    (
        u32_at(b, row),
        u32_at(b, row + 4) as usize,
        u32_at(b, row + 8) as usize,
    )
}

/// The first section of `kind`: its byte offset.
fn first(b: &[u8], kind: u32) -> usize {
    let n = u32_at(b, 8) as usize;
    (0..n)
        .map(|i| section(b, i))
        .find(|s| s.0 == kind)
        .unwrap()
        .1
}

/// Recomputes every section's checksum.
fn fix(b: &mut [u8]) {
    for i in 0..u32_at(b, 8) as usize {
        let (_, off, len) = section(b, i);
        let crc = crc32fast::hash(&b[off..off + len]);
        set(b, 16 + 16 * i + 12, crc);
    }
}

/// What a case must give: its kind (as a name), where, and words of the message.
struct Expect {
    kind: &'static str,
    offset: std::ops::Range<usize>,
    words: &'static str,
}

fn kind_name(k: &SnwErrorKind) -> &'static str {
    match k {
        SnwErrorKind::Magic => "magic",
        SnwErrorKind::Version(_) => "version",
        SnwErrorKind::Truncated(_) => "truncated",
        SnwErrorKind::Checksum { .. } => "checksum",
        SnwErrorKind::Invalid(_) => "invalid",
        SnwErrorKind::Block(_) => "block",
        SnwErrorKind::Model(_) => "model",
        SnwErrorKind::Io(_) => "io",
        // The enum is non-exhaustive: a kind added later fails the table's comparison.
        _ => "another kind",
    }
}

#[test]
fn every_malformed_file_gives_its_located_error() {
    let good = demo_snw();
    assert!(read_snw("good.snw", &good).is_ok());
    let skel = first(&good, 3);
    let meta = first(&good, 2);
    let mesh = first(&good, 6);
    let clip = first(&good, 8);
    let last = u32_at(&good, 8) as usize - 1;
    type Case = (&'static str, Box<dyn Fn(&mut Vec<u8>)>, Expect);
    let e = |kind, offset: std::ops::Range<usize>, words| Expect {
        kind,
        offset,
        words,
    };
    let cases: Vec<Case> = vec![
        (
            "magic",
            Box::new(|b| b[0] = b'X'),
            e("magic", 0..1, "not a .snw file"),
        ),
        (
            "version",
            Box::new(|b| set(b, 4, sinew_formats::snw::VERSION + 1)),
            e("version", 4..5, "version 4"),
        ),
        (
            "too many sections",
            Box::new(|b| set(b, 8, 70_000)),
            e("invalid", 8..9, "70000 sections"),
        ),
        (
            "flags",
            Box::new(|b| set(b, 12, 1)),
            e("invalid", 12..13, "flags"),
        ),
        (
            "table past the end",
            Box::new(|b| {
                set(b, 8, 10);
                b.truncate(100);
            }),
            e(
                "truncated",
                16..17,
                "a table of 10 sections needs 176 bytes",
            ),
        ),
        (
            "unknown kind",
            Box::new(|b| set(b, 16, 99)),
            e("invalid", 16..17, "unknown kind 99"),
        ),
        (
            "misaligned section",
            Box::new(|b| {
                let o = u32_at(b, 36);
                set(b, 36, o + 4);
            }),
            e("invalid", 36..37, "16-aligned"),
        ),
        (
            "section past the end",
            Box::new(move |b| {
                let len = b.len() as u32;
                set(b, 16 + 16 * last + 8, len);
            }),
            e(
                "truncated",
                16 + 16 * last + 4..16 + 16 * last + 5,
                "past the end",
            ),
        ),
        (
            "checksum",
            Box::new(move |b| b[skel + 8] ^= 1),
            e("checksum", skel..skel + 1, "checksum"),
        ),
        (
            "truncated file",
            Box::new(|b| {
                let n = b.len() / 2;
                b.truncate(n)
            }),
            e("truncated", 16..good.len(), "past the end"),
        ),
        (
            "sections out of order",
            Box::new(|b| {
                set(b, 32, 3);
                set(b, 48, 2);
                fix(b);
            }),
            e("invalid", 32..33, "a Meta section"),
        ),
        (
            "handedness",
            Box::new(move |b| {
                set(b, meta, 7);
                fix(b);
            }),
            e("invalid", meta..meta + 8, "handedness 7"),
        ),
        (
            "parent after child",
            Box::new(move |b| {
                set(b, skel + 4 * 13, 5);
                fix(b);
            }),
            e("invalid", skel..skel + 200, "parents come first"),
        ),
        (
            "bone name out of the table",
            Box::new(move |b| {
                set(b, skel + 8, 99_999);
                fix(b);
            }),
            e("invalid", skel..skel + 16, "string 99999"),
        ),
        (
            "rest transform not finite",
            Box::new(move |b| {
                set(b, skel + 12, f32::NAN.to_bits());
                fix(b);
            }),
            e("invalid", skel..skel + 64, "finite numbers"),
        ),
        (
            "mesh counts past the section",
            Box::new(move |b| {
                set(b, mesh + 4 * 7, 0x4000_0000);
                fix(b);
            }),
            e("invalid", mesh..mesh + 80, "its counts need"),
        ),
        (
            "mesh joint past the skin",
            Box::new(move |b| {
                // The first vertex's joints follow positions, normals, tangents and uvs.
                let w = |i: usize| u32_at(b, mesh + 4 * i) as usize;
                let words = 17 + 3 * w(7) + 3 * w(8) + 4 * w(9) + 2 * w(10);
                set(b, mesh + 4 * words, 0xffff_ffff);
                fix(b);
            }),
            e("model", 0..1, "joint"),
        ),
        (
            "clip segment count",
            Box::new(move |b| {
                set(b, clip + 4 + 4 * 3, 999);
                fix(b);
            }),
            e("block", clip + 4..clip + 5, "segment"),
        ),
        (
            "clip frame times",
            Box::new(move |b| {
                // Frame count 1 with animated channels.
                set(b, clip + 4 + 4, 1);
                fix(b);
            }),
            e("block", clip + 4..clip + 5, "one-frame"),
        ),
    ];
    for (name, change, want) in cases {
        let mut b = good.clone();
        change(&mut b);
        let err = match read_snw("bad.snw", &b) {
            Ok(_) => panic!("{name}: accepted"),
            Err(err) => err,
        };
        let text = err.to_string();
        assert_eq!(kind_name(&err.kind), want.kind, "{name}: {text}");
        assert!(
            want.offset.contains(&err.offset),
            "{name}: offset {} not in {:?}: {text}",
            err.offset,
            want.offset
        );
        assert!(
            text.starts_with(&format!("bad.snw: byte {}: ", err.offset)),
            "{name}: {text}"
        );
        assert!(
            text.contains(want.words),
            "{name}: '{text}' lacks '{}'",
            want.words
        );
    }
}

/// A mesh placed at a bone the skeleton does not have is refused when read (it used to
/// reach `sample`, `render` and GLB export as an index out of range).
#[test]
fn a_mesh_node_past_the_bones_is_refused() {
    let mut model = sinew_offline::demo::build();
    let clip = compress(&model, 0, &Settings::for_height(1.8)).unwrap().0;
    model.clips.clear();
    model.meshes[0].node = Some(99_999);
    let bytes = write_snw(&model, &[clip]).unwrap();
    let err = read_snw("node.snw", &bytes).unwrap_err();
    assert!(matches!(err.kind, SnwErrorKind::Model(_)), "{err}");
    let msg = err.to_string();
    assert!(
        msg.starts_with("node.snw")
            && msg.contains("placed at node (bone) 99999, but the skeleton has 22 bones"),
        "{msg}"
    );
}

/// Sections that share bytes are refused before any of them is hashed or decoded: two rows
/// of the demo's table made to point at one section, and a table of 65,000 rows all at one
/// 16 MiB section whose checksums are wrong (the overlap is what is reported, at the second
/// row, so no row was hashed before it).
#[test]
fn overlapping_sections_are_refused_before_hashing() {
    let good = demo_snw();
    let mut b = good.clone();
    let (_, off, len) = section(&b, 2);
    set(&mut b, 16 + 16 * 5 + 4, off as u32);
    set(&mut b, 16 + 16 * 5 + 8, len as u32);
    fix(&mut b);
    let err = read_snw("twice.snw", &b).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err.kind, SnwErrorKind::Invalid(_)), "{text}");
    assert_eq!(err.offset, 16 + 16 * 5 + 4, "{text}");
    assert!(
        text.contains("section 5") && text.contains("overlaps section 2"),
        "{text}"
    );

    let rows = 65_000usize;
    let table_end = 16 + 16 * rows;
    let start = table_end.next_multiple_of(16);
    let size = 16usize << 20;
    let mut big = vec![0u8; start + size];
    big[..4].copy_from_slice(&good[..4]);
    set(&mut big, 4, u32_at(&good, 4));
    set(&mut big, 8, rows as u32);
    let strings = section(&good, 0).0;
    for i in 0..rows {
        let row = 16 + 16 * i;
        set(&mut big, row, strings);
        set(&mut big, row + 4, start as u32);
        set(&mut big, row + 8, size as u32);
        set(&mut big, row + 12, 0xdead_beef);
    }
    let err = read_snw("many.snw", &big).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("overlaps section 0"), "{text}");
    assert_eq!(err.offset, 16 + 16 + 4, "{text}");
}
