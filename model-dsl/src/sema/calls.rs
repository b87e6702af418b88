//! The check of calls: of a `let` with arguments, of a runtime function, of `sum`
//! over a family, and of the built-in functions.

use super::CResult;
use super::Scope;
use super::check::Checker;
use super::ir_util::{adopt_zero, is_zero, unit_dim_quiet};
use super::names::{Decl, DeclKind};
use crate::ast::ItemKind;
use crate::ast::{self, ExprKind as A};
use crate::diag::closest;
use crate::diag::{Code, Diagnostic};
use crate::ir::*;
use crate::span::Span;
use crate::units::Dim;
use std::ops::{Div, Mul};

impl<'a> Checker<'a> {
    pub(super) fn call(
        &mut self,
        func: &ast::Ident,
        args: &[ast::Expr],
        span: Span,
        scope: Scope,
    ) -> CResult<Expr> {
        let arity = |n: usize, expected: &str| -> Option<Diagnostic> {
            Some(
                Diagnostic::new(
                    Code::Arity,
                    format!("`{}` takes {expected}, not {n}", func.name),
                )
                .primary(span, "wrong number of arguments"),
            )
        };
        if func.name == "der" {
            if args.is_empty() || args.len() > 2 {
                return Err(arity(args.len(), "one or two arguments"));
            }
            let v = self.expr(&args[0], scope)?;
            let order = match args.get(1) {
                None => 1,
                Some(n) => match n.kind {
                    A::Num { value, unit: None }
                        if value.fract() == 0.0 && (1.0..=4.0).contains(&value) =>
                    {
                        value as u32
                    }
                    _ => {
                        return Err(Some(
                            Diagnostic::new(
                                Code::Type,
                                "the order of `der` is a whole number from 1 to 4",
                            )
                            .primary(n.span, "expected 1, 2, 3 or 4"),
                        ));
                    }
                },
            };
            let ty = v.ty.with_dim(v.ty.dim().div(Dim::TIME.powi(order as i32)));
            return Ok(Expr {
                kind: ExprKind::Der(Box::new(v), order),
                ty,
                span,
            });
        }
        if func.name == "sum" {
            return self.sum(func, args, span, scope);
        }
        if func.name == "omega" {
            if args.len() != 1 {
                return Err(arity(args.len(), "one body"));
            }
            let body = match &args[0].kind {
                A::Name(id) => self.body_ref(id, scope),
                _ => None,
            };
            let Some(body) = body else {
                return Err(Some(
                    Diagnostic::new(Code::Type, "`omega` takes the name of a body or `case`")
                        .primary(args[0].span, "expected a body"),
                ));
            };
            return Ok(Expr {
                kind: ExprKind::BodyOmega(body),
                ty: Ty::Vector(Dim::NONE.div(Dim::TIME)),
                span,
            });
        }
        if (func.name == "force" || func.name == "moment") && args.len() == 1 {
            if let A::Name(id) = &args[0].kind
                && let Ok(decl) = self.lookup_decl(id, scope)
                && decl.kind == DeclKind::Joint
            {
                let newton = Dim::MASS * Dim::LENGTH / Dim::TIME.powi(2);
                let (kind, dim) = if func.name == "force" {
                    (ExprKind::JointForce(decl.id), newton)
                } else {
                    (ExprKind::JointMoment(decl.id), newton * Dim::LENGTH)
                };
                return Ok(Expr {
                    kind,
                    ty: Ty::Vector(dim),
                    span,
                });
            }
            return Err(Some(
                Diagnostic::new(
                    Code::Type,
                    format!("`{}` takes the name of a joint", func.name),
                )
                .primary(args[0].span, "not a joint"),
            ));
        }
        if let Some(b) = Builtin::lookup(&func.name) {
            let mut vals = Vec::new();
            for a in args {
                vals.push(self.expr(a, scope)?);
            }
            return self.builtin(b, func, vals, span);
        }
        match self.lookup_decl(func, scope) {
            Ok(decl) if decl.kind == DeclKind::Let => {
                let d = self.names.by_name[&func.name];
                let ty = match self.let_ty.get(&d) {
                    Some(Ok(ty)) => *ty,
                    _ => return Err(None),
                };
                let params: Vec<(String, Dim)> = self.lets[decl.id]
                    .as_ref()
                    .map(|l| l.args.clone())
                    .unwrap_or_default();
                if params.is_empty() {
                    return Err(Some(
                        Diagnostic::new(Code::Arity, format!("`{}` is not a function", func.name))
                            .primary(span, "remove the arguments")
                            .secondary(decl.name_span, "declared here without arguments"),
                    ));
                }
                if params.len() != args.len() {
                    return Err(arity(args.len(), &format!("{} argument(s)", params.len())));
                }
                let mut vals = Vec::new();
                for (a, (pname, pdim)) in args.iter().zip(&params) {
                    let v = self.expr(a, scope)?;
                    if v.ty != Ty::Scalar(*pdim) {
                        return Err(Some(
                            Diagnostic::new(
                                Code::Dimension,
                                format!("argument `{pname}` of `{}` is a scalar in {pdim}, but this is {}", func.name, v.ty),
                            )
                            .primary(v.span, format!("this is {}", v.ty)),
                        ));
                    }
                    vals.push(v);
                }
                Ok(Expr {
                    kind: ExprKind::Call(decl.id, vals),
                    ty,
                    span,
                })
            }
            Ok(decl) if decl.kind == DeclKind::Extern => {
                self.extern_call(decl, func, args, span, scope)
            }
            Ok(decl) => Err(Some(
                Diagnostic::new(
                    Code::Type,
                    format!(
                        "`{}` is a {}, not a function",
                        func.name,
                        decl.kind.describe()
                    ),
                )
                .primary(func.span, "not a function"),
            )),
            Err(Some(_)) => {
                let candidates = Builtin::NAMES.iter().copied().chain(
                    self.names
                        .by_name
                        .iter()
                        .filter(|&(_, &d)| {
                            d != usize::MAX && self.names.decls[d].kind == DeclKind::Let
                        })
                        .map(|(n, _)| n.as_str()),
                );
                let mut d = Diagnostic::new(
                    Code::UnknownName,
                    format!("unknown function `{}`", func.name),
                )
                .primary(func.span, "not a built-in or declared function");
                if let Some(h) = closest(&func.name, candidates) {
                    d = d.note(format!("did you mean `{h}`?"));
                }
                Err(Some(d))
            }
            Err(None) => Err(None),
        }
    }

