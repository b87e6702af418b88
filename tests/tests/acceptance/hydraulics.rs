//! The hydraulics against closed forms and conservation, and the seed's behaviour.

use bentaxis::model::drive::Drives;
use bentaxis::physics::hydraulics::{Externs, System};
use bentaxis::run::simulate::{Method, Options, Run, Start, simulate};
use bentaxis_tests::{Rng, reference};
use generated::{Coords, N_PARAMS, OUTPUTS, OutputValue, PARAMS, Params, Vars};

/// The reference pump with some parameters changed (derived ones recomputed).
fn with(changes: &[(&str, f64)]) -> Params {
    let mut values: [f64; N_PARAMS] = reference().values();
    for (name, v) in changes {
        let k = PARAMS
            .iter()
            .position(|p| p.name == *name)
            .unwrap_or_else(|| panic!("no parameter {name}"));
        values[k] = *v;
    }
    Params::from_values(&values)
}

fn run(
    p: &Params,
    speed: &str,
    yoke: &str,
    duration: f64,
    rate: f64,
    rtol: f64,
    externs: Externs,
) -> Run {
    let drives = Drives::parse(speed, yoke).unwrap();
    let opts = Options {
        rtol,
        ..Options::default()
    };
    simulate(p, &drives, duration, rate, &opts, externs, &|_| {}).unwrap_or_else(|e| panic!("{e}"))
}

/// Both port areas as functions of the phase; the lands between ports serve only
/// the reactions, and these tests leave them bare.
struct Ports<S, D>(S, D);

impl<S: Fn(f64) -> f64, D: Fn(f64) -> f64> generated::RuntimeFunctions for Ports<S, D> {
    fn a_s(&self, ph: f64) -> f64 {
        (self.0)(ph)
    }

    fn a_d(&self, ph: f64) -> f64 {
        (self.1)(ph)
    }

    fn a_web_s(&self, _: f64, _: f64) -> f64 {
        0.0
    }

    fn a_web_d(&self, _: f64, _: f64) -> f64 {
        0.0
    }
}

fn ports(
    suction: impl Fn(f64) -> f64 + Send + Sync + 'static,
    discharge: impl Fn(f64) -> f64 + Send + Sync + 'static,
) -> Externs {
    Externs::new(Ports(suction, discharge))
}

fn kinematic(p: &Params, name: &str, q: &Coords, i: usize) -> f64 {
    let o = OUTPUTS.iter().find(|o| o.name == name).unwrap();
    match (o.eval)(p, q, &Vars::EMPTY, i) {
        OutputValue::Scalar(v) => v,
        other => panic!("{other:?}"),
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let p = reference();
    let drives = Drives::parse("1500 + 300*t", "30 + 5*sin(2*pi*3*t)").unwrap();
    let sys = System::new(&p, &drives.speed, &drives.yoke, Externs::for_model(&p)).unwrap();
    let x0 = sys.initial();
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let t = rng.between(0.0, 0.05);
        let x: Vec<f64> = x0
            .iter()
            .map(|v| v * rng.between(0.8, 1.2) + rng.between(0.0, 1e-7))
            .collect();
        let j = sys.jacobian(t, &x);
        let n = sys.len;
        let mut f0 = vec![0.0; n];
        sys.rhs(t, &x, &mut f0);
        for c in 0..n {
            let h = 1e-6 * x[c].abs().max(1e-9);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            sys.rhs(t, &xp, &mut fp);
            sys.rhs(t, &xm, &mut fm);
            for r in 0..n {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                let scale = (0..n)
                    .map(|k| (j[r * n + k] * x[k]).abs())
                    .fold(f64::MIN_POSITIVE, f64::max);
                let err = (j[r * n + c] - fd).abs() * x[c].abs().max(1e-9);
                assert!(
                    err <= 1e-5 * scale,
                    "J[{r}][{c}] = {} but differences give {fd}",
                    j[r * n + c]
                );
            }
        }
    }
}

#[test]
fn sealed_chamber_follows_the_bulk_modulus() {
    // No flow anywhere: each cylinder's pressure is p0 + B ln(V0/V).
    let p = reference();
    let r = run(
        &p,
        "1500",
        "30",
        0.04,
        2000.0,
        1e-10,
        ports(|_| 0.0, |_| 0.0),
    );
    for i in 1..=9 {
        let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
        let v0 = kinematic(&p, "v_cyl", &r.coords[0], i);
        let v: Vec<f64> = r
            .coords
            .iter()
            .map(|q| kinematic(&p, "v_cyl", q, i))
            .collect();
        // Relative to the range the pressure sweeps over the run.
        let scale = pc[0].abs() + p.B * v.iter().map(|v| (v0 / v).ln().abs()).fold(0.0, f64::max);
        for (k, v) in v.iter().enumerate() {
            let exact = pc[0] + p.B * (v0 / v).ln();
            assert!(
                (pc[k] - exact).abs() <= 1e-6 * scale,
                "cylinder {i} at sample {k}: {} vs {exact}",
                pc[k]
            );
        }
    }
}

