//! Renders DAG nodes as Rust expressions, laid out by [`Doc`]. Parentheses are
//! inserted from operator precedence, so the printed code cannot mean anything other
//! than the tree.

use super::factor::{self, Part};
use super::layout::Doc;
use super::schedule::Branch;
use crate::naming::coord_binding;
use crate::sym::{Cmp, F1, F2, Graph, Node, NodeId, Sym};
use std::collections::HashMap;
use syn::Expr;

/// Binding strength of a rendered expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Prec {
    /// `if .. { } else { }`
    Lowest,
    Add,
    Mul,
    Unary,
    /// Method calls, field accesses, literals, names, parentheses.
    Postfix,
}

/// The binding a family function reads its member's own parameters by.
pub const OWN: &str = "own";

pub struct RustRenderer<'a> {
    pub g: &'a Graph,
    pub names: &'a HashMap<NodeId, String>,
    /// How a parameter is read: `p.R`.
    pub params: &'a [String],
    /// Whether each parameter is a family's, read from the member's own set
    /// (`own.Mp`, bound by [`OWN`]) rather than from the model's.
    pub own: &'a [bool],
    pub coords: &'a [String],
    pub index: &'a [String],
    /// The expression that holds the parameters (`p`, or `self`).
    pub params_expr: &'a str,
    /// Where states, runtime values and sums are read from.
    pub layout: &'a crate::plan::Layout,
    /// The statements computed inside each branch of a conditional
    /// ([`super::schedule::Schedule::blocks`]).
    pub blocks: &'a HashMap<Branch, Vec<(NodeId, String)>>,
}

fn at_least((d, p): (Doc, Prec), min: Prec) -> Doc {
    if p < min { Doc::paren(d) } else { d }
}

/// The constants clippy knows by name; emitting them as literals would be flagged,
/// and the names read better.
const NAMED: &[(&str, f64)] = &[
    ("PI", std::f64::consts::PI),
    ("TAU", std::f64::consts::TAU),
    ("E", std::f64::consts::E),
    ("FRAC_1_PI", std::f64::consts::FRAC_1_PI),
    ("FRAC_1_SQRT_2", std::f64::consts::FRAC_1_SQRT_2),
    ("FRAC_2_PI", std::f64::consts::FRAC_2_PI),
    ("FRAC_2_SQRT_PI", std::f64::consts::FRAC_2_SQRT_PI),
    ("FRAC_PI_2", std::f64::consts::FRAC_PI_2),
    ("FRAC_PI_3", std::f64::consts::FRAC_PI_3),
    ("FRAC_PI_4", std::f64::consts::FRAC_PI_4),
    ("FRAC_PI_6", std::f64::consts::FRAC_PI_6),
    ("FRAC_PI_8", std::f64::consts::FRAC_PI_8),
    ("LN_10", std::f64::consts::LN_10),
    ("LN_2", std::f64::consts::LN_2),
    ("LOG10_E", std::f64::consts::LOG10_E),
    ("LOG2_E", std::f64::consts::LOG2_E),
    ("LOG2_10", std::f64::consts::LOG2_10),
    ("LOG10_2", std::f64::consts::LOG10_2),
    ("SQRT_2", std::f64::consts::SQRT_2),
];

/// An `f64` literal in shortest round-trip form, or a named constant.
pub fn literal_doc(v: f64) -> (Doc, Prec) {
    if v < 0.0 {
        let inner = at_least(literal_doc(-v), Prec::Unary);
        return (Doc::cat(vec![Doc::atom("-"), inner]), Prec::Unary);
    }
    if let Some((name, _)) = NAMED.iter().find(|(_, c)| *c == v) {
        return (
            Doc::atom(format!("std::f64::consts::{name}")),
            Prec::Postfix,
        );
    }
    (Doc::atom(format!("{v:?}")), Prec::Postfix)
}

