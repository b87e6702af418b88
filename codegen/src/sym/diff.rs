//! Exact differentiation: partial derivatives with respect to a symbol, and total time
//! derivatives by the chain rule through the coordinates' derivatives.

use super::{Cmp, F1, F2, Graph, Node, NodeId, Sym};

/// What to differentiate with respect to.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Wrt {
    /// Time: a coordinate's `k`-th derivative becomes its `k+1`-th; parameters and
    /// indices are constant.
    Time,
    /// One symbol, all others held fixed.
    Sym(Sym),
}

impl Graph {
    /// The derivative of `n`, memoised over the graph's life.
    pub fn diff(&mut self, n: NodeId, wrt: &Wrt) -> NodeId {
        if let Some(&d) = self.memo.get(&(n, wrt.clone())) {
            return d;
        }
        let d = self.diff_uncached(n, wrt);
        self.memo.insert((n, wrt.clone()), d);
        d
    }

    /// The `k`-th total time derivative.
    pub fn der(&mut self, n: NodeId, k: u32) -> NodeId {
        (0..k).fold(n, |acc, _| self.diff(acc, &Wrt::Time))
    }

    fn diff_uncached(&mut self, n: NodeId, wrt: &Wrt) -> NodeId {
        match self.node(n).clone() {
            Node::Const(_) => self.zero(),
            Node::Sym(s) => match (wrt, &s) {
                (Wrt::Time, Sym::Coord { coord, order }) => {
                    let next = Sym::Coord {
                        coord: *coord,
                        order: order + 1,
                    };
                    let base = self.sym_name(&s);
                    let base = base.trim_end_matches('\'').to_string();
                    let name = format!("{base}{}", "'".repeat(*order as usize + 1));
                    let identity = self.sym_identity(&s).with(&["der"]);
                    self.sym(next, &name, identity)
                }
                // Parameters and indices are constant. States, runtime functions and
                // sums have no closed-form rate here; the lowering refuses to
                // differentiate them before this is reached.
                (Wrt::Time, _) => self.zero(),
                (Wrt::Sym(w), s) => {
                    if w == s {
                        self.one()
                    } else {
                        self.zero()
                    }
                }
            },
            Node::Add(terms) => {
                let ds: Vec<NodeId> = terms.iter().map(|&t| self.diff(t, wrt)).collect();
                self.add(&ds)
            }
            Node::Mul(factors) => {
                let mut sum = Vec::new();
                for k in 0..factors.len() {
                    let dk = self.diff(factors[k], wrt);
                    if self.as_const(dk) == Some(0.0) {
                        continue;
                    }
                    let mut prod: Vec<NodeId> = factors
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != k)
                        .map(|(_, f)| *f)
                        .collect();
                    prod.push(dk);
                    sum.push(self.mul(&prod));
                }
                self.add(&sum)
            }
            Node::Pow(b, e) => {
                let db = self.diff(b, wrt);
                match self.as_const(e) {
                    Some(ev) => {
                        // e · b^(e-1) · b'
                        let em1 = self.constant(ev - 1.0);
                        let p = self.pow(b, em1);
                        let k = self.constant(ev);
                        self.mul(&[k, p, db])
                    }
                    None => {
                        // b^e · (e' ln b + e b' / b)
                        let de = self.diff(e, wrt);
                        let ln = self.f1(F1::Ln, b);
                        let t1 = self.mul(&[de, ln]);
                        let q = self.div(db, b);
                        let t2 = self.mul(&[e, q]);
                        let s = self.add(&[t1, t2]);
                        self.mul(&[n, s])
                    }
                }
            }
            Node::F1(f, x) => {
                let dx = self.diff(x, wrt);
                if self.as_const(dx) == Some(0.0) {
                    return self.zero();
                }
                let outer = match f {
                    F1::Sin => self.f1(F1::Cos, x),
                    F1::Cos => {
                        let s = self.f1(F1::Sin, x);
                        self.neg(s)
                    }
                    F1::Tan => {
                        let c = self.f1(F1::Cos, x);
                        self.powi(c, -2)
                    }
                    F1::Asin | F1::Acos => {
                        let one = self.one();
                        let x2 = self.powi(x, 2);
                        let d = self.sub(one, x2);
                        let h = self.constant(-0.5);
                        let r = self.pow(d, h);
                        if f == F1::Asin { r } else { self.neg(r) }
                    }
                    F1::Atan => {
                        let one = self.one();
                        let x2 = self.powi(x, 2);
                        let d = self.add(&[one, x2]);
                        self.powi(d, -1)
                    }
                    F1::Exp => n,
                    F1::Ln => self.powi(x, -1),
                    F1::Abs => self.f1(F1::Sign, x),
                    F1::Sign => return self.zero(),
                };
                self.mul(&[outer, dx])
            }
            Node::F2(f, x, y) => {
                let dx = self.diff(x, wrt);
                let dy = self.diff(y, wrt);
                match f {
                    // atan2(y = x, x = y): d = (y·x' − x·y') / (x² + y²) in the
                    // argument order atan2(first, second).
                    F2::Atan2 => {
                        let num1 = self.mul(&[y, dx]);
                        let num2 = self.mul(&[x, dy]);
                        let num = self.sub(num1, num2);
                        let x2 = self.powi(x, 2);
                        let y2 = self.powi(y, 2);
                        let den = self.add(&[x2, y2]);
                        self.div(num, den)
                    }
                    F2::Min => self.select(Cmp::Le, x, y, dx, dy),
                    F2::Max => self.select(Cmp::Ge, x, y, dx, dy),
                }
            }
            Node::Select(c, [a, b, t, e]) => {
                let dt = self.diff(t, wrt);
                let de = self.diff(e, wrt);
                self.select(c, a, b, dt, de)
            }
        }
    }
}

