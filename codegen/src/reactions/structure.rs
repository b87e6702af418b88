//! The structure of a scope's equations: a matching of equations to unknowns
//! (augmenting paths), the blocks they fall into (Tarjan's strongly connected
//! components, in solving order), and the error that names the joints and bodies of
//! a structure that has no matching.

use super::Equation;
use super::equations::{equation_label, unknown_label};
use crate::lower::Lowerer;
use model_dsl::{Diagnostic, diag::Code};

/// A maximum matching of equations (rows) to unknowns (columns), by augmenting
/// paths: `(row of each column, column of each row)`.
pub(super) fn matching(
    pattern: &[Vec<bool>],
    n_un: usize,
) -> (Vec<Option<usize>>, Vec<Option<usize>>) {
    let mut eq_of: Vec<Option<usize>> = vec![None; n_un];
    fn augment(
        r: usize,
        pattern: &[Vec<bool>],
        seen: &mut [bool],
        eq_of: &mut [Option<usize>],
    ) -> bool {
        for c in 0..pattern[r].len() {
            if !pattern[r][c] || seen[c] {
                continue;
            }
            seen[c] = true;
            if eq_of[c].is_none_or(|r2| augment(r2, pattern, seen, eq_of)) {
                eq_of[c] = Some(r);
                return true;
            }
        }
        false
    }
    for r in 0..pattern.len() {
        let mut seen = vec![false; n_un];
        augment(r, pattern, &mut seen, &mut eq_of);
    }
    let mut un_of = vec![None; pattern.len()];
    for (c, r) in eq_of.iter().enumerate() {
        if let Some(r) = r {
            un_of[*r] = Some(c);
        }
    }
    (eq_of, un_of)
}

