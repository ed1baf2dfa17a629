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

/// Row `i` of the table: a known kind, aligned bounds inside the file after the table, and
/// bytes that match the checksum.
fn read_entry(
    words: &[u32],
    len: usize,
    i: usize,
    table_end: usize,
    file: &str,
) -> Result<Entry, SnwError> {
    let bytes: &[u8] = &bytemuck::cast_slice::<u32, u8>(words)[..len];
    let row = &words[4 + 4 * i..8 + 4 * i];
    let (kind, offset, size, crc) = (row[0], row[1] as usize, row[2] as usize, row[3]);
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
    Ok((kind, offset, size))
}
