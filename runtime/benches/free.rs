//! The cost of free coordinates: one revolution at 1500 rpm and 30° with the shaft
//! and the yoke prescribed (the baseline), with the shaft free under a drive line
//! (40.5 kg·m², no torque: it barely slows), and with the yoke held by its reference
//! controller as well; friction off and on. Each case runs once first and prints its
//! integrator figures.

use bentaxis::model::drive::{DEG, RPM};
use bentaxis::model::drive::{Drive, Law};
use bentaxis::model::params::reference;
use bentaxis::physics::dynamics::{Controller, Coordinate, Forcing, Free};
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, Stats, simulate_coordinates};
use bentaxis::study::scenario::Control;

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
    let shaft = || {
        Coordinate::Free(Free {
            force: Forcing::Law(std::sync::Arc::new(|t, q| torque.at(t, q.phi[1]))),
            inertia: 40.5,
            start: [0.0, 1500.0 * RPM],
        })
    };
    let c = Control::reference();
    let coordinates = match mode {
        Mode::Prescribed => vec![Coordinate::Rate(&speed), Coordinate::Position(&yoke)],
        Mode::FreeShaft => vec![shaft(), Coordinate::Position(&yoke)],
        Mode::FreeShaftAndYoke => vec![
            shaft(),
            Coordinate::Free(Free {
                force: Forcing::Controller(Controller {
                    command: &yoke,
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
    };
    let opts = Options {
        friction,
        ..Options::default()
    };
    let externs = Externs::for_model(&p);
    simulate_coordinates(&p, coordinates, 0.04, 10_000.0, &opts, externs, &|_| {})
        .expect("the case runs")
        .stats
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
