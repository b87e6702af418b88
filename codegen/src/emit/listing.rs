//! `EQUATIONS.md`: every emitted function as a list of equations in plain notation,
//! so that a reviewer reads a model change as a diff of equations.

use super::schedule::Schedule;
use crate::plan::{Plan, Ret};
use crate::sym::{Cmp, F1, F2, Graph, Node, NodeId, Sym};
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write;

struct Text<'a> {
    g: &'a Graph,
    names: &'a HashMap<NodeId, String>,
}

// Binding strength, as in the Rust renderer.
const ADD: u8 = 1;
const MUL: u8 = 2;
const NEG: u8 = 3;
const POW: u8 = 4;
const ATOM: u8 = 5;

fn wrap((s, p): (String, u8), min: u8) -> String {
    if p < min { format!("({s})") } else { s }
}

fn number(v: f64) -> (String, u8) {
    let s = if v == std::f64::consts::PI {
        "π".to_string()
    } else {
        format!("{v:?}")
    };
    if v < 0.0 { (s, NEG) } else { (s, ATOM) }
}

impl Text<'_> {
    fn operand(&self, n: NodeId) -> (String, u8) {
        match self.names.get(&n) {
            Some(name) => (name.clone(), ATOM),
            None => self.inline(n),
        }
    }

    fn inline(&self, n: NodeId) -> (String, u8) {
        let g = self.g;
        match g.node(n) {
            Node::Const(b) => number(f64::from_bits(*b)),
            Node::Sym(s) => (
                match s {
                    Sym::Var(k) => format!("x{k}"),
                    other => g.sym_name(other),
                },
                ATOM,
            ),
            Node::Add(terms) => {
                let mut out = String::new();
                for (k, &t) in terms.iter().enumerate() {
                    let (neg, body) = self.signed(t);
                    match (k, neg) {
                        (0, false) => out.push_str(&wrap(body, ADD)),
                        (0, true) => write!(out, "-{}", wrap(body, MUL)).unwrap(),
                        (_, false) => write!(out, " + {}", wrap(body, MUL)).unwrap(),
                        (_, true) => write!(out, " - {}", wrap(body, MUL)).unwrap(),
                    }
                }
                (out, ADD)
            }
            Node::Mul(factors) => {
                let (neg, body) = self.product(factors);
                if neg {
                    (format!("-{}", wrap(body, POW)), NEG)
                } else {
                    body
                }
            }
            Node::Pow(b, e) => match g.as_const(*e) {
                Some(0.5) => (format!("sqrt({})", self.operand(*b).0), ATOM),
                Some(-1.0) => (format!("1/{}", wrap(self.operand(*b), POW)), MUL),
                _ => (
                    format!(
                        "{}^{}",
                        wrap(self.operand(*b), ATOM),
                        wrap(self.operand(*e), ATOM)
                    ),
                    POW,
                ),
            },
            Node::F1(f, x) => {
                let name = match f {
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
                };
                (format!("{name}({})", self.operand(*x).0), ATOM)
            }
            Node::F2(f, x, y) => {
                let name = match f {
                    F2::Atan2 => "atan2",
                    F2::Min => "min",
                    F2::Max => "max",
                };
                (
                    format!("{name}({}, {})", self.operand(*x).0, self.operand(*y).0),
                    ATOM,
                )
            }
            Node::Select(c, [a, b, t, e]) => {
                let op = match c {
                    Cmp::Lt => "<",
                    Cmp::Le => "<=",
                    Cmp::Gt => ">",
                    Cmp::Ge => ">=",
                };
                (
                    format!(
                        "if {} {op} {} then {} else {}",
                        self.operand(*a).0,
                        self.operand(*b).0,
                        self.operand(*t).0,
                        self.operand(*e).0
                    ),
                    0,
                )
            }
        }
    }

    /// A sum's term as a sign and a magnitude.
    fn signed(&self, t: NodeId) -> (bool, (String, u8)) {
        if !self.names.contains_key(&t) {
            if let Node::Mul(fs) = self.g.node(t) {
                let (neg, body) = self.product(fs);
                return (neg, body);
            }
            if let Some(c) = self.g.as_const(t)
                && c < 0.0
            {
                return (true, number(-c));
            }
        }
        (false, self.operand(t))
    }

    fn product(&self, factors: &[NodeId]) -> (bool, (String, u8)) {
        let mut coef = 1.0;
        let mut num = Vec::new();
        let mut den = Vec::new();
        for &f in factors {
            if let Some(c) = self.g.as_const(f) {
                coef *= c;
                continue;
            }
            if let (false, Node::Pow(b, e)) = (self.names.contains_key(&f), self.g.node(f))
                && let Some(ev) = self.g.as_const(*e)
                && ev < 0.0
            {
                let d = if ev == -1.0 {
                    self.operand(*b)
                } else if ev == -0.5 {
                    (format!("sqrt({})", self.operand(*b).0), ATOM)
                } else {
                    (
                        format!("{}^{}", wrap(self.operand(*b), ATOM), number(-ev).0),
                        POW,
                    )
                };
                den.push(wrap(d, POW));
                continue;
            }
            num.push(wrap(self.operand(f), POW));
        }
        if coef.abs() != 1.0 || num.is_empty() {
            num.insert(0, number(coef.abs()).0);
        }
        let mut s = num.join("*");
        if !den.is_empty() {
            if den.len() == 1 {
                write!(s, "/{}", den[0]).unwrap();
            } else {
                write!(s, "/({})", den.join("*")).unwrap();
            }
        }
        let prec = if num.len() > 1 || !den.is_empty() {
            MUL
        } else {
            ATOM
        };
        (coef < 0.0, (s, prec))
    }

    fn ret(&self, r: &Ret, name: &str, out: &mut String) {
        let op = |n: &NodeId| self.operand(*n).0;
        match r {
            Ret::Scalar(n) => writeln!(out, "{name} = {}", op(n)).unwrap(),
            Ret::Vector(v) => writeln!(
                out,
                "{name} = [{}]",
                v.iter().map(op).collect::<Vec<_>>().join(", ")
            )
            .unwrap(),
            Ret::Matrix(m) => {
                let rows: Vec<String> = m
                    .iter()
                    .map(|row| format!("[{}]", row.iter().map(op).collect::<Vec<_>>().join(", ")))
                    .collect();
                writeln!(out, "{name} = [{}]", rows.join(", ")).unwrap();
            }
            Ret::Struct(_, fields) => {
                for (f, v) in fields {
                    self.ret(v, f, out);
                }
            }
            Ret::Array(v) => {
                let items: Vec<String> = v.iter().map(op).collect();
                writeln!(out, "{name} = [{}]", items.join(", ")).unwrap();
            }
            Ret::Rows(rows, _) => {
                for (k, row) in rows.iter().enumerate() {
                    let items: Vec<String> = row.iter().map(op).collect();
                    writeln!(out, "{name}[{k}] = [{}]", items.join(", ")).unwrap();
                }
            }
            Ret::Tuple(parts) => {
                for (k, part) in parts.iter().enumerate() {
                    self.ret(part, &format!("{name}.{k}"), out);
                }
            }
        }
    }
}