/// The strongly connected components of "row r needs the unknown row s is matched
/// to", in solving order: every block after the blocks it needs.
pub(super) fn tarjan(
    pattern: &[Vec<bool>],
    un_of: &[Option<usize>],
    eq_of: &[Option<usize>],
) -> Vec<Vec<usize>> {
    struct State<'a> {
        pattern: &'a [Vec<bool>],
        un_of: &'a [Option<usize>],
        eq_of: &'a [Option<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(s: &mut State, r: usize) {
        s.index[r] = Some(s.next);
        s.low[r] = s.next;
        s.next += 1;
        s.stack.push(r);
        s.on_stack[r] = true;
        for c in 0..s.pattern[r].len() {
            if !s.pattern[r][c] || s.un_of[r] == Some(c) {
                continue;
            }
            let t = s.eq_of[c].expect("a complete matching");
            match s.index[t] {
                None => {
                    visit(s, t);
                    s.low[r] = s.low[r].min(s.low[t]);
                }
                Some(it) if s.on_stack[t] => s.low[r] = s.low[r].min(it),
                Some(_) => {}
            }
        }
        if Some(s.low[r]) == s.index[r] {
            let mut comp = Vec::new();
            loop {
                let t = s.stack.pop().expect("r is on the stack");
                s.on_stack[t] = false;
                comp.push(t);
                if t == r {
                    break;
                }
            }
            comp.sort_unstable();
            s.out.push(comp);
        }
    }
    let n = pattern.len();
    let mut s = State {
        pattern,
        un_of,
        eq_of,
        index: vec![None; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for r in 0..n {
        if s.index[r].is_none() {
            visit(&mut s, r);
        }
    }
    s.out
}

/// An over- or under-determined scope, reported at the bodies whose equations are
/// left over and the joints whose components are.
pub(super) fn structure_error(
    low: &Lowerer,
    scope: Option<usize>,
    eqs: &[&Equation],
    unknowns: &[usize],
    free_eqs: &[usize],
    free_uns: &[usize],
) -> Diagnostic {
    let model = low.model;
    let what = match scope {
        Some(f) => format!("of each member over `{}`", model.families[f].index),
        None => "at global scope".to_string(),
    };
    let kind = match (free_eqs.is_empty(), free_uns.is_empty()) {
        (false, true) => "under-constrained (a balance no joint holds)",
        (true, false) => "over-constrained (statically indeterminate)",
        _ => "structurally singular",
    };
    let mut d = Diagnostic::new(
        Code::Reactions,
        format!(
            "the reactions {what} are {kind}: {} for {}, {} and {} left over",
            count(eqs.len(), "equation"),
            count(unknowns.len(), "reaction component"),
            count(free_eqs.len(), "equation"),
            count(free_uns.len(), "component"),
        ),
    );
    let mut primary = true;
    for &r in free_eqs {
        let e = eqs[r];
        let msg = format!(
            "{} has no reaction component left to determine",
            equation_label(model, e)
        );
        d = if primary {
            d.primary(model.bodies[e.body].span, msg)
        } else {
            d.secondary(model.bodies[e.body].span, msg)
        };
        primary = false;
    }
    for &c in free_uns {
        let (u, span) = unknown_label(low, unknowns[c]);
        let msg = format!("{u} is not determined by any equation left");
        d = if primary {
            d.primary(span, msg)
        } else {
            d.secondary(span, msg)
        };
        primary = false;
    }
    if !free_eqs.is_empty() {
        d = d.note("remove a component from a joint, or leave the equation out with `assume BODY ignores …`");
    }
    if !free_uns.is_empty() {
        d = d.note("give the bodies concerned another joint, or remove the component");
    }
    d
}

pub(super) fn count(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

#[cfg(test)]
mod tests {
    use super::{matching, tarjan};

    fn pattern(rows: &[&str]) -> Vec<Vec<bool>> {
        rows.iter()
            .map(|r| r.chars().map(|c| c == 'x').collect())
            .collect()
    }

    /// Every matched pair is an entry of the pattern, and the two maps agree.
    fn consistent(p: &[Vec<bool>], eq_of: &[Option<usize>], un_of: &[Option<usize>]) {
        for (c, r) in eq_of.iter().enumerate() {
            if let Some(r) = r {
                assert!(p[*r][c], "row {r} matched to column {c} it does not hold");
                assert_eq!(un_of[*r], Some(c));
            }
        }
    }

    #[test]
    fn matching_finds_a_perfect_matching_that_greed_would_miss() {
        // Row 0 holds columns 0 and 1, row 1 only column 0: matching row 0 to
        // column 0 first must be undone by an augmenting path.
        let p = pattern(&["xx", "x."]);
        let (eq_of, un_of) = matching(&p, 2);
        consistent(&p, &eq_of, &un_of);
        assert_eq!(eq_of, [Some(1), Some(0)]);
    }

    #[test]
    fn matching_leaves_over_and_under_determined_parts_free() {
        // Two equations in one unknown: one equation is left over.
        let p = pattern(&["x", "x"]);
        let (eq_of, un_of) = matching(&p, 1);
        consistent(&p, &eq_of, &un_of);
        assert_eq!(un_of.iter().filter(|u| u.is_none()).count(), 1);
        // One equation in two unknowns: one unknown is left over.
        let p = pattern(&["xx"]);
        let (eq_of, _) = matching(&p, 2);
        assert_eq!(eq_of.iter().filter(|e| e.is_none()).count(), 1);
    }

    /// The blocks in order, each as its rows.
    fn blocks(rows: &[&str]) -> Vec<Vec<usize>> {
        let p = pattern(rows);
        let n = p[0].len();
        let (eq_of, un_of) = matching(&p, n);
        assert!(eq_of.iter().all(Option::is_some), "a perfect matching");
        tarjan(&p, &un_of, &eq_of)
    }

    #[test]
    fn a_triangular_system_is_one_block_per_row_in_solving_order() {
        // Row 2 needs only its own unknown, row 1 also row 2's, row 0 all three:
        // solve 2, then 1, then 0.
        let b = blocks(&["xxx", ".xx", "..x"]);
        assert_eq!(b, [vec![2], vec![1], vec![0]]);
    }

    #[test]
    fn coupled_rows_form_one_block_after_what_they_need() {
        // Rows 0 and 1 need each other's unknowns and row 2's; row 2 stands alone.
        let b = blocks(&["xxx", "xxx", "..x"]);
        assert_eq!(b, [vec![2], vec![0, 1]]);
    }

    #[test]
    fn every_block_comes_after_the_blocks_it_needs() {
        // A pseudo-random lower-triangular pattern with a full diagonal, rows and
        // columns permuted: each block may need only blocks before it.
        let n = 12;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let perm: Vec<usize> = {
            let mut v: Vec<usize> = (0..n).collect();
            for k in (1..n).rev() {
                v.swap(k, (next() % (k as u64 + 1)) as usize);
            }
            v
        };
        let mut p = vec![vec![false; n]; n];
        for (r, &row) in perm.iter().enumerate() {
            for (c, entry) in p[row].iter_mut().enumerate().take(r + 1) {
                if c == r || next() % 3 == 0 {
                    *entry = true;
                }
            }
        }
        let (eq_of, un_of) = matching(&p, n);
        let order = tarjan(&p, &un_of, &eq_of);
        let mut block_of = vec![0; n];
        for (k, rows) in order.iter().enumerate() {
            for &r in rows {
                block_of[r] = k;
            }
        }
        for r in 0..n {
            for c in 0..n {
                if p[r][c] {
                    let needed = eq_of[c].expect("matched");
                    assert!(
                        block_of[needed] <= block_of[r],
                        "row {r} needs a later block"
                    );
                }
            }
        }
        assert_eq!(order.iter().map(Vec::len).sum::<usize>(), n);
    }
}
