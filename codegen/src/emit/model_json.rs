//! `generated/model.json`: every generated function as a serialized expression DAG,
//! so that other tools can evaluate exactly the equations the Rust code evaluates.
//!
//! # Format `bentaxis-dag/1`
//!
//! ```text
//! {
//!   "format": "bentaxis-dag/1",
//!   "model": "model-dsl/models/pump.bax",
//!   "symbols": [ SYMBOL, ... ],
//!   "nodes": [ NODE, ... ],
//!   "functions": [ FUNCTION, ... ]
//! }
//! ```
//!
//! A SYMBOL is one of
//! - `{"kind": "param", "name": "R", "param": 6}`: parameter 6 of the parameter
//!   table (`bentaxis params` lists them, in SI);
//! - `{"kind": "coord", "name": "phi", "order": 1}`: a coordinate's value (0), rate
//!   (1) or acceleration (2);
//! - `{"kind": "index", "name": "i", "family": 0}`: the member index of a family;
//! - `{"kind": "state", "name": "p", "slice": "xf", "position": 0}`: a state, read
//!   from a member's own states (`xf`) or from the global ones (`xg`);
//! - `{"kind": "extern", "name": "A_S", "slice": "uf", "position": 0}`: the value of a
//!   runtime-function call, from the member's (`uf`) or the global (`ug`) slots;
//! - `{"kind": "sum", "position": 0}`: a sum over a family's members (`sums`);
//! - `{"kind": "reaction", "name": "bore", "slice": "lf", "position": 0}`: a reaction
//!   component, from the member's (`lf`) or the global (`lg`) slice; `"friction"`
//!   is a friction slot, read the same way;
//! - `{"kind": "reaction_sum", "position": 0}`: a family's reactions and loads on a
//!   global body, summed over its members (`rs`);
//! - `{"kind": "source", "name": "film", "slice": "w", "position": 1}`: the weight
//!   of a source's terms in the reaction solve (`w`): 1 in the whole solve.
//!
//! A NODE is an array whose first element names the operation; the others are
//! numbers or indices of earlier nodes:
//! `["const", v]`, `["sym", s]` (index into `symbols`), `["add", [a, b, ...]]`,
//! `["mul", [a, b, ...]]`, `["pow", base, exponent]`, `[f, x]` for `f` in `sin cos tan
//! asin acos atan exp ln abs sign` (`sign(0) = 0`), `["atan2", y, x]`,
//! `["min", a, b]`, `["max", a, b]`, and `["select", op, a, b, then, else]` with `op`
//! in `< <= > >=`, meaning `if a op b then then else else`.
//! Every node's operands come before it, so one pass in order evaluates them all.
//!
//! A FUNCTION is `{"name", "kind", "family", "source", "signature", "outputs"}` where
//! `outputs` is a list of `{"name", "shape", "nodes"}`: `shape` is `[]` for a scalar,
//! `[3]` for a vector, `[r, c]` for a matrix, and `nodes` lists its entries row by row.

use crate::plan::{Plan, Ret, Signature};
use crate::sym::{Cmp, F1, F2, Node, NodeId, Sym};
use serde_json::{Value, json};
use std::collections::HashMap;

fn flatten(ret: &Ret, name: &str, out: &mut Vec<(String, Vec<usize>, Vec<NodeId>)>) {
    match ret {
        Ret::Scalar(n) => out.push((name.to_string(), vec![], vec![*n])),
        Ret::Vector(v) => out.push((name.to_string(), vec![3], v.to_vec())),
        Ret::Matrix(m) => out.push((
            name.to_string(),
            vec![3, 3],
            m.iter().flatten().copied().collect(),
        )),
        Ret::Array(v) => out.push((name.to_string(), vec![v.len()], v.clone())),
        Ret::Rows(rows, width) => out.push((
            name.to_string(),
            vec![rows.len(), *width],
            rows.iter().flatten().copied().collect(),
        )),
        Ret::Struct(_, fields) => {
            for (f, r) in fields {
                let n = if name.is_empty() {
                    f.to_string()
                } else {
                    format!("{name}.{f}")
                };
                flatten(r, &n, out);
            }
        }
        Ret::Tuple(parts) => {
            for (k, r) in parts.iter().enumerate() {
                let n = if name.is_empty() {
                    k.to_string()
                } else {
                    format!("{name}.{k}")
                };
                flatten(r, &n, out);
            }
        }
    }
}

