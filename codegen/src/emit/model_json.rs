//! `generated/model.json`: every generated function as a serialized expression DAG,
//! so that other tools can evaluate exactly the equations the Rust code evaluates.
//!
//! # Format `bentaxis-dag/2`
//!
//! ```text
//! {
//!   "format": "bentaxis-dag/2",
//!   "model": "model-dsl/models/pump.bax",
//!   "nodes": [ NODE, ... ],
//!   "functions": [ FUNCTION, ... ]
//! }
//! ```
//!
//! A NODE is an array `[id, op, ...]`: `id` names the node by a hash of what it
//! computes (`"n_1a2b3c4d"`), so a node keeps its id and its line when the model
//! changes elsewhere. The operands that follow `op` are numbers or the ids of
//! other nodes:
//! `["const", v]`, `["sym", SYMBOL]`, `["add", [a, b, ...]]`, `["mul", [a, b, ...]]`,
//! `["pow", base, exponent]`, `[f, x]` for `f` in `sin cos tan asin acos atan exp ln
//! abs sign` (`sign(0) = 0`), `["atan2", y, x]`, `["min", a, b]`, `["max", a, b]`,
//! and `["select", op, a, b, then, else]` with `op` in `< <= > >=`, meaning
//! `if a op b then then else else`. Nodes are listed by height, each after its
//! operands, so one pass in order evaluates them all.
//!
//! A SYMBOL is one of
//! - `{"kind": "param", "name": "R", "param": 6}`: parameter 6 of the parameter
//!   table (`bentaxis params` lists them, in SI); a family's parameter, which each
//!   member may set on its own, adds `"family": 0`, and reads the member's value;
//! - `{"kind": "coord", "name": "phi", "order": 1}`: a coordinate's value (0), rate
//!   (1) or acceleration (2);
//! - `{"kind": "index", "name": "i", "family": 0}`: the member index of a family;
//! - `{"kind": "state", "name": "p", "slice": "xf", "position": 0}`: a state, read
//!   from a member's own states (`xf`) or from the global ones (`xg`);
//! - `{"kind": "extern", "name": "A_S(phi_i)", "slice": "uf", "position": 0}`: the
//!   value of a runtime-function call, from the member's (`uf`) or the global (`ug`)
//!   slots;
//! - `{"kind": "sum", "name": "sum(Q_D)", "position": 0}`: a sum over a family's
//!   members (`sums`);
//! - `{"kind": "reaction", "name": "bore.force(Dp.e1)", "slice": "lf", "position": 0}`:
//!   a reaction component, from the member's (`lf`) or the global (`lg`) slice;
//!   `"friction"` is a friction slot, read the same way;
//! - `{"kind": "reaction_sum", "name": …, "position": 0}`: a family's reactions and
//!   loads on a global body, summed over its members (`rs`);
//! - `{"kind": "source", "name": "film", "slice": "w", "position": 1}`: the weight
//!   of a source's terms in the reaction solve (`w`): 1 in the whole solve.
//!
//! A FUNCTION is `{"name", "kind", "family", "entity", "signature", "ops", "outputs"}`
//! (`ops` its operation count), one
//! output a line: `outputs` is a list of `{"name", "shape", "nodes"}` where `shape`
//! is `[]` for a scalar, `[3]` for a vector, `[r, c]` for a matrix, and `nodes`
//! lists its entries' ids row by row; an array's output has `"labels"` (what each
//! entry is), a table's `"rows"` and `"columns"`. `entity` names the model entity the
//! function comes from (`family i / body piston`). A reaction block's function also
//! has `"block"`: its equations, unknowns and the positions they are solved into.

use super::Input;
use crate::plan::{Ret, Signature};
use crate::sym::{Cmp, Graph, Node, NodeId, Sym};
use serde_json::{Value, json};
use std::collections::{BTreeSet, HashMap};

/// One output of a function: its name, shape, entries, and the labels of an
/// array's entries or of a table's rows and columns.
struct Output {
    name: String,
    shape: Vec<usize>,
    nodes: Vec<NodeId>,
    labels: Option<(Vec<String>, Option<Vec<String>>)>,
}

