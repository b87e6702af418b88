//! The mechanics the reaction solve and the generalized forces share: the wrench a
//! joint or a load exerts on a body, a body's inertia and weight, each term weighted
//! by the source that holds it.

use crate::lower::Lowerer;
use crate::lower::Motion;
use crate::sym::{Identity, NodeId, Sym};
use model_dsl::ir::BodyRef;

/// The sign a joint acts on `b` with, if it acts on it.
pub(crate) fn side(joint: &model_dsl::ir::Joint, b: usize) -> Option<f64> {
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
pub(crate) fn joint_wrench(
    low: &mut Lowerer,
    j: usize,
    sign: f64,
    c: [NodeId; 3],
) -> [[NodeId; 3]; 2] {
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

/// The inertial terms of body `b`, −m·a_c and −Tᵀ(I·α + ω × I·ω) about its CG,
/// with its weight, each weighted by its source.
pub(crate) fn inertia_and_weight(low: &mut Lowerer, b: usize, mo: &Motion) -> [[NodeId; 3]; 2] {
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
    let i_alpha = low.mat_vec(&inertia, mo.alpha_body);
    let i_omega = low.mat_vec(&inertia, mo.omega_body);
    let gyro = low.cross(mo.omega_body, i_omega);
    let rate_body = add3(low, i_alpha, gyro);
    let rate = low.transpose_times(&mo.rotation, rate_body);
    let moment = rate.map(|x| {
        let r = low.g.neg(x);
        low.g.mul(&[w_inertia, r])
    });
    [force, moment]
}