    pub(super) fn extern_call(
        &mut self,
        decl: Decl<'a>,
        func: &ast::Ident,
        args: &[ast::Expr],
        span: Span,
        scope: Scope,
    ) -> CResult<Expr> {
        let ItemKind::Extern {
            args: params, unit, ..
        } = &decl.item.kind
        else {
            unreachable!()
        };
        if params.len() != args.len() {
            return Err(Some(
                Diagnostic::new(
                    Code::Arity,
                    format!(
                        "`{}` takes {} argument(s), not {}",
                        func.name,
                        params.len(),
                        args.len()
                    ),
                )
                .primary(span, "wrong number of arguments"),
            ));
        }
        let dim = unit_dim_quiet(unit).ok_or(None)?;
        let mut vals = Vec::new();
        for (a, (pname, punit)) in args.iter().zip(params) {
            let v = self.expr(a, scope)?;
            let pdim = unit_dim_quiet(punit).ok_or(None)?;
            if v.ty != Ty::Scalar(pdim) && !is_zero(&v) {
                return Err(Some(
                    Diagnostic::new(
                        Code::Dimension,
                        format!(
                            "argument `{}` of `{}` is a scalar in {pdim}, but this is {}",
                            pname.name, func.name, v.ty
                        ),
                    )
                    .primary(v.span, format!("this is {}", v.ty)),
                ));
            }
            vals.push(v);
        }
        Ok(Expr {
            kind: ExprKind::Extern(decl.id, vals),
            ty: Ty::Scalar(dim),
            span,
        })
    }

    /// `sum(x)`: outside a family, the sum over its members of a family quantity.
    pub(super) fn sum(
        &mut self,
        func: &ast::Ident,
        args: &[ast::Expr],
        span: Span,
        scope: Scope,
    ) -> CResult<Expr> {
        let [arg] = args else {
            return Err(Some(
                Diagnostic::new(
                    Code::Arity,
                    format!("`sum` takes one argument, not {}", args.len()),
                )
                .primary(span, "wrong number of arguments"),
            ));
        };
        let misplaced = |msg: &str, at: Span| {
            Err(Some(
                Diagnostic::new(Code::Misplaced, format!("`{}` {msg}", func.name))
                    .primary(at, "here")
                    .note("write `sum(x)` outside the family, where `x` is a quantity or state declared inside it"),
            ))
        };
        if scope.family.is_some() {
            return misplaced("sums over a family from outside it", span);
        }
        let A::Name(id) = &arg.kind else {
            return misplaced("takes the name of a family quantity", arg.span);
        };
        let Some(&d) = self.names.by_name.get(&id.name) else {
            return Err(Some(self.unknown(id, scope)));
        };
        let family = match self.names.decls.get(d) {
            Some(decl) if matches!(decl.kind, DeclKind::Let | DeclKind::State) => match decl.family
            {
                Some(f) => f,
                None => return misplaced("sums a family quantity, and this is not one", id.span),
            },
            _ => return misplaced("sums a quantity or state", id.span),
        };
        let inner = self.expr(
            arg,
            Scope {
                family: Some(family),
                args: &[],
            },
        )?;
        if matches!(inner.ty, Ty::Matrix(_)) {
            return misplaced("sums scalars and vectors", arg.span);
        }
        let ty = inner.ty;
        Ok(Expr {
            kind: ExprKind::Sum(family, Box::new(inner)),
            ty,
            span,
        })
    }

