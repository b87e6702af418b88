//! The emitted Rust computes exactly what the symbolic engine means: every generated
//! function, compiled, agrees with the engine's interpreter on the same DAG at random
//! states. This is the test of the printer (precedence, literals, powers, clamps).

use bentaxis_tests::*;
use codegen::plan::{Kind, Signature, plan};
use codegen::probe::{eval_with, param_values};
use codegen::sym::Sym;
use generated::{
    BODIES, CLOSURES, Coords, EXTERNS, FAMILY_SYSTEMS, FamilyJacobian, GLOBAL_SYSTEM, JOINTS,
    LOADS, OUTPUTS, OutputValue, Params, REQUIREMENTS, Vars,
};

/// Random values for what the hydraulic functions read, and the preludes they
/// give.
struct Dynamic {
    xf: Vec<f64>,
    xg: Vec<f64>,
    uf: Vec<f64>,
    ug: Vec<f64>,
    sums: Vec<f64>,
    lf: Vec<f64>,
    lg: Vec<f64>,
    rs: Vec<f64>,
    prelude: bentaxis_tests::Preludes,
}

impl Dynamic {
    fn family(&self) -> Vars<'_> {
        self.prelude.vars(Vars {
            own: &self.xf,
            global: &self.xg,
            ext_own: &self.uf,
            ext_global: &self.ug,
            lam_own: &self.lf,
            ..Vars::EMPTY
        })
    }

    fn global(&self) -> Vars<'_> {
        Vars {
            global: &self.xg,
            ext_global: &self.ug,
            sums: &self.sums,
            lam_global: &self.lg,
            lam_sums: &self.rs,
            ..Vars::EMPTY
        }
    }
}

/// What a hydraulic function returns, through the tables, flattened in the order of
/// its return value.
fn system(name: &str, p: &Params, q: &Coords, d: &Dynamic, i: usize) -> Vec<f64> {
    let fs = &FAMILY_SYSTEMS[0];
    let g = GLOBAL_SYSTEM.expect("the pump has hydraulics");
    let (no, nt, ng, ns) = (fs.states.len(), fs.sums.len(), g.states.len(), g.n_sums);
    let mut out;
    match name {
        "family_i_rates" => {
            let v = d.family();
            let stage = member_stages(p, q, &v, fs.family, i);
            let v = stage.vars(v);
            let (r, t) = bentaxis_tests::member_rates(fs, p, q, &v, i);
            out = r;
            out.extend(t);
        }
        "family_i_jacobian" => {
            let (mut a, mut b, mut c, mut e) = (
                vec![0.0; no * no],
                vec![0.0; no * ng],
                vec![0.0; nt * no],
                vec![0.0; nt * ng],
            );
            let mut j = FamilyJacobian {
                rates_own: &mut a,
                rates_global: &mut b,
                sums_own: &mut c,
                sums_global: &mut e,
            };
            (fs.jacobian)(p, q, &d.family(), i, &mut j);
            out = [a, b, c, e].concat();
        }
        "family_i_init" => {
            out = vec![0.0; no];
            (fs.init)(p, q, &d.family(), i, &mut out);
        }
        "family_i_extern_args" => {
            out = vec![0.0; fs.externs.iter().map(|&f| EXTERNS[f].args.len()).sum()];
            (fs.extern_args)(p, q, i, &mut out);
        }
        "global_rates" => {
            out = vec![0.0; ng];
            (g.rates)(p, q, &d.global(), &mut out);
        }
        "global_jacobian" => {
            let (mut a, mut b) = (vec![0.0; ng * ng], vec![0.0; ng * ns]);
            (g.jacobian)(p, q, &d.global(), &mut a, &mut b);
            out = [a, b].concat();
        }
        "global_init" => {
            out = vec![0.0; ng];
            (g.init)(p, q, &d.global(), &mut out);
        }
        "global_extern_args" => {
            out = vec![0.0; g.externs.iter().map(|&f| EXTERNS[f].args.len()).sum()];
            (g.extern_args)(p, q, &mut out);
        }
        other => panic!("no table entry for `{other}`"),
    }
    out
}
use model_dsl::{PUMP_MODEL_PATH, Source};
use model_shipped::PUMP_MODEL;

