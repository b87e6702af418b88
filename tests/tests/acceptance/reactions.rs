//! The reaction solve (issue 4) against principles it does not use: every body's
//! Newton–Euler balance rebuilt from the tables, the balance of the whole moving
//! assembly, and virtual work at rest.

use bentaxis::physics::reactions::{Snapshot, Solved};
use bentaxis_tests::*;
use generated::{BODIES, Coords, JOINTS, LOADS, OUTPUTS, Params, REACTIONS, Vars};

fn solve(s: &Snapshot) -> Solved {
    s.solve()
        .unwrap_or_else(|e| panic!("the solve fails at {:?}: {e}", s.q))
}

#[test]
fn every_body_balances_at_random_states() {
    let p = reference();
    let mut rng = Rng::new(404);
    let mut checked = 0;
    let mut worst = 0.0_f64;
    for _ in 0..40 {
        let q = random_coords(&mut rng);
        let h = Hydraulics::random(&mut rng);
        let s = h.snapshot(&p, q);
        let lam = solve(&s);
        for r in s.residuals(&lam) {
            let rel = r.relative();
            worst = worst.max(rel);
            assert!(
                rel <= 1e-9,
                "body `{}` (member {:?}) at {q:?}: residual force {:?}, moment {:?} against terms up to {:.3e} N, {:.3e} N·m",
                BODIES[r.body].name,
                r.index,
                r.force,
                r.moment,
                r.force_scale,
                r.moment_scale
            );
            checked += 1;
        }
    }
    // Each global body once, the piston and its rod once per cylinder.
    let family_bodies = BODIES.iter().filter(|b| b.family.is_some()).count();
    assert_eq!(
        checked,
        40 * (BODIES.len() - family_bodies + 9 * family_bodies),
        "worst {worst:e}"
    );
}

/// Where a pivot planned at random states can vanish: shaft angles where axes
/// line up, a straight and a fully tilted yoke, standstill.
#[test]
fn every_body_balances_at_special_states() {
    let p = reference();
    let mut rng = Rng::new(407);
    let h = Hydraulics::random(&mut rng);
    let quarter = std::f64::consts::FRAC_PI_2;
    for phi in [
        0.0,
        quarter,
        2.0 * quarter,
        3.0 * quarter,
        40f64.to_radians(),
    ] {
        for theta in [0.0, 1e-9, 0.35, 45f64.to_radians()] {
            for rate in [0.0, 157.0] {
                let q = Coords {
                    phi: [phi, rate, 0.0],
                    theta: [theta, 0.0, 0.0],
                };
                let s = h.snapshot(&p, q);
                let lam = solve(&s);
                for r in s.residuals(&lam) {
                    assert!(
                        r.relative() <= 1e-9,
                        "body `{}` at {q:?}: {:e}: {r:?}\n{lam:?}",
                        BODIES[r.body].name,
                        r.relative()
                    );
                }
                assert!(s.global_balance(&lam).relative() <= 1e-9, "{q:?}");
            }
        }
    }
}

#[test]
fn the_moving_assembly_balances_against_the_case() {
    let p = reference();
    let mut rng = Rng::new(405);
    for _ in 0..40 {
        let q = random_coords(&mut rng);
        let h = Hydraulics::random(&mut rng);
        let s = h.snapshot(&p, q);
        let lam = solve(&s);
        let b = s.global_balance(&lam);
        assert!(
            b.relative() <= 1e-9,
            "at {q:?}: force {:?}, moment {:?} against {:.3e} N, {:.3e} N·m",
            b.force,
            b.moment,
            b.force_scale,
            b.moment_scale
        );
    }
}