    pub(super) fn builtin(
        &mut self,
        b: Builtin,
        func: &ast::Ident,
        mut vals: Vec<Expr>,
        span: Span,
    ) -> CResult<Expr> {
        use Builtin::*;
        let n = vals.len();
        if matches!(b, Atan2 | Min | Max | Diag)
            && let Some(ty) = vals.iter().find(|v| !is_zero(v)).map(|v| v.ty)
        {
            for v in vals.iter_mut() {
                adopt_zero(v, ty);
            }
        }
        let expected = match b {
            Atan2 | Min | Max | Dot | Cross => 2,
            Diag => 3,
            _ => 1,
        };
        if n != expected {
            return Err(Some(
                Diagnostic::new(
                    Code::Arity,
                    format!("`{}` takes {expected} argument(s), not {n}", func.name),
                )
                .primary(span, "wrong number of arguments"),
            ));
        }
        let bad = |v: &Expr, what: &str| -> CResult<Expr> {
            let code = if what.contains(" in ") {
                Code::Dimension
            } else {
                Code::Type
            };
            Err(Some(
                Diagnostic::new(code, format!("`{}` needs {what}", func.name))
                    .primary(v.span, format!("this is {}", v.ty)),
            ))
        };
        let ty = match b {
            Sin | Cos | Tan | Asin | Acos | Atan | Exp | Ln => match vals[0].ty {
                Ty::Scalar(d) if d.is_none() => Ty::Scalar(Dim::NONE),
                _ => return bad(&vals[0], "a scalar in 1 (an angle or a ratio)"),
            },
            Sqrt => match vals[0].ty {
                Ty::Scalar(d) => match d.powf(0.5) {
                    Some(h) => Ty::Scalar(h),
                    None => return bad(&vals[0], "a scalar in a dimension that has a square root"),
                },
                _ => return bad(&vals[0], "a scalar"),
            },
            Abs => match vals[0].ty {
                Ty::Scalar(d) => Ty::Scalar(d),
                _ => return bad(&vals[0], "a scalar"),
            },
            Sign => match vals[0].ty {
                Ty::Scalar(_) => Ty::Scalar(Dim::NONE),
                _ => return bad(&vals[0], "a scalar"),
            },
            Atan2 | Min | Max => match (vals[0].ty, vals[1].ty) {
                (Ty::Scalar(a), Ty::Scalar(c)) if a == c => {
                    Ty::Scalar(if b == Atan2 { Dim::NONE } else { a })
                }
                (Ty::Scalar(a), _) => {
                    return bad(
                        &vals[1],
                        &format!("two scalars in one dimension (the first is in {a})"),
                    );
                }
                _ => return bad(&vals[0], "two scalars"),
            },
            Dot | Cross => match (vals[0].ty, vals[1].ty) {
                (Ty::Vector(a), Ty::Vector(c)) => {
                    if b == Dot {
                        Ty::Scalar(a.mul(c))
                    } else {
                        Ty::Vector(a.mul(c))
                    }
                }
                (Ty::Vector(_), _) => return bad(&vals[1], "two vectors"),
                _ => return bad(&vals[0], "two vectors"),
            },
            Norm => match vals[0].ty {
                Ty::Vector(d) => Ty::Scalar(d),
                _ => return bad(&vals[0], "a vector"),
            },
            Unit => match vals[0].ty {
                Ty::Vector(_) => Ty::Vector(Dim::NONE),
                _ => return bad(&vals[0], "a vector"),
            },
            Diag => {
                let d = match vals[0].ty {
                    Ty::Scalar(d) => d,
                    _ => return bad(&vals[0], "three scalars"),
                };
                for v in &vals[1..] {
                    if v.ty != Ty::Scalar(d) {
                        return bad(
                            v,
                            &format!("three scalars in one dimension (the first is in {d})"),
                        );
                    }
                }
                Ty::Matrix(d)
            }
            Transpose => match vals[0].ty {
                Ty::Matrix(d) => Ty::Matrix(d),
                _ => return bad(&vals[0], "a matrix"),
            },
        };
        Ok(Expr {
            kind: ExprKind::Builtin(b, vals),
            ty,
            span,
        })
    }
}
