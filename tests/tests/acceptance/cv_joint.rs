//! An imperfect CV joint (issue 15): a phasing error of the crosses' yokes on the
//! intermediate shafts and unequal cross angles, against the closed form of two
//! cardan joints in series.

use bentaxis::model::drive::Drives;
use bentaxis::model::params::load_with;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, Run, Start, simulate};
use generated::{Coords, Params};

const THETA_DEG: f64 = 30.0;
const W: f64 = 1500.0 * std::f64::consts::TAU / 60.0;

fn pump(phase_error: f64, offset: f64) -> Params {
    load_with(None, &Default::default(), |p| {
        p.cv_phase_error = phase_error;
        p.cv_offset = offset;
        p.p_discharge = 25e6;
        p.p_suction = 1.5e6;
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The barrel's angle by the two joints' closed forms, written afresh: the first
/// joint at the angle beta1 between the input shaft and the intermediate shafts
/// (from where the crosses' centres lie), tan(delta) = tan(phi) cos(beta1); the
/// second, its yoke turned by psi, tan(phi_b) = tan(delta + psi) / cos(theta - beta1).
fn barrel_angle(p: &Params, phi: f64, theta: f64) -> f64 {
    let ry2 = p.Ry + p.cv_offset;
    let beta1 = (ry2 * theta.sin()).atan2(p.Ry + ry2 * theta.cos());
    let delta = (phi.sin() * beta1.cos()).atan2(phi.cos());
    let a = delta + p.cv_phase_error;
    a.sin().atan2(a.cos() * (theta - beta1).cos())
}

fn at(phi: f64) -> Coords {
    Coords::from_values(&[[phi, W, 0.0], [THETA_DEG.to_radians(), 0.0, 0.0]])
}

/// The barrel's frame is Tz(phi_b) Tx(theta) with phi_b the closed form's, and its
/// spin is the closed form's rate, for a phasing error and unequal angles together;
/// the reference pump's barrel turns with the shaft.
#[test]
fn the_barrel_turns_as_two_cardan_joints_in_series() {
    let p = pump(1f64.to_radians(), 0.5e-3);
    let theta = THETA_DEG.to_radians();
    let mut lead = 0.0_f64;
    for k in 0..360 {
        let phi = k as f64 * std::f64::consts::TAU / 360.0;
        let b = generated::body_barrel(&p, &at(phi));
        let pb = barrel_angle(&p, phi, theta);
        let (s, c) = pb.sin_cos();
        let want = [
            [c, s * theta.cos(), s * theta.sin()],
            [-s, c * theta.cos(), c * theta.sin()],
        ];
        for (row, w) in b.rotation.iter().zip(&want) {
            for (x, y) in row.iter().zip(w) {
                assert!(
                    (x - y).abs() < 1e-12,
                    "at {k} deg: {:?} against {want:?}",
                    b.rotation
                );
            }
        }
        // The spin about d3 is d(phi_b)/dt, by central differences of the closed form.
        let h = 1e-6;
        let rate = (barrel_angle(&p, phi + h, theta) - barrel_angle(&p, phi - h, theta))
            .rem_euclid(std::f64::consts::TAU)
            / (2.0 * h)
            * W;
        let d3 = b.rotation[2];
        let spin: f64 = (0..3).map(|j| b.omega[j] * d3[j]).sum();
        assert!((spin - rate).abs() < 1e-6 * W, "spin {spin} against {rate}");
        lead = lead.max((pb - phi).sin().abs());
    }
    assert!(
        lead > 0.5 * 1f64.to_radians(),
        "the barrel leads by {lead} rad"
    );
    let reference = bentaxis::model::params::reference();
    for k in 0..36 {
        let b = generated::body_barrel(&reference, &at(k as f64 * 0.17));
        let phi = k as f64 * 0.17;
        assert!((b.rotation[0][0] - phi.cos()).abs() < 1e-15);
    }
}

/// The input torque's shaft order 2, as a complex line.
fn order_2(r: &Run) -> (f64, f64) {
    let analysis = bentaxis::analysis::summary::Analysis {
        skip: 1,
        ..Default::default()
    };
    let (_, table) = bentaxis::analysis::summary::column_harmonics(r, &analysis).unwrap();
    let h = &table[r.column("t_input_nm").unwrap()][2];
    (h.amplitude * h.phase.cos(), h.amplitude * h.phase.sin())
}

fn run(p: &Params) -> Run {
    let opts = Options {
        friction: false,
        start: Start::Periodic,
        ..Options::default()
    };
    let drives = Drives::parse("1500", &THETA_DEG.to_string()).unwrap();
    simulate(
        p,
        &drives,
        0.12,
        10_000.0,
        &opts,
        Externs::for_model(p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// A phasing error psi makes the barrel waver about the shaft at order 2 by
/// (beta^2 / 2) sin(psi) for small angles (beta = theta / 2 each), which the barrel's
/// spin shows; the input torque's order 2 moves in proportion to the error.
#[test]
fn a_phasing_error_raises_order_two_as_the_closed_form_says() {
    let psi = 1f64.to_radians();
    let p = pump(psi, 0.0);
    let theta = THETA_DEG.to_radians();
    // The spin's order 2 over one revolution, from the generated kinematics.
    let n = 720;
    let (mut re, mut im) = (0.0, 0.0);
    for k in 0..n {
        let phi = k as f64 * std::f64::consts::TAU / n as f64;
        let b = generated::body_barrel(&p, &at(phi));
        let spin: f64 = (0..3).map(|j| b.omega[j] * b.rotation[2][j]).sum();
        re += spin * (2.0 * phi).cos() * 2.0 / n as f64;
        im += spin * (2.0 * phi).sin() * 2.0 / n as f64;
    }
    let ripple = (re * re + im * im).sqrt();
    let beta = theta / 2.0;
    let want = 2.0 * W * beta * beta / 2.0 * psi.sin();
    assert!(
        (ripple - want).abs() < 0.03 * want,
        "the barrel's spin at order 2: {ripple} rad/s against {want}"
    );
    let base = order_2(&run(&pump(0.0, 0.0)));
    let one = order_2(&run(&p));
    let two = order_2(&run(&pump(2.0 * psi, 0.0)));
    let d1 = ((one.0 - base.0).powi(2) + (one.1 - base.1).powi(2)).sqrt();
    let d2 = ((two.0 - base.0).powi(2) + (two.1 - base.1).powi(2)).sqrt();
    let nominal = (base.0.powi(2) + base.1.powi(2)).sqrt();
    assert!(
        d1 > 3.0 * nominal,
        "order 2 moves by {d1} N·m from {nominal}"
    );
    assert!(
        (d2 / d1 - 2.0).abs() < 0.02,
        "twice the error moves it {} times as far",
        d2 / d1
    );
}
