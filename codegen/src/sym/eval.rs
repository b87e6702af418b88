//! A reference interpreter for the DAG. The generator checks closures with it, and
//! tests compare emitted code against it.

use super::{F1, F2, Graph, Node, NodeId, Sym};

pub(super) fn apply_f1(f: F1, x: f64) -> f64 {
    match f {
        F1::Sin => x.sin(),
        F1::Cos => x.cos(),
        F1::Tan => x.tan(),
        F1::Asin => x.asin(),
        F1::Acos => x.acos(),
        F1::Atan => x.atan(),
        F1::Exp => x.exp(),
        F1::Ln => x.ln(),
        F1::Abs => x.abs(),
        F1::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
    }
}

pub(super) fn apply_f2(f: F2, a: f64, b: f64) -> f64 {
    match f {
        F2::Atan2 => a.atan2(b),
        F2::Min => a.min(b),
        F2::Max => a.max(b),
    }
}

impl Graph {
    /// Evaluates `roots` with symbol values from `env`.
    pub fn eval(&self, roots: &[NodeId], env: &mut dyn FnMut(&Sym) -> f64) -> Vec<f64> {
        let order = self.topo(roots);
        let mut val = vec![0.0f64; self.len()];
        for n in order {
            let v = match self.node(n) {
                Node::Const(b) => f64::from_bits(*b),
                Node::Sym(s) => env(s),
                Node::Add(t) => t.iter().map(|k| val[k.index()]).sum(),
                Node::Mul(f) => f.iter().map(|k| val[k.index()]).product(),
                Node::Pow(b, e) => pow(val[b.index()], val[e.index()]),
                Node::F1(f, x) => apply_f1(*f, val[x.index()]),
                Node::F2(f, x, y) => apply_f2(*f, val[x.index()], val[y.index()]),
                Node::Select(c, [a, b, t, e]) => {
                    if c.holds(val[a.index()], val[b.index()]) {
                        val[t.index()]
                    } else {
                        val[e.index()]
                    }
                }
            };
            val[n.index()] = v;
        }
        roots.iter().map(|r| val[r.index()]).collect()
    }
}

/// `b^e` as the emitted code computes it: whole powers by `powi`, halves by `sqrt`.
pub fn pow(b: f64, e: f64) -> f64 {
    if e.fract() == 0.0 && e.abs() < 64.0 {
        b.powi(e as i32)
    } else if e == 0.5 {
        b.sqrt()
    } else if e == -0.5 {
        1.0 / b.sqrt()
    } else {
        b.powf(e)
    }
}
