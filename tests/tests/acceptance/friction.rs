//! Friction (issue 4, section 4): the fixed point converges, the declared laws are
//! the notebook's, and the power the friction takes is what the drive adds.

use bentaxis::analysis::summary::summarize;
use bentaxis::model::drive::Drives;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::physics::reactions::{FRICTION_TOLERANCE, Member, Snapshot};
use bentaxis::run::simulate::{Options, simulate};
use bentaxis_tests::*;
use generated::{Coords, FAMILY_SYSTEMS, JOINTS, Params, REACTIONS};

/// A working state: 1500 rpm, 30°, the discharge side at 21 MPa.
fn working() -> (Coords, Vec<[f64; 2]>) {
    let q = Coords {
        phi: [0.7, 1500.0 * RPM, 0.0],
        theta: [30f64.to_radians(), 0.0, 0.0],
    };
    let own = (0..9)
        .map(|k| {
            let phase = 0.7 + std::f64::consts::TAU * k as f64 / 9.0;
            [if phase.sin() < 0.0 { 2.1e7 } else { 1.0e6 }, 0.0]
        })
        .collect();
    (q, own)
}

fn snapshot<'a>(p: &'a Params, q: Coords, own: &'a [[f64; 2]], friction: bool) -> Snapshot<'a> {
    static UF: [f64; 16] = [0.0; 16];
    const XG: [f64; 2] = [0.015, 0.012];
    static SUMS: [f64; 64] = [0.0; 64];
    Snapshot {
        p,
        q,
        members: (0..9)
            .map(|k| Member {
                family: 0,
                index: k + 1,
                own: &own[k],
                ext_own: &UF[..FAMILY_SYSTEMS[0].externs.len()],
            })
            .collect(),
        global: &XG,
        ext_global: &[],
        sums: &SUMS[..FAMILY_SYSTEMS[0].sums.len()],
        friction,
    }
}

#[test]
fn the_fixed_point_converges_in_a_few_solves() {
    let p = reference();
    let (q, own) = working();
    let s = snapshot(&p, q, &own, true);
    let lam = s.solve().unwrap();
    let (change, scale) = s.friction_residual(&lam);
    assert!(
        change <= FRICTION_TOLERANCE * scale.max(1.0),
        "{change:e} against {scale:e}"
    );
    assert!(
        (2..=8).contains(&lam.iterations),
        "{} solves",
        lam.iterations
    );
    // Without friction: one solve, and no friction in the slices.
    let off = snapshot(&p, q, &own, false).solve().unwrap();
    assert_eq!(off.iterations, 1);
    let j = JOINTS.iter().find(|j| j.name == "ball_bearing").unwrap();
    let pos = j.friction.unwrap();
    assert!(off.global[pos..pos + 6].iter().all(|x| *x == 0.0));
}

fn friction_slots(lam: &bentaxis::physics::reactions::Solved, joint: &str, i: usize) -> [f64; 6] {
    let j = JOINTS.iter().find(|j| j.name == joint).unwrap();
    let pos = j.friction.unwrap();
    let sl = lam.slice(j.family, i);
    std::array::from_fn(|k| sl[pos + k])
}

fn force_of(lam: &bentaxis::physics::reactions::Solved, joint: &str, i: usize) -> f64 {
    let j = JOINTS.iter().find(|j| j.name == joint).unwrap();
    let g = j.geometry_at(&reference(), &working().0, i);
    let first = REACTIONS.iter().position(|r| r.joint == joint).unwrap();
    let mut f = [0.0; 3];
    for (c, d) in g.force.iter().enumerate() {
        let l = lam.component(first + c, i);
        for k in 0..3 {
            f[k] += l * d[k];
        }
    }
    norm(f)
}

