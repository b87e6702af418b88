//! `bentaxis simulate` and `report`: the files of a run, the options, the page, the output formats, the free coordinates.

use super::*;

#[test]
fn simulate_writes_the_time_series_and_the_summary() {
    let dir = scratch("sim");
    let out = ok(&[
        "simulate",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.01",
        "--rate",
        "10000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.is_empty(), "simulate writes files, not standard output");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut expected = vec!["time_s", "phi_rad", "theta_rad", "omega_shaft_rad_s"];
    let pressures: Vec<String> = (1..=9).map(|i| format!("p_cyl_{i}_pa")).collect();
    let flows: Vec<String> = (1..=9).map(|i| format!("q_cyl_{i}_m3s")).collect();
    expected.extend(pressures.iter().map(String::as_str));
    expected.extend(flows.iter().map(String::as_str));
    expected.extend([
        "q_discharge_m3s",
        "q_suction_m3s",
        "p_hpa_pa",
        "v_gas_hpa_m3",
        "p_lpa_pa",
        "v_gas_lpa_m3",
        // The forces of the moving parts on the case, the input torque and the ram
        // pressure (issue 4's columns).
        "f_ball_a1_n",
        "f_ball_a2_n",
        "f_thrust_a1_n",
        "f_thrust_a2_n",
        "f_thrust_a3_n",
        "f_yoke_suction_a1_n",
        "f_yoke_suction_a2_n",
        "f_yoke_suction_a3_n",
        "f_yoke_discharge_a2_n",
        "f_yoke_discharge_a3_n",
        "f_ram_a2_n",
        "f_ram_a3_n",
        "t_input_nm",
        "p_ram_pa",
    ]);
    for col in &expected {
        assert!(header.contains(col), "column {col} in {header:?}");
    }
    assert_eq!(
        &header[..4],
        &expected[..4],
        "time and the coordinates come first"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 101, "one row at every k/rate");
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    let summary = json(&std::fs::read_to_string(dir.join("summary.json")).unwrap());
    for key in [
        "mean_flow_lpm",
        "flow_ripple_pct",
        "min_cylinder_pressure_pa",
        "max_cylinder_pressure_pa",
        "cavitation",
        "oil_mass_balance_kg",
        "oil_mass_balance_relative",
        "steps",
        "rhs_evals",
        "jacobian_evals",
        "wall_time_s",
    ] {
        assert!(summary.get(key).is_some(), "summary has `{key}`");
    }
    let cavitation = &summary["cavitation"];
    assert_eq!(cavitation["free_air"], false, "{cavitation}");
    assert_eq!(cavitation["vapour"], false, "{cavitation}");
    assert_eq!(cavitation["cylinders"].as_array().unwrap().len(), 9);
    assert!(summary["steps"].as_u64().unwrap() > 0);
    let harmonics = std::fs::read_to_string(dir.join("harmonics.csv")).unwrap();
    assert_eq!(
        harmonics.lines().next(),
        Some("channel,order,frequency_hz,amplitude,phase_rad")
    );
    let spectra = std::fs::read_to_string(dir.join("spectra.csv")).unwrap();
    assert!(spectra.starts_with("frequency_hz,"));
    // Every case channel's orders, once per source.
    let split = std::fs::read_to_string(dir.join("contributions.csv")).unwrap();
    let mut rows = split.lines();
    assert_eq!(
        rows.next(),
        Some("channel,order,frequency_hz,source,amplitude,phase_rad,fraction")
    );
    let n_orders = harmonics
        .lines()
        .filter(|l| l.starts_with("t_input_nm,"))
        .count();
    assert_eq!(rows.count(), 14 * n_orders * generated::N_SOURCES);
    assert_eq!(
        summary["contributions"]["sources"].as_array().map(Vec::len),
        Some(generated::N_SOURCES)
    );
    let t = &summary["reactions"]["t_input_nm"];
    assert!(t["mean"].as_f64().unwrap() > 0.0 && t["rms"].as_f64().unwrap() > 0.0);
    assert!(summary["global_balance_residual"].as_f64().unwrap() < 1e-9);
    for key in [
        "shaft_w",
        "delivered_w",
        "throttling_w",
        "compression_w",
        "residual_pct",
    ] {
        assert!(
            summary["power_balance"][key].is_number(),
            "power_balance has `{key}`"
        );
    }
}

#[test]
fn simulate_can_leave_friction_out() {
    let dir = scratch("sim-nofriction");
    ok(&[
        "simulate",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.005",
        "--rate",
        "10000",
        "--friction",
        "off",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let summary = json(&std::fs::read_to_string(dir.join("summary.json")).unwrap());
    assert_eq!(summary["friction"], false);
    assert_eq!(summary["power_balance"]["friction_w"].as_f64(), Some(0.0));
    assert_eq!(summary["friction_iterations"]["max"].as_u64(), Some(1));
}

#[test]
fn simulate_refuses_bad_input() {
    let dir = scratch("bad-sim");
    let d = dir.to_str().unwrap();
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "-1",
            "--rate",
            "1000",
            "--out",
            d,
        ],
        &["--duration must be a non-negative"],
    );
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500*",
            "--yoke-deg",
            "30",
            "--duration",
            "1",
            "--rate",
            "1000",
            "--out",
            d,
        ],
        &["bad expression for --speed-rpm"],
    );
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "1",
            "--rate",
            "1000",
            "--rtol",
            "0",
            "--out",
            d,
        ],
        &["relative tolerance"],
    );
    assert!(
        !dir.join("summary.json").exists(),
        "a refused run writes nothing"
    );
}

