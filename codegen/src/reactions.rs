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

use crate::lower::Lowerer;
use crate::plan::{Function, Kind, Plan, Ret, Signature, motion};
use crate::sym::{Identity, NodeId, Sym, Wrt};
use crate::verify::{Rng, eval_with, family_members, random_coords};
use model_dsl::ir::{BodyRef, FrameRef, Model};
use model_dsl::{Diagnostic, Span, diag::Code};
use std::collections::HashMap;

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
    pub row: usize,
    pub col: usize,
    pub targets: Vec<usize>,
    pub cols: Vec<usize>,
}

/// How a block's function turns its coefficients into its unknowns.
#[derive(Clone, Debug, PartialEq)]
pub struct Elimination {
    pub n: usize,
    /// The nonzero coefficients (row, column), in the order the system function
    /// returns them.
    pub entries: Vec<(usize, usize)>,
    /// Each entry's value, where it is a constant.
    pub constants: Vec<Option<f64>>,
    pub steps: Vec<Step>,
    /// What the block is, for the error a singular pivot reports.
    pub block: String,
    /// Each column's unknown, as "joint: force along …".
    pub unknowns: Vec<String>,
    /// Each row's equation, as "body: moment balance along …".
    pub equations: Vec<String>,
}

/// One block: the function that returns its coefficients and right-hand sides, the
/// elimination that solves them, and where its unknowns go in the scope's slice.
#[derive(Clone, Debug)]
pub struct Block {
    pub name: String,
    pub system: String,
    pub positions: Vec<usize>,
    pub elimination: Elimination,
}

