//! The runtime at its default tolerance against the reference runs
//! (`tests/reference/`, recorded by `cargo xtask reference` at rtol 1e-10 before the
//! numerics were made faster): every recorded column at every recorded sample, so
//! that a faster evaluation, a table or a change of the step control shows up as
//! the error it makes. Each column's error is measured against its own peak.

use bentaxis::study::scenario::Settings;
use bentaxis_tests::root;
use model_dsl::Source;
use xtask::reference::{CASES, decimate, folder};

/// The largest error of a column at the default rtol of 1e-6, relative to the
/// column's peak, by what it holds. The bounds are about four times what the code
/// that recorded the references made at that tolerance (pressures 2.8e-5, case
/// forces 1.4e-4, the input torque 6.6e-6, the cylinders' flows 2.0e-2): the
/// integrator's global error over hundreds of port transitions. A flow is the
/// orifice law's square root of a pressure difference that passes through zero at
/// every transition, so a pressure a little off at that instant moves the flow's
/// spike by much more.
fn tolerance(column: &str) -> f64 {
    match column.split('_').next() {
        Some("q") => 5e-2,
        Some("f") => 5e-4,
        _ => 1e-4,
    }
}

/// Runs `case` and holds its time series to the reference; returns its summary.
fn check(case: &str) -> serde_json::Value {
    let dir = folder(&root());
    let scenario = dir.join(format!("{case}.toml"));
    let text = std::fs::read_to_string(&scenario).unwrap();
    let study = Settings::parse(&Source::new(case, text), &dir)
        .and_then(Settings::study)
        .unwrap();
    let out =
        std::env::temp_dir().join(format!("bentaxis-reference-{case}-{}", std::process::id()));
    bentaxis::study::simulate(&study, &out, &|_| {}).unwrap();
    let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    let (names, got) = table(&decimate(&series).unwrap());
    let (header, want) = table(&std::fs::read_to_string(dir.join(format!("{case}.csv"))).unwrap());
    // Every recorded column is in the run; a column the model gained since the record
    // was made (the load orifice's flow) has nothing to be held to.
    let at: Vec<usize> = header
        .iter()
        .map(|h| {
            names
                .iter()
                .position(|n| n == h)
                .unwrap_or_else(|| panic!("{case}: the run has no column {h}"))
        })
        .collect();
    assert_eq!(got.len(), want.len(), "{case}: samples");
    let mut report = Vec::new();
    for (c, name) in header.iter().enumerate().skip(1) {
        let peak = want.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        let error = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (g[at[c]] - w[c]).abs())
            .fold(0.0, f64::max);
        let relative = error / peak.max(f64::MIN_POSITIVE);
        report.push((relative / tolerance(name), relative, name.clone()));
    }
    report.sort_by(|a, b| b.0.total_cmp(&a.0));
    eprintln!(
        "{case}: closest to their bounds {:?}",
        &report[..report.len().min(3)]
    );
    let (used, worst, name) = &report[0];
    assert!(
        *used <= 1.0,
        "{case}: {name} is {worst:.3e} of its peak from the reference, past its bound of {:.0e}",
        tolerance(name)
    );
    serde_json::from_str(&summary).unwrap()
}

/// A CSV's header and rows.
fn table(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn design_point_for_one_second() {
    check(CASES[0]);
}

#[test]
fn yoke_at_zero() {
    check(CASES[1]);
}

#[test]
fn yoke_at_forty_degrees() {
    check(CASES[2]);
}

#[test]
fn shaft_at_3000_rpm() {
    check(CASES[3]);
}

/// The event's energy closes: the kinetic energy the vehicle lost is what the
/// accumulators stored, the losses took and the drives took (the bar is 1 %;
/// this 0.4 s of the event, friction on, closes to 3.9e-4).
#[test]
fn braking_event() {
    let summary = check(CASES[4]);
    let e = &summary["energy"];
    let residual = e["residual_relative"]
        .as_f64()
        .expect("a free run weighs its energy");
    assert!(residual.abs() < 1e-3, "the energy does not close: {e}");
    assert!(e["kinetic_lost_j"].as_f64().unwrap() > 1e4, "{e}");
}
