//! The balance equations: every body's Newton–Euler equations, with the reactions and
//! loads a family's members put on global bodies summed into slots, each projected on
//! the axes of the frame that keeps most coefficients constant.

use super::Equation;
use crate::lower::Lowerer;
use crate::mechanics::{add3, body_cg, inertia_and_weight, joint_wrench, load_wrench, side};
use crate::sym::{Identity, NodeId, Sym, Wrt};
use model_dsl::ir::{BodyRef, FrameRef, Model};
use model_dsl::{Diagnostic, Span, diag::Code};

/// A family's reactions and loads on one global body, in A: force, then moment about
/// the body's CG, summed over members into slots `first..first + 6`.
pub(super) struct SumGroup {
    pub(super) family: usize,
    pub(super) body: usize,
    pub(super) first: usize,
    pub(super) nodes: Vec<NodeId>,
}

impl SumGroup {
    /// How slot `k` of the group reads: `sum_i(barrel).force.a1`.
    pub(super) fn label(&self, model: &Model, k: usize) -> String {
        let part = if k < 3 { "force" } else { "moment" };
        format!(
            "sum_{}({}).{part}.a{}",
            model.families[self.family].index,
            model.bodies[self.body].name,
            k % 3 + 1
        )
    }
}

/// The reaction-sum groups: for each family, each global body its joints or loads act
/// on.
pub(super) fn reaction_sums(low: &mut Lowerer, diags: &mut Vec<Diagnostic>) -> Vec<SumGroup> {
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
pub(super) fn body_equations(
    low: &mut Lowerer,
    b: usize,
    sums: &[SumGroup],
    out: &mut Vec<Equation>,
    diags: &mut Vec<Diagnostic>,
) {
    let model = low.model;
    let body = &model.bodies[b];
    let mo = low.motion(body.frame, &body.cg);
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

/// A and the body's own frame, whichever makes more of the body's coefficients
/// constant: a constant pivot cannot vanish at any state.
pub(super) fn best_frame(
    low: &mut Lowerer,
    b: usize,
    force: [NodeId; 3],
    moment: [NodeId; 3],
) -> FrameRef {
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

pub(super) fn frame_name(model: &Model, f: FrameRef) -> String {
    match f {
        FrameRef::Inertial => "A".into(),
        FrameRef::Frame(k) => model.frames[k].name.clone(),
    }
}

pub(super) fn equation_label(model: &Model, e: &Equation) -> String {
    format!(
        "`{}`: {} balance along {}.e{}",
        model.bodies[e.body].name,
        if e.moment { "moment" } else { "force" },
        frame_name(model, e.frame),
        e.axis + 1
    )
}

/// An equation as the listing names it: `piston: force along A.e1`.
pub(super) fn short_equation_label(model: &Model, e: &Equation) -> String {
    format!(
        "{}: {} along {}.e{}",
        model.bodies[e.body].name,
        if e.moment { "moment" } else { "force" },
        frame_name(model, e.frame),
        e.axis + 1
    )
}

pub(super) fn unknown_label(low: &Lowerer, k: usize) -> (String, Span) {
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

pub(super) fn bodies_of<'a>(model: &Model, eqs: impl Iterator<Item = &'a Equation>) -> String {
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