fn flatten(ret: &Ret, name: &str, out: &mut Vec<Output>) {
    let plain = |name: &str, shape: Vec<usize>, nodes: Vec<NodeId>| Output {
        name: name.to_string(),
        shape,
        nodes,
        labels: None,
    };
    match ret {
        Ret::Scalar(n) => out.push(plain(name, vec![], vec![*n])),
        Ret::Vector(v) => out.push(plain(name, vec![3], v.to_vec())),
        Ret::Matrix(m) => out.push(plain(
            name,
            vec![3, 3],
            m.iter().flatten().copied().collect(),
        )),
        Ret::Array(v) => out.push(Output {
            name: name.to_string(),
            shape: vec![v.len()],
            nodes: v.iter().map(|(_, n)| *n).collect(),
            labels: Some((v.iter().map(|(l, _)| l.clone()).collect(), None)),
        }),
        Ret::Rows { rows, columns, .. } => out.push(Output {
            name: name.to_string(),
            shape: vec![rows.len(), columns.len()],
            nodes: rows.iter().flat_map(|(_, r)| r.iter().copied()).collect(),
            labels: Some((
                rows.iter().map(|(l, _)| l.clone()).collect(),
                Some(columns.clone()),
            )),
        }),
        Ret::Struct(_, fields) => {
            for (f, r) in fields {
                flatten(r, &join(name, f), out);
            }
        }
        Ret::Tuple(parts) => {
            for (part, r) in parts {
                flatten(r, &join(name, part), out);
            }
        }
    }
}

fn join(name: &str, part: &str) -> String {
    if name.is_empty() {
        part.to_string()
    } else {
        format!("{name}.{part}")
    }
}

/// Stable ids for every node reachable from `roots`, in evaluation order: by height,
/// then in canonical order; each id is a hash of the node's content, with a suffix
/// in the rare case two nodes share one.
fn node_ids(g: &Graph, roots: &[NodeId]) -> Vec<(NodeId, String)> {
    let order = g.topo(roots);
    let height = crate::naming::heights(g, &order);
    let mut sorted = order;
    sorted.sort_by(|a, b| height[a].cmp(&height[b]).then_with(|| g.cmp(*a, *b)));
    let mut taken = BTreeSet::new();
    sorted
        .into_iter()
        .map(|n| {
            let base = format!("n_{:08x}", g.key(n) >> 32);
            let mut id = base.clone();
            let mut k = 2;
            while taken.contains(&id) {
                id = format!("{base}_{k}");
                k += 1;
            }
            taken.insert(id.clone());
            (n, id)
        })
        .collect()
}

