//! Free coordinates (issue 6) end to end: the motion that a prescribed run's drive
//! forces produce, fed back to a free run, is the prescribed motion.

use bentaxis::model::drive::Drive;
use bentaxis::model::drive::{DEG, RPM};
use bentaxis::physics::dynamics::{Controller, Coordinate, Forcing, Free};
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, Run, simulate_coordinates};
use bentaxis_tests::*;
use generated::{OUTPUTS, Params};

/// A recorded signal, interpolated by cubic Hermite pieces with Catmull–Rom slopes.
struct Recorded {
    dt: f64,
    values: Vec<f64>,
}

impl Recorded {
    fn of(run: &Run, output: &str, scale: f64) -> Recorded {
        let c = run
            .columns
            .iter()
            .position(|c| OUTPUTS[c.output].name == output)
            .unwrap_or_else(|| panic!("no column of `{output}`"));
        Recorded {
            dt: run.time[1] - run.time[0],
            values: run.values.iter().map(|row| scale * row[c]).collect(),
        }
    }

    fn at(&self, t: f64) -> f64 {
        let n = self.values.len();
        let s = (t / self.dt).clamp(0.0, (n - 1) as f64);
        let k = (s.floor() as usize).min(n - 2);
        let u = s - k as f64;
        let y = |i: isize| self.values[i.clamp(0, n as isize - 1) as usize];
        let k = k as isize;
        let (y0, y1) = (y(k), y(k + 1));
        let m0 = 0.5 * (y(k + 1) - y(k - 1));
        let m1 = 0.5 * (y(k + 2) - y(k));
        let (u2, u3) = (u * u, u * u * u);
        (2.0 * u3 - 3.0 * u2 + 1.0) * y0
            + (u3 - 2.0 * u2 + u) * m0
            + (-2.0 * u3 + 3.0 * u2) * y1
            + (u3 - u2) * m1
    }
}

fn run(p: &Params, coordinates: Vec<Coordinate>, duration: f64, rate: f64, opts: &Options) -> Run {
    simulate_coordinates(
        p,
        coordinates,
        duration,
        rate,
        opts,
        Externs::for_model(p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("the run fails: {e}"))
}

#[test]
fn the_drive_forces_of_a_prescribed_run_reproduce_its_motion() {
    let p = reference();
    let (speed, yoke) = (Drive::constant(1500.0, RPM), Drive::constant(30.0, DEG));
    let opts = Options {
        rtol: 1e-8,
        friction: false,
        ..Options::default()
    };
    let duration = 0.04; // one revolution
    let prescribed = run(
        &p,
        vec![Coordinate::Rate(&speed), Coordinate::Position(&yoke)],
        duration,
        1_000_000.0,
        &opts,
    );
    let torque = Recorded::of(&prescribed, "t_input", 1.0);
    let ram = Recorded::of(&prescribed, "p_ram", p.ARAM);
    // The pump alone, no drive line: its 0.009 kg·m² about the shaft turns the
    // recorded torque's interpolation error into angle, and the kinks of the port
    // transitions make that error first order in the interval (recorded at 400 kHz,
    // phi is off by 2.2e-6 rad after the revolution; at 1 MHz by 4.9e-7 rad).
    let free = run(
        &p,
        vec![
            Coordinate::Free(Free {
                force: Forcing::Law(std::sync::Arc::new(|t, _| torque.at(t))),
                inertia: 0.0,
                start: [0.0, 1500.0 * RPM],
            }),
            Coordinate::Free(Free {
                force: Forcing::Law(std::sync::Arc::new(|t, _| ram.at(t))),
                inertia: 0.0,
                start: [30.0 * DEG, 0.0],
            }),
        ],
        duration,
        1000.0,
        &opts,
    );
    let (mut phi, mut theta) = (0.0_f64, 0.0_f64);
    for (k, q) in free.coords.iter().enumerate() {
        let r = &prescribed.coords[1000 * k];
        phi = phi.max((q.phi[0] - r.phi[0]).abs());
        theta = theta.max((q.theta[0] - r.theta[0]).abs());
    }
    eprintln!(
        "largest differences over a revolution: phi {phi:.3e} rad, theta {theta:.3e} rad; free run {:?}",
        free.stats
    );
    assert!(
        phi <= 1e-6 && theta <= 1e-6,
        "phi {phi:e} rad, theta {theta:e} rad"
    );
}

/// The reference gains of the yoke's controller (`runtime/scenarios`, README): a
/// 30 Hz, 0.9-damped loop on the yoke's inertia (0.20 kg·m² about its axis) and the
/// ram's lever (3.6e-5 N·m per Pa), with the valve's 2 ms lag.
fn reference_controller<'a>(command: &'a Drive, p: &Params) -> Controller<'a> {
    Controller {
        command,
        kp: 2.0e8,
        ki: 7.5e9,
        kd: 1.9e6,
        lag: 2e-3,
        area: p.ARAM,
        p_max: p.PmaxH,
    }
}