/// The virtual power of every load when the pump, at rest in `q`, moves with the
/// rates `dphi` and `dtheta`: each load's force against the velocity of its body at
/// its point, its moment against the body's angular velocity.
fn load_power(p: &Params, q: &Coords, h: &Hydraulics, dphi: f64, dtheta: f64) -> f64 {
    let mut moving = *q;
    moving.phi[1] = dphi;
    moving.theta[1] = dtheta;
    let mut total = 0.0;
    for load in &LOADS {
        let members: Vec<usize> = match load.family {
            Some(_) => (1..=9).collect(),
            None => vec![0],
        };
        for i in members {
            let v = match load.family {
                Some(_) => Vars {
                    own: &h.own[i - 1],
                    global: &h.global,
                    ext_own: &h.ext_own[i - 1],
                    ..Vars::EMPTY
                },
                None => Vars {
                    global: &h.global,
                    sums: &h.sums,
                    ..Vars::EMPTY
                },
            };
            let l = load.eval_at(p, q, &v, i);
            let b = load.body.expect("loads act on bodies");
            let m = BODIES[b].motion_at(p, &moving, i);
            let at = add(m.v_cg, cross(m.omega, sub(l.at, m.r_cg)));
            total += (0..3)
                .map(|k| l.force[k] * at[k] + l.moment[k] * m.omega[k])
                .sum::<f64>();
        }
    }
    total
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn output_named(name: &str) -> usize {
    OUTPUTS.iter().position(|o| o.name == name).unwrap()
}

/// At rest and without weight, the drive torque and the ram's force do the virtual
/// work the loads do (the cylinder pressures on pistons and oil, the ports, the
/// lands, the film, the hoses): T·δφ + F_ram·δs_ram = −Σ F·δr − Σ M·δα. And the case
/// takes what the hoses, the only loads from outside, put on the yoke.
#[test]
fn at_rest_the_drives_balance_the_pressures_by_virtual_work() {
    let mut p = reference();
    p.g = 0.0;
    let mut rng = Rng::new(406);
    let mut largest = 0.0_f64;
    for _ in 0..20 {
        let q = Coords {
            phi: [rng.between(0.0, 6.3), 0.0, 0.0],
            theta: [rng.between(0.05, 0.7), 0.0, 0.0],
        };
        let mut h = Hydraulics::random(&mut rng);
        // Sealed ports: no flow, so no jets, and the hoses are the only outside load.
        for uf in &mut h.ext_own {
            uf[0] = 0.0;
            uf[1] = 0.0;
        }
        // Virtual work holds for workless joints: without friction.
        let s = h.snapshot_with(&p, q, false);
        let lam = solve(&s);
        let work_phi = load_power(&p, &q, &h, 1.0, 0.0);
        let work_theta = load_power(&p, &q, &h, 0.0, 1.0);
        let scale = h
            .own
            .iter()
            .map(|x| x[0] * p.Ac * 0.01)
            .fold(0.0_f64, f64::max);
        let vars = Vars {
            global: &h.global,
            lam_global: &lam.global,
            lam_sums: &lam.sums,
            ..Vars::EMPTY
        };
        let eval = |name: &str| scalar((OUTPUTS[output_named(name)].eval)(&p, &q, &vars, 0));
        let torque = eval("t_input");
        largest = largest.max(work_phi.abs().min(work_theta.abs()));
        assert!(
            (torque + work_phi).abs() <= 1e-8 * scale,
            "at {q:?}: t_input = {torque} N·m, virtual work of the loads {work_phi} N·m"
        );
        // The ram's force along its motion times the ram's travel per radian.
        let ram = BODIES.iter().position(|b| b.name == "ram").unwrap();
        let mut q1 = q;
        q1.theta[1] = 1.0;
        let travel = BODIES[ram].motion_at(&p, &q1, 0).v_cg;
        let rf = JOINTS.iter().find(|j| j.name == "ram_force").unwrap();
        let u = rf.geometry_at(&p, &q, 0).force[0];
        let k = REACTIONS
            .iter()
            .position(|r| r.joint == "ram_force")
            .unwrap();
        let f_ram = lam.component(k, 0);
        let ram_work = f_ram * (u[0] * travel[0] + u[1] * travel[1] + u[2] * travel[2]);
        assert!(
            (ram_work + work_theta).abs() <= 1e-8 * scale,
            "at {q:?}: ram {ram_work} N·m per rad, loads {work_theta} N·m per rad"
        );
        let p_ram = eval("p_ram");
        assert!((p_ram * p.ARAM - f_ram).abs() <= 1e-9 * f_ram.abs());
        // The case: every reaction on it, against the hoses' pressure, in closed form.
        let mut on_case = [0.0; 3];
        let mut component = 0;
        for joint in &JOINTS {
            let n = REACTIONS[component..]
                .iter()
                .take_while(|r| r.joint == joint.name)
                .count();
            if joint.from.is_none() {
                let g = joint.geometry_at(&p, &q, 0);
                for (c, d) in g.force.iter().enumerate() {
                    let l = lam.component(component + c, 0);
                    for k in 0..3 {
                        on_case[k] -= l * d[k];
                    }
                }
            }
            component += n;
        }
        let gauge = eval("p_hpa") + p.PlossH - p.p_case + eval("p_lpa") - p.PlossL - p.p_case;
        let hoses = [0.0, -p.theta_L.sin(), p.theta_L.cos()].map(|x| gauge * p.A_hose * x);
        assert_close(
            on_case,
            hoses,
            1e-9,
            1.0,
            "the case's reactions against the hoses",
        );
    }
    // Tens of MPa on 9 cylinders do hundreds of N·m per radian.
    assert!(largest > 100.0, "nothing to check: {largest}");
}

/// A member's motion in the reaction solve reads no acceleration: the motions
/// computed at other accelerations (as the free coordinates' iterates reuse them)
/// give the stages, and so the reactions, of a fresh solve bit for bit. A node that
/// read an acceleration and were held in the motion would differ here.
#[test]
fn the_motions_hold_for_any_accelerations() {
    let p = reference();
    let mut rng = Rng::new(811);
    for trial in 0..20 {
        let q = random_coords(&mut rng);
        let h = Hydraulics::random(&mut rng);
        let mut other = q;
        other.phi[2] = rng.between(-1e4, 1e4);
        other.theta[2] = rng.between(-500.0, 500.0);
        let before = h.snapshot_with(&p, other, trial % 2 == 0);
        let s = h.snapshot_with(&p, q, trial % 2 == 0);
        let fresh = s.solve_staged(None, &s.stages()).expect("solves");
        let reused = s
            .solve_staged(None, &s.stages_with(&before.motions()))
            .expect("solves");
        assert!(
            fresh == reused,
            "at {q:?}, the motions taken at {other:?} change the reactions"
        );
        // The accelerations do reach the reactions: the test is not vacuous.
        let moved = before.solve().expect("solves");
        assert!(
            fresh.family != moved.family,
            "at {q:?} the reactions do not read the accelerations {other:?}"
        );
    }
}

/// A block is factored once per positions and velocities and solved for each
/// right-hand side from its factors: against partial pivoting on the same
/// coefficients, for regular coefficients, for coefficients whose planned first
/// pivot vanishes (the factors keep the coefficients and each solve pivots) and
/// for singular ones (each solve reports the block).
#[test]
fn a_factored_block_solves_as_partial_pivoting_does() {
    use generated::{Factored, REACTIONS_I_1, dense_solve, reactions_i_1, reactions_i_1_factor};
    let mut rng = Rng::new(31);
    // Block `reactions_i_1` has no constant coefficient: any values are its own.
    let random = |rng: &mut Rng| -> [f64; 8] { std::array::from_fn(|_| rng.between(-2.0, 2.0)) };
    let close = |x: [f64; 3], y: [f64; 3]| {
        let scale = y.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        x.iter()
            .zip(&y)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * scale)
    };
    let mut planned = 0;
    for _ in 0..200 {
        let e = random(&mut rng);
        let f = reactions_i_1_factor(&e);
        planned += usize::from(matches!(f, Factored::Planned(_)));
        for _ in 0..3 {
            let rhs: [f64; 3] = std::array::from_fn(|_| rng.between(-1e3, 1e3));
            let (got, want) = (
                reactions_i_1(&f, &rhs),
                dense_solve(&REACTIONS_I_1, &e, &rhs),
            );
            match (got, want) {
                (Ok(x), Ok(y)) => assert!(close(x, y), "{e:?}: {x:?} against {y:?}"),
                (x, y) => assert_eq!(x.is_ok(), y.is_ok(), "{e:?}: {x:?} against {y:?}"),
            }
        }
    }
    assert!(
        planned >= 190,
        "{planned} of 200 random blocks took the planned pivots"
    );
    // The planned elimination pivots on entry (0, 0) first: zero, the block is
    // regular all the same, and solves by partial pivoting.
    let mut e = random(&mut rng);
    e[0] = 0.0;
    let f = reactions_i_1_factor(&e);
    assert_eq!(f, Factored::Dense(e));
    let rhs = [1.0, -2.0, 3.0];
    let (x, y) = (
        reactions_i_1(&f, &rhs).unwrap(),
        dense_solve(&REACTIONS_I_1, &e, &rhs).unwrap(),
    );
    assert_eq!(x, y);
    // Row 0 (entries 0 and 1) zero: singular, and each solve says so.
    e[1] = 0.0;
    let err = reactions_i_1(&reactions_i_1_factor(&e), &rhs).unwrap_err();
    assert_eq!((err.block, err.pivot), ("reactions_i_1", 0.0));
}
