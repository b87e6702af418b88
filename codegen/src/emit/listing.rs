//! `EQUATIONS.md`: every emitted function as a list of equations in plain notation,
//! so that a reviewer reads a model change as a diff of equations.

use super::Input;
use super::layout::{self, Doc};
use super::schedule::Schedule;
use crate::plan::{Derivative, Ret};
use crate::sym::{Graph, Node, NodeId, Sym};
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

fn wrap((d, p): (Doc, u8), min: u8) -> Doc {
    if p < min { Doc::paren(d) } else { d }
}

/// A number as a reader writes it: whole numbers without a fraction (`2`, `rp^2`),
/// π by name.
fn number_text(v: f64) -> String {
    if v == std::f64::consts::PI {
        "π".to_string()
    } else if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

fn number(v: f64) -> (Doc, u8) {
    let d = Doc::atom(number_text(v));
    if v < 0.0 { (d, NEG) } else { (d, ATOM) }
}

fn call(name: &str, args: Vec<Doc>) -> (Doc, u8) {
    (
        Doc::List {
            open: format!("{name}("),
            items: args,
            close: ")".into(),
            pad: false,
        },
        ATOM,
    )
}

impl Text<'_> {
    fn operand(&self, n: NodeId) -> (Doc, u8) {
        match self.names.get(&n) {
            Some(name) => (Doc::name(name.clone(), layout::NOMINAL_TEMPORARY), ATOM),
            None => self.inline(n),
        }
    }

    fn inline(&self, n: NodeId) -> (Doc, u8) {
        let g = self.g;
        match g.node(n) {
            Node::Const(b) => number(f64::from_bits(*b)),
            Node::Sym(s) => {
                // Slots are shown by long labels (`friction(bore).force.a1`); the
                // model's own names are short.
                let nominal = match s {
                    Sym::Param(_) | Sym::Coord { .. } | Sym::Index(_) | Sym::Var(_) => {
                        layout::NOMINAL_SYMBOL
                    }
                    _ => layout::NOMINAL_SLOT,
                };
                let text = match s {
                    Sym::Var(k) => format!("x{k}"),
                    other => g.sym_name(other),
                };
                (Doc::name(text, nominal), ATOM)
            }
            Node::Add(terms) => {
                let mut first = None;
                let mut rest = Vec::new();
                // Added terms first, then the subtracted ones, each in the sum's
                // order, as the Rust writes them: `b - a`, not `-a + b`.
                let (pos, neg): (Vec<_>, Vec<_>) =
                    terms.iter().map(|&t| self.signed(t)).partition(|(n, _)| !n);
                for (neg, body) in pos.into_iter().chain(neg) {
                    match (&first, neg) {
                        (None, false) => first = Some(wrap(body, ADD)),
                        (None, true) => {
                            first = Some(Doc::cat(vec![Doc::atom("-"), wrap(body, MUL)]))
                        }
                        (Some(_), false) => rest.push((" + ", wrap(body, MUL))),
                        (Some(_), true) => rest.push((" - ", wrap(body, MUL))),
                    }
                }
                (
                    Doc::Chain {
                        first: Box::new(first.expect("a sum has terms")),
                        rest,
                        product: false,
                    },
                    ADD,
                )
            }
            Node::Mul(factors) => {
                let (neg, body) = self.product(factors);
                if neg {
                    (Doc::cat(vec![Doc::atom("-"), wrap(body, MUL)]), NEG)
                } else {
                    body
                }
            }
            Node::Pow(b, e) => match g.as_const(*e) {
                Some(0.5) => call("sqrt", vec![self.operand(*b).0]),
                Some(-1.0) => (
                    Doc::cat(vec![Doc::atom("1/"), wrap(self.operand(*b), POW)]),
                    MUL,
                ),
                _ => (
                    Doc::cat(vec![
                        wrap(self.operand(*b), ATOM),
                        Doc::atom("^"),
                        wrap(self.operand(*e), ATOM),
                    ]),
                    POW,
                ),
            },
            Node::F1(f, x) => call(f.name(), vec![self.operand(*x).0]),
            Node::F2(f, x, y) => call(f.name(), vec![self.operand(*x).0, self.operand(*y).0]),
            Node::Select(c, [a, b, t, e]) => (
                Doc::Chain {
                    first: Box::new(Doc::cat(vec![
                        Doc::atom("if "),
                        self.operand(*a).0,
                        Doc::atom(format!(" {} ", c.symbol())),
                        self.operand(*b).0,
                    ])),
                    rest: vec![
                        (" then ", self.operand(*t).0),
                        (" else ", self.operand(*e).0),
                    ],
                    product: false,
                },
                0,
            ),
        }
    }

    /// A sum's term as a sign and a magnitude.
    fn signed(&self, t: NodeId) -> (bool, (Doc, u8)) {
        if !self.names.contains_key(&t) {
            if let Node::Mul(fs) = self.g.node(t) {
                return self.product(fs);
            }
            if let Some(c) = self.g.as_const(t)
                && c < 0.0
            {
                return (true, number(-c));
            }
        }
        (false, self.operand(t))
    }

    fn product(&self, factors: &[NodeId]) -> (bool, (Doc, u8)) {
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
                    call("sqrt", vec![self.operand(*b).0])
                } else {
                    (
                        Doc::cat(vec![
                            wrap(self.operand(*b), ATOM),
                            Doc::atom(format!("^{}", number_text(-ev))),
                        ]),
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
        let several = num.len() > 1 || !den.is_empty();
        let mut num = num.into_iter();
        let first = num.next().expect("a factor");
        let mut rest: Vec<(&'static str, Doc)> = num.map(|d| ("*", d)).collect();
        if !den.is_empty() {
            let d = if den.len() == 1 {
                den.pop().expect("one")
            } else {
                let mut it = den.into_iter();
                let first = it.next().expect("two");
                Doc::paren(Doc::Chain {
                    first: Box::new(first),
                    rest: it.map(|d| ("*", d)).collect(),
                    product: true,
                })
            };
            rest.push(("/", d));
        }
        let body = if rest.is_empty() {
            first
        } else {
            Doc::Chain {
                first: Box::new(first),
                rest,
                product: true,
            }
        };
        (coef < 0.0, (body, if several { MUL } else { ATOM }))
    }

    /// Writes a function's result: each value on a line of its own, named for
    /// what it is.
    fn ret(&self, r: &Ret, name: &str, out: &mut String) {
        let op = |n: &NodeId| self.operand(*n).0;
        let line = |out: &mut String, label: &str, d: Doc| {
            // A field that is a statement's binding of its own name was listed there.
            if d.flat() != label {
                writeln!(out, "{label} = {}", d.render(0)).unwrap();
            }
        };
        match r {
            Ret::Scalar(n) => line(out, name, op(n)),
            Ret::Vector(v) => line(out, name, Doc::array(v.iter().map(op).collect())),
            Ret::Matrix(m) => line(
                out,
                name,
                Doc::array(
                    m.iter()
                        .map(|row| Doc::array(row.iter().map(op).collect()))
                        .collect(),
                ),
            ),
            Ret::Struct(_, fields) => {
                for (f, v) in fields {
                    self.ret(v, f, out);
                }
            }
            Ret::Array(v) => {
                writeln!(out, "# {name}").unwrap();
                for (label, n) in v {
                    line(out, label, op(n));
                }
            }
            Ret::Rows {
                rows,
                columns,
                derivative,
            } => {
                if *columns == crate::plan::axes() {
                    for (label, row) in rows {
                        let d = Doc::array(row.iter().map(op).collect());
                        line(out, &format!("{name}({label})"), d);
                    }
                } else {
                    // Each entry as d(what is differentiated)/d(by what), in that
                    // order whichever way the table is stored: how the runtime
                    // lays the table out is not a change of the equations.
                    let entries: Vec<(&String, &String, NodeId)> = match derivative {
                        Derivative::RowByColumn => rows
                            .iter()
                            .flat_map(|(r, row)| {
                                columns.iter().zip(row).map(move |(c, n)| (r, c, *n))
                            })
                            .collect(),
                        Derivative::ColumnByRow => (0..columns.len())
                            .flat_map(|k| rows.iter().map(move |(r, row)| (&columns[k], r, row[k])))
                            .collect(),
                    };
                    writeln!(out, "# {name}: d(row)/d(column), where not 0").unwrap();
                    for (of, by, n) in entries {
                        if self.g.as_const(n) != Some(0.0) {
                            line(out, &format!("d({of})/d({by})"), op(&n));
                        }
                    }
                }
            }
            Ret::Tuple(parts) => {
                for (part, r) in parts {
                    self.ret(r, part, out);
                }
            }
        }
    }
}

/// The listing of every function, with provenance and operation counts.
pub fn listing(plan: &Input, names: &HashMap<NodeId, String>, model_path: &str) -> String {
    let g = &plan.low.g;
    let model = plan.low.model;
    let mut out = String::new();
    writeln!(out, "# Equations of the bentaxis model").unwrap();
    writeln!(out).unwrap();
    writeln!(
        out,
        "Generated by `cargo xtask regen` from `{model_path}`. Do not edit by hand.\n\
         Each section is one generated function. Names are the model's; `t_…` are shared\n\
         subexpressions, named by a hash of what they compute; `x'` and `x''` are time\n\
         derivatives. Units are SI. Sums are listed flat; the Rust takes their common\n\
         factors out, and each section's operations are the Rust's."
    )
    .unwrap();
    writeln!(out).unwrap();
    // The total line is the sections' own counts added up (what each function
    // computes, not what its stages hold), so it follows them.
    let intro = out;
    let mut out = String::new();
    let mut total = 0;
    writeln!(out).unwrap();
    writeln!(out, "## Derived parameters").unwrap();
    writeln!(out).unwrap();
    writeln!(out, "```text").unwrap();
    let empty = HashMap::new();
    let text = Text { g, names: &empty };
    for (k, n) in plan.derived {
        writeln!(
            out,
            "{} = {}",
            model.params[*k].name,
            text.operand(*n).0.render(0)
        )
        .unwrap();
    }
    writeln!(out, "```").unwrap();
    for f in &plan.functions {
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        let given = plan.stages.given(&f.name);
        let sched = Schedule::new(
            g,
            &roots,
            names,
            &BTreeSet::new(),
            matches!(f.ret, Ret::Scalar(_)),
            &given,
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
            super::provenance::of_function(model, f),
            sched.ops
        )
        .unwrap();
        total += sched.ops;
        writeln!(out).unwrap();
        writeln!(out, "```text").unwrap();
        for (n, name) in &sched.stmts {
            writeln!(out, "{name} = {}", text.inline(*n).0.render(0)).unwrap();
        }
        text.ret(&f.ret, "result", &mut out);
        writeln!(out, "```").unwrap();
    }
    reaction_structure(plan, &mut out);
    format!(
        "{intro}{} functions, {total} operations in all.\n{out}",
        plan.functions.len()
    )
}

/// The reaction solve's structure: each scope's blocks in solving order, with their
/// equations, unknowns and planned pivots, so that a change of a joint shows as a
/// change of the structure.
fn reaction_structure(plan: &Input, out: &mut String) {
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
