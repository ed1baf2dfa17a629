//! BVH (Biovision Hierarchy) motion capture: read into a model's skeleton and one clip (no
//! mesh), and written back.
//!
//! `HIERARCHY`: `ROOT`/`JOINT name { OFFSET x y z  CHANNELS n …  children }`, `End Site
//! { OFFSET x y z }`. `MOTION`: `Frames: N`, `Frame Time: t`, then N lines of every joint's
//! channel values in hierarchy order. As three.js and Blender read it: a joint's local
//! translation is its OFFSET plus its position channels (OFFSET alone without them); its
//! rotation is the product of its rotation channels in the order written, in degrees
//! (`Zrotation Xrotation Yrotation` is `Rz · Rx · Ry`, column vectors). Every joint and End
//! Site becomes a bone (an End Site is named after its joint with ` End`); bones keep the
//! file's order, which is parents first. Right-handed, +Y up, in the file's unit (usually
//! centimetres; [`unit_note`] says what the height suggests). A UTF-8 byte-order mark and
//! CRLF line ends are accepted; errors name the file, line and column.

mod read;
mod write;

pub use read::{read_bvh, read_bvh_file};
pub use write::{MAX_FRAMES, MAX_VALUES, write_bvh, write_bvh_file};

use std::fmt;

/// Joints (and End Sites) a file may declare.
pub const MAX_JOINTS: usize = 1 << 16;

/// What is wrong with a BVH file.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BvhErrorKind {
    /// The text breaks the grammar.
    Syntax(String),
    /// A count is past what sinew takes or the file holds.
    Limit(String),
    /// Reading or writing failed.
    Io(crate::file::IoFailure),
    /// The model cannot be written as BVH.
    Unsupported(String),
}

/// A BVH error: file, 1-based line and column (0 where there is no place), what was wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhError {
    /// The file.
    pub file: String,
    /// Line, from 1 (0: no line).
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
    /// What is wrong.
    pub kind: BvhErrorKind,
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match &self.kind {
            BvhErrorKind::Syntax(m) | BvhErrorKind::Limit(m) | BvhErrorKind::Unsupported(m) => {
                m.clone()
            }
            BvhErrorKind::Io(m) => format!("cannot read or write: {m}"),
        };
        if self.line == 0 {
            write!(f, "{}: {what}", self.file)
        } else {
            write!(f, "{}:{}:{}: {what}", self.file, self.line, self.column)
        }
    }
}

impl std::error::Error for BvhError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            BvhErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// A line for the model's warnings about the file's unit: BVH has none; a skeleton taller
/// than 20 units is most likely in centimetres (the CMU files are), one of 0.5 to 3 in
/// metres.
pub fn unit_note(height: f32) -> String {
    let guess = if height > 20.0 {
        "centimetres (as most BVH files)"
    } else if (0.5..=3.0).contains(&height) {
        "metres"
    } else {
        "an unknown unit"
    };
    format!("BVH has no unit: the skeleton is {height:.3} units tall, most likely {guess}")
}
