//! The check of expressions: names resolved in their scope, operators' types and
//! dimensions, and the frames and bodies an expression names.

use super::BUILTIN_NAMES;
use super::CResult;
use super::Scope;
use super::check::Checker;
use super::ir_util::{adopt_zero, axis_const, ir_const, is_zero, unit_dim_quiet};
use super::names::{Decl, DeclKind};
use crate::ast::ItemKind;
use crate::ast::{self, ExprKind as A};
use crate::diag::{Code, Diagnostic, closest};
use crate::ir::*;
use crate::span::Span;
use crate::units::Dim;
use crate::units::Unit;
use std::ops::{Div, Mul};

impl<'a> Checker<'a> {
    pub(super) fn lookup_decl(&self, id: &ast::Ident, scope: Scope) -> CResult<Decl<'a>> {
        match self.names.by_name.get(&id.name) {
            Some(&d) if d != usize::MAX => {
                let decl = self.names.decls[d];
                if let Some(f) = decl.family
                    && scope.family != Some(f)
                {
                    let index = &self.names.families[f].1.name;
                    return Err(Some(
                        Diagnostic::new(
                            Code::UnknownName,
                            format!("`{}` is not visible here", id.name),
                        )
                        .primary(id.span, "used outside its family")
                        .secondary(
                            decl.name_span,
                            format!("declared inside the family over `{index}`"),
                        ),
                    ));
                }
                if self.poisoned[d] {
                    return Err(None);
                }
                Ok(decl)
            }
            _ => Err(Some(self.unknown(id, scope))),
        }
    }

    pub(super) fn unknown(&self, id: &ast::Ident, scope: Scope) -> Diagnostic {
        if self.names.families.iter().any(|(_, ix)| ix.name == id.name) {
            return Diagnostic::new(
                Code::UnknownName,
                format!("index `{}` is only defined inside its family", id.name),
            )
            .primary(id.span, "used outside its `for` block");
        }
        let visible = self
            .names
            .by_name
            .iter()
            .filter(|&(_, &d)| {
                d != usize::MAX && {
                    let f = self.names.decls[d].family;
                    f.is_none() || f == scope.family
                }
            })
            .map(|(n, _)| n.as_str())
            .chain(scope.args.iter().map(|(a, _)| a.as_str()))
            .chain(BUILTIN_NAMES.iter().copied());
        let mut d = Diagnostic::new(Code::UnknownName, format!("unknown name `{}`", id.name))
            .primary(id.span, "not declared");
        if let Some(h) = closest(&id.name, visible) {
            d = d.note(format!("did you mean `{h}`?"));
        }
        d
    }

    pub(super) fn frame_ref(&mut self, id: &ast::Ident, scope: Scope) -> Option<FrameRef> {
        if id.name == "A" {
            return Some(FrameRef::Inertial);
        }
        match self.lookup_decl(id, scope) {
            Ok(decl) if decl.kind == DeclKind::Frame => Some(FrameRef::Frame(decl.id)),
            Ok(decl) => {
                self.diags.push(
                    Diagnostic::new(
                        Code::Type,
                        format!("`{}` is a {}, not a frame", id.name, decl.kind.describe()),
                    )
                    .primary(id.span, "expected a frame"),
                );
                None
            }
            Err(d) => {
                if let Some(d) = d {
                    self.diags.push(d);
                }
                None
            }
        }
    }

    pub(super) fn body_ref(&mut self, id: &ast::Ident, scope: Scope) -> Option<BodyRef> {
        if id.name == "case" {
            return Some(BodyRef::Case);
        }
        match self.lookup_decl(id, scope) {
            Ok(decl) if decl.kind == DeclKind::Body => Some(BodyRef::Body(decl.id)),
            Ok(decl) => {
                self.diags.push(
                    Diagnostic::new(
                        Code::Type,
                        format!("`{}` is a {}, not a body", id.name, decl.kind.describe()),
                    )
                    .primary(id.span, "expected a body or `case`"),
                );
                None
            }
            Err(d) => {
                if let Some(d) = d {
                    self.diags.push(d);
                }
                None
            }
        }
    }

    pub(super) fn expr_report(&mut self, e: &ast::Expr, scope: Scope) -> Option<Expr> {
        match self.expr(e, scope) {
            Ok(v) => Some(v),
            Err(d) => {
                if let Some(d) = d {
                    self.diags.push(d);
                }
                None
            }
        }
    }

    pub(super) fn mismatch(&mut self, e: &Expr, expected: &str, what: &str) -> bool {
        self.diags.push(
            Diagnostic::new(Code::Type, format!("{what} must be {expected}"))
                .primary(e.span, format!("this is {}", e.ty)),
        );
        false
    }

    pub(super) fn expect_scalar(&mut self, e: &Expr) -> bool {
        matches!(e.ty, Ty::Scalar(_)) || self.mismatch(e, "a scalar", "this value")
    }

    pub(super) fn expect_vector(&mut self, e: &Expr) -> bool {
        matches!(e.ty, Ty::Vector(_)) || self.mismatch(e, "a vector", "this value")
    }

    pub(super) fn expect_matrix(&mut self, e: &Expr) -> bool {
        matches!(e.ty, Ty::Matrix(_)) || self.mismatch(e, "a matrix", "this value")
    }

    pub(super) fn expect_dim(&mut self, e: &Expr, dim: Dim, what: &str) -> bool {
        if e.ty.dim() == dim || is_zero(e) {
            return true;
        }
        self.diags.push(
            Diagnostic::new(
                Code::Dimension,
                format!(
                    "dimension mismatch: {what} is in {dim}, but this is in {}",
                    e.ty.dim()
                ),
            )
            .primary(e.span, format!("this is in {}", e.ty.dim())),
        );
        false
    }

    pub(super) fn same_ty(&mut self, a: &Expr, b: &Expr, what: &str) -> bool {
        if a.ty == b.ty
            || (is_zero(a) && matches!(b.ty, Ty::Scalar(_)))
            || (is_zero(b) && matches!(a.ty, Ty::Scalar(_)))
        {
            return true;
        }
        let code = if std::mem::discriminant(&a.ty) == std::mem::discriminant(&b.ty) {
            Code::Dimension
        } else {
            Code::Type
        };
        self.diags.push(
            Diagnostic::new(code, format!("{what} do not agree: {} and {}", a.ty, b.ty))
                .primary(b.span, format!("this is {}", b.ty))
                .secondary(a.span, format!("this is {}", a.ty)),
        );
        false
    }

    pub(super) fn expr(&mut self, e: &ast::Expr, scope: Scope) -> CResult<Expr> {
        let span = e.span;
        let mk = |kind: ExprKind, ty: Ty| Ok(Expr { kind, ty, span });
        match &e.kind {
            A::Num { value, unit } => {
                let u = match unit {
                    Some(u) => self.unit(u).map_err(|_| None)?,
                    None => Unit::ONE,
                };
                mk(ExprKind::Const(u.to_si(*value)), Ty::Scalar(u.dim))
            }
            A::Name(id) => self.name(id, scope),
            A::Call { func, args } => self.call(func, args, span, scope),
            A::Neg(inner) => {
                let v = self.expr(inner, scope)?;
                let ty = v.ty;
                mk(ExprKind::Neg(Box::new(v)), ty)
            }
            A::Bin { op, lhs, rhs } => {
                let l = self.expr(lhs, scope);
                let r = self.expr(rhs, scope);
                let (mut l, mut r) = match (l, r) {
                    (Ok(l), Ok(r)) => (l, r),
                    (Err(Some(d)), _) | (_, Err(Some(d))) => return Err(Some(d)),
                    _ => return Err(None),
                };
                if matches!(op, ast::BinOp::Add | ast::BinOp::Sub) {
                    adopt_zero(&mut l, r.ty);
                    adopt_zero(&mut r, l.ty);
                }
                self.binary(*op, l, r, span)
            }
            A::Vector(elems) => {
                let mut out = Vec::new();
                for el in elems {
                    out.push(self.expr(el, scope)?);
                }
                if out.len() != 3 {
                    return Err(Some(
                        Diagnostic::new(
                            Code::Arity,
                            "vectors and matrix rows have three components",
                        )
                        .primary(span, format!("{} given", out.len())),
                    ));
                }
                let first = out
                    .iter()
                    .find(|el| !is_zero(el))
                    .map_or(out[0].ty, |el| el.ty);
                for el in out.iter_mut() {
                    adopt_zero(el, first);
                }
                for el in &out[1..] {
                    if el.ty != first {
                        let code =
                            if std::mem::discriminant(&el.ty) == std::mem::discriminant(&first) {
                                Code::Dimension
                            } else {
                                Code::Type
                            };
                        return Err(Some(
                            Diagnostic::new(
                                code,
                                format!(
                                    "the components of a vector must agree: {} and {}",
                                    first, el.ty
                                ),
                            )
                            .primary(el.span, format!("this is {}", el.ty))
                            .secondary(out[0].span, format!("this is {first}")),
                        ));
                    }
                }
                match first {
                    Ty::Scalar(d) => mk(ExprKind::Vector(out), Ty::Vector(d)),
                    Ty::Vector(d) => {
                        let rows = out
                            .into_iter()
                            .map(|row| match row.kind {
                                ExprKind::Vector(c) => c,
                                _ => (0..3)
                                    .map(|k| Expr {
                                        span: row.span,
                                        ty: Ty::Scalar(d),
                                        kind: ExprKind::Builtin(
                                            Builtin::Dot,
                                            vec![row.clone(), axis_const(k, row.span)],
                                        ),
                                    })
                                    .collect(),
                            })
                            .collect();
                        mk(ExprKind::Matrix(rows), Ty::Matrix(d))
                    }
                    Ty::Matrix(_) => Err(Some(
                        Diagnostic::new(Code::Type, "a vector of matrices is not a value")
                            .primary(span, "expected three numbers or three rows"),
                    )),
                }
            }
            A::Member { base, field } => {
                let frame = match &base.kind {
                    A::Name(id) => {
                        if id.name != "A"
                            && let Ok(decl) = self.lookup_decl(id, scope)
                            && decl.kind != DeclKind::Frame
                        {
                            return Err(Some(
                                Diagnostic::new(
                                    Code::Type,
                                    format!(
                                        "`{}` is a {}, and only frames have axes",
                                        id.name,
                                        decl.kind.describe()
                                    ),
                                )
                                .primary(id.span, "not a frame"),
                            ));
                        }
                        self.frame_ref(id, scope).ok_or(None)?
                    }
                    _ => {
                        return Err(Some(
                            Diagnostic::new(Code::Type, "only frames have axes")
                                .primary(base.span, "expected a frame name"),
                        ));
                    }
                };
                let k = match field.name.as_str() {
                    "e1" => 0,
                    "e2" => 1,
                    "e3" => 2,
                    _ => {
                        return Err(Some(
                            Diagnostic::new(
                                Code::UnknownName,
                                format!("unknown axis `{}`", field.name),
                            )
                            .primary(field.span, "a frame's axes are `e1`, `e2` and `e3`"),
                        ));
                    }
                };
                mk(ExprKind::FrameAxis(frame, k), Ty::Vector(Dim::NONE))
            }
            A::In { value, frame } => {
                let v = self.expr(value, scope)?;
                let f = self.frame_ref(frame, scope).ok_or(None)?;
                if !matches!(v.ty, Ty::Vector(_)) {
                    return Err(Some(
                        Diagnostic::new(Code::Type, "only a vector can be given in a frame")
                            .primary(v.span, format!("this is {}", v.ty)),
                    ));
                }
                let ty = v.ty;
                mk(ExprKind::In(Box::new(v), f), ty)
            }
            A::If {
                lhs,
                op,
                rhs,
                then,
                els,
            } => {
                let mut l = self.expr(lhs, scope)?;
                let mut r = self.expr(rhs, scope)?;
                let mut t = self.expr(then, scope)?;
                let mut f = self.expr(els, scope)?;
                adopt_zero(&mut l, r.ty);
                adopt_zero(&mut r, l.ty);
                adopt_zero(&mut t, f.ty);
                adopt_zero(&mut f, t.ty);
                if !matches!(l.ty, Ty::Scalar(_)) || l.ty != r.ty {
                    return Err(Some(
                        Diagnostic::new(
                            Code::Dimension,
                            format!(
                                "a comparison needs two scalars of one dimension, not {} and {}",
                                l.ty, r.ty
                            ),
                        )
                        .primary(r.span, format!("this is {}", r.ty))
                        .secondary(l.span, format!("this is {}", l.ty)),
                    ));
                }
                if t.ty != f.ty {
                    return Err(Some(
                        Diagnostic::new(
                            Code::Dimension,
                            format!("the branches of `if` do not agree: {} and {}", t.ty, f.ty),
                        )
                        .primary(f.span, format!("this is {}", f.ty))
                        .secondary(t.span, format!("this is {}", t.ty)),
                    ));
                }
                let ty = t.ty;
                mk(
                    ExprKind::If {
                        lhs: Box::new(l),
                        op: *op,
                        rhs: Box::new(r),
                        then: Box::new(t),
                        els: Box::new(f),
                    },
                    ty,
                )
            }
        }
    }

    pub(super) fn name(&mut self, id: &ast::Ident, scope: Scope) -> CResult<Expr> {
        let span = id.span;
        let mk = |kind: ExprKind, ty: Ty| Ok(Expr { kind, ty, span });
        if let Some(k) = scope.args.iter().position(|(a, _)| a == &id.name) {
            return mk(ExprKind::Arg(k), Ty::Scalar(scope.args[k].1));
        }
        if id.name == "pi" {
            return mk(ExprKind::Const(std::f64::consts::PI), Ty::Scalar(Dim::NONE));
        }
        if let Some(f) = scope.family
            && self.names.families[f].1.name == id.name
        {
            return mk(ExprKind::Index(f), Ty::Scalar(Dim::NONE));
        }
        if id.name == "A" || id.name == "case" {
            return Err(Some(
                Diagnostic::new(Code::Type, format!("`{}` is not a value", id.name))
                    .primary(span, "expected a number, a vector or a matrix"),
            ));
        }
        let decl = self.lookup_decl(id, scope)?;
        match decl.kind {
            DeclKind::Param | DeclKind::Derived => {
                let p = &self.params[decl.id];
                if p.name.is_empty() {
                    return Err(None);
                }
                mk(ExprKind::Param(decl.id), Ty::Scalar(p.dim))
            }
            DeclKind::Coord => {
                let ItemKind::Coord { unit, .. } = &decl.item.kind else {
                    unreachable!()
                };
                let dim = unit_dim_quiet(unit).ok_or(None)?;
                mk(ExprKind::Coord(decl.id), Ty::Scalar(dim))
            }
            DeclKind::State => {
                let ItemKind::State { unit, .. } = &decl.item.kind else {
                    unreachable!()
                };
                let dim = unit_dim_quiet(unit).ok_or(None)?;
                mk(ExprKind::State(decl.id), Ty::Scalar(dim))
            }
            DeclKind::Extern => Err(Some(
                Diagnostic::new(
                    Code::Arity,
                    format!(
                        "`{}` is a runtime function; call it with its arguments",
                        id.name
                    ),
                )
                .primary(span, "missing arguments")
                .secondary(decl.name_span, "declared here"),
            )),
            DeclKind::Let => {
                let d = self.names.by_name[&id.name];
                let ty = match self.let_ty.get(&d) {
                    Some(Ok(ty)) => *ty,
                    _ => return Err(None),
                };
                if self.lets[decl.id]
                    .as_ref()
                    .is_some_and(|l| !l.args.is_empty())
                {
                    return Err(Some(
                        Diagnostic::new(
                            Code::Arity,
                            format!("`{}` is a function; call it with its arguments", id.name),
                        )
                        .primary(span, "missing arguments")
                        .secondary(decl.name_span, "declared here"),
                    ));
                }
                mk(ExprKind::Let(decl.id), ty)
            }
            DeclKind::Frame => Err(Some(
                Diagnostic::new(Code::Type, format!("`{}` is a frame, not a value", id.name))
                    .primary(span, "use one of its axes or give a vector in it")
                    .note(format!(
                        "write `{0}.e1`, `{0}.e2`, `{0}.e3`, or `[x, y, z] in {0}`",
                        id.name
                    )),
            )),
            other => Err(Some(
                Diagnostic::new(
                    Code::Type,
                    format!("`{}` is a {}, not a value", id.name, other.describe()),
                )
                .primary(span, "expected a number, a vector or a matrix"),
            )),
        }
    }

    pub(super) fn binary(&mut self, op: ast::BinOp, l: Expr, r: Expr, span: Span) -> CResult<Expr> {
        use ast::BinOp::*;
        let err = |code: Code, msg: String, l: &Expr, r: &Expr| -> CResult<Expr> {
            Err(Some(
                Diagnostic::new(code, msg)
                    .primary(r.span, format!("this is {}", r.ty))
                    .secondary(l.span, format!("this is {}", l.ty)),
            ))
        };
        let ty = match op {
            Add | Sub => {
                if l.ty != r.ty {
                    let code = if std::mem::discriminant(&l.ty) == std::mem::discriminant(&r.ty) {
                        Code::Dimension
                    } else {
                        Code::Type
                    };
                    let verb = if op == Add { "add" } else { "subtract" };
                    return err(code, format!("cannot {verb} {} and {}", l.ty, r.ty), &l, &r);
                }
                l.ty
            }
            Mul => {
                let d = l.ty.dim().mul(r.ty.dim());
                match (l.ty, r.ty) {
                    (Ty::Scalar(_), t) | (t, Ty::Scalar(_)) => t.with_dim(d),
                    (Ty::Matrix(_), Ty::Vector(_)) => Ty::Vector(d),
                    (Ty::Matrix(_), Ty::Matrix(_)) => Ty::Matrix(d),
                    _ => {
                        return Err(Some(
                            Diagnostic::new(
                                Code::Type,
                                format!("cannot multiply {} by {}", l.ty, r.ty),
                            )
                            .primary(span, "use `dot(u, v)` or `cross(u, v)` for vectors"),
                        ));
                    }
                }
            }
            Div => match r.ty {
                Ty::Scalar(rd) => l.ty.with_dim(l.ty.dim().div(rd)),
                _ => return err(Code::Type, format!("cannot divide by {}", r.ty), &l, &r),
            },
            Pow => {
                let (Ty::Scalar(base), Ty::Scalar(exp)) = (l.ty, r.ty) else {
                    return err(Code::Type, "`^` needs two scalars".to_string(), &l, &r);
                };
                if !exp.is_none() {
                    return Err(Some(
                        Diagnostic::new(
                            Code::Dimension,
                            format!("an exponent must be in 1, but this is in {exp}"),
                        )
                        .primary(r.span, "not dimensionless"),
                    ));
                }
                if base.is_none() {
                    Ty::Scalar(Dim::NONE)
                } else {
                    match ir_const(&r).and_then(|p| base.powf(p)) {
                        Some(d) => Ty::Scalar(d),
                        None => {
                            return Err(Some(
                                Diagnostic::new(
                                    Code::Dimension,
                                    format!("a quantity in {base} can only be raised to a constant whole or half power"),
                                )
                                .primary(r.span, "this exponent is not such a constant"),
                            ));
                        }
                    }
                }
            }
        };
        if !ty.dim().in_range() {
            return Err(Some(out_of_range(ty.dim(), span)));
        }
        let (l, r) = (Box::new(l), Box::new(r));
        let kind = match op {
            Add => ExprKind::Add(l, r),
            Sub => ExprKind::Sub(l, r),
            Mul => ExprKind::Mul(l, r),
            Div => ExprKind::Div(l, r),
            Pow => ExprKind::Pow(l, r),
        };
        Ok(Expr { kind, ty, span })
    }
}

/// The error for a dimension past the exponents the language carries (shown unless
/// its exponents saturated, where it would show the wrong one).
pub(super) fn out_of_range(dim: Dim, span: crate::span::Span) -> Diagnostic {
    let shown = if dim.raw().iter().any(|e| e.unsigned_abs() >= 127) {
        String::new()
    } else {
        format!(" ({dim})")
    };
    Diagnostic::new(
        Code::Dimension,
        format!(
            "this quantity's dimension{shown} has an exponent past ±{}",
            Dim::MAX_EXPONENT
        ),
    )
    .primary(span, "no physical quantity has such a dimension")
}
