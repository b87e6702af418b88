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

/// The generated Jacobian against central differences at 20 random states that
/// `pick` makes from the initial state.
fn jacobian_matches_at(p: &Params, pick: impl Fn(&mut Rng, &[f64], &System) -> Vec<f64>) {
    let drives = Drives::parse("1500 + 300*t", "30 + 5*sin(2*pi*3*t)").unwrap();
    let sys = System::new(p, &drives.speed, &drives.yoke, Externs::for_model(p)).unwrap();
    let x0 = sys.initial();
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let t = rng.between(0.0, 0.05);
        let x = pick(&mut rng, &x0, &sys);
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
                    "J[{r}][{c}] = {} but differences give {fd} at {x:?}",
                    j[r * n + c]
                );
            }
        }
    }
}

/// The rates keep what reads no state once per time (the prelude, each member's
/// stage) and compute what reads the states at every call (the states tier, with the
/// accumulators' pressures): evaluated after other states at the same time, they are
/// a fresh system's to the bit.
#[test]
fn the_rates_at_a_time_do_not_depend_on_the_states_evaluated_before() {
    let p = reference();
    let drives = Drives::parse("1500", "30").unwrap();
    let new = || System::new(&p, &drives.speed, &drives.yoke, Externs::for_model(&p)).unwrap();
    let sys = new();
    let x0 = sys.initial();
    let mut rng = Rng::new(11);
    let n = sys.len;
    for _ in 0..10 {
        let t = rng.between(0.0, 0.04);
        let mut x = x0.clone();
        // Other accumulator volumes and chamber states, at the same time.
        for v in &mut x {
            *v *= rng.between(0.9, 1.1);
        }
        let (mut first, mut after, mut fresh) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        sys.rhs(t, &x0, &mut first);
        sys.rhs(t, &x, &mut after);
        new().rhs(t, &x, &mut fresh);
        assert!(
            after
                .iter()
                .zip(&fresh)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "at t = {t}: {after:?} against {fresh:?}"
        );
        // The global states move the rates: a cache that kept them would show.
        assert_ne!(first, after);
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    jacobian_matches_at(&reference(), |rng, x0, _| {
        x0.iter()
            .map(|v| v * rng.between(0.8, 1.2) + rng.between(0.0, 1e-7))
            .collect()
    });
}

/// Where the oil releases its air (below about 1.06 bar) and, without air, where it
/// boils (below p_vap, 2 kPa): the cylinders' pressure states drawn from 0.1 bar of
/// tension to 2 bar, their masses as they were.
#[test]
fn jacobian_matches_finite_differences_where_air_and_vapour_form() {
    let low = |rng: &mut Rng, x0: &[f64], sys: &System| -> Vec<f64> {
        let mut x = x0.to_vec();
        for m in 0..9 {
            let at = m * (sys.global_offset / 9);
            x[at] = rng.between(-1e4, 2e5);
        }
        x
    };
    jacobian_matches_at(&reference(), low);
    jacobian_matches_at(&with(&[("air_content", 0.0)]), low);
}

/// Sealed cylinders (no flow anywhere) over one revolution at 30°: each one's volume
/// `V` at every sample, with its pressure and the run.
fn sealed(p: &Params) -> (Run, Vec<Vec<f64>>) {
    let r = run(
        p,
        "1500",
        "30",
        0.04,
        2000.0,
        1e-10,
        ports(|_| 0.0, |_| 0.0),
    );
    let v = (1..=9)
        .map(|i| {
            r.coords
                .iter()
                .map(|q| kinematic(p, "v_cyl", q, i))
                .collect()
        })
        .collect();
    (r, v)
}

#[test]
fn a_sealed_chamber_of_pure_liquid_follows_the_bulk_modulus_down_to_the_vapour_floor() {
    // The liquid's pressure is p0 + B ln(V0/V); below the vapour pressure the
    // cylinder holds p_vap and vapour fills the volume the liquid cannot, a share
    // 1 − (V_liquid / V) with V_liquid = V0 exp((p0 − p_vap)/B).
    let p = with(&[("air_content", 0.0)]);
    let (r, volumes) = sealed(&p);
    let mut boiled = 0;
    for (i, v) in (1..=9).zip(&volumes) {
        let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
        let vapour = r.series(&format!("vapour_cyl_{i}")).unwrap();
        let gas = r.series(&format!("gas_cyl_{i}")).unwrap();
        let scale = pc[0] + p.B * v.iter().map(|x| (v[0] / x).ln().abs()).fold(0.0, f64::max);
        for k in 0..v.len() {
            let liquid = pc[0] + p.B * (v[0] / v[k]).ln();
            assert!(pc[k] >= p.p_vap, "cylinder {i} at sample {k}: {} Pa", pc[k]);
            assert_eq!(gas[k], 0.0, "the pure liquid holds no air");
            if liquid > p.p_vap + 20.0 * p.dp_vap {
                assert!(
                    (pc[k] - liquid).abs() <= 1e-6 * scale,
                    "cylinder {i} at sample {k}: {} vs {liquid}",
                    pc[k]
                );
                assert!(vapour[k] < 1e-12);
            } else if liquid < p.p_vap - 20.0 * p.dp_vap {
                boiled += 1;
                assert!((pc[k] - p.p_vap).abs() <= 1e-9 * p.p_vap, "{}", pc[k]);
                let share = 1.0 - v[0] * ((pc[0] - p.p_vap) / p.B).exp() / v[k];
                assert!(
                    (vapour[k] - share).abs() <= 1e-6 * share,
                    "cylinder {i} at sample {k}: vapour {} vs {share}",
                    vapour[k]
                );
            }
        }
    }
    assert!(
        boiled > 100,
        "the expanding cylinders boil: {boiled} samples"
    );
}

#[test]
fn a_sealed_chamber_with_air_keeps_its_mass_by_henrys_law() {
    // The oil's mass is constant: rho(p) V = rho(p0) V0, with the mixture's density
    // rho(p) = rho_liq(p) / (1 + g(p)), the free air g(p) = max(0, X − S p/p_atm)
    // (p_atm/p)^(1/n) that Henry's law leaves undissolved, written here afresh.
    // Expanded far enough, the air cannot fill the volume and the oil boils as well.
    let p = reference();
    let (r, volumes) = sealed(&p);
    let free = |pr: f64| (p.air_content - p.air_solubility * pr / p.p_atm).max(0.0);
    let g = |pr: f64| free(pr) * (p.p_atm / pr).powf(1.0 / p.n_air);
    let rho = |pr: f64| p.rho * ((pr - p.p_atm) / p.B).exp() / (1.0 + g(pr));
    let mut released = 0;
    for (i, v) in (1..=9).zip(&volumes) {
        let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
        let gas = r.series(&format!("gas_cyl_{i}")).unwrap();
        let mass = rho(pc[0]) * v[0];
        for k in 0..v.len() {
            assert!(pc[k] >= p.p_vap, "cylinder {i} at sample {k}: {} Pa", pc[k]);
            // Away from the onset of free air, which the model rounds over dX_air, and
            // from the vapour floor, which it rounds over dp_vap.
            let onset = (p.air_content - p.air_solubility * pc[k] / p.p_atm).abs();
            if onset < 20.0 * p.dX_air || pc[k] < p.p_vap + 20.0 * p.dp_vap {
                continue;
            }
            assert!(
                (rho(pc[k]) * v[k] - mass).abs() <= 1e-7 * mass,
                "cylinder {i} at sample {k}: {} Pa holds {} kg, not {mass}",
                pc[k],
                rho(pc[k]) * v[k]
            );
            let share = g(pc[k]) / (1.0 + g(pc[k]));
            assert!((gas[k] - share).abs() <= 1e-6 * share.max(1e-6));
            released += usize::from(share > 0.01);
        }
    }
    assert!(
        released > 100,
        "air is released: {released} samples above 1 %"
    );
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
fn oil_is_conserved_by_mass_through_the_release_of_air() {
    // At 40° the cylinders that leave the discharge kidney release air at every
    // revolution; at the integrator's default tolerance the oil each holds (its mass
    // state) and the oil its pressure stands for agree at the end to 1e-9 of the oil
    // moved.
    let p = reference();
    let r = run(
        &p,
        "1500",
        "40",
        0.08,
        10_000.0,
        1e-6,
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
    let balance = s["oil_mass_balance_kg"].as_f64().unwrap();
    let moved = s["oil_mass_moved_kg"].as_f64().unwrap();
    // Two revolutions of nine strokes of 27 g each way.
    assert!(moved > 0.3, "two revolutions move {moved} kg");
    assert!(balance <= 1e-9 * moved, "residual {balance} of {moved}");
    assert_eq!(
        s["oil_mass_balance_relative"].as_f64().unwrap(),
        balance / moved
    );
    let c = &s["cavitation"];
    assert_eq!(c["free_air"], true, "{c}");
    assert!(c["gas_max"].as_f64().unwrap() > 1e-3);
    // Each revolution of each cylinder that released air says how long and how much.
    let first = &c["cylinders"][0];
    assert_eq!(first["gas_s"].as_array().unwrap().len(), 3);
    assert!(c["cylinders"].as_array().unwrap().iter().any(|cyl| {
        cyl["gas_s"][1].as_f64().unwrap() > 1e-5 && cyl["gas_max"][1].as_f64().unwrap() > 1e-3
    }));
    let min = s["min_cylinder_pressure_pa"].as_f64().unwrap();
    assert!(min >= p.p_vap && min < 1.2e5, "{min}");
}

/// The corners of the operating range, with the reference oil and with the pure
/// liquid: no cylinder goes below the vapour pressure. At 4000 rpm and 45° the pure
/// liquid went to −7 MPa before the oil could boil; now it boils.
#[test]
fn no_cylinder_goes_below_the_vapour_pressure_over_the_operating_range() {
    let pure = with(&[("air_content", 0.0)]);
    for (oil, p) in [("reference", reference()), ("pure", pure)] {
        for (rpm, yoke, duration) in [
            ("4000", "45", 0.03),
            ("4000", "0", 0.015),
            ("300", "45", 0.05),
        ] {
            let r = run(
                &p,
                rpm,
                yoke,
                duration,
                20_000.0,
                1e-6,
                Externs::for_model(&p),
            );
            let mut min = f64::INFINITY;
            let mut boiled = 0.0_f64;
            for i in 1..=9 {
                let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
                min = pc.iter().copied().fold(min, f64::min);
                let v = r.series(&format!("vapour_cyl_{i}")).unwrap();
                boiled = v.iter().copied().fold(boiled, f64::max);
            }
            assert!(min >= p.p_vap, "{oil} oil at {rpm} rpm, {yoke}°: {min} Pa");
            if (oil, rpm, yoke) == ("pure", "4000", "45") {
                assert!(boiled > 0.01, "the pure liquid boils: {boiled}");
            }
        }
    }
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
        err.contains("no convergence") && err.contains("t = ") && err.contains("p_liq_1 = "),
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

/// The oil's dynamic viscosity by the seed's law (3.4), ν = 92.31 e^(−0.025 T[°C])
/// mm²/s, written here afresh rather than read from the derived `nu_oil`.
fn viscosity(p: &Params) -> f64 {
    p.rho * 92.31e-6 * (-0.025 * (p.T_oil - 273.15)).exp()
}

/// The laminar gaps (`leakage_gaps = 1`) on sealed ports and the pure liquid, so that
/// every flow is a gap's.
fn gaps(changes: &[(&str, f64)]) -> Params {
    let mut all = vec![("leakage_gaps", 1.0), ("air_content", 0.0)];
    all.extend_from_slice(changes);
    with(&all)
}

#[test]
fn a_pistons_annulus_leaks_by_hagen_poiseuille_and_drags_its_oil() {
    // At 30° each sealed cylinder's only flow is its annulus': out by
    // pi rp h^3 (1 + 1.5 eps^2)/(6 mu L) (p - p_case), dragged out by pi rp h dz/dt.
    let p = gaps(&[("h_bore", 5e-5)]);
    let r = run(
        &p,
        "1500",
        "30",
        0.01,
        20_000.0,
        1e-8,
        ports(|_| 0.0, |_| 0.0),
    );
    let mu = viscosity(&p);
    let pi = std::f64::consts::PI;
    let k = pi * p.rp * p.h_bore.powi(3) * (1.0 + 1.5 * p.ecc_bore.powi(2)) / (6.0 * mu * p.L_bore);
    let mut dragged = 0.0_f64;
    for i in 1..=9 {
        let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
        let q = r.series(&format!("q_cyl_{i}_m3s")).unwrap();
        for (s, coords) in r.coords.iter().enumerate() {
            let drag = pi * p.rp * p.h_bore * kinematic(&p, "stroke_rate", coords, i);
            let out = k * (pc[s] - p.p_case) + drag;
            assert!(
                (q[s] + out).abs() <= 1e-9 * out.abs().max(k * 1e6),
                "cylinder {i} at sample {s}: {} into it, the annulus takes {out}",
                q[s]
            );
            dragged = dragged.max(drag.abs() / out.abs());
        }
    }
    assert!(dragged > 0.01, "the drag is a part of the flow: {dragged}");
    // At 0° the volumes are fixed and the annulus empties each cylinder towards the
    // case: p − p_case = (p0 − p_case) exp(−B k t / V).
    let r = run(
        &p,
        "1500",
        "0",
        0.04,
        2000.0,
        1e-10,
        ports(|_| 0.0, |_| 0.0),
    );
    for i in 6..=9 {
        let pc = r.series(&format!("p_cyl_{i}_pa")).unwrap();
        let v = kinematic(&p, "v_cyl", &r.coords[0], i);
        for (s, t) in r.time.iter().enumerate() {
            let exact = p.p_case + (pc[0] - p.p_case) * (-p.B * k * t / v).exp();
            assert!(
                (pc[s] - exact).abs() <= 1e-6 * pc[0],
                "cylinder {i} at {t} s: {} vs {exact}",
                pc[s]
            );
        }
        assert!(
            pc[pc.len() - 1] < 0.9 * pc[0],
            "it leaked down: {}",
            pc[pc.len() - 1]
        );
    }
}

#[test]
fn the_valve_plates_lands_leak_radially_from_the_kidneys() {
    // With the ports sealed only the discharge kidney's lands take oil from the HPA:
    // zeta_k h^3/(12 mu) (1/ln(R1/R2) + 1/ln(R3/R4)) (P_H − p_case), two sectors of
    // radial Hagen–Poiseuille flow. Over 0.04 s the HPA's pressure falls by 6e-5 of
    // itself, so its gas volume grows at that rate to 1e-4.
    let p = gaps(&[]);
    let r = run(
        &p,
        "1500",
        "0",
        0.04,
        1000.0,
        1e-10,
        ports(|_| 0.0, |_| 0.0),
    );
    let mu = viscosity(&p);
    let zeta_k = std::f64::consts::PI - p.zeta_1 - p.zeta_2;
    let c = zeta_k * p.h_leak.powi(3) / (12.0 * mu)
        * (1.0 / (p.R1 / p.R2).ln() + 1.0 / (p.R3 / p.R4).ln());
    let (v, ph) = (
        r.series("v_gas_hpa_m3").unwrap(),
        r.series("p_hpa_pa").unwrap(),
    );
    let last = v.len() - 1;
    let drained = v[last] - v[0];
    let rate = drained / r.time[last];
    let exact = c * (ph[0] - p.p_case);
    assert!(
        (rate - exact).abs() <= 1e-4 * exact,
        "{rate} vs {exact} m^3/s"
    );
    // The same oil is in the leakage the summary's flow reports, with the pistons'.
    let leak = r.series("q_leak_m3s").unwrap();
    assert!(leak[0] > exact);
    // The seed's map leaks over the lands through the ports' orifices instead: with
    // those ports sealed here, its HPA keeps its oil.
    let map = with(&[("air_content", 0.0)]);
    let r = run(
        &map,
        "1500",
        "0",
        0.04,
        1000.0,
        1e-10,
        ports(|_| 0.0, |_| 0.0),
    );
    let v = r.series("v_gas_hpa_m3").unwrap();
    assert!((v[v.len() - 1] - v[0]).abs() <= 1e-9 * drained, "{drained}");
}

#[test]
fn a_load_orifice_passes_the_discharge_sides_oil_to_the_suction_side() {
    // Sealed ports at 0°: only the load orifice moves oil, Cd A sqrt(2/rho) dp /
    // (dp^2 + p_lam^2)^(1/4) from the HPA to the LPA. Over 0.01 s the HPA's pressure
    // falls by 1e-4 of itself, so its gas volume grows at that rate to 1e-4.
    let area = 1e-6;
    let p = with(&[("A_load", area)]);
    let r = run(
        &p,
        "1500",
        "0",
        0.01,
        1000.0,
        1e-10,
        ports(|_| 0.0, |_| 0.0),
    );
    let (ph, pl) = (r.series("p_hpa_pa").unwrap(), r.series("p_lpa_pa").unwrap());
    let dp = ph[0] - pl[0];
    let exact = p.Cd * area * (2.0 / p.rho).sqrt() * dp / (dp * dp + p.p_lam * p.p_lam).powf(0.25);
    let q = r.series("q_load_m3s").unwrap();
    assert!((q[0] - exact).abs() <= 1e-12 * exact, "{} vs {exact}", q[0]);
    let (vh, vl) = (
        r.series("v_gas_hpa_m3").unwrap(),
        r.series("v_gas_lpa_m3").unwrap(),
    );
    let last = vh.len() - 1;
    let rate = (vh[last] - vh[0]) / r.time[last];
    assert!((rate - exact).abs() <= 1e-4 * exact, "{rate} vs {exact}");
    assert!(vl[last] < vl[0], "the LPA takes the oil back");
    let power = r.series("power_load_w").unwrap();
    assert!((power[0] - dp * exact).abs() <= 1e-12 * dp * exact);
}

/// A time far past any run (BDF's trial of its first step on a system nearly at rest
/// reached one) gives the shaft's angle from its drive without a table of every
/// millisecond up to it, which at 1e7 s would take 80 GB.
#[test]
fn a_far_time_gives_the_shaft_angle_without_tabulating_up_to_it() {
    let p = reference();
    let drives = Drives::parse("1500", "30").unwrap();
    let sys = System::new(&p, &drives.speed, &drives.yoke, Externs::for_model(&p)).unwrap();
    let x = sys.initial();
    let w = 1500.0 * std::f64::consts::TAU / 60.0;
    for t in [0.5, 1e7, 0.25] {
        let phi = sys.coords(t, &x).phi[0];
        assert!(
            (phi - w * t).abs() <= 1e-9 * w * t,
            "at {t} s: {phi} rad, not {}",
            w * t
        );
    }
}
