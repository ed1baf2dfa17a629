//! The header and the section table: where each section lies, checked against the file.

use super::at;
use crate::snw::{Kind, MAGIC, MAX_SECTIONS, SnwError, SnwErrorKind, VERSION};

/// A row of the section table: kind, byte offset, byte length.
pub(super) type Entry = (Kind, usize, usize);

/// The 16-byte header: magic, version, section count (returned) and flags.
pub(super) fn read_header(words: &[u32], len: usize, file: &str) -> Result<usize, SnwError> {
    if cfg!(target_endian = "big") {
        return Err(at(
            file,
            0,
            SnwErrorKind::Invalid("this build reads .snw on little-endian machines only".into()),
        ));
    }
    let bytes: &[u8] = &bytemuck::cast_slice::<u32, u8>(words)[..len];
    if len < 16 || bytes[..4] != MAGIC {
        return Err(at(file, 0, SnwErrorKind::Magic));
    }
    if !(1..=VERSION).contains(&words[1]) {
        return Err(at(file, 4, SnwErrorKind::Version(words[1])));
    }
    let count = words[2] as usize;
    if count > MAX_SECTIONS {
        return Err(at(
            file,
            8,
            SnwErrorKind::Invalid(format!("{count} sections (at most {MAX_SECTIONS})")),
        ));
    }
    if words[3] != 0 {
        return Err(at(file, 12, SnwErrorKind::Invalid("flags: 0".into())));
    }
    Ok(count)
}

/// The table of `count` sections, each checked against the file, the first four of the
/// kinds every file starts with.
pub(super) fn read_table(
    words: &[u32],
    len: usize,
    count: usize,
    file: &str,
) -> Result<Vec<Entry>, SnwError> {
    let table_end = 16 + 16 * count;
    if table_end > len {
        return Err(at(
            file,
            16,
            SnwErrorKind::Truncated(format!(
                "a table of {count} sections needs {table_end} bytes, the file has {len}"
            )),
        ));
    }
    let mut sections: Vec<Entry> = Vec::with_capacity(count);
    for i in 0..count {
        sections.push(read_entry(words, len, i, table_end, file)?);
    }
    check_apart(&sections, file)?;
    for (i, section) in sections.iter().enumerate() {
        check_crc(words, len, i, *section, file)?;
    }
    let expect_first = [Kind::Strings, Kind::Meta, Kind::Skeleton, Kind::Materials];
    for (i, k) in expect_first.iter().enumerate() {
        if sections.get(i).map(|s| s.0) != Some(*k) {
            return Err(at(
                file,
                16 + 16 * i,
                SnwErrorKind::Invalid(format!(
                    "section {i}: a {k:?} section (the first four are strings, meta, skeleton, materials)"
                )),
            ));
        }
    }
    Ok(sections)
}

/// Sections may not share bytes: checked before any hashing or decoding, so the work of
/// reading a file is bounded by its length, whatever its table says.
fn check_apart(sections: &[Entry], file: &str) -> Result<(), SnwError> {
    let mut order: Vec<usize> = (0..sections.len()).filter(|&i| sections[i].2 > 0).collect();
    order.sort_by_key(|&i| (sections[i].1, i));
    for pair in order.windows(2) {
        let (a, b) = (sections[pair[0]], sections[pair[1]]);
        // Sorted by start, non-empty: any overlap shows between neighbours.
        if b.1 < a.1 + a.2 {
            let (first, second) = (pair[0].min(pair[1]), pair[0].max(pair[1]));

            return Err(at(
                file,
                16 + 16 * second + 4,
                SnwErrorKind::Invalid(format!(
                    "section {second} ({:?}, bytes {}..{}) overlaps section {first} ({:?}, bytes {}..{}); sections may not share bytes",
                    sections[second].0,
                    sections[second].1,
                    sections[second].1 + sections[second].2,
                    sections[first].0,
                    sections[first].1,
                    sections[first].1 + sections[first].2,
                )),
            ));
        }
    }
    Ok(())
}

/// Row `i`'s bytes match its checksum.
fn check_crc(
    words: &[u32],
    len: usize,
    i: usize,
    (kind, offset, size): Entry,
    file: &str,
) -> Result<(), SnwError> {
    let bytes: &[u8] = &bytemuck::cast_slice::<u32, u8>(words)[..len];
    let crc = words[4 + 4 * i + 3];
    let found = crc32fast::hash(&bytes[offset..offset + size]);
    if found != crc {
        return Err(at(
            file,
            offset,
            SnwErrorKind::Checksum {
                section: i,
                kind: format!("{kind:?}"),
                found,
                expected: crc,
            },
        ));
    }
    Ok(())
}

/// Row `i` of the table: a known kind and aligned bounds inside the file after the table.
fn read_entry(
    words: &[u32],
    len: usize,
    i: usize,
    table_end: usize,
    file: &str,
) -> Result<Entry, SnwError> {
    let row = &words[4 + 4 * i..8 + 4 * i];
    let (kind, offset, size) = (row[0], row[1] as usize, row[2] as usize);
    let here = 16 + 16 * i;
    let kind = Kind::from_u32(kind).ok_or_else(|| {
        at(
            file,
            here,
            SnwErrorKind::Invalid(format!("section {i}: unknown kind {kind}")),
        )
    })?;
    if offset % 16 != 0 || size % 4 != 0 || offset < table_end {
        return Err(at(
            file,
            here + 4,
            SnwErrorKind::Invalid(format!(
                "section {i}: offset {offset} and length {size} (16-aligned, after the table, whole words)"
            )),
        ));
    }
    if offset.checked_add(size).is_none_or(|end| end > len) {
        return Err(at(
            file,
            here + 4,
            SnwErrorKind::Truncated(format!(
                "section {i} ({kind:?}) at byte {offset}, {size} bytes, past the end ({len} bytes)"
            )),
        ));
    }
    Ok((kind, offset, size))
}