pub fn model_json(plan: &Input, model_path: &str, stats: &HashMap<&str, super::Stats>) -> String {
    let g = &plan.low.g;
    let model = plan.low.model;
    let mut flat = Vec::new();
    let mut roots = Vec::new();
    for f in &plan.functions {
        let mut outs = Vec::new();
        flatten(&f.ret, "", &mut outs);
        for o in &outs {
            roots.extend(o.nodes.iter().copied());
        }
        flat.push(outs);
    }
    let ids = node_ids(g, &roots);
    let id: HashMap<NodeId, &str> = ids.iter().map(|(n, s)| (*n, s.as_str())).collect();
    let mut nodes = Vec::new();
    for (n, name) in &ids {
        let refs = |t: &[NodeId]| t.iter().map(|m| id[m]).collect::<Vec<_>>();
        let v = match g.node(*n) {
            Node::Const(b) => json!([name, "const", f64::from_bits(*b)]),
            Node::Sym(s) => json!([name, "sym", symbol(plan, s)]),
            Node::Add(t) => json!([name, "add", refs(t)]),
            Node::Mul(t) => json!([name, "mul", refs(t)]),
            Node::Pow(b, e) => json!([name, "pow", id[b], id[e]]),
            Node::F1(f, x) => json!([name, f.name(), id[x]]),
            Node::F2(f, x, y) => json!([name, f.name(), id[x], id[y]]),
            Node::Select(c, [a, b, t, e]) => json!([
                name,
                "select",
                match c {
                    Cmp::Lt => "<",
                    Cmp::Le => "<=",
                    Cmp::Gt => ">",
                    Cmp::Ge => ">=",
                },
                id[a],
                id[b],
                id[t],
                id[e]
            ]),
        };
        nodes.push(v);
    }
    let line = |v: &Value| serde_json::to_string(v).expect("a JSON value serialises");
    let mut functions = Vec::new();
    for (f, outs) in plan.functions.iter().zip(flat) {
        let mut head = json!({
            "name": f.name,
            "kind": f.kind.word(),
            "family": f.family,
            "entity": super::provenance::of_function(model, f),
            "signature": match f.signature { Signature::Kinematic(_) => "kinematic", Signature::Family(_) => "family", Signature::Global => "global", Signature::Prelude(_) => "prelude", Signature::Member(_) => "member", Signature::GlobalStage => "global stage", Signature::Coefficients(_) => "coefficients" },
            "ops": stats[f.name.as_str()].ops,
        });
        // A reaction block's coefficients, with the function of its right-hand
        // sides: the linear system they form is solved for the unknowns.
        if let Some(b) = plan
            .reactions
            .scopes
            .iter()
            .flat_map(|s| &s.blocks)
            .find(|b| b.coefficients == f.name)
        {
            let e = &b.elimination;
            head["block"] = json!({
                "rhs": b.rhs,
                "n": e.n,
                "positions": b.positions,
                "entries": e.entries,
                "equations": e.equations,
                "unknowns": e.unknowns,
            });
        }
        let outputs: Vec<String> = outs
            .into_iter()
            .map(|o| {
                let mut v = json!({
                    "name": o.name,
                    "shape": o.shape,
                    "nodes": o.nodes.iter().map(|n| id[n]).collect::<Vec<_>>(),
                });
                match o.labels {
                    Some((labels, None)) => v["labels"] = json!(labels),
                    Some((rows, Some(columns))) => {
                        v["rows"] = json!(rows);
                        v["columns"] = json!(columns);
                    }
                    None => {}
                }
                format!("    {}", line(&v))
            })
            .collect();
        // The head's fields, then the outputs, one a line.
        let head = line(&head);
        let head = head.strip_suffix('}').expect("an object");
        functions.push(format!(
            "  {head},\"outputs\":[\n{}\n  ]}}",
            outputs.join(",\n")
        ));
    }
    let header = |v: &str| serde_json::to_string(v).expect("a string serialises");
    let nodes: Vec<String> = nodes.iter().map(|v| format!("  {}", line(v))).collect();
    format!(
        "{{\n\"format\": \"bentaxis-dag/2\",\n\"model\": {},\n\"about\": {},\n\"nodes\": [\n{}\n],\n\"functions\": [\n{}\n]\n}}\n",
        header(model_path),
        header(
            "Generated by `cargo xtask regen`; the format is documented in codegen/src/emit/model_json.rs and the README."
        ),
        nodes.join(",\n"),
        functions.join(",\n")
    )
}

fn symbol(plan: &Input, s: &Sym) -> Value {
    let model = plan.low.model;
    let g = &plan.low.g;
    match s {
        Sym::Param(k) => match model.params[*k as usize].family {
            Some(f) => {
                json!({"kind": "param", "name": model.params[*k as usize].name, "param": k, "family": f})
            }
            None => json!({"kind": "param", "name": model.params[*k as usize].name, "param": k}),
        },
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
        Sym::Extern(_) => {
            let (slice, position) = plan.layout.access(s).expect("a slot has a place");
            json!({"kind": "extern", "name": g.sym_name(s), "slice": slice, "position": position})
        }
        Sym::Sum(k) => json!({"kind": "sum", "name": g.sym_name(s), "position": k}),
        Sym::Reaction(_) => {
            let (slice, position) = plan.layout.access(s).expect("a reaction has a place");
            json!({"kind": "reaction", "name": g.sym_name(s), "slice": slice, "position": position})
        }
        Sym::ReactionSum(k) => {
            json!({"kind": "reaction_sum", "name": g.sym_name(s), "position": k})
        }
        Sym::Friction(_) => {
            let (slice, position) = plan.layout.access(s).expect("a friction slot has a place");
            json!({"kind": "friction", "name": g.sym_name(s), "slice": slice, "position": position})
        }
        Sym::Source(k) => {
            json!({"kind": "source", "name": model.sources[*k as usize].name, "slice": "w", "position": k})
        }
        Sym::Var(k) => json!({"kind": "var", "position": k}),
    }
}
