//! The reaction solve (issue 4) against principles it does not use: every body's
//! Newton–Euler balance rebuilt from the tables, the balance of the whole moving
//! assembly, and virtual work at rest.

use bentaxis::reactions::{Member, Snapshot, Solved};
use bentaxis_tests::*;
use generated::{
    BODIES, Coords, FAMILY_SYSTEMS, GLOBAL_SYSTEM, JOINTS, LOADS, OUTPUTS, Params, REACTIONS, Vars,
};

/// Hydraulic variables of a state: cylinder pressures of up to 35 MPa.
struct Hydraulics {
    own: Vec<Vec<f64>>,
    ext_own: Vec<Vec<f64>>,
    global: Vec<f64>,
    sums: Vec<f64>,
}

impl Hydraulics {
    fn random(rng: &mut Rng) -> Hydraulics {
        let fs = &FAMILY_SYSTEMS[0];
        let gs = GLOBAL_SYSTEM.unwrap();
        Hydraulics {
            own: (0..9)
                .map(|_| {
                    (0..fs.states.len())
                        .map(|k| {
                            if k == 0 {
                                rng.between(1e5, 3.5e7)
                            } else {
                                rng.between(-1e-5, 1e-5)
                            }
                        })
                        .collect()
                })
                .collect(),
            ext_own: (0..9)
                .map(|_| {
                    (0..fs.externs.len())
                        .map(|_| rng.between(0.0, 1.5e-4))
                        .collect()
                })
                .collect(),
            global: vec![0.015; gs.states.len()],
            sums: vec![0.0; gs.n_sums],
        }
    }

    fn snapshot<'a>(&'a self, p: &'a Params, q: Coords) -> Snapshot<'a> {
        self.snapshot_with(p, q, true)
    }

    fn snapshot_with<'a>(&'a self, p: &'a Params, q: Coords, friction: bool) -> Snapshot<'a> {
        Snapshot {
            p,
            q,
            members: (0..9)
                .map(|k| Member {
                    family: 0,
                    index: k + 1,
                    own: &self.own[k],
                    ext_own: &self.ext_own[k],
                })
                .collect(),
            global: &self.global,
            ext_global: &[],
            sums: &self.sums,
            friction,
        }
    }
}

fn random_coords(rng: &mut Rng) -> Coords {
    Coords {
        phi: [
            rng.between(0.0, 6.3),
            rng.between(-400.0, 400.0),
            rng.between(-1e4, 1e4),
        ],
        theta: [
            rng.between(0.0, 0.7),
            rng.between(-5.0, 5.0),
            rng.between(-500.0, 500.0),
        ],
    }
}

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

/// The length of cylinder `i`'s oil column, between the pressure's points on the
/// piston and on the barrel, along the cylinder's axis.
fn column(p: &Params, q: &Coords, i: usize) -> f64 {
    let v = Vars {
        own: &[1.0, 0.0],
        ..Vars::EMPTY
    };
    let on = |name: &str| {
        let l = LOADS.iter().find(|l| l.name == name).unwrap();
        (l.eval)(p, q, &v, i)
    };
    let (piston, f_piston) = (on("pressure").at, on("pressure").force);
    let barrel = on("pressure_on_barrel").at;
    // The force on the piston is −p·Ac·d3.
    let d3 = f_piston.map(|x| -x / norm(f_piston));
    let d = sub(barrel, piston);
    d[0] * d3[0] + d[1] * d3[1] + d[2] * d3[2]
}

fn output_named(name: &str) -> usize {
    OUTPUTS.iter().position(|o| o.name == name).unwrap()
}

/// At rest and without weight, the drive torque and the ram's force do the virtual
/// work the cylinder pressures do: T·δφ + F_ram·δs_ram = −Σ p_i·Ac·δℓ_i.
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
        let h = Hydraulics::random(&mut rng);
        // Virtual work holds for workless joints: without friction.
        let s = h.snapshot_with(&p, q, false);
        let lam = solve(&s);
        let ac = p.Ac;
        // Central differences of the oil columns in phi and theta.
        let dl = |i: usize, dphi: f64, dth: f64| {
            let at = |k: f64| {
                let mut q2 = q;
                q2.phi[0] += k * dphi;
                q2.theta[0] += k * dth;
                column(&p, &q2, i)
            };
            let hstep = 1e-6;
            (at(hstep) - at(-hstep)) / (2.0 * hstep)
        };
        let mut work_phi = 0.0;
        let mut work_theta = 0.0;
        let mut scale = 0.0_f64;
        for k in 0..9 {
            let pi = h.own[k][0];
            work_phi += pi * ac * dl(k + 1, 1.0, 0.0);
            work_theta += pi * ac * dl(k + 1, 0.0, 1.0);
            scale = scale.max(pi * ac * 0.01);
        }
        let vars = Vars {
            lam_global: &lam.global,
            lam_sums: &lam.sums,
            ..Vars::EMPTY
        };
        let eval = |name: &str| scalar((OUTPUTS[output_named(name)].eval)(&p, &q, &vars, 0));
        let torque = eval("t_input");
        largest = largest.max(work_phi.abs().min(work_theta.abs()));
        // The pressure does work p·dV = p·Ac·dℓ on the oil's boundary; the drive
        // supplies the opposite.
        assert!(
            (torque + work_phi).abs() <= 1e-8 * scale,
            "at {q:?}: t_input = {torque} N·m, virtual work of the pressures {work_phi} N·m"
        );
        // The ram's force along its motion times the ram's travel per radian.
        let ram = BODIES.iter().position(|b| b.name == "ram").unwrap();
        let mut q1 = q;
        q1.theta[1] = 1.0;
        let travel = (BODIES[ram].motion)(&p, &q1, 0).v_cg;
        let rf = JOINTS.iter().find(|j| j.name == "ram_force").unwrap();
        let u = (rf.geometry)(&p, &q, 0).force[0];
        let k = REACTIONS
            .iter()
            .position(|r| r.joint == "ram_force")
            .unwrap();
        let f_ram = lam.component(k, 0);
        let ram_work = f_ram * (u[0] * travel[0] + u[1] * travel[1] + u[2] * travel[2]);
        assert!(
            (ram_work + work_theta).abs() <= 1e-8 * scale,
            "at {q:?}: ram {ram_work} N·m per rad, pressures {work_theta} N·m per rad"
        );
        let p_ram = eval("p_ram");
        assert!((p_ram * p.ARAM - f_ram).abs() <= 1e-9 * f_ram.abs());
    }
    // Tens of MPa on 9 cylinders do hundreds of N·m per radian.
    assert!(largest > 100.0, "nothing to check: {largest}");
}
