//! Sums written with their common factors taken out: `a·b·c + a·d` as `a·(b·c + d)`.
//!
//! The graph's canonical form keeps a sum of products flat (its like terms merged),
//! which the kinematics fill with products that share factors: a member's motion
//! wrote `sin θ·cos φ·r·θ'` beside `sin θ·sin φ·r·θ''` and six more such terms.
//! Taking a factor out of `k` terms saves `k − 1` multiplications. The emitter
//! writes each sum so, and counts the operations it writes; the graph and the
//! listing keep the flat form.
//!
//! The choice is greedy and depends on the sum alone, with which of its terms the
//! schedule binds to names (a bound term is one factor, as it was one operand of the
//! flat sum): the factor that the most terms with another factor share, ties broken
//! by the canonical order, then the same within the factored terms and among the
//! others. A model edit that changes one sum, or what its terms are bound to,
//! changes how that sum is written, no other. The parts keep their terms' order (a
//! group of terms stands where its first term stood); the emitter writes the added
//! ones before the subtracted ones, as it wrote the terms.

use crate::sym::{Graph, Node, NodeId};

/// One part of a sum as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Part {
    /// A term: the product of these factors (a constant coefficient first, as in
    /// the graph); one factor is the operand itself, none is the number 1.
    Term(Vec<NodeId>),
    /// A factor times the sum of parts it was taken out of.
    Group(NodeId, Vec<Part>),
}

/// The parts of the sum of `terms`, its common factors taken out. `inline(t)` says
/// whether term `t` is written in place, so that its factors are the sum's to
/// share; a term bound to a name is one factor.
pub fn factored(g: &Graph, terms: &[NodeId], inline: impl Fn(NodeId) -> bool) -> Vec<Part> {
    let terms = factor_lists(g, terms, inline)
        .into_iter()
        .enumerate()
        .collect();
    group(g, terms).into_iter().map(|(_, p)| p).collect()
}

/// Each term's factors: an in-place product's, or the term itself.
fn factor_lists(g: &Graph, terms: &[NodeId], inline: impl Fn(NodeId) -> bool) -> Vec<Vec<NodeId>> {
    terms
        .iter()
        .map(|&t| match g.node(t) {
            Node::Mul(fs) if inline(t) => fs.clone(),
            _ => vec![t],
        })
        .collect()
}

/// The operations of a sum written as `parts`: an addition between each two, and
/// each part's own.
pub fn ops(parts: &[Part]) -> usize {
    parts.len().saturating_sub(1) + parts.iter().map(part_ops).sum::<usize>()
}

fn part_ops(p: &Part) -> usize {
    match p {
        Part::Term(fs) => fs.len().saturating_sub(1),
        Part::Group(_, inner) => 1 + ops(inner),
    }
}

/// The operations of the sum of `terms` written flat, as the graph counts them:
/// its additions and its in-place products' multiplications.
pub fn flat_ops(g: &Graph, terms: &[NodeId], inline: impl Fn(NodeId) -> bool) -> usize {
    let flat: Vec<Part> = factor_lists(g, terms, inline)
        .into_iter()
        .map(Part::Term)
        .collect();
    ops(&flat)
}

/// Terms (each with its position in the sum) as parts, each with the position of
/// its first term, in that order.
fn group(g: &Graph, terms: Vec<(usize, Vec<NodeId>)>) -> Vec<(usize, Part)> {
    let Some(f) = best_factor(g, &terms) else {
        return terms
            .into_iter()
            .map(|(k, fs)| (k, Part::Term(fs)))
            .collect();
    };
    let (with, without): (Vec<_>, Vec<_>) = terms.into_iter().partition(|(_, fs)| fs.contains(&f));
    let first = with[0].0;
    let rest: Vec<(usize, Vec<NodeId>)> = with
        .into_iter()
        .map(|(k, mut fs)| {
            let at = fs.iter().position(|&x| x == f).expect("the term holds it");
            fs.remove(at);
            (k, fs)
        })
        .collect();
    let inner = group(g, rest).into_iter().map(|(_, p)| p).collect();
    let mut out = vec![(first, Part::Group(f, inner))];
    out.extend(group(g, without));
    out.sort_by_key(|(k, _)| *k);
    out
}

/// The factor worth taking out: the one that the most terms with another factor
/// hold, at least two of them; ties go to the first in canonical order. A constant
/// stays a coefficient, and a reciprocal stays a division.
fn best_factor(g: &Graph, terms: &[(usize, Vec<NodeId>)]) -> Option<NodeId> {
    let mut counts: Vec<(NodeId, usize)> = Vec::new();
    for (_, fs) in terms.iter().filter(|(_, fs)| fs.len() >= 2) {
        for (j, &f) in fs.iter().enumerate() {
            // A factor repeated within one term counts once.
            if fs[..j].contains(&f) || !shareable(g, f) {
                continue;
            }
            match counts.iter_mut().find(|(x, _)| *x == f) {
                Some((_, c)) => *c += 1,
                None => counts.push((f, 1)),
            }
        }
    }
    counts
        .into_iter()
        .filter(|&(_, c)| c >= 2)
        .max_by(|(a, ca), (b, cb)| ca.cmp(cb).then_with(|| g.cmp(*b, *a)))
        .map(|(f, _)| f)
}