pub fn model_json(plan: &Plan, model_path: &str) -> String {
    let g = &plan.low.g;
    let model = plan.low.model;
    let mut functions = Vec::new();
    let mut roots = Vec::new();
    let mut flat = Vec::new();
    for f in &plan.functions {
        let mut outs = Vec::new();
        flatten(&f.ret, "", &mut outs);
        for (_, _, nodes) in &outs {
            roots.extend(nodes.iter().copied());
        }
        flat.push(outs);
    }
    let order = g.topo(&roots);
    let mut number: HashMap<NodeId, usize> = HashMap::new();
    let mut symbols: Vec<Value> = Vec::new();
    let mut symbol_number: HashMap<Sym, usize> = HashMap::new();
    let mut nodes = Vec::new();
    for &n in &order {
        let id = |m: &NodeId| number[m];
        let v = match g.node(n) {
            Node::Const(b) => json!(["const", f64::from_bits(*b)]),
            Node::Sym(s) => {
                let k = *symbol_number.entry(s.clone()).or_insert_with(|| {
                    symbols.push(symbol(plan, s));
                    symbols.len() - 1
                });
                json!(["sym", k])
            }
            Node::Add(t) => json!(["add", t.iter().map(id).collect::<Vec<_>>()]),
            Node::Mul(t) => json!(["mul", t.iter().map(id).collect::<Vec<_>>()]),
            Node::Pow(b, e) => json!(["pow", id(b), id(e)]),
            Node::F1(f, x) => json!([f1_name(*f), id(x)]),
            Node::F2(f, x, y) => json!([
                match f {
                    F2::Atan2 => "atan2",
                    F2::Min => "min",
                    F2::Max => "max",
                },
                id(x),
                id(y)
            ]),
            Node::Select(c, [a, b, t, e]) => json!([
                "select",
                match c {
                    Cmp::Lt => "<",
                    Cmp::Le => "<=",
                    Cmp::Gt => ">",
                    Cmp::Ge => ">=",
                },
                id(a),
                id(b),
                id(t),
                id(e)
            ]),
        };
        number.insert(n, nodes.len());
        nodes.push(v);
    }
    for (f, outs) in plan.functions.iter().zip(flat) {
        let outputs: Vec<Value> = outs
            .into_iter()
            .map(|(name, shape, ns)| json!({"name": name, "shape": shape, "nodes": ns.iter().map(|n| number[n]).collect::<Vec<_>>()}))
            .collect();
        let mut entry = json!({
            "name": f.name,
            "kind": f.kind.word(),
            "family": f.family,
            "source": model.source.location(f.span),
            "signature": match f.signature { Signature::Kinematic(_) => "kinematic", Signature::Family(_) => "family", Signature::Global => "global" },
            "outputs": outputs,
        });
        // A reaction block's outputs are its coefficients, then its right-hand
        // sides; the linear system they form is solved for the unknowns.
        if let Some(b) = plan
            .reactions
            .scopes
            .iter()
            .flat_map(|s| &s.blocks)
            .find(|b| b.system == f.name)
        {
            let e = &b.elimination;
            entry["block"] = json!({
                "n": e.n,
                "positions": b.positions,
                "entries": e.entries,
                "equations": e.equations,
                "unknowns": e.unknowns,
            });
        }
        functions.push(entry);
    }
    // One symbol, node and function a line, so that a model change reads as a diff.
    let list = |items: &[Value]| {
        items
            .iter()
            .map(|v| {
                format!(
                    "  {}",
                    serde_json::to_string(v).expect("a JSON value serialises")
                )
            })
            .collect::<Vec<_>>()
            .join(",\n")
    };
    let header = |v: &str| serde_json::to_string(v).expect("a string serialises");
    format!(
        "{{\n\"format\": \"bentaxis-dag/1\",\n\"model\": {},\n\"about\": {},\n\"symbols\": [\n{}\n],\n\"nodes\": [\n{}\n],\n\"functions\": [\n{}\n]\n}}\n",
        header(model_path),
        header(
            "Generated by `cargo xtask regen`; the format is documented in codegen/src/emit/model_json.rs and the README."
        ),
        list(&symbols),
        list(&nodes),
        list(&functions)
    )
}

fn f1_name(f: F1) -> &'static str {
    match f {
        F1::Sin => "sin",
        F1::Cos => "cos",
        F1::Tan => "tan",
        F1::Asin => "asin",
        F1::Acos => "acos",
        F1::Atan => "atan",
        F1::Exp => "exp",
        F1::Ln => "ln",
        F1::Abs => "abs",
        F1::Sign => "sign",
    }
}

fn symbol(plan: &Plan, s: &Sym) -> Value {
    let model = plan.low.model;
    match s {
        Sym::Param(k) => {
            json!({"kind": "param", "name": model.params[*k as usize].name, "param": k})
        }
        Sym::Coord { coord, order } => {
            json!({"kind": "coord", "name": model.coords[*coord as usize].name, "order": order})
        }
        Sym::Index(f) => {
            json!({"kind": "index", "name": model.families[*f as usize].index, "family": f})
        }
        Sym::State(k) => {
            let (slice, position) = plan.layout.access(s).expect("a state has a place");
            json!({"kind": "state", "name": model.states[*k as usize].name, "slice": slice, "position": position})
        }
        Sym::Extern(k) => {
            let (slice, position) = plan.layout.access(s).expect("a slot has a place");
            let func = plan.low.externs[*k as usize].func;
            json!({"kind": "extern", "name": model.externs[func].name, "slice": slice, "position": position})
        }
        Sym::Sum(k) => json!({"kind": "sum", "position": k}),
        Sym::Reaction(k) => {
            let (slice, position) = plan.layout.access(s).expect("a reaction has a place");
            let joint = &model.joints[plan.low.reaction_joint(*k as usize)];
            json!({"kind": "reaction", "name": joint.name, "slice": slice, "position": position})
        }
        Sym::ReactionSum(k) => json!({"kind": "reaction_sum", "position": k}),
        Sym::Friction(k) => {
            let (slice, position) = plan.layout.access(s).expect("a friction slot has a place");
            let joint = &model.joints[plan.low.friction_joints()[*k as usize / 6]];
            json!({"kind": "friction", "name": joint.name, "slice": slice, "position": position})
        }
        Sym::Source(k) => {
            json!({"kind": "source", "name": model.sources[*k as usize].name, "slice": "w", "position": k})
        }
        Sym::Var(k) => json!({"kind": "var", "position": k}),
    }
}
