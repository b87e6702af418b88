//! `generated/model.json` holds the same equations as the generated Rust: an evaluator
//! written here from the format's documentation alone reproduces the compiled
//! functions.

use bentaxis::physics::reactions::{Member, Snapshot};
use bentaxis_tests::{Rng, reference, root};
use generated::{
    BODIES, Coords, FAMILY_SYSTEMS, FamilyJacobian, OUTPUTS, OutputValue, Params, Vars,
};
use serde_json::Value;
use std::collections::HashMap;

struct Dag {
    doc: Value,
}

/// The values a function reads.
struct Inputs<'a> {
    p: &'a Params,
    q: &'a Coords,
    index: f64,
    xf: &'a [f64],
    xg: &'a [f64],
    uf: &'a [f64],
    ug: &'a [f64],
    lf: &'a [f64],
    lg: &'a [f64],
    rs: &'a [f64],
}

impl Dag {
    fn load() -> Dag {
        let text = std::fs::read_to_string(root().join("generated/model.json")).unwrap();
        let doc: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(doc["format"], "bentaxis-dag/2");
        Dag { doc }
    }

    fn symbol(&self, s: &Value, x: &Inputs) -> f64 {
        let pos = |key: &str| s[key].as_u64().unwrap() as usize;
        match s["kind"].as_str().unwrap() {
            // A family's parameter is the member's own.
            "param" if s.get("family").is_some() => {
                x.p.member_i(x.index as usize)
                    .get(s["name"].as_str().unwrap())
                    .unwrap()
            }
            "param" => x.p.values()[pos("param")],
            "coord" => {
                let c = if s["name"] == "phi" {
                    x.q.phi
                } else {
                    x.q.theta
                };
                c[pos("order")]
            }
            "index" => x.index,
            // Global functions read the family sums; this test evaluates family
            // functions, which do not, so any value serves for the others.
            "sum" => 0.0,
            "state" | "extern" => {
                let slice = match s["slice"].as_str().unwrap() {
                    "xf" => x.xf,
                    "xg" => x.xg,
                    "uf" => x.uf,
                    _ => x.ug,
                };
                slice[pos("position")]
            }
            "reaction" | "friction" => {
                let slice = match s["slice"].as_str().unwrap() {
                    "lf" => x.lf,
                    _ => x.lg,
                };
                slice[pos("position")]
            }
            "reaction_sum" => x.rs[pos("position")],
            // The compiled code is called for the whole solve: every source acts.
            "source" => 1.0,
            other => panic!("unknown symbol kind `{other}`"),
        }
    }

    /// Every node's value, by id, evaluated in the file's order.
    fn eval(&self, x: &Inputs) -> HashMap<String, f64> {
        let mut v: HashMap<String, f64> = HashMap::new();
        for node in self.doc["nodes"].as_array().unwrap() {
            let n = node.as_array().unwrap();
            let arg = |k: usize| v[n[k].as_str().unwrap()];
            let list = |k: usize| {
                n[k].as_array()
                    .unwrap()
                    .iter()
                    .map(|i| v[i.as_str().unwrap()])
            };
            let value = match n[1].as_str().unwrap() {
                "const" => n[2].as_f64().unwrap(),
                "sym" => self.symbol(&n[2], x),
                "add" => list(2).sum(),
                "mul" => list(2).product(),
                "pow" => {
                    let (b, e) = (arg(2), arg(3));
                    if e.fract() == 0.0 {
                        b.powi(e as i32)
                    } else if e == 0.5 {
                        b.sqrt()
                    } else {
                        b.powf(e)
                    }
                }
                "sin" => arg(2).sin(),
                "cos" => arg(2).cos(),
                "tan" => arg(2).tan(),
                "asin" => arg(2).asin(),
                "acos" => arg(2).acos(),
                "atan" => arg(2).atan(),
                "exp" => arg(2).exp(),
                "ln" => arg(2).ln(),
                "abs" => arg(2).abs(),
                "sign" => {
                    let a = arg(2);
                    if a > 0.0 {
                        1.0
                    } else if a < 0.0 {
                        -1.0
                    } else {
                        0.0
                    }
                }
                "atan2" => arg(2).atan2(arg(3)),
                "min" => arg(2).min(arg(3)),
                "max" => arg(2).max(arg(3)),
                "select" => {
                    let (a, b) = (arg(3), arg(4));
                    let holds = match n[2].as_str().unwrap() {
                        "<" => a < b,
                        "<=" => a <= b,
                        ">" => a > b,
                        _ => a >= b,
                    };
                    if holds { arg(5) } else { arg(6) }
                }
                other => panic!("unknown operation `{other}`"),
            };
            let id = n[0].as_str().unwrap().to_string();
            assert!(v.insert(id, value).is_none(), "a node id repeats");
        }
        v
    }

