//! Free coordinates: each coordinate's generalized force, by virtual power (Kane's
//! method), from the same bodies, loads and joints as the reaction solve.
//!
//! With `∂v/∂q̇ₖ` and `∂ω/∂q̇ₖ` a body's partial velocities, every body's balance
//! projected on them and summed is zero. An ideal joint's components do no virtual
//! power (their relative motion is orthogonal to them), so what is left is
//!
//! ```text
//! Σ_drives λ_d g_dk = Gₖ = −Σ_bodies (F·∂v_c/∂q̇ₖ + M_c·∂ω/∂q̇ₖ)  − Σ_non-ideal λ_c g_ck
//! ```
//!
//! with (F, M_c) the inertial terms, the weights, the loads and the friction of
//! every body, about its CG, and `g` a component's partial velocity along itself:
//! the drive factors of the `drives` joints, and those of components whose
//! constrained direction moves (the rods' prescribed spin). A component is ideal
//! when `g` vanishes at random states; the generator decides it, and the listing
//! names the non-ideal ones.
//!
//! G is linear in the accelerations q̈; its exact derivative is the generalized
//! inertia M(q), so a free coordinate's acceleration solves M q̈ = Q − G(q̈ = 0).
//! Friction and the non-ideal components enter G as the values in the reaction
//! slices, which depend on q̈ too: the runtime iterates them with the reaction solve.
//! G is affine in those slots `s` as well, so each scope's G is emitted as its parts
//! `G = G0 + M q̈ + Σ C s` (`generalized_*`, `generalized_inertia_*`,
//! `generalized_slots_*`), computed once per positions and velocities: an iterate
//! costs the products alone.

use crate::lower::Lowerer;
use crate::mechanics::{Term, add3, inertia_and_weight, load_wrench, source_weight, sub3};
use crate::plan::{Derivative, Function, Kind, Plan, Ret, Signature};
use crate::probe::{Rng, eval_with, family_members, random_coords};
use crate::sym::{Graph, Node, NodeId, Sym, Wrt};
use model_dsl::ir::BodyRef;
use model_dsl::{Diagnostic, diag::Code};
use std::collections::HashMap;

/// A partial velocity this small against the bodies' own partial velocities, at
/// every sample state, is an ideal component's exact zero.
const IDEAL: f64 = 1e-9;

/// How many random states a component is classified at.
const SAMPLES: usize = 6;

/// One scope's functions: a member's (or the global bodies') terms of G, and of M.
#[derive(Clone, Debug, PartialEq)]
pub struct Scope {
    /// The family whose members it covers, `None` for the global bodies.
    pub family: Option<usize>,
    /// The function of its terms of G, the generalized forces.
    pub force: String,
    /// The function of its terms of M, the generalized inertia.
    pub inertia: String,
    /// The function of its terms of C, each slot's coefficients, with the positions
    /// of those slots in the scope's reaction slice; `None` where its terms read no
    /// slot.
    pub slots: Option<(String, Vec<usize>)>,
}

/// A `drives` joint: its one component and the coordinate it drives.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// The joint, an index into the model's joints.
    pub joint: usize,
    /// The coordinate it drives, an index into the model's coordinates.
    pub coord: usize,
    /// Index into the model's reaction components.
    pub component: usize,
}

/// What the free coordinates' pass adds: its functions, its scopes and drives.
#[derive(Clone, Debug, Default)]
pub struct Dynamics {
    /// Each scope's generalized forces and inertia, and the drive factors.
    pub functions: Vec<Function>,
    /// One scope per family, then the global one.
    pub scopes: Vec<Scope>,
    /// Every `drives` joint, in declaration order.
    pub drives: Vec<Drive>,
    /// The function returning every drive's factors, `N_DRIVES × N_COORDS`.
    pub factors: Option<String>,
    /// Reaction components whose constrained direction moves.
    pub non_ideal: Vec<usize>,
}

/// A body's partial velocities: of the CG and the angular velocity, per coordinate.
struct Partials {
    cg: [NodeId; 3],
    v: Vec<[NodeId; 3]>,
    w: Vec<[NodeId; 3]>,
}

