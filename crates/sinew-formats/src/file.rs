//! File access with the rules every reader and writer here follows: read only regular files,
//! never more than a limit the format gives; resolve a model's references (buffers, images,
//! textures) inside the model's own folder only; write through a temporary file in the
//! target's folder that is renamed over the target once it is complete.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// An I/O failure kept with its `std::io::Error` (shared, so errors that carry it stay
/// `Clone`); two compare equal when their kinds and messages do.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{0}")]
pub struct IoFailure(#[source] pub Arc<std::io::Error>);

impl IoFailure {
    /// A failure that is not the operating system's (a name or size the format refuses).
    pub fn other(message: impl Into<String>) -> Self {
        Self(Arc::new(std::io::Error::other(message.into())))
    }

    /// The kind of the underlying error.
    pub fn kind(&self) -> std::io::ErrorKind {
        self.0.kind()
    }
}

impl From<std::io::Error> for IoFailure {
    fn from(e: std::io::Error) -> Self {
        Self(Arc::new(e))
    }
}

impl PartialEq for IoFailure {
    fn eq(&self, other: &Self) -> bool {
        self.kind() == other.kind() && self.0.to_string() == other.0.to_string()
    }
}

/// Largest model file read (M3D text, glTF JSON or GLB), in bytes.
pub const MAX_MODEL_BYTES: u64 = 1 << 31;
/// Largest image file read (PNG, JPEG, DDS), in bytes.
pub const MAX_IMAGE_FILE_BYTES: u64 = 256 << 20;

/// Reads a regular file of at most `limit` bytes. Devices, FIFOs, sockets and folders
/// (and links to them) are refused before they are opened, so `/dev/zero` or a pipe can
/// neither hang the reader nor feed it without end.
pub fn read_regular(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let (file, len) = open_regular(path)?;
    if len > limit {
        return Err(too_large(len, limit));
    }
    let mut out = Vec::with_capacity(len as usize);
    // A file that grows while it is read still stops at the limit.
    file.take(limit + 1).read_to_end(&mut out)?;
    if out.len() as u64 > limit {
        return Err(too_large(out.len() as u64, limit));
    }
    Ok(out)
}

/// Reads at most the first `limit` bytes of a regular file (a glTF buffer file is read to
/// its declared `byteLength`, whatever follows it).
pub fn read_regular_prefix(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let (file, len) = open_regular(path)?;
    let mut out = Vec::with_capacity(len.min(limit) as usize);
    file.take(limit).read_to_end(&mut out)?;
    Ok(out)
}

/// Opens `path` if it is a regular file (checked before opening: a FIFO would block the
/// open itself), with its length.
pub fn open_regular(path: &Path) -> std::io::Result<(File, u64)> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (devices, pipes and folders are not read)",
        ));
    }
    Ok((File::open(path)?, meta.len()))
}

fn too_large(len: u64, limit: u64) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("{len} bytes is more than the {limit} bytes allowed here"),
    )
}

/// Why a reference from inside a model was not followed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Escape(pub String);

impl std::fmt::Display for Escape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Resolves `reference` (a relative path written inside a model: a glTF URI after
/// percent-decoding, an M3D texture name) against `folder`. Absolute paths, drive or UNC
/// prefixes, and `..` that would climb out of `folder` are refused; so is a link inside the
/// folder that leads out of it. The path need not exist (the caller's read says so).
pub fn resolve_inside(folder: &Path, reference: &str) -> Result<PathBuf, Escape> {
    let rel = Path::new(reference);
    let mut depth = 0usize;
    for c in rel.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                depth = depth.checked_sub(1).ok_or_else(|| {
                    Escape(format!(
                        "'{reference}' leads out of the model's folder: only files inside it are read"
                    ))
                })?;
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(Escape(format!(
                    "'{reference}' is an absolute path: only files inside the model's folder are read"
                )));
            }
        }
    }
    if reference.contains('\\') && reference.contains("..") {
        return Err(Escape(format!(
            "'{reference}' uses '\\' with '..': write references with '/'"
        )));
    }
    let joined = folder.join(rel);
    // Links: where both exist, the real file must lie under the real folder.
    if let (Ok(real), Ok(real_folder)) = (joined.canonicalize(), folder.canonicalize())
        && !real.starts_with(&real_folder)
    {
        return Err(Escape(format!(
            "'{reference}' is a link that leads out of the model's folder (to {})",
            real.display()
        )));
    }
    Ok(joined)
}

