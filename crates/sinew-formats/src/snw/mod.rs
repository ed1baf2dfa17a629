//! `.snw`: sinew's binary runtime file — skeleton, skins, meshes, materials, images and
//! compressed clips, loaded without parsing.
//!
//! Little-endian throughout. The file is a 16-byte header, a table of sections, then the
//! sections, each starting on a 16-byte boundary so that it can be read in place as 32-bit
//! words (one read of the file into an aligned buffer; every array is a `bytemuck` cast of
//! it, and compressed clips sample the buffer itself: [`sinew::compressed`]).
//!
//! | bytes | what |
//! |---|---|
//! | 4 | magic `SNW\0` |
//! | 4 | version ([`VERSION`]) |
//! | 4 | section count |
//! | 4 | flags (0) |
//! | 16 × count | per section: kind, byte offset, byte length, CRC-32 of its bytes |
//!
//! Sections ([`Kind`]), all made of 32-bit words: `Strings` (count, count + 1 byte offsets,
//! UTF-8 bytes) once, then `Meta` (handedness, glTF node of each bone), `Skeleton` (per
//! bone: parent or -1, name, rest translation, rotation, scale), `Materials`, one `Skin`, `Mesh`,
//! `Image` or `Clip` (name, then the compressed block) section each; since version 2 a
//! `Morph` section per mesh with morph targets (mesh index, default weights, then per target
//! its name and position, normal and tangent offsets) and a `ClipMorph` section per clip
//! with morph-weight channels (clip index, then per channel node, targets, interpolation,
//! key times and weights); since version 3 an `Asset` section (copyright and extras, as
//! strings) where the model has them; since version 4 a `Colors` section per mesh with
//! vertex colours (mesh index, count, RGBA floats), a `ClipRate` section per clip with a
//! frame rate (clip index, frames per second) and a `Units` section (metres per unit) where
//! the model knows its unit. Strings are indices
//! into the string table; `u32::MAX` means none.
//!
//! Reading checks the header, every section's bounds, alignment and checksum, then every
//! count and index before use; errors name the file, the byte offset and what was expected.

mod read;
mod write;

pub use read::{Snw, read_snw, read_snw_file};
pub use write::{write_snw, write_snw_file};

use std::fmt;

use sinew::compressed::BlockError;

/// The file's first four bytes.
pub const MAGIC: [u8; 4] = *b"SNW\0";
/// The format version this crate writes (it reads 1 to 4; 2 added morph targets, 3 the
/// asset's copyright and extras, 4 vertex colours and clip frame rates).
pub const VERSION: u32 = 4;
/// Sections in a file at most.
pub const MAX_SECTIONS: usize = 1 << 16;
/// "No string / no index".
pub const NONE: u32 = u32::MAX;

/// Section kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Kind {
    /// The string table.
    Strings = 1,
    /// Handedness and bone nodes.
    Meta = 2,
    /// Bones.
    Skeleton = 3,
    /// Every material.
    Materials = 4,
    /// One skin.
    Skin = 5,
    /// One mesh.
    Mesh = 6,
    /// One embedded image.
    Image = 7,
    /// One compressed clip.
    Clip = 8,
    /// The morph targets and default weights of one mesh (version 2).
    Morph = 9,
    /// The morph-weight channels of one clip (version 2).
    ClipMorph = 10,
    /// The asset's copyright and extras (version 3).
    Asset = 11,
    /// The vertex colours of one mesh (version 4).
    Colors = 12,
    /// The frame rate of one clip (version 4).
    ClipRate = 13,
    /// Metres per model unit (version 4).
    Units = 14,
}

impl Kind {
    fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            1 => Kind::Strings,
            2 => Kind::Meta,
            3 => Kind::Skeleton,
            4 => Kind::Materials,
            5 => Kind::Skin,
            6 => Kind::Mesh,
            7 => Kind::Image,
            8 => Kind::Clip,
            9 => Kind::Morph,
            10 => Kind::ClipMorph,
            11 => Kind::Asset,
            12 => Kind::Colors,
            13 => Kind::ClipRate,
            14 => Kind::Units,
            _ => return None,
        })
    }
}

/// What is wrong with a `.snw` file.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SnwErrorKind {
    /// Not a `.snw` file.
    #[error("not a .snw file (expected the magic bytes 'SNW\\0')")]
    Magic,
    /// A version this build cannot read.
    #[error("version {0}, this build reads version {VERSION}")]
    Version(u32),
    /// The file ends before what its header or a section says it holds.
    #[error("truncated: {0}")]
    Truncated(String),
    /// A section's bytes do not match its checksum.
    #[error("section {section} ({kind}): checksum {found:08x}, the table says {expected:08x}")]
    Checksum {
        /// Section index.
        section: usize,
        /// Its kind, in words.
        kind: String,
        /// CRC-32 of the bytes.
        found: u32,
        /// CRC-32 in the table.
        expected: u32,
    },
    /// A count, index or value is out of range.
    #[error("{0}")]
    Invalid(String),
    /// A compressed clip's block is invalid.
    #[error("clip block: {0}")]
    Block(BlockError),
    /// The model it holds does not fit together.
    #[error("{0}")]
    Model(Box<sinew::ModelError>),
    /// Reading or writing failed.
    #[error("{0}")]
    Io(#[source] crate::file::IoFailure),
}

/// An error in a `.snw` file: the file, the byte offset, what was expected.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub struct SnwError {
    /// The file (or name) the bytes came from.
    pub file: String,
    /// Byte offset in the file the error is about.
    pub offset: usize,
    /// What is wrong.
    pub kind: SnwErrorKind,
}

impl fmt::Display for SnwError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: byte {}: {}", self.file, self.offset, self.kind)
    }
}

/// Pads `v` with zero bytes to a multiple of `to`.
fn pad(v: &mut Vec<u8>, to: usize) {
    v.resize(v.len().div_ceil(to) * to, 0);
}
