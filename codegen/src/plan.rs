//! Decides what the generator emits: one function per model entity (each body's
//! motion, each output, each closure residual, each requirement's margin) and the
//! derivation of the derived parameters, all as roots in one DAG.

use crate::lower::{Lowerer, Mat, Val};
use crate::sym::{F1, F2, Node, NodeId, Sym};
use model_dsl::ast::CmpOp;
use model_dsl::ir::{FrameRef, Model};
use model_dsl::{Diagnostic, Span, diag::Code};

/// The highest time derivative of a coordinate that the generated inputs carry.
pub const MAX_COORD_ORDER: u32 = 2;

/// What a function returns, as trees of DAG roots.
#[derive(Clone, Debug)]
pub enum Ret {
    Scalar(NodeId),
    Vector([NodeId; 3]),
    Matrix(Mat),
    /// A struct of the generated support module, with named fields.
    Struct(&'static str, Vec<(&'static str, Ret)>),
}

impl Ret {
    pub fn roots(&self, out: &mut Vec<NodeId>) {
        match self {
            Ret::Scalar(n) => out.push(*n),
            Ret::Vector(v) => out.extend(v),
            Ret::Matrix(m) => out.extend(m.iter().flatten()),
            Ret::Struct(_, fields) => {
                for (_, r) in fields {
                    r.roots(out);
                }
            }
        }
    }

    fn from_val(v: &Val) -> Ret {
        match v {
            Val::S(n) => Ret::Scalar(*n),
            Val::V(c) => Ret::Vector(*c),
            Val::M(m) => Ret::Matrix(*m),
        }
    }

    /// The Rust type the function returns.
    pub fn rust_type(&self) -> String {
        match self {
            Ret::Scalar(_) => "f64".into(),
            Ret::Vector(_) => "[f64; 3]".into(),
            Ret::Matrix(_) => "[[f64; 3]; 3]".into(),
            Ret::Struct(name, _) => (*name).into(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Body,
    Output,
    Closure,
    Require,
}

impl Kind {
    pub fn word(self) -> &'static str {
        match self {
            Kind::Body => "body",
            Kind::Output => "output",
            Kind::Closure => "closure",
            Kind::Require => "requirement",
        }
    }
}

/// One emitted function.
#[derive(Clone, Debug)]
pub struct Function {
    pub kind: Kind,
    /// The model's name for the entity.
    pub entity: String,
    /// The Rust function name.
    pub name: String,
    pub family: Option<usize>,
    /// The declaration it comes from.
    pub span: Span,
    pub doc: Option<String>,
    pub ret: Ret,
}

pub struct Plan<'m> {
    pub low: Lowerer<'m>,
    pub functions: Vec<Function>,
    /// Derived parameters in dependency order, with their definitions.
    pub derived: Vec<(usize, NodeId)>,
    /// Family bounds `(lo, hi)`, as functions of parameters.
    pub family_bounds: Vec<(NodeId, NodeId)>,
    /// Coordinate ranges: `(lo, hi)` or `(0, period)` with `periodic` set.
    pub coord_ranges: Vec<(NodeId, NodeId, bool)>,
}

pub fn plan(model: &Model) -> Result<Plan<'_>, Vec<Diagnostic>> {
    let mut low = Lowerer::new(model);
    let mut functions = Vec::new();
    for body in &model.bodies {
        let ret = body_motion(&mut low, body.frame, &body.cg);
        functions.push(Function {
            kind: Kind::Body,
            entity: body.name.clone(),
            name: format!("body_{}", body.name),
            family: body.family,
            span: body.span,
            doc: body.doc.clone(),
            ret,
        });
    }
    for out in &model.outputs {
        let v = low.expr(&out.value, &[]);
        functions.push(Function {
            kind: Kind::Output,
            entity: out.name.clone(),
            name: format!("output_{}", out.name),
            family: out.family,
            span: out.span,
            doc: out.doc.clone(),
            ret: Ret::from_val(&v),
        });
    }
    for c in &model.closures {
        let l = low.expr(&c.lhs, &[]).nodes();
        let r = low.expr(&c.rhs, &[]).nodes();
        let g = &mut low.g;
        let mut errors = Vec::new();
        let mut scales = Vec::new();
        for (a, b) in l.iter().zip(&r) {
            let d = g.sub(*a, *b);
            errors.push(g.f1(F1::Abs, d));
            scales.push(g.f1(F1::Abs, *a));
            scales.push(g.f1(F1::Abs, *b));
        }
        let error = max_of(g, &errors);
        let scale = max_of(g, &scales);
        functions.push(Function {
            kind: Kind::Closure,
            entity: c.name.clone(),
            name: format!("closure_{}", c.name),
            family: c.family,
            span: c.span,
            doc: c.doc.clone(),
            ret: Ret::Struct(
                "Residual",
                vec![("error", Ret::Scalar(error)), ("scale", Ret::Scalar(scale))],
            ),
        });
    }
    for req in &model.requires {
        let l = low.expr(&req.lhs, &[]).scalar();
        let r = low.expr(&req.rhs, &[]).scalar();
        let margin = match req.op {
            CmpOp::Ge | CmpOp::Gt => low.g.sub(l, r),
            CmpOp::Le | CmpOp::Lt => low.g.sub(r, l),
        };
        functions.push(Function {
            kind: Kind::Require,
            entity: req.name.clone(),
            name: format!("require_{}", req.name),
            family: req.family,
            span: req.span,
            doc: req.doc.clone(),
            ret: Ret::Scalar(margin),
        });
    }
    let derived = derived_in_order(&mut low);
    let family_bounds = model
        .families
        .iter()
        .map(|f| (low.expr(&f.lo, &[]).scalar(), low.expr(&f.hi, &[]).scalar()))
        .collect();
    let coord_ranges = model
        .coords
        .iter()
        .map(|c| match &c.range {
            model_dsl::ir::CoordRange::Interval(lo, hi) => (
                low.expr(lo, &[]).scalar(),
                low.expr(hi, &[]).scalar(),
                false,
            ),
            model_dsl::ir::CoordRange::Periodic(p) => {
                (low.g.zero(), low.expr(p, &[]).scalar(), true)
            }
        })
        .collect();
    let plan = Plan {
        low,
        functions,
        derived,
        family_bounds,
        coord_ranges,
    };
    plan.check_coordinate_orders()?;
    Ok(plan)
}

