//! Writing one file: a regular file through a temporary file renamed into place,
//! so that an interrupted write leaves no half-written file; a symlink followed to
//! its target, which is written in its place; a device, a FIFO or standard output
//! written directly, since they cannot be renamed over and are not files to keep.

use crate::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The format of the tables a run writes; summaries are always JSON.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Comma-separated text, a header row of column names.
    Csv,
    /// Needs the `parquet` feature.
    Parquet,
}

/// Writes `value` to `path` as indented JSON and a final newline, as [`write_to`].
///
/// # Errors
/// As [`write_to`].
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), Error> {
    write_to(Some(path), |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)
    })
}

/// The most symbolic links followed from an output path, as the OS's own limit.
const MAX_LINKS: usize = 40;

/// Writes to `path`, or to standard output when `path` is `None`.
///
/// # Errors
/// [`Error::Input`] for a directory, a loop of symlinks or a socket given as the
/// file; [`Error::Io`] for a write that fails (a full device, a closed pipe).
pub fn write_to(
    path: Option<&Path>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let Some(path) = path else {
        let stdout = std::io::stdout();
        let mut out = std::io::BufWriter::new(stdout.lock());
        return write(&mut out)
            .and_then(|()| out.flush())
            .map_err(|source| Error::Io {
                path: "<stdout>".into(),
                source,
            });
    };
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    // The OS follows the links (`/dev/stdout`'s to a pipe too, which no path names).
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_dir() => Err(Error::Input {
            path: path.to_path_buf(),
            what: "output file",
            reason: "is a directory".into(),
        }),
        Ok(meta) if !meta.is_file() => directly(path, write),
        Ok(_) => atomically(&std::fs::canonicalize(path).map_err(io)?, write),
        // Nothing there, or a link to nothing yet: the file it names is made.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => atomically(&follow(path)?, write),
        Err(e) => Err(io(e)),
    }
}

/// `path` with its symlinks followed to what they name (which may not exist yet).
fn follow(path: &Path) -> Result<PathBuf, Error> {
    let mut at = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&at) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let to = std::fs::read_link(&at).map_err(|source| Error::Io {
                    path: at.clone(),
                    source,
                })?;
                at = match at.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            _ => return Ok(at),
        }
    }
    Err(Error::Input {
        path: path.to_path_buf(),
        what: "output file",
        reason: format!("leads through more than {MAX_LINKS} symbolic links"),
    })
}

/// Writes into what is not a regular file (a device, a FIFO) as it is.
fn directly(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(io)?;
    let mut out = std::io::BufWriter::new(file);
    write(&mut out).and_then(|()| out.flush()).map_err(io)
}

/// Writes a regular file through `.NAME.partial-PID` beside it, renamed into place.
fn atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    remove_stale_partials(dir.unwrap_or(Path::new(".")), &name);
    let tmp = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        out.get_ref().sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Removes the temporary files of `name` that processes which no longer run left
/// in `dir` (killed mid-write). Only where the OS says which processes run.
fn remove_stale_partials(dir: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{name}.partial-");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().to_string();
        if let Some(pid) = file.strip_prefix(&prefix)
            && pid.parse::<u32>().is_ok()
            && !Path::new("/proc").join(pid).exists()
        {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("bentaxis-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn hello(w: &mut dyn Write) -> std::io::Result<()> {
        w.write_all(b"hello\n")
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_is_followed_and_kept() {
        let dir = scratch("link");
        let target = dir.join("target.json");
        std::fs::write(&target, "old\n").unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink("target.json", &link).unwrap();
        write_to(Some(&link), hello).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "hello\n");
        // A dangling link makes its target.
        let dangling = dir.join("dangling.json");
        std::os::unix::fs::symlink("new.json", &dangling).unwrap();
        write_to(Some(&dangling), hello).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("new.json")).unwrap(),
            "hello\n"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_device_is_an_error_and_stays_a_device() {
        let err = write_to(Some(Path::new("/dev/full")), hello).unwrap_err();
        assert!(matches!(err, Error::Io { .. }), "{err}");
        assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
    }

    #[test]
    fn a_directory_is_refused() {
        let dir = scratch("dir");
        let err = write_to(Some(&dir), hello).unwrap_err();
        assert!(err.to_string().contains("is a directory"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_dead_process_s_partial_file_is_removed() {
        let dir = scratch("partial");
        // No process has this id: pids are below 2^22 on Linux.
        let stale = dir.join(".out.json.partial-4294967");
        std::fs::write(&stale, "half").unwrap();
        write_to(Some(&dir.join("out.json")), hello).unwrap();
        assert!(!stale.exists());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, ["out.json"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
