//! The cost of free coordinates: one revolution at 1500 rpm and 30° with the shaft
//! and the yoke prescribed (the baseline), with the shaft free under a drive line
//! (40.5 kg·m², no torque: it barely slows), and with the yoke held by its reference
//! controller as well; friction off and on. Each case runs once first and prints its
//! integrator figures. And one right-hand side of the last case (free shaft,
//! controlled yoke, friction on), what each of its integrator's evaluations costs:
//! the accelerations' iterates with a reaction solve each; and one Jacobian of it.

use bentaxis::model::drive::{DEG, RPM};
use bentaxis::model::drive::{Drive, Law};
use bentaxis::model::params::reference;
use bentaxis::physics::dynamics::{Controller, Coordinate, Forcing, Free};
use bentaxis::physics::hydraulics::{Externs, System};
use bentaxis::run::simulate::{Options, Stats, simulate_coordinates};
use bentaxis::study::scenario::Control;
use generated::Params;

#[derive(Clone, Copy, Debug)]
enum Mode {
    Prescribed,
    FreeShaft,
    FreeShaftAndYoke,
}

fn case(mode: Mode, friction: bool) -> Stats {
    let p = reference();
    let (speed, yoke) = (Drive::constant(1500.0, RPM), Drive::constant(30.0, DEG));
    let torque = Law::constant(0.0, 1.0);
    let coordinates = coordinates(&p, mode, &speed, &yoke, &torque);
    let opts = Options {
        friction,
        ..Options::default()
    };
    let externs = Externs::for_model(&p);
    simulate_coordinates(&p, coordinates, 0.04, 10_000.0, &opts, externs, &|_| {})
        .expect("the case runs")
        .stats
}

/// The coordinates of `mode`: the shaft under `torque` with the drive line's
/// inertia, the yoke at `yoke` or held there by the reference controller.
fn coordinates<'a>(
    p: &Params,
    mode: Mode,
    speed: &'a Drive,
    yoke: &'a Drive,
    torque: &'a Law,
) -> Vec<Coordinate<'a>> {
    let shaft = || {
        Coordinate::Free(Free {
            force: Forcing::Law(std::sync::Arc::new(move |t, q| torque.at(t, q.phi[1]))),
            inertia: 40.5,
            start: [0.0, 1500.0 * RPM],
        })
    };
    let c = Control::reference();
    match mode {
        Mode::Prescribed => vec![Coordinate::Rate(speed), Coordinate::Position(yoke)],
        Mode::FreeShaft => vec![shaft(), Coordinate::Position(yoke)],
        Mode::FreeShaftAndYoke => vec![
            shaft(),
            Coordinate::Free(Free {
                force: Forcing::Controller(Controller {
                    command: yoke,
                    kp: c.kp,
                    ki: c.ki,
                    kd: c.kd,
                    lag: c.lag,
                    area: p.ARAM,
                    p_max: p.PmaxH,
                }),
                inertia: 0.0,
                start: [30.0 * DEG, 0.0],
            }),
        ],
    }
}

const CASES: [(Mode, bool); 6] = [
    (Mode::Prescribed, false),
    (Mode::FreeShaft, false),
    (Mode::FreeShaftAndYoke, false),
    (Mode::Prescribed, true),
    (Mode::FreeShaft, true),
    (Mode::FreeShaftAndYoke, true),
];

fn main() {
    eprintln!(
        "{:<34} {:>7} {:>7} {:>9} {:>7}",
        "case (one revolution)", "steps", "rhs", "jacobian", "wall s"
    );
    for (mode, friction) in CASES {
        let s = case(mode, friction);
        eprintln!(
            "{:<34} {:>7} {:>7} {:>9} {:>7.3}",
            format!("{mode:?}, friction {friction}"),
            s.steps,
            s.rhs_evals,
            s.jacobian_evals,
            s.wall_time_s
        );
    }
    divan::main();
}

#[divan::bench(args = CASES, sample_count = 3, sample_size = 1)]
fn one_revolution(args: (Mode, bool)) {
    case(args.0, args.1);
}

/// The free shaft and controlled yoke, friction on, at the accelerations' tolerance
/// `simulate` sets for the default rtol, with the start's state and that state with
/// its pressures moved by a millionth: evaluated in turn, each evaluation's friction
/// starts from the other's, as the integrator's nearby evaluations start from each
/// other's.
fn with_free_shaft_and_yoke(f: impl FnOnce(&System, &[f64], &[f64])) {
    let p = reference();
    let (speed, yoke) = (Drive::constant(1500.0, RPM), Drive::constant(30.0, DEG));
    let torque = Law::constant(0.0, 1.0);
    let coordinates = coordinates(&p, Mode::FreeShaftAndYoke, &speed, &yoke, &torque);
    let mut sys =
        System::with_coordinates(&p, coordinates, Externs::for_model(&p)).expect("the free system");
    sys.tolerance = bentaxis::physics::dynamics::tolerance_for(Options::default().rtol);
    let x0 = sys.initial();
    let mut x1 = x0.clone();
    for v in &mut x1[..sys.free_offset] {
        *v *= 1.0 + 1e-6;
    }
    f(&sys, &x0, &x1);
}

/// One right-hand side of the free shaft and controlled yoke, friction on.
#[divan::bench]
fn one_rhs_free_shaft_and_yoke_with_friction(bencher: divan::Bencher) {
    with_free_shaft_and_yoke(|sys, x0, x1| {
        let mut dx = vec![0.0; x0.len()];
        let mut turn = false;
        bencher.bench_local(|| {
            turn = !turn;
            let x = if turn { x0 } else { x1 };
            sys.rhs(divan::black_box(0.0123), x, &mut dx);
            assert!(dx.iter().all(|v| v.is_finite()), "the rates are finite");
        });
    });
}

/// One Jacobian of the same: the hydraulics' generated blocks and the free
/// coordinates' difference columns, a right-hand side each.
#[divan::bench]
fn one_jacobian_free_shaft_and_yoke_with_friction(bencher: divan::Bencher) {
    with_free_shaft_and_yoke(|sys, x0, x1| {
        let mut turn = false;
        bencher.bench_local(|| {
            turn = !turn;
            let x = if turn { x0 } else { x1 };
            let j = sys.jacobian(divan::black_box(0.0123), x);
            assert!(j.iter().all(|v| v.is_finite()), "the Jacobian is finite");
        });
    });
}
