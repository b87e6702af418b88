//! The free coordinates' generated equations (issue 6) against what they do not use:
//! the reaction solve's drive reactions, the bodies' kinetic energy rebuilt from the
//! tables, and the exactness of their derivative in the accelerations.

use bentaxis::physics::reactions::Snapshot;
use bentaxis_tests::*;
use generated::{BODIES, Coords, DRIVES, JOINTS, N_COORDS, NON_IDEAL, REACTIONS};

fn solve(s: &Snapshot) -> bentaxis::physics::reactions::Solved {
    s.solve()
        .unwrap_or_else(|e| panic!("the solve fails at {:?}: {e}", s.q))
}

/// Virtual power: what the generated generalized forces say the drives must supply
/// is what the reaction solve finds them supplying, at random states with and
/// without friction (the rods' spin constraint, which moves, included).
#[test]
fn generalized_forces_are_the_drives_reactions() {
    let p = reference();
    let mut rng = Rng::new(606);
    let mut worst = [0.0_f64; N_COORDS];
    for trial in 0..40 {
        let q = random_coords(&mut rng);
        let h = Hydraulics::random(&mut rng);
        let s = h.snapshot_with(&p, q, trial % 2 == 0);
        let lam = solve(&s);
        let g = s.generalized(&lam).force;
        let d = s.drive_generalized(&lam);
        for k in 0..N_COORDS {
            // The drives' own terms: torque of hundreds of N·m, ram force times its
            // lever; compared with the largest of the two sides and 1 N·m.
            let scale = g[k].abs().max(d[k].abs()).max(1.0);
            let rel = (g[k] - d[k]).abs() / scale;
            worst[k] = worst[k].max(rel);
            assert!(
                rel <= 1e-9,
                "coordinate {k} at {q:?}: generated {} against the drives' {} (friction {})",
                g[k],
                d[k],
                s.friction
            );
        }
    }
    eprintln!("worst relative difference per coordinate: {worst:?}");
}

/// ½ q̇ᵀ M q̇ is the kinetic energy of every body, rebuilt from its mass
/// properties and motion: M is the inertia the bodies really have.
#[test]
fn the_generalized_inertia_holds_the_kinetic_energy() {
    let p = reference();
    let mut rng = Rng::new(607);
    for _ in 0..20 {
        let q = random_coords(&mut rng);
        let h = Hydraulics::random(&mut rng);
        let s = h.snapshot_with(&p, q, false);
        let m = s.generalized(&solve(&s)).inertia;
        let rates = [q.phi[1], q.theta[1]];
        let quadratic: f64 = (0..N_COORDS)
            .flat_map(|k| (0..N_COORDS).map(move |l| (k, l)))
            .map(|(k, l)| 0.5 * rates[k] * m[k][l] * rates[l])
            .sum();
        let mut energy = 0.0;
        for body in &BODIES {
            let members = match body.family {
                Some(_) => 1..=9,
                None => 0..=0,
            };
            for i in members {
                let mo = body.motion_at(&p, &q, i);
                let mp = (body.mass)(&p, &q, i);
                let v2: f64 = mo.v_cg.iter().map(|v| v * v).sum();
                let w = mo.omega_body;
                let iw: Vec<f64> = (0..3)
                    .map(|r| (0..3).map(|c| mp.inertia[r][c] * w[c]).sum())
                    .collect();
                let spin: f64 = (0..3).map(|r| w[r] * iw[r]).sum();
                energy += 0.5 * mp.mass * v2 + 0.5 * spin;
            }
        }
        assert!(
            (quadratic - energy).abs() <= 1e-9 * energy.abs().max(1e-12),
            "at {q:?}: ½ q̇ᵀMq̇ = {quadratic} J, the bodies' kinetic energy {energy} J"
        );
        for k in 0..N_COORDS {
            assert!(m[k][k] > 0.0, "M[{k}][{k}] = {}", m[k][k]);
            for l in 0..k {
                let sym = (m[k][l] - m[l][k]).abs() / m[k][k].max(m[l][l]);
                assert!(sym <= 1e-12, "M is not symmetric: {m:?}");
            }
        }
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        assert!(det > 0.0, "M is not positive definite: {m:?}");
    }
}

/// The generalized forces are linear in the accelerations, with M as the slope:
/// changing one coordinate's acceleration changes G by exactly M's column.
#[test]
fn the_generalized_inertia_is_the_slope_in_the_accelerations() {
    let p = reference();
    let mut rng = Rng::new(608);
    for _ in 0..20 {
        let q = random_coords(&mut rng);
        let h = Hydraulics::random(&mut rng);
        let s = h.snapshot_with(&p, q, true);
        let lam = solve(&s);
        let base = s.generalized(&lam);
        for l in 0..N_COORDS {
            let step = 1e3;
            let mut moved = q.values();
            moved[l][2] += step;
            let s2 = Snapshot {
                q: Coords::from_values(&moved),
                ..s.clone()
            };
            let g2 = s2.generalized(&lam).force;
            for (k, g2k) in g2.iter().enumerate() {
                let slope = (g2k - base.force[k]) / step;
                let scale = base.inertia[k][l].abs().max(base.inertia[k][k]);
                assert!(
                    (slope - base.inertia[k][l]).abs() <= 1e-7 * scale,
                    "∂G{k}/∂q̈{l}: {slope} against M = {}",
                    base.inertia[k][l]
                );
            }
        }
    }
}

/// The drives and the non-ideal components are the ones the model means.
#[test]
fn the_drives_and_the_moving_constraint_are_named() {
    let names: Vec<(&str, &str)> = DRIVES
        .iter()
        .map(|d| (d.name, generated::COORDS[d.coord].name))
        .collect();
    assert_eq!(names, [("input_torque", "phi"), ("ram_force", "theta")]);
    for d in &DRIVES {
        assert_eq!(JOINTS[d.joint].name, d.name);
        assert_eq!(REACTIONS[d.component].joint, d.name);
    }
    let moving: Vec<(&str, bool, &str)> = NON_IDEAL
        .iter()
        .map(|&k| (REACTIONS[k].joint, REACTIONS[k].moment, REACTIONS[k].along))
        .collect();
    assert_eq!(moving, [("rod_cup", true, "u_rod")]);
}
