//! Free coordinates (issue 6) end to end: the motion that a prescribed run's drive
//! forces produce, fed back to a free run, is the prescribed motion.

use bentaxis::drive::Drive;
use bentaxis::dynamics::{Coordinate, Free};
use bentaxis::hydraulics::Externs;
use bentaxis::kinematics::{DEG, RPM};
use bentaxis::simulate::{Options, Run, simulate_coordinates};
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
        Externs::for_model(p).unwrap(),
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
        400_000.0,
        &opts,
    );
    let torque = Recorded::of(&prescribed, "t_input", 1.0);
    let ram = Recorded::of(&prescribed, "p_ram", p.ARAM);
    // The drive line: an electric motor's rotor, 0.05 kg·m², five times the pump's
    // own inertia about the shaft. Without it the recorded torque's interpolation
    // across the port transitions leaves 2.2e-6 rad after a revolution.
    let free = run(
        &p,
        vec![
            Coordinate::Free(Free {
                force: Box::new(|t, _| torque.at(t)),
                inertia: 0.05,
                start: [0.0, 1500.0 * RPM],
            }),
            Coordinate::Free(Free {
                force: Box::new(|t, _| ram.at(t)),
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
        let r = &prescribed.coords[400 * k];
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