fn shareable(g: &Graph, f: NodeId) -> bool {
    match g.node(f) {
        Node::Const(_) => false,
        Node::Pow(_, e) => g.as_const(*e).is_none_or(|e| e > 0.0),
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sym::{Identity, Sym};

    fn vars(g: &mut Graph, n: u32) -> Vec<NodeId> {
        (0..n)
            .map(|k| {
                g.sym(
                    Sym::Var(k),
                    &format!("x{k}"),
                    Identity::of(&[&format!("x{k}")]),
                )
            })
            .collect()
    }

    const AT: [f64; 4] = [1.5, -0.7, 2.25, 0.3];

    fn at(g: &Graph, n: NodeId) -> f64 {
        g.eval(&[n], &mut |s| match s {
            Sym::Var(k) => AT[*k as usize],
            _ => f64::NAN,
        })[0]
    }

    /// The value of a sum written as `parts`.
    fn value(g: &Graph, parts: &[Part]) -> f64 {
        parts
            .iter()
            .map(|p| match p {
                Part::Term(fs) => fs.iter().map(|f| at(g, *f)).product::<f64>(),
                Part::Group(f, inner) => at(g, *f) * value(g, inner),
            })
            .sum()
    }

    fn terms(g: &Graph, sum: NodeId) -> Vec<NodeId> {
        match g.node(sum) {
            Node::Add(t) => t.clone(),
            other => panic!("not a sum: {other:?}"),
        }
    }

    #[test]
    fn a_shared_factor_is_taken_out_and_the_sum_keeps_its_value() {
        let mut g = Graph::new();
        let x = vars(&mut g, 4);
        let two = g.constant(2.0);
        // 2·x0·x1 + x0·x2·x3 + x3 + x1·x2·x3
        let t0 = g.mul(&[two, x[0], x[1]]);
        let t1 = g.mul(&[x[0], x[2], x[3]]);
        let t3 = g.mul(&[x[1], x[2], x[3]]);
        let sum = g.add(&[t0, t1, x[3], t3]);
        let terms = terms(&g, sum);
        let parts = factored(&g, &terms, |_| true);
        let want = at(&g, sum);
        assert!(
            (value(&g, &parts) - want).abs() < 1e-12 * want.abs(),
            "{parts:?}"
        );
        assert!(
            parts.iter().any(|p| matches!(p, Part::Group(..))),
            "{parts:?}"
        );
        assert!(ops(&parts) < flat_ops(&g, &terms, |_| true), "{parts:?}");
        // Every term is in exactly one part: as many leaves as terms.
        fn leaves(parts: &[Part]) -> usize {
            parts
                .iter()
                .map(|p| match p {
                    Part::Term(_) => 1,
                    Part::Group(_, inner) => leaves(inner),
                })
                .sum()
        }
        assert_eq!(leaves(&parts), terms.len());
    }

    #[test]
    fn a_bound_term_is_one_factor_and_nothing_shared_stays_flat() {
        let mut g = Graph::new();
        let x = vars(&mut g, 4);
        let t0 = g.mul(&[x[0], x[1]]);
        let t1 = g.mul(&[x[0], x[2]]);
        let t2 = g.mul(&[x[3], x[1]]);
        // Bound to names, x0·x1 and x0·x2 share nothing the sum can see.
        let shared = g.add(&[t0, t1]);
        let shared = terms(&g, shared);
        assert_eq!(
            factored(&g, &shared, |_| false),
            shared
                .iter()
                .map(|t| Part::Term(vec![*t]))
                .collect::<Vec<_>>()
        );
        // x0·x2 + x3·x1 share no factor.
        let apart = g.add(&[t1, t2]);
        let apart = terms(&g, apart);
        let parts = factored(&g, &apart, |_| true);
        assert!(
            parts.iter().all(|p| matches!(p, Part::Term(_))),
            "{parts:?}"
        );
        assert_eq!(ops(&parts), flat_ops(&g, &apart, |_| true));
    }

    #[test]
    fn constants_and_reciprocals_stay_in_their_terms() {
        let mut g = Graph::new();
        let x = vars(&mut g, 3);
        let (three, minus_one) = (g.constant(3.0), g.constant(-1.0));
        let inv = g.pow(x[2], minus_one);
        let t0 = g.mul(&[three, x[0], inv]);
        let t1 = g.mul(&[three, x[1], inv]);
        let sum = g.add(&[t0, t1]);
        // 3·x0/x2 + 3·x1/x2: neither the 3 nor 1/x2 is taken out.
        let parts = factored(&g, &terms(&g, sum), |_| true);
        assert!(
            parts.iter().all(|p| matches!(p, Part::Term(_))),
            "{parts:?}"
        );
    }
}
