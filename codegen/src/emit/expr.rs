//! Renders DAG nodes as syn expressions. Parentheses are inserted from operator
//! precedence, so the printed code cannot mean anything other than the tree.

use super::schedule::coord_binding;
use crate::sym::{Cmp, F1, F2, Graph, Node, NodeId, Sym};
use proc_macro2::Span;
use quote::format_ident;
use std::collections::HashMap;
use syn::{Expr, parse_quote};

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

pub struct RustRenderer<'a> {
    pub g: &'a Graph,
    pub names: &'a HashMap<NodeId, String>,
    /// How a parameter is read: `p.R`.
    pub params: &'a [String],
    pub coords: &'a [String],
    pub index: &'a [String],
    /// The expression that holds the parameters (`p`, or `self`).
    pub params_expr: &'a str,
    /// Where states, runtime values and sums are read from.
    pub layout: &'a crate::plan::Layout,
}

fn paren(e: Expr) -> Expr {
    Expr::Paren(syn::ExprParen {
        attrs: Vec::new(),
        paren_token: Default::default(),
        expr: Box::new(e),
    })
}

fn at_least((e, p): (Expr, Prec), min: Prec) -> Expr {
    if p < min { paren(e) } else { e }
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
pub fn literal(v: f64) -> (Expr, Prec) {
    if v < 0.0 {
        let inner = at_least(literal(-v), Prec::Unary);
        return (parse_quote!(-#inner), Prec::Unary);
    }
    if let Some((name, _)) = NAMED.iter().find(|(_, c)| *c == v) {
        let id = format_ident!("{}", name);
        return (parse_quote!(std::f64::consts::#id), Prec::Postfix);
    }
    let text = format!("{v:?}");
    let lit = syn::LitFloat::new(&text, Span::call_site());
    (
        Expr::Lit(syn::ExprLit {
            attrs: Vec::new(),
            lit: syn::Lit::Float(lit),
        }),
        Prec::Postfix,
    )
}

impl RustRenderer<'_> {
    /// The expression for a node: its binding's name if it has one, else the node
    /// rendered in place.
    pub fn operand(&self, n: NodeId) -> (Expr, Prec) {
        if let Some(name) = self.names.get(&n) {
            let id = format_ident!("{}", name);
            return (parse_quote!(#id), Prec::Postfix);
        }
        self.inline(n)
    }

    /// An operand in method-receiver position: a literal there needs its type.
    fn receiver(&self, n: NodeId) -> Expr {
        if !self.names.contains_key(&n)
            && let Some(v) = self.g.as_const(n)
            && v >= 0.0
            && !NAMED.iter().any(|(_, c)| *c == v)
        {
            let lit = syn::LitFloat::new(&format!("{v:?}_f64"), Span::call_site());
            return Expr::Lit(syn::ExprLit {
                attrs: Vec::new(),
                lit: syn::Lit::Float(lit),
            });
        }
        at_least(self.operand(n), Prec::Postfix)
    }

    /// The node rendered in place, its operands by [`Self::operand`].
    pub fn inline(&self, n: NodeId) -> (Expr, Prec) {
        let g = self.g;
        match g.node(n) {
            Node::Const(b) => literal(f64::from_bits(*b)),
            Node::Sym(s) => {
                let e: Expr = match s {
                    Sym::Param(k) => {
                        let base = format_ident!("{}", self.params_expr);
                        let f = format_ident!("{}", self.params[*k as usize]);
                        parse_quote!(#base.#f)
                    }
                    Sym::Coord { coord, order } => {
                        let id = format_ident!(
                            "{}",
                            coord_binding(&self.coords[*coord as usize], *order)
                        );
                        parse_quote!(#id)
                    }
                    Sym::Index(k) => {
                        let id = format_ident!("{}", self.index[*k as usize]);
                        parse_quote!(#id)
                    }
                    Sym::Var(k) => {
                        let id = format_ident!("x{}", k);
                        parse_quote!(#id)
                    }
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
                        let id = format_ident!("{}", slice);
                        let j = proc_macro2::Literal::usize_unsuffixed(j);
                        parse_quote!(#id[#j])
                    }
                };
                (e, Prec::Postfix)
            }
            Node::Add(terms) => self.sum(terms),
            Node::Mul(factors) => self.product(factors, false),
            Node::Pow(b, e) => self.power(*b, *e),
            Node::F1(f, x) => {
                let recv = self.receiver(*x);
                let e: Expr = match f {
                    F1::Sin => parse_quote!(#recv.sin()),
                    F1::Cos => parse_quote!(#recv.cos()),
                    F1::Tan => parse_quote!(#recv.tan()),
                    F1::Asin => parse_quote!(#recv.asin()),
                    F1::Acos => parse_quote!(#recv.acos()),
                    F1::Atan => parse_quote!(#recv.atan()),
                    F1::Exp => parse_quote!(#recv.exp()),
                    F1::Ln => parse_quote!(#recv.ln()),
                    F1::Abs => parse_quote!(#recv.abs()),
                    F1::Sign => {
                        let arg = self.operand(*x).0;
                        parse_quote!(crate::sign(#arg))
                    }
                };
                (e, Prec::Postfix)
            }
            Node::F2(F2::Min, x, hi) if self.clamp_of(*x, *hi).is_some() => {
                let (inner, lo) = self.clamp_of(*x, *hi).expect("checked");
                let recv = self.receiver(inner);
                let (lo, hi) = (literal(lo).0, self.operand(*hi).0);
                (parse_quote!(#recv.clamp(#lo, #hi)), Prec::Postfix)
            }
            Node::F2(f, x, y) => {
                let recv = self.receiver(*x);
                let arg = self.operand(*y).0;
                let e: Expr = match f {
                    F2::Atan2 => parse_quote!(#recv.atan2(#arg)),
                    F2::Min => parse_quote!(#recv.min(#arg)),
                    F2::Max => parse_quote!(#recv.max(#arg)),
                };
                (e, Prec::Postfix)
            }
            Node::Select(c, [a, b, t, e]) => {
                let a = at_least(self.operand(*a), Prec::Add);
                let b = at_least(self.operand(*b), Prec::Add);
                let t = self.operand(*t).0;
                let e = self.operand(*e).0;
                let cond: Expr = match c {
                    Cmp::Lt => parse_quote!(#a < #b),
                    Cmp::Le => parse_quote!(#a <= #b),
                    Cmp::Gt => parse_quote!(#a > #b),
                    Cmp::Ge => parse_quote!(#a >= #b),
                };
                (parse_quote!(if #cond { #t } else { #e }), Prec::Lowest)
            }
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

    /// Positive terms first, then `- term` for each negative one.
    fn sum(&self, terms: &[NodeId]) -> (Expr, Prec) {
        let mut pos = Vec::new();
        let mut neg = Vec::new();
        for &t in terms {
            match self.negated(t) {
                Some(factors) => neg.push(factors),
                None => pos.push(t),
            }
        }
        let mut acc: Option<Expr> = None;
        for t in pos {
            let term = self.operand(t);
            acc = Some(match acc {
                None => at_least(term, Prec::Add),
                Some(a) => {
                    let e = at_least(term, Prec::Mul);
                    parse_quote!(#a + #e)
                }
            });
        }
        for factors in neg {
            let term = self.product(&factors, true);
            acc = Some(match acc {
                None => {
                    let e = at_least(term, Prec::Unary);
                    parse_quote!(-#e)
                }
                Some(a) => {
                    let e = at_least(term, Prec::Mul);
                    parse_quote!(#a - #e)
                }
            });
        }
        (acc.expect("a sum has terms"), Prec::Add)
    }

    /// For a term `c·rest` with `c < 0` that is not bound to a name, its factors
    /// (rendered with the sign flipped by the caller).
    fn negated(&self, t: NodeId) -> Option<Vec<NodeId>> {
        if self.names.contains_key(&t) {
            return None;
        }
        match self.g.node(t) {
            Node::Mul(fs) => match self.g.as_const(fs[0]) {
                Some(c) if c < 0.0 => Some(fs.clone()),
                _ => None,
            },
            _ => None,
        }
    }

    /// A product: coefficient, numerator factors, then `/` the denominator.
    /// `flip` renders the product with the opposite sign of its coefficient.
    fn product(&self, factors: &[NodeId], flip: bool) -> (Expr, Prec) {
        let g = self.g;
        let mut coef = 1.0;
        let mut num: Vec<(Expr, Prec)> = Vec::new();
        let mut den: Vec<(Expr, Prec)> = Vec::new();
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
            num.insert(0, literal(mag));
        }
        let mut out = num[0].clone();
        for e in &num[1..] {
            let a = at_least(out, Prec::Mul);
            let e = at_least(e.clone(), Prec::Unary);
            out = (parse_quote!(#a * #e), Prec::Mul);
        }
        if !den.is_empty() {
            let d = if den.len() == 1 {
                at_least(den.pop().expect("one"), Prec::Unary)
            } else {
                let mut it = den.into_iter();
                let mut d = at_least(it.next().expect("two"), Prec::Mul);
                for x in it {
                    let x = at_least(x, Prec::Unary);
                    d = parse_quote!(#d * #x);
                }
                paren(d)
            };
            let a = at_least(out, Prec::Mul);
            out = (parse_quote!(#a / #d), Prec::Mul);
        }
        if negative {
            let e = at_least(out, Prec::Unary);
            out = (parse_quote!(-#e), Prec::Unary);
        }
        out
    }

    fn power(&self, b: NodeId, e: NodeId) -> (Expr, Prec) {
        match self.g.as_const(e) {
            Some(ev) if ev < 0.0 => {
                let d = at_least(self.power_value(b, -ev), Prec::Unary);
                (parse_quote!(1.0 / #d), Prec::Mul)
            }
            Some(ev) => self.power_value(b, ev),
            None => {
                let recv = self.receiver(b);
                let arg = self.operand(e).0;
                (parse_quote!(#recv.powf(#arg)), Prec::Postfix)
            }
        }
    }

    /// `b^e` for a positive constant `e`.
    fn power_value(&self, b: NodeId, e: f64) -> (Expr, Prec) {
        let recv = self.receiver(b);
        if e == 1.0 {
            return self.operand(b);
        }
        if e == 0.5 {
            return (parse_quote!(#recv.sqrt()), Prec::Postfix);
        }
        if e.fract() == 0.0 && e <= 64.0 {
            let n = syn::LitInt::new(&format!("{}", e as i32), Span::call_site());
            return (parse_quote!(#recv.powi(#n)), Prec::Postfix);
        }
        if (e * 2.0).fract() == 0.0 && e < 64.0 {
            // x^(k + 1/2) = x^k · sqrt(x)
            let n = syn::LitInt::new(&format!("{}", e.floor() as i32), Span::call_site());
            let r2 = recv.clone();
            let whole: Expr = if e.floor() == 1.0 {
                r2
            } else {
                parse_quote!(#r2.powi(#n))
            };
            return (parse_quote!(#whole * #recv.sqrt()), Prec::Mul);
        }
        let lit = literal(e).0;
        (parse_quote!(#recv.powf(#lit)), Prec::Postfix)
    }
}