#[test]
fn report_assembles_a_run_into_one_page() {
    let dir = scratch("report");
    ok(&[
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
    ]);
    let plots: Vec<_> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(plots.iter().any(|p| p == "orders_f_thrust_a3_n.png"));
    assert!(plots.iter().all(|p| !p.contains("partial")), "{plots:?}");
    // A FIFO where the page goes is refused, not written into to wait for a reader
    // (should it be, a reader comes after a while, then a writer for the page's
    // checksum, and the report succeeds).
    #[cfg(unix)]
    {
        let page = dir.join("report.html");
        let made = Command::new("mkfifo").arg(&page).status();
        if !made.as_ref().is_ok_and(|s| s.success()) {
            eprintln!("no mkfifo here ({made:?}): the FIFO's refusal is not tested");
        } else {
            let reader = page.clone();
            std::thread::spawn(move || {
                std::thread::sleep(std::time::Duration::from_secs(30));
                let _ = std::fs::read(&reader);
                let _ = std::fs::write(&reader, "");
            });
            refused(
                &["report", dir.to_str().unwrap()],
                &["report.html: the run file is a FIFO, not a file bentaxis writes into the run"],
            );
            std::fs::remove_file(&page).unwrap();
        }
    }
    ok(&["report", dir.to_str().unwrap()]);
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for needle in [
        "<h2>Summary</h2>",
        "<h2>Harmonics of the case forces</h2>",
        "<h2>Source contributions</h2>",
        "f_thrust_a3_n",
    ] {
        assert!(page.contains(needle), "the page has {needle}");
    }
    // Every SVG plot is inline, so the page stands alone.
    let svgs = plots.iter().filter(|p| p.ends_with(".svg")).count();
    assert_eq!(page.matches("<svg").count(), svgs);
    refused(
        &["report", dir.join("missing").to_str().unwrap()],
        &["not a complete bentaxis run"],
    );
    // A file changed since the run is refused by its checksum.
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let bad = summary.replacen(
        "\"mean_flow_lpm\": ",
        "\"mean_flow_lpm\": \"abc\", \"was\": ",
        1,
    );
    assert_ne!(summary, bad);
    std::fs::write(dir.join("summary.json"), bad).unwrap();
    refused(
        &["report", dir.to_str().unwrap()],
        &[
            "not a complete bentaxis run",
            "summary.json` changed since the run",
        ],
    );
    // Listed in the manifest as it now is, the summary is read, and refused at the
    // key that is wrong, not shown with a blank.
    let bytes = std::fs::read(dir.join("summary.json")).unwrap();
    let sha: String = {
        use sha2::Digest;
        sha2::Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    };
    let mut manifest = json(&std::fs::read_to_string(dir.join("manifest.json")).unwrap());
    for f in manifest["files"].as_array_mut().unwrap() {
        if f["path"] == "summary.json" {
            f["bytes"] = bytes.len().into();
            f["sha256"] = sha.clone().into();
        }
    }
    std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
    refused(
        &["report", dir.to_str().unwrap()],
        &["not the summary.json bentaxis writes", "mean_flow_lpm"],
    );
    // A FIFO in a file's place is refused, not opened to wait for a writer. Should
    // a check open it, a writer comes after a while and the refusal names the
    // checksum instead.
    #[cfg(unix)]
    {
        let summary = dir.join("summary.json");
        std::fs::remove_file(&summary).unwrap();
        let made = Command::new("mkfifo").arg(&summary).status();
        if !made.as_ref().is_ok_and(|s| s.success()) {
            eprintln!("no mkfifo here ({made:?}): the FIFO's refusal is not tested");
        } else {
            std::thread::spawn(move || {
                std::thread::sleep(std::time::Duration::from_secs(30));
                let _ = std::fs::write(summary, "{}");
            });
            refused(
                &["report", dir.to_str().unwrap()],
                &["summary.json` is a FIFO, not the file the run wrote"],
            );
        }
    }
}

