//! Bounded work and physical input (issue 12): a run that would record too much is
//! refused before it starts, one that cannot make progress stops with the time and
//! the state, inputs that are not files are refused, and values that no pump can
//! have are errors that say which value and what to use.

use super::*;

/// `simulate` at the design point, with `extra` flags, into a fresh directory.
fn simulate_with(name: &str, extra: &[&str]) -> Vec<String> {
    let dir = scratch(name);
    let _ = std::fs::remove_dir_all(&dir);
    let mut args = vec![
        "simulate",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.05",
        "--rate",
        "5000",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(extra);
    args.into_iter().map(String::from).collect()
}

#[track_caller]
fn refuses(args: Vec<String>, needles: &[&str]) -> String {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    refused(&args, needles)
}

/// Replaces the flag `flag`'s value in `args`.
fn with(mut args: Vec<String>, flag: &str, value: &str) -> Vec<String> {
    let at = args.iter().position(|a| a == flag).unwrap();
    args[at + 1] = value.to_string();
    args
}

#[test]
fn a_runaway_torque_stops_at_once_with_the_speed_and_the_state() {
    let args = simulate_with(
        "runaway",
        &["--torque-nm", "1e9", "--drive-inertia", "0.01"],
    );
    let err = refuses(
        args,
        &["the free shaft turns at", "raise --rate", "phi' = "],
    );
    assert!(err.contains("past the 3750 rpm"), "{err}");
}

#[test]
fn a_speed_the_rate_cannot_resolve_is_refused_with_the_rate_to_use() {
    let args = with(simulate_with("too_fast", &[]), "--speed-rpm", "1e6");
    refuses(args, &["1000000 rpm", "use --rate 1333334 or more"]);
    // A sweep is held to its fastest point.
    let dir = scratch("too_fast_sweep");
    refused(
        &[
            "sweep",
            "--speed-rpm",
            "1500,20000",
            "--yoke-deg",
            "30",
            "--duration",
            "0.05",
            "--rate",
            "5000",
            "--out",
            dir.to_str().unwrap(),
        ],
        &["20000 rpm", "use --rate"],
    );
}

#[test]
fn a_record_past_the_limits_is_refused_before_the_run() {
    let args = with(simulate_with("huge", &[]), "--rate", "1e9");
    refuses(args, &["samples; a run may hold at most 10000000"]);
    let args = with(
        with(simulate_with("big", &[]), "--rate", "4e5"),
        "--duration",
        "24",
    );
    refuses(args, &["GiB; a run may take at most 4 GiB"]);
    refused(
        &[
            "kinematics",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "1",
            "--rate",
            "1e7",
        ],
        &["10000001 samples; a study may record at most 10000000"],
    );
}

#[test]
fn budgets_stop_a_run_with_the_time_and_the_state() {
    let args = simulate_with("steps", &["--max-steps", "5"]);
    refuses(
        args,
        &["no convergence: 6 steps reached only", "state: p_liq_1 = "],
    );
    let args = with(
        simulate_with("wall", &["--max-wall-time", "0.001"]),
        "--duration",
        "2",
    );
    refuses(args, &["the wall-clock budget of 0.001 s ran out at t = "]);
    for bad in ["0", "-1", "nan", "inf"] {
        let flag = format!("--max-wall-time={bad}");
        let args = simulate_with("wall_bad", &[&flag]);
        refuses(args, &["must be a positive number of seconds"]);
    }
    refuses(
        simulate_with("steps_bad", &["--max-steps", "0"]),
        &["at least one step"],
    );
}

#[test]
fn values_no_pump_can_have_are_refused() {
    refuses(
        simulate_with("inertia", &["--torque-nm", "10", "--drive-inertia=-1"]),
        &["must be a finite, non-negative number of kg·m², not -1"],
    );
    refuses(
        simulate_with("nan_torque", &["--torque-nm", "0/0"]),
        &["--torque-nm is NaN at the start"],
    );
    let swapped = reference_with(
        "theta_max = \"45 deg\"",
        "theta_max = \"-5 deg\"",
        "swapped.toml",
    );
    let err = refused(
        &["params", "--params", swapped.to_str().unwrap()],
        &[
            "the range of the coordinate `theta` is empty",
            "theta_min, theta_max",
        ],
    );
    assert!(!err.contains("--yoke-deg"), "{err}");
}

#[cfg(unix)]
#[test]
fn inputs_that_are_not_files_are_refused() {
    refused(
        &["params", "--params", "/dev/zero"],
        &["/dev/zero: the parameter file is a character device, not a regular file"],
    );
    let scenario = scratch("zero_params.toml");
    std::fs::write(
        &scenario,
        "[drive]\nspeed_rpm = 1500\nyoke_deg = 30\n[sampling]\nduration = 0.05\nrate = 5000\n[pump]\nparams = \"/dev/zero\"\n",
    )
    .unwrap();
    let out = scratch("zero_params_run");
    refused(
        &[
            "simulate",
            "--scenario",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["is a character device, not a regular file"],
    );
    refused(
        &["params", "--params", std::env::temp_dir().to_str().unwrap()],
        &["is a directory, not a regular file"],
    );
}
