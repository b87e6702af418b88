//! The functions a scope's solve needs besides its blocks: a family's reaction sums
//! (what its members put on global bodies) and a scope's friction (from the
//! reactions of the last iterate).

use super::equations::SumGroup;
use crate::lower::Lowerer;
use crate::plan::{Function, Kind, Ret, Signature};
use crate::sym::{NodeId, Sym};
use model_dsl::{Diagnostic, diag::Code};

/// Pushes the function that evaluates a scope's friction slots, if its joints have
/// friction. A family's friction may read only its own member's reactions, the
/// global friction only the global ones.
pub(super) fn push_friction(
    low: &mut Lowerer,
    functions: &mut Vec<Function>,
    scope: Option<usize>,
) -> Result<Option<(String, usize)>, Vec<Diagnostic>> {
    let model = low.model;
    let joints: Vec<usize> = low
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
        let zero = [low.g.zero(); 3];
        let f = joint
            .friction_force
            .as_ref()
            .map_or(zero, |e| low.expr(e, &[]).vector());
        let m = joint
            .friction_moment
            .as_ref()
            .map_or(zero, |e| low.expr(e, &[]).vector());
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
        let foreign = low
            .g
            .topo(&roots)
            .into_iter()
            .find_map(|n| match low.g.node(n) {
                crate::sym::Node::Sym(Sym::Reaction(k)) => {
                    let other = low.reaction_joint(*k as usize);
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
    functions.push(Function {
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
pub(super) fn push_sums(
    low: &Lowerer,
    functions: &mut Vec<Function>,
    f: usize,
    sums: &[SumGroup],
) -> Option<(String, usize, usize)> {
    let model = low.model;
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
    functions.push(Function {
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
