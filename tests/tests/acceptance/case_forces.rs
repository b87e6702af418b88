//! The forces on the case over simulated revolutions (issue 4): where the drive's
//! power goes, the spectrum at 1500 rpm and 30°, and the trends against yoke angle.

use bentaxis::analysis::summary::{summarize, whole_revolutions};
use bentaxis::model::drive::Drives;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, Run, simulate};
use bentaxis_tests::case_channel_names;
use bentaxis_tests::reference;

fn run(yoke_deg: f64, duration: f64) -> Run {
    let p = reference();
    let drives = Drives::parse("1500", &format!("{yoke_deg}")).unwrap();
    let opts = Options::default();
    simulate(
        &p,
        &drives,
        duration,
        10_000.0,
        &opts,
        Externs::for_model(&p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The samples less their straight-line trend: the accumulators' pressures drift
/// over a run, and a drift leaks into every order of a spectrum.
fn detrend(x: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let mt = (n - 1.0) / 2.0;
    let mx = x.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (j, v) in x.iter().enumerate() {
        sxy += (j as f64 - mt) * (v - mx);
        sxx += (j as f64 - mt).powi(2);
    }
    let slope = sxy / sxx;
    x.iter()
        .enumerate()
        .map(|(j, v)| v - slope * (j as f64 - mt))
        .collect()
}

/// The amplitude of shaft order `k` over `turns` whole revolutions of samples.
fn order(samples: &[f64], turns: usize, k: usize) -> f64 {
    let n = samples.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (j, v) in samples.iter().enumerate() {
        let a = std::f64::consts::TAU * (k * turns * j) as f64 / n;
        re += v * a.cos();
        im -= v * a.sin();
    }
    let scale = if k == 0 { 1.0 } else { 2.0 };
    scale * (re * re + im * im).sqrt() / n
}

/// Without friction, the drive's mean power over whole revolutions is what the
/// hydraulics deliver, throttle, compress and leak, within 0.1 %: the reaction
/// solve's torque against the hydraulics' p·dV.
#[test]
fn the_drives_power_goes_into_the_oil() {
    let r = run(30.0, 0.2);
    let s = summarize(
        &r,
        &reference(),
        &Options::default(),
        (0.2, 10_000.0),
        &Default::default(),
        None,
    )
    .unwrap()
    .to_json();
    let pb = &s["power_balance"];
    let residual = pb["residual_pct"].as_f64().unwrap();
    assert!(residual.abs() < 0.1, "{pb}");
    assert!(pb["revolutions"].as_u64().unwrap() >= 4, "{pb}");
    // The parts: most of it is delivered, some is throttled and compressed.
    let shaft = pb["shaft_w"].as_f64().unwrap();
    let delivered = pb["delivered_w"].as_f64().unwrap();
    assert!(delivered > 0.9 * shaft && delivered < shaft, "{pb}");
    assert!(pb["throttling_w"].as_f64().unwrap() > 0.0);
    assert!(pb["compression_w"].as_f64().unwrap() > 0.0);
    assert!(s["global_balance_residual"].as_f64().unwrap() < 1e-9);
}

/// The spectrum of every case channel at 1500 rpm and 30°, as a table of shaft
/// orders (run with `--nocapture` to read it). The reference pump is symmetric: the
/// lines are the piston orders 9 and 18 (225 and 450 Hz) and the CV joint's order 2
/// (50 Hz); the seed's 25 Hz line and its sidebands at 200, 250 and 350 Hz need an
/// asymmetry the reference pump does not have.
#[test]
fn the_case_forces_have_lines_at_the_piston_orders() {
    let r = run(30.0, 0.24);
    let (window, turns) = whole_revolutions(&r);
    // Drop the window's last sample: it repeats the first phase.
    let window = window.start..window.end - 1;
    let orders = [0, 1, 2, 8, 9, 10, 14, 18, 27];
    println!(
        "channel                    {}",
        orders
            .iter()
            .map(|k| format!("{:>9}", format!("{} Hz", 25 * k)))
            .collect::<String>()
    );
    for name in case_channel_names() {
        let col = r
            .columns
            .iter()
            .position(|c| c.name.starts_with(name))
            .unwrap();
        let x: Vec<f64> = detrend(&window.clone().map(|k| r.values[k][col]).collect::<Vec<_>>());
        let a: Vec<f64> = orders.iter().map(|&k| order(&x, turns, k)).collect();
        println!(
            "{:<26} {}",
            r.columns[col].name,
            a.iter().map(|v| format!("{v:>9.3e}")).collect::<String>()
        );
        let at = |k: usize| a[orders.iter().position(|&o| o == k).unwrap()];
        // Every channel that moves at all moves at the piston order.
        let ripple = at(9).max(at(18)).max(at(2));
        assert!(ripple > 1e-3 * at(0), "{name}: {a:?}");
        // The piston orders stand far above their neighbours 8 and 10.
        assert!(
            at(9) > 20.0 * at(8).max(at(10)),
            "{name}: order 9 {:e} against 8 and 10 {:e}, {:e}",
            at(9),
            at(8),
            at(10)
        );
    }
    // Where the seed's Figures show them strongest: the thrust bearing's axial force
    // and the yoke pins at 225 and 450 Hz.
    let col = r.column("f_thrust_a3_n").unwrap();
    let x = detrend(&window.clone().map(|k| r.values[k][col]).collect::<Vec<_>>());
    let (mean, l9, l18, l1) = (
        order(&x, turns, 0),
        order(&x, turns, 9),
        order(&x, turns, 18),
        order(&x, turns, 1),
    );
    assert!(l9 > 0.05 * mean && l18 > 0.01 * mean, "{mean} {l9} {l18}");
    assert!(
        l9 > 20.0 * l1,
        "no shaft-order line in a symmetric pump: {l1} against {l9}"
    );
    // The harmonic tables `simulate` writes: the same lines as the DFT here, over the
    // same revolutions, without the detrending.
    let analysis = bentaxis::analysis::summary::Analysis {
        skip: 0,
        ..Default::default()
    };
    let (rev, table) = bentaxis::analysis::summary::column_harmonics(&r, &analysis).unwrap();
    assert_eq!((rev.start, rev.len), (window.start, window.len()));
    let raw: Vec<f64> = window.clone().map(|k| r.values[k][col]).collect();
    for k in [0, 1, 2, 9, 18] {
        let want = order(&raw, turns, k);
        // The table's mean keeps its sign.
        let got = table[col][k].amplitude.abs();
        assert!(
            (got - want).abs() <= 1e-9 * want.max(1.0),
            "order {k}: {got} against {want}"
        );
        assert!((table[col][k].hz - 25.0 * k as f64).abs() < 1e-6);
    }
}

/// The means of the ball bearing's a2 force and of the input torque grow in
/// proportion to the yoke angle, and the ram pressure with it.
#[test]
fn the_means_follow_the_yoke_angle() {
    let angles = [10.0, 20.0, 30.0, 40.0];
    let runs: Vec<Run> = std::thread::scope(|s| {
        let handles: Vec<_> = angles
            .iter()
            .map(|&a| s.spawn(move || run(a, 0.08)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mean_of = |r: &Run, name: &str| {
        let (w, _) = whole_revolutions(r);
        let c = r.column(name).unwrap();
        let w = w.start..w.end - 1;
        w.clone().map(|k| r.values[k][c]).sum::<f64>() / w.len() as f64
    };
    for name in ["f_ball_a2_n", "t_input_nm", "p_ram_pa"] {
        let y: Vec<f64> = runs.iter().map(|r| mean_of(r, name)).collect();
        let mx = angles.iter().sum::<f64>() / 4.0;
        let my = y.iter().sum::<f64>() / 4.0;
        let sxy: f64 = angles
            .iter()
            .zip(&y)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum();
        let sxx: f64 = angles.iter().map(|x| (x - mx).powi(2)).sum();
        let syy: f64 = y.iter().map(|y| (y - my).powi(2)).sum();
        let r2 = sxy * sxy / (sxx * syy);
        println!("{name}: {y:?}, R² of a line {r2:.4}");
        assert!(
            y.windows(2).all(|w| w[1].abs() > w[0].abs()),
            "{name} grows with the angle: {y:?}"
        );
        assert!(
            r2 > 0.99,
            "{name} is nearly linear in the angle: {y:?}, R² {r2}"
        );
    }
}

/// The sum of the forces on the case, in A, at every sample of a run without
/// friction (so that the reactions are linear in the loads) of the pump `p`.
fn case_force(p: &generated::Params, yoke_deg: f64) -> (Run, Vec<[f64; 3]>) {
    let drives = Drives::parse("1500", &format!("{yoke_deg}")).unwrap();
    let opts = Options {
        friction: false,
        ..Options::default()
    };
    let r = simulate(
        p,
        &drives,
        0.02,
        10_000.0,
        &opts,
        Externs::for_model(p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let sum = |axis: &str| -> Vec<f64> {
        let cols: Vec<usize> = (0..r.columns.len())
            .filter(|&c| {
                let n = &r.columns[c].name;
                n.starts_with("f_") && n.ends_with(&format!("_{axis}_n"))
            })
            .collect();
        assert!(!cols.is_empty());
        r.values
            .iter()
            .map(|row| cols.iter().map(|&c| row[c]).sum())
            .collect()
    };
    let (a1, a2, a3) = (sum("a1"), sum("a2"), sum("a3"));
    let f = (0..r.time.len()).map(|k| [a1[k], a2[k], a3[k]]).collect();
    (r, f)
}

/// A rotor's static unbalance m e adds m e w^2 to the forces on the case, turning
/// with it: for the main shaft in the plane of a1 and a2 at the unbalance's angle
/// from b1, for the barrel in the barrel's tilted plane at its angle from d1.
#[test]
fn a_static_unbalance_adds_m_e_w2_turning_with_its_rotor() {
    let reference = reference();
    let w = 1500.0 * std::f64::consts::TAU / 60.0;
    let (me, phase) = (1e-3, 0.7);
    let mut shaft = reference.clone();
    shaft.shaft_unbalance = me;
    shaft.shaft_unbalance_phase = phase;
    let mut barrel = reference.clone();
    barrel.barrel_unbalance = me;
    barrel.barrel_unbalance_phase = phase;
    let yoke = 30.0_f64.to_radians();
    let (_, balanced) = case_force(&reference, 30.0);
    for (which, p) in [("shaft", shaft), ("barrel", barrel)] {
        let (r, f) = case_force(&p, 30.0);
        let want = me * w * w;
        for (k, (f, g)) in f.iter().zip(&balanced).enumerate() {
            let d = [f[0] - g[0], f[1] - g[1], f[2] - g[2]];
            let a = r.coords[k].phi[0] + phase;
            // The unbalance's direction: b1 turned by the phase, or d1 likewise.
            let u = match which {
                "shaft" => [a.cos(), a.sin(), 0.0],
                _ => [a.cos(), a.sin() * yoke.cos(), a.sin() * yoke.sin()],
            };
            for j in 0..3 {
                assert!(
                    (d[j] - want * u[j]).abs() <= 1e-6 * want,
                    "{which} at sample {k}: {d:?} against {want} N along {u:?}"
                );
            }
        }
    }
}

/// An eccentric pitch circle of the flange's rod balls breaks the pump's symmetry:
/// every rod keeps its length (the parameter loader checks the model's closures over
/// the whole range), the pistons' strokes differ from each other's by the shift of
/// their phase, and the thrust bearing carries shaft order 1 and the sidebands 9 ± 1
/// that the symmetric pump has not (held sides, started periodic: 3.6e-5 of order 9).
#[test]
fn an_eccentric_flange_makes_the_pistons_unequal_and_shaft_order_one() {
    let p = bentaxis::model::params::load_with(None, &Default::default(), |p| {
        p.ecc_flange = 1e-4;
        p.ecc_flange_phase = 0.3;
        p.p_discharge = 25e6;
        p.p_suction = 1.5e6;
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let stroke = |i: usize, phi: f64| {
        let q = generated::Coords::from_values(&[[phi, 157.0, 0.0], [0.5, 0.0, 0.0]]);
        bentaxis_tests::scalar(bentaxis_tests::output(&p, "stroke", &q, i))
    };
    let shift = std::f64::consts::TAU / 9.0;
    let mut unequal = 0.0_f64;
    for k in 0..36 {
        let phi = k as f64 * 0.17;
        for i in 2..=9 {
            unequal = unequal.max((stroke(i, phi) - stroke(1, phi + (i - 1) as f64 * shift)).abs());
        }
    }
    assert!(
        unequal > 1e-6 && unequal < 1e-3,
        "strokes differ by {unequal} m"
    );
    let drives = Drives::parse("1500", "30").unwrap();
    let opts = Options {
        start: bentaxis::run::simulate::Start::Periodic,
        ..Options::default()
    };
    let r = simulate(
        &p,
        &drives,
        0.12,
        10_000.0,
        &opts,
        Externs::for_model(&p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let analysis = bentaxis::analysis::summary::Analysis {
        skip: 0,
        ..Default::default()
    };
    let (_, table) = bentaxis::analysis::summary::column_harmonics(&r, &analysis).unwrap();
    let thrust = &table[r.column("f_thrust_a3_n").unwrap()];
    let at = |k: usize| thrust[k].amplitude;
    assert!(
        at(1) > 1e-3 * at(9),
        "order 1 {} against order 9 {}",
        at(1),
        at(9)
    );
    assert!(
        at(8).min(at(10)) > 3e-4 * at(9),
        "9 ± 1: {} {} against {}",
        at(8),
        at(10),
        at(9)
    );
}
