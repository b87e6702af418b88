//! Members that differ (issue 15): a family's parameters set member by member, from a
//! parameter file's `[member.K]` tables, and what an unequal member does to the forces
//! on the case, against closed forms.

use bentaxis::model::drive::Drives;
use bentaxis::model::params::{load_source, load_with};
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, Run, Start, simulate};
use generated::{Coords, FAMILIES, Params};
use model_dsl::Source;

/// The family of the pistons, which declares their own parameters.
fn pistons() -> usize {
    FAMILIES.iter().position(|f| f.index == "i").unwrap()
}

/// The reference pump with its sides held at fixed pressures (so that no
/// accumulator's drift puts lines of its own into the spectra) and some members'
/// own values.
fn pump(own: &[(usize, &str, f64)]) -> Params {
    let mut p = load_with(None, &Default::default(), |p| {
        p.p_discharge = 25e6;
        p.p_suction = 1.5e6;
    })
    .unwrap_or_else(|e| panic!("{e}"));
    for &(member, name, v) in own {
        assert!(p.set_member(pistons(), member, name, v), "{name}");
    }
    p
}

fn run(p: &Params, duration: f64, friction: bool, start: Start) -> Run {
    let drives = Drives::parse("1500", "30").unwrap();
    let opts = Options {
        friction,
        start,
        ..Options::default()
    };
    simulate(
        p,
        &drives,
        duration,
        10_000.0,
        &opts,
        Externs::for_model(p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The sum of the case channels along each axis of A, per sample.
fn case_sum(r: &Run) -> Vec<[f64; 3]> {
    let axis = |a: &str| -> Vec<usize> {
        (0..r.columns.len())
            .filter(|&c| {
                let n = &r.columns[c].name;
                n.starts_with("f_") && n.ends_with(&format!("_{a}_n"))
            })
            .collect()
    };
    let cols = [axis("a1"), axis("a2"), axis("a3")];
    r.values
        .iter()
        .map(|row| cols.each_ref().map(|c| c.iter().map(|&k| row[k]).sum()))
        .collect()
}

/// Shaft-order amplitudes of a column over the run's whole revolutions.
fn orders(r: &Run, column: &str) -> Vec<f64> {
    let analysis = bentaxis::analysis::summary::Analysis {
        skip: 0,
        ..Default::default()
    };
    let (_, table) = bentaxis::analysis::summary::column_harmonics(r, &analysis).unwrap();
    table[r.column(column).unwrap()]
        .iter()
        .map(|h| h.amplitude)
        .collect()
}

/// A parameter file's `[member.K]` table gives that member its own values, and the
/// others keep the nominal ones; the generated functions read each member's own.
#[test]
fn a_member_table_sets_that_member_alone() {
    let text = format!(
        "{}\n[member.3]\nMp = \"0.3 kg\"\nh_bore = \"12 um\"\n\n[member.7]\nV_dead = \"40 mm^3\"\n",
        model_shipped::REFERENCE_PARAMS
    );
    let p = load_source(Source::new("own.toml", text)).unwrap_or_else(|e| panic!("{e}"));
    let nominal = p.nominal_i();
    for i in 1..=9 {
        let own = p.member_i(i);
        assert_eq!(own.Mp, if i == 3 { 0.3 } else { nominal.Mp }, "Mp of {i}");
        assert_eq!(own.h_bore, if i == 3 { 12e-6 } else { nominal.h_bore });
        let dead = if i == 7 { 40e-9 } else { 0.0 };
        assert!((own.V_dead - dead).abs() < 1e-20, "V_dead of {i}");
        let mass = generated::mass_piston(&p, &Coords::default(), i).mass;
        assert_eq!(mass, own.Mp);
    }
    // The volume of cylinder 7 is its neighbours' shifted by its extra dead volume.
    let q = Coords::from_values(&[[0.4, 157.0, 0.0], [0.5, 0.0, 0.0]]);
    let reference = bentaxis::model::params::reference();
    let v = |p: &Params, i| bentaxis_tests::scalar(bentaxis_tests::output(p, "v_cyl", &q, i));
    assert!((v(&p, 7) - v(&reference, 7) - 40e-9).abs() < 1e-18);
    assert_eq!(v(&p, 6), v(&reference, 6));
    assert_eq!(
        p.member_values(),
        vec![
            ("Mp", 3, 0.3),
            ("h_bore", 3, 12e-6),
            ("V_dead", 7, p.member_i(7).V_dead)
        ]
    );
}

/// A piston heavier than the others by dm adds dm (g - a) to the forces on the case,
/// a its CG's acceleration: with the shaft and the yoke driven, nothing else in the
/// pump feels its mass. That force turns with the piston, so the case sees shaft
/// order 1 and its harmonics, where the symmetric pump has orders 9k only.
#[test]
fn a_heavier_piston_adds_its_own_inertia_at_shaft_order_one() {
    let dm = 2e-3;
    let nominal = pump(&[]);
    let heavy = pump(&[(3, "Mp", nominal.Mp + dm)]);
    let (r0, r1) = (
        run(&nominal, 0.08, false, Start::Periodic),
        run(&heavy, 0.08, false, Start::Periodic),
    );
    let (f0, f1) = (case_sum(&r0), case_sum(&r1));
    let g = [0.0, nominal.g, 0.0];
    let mut largest = 0.0_f64;
    let mut worst = 0.0_f64;
    for (k, q) in r1.coords.iter().enumerate() {
        let a = bentaxis_tests::motion(&heavy, "piston", q, 3).a_cg;
        for j in 0..3 {
            let want = dm * (g[j] - a[j]);
            largest = largest.max(want.abs());
            worst = worst.max((f1[k][j] - f0[k][j] - want).abs());
        }
    }
    assert!(largest > 1.0, "dm a is {largest} N");
    assert!(
        worst <= 1e-6 * largest,
        "the case force moves by {worst} N from dm (g - a) of {largest} N"
    );
    let (o0, o1) = (
        orders(&r0, "f_yoke_suction_a1_n"),
        orders(&r1, "f_yoke_suction_a1_n"),
    );
    assert!(
        o1[1] > 1e-2 * o1[9] && o0[1] < 1e-4 * o0[9],
        "order 1 against order 9: heavy {} / {}, symmetric {} / {}",
        o1[1],
        o1[9],
        o0[1],
        o0[9]
    );
}

/// A port that leads its drawn position opens and closes early: its cylinder's
/// pressure rises and falls ahead of the others', and the thrust the pistons put on
/// the case gains shaft order 1 and the sidebands 9 ± 1 of the piston order, where
/// the symmetric pump has neither (measured at 0.5 deg: orders 1, 8, 10 at 5.4e-3,
/// 1.6e-3, 1.9e-3 of order 9; without, 3.5e-5, 1e-5, 1.8e-5).
#[test]
fn a_port_timing_error_puts_sidebands_beside_the_piston_order() {
    let late = pump(&[(4, "port_timing", 0.5_f64.to_radians())]);
    let nominal = pump(&[]);
    // The port areas are read at the port's own angle.
    let q = Coords::from_values(&[[0.4, 157.0, 0.0], [0.5, 0.0, 0.0]]);
    let args = |p: &Params, i| generated::family_i_extern_args(p, &q, i);
    assert!((args(&late, 4)[0] - args(&nominal, 4)[0] - 0.5_f64.to_radians()).abs() < 1e-14);
    assert_eq!(args(&late, 5), args(&nominal, 5));
    let (r0, r1) = (
        run(&nominal, 0.12, false, Start::Periodic),
        run(&late, 0.12, false, Start::Periodic),
    );
    // The cylinder's pressure crosses the middle of its rise ahead of its drawn
    // timing: the shift of its port's opening, in shaft angle.
    let rise = |r: &Run, i: usize| -> f64 {
        let c = r.column(&format!("p_cyl_{i}_pa")).unwrap();
        let mid = 0.5 * (25e6 + 1.5e6);
        let k = (1..r.values.len())
            .find(|&k| r.time[k] > 0.04 && r.values[k - 1][c] < mid && r.values[k][c] >= mid)
            .unwrap();
        let (a, b) = (r.values[k - 1][c], r.values[k][c]);
        let s = (mid - a) / (b - a);
        r.coords[k - 1].phi[0] + s * (r.coords[k].phi[0] - r.coords[k - 1].phi[0])
    };
    // The rise starts with the compression over the land, which the port's timing
    // does not move, and ends with the opening to the discharge notch, which it does
    // by the whole lead (measured: 0.34 deg of 0.5).
    let lead = rise(&r0, 4) - rise(&r1, 4);
    assert!(
        lead > 0.25_f64.to_radians() && lead < 0.5_f64.to_radians(),
        "cylinder 4 rises {:.3} deg early",
        lead.to_degrees()
    );
    assert!((rise(&r0, 5) - rise(&r1, 5)).abs() < 0.01_f64.to_radians());
    let (o0, o1) = (orders(&r0, "f_thrust_a3_n"), orders(&r1, "f_thrust_a3_n"));
    for k in [1, 8, 10] {
        assert!(
            o1[k] > 10.0 * o0[k] && o1[k] > 1e-4 * o1[9],
            "order {k}: {} with the timing error, {} without, against order 9 {}",
            o1[k],
            o0[k],
            o1[9]
        );
    }
}

/// A sample's checks fill a member's frame (what its bodies' motions, joints'
/// geometry and loads share) once per family and then member by member over the
/// same holder, from the member's motion in the reaction solve: every entity read
/// through it is what it computes with a frame of its own, to the bit, with members
/// whose own values differ (a body's or joint's own frame computes that motion
/// without states, whose NaN reach none of them); an entity read through a frame
/// never filled is NaN, so that a missing fill shows.
#[test]
fn a_member_s_frame_gives_each_entity_its_own_motion() {
    use generated::{BODIES, Frame, JOINTS, LOADS};
    let p = pump(&[(2, "rWP", 0.011), (5, "rCR", 0.02), (7, "Mp", 0.3)]);
    let q = Coords {
        phi: [0.7, 157.0, 30.0],
        theta: [0.45, 0.8, -12.0],
    };
    let f = pistons();
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    // A load reads the member's hydraulics beside its frame, and the frame the
    // member's reaction motion, which reads them too (as a sample's solve has it).
    let fs = generated::FAMILY_SYSTEMS
        .iter()
        .find(|s| s.family == f)
        .unwrap();
    let gs = generated::GLOBAL_SYSTEM.as_ref().unwrap();
    let fr = generated::FAMILY_REACTIONS
        .iter()
        .find(|r| r.family == f)
        .unwrap();
    let (xg, ug) = (vec![1e6; gs.states.len()], vec![2e-5; gs.externs.len()]);
    let values = |i: usize| -> (Vec<f64>, Vec<f64>) {
        let own = (0..fs.states.len())
            .map(|k| 2e7 + 1e5 * (i + k) as f64)
            .collect();
        let ext = (0..fs.externs.len())
            .map(|k| 1e-5 * (1 + i + k) as f64)
            .collect();
        (own, ext)
    };
    fn hydraulics<'a>(
        own: &'a [f64],
        ext: &'a [f64],
        xg: &'a [f64],
        ug: &'a [f64],
    ) -> generated::Vars<'a> {
        generated::Vars {
            own,
            ext_own: ext,
            global: xg,
            ext_global: ug,
            ..generated::Vars::EMPTY
        }
    }
    // Every member's motion first, for the one holder to borrow in turn.
    let motions: Vec<generated::ReactionsMotion> = (1..=9)
        .map(|i| {
            let (own, ext) = values(i);
            let hydraulics = hydraulics(&own, &ext, &xg, &ug);
            let (mut prelude, mut motion) = (
                generated::ReactionsPrelude::UNSET,
                generated::ReactionsMotion::UNSET,
            );
            (fr.prelude)(&p, &q, &hydraulics, &mut prelude);
            let with_prelude = generated::Vars {
                reactions_prelude: &prelude,
                ..hydraulics
            };
            (fr.member_motion)(&p, &q, &with_prelude, i, &mut motion);
            motion
        })
        .collect();
    let mut at = Frame::UNSET;
    at.fill_prelude(&p, &q, f);
    let (mut bodies, mut joints, mut loads) = (0, 0, 0);
    for i in 1..=9 {
        let (own, ext) = values(i);
        let hydraulics = hydraulics(&own, &ext, &xg, &ug);
        at.fill_member(&p, &q, f, i, &motions[i - 1]);
        // The bodies and joints read only kinematics of the motion: their own frames
        // (`motion_at`, `geometry_at`) compute it without states, to the same bits.
        let v = at.vars();
        for body in BODIES.iter().filter(|b| b.family == Some(f)) {
            let (a, b) = ((body.motion)(&p, &q, &v, i), body.motion_at(&p, &q, i));
            let flat = |m: &generated::BodyMotion| {
                let mut x: Vec<f64> = m.rotation.iter().flatten().copied().collect();
                for y in [
                    m.omega,
                    m.omega_body,
                    m.alpha,
                    m.alpha_body,
                    m.r_cg,
                    m.v_cg,
                    m.a_cg,
                ] {
                    x.extend(y);
                }
                x
            };
            assert_eq!(bits(&flat(&a)), bits(&flat(&b)), "{} {i}", body.name);
            assert!(flat(&a).iter().all(|x| x.is_finite()), "{} {i}", body.name);
            bodies += 1;
        }
        for joint in JOINTS.iter().filter(|j| j.family == Some(f)) {
            let (a, b) = (
                (joint.geometry)(&p, &q, &v, i),
                joint.geometry_at(&p, &q, i),
            );
            assert_eq!(a, b, "{} {i}", joint.name);
            joints += 1;
        }
        let v = at.with(hydraulics);
        for load in LOADS.iter().filter(|l| l.family == Some(f)) {
            let (a, b) = (
                (load.eval)(&p, &q, &v, i),
                load.eval_at(&p, &q, &hydraulics, i),
            );
            let flat = |l: &generated::LoadValue| [l.at, l.force, l.moment].concat();
            assert_eq!(bits(&flat(&a)), bits(&flat(&b)), "{} {i}", load.name);
            assert!(flat(&a).iter().all(|x| x.is_finite()), "{} {i}", load.name);
            loads += 1;
        }
    }
    assert!(
        bodies >= 27 && joints >= 27 && loads >= 27,
        "{bodies} bodies, {joints} joints, {loads} loads"
    );
    // Members that differ move differently: the frame is the member's own.
    let rod = BODIES.iter().find(|b| b.name == "conrod").unwrap();
    assert_ne!(
        rod.motion_at(&p, &q, 5).r_cg,
        rod.motion_at(&pump(&[]), &q, 5).r_cg
    );
    let unset = Frame::UNSET;
    let piston = BODIES.iter().find(|b| b.name == "piston").unwrap();
    assert!(
        (piston.motion)(&p, &q, &unset.vars(), 1)
            .r_cg
            .iter()
            .any(|x| x.is_nan())
    );
}
