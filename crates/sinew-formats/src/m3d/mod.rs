//! The M3D text format of Luna's DirectX 12 book (ch. 23): see `shared/docs/m3d-format.md`.
//!
//! Layout: header, materials, subset table, vertices, triangles, bone offsets, hierarchy,
//! clips; whitespace-separated tokens. Matrices are stored row-major for row vectors, which
//! is exactly glam's column-major array of the same transform. Quaternions are x y z w.
//! The reader checks every label and banner, every count against the data, every index
//! against what it indexes, and rejects NaN/inf; the writer prints each float in its
//! shortest round-trip form, so `read(write(m)) == m` bit for bit for a model of one mesh
//! whose names are tokens. Several meshes (written one after the other) and names the text
//! cannot hold come back through the asset file beside it ([`read_m3d_file`]).

mod lexer;
mod names;
mod read;
mod sidecar;
mod write;

pub use read::{read_m3d, read_m3d_file};
pub use sidecar::{asset_path, write_m3d_with_files};
pub use write::{write_m3d, write_m3d_file};

/// What kind of M3D error (each carries the detail for the message).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum M3dErrorKind {
    /// The text is not what the format says at this place ("expected …, found …").
    #[error("{0}")]
    Syntax(String),
    /// The file could not be read or written (or is larger than sinew reads).
    #[error("{0}")]
    Io(#[source] crate::file::IoFailure),
    /// The text parses but its parts do not fit together.
    #[error("{0}")]
    Invalid(Box<sinew::ModelError>),
    /// The model holds something M3D cannot store (when writing).
    #[error("{0}")]
    Unsupported(String),
}

/// An M3D error with its location: `file:line:column: what` (line 0: not tied to a place).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("{}", located(file, *line, *column, kind))]
pub struct M3dError {
    /// The file (or name) the text came from.
    pub file: String,
    /// 1-based line; 0 when the error is not tied to a place in a file (e.g. I/O, writing).
    pub line: usize,
    /// 1-based column in bytes.
    pub column: usize,
    /// What is wrong.
    pub kind: M3dErrorKind,
}

fn located(file: &str, line: usize, column: usize, kind: &M3dErrorKind) -> String {
    if line == 0 {
        format!("{file}: {kind}")
    } else {
        format!("{file}:{line}:{column}: {kind}")
    }
}

impl M3dError {
    /// An error not tied to a line: `kind` for `file`.
    pub(crate) fn whole(file: impl Into<String>, kind: M3dErrorKind) -> Self {
        Self {
            file: file.into(),
            line: 0,
            column: 0,
            kind,
        }
    }
}