/// A file being written: bytes go to a temporary file beside `target`, which replaces
/// `target` only in [`AtomicFile::commit`]. Dropped without a commit, the temporary file is
/// removed and `target` is untouched (a full disk or a failed encoder loses nothing).
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    file: Option<std::io::BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target` (its folder must exist).
    pub fn create(target: &Path) -> std::io::Result<Self> {
        let folder = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .ok_or_else(|| {
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name to write")
            })?
            .to_string_lossy()
            .into_owned();
        remove_stale_temps(&folder, &name);
        for n in 0u32.. {
            let temp = folder.join(temp_name(&name, std::process::id(), n));
            // On the live list before it exists, so that a signal never misses it.
            register_temp(&temp)?;
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(f) => {
                    return Ok(Self {
                        target: target.to_path_buf(),
                        temp,
                        file: Some(std::io::BufWriter::new(f)),
                    });
                }
                Err(e) => {
                    forget_temp(&temp);
                    if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 {
                        continue;
                    }
                    return Err(e);
                }
            }
        }
        unreachable!("the loop returns")
    }

    /// Flushes, syncs and renames the temporary file over the target.
    pub fn commit(self) -> std::io::Result<()> {
        self.stage()?.commit()
    }

    /// Flushes, syncs and closes the temporary file, leaving it to be renamed over the
    /// target later (outputs of many files put in place together, once all are written).
    pub fn stage(mut self) -> std::io::Result<StagedFile> {
        let file = self.file.take().expect("present until commit");
        let staged = StagedFile {
            target: std::mem::take(&mut self.target),
            temp: std::mem::take(&mut self.temp),
            done: false,
        };
        // On an error, dropping `staged` removes the temporary file.
        file.into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())?;
        Ok(staged)
    }
}

/// A complete temporary file waiting to replace its target: [`StagedFile::commit`] renames
/// it into place; dropped without a commit, it is removed and the target is untouched.
pub struct StagedFile {
    target: PathBuf,
    temp: PathBuf,
    done: bool,
}

impl StagedFile {
    /// Renames the temporary file over the target.
    pub fn commit(mut self) -> std::io::Result<()> {
        let result = std::fs::rename(&self.temp, &self.target);
        self.done = result.is_ok();
        if self.done {
            forget_temp(&self.temp);
        }
        result
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.temp);
            forget_temp(&self.temp);
        }
    }
}

pub use crate::temp_files::remove_temp_files;
use crate::temp_files::{forget_temp, register_temp, remove_stale_temps, temp_name};

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.as_mut().expect("present until commit").write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("present until commit").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
            forget_temp(&self.temp);
        }
    }
}

/// Writes `bytes` to `target` through an [`AtomicFile`].
pub fn write_atomic(target: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.write_all(bytes)?;
    f.commit()
}

/// `file: path: what`, or `file: what` where the error has no place (a JSON pointer, a node
/// path): the message of errors located by a path inside the file.
#[cfg(any(feature = "gltf", feature = "fbx"))]
pub(crate) fn at_path(file: &str, path: &str, what: &impl std::fmt::Display) -> String {
    if path.is_empty() {
        format!("{file}: {what}")
    } else {
        format!("{file}: {path}: {what}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sinew-file-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn an_unfinished_write_leaves_the_old_file_and_no_temporary() {
        let d = temp("atomic");
        let target = d.join("model.m3d");
        std::fs::write(&target, "old").unwrap();
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"half of the new").unwrap();
            // Dropped without commit: as when an encoder or the disk fails midway.
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            1,
            "a temporary was left"
        );
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn reads_stop_at_the_limit_and_refuse_what_is_not_a_file() {
        let d = temp("read");
        std::fs::write(d.join("ten"), [7u8; 10]).unwrap();
        assert_eq!(read_regular(&d.join("ten"), 10).unwrap().len(), 10);
        assert!(read_regular(&d.join("ten"), 9).is_err());
        assert_eq!(read_regular_prefix(&d.join("ten"), 4).unwrap(), [7; 4]);
        assert!(read_regular(&d, 100).is_err());
        #[cfg(unix)]
        assert!(read_regular(Path::new("/dev/zero"), 100).is_err());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn references_stay_inside_the_folder() {
        let d = Path::new("models");
        assert_eq!(resolve_inside(d, "tex/a.png").unwrap(), d.join("tex/a.png"));
        assert!(resolve_inside(d, "tex/../a.png").is_ok());
        for bad in ["/etc/passwd", "../secret.txt", "a/../../b", "./../x"] {
            assert!(resolve_inside(d, bad).is_err(), "{bad} accepted");
        }
    }
}
