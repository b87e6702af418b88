//! The checks of each kind of item: families, coordinates, states, bodies, joints and
//! their friction and drives, assumptions, loads, gravity, and the fields of an item
//! written as a block.

use super::check::Checker;
use super::ir_util::list_names;
use super::ir_util::{const_expr, non_param_use};
use super::names::DeclKind;
use super::{GLOBAL, Scope};
use crate::ast;
use crate::ast::{ExprKind as A, ItemKind};
use crate::diag::{Code, Diagnostic, closest};
use crate::ir::*;
use crate::span::Span;
use crate::units::Dim;
use std::collections::BTreeMap;
use std::ops::{Div, Mul};

impl Checker<'_> {
    pub(super) fn check_families(&mut self) -> Vec<Family> {
        let mut out = Vec::new();
        for k in 0..self.names.families.len() {
            let (item, index) = self.names.families[k];
            let ItemKind::For { lo, hi, .. } = &item.kind else {
                continue;
            };
            let lo = self.bound(lo);
            let hi = self.bound(hi);
            out.push(Family {
                index: index.name.clone(),
                lo: lo.unwrap_or_else(|| const_expr(1.0, item.span)),
                hi: hi.unwrap_or_else(|| const_expr(1.0, item.span)),
                span: item.span,
            });
        }
        out
    }

    /// A family bound or coordinate range end: a dimensioned function of parameters.
    pub(super) fn bound(&mut self, e: &ast::Expr) -> Option<Expr> {
        let v = self.expr_report(e, GLOBAL)?;
        if !self.expect_scalar(&v) {
            return None;
        }
        if let Some(span) = non_param_use(&v) {
            self.diags.push(
                Diagnostic::new(Code::Misplaced, "a bound must depend on parameters only")
                    .primary(span, "this is not a parameter"),
            );
            return None;
        }
        Some(v)
    }

    pub(super) fn check_coord(
        &mut self,
        name: &ast::Ident,
        unit: &ast::UnitExpr,
        range: &ast::CoordRange,
        doc: Option<String>,
        span: Span,
    ) -> Option<Coord> {
        let unit = self.unit(unit).ok()?;
        let range = match range {
            ast::CoordRange::Interval(lo, hi) => {
                let lo = self.bound(lo)?;
                let hi = self.bound(hi)?;
                if !self.expect_dim(&lo, unit.dim, "the range of this coordinate")
                    || !self.expect_dim(&hi, unit.dim, "the range of this coordinate")
                {
                    return None;
                }
                CoordRange::Interval(lo, hi)
            }
            ast::CoordRange::Periodic(p) => {
                let p = self.bound(p)?;
                if !self.expect_dim(&p, unit.dim, "the period of this coordinate") {
                    return None;
                }
                CoordRange::Periodic(p)
            }
        };
        Some(Coord {
            name: name.name.clone(),
            dim: unit.dim,
            range,
            doc,
            span,
        })
    }

    /// A driving joint carries exactly one component, and drives a coordinate.
    pub(super) fn check_drives(
        &mut self,
        joint: &ast::Ident,
        coord: &ast::Ident,
        force: &[Expr],
        moment: &[Expr],
    ) -> Option<usize> {
        let decl = match self.lookup_decl(coord, GLOBAL) {
            Ok(d) if d.kind == DeclKind::Coord => d,
            Ok(d) => {
                self.diags.push(
                    Diagnostic::new(
                        Code::Type,
                        format!(
                            "`{}` is a {}, not a coordinate",
                            coord.name,
                            d.kind.describe()
                        ),
                    )
                    .primary(coord.span, "a joint drives a coordinate"),
                );
                return None;
            }
            Err(d) => {
                if let Some(d) = d {
                    self.diags.push(d);
                }
                return None;
            }
        };
        if force.len() + moment.len() != 1 {
            self.diags.push(
                Diagnostic::new(
                    Code::Misplaced,
                    format!(
                        "joint `{}` drives `{}` but carries {} components",
                        joint.name,
                        coord.name,
                        force.len() + moment.len()
                    ),
                )
                .primary(
                    joint.span,
                    "a driving joint carries exactly one component: the generalized force",
                ),
            );
            return None;
        }
        Some(decl.id)
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn check_assume(
        &mut self,
        name: &ast::Ident,
        body: &ast::Ident,
        force: &[ast::Expr],
        moment: &[ast::Expr],
        scope: Scope,
        doc: Option<String>,
        span: Span,
    ) -> Option<Assume> {
        let b = self.body_ref(body, scope)?;
        if b == BodyRef::Case {
            self.diags.push(
                Diagnostic::new(Code::Misplaced, "the case has no equations to leave out")
                    .primary(body.span, "name a moving body"),
            );
            return None;
        }
        let mut frame: Option<FrameRef> = None;
        let mut axes = |list: &[ast::Expr]| -> Option<Vec<usize>> {
            let mut out = Vec::new();
            for e in list {
                let v = self.expr_report(e, scope)?;
                match v.kind {
                    ExprKind::FrameAxis(f, k) if frame.is_none() || frame == Some(f) => {
                        frame = Some(f);
                        out.push(k);
                    }
                    _ => {
                        self.diags.push(
                            Diagnostic::new(
                                Code::Type,
                                "an assumption leaves out equations along the axes of one frame",
                            )
                            .primary(
                                e.span,
                                "expected an axis such as `A.e1`, of the same frame as the others",
                            ),
                        );
                        return None;
                    }
                }
            }
            Some(out)
        };
        let force = axes(force)?;
        let moment = axes(moment)?;
        Some(Assume {
            name: name.name.clone(),
            family: scope.family,
            body: b,
            frame: frame.unwrap_or(FrameRef::Inertial),
            force,
            moment,
            doc,
            span,
        })
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn check_state(
        &mut self,
        name: &ast::Ident,
        unit: &ast::UnitExpr,
        init: &ast::Expr,
        rate: &ast::Expr,
        scope: Scope,
        doc: Option<String>,
        span: Span,
    ) -> Option<State> {
        let unit = self.unit(unit).ok()?;
        let init = self.expr_report(init, scope);
        let rate = self.expr_report(rate, scope);
        let (init, rate) = (init?, rate?);
        let ok = self.expect_scalar(&init)
            & self.expect_dim(&init, unit.dim, "the initial value of this state")
            & self.expect_scalar(&rate)
            & self.expect_dim(&rate, unit.dim / Dim::TIME, "the rate of this state");
        if !ok {
            return None;
        }
        Some(State {
            name: name.name.clone(),
            family: scope.family,
            dim: unit.dim,
            init,
            rate,
            doc,
            span,
        })
    }

    pub(super) fn check_body(
        &mut self,
        name: &ast::Ident,
        fields: &[ast::Field],
        scope: Scope,
        doc: Option<String>,
        span: Span,
    ) -> Option<Body> {
        let known = ["frame", "mass", "cg", "inertia"];
        let fields = self.fields(fields, &known, &known, name, span)?;
        let frame = match &fields["frame"].kind {
            A::Name(id) => self.frame_ref(id, scope)?,
            _ => {
                self.diags.push(
                    Diagnostic::new(Code::Type, "a body's `frame` is the name of a frame")
                        .primary(fields["frame"].span, "expected a frame name"),
                );
                return None;
            }
        };
        let mass = self.expr_report(fields["mass"], scope);
        let cg = self.expr_report(fields["cg"], scope);
        let inertia = self.expr_report(fields["inertia"], scope);
        let (mass, cg, inertia) = (mass?, cg?, inertia?);
        let kg = Dim::MASS;
        let ok = self.expect_scalar(&mass)
            & self.expect_dim(&mass, kg, "a mass")
            & self.expect_vector(&cg)
            & self.expect_dim(&cg, Dim::LENGTH, "a position")
            & self.expect_matrix(&inertia)
            & self.expect_dim(&inertia, kg.mul(Dim::LENGTH.powi(2)), "an inertia tensor");
        ok.then(|| Body {
            name: name.name.clone(),
            family: scope.family,
            frame,
            mass,
            cg,
            inertia,
            doc,
            span,
        })
    }

    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    pub(super) fn check_joint(
        &mut self,
        name: &ast::Ident,
        from: &ast::Ident,
        to: &ast::Ident,
        at: &ast::Expr,
        force: &[ast::Expr],
        moment: &[ast::Expr],
        scope: Scope,
    ) -> Option<(BodyRef, BodyRef, Expr, Vec<Expr>, Vec<Expr>)> {
        let f = self.body_ref(from, scope);
        let t = self.body_ref(to, scope);
        let (f, t) = (f?, t?);
        if f == t {
            self.diags.push(
                Diagnostic::new(
                    Code::Misplaced,
                    format!("joint `{}` connects `{}` to itself", name.name, from.name),
                )
                .primary(to.span, "a joint connects two different bodies"),
            );
            return None;
        }
        let at = self.expr_report(at, scope)?;
        if !(self.expect_vector(&at) && self.expect_dim(&at, Dim::LENGTH, "a joint's position")) {
            return None;
        }
        if force.is_empty() && moment.is_empty() {
            self.diags.push(
                Diagnostic::new(
                    Code::Misplaced,
                    format!("joint `{}` carries no reaction", name.name),
                )
                .primary(
                    name.span,
                    "give at least one `force along` or `moment along`",
                ),
            );
            return None;
        }
        let mut dirs = |list: &[ast::Expr]| -> Option<Vec<Expr>> {
            let mut out = Vec::new();
            for e in list {
                let v = self.expr_report(e, scope)?;
                if !(self.expect_vector(&v)
                    && self.expect_dim(&v, Dim::NONE, "a reaction direction"))
                {
                    return None;
                }
                out.push(v);
            }
            if out.len() > 3 {
                self.diags.push(
                    Diagnostic::new(
                        Code::Arity,
                        "a joint carries at most three components of a reaction",
                    )
                    .primary(list[3].span, "one too many"),
                );
                return None;
            }
            Some(out)
        };
        let force = dirs(force)?;
        let moment = dirs(moment)?;
        Some((f, t, at, force, moment))
    }

    /// A joint's friction force and moment: vectors of force and of moment.
    pub(super) fn check_friction(
        &mut self,
        friction: &ast::Friction,
        scope: Scope,
    ) -> Option<(Option<Expr>, Option<Expr>)> {
        let newton = Dim::MASS.mul(Dim::LENGTH).div(Dim::TIME.powi(2));
        let mut get = |e: &Option<ast::Expr>, dim: Dim, what: &str| -> Result<Option<Expr>, ()> {
            match e {
                None => Ok(None),
                Some(e) => {
                    let v = self.expr_report(e, scope).ok_or(())?;
                    if self.expect_vector(&v) && self.expect_dim(&v, dim, what) {
                        Ok(Some(v))
                    } else {
                        Err(())
                    }
                }
            }
        };
        let f = get(&friction.force, newton, "a friction force");
        let m = get(
            &friction.moment,
            newton.mul(Dim::LENGTH),
            "a friction moment",
        );
        Some((f.ok()?, m.ok()?))
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn check_load(
        &mut self,
        name: &ast::Ident,
        body: &ast::Ident,
        at: &ast::Expr,
        fields: &[ast::Field],
        scope: Scope,
        doc: Option<String>,
        span: Span,
    ) -> Option<Load> {
        let b = self.body_ref(body, scope)?;
        let fields = self.fields(fields, &["force", "moment"], &[], name, span)?;
        let at = self.expr_report(at, scope)?;
        if !(self.expect_vector(&at) && self.expect_dim(&at, Dim::LENGTH, "a load's position")) {
            return None;
        }
        let newton = Dim::MASS.mul(Dim::LENGTH).div(Dim::TIME.powi(2));
        let mut get = |key: &str, dim: Dim, what: &str| -> Result<Option<Expr>, ()> {
            match fields.get(key) {
                None => Ok(None),
                Some(e) => {
                    let v = self.expr_report(e, scope).ok_or(())?;
                    if self.expect_vector(&v) && self.expect_dim(&v, dim, what) {
                        Ok(Some(v))
                    } else {
                        Err(())
                    }
                }
            }
        };
        let force = get("force", newton, "a force").ok()?;
        let moment = get("moment", newton.mul(Dim::LENGTH), "a moment").ok()?;
        Some(Load {
            name: name.name.clone(),
            family: scope.family,
            body: b,
            at,
            force,
            moment,
            doc,
            span,
        })
    }

    pub(super) fn check_gravity(&mut self) -> Option<Expr> {
        let mut found: Option<(Expr, Span)> = None;
        for (value, span) in self.names.gravity_items.clone() {
            if let Some((_, first)) = &found {
                self.diags.push(
                    Diagnostic::new(Code::Duplicate, "`gravity` is declared more than once")
                        .primary(span, "declared again here")
                        .secondary(*first, "first declared here"),
                );
                continue;
            }
            let v = self.expr_report(value, GLOBAL)?;
            let accel = Dim::LENGTH.div(Dim::TIME.powi(2));
            if self.expect_vector(&v) && self.expect_dim(&v, accel, "gravity") {
                found = Some((v, span));
            }
        }
        found.map(|(v, _)| v)
    }

    pub(super) fn fields<'f>(
        &mut self,
        fields: &'f [ast::Field],
        known: &[&str],
        required: &[&str],
        owner: &ast::Ident,
        span: Span,
    ) -> Option<BTreeMap<&'f str, &'f ast::Expr>> {
        let mut map: BTreeMap<&str, &ast::Expr> = BTreeMap::new();
        let mut ok = true;
        for f in fields {
            if !known.contains(&f.key.name.as_str()) {
                let hint = closest(&f.key.name, known.iter().copied());
                let mut d =
                    Diagnostic::new(Code::UnknownName, format!("unknown field `{}`", f.key.name))
                        .primary(f.key.span, format!("expected one of {}", list_names(known)));
                if let Some(h) = hint {
                    d = d.note(format!("did you mean `{h}`?"));
                }
                self.diags.push(d);
                ok = false;
            } else if map.insert(f.key.name.as_str(), &f.value).is_some() {
                self.diags.push(
                    Diagnostic::new(
                        Code::Duplicate,
                        format!("field `{}` is given twice", f.key.name),
                    )
                    .primary(f.key.span, "given again here"),
                );
                ok = false;
            }
        }
        // A misspelt field is reported once, not again as a missing one.
        let misspelt = !ok;
        for r in required.iter().filter(|_| !misspelt) {
            if !map.contains_key(r) {
                self.diags.push(
                    Diagnostic::new(Code::Misplaced, format!("`{}` has no `{r}`", owner.name))
                        .primary(span, format!("add `{r} = ...`")),
                );
                ok = false;
            }
        }
        ok.then_some(map)
    }
}
