//! Project automation for bentaxis, after rust-analyzer's `xtask codegen`.
//!
//! - [`regen`]: generate the crate in `generated/` from the model, and write it
//!   ([`Mode::Write`]) or report what is stale ([`Mode::Check`]).
//! - [`ensure_file_contents`]: the one helper every generated file goes through.

use std::path::{Path, PathBuf};

/// The command that rebuilds the generated tree; every stale-tree message names it.
pub const REGEN_COMMAND: &str = "cargo xtask regen";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Write,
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
    Fresh,
    Updated,
    Stale,
}

/// Makes `path` hold `contents`: writes it in [`Mode::Write`], and in
/// [`Mode::Check`] reports [`FileState::Stale`] when it differs.
pub fn ensure_file_contents(path: &Path, contents: &str, mode: Mode) -> std::io::Result<FileState> {
    if let Ok(old) = std::fs::read_to_string(path)
        && old == contents
    {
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

/// The result of a regen.
pub struct Report {
    pub generated: codegen::Generated,
    /// Files that were (or would be) changed, relative to the root.
    pub changed: Vec<String>,
    /// Files in `generated/src` that regen no longer produces.
    pub extra: Vec<String>,
}

#[derive(Debug)]
pub enum RegenError {
    Codegen(codegen::Error),
    Io(String, std::io::Error),
}

impl std::fmt::Display for RegenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RegenError::Codegen(e) => write!(f, "{e}"),
            RegenError::Io(path, e) => write!(f, "{path}: {e}"),
        }
    }
}

/// Generates the crate from the shipped model and reference parameters.
pub fn generate(root: &Path) -> Result<codegen::Generated, RegenError> {
    let read = |rel: &str| {
        std::fs::read_to_string(root.join(rel))
            .map(|text| model_dsl::Source::new(rel, text))
            .map_err(|e| RegenError::Io(rel.to_string(), e))
    };
    let model = read(model_dsl::PUMP_MODEL_PATH)?;
    let params = read(model_dsl::REFERENCE_PARAMS_PATH)?;
    codegen::generate(model, params).map_err(RegenError::Codegen)
}

pub fn regen(root: &Path, mode: Mode) -> Result<Report, RegenError> {
    let generated = generate(root)?;
    let mut changed = Vec::new();
    for f in &generated.files {
        let state = ensure_file_contents(&root.join(&f.path), &f.text, mode)
            .map_err(|e| RegenError::Io(f.path.clone(), e))?;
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
                    std::fs::remove_file(root.join(&name))
                        .map_err(|e| RegenError::Io(name.clone(), e))?;
                }
                extra.push(name);
            }
        }
    }
    Ok(Report {
        generated,
        changed,
        extra,
    })
}
