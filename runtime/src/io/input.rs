//! Reading input files: a regular file of a sane size, or an error that says why
//! not, before any work. A device (`/dev/zero`), a FIFO or a directory given where
//! a file belongs would otherwise hang or fill memory.

use crate::error::Error;
use std::io::Read;
use std::path::Path;

/// The text of `path`, the `what` of a study (a parameter file, a scenario file, a
/// run's summary), if it is a regular file (a symlink to one is followed) of at most
/// `limit` bytes in UTF-8.
///
/// # Errors
/// [`Error::Input`] for a file that is not regular, too large or not UTF-8;
/// [`Error::Io`] for one that cannot be read.
pub fn read_text(path: &Path, what: &'static str, limit: u64) -> Result<String, Error> {
    String::from_utf8(read_bytes(path, what, limit)?).map_err(|e| Error::Input {
        path: path.to_path_buf(),
        what,
        reason: format!(
            "is not UTF-8 text (byte {} is not)",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// The bytes of `path`, as [`read_text`] reads them but for the text.
///
/// # Errors
/// As [`read_text`], but for the UTF-8.
pub fn read_bytes(path: &Path, what: &'static str, limit: u64) -> Result<Vec<u8>, Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let refuse = |reason: String| Error::Input {
        path: path.to_path_buf(),
        what,
        reason,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(refuse(format!(
            "is {}, not a regular file",
            kind_of(&meta.file_type())
        )));
    }
    if meta.len() > limit {
        return Err(refuse(too_large(meta.len(), limit)));
    }
    // The file may grow between the look and the read: read at most one byte past
    // the limit, so that growth is seen and bounded.
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(refuse(too_large(bytes.len() as u64, limit)));
    }
    Ok(bytes)
}

/// The text of file `name` of the run or sweep directory `dir`, the `what` of a
/// study that reads it back (a report, a merge), as [`read_text`] reads it, at most
/// [`crate::limits::MAX_OUTPUT_BYTES`].
///
/// # Errors
/// As [`read_text`].
pub fn read_output(dir: &Path, name: &str, what: &'static str) -> Result<String, Error> {
    read_text(&dir.join(name), what, crate::limits::MAX_OUTPUT_BYTES)
}

/// As [`read_output`], the bytes (a plot's PNG).
///
/// # Errors
/// As [`read_bytes`].
pub fn read_output_bytes(dir: &Path, name: &str, what: &'static str) -> Result<Vec<u8>, Error> {
    read_bytes(&dir.join(name), what, crate::limits::MAX_OUTPUT_BYTES)
}

fn too_large(len: u64, limit: u64) -> String {
    format!(
        "is {} bytes; a file of this kind may be at most {} bytes",
        len, limit
    )
}

/// What a file that is not a regular one is, for the message that refuses it.
pub fn kind_of(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}
