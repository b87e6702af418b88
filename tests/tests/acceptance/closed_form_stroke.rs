//! The generated stroke equals the seed notebook's closed form (l.5785, MODEL_NOTES
//! §3), written out here independently of the model file.

use bentaxis_tests::*;
use generated::{Coords, Params};

/// The notebook's `IF[theta, phi]`.
fn notebook_if(p: &Params, th: f64, ph: f64) -> f64 {
    let (lk, s, c) = (p.Lis + p.Ry, th.sin(), ph.cos());
    -p.Ry - lk * th.cos()
        + p.R * c * s
        + (p.LCR.powi(2) - s * s * lk * lk - p.r * p.r
            + 2.0 * p.r * p.R * (1.0 - 2.0 * c * c * (th / 2.0).sin().powi(2))
            + p.R * p.R * (s * s * c * c - 1.0)
            + 2.0 * lk * c * s * (p.r - p.R * th.cos()))
        .sqrt()
}

/// The seed's 3.261–3.262 closed form of IH.
fn seed_ih(p: &Params, th: f64) -> f64 {
    let phi0 = th + ((p.r - p.R * th.cos() - (p.Ry + p.Lis) * th.sin()) / p.LCR).asin();
    -p.Ry + p.LCR * (phi0 - th).cos() - (p.Lis + p.Ry) * th.cos() + p.R * th.sin()
}

#[test]
fn stroke_is_the_notebook_closed_form() {
    let p = reference();
    let mut rng = Rng::new(9);
    for _ in 0..500 {
        let th = rng.between(p.theta_min, p.theta_max);
        let phi = rng.between(0.0, 6.3);
        let i = 1 + (rng.uniform() * 9.0) as usize;
        let q = Coords {
            phi: [phi, 0.0, 0.0],
            theta: [th, 0.0, 0.0],
        };
        let phi_i = phi + std::f64::consts::TAU * (i as f64 - 1.0) / 9.0;
        let want = notebook_if(&p, th, 0.0) - notebook_if(&p, th, phi_i);
        let got = scalar(output(&p, "stroke", &q, i));
        assert!((got - want).abs() < 1e-14, "piston {i}: {got} vs {want}");
        assert!(
            got >= -1e-15,
            "the stroke from TDC is never negative: {got}"
        );
        assert!((notebook_if(&p, th, 0.0) - seed_ih(&p, th)).abs() < 1e-14);
    }
}

#[test]
fn displacement_is_near_the_bent_axis_estimate() {
    // N·Ac·2R·sin θ is approximate (R ≠ r, angled rods), within a few per cent.
    let p = reference();
    for deg in [10.0f64, 20.0, 30.0, 40.0] {
        let th = deg.to_radians();
        let z = |phi: f64| notebook_if(&p, th, 0.0) - notebook_if(&p, th, phi);
        let stroke = (0..3600)
            .map(|k| z(k as f64 * std::f64::consts::TAU / 3600.0))
            .fold(0.0, f64::max);
        let displacement = p.N * p.Ac * stroke;
        let estimate = p.N * p.Ac * 2.0 * p.R * th.sin();
        assert!(
            (displacement / estimate - 1.0).abs() < 0.1,
            "{deg} deg: {displacement} vs {estimate}"
        );
        if deg == 40.0 {
            let cc = displacement * 1e6;
            assert!(
                (80.0..=160.0).contains(&cc),
                "the reference pump displaces {cc} cm^3/rev at 40 deg"
            );
        }
    }
}