fn partials(low: &mut Lowerer, b: BodyRef) -> Option<Partials> {
    let BodyRef::Body(b) = b else {
        return None;
    };
    let body = &low.model.bodies[b];
    let mo = low.motion(body.frame, &body.cg);
    let n = low.model.coords.len();
    let (mut v, mut w) = (Vec::new(), Vec::new());
    for k in 0..n {
        let wrt = Wrt::Sym(Sym::Coord {
            coord: k as u32,
            order: 1,
        });
        v.push(mo.v_cg.map(|x| low.g.diff(x, &wrt)));
        w.push(mo.omega.map(|x| low.g.diff(x, &wrt)));
    }
    Some(Partials { cg: mo.r_cg, v, w })
}

/// The partial velocity, per coordinate, of the material point of `b` at `p`.
fn point_partials(
    low: &mut Lowerer,
    b: &Option<Partials>,
    p: [NodeId; 3],
    n: usize,
) -> Vec<[NodeId; 3]> {
    match b {
        None => vec![[low.g.zero(); 3]; n],
        Some(b) => (0..n)
            .map(|k| {
                let arm = sub3(low, p, b.cg);
                let turn = low.cross(b.w[k], arm);
                add3(low, b.v[k], turn)
            })
            .collect(),
    }
}

/// The virtual power, per coordinate, of a force at the CG and a moment.
fn power(low: &mut Lowerer, b: &Partials, f: [NodeId; 3], m: [NodeId; 3]) -> Vec<NodeId> {
    (0..b.v.len())
        .map(|k| {
            let pf = low.dot(f, b.v[k]);
            let pm = low.dot(m, b.w[k]);
            low.g.add(&[pf, pm])
        })
        .collect()
}

/// One component's partial velocity along itself, per coordinate: the relative
/// motion of its second body against its first.
fn component_partials(low: &mut Lowerer, j: usize) -> Vec<(usize, Vec<NodeId>)> {
    let model = low.model;
    let joint = &model.joints[j];
    let n = model.coords.len();
    let p = low.expr(&joint.at, &[]).vector();
    let (to, from) = (partials(low, joint.to), partials(low, joint.from));
    let (vt, vf) = (
        point_partials(low, &to, p, n),
        point_partials(low, &from, p, n),
    );
    let zero = [low.g.zero(); 3];
    let wt: Vec<[NodeId; 3]> = to.as_ref().map_or(vec![zero; n], |b| b.w.clone());
    let wf: Vec<[NodeId; 3]> = from.as_ref().map_or(vec![zero; n], |b| b.w.clone());
    let dv: Vec<[NodeId; 3]> = (0..n).map(|k| sub3(low, vt[k], vf[k])).collect();
    let dw: Vec<[NodeId; 3]> = (0..n).map(|k| sub3(low, wt[k], wf[k])).collect();
    let (forces, moments) = low.joint_components(j);
    let base = low.reaction_base(j);
    let mut out = Vec::new();
    for (c, (_, u)) in forces.iter().enumerate() {
        out.push((base + c, (0..n).map(|k| low.dot(*u, dv[k])).collect()));
    }
    for (c, (_, w)) in moments.iter().enumerate() {
        let g = (0..n).map(|k| low.dot(*w, dw[k])).collect();
        out.push((base + forces.len() + c, g));
    }
    out
}

/// Whether a component's partial velocities vanish at every sample state.
fn is_ideal(
    graph: &Graph,
    plan: &Plan,
    family: Option<usize>,
    g: &[NodeId],
    params: &[f64],
    rng: &mut Rng,
) -> bool {
    let members = family.map(|f| family_members(graph, plan, f, params));
    (0..SAMPLES).all(|_| {
        let coords = random_coords(graph, plan, params, rng);
        let index = members
            .as_ref()
            .map(|m| m[((rng.uniform() * m.len() as f64) as usize).min(m.len() - 1)]);
        let v = eval_with(graph, g, params, &coords, index, &|_| f64::NAN);
        // Against a partial velocity of order one per unit rate: the model is in SI,
        // its lengths of order 0.1 m.
        v.iter().all(|x| x.abs() <= IDEAL)
    })
}

/// A reaction slot the generalized forces read: a friction slot or a non-ideal
/// component, and its position in the scope's reaction slice.
struct Slot {
    sym: Sym,
    at: usize,
}

