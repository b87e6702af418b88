//! The seeds each target's mutants start from: the files the project ships and
//! tests with, read from the workspace.

use crate::targets::Target;
use std::path::{Path, PathBuf};

/// Drive expressions and torque laws as users write them, and a few edges.
const DRIVES: &[&str] = &[
    "1500",
    "1500 + 2000*t",
    "20 + 10*sin(2*pi*5*t)",
    "if t < 0.1 then 1500 else 2000",
    "1500*exp(-t/0.2)",
    "-40 - 0.02*w",
    "max(0, 30 - 100*t)",
    "sqrt(t) * 100",
    "atan2(t, 1) * 10",
    "0",
    "t^2 - t^3",
    "abs(sin(w*t))",
];

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the fuzz crate is in the workspace")
}

fn read_dir(dir: &Path, ext: &str) -> Vec<String> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == ext))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
        .iter()
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .collect()
}

/// The seeds of `target`, never empty.
pub fn seeds(target: Target) -> Vec<String> {
    let root = root();
    let mut out = match target {
        Target::Model => {
            let mut v = vec![model_shipped::PUMP_MODEL.to_string()];
            v.extend(read_dir(&root.join("tests/corpus/pass"), "bax"));
            v.extend(read_dir(&root.join("tests/corpus/fail"), "bax"));
            v
        }
        Target::Params => {
            let mut v = vec![model_shipped::REFERENCE_PARAMS.to_string()];
            v.extend(read_dir(&root.join("runtime/params"), "toml"));
            v
        }
        Target::Scenario => {
            let mut v = read_dir(&root.join("runtime/scenarios"), "toml");
            v.extend(read_dir(&root.join("tests/scenarios/pass"), "toml"));
            v.extend(read_dir(&root.join("tests/scenarios/fail"), "toml"));
            v
        }
        Target::Drive => DRIVES.iter().map(|s| s.to_string()).collect(),
    };
    if out.is_empty() {
        out.push(String::new());
    }
    out
}
