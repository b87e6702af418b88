//! At a zero yoke angle every part is in pure rotation about a3 or at rest, and the
//! pistons do not move in their bores (the seed's Table 4-1).

use bentaxis_tests::*;
use generated::{BODIES, Coords};

#[test]
fn all_parts_rotate_rigidly_or_rest() {
    let p = reference();
    let mut rng = Rng::new(4);
    for _ in 0..50 {
        let (w, a) = (rng.between(-400.0, 400.0), rng.between(-1e4, 1e4));
        let q = Coords {
            phi: [rng.between(0.0, 6.3), w, a],
            theta: [0.0, 0.0, 0.0],
        };
        for b in &BODIES {
            let members: Vec<usize> = if b.family.is_some() {
                (1..=9).collect()
            } else {
                vec![0]
            };
            for i in members {
                let m = motion(&p, b.name, &q, i);
                let what = format!("{}[{i}]", b.name);
                let still = matches!(b.name, "yoke" | "actuating_link" | "ram");
                let (omega, alpha) = if still {
                    ([0.0; 3], [0.0; 3])
                } else {
                    ([0.0, 0.0, w], [0.0, 0.0, a])
                };
                assert_close(m.omega, omega, 1e-12, 1.0, &format!("{what} omega"));
                assert_close(m.alpha, alpha, 1e-12, 1.0, &format!("{what} alpha"));
                // v = ω × r and a = α × r + ω × (ω × r) about the shaft axis.
                let v = cross(omega, m.r_cg);
                let acc = {
                    let c = cross(omega, v);
                    let d = cross(alpha, m.r_cg);
                    [c[0] + d[0], c[1] + d[1], c[2] + d[2]]
                };
                assert_close(m.v_cg, v, 1e-12, 1e-6, &format!("{what} v_cg"));
                assert_close(m.a_cg, acc, 1e-12, 1e-3, &format!("{what} a_cg"));
            }
        }
        for i in 1..=9 {
            for name in ["stroke", "stroke_rate", "stroke_accel"] {
                let z = scalar(output(&p, name, &q, i));
                assert!(z.abs() < 1e-12, "{name} of piston {i} is {z} at zero yoke");
            }
        }
    }
}

#[test]
fn rod_velocity_is_table_4_1() {
    // V_CR(0, φ) = φ' (R + (r − R) rCR / LCR) [cos φ_i, sin φ_i, 0]
    let p = reference();
    let w = 1500.0 * RPM;
    for k in 0..36 {
        let phi = k as f64 * 0.17;
        let q = Coords {
            phi: [phi, w, 0.0],
            theta: [0.0, 0.0, 0.0],
        };
        for i in 1..=9 {
            let phi_i = phi + std::f64::consts::TAU * (i as f64 - 1.0) / 9.0;
            let radius = p.R + (p.r - p.R) * p.rCR / p.LCR;
            let want = [w * radius * phi_i.cos(), w * radius * phi_i.sin(), 0.0];
            let got = motion(&p, "conrod", &q, i).v_cg;
            assert_close(got, want, 1e-12, 1e-6, &format!("rod {i} at phi = {phi}"));
        }
    }
}