fn max_of(g: &mut crate::sym::Graph, xs: &[NodeId]) -> NodeId {
    let mut acc = xs[0];
    for &x in &xs[1..] {
        acc = g.f2(F2::Max, acc, x);
    }
    acc
}

/// Rotation, angular velocity (skew(ω) = T·dTᵀ/dt) and acceleration, and the CG's
/// position, velocity and acceleration, in A and in the body frame.
fn body_motion(low: &mut Lowerer, frame: FrameRef, cg: &model_dsl::ir::Expr) -> Ret {
    let t = low.frame(frame);
    let dt = t.map(|row| row.map(|n| low.g.der(n, 1)));
    // W = T·dTᵀ; ω_body = (W32, W13, W21).
    let w = |low: &mut Lowerer, r: usize, c: usize| {
        let terms: Vec<NodeId> = (0..3).map(|k| low.g.mul(&[t[r][k], dt[c][k]])).collect();
        low.g.add(&terms)
    };
    let omega_body = [w(low, 2, 1), w(low, 0, 2), w(low, 1, 0)];
    let omega = low.transpose_times(&t, omega_body);
    let alpha = omega.map(|n| low.g.der(n, 1));
    let alpha_body = low.mat_vec(&t, alpha);
    let r = low.expr(cg, &[]).vector();
    let v = r.map(|n| low.g.der(n, 1));
    let a = v.map(|n| low.g.der(n, 1));
    let r_body = low.mat_vec(&t, r);
    let v_body = low.mat_vec(&t, v);
    let a_body = low.mat_vec(&t, a);
    Ret::Struct(
        "BodyMotion",
        vec![
            ("rotation", Ret::Matrix(t)),
            ("omega", Ret::Vector(omega)),
            ("omega_body", Ret::Vector(omega_body)),
            ("alpha", Ret::Vector(alpha)),
            ("alpha_body", Ret::Vector(alpha_body)),
            ("r_cg", Ret::Vector(r)),
            ("v_cg", Ret::Vector(v)),
            ("a_cg", Ret::Vector(a)),
            ("r_cg_body", Ret::Vector(r_body)),
            ("v_cg_body", Ret::Vector(v_body)),
            ("a_cg_body", Ret::Vector(a_body)),
        ],
    )
}

/// Derived parameters, each after the parameters it uses.
fn derived_in_order(low: &mut Lowerer) -> Vec<(usize, NodeId)> {
    let model = low.model;
    let defs: Vec<(usize, NodeId)> = model
        .params
        .iter()
        .enumerate()
        .filter_map(|(k, p)| p.derived.as_ref().map(|e| (k, low.expr(e, &[]).scalar())))
        .collect();
    let mut done = vec![false; model.params.len()];
    for (k, p) in model.params.iter().enumerate() {
        done[k] = p.derived.is_none();
    }
    let mut out = Vec::new();
    while out.len() < defs.len() {
        let before = out.len();
        for &(k, n) in &defs {
            if done[k] {
                continue;
            }
            let ready = low.g.topo(&[n]).iter().all(|&m| match low.g.node(m) {
                Node::Sym(Sym::Param(j)) => done[*j as usize],
                _ => true,
            });
            if ready {
                done[k] = true;
                out.push((k, n));
            }
        }
        assert!(
            out.len() > before,
            "the checker rejects cyclic derived parameters"
        );
    }
    out
}

impl Plan<'_> {
    /// A `der` that needs a coordinate derivative beyond what the inputs carry is a
    /// model error at the entity that asks for it.
    fn check_coordinate_orders(&self) -> Result<(), Vec<Diagnostic>> {
        let mut diags = Vec::new();
        for f in &self.functions {
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            for n in self.low.g.topo(&roots) {
                if let Node::Sym(Sym::Coord { coord, order }) = self.low.g.node(n)
                    && *order > MAX_COORD_ORDER
                {
                    let name = &self.low.model.coords[*coord as usize].name;
                    diags.push(
                            Diagnostic::new(
                                Code::Lowering,
                                format!(
                                    "{} `{}` needs derivative {order} of `{name}`, but coordinates carry derivatives up to {MAX_COORD_ORDER}",
                                    f.kind.word(),
                                    f.entity
                                ),
                            )
                            .primary(f.span, "differentiated too often"),
                        );
                    break;
                }
            }
        }
        if diags.is_empty() { Ok(()) } else { Err(diags) }
    }
}
