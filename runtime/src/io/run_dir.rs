//! One directory, one run. A run writes its files into a staging directory of its
//! own; when it succeeds they replace the previous run's, and a manifest written
//! last (what ran, when, every file with its size and SHA-256) says the directory
//! is complete. A reader takes only a complete directory whose files match their
//! manifest.
//!
//! The run's control files live in `DIR/.bentaxis/`: `lock`, which a run holds
//! (an OS file lock, released however the process ends) so that a second writer is
//! refused; `staging/`, the files of the run in progress; `previous.json`, the
//! manifest of the run being replaced, whose files stay in place (and complete
//! again, should this run fail) until this run's are moved in; `incoming.json`, the
//! files being moved in. A run killed at any point leaves no `manifest.json`,
//! or the last complete run's, and the next run into the directory cleans up from
//! these lists. Nothing that no bentaxis run wrote is ever removed: a directory
//! that holds other files is refused.

use super::output::write_json;
use crate::error::Error;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};
use std::time::SystemTime;

/// The file that says a run directory is complete.
pub const MANIFEST: &str = "manifest.json";
/// The directory of a run directory's control files.
const CONTROL: &str = ".bentaxis";
/// In the control directory: the manifest of the run being replaced, whose files
/// are still in place.
const PREVIOUS: &str = "previous.json";
/// In the control directory: the files a finishing run is moving in.
const INCOMING: &str = "incoming.json";
/// The manifest's format, for a reader to refuse one it does not know.
pub const FORMAT: &str = "bentaxis-run/1";

/// What a complete run directory holds: what ran, when, and every file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The command that ran: `simulate`, `sweep`.
    pub command: String,
    /// The version of bentaxis that ran it.
    pub bentaxis: String,
    /// When the run started, UTC, RFC 3339.
    pub started: String,
    /// When its files were in place, UTC, RFC 3339.
    pub finished: String,
    /// Every file of the run, by path relative to the directory, in path order.
    pub files: Vec<FileEntry>,
}

/// One file of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileEntry {
    /// Relative to the run directory, with `/` separators.
    pub path: String,
    /// Its size in bytes.
    pub bytes: u64,
    /// Its SHA-256, lower-case hex.
    pub sha256: String,
}

/// A run directory held for writing: the run writes into [`RunDir::staging`] and
/// calls [`RunDir::finish`]. Dropped unfinished (the run failed), it removes what
/// the run wrote and leaves the previous run as it was.
pub struct RunDir {
    root: PathBuf,
    command: String,
    started: SystemTime,
    finished: bool,
    /// Whether this run made the directory: a failed run then takes it away again.
    created: bool,
    /// Held for the life of the run; the OS releases it when the process ends.
    _lock: File,
    /// The entries of staged files digested before [`RunDir::finish`], by path
    /// relative to the staging directory, each with the file's time of change then
    /// ([`RunDir::digest`]).
    digested: Mutex<BTreeMap<String, (FileEntry, SystemTime)>>,
}

