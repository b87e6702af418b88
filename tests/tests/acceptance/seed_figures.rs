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
