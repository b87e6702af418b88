//! The emitted Rust computes exactly what the symbolic engine means: every generated
//! function, compiled, agrees with the engine's interpreter on the same DAG at random
//! states. This is the test of the printer (precedence, literals, powers, clamps).

use bentaxis_tests::*;
use codegen::plan::{Kind, plan};
use codegen::verify::{eval, param_values};
use generated::{BODIES, CLOSURES, Coords, OUTPUTS, OutputValue, Params, REQUIREMENTS};
use model_dsl::{PUMP_MODEL, PUMP_MODEL_PATH, Source};

fn compiled(kind: Kind, entity: &str, p: &Params, q: &Coords, i: usize) -> Vec<f64> {
    let find =
        |name: &str, list: &[&str]| list.iter().position(|n| *n == name).expect("in the table");
    match kind {
        Kind::Body => {
            let names: Vec<&str> = BODIES.iter().map(|b| b.name).collect();
            let m = (BODIES[find(entity, &names)].motion)(p, q, i);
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
            match (OUTPUTS[find(entity, &names)].eval)(p, q, i) {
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
    }
}

#[test]
fn compiled_functions_match_the_interpreter() {
    let model = model_dsl::load(Source::new(PUMP_MODEL_PATH, PUMP_MODEL)).unwrap();
    let plan = plan(&model).unwrap();
    let p = reference();
    let values = param_values(&plan, &p.values());
    assert_eq!(values, p.values().to_vec(), "derived parameters agree");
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
        for f in &plan.functions {
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            let want = eval(
                &plan,
                &roots,
                &values,
                &[q.phi, q.theta],
                f.family.map(|_| i as f64),
            );
            let got = compiled(f.kind, &f.entity, &p, &q, i);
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
