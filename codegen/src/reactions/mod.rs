//! The reaction solve: every body's Newton–Euler equations, linear in the joints'
//! reaction components, matched to those components, ordered into blocks and solved
//! in closed form.
//!
//! A body with mass m, CG c and inertia I (in its own frame, whose rotation T has
//! the body's axes as rows) balances, in A,
//!
//! - forces: Σ λ·u over its joints' force components, plus its loads, plus m·g,
//!   minus m·a_c;
//! - moments about c: Σ (p − c) × λ·u, plus Σ λ·w over moment components, plus the
//!   loads' moments, minus Tᵀ(I·α + ω × I·ω) with α and ω in the body frame.
//!
//! A joint acts with +λ on its second body and −λ on its first. Each balance is
//! projected on the axes of A, or on those of the frame an `assume` names for the
//! body, without the axes the assumption leaves out.
//!
//! A family's bodies are solved member by member; its joints and loads that act on
//! global bodies enter their balances through reaction sums. Each scope's equations
//! are matched to its unknowns (augmenting paths), ordered block lower-triangular
//! (Tarjan's strongly connected components), and each block is eliminated with
//! pivots chosen here, at random states of the reference parameters, and guarded at
//! run time.

mod blocks;
mod equations;
mod friction;
mod pivots;
mod structure;

use crate::lower::Lowerer;
use crate::plan::{Function, Plan};
use crate::probe::Rng;
use crate::sym::NodeId;
use model_dsl::Diagnostic;
use model_dsl::ir::FrameRef;

/// A planned pivot smaller than this, relative to the block's largest coefficient,
/// sends the generated solve to partial pivoting: the elimination planned at random
/// states can meet a vanishing pivot at a special one (a shaft angle of zero, say)
/// where the system is regular.
pub const PLANNED_PIVOT_MIN: f64 = 1e-4;

/// A pivot smaller than this, relative to the block's largest coefficient, even
/// with partial pivoting, makes the block singular.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// How many random states pivots are chosen at.
const SAMPLES: usize = 6;

/// A coefficient this small relative to its row at every sample is an exact zero
/// that the simplifier did not see (the moment arm of a force through the CG, say).
const ZERO: f64 = 1e-12;

/// One step of a block's elimination: the pivot's row and column (block-local), the
/// rows it is eliminated from, and the pivot row's other live columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The pivot's row.
    pub row: usize,
    /// The pivot's column.
    pub col: usize,
    /// The rows the pivot row is eliminated from.
    pub targets: Vec<usize>,
    /// The pivot row's other live columns.
    pub cols: Vec<usize>,
}

/// How a block's function turns its coefficients into its unknowns.
#[derive(Clone, Debug, PartialEq)]
pub struct Elimination {
    /// The block's size.
    pub n: usize,
    /// The nonzero coefficients (row, column), in the order the coefficients'
    /// function returns them.
    pub entries: Vec<(usize, usize)>,
    /// Each entry's value, where it is a constant.
    pub constants: Vec<Option<f64>>,
    /// The elimination's steps, pivot by pivot.
    pub steps: Vec<Step>,
    /// What the block is, for the error a singular pivot reports.
    pub block: String,
    /// Each column's unknown, as "joint: force along …".
    pub unknowns: Vec<String>,
    /// Each row's equation, as "body: moment balance along …".
    pub equations: Vec<String>,
}

/// One block: the functions that return its coefficients and its right-hand sides,
/// the elimination that solves them, and where its unknowns go in the scope's slice.
/// The coefficients read what the reaction solve's motion holds: the elimination
/// of the matrix is done once per positions and velocities, and each solve there
/// substitutes its right-hand sides.
#[derive(Clone, Debug)]
pub struct Block {
    /// The block's name in the generated code.
    pub name: String,
    /// The function that returns its coefficients.
    pub coefficients: String,
    /// The function that returns its right-hand sides.
    pub rhs: String,
    /// Where each unknown goes in the scope's reaction slice.
    pub positions: Vec<usize>,
    /// How it is solved.
    pub elimination: Elimination,
}

/// One scope's solve: its blocks in order.
#[derive(Clone, Debug)]
pub struct ScopeSolve {
    /// The family whose member it solves, `None` for the global scope.
    pub family: Option<usize>,
    /// Its blocks, in the order they are solved.
    pub blocks: Vec<Block>,
    /// The number of reaction components of the scope.
    pub n: usize,
    /// For a family, the function that returns a member's reaction sums, the first
    /// slot they go to and their count.
    pub sums: Option<(String, usize, usize)>,
    /// The function that evaluates the scope's friction from its reactions, and the
    /// number of friction slots (which follow the reactions in the scope's slice).
    pub friction: Option<(String, usize)>,
}

/// What the reaction solve adds to the plan: its functions and how the blocks chain.
#[derive(Clone, Debug, Default)]
pub struct Reactions {
    /// Every block's coefficients and right-hand sides, each family's reaction sums
    /// and each scope's friction.
    pub functions: Vec<Function>,
    /// Families first, in order, then the global scope.
    pub scopes: Vec<ScopeSolve>,
    /// The number of reaction-sum slots.
    pub n_sums: usize,
}

/// One balance equation.
struct Equation {
    body: usize,
    moment: bool,
    axis: usize,
    frame: FrameRef,
    residual: NodeId,
}

/// Builds the equations, checks their structure and plans every block's elimination
/// at random states of `params`: the pass after the plan.
pub fn build(plan: &Plan, low: &mut Lowerer, params: &[f64]) -> Result<Reactions, Vec<Diagnostic>> {
    let model = low.model;
    if model.joints.is_empty() {
        return Ok(Reactions::default());
    }
    let mut diags = Vec::new();
    let sums = equations::reaction_sums(low, &mut diags);
    let mut equations = Vec::new();
    for b in 0..model.bodies.len() {
        equations::body_equations(low, b, &sums, &mut equations, &mut diags);
    }
    if !diags.is_empty() {
        return Err(diags);
    }
    let mut rng = Rng::new(0x0005_eac7_1015);
    let mut out = Reactions {
        functions: Vec::new(),
        scopes: Vec::new(),
        n_sums: sums.iter().map(|s| s.nodes.len()).sum(),
    };
    let scopes: Vec<Option<usize>> = (0..model.families.len()).map(Some).chain([None]).collect();
    for scope in scopes {
        let eqs: Vec<&Equation> = equations
            .iter()
            .filter(|e| model.bodies[e.body].family == scope)
            .collect();
        let unknowns: Vec<usize> = match scope {
            Some(f) => plan.layout.family_reactions[f].clone(),
            None => plan.layout.global_reactions.clone(),
        };
        if eqs.is_empty() && unknowns.is_empty() {
            continue;
        }
        let equations = blocks::ScopeEquations {
            family: scope,
            eqs: &eqs,
            unknowns: &unknowns,
        };
        match blocks::solve_scope(plan, low, &mut out.functions, &equations, params, &mut rng) {
            Ok(mut s) => {
                if let Some(f) = scope {
                    s.sums = friction::push_sums(low, &mut out.functions, f, &sums);
                }
                match friction::push_friction(low, &mut out.functions, scope) {
                    Ok(f) => s.friction = f,
                    Err(mut d) => diags.append(&mut d),
                }
                out.scopes.push(s);
            }
            Err(mut d) => diags.append(&mut d),
        }
    }
    if !diags.is_empty() {
        return Err(diags);
    }
    Ok(out)
}
