//! Scenario files: a file states a run, flags override it, the written scenario repeats it, and a bad one is refused.

use super::*;

#[test]
fn a_scenario_file_states_a_run_flags_override_it_and_the_run_repeats() {
    let file = scratch("scenario.toml");
    std::fs::write(&file, SCENARIO).unwrap();
    let (a, b, c) = (scratch("sc_a"), scratch("sc_b"), scratch("sc_c"));
    let f = file.to_str().unwrap();
    ok(&[
        "simulate",
        "--scenario",
        f,
        "--duration",
        "0.04",
        "--out",
        a.to_str().unwrap(),
    ]);
    let series = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    assert_eq!(
        series.lines().count(),
        1 + 201,
        "--duration 0.04 at 5 kHz overrides 60 ms"
    );
    let written = std::fs::read_to_string(a.join("scenario.toml")).unwrap();
    assert!(written.contains("duration = 0.04"), "{written}");
    assert!(
        !a.join("contributions.csv").exists(),
        "outputs.contributions = false"
    );
    assert_eq!(
        json(&std::fs::read_to_string(a.join("summary.json")).unwrap())["description"],
        "cli test"
    );
    // The study as written repeats the run exactly, and so do the flags alone.
    let again = a.join("scenario.toml");
    ok(&[
        "simulate",
        "--scenario",
        again.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    ok(&[
        "simulate",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.04",
        "--rate",
        "5000",
        "--friction",
        "off",
        "--contributions",
        "off",
        "--plots",
        "off",
        "--out",
        c.to_str().unwrap(),
    ]);
    for dir in [&b, &c] {
        assert_eq!(
            std::fs::read_to_string(dir.join("timeseries.csv")).unwrap(),
            series,
            "{} differs from the scenario's run",
            dir.display()
        );
    }
}

#[test]
fn a_sweep_scenario_runs_as_a_sweep_and_is_refused_as_one_point() {
    let file = scratch("sweep.toml");
    std::fs::write(
        &file,
        "[drive]\nspeed_rpm = [1500]\nyoke_deg = [20, 30]\n[sampling]\nduration = 0.05\nrate = 5000\n\
         [analysis]\nskip_revolutions = 0\n[outputs]\nplots = false\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let out = scratch("sweep_out");
    ok(&["sweep", "--scenario", f, "--out", out.to_str().unwrap()]);
    let listing = json(&std::fs::read_to_string(out.join("sweep.json")).unwrap());
    assert_eq!(listing["points"].as_array().unwrap().len(), 2);
    assert!(
        std::fs::read_to_string(out.join("scenario.toml"))
            .unwrap()
            .contains("yoke_deg = [20.0, 30.0]")
    );
    ok(&["report", out.to_str().unwrap()]);
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.contains("<h2>Operating points</h2>"), "a sweep's page");
    assert_eq!(page.matches("<tr><td>1500").count(), 2, "a row per point");
    let one = scratch("sweep_as_point");
    refused(
        &["simulate", "--scenario", f, "--out", one.to_str().unwrap()],
        &[&format!("`drive.speed_rpm` at {f}:2"), "bentaxis sweep"],
    );
    // A flag given for the one point replaces the list.
    refused(
        &[
            "simulate",
            "--scenario",
            f,
            "--speed-rpm",
            "1500",
            "--out",
            one.to_str().unwrap(),
        ],
        &[&format!("`drive.yoke_deg` at {f}:3")],
    );
}

#[test]
fn a_bad_scenario_is_refused_with_every_key_and_line_and_nothing_is_written() {
    let file = scratch("bad_scenario.toml");
    std::fs::write(
        &file,
        SCENARIO
            .replace("duration", "durration")
            .replace("\"30\"", "\"30*tt\""),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let out = scratch("bad_scenario_out");
    let err = refused(
        &["simulate", "--scenario", f, "--out", out.to_str().unwrap()],
        &[
            &format!("{f}:4:16"),
            "unknown name `tt`",
            &format!("{f}:6:1"),
            "did you mean `duration`?",
        ],
    );
    assert!(err.starts_with("error[E0002]"), "{err}");
    assert!(!out.exists(), "a refused scenario writes nothing");
    refused(
        &[
            "simulate",
            "--scenario",
            "no/such/file.toml",
            "--out",
            out.to_str().unwrap(),
        ],
        &["no/such/file.toml"],
    );
}
