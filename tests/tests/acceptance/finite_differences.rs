//! Every generated velocity and acceleration agrees with central finite differences
//! of the generated positions and rotations, to 1e-6 relative, at random states with
//! a moving yoke. Differences are Richardson-extrapolated so that their own error is
//! far below the tolerance.

use bentaxis_tests::*;
use generated::{BODIES, BodyMotion, Coords, FAMILIES, Params};

const TOL: f64 = 1e-6;

/// The coordinates a time `t` after a state, along constant accelerations.
fn advance(q: &Coords, t: f64) -> Coords {
    let step = |c: [f64; 3]| [c[0] + c[1] * t + 0.5 * c[2] * t * t, c[1] + c[2] * t, c[2]];
    Coords {
        phi: step(q.phi),
        theta: step(q.theta),
    }
}

/// d/dt of `f` at `q`, by Richardson-extrapolated central differences.
fn ddt<const K: usize>(q: &Coords, f: impl Fn(&Coords) -> [f64; K]) -> [f64; K] {
    let central = |h: f64| {
        let (a, b) = (f(&advance(q, h)), f(&advance(q, -h)));
        let mut d = [0.0; K];
        for k in 0..K {
            d[k] = (a[k] - b[k]) / (2.0 * h);
        }
        d
    };
    let (d1, d2) = (central(2e-6), central(1e-6));
    let mut d = [0.0; K];
    for k in 0..K {
        d[k] = (4.0 * d2[k] - d1[k]) / 3.0;
    }
    d
}

fn flat(t: &[[f64; 3]; 3]) -> [f64; 9] {
    let mut out = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            out[3 * r + c] = t[r][c];
        }
    }
    out
}

fn random_state(rng: &mut Rng, p: &Params) -> Coords {
    Coords {
        phi: [
            rng.between(0.0, 6.3),
            rng.between(50.0, 400.0),
            rng.between(-1e4, 1e4),
        ],
        theta: [
            rng.between(p.theta_min + 0.02, p.theta_max - 0.02),
            rng.between(-20.0, 20.0),
            rng.between(-2e3, 2e3),
        ],
    }
}

fn check_body(p: &Params, name: &str, i: usize, q: &Coords) {
    let m = |q: &Coords| motion(p, name, q, i);
    let now: BodyMotion = m(q);
    let what = |s: &str| format!("{name}[{i}] {s} at {q:?}");
    // Angular velocity from skew(ω) = T·dTᵀ/dt.
    let dt = ddt(q, |q| flat(&m(q).rotation));
    let t = now.rotation;
    let w = |r: usize, c: usize| (0..3).map(|k| t[r][k] * dt[3 * c + k]).sum::<f64>();
    let omega_body_fd = [w(2, 1), w(0, 2), w(1, 0)];
    let omega_scale = 1.0;
    assert_close(
        now.omega_body,
        omega_body_fd,
        TOL,
        omega_scale,
        &what("omega_body"),
    );
    assert_close(
        now.omega,
        transpose_times(&t, omega_body_fd),
        TOL,
        omega_scale,
        &what("omega"),
    );
    assert_close(
        now.alpha,
        ddt(q, |q| m(q).omega),
        TOL,
        100.0,
        &what("alpha"),
    );
    assert_close(
        now.alpha_body,
        times(&t, now.alpha),
        1e-12,
        100.0,
        &what("alpha_body"),
    );
    assert_close(now.v_cg, ddt(q, |q| m(q).r_cg), TOL, 1e-3, &what("v_cg"));
    assert_close(now.a_cg, ddt(q, |q| m(q).v_cg), TOL, 0.1, &what("a_cg"));
    assert_close(
        now.v_cg_body,
        times(&t, now.v_cg),
        1e-12,
        1e-3,
        &what("v_cg_body"),
    );
    assert_close(
        now.a_cg_body,
        times(&t, now.a_cg),
        1e-12,
        0.1,
        &what("a_cg_body"),
    );
}

#[test]
fn body_motion_matches_finite_differences() {
    let p = reference();
    let mut rng = Rng::new(2024);
    let n = (FAMILIES[0].bounds)(&p).1 as usize;
    for _ in 0..40 {
        let q = random_state(&mut rng, &p);
        for b in &BODIES {
            let members: Vec<usize> = match b.family {
                Some(_) => (1..=n).collect(),
                None => vec![0],
            };
            for i in members {
                check_body(&p, b.name, i, &q);
            }
        }
    }
}

#[test]
fn piston_and_ram_rates_match_finite_differences() {
    let p = reference();
    let mut rng = Rng::new(77);
    for _ in 0..200 {
        let q = random_state(&mut rng, &p);
        let i = 1 + (rng.uniform() * 9.0) as usize;
        let s = |name: &str, q: &Coords| scalar(output(&p, name, q, i));
        let what = format!("piston {i} at {q:?}");
        let [fd] = ddt(&q, |q| [s("stroke", q)]);
        assert_close(
            [s("stroke_rate", &q), 0.0, 0.0],
            [fd, 0.0, 0.0],
            TOL,
            1e-3,
            &what,
        );
        let [fd] = ddt(&q, |q| [s("stroke_rate", q)]);
        assert_close(
            [s("stroke_accel", &q), 0.0, 0.0],
            [fd, 0.0, 0.0],
            TOL,
            1.0,
            &what,
        );
        // The velocity relative to the cylinder is -dz/dt along the cylinder's axis.
        let d3 = motion(&p, "piston", &q, i).rotation[2];
        let v_rel = vector(output(&p, "v_rel", &q, i));
        let [dz] = ddt(&q, |q| [s("stroke", q)]);
        assert_close(v_rel, d3.map(|c| -dz * c), TOL, 1e-3, &what);
        let x = |q: &Coords| scalar(output(&p, "x_ram", q, 0));
        let [fd] = ddt(&q, |q| [x(q)]);
        let v = scalar(output(&p, "ram_speed", &q, 0));
        assert_close([v, 0.0, 0.0], [fd, 0.0, 0.0], TOL, 1e-4, "ram speed");
    }
}