/// A scope's generalized forces `G = G0 + M q̈ + Σ C s` as their parts: the free
/// coordinates' accelerations are iterated with the reaction solve at fixed positions
/// and velocities, and each iterate then costs the products of the coefficients, not
/// the forces' expressions again.
struct Affine {
    /// `G0`: the forces at zero accelerations and reaction slots.
    rest: Vec<NodeId>,
    /// The slots read, in the order of the slice.
    slots: Vec<Slot>,
    /// `C`: per slot, the derivatives of each coordinate's force with respect to it.
    coefficients: Vec<Vec<NodeId>>,
}

impl Affine {
    /// The parts of forces `g` whose derivatives in the accelerations are `inertia`.
    ///
    /// # Panics
    /// `g` is not affine in the accelerations and the slots, or reads a reaction sum:
    /// a generator bug, since [`build`] makes each term linear in one of them.
    fn of(
        plan: &Plan,
        low: &mut Lowerer,
        scope: Option<usize>,
        g: &[NodeId],
        inertia: &[NodeId],
    ) -> Affine {
        let slice = if scope.is_some() { "lf" } else { "lg" };
        let mut slots: Vec<Slot> = Vec::new();
        let mut accelerations = Vec::new();
        for n in low.g.topo(g) {
            let Node::Sym(s) = low.g.node(n) else {
                continue;
            };
            match s {
                Sym::Reaction(_) | Sym::Friction(_) => {
                    let at = match plan.layout.access(s) {
                        Some((list, at)) if list == slice => at,
                        other => panic!(
                            "a generalized force reads {s:?} from {other:?}, not its scope's slice"
                        ),
                    };
                    slots.push(Slot { sym: s.clone(), at });
                }
                Sym::Coord { order: 2, .. } => accelerations.push(s.clone()),
                Sym::ReactionSum(_) => panic!("a generalized force reads a reaction sum"),
                _ => {}
            }
        }
        slots.sort_by_key(|s| s.at);
        let coefficients: Vec<Vec<NodeId>> = slots
            .iter()
            .map(|s| {
                let wrt = Wrt::Sym(s.sym.clone());
                g.iter().map(|&gk| low.g.diff(gk, &wrt)).collect()
            })
            .collect();
        let zero = low.g.zero();
        let at_rest: HashMap<Sym, NodeId> = slots
            .iter()
            .map(|s| s.sym.clone())
            .chain(accelerations)
            .map(|s| (s, zero))
            .collect();
        let rest = g.iter().map(|&gk| low.g.substitute(gk, &at_rest)).collect();
        let parts: Vec<NodeId> = coefficients
            .iter()
            .flatten()
            .chain(inertia)
            .copied()
            .collect();
        let unaffine = low.g.topo(&parts).into_iter().find(|&n| {
            matches!(
                low.g.node(n),
                Node::Sym(Sym::Reaction(_) | Sym::Friction(_) | Sym::Coord { order: 2, .. })
            )
        });
        assert!(
            unaffine.is_none(),
            "the generalized forces are not affine: a coefficient reads {}",
            unaffine
                .map(|n| format!("{:?}", low.g.node(n)))
                .unwrap_or_default()
        );
        Affine {
            rest,
            slots,
            coefficients,
        }
    }
}