/// `literal_doc` as a syn expression, for tokens built with `quote!`.
pub fn literal(v: f64) -> (Expr, Prec) {
    let (d, p) = literal_doc(v);
    (syn::parse_str(&d.flat()).expect("a literal parses"), p)
}

impl RustRenderer<'_> {
    /// The expression for a node: its binding's name if it has one, else the node
    /// rendered in place.
    pub fn operand(&self, n: NodeId) -> (Doc, Prec) {
        if let Some(name) = self.names.get(&n) {
            return (
                Doc::name(name.clone(), super::layout::NOMINAL_TEMPORARY),
                Prec::Postfix,
            );
        }
        self.inline(n)
    }

    /// An operand in method-receiver position: a literal there needs its type.
    fn receiver(&self, n: NodeId) -> Doc {
        if !self.names.contains_key(&n)
            && let Some(v) = self.g.as_const(n)
            && v >= 0.0
            && !NAMED.iter().any(|(_, c)| *c == v)
        {
            return Doc::atom(format!("{v:?}_f64"));
        }
        at_least(self.operand(n), Prec::Postfix)
    }

    /// `recv.method(args)`.
    fn method(&self, recv: Doc, method: &str, args: Vec<Doc>) -> (Doc, Prec) {
        let call = if args.is_empty() {
            Doc::atom(format!(".{method}()"))
        } else {
            Doc::List {
                open: format!(".{method}("),
                items: args,
                close: ")".into(),
                pad: false,
            }
        };
        (Doc::cat(vec![recv, call]), Prec::Postfix)
    }

    /// The node rendered in place, its operands by [`Self::operand`].
    pub fn inline(&self, n: NodeId) -> (Doc, Prec) {
        let g = self.g;
        match g.node(n) {
            Node::Const(b) => literal_doc(f64::from_bits(*b)),
            Node::Sym(s) => {
                let text = match s {
                    Sym::Param(k) if self.own[*k as usize] => {
                        format!("{OWN}.{}", self.params[*k as usize])
                    }
                    Sym::Param(k) => format!("{}.{}", self.params_expr, self.params[*k as usize]),
                    Sym::Coord { coord, order } => {
                        coord_binding(&self.coords[*coord as usize], *order)
                    }
                    Sym::Index(k) => self.index[*k as usize].clone(),
                    Sym::Var(k) => format!("x{k}"),
                    Sym::State(_)
                    | Sym::Extern(_)
                    | Sym::Sum(_)
                    | Sym::Reaction(_)
                    | Sym::ReactionSum(_)
                    | Sym::Friction(_)
                    | Sym::Source(_) => {
                        let (slice, j) = self
                            .layout
                            .access(s)
                            .expect("every state, slot and sum has a place");
                        format!("{slice}[{j}]")
                    }
                };
                (
                    Doc::name(text, super::layout::NOMINAL_SYMBOL),
                    Prec::Postfix,
                )
            }
            Node::Add(terms) => self.sum(terms),
            Node::Mul(factors) => self.product(factors, false),
            Node::Pow(b, e) => self.power(*b, *e),
            // Rust's `signum` is ±1 at zero, the model's `sign` 0.
            Node::F1(F1::Sign, x) => (
                Doc::List {
                    open: "crate::sign(".into(),
                    items: vec![self.operand(*x).0],
                    close: ")".into(),
                    pad: false,
                },
                Prec::Postfix,
            ),
            Node::F1(f, x) => {
                let recv = self.receiver(*x);
                self.method(recv, f.name(), Vec::new())
            }
            Node::F2(F2::Min, x, hi) if self.clamp_of(*x, *hi).is_some() => {
                let (inner, lo) = self.clamp_of(*x, *hi).expect("checked");
                let recv = self.receiver(inner);
                let (lo, hi) = (literal_doc(lo).0, self.operand(*hi).0);
                self.method(recv, "clamp", vec![lo, hi])
            }
            Node::F2(f, x, y) => {
                let recv = self.receiver(*x);
                let arg = self.operand(*y).0;
                self.method(recv, f.name(), vec![arg])
            }
            Node::Select(c, [a, b, t, e]) => {
                let a = at_least(self.operand(*a), Prec::Add);
                let b = at_least(self.operand(*b), Prec::Add);
                let t = self.branch((n, true), *t);
                let e = self.branch((n, false), *e);
                let cond = Doc::Chain {
                    first: Box::new(a),
                    rest: vec![(op_text(*c), b)],
                    product: false,
                };
                (
                    Doc::If(Box::new(cond), Box::new(t), Box::new(e)),
                    Prec::Lowest,
                )
            }
        }
    }

    /// A branch's value, after the statements only that branch reads. The value
    /// itself is the branch's last statement when the branch holds it: it is
    /// written in place, not bound and returned.
    fn branch(&self, b: Branch, value: NodeId) -> Doc {
        let Some(stmts) = self.blocks.get(&b) else {
            return self.operand(value).0;
        };
        let lets: Vec<(String, Doc)> = stmts
            .iter()
            .filter(|(n, _)| *n != value)
            .map(|(n, name)| (name.clone(), self.inline(*n).0))
            .collect();
        let tail = if stmts.iter().any(|(n, _)| *n == value) {
            self.inline(value).0
        } else {
            self.operand(value).0
        };
        if lets.is_empty() {
            tail
        } else {
            Doc::Block(lets, Box::new(tail))
        }
    }

    /// `min(max(v, lo), hi)` with constant bounds `lo <= hi` is `v.clamp(lo, hi)`.
    fn clamp_of(&self, x: NodeId, hi: NodeId) -> Option<(NodeId, f64)> {
        let hi = self.g.as_const(hi)?;
        if self.names.contains_key(&x) {
            return None;
        }
        match self.g.node(x) {
            Node::F2(F2::Max, v, lo) => {
                let lo = self.g.as_const(*lo)?;
                (lo <= hi).then_some((*v, lo))
            }
            _ => None,
        }
    }

    /// The sum with its common factors taken out ([`factor`]): positive parts
    /// first, then `- part` for each negative one.
    fn sum(&self, terms: &[NodeId]) -> (Doc, Prec) {
        let parts = factor::factored(self.g, terms, |t| !self.names.contains_key(&t));
        self.parts(&parts, false)
    }

    /// `parts` added, each with its sign flipped if `flip`. A sum that is one part
    /// (one factor taken out of all its terms) is that part, with its own precedence.
    fn parts(&self, parts: &[Part], flip: bool) -> (Doc, Prec) {
        if let [p] = parts {
            return match self.part(p, flip) {
                (doc, false) => doc,
                (doc, true) => (
                    Doc::cat(vec![Doc::atom("-"), at_least(doc, Prec::Unary)]),
                    Prec::Unary,
                ),
            };
        }
        let mut pos = Vec::new();
        let mut neg = Vec::new();
        for p in parts {
            let (doc, negative) = self.part(p, flip);
            if negative {
                neg.push(doc);
            } else {
                pos.push(doc);
            }
        }
        let mut first: Option<Doc> = None;
        let mut rest = Vec::new();
        for term in pos {
            match first {
                None => first = Some(at_least(term, Prec::Add)),
                Some(_) => rest.push((" + ", at_least(term, Prec::Mul))),
            }
        }
        for term in neg {
            match first {
                None => {
                    let e = at_least(term, Prec::Unary);
                    first = Some(Doc::cat(vec![Doc::atom("-"), e]));
                }
                Some(_) => rest.push((" - ", at_least(term, Prec::Mul))),
            }
        }
        let first = first.expect("a sum has terms");
        (
            Doc::Chain {
                first: Box::new(first),
                rest,
                product: false,
            },
            Prec::Add,
        )
    }

    /// A part of a sum, with its sign flipped if `flip`: its magnitude, and whether
    /// it is subtracted. A group whose terms are all subtracted is subtracted
    /// itself, its sum written with the signs flipped. A term with a negative
    /// coefficient, a negative constant among them, is subtracted: `x - 1.0`.
    fn part(&self, p: &Part, flip: bool) -> ((Doc, Prec), bool) {
        match p {
            Part::Term(fs) => {
                // Written as its magnitude: a negative coefficient is the part's sign.
                let negative = self.subtracted(p);
                let doc = if fs.len() == 1 && !negative {
                    self.operand(fs[0])
                } else {
                    self.product(fs, negative)
                };
                (doc, negative != flip)
            }
            Part::Group(f, inner) => {
                let negative = self.subtracted(p) != flip;
                // Factors taken out of factors taken out: one product, `a * b * (…)`.
                let mut factors = vec![*f];
                let mut inner = inner;
                while let [Part::Group(g, deeper)] = inner.as_slice() {
                    factors.push(*g);
                    inner = deeper;
                }
                let sum = self.parts(inner, self.subtracted(p));
                let mut docs = factors.iter().map(|f| self.operand(*f));
                let first = at_least(docs.next().expect("a factor"), Prec::Mul);
                let mut rest: Vec<(&'static str, Doc)> =
                    docs.map(|d| (" * ", at_least(d, Prec::Unary))).collect();
                rest.push((" * ", Doc::paren(sum.0)));
                (
                    (
                        Doc::Chain {
                            first: Box::new(first),
                            rest,
                            product: true,
                        },
                        Prec::Mul,
                    ),
                    negative,
                )
            }
        }
    }

    /// Whether a part is written subtracted in its sum.
    fn subtracted(&self, p: &Part) -> bool {
        match p {
            Part::Term(fs) => fs
                .first()
                .and_then(|&f| self.g.as_const(f))
                .is_some_and(|c| c < 0.0),
            Part::Group(_, inner) => inner.iter().all(|q| self.subtracted(q)),
        }
    }

    /// A product: coefficient, numerator factors, then `/` the denominator.
    /// `flip` renders the product with the opposite sign of its coefficient.
    fn product(&self, factors: &[NodeId], flip: bool) -> (Doc, Prec) {
        let g = self.g;
        let mut coef = 1.0;
        let mut num: Vec<(Doc, Prec)> = Vec::new();
        let mut den: Vec<(Doc, Prec)> = Vec::new();
        for &f in factors {
            if let Some(c) = g.as_const(f) {
                coef *= c;
                continue;
            }
            if !self.names.contains_key(&f)
                && let Node::Pow(b, e) = g.node(f)
                && let Some(ev) = g.as_const(*e)
                && ev < 0.0
            {
                den.push(self.power_value(*b, -ev));
                continue;
            }
            num.push(self.operand(f));
        }
        if flip {
            coef = -coef;
        }
        let negative = coef < 0.0;
        let mag = coef.abs();
        if mag != 1.0 || num.is_empty() {
            num.insert(0, literal_doc(mag));
        }
        let single = (num.len() == 1 && den.is_empty()).then(|| num[0].clone());
        let mut num = num.into_iter();
        let first = at_least(num.next().expect("a factor"), Prec::Mul);
        let mut rest: Vec<(&'static str, Doc)> =
            num.map(|e| (" * ", at_least(e, Prec::Unary))).collect();
        if !den.is_empty() {
            let d = if den.len() == 1 {
                at_least(den.pop().expect("one"), Prec::Unary)
            } else {
                let mut it = den.into_iter();
                let first = at_least(it.next().expect("two"), Prec::Mul);
                let others = it.map(|x| (" * ", at_least(x, Prec::Unary))).collect();
                Doc::paren(Doc::Chain {
                    first: Box::new(first),
                    rest: others,
                    product: true,
                })
            };
            rest.push((" / ", d));
        }
        let mut out = if let Some(single) = single {
            single
        } else if rest.is_empty() {
            (first, Prec::Mul)
        } else {
            (
                Doc::Chain {
                    first: Box::new(first),
                    rest,
                    product: true,
                },
                Prec::Mul,
            )
        };
        if negative {
            let e = at_least(out, Prec::Unary);
            out = (Doc::cat(vec![Doc::atom("-"), e]), Prec::Unary);
        }
        out
    }

    /// `b^e` as `b^f · b^n` when `b^f`, with `f` the fraction of `e`, is already a
    /// named value: `x^-1.25` beside `x^-0.25` costs a division, not a `powf`.
    fn power_from_fraction(&self, b: NodeId, ev: f64) -> Option<(Doc, Prec)> {
        let whole = ev.trunc();
        let frac = ev - whole;
        if frac == 0.0 || whole == 0.0 || whole.abs() > 64.0 {
            return None;
        }
        let f = self.g.find_constant(frac)?;
        let known = self.g.find(&Node::Pow(b, f))?;
        let name = self.names.get(&known)?;
        let named = Doc::name(name.clone(), super::layout::NOMINAL_TEMPORARY);
        let recv = self.receiver(b);
        let n = whole.abs();
        let rest = if n == 1.0 {
            at_least(self.operand(b), Prec::Unary)
        } else {
            self.method(recv, "powi", vec![Doc::atom(format!("{}", n as i32))])
                .0
        };
        let op = if whole > 0.0 { " * " } else { " / " };
        Some((
            Doc::Chain {
                first: Box::new(named),
                rest: vec![(op, rest)],
                product: true,
            },
            Prec::Mul,
        ))
    }

    fn power(&self, b: NodeId, e: NodeId) -> (Doc, Prec) {
        if let Some(ev) = self.g.as_const(e)
            && let Some(d) = self.power_from_fraction(b, ev)
        {
            return d;
        }
        match self.g.as_const(e) {
            Some(ev) if ev < 0.0 => {
                let d = at_least(self.power_value(b, -ev), Prec::Unary);
                (
                    Doc::Chain {
                        first: Box::new(Doc::atom("1.0")),
                        rest: vec![(" / ", d)],
                        product: true,
                    },
                    Prec::Mul,
                )
            }
            Some(ev) => self.power_value(b, ev),
            None => {
                let recv = self.receiver(b);
                let arg = self.operand(e).0;
                self.method(recv, "powf", vec![arg])
            }
        }
    }

    /// `b^e` for a positive constant `e`.
    fn power_value(&self, b: NodeId, e: f64) -> (Doc, Prec) {
        let recv = self.receiver(b);
        if e == 1.0 {
            return self.operand(b);
        }
        if e == 0.5 {
            return self.method(recv, "sqrt", Vec::new());
        }
        if e == 0.25 {
            // The orifice law's regularised root: two square roots cost a tenth of
            // a `powf`, and each is correctly rounded.
            let root = self.method(recv, "sqrt", Vec::new()).0;
            return self.method(root, "sqrt", Vec::new());
        }
        if e.fract() == 0.0 && e <= 64.0 {
            return self.method(recv, "powi", vec![Doc::atom(format!("{}", e as i32))]);
        }
        if (e * 2.0).fract() == 0.0 && e < 64.0 {
            // x^(k + 1/2) = x^k · sqrt(x)
            let whole = if e.floor() == 1.0 {
                recv.clone()
            } else {
                self.method(
                    recv.clone(),
                    "powi",
                    vec![Doc::atom(format!("{}", e.floor() as i32))],
                )
                .0
            };
            let root = self.method(recv, "sqrt", Vec::new()).0;
            return (
                Doc::Chain {
                    first: Box::new(whole),
                    rest: vec![(" * ", root)],
                    product: true,
                },
                Prec::Mul,
            );
        }
        self.method(recv, "powf", vec![literal_doc(e).0])
    }
}

fn op_text(c: Cmp) -> &'static str {
    match c {
        Cmp::Lt => " < ",
        Cmp::Le => " <= ",
        Cmp::Gt => " > ",
        Cmp::Ge => " >= ",
    }
}