/// Parquet holds exactly the numbers CSV holds, column for column.
#[cfg(feature = "parquet")]
#[test]
fn parquet_tables_hold_what_the_csv_tables_hold() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let file = scratch("parquet_scenario.toml");
    std::fs::write(&file, SCENARIO.replace("60 ms", "90 ms")).unwrap();
    let f = file.to_str().unwrap();
    let (csv_dir, pq_dir) = (scratch("pq_csv"), scratch("pq_parquet"));
    ok(&[
        "simulate",
        "--scenario",
        f,
        "--contributions",
        "on",
        "--out",
        csv_dir.to_str().unwrap(),
    ]);
    ok(&[
        "simulate",
        "--scenario",
        f,
        "--contributions",
        "on",
        "--format",
        "parquet",
        "--out",
        pq_dir.to_str().unwrap(),
    ]);
    for stem in ["timeseries", "harmonics", "spectra", "contributions"] {
        let csv = std::fs::read_to_string(csv_dir.join(format!("{stem}.csv"))).unwrap();
        assert!(!pq_dir.join(format!("{stem}.csv")).exists());
        let reader = SerializedFileReader::new(
            std::fs::File::open(pq_dir.join(format!("{stem}.parquet"))).unwrap(),
        )
        .unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let rows: Vec<_> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        let csv_rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), csv_rows.len(), "{stem}: rows");
        assert!(!rows.is_empty(), "{stem} has rows");
        for (row, line) in rows.iter().zip(csv_rows) {
            let cells: Vec<&str> = line.split(',').collect();
            let fields: Vec<_> = row.get_column_iter().collect();
            assert_eq!(fields.len(), header.len(), "{stem}: columns");
            for ((name, field), (cell, head)) in fields.iter().zip(cells.iter().zip(&header)) {
                assert_eq!(name.as_str(), *head, "{stem}: column names");
                match field {
                    Field::Double(v) => {
                        assert_eq!(*v, cell.parse::<f64>().unwrap(), "{stem}.{head}")
                    }
                    Field::Long(v) => assert_eq!(v.to_string(), *cell, "{stem}.{head}"),
                    Field::Str(v) => assert_eq!(v, cell, "{stem}.{head}"),
                    other => panic!("{stem}.{head}: unexpected {other:?}"),
                }
            }
        }
    }
}

/// Without the feature, Parquet is refused before anything runs or is written.
#[cfg(not(feature = "parquet"))]
#[test]
fn parquet_is_refused_by_a_build_without_it() {
    let out = scratch("no_parquet");
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "0.01",
            "--rate",
            "1000",
            "--format",
            "parquet",
            "--out",
            out.to_str().unwrap(),
        ],
        &["--features parquet"],
    );
    assert!(!out.exists());
}