#[test]
fn fixed_volume_empties_with_a_linear_square_root() {
    // At zero yoke the volumes are fixed. Each discharge-side cylinder empties into a
    // huge LPA through a constant area, so sqrt(p - PS) falls linearly in time.
    let area = 1e-8;
    let p = with(&[
        ("eta_a0", 100.0),
        ("eta_a1", 0.0),
        ("eta_a2", 0.0),
        ("eta_b0", 0.0),
        ("p_lam", 1.0),
        ("ML", 1e4),
    ]);
    let r = run(
        &p,
        "1500",
        "0",
        0.12,
        1000.0,
        1e-10,
        ports(move |_| area, |_| 0.0),
    );
    let ps = r.series("p_lpa_pa").unwrap();
    for i in 6..=9 {
        let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
        let v = kinematic(&p, "v_cyl", &r.coords[0], i);
        let slope = p.B * p.Cd * area / (2.0 * v) * (2.0 / p.rho).sqrt();
        let root0 = (pc[0] - ps[0]).sqrt();
        for (k, t) in r.time.iter().enumerate() {
            let exact = root0 - slope * t;
            let got = (pc[k] - ps[k]).sqrt();
            assert!(
                (got - exact).abs() <= 1e-6 * root0,
                "cylinder {i} at t = {t}: {got} vs {exact}"
            );
        }
        assert!(
            (pc.last().unwrap() - ps.last().unwrap()).sqrt() < 0.5 * root0,
            "it emptied well below its start"
        );
    }
}

/// The amplitude of shaft order `k` in samples covering exactly one revolution.
fn order(samples: &[f64], k: usize) -> f64 {
    let n = samples.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (j, v) in samples.iter().enumerate() {
        let a = std::f64::consts::TAU * (k * j) as f64 / n;
        re += v * a.cos();
        im -= v * a.sin();
    }
    2.0 * (re * re + im * im).sqrt() / n
}

/// The samples of the last revolution at 1500 rpm and 10 kHz: 400 of them.
fn last_rev(series: &[f64]) -> &[f64] {
    &series[series.len() - 401..series.len() - 1]
}

#[test]
fn oil_is_conserved() {
    let p = reference();
    let r = run(
        &p,
        "1500",
        "30",
        0.08,
        10_000.0,
        1e-8,
        Externs::for_model(&p),
    );
    let s = bentaxis::analysis::summary::summarize(
        &r,
        &p,
        &Options::default(),
        (0.08, 10_000.0),
        &Default::default(),
        None,
    )
    .unwrap()
    .to_json();
    let balance = s["oil_volume_balance_m3"].as_f64().unwrap();
    let moved = s["oil_volume_moved_m3"].as_f64().unwrap();
    assert!(moved > 1e-4, "two revolutions move {moved} m^3");
    assert!(
        balance.abs() <= 1e-9 * moved,
        "residual {balance} of {moved}"
    );
    assert_eq!(s["cavitation"], false);
}

