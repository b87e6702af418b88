//! One directory, one run (issue 12): a run replaces every file of the run before
//! it, a manifest written last says the directory is complete, a killed or failed
//! run leaves nothing that looks complete, a second writer is refused, files no run
//! wrote are never touched; and single files go where they are asked to: standard
//! output, through a symlink, into a device or a FIFO.

use super::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// A fresh, absent directory for a run.
fn run_dir(name: &str) -> PathBuf {
    let dir = scratch(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn simulate(dir: &Path, extra: &[&str]) -> Output {
    simulate_at(dir, "1500", extra)
}

fn simulate_at(dir: &Path, speed_rpm: &str, extra: &[&str]) -> Output {
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "simulate",
        "--speed-rpm",
        speed_rpm,
        "--yoke-deg",
        "30",
        "--duration",
        "0.05",
        "--rate",
        "5000",
        "--out",
        d,
    ];
    args.extend(extra);
    bentaxis(&args)
}

#[track_caller]
fn succeeds(out: Output) {
    assert!(
        out.status.success(),
        "failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The files the manifest lists, in its order.
fn listed(dir: &Path) -> Vec<String> {
    let m = json(&std::fs::read_to_string(dir.join("manifest.json")).unwrap());
    assert_eq!(m["format"], "bentaxis-run/1");
    m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["path"].as_str().unwrap().to_string())
        .collect()
}

/// Every file under `dir` but the control directory, relative, sorted.
fn on_disk(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, rel: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(root.join(rel)).unwrap() {
            let e = e.unwrap();
            let rel = rel.join(e.file_name());
            if rel == Path::new(".bentaxis") {
                continue;
            }
            if e.file_type().unwrap().is_dir() {
                walk(root, &rel, out);
            } else {
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut out = Vec::new();
    if dir.exists() {
        walk(dir, Path::new(""), &mut out);
    }
    out.sort();
    out
}

/// The directory holds exactly what its manifest lists, and the manifest.
#[track_caller]
fn holds_one_run(dir: &Path) {
    let mut want = listed(dir);
    want.push("manifest.json".into());
    want.sort();
    assert_eq!(on_disk(dir), want);
}

/// Starts a `simulate` long enough to be caught running, and waits until it has
/// taken the directory and begun writing.
fn start_long_run(dir: &Path) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_bentaxis"))
        .args([
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "5",
            "--rate",
            "5000",
            "--out",
            dir.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let staged = dir.join(".bentaxis/staging/scenario.toml");
    let start = Instant::now();
    while !staged.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

#[test]
fn a_rerun_replaces_every_file_of_the_run_before() {
    let dir = run_dir("rerun");
    succeeds(simulate(&dir, &["--plots", "on", "--contributions", "on"]));
    holds_one_run(&dir);
    assert!(listed(&dir).iter().any(|f| f.starts_with("plots/")));
    assert!(listed(&dir).contains(&"contributions.csv".to_string()));
    succeeds(simulate_at(
        &dir,
        "2000",
        &["--plots", "off", "--contributions", "off"],
    ));
    holds_one_run(&dir);
    let files = listed(&dir);
    assert!(!files.iter().any(|f| f.starts_with("plots/")), "{files:?}");
    assert!(!files.contains(&"contributions.csv".to_string()));
    assert!(!dir.join("plots").exists());
    let scenario = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    assert!(scenario.contains("speed_rpm = \"2000\""), "{scenario}");
    // The page shows this run only, and becomes one of its files.
    ok(&["report", dir.to_str().unwrap()]);
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(page.matches("<svg").count(), 0);
    assert!(listed(&dir).contains(&"report.html".to_string()));
    holds_one_run(&dir);
}

#[cfg(unix)]
#[test]
fn a_killed_run_leaves_nothing_that_looks_complete_and_the_next_cleans_up() {
    let dir = run_dir("killed");
    succeeds(simulate(&dir, &["--plots", "on"]));
    let mut child = start_long_run(&dir);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run was killed, not finished");
    assert!(!dir.join("manifest.json").exists());
    refused(
        &["report", dir.to_str().unwrap()],
        &["not a complete bentaxis run", "no manifest.json"],
    );
    succeeds(simulate(&dir, &["--plots", "off"]));
    holds_one_run(&dir);
    assert!(!dir.join("plots").exists());
    assert!(!dir.join(".bentaxis/staging").exists());
}

#[test]
fn a_second_writer_is_refused_while_the_first_runs() {
    let dir = run_dir("busy");
    let mut first = start_long_run(&dir);
    let out = simulate(&dir, &[]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    first.kill().unwrap();
    let _ = first.wait();
    assert!(!out.status.success(), "the second writer ran");
    assert!(
        err.contains("another bentaxis run is writing this directory")
            && err.contains("bentaxis simulate, process"),
        "{err}"
    );
    // Once the first is gone, the directory can be taken again.
    succeeds(simulate(&dir, &[]));
    holds_one_run(&dir);
}

#[test]
fn a_sweep_replaces_a_simulate() {
    let dir = run_dir("sweep_over_simulate");
    succeeds(simulate(&dir, &[]));
    let d = dir.to_str().unwrap();
    ok(&[
        "sweep",
        "--speed-rpm",
        "1500,2000",
        "--yoke-deg",
        "30",
        "--duration",
        "0.05",
        "--rate",
        "5000",
        "--out",
        d,
    ]);
    holds_one_run(&dir);
    let files = listed(&dir);
    assert!(files.contains(&"sweep.json".to_string()));
    assert!(!files.contains(&"summary.json".to_string()), "{files:?}");
    ok(&["report", d]);
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(page.contains("bentaxis sweep"));
}

#[test]
fn a_failed_run_writes_nothing_and_leaves_the_run_before_complete() {
    let fail = ["--start", "periodic", "--speed-rpm", "0"];
    for bad in [&fail[..], &["--rtol", "10"]] {
        let dir = run_dir("failed_new");
        let out = simulate(&dir, bad);
        assert!(!out.status.success());
        assert!(
            !dir.exists(),
            "{bad:?}: the failed run left the directory it made"
        );
    }
    let dir = run_dir("failed_over");
    succeeds(simulate(&dir, &[]));
    let before = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let out = simulate(&dir, &fail);
    assert!(!out.status.success());
    assert_eq!(
        std::fs::read_to_string(dir.join("manifest.json")).unwrap(),
        before
    );
    holds_one_run(&dir);
    ok(&["report", dir.to_str().unwrap()]);
}

#[test]
fn a_directory_of_other_files_is_refused_and_left_alone() {
    let dir = run_dir("foreign");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine\n").unwrap();
    let out = simulate(&dir, &[]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success());
    assert!(err.contains("no bentaxis run wrote (notes.txt)"), "{err}");
    assert_eq!(on_disk(&dir), ["notes.txt"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine\n"
    );
    // Nor is a file added to a complete run removed by the next.
    let dir = run_dir("added");
    succeeds(simulate(&dir, &[]));
    std::fs::write(dir.join("notes.txt"), "mine\n").unwrap();
    assert!(!simulate(&dir, &[]).status.success());
    assert!(dir.join("notes.txt").exists());
}

const KINEMATICS: [&str; 9] = [
    "kinematics",
    "--speed-rpm",
    "1500",
    "--yoke-deg",
    "30",
    "--duration",
    "0.002",
    "--rate",
    "5000",
];

fn kinematics_to(out: &str) -> Output {
    let mut args = KINEMATICS.to_vec();
    args.extend(["--out", out]);
    bentaxis(&args)
}

#[test]
fn a_single_file_goes_to_standard_output_through_a_symlink_or_into_a_device() {
    let stdout = kinematics_to("-");
    assert!(stdout.status.success());
    let printed = json(&String::from_utf8(stdout.stdout).unwrap());
    assert!(printed.get("samples").is_some() || printed.is_object());
    refused(
        &["simulate", "--speed-rpm", "1500", "--out", "-"],
        &["`--out -` (standard output) is for `kinematics` and `report`"],
    );
    #[cfg(unix)]
    {
        let dir = run_dir("links");
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("target.json");
        std::fs::write(&target, "old").unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        assert!(kinematics_to(link.to_str().unwrap()).status.success());
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(json(&std::fs::read_to_string(&target).unwrap()), printed);
    }
    #[cfg(target_os = "linux")]
    {
        // `/dev/stdout` is a symlink to the process's own standard output.
        let through = kinematics_to("/dev/stdout");
        assert!(through.status.success());
        assert_eq!(json(&String::from_utf8(through.stdout).unwrap()), printed);
        let full = kinematics_to("/dev/full");
        assert!(!full.status.success(), "a full device took the output");
        assert!(String::from_utf8_lossy(&full.stderr).contains("/dev/full"));
        assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
    }
}

#[cfg(unix)]
#[test]
fn a_fifo_is_written_as_it_is() {
    let dir = run_dir("fifo");
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("pipe");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        // No mkfifo on this system: nothing to test against.
        return;
    }
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    assert!(kinematics_to(fifo.to_str().unwrap()).status.success());
    let text = reader.join().unwrap();
    assert!(!text.is_empty(), "the reader got nothing");
    json(&text);
    let meta = std::fs::symlink_metadata(&fifo).unwrap();
    assert!(!meta.is_file(), "the FIFO was replaced by a file");
}
