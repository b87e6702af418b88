//! `bentaxis montecarlo`: pumps drawn within their tolerances, each simulated; the
//! study repeats from its seed, a failed sample is reported and the rest written, and
//! bad tolerances are refused at their line.

use super::{bentaxis, json, ok, refused, scratch};
use std::path::Path;

/// A short study at the design point, sides held, without friction or plots.
fn study(out: &Path, tolerances: &Path, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = [
        "montecarlo",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.08",
        "--rate",
        "5000",
        "--friction",
        "off",
        "--start",
        "periodic",
        "--discharge-pa",
        "25e6",
        "--suction-pa",
        "1.5e6",
        "--plots",
        "off",
        "--tolerances",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(tolerances.display().to_string());
    args.extend(["--out".to_string(), out.display().to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn run(args: &[String]) -> std::process::Output {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    bentaxis(&args)
}

fn tolerances(name: &str, text: &str) -> std::path::PathBuf {
    let path = scratch(name);
    std::fs::write(&path, text).unwrap();
    path
}

const PRODUCTION: &str = "\
Mp = { uniform = \"0.5 g\" }
barrel_unbalance = { range = [\"0 g*mm\", \"84 g*mm\"] }
barrel_unbalance_phase = { range = [\"0 deg\", \"360 deg\"] }
";

/// The same seed draws the same pumps and writes the same tables; another seed
/// draws others. Each sample's draws lie within their distributions, and the
/// barrel's unbalance raises shaft order 1 at the yoke's pins, which carry the
/// barrel, above the nominal pump's.
#[test]
fn a_study_repeats_from_its_seed() {
    let t = tolerances("production.toml", PRODUCTION);
    let (a, b, c) = (scratch("mc_a"), scratch("mc_b"), scratch("mc_c"));
    for (dir, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
        let out = run(&study(dir, &t, &["--samples", "6", "--seed", seed]));
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    for f in ["parameters.csv", "percentiles.csv", "f_ball_a1_n.csv"] {
        assert_eq!(read(&a, f), read(&b, f), "{f} repeats");
        assert_ne!(read(&a, f), read(&c, f), "{f} differs with the seed");
    }
    let params = read(&a, "parameters.csv");
    let header: Vec<&str> = params.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"Mp[9]") && header.contains(&"barrel_unbalance"));
    let mp3 = header.iter().position(|h| *h == "Mp[3]").unwrap();
    let unbalance = header
        .iter()
        .position(|h| *h == "barrel_unbalance")
        .unwrap();
    for (k, row) in params.lines().skip(1).enumerate() {
        let v: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v[0] as usize, k);
        assert_eq!(v[1], 1.0, "sample {k} ran");
        assert!(
            (v[mp3] - 0.070).abs() <= 0.5e-3 + 1e-12,
            "Mp[3] of {k}: {}",
            v[mp3]
        );
        assert!((0.0..=84e-6).contains(&v[unbalance]));
        if k == 0 {
            assert_eq!(v[mp3], 0.070, "sample 0 is the nominal pump");
        }
    }
    let mc = json(&read(&a, "montecarlo.json"));
    assert_eq!(mc["seed"], 7);
    assert_eq!(mc["results"].as_array().unwrap().len(), 7);
    let line = mc["lines"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["channel"] == "f_yoke_suction_a1_n" && l["order"] == 1)
        .unwrap();
    let (nominal, p50) = (
        line["nominal"].as_f64().unwrap(),
        line["p50"].as_f64().unwrap(),
    );
    assert!(
        p50 > 100.0 * nominal,
        "order 1: P50 {p50} against {nominal}"
    );
    // The study as written repeats it.
    let again = scratch("mc_again");
    ok(&[
        "montecarlo",
        "--scenario",
        a.join("scenario.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(read(&a, "parameters.csv"), read(&again, "parameters.csv"));
}

/// A sample whose draw empties a cylinder is reported, with what it drew, and the
/// others are written.
#[test]
fn a_failed_sample_is_reported_and_the_rest_are_written() {
    let t = tolerances("dead.toml", "V_dead = { uniform = \"1500 mm^3\" }\n");
    let out_dir = scratch("mc_failed");
    let out = run(&study(&out_dir, &t, &["--samples", "6", "--seed", "3"]));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("samples failed") && err.contains("dead_volume"),
        "{err}"
    );
    let mc = json(&std::fs::read_to_string(out_dir.join("montecarlo.json")).unwrap());
    let results = mc["results"].as_array().unwrap();
    let failed = results.iter().filter(|r| r.get("error").is_some()).count();
    assert!(failed > 0 && failed < 6, "{failed} of 6 failed");
    assert_eq!(mc["failed"], failed);
    assert!(results.iter().all(|r| r["drawn"]["V_dead[1]"].is_number()));
    let table = std::fs::read_to_string(out_dir.join("f_thrust_a3_n.csv")).unwrap();
    assert_eq!(
        table.lines().count(),
        1 + 7 - failed,
        "a row per sample that ran"
    );
}

/// A tolerance on an unknown parameter, one that reaches a negative mass, one of
/// the wrong dimension, and a study without tolerances are refused.
#[test]
fn bad_tolerances_are_refused_with_the_key_and_line() {
    let dir = scratch("mc_refused");
    for (name, text, needles) in [
        (
            "unknown.toml",
            "Mpp = { normal = \"1 g\" }\n",
            &[
                "unknown parameter `Mpp`",
                "unknown.toml:1:1",
                "did you mean `Mp`?",
            ][..],
        ),
        (
            "negative.toml",
            "\nMp = { normal = \"20 g\" }\n",
            &[
                "non-physical value",
                "`Mp`",
                "negative.toml:2:6",
                "6 standard deviations",
            ],
        ),
        (
            "wide.toml",
            "barrel_unbalance = { uniform = \"1 g*mm\" }\n",
            &["reaches -1e-6 kg*m", "must be >= 0 kg*m", "wide.toml:1:20"],
        ),
        (
            "dimension.toml",
            "port_timing = { uniform = \"1 mm\" }\n",
            &["dimension mismatch", "dimension.toml:1:"],
        ),
    ] {
        let t = tolerances(name, text);
        let args = study(&dir, &t, &["--samples", "2"]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, needles);
        assert!(!dir.exists(), "{name}: nothing is written");
    }
    refused(
        &[
            "montecarlo",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "0.08",
            "--rate",
            "5000",
            "--out",
            dir.to_str().unwrap(),
        ],
        &["needs its tolerances", "--tolerances"],
    );
}