/// The listing of every function, with provenance and operation counts.
pub fn listing(plan: &Plan, names: &HashMap<NodeId, String>, model_path: &str) -> String {
    let g = &plan.low.g;
    let model = plan.low.model;
    let mut out = String::new();
    writeln!(out, "# Equations of the bentaxis model").unwrap();
    writeln!(out).unwrap();
    writeln!(
        out,
        "Generated by `cargo xtask regen` from `{model_path}`. Do not edit by hand.\n\
         Each section is one generated function. Names are the model's; `tN` are shared\n\
         subexpressions; `x'` and `x''` are time derivatives. Units are SI."
    )
    .unwrap();
    writeln!(out).unwrap();
    let total: usize = plan
        .functions
        .iter()
        .map(|f| {
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            g.op_count(&roots)
        })
        .sum();
    writeln!(
        out,
        "{} functions, {total} operations in all.",
        plan.functions.len()
    )
    .unwrap();
    writeln!(out).unwrap();
    writeln!(out, "## Derived parameters").unwrap();
    writeln!(out).unwrap();
    writeln!(out, "```text").unwrap();
    let empty = HashMap::new();
    let text = Text { g, names: &empty };
    for (k, n) in &plan.derived {
        writeln!(out, "{} = {}", model.params[*k].name, text.operand(*n).0).unwrap();
    }
    writeln!(out, "```").unwrap();
    for f in &plan.functions {
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        let sched = Schedule::new(
            g,
            &roots,
            names,
            &BTreeSet::new(),
            matches!(f.ret, Ret::Scalar(_)),
        );
        let text = Text {
            g,
            names: &sched.names,
        };
        writeln!(out).unwrap();
        writeln!(
            out,
            "## {} `{}`{}",
            f.kind.word(),
            f.entity,
            super::rust::family_note(model, f.family)
        )
        .unwrap();
        writeln!(out).unwrap();
        writeln!(
            out,
            "`{}` · `{}` · {} operations",
            f.name,
            model.source.location(f.span),
            g.op_count(&roots)
        )
        .unwrap();
        writeln!(out).unwrap();
        writeln!(out, "```text").unwrap();
        for (n, name) in &sched.stmts {
            writeln!(out, "{name} = {}", text.inline(*n).0).unwrap();
        }
        text.ret(&f.ret, "result", &mut out);
        writeln!(out, "```").unwrap();
    }
    reaction_structure(plan, &mut out);
    out
}

/// The reaction solve's structure: each scope's blocks in solving order, with their
/// equations, unknowns and planned pivots, so that a change of a joint shows as a
/// change of the structure.
fn reaction_structure(plan: &Plan, out: &mut String) {
    let model = plan.low.model;
    for s in &plan.reactions.scopes {
        writeln!(out).unwrap();
        match s.family {
            Some(f) => writeln!(
                out,
                "## reaction solve of each member over `{}`",
                model.families[f].index
            ),
            None => writeln!(out, "## reaction solve of the global bodies"),
        }
        .unwrap();
        for b in &s.blocks {
            let e = &b.elimination;
            writeln!(out).unwrap();
            writeln!(
                out,
                "Block `{}`: {}, {} nonzero, pivots in order:",
                b.name,
                if e.n == 1 {
                    "1 equation".to_string()
                } else {
                    format!("{} equations", e.n)
                },
                e.entries.len()
            )
            .unwrap();
            writeln!(out).unwrap();
            for step in &e.steps {
                writeln!(
                    out,
                    "- {} for {}",
                    e.equations[step.row], e.unknowns[step.col]
                )
                .unwrap();
            }
        }
    }
}
