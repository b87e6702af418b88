//! Small functions over parsed and checked expressions: whether one has units, is a
//! zero or a constant, the names it uses, and the constants the checker builds.

use crate::ast::{self, ExprKind as A, ItemKind};
use crate::ir::*;
use crate::span::Span;
use crate::units::{self, Dim, Unit};
use std::ops::Mul;

/// Whether an expression writes a unit anywhere.
pub(super) fn has_units(e: &ast::Expr) -> bool {
    match &e.kind {
        A::Num { unit, .. } => unit.is_some(),
        A::Name(_) | A::Member { .. } => false,
        A::Call { args, .. } | A::Vector(args) => args.iter().any(has_units),
        A::Neg(a) => has_units(a),
        A::Bin { lhs, rhs, .. } => has_units(lhs) || has_units(rhs),
        A::In { value, .. } => has_units(value),
        A::If {
            lhs,
            rhs,
            then,
            els,
            ..
        } => [lhs, rhs, then, els].iter().any(|x| has_units(x)),
    }
}

/// Whether a joint item declares no `drives` (so it needs no driving check).
pub(super) fn drives_ok(kind: &ItemKind) -> bool {
    matches!(kind, ItemKind::Joint { drives: None, .. })
}

/// A bare `0` (or `[0, 0, 0]`), which takes the dimension of whatever it meets.
pub(super) fn is_zero(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Const(v) => *v == 0.0 && e.ty == Ty::Scalar(Dim::NONE),
        ExprKind::Vector(c) => e.ty == Ty::Vector(Dim::NONE) && c.iter().all(is_zero),
        _ => false,
    }
}

pub(super) fn adopt_zero(e: &mut Expr, ty: Ty) {
    if is_zero(e)
        && let Ty::Scalar(d) = ty
    {
        e.ty = Ty::Scalar(d);
    }
}

pub(super) fn list_names(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn unit_dim_quiet(u: &ast::UnitExpr) -> Option<Dim> {
    let mut out = Unit::ONE;
    for (name, exp) in &u.factors {
        out = out.mul(units::lookup(&name.name)?.powi(*exp));
    }
    Some(out.dim).filter(|d| d.in_range())
}

pub(super) fn const_expr(v: f64, span: Span) -> Expr {
    Expr {
        kind: ExprKind::Const(v),
        ty: Ty::Scalar(Dim::NONE),
        span,
    }
}

/// The unit vector along axis `k` of A, as a constant expression.
pub(super) fn axis_const(k: usize, span: Span) -> Expr {
    Expr {
        kind: ExprKind::FrameAxis(FrameRef::Inertial, k),
        ty: Ty::Vector(Dim::NONE),
        span,
    }
}

/// The value of an expression made only of constants.
pub fn ir_const(e: &Expr) -> Option<f64> {
    Some(match &e.kind {
        ExprKind::Const(v) => *v,
        ExprKind::Neg(a) => -ir_const(a)?,
        ExprKind::Add(a, b) => ir_const(a)? + ir_const(b)?,
        ExprKind::Sub(a, b) => ir_const(a)? - ir_const(b)?,
        ExprKind::Mul(a, b) => ir_const(a)? * ir_const(b)?,
        ExprKind::Div(a, b) => ir_const(a)? / ir_const(b)?,
        ExprKind::Pow(a, b) => ir_const(a)?.powf(ir_const(b)?),
        ExprKind::Builtin(b, args) if args.len() == 1 && matches!(args[0].ty, Ty::Scalar(_)) => {
            let x = ir_const(&args[0])?;
            match b {
                Builtin::Sin => x.sin(),
                Builtin::Cos => x.cos(),
                Builtin::Tan => x.tan(),
                Builtin::Sqrt => x.sqrt(),
                Builtin::Exp => x.exp(),
                Builtin::Ln => x.ln(),
                Builtin::Abs => x.abs(),
                _ => return None,
            }
        }
        _ => return None,
    })
}

/// The span of the first use of something other than a parameter or a constant.
pub(super) fn non_param_use(e: &Expr) -> Option<Span> {
    match &e.kind {
        ExprKind::Const(_) | ExprKind::Param(_) => None,
        ExprKind::Coord(_)
        | ExprKind::Index(_)
        | ExprKind::Arg(_)
        | ExprKind::Let(_)
        | ExprKind::State(_)
        | ExprKind::Extern(..)
        | ExprKind::Sum(..)
        | ExprKind::JointForce(_)
        | ExprKind::JointMoment(_)
        | ExprKind::BodyOmega(_)
        | ExprKind::Call(..)
        | ExprKind::FrameAxis(..)
        | ExprKind::Der(..)
        | ExprKind::In(..) => Some(e.span),
        ExprKind::Neg(a) => non_param_use(a),
        ExprKind::Add(a, b)
        | ExprKind::Sub(a, b)
        | ExprKind::Mul(a, b)
        | ExprKind::Div(a, b)
        | ExprKind::Pow(a, b) => non_param_use(a).or_else(|| non_param_use(b)),
        ExprKind::Builtin(_, args) | ExprKind::Vector(args) => args.iter().find_map(non_param_use),
        ExprKind::Matrix(rows) => rows.iter().flatten().find_map(non_param_use),
        ExprKind::If {
            lhs,
            rhs,
            then,
            els,
            ..
        } => [lhs, rhs, then, els]
            .into_iter()
            .find_map(|x| non_param_use(x)),
    }
}

/// Every name an item's definition mentions, for dependency ordering.
pub(super) fn collect_item_names<'x>(item: &'x ast::Item, out: &mut Vec<&'x ast::Ident>) {
    match &item.kind {
        ItemKind::Let { value, .. } | ItemKind::Derived { value, .. } => collect_names(value, out),
        ItemKind::Frame { def, .. } => match def {
            ast::FrameDef::Chain { factors, parent } => {
                out.push(parent);
                for (_, angle) in factors {
                    collect_names(angle, out);
                }
            }
            ast::FrameDef::Rows(rows) => {
                for r in rows {
                    collect_names(r, out);
                }
            }
        },
        _ => {}
    }
}

pub(super) fn collect_names<'x>(e: &'x ast::Expr, out: &mut Vec<&'x ast::Ident>) {
    match &e.kind {
        A::Num { .. } => {}
        A::Name(id) => out.push(id),
        A::Call { func, args } => {
            out.push(func);
            for a in args {
                collect_names(a, out);
            }
        }
        A::Neg(a) => collect_names(a, out),
        A::Bin { lhs, rhs, .. } => {
            collect_names(lhs, out);
            collect_names(rhs, out);
        }
        A::Vector(elems) => {
            for el in elems {
                collect_names(el, out);
            }
        }
        A::Member { base, .. } => collect_names(base, out),
        A::In { value, frame } => {
            collect_names(value, out);
            out.push(frame);
        }
        A::If {
            lhs,
            rhs,
            then,
            els,
            ..
        } => {
            for x in [lhs, rhs, then, els] {
                collect_names(x, out);
            }
        }
    }
}