/// The shipped braking event, cut short: the shaft and the yoke move freely, the
/// summary weighs the kinetic energy lost against what the accumulators stored, and
/// the short-time spectra of the case forces are written.
#[test]
fn the_braking_event_runs_free_and_weighs_its_energy() {
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/braking_event.toml");
    let out = scratch("braking");
    ok(&[
        "simulate",
        "--scenario",
        scenario,
        "--duration",
        "0.06",
        "--rate",
        "5000",
        "--rtol",
        "1e-8",
        "--friction",
        "off",
        "--plots",
        "off",
        "--report",
        "on",
        "--out",
        out.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        page.contains("<h3>Energy of the transient</h3>"),
        "the report weighs the energy"
    );
    assert!(
        page.contains("<h3>Free air and vapour</h3>")
            && page.matches("<tr><th>9</th>").count() == 1,
        "the report has a row per cylinder of free air and vapour"
    );
    let summary = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let e = &summary["energy"];
    let number = |key: &str| {
        e[key]
            .as_f64()
            .unwrap_or_else(|| panic!("energy.{key} in {e}"))
    };
    // 40.5 kg·m² at 1474 rpm: 482.6 kJ, slowing under the road load and the pump.
    assert!(
        (number("kinetic_start_j")
            - 0.5 * (40.5 + 0.0089) * (1474.0_f64 * std::f64::consts::TAU / 60.0).powi(2))
        .abs()
            < 0.01 * number("kinetic_start_j")
    );
    assert!(number("kinetic_lost_j") > 0.0, "the vehicle slows: {e}");
    // The road load alone takes 44 N·m × 154 rad/s × 0.06 s = 410 J; the pump the rest.
    let road = 44.0 * 154.3 * 0.06;
    assert!(number("kinetic_lost_j") > road, "{e}");
    let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"omega_shaft_rad_s") && header.contains(&"theta_rad"));
    // The energy closes: what the vehicle lost is what the drive line's road load
    // took (44 N·m over the shaft's turn, which `drive_j` must be), the accumulators
    // stored, the losses took and the ram's controller took; what is left is the oil
    // held compressed in the cylinders and the time integrals' error.
    let phi = header.iter().position(|h| *h == "phi_rad").unwrap();
    let rows: Vec<Vec<f64>> = series
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let turned = rows[rows.len() - 1][phi] - rows[0][phi];
    assert!(
        (number("drive_j") - 44.0 * turned).abs() < 1e-3 * 44.0 * turned,
        "the road load takes 44 N·m over {turned} rad: {e}"
    );
    let accounted =
        number("drive_j") + number("stored_j") + number("losses_j") + number("control_j");
    let lost = number("kinetic_lost_j");
    assert!(
        (number("residual_j") - (lost - accounted)).abs() < 1e-9 * lost,
        "{e}"
    );
    // 1.96e-3 here (the bar is 1 %): 1.05 J of 535 that the fluid's mass
    // accounting leaves and that does not fall with the tolerance (the same at rtol
    // 1e-7 and 1e-8). At rtol 1e-8 the integrator's own share of it, which moves it by
    // 5e-5 between builds that round differently, is gone.
    assert!(
        number("residual_relative").abs() < 2e-3,
        "lost {lost} J, accounted {accounted} J: {e}"
    );
    let spectrogram = std::fs::read_to_string(out.join("spectrogram.csv")).unwrap();
    assert!(spectrogram.starts_with("channel,time_s,frequency_hz,amplitude\n"));
    assert!(
        spectrogram.lines().count() > 14,
        "a segment per case channel"
    );
    let written = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(
        written.contains("[control]") && written.contains("torque_nm"),
        "{written}"
    );
}

/// A controller that pushes the yoke away from its command is stopped when the
/// yoke leaves its range, with the time and the state, and nothing is left half
/// written.
#[test]
fn a_diverging_controller_is_reported_with_the_time_and_the_state() {
    let file = scratch("diverging.toml");
    std::fs::write(&file, "[drive]\nspeed_rpm = 1500\nyoke_deg = 20\n[control]\nkp = -2e8\nki = 0\nkd = 0\n[sampling]\nduration = 0.2\nrate = 2000\n[solver]\nfriction = false\n[outputs]\nplots = false\ncontributions = false\n").unwrap();
    let out = scratch("diverging_out");
    refused(
        &[
            "simulate",
            "--scenario",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["`theta` left its range", "at t = ", "state: "],
    );
    assert!(
        !out.join("timeseries.csv").exists(),
        "no time series of a failed run"
    );
    refused(
        &["kinematics", "--scenario", file.to_str().unwrap()],
        &["kinematics samples prescribed motion"],
    );
    let bad_law = scratch("bad_torque_law");
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "20",
            "--torque-nm",
            "5*rpm",
            "--duration",
            "0.01",
            "--rate",
            "1000",
            "--out",
            bad_law.to_str().unwrap(),
        ],
        &["unknown name `rpm`", "`w` (the shaft speed, rad/s)"],
    );
    assert!(!bad_law.exists(), "a refused study writes nothing");
    let no_torque = scratch("inertia_without_torque");
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "20",
            "--drive-inertia",
            "2",
            "--duration",
            "0.01",
            "--rate",
            "1000",
            "--out",
            no_torque.to_str().unwrap(),
        ],
        &["needs its torque", "--torque-nm"],
    );
    assert!(!no_torque.exists(), "a refused study writes nothing");
    let speed_only = scratch("torque_and_periodic");
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "20",
            "--torque-nm",
            "0",
            "--duration",
            "0.01",
            "--rate",
            "1000",
            "--start",
            "periodic",
            "--out",
            speed_only.to_str().unwrap(),
        ],
        &["periodic start", "--start seed"],
    );
}