impl RunDir {
    /// Takes `root` for a run of `command`: creates it if need be, refuses it if
    /// another run holds it or it holds files that no bentaxis run wrote, cleans up
    /// after a run that was killed, and makes the previous run's manifest the
    /// superseded one.
    ///
    /// # Errors
    /// [`Error::Busy`], [`Error::Foreign`], [`Error::Unreadable`] for control files
    /// that are not bentaxis's, or [`Error::Io`].
    pub fn create(root: &Path, command: &str) -> Result<RunDir, Error> {
        if let Ok(meta) = std::fs::metadata(root)
            && !meta.is_dir()
        {
            return Err(Error::Input {
                path: root.to_path_buf(),
                what: "output directory",
                reason: format!(
                    "is {}: a run writes a directory of files",
                    super::input::kind_of(&meta.file_type())
                ),
            });
        }
        let created = !root.exists();
        let control = root.join(CONTROL);
        let lock = hold(root, command)?;
        let previous: Option<Manifest> = read_json(&control.join(PREVIOUS), "run manifest")?;
        let incoming: Option<Vec<String>> = read_json(&control.join(INCOMING), "run's file list")?;
        let manifest = read_manifest(root)?;
        let mut ours: Vec<&str> = vec![MANIFEST];
        for m in [&previous, &manifest].into_iter().flatten() {
            ours.extend(m.files.iter().map(|f| f.path.as_str()));
        }
        ours.extend(incoming.iter().flatten().map(String::as_str));
        let foreign: Vec<String> = tree(root)?
            .into_iter()
            .filter(|f| !ours.contains(&f.as_str()))
            .collect();
        if !foreign.is_empty() {
            return Err(Error::Foreign {
                path: root.to_path_buf(),
                files: foreign,
            });
        }
        match manifest {
            // The complete run this one replaces goes aside, so that the directory
            // no longer looks complete; it comes back if this run fails. A list of
            // incoming files that its manifest outlived is its own.
            Some(m) => {
                remove(&control.join(INCOMING))?;
                write_json(&control.join(PREVIOUS), &m)?;
                remove(&root.join(MANIFEST))?;
            }
            // A run killed while moving its files in left them beside what was left
            // of the previous run's: they are no run's now.
            None => {
                if let Some(files) = &incoming {
                    remove_files(root, files)?;
                    remove(&control.join(INCOMING))?;
                }
            }
        }
        let staging = control.join("staging");
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
        }
        std::fs::create_dir_all(&staging).map_err(io(&staging))?;
        Ok(RunDir {
            root: root.to_path_buf(),
            command: command.to_string(),
            started: SystemTime::now(),
            finished: false,
            created,
            _lock: lock,
            digested: Mutex::default(),
        })
    }

    /// The directory the run writes its files into.
    pub fn staging(&self) -> PathBuf {
        self.root.join(CONTROL).join("staging")
    }

    /// The run directory itself, as the user named it.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The files the run has written so far, relative to [`RunDir::staging`], in
    /// path order.
    ///
    /// # Errors
    /// [`Error::Io`] if the staging directory cannot be listed.
    pub fn staged(&self) -> Result<Vec<String>, Error> {
        tree(&self.staging())
    }

    /// Takes the digest of `path`, a file the run has written into
    /// [`RunDir::staging`] and writes no more, for [`RunDir::finish`] to list
    /// instead of reading it again then: a run's largest table (megabytes, which the
    /// run would wait for at the end) is hashed while its other files are written.
    /// `finish` reads a file again whose size or time of change has changed since.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read; [`Error::Input`] for a path that
    /// does not name a file below the staging directory by its names alone.
    pub fn digest(&self, path: &Path) -> Result<(), Error> {
        let staging = self.staging();
        let outside = || Error::Input {
            path: path.to_path_buf(),
            what: "staged file",
            reason: format!(
                "is not in the run's staging directory {}",
                staging.display()
            ),
        };
        // Names only: a `..` would leave the staging directory.
        let rel: Vec<String> = path
            .strip_prefix(&staging)
            .map_err(|_| outside())?
            .components()
            .map(|c| match c {
                std::path::Component::Normal(name) => Ok(name.to_string_lossy().to_string()),
                _ => Err(outside()),
            })
            .collect::<Result<_, _>>()?;
        let rel = rel.join("/");
        let changed = std::fs::metadata(path)
            .and_then(|m| m.modified())
            .map_err(io(path))?;
        let e = entry(&staging, &rel)?;
        self.digested
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(rel, (e, changed));
        Ok(())
    }

    /// Puts the run's files in place of the previous run's and writes the manifest.
    ///
    /// # Errors
    /// [`Error::Io`]: the directory is then incomplete, and the next run cleans it.
    pub fn finish(mut self) -> Result<Manifest, Error> {
        let control = self.root.join(CONTROL);
        let staging = self.staging();
        let files = tree(&staging)?;
        write_json(&control.join(INCOMING), &files)?;
        let previous: Option<Manifest> = read_json(&control.join(PREVIOUS), "run manifest")?;
        if let Some(old) = previous {
            let old: Vec<String> = old.files.into_iter().map(|f| f.path).collect();
            remove_files(&self.root, &old)?;
        }
        remove(&control.join(PREVIOUS))?;
        for f in &files {
            let to = self.root.join(f);
            if let Some(dir) = to.parent() {
                std::fs::create_dir_all(dir).map_err(io(dir))?;
            }
            std::fs::rename(staging.join(f), &to).map_err(io(&to))?;
        }
        // Each file's digest on any core: a run's tables are megabytes, and the run
        // waits for them. A file digested before keeps its entry while its size and
        // time of change are the same (a move keeps both).
        let digested = std::mem::take(
            self.digested
                .get_mut()
                .unwrap_or_else(PoisonError::into_inner),
        );
        let unchanged = |f: &str, (e, changed): &(FileEntry, SystemTime)| {
            std::fs::metadata(self.root.join(f))
                .is_ok_and(|m| m.len() == e.bytes && m.modified().is_ok_and(|t| t == *changed))
        };
        let entries = files
            .par_iter()
            .map(|f| match digested.get(f) {
                Some(d) if unchanged(f, d) => Ok(d.0.clone()),
                _ => entry(&self.root, f),
            })
            .collect::<Result<_, _>>()?;
        let manifest = Manifest {
            format: FORMAT.to_string(),
            command: self.command.clone(),
            bentaxis: env!("CARGO_PKG_VERSION").to_string(),
            started: rfc3339(self.started),
            finished: rfc3339(SystemTime::now()),
            files: entries,
        };
        write_manifest(&self.root, &manifest)?;
        remove(&control.join(INCOMING))?;
        std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
        self.finished = true;
        Ok(manifest)
    }
}

