//! `bentaxis kinematics`: the documented layouts, exact drive rates, where it writes, and the arguments it refuses.

use super::*;

#[test]
fn kinematics_json_has_the_documented_layout() {
    let v = json(&ok(&[
        "kinematics",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.01",
        "--rate",
        "1000",
    ]));
    let time = v["time"].as_array().unwrap();
    assert_eq!(
        time.len(),
        11,
        "one sample at every k/rate for k = 0 … rate·duration"
    );
    assert_eq!(time[3], 0.003);
    let bodies = v["bodies"].as_object().unwrap();
    let mut expected: Vec<String> = [
        "main_shaft",
        "intermediate_shaft_1",
        "intermediate_shaft_2",
        "cross_1",
        "cross_2",
        "barrel",
        "yoke",
        "actuating_link",
        "ram",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for i in 1..=9 {
        expected.push(format!("piston_{i}"));
        expected.push(format!("conrod_{i}"));
        expected.push(format!("oil_{i}"));
    }
    assert_eq!(bodies.len(), expected.len());
    for name in &expected {
        let b = &bodies[name.as_str()];
        for field in ["omega", "alpha", "v_cg", "a_cg"] {
            let rows = b[field]
                .as_array()
                .unwrap_or_else(|| panic!("{name}.{field}"));
            assert_eq!(rows.len(), 11);
            assert_eq!(rows[0].as_array().unwrap().len(), 3);
        }
    }
    let stroke = v["pistons"]["stroke"].as_array().unwrap();
    assert_eq!(stroke.len(), 11);
    assert_eq!(stroke[0].as_array().unwrap().len(), 9);
    assert!(
        stroke[0][0].as_f64().unwrap().abs() < 1e-15,
        "piston 1 is at TDC at t = 0"
    );
    for key in ["stroke_rate", "stroke_accel"] {
        assert_eq!(v["pistons"][key].as_array().unwrap().len(), 11);
    }
    // 1500 rpm about a3.
    let w = v["bodies"]["main_shaft"]["omega"][5][2].as_f64().unwrap();
    assert!((w - 1500.0 * std::f64::consts::TAU / 60.0).abs() < 1e-12);
}

#[test]
fn drive_expressions_have_exact_rates_and_an_integrated_angle() {
    let v = json(&ok(&[
        "kinematics",
        "--speed-rpm",
        "1500 + 2000*t",
        "--yoke-deg",
        "20 + 10*sin(2*pi*5*t)",
        "--duration",
        "0.5",
        "--rate",
        "100",
    ]));
    let rpm = std::f64::consts::TAU / 60.0;
    let phi = &v["coords"]["phi"];
    let theta = &v["coords"]["theta"];
    // At t = 0.5 s: phi = ∫ (1500 + 2000 t) rpm dt = 1000 rev/min·s.
    assert!((phi[50][0].as_f64().unwrap() - 1000.0 * rpm).abs() < 1e-9);
    assert!((phi[50][1].as_f64().unwrap() - 2500.0 * rpm).abs() < 1e-9);
    assert!((phi[50][2].as_f64().unwrap() - 2000.0 * rpm).abs() < 1e-9);
    // theta' = 10° · 2π·5 · cos(2π·5·t)
    let t: f64 = 0.13;
    let dth =
        10f64.to_radians() * std::f64::consts::TAU * 5.0 * (std::f64::consts::TAU * 5.0 * t).cos();
    assert!((theta[13][1].as_f64().unwrap() - dth).abs() < 1e-9);
    let ddth = -10f64.to_radians()
        * (std::f64::consts::TAU * 5.0).powi(2)
        * (std::f64::consts::TAU * 5.0 * t).sin();
    assert!((theta[13][2].as_f64().unwrap() - ddth).abs() < 1e-6);
    let alpha = v["bodies"]["main_shaft"]["alpha"][13][2].as_f64().unwrap();
    assert!((alpha - 2000.0 * rpm).abs() < 1e-9);
}

#[test]
fn kinematics_csv_and_out_file() {
    let path = scratch("kin.csv");
    let out = ok(&[
        "kinematics",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--duration",
        "0.004",
        "--rate",
        "1000",
        "--format",
        "csv",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(out.is_empty(), "--out writes nothing to stdout");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "time_s",
        "phi_rad",
        "theta_rate_rad_s",
        "piston_1_omega_a1_rad_s",
        "conrod_9_a_cg_a3_m_s2",
        "stroke_1_m",
        "stroke_rate_9_m_s",
        "stroke_accel_3_m_s2",
        "x_ram_m",
    ] {
        assert!(header.contains(&col), "column {col} in {header:?}");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .collect();
    assert!(leftovers.is_empty(), "no partial file is left behind");
}

#[test]
fn bad_arguments_are_refused() {
    let base = [
        "kinematics",
        "--speed-rpm",
        "1500",
        "--yoke-deg",
        "30",
        "--rate",
        "1000",
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let args = with(&["--duration", "-1"]);
    refused(
        &args.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
        &["--duration must be a non-negative"],
    );
    refused(
        &[
            "kinematics",
            "--speed-rpm",
            "1500 + 2000*tt",
            "--yoke-deg",
            "30",
            "--duration",
            "1",
            "--rate",
            "10",
        ],
        &["unknown name `tt`", "did you mean `t`?", "--speed-rpm:1:"],
    );
    refused(
        &[
            "kinematics",
            "--speed-rpm",
            "1500",
            "--yoke-deg",
            "30 +",
            "--duration",
            "1",
            "--rate",
            "10",
        ],
        &["bad expression for --yoke-deg", "expected an expression"],
    );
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
            "0",
        ],
        &["--rate must be a positive"],
    );
}