/// A 20° → 25° step of the yoke's command at 0.1 s, the shaft at 1500 rpm, the
/// controller's supply at `p_max`: the yoke angle (deg) at 2 kHz and the ram pressure.
fn yoke_step(p_max: f64) -> (Vec<f64>, Vec<f64>, Run) {
    let p = reference();
    let speed = Drive::constant(1500.0, RPM);
    let command = Drive::parse("if t < 0.1 then 20 else 25", "command", DEG).unwrap();
    let opts = Options {
        friction: false,
        ..Options::default()
    };
    let run = run(
        &p,
        vec![
            Coordinate::Rate(&speed),
            Coordinate::Free(Free {
                force: Forcing::Controller(Controller {
                    p_max,
                    ..reference_controller(&command, &p)
                }),
                inertia: 0.0,
                start: [20.0 * DEG, 0.0],
            }),
        ],
        0.3,
        2000.0,
        &opts,
    );
    let theta = run.coords.iter().map(|q| q.theta[0] / DEG).collect();
    let pressure = Recorded::of(&run, "p_ram", 1.0).values;
    (theta, pressure, run)
}

/// How a step went: the angle before it, the peak after it, when it last was
/// more than 0.05° from 25°, and the span and mean of its last 50 ms.
struct Step {
    before: f64,
    peak: f64,
    settle: f64,
    lo: f64,
    hi: f64,
    mean: f64,
}

