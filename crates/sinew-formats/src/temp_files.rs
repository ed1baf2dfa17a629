//! The temporary files of outputs being written ([`crate::file::AtomicFile`]): the ones this
//! process has live, which a signal handler removes ([`remove_temp_files`]), and the ones
//! processes no longer running left beside an output, removed when it is written again.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, SystemTime};

/// The name of process `pid`'s `n`th temporary file for the file named `name`.
pub(crate) fn temp_name(name: &str, pid: u32, n: u32) -> String {
    format!(".{name}.{pid}-{n}.tmp")
}

/// This process's live temporary files, and whether they were removed for good (the
/// process is ending: no new one may start).
struct Live {
    temps: Vec<PathBuf>,
    closed: bool,
}

/// The process's temporary files: a process-wide list, as the signal that ends the process
/// is (each entry is one file's own path, so writers never touch each other's).
static LIVE: Mutex<Live> = Mutex::new(Live {
    temps: Vec::new(),
    closed: false,
});

/// The live list (a poisoned lock still holds a valid list).
fn live() -> MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Puts `temp` on the live list before it is created; refused once the process is ending.
pub(crate) fn register_temp(temp: &Path) -> std::io::Result<()> {
    let mut live = live();
    if live.closed {
        return Err(std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "the process is ending: no new file is written",
        ));
    }
    live.temps.push(temp.to_path_buf());
    Ok(())
}

/// Takes `temp` off the live list (committed or removed).
pub(crate) fn forget_temp(temp: &Path) {
    live().temps.retain(|t| t != temp);
}

/// Removes every temporary file of an output not yet complete, and refuses new ones: what a
/// program calls when a signal (SIGINT, SIGTERM) ends it, so that no `.<name>.<pid>-<n>.tmp`
/// outlives the process. The outputs themselves are untouched.
pub fn remove_temp_files() {
    let mut live = live();
    live.closed = true;
    for temp in live.temps.drain(..) {
        let _ = std::fs::remove_file(temp);
    }
}

/// How old a dead process's temporary file must be before it is removed: a writer whose
/// process this machine cannot see (another container, another host on a shared folder)
/// keeps writing its file, so a recent one is left alone.
const STALE_AGE: Duration = Duration::from_secs(600);

/// A folder written into and the stale temporary files found in it at the first write
/// there: (the output's name, the file).
type StaleIn = (PathBuf, Vec<(String, PathBuf)>);

/// Per folder written into, its stale temporary files: each folder is read once per process.
static STALE: Mutex<Vec<StaleIn>> = Mutex::new(Vec::new());

/// Removes the temporary files for `name` in `folder` that processes no longer running left
/// (killed where no handler could run): `.<name>.<pid>-<n>.tmp` whose process is gone and
/// that no one has written for [`STALE_AGE`]. Where whether a process runs cannot be told
/// (no `/proc`), nothing is removed.
pub(crate) fn remove_stale_temps(folder: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let mut stale = STALE.lock().unwrap_or_else(|e| e.into_inner());
    let at = match stale.iter().position(|(f, _)| f == folder) {
        Some(at) => at,
        None => {
            stale.push((folder.to_path_buf(), stale_in(folder)));
            stale.len() - 1
        }
    };
    stale[at].1.retain(|(n, path)| {
        if n == name {
            let _ = std::fs::remove_file(path);
        }
        n != name
    });
}

/// The stale temporary files in `folder`: (the output's name, the file).
fn stale_in(folder: &Path) -> Vec<(String, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let now = SystemTime::now();
    let mut found = Vec::new();
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some((name, pid)) = file_name.to_str().and_then(parse_temp_name) else {
            continue;
        };
        let old = entry
            .metadata()
            .ok()
            .filter(|m| m.is_file())
            .and_then(|m| m.modified().ok())
            .and_then(|t| now.duration_since(t).ok())
            .is_some_and(|age| age >= STALE_AGE);
        let gone = pid != std::process::id() && !Path::new("/proc").join(pid.to_string()).exists();
        if old && gone {
            found.push((name.to_string(), entry.path()));
        }
    }
    found
}

/// The output's name and the process id of a temporary file's name
/// (`.<name>.<pid>-<n>.tmp`), or `None` for any other name.
fn parse_temp_name(file: &str) -> Option<(&str, u32)> {
    let rest = file.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (name, counters) = rest.rsplit_once('.')?;
    let (pid, n) = counters.split_once('-')?;
    let pid = pid.parse::<u32>().ok()?;
    n.parse::<u32>().ok()?;
    (!name.is_empty()).then_some((name, pid))
}

#[cfg(test)]
mod tests {
    use super::parse_temp_name;

    #[test]
    fn temporary_file_names_parse() {
        assert_eq!(parse_temp_name(".a.gif.123-0.tmp"), Some(("a.gif", 123)));
        assert_eq!(parse_temp_name(".x.y.z.7-12.tmp"), Some(("x.y.z", 7)));
        assert_eq!(parse_temp_name(".a.gif.12x-0.tmp"), None);
        assert_eq!(parse_temp_name("a.gif.1-0.tmp"), None);
        assert_eq!(parse_temp_name(".a.gif.1-0.txt"), None);
        assert_eq!(parse_temp_name("..1-0.tmp"), None);
    }
}