    /// A function's outputs, flattened, from the node values.
    fn function(&self, name: &str, values: &HashMap<String, f64>) -> Vec<f64> {
        let f = self.doc["functions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["name"] == name)
            .unwrap();
        f["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|o| {
                o["nodes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|n| values[n.as_str().unwrap()])
            })
            .collect()
    }
}

#[track_caller]
fn close(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= 1e-12 * scale + 1e-15,
            "{what}: {g} against {w}"
        );
    }
}

/// The reference pump with members whose parameters differ from the nominal ones and
/// from each other, so that a member's function reading the nominal values would not
/// reproduce the compiled code.
fn unequal_members() -> generated::Params {
    let mut p = reference();
    let f = generated::FAMILIES
        .iter()
        .position(|f| f.index == "i")
        .unwrap();
    for i in 1..=9 {
        let k = i as f64;
        let own = p.nominal_i();
        for (name, v) in [
            ("Mp", own.Mp * (1.0 + 0.01 * k)),
            ("MCR", own.MCR * (1.0 - 0.01 * k)),
            ("rWP", own.rWP + 1e-4 * k),
            ("V_dead", 1e-9 * k),
            ("port_timing", 1e-3 * k),
            ("h_bore", own.h_bore * (1.0 + 0.02 * k)),
        ] {
            assert!(p.set_member(f, i, name, v), "{name}");
        }
    }
    p
}

#[test]
fn an_independent_evaluator_reproduces_the_compiled_code() {
    let dag = Dag::load();
    let p = unequal_members();
    let mut rng = Rng::new(8);
    for _ in 0..10 {
        let q = Coords {
            phi: [
                rng.between(0.0, 6.3),
                rng.between(50.0, 300.0),
                rng.between(-1e3, 1e3),
            ],
            theta: [
                rng.between(0.0, 0.7),
                rng.between(-5.0, 5.0),
                rng.between(-100.0, 100.0),
            ],
        };
        let i = 1 + (rng.uniform() * 9.0) as usize;
        let xf = [rng.between(1e6, 2e7), rng.between(-1e-5, 1e-5)];
        let xg = [rng.between(0.015, 0.02), rng.between(0.01, 0.015)];
        let uf: Vec<f64> = (0..FAMILY_SYSTEMS[0].externs.len())
            .map(|_| rng.between(0.0, 1.5e-4))
            .collect();
        let x = Inputs {
            p: &p,
            q: &q,
            index: i as f64,
            xf: &xf,
            xg: &xg,
            uf: &uf,
            ug: &[],
            // The functions compared here read no reactions; the nodes that do
            // are evaluated all the same.
            lf: &[0.0; 256],
            lg: &[0.0; 256],
            rs: &[0.0; 256],
        };
        let values = dag.eval(&x);

        let m = BODIES
            .iter()
            .find(|b| b.name == "piston")
            .unwrap()
            .motion_at(&p, &q, i);
        let mut want: Vec<f64> = m.rotation.iter().flatten().copied().collect();
        for v in [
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
            want.extend(v);
        }
        close(&dag.function("body_piston", &values), &want, "body_piston");

        let stroke = match (OUTPUTS.iter().find(|o| o.name == "stroke").unwrap().eval)(
            &p,
            &q,
            &Vars::EMPTY,
            i,
        ) {
            OutputValue::Scalar(v) => v,
            _ => unreachable!(),
        };
        close(
            &dag.function("output_stroke", &values),
            &[stroke],
            "output_stroke",
        );

        let fs = &FAMILY_SYSTEMS[0];
        let prelude = bentaxis_tests::preludes(&p, &q, &xg, &[]);
        let v = prelude.vars(Vars {
            own: &xf,
            global: &xg,
            ext_own: &uf,
            ext_global: &[],
            ..Vars::EMPTY
        });
        let stage = bentaxis_tests::member_stages(&p, &q, &v, fs.family, i);
        let v = stage.vars(v);
        let (r, t) = bentaxis_tests::member_rates(fs, &p, &q, &v, i);
        close(
            &dag.function("family_i_rates", &values),
            &[r, t].concat(),
            "family_i_rates",
        );
        let (no, ng, nt) = (fs.states.len(), xg.len(), fs.sums.len());
        let (mut a, mut b, mut c, mut d) = (
            vec![0.0; no * no],
            vec![0.0; no * ng],
            vec![0.0; nt * no],
            vec![0.0; nt * ng],
        );
        let mut j = FamilyJacobian {
            rates_own: &mut a,
            rates_global: &mut b,
            sums_own: &mut c,
            sums_global: &mut d,
        };
        (fs.jacobian)(&p, &q, &v, i, &mut j);
        close(
            &dag.function("family_i_jacobian", &values),
            &[a, b, c, d].concat(),
            "family_i_jacobian",
        );

        // The free coordinates' generalized forces and inertia of a member.
        let scope = generated::GENERALIZED
            .iter()
            .find(|s| s.family == Some(0))
            .expect("the pistons' family has generalized forces");
        let v = Vars {
            lam_own: &[0.0; 256],
            ..v
        };
        close(
            &dag.function("generalized_i", &values),
            &(scope.force)(&p, &q, &v, i),
            "generalized_i",
        );
        close(
            &dag.function("generalized_inertia_i", &values),
            &(scope.inertia)(&p, &q, &v, i),
            "generalized_inertia_i",
        );
        let mut slots = vec![0.0; generated::N_COORDS * scope.slots.len()];
        (scope.coefficients)(&p, &q, &v, i, &mut slots);
        close(
            &dag.function("generalized_slots_i", &values),
            &slots,
            "generalized_slots_i",
        );
    }
}

