//! One scope's solve: its equations' coefficients, checked, matched and ordered into
//! blocks, and each block's function and planned elimination.

use super::equations::{bodies_of, equation_label, short_equation_label, unknown_label};
use super::pivots::{first_non_finite, plan_pivots, sample};
use super::structure::{matching, structure_error, tarjan};
use super::{Block, Elimination, Equation, ScopeSolve, ZERO};
use crate::lower::Lowerer;
use crate::plan::{Function, Kind, Plan, Ret, Signature};
use crate::probe::Rng;
use crate::sym::{NodeId, Sym, Wrt};
use model_dsl::{Diagnostic, diag::Code};
use std::collections::HashMap;

/// One scope's balance equations and the reaction components they solve for.
pub(super) struct ScopeEquations<'e> {
    /// The family whose members the scope solves, or the global scope.
    pub family: Option<usize>,
    pub eqs: &'e [&'e Equation],
    pub unknowns: &'e [usize],
}

/// Matches, orders and plans one scope; pushes its block functions.
pub(super) fn solve_scope(
    plan: &Plan,
    low: &mut Lowerer,
    functions: &mut Vec<Function>,
    equations: &ScopeEquations,
    params: &[f64],
    rng: &mut Rng,
) -> Result<ScopeSolve, Vec<Diagnostic>> {
    let (scope, eqs, unknowns) = (equations.family, equations.eqs, equations.unknowns);
    let model = low.model;
    let n_eq = eqs.len();
    let n_un = unknowns.len();
    // Coefficients, exact, then sampled.
    let mut coef: Vec<Vec<Option<NodeId>>> = vec![vec![None; n_un]; n_eq];
    for (r, e) in eqs.iter().enumerate() {
        for (c, &k) in unknowns.iter().enumerate() {
            let d = low.g.diff(e.residual, &Wrt::Sym(Sym::Reaction(k as u32)));
            if low.g.as_const(d) != Some(0.0) {
                coef[r][c] = Some(d);
            }
        }
    }
    let samples = sample(&low.g, plan, scope, &coef, params, rng);
    if let Some((r, c)) = first_non_finite(&samples, &coef) {
        let (u, span) = unknown_label(low, unknowns[c]);
        return Err(vec![
            Diagnostic::new(
                Code::Reactions,
                format!(
                    "the coefficient of {u} in {} is not finite at the reference parameters",
                    equation_label(model, eqs[r])
                ),
            )
            .primary(span, "this joint's direction or point")
            .secondary(model.bodies[eqs[r].body].span, "in this body's balance"),
        ]);
    }
    // Drop exact zeros the simplifier kept.
    for r in 0..n_eq {
        let row_scale: Vec<f64> = samples
            .iter()
            .map(|s| s[r].iter().fold(0.0_f64, |m, x| m.max(x.abs())))
            .collect();
        for c in 0..n_un {
            if coef[r][c].is_some()
                && samples
                    .iter()
                    .zip(&row_scale)
                    .all(|(s, &sc)| s[r][c].abs() <= ZERO * sc)
            {
                coef[r][c] = None;
            }
        }
    }
    let pattern: Vec<Vec<bool>> = coef
        .iter()
        .map(|row| row.iter().map(Option::is_some).collect())
        .collect();
    let (eq_of, un_of) = matching(&pattern, n_un);
    let free_eqs: Vec<usize> = (0..n_eq).filter(|&r| un_of[r].is_none()).collect();
    let free_uns: Vec<usize> = (0..n_un).filter(|&c| eq_of[c].is_none()).collect();
    if !free_eqs.is_empty() || !free_uns.is_empty() {
        return Err(vec![structure_error(
            low, scope, eqs, unknowns, &free_eqs, &free_uns,
        )]);
    }
    let blocks = tarjan(&pattern, &un_of, &eq_of);
    let index = scope.map(|f| model.families[f].index.clone());
    let prefix = match &index {
        Some(i) => format!("reactions_{i}"),
        None => "reactions_global".to_string(),
    };
    let mut solve = ScopeSolve {
        family: scope,
        blocks: Vec::new(),
        n: n_un,
        sums: None,
        friction: None,
    };
    let mut solved: Vec<bool> = vec![false; n_un];
    for (bk, rows) in blocks.iter().enumerate() {
        let cols: Vec<usize> = rows.iter().map(|&r| un_of[r].expect("matched")).collect();
        let n = rows.len();
        // Block-local values at every sample, for the pivot choice.
        let values: Vec<Vec<Vec<f64>>> = samples
            .iter()
            .map(|s| {
                rows.iter()
                    .map(|&r| cols.iter().map(|&c| s[r][c]).collect())
                    .collect()
            })
            .collect();
        let local: Vec<Vec<bool>> = rows
            .iter()
            .map(|&r| cols.iter().map(|&c| pattern[r][c]).collect())
            .collect();
        let block_name = format!("{prefix}_{bk}");
        let eq_labels: Vec<String> = rows
            .iter()
            .map(|&r| equation_label(model, eqs[r]))
            .collect();
        let un_labels: Vec<String> = cols
            .iter()
            .map(|&c| unknown_label(low, unknowns[c]).0)
            .collect();
        let constant: Vec<Vec<bool>> = rows
            .iter()
            .map(|&r| {
                cols.iter()
                    .map(|&c| coef[r][c].is_some_and(|n| low.g.as_const(n).is_some()))
                    .collect()
            })
            .collect();
        let steps = match plan_pivots(&local, &constant, values) {
            Some(s) => s,
            None => {
                let mut d = Diagnostic::new(
                    Code::Reactions,
                    format!(
                        "the balance of {} is singular: its equations do not determine {}",
                        bodies_of(model, rows.iter().map(|&r| eqs[r])),
                        un_labels.join(", ")
                    ),
                )
                .note("structurally every reaction has an equation, but at random states the equations are dependent");
                let (_, span) = unknown_label(low, unknowns[cols[0]]);
                d = d.primary(span, "one of the joints concerned");
                for &r in rows {
                    d = d.secondary(model.bodies[eqs[r].body].span, "a body concerned");
                }
                return Err(vec![d]);
            }
        };
        // Right-hand sides: each row with this block's unknowns at zero, negated;
        // earlier blocks' unknowns stay, read from the scope's reaction slice.
        let zero = low.g.zero();
        let with: HashMap<Sym, NodeId> = cols
            .iter()
            .map(|&c| (Sym::Reaction(unknowns[c] as u32), zero))
            .collect();
        let eq_short: Vec<String> = rows
            .iter()
            .map(|&r| short_equation_label(model, eqs[r]))
            .collect();
        let mut coefs = Vec::new();
        let mut entries = Vec::new();
        let mut constants = Vec::new();
        for (lr, &r) in rows.iter().enumerate() {
            for (lc, &c) in cols.iter().enumerate() {
                if let (true, Some(node)) = (local[lr][lc], coef[r][c]) {
                    entries.push((lr, lc));
                    let k = unknowns[c];
                    let j = low.reaction_joint(k);
                    let unknown = low.component_label(j, k - low.reaction_base(j));
                    coefs.push((format!("{unknown} in {}", eq_short[lr]), node));
                    constants.push(low.g.as_const(node));
                }
            }
        }
        let rhs: Vec<(String, NodeId)> = rows
            .iter()
            .zip(&eq_short)
            .map(|(&r, label)| {
                let rest = low.g.substitute(eqs[r].residual, &with);
                (format!("rest of {label}"), low.g.neg(rest))
            })
            .collect();
        for &c in &cols {
            solved[c] = true;
        }
        let first_body = &model.bodies[eqs[rows[0]].body];
        let signature = match scope {
            Some(f) => Signature::Family(f),
            None => Signature::Global,
        };
        let rows_doc = eq_labels
            .iter()
            .map(|l| format!("- {l}"))
            .collect::<Vec<_>>()
            .join("\n");
        let cols_doc = un_labels
            .iter()
            .map(|l| format!("- {l}"))
            .collect::<Vec<_>>()
            .join("\n");
        let coefficients = format!("{block_name}_coefficients");
        functions.push(Function {
            kind: Kind::Coefficients,
            entity: block_name.clone(),
            name: coefficients.clone(),
            family: scope,
            signature: Signature::Coefficients(scope),
            span: first_body.span,
            doc: Some(format!(
                "The coefficients of block `{block_name}`, eliminated once per positions and velocities: rows are\n{rows_doc}\n\ncolumns are\n{cols_doc}"
            )),
            ret: Ret::Array(coefs),
        });
        let rhs_name = format!("{block_name}_rhs");
        functions.push(Function {
            kind: Kind::Reaction,
            entity: block_name.clone(),
            name: rhs_name.clone(),
            family: scope,
            signature,
            span: first_body.span,
            doc: Some(format!(
                "The right-hand sides of block `{block_name}`, one per row:\n{rows_doc}"
            )),
            ret: Ret::Array(rhs),
        });
        solve.blocks.push(Block {
            name: block_name.clone(),
            coefficients,
            rhs: rhs_name,
            positions: cols.clone(),
            elimination: Elimination {
                n,
                entries,
                constants,
                steps,
                block: block_name,
                unknowns: un_labels,
                equations: eq_labels,
            },
        });
    }
    debug_assert!(solved.iter().all(|&s| s));
    Ok(solve)
}
