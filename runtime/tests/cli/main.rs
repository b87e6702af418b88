//! The `bentaxis` command line, end to end: what it prints, what it writes, and how it
//! refuses bad input.

mod bounds;
mod kinematics;
mod montecarlo;
mod params;
mod run_dir;
mod scenarios;
mod shards;
mod simulate;

use std::path::PathBuf;
use std::process::{Command, Output};

fn bentaxis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bentaxis"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = bentaxis(args);
    assert!(
        out.status.success(),
        "{args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Fails with a non-zero exit, writes nothing to stdout, and says `needles` on stderr.
#[track_caller]
fn refused(args: &[&str], needles: &[&str]) -> String {
    let out = bentaxis(args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(
        out.stdout.is_empty(),
        "{args:?} printed output as well as failing"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: expected {n:?} in:\n{err}");
    }
    err
}

/// A path in the suite's scratch directory: one per test process under cargo's
/// target directory (a run writes some 150 MB of run directories there), where the
/// directories of earlier runs whose processes are gone are removed when it is made.
fn scratch(name: &str) -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let base = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
        let own = format!("cli-{}", std::process::id());
        // Without /proc (not Linux) nothing tells a finished run from a running one.
        let proc = std::path::Path::new("/proc");
        if proc.join("self").exists() {
            for entry in std::fs::read_dir(base).into_iter().flatten().flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let gone = name
                    .strip_prefix("cli-")
                    .is_some_and(|pid| !proc.join(pid).exists());
                if gone && name != own {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
        }
        let dir = base.join(own);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    });
    dir.join(name)
}

fn reference_with(from: &str, to: &str, name: &str) -> PathBuf {
    let text = model_shipped::REFERENCE_PARAMS;
    assert!(text.contains(from), "the reference file has `{from}`");
    let path = scratch(name);
    std::fs::write(&path, text.replace(from, to)).unwrap();
    path
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

/// A scenario of a short run without friction, contributions or plots.
const SCENARIO: &str = "\
description = \"cli test\"
[drive]
speed_rpm = 1500
yoke_deg = \"30\"
[sampling]
duration = \"60 ms\"
rate = \"5 kHz\"
[solver]
friction = false
[outputs]
contributions = false
plots = false
";