fn step_figures(theta: &[f64]) -> Step {
    let rate = 2000.0;
    let after = &theta[(0.1 * rate) as usize..];
    let tail = &theta[(0.25 * rate) as usize..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    Step {
        before: theta[(0.099 * rate) as usize],
        peak: after.iter().copied().fold(f64::MIN, f64::max),
        settle: (0..after.len())
            .rev()
            .find(|&k| (after[k] - 25.0).abs() > 0.05)
            .map_or(0.0, |k| (k + 1) as f64 / rate),
        lo,
        hi,
        mean: tail.iter().sum::<f64>() / tail.len() as f64,
    }
}

#[test]
fn a_yoke_step_settles_without_sustained_oscillation() {
    let (theta, _, run) = yoke_step(reference().PmaxH);
    let Step {
        before,
        peak,
        settle,
        lo,
        hi,
        mean,
    } = step_figures(&theta);
    eprintln!(
        "step 20° → 25° at 0.1 s: {before:.4}° before, peak {peak:.4}°, within 0.05° of 25° after {:.1} ms, last 50 ms {lo:.4}° to {hi:.4}° (mean {mean:.4}°); {:?}",
        settle * 1e3,
        run.stats
    );
    assert!(
        (before - 20.0).abs() < 0.05,
        "the yoke holds 20° before the step: {before}°"
    );
    assert!(
        peak < 25.0 + 0.2 * 5.0,
        "overshoot above 20 % of the step: {peak}°"
    );
    assert!(
        settle < 0.1,
        "still outside 0.05° of the command {settle} s after the step"
    );
    // What is left is the pump's own ripple forcing the yoke, not a limit cycle.
    assert!(
        hi - lo < 0.05 && (mean - 25.0).abs() < 0.01,
        "the last 50 ms span {lo}° to {hi}°, mean {mean}°"
    );
}

/// With a supply just above what holds 25° (about 8.4 MPa) the valve saturates
/// through the step: the pressure never passes the supply, and with the integral
/// held while it does, the yoke arrives with a quarter of the unsaturated
/// overshoot (0.28° against 0.92°) and settles as fast.
#[test]
fn a_saturated_valve_does_not_wind_up() {
    let supply = 9.0e6;
    let (theta, pressure, _) = yoke_step(supply);
    let Step {
        peak, settle, mean, ..
    } = step_figures(&theta);
    let highest = pressure.iter().copied().fold(f64::MIN, f64::max);
    eprintln!(
        "supply {supply:e} Pa: highest ram pressure {highest:.4e} Pa, peak {peak:.4}°, within 0.05° of 25° after {:.1} ms, mean of the last 50 ms {mean:.4}°",
        settle * 1e3
    );
    assert!(highest <= supply * (1.0 + 1e-6), "the ram saw {highest} Pa");
    assert!(peak < 25.5, "overshoot: {peak}°");
    assert!(
        settle < 0.1,
        "still outside 0.05° of the command {settle} s after the step"
    );
    assert!((mean - 25.0).abs() < 0.01, "the yoke ends at {mean}°");
}

/// A free shaft with the ports closed (a discharge coefficient of 1e-12, a leakage
/// gap of 0.1 µm, an oil of negligible viscosity and no air), no friction and no gravity is a
/// conservative system: its kinetic energy and the oil's compression energy trade
/// against each other and their sum stays.
#[test]
fn a_free_shaft_on_sealed_cylinders_keeps_its_energy() {
    let index = |name: &str| {
        generated::PARAMS
            .iter()
            .position(|p| p.name == name)
            .unwrap()
    };
    let overrides = bentaxis::model::params::Overrides {
        values: vec![
            (index("Cd"), 1e-12),
            (index("h_leak"), 1e-7),
            // Oil at 1200 K: by the seed's law 8e-15 m^2/s.
            (index("T_oil"), 1200.0),
            (index("g"), 0.0),
            // The pure liquid, started high enough (the suction side at 10 MPa, not
            // 1.4) that no cylinder's swing reaches the vapour pressure: the law below
            // is the liquid's.
            (index("air_content"), 0.0),
            (index("p_suction"), 10e6),
        ],
        members: vec![],
    };
    let p = bentaxis::model::params::load_with(None, &overrides, |_| {}).unwrap();
    let yoke = Drive::constant(30.0, DEG);
    let opts = Options {
        rtol: 1e-9,
        friction: false,
        ..Options::default()
    };
    let run = run(
        &p,
        vec![
            Coordinate::Free(Free {
                force: Forcing::Law(std::sync::Arc::new(|_, _| 0.0)),
                inertia: 0.0,
                start: [0.3, 2.0],
            }),
            Coordinate::Position(&yoke),
        ],
        1.0,
        2000.0,
        &opts,
    );
    let cols = |name: &str| -> Vec<usize> {
        (0..run.columns.len())
            .filter(|&c| OUTPUTS[run.columns[c].output].name == name)
            .collect()
    };
    let pressures = cols("p_cyl");
    // The cylinders' volumes follow from the motion alone.
    let volume = |k: usize, i: usize| scalar(output(&p, "v_cyl", &run.coords[k], i + 1));
    let v0: Vec<f64> = (0..pressures.len()).map(|i| volume(0, i)).collect();
    let p0: Vec<f64> = pressures.iter().map(|&c| run.values[0][c]).collect();
    // A sealed cylinder of constant bulk modulus: p = p0 − B ln(V/V0), and the
    // work done on its oil is −∫p dV.
    let oil = |k: usize| -> f64 {
        (0..pressures.len())
            .map(|i| {
                let v = volume(k, i);
                -(p0[i] * (v - v0[i]) - p.B * (v * (v / v0[i]).ln() - v + v0[i]))
            })
            .sum()
    };
    let total = |k: usize| run.kinetic[k] + oil(k);
    let mut sealed = 0.0_f64;
    for k in 0..run.time.len() {
        for (i, &c) in pressures.iter().enumerate() {
            let formula = p0[i] - p.B * (volume(k, i) / v0[i]).ln();
            sealed = sealed.max((run.values[k][c] - formula).abs() / p0[i]);
        }
    }
    eprintln!("the cylinders' pressures follow the sealed law to {sealed:.3e} of their start");
    let e0 = total(0);
    let (mut drift, mut swing) = (0.0_f64, 0.0_f64);
    for k in 0..run.time.len() {
        drift = drift.max((total(k) - e0).abs());
        swing = swing.max((run.kinetic[k] - run.kinetic[0]).abs());
    }
    eprintln!(
        "kinetic {:.4e} J at the start, swinging by {swing:.4e} J; total drifts by {drift:.3e} J over 1 s; {:?}",
        run.kinetic[0], run.stats
    );
    // The start's pressures push the shaft: about 2 J change hands between the
    // motion and the oil, a hundred times the start's kinetic energy.
    assert!(
        swing > 10.0 * run.kinetic[0],
        "the oil and the motion trade energy"
    );
    // The integrator holds each pressure to the sealed law within 1e-5 (rtol 1e-9
    // over 38 000 steps); the energy is held as well as the pressures are.
    assert!(
        sealed < 1e-5,
        "the pressures leave the sealed law by {sealed:e}"
    );
    assert!(
        drift < 1e-4 * swing,
        "the energy drifts by {drift:e} J of {swing:e} J exchanged"
    );
}

/// The generator's `read_by_mechanics` holds: moving a hydraulic state the mechanics do
/// not read (a cylinder's oil volume W) leaves every free coordinate's acceleration as
/// it was, to the friction's tolerance, while moving one they read (a cylinder's
/// pressure) changes it. The free coordinates' difference Jacobian skips the first kind.
#[test]
fn a_state_the_mechanics_do_not_read_moves_no_acceleration() {
    let p = bentaxis::model::params::reference();
    let speed = Drive::constant(1500.0, RPM);
    let yoke = Drive::constant(30.0, DEG);
    let torque = |_: f64, _: &generated::Coords| -100.0;
    let mut sys = bentaxis::physics::hydraulics::System::with_coordinates(
        &p,
        vec![
            Coordinate::Free(Free {
                force: Forcing::Law(std::sync::Arc::new(torque)),
                inertia: 1.0,
                start: [0.0, speed.at(0.0).v],
            }),
            Coordinate::Position(&yoke),
        ],
        Externs::for_model(&p),
    )
    .unwrap();
    sys.friction = true;
    let x = sys.initial();
    let (n, f0) = (sys.len, sys.free_offset);
    let accelerations = |x: &[f64]| {
        let mut dx = vec![0.0; n];
        sys.rhs(1e-3, x, &mut dx);
        dx[f0..].to_vec()
    };
    let base = accelerations(&x);
    let scale = base.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut read = 0;
    for (c, &mechanical) in sys.mechanical().iter().enumerate() {
        // A tenth of the state, or of a cylinder's volume for a state at zero (W).
        let mut moved = x.clone();
        moved[c] = x[c] + if x[c] == 0.0 { 1e-5 } else { 0.1 * x[c].abs() };
        let change = accelerations(&moved)
            .iter()
            .zip(&base)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        if mechanical {
            read += 1;
        } else {
            assert!(
                change <= 1e-9 * scale,
                "state {c}, which the mechanics do not read, moves the accelerations by {change:e} (of {scale:e})"
            );
        }
    }
    assert!(read > 0 && read < f0, "{read} of {f0} states read");
    // A cylinder's pressure (the first state of the first member) is read, and moves them.
    let mut moved = x.clone();
    moved[0] *= 1.5;
    let change = accelerations(&moved)
        .iter()
        .zip(&base)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        change > 1e-6 * scale,
        "a pressure moves the accelerations: {change:e}"
    );
}