#[test]
fn incompressible_ideal_ports_give_the_kinematic_flow() {
    // Stiff oil, no leakage, ports that switch at the dead centres with no throttling,
    // and two large accumulators held at one pressure: a switching cylinder then needs
    // (almost) no compression. Flows are compared as the volume passed in each sample
    // interval, which a compression spike of vanishing volume cannot disturb.
    let p = with(&[
        ("B", 1e12),
        ("eta_a0", 100.0),
        ("eta_a1", 0.0),
        ("eta_a2", 0.0),
        ("eta_b0", 0.0),
        ("PminL", 20e6),
        ("PmaxL", 20e6),
        ("MH", 4140.0),
        ("ML", 4140.0),
    ]);
    let big = 1e-3;
    let ideal = ports(
        move |ph| if ph.sin() > 0.0 { big } else { 0.0 },
        move |ph| if ph.sin() < 0.0 { big } else { 0.0 },
    );
    let r = run(&p, "1500", "30", 0.08, 10_000.0, 1e-9, ideal);
    let n = r.time.len();
    let dt = 1e-4;
    let vh = r.series("v_gas_hpa_m3").unwrap();
    let q: Vec<f64> = (n - 401..n - 1)
        .map(|k| -(vh[k + 1] - vh[k]) / dt)
        .collect();
    let z = |k: usize, i: usize| kinematic(&p, "stroke", &r.coords[k], i);
    let kin: Vec<f64> = (n - 401..n - 1)
        .map(|k| {
            (1..=9)
                .map(|i| p.Ac * (z(k, i) - z(k + 1, i)).max(0.0) / dt)
                .sum()
        })
        .collect();
    let ripple = |s: &[f64]| {
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        let (lo, hi) = s
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        ((hi - lo) / mean, mean)
    };
    let (rq, mean_q) = ripple(&q);
    let (rk, mean_k) = ripple(&kin);
    assert!(
        (0.014..0.017).contains(&rk),
        "the geometry's kinematic ripple {rk} is near 1.53 %"
    );
    assert!(
        (rq / rk - 1.0).abs() < 0.10,
        "ripple {rq} against the kinematic {rk}"
    );
    // With odd N the kinematic ripple has no line at order 9.
    assert!(
        order(&q, 9) < 0.02 * order(&q, 18),
        "order 9: {}, order 18: {}",
        order(&q, 9),
        order(&q, 18)
    );
    // The mean is N Ac stroke n.
    let stroke = (0..400).map(|k| z(n - 401 + k, 1)).fold(0.0, f64::max);
    let displacement = p.N * p.Ac * stroke * 25.0;
    assert!(
        (mean_q / displacement - 1.0).abs() < 2e-3,
        "mean {mean_q} against {displacement}"
    );
    assert!((mean_k / displacement - 1.0).abs() < 2e-3);
}