impl Drop for RunDir {
    /// An unfinished run: its files go, and the run it was to replace is complete
    /// again if its files are as its manifest says (a run that failed while moving
    /// its files in leaves the directory incomplete instead).
    fn drop(&mut self) {
        if self.finished {
            return;
        }
        let control = self.root.join(CONTROL);
        let _ = std::fs::remove_dir_all(self.staging());
        if self.created {
            // Nothing but the lock can be in a directory this run made; another
            // process that created a file in it since keeps it.
            let _ = std::fs::remove_file(control.join("lock"));
            let _ = std::fs::remove_dir(&control);
            let _ = std::fs::remove_dir(&self.root);
            return;
        }
        if control.join(INCOMING).exists() {
            return;
        }
        if let Ok(Some(m)) = read_json::<Manifest>(&control.join(PREVIOUS), "run manifest")
            && verify(&self.root, &m).is_ok()
            && write_manifest(&self.root, &m).is_ok()
        {
            let _ = std::fs::remove_file(control.join(PREVIOUS));
        }
    }
}

/// The manifest of the complete run in `root`, its files checked against it.
///
/// # Errors
/// [`Error::Incomplete`] for a directory with no manifest, an unknown one, or a file
/// missing or changed since the run; [`Error::Io`].
pub fn complete(root: &Path) -> Result<Manifest, Error> {
    let incomplete = |reason: String| Error::Incomplete {
        path: root.to_path_buf(),
        reason,
    };
    let Some(m) = read_manifest(root)? else {
        return Err(incomplete(if root.join(CONTROL).exists() {
            "it has no manifest.json: a run into it is in progress, failed or was interrupted"
                .into()
        } else if root.is_dir() {
            "it has no manifest.json: no bentaxis run wrote it".into()
        } else {
            "it is not a directory".into()
        }));
    };
    verify(root, &m).map_err(incomplete)?;
    Ok(m)
}