/// The ball bearing's moment is the notebook's Mv + M1 (N·mm, dm in mm, ν in
/// mm²/s, n in rpm), written here from MODEL_NOTES §6 and the reference values.
#[test]
fn the_ball_bearing_moment_is_the_notebooks() {
    let p = reference();
    let (q, own) = working();
    let lam = snapshot(&p, q, &own, true).solve().unwrap();
    let fr = force_of(&lam, "ball_bearing", 0);
    let dm = p.dm_ball * 1e3;
    let nu_n = p.nu_oil * 1e6 * 1500.0;
    assert!(nu_n >= 2000.0);
    let mv = 1e-7 * 2.0 * nu_n.powf(2.0 / 3.0) * dm.powi(3);
    let f1 = 0.0007 * (fr / p.C0_ball).sqrt();
    let m1 = f1 * fr * dm;
    let want = (mv + m1) * 1e-3;
    let slots = friction_slots(&lam, "ball_bearing", 0);
    let w = 1500.0 * RPM;
    let fade = w / (w * w + p.w_slip * p.w_slip).sqrt();
    // It opposes the shaft's turning, about a3.
    assert!(slots[3].abs() < 1e-12 && slots[4].abs() < 1e-12);
    assert!(
        (slots[5] + want * fade).abs() <= 1e-9 * want,
        "{} against {}",
        slots[5],
        -want * fade
    );
    assert!(want > 0.05 && want < 1.0, "{want} N·m");
}

/// A rod's ball in its cup: μ(V) from the three points of Table 3-3, times the
/// ball's radius and the joint's force, against the relative rotation.
#[test]
fn the_rod_cup_moment_follows_table_3_3() {
    let p = reference();
    let (q, own) = working();
    let lam = snapshot(&p, q, &own, true).solve().unwrap();
    let i = 5;
    let ms = motion(&p, "main_shaft", &q, i);
    let cr = motion(&p, "conrod", &q, i);
    let w = sub(cr.omega, ms.omega);
    let v = p.R_CR1 * norm(w);
    let mu = if v < 0.7 {
        0.0905 - 0.0716 * v
    } else {
        0.04038
    };
    // Table 3-3: 0.09 at rest, 0.07 at 0.3 m/s, 0.04 at 0.7 m/s.
    assert!((0.0905_f64 - 0.0716 * 0.3 - 0.07).abs() < 2e-3);
    let f = force_of(&lam, "rod_cup", i);
    let size = p.R_CR1 * mu * f * norm(w) / (norm(w).powi(2) + p.w_slip.powi(2)).sqrt();
    let slots = friction_slots(&lam, "rod_cup", i);
    let m = [slots[3], slots[4], slots[5]];
    assert!(
        (norm(m) - size).abs() <= 1e-9 * size,
        "{} against {size}",
        norm(m)
    );
    let along = m[0] * w[0] + m[1] * w[1] + m[2] * w[2];
    assert!(along < 0.0, "the moment opposes the rotation");
}

/// Over whole revolutions the drive's extra power with friction is what the
/// friction takes (with the work of the rods' spin constraint, listed apart), and
/// the friction off reproduces the seed's frictionless solution.
#[test]
fn friction_takes_what_the_drive_adds() {
    let p = reference();
    let drives = Drives::parse("1500", "30").unwrap();
    let run = |friction: bool| {
        let opts = Options {
            friction,
            ..Options::default()
        };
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
        summarize(&r, &p, &opts, (0.12, 10_000.0), &Default::default(), None)
            .unwrap()
            .to_json()
    };
    let (on, off) = std::thread::scope(|s| {
        let a = s.spawn(|| run(true));
        let b = s.spawn(|| run(false));
        (a.join().unwrap(), b.join().unwrap())
    });
    let pb = |s: &serde_json::Value, k: &str| s["power_balance"][k].as_f64().unwrap();
    assert!(
        pb(&on, "residual_pct").abs() < 0.1,
        "{}",
        on["power_balance"]
    );
    assert!(
        pb(&off, "residual_pct").abs() < 0.1,
        "{}",
        off["power_balance"]
    );
    assert_eq!(pb(&off, "friction_w"), 0.0);
    let extra = pb(&on, "shaft_w") - pb(&off, "shaft_w");
    let taken = pb(&on, "friction_w") + pb(&on, "constraint_w");
    assert!(
        (extra - taken).abs() <= 1e-3 * pb(&on, "shaft_w"),
        "the drive adds {extra} W, friction and constraints take {taken} W"
    );
    // Friction costs a few percent of the power, and raises the torque.
    let share = pb(&on, "friction_w") / pb(&on, "shaft_w");
    assert!(share > 0.005 && share < 0.1, "{share}");
    let t = |s: &serde_json::Value| s["reactions"]["t_input_nm"]["mean"].as_f64().unwrap();
    assert!(t(&on) > t(&off));
    assert!(on["friction_iterations"]["max"].as_u64().unwrap() <= 10);
}
