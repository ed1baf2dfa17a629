//! File formats for sinew: the book's M3D text format (read and write, lossless).
//!
//! Loaders produce a [`sinew::Model`] in the file's own coordinate system; nothing is
//! converted silently. Parse errors name the file, line and column and what was expected.

pub mod m3d;

pub use m3d::{M3dError, read_m3d, read_m3d_file, write_m3d, write_m3d_file};
