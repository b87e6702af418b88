//! The third pass: every declaration's types and dimensions checked, in the order
//! the second pass found, into the [`Model`]. The checker's own state is the types
//! of what it has checked; the names are the first pass's.

use super::ir_util::{drives_ok, has_units, non_param_use};
use super::names::{Decl, DeclKind, Names};
use super::order::Order;
use super::{GLOBAL, Scope};
use crate::ast::{self, ItemKind};
use crate::diag::{Code, Diagnostic};
use crate::ir::*;
use crate::span::{Source, Span};
use crate::units::Dim;
use std::collections::BTreeMap;

/// What pass 3 checks besides the parameters and definitions, kind by kind.
#[derive(Default)]
pub(super) struct Items {
    pub(super) coords: Vec<Coord>,
    pub(super) states: Vec<State>,
    pub(super) externs: Vec<Extern>,
    pub(super) bodies: Vec<Body>,
    pub(super) joints: Vec<Joint>,
    pub(super) assumptions: Vec<Assume>,
    pub(super) loads: Vec<Load>,
    pub(super) outputs: Vec<Output>,
    pub(super) closures: Vec<Closure>,
    pub(super) requires: Vec<Require>,
}

/// The checker: the names of pass 1, and the types found so far.
pub(super) struct Checker<'a> {
    pub(super) names: &'a Names<'a>,
    pub(super) diags: Vec<Diagnostic>,
    /// The checked value type of each let, frame and derived parameter, once known;
    /// `Err(())` marks one that failed, so that its users report nothing more.
    pub(super) let_ty: BTreeMap<usize, Result<Ty, ()>>,
    /// Declarations whose errors are reported: their users report nothing more.
    pub(super) poisoned: Vec<bool>,
    pub(super) params: Vec<Param>,
    pub(super) lets: Vec<Option<Let>>,
    pub(super) frames: Vec<Option<Frame>>,
}