/// Builds every scope's generalized forces and inertia and the drive factors: the
/// pass after the reaction solve, from the same bodies, loads and joints.
pub fn build(plan: &Plan, low: &mut Lowerer, params: &[f64]) -> Result<Dynamics, Vec<Diagnostic>> {
    let model = low.model;
    let n = model.coords.len();
    let coord_names: Vec<String> = model.coords.iter().map(|c| c.name.clone()).collect();
    let mut diags = Vec::new();
    let mut drives = Vec::new();
    for (j, joint) in model.joints.iter().enumerate() {
        let Some(coord) = joint.drives else { continue };
        let components = joint.force.len() + joint.moment.len();
        if joint.family.is_some() || components != 1 {
            diags.push(
                Diagnostic::new(
                    Code::Reactions,
                    format!(
                        "`{}` drives a coordinate, so it must be one component outside any family",
                        joint.name
                    ),
                )
                .primary(joint.span, format!("{components} component(s)"))
                .note("a coordinate's generalized force is one joint's one component"),
            );
            continue;
        }
        drives.push(Drive {
            joint: j,
            coord,
            component: low.reaction_base(j),
        });
    }
    if drives.is_empty() || !diags.is_empty() {
        return if diags.is_empty() {
            Ok(Dynamics::default())
        } else {
            Err(diags)
        };
    }
    let mut rng = Rng::new(0x00d1_4a31_c500);
    let mut out = Dynamics {
        drives,
        ..Dynamics::default()
    };
    let mut factors = vec![Vec::new(); out.drives.len()];
    let scopes: Vec<Option<usize>> = (0..model.families.len()).map(Some).chain([None]).collect();
    for scope in scopes {
        let mut g = vec![low.g.zero(); n];
        let subtract = |low: &mut Lowerer, g: &mut Vec<NodeId>, p: Vec<NodeId>| {
            for (gk, pk) in g.iter_mut().zip(p) {
                *gk = low.g.sub(*gk, pk);
            }
        };
        for b in (0..model.bodies.len()).filter(|&b| model.bodies[b].family == scope) {
            let body = &model.bodies[b];
            let mo = low.motion(body.frame, &body.cg);
            let [f, m] = inertia_and_weight(low, b, &mo);
            let pb = partials(low, BodyRef::Body(b)).expect("a body");
            let p = power(low, &pb, f, m);
            subtract(low, &mut g, p);
        }
        for (l, load) in model
            .loads
            .iter()
            .enumerate()
            .filter(|(_, l)| l.family == scope)
        {
            let Some(pb) = partials(low, load.body) else {
                continue;
            };
            let [f, m] = load_wrench(low, l, pb.cg);
            let p = power(low, &pb, f, m);
            subtract(low, &mut g, p);
        }
        for (j, joint) in model
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.family == scope)
        {
            // Friction: its force on the second body at the joint's point, its moment;
            // the first body takes the opposite.
            if let Some(slots) = low.friction_slots(j) {
                let w = source_weight(low, Term::Friction);
                let p = low.expr(&joint.at, &[]).vector();
                let (to, from) = (partials(low, joint.to), partials(low, joint.from));
                let vt = point_partials(low, &to, p, n);
                let vf = point_partials(low, &from, p, n);
                for k in 0..n {
                    let dv = sub3(low, vt[k], vf[k]);
                    let zero = [low.g.zero(); 3];
                    let wt = to.as_ref().map_or(zero, |b| b.w[k]);
                    let wf = from.as_ref().map_or(zero, |b| b.w[k]);
                    let dw = sub3(low, wt, wf);
                    let pf = low.dot([slots[0], slots[1], slots[2]], dv);
                    let pm = low.dot([slots[3], slots[4], slots[5]], dw);
                    let pw = low.g.add(&[pf, pm]);
                    let pw = low.g.mul(&[w, pw]);
                    g[k] = low.g.sub(g[k], pw);
                }
            }
            for (c, gc) in component_partials(low, j) {
                if let Some(d) = out.drives.iter().position(|d| d.component == c) {
                    factors[d] = gc;
                } else if !is_ideal(&low.g, plan, scope, &gc, params, &mut rng) {
                    out.non_ideal.push(c);
                    let lam = low.reaction(j, c - low.reaction_base(j));
                    for k in 0..n {
                        let t = low.g.mul(&[lam, gc[k]]);
                        g[k] = low.g.sub(g[k], t);
                    }
                }
            }
        }
        let inertia: Vec<NodeId> = (0..n * n)
            .map(|kl| {
                let wrt = Wrt::Sym(Sym::Coord {
                    coord: (kl % n) as u32,
                    order: 2,
                });
                low.g.diff(g[kl / n], &wrt)
            })
            .collect();
        let affine = Affine::of(plan, low, scope, &g, &inertia);
        let (suffix, signature, span) = match scope {
            Some(f) => (
                model.families[f].index.clone(),
                Signature::Family(f),
                model.families[f].span,
            ),
            None => (
                "global".to_string(),
                Signature::Global,
                model.joints[out.drives[0].joint].span,
            ),
        };
        let (what, entity) = match scope {
            Some(f) => {
                let index = &model.families[f].index;
                (
                    format!("a member of the family over `{index}`"),
                    format!("over {index}"),
                )
            }
            None => (
                "the global bodies, loads and joints".to_string(),
                "global".to_string(),
            ),
        };
        let moving: Vec<String> = out
            .non_ideal
            .iter()
            .filter(|&&c| model.joints[low.reaction_joint(c)].family == scope)
            .map(|&c| {
                let j = low.reaction_joint(c);
                format!(
                    "`{}` component {}",
                    model.joints[j].name,
                    c - low.reaction_base(j)
                )
            })
            .collect();
        let moving = if moving.is_empty() {
            String::new()
        } else {
            format!(". Constraints whose direction moves: {}", moving.join(", "))
        };
        let (force, inertia_name) = (
            format!("generalized_{suffix}"),
            format!("generalized_inertia_{suffix}"),
        );
        // The scope's three functions: its G0, M and C.
        let function = |name: &str, part: &str, doc: String, ret: Ret| Function {
            kind: Kind::Dynamics,
            entity: format!("generalized {part} {entity}"),
            name: name.to_string(),
            family: scope,
            signature,
            span,
            doc: Some(doc),
            ret,
        };
        out.functions.push(function(
            &force,
            "forces",
            format!(
                "The generalized force, per coordinate, that the drives must supply for {what}: minus the virtual power of its inertia, weight, loads, friction and non-ideal constraints{moving}. At rest accelerations and with every reaction slot at zero: the whole force adds the inertia times the accelerations and each slot times its coefficients"
            ),
            Ret::Array(
                affine
                    .rest
                    .iter()
                    .zip(&coord_names)
                    .map(|(n, c)| (format!("G0({c})"), *n))
                    .collect(),
            ),
        ));
        out.functions.push(function(
            &inertia_name,
            "inertia",
            format!(
                "The generalized inertia of {what}, row-major: the derivative of its generalized forces with respect to the coordinates' accelerations"
            ),
            Ret::Array(
                inertia
                    .iter()
                    .enumerate()
                    .map(|(kl, x)| {
                        (
                            format!("M({}, {})", coord_names[kl / n], coord_names[kl % n]),
                            *x,
                        )
                    })
                    .collect(),
            ),
        ));
        let slots = (!affine.slots.is_empty()).then(|| {
            let name = format!("generalized_slots_{suffix}");
            out.functions.push(function(
                &name,
                "slots",
                format!(
                    "The coefficients of {what}'s generalized forces in the friction and the non-ideal components of its reaction slice, a row per slot and a column per coordinate: the forces' derivatives with respect to the slots"
                ),
                // A row per slot: an iterate reads each slot's value once and adds it
                // into every coordinate's force.
                Ret::Rows {
                    rows: affine
                        .slots
                        .iter()
                        .zip(&affine.coefficients)
                        .map(|(s, row)| (low.g.sym_name(&s.sym), row.clone()))
                        .collect(),
                    columns: coord_names.iter().map(|c| format!("G({c})")).collect(),
                    derivative: Derivative::ColumnByRow,
                },
            ));
            (name, affine.slots.iter().map(|s| s.at).collect())
        });
        out.scopes.push(Scope {
            family: scope,
            force,
            inertia: inertia_name,
            slots,
        });
    }
    let names: Vec<String> = out
        .drives
        .iter()
        .map(|d| format!("`{}`", model.joints[d.joint].name))
        .collect();
    out.functions.push(Function {
        kind: Kind::Dynamics,
        entity: "drive factors".to_string(),
        name: "drive_factors".to_string(),
        family: None,
        signature: Signature::Kinematic(None),
        span: model.joints[out.drives[0].joint].span,
        doc: Some(format!(
            "The partial velocity of {} along its component, per coordinate, row by row: its generalized force is its reaction times these",
            names.join(", ")
        )),
        ret: Ret::Rows {
            rows: factors
                .into_iter()
                .zip(&out.drives)
                .map(|(row, d)| (low.component_label(d.joint, d.component - low.reaction_base(d.joint)), row))
                .collect(),
            columns: coord_names.clone(),
            derivative: Derivative::RowByColumn,
        },
    });
    out.factors = Some("drive_factors".to_string());
    out.non_ideal.sort_unstable();
    Ok(out)
}
