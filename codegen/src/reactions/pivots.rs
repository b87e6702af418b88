//! Each block's elimination, planned at random states: the coefficients sampled, and
//! the pivots chosen for size, constants first and least fill.

use super::{SAMPLES, Step};
use crate::plan::Plan;
use crate::probe::{Rng, eval_with, family_members, random_coords};
use crate::sym::{Graph, NodeId};

/// The coefficients at random states (and a random member of a family).
pub(super) fn sample(
    g: &Graph,
    plan: &Plan,
    scope: Option<usize>,
    coef: &[Vec<Option<NodeId>>],
    params: &[f64],
    rng: &mut Rng,
) -> Vec<Vec<Vec<f64>>> {
    let roots: Vec<NodeId> = coef.iter().flatten().flatten().copied().collect();
    let members = scope.map(|f| family_members(g, plan, f, params));
    (0..SAMPLES)
        .map(|_| {
            let coords = random_coords(g, plan, params, rng);
            let index = members
                .as_ref()
                .map(|m| m[((rng.uniform() * m.len() as f64) as usize).min(m.len() - 1)]);
            let v = eval_with(g, &roots, params, &coords, index, &|_| f64::NAN);
            let mut it = v.into_iter();
            coef.iter()
                .map(|row| {
                    row.iter()
                        .map(|c| match c {
                            Some(_) => it.next().expect("one value per root"),
                            None => 0.0,
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

pub(super) fn first_non_finite(
    samples: &[Vec<Vec<f64>>],
    coef: &[Vec<Option<NodeId>>],
) -> Option<(usize, usize)> {
    for s in samples {
        for (r, row) in s.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                if coef[r][c].is_some() && !v.is_finite() {
                    return Some((r, c));
                }
            }
        }
    }
    None
}

/// Chooses the pivots of a block: at each step the live entry whose smallest
/// magnitude over the samples, relative to its row, is largest; among those within a
/// factor of ten of the best, a constant the elimination has not touched (it cannot
/// vanish at any state), then the one with the least fill (Markowitz). Tracks the
/// samples through the elimination. `None` if the block is singular at the samples.
pub(super) fn plan_pivots(
    pattern: &[Vec<bool>],
    constant: &[Vec<bool>],
    mut values: Vec<Vec<Vec<f64>>>,
) -> Option<Vec<Step>> {
    let n = pattern.len();
    let mut live = pattern.to_vec();
    let mut untouched = constant.to_vec();
    let mut row_done = vec![false; n];
    let mut col_done = vec![false; n];
    let mut steps = Vec::new();
    for _ in 0..n {
        let mut cands: Vec<(usize, usize, f64, usize, usize)> = Vec::new();
        for r in (0..n).filter(|&r| !row_done[r]) {
            for c in (0..n).filter(|&c| !col_done[c] && live[r][c]) {
                let score = values
                    .iter()
                    .map(|v| {
                        let scale = v[r].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                        if scale > 0.0 {
                            v[r][c].abs() / scale
                        } else {
                            0.0
                        }
                    })
                    .fold(f64::INFINITY, f64::min);
                let row_count = (0..n).filter(|&k| !col_done[k] && live[r][k]).count();
                let col_count = (0..n).filter(|&k| !row_done[k] && live[k][c]).count();
                let varies = usize::from(!untouched[r][c]);
                cands.push((r, c, score, varies, (row_count - 1) * (col_count - 1)));
            }
        }
        let best = cands.iter().map(|c| c.2).fold(0.0_f64, f64::max);
        if best <= 1e-9 {
            return None;
        }
        let &(r, c, _, _, _) = cands
            .iter()
            .filter(|x| x.2 >= 0.1 * best)
            .min_by_key(|x| (x.3, x.4, x.0, x.1))
            .expect("the best candidate qualifies");
        let targets: Vec<usize> = (0..n)
            .filter(|&t| !row_done[t] && t != r && live[t][c])
            .collect();
        let cols: Vec<usize> = (0..n)
            .filter(|&k| !col_done[k] && k != c && live[r][k])
            .collect();
        for v in &mut values {
            for &t in &targets {
                let l = v[t][c] / v[r][c];
                for &k in &cols {
                    v[t][k] -= l * v[r][k];
                }
                v[t][c] = 0.0;
            }
        }
        for &t in &targets {
            for &k in &cols {
                live[t][k] = true;
                untouched[t][k] = false;
            }
            live[t][c] = false;
        }
        row_done[r] = true;
        col_done[c] = true;
        steps.push(Step {
            row: r,
            col: c,
            targets,
            cols,
        });
    }
    Some(steps)
}
