//! Project automation for bentaxis, after rust-analyzer's `xtask codegen`.
//!
//! - [`regen`]: generate the crate in `generated/` from the model, and write it
//!   ([`Mode::Write`]) or report what is stale ([`Mode::Check`]).
//! - [`ensure_file_contents`]: the one helper every generated file goes through.
//! - [`mod@reference`]: the reference runs the runtime's numerics are held to.

#![warn(missing_docs)]

pub mod reference;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The command that rebuilds the generated tree; every stale-tree message names it.
pub const REGEN_COMMAND: &str = "cargo xtask regen";

/// Whether regen writes the generated tree or only checks it is fresh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Write every file that differs.
    Write,
    /// Write nothing; report the files that differ.
    Check,
}

/// The workspace root: the parent of this crate.
pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

/// The outcome of writing or checking one file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FileState {
    /// It already holds the contents.
    Fresh,
    /// It was written.
    Updated,
    /// It differs, and was not written ([`Mode::Check`]).
    Stale,
}

/// Makes `path` hold `contents`: writes it in [`Mode::Write`], and in
/// [`Mode::Check`] reports [`FileState::Stale`] when it differs. Line endings are
/// normalised: a checkout that turned them into CRLF is not stale, and a write
/// leaves LF.
pub fn ensure_file_contents(path: &Path, contents: &str, mode: Mode) -> std::io::Result<FileState> {
    if let Ok(old) = std::fs::read_to_string(path)
        && normalise(&old) == contents
    {
        if old.len() != contents.len() && mode == Mode::Write {
            std::fs::write(path, contents)?;
        }
        return Ok(FileState::Fresh);
    }
    match mode {
        Mode::Check => Ok(FileState::Stale),
        Mode::Write => {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)?;
            }
            std::fs::write(path, contents)?;
            Ok(FileState::Updated)
        }
    }
}

/// `text` with CRLF line endings turned into LF.
fn normalise(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains("\r\n") {
        text.replace("\r\n", "\n").into()
    } else {
        text.into()
    }
}

/// The result of a regen.
pub struct Report {
    /// What the generator produced.
    pub generated: codegen::Generated,
    /// Files that were (or would be) changed, relative to the root.
    pub changed: Vec<String>,
    /// Files in `generated/src` that regen no longer produces.
    pub extra: Vec<String>,
    /// The functions added, removed and changed against the tree before the regen,
    /// in the order of the new tree (removed ones last).
    pub functions: Vec<FunctionChange>,
}

/// How one generated function differs from the tree before the regen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FunctionChange {
    /// The generated function's name.
    pub name: String,
    /// Its operation count before, if it existed.
    pub before: Option<usize>,
    /// Its operation count after, if it still exists.
    pub after: Option<usize>,
}

impl FunctionChange {
    /// `added`, `removed` or `changed`.
    pub fn word(&self) -> &'static str {
        match (self.before, self.after) {
            (None, _) => "added",
            (_, None) => "removed",
            _ => "changed",
        }
    }
}

/// What regen can fail on.
#[derive(Debug, thiserror::Error)]
pub enum RegenError {
    /// The model or its reference parameters have errors.
    #[error(transparent)]
    Codegen(#[from] codegen::Error),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file, relative to the workspace root.
        path: String,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
}

/// Each function's section of an equation listing, with its operation count, by
/// name: a section starts at `## ` and names its function on the next line but one,
/// as `` `name` · `entity` · N operations ``.
fn sections(listing: &str) -> HashMap<String, (usize, String)> {
    let mut out = HashMap::new();
    for section in listing.split("\n## ").skip(1) {
        let Some(head) = section.lines().nth(2) else {
            continue;
        };
        let mut parts = head.split(" · ");
        let (Some(name), Some(ops)) = (parts.next(), parts.nth(1)) else {
            continue;
        };
        let (Some(name), Some(ops)) = (
            name.strip_prefix('`').and_then(|n| n.strip_suffix('`')),
            ops.strip_suffix(" operations").and_then(|o| o.parse().ok()),
        ) else {
            continue;
        };
        out.insert(name.to_string(), (ops, section.to_string()));
    }
    out
}

/// The functions whose sections differ between the listing before a regen and
/// after, in the new listing's order, then the removed ones by name.
fn function_changes(before: &str, after: &str) -> Vec<FunctionChange> {
    let mut old = sections(before);
    let new = sections(after);
    let mut order: Vec<(&String, &(usize, String))> = new.iter().collect();
    order.sort_by_key(|(_, (_, text))| after.find(text.as_str()));
    let mut out = Vec::new();
    for (name, (ops, text)) in order {
        match old.remove(name) {
            Some((_, t)) if t == *text => {}
            Some((b, _)) => out.push(FunctionChange {
                name: name.clone(),
                before: Some(b),
                after: Some(*ops),
            }),
            None => out.push(FunctionChange {
                name: name.clone(),
                before: None,
                after: Some(*ops),
            }),
        }
    }
    let mut removed: Vec<(String, (usize, String))> = old.into_iter().collect();
    removed.sort();
    out.extend(removed.into_iter().map(|(name, (ops, _))| FunctionChange {
        name,
        before: Some(ops),
        after: None,
    }));
    out
}

/// Generates the crate from the shipped model and reference parameters.
pub fn generate(root: &Path) -> Result<codegen::Generated, RegenError> {
    let read = |rel: &str| {
        std::fs::read_to_string(root.join(rel))
            .map(|text| model_dsl::Source::new(rel, normalise(&text).into_owned()))
            .map_err(|source| RegenError::Io {
                path: rel.to_string(),
                source,
            })
    };
    let model = read(model_dsl::PUMP_MODEL_PATH)?;
    let params = read(model_dsl::REFERENCE_PARAMS_PATH)?;
    Ok(codegen::generate(model, params)?)
}

/// Generates the crate and writes it into `root` ([`Mode::Write`]) or reports what
/// is stale ([`Mode::Check`]), with the functions that changed.
pub fn regen(root: &Path, mode: Mode) -> Result<Report, RegenError> {
    let generated = generate(root)?;
    let listing = "generated/EQUATIONS.md";
    let before = std::fs::read_to_string(root.join(listing)).unwrap_or_default();
    let after = generated
        .files
        .iter()
        .find(|f| f.path == listing)
        .map_or("", |f| f.text.as_str());
    let functions = function_changes(&normalise(&before), after);
    let mut changed = Vec::new();
    for f in &generated.files {
        let state = ensure_file_contents(&root.join(&f.path), &f.text, mode).map_err(|source| {
            RegenError::Io {
                path: f.path.clone(),
                source,
            }
        })?;
        if state != FileState::Fresh {
            changed.push(f.path.clone());
        }
    }
    let mut extra = Vec::new();
    let src = root.join("generated/src");
    if let Ok(dir) = std::fs::read_dir(&src) {
        let mut names: Vec<String> = dir
            .filter_map(|e| e.ok())
            .map(|e| format!("generated/src/{}", e.file_name().to_string_lossy()))
            .collect();
        names.sort();
        for name in names {
            if !generated.files.iter().any(|f| f.path == name) {
                if mode == Mode::Write {
                    std::fs::remove_file(root.join(&name)).map_err(|source| RegenError::Io {
                        path: name.clone(),
                        source,
                    })?;
                }
                extra.push(name);
            }
        }
    }
    Ok(Report {
        generated,
        changed,
        extra,
        functions,
    })
}