impl<'a> Checker<'a> {
    /// A checker of `names`, with the definitions' order and poison of pass 2.
    pub(super) fn new(names: &'a Names<'a>, order: &Order) -> Checker<'a> {
        Checker {
            names,
            diags: Vec::new(),
            let_ty: BTreeMap::new(),
            poisoned: order.poisoned.clone(),
            params: Vec::new(),
            lets: vec![None; names.count(DeclKind::Let)],
            frames: vec![None; names.count(DeclKind::Frame)],
        }
    }

    /// Pass 3: the parameters, then the definitions in `order`, then every other
    /// declaration, into the model.
    pub(super) fn check_all(&mut self, source: Source, order: &[usize]) -> Model {
        self.check_params();
        self.check_definitions(order);
        let families = self.check_families();
        let mut items = Items::default();
        for d in 0..self.names.decls.len() {
            self.check_item(d, &mut items);
        }
        let gravity = self.check_gravity();
        let sources = self.check_sources(
            &items.bodies,
            &items.joints,
            &items.loads,
            gravity.is_some(),
        );
        Model {
            source,
            params: std::mem::take(&mut self.params),
            coords: items.coords,
            states: items.states,
            externs: items.externs,
            families,
            lets: std::mem::take(&mut self.lets)
                .into_iter()
                .flatten()
                .collect(),
            frames: std::mem::take(&mut self.frames)
                .into_iter()
                .flatten()
                .collect(),
            bodies: items.bodies,
            joints: items.joints,
            assumptions: items.assumptions,
            loads: items.loads,
            gravity,
            sources,
            outputs: items.outputs,
            closures: items.closures,
            requires: items.requires,
        }
    }

    /// Every base parameter: its unit, default and bound.
    fn check_params(&mut self) {
        // Base parameters, in declaration order; derived ones are appended as checked.
        let n_params = self
            .names
            .decls
            .iter()
            .filter(|d| matches!(d.kind, DeclKind::Param | DeclKind::Derived))
            .count();
        let mut params: Vec<Option<Param>> = vec![None; n_params];
        for d in 0..self.names.decls.len() {
            let decl = self.names.decls[d];
            if let ItemKind::Param {
                name,
                unit,
                bound,
                default,
            } = &decl.item.kind
            {
                let Ok(unit_value) = self.unit(unit) else {
                    self.poisoned[d] = true;
                    continue;
                };
                // A default written without units is in the parameter's own unit.
                let default = default.as_ref().and_then(|e| {
                    let (dim, scale) = if has_units(e) {
                        (unit_value.dim, 1.0)
                    } else {
                        (Dim::NONE, unit_value.scale)
                    };
                    match self.constant(e, dim, &format!("the default of `{}`", name.name)) {
                        Ok(v) if scale == 1.0 => Some(v),
                        Ok(v) => Some(unit_value.to_si(v)),
                        Err(()) => None,
                    }
                });
                let lower = bound.as_ref().and_then(|(op, e)| {
                    let (dim, scale) = if has_units(e) {
                        (unit_value.dim, 1.0)
                    } else {
                        (Dim::NONE, unit_value.scale)
                    };
                    let v = self
                        .constant(e, dim, &format!("the bound of `{}`", name.name))
                        .ok()?;
                    let v = if scale == 1.0 { v } else { unit_value.to_si(v) };
                    Some((v, *op == ast::CmpOp::Gt))
                });
                if let (Some((lo, strict)), Some(d)) = (lower, default)
                    && (d < lo || (strict && d == lo))
                {
                    self.diags.push(
                        Diagnostic::new(
                            Code::Misplaced,
                            format!("the default of `{}` breaks its own bound", name.name),
                        )
                        .primary(
                            decl.item.span,
                            format!("{d} is not {} {lo}", if strict { ">" } else { ">=" }),
                        ),
                    );
                }
                params[decl.id] = Some(Param {
                    name: name.name.clone(),
                    dim: unit_value.dim,
                    unit: crate::printer::unit_text(unit),
                    default,
                    lower,
                    derived: None,
                    family: decl.family,
                    doc: decl.item.doc.clone(),
                    span: decl.item.span,
                });
            }
        }
        self.params = params
            .iter()
            .map(|p| {
                p.clone().unwrap_or(Param {
                    name: String::new(),
                    dim: Dim::NONE,
                    unit: String::new(),
                    default: None,
                    lower: None,
                    derived: None,
                    family: None,
                    doc: None,
                    span: Span::default(),
                })
            })
            .collect();
    }

    /// The lets, frames and derived parameters, each after what it uses.
    fn check_definitions(&mut self, order: &[usize]) {
        for &d in order {
            if self.poisoned[d] {
                self.let_ty.insert(d, Err(()));
                continue;
            }
            let ok = self.check_definition(d);
            if !ok {
                self.poisoned[d] = true;
            }
            self.let_ty.insert(d, Err(()));
            if ok {
                let ty = self.definition_ty(d);
                self.let_ty.insert(d, Ok(ty));
            }
        }
    }

    /// One declaration other than a parameter or a definition, checked into `items`.
    fn check_item(&mut self, d: usize, items: &mut Items) {
        let decl = self.names.decls[d];
        let scope = Scope {
            family: decl.family,
            args: &[],
        };
        let doc = decl.item.doc.clone();
        let span = decl.item.span;
        match &decl.item.kind {
            ItemKind::Coord { name, unit, range } => {
                if let Some(c) = self.check_coord(name, unit, range, doc, span) {
                    items.coords.push(c);
                }
            }
            ItemKind::State {
                name,
                unit,
                init,
                rate,
            } => {
                if let Some(st) = self.check_state(name, unit, init, rate, scope, doc, span) {
                    items.states.push(st);
                }
            }
            ItemKind::Extern { .. } => self.check_extern(decl, items),
            ItemKind::Body { name, fields } => {
                if let Some(b) = self.check_body(name, fields, scope, doc, span) {
                    items.bodies.push(b);
                }
            }
            ItemKind::Joint { .. } => self.check_joint_item(decl, items),
            ItemKind::Assume {
                name,
                body,
                force,
                moment,
            } => {
                if let Some(a) = self.check_assume(name, body, force, moment, scope, doc, span) {
                    items.assumptions.push(a);
                }
            }
            ItemKind::Load {
                name,
                body,
                at,
                fields,
            } => {
                if let Some(l) = self.check_load(name, body, at, fields, scope, doc, span) {
                    items.loads.push(l);
                }
            }
            ItemKind::Output { .. } => self.check_output(decl, items),
            ItemKind::Closure { .. } => self.check_closure(decl, items),
            ItemKind::Require { .. } => self.check_require(decl, items),
            _ => {}
        }
    }

    /// One `extern` declaration, checked into `items`.
    fn check_extern(&mut self, decl: Decl<'a>, items: &mut Items) {
        let ItemKind::Extern { name, args, unit } = &decl.item.kind else {
            return;
        };
        let doc = decl.item.doc.clone();
        let span = decl.item.span;
        let mut dims = Vec::new();
        let mut ok = true;
        for (a, u) in args {
            match self.unit(u) {
                Ok(u) => dims.push((a.name.clone(), u.dim)),
                Err(()) => ok = false,
            }
        }
        if let (true, Ok(u)) = (ok, self.unit(unit)) {
            items.externs.push(Extern {
                name: name.name.clone(),
                args: dims,
                dim: u.dim,
                doc,
                span,
            });
        }
    }

    /// One `joint` declaration, checked into `items`.
    fn check_joint_item(&mut self, decl: Decl<'a>, items: &mut Items) {
        let ItemKind::Joint {
            name,
            from,
            to,
            at,
            force,
            moment,
            drives,
            friction,
        } = &decl.item.kind
        else {
            return;
        };
        let scope = Scope {
            family: decl.family,
            args: &[],
        };
        let doc = decl.item.doc.clone();
        let span = decl.item.span;
        let j = self.check_joint(name, from, to, at, force, moment, scope);
        let fr = self.check_friction(friction, scope);
        if let (Some((from, to, at, force, moment)), Some((ff, fm))) = (j, fr) {
            let drives = drives
                .as_ref()
                .and_then(|c| self.check_drives(name, c, &force, &moment));
            if drives.is_some() || drives_ok(&decl.item.kind) {
                items.joints.push(Joint {
                    name: name.name.clone(),
                    family: decl.family,
                    from,
                    to,
                    at,
                    force,
                    moment,
                    drives,
                    friction_force: ff,
                    friction_moment: fm,
                    doc,
                    span,
                });
            }
        }
    }

    /// One `output` declaration, checked into `items`.
    fn check_output(&mut self, decl: Decl<'a>, items: &mut Items) {
        let ItemKind::Output {
            name,
            case,
            unit,
            value,
        } = &decl.item.kind
        else {
            return;
        };
        let scope = Scope {
            family: decl.family,
            args: &[],
        };
        let doc = decl.item.doc.clone();
        let span = decl.item.span;
        let expected = match unit {
            Some(u) => match self.unit(u) {
                Ok(u) => Some(u.dim),
                Err(()) => return,
            },
            None => None,
        };
        if let Some(value) = self.expr_report(value, scope) {
            if let Some(dim) = expected
                && !self.expect_dim(&value, dim, "this output")
            {
                return;
            }
            if *case && (decl.family.is_some() || !matches!(value.ty, Ty::Scalar(_))) {
                self.diags.push(
                    Diagnostic::new(
                        Code::Misplaced,
                        format!(
                            "the case channel `{}` must be one scalar of the whole pump",
                            name.name
                        ),
                    )
                    .primary(span, "a case channel is a scalar output outside any family")
                    .note("write one output per component, outside the `for` block"),
                );
                return;
            }
            items.outputs.push(Output {
                name: name.name.clone(),
                family: decl.family,
                case: *case,
                value,
                doc,
                span,
            });
        }
    }

    /// One `closure` declaration, checked into `items`.
    fn check_closure(&mut self, decl: Decl<'a>, items: &mut Items) {
        let ItemKind::Closure { name, lhs, rhs } = &decl.item.kind else {
            return;
        };
        let scope = Scope {
            family: decl.family,
            args: &[],
        };
        let doc = decl.item.doc.clone();
        let span = decl.item.span;
        let (Some(l), Some(r)) = (self.expr_report(lhs, scope), self.expr_report(rhs, scope))
        else {
            return;
        };
        if self.same_ty(&l, &r, "the two sides of a closure") {
            items.closures.push(Closure {
                name: name.name.clone(),
                family: decl.family,
                lhs: l,
                rhs: r,
                doc,
                span,
            });
        }
    }

    /// One `require` declaration, checked into `items`.
    fn check_require(&mut self, decl: Decl<'a>, items: &mut Items) {
        let ItemKind::Require {
            name,
            lhs,
            op,
            rhs,
            blame,
        } = &decl.item.kind
        else {
            return;
        };
        let scope = Scope {
            family: decl.family,
            args: &[],
        };
        let doc = decl.item.doc.clone();
        let span = decl.item.span;
        let (Some(l), Some(r)) = (self.expr_report(lhs, scope), self.expr_report(rhs, scope))
        else {
            return;
        };
        let mut ok = self.expect_scalar(&l) && self.expect_scalar(&r);
        ok = ok && self.same_ty(&l, &r, "the two sides of a requirement");
        let mut blamed = Vec::new();
        for b in blame {
            match self
                .names
                .by_name
                .get(&b.name)
                .map(|&t| (t, self.names.decls.get(t)))
            {
                Some((_, Some(decl)))
                    if matches!(decl.kind, DeclKind::Param | DeclKind::Derived) =>
                {
                    blamed.push(decl.id)
                }
                _ => {
                    ok = false;
                    self.diags.push(
                        Diagnostic::new(
                            Code::UnknownName,
                            format!("`{}` is not a parameter", b.name),
                        )
                        .primary(b.span, "a requirement blames parameters"),
                    );
                }
            }
        }
        if ok {
            items.requires.push(Require {
                name: name.name.clone(),
                family: decl.family,
                lhs: l,
                op: *op,
                rhs: r,
                blame: blamed,
                doc,
                span,
            });
        }
    }

    pub(super) fn definition_ty(&self, d: usize) -> Ty {
        let decl = self.names.decls[d];
        match decl.kind {
            DeclKind::Let => self.lets[decl.id]
                .as_ref()
                .map_or(Ty::Scalar(Dim::NONE), |l| l.value.ty),
            DeclKind::Derived => Ty::Scalar(self.params[decl.id].dim),
            _ => Ty::Scalar(Dim::NONE),
        }
    }

    /// Checks one let, frame or derived parameter; false if it has an error.
    pub(super) fn check_definition(&mut self, d: usize) -> bool {
        let decl = self.names.decls[d];
        let scope = Scope {
            family: decl.family,
            args: &[],
        };
        match &decl.item.kind {
            ItemKind::Derived { name, unit, value } => {
                let Ok(unit) = self.unit(unit) else {
                    return false;
                };
                let Some(v) = self.expr_report(value, GLOBAL) else {
                    return false;
                };
                if !self.expect_scalar(&v)
                    || !self.expect_dim(&v, unit.dim, "this derived parameter")
                {
                    return false;
                }
                if let Some(span) = non_param_use(&v) {
                    self.diags.push(
                        Diagnostic::new(
                            Code::Misplaced,
                            format!(
                                "derived parameter `{}` must depend on parameters only",
                                name.name
                            ),
                        )
                        .primary(span, "this is not a parameter"),
                    );
                    return false;
                }
                self.params[decl.id] = Param {
                    name: name.name.clone(),
                    dim: unit.dim,
                    unit: crate::printer::unit_text(match &decl.item.kind {
                        ItemKind::Derived { unit, .. } => unit,
                        _ => unreachable!(),
                    }),
                    default: None,
                    lower: None,
                    derived: Some(v),
                    family: None,
                    doc: decl.item.doc.clone(),
                    span: decl.item.span,
                };
                true
            }
            ItemKind::Let {
                name,
                args,
                unit,
                value,
            } => {
                let mut arg_dims = Vec::new();
                for (a, u) in args {
                    let Ok(u) = self.unit(u) else {
                        return false;
                    };
                    arg_dims.push((a.name.clone(), u.dim));
                }
                let scope = Scope {
                    family: decl.family,
                    args: &arg_dims,
                };
                let Some(v) = self.expr_report(value, scope) else {
                    return false;
                };
                if let Some(u) = unit {
                    let Ok(u) = self.unit(u) else {
                        return false;
                    };
                    if !self.expect_dim(&v, u.dim, &format!("`{}`", name.name)) {
                        return false;
                    }
                }
                self.lets[decl.id] = Some(Let {
                    name: name.name.clone(),
                    family: decl.family,
                    args: arg_dims,
                    value: v,
                    doc: decl.item.doc.clone(),
                    span: decl.item.span,
                });
                true
            }
            ItemKind::Frame { name, def } => {
                let def = match def {
                    ast::FrameDef::Chain { factors, parent } => {
                        let Some(parent) = self.frame_ref(parent, scope) else {
                            return false;
                        };
                        let mut fs = Vec::new();
                        for (axis, angle) in factors {
                            let Some(a) = self.expr_report(angle, scope) else {
                                return false;
                            };
                            if !self.expect_scalar(&a)
                                || !self.expect_dim(&a, Dim::NONE, "a rotation angle")
                            {
                                return false;
                            }
                            fs.push((*axis, a));
                        }
                        FrameDef::Chain {
                            factors: fs,
                            parent,
                        }
                    }
                    ast::FrameDef::Rows(rows) => {
                        if rows.len() != 3 {
                            self.diags.push(
                                Diagnostic::new(Code::Arity, "`rows` takes three axes")
                                    .primary(decl.item.span, format!("{} given", rows.len())),
                            );
                            return false;
                        }
                        let mut out = Vec::new();
                        for r in rows {
                            let Some(v) = self.expr_report(r, scope) else {
                                return false;
                            };
                            if !self.expect_vector(&v)
                                || !self.expect_dim(&v, Dim::NONE, "a frame axis")
                            {
                                return false;
                            }
                            out.push(v);
                        }
                        let [a, b, c]: [Expr; 3] = out.try_into().expect("three rows");
                        FrameDef::Rows([a, b, c])
                    }
                };
                self.frames[decl.id] = Some(Frame {
                    name: name.name.clone(),
                    family: decl.family,
                    def,
                    doc: decl.item.doc.clone(),
                    span: decl.item.span,
                });
                true
            }
            _ => true,
        }
    }
}