#[test]
fn the_seeds_behaviour_across_yoke_angles() {
    let p = reference();
    let angles = [5.0, 10.0, 20.0, 30.0, 40.0];
    let runs: Vec<Run> = std::thread::scope(|s| {
        let handles: Vec<_> = angles
            .iter()
            .map(|a| {
                let p = &p;
                s.spawn(move || {
                    run(
                        p,
                        "1500",
                        &format!("{a}"),
                        0.08,
                        10_000.0,
                        1e-7,
                        Externs::for_model(p),
                    )
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut last_mean = 0.0;
    let mut last_over = f64::MIN;
    let mut last_under = f64::MIN;
    for (a, r) in angles.iter().zip(&runs) {
        let q = r.series("q_discharge_m3s").unwrap();
        let q = last_rev(&q);
        let mean = q.iter().sum::<f64>() / q.len() as f64;
        assert!(
            mean > last_mean,
            "mean flow rises with the yoke angle: {mean} at {a} deg"
        );
        last_mean = mean;
        // The ripple's fundamental is at 9 times the shaft frequency.
        let lines: Vec<f64> = (1..=40).map(|k| order(q, k)).collect();
        let strongest = 1 + lines
            .iter()
            .enumerate()
            .fold(0, |b, (k, v)| if *v > lines[b] { k } else { b });
        assert!(
            strongest % 9 == 0,
            "{a} deg: strongest line at order {strongest}"
        );
        for k in (1..=40).filter(|k| k % 9 != 0) {
            assert!(
                lines[k - 1] < 0.05 * lines[8],
                "{a} deg: order {k} is {} against order 9 {}",
                lines[k - 1],
                lines[8]
            );
        }
        // Each cylinder's flow has its fundamental at the shaft frequency.
        let q1 = r.series("q_cyl_1_m3s").unwrap();
        let q1 = last_rev(&q1);
        let l1: Vec<f64> = (1..=20).map(|k| order(q1, k)).collect();
        assert!(
            l1.iter().skip(1).all(|v| *v < l1[0]),
            "{a} deg: a cylinder's flow peaks at order 1"
        );
        // The overshoot over the HPA and the undershoot below the LPA grow with the angle.
        let (mut over, mut under) = (f64::MIN, f64::MIN);
        let (ph, pl) = (r.series("p_hpa_pa").unwrap(), r.series("p_lpa_pa").unwrap());
        let n = r.time.len();
        for k in n - 401..n {
            for i in 1..=9 {
                let pc = r.values[k][r.column(&format!("p_cyl_{i}_pa")).unwrap()];
                over = over.max(pc - ph[k]);
                under = under.max(pl[k] - pc);
            }
        }
        assert!(
            over > last_over && under > last_under,
            "{a} deg: overshoot {over}, undershoot {under}"
        );
        last_over = over;
        last_under = under;
    }
}

#[test]
fn zero_and_full_yoke_angles_converge() {
    let p = reference();
    for yoke in ["0", "45"] {
        let r = run(&p, "1500", yoke, 0.04, 2000.0, 1e-8, Externs::for_model(&p));
        assert_eq!(r.time.len(), 81);
        let q = r.series("q_discharge_m3s").unwrap();
        let mean = q.iter().sum::<f64>() / q.len() as f64;
        if yoke == "0" {
            // No displacement: the turning barrel still carries compressed oil from
            // the HPA across to the LPA, and the lands leak, so the HPA loses a little.
            assert!(
                mean <= 0.0 && mean > -10.0 / 60_000.0,
                "at zero yoke the HPA loses {mean} m^3/s"
            );
            for i in 1..=9 {
                let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
                assert!(
                    pc.iter().all(|v| (0.0..25e6).contains(v)),
                    "cylinder {i} stays between the accumulators"
                );
            }
        } else {
            assert!(
                mean > 150.0 / 60_000.0,
                "flow at 45 deg: {} L/min",
                mean * 60_000.0
            );
        }
    }
}

#[test]
fn an_integrator_that_cannot_finish_says_when_and_where() {
    let p = reference();
    let drives = Drives::parse("1500", "30").unwrap();
    let opts = Options {
        max_steps: 50,
        ..Options::default()
    };
    let err = simulate(
        &p,
        &drives,
        0.04,
        1000.0,
        &opts,
        Externs::for_model(&p),
        &|_| {},
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains("no convergence") && err.contains("t = ") && err.contains("p_1 = "),
        "{err}"
    );
    let periodic = Options {
        start: Start::Periodic,
        method: Method::Bdf,
        ..Options::default()
    };
    let r = simulate(
        &p,
        &drives,
        0.01,
        1000.0,
        &periodic,
        Externs::for_model(&p),
        &|_| {},
    )
    .unwrap();
    assert!(
        r.stats.start_revolutions >= 2,
        "a periodic start runs revolutions first"
    );
}

/// Both sides held at fixed pressures, started periodic: a limit cycle. After each
/// revolution every cylinder's pressure is back at its start to the integrator's own
/// error, and the thrust bearing carries no shaft order 1. With the accumulators, which
/// charge during the run, neither holds.
#[test]
fn held_sides_make_a_limit_cycle() {
    let drives = Drives::parse("1500", "30").unwrap();
    // Three revolutions at 1500 rpm, 400 samples each.
    let (duration, rate, per_rev) = (0.12, 10_000.0, 400);
    let cycle = |p: &Params, rtol: f64| {
        let opts = Options {
            rtol,
            start: Start::Periodic,
            ..Options::default()
        };
        let r = simulate(
            p,
            &drives,
            duration,
            rate,
            &opts,
            Externs::for_model(p),
            &|_| {},
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let columns: Vec<usize> = (1..=9)
            .map(|i| r.column(&format!("p_cyl_{i}_pa")).unwrap())
            .collect();
        let mismatch = (1..=3)
            .map(|rev| {
                columns
                    .iter()
                    .map(|&c| (r.values[rev * per_rev][c] - r.values[0][c]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        (r, mismatch)
    };
    let held = with(&[("p_discharge", 25e6), ("p_suction", 1.5e6)]);
    let (r, mismatch) = cycle(&held, 1e-7);
    assert!(
        mismatch <= 1e-5 * 25e6,
        "a revolution moves a held cylinder's pressure by {mismatch} Pa"
    );
    let analysis = bentaxis::analysis::summary::Analysis {
        skip: 0,
        ..Default::default()
    };
    let (_, table) = bentaxis::analysis::summary::column_harmonics(&r, &analysis).unwrap();
    let thrust = &table[r.column("f_thrust_a3_n").unwrap()];
    let (l1, l9) = (thrust[1].amplitude, thrust[9].amplitude);
    assert!(l9 > 1e3, "order 9 of the thrust: {l9} N");
    assert!(l1 <= 1e-4 * l9, "order 1 {l1} N against order 9 {l9} N");
    // The reference pump's accumulators: the HPA charges, and every revolution starts
    // higher than the last.
    let (r, mismatch) = cycle(&reference(), 1e-7);
    assert!(
        mismatch > 1e-3 * 25e6,
        "accumulators moved only {mismatch} Pa"
    );
    let (_, table) = bentaxis::analysis::summary::column_harmonics(&r, &analysis).unwrap();
    let thrust = &table[r.column("f_thrust_a3_n").unwrap()];
    assert!(thrust[1].amplitude > 1e-3 * thrust[9].amplitude);
}