/// Two systems with friction at 1500 rpm and the `yoke`'s angle: a free shaft under
/// −100 N·m with 1 kg·m² of drive line and the yoke prescribed, and the same shaft with
/// a free yoke under −2e4 N·m (whose rods' moving spin constraint the accelerations
/// iterate on too).
fn shafts_with_friction<'a>(
    p: &'a Params,
    yoke: &'a Drive,
) -> impl Iterator<Item = bentaxis::physics::hydraulics::System<'a>> {
    let speed = Drive::constant(1500.0, RPM);
    // A coordinate under a constant drive force.
    let free = |start: [f64; 2], inertia: f64, force: f64| {
        Coordinate::Free(Free {
            force: Forcing::Law(std::sync::Arc::new(move |_: f64, _: &generated::Coords| {
                force
            })),
            inertia,
            start,
        })
    };
    let shaft = || free([0.0, speed.at(0.0).v], 1.0, -100.0);
    let setups = [
        vec![shaft(), Coordinate::Position(yoke)],
        vec![shaft(), free([yoke.at(0.0).v, 0.0], 0.0, -2.0e4)],
    ];
    setups.into_iter().map(move |coordinates| {
        let mut sys = bentaxis::physics::hydraulics::System::with_coordinates(
            p,
            coordinates,
            Externs::for_model(p),
        )
        .expect("the reference pump");
        sys.friction = true;
        sys
    })
}