#[test]
fn held_sides_keep_their_pressures_weigh_their_work_and_are_checked() {
    // A coasting shaft (40 kg·m²) at 30° against held sides: the discharge side at
    // 25 MPa takes the energy as −P ΔV of the oil it receives, and the energy closes.
    let out = scratch("held");
    ok(&[
        "simulate",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--torque-nm",
        "0",
        "--drive-inertia",
        "40",
        "--duration",
        "0.04",
        "--rate",
        "5000",
        "--friction",
        "off",
        "--plots",
        "off",
        "--discharge-pa",
        "25e6",
        "--suction-pa",
        "1.5e6",
        "--out",
        out.to_str().unwrap(),
    ]);
    let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = series
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for row in &rows {
        assert_eq!(row[col("p_hpa_pa")], 25e6);
        assert_eq!(row[col("p_lpa_pa")], 1.5e6);
    }
    let summary = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let e = &summary["energy"];
    let number = |key: &str| e[key].as_f64().unwrap();
    let (v0, v1) = (
        rows[0][col("v_gas_hpa_m3")],
        rows[rows.len() - 1][col("v_gas_hpa_m3")],
    );
    assert!(v1 < v0, "the discharge side receives oil");
    assert!((number("hpa_stored_j") - 25e6 * (v0 - v1)).abs() < 1e-9 * number("hpa_stored_j"));
    // 2.7e-3: the same 5 J as with the accumulators, of the oil the start leaves
    // compressed in the cylinders, against 2.2 kJ lost over one revolution.
    assert!(number("residual_relative").abs() < 5e-3, "{e}");
    let again = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(
        again.contains("[boundary]\ndischarge_pa = 25000000.0\nsuction_pa = 1500000.0"),
        "{again}"
    );
    let dir = scratch("held_refused");
    let out_dir = dir.to_str().unwrap();
    for (extra, needles) in [
        (
            &["--discharge-pa=-5"][..],
            &["--discharge-pa", "absolute", "-5"][..],
        ),
        (
            &["--suction-pa", "1000"],
            &["vapour_below_suction", "`p_vap` or `p_suction`"],
        ),
        (
            &["--discharge-pa", "1e6", "--suction-pa", "2e6"],
            &["suction_below_discharge"],
        ),
    ] {
        let mut a = vec![
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "0.01",
            "--rate",
            "1000",
            "--out",
            out_dir,
        ];
        a.extend_from_slice(extra);
        refused(&a, needles);
        assert!(!dir.join("summary.json").exists());
    }
}

#[test]
fn leakage_is_chosen_by_flag_and_kept_in_the_scenario() {
    let run = |leakage: &str| {
        let out = scratch(&format!("leakage_{leakage}"));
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
            "--plots",
            "off",
            "--contributions",
            "off",
            "--leakage",
            leakage,
            "--out",
            out.to_str().unwrap(),
        ]);
        let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
        let c = header.iter().position(|h| *h == "q_leak_m3s").unwrap();
        let rows: Vec<f64> = series
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
            .collect();
        let scenario = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
        (rows.iter().sum::<f64>() / rows.len() as f64, scenario)
    };
    let (map, _) = run("map");
    let (gaps, scenario) = run("gaps");
    assert!(scenario.contains("leakage = \"gaps\""), "{scenario}");
    // The lands' laminar flow under the 20 µm running gap is about 1 L/min at 20 MPa;
    // at half its rated speed the seed's map leaks almost nothing.
    assert!(
        gaps > 1e-5 && gaps > 10.0 * map,
        "gaps {gaps} m^3/s, map {map} m^3/s"
    );
    refused(
        &[
            "simulate",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30",
            "--duration",
            "0.01",
            "--rate",
            "1000",
            "--leakage",
            "gap",
            "--out",
            "x",
        ],
        &["--leakage", "gaps"],
    );
    // A clearance the thin annulus's law cannot hold is refused with its key.
    let scenario = scratch("wide_bore.toml");
    std::fs::write(
        &scenario,
        "[drive]\nspeed_rpm = 1500\nyoke_deg = 30\n[sampling]\nduration = 0.01\nrate = 1000\n[pump.overrides]\nh_bore = \"2 mm\"\n",
    )
    .unwrap();
    let out = scratch("wide_bore");
    refused(
        &[
            "simulate",
            "--scenario",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["thin_annulus", "`h_bore` or `rp`"],
    );
    assert!(!out.exists(), "nothing is written");
}
