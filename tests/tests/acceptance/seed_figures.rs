//! At 1500 rpm and a 30° yoke, the angular velocities and accelerations of the first
//! intermediate shaft and both crosses match the seed's Figures 4-1 to 4-11. The
//! reference values are MODEL_NOTES §2: the seed's printed ranges, and a SymPy
//! transcription of the same definitions.

use bentaxis_tests::{RPM, motion, reference};
use generated::Coords;

/// The range of `f` over one revolution, finely sampled.
fn range(f: impl Fn(&Coords) -> f64) -> (f64, f64) {
    let w = 1500.0 * RPM;
    (0..7200)
        .map(|k| {
            let phi = std::f64::consts::TAU * k as f64 / 7200.0;
            f(&Coords {
                phi: [phi, w, 0.0],
                theta: [30f64.to_radians(), 0.0, 0.0],
            })
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// Checks a range against the recomputed reference to 0.05 %, and against the seed's
/// printed figure to 0.5 % where it printed one.
#[track_caller]
fn check(what: &str, got: (f64, f64), recomputed: (f64, f64), seed: Option<(f64, f64)>) {
    let scale = recomputed.0.abs().max(recomputed.1.abs());
    for (g, r) in [(got.0, recomputed.0), (got.1, recomputed.1)] {
        assert!(
            (g - r).abs() <= 5e-4 * scale,
            "{what}: got {got:?}, recomputed {recomputed:?}"
        );
    }
    if let Some(s) = seed {
        for (g, r) in [(got.0, s.0), (got.1, s.1)] {
            assert!(
                (g - r).abs() <= 5e-3 * scale,
                "{what}: got {got:?}, the seed prints {s:?}"
            );
        }
    }
}

#[test]
fn intermediate_shaft_figures_4_1_to_4_3() {
    let p = reference();
    let m = |q: &Coords| motion(&p, "intermediate_shaft_1", q, 0);
    check(
        "spin rate (rpm)",
        range(|q| m(q).omega_body[2] / RPM),
        (1448.9, 1552.9),
        Some((1449.0, 1553.0)),
    );
    check(
        "alpha a2",
        range(|q| m(q).alpha[1]),
        (-443.4, 443.4),
        Some((-442.0, 442.0)),
    );
    check(
        "alpha a3",
        range(|q| m(q).alpha[2]),
        (-1654.8, 1654.8),
        Some((-1650.0, 1650.0)),
    );
}

#[test]
fn first_cross_figures_4_4_to_4_8() {
    let p = reference();
    let m = |q: &Coords| motion(&p, "cross_1", q, 0);
    check(
        "omega a1 (rpm)",
        range(|q| m(q).omega[0] / RPM),
        (-194.1, 194.1),
        Some((-194.0, 194.0)),
    );
    check(
        "omega a2 (rpm)",
        range(|q| m(q).omega[1] / RPM),
        (-401.9, 0.0),
        Some((-402.0, 0.0)),
    );
    check(
        "omega a3 (rpm)",
        range(|q| m(q).omega[2] / RPM),
        (1500.0, 1500.0),
        Some((1500.0, 1500.0)),
    );
    check(
        "alpha a1",
        range(|q| m(q).alpha[0]),
        (-6168.5, 6611.4),
        None,
    );
    check(
        "alpha a2",
        range(|q| m(q).alpha[1]),
        (-6619.3, 6619.3),
        Some((-6600.0, 6600.0)),
    );
    let (lo, hi) = range(|q| m(q).alpha[2]);
    assert!(
        lo.abs() < 1e-6 && hi.abs() < 1e-6,
        "no a3 component: {lo} … {hi}"
    );
}

#[test]
fn second_cross_figures_4_9_to_4_11() {
    let p = reference();
    let m = |q: &Coords| motion(&p, "cross_2", q, 0);
    check(
        "omega a2 (rpm)",
        range(|q| m(q).omega[1] / RPM),
        (-750.0, -401.9),
        Some((-750.0, -402.0)),
    );
    check(
        "omega a3 (rpm)",
        range(|q| m(q).omega[2] / RPM),
        (1299.0, 1500.0),
        Some((1299.0, 1499.0)),
    );
    // The seed: the first cross's a1 component "is canceled out by that of the second".
    let c1 = |q: &Coords| motion(&p, "cross_1", q, 0).omega[0];
    let (lo, hi) = range(|q| m(q).omega[0] + c1(q));
    assert!(
        lo.abs() < 1e-9 && hi.abs() < 1e-9,
        "a1 components cancel: {lo} … {hi}"
    );
}

#[test]
fn barrel_turns_with_the_main_shaft() {
    let p = reference();
    let (lo, hi) = range(|q| motion(&p, "barrel", q, 0).omega_body[2] / RPM);
    assert!(
        (lo - 1500.0).abs() < 1e-9 && (hi - 1500.0).abs() < 1e-9,
        "{lo} … {hi}"
    );
}

/// The seed's lines at 25, 200 and 250 Hz (shaft orders 1, 8 and 10 at 1500 rpm) at
/// the yoke pins and the ram are its notebook's, not the pump's (MODEL_NOTES §8): the
/// yoke's balance there adds every piston's pressure force at piston 1's moment arm.
/// Here, from one run of the symmetric pump (sides held, started periodic), the
/// moment of the nine pressure forces about the yoke's axis K: each at its own piston
/// it has orders 9k only; every one at piston 1's, as the notebook writes it, it
/// gains order 1 (the ~23 kN resultant turning with the barrel) and splits order 9
/// into 8 and 10 (the pistons' ninth-order ripple turning with the barrel).
#[test]
fn the_seeds_order_one_and_nine_plus_minus_one_lines_come_from_one_moment_arm() {
    use bentaxis::model::drive::Drives;
    use bentaxis::physics::hydraulics::Externs;
    use bentaxis::run::simulate::{Options, Start, simulate};
    let p = bentaxis::model::params::load_with(None, &Default::default(), |p| {
        p.p_discharge = 25e6;
        p.p_suction = 1.5e6;
    })
    .unwrap();
    let opts = Options {
        friction: false,
        start: Start::Periodic,
        ..Options::default()
    };
    let drives = Drives::parse("1500", "30").unwrap();
    let r = simulate(
        &p,
        &drives,
        0.12,
        10_000.0,
        &opts,
        Externs::for_model(&p),
        &|_| {},
    )
    .unwrap();
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let k = [0.0, 0.0, p.Lis + p.Ry];
    let pressure: Vec<usize> = (1..=9)
        .map(|i| r.column(&format!("p_cyl_{i}_pa")).unwrap())
        .collect();
    let (mut own, mut first) = (Vec::new(), Vec::new());
    for (row, q) in r.values.iter().zip(&r.coords) {
        let (mut m_own, mut m_first) = (0.0, 0.0);
        let at = |i: usize| {
            let face = motion(&p, "piston", q, i);
            let d3 = face.rotation[2];
            let r_cg = face.r_cg;
            ([r_cg[0] - k[0], r_cg[1] - k[1], r_cg[2] - k[2]], d3)
        };
        let (arm_1, _) = at(1);
        for (i, &c) in pressure.iter().enumerate() {
            let (arm, d3) = at(i + 1);
            let f = -(row[c] - p.p_case) * p.Ac;
            let force = [f * d3[0], f * d3[1], f * d3[2]];
            m_own += cross(arm, force)[0];
            m_first += cross(arm_1, force)[0];
        }
        own.push(m_own);
        first.push(m_first);
    }
    let phi: Vec<f64> = r.coords.iter().map(|q| q.phi[0]).collect();
    let rev = bentaxis::analysis::spectrum::revolutions(&phi, 1).unwrap();
    let lines = |x: &[f64]| {
        bentaxis::analysis::spectrum::harmonics(
            &r.time,
            &phi,
            x,
            &rev,
            12,
            bentaxis::analysis::spectrum::Window::Rectangular,
        )
        .iter()
        .map(|h| h.amplitude)
        .collect::<Vec<f64>>()
    };
    let (own, first) = (lines(&own), lines(&first));
    // Measured: each at its own piston, mean 62.5 N·m, order 9 31.9, orders 1, 8 and
    // 10 at most 4.4e-3 (the periodic start's residual); all at piston 1's, order 1
    // 1097 N·m, orders 8 and 10 62.2 each, and orders 0 and 9 gone, as the seed's
    // ram, which lacks the 225 Hz line.
    for k in [1, 8, 10] {
        assert!(
            own[k] < 1e-3 * own[9],
            "own arms, order {k}: {} of {}",
            own[k],
            own[9]
        );
        assert!(
            first[k] > 1.5 * own[9],
            "piston 1's arm, order {k}: {}",
            first[k]
        );
    }
    assert!(
        first[1] > 10.0 * own[9],
        "order 1 {} against 9 {}",
        first[1],
        own[9]
    );
    assert!(
        first[9] < 1e-3 * own[9],
        "piston 1's arm keeps order 9: {}",
        first[9]
    );
}
