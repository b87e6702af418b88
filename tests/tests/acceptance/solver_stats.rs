//! The integrator's figures for fixed cases, against a snapshot, so that a change
//! that makes the hydraulics or the free coordinates cost more steps shows up in
//! review.
//! `BLESS=1 cargo test -p bentaxis-tests --test acceptance solver_stats::` rewrites the snapshot.

use bentaxis::model::drive::Drives;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Method, Options, simulate};
use bentaxis::study::scenario::Settings;
use bentaxis_tests::{reference, root};
use model_dsl::Source;

#[test]
fn solver_statistics_match_the_snapshot() {
    let p = reference();
    let drives = Drives::parse("1500", "30").unwrap();
    let mut got = serde_json::Map::new();
    for method in [Method::Bdf, Method::TrBdf2] {
        let opts = Options {
            method,
            ..Options::default()
        };
        let r = simulate(
            &p,
            &drives,
            0.02,
            10_000.0,
            &opts,
            Externs::for_model(&p),
            &|_| {},
        )
        .unwrap();
        let s = r.stats;
        got.insert(
            method.name().to_string(),
            serde_json::json!({
                "steps": s.steps,
                "rhs_evals": s.rhs_evals,
                "jacobian_evals": s.jacobian_evals,
                "error_test_failures": s.error_test_failures,
            }),
        );
    }
    // The free coordinates' path: the braking event's first 20 ms (a free shaft, the
    // yoke's controller, friction), whose right-hand sides solve the accelerations.
    let dir = root().join("tests/reference");
    let text = std::fs::read_to_string(dir.join("braking_event.toml")).unwrap();
    let mut settings = Settings::parse(&Source::new("braking_event", text), &dir).unwrap();
    settings.duration = Some(0.02);
    let out = std::env::temp_dir().join(format!("bentaxis-solver-stats-{}", std::process::id()));
    bentaxis::study::simulate(&settings.study().unwrap(), &out, &|_| {}).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    let figure = |key: &str| summary[key].clone();
    got.insert(
        "bdf, braking event".to_string(),
        serde_json::json!({
            "steps": figure("steps"),
            "rhs_evals": figure("rhs_evals"),
            "jacobian_evals": figure("jacobian_evals"),
            "acceleration_iterates": figure("acceleration_iterates"),
            "error_test_failures": figure("error_test_failures"),
        }),
    );
    let got = serde_json::Value::Object(got);
    let path = root().join("tests/snapshots/solver_stats.json");
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
        return;
    }
    let want: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    // Figures may move by round-off between platforms' maths libraries; a change of
    // more than 2 % is a change of the model or the integrator, to be reviewed.
    for (method, figures) in want.as_object().unwrap() {
        for (key, w) in figures.as_object().unwrap() {
            let (w, g) = (w.as_f64().unwrap(), got[method][key].as_f64().unwrap());
            assert!(
                (g - w).abs() <= 0.02 * w.max(10.0),
                "{method} {key}: {g} against the snapshot's {w}; if intended, rerun with BLESS=1"
            );
        }
    }
}
