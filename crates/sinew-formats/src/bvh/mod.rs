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
//! file's order, which is parents first. Right-handed, +Y up, in the file's unit, which
//! the height suggests ([`unit_guess`]: metres, CMU's, inches or centimetres; recorded as
//! `Model::unit_meters` and said in a note). A UTF-8 byte-order mark and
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

/// The unit a BVH skeleton `height` units tall is most likely in, by the conventions real
/// files follow, as metres per unit and a name: 1 to 2.5 units, metres; 10 to 40, the CMU
/// database's unit (its skeletons are about 24 units tall; the CMU notes give 1/0.45 inch);
/// 40 to 100, inches; 100 to 250, centimetres. `None` outside them.
pub fn unit_guess(height: f32) -> Option<(f32, &'static str)> {
    match height {
        h if (1.0..=2.5).contains(&h) => Some((1.0, "metres")),
        h if (10.0..40.0).contains(&h) => Some((
            0.0254 / 0.45,
            "the CMU database's unit (1/0.45 inch, 5.64 cm)",
        )),
        h if (40.0..100.0).contains(&h) => Some((0.0254, "inches")),
        h if (100.0..=250.0).contains(&h) => Some((0.01, "centimetres")),
        _ => None,
    }
}

/// A line for the model's warnings about the file's unit: BVH has none, so the skeleton's
/// height says which it most likely is ([`unit_guess`]).
pub fn unit_note(height: f32) -> String {
    match unit_guess(height) {
        Some((m, name)) => format!(
            "BVH has no unit: the skeleton is {height:.3} units tall, taken as {name}: {:.2} m tall",
            height * m
        ),
        None => format!(
            "BVH has no unit: the skeleton is {height:.3} units tall, which no usual unit fits"
        ),
    }
}
