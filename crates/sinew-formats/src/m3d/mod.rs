//! The M3D text format of Luna's DirectX 12 book (ch. 23): see `shared/docs/m3d-format.md`.
//!
//! Layout: header, materials, subset table, vertices, triangles, bone offsets, hierarchy,
//! clips; whitespace-separated tokens. Matrices are stored row-major for row vectors, which
//! is exactly glam's column-major array of the same transform. Quaternions are x y z w.
//! The reader checks every label and banner, every count against the data, every index
//! against what it indexes, and rejects NaN/inf; the writer prints each float in its
//! shortest round-trip form, so `read(write(m)) == m` bit for bit.

mod lexer;
mod read;
mod write;

use std::fmt;

pub use read::{read_m3d, read_m3d_file};
pub use write::{write_m3d, write_m3d_file};

/// An M3D error with its location: `file:line:column: message`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct M3dError {
    /// The file (or name) the text came from.
    pub file: String,
    /// 1-based line; 0 when the error is not tied to a place in a file (e.g. I/O, writing).
    pub line: usize,
    /// 1-based column in bytes.
    pub column: usize,
    /// What was expected and what was found.
    pub message: String,
}

impl fmt::Display for M3dError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(
                f,
                "{}:{}:{}: {}",
                self.file, self.line, self.column, self.message
            )
        }
    }
}

impl std::error::Error for M3dError {}
