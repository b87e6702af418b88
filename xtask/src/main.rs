//! `cargo xtask regen [--check]`, `cargo xtask fuzz [--release] [ARGS]` and
//! `cargo xtask reference [--bin PATH] [--case NAME]...`.

use std::process::ExitCode;
use std::time::Instant;
use xtask::{Mode, REGEN_COMMAND, project_root, regen};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (cmd, rest) = match args.split_first() {
        Some((c, r)) => (c.as_str(), r),
        None => ("", &[][..]),
    };
    match cmd {
        "regen" => {
            let mode = match rest {
                [] => Mode::Write,
                [flag] if flag == "--check" => Mode::Check,
                _ => return usage(),
            };
            run_regen(mode)
        }
        "fuzz" => run_fuzz(rest),
        "reference" => run_reference(rest),
        _ => usage(),
    }
}

fn usage() -> ExitCode {
    eprintln!(
        "usage: cargo xtask regen [--check]\n       cargo xtask fuzz [--release] [--seconds S] [--inputs N] [--seed K] [--workers W] [--replay TARGET:SEED:INDEX]\n       cargo xtask reference [--bin PATH] [--case NAME]..."
    );
    ExitCode::from(2)
}

/// Builds and runs the fuzzer (`tests/fuzz`), passing the arguments on. Without
/// `--release` it builds with the test profile, so that after `cargo test` little
/// is left to build; a long run wants `--release`.
fn run_fuzz(args: &[String]) -> ExitCode {
    let release = args.iter().any(|a| a == "--release");
    let rest: Vec<&String> = args.iter().filter(|a| *a != "--release").collect();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = std::process::Command::new(cargo)
        .current_dir(project_root())
        .args(["run", "--quiet", "-p", "bentaxis-fuzz", "--profile"])
        .arg(if release { "release" } else { "test" })
        .arg("--")
        .args(rest)
        .status();
    match status {
        Ok(s) if s.success() => ExitCode::SUCCESS,
        Ok(s) => ExitCode::from(s.code().map_or(1, |c| c.clamp(1, 255) as u8)),
        Err(e) => {
            eprintln!("cannot run cargo: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Records the reference runs (`tests/reference/`) with a release build of the
/// runtime, or with the binary `--bin` names (an older commit's, to record the
/// references before a change of the numerics); `--case NAME`, given once or more,
/// records only those cases (the ones a change of the model's physics moves, so that
/// the others go on holding the new code to the old record).
fn run_reference(args: &[String]) -> ExitCode {
    let root = project_root();
    let mut bin = None;
    let mut cases = Vec::new();
    let mut rest = args.iter();
    while let Some(flag) = rest.next() {
        match (flag.as_str(), rest.next()) {
            ("--bin", Some(path)) => bin = Some(std::path::PathBuf::from(path)),
            ("--case", Some(case)) if xtask::reference::CASES.contains(&case.as_str()) => {
                cases.push(case.as_str());
            }
            ("--case", Some(case)) => {
                eprintln!(
                    "no reference case `{case}`; the cases are {}",
                    xtask::reference::CASES.join(", ")
                );
                return ExitCode::FAILURE;
            }
            _ => return usage(),
        }
    }
    if cases.is_empty() {
        cases = xtask::reference::CASES.to_vec();
    }
    let bin = match bin {
        None => {
            let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
            let built = std::process::Command::new(cargo)
                .current_dir(&root)
                .args([
                    "build",
                    "--quiet",
                    "--release",
                    "-p",
                    "bentaxis",
                    "--bin",
                    "bentaxis",
                ])
                .status();
            if !matches!(built, Ok(s) if s.success()) {
                eprintln!("cannot build the runtime");
                return ExitCode::FAILURE;
            }
            root.join("target/release/bentaxis")
        }
        Some(path) => path,
    };
    match xtask::reference::record(&root, &bin, &cases) {
        Ok(()) => {
            println!("recorded {} reference runs in tests/reference", cases.len());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

fn run_regen(mode: Mode) -> ExitCode {
    let start = Instant::now();
    let report = match regen(&project_root(), mode) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            eprintln!("regen failed: the generated tree was not changed");
            return ExitCode::FAILURE;
        }
    };
    let elapsed = start.elapsed();
    let generated = &report.generated;
    let total: usize = generated.functions.iter().map(|(_, s)| s.ops).sum();
    if mode == Mode::Write {
        for c in &report.functions {
            let delta = match (c.before, c.after) {
                (Some(b), Some(a)) => format!("{b} -> {a} ops ({:+})", a as i64 - b as i64),
                (None, Some(a)) => format!("{a} ops"),
                (Some(b), None) => format!("{b} ops"),
                (None, None) => String::new(),
            };
            println!("{:<8} {:<40} {delta}", c.word(), c.name);
        }
    }
    let delta: i64 = report
        .functions
        .iter()
        .map(|c| c.after.unwrap_or(0) as i64 - c.before.unwrap_or(0) as i64)
        .sum();
    match mode {
        Mode::Write => {
            println!(
                "{} of {} functions differ; {total} operations ({delta:+}), {} DAG nodes, in {:.2} s",
                report.functions.len(),
                generated.functions.len(),
                generated.nodes,
                elapsed.as_secs_f64()
            );
            for f in &report.changed {
                println!("updated {f}");
            }
            for f in &report.extra {
                println!("removed {f}");
            }
            if report.changed.is_empty() && report.extra.is_empty() {
                println!("the generated tree is up to date");
            }
            ExitCode::SUCCESS
        }
        Mode::Check => {
            if report.changed.is_empty() && report.extra.is_empty() {
                println!("the generated tree is up to date");
                return ExitCode::SUCCESS;
            }
            for f in &report.changed {
                eprintln!("stale: {f}");
            }
            for f in &report.extra {
                eprintln!("not generated by the model: {f}");
            }
            eprintln!("the generated tree differs from the model; run `{REGEN_COMMAND}`");
            ExitCode::FAILURE
        }
    }
}
