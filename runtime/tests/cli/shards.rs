//! Sharded sweeps: `sweep --shard K/N` runs disjoint parts of the grid, and `merge`
//! joins them into what the whole sweep writes.

use super::{bentaxis, refused, scratch};
use std::path::Path;

const GRID: [&str; 12] = [
    "sweep",
    "--speed-rpm",
    "1000,1500",
    "--yoke-deg",
    "10,20,30",
    "--duration",
    "0.1",
    "--rate",
    "5000",
    "--friction",
    "off",
    "--report",
];

fn sweep(out: &Path, shard: Option<&str>) {
    let mut args: Vec<String> = GRID.iter().map(|s| s.to_string()).collect();
    args.extend(["on".into(), "--out".into(), out.display().to_string()]);
    if let Some(s) = shard {
        args.extend(["--shard".into(), s.into()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = bentaxis(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every file of a run directory but its manifest (which holds when it ran) and its
/// lock, by path.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let path = e.unwrap().path();
            let rel = path
                .strip_prefix(dir)
                .unwrap()
                .to_string_lossy()
                .to_string();
            if path.is_dir() {
                if rel != ".bentaxis" {
                    stack.push(path);
                }
            } else if rel != "manifest.json" {
                out.push((rel, std::fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Each run's measured wall-clock time, which no two runs share, blanked.
fn without_wall_times(text: &[u8]) -> String {
    String::from_utf8_lossy(text)
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("\"wall_time_s\"") {
                "wall_time_s"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Three parts, run apart and merged in any order, give the whole sweep's files byte
/// for byte (its tables, plots, page and scenario; `sweep.json` but for each run's
/// own wall-clock time); each part holds every third point.
#[test]
fn a_merged_sweep_is_the_whole_sweep() {
    let whole = scratch("sweep_whole");
    sweep(&whole, None);
    let reference = scratch("sweep_whole_reference");
    let _ = std::fs::remove_dir_all(&reference);
    std::fs::rename(&whole, &reference).unwrap();
    let parts: Vec<_> = (1..=3)
        .map(|k| scratch(&format!("sweep_part_{k}")))
        .collect();
    for (k, dir) in parts.iter().enumerate() {
        sweep(dir, Some(&format!("{}/3", k + 1)));
        let table = std::fs::read_to_string(dir.join("f_thrust_a3_n.csv")).unwrap();
        assert_eq!(
            table.lines().count(),
            1 + 2,
            "part {} holds two of six points",
            k + 1
        );
    }
    let out = bentaxis(&[
        "merge",
        parts[2].to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (a, b) = (files(&reference), files(&whole));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(a.iter().any(|f| f.0.starts_with("plots/")) && a.iter().any(|f| f.0 == "report.html"));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        if name == "sweep.json" {
            assert_ne!(x, y, "two runs measure their own wall-clock times");
            assert_eq!(without_wall_times(x), without_wall_times(y), "{name}");
        } else {
            assert!(x == y, "{name} differs");
        }
    }
}

/// A part missing, a part given twice, a whole sweep given as a part and a shard
/// past the grid are refused.
#[test]
fn merge_refuses_what_is_not_the_whole_of_one_sweep() {
    let parts: Vec<_> = (1..=2)
        .map(|k| scratch(&format!("merge_part_{k}")))
        .collect();
    for (k, dir) in parts.iter().enumerate() {
        sweep(dir, Some(&format!("{}/3", k + 1)));
    }
    let out = scratch("merge_refused");
    let p = |k: usize| parts[k].to_str().unwrap();
    refused(
        &["merge", p(0), p(1), "--out", out.to_str().unwrap()],
        &["parts 3/3 are missing"],
    );
    refused(
        &["merge", p(0), p(0), p(1), "--out", out.to_str().unwrap()],
        &["part 1/3 is given twice"],
    );
    let whole = scratch("merge_whole");
    sweep(&whole, None);
    refused(
        &[
            "merge",
            whole.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["a whole sweep, not one of its parts"],
    );
    assert!(!out.exists(), "nothing is written");
    let mut args: Vec<String> = GRID.iter().map(|s| s.to_string()).collect();
    args.extend(["off".into(), "--out".into(), out.display().to_string()]);
    for (shard, needle) in [
        ("7/8", "holds no point of a grid of 6"),
        ("0/3", "1 <= K <= N"),
        ("4/3", "1 <= K <= N"),
        ("two", "1 <= K <= N"),
    ] {
        let mut a = args.clone();
        a.extend(["--shard".into(), shard.into()]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        refused(&a, &[needle]);
    }
}