fn compiled(
    kind: Kind,
    entity: &str,
    name: &str,
    p: &Params,
    q: &Coords,
    d: &Dynamic,
    i: usize,
) -> Vec<f64> {
    let find =
        |name: &str, list: &[&str]| list.iter().position(|n| *n == name).expect("in the table");
    match kind {
        Kind::Body => {
            let names: Vec<&str> = BODIES.iter().map(|b| b.name).collect();
            let m = BODIES[find(entity, &names)].motion_at(p, q, i);
            let mut v: Vec<f64> = m.rotation.iter().flatten().copied().collect();
            for x in [
                m.omega,
                m.omega_body,
                m.alpha,
                m.alpha_body,
                m.r_cg,
                m.v_cg,
                m.a_cg,
                m.r_cg_body,
                m.v_cg_body,
                m.a_cg_body,
            ] {
                v.extend(x);
            }
            v
        }
        Kind::Output => {
            let names: Vec<&str> = OUTPUTS.iter().map(|o| o.name).collect();
            let info = &OUTPUTS[find(entity, &names)];
            let vars = match (info.dynamic, info.family) {
                (false, _) => Vars::EMPTY,
                (true, Some(_)) => d.family(),
                (true, None) => d.global(),
            };
            match (info.eval)(p, q, &vars, i) {
                OutputValue::Scalar(x) => vec![x],
                OutputValue::Vector(x) => x.to_vec(),
                OutputValue::Matrix(m) => m.iter().flatten().copied().collect(),
            }
        }
        Kind::Closure => {
            let names: Vec<&str> = CLOSURES.iter().map(|c| c.name).collect();
            let r = (CLOSURES[find(entity, &names)].residual)(p, q, i);
            vec![r.error, r.scale]
        }
        Kind::Require => {
            let names: Vec<&str> = REQUIREMENTS.iter().map(|r| r.name).collect();
            vec![(REQUIREMENTS[find(entity, &names)].margin)(p, q, i)]
        }
        Kind::System => system(name, p, q, d, i),
        Kind::Mass => {
            let names: Vec<&str> = BODIES.iter().map(|b| b.name).collect();
            let m = (BODIES[find(entity, &names)].mass)(p, q, i);
            let mut v = vec![m.mass];
            v.extend(m.inertia.iter().flatten());
            v.extend(m.weight);
            v
        }
        Kind::Joint => {
            let names: Vec<&str> = JOINTS.iter().map(|j| j.name).collect();
            let g = JOINTS[find(entity, &names)].geometry_at(p, q, i);
            let mut v = g.at.to_vec();
            v.extend(g.force.iter().flatten());
            v.extend(g.moment.iter().flatten());
            v
        }
        Kind::Load => {
            let names: Vec<&str> = LOADS.iter().map(|l| l.name).collect();
            let info = &LOADS[find(entity, &names)];
            let vars = match info.family {
                Some(_) => d.family(),
                None => d.global(),
            };
            let l = info.eval_at(p, q, &vars, i);
            [l.at, l.force, l.moment].concat()
        }
        Kind::Reaction | Kind::Coefficients | Kind::Friction | Kind::Dynamics | Kind::Stage => {
            unreachable!("plan() alone adds no reaction blocks, friction, dynamics or stages")
        }
    }
}

#[test]
fn compiled_functions_match_the_interpreter() {
    let model = model_dsl::load(Source::new(PUMP_MODEL_PATH, PUMP_MODEL)).unwrap();
    let (low, plan) = plan(&model).unwrap();
    let p = reference();
    let values = param_values(&low.g, &plan, &p.values());
    for (k, (a, b)) in values.iter().zip(p.values()).enumerate() {
        assert!(
            (a - b).abs() <= 4.0 * f64::EPSILON * a.abs(),
            "derived parameter {k}: {a} vs {b}"
        );
    }
    let mut rng = Rng::new(31);
    let mut compared = 0;
    for _ in 0..30 {
        let q = Coords {
            phi: [
                rng.between(0.0, 6.3),
                rng.between(-400.0, 400.0),
                rng.between(-1e4, 1e4),
            ],
            theta: [
                rng.between(0.0, 0.78),
                rng.between(-20.0, 20.0),
                rng.between(-2e3, 2e3),
            ],
        };
        let i = 1 + (rng.uniform() * 9.0) as usize;
        // Plausible hydraulic values: pressures of a few MPa, gas volumes of litres,
        // port areas of mm², sums of litres per second.
        let layout = &plan.layout;
        let mut d = Dynamic {
            xf: layout.family_states[0]
                .iter()
                .map(|_| rng.between(1e6, 3e7))
                .collect(),
            xg: layout
                .global_states
                .iter()
                .map(|_| rng.between(0.01, 0.02))
                .collect(),
            uf: layout.family_externs[0]
                .iter()
                .map(|_| rng.between(0.0, 1.5e-4))
                .collect(),
            ug: layout
                .global_externs
                .iter()
                .map(|_| rng.between(0.0, 1e-4))
                .collect(),
            sums: (0..low.sums.len())
                .map(|_| rng.between(-2e-3, 2e-3))
                .collect(),
            // Reactions of kilonewtons and tens of newton-metres.
            lf: layout.family_reactions[0]
                .iter()
                .map(|_| rng.between(-2e4, 2e4))
                .collect(),
            lg: layout
                .global_reactions
                .iter()
                .map(|_| rng.between(-2e4, 2e4))
                .collect(),
            rs: Vec::new(),
            prelude: bentaxis_tests::Preludes::UNSET,
        };
        d.prelude = preludes(&p, &q, &d.xg, &d.ug);
        let d = d;
        let dynamic = |s: &Sym| -> f64 {
            let (slice, j) = layout.access(s).expect("a place for every symbol");
            match slice {
                "xf" => d.xf[j],
                "xg" => d.xg[j],
                "uf" => d.uf[j],
                "ug" => d.ug[j],
                "lf" => d.lf[j],
                "lg" => d.lg[j],
                "sums" => d.sums[j],
                other => panic!("no reaction sums before the reaction solve: {other}"),
            }
        };
        for f in &plan.functions {
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            let index = match f.signature {
                Signature::Global | Signature::Kinematic(None) => None,
                _ => Some(i as f64),
            };
            let want = eval_with(&low.g, &roots, &values, &[q.phi, q.theta], index, &dynamic);
            let got = compiled(f.kind, &f.entity, &f.name, &p, &q, &d, i);
            // Closures report only their residual's size, which is round-off.
            if f.kind == Kind::Closure {
                assert!(got[0] <= 1e-9 * got[1] + 1e-14 && want[0] <= 1e-9 * want[1] + 1e-14);
                continue;
            }
            assert_eq!(got.len(), want.len(), "{}", f.name);
            // The emitted code sums positive terms first, the interpreter in canonical
            // order: the two differ by round-off, relative to the largest component,
            // or absolutely (1e-15) where a result cancels to almost nothing.
            let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!(
                    (g - w).abs() <= 1e-12 * scale + 1e-15,
                    "{} component {k}: compiled {g}, interpreted {w}",
                    f.name
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 5000, "compared {compared} values");
}