/// Adds the file `name` (a report written after the run) to the complete run in
/// `root`, under the run's lock, and lists it in the manifest.
///
/// # Errors
/// As [`complete`], [`Error::Busy`], or [`Error::Io`].
pub fn amend(
    root: &Path,
    name: &str,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let _lock = hold(root, "report")?;
    let mut m = complete(root)?;
    let path = root.join(name);
    // The run's own file, replaced: a FIFO or a device in its place would be written
    // into (as an output named on the command line is) and wait for a reader.
    if let Some(kind) = not_regular(&path) {
        return Err(Error::Input {
            path,
            what: "run file",
            reason: format!("is {kind}, not a file bentaxis writes into the run"),
        });
    }
    super::output::write_to(Some(&path), write)?;
    m.files.retain(|f| f.path != name);
    m.files.push(entry(root, name)?);
    m.files.sort_by(|a, b| a.path.cmp(&b.path));
    write_manifest(root, &m)
}

/// What `path` is, if it is there and not a regular file (a link followed): a run's
/// file that must not be opened.
fn not_regular(path: &Path) -> Option<&'static str> {
    let meta = std::fs::metadata(path).ok()?;
    (!meta.is_file()).then(|| super::input::kind_of(&meta.file_type()))
}

/// Whether every file of `m` is in `root` with its size and checksum.
fn verify(root: &Path, m: &Manifest) -> Result<(), String> {
    if m.format != FORMAT {
        return Err(format!(
            "its manifest is `{}`, which this bentaxis ({FORMAT}) does not read",
            m.format
        ));
    }
    for f in &m.files {
        let path = root.join(&f.path);
        // Looked at before it is opened: opening a FIFO in its place would wait for
        // a writer that never comes.
        if let Some(kind) = not_regular(&path) {
            return Err(format!(
                "`{}` is {kind}, not the file the run wrote",
                path.display()
            ));
        }
        let now = entry(root, &f.path).map_err(|_| format!("`{}` is missing", f.path))?;
        if now.bytes != f.bytes || now.sha256 != f.sha256 {
            return Err(format!(
                "`{}` changed since the run: {} bytes, the manifest says {}{}",
                path.display(),
                now.bytes,
                f.bytes,
                if now.bytes == f.bytes {
                    " but another checksum"
                } else {
                    ""
                }
            ));
        }
    }
    Ok(())
}

/// Takes the lock of `root` for `command`, or says who holds it.
fn hold(root: &Path, command: &str) -> Result<File, Error> {
    let control = root.join(CONTROL);
    std::fs::create_dir_all(&control).map_err(io(&control))?;
    let path = control.join("lock");
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io(&path))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            return Err(Error::Busy {
                path: root.to_path_buf(),
                holder: holder.trim().to_string(),
            });
        }
        Err(std::fs::TryLockError::Error(source)) => return Err(Error::Io { path, source }),
    }
    let holder = format!(
        "bentaxis {command}, process {}, since {}",
        std::process::id(),
        rfc3339(SystemTime::now())
    );
    file.set_len(0)
        .and_then(|()| file.write_all(holder.as_bytes()))
        .map_err(io(&path))?;
    Ok(file)
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn remove(path: &Path) -> Result<(), Error> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Io {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Removes `files` (relative to `root`) that are there, and the directories they
/// leave empty.
fn remove_files(root: &Path, files: &[String]) -> Result<(), Error> {
    for f in files {
        remove(&root.join(f))?;
        let mut dir = Path::new(f).parent();
        while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty()) {
            if std::fs::remove_dir(root.join(d)).is_err() {
                break;
            }
            dir = d.parent();
        }
    }
    Ok(())
}

/// Every file under `root` but the control directory, relative, with `/`
/// separators, in path order. A symlink is listed, not followed.
fn tree(root: &Path) -> Result<Vec<String>, Error> {
    fn walk(root: &Path, rel: &str, out: &mut Vec<String>) -> Result<(), Error> {
        let dir = root.join(rel);
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(source) => return Err(Error::Io { path: dir, source }),
        };
        for entry in entries {
            let entry = entry.map_err(io(&dir))?;
            let name = entry.file_name().to_string_lossy().to_string();
            if rel.is_empty() && name == CONTROL {
                continue;
            }
            let path = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            if entry.file_type().map_err(io(&dir))?.is_dir() {
                walk(root, &path, out)?;
            } else {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(root, "", &mut out)?;
    out.sort();
    Ok(out)
}

/// Bytes as lower-case hex, as the manifest writes a digest.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn entry(root: &Path, rel: &str) -> Result<FileEntry, Error> {
    let path = root.join(rel);
    let mut file = File::open(&path).map_err(io(&path))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buf).map_err(io(&path))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        bytes += n as u64;
    }
    let sha256 = hex(&hasher.finalize());
    Ok(FileEntry {
        path: rel.to_string(),
        bytes,
        sha256,
    })
}