/// Gaussian elimination with partial pivoting, written here: the reference the
/// generated elimination is held to.
fn dense_solve(n: usize, entries: &[(usize, usize)], e: &[f64], rhs: &[f64]) -> Vec<f64> {
    let mut a = vec![vec![0.0; n + 1]; n];
    for (&(r, c), v) in entries.iter().zip(e) {
        a[r][c] = *v;
    }
    for (r, b) in rhs.iter().enumerate() {
        a[r][n] = *b;
    }
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        let pivot = a[c].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != c {
                let l = row[c] / pivot[c];
                for (x, y) in row[c..].iter_mut().zip(&pivot[c..]) {
                    *x -= l * y;
                }
            }
        }
    }
    (0..n).map(|r| a[r][n] / a[r][r]).collect()
}

/// Every reaction block: its coefficients and right-hand sides from the DAG, solved
/// here, give the components the compiled solve returns.
#[test]
fn the_reaction_blocks_solve_to_the_compiled_reactions() {
    let dag = Dag::load();
    let p = unequal_members();
    let mut rng = Rng::new(9);
    let blocks: Vec<&Value> = dag.doc["functions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f.get("block").is_some())
        .collect();
    assert!(blocks.len() > 5, "{} blocks", blocks.len());
    for _ in 0..10 {
        let q = Coords {
            phi: [
                rng.between(0.0, 6.3),
                rng.between(50.0, 300.0),
                rng.between(-1e3, 1e3),
            ],
            theta: [
                rng.between(0.0, 0.7),
                rng.between(-5.0, 5.0),
                rng.between(-100.0, 100.0),
            ],
        };
        let xf: Vec<[f64; 2]> = (0..9).map(|_| [rng.between(1e6, 3e7), 0.0]).collect();
        let uf = vec![0.0; FAMILY_SYSTEMS[0].externs.len()];
        let xg = [0.015, 0.012];
        let sums = vec![0.0; FAMILY_SYSTEMS[0].sums.len()];
        let s = Snapshot {
            p: &p,
            q,
            members: (0..9)
                .map(|k| Member {
                    family: 0,
                    index: k + 1,
                    own: &xf[k],
                    ext_own: &uf,
                })
                .collect(),
            global: &xg,
            ext_global: &[],
            sums: &sums,
            friction: true,
        };
        let lam = s.solve().unwrap();
        let i = 1 + (rng.uniform() * 9.0) as usize;
        let own = &lam.family.iter().find(|(_, k, _)| *k == i).unwrap().2;
        let x = Inputs {
            p: &p,
            q: &q,
            index: i as f64,
            xf: &xf[i - 1],
            xg: &xg,
            uf: &uf,
            ug: &[],
            lf: own,
            lg: &lam.global,
            rs: &lam.sums,
        };
        let values = dag.eval(&x);
        for f in &blocks {
            let b = &f["block"];
            let n = b["n"].as_u64().unwrap() as usize;
            let entries: Vec<(usize, usize)> = b["entries"]
                .as_array()
                .unwrap()
                .iter()
                .map(|rc| {
                    (
                        rc[0].as_u64().unwrap() as usize,
                        rc[1].as_u64().unwrap() as usize,
                    )
                })
                .collect();
            let e = dag.function(f["name"].as_str().unwrap(), &values);
            let rhs = dag.function(b["rhs"].as_str().unwrap(), &values);
            assert_eq!((e.len(), rhs.len()), (entries.len(), n), "{}", f["name"]);
            let solved = dense_solve(n, &entries, &e, &rhs);
            let compiled = if !f["family"].is_null() {
                own
            } else {
                &lam.global
            };
            let want: Vec<f64> = b["positions"]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| compiled[k.as_u64().unwrap() as usize])
                .collect();
            // Round-off is judged against the scope's largest component: a block
            // whose unknowns nearly vanish (an oil column's moment) keeps the
            // absolute error of the forces around it.
            let scale = compiled.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (g, w) in solved.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= 1e-12 * scale,
                    "{}: {g} against {w} (scope scale {scale:e})",
                    f["name"]
                );
            }
        }
    }
}
