//! Writing results: JSON and CSV, streamed, and always through a temporary file that
//! is renamed into place, so that an interrupted run leaves no half-written file.

use crate::error::Error;
use std::io::Write;
use std::path::Path;

/// The format of the tables a run writes; summaries are always JSON.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Comma-separated text, with a header line of the column names.
    Csv,
    /// Needs the `parquet` feature.
    Parquet,
}

/// Writes to `path` atomically, or to standard output when `path` is `None`.
pub fn write_to(
    path: Option<&Path>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    match path {
        None => {
            let stdout = std::io::stdout();
            let mut out = std::io::BufWriter::new(stdout.lock());
            write(&mut out)
                .and_then(|_| out.flush())
                .map_err(|source| Error::Io {
                    path: "<stdout>".into(),
                    source,
                })
        }
        Some(path) => {
            let io = |source| Error::Io {
                path: path.to_path_buf(),
                source,
            };
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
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
    }
}
