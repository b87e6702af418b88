//! The valve plate's film (3.167-3.189) and drag against quadratures written here
//! from the pressure fields and the shear, not from the model's closed forms.

use bentaxis_tests::*;
use generated::{Coords, LOADS, LoadValue, Params, Vars};

fn film(p: &Params, q: &Coords, vg: [f64; 2]) -> LoadValue {
    let l = LOADS.iter().find(|l| l.name == "film_on_barrel").unwrap();
    let v = Vars {
        global: &vg,
        ..Vars::EMPTY
    };
    l.eval_at(p, q, &v, 0)
}

/// Gauss-Legendre on [a, b] with 200 panels of two points.
fn quad(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = 200;
    let h = (b - a) / n as f64;
    let x = 0.5 / 3f64.sqrt();
    (0..n)
        .map(|k| {
            let m = a + h * (k as f64 + 0.5);
            0.5 * h * (f(m - x * h) + f(m + x * h))
        })
        .sum()
}

#[test]
fn the_film_at_rest_is_the_lands_pressure_fields() {
    let p = reference();
    let q = Coords {
        phi: [0.3, 0.0, 0.0],
        theta: [0.4, 0.0, 0.0],
    };
    // Gas volumes that put the accumulators inside their ranges.
    let vg = [0.9 * p.VmaxH, 1.1 * p.VminL];
    let l = film(&p, &q, vg);
    let ph = p.PminH * (p.VmaxH / vg[0]).powf(p.n_poly);
    let pl = p.PminL * (p.VmaxL / vg[1]).powf(p.n_poly);
    let (pd, ps) = (ph + p.PlossH - p.p_case, pl - p.PlossL - p.p_case);
    let zeta = std::f64::consts::PI - p.zeta_1 - p.zeta_2;
    // The fields: linear across the outer land, R3 (R - R4) / (R (R3 - R4)) across
    // the inner one, zero at the lands' edges.
    let outer = |pb: f64, r: f64| pb * (p.R1 - r) / (p.R1 - p.R2);
    let inner = |pb: f64, r: f64| pb * p.R3 * (r - p.R4) / (r * (p.R3 - p.R4));
    let force = |pb: f64| {
        zeta * (quad(p.R2, p.R1, |r| outer(pb, r) * r) + quad(p.R4, p.R3, |r| inner(pb, r) * r))
    };
    let first = |pb: f64| {
        2.0 * (zeta / 2.0).sin()
            * (quad(p.R2, p.R1, |r| outer(pb, r) * r * r)
                + quad(p.R4, p.R3, |r| inner(pb, r) * r * r))
    };
    let total = force(pd) + force(ps);
    // In the yoke's frame H: the plate pushes the barrel along -h3.
    let h3 = [0.0, -q.theta[0].sin(), q.theta[0].cos()];
    let want = h3.map(|x| -total * x);
    assert_close(l.force, want, 1e-9, 1.0, "film force");
    // Its moment about the plate's centre: the suction kidney's lands at +h1 push
    // with their first moment, the discharge kidney's at -h1.
    let a_s = (p.zeta_1 + std::f64::consts::PI - p.zeta_2) / 2.0;
    let h1 = [1.0, 0.0, 0.0];
    let h2 = [0.0, q.theta[0].cos(), q.theta[0].sin()];
    let u_s: [f64; 3] = std::array::from_fn(|k| a_s.sin() * h1[k] - a_s.cos() * h2[k]);
    let lever = first(ps) - first(pd);
    // The force -F h3 at u r: moment r u × (-F h3).
    let m = cross(u_s, h3).map(|x| -lever * x);
    assert_close(l.moment, m, 1e-9, 1.0, "film moment");
    assert!(total > 1e4, "tens of kN: {total}");
}

#[test]
fn the_film_drags_as_couette_flow() {
    let p = reference();
    let w = 1500.0 * RPM;
    let q = Coords {
        phi: [0.3, w, 0.0],
        theta: [0.4, 0.0, 0.0],
    };
    let vg = [0.9 * p.VmaxH, 1.1 * p.VminL];
    let l = film(&p, &q, vg);
    let zeta = std::f64::consts::PI - p.zeta_1 - p.zeta_2;
    // Shear mu w R / h on both lands of both kidneys, times the arm R.
    let mu = p.rho * p.nu_oil;
    let tau = |r: f64| mu * w * r / p.h_leak;
    let drag =
        2.0 * zeta * (quad(p.R2, p.R1, |r| tau(r) * r * r) + quad(p.R4, p.R3, |r| tau(r) * r * r));
    let d3 = [0.0, -q.theta[0].sin(), q.theta[0].cos()];
    let about_axis: f64 = (0..3).map(|k| l.moment[k] * d3[k]).sum();
    assert!(
        (about_axis + drag).abs() <= 1e-9 * drag,
        "{about_axis} against {}",
        -drag
    );
    assert!(drag > 0.1 && drag < 5.0, "{drag} N·m");
}