fn read_manifest(root: &Path) -> Result<Option<Manifest>, Error> {
    read_json(&root.join(MANIFEST), "run manifest")
}

fn read_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &'static str,
) -> Result<Option<T>, Error> {
    if !path.exists() {
        return Ok(None);
    }
    let text = super::input::read_text(path, what, crate::limits::MAX_INPUT_BYTES)?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| Error::Unreadable {
            path: path.to_path_buf(),
            what,
            detail: e.to_string(),
        })
}

/// Writes the manifest atomically, so that no partial one is ever seen.
fn write_manifest(root: &Path, m: &Manifest) -> Result<(), Error> {
    write_json(&root.join(MANIFEST), m)
}

/// `t` as UTC in RFC 3339, to the second.
pub fn rfc3339(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Days since 1970-01-01 to a civil date (Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A staged file digested before the run finishes keeps that digest in the
    /// manifest while its size and time of change stay (a rewrite that keeps both,
    /// which a run never makes, shows it); one whose size or time changed since is
    /// read again; a path that is not a name below the staging directory is refused.
    #[test]
    fn a_digest_taken_early_is_the_manifests() {
        let root = std::env::temp_dir().join(format!("bentaxis-digest-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let dir = RunDir::create(&root, "simulate").unwrap();
        let staging = dir.staging();
        std::fs::create_dir_all(staging.join("plots")).unwrap();
        let same = staging.join("plots/same.csv");
        let (grown, touched) = (staging.join("grown.csv"), staging.join("touched.csv"));
        for (path, text) in [
            (&same, "before\n"),
            (&grown, "short\n"),
            (&touched, "early\n"),
        ] {
            std::fs::write(path, text).unwrap();
            dir.digest(path).unwrap();
        }
        let rewrite = |path: &Path, text: &str, keep_time: bool| {
            let then = std::fs::metadata(path).unwrap().modified().unwrap();
            std::fs::write(path, text).unwrap();
            let at = if keep_time {
                then
            } else {
                then + std::time::Duration::from_secs(1)
            };
            File::options()
                .write(true)
                .open(path)
                .unwrap()
                .set_modified(at)
                .unwrap();
        };
        rewrite(&same, "after!\n", true);
        rewrite(&grown, "longer now\n", true);
        rewrite(&touched, "later\n", false);
        for outside in [
            root.join("elsewhere.csv"),
            staging.join("../elsewhere.csv"),
            PathBuf::from("same.csv"),
        ] {
            assert!(
                matches!(dir.digest(&outside), Err(Error::Input { .. })),
                "{outside:?}"
            );
        }
        let sha = |text: &str| hex(&Sha256::digest(text.as_bytes()));
        let manifest = dir.finish().unwrap();
        let of = |path: &str| manifest.files.iter().find(|f| f.path == path).unwrap();
        assert_eq!(of("plots/same.csv").sha256, sha("before\n"));
        assert_eq!(of("grown.csv").sha256, sha("longer now\n"));
        assert_eq!(of("grown.csv").bytes, 11);
        assert_eq!(of("touched.csv").sha256, sha("later\n"));
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn dates_are_civil() {
        let at = |s: u64| rfc3339(SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // 2000-02-29, a leap day of a century leap year, and the next day.
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(951_868_799), "2000-02-29T23:59:59Z");
        assert_eq!(at(951_868_800), "2000-03-01T00:00:00Z");
        assert_eq!(at(1_797_292_800), "2026-12-15T00:00:00Z");
    }
}