/// The accelerations stop where what is left of their iteration's error, from the
/// rate at which the friction's changes fall, is within their tolerance: warm started
/// from the reactions at a nearby state, as the integrator's Newton iterations start
/// them, the accelerations at the integrator's tolerance (`tolerance_for(1e-6)`) are
/// within it of those converged to the strictest, relative to the largest, at states
/// around the start of a free shaft with friction, and of a free shaft and a free yoke.
#[test]
fn the_accelerations_stop_within_their_tolerance() {
    let p = bentaxis::model::params::reference();
    let yoke = Drive::constant(30.0, DEG);
    let tolerance = bentaxis::physics::dynamics::tolerance_for(1e-6);
    for mut sys in shafts_with_friction(&p, &yoke) {
        let x0 = sys.initial();
        let n = sys.len;
        let (_, angle) = sys.free().next().expect("a free shaft");
        let accelerations = |sys: &bentaxis::physics::hydraulics::System, t: f64, x: &[f64]| {
            let mut dx = vec![0.0; n];
            sys.rhs(t, x, &mut dx);
            sys.free().map(|(_, at)| dx[at + 1]).collect::<Vec<f64>>()
        };
        let mut rng = Rng::new(5);
        let mut worst = 0.0_f64;
        for _ in 0..6 {
            let t = rng.between(0.0, 2e-3);
            let mut x: Vec<f64> = x0.iter().map(|v| v * rng.between(0.9, 1.1)).collect();
            // The shaft's angle starts at 0, which the factors leave.
            x[angle] += rng.between(0.0, std::f64::consts::TAU);
            sys.forget_reactions();
            sys.tolerance = bentaxis::physics::dynamics::ACCELERATION_TOLERANCE;
            let strict = accelerations(&sys, t, &x);
            let scale = strict.iter().fold(1.0_f64, |m, a| m.max(a.abs()));
            // From a Newton update's size to far beyond a step's, where three
            // reaction solves are needed.
            for nearby in [1e-7, 1e-5, 1e-3, 0.1] {
                let near: Vec<f64> = x
                    .iter()
                    .map(|v| v * (1.0 + nearby * rng.between(-1.0, 1.0)))
                    .collect();
                sys.tolerance = tolerance;
                accelerations(&sys, t, &near);
                let loose = accelerations(&sys, t, &x);
                for (a, b) in loose.iter().zip(&strict) {
                    worst = worst.max((a - b).abs() / scale);
                }
            }
        }
        assert!(
            worst <= tolerance,
            "the accelerations are {worst:e} from the converged ones, relative"
        );
    }
}

/// The free coordinates' Jacobian entries (the rows of their rates, the columns of
/// their states) against central differences of the rates solved to the strictest
/// tolerance, at states around the start of a free shaft with friction, and of a
/// free shaft and a free yoke (whose rods' moving spin constraint the accelerations
/// iterate on too). The worst entry is 1.5e-3 of its row's largest term (3.5e-3 when
/// each difference converged its accelerations afresh; 4e-2 with one solve of the
/// equations of motion from the converged reactions, which leaves out how the
/// friction follows the state): two digits are what the integrator's Newton
/// iterations need.
#[test]
fn the_free_jacobian_matches_differences_of_converged_rates() {
    let p = bentaxis::model::params::reference();
    let yoke = Drive::constant(30.0, DEG);
    for mut sys in shafts_with_friction(&p, &yoke) {
        let x0 = sys.initial();
        let (n, f0) = (sys.len, sys.free_offset);
        let mut rng = Rng::new(11);
        for _ in 0..4 {
            let t = rng.between(0.0, 2e-3);
            let x: Vec<f64> = x0.iter().map(|v| v * rng.between(0.9, 1.1)).collect();
            sys.tolerance = bentaxis::physics::dynamics::tolerance_for(1e-6);
            let j = sys.jacobian(t, &x);
            sys.tolerance = bentaxis::physics::dynamics::ACCELERATION_TOLERANCE;
            let rates = |x: &[f64]| {
                let mut dx = vec![0.0; n];
                sys.rhs(t, x, &mut dx);
                dx
            };
            for c in 0..n {
                let h = 1e-4 * x[c].abs().max(if c < f0 { 1e-6 } else { 1.0 });
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[c] += h;
                xm[c] -= h;
                let (fp, fm) = (rates(&xp), rates(&xm));
                for r in f0..n {
                    let fd = (fp[r] - fm[r]) / (2.0 * h);
                    // Each entry against the row's largest term over a state's size.
                    let scale = (0..n)
                        .map(|k| (j[r * n + k] * x[k].abs().max(1e-6)).abs())
                        .fold(f64::MIN_POSITIVE, f64::max);
                    let err = (j[r * n + c] - fd).abs() * x[c].abs().max(1e-6) / scale;
                    assert!(
                        err <= 1e-2,
                        "J[{r}][{c}] = {} but differences give {fd} ({err:e} of the row)",
                        j[r * n + c]
                    );
                }
            }
        }
    }
}