impl Graph {
    /// `n` as `n|ₓ₌₀ + Σₖ (∂n/∂xₖ)·xₖ` over the symbols `xs` it reads, when it is
    /// affine in them: the same value, with the parts that do not read them apart,
    /// for a caller that computes those once and the sum at every value of the
    /// symbols. Affine means a polynomial in them (on every path from `n` to one of
    /// them only sums, products, whole positive powers and the branches of a
    /// `select` whose comparison reads none of them, so that `n` is defined at zero
    /// and a derivative tells its degree) whose derivatives read none of them. `None`
    /// if `n` reads none of them or is not affine in them.
    pub fn affine_in(&mut self, n: NodeId, xs: &[Sym]) -> Option<NodeId> {
        let under = self.topo(&[n]);
        let read: Vec<(Sym, NodeId)> = xs
            .iter()
            .filter_map(|x| {
                let node = self.find(&Node::Sym(x.clone()))?;
                under.contains(&node).then(|| (x.clone(), node))
            })
            .collect();
        let nodes: Vec<NodeId> = read.iter().map(|(_, node)| *node).collect();
        if read.is_empty() || !self.polynomial_in(&under, &nodes) {
            return None;
        }
        let mut slopes = Vec::new();
        for (x, node) in &read {
            let d = self.diff(n, &Wrt::Sym(x.clone()));
            if self.topo(&[d]).iter().any(|m| nodes.contains(m)) {
                return None;
            }
            slopes.push((d, *node));
        }
        let zero = self.zero();
        let at_zero: std::collections::HashMap<Sym, NodeId> =
            read.iter().map(|(x, _)| (x.clone(), zero)).collect();
        let mut terms = vec![self.substitute(n, &at_zero)];
        for (d, node) in slopes {
            terms.push(self.mul(&[d, node]));
        }
        Some(self.add(&terms))
    }

    /// Whether the nodes `under` (a root and everything under it, operands first,
    /// as [`Graph::topo`] lists them) are polynomials in the symbols `xs`: each node
    /// that reads one of them is one, a sum or a product, a whole positive power, or
    /// a `select` whose comparison reads none of them.
    fn polynomial_in(&self, under: &[NodeId], xs: &[NodeId]) -> bool {
        let mut reads: std::collections::HashMap<NodeId, bool> = std::collections::HashMap::new();
        for &m in under {
            let kids = self.children(m);
            let r = xs.contains(&m) || kids.iter().any(|k| reads[k]);
            reads.insert(m, r);
            if !r || xs.contains(&m) {
                continue;
            }
            let whole_power = |e: NodeId| {
                self.as_const(e)
                    .is_some_and(|v| v >= 1.0 && v.fract() == 0.0)
            };
            let allowed = match self.node(m) {
                Node::Add(_) | Node::Mul(_) => true,
                Node::Pow(_, e) => !reads[e] && whole_power(*e),
                Node::Select(_, [a, b, _, _]) => !reads[a] && !reads[b],
                Node::Const(_) | Node::Sym(_) | Node::F1(..) | Node::F2(..) => false,
            };
            if !allowed {
                return false;
            }
        }
        true
    }

    /// `n` with every symbol in `with` replaced by its node, rebuilt through the
    /// canonicalising constructors.
    pub fn substitute(
        &mut self,
        n: NodeId,
        with: &std::collections::HashMap<Sym, NodeId>,
    ) -> NodeId {
        let mut memo = std::collections::HashMap::new();
        self.substitute_memo(n, with, &mut memo)
    }

    fn substitute_memo(
        &mut self,
        n: NodeId,
        with: &std::collections::HashMap<Sym, NodeId>,
        memo: &mut std::collections::HashMap<NodeId, NodeId>,
    ) -> NodeId {
        if let Some(&m) = memo.get(&n) {
            return m;
        }
        let node = self.node(n).clone();
        let mut sub = |g: &mut Graph, k: NodeId| g.substitute_memo(k, with, memo);
        let out = match node {
            Node::Const(_) => n,
            Node::Sym(s) => with.get(&s).copied().unwrap_or(n),
            Node::Add(t) => {
                let t: Vec<NodeId> = t.iter().map(|&k| sub(self, k)).collect();
                self.add(&t)
            }
            Node::Mul(t) => {
                let t: Vec<NodeId> = t.iter().map(|&k| sub(self, k)).collect();
                self.mul(&t)
            }
            Node::Pow(b, e) => {
                let (b, e) = (sub(self, b), sub(self, e));
                self.pow(b, e)
            }
            Node::F1(f, x) => {
                let x = sub(self, x);
                self.f1(f, x)
            }
            Node::F2(f, x, y) => {
                let (x, y) = (sub(self, x), sub(self, y));
                self.f2(f, x, y)
            }
            Node::Select(c, [a, b, t, e]) => {
                let (a, b, t, e) = (sub(self, a), sub(self, b), sub(self, t), sub(self, e));
                self.select(c, a, b, t, e)
            }
        };
        memo.insert(n, out);
        out
    }
}