/// One scope's solve: its blocks in order.
#[derive(Clone, Debug)]
pub struct ScopeSolve {
    pub family: Option<usize>,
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

/// What the reaction solve adds to the plan besides its functions.
#[derive(Clone, Debug, Default)]
pub struct Reactions {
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
/// at random states of `params`; pushes the block functions into the plan.
pub fn build(plan: &mut Plan, params: &[f64]) -> Result<(), Vec<Diagnostic>> {
    let model = plan.low.model;
    if model.joints.is_empty() {
        return Ok(());
    }
    let mut diags = Vec::new();
    let sums = reaction_sums(&mut plan.low, &mut diags);
    let mut equations = Vec::new();
    for b in 0..model.bodies.len() {
        body_equations(&mut plan.low, b, &sums, &mut equations, &mut diags);
    }
    if !diags.is_empty() {
        return Err(diags);
    }
    let mut rng = Rng::new(0x0005_eac7_1015);
    let mut out = Reactions {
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
        match solve_scope(plan, scope, &eqs, &unknowns, params, &mut rng) {
            Ok(mut s) => {
                if let Some(f) = scope {
                    s.sums = push_sums(plan, f, &sums);
                }
                match push_friction(plan, scope) {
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
    plan.reactions = out;
    Ok(())
}

/// A family's reactions and loads on one global body, in A: force, then moment about
/// the body's CG, summed over members into slots `first..first + 6`.
struct SumGroup {
    family: usize,
    body: usize,
    first: usize,
    nodes: Vec<NodeId>,
}

impl SumGroup {
    /// How slot `k` of the group reads: `sum_i(barrel).force.a1`.
    fn label(&self, model: &Model, k: usize) -> String {
        let part = if k < 3 { "force" } else { "moment" };
        format!(
            "sum_{}({}).{part}.a{}",
            model.families[self.family].index,
            model.bodies[self.body].name,
            k % 3 + 1
        )
    }
}

/// The sign a joint acts on `b` with, if it acts on it.
fn side(joint: &model_dsl::ir::Joint, b: usize) -> Option<f64> {
    if joint.to == BodyRef::Body(b) {
        Some(1.0)
    } else if joint.from == BodyRef::Body(b) {
        Some(-1.0)
    } else {
        None
    }
}

/// The force and moment about `c` that joint `j` exerts on the body it meets with
/// `sign`.
fn joint_wrench(low: &mut Lowerer, j: usize, sign: f64, c: [NodeId; 3]) -> [[NodeId; 3]; 2] {
    let p = low.expr(&low.model.joints[j].at, &[]).vector();
    let (forces, moments) = low.joint_components(j);
    let s = low.g.constant(sign);
    let mut f = [low.g.zero(); 3];
    let mut m = [low.g.zero(); 3];
    for (lam, u) in forces {
        let mag = low.g.mul(&[s, lam]);
        let fk = u.map(|x| low.g.mul(&[mag, x]));
        f = add3(low, f, fk);
    }
    for (lam, w) in moments {
        let mag = low.g.mul(&[s, lam]);
        let mk = w.map(|x| low.g.mul(&[mag, x]));
        m = add3(low, m, mk);
    }
    // Friction acts like the reaction: on the second body, and opposite on the first.
    if let Some(slots) = low.friction_slots(j) {
        let w = source_weight(low, Term::Friction);
        let ff = [0, 1, 2].map(|k| low.g.mul(&[s, w, slots[k]]));
        let fm = [3, 4, 5].map(|k| low.g.mul(&[s, w, slots[k]]));
        f = add3(low, f, ff);
        m = add3(low, m, fm);
    }
    let arm = sub3(low, p, c);
    let lever = low.cross(arm, f);
    [f, add3(low, m, lever)]
}

/// The force and moment about `c` of load `l`.
pub(crate) fn load_wrench(low: &mut Lowerer, l: usize, c: [NodeId; 3]) -> [[NodeId; 3]; 2] {
    let load = &low.model.loads[l];
    let zero = [low.g.zero(); 3];
    let f = match &load.force {
        Some(e) => low.expr(e, &[]).vector(),
        None => zero,
    };
    let m = match &load.moment {
        Some(e) => low.expr(e, &[]).vector(),
        None => zero,
    };
    let p = low.expr(&load.at, &[]).vector();
    let arm = sub3(low, p, c);
    let lever = low.cross(arm, f);
    let w = source_weight(low, Term::Load(l));
    let m = add3(low, m, lever);
    [scale3(low, w, f), scale3(low, w, m)]
}

/// A term of the balances that a source can hold.
#[derive(Clone, Copy)]
pub(crate) enum Term {
    Load(usize),
    Inertia(usize),
    Weight,
    Friction,
}

/// The weight of the source that holds `term` (`w[k]` in the generated code: 1 in
/// the whole solve, and 1 for one source alone in its contribution), or 1 when the
/// model declares no sources.
pub(crate) fn source_weight(low: &mut Lowerer, term: Term) -> NodeId {
    let sources = &low.model.sources;
    let k = sources.iter().position(|g| match term {
        Term::Load(l) => g.loads.contains(&l),
        Term::Inertia(b) => g.inertia.contains(&b),
        Term::Weight => g.weight,
        Term::Friction => g.friction,
    });
    match k {
        Some(k) => {
            let name = format!("w_{}", sources[k].name);
            let identity = Identity::of(&["source", sources[k].doc.as_deref().unwrap_or("")]);
            low.g.sym(Sym::Source(k as u32), &name, identity)
        }
        None => low.g.constant(1.0),
    }
}

pub(crate) fn scale3(low: &mut Lowerer, s: NodeId, v: [NodeId; 3]) -> [NodeId; 3] {
    v.map(|x| low.g.mul(&[s, x]))
}

pub(crate) fn add3(low: &mut Lowerer, a: [NodeId; 3], b: [NodeId; 3]) -> [NodeId; 3] {
    [0, 1, 2].map(|k| low.g.add(&[a[k], b[k]]))
}

pub(crate) fn sub3(low: &mut Lowerer, a: [NodeId; 3], b: [NodeId; 3]) -> [NodeId; 3] {
    [0, 1, 2].map(|k| low.g.sub(a[k], b[k]))
}

pub(crate) fn body_cg(low: &mut Lowerer, b: usize) -> [NodeId; 3] {
    low.expr(&low.model.bodies[b].cg, &[]).vector()
}

/// The reaction-sum groups: for each family, each global body its joints or loads act
/// on.
fn reaction_sums(low: &mut Lowerer, diags: &mut Vec<Diagnostic>) -> Vec<SumGroup> {
    let model = low.model;
    let mut groups: Vec<SumGroup> = Vec::new();
    for f in 0..model.families.len() {
        for b in (0..model.bodies.len()).filter(|&b| model.bodies[b].family.is_none()) {
            let c = body_cg(low, b);
            let mut total = [[low.g.zero(); 3]; 2];
            let mut any = false;
            for (j, joint) in model.joints.iter().enumerate() {
                if joint.family != Some(f) {
                    continue;
                }
                if let Some(sign) = side(joint, b) {
                    let w = joint_wrench(low, j, sign, c);
                    total = [add3(low, total[0], w[0]), add3(low, total[1], w[1])];
                    any = true;
                }
            }
            for (l, load) in model.loads.iter().enumerate() {
                if load.family == Some(f) && load.body == BodyRef::Body(b) {
                    let w = load_wrench(low, l, c);
                    total = [add3(low, total[0], w[0]), add3(low, total[1], w[1])];
                    any = true;
                }
            }
            if any {
                let first = groups.iter().map(|g| g.nodes.len()).sum();
                groups.push(SumGroup {
                    family: f,
                    body: b,
                    first,
                    nodes: total.iter().flatten().copied().collect(),
                });
            }
        }
    }
    for joint in &model.joints {
        let family_body = [joint.from, joint.to].into_iter().any(|r| match r {
            BodyRef::Body(b) => model.bodies[b].family.is_some(),
            BodyRef::Case => false,
        });
        let mismatch = [joint.from, joint.to].into_iter().any(|r| match r {
            BodyRef::Body(b) => {
                let bf = model.bodies[b].family;
                bf.is_some() && bf != joint.family
            }
            BodyRef::Case => false,
        });
        if mismatch || (joint.family.is_some() && !family_body) {
            diags.push(
                Diagnostic::new(
                    Code::Reactions,
                    format!(
                        "joint `{}` must act on a member of its own family",
                        joint.name
                    ),
                )
                .primary(
                    joint.span,
                    "its reactions are solved with the balance of the family member it holds",
                ),
            );
        }
    }
    groups
}

/// The balance equations of body `b`, projected on its axes.
fn body_equations(
    low: &mut Lowerer,
    b: usize,
    sums: &[SumGroup],
    out: &mut Vec<Equation>,
    diags: &mut Vec<Diagnostic>,
) {
    let model = low.model;
    let body = &model.bodies[b];
    let mo = motion(low, body.frame, &body.cg);
    let c = mo.r_cg;
    let [mut force, mut moment] = inertia_and_weight(low, b, &mo);
    for (j, joint) in model.joints.iter().enumerate() {
        if joint.family != body.family {
            continue;
        }
        if let Some(sign) = side(joint, b) {
            let w = joint_wrench(low, j, sign, c);
            force = add3(low, force, w[0]);
            moment = add3(low, moment, w[1]);
        }
    }
    for (l, load) in model.loads.iter().enumerate() {
        if load.family == body.family && load.body == BodyRef::Body(b) {
            let w = load_wrench(low, l, c);
            force = add3(low, force, w[0]);
            moment = add3(low, moment, w[1]);
        }
    }
    for group in sums.iter().filter(|g| g.body == b) {
        for k in 0..6 {
            let slot = group.first + k;
            let summand = group.nodes[k];
            let identity = Identity::of(&["reaction sum"]).with_nodes(&low.g, &[summand]);
            let s = low.g.sym(
                Sym::ReactionSum(slot as u32),
                &group.label(low.model, k),
                identity,
            );
            if k < 3 {
                force[k] = low.g.add(&[force[k], s]);
            } else {
                moment[k - 3] = low.g.add(&[moment[k - 3], s]);
            }
        }
    }
    let assumed: Vec<&model_dsl::ir::Assume> = model
        .assumptions
        .iter()
        .filter(|a| a.body == BodyRef::Body(b))
        .collect();
    let frame = match assumed.first() {
        Some(a) => a.frame,
        None => best_frame(low, b, force, moment),
    };
    if let Some(other) = assumed.iter().find(|a| a.frame != frame) {
        diags.push(
            Diagnostic::new(
                Code::Reactions,
                format!(
                    "the assumptions about `{}` name different frames",
                    body.name
                ),
            )
            .primary(other.span, "this one")
            .secondary(assumed[0].span, "and this one")
            .note("a body's equations are projected on the axes of one frame"),
        );
        return;
    }
    let axes = low.frame(frame);
    for (moment_row, res) in [(false, force), (true, moment)] {
        for (axis, dir) in axes.iter().enumerate() {
            let dropped = assumed.iter().any(|a| {
                if moment_row {
                    a.moment.contains(&axis)
                } else {
                    a.force.contains(&axis)
                }
            });
            if dropped {
                continue;
            }
            let residual = low.dot(res, *dir);
            out.push(Equation {
                body: b,
                moment: moment_row,
                axis,
                frame,
                residual,
            });
        }
    }
}

/// The inertial terms of body `b`, −m·a_c and −Tᵀ(I·α + ω × I·ω) about its CG,
/// with its weight, each weighted by its source.
pub(crate) fn inertia_and_weight(
    low: &mut Lowerer,
    b: usize,
    mo: &crate::plan::Motion,
) -> [[NodeId; 3]; 2] {
    let model = low.model;
    let body = &model.bodies[b];
    let mass = low.expr(&body.mass, &[]).scalar();
    let inertia = low.expr(&body.inertia, &[]).matrix();
    let w_inertia = source_weight(low, Term::Inertia(b));
    let mut force = mo.a_cg.map(|a| {
        let m = low.g.neg(mass);
        low.g.mul(&[w_inertia, m, a])
    });
    if let Some(gv) = &model.gravity {
        let gv = low.expr(gv, &[]).vector();
        let w_weight = source_weight(low, Term::Weight);
        let w = gv.map(|x| low.g.mul(&[w_weight, mass, x]));
        force = add3(low, force, w);
    }
    let i_alpha = mat_vec(low, &inertia, mo.alpha_body);
    let i_omega = mat_vec(low, &inertia, mo.omega_body);
    let gyro = low.cross(mo.omega_body, i_omega);
    let rate_body = add3(low, i_alpha, gyro);
    let rate = low.transpose_times(&mo.rotation, rate_body);
    let moment = rate.map(|x| {
        let r = low.g.neg(x);
        low.g.mul(&[w_inertia, r])
    });
    [force, moment]
}

/// A and the body's own frame, whichever makes more of the body's coefficients
/// constant: a constant pivot cannot vanish at any state.
fn best_frame(low: &mut Lowerer, b: usize, force: [NodeId; 3], moment: [NodeId; 3]) -> FrameRef {
    let model = low.model;
    let body = &model.bodies[b];
    let lams: Vec<Sym> = model
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.family == body.family && side(j, b).is_some())
        .flat_map(|(j, joint)| {
            let base = low.reaction_base(j);
            (0..joint.force.len() + joint.moment.len())
                .map(move |c| Sym::Reaction((base + c) as u32))
        })
        .collect();
    let count = |low: &mut Lowerer, f: FrameRef| {
        let axes = low.frame(f);
        let mut n = 0;
        for res in [force, moment] {
            for dir in axes {
                let row = low.dot(res, dir);
                for l in &lams {
                    let d = low.g.diff(row, &Wrt::Sym(l.clone()));
                    if low.g.as_const(d).is_some_and(|v| v != 0.0) {
                        n += 1;
                    }
                }
            }
        }
        n
    };
    let inertial = count(low, FrameRef::Inertial);
    let own = count(low, body.frame);
    if own > inertial {
        body.frame
    } else {
        FrameRef::Inertial
    }
}

fn mat_vec(low: &mut Lowerer, m: &crate::lower::Mat, v: [NodeId; 3]) -> [NodeId; 3] {
    low.mat_vec(m, v)
}

fn frame_name(model: &Model, f: FrameRef) -> String {
    match f {
        FrameRef::Inertial => "A".into(),
        FrameRef::Frame(k) => model.frames[k].name.clone(),
    }
}

fn equation_label(model: &Model, e: &Equation) -> String {
    format!(
        "`{}`: {} balance along {}.e{}",
        model.bodies[e.body].name,
        if e.moment { "moment" } else { "force" },
        frame_name(model, e.frame),
        e.axis + 1
    )
}

/// An equation as the listing names it: `piston: force along A.e1`.
fn short_equation_label(model: &Model, e: &Equation) -> String {
    format!(
        "{}: {} along {}.e{}",
        model.bodies[e.body].name,
        if e.moment { "moment" } else { "force" },
        frame_name(model, e.frame),
        e.axis + 1
    )
}

fn unknown_label(low: &Lowerer, k: usize) -> (String, Span) {
    let model = low.model;
    let j = low.reaction_joint(k);
    let joint = &model.joints[j];
    let c = k - low.reaction_base(j);
    let (word, dir) = if c < joint.force.len() {
        ("force", &joint.force[c])
    } else {
        ("moment", &joint.moment[c - joint.force.len()])
    };
    let text = model
        .source
        .text
        .get(dir.span.range())
        .unwrap_or("?")
        .to_string();
    (format!("`{}`: {word} along {text}", joint.name), joint.span)
}

/// Matches, orders and plans one scope; pushes its block functions.
fn solve_scope(
    plan: &mut Plan,
    scope: Option<usize>,
    eqs: &[&Equation],
    unknowns: &[usize],
    params: &[f64],
    rng: &mut Rng,
) -> Result<ScopeSolve, Vec<Diagnostic>> {
    let model = plan.low.model;
    let n_eq = eqs.len();
    let n_un = unknowns.len();
    // Coefficients, exact, then sampled.
    let mut coef: Vec<Vec<Option<NodeId>>> = vec![vec![None; n_un]; n_eq];
    for (r, e) in eqs.iter().enumerate() {
        for (c, &k) in unknowns.iter().enumerate() {
            let d = plan
                .low
                .g
                .diff(e.residual, &Wrt::Sym(Sym::Reaction(k as u32)));
            if plan.low.g.as_const(d) != Some(0.0) {
                coef[r][c] = Some(d);
            }
        }
    }
    let samples = sample(plan, scope, &coef, params, rng);
    if let Some((r, c)) = first_non_finite(&samples, &coef) {
        let (u, span) = unknown_label(&plan.low, unknowns[c]);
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
            &plan.low, scope, eqs, unknowns, &free_eqs, &free_uns,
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
            .map(|&c| unknown_label(&plan.low, unknowns[c]).0)
            .collect();
        let constant: Vec<Vec<bool>> = rows
            .iter()
            .map(|&r| {
                cols.iter()
                    .map(|&c| coef[r][c].is_some_and(|n| plan.low.g.as_const(n).is_some()))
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
                let (_, span) = unknown_label(&plan.low, unknowns[cols[0]]);
                d = d.primary(span, "one of the joints concerned");
                for &r in rows {
                    d = d.secondary(model.bodies[eqs[r].body].span, "a body concerned");
                }
                return Err(vec![d]);
            }
        };
        // Right-hand sides: each row with this block's unknowns at zero, negated;
        // earlier blocks' unknowns stay, read from the scope's reaction slice.
        let zero = plan.low.g.zero();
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
                    let j = plan.low.reaction_joint(k);
                    let unknown = plan.low.component_label(j, k - plan.low.reaction_base(j));
                    coefs.push((format!("{unknown} in {}", eq_short[lr]), node));
                    constants.push(plan.low.g.as_const(node));
                }
            }
        }
        let rhs: Vec<(String, NodeId)> = rows
            .iter()
            .zip(&eq_short)
            .map(|(&r, label)| {
                let rest = plan.low.g.substitute(eqs[r].residual, &with);
                (format!("rest of {label}"), plan.low.g.neg(rest))
            })
            .collect();
        for &c in &cols {
            solved[c] = true;
        }
        let first_body = &model.bodies[eqs[rows[0]].body];
        let system = format!("{block_name}_system");
        plan.functions.push(Function {
            kind: Kind::Reaction,
            entity: block_name.clone(),
            name: system.clone(),
            family: scope,
            signature: match scope {
                Some(f) => Signature::Family(f),
                None => Signature::Global,
            },
            span: first_body.span,
            doc: Some(format!(
                "The coefficients and right-hand sides of block `{block_name}`: rows are\n{}\n\ncolumns are\n{}",
                eq_labels.iter().map(|l| format!("- {l}")).collect::<Vec<_>>().join("\n"),
                un_labels.iter().map(|l| format!("- {l}")).collect::<Vec<_>>().join("\n"),
            )),
            ret: Ret::Tuple(vec![
                ("coefficients", Ret::Array(coefs)),
                ("right-hand sides", Ret::Array(rhs)),
            ]),
        });
        solve.blocks.push(Block {
            name: block_name.clone(),
            system,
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

fn bodies_of<'a>(model: &Model, eqs: impl Iterator<Item = &'a Equation>) -> String {
    let mut names: Vec<&str> = Vec::new();
    for e in eqs {
        let n = model.bodies[e.body].name.as_str();
        if !names.contains(&n) {
            names.push(n);
        }
    }
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The coefficients at random states (and a random member of a family).
fn sample(
    plan: &Plan,
    scope: Option<usize>,
    coef: &[Vec<Option<NodeId>>],
    params: &[f64],
    rng: &mut Rng,
) -> Vec<Vec<Vec<f64>>> {
    let roots: Vec<NodeId> = coef.iter().flatten().flatten().copied().collect();
    let members = scope.map(|f| family_members(plan, f, params));
    (0..SAMPLES)
        .map(|_| {
            let coords = random_coords(plan, params, rng);
            let index = members
                .as_ref()
                .map(|m| m[((rng.uniform() * m.len() as f64) as usize).min(m.len() - 1)]);
            let v = eval_with(plan, &roots, params, &coords, index, &|_| f64::NAN);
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

fn first_non_finite(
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

/// A maximum matching of equations (rows) to unknowns (columns), by augmenting
/// paths: `(row of each column, column of each row)`.
fn matching(pattern: &[Vec<bool>], n_un: usize) -> (Vec<Option<usize>>, Vec<Option<usize>>) {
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
fn tarjan(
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

/// Chooses the pivots of a block: at each step the live entry whose smallest
/// magnitude over the samples, relative to its row, is largest; among those within a
/// factor of ten of the best, a constant the elimination has not touched (it cannot
/// vanish at any state), then the one with the least fill (Markowitz). Tracks the
/// samples through the elimination. `None` if the block is singular at the samples.
fn plan_pivots(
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

/// An over- or under-determined scope, reported at the bodies whose equations are
/// left over and the joints whose components are.
fn structure_error(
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

fn count(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// Pushes the function that evaluates a scope's friction slots, if its joints have
/// friction. A family's friction may read only its own member's reactions, the
/// global friction only the global ones.
fn push_friction(
    plan: &mut Plan,
    scope: Option<usize>,
) -> Result<Option<(String, usize)>, Vec<Diagnostic>> {
    let model = plan.low.model;
    let joints: Vec<usize> = plan
        .low
        .friction_joints()
        .into_iter()
        .filter(|&j| model.joints[j].family == scope)
        .collect();
    if joints.is_empty() {
        return Ok(None);
    }
    let mut nodes = Vec::new();
    let mut diags = Vec::new();
    for &j in &joints {
        let joint = &model.joints[j];
        let zero = [plan.low.g.zero(); 3];
        let f = joint
            .friction_force
            .as_ref()
            .map_or(zero, |e| plan.low.expr(e, &[]).vector());
        let m = joint
            .friction_moment
            .as_ref()
            .map_or(zero, |e| plan.low.expr(e, &[]).vector());
        let roots: Vec<NodeId> = f.iter().chain(&m).copied().collect();
        let labelled: Vec<(String, NodeId)> = roots
            .iter()
            .enumerate()
            .map(|(c, n)| {
                let part = if c < 3 { "force" } else { "moment" };
                (
                    format!("friction({}).{part}.a{}", joint.name, c % 3 + 1),
                    *n,
                )
            })
            .collect();
        let foreign = plan
            .low
            .g
            .topo(&roots)
            .into_iter()
            .find_map(|n| match plan.low.g.node(n) {
                crate::sym::Node::Sym(Sym::Reaction(k)) => {
                    let other = plan.low.reaction_joint(*k as usize);
                    (model.joints[other].family != scope).then_some(other)
                }
                crate::sym::Node::Sym(Sym::Friction(_) | Sym::ReactionSum(_)) => Some(j),
                _ => None,
            });
        if let Some(other) = foreign {
            diags.push(
                Diagnostic::new(
                    Code::Reactions,
                    format!(
                        "the friction of `{}` reads the reaction of `{}`, which is solved in another scope",
                        joint.name, model.joints[other].name
                    ),
                )
                .primary(joint.span, "a family joint's friction reads its own member's reactions, a global joint's the global ones"),
            );
        }
        nodes.extend(labelled);
    }
    if !diags.is_empty() {
        return Err(diags);
    }
    let names: Vec<String> = joints
        .iter()
        .map(|&j| format!("`{}`", model.joints[j].name))
        .collect();
    let name = match scope {
        Some(f) => format!("friction_{}", model.families[f].index),
        None => "friction_global".to_string(),
    };
    let n = nodes.len();
    plan.functions.push(Function {
        kind: Kind::Friction,
        entity: name.clone(),
        name: name.clone(),
        family: scope,
        signature: match scope {
            Some(f) => Signature::Family(f),
            None => Signature::Global,
        },
        span: model.joints[joints[0]].span,
        doc: Some(format!(
            "The friction force and moment (in A, on the second body) of {}, from the reactions in the slice",
            names.join(", ")
        )),
        ret: Ret::Array(nodes),
    });
    Ok(Some((name, n)))
}

/// Pushes a family's reaction-sum function, if it has sums.
fn push_sums(plan: &mut Plan, f: usize, sums: &[SumGroup]) -> Option<(String, usize, usize)> {
    let model = plan.low.model;
    let nodes: Vec<(String, NodeId)> = sums
        .iter()
        .filter(|g| g.family == f)
        .flat_map(|g| {
            g.nodes
                .iter()
                .enumerate()
                .map(|(k, n)| (g.label(model, k), *n))
        })
        .collect();
    if nodes.is_empty() {
        return None;
    }
    let bodies: Vec<String> = sums
        .iter()
        .filter(|g| g.family == f)
        .map(|g| format!("`{}`", model.bodies[g.body].name))
        .collect();
    let index = &model.families[f].index;
    let name = format!("reaction_sums_{index}");
    let n = nodes.len();
    let first = sums.iter().find(|g| g.family == f).map_or(0, |g| g.first);
    plan.functions.push(Function {
        kind: Kind::Reaction,
        entity: format!("reaction sums over {index}"),
        name: name.clone(),
        family: Some(f),
        signature: Signature::Family(f),
        span: model.families[f].span,
        doc: Some(format!(
            "A member's joint reactions and loads on {}: force, then moment about the CG, in A, each summed over the members",
            bodies.join(", ")
        )),
        ret: Ret::Array(nodes),
    });
    Some((name, first, n))
}
