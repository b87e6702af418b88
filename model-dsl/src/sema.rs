//! Semantic analysis: resolves names, orders definitions (reporting cycles), and checks
//! the type and dimension of every expression. Produces [`crate::ir::Model`].

use crate::ast::{self, ExprKind as A, ItemKind};
use crate::diag::{Code, Diagnostic, Diagnostics, closest};
use crate::ir::*;
use crate::span::{Source, Span};
use crate::units::{self, Dim, Unit};
use std::collections::BTreeMap;
use std::ops::{Div, Mul};

/// Names that the language itself defines.
const BUILTIN_NAMES: &[&str] = &["A", "case", "pi"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DeclKind {
    Param,
    Derived,
    Coord,
    State,
    Extern,
    Let,
    Frame,
    Body,
    Joint,
    Assume,
    Load,
    Output,
    Closure,
    Require,
}

impl DeclKind {
    fn describe(self) -> &'static str {
        match self {
            DeclKind::Param | DeclKind::Derived => "parameter",
            DeclKind::Coord => "coordinate",
            DeclKind::State => "state",
            DeclKind::Extern => "runtime function",
            DeclKind::Let => "quantity",
            DeclKind::Frame => "frame",
            DeclKind::Body => "body",
            DeclKind::Joint => "joint",
            DeclKind::Assume => "assumption",
            DeclKind::Load => "load",
            DeclKind::Output => "output",
            DeclKind::Closure => "closure",
            DeclKind::Require => "requirement",
        }
    }
}

/// One declared name: its kind, the id within that kind, its family and its item.
#[derive(Clone, Copy, Debug)]
struct Decl<'a> {
    kind: DeclKind,
    id: usize,
    family: Option<FamilyId>,
    name_span: Span,
    item: &'a ast::Item,
}

struct Checker<'a> {
    decls: Vec<Decl<'a>>,
    by_name: BTreeMap<String, usize>,
    families: Vec<(&'a ast::Item, &'a ast::Ident)>,
    gravity_items: Vec<(&'a ast::Expr, Span)>,
    source_items: Vec<&'a ast::Item>,
    output_names: BTreeMap<String, Span>,
    diags: Vec<Diagnostic>,
    /// The checked value type of each let, frame and derived parameter, once known;
    /// `Err(())` marks one that failed, so that its users report nothing more.
    let_ty: BTreeMap<usize, Result<Ty, ()>>,
    poisoned: Vec<bool>,
    params: Vec<Param>,
    lets: Vec<Option<Let>>,
    frames: Vec<Option<Frame>>,
}

/// The scope an expression is checked in.
#[derive(Clone, Copy)]
struct Scope<'s> {
    family: Option<FamilyId>,
    args: &'s [(String, Dim)],
}

const GLOBAL: Scope<'static> = Scope {
    family: None,
    args: &[],
};

type CResult<T> = Result<T, Option<Diagnostic>>;

pub fn check(source: Source, file: &ast::File) -> Result<Model, Diagnostics> {
    let mut c = Checker {
        decls: Vec::new(),
        by_name: BTreeMap::new(),
        families: Vec::new(),
        gravity_items: Vec::new(),
        source_items: Vec::new(),
        output_names: BTreeMap::new(),
        diags: Vec::new(),
        let_ty: BTreeMap::new(),
        poisoned: Vec::new(),
        params: Vec::new(),
        lets: Vec::new(),
        frames: Vec::new(),
    };
    let mut counts = [0usize; 14];
    for item in &file.items {
        c.collect(item, None, &mut counts);
    }
    c.poisoned = vec![false; c.decls.len()];
    c.lets = vec![None; counts[DeclKind::Let as usize]];
    c.frames = vec![None; counts[DeclKind::Frame as usize]];
    let order = c.order_definitions();
    let model = c.check_all(source, &order);
    if c.diags.is_empty() {
        Ok(model)
    } else {
        c.diags.sort_by_key(|d| d.primary_span().map(|s| s.start));
        Err(Diagnostics {
            diagnostics: c.diags,
        })
    }
}

fn item_name(item: &ast::Item) -> Option<(&ast::Ident, DeclKind)> {
    Some(match &item.kind {
        ItemKind::Param { name, .. } => (name, DeclKind::Param),
        ItemKind::Derived { name, .. } => (name, DeclKind::Derived),
        ItemKind::Coord { name, .. } => (name, DeclKind::Coord),
        ItemKind::State { name, .. } => (name, DeclKind::State),
        ItemKind::Extern { name, .. } => (name, DeclKind::Extern),
        ItemKind::Let { name, .. } => (name, DeclKind::Let),
        ItemKind::Frame { name, .. } => (name, DeclKind::Frame),
        ItemKind::Body { name, .. } => (name, DeclKind::Body),
        ItemKind::Joint { name, .. } => (name, DeclKind::Joint),
        ItemKind::Assume { name, .. } => (name, DeclKind::Assume),
        ItemKind::Load { name, .. } => (name, DeclKind::Load),
        ItemKind::Output { name, .. } => (name, DeclKind::Output),
        ItemKind::Closure { name, .. } => (name, DeclKind::Closure),
        ItemKind::Require { name, .. } => (name, DeclKind::Require),
        ItemKind::Gravity { .. } | ItemKind::Source { .. } | ItemKind::For { .. } => return None,
    })
}

impl<'a> Checker<'a> {
    // ---------------------------------------------------------------- declarations

    fn collect(&mut self, item: &'a ast::Item, family: Option<FamilyId>, counts: &mut [usize; 14]) {
        if let ItemKind::For {
            index,
            items,
            lo,
            hi,
        } = &item.kind
        {
            let bounds = |it: &ast::Item| match &it.kind {
                ItemKind::For { lo, hi, .. } => {
                    (crate::printer::expr_text(lo), crate::printer::expr_text(hi))
                }
                _ => (String::new(), String::new()),
            };
            let existing = self
                .families
                .iter()
                .position(|(_, ix)| ix.name == index.name);
            let f = match existing {
                Some(f) if bounds(self.families[f].0) == bounds(item) => f,
                Some(f) => {
                    self.diags.push(
                        Diagnostic::new(
                            Code::Duplicate,
                            format!(
                                "the family over `{}` is declared again with other bounds",
                                index.name
                            ),
                        )
                        .primary(lo.span.to(hi.span), "these bounds differ")
                        .secondary(self.families[f].1.span, "first declared here")
                        .note("blocks with the same index and bounds form one family"),
                    );
                    return;
                }
                None => {
                    self.families.push((item, index));
                    self.claim_name(index, None);
                    self.families.len() - 1
                }
            };
            for it in items {
                self.collect(it, Some(f), counts);
            }
            return;
        }
        if let ItemKind::Gravity { value } = &item.kind {
            if family.is_some() {
                self.diags.push(
                    Diagnostic::new(
                        Code::Misplaced,
                        "`gravity` cannot be declared inside a family",
                    )
                    .primary(item.span, "move this declaration out of the `for` block"),
                );
            } else {
                self.gravity_items.push((value, item.span));
            }
            return;
        }
        if let ItemKind::Source { .. } = &item.kind {
            if family.is_some() {
                self.diags.push(
                    Diagnostic::new(Code::Misplaced, "a `source` cannot be declared inside a family")
                        .primary(item.span, "move this declaration out of the `for` block")
                        .note("a source groups terms of every member: name the family's loads and bodies from outside"),
                );
            } else {
                self.source_items.push(item);
            }
            return;
        }
        let Some((name, kind)) = item_name(item) else {
            return;
        };
        if family.is_some()
            && matches!(
                kind,
                DeclKind::Param | DeclKind::Derived | DeclKind::Coord | DeclKind::Extern
            )
        {
            self.diags.push(
                Diagnostic::new(
                    Code::Misplaced,
                    format!("a {} cannot be declared inside a family", kind.describe()),
                )
                .primary(item.span, "move this declaration out of the `for` block"),
            );
            return;
        }
        // Parameters share one id space; derived ones follow the base ones in `params`.
        let slot = if kind == DeclKind::Derived {
            DeclKind::Param
        } else {
            kind
        };
        let id = counts[slot as usize];
        counts[slot as usize] += 1;
        let claimed = if kind == DeclKind::Output {
            self.claim_output(name)
        } else {
            self.claim_name(name, Some(self.decls.len()))
        };
        if claimed {
            self.decls.push(Decl {
                kind,
                id,
                family,
                name_span: name.span,
                item,
            });
        } else {
            counts[slot as usize] -= 1;
        }
    }

    /// Outputs have a namespace of their own, so that `output x = x` reads naturally.
    fn claim_output(&mut self, name: &ast::Ident) -> bool {
        if let Some(first) = self.output_names.get(&name.name) {
            self.diags.push(
                Diagnostic::new(
                    Code::Duplicate,
                    format!("output `{}` is declared more than once", name.name),
                )
                .primary(name.span, "declared again here")
                .secondary(*first, "first declared here"),
            );
            return false;
        }
        self.output_names.insert(name.name.clone(), name.span);
        true
    }

    /// Records a declared name; reports a duplicate and returns false if it is taken.
    fn claim_name(&mut self, name: &ast::Ident, decl: Option<usize>) -> bool {
        if BUILTIN_NAMES.contains(&name.name.as_str())
            || Builtin::lookup(&name.name).is_some()
            || matches!(name.name.as_str(), "der" | "sum" | "force" | "moment")
        {
            self.diags.push(
                Diagnostic::new(
                    Code::Duplicate,
                    format!("`{}` is a built-in name", name.name),
                )
                .primary(name.span, "choose another name"),
            );
            return false;
        }
        if let Some(&prev) = self.by_name.get(&name.name) {
            let prev_span = if prev == usize::MAX {
                self.families
                    .iter()
                    .find(|(_, ix)| ix.name == name.name)
                    .map_or(name.span, |(_, ix)| ix.span)
            } else {
                self.decls[prev].name_span
            };
            self.diags.push(
                Diagnostic::new(
                    Code::Duplicate,
                    format!("`{}` is declared more than once", name.name),
                )
                .primary(name.span, "declared again here")
                .secondary(prev_span, "first declared here"),
            );
            return false;
        }
        self.by_name
            .insert(name.name.clone(), decl.unwrap_or(usize::MAX));
        true
    }

    // ---------------------------------------------------------------- ordering

    /// Orders lets, frames and derived parameters so that each comes after what it
    /// uses, reporting every cycle once.
    fn order_definitions(&mut self) -> Vec<usize> {
        let defs: Vec<usize> = (0..self.decls.len())
            .filter(|&d| {
                matches!(
                    self.decls[d].kind,
                    DeclKind::Let | DeclKind::Frame | DeclKind::Derived
                )
            })
            .collect();
        let mut deps: BTreeMap<usize, Vec<(usize, Span)>> = BTreeMap::new();
        for &d in &defs {
            let decl = self.decls[d];
            let mut names = Vec::new();
            let args: Vec<&str> = match &decl.item.kind {
                ItemKind::Let { args, .. } => args.iter().map(|(a, _)| a.name.as_str()).collect(),
                _ => Vec::new(),
            };
            collect_item_names(decl.item, &mut names);
            let mut list = Vec::new();
            for ident in names {
                if args.contains(&ident.name.as_str()) {
                    continue;
                }
                if let Some(&t) = self.by_name.get(&ident.name)
                    && t != usize::MAX
                    && matches!(
                        self.decls[t].kind,
                        DeclKind::Let | DeclKind::Frame | DeclKind::Derived
                    )
                {
                    list.push((t, ident.span));
                }
            }
            deps.insert(d, list);
        }
        // 0 = unvisited, 1 = on the stack, 2 = done.
        let mut state = vec![0u8; self.decls.len()];
        let mut order = Vec::new();
        let mut stack: Vec<(usize, Span)> = Vec::new();
        for &d in &defs {
            self.visit(d, &deps, &mut state, &mut stack, &mut order);
        }
        order
    }

    fn visit(
        &mut self,
        d: usize,
        deps: &BTreeMap<usize, Vec<(usize, Span)>>,
        state: &mut [u8],
        stack: &mut Vec<(usize, Span)>,
        order: &mut Vec<usize>,
    ) {
        if state[d] != 0 {
            return;
        }
        state[d] = 1;
        for &(t, use_span) in &deps[&d] {
            if state[t] == 1 {
                self.report_cycle(d, t, use_span, stack);
                continue;
            }
            stack.push((d, use_span));
            self.visit(t, deps, state, stack, order);
            stack.pop();
        }
        state[d] = 2;
        order.push(d);
    }

    fn report_cycle(&mut self, from: usize, to: usize, use_span: Span, stack: &[(usize, Span)]) {
        // The cycle is `to → … → from → to`: the tail of the stack from `to`.
        let start = stack
            .iter()
            .position(|&(n, _)| n == to)
            .unwrap_or(stack.len());
        let mut links: Vec<(usize, Span)> = stack[start..].to_vec();
        links.push((from, use_span));
        let names: Vec<String> = links
            .iter()
            .map(|&(n, _)| format!("`{}`", self.name_of(n)))
            .chain(std::iter::once(format!("`{}`", self.name_of(to))))
            .collect();
        let mut diag = Diagnostic::new(
            Code::Cycle,
            format!("cyclic definition: {}", names.join(" → ")),
        );
        for (k, &(n, span)) in links.iter().enumerate() {
            let next = links.get(k + 1).map_or(to, |&(m, _)| m);
            let msg = format!("`{}` uses `{}`", self.name_of(n), self.name_of(next));
            diag = if k == 0 {
                diag.primary(span, msg)
            } else {
                diag.secondary(span, msg)
            };
        }
        for &(n, _) in &links {
            self.poisoned[n] = true;
        }
        self.diags
            .push(diag.note("a definition cannot depend on itself, directly or through others"));
    }

    fn name_of(&self, d: usize) -> &str {
        item_name(self.decls[d].item).map_or("?", |(n, _)| n.name.as_str())
    }

    // ---------------------------------------------------------------- checking

    fn check_all(&mut self, source: Source, order: &[usize]) -> Model {
        // Base parameters, in declaration order; derived ones are appended as checked.
        let n_params = self
            .decls
            .iter()
            .filter(|d| matches!(d.kind, DeclKind::Param | DeclKind::Derived))
            .count();
        let mut params: Vec<Option<Param>> = vec![None; n_params];
        for d in 0..self.decls.len() {
            let decl = self.decls[d];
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
                    doc: None,
                    span: Span::default(),
                })
            })
            .collect();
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
        let families = self.check_families();
        let mut coords = Vec::new();
        let mut states = Vec::new();
        let mut externs = Vec::new();
        let mut bodies = Vec::new();
        let mut joints = Vec::new();
        let mut assumptions = Vec::new();
        let mut loads = Vec::new();
        let mut outputs = Vec::new();
        let mut closures = Vec::new();
        let mut requires = Vec::new();
        for d in 0..self.decls.len() {
            let decl = self.decls[d];
            let scope = Scope {
                family: decl.family,
                args: &[],
            };
            let doc = decl.item.doc.clone();
            let span = decl.item.span;
            match &decl.item.kind {
                ItemKind::Coord { name, unit, range } => {
                    if let Some(c) = self.check_coord(name, unit, range, doc, span) {
                        coords.push(c);
                    }
                }
                ItemKind::State {
                    name,
                    unit,
                    init,
                    rate,
                } => {
                    if let Some(st) = self.check_state(name, unit, init, rate, scope, doc, span) {
                        states.push(st);
                    }
                }
                ItemKind::Extern { name, args, unit } => {
                    let mut dims = Vec::new();
                    let mut ok = true;
                    for (a, u) in args {
                        match self.unit(u) {
                            Ok(u) => dims.push((a.name.clone(), u.dim)),
                            Err(()) => ok = false,
                        }
                    }
                    if let (true, Ok(u)) = (ok, self.unit(unit)) {
                        externs.push(Extern {
                            name: name.name.clone(),
                            args: dims,
                            dim: u.dim,
                            doc,
                            span,
                        });
                    }
                }
                ItemKind::Body { name, fields } => {
                    if let Some(b) = self.check_body(name, fields, scope, doc, span) {
                        bodies.push(b);
                    }
                }
                ItemKind::Joint {
                    name,
                    from,
                    to,
                    at,
                    force,
                    moment,
                    drives,
                    friction,
                } => {
                    let j = self.check_joint(name, from, to, at, force, moment, scope);
                    let fr = self.check_friction(friction, scope);
                    if let (Some((from, to, at, force, moment)), Some((ff, fm))) = (j, fr) {
                        let drives = drives
                            .as_ref()
                            .and_then(|c| self.check_drives(name, c, &force, &moment));
                        if drives.is_some() || drives_ok(&decl.item.kind) {
                            joints.push(Joint {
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
                ItemKind::Assume {
                    name,
                    body,
                    force,
                    moment,
                } => {
                    if let Some(a) = self.check_assume(name, body, force, moment, scope, doc, span)
                    {
                        assumptions.push(a);
                    }
                }
                ItemKind::Load {
                    name,
                    body,
                    at,
                    fields,
                } => {
                    if let Some(l) = self.check_load(name, body, at, fields, scope, doc, span) {
                        loads.push(l);
                    }
                }
                ItemKind::Output { name, unit, value } => {
                    let expected = match unit {
                        Some(u) => match self.unit(u) {
                            Ok(u) => Some(u.dim),
                            Err(()) => continue,
                        },
                        None => None,
                    };
                    if let Some(value) = self.expr_report(value, scope) {
                        if let Some(dim) = expected
                            && !self.expect_dim(&value, dim, "this output")
                        {
                            continue;
                        }
                        outputs.push(Output {
                            name: name.name.clone(),
                            family: decl.family,
                            value,
                            doc,
                            span,
                        });
                    }
                }
                ItemKind::Closure { name, lhs, rhs } => {
                    let (Some(l), Some(r)) =
                        (self.expr_report(lhs, scope), self.expr_report(rhs, scope))
                    else {
                        continue;
                    };
                    if self.same_ty(&l, &r, "the two sides of a closure") {
                        closures.push(Closure {
                            name: name.name.clone(),
                            family: decl.family,
                            lhs: l,
                            rhs: r,
                            doc,
                            span,
                        });
                    }
                }
                ItemKind::Require {
                    name,
                    lhs,
                    op,
                    rhs,
                    blame,
                } => {
                    let (Some(l), Some(r)) =
                        (self.expr_report(lhs, scope), self.expr_report(rhs, scope))
                    else {
                        continue;
                    };
                    let mut ok = self.expect_scalar(&l) && self.expect_scalar(&r);
                    ok = ok && self.same_ty(&l, &r, "the two sides of a requirement");
                    let mut blamed = Vec::new();
                    for b in blame {
                        match self.by_name.get(&b.name).map(|&t| (t, self.decls.get(t))) {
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
                        requires.push(Require {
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
                _ => {}
            }
        }
        let gravity = self.check_gravity();
        let sources = self.check_sources(&bodies, &joints, &loads, gravity.is_some());
        Model {
            source,
            params: std::mem::take(&mut self.params),
            coords,
            states,
            externs,
            families,
            lets: std::mem::take(&mut self.lets)
                .into_iter()
                .flatten()
                .collect(),
            frames: std::mem::take(&mut self.frames)
                .into_iter()
                .flatten()
                .collect(),
            bodies,
            joints,
            assumptions,
            loads,
            gravity,
            sources,
            outputs,
            closures,
            requires,
        }
    }

    fn definition_ty(&self, d: usize) -> Ty {
        let decl = self.decls[d];
        match decl.kind {
            DeclKind::Let => self.lets[decl.id]
                .as_ref()
                .map_or(Ty::Scalar(Dim::NONE), |l| l.value.ty),
            DeclKind::Derived => Ty::Scalar(self.params[decl.id].dim),
            _ => Ty::Scalar(Dim::NONE),
        }
    }

    /// Checks one let, frame or derived parameter; false if it has an error.
    fn check_definition(&mut self, d: usize) -> bool {
        let decl = self.decls[d];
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

    fn check_families(&mut self) -> Vec<Family> {
        let mut out = Vec::new();
        for k in 0..self.families.len() {
            let (item, index) = self.families[k];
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
    fn bound(&mut self, e: &ast::Expr) -> Option<Expr> {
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

    fn check_coord(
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
    fn check_drives(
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
    fn check_assume(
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
    fn check_state(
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

    fn check_body(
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
    fn check_joint(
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
    fn check_friction(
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
    fn check_load(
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

    /// The sources, checked to partition every load, every body's inertia, the
    /// weights and the friction: then the contributions add up to the whole.
    fn check_sources(
        &mut self,
        bodies: &[Body],
        joints: &[Joint],
        loads: &[Load],
        gravity: bool,
    ) -> Vec<SourceGroup> {
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
        enum Term {
            Load(usize),
            Inertia(usize),
            Weight,
            Friction,
        }
        let friction_joint = joints
            .iter()
            .find(|j| j.friction_force.is_some() || j.friction_moment.is_some());
        let mut claimed: BTreeMap<Term, Span> = BTreeMap::new();
        let mut names: BTreeMap<&str, Span> = BTreeMap::new();
        let mut out = Vec::new();
        for item in self.source_items.clone() {
            let ItemKind::Source { name, members } = &item.kind else {
                continue;
            };
            if let Some(first) = names.insert(&name.name, name.span) {
                self.diags.push(
                    Diagnostic::new(
                        Code::Duplicate,
                        format!("the source `{}` is declared twice", name.name),
                    )
                    .primary(name.span, "declared again here")
                    .secondary(first, "first declared here"),
                );
                continue;
            }
            let mut group = SourceGroup {
                name: name.name.clone(),
                loads: Vec::new(),
                inertia: Vec::new(),
                weight: false,
                friction: false,
                doc: item.doc.clone(),
                span: item.span,
            };
            for m in members {
                let span = m
                    .arg
                    .as_ref()
                    .map_or(m.name.span, |a| m.name.span.to(a.span));
                let term = match (m.name.name.as_str(), &m.arg) {
                    ("inertia", Some(b)) => match bodies.iter().position(|x| x.name == b.name) {
                        Some(k) => Term::Inertia(k),
                        // A body whose declaration has errors is reported there.
                        None if self.declared_as(&b.name, DeclKind::Body) => continue,
                        None => {
                            self.diags.push(
                                Diagnostic::new(
                                    Code::UnknownName,
                                    format!("`{}` is not a body", b.name),
                                )
                                .primary(b.span, "expected the name of a body"),
                            );
                            continue;
                        }
                    },
                    ("weight", None) if gravity => Term::Weight,
                    ("friction", None) if friction_joint.is_some() => Term::Friction,
                    ("weight" | "friction", None) => {
                        self.diags.push(
                            Diagnostic::new(
                                Code::Sources,
                                format!(
                                    "the model has no {}",
                                    if m.name.name == "weight" {
                                        "`gravity`"
                                    } else {
                                        "joint with friction"
                                    }
                                ),
                            )
                            .primary(span, "this member has no terms"),
                        );
                        continue;
                    }
                    (n, None) if loads.iter().any(|l| l.name == n) => {
                        Term::Load(loads.iter().position(|l| l.name == n).expect("found"))
                    }
                    (n, None) if self.declared_as(n, DeclKind::Load) => continue,
                    _ => {
                        self.diags.push(
                            Diagnostic::new(
                                Code::UnknownName,
                                format!("`{}` is not a member a source can have", m.name.name),
                            )
                            .primary(span, "not a load, `inertia(BODY)`, `weight` or `friction`"),
                        );
                        continue;
                    }
                };
                if let Some(first) = claimed.insert(term, span) {
                    self.diags.push(
                        Diagnostic::new(Code::Sources, "a term is in two sources")
                            .primary(span, "named again here")
                            .secondary(first, "first named here")
                            .note("each term's share is counted once, so that the shares add up to the whole"),
                    );
                    continue;
                }
                match term {
                    Term::Load(k) => group.loads.push(k),
                    Term::Inertia(k) => group.inertia.push(k),
                    Term::Weight => group.weight = true,
                    Term::Friction => group.friction = true,
                }
            }
            out.push(group);
        }
        if out.is_empty() {
            return out;
        }
        let mut missing: Vec<(Span, String)> = Vec::new();
        for (k, l) in loads.iter().enumerate() {
            if !claimed.contains_key(&Term::Load(k)) {
                missing.push((l.span, format!("the load `{}`", l.name)));
            }
        }
        for (k, b) in bodies.iter().enumerate() {
            if !claimed.contains_key(&Term::Inertia(k)) {
                missing.push((
                    b.span,
                    format!("the inertia of `{}` (`inertia({})`)", b.name, b.name),
                ));
            }
        }
        if gravity && !claimed.contains_key(&Term::Weight) {
            let span = self.gravity_items.first().map_or(out[0].span, |g| g.1);
            missing.push((span, "the bodies' weight (`weight`)".into()));
        }
        if let Some(j) = friction_joint.filter(|_| !claimed.contains_key(&Term::Friction)) {
            missing.push((j.span, "the joints' friction (`friction`)".into()));
        }
        for (span, what) in missing {
            self.diags.push(
                Diagnostic::new(Code::Sources, format!("{what} is in no source"))
                    .primary(span, "add this term to a `source`")
                    .secondary(out[0].span, "the sources must cover every term")
                    .note("a contribution is the solve with one source's terms; the shares add up to the whole only if the sources cover every term"),
            );
        }
        out
    }

    fn check_gravity(&mut self) -> Option<Expr> {
        let mut found: Option<(Expr, Span)> = None;
        for (value, span) in self.gravity_items.clone() {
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
}

impl<'a> Checker<'a> {
    // ---------------------------------------------------------------- helpers

    fn unit(&mut self, u: &ast::UnitExpr) -> Result<Unit, ()> {
        let mut out = Unit::ONE;
        for (name, exp) in &u.factors {
            match units::lookup(&name.name) {
                Some(unit) => out = out.mul(unit.powi(*exp)),
                None => {
                    let hint = closest(&name.name, units::UNIT_NAMES.iter().copied());
                    let mut d =
                        Diagnostic::new(Code::UnknownUnit, format!("unknown unit `{}`", name.name))
                            .primary(name.span, "not a unit");
                    if let Some(h) = hint {
                        d = d.note(format!("did you mean `{h}`?"));
                    }
                    self.diags.push(d);
                    return Err(());
                }
            }
        }
        Ok(out)
    }

    /// Evaluates a constant expression (numbers, units, `pi`, arithmetic and scalar
    /// functions) and checks its dimension.
    fn constant(&mut self, e: &ast::Expr, dim: Dim, what: &str) -> Result<f64, ()> {
        let mut names = Vec::new();
        collect_names(e, &mut names);
        if let Some(id) = names
            .iter()
            .find(|id| id.name != "pi" && Builtin::lookup(&id.name).is_none())
        {
            self.diags.push(
                Diagnostic::new(Code::Misplaced, format!("{what} must be a constant"))
                    .primary(id.span, "a constant cannot refer to other names")
                    .note("write a number with its unit, such as `38 [mm]`; use `derived` for a value computed from parameters"),
            );
            return Err(());
        }
        let v = self.expr(e, GLOBAL).map_err(|d| {
            if let Some(d) = d {
                self.diags.push(d);
            }
        })?;
        if !self.expect_dim(&v, dim, what) {
            return Err(());
        }
        match ir_const(&v) {
            Some(x) if !x.is_finite() => {
                self.diags.push(
                    Diagnostic::new(Code::NonFinite, format!("{what} is not finite"))
                        .primary(e.span, "this overflows to infinity or is not a number"),
                );
                Err(())
            }
            Some(x) => Ok(x),
            None => {
                self.diags.push(
                    Diagnostic::new(Code::Misplaced, format!("{what} must be a constant"))
                        .primary(e.span, "this depends on other names"),
                );
                Err(())
            }
        }
    }

    fn fields<'f>(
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

    /// Whether `name` is declared as a `kind`, whether or not its declaration
    /// checked: a use of a declaration with errors adds no error of its own.
    fn declared_as(&self, name: &str, kind: DeclKind) -> bool {
        matches!(self.by_name.get(name), Some(&d) if d != usize::MAX && self.decls[d].kind == kind)
    }

    fn lookup_decl(&self, id: &ast::Ident, scope: Scope) -> CResult<Decl<'a>> {
        match self.by_name.get(&id.name) {
            Some(&d) if d != usize::MAX => {
                let decl = self.decls[d];
                if let Some(f) = decl.family
                    && scope.family != Some(f)
                {
                    let index = &self.families[f].1.name;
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

    fn unknown(&self, id: &ast::Ident, scope: Scope) -> Diagnostic {
        if self.families.iter().any(|(_, ix)| ix.name == id.name) {
            return Diagnostic::new(
                Code::UnknownName,
                format!("index `{}` is only defined inside its family", id.name),
            )
            .primary(id.span, "used outside its `for` block");
        }
        let visible = self
            .by_name
            .iter()
            .filter(|&(_, &d)| {
                d != usize::MAX && {
                    let f = self.decls[d].family;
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

    fn frame_ref(&mut self, id: &ast::Ident, scope: Scope) -> Option<FrameRef> {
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

    fn body_ref(&mut self, id: &ast::Ident, scope: Scope) -> Option<BodyRef> {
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

    fn expr_report(&mut self, e: &ast::Expr, scope: Scope) -> Option<Expr> {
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

    fn mismatch(&mut self, e: &Expr, expected: &str, what: &str) -> bool {
        self.diags.push(
            Diagnostic::new(Code::Type, format!("{what} must be {expected}"))
                .primary(e.span, format!("this is {}", e.ty)),
        );
        false
    }

    fn expect_scalar(&mut self, e: &Expr) -> bool {
        matches!(e.ty, Ty::Scalar(_)) || self.mismatch(e, "a scalar", "this value")
    }

    fn expect_vector(&mut self, e: &Expr) -> bool {
        matches!(e.ty, Ty::Vector(_)) || self.mismatch(e, "a vector", "this value")
    }

    fn expect_matrix(&mut self, e: &Expr) -> bool {
        matches!(e.ty, Ty::Matrix(_)) || self.mismatch(e, "a matrix", "this value")
    }

    fn expect_dim(&mut self, e: &Expr, dim: Dim, what: &str) -> bool {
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

    fn same_ty(&mut self, a: &Expr, b: &Expr, what: &str) -> bool {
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

    // ---------------------------------------------------------------- expressions

    fn expr(&mut self, e: &ast::Expr, scope: Scope) -> CResult<Expr> {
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

    fn name(&mut self, id: &ast::Ident, scope: Scope) -> CResult<Expr> {
        let span = id.span;
        let mk = |kind: ExprKind, ty: Ty| Ok(Expr { kind, ty, span });
        if let Some(k) = scope.args.iter().position(|(a, _)| a == &id.name) {
            return mk(ExprKind::Arg(k), Ty::Scalar(scope.args[k].1));
        }
        if id.name == "pi" {
            return mk(ExprKind::Const(std::f64::consts::PI), Ty::Scalar(Dim::NONE));
        }
        if let Some(f) = scope.family
            && self.families[f].1.name == id.name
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
                let d = self.by_name[&id.name];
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

    fn call(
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
                let d = self.by_name[&func.name];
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
                    self.by_name
                        .iter()
                        .filter(|&(_, &d)| d != usize::MAX && self.decls[d].kind == DeclKind::Let)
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

    fn extern_call(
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
    fn sum(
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
        let Some(&d) = self.by_name.get(&id.name) else {
            return Err(Some(self.unknown(id, scope)));
        };
        let family = match self.decls.get(d) {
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

    fn builtin(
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

    fn binary(&mut self, op: ast::BinOp, l: Expr, r: Expr, span: Span) -> CResult<Expr> {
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

/// Whether an expression writes a unit anywhere.
fn has_units(e: &ast::Expr) -> bool {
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
fn drives_ok(kind: &ItemKind) -> bool {
    matches!(kind, ItemKind::Joint { drives: None, .. })
}

/// A bare `0` (or `[0, 0, 0]`), which takes the dimension of whatever it meets.
fn is_zero(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Const(v) => *v == 0.0 && e.ty == Ty::Scalar(Dim::NONE),
        ExprKind::Vector(c) => e.ty == Ty::Vector(Dim::NONE) && c.iter().all(is_zero),
        _ => false,
    }
}

fn adopt_zero(e: &mut Expr, ty: Ty) {
    if is_zero(e)
        && let Ty::Scalar(d) = ty
    {
        e.ty = Ty::Scalar(d);
    }
}

fn list_names(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn unit_dim_quiet(u: &ast::UnitExpr) -> Option<Dim> {
    let mut out = Unit::ONE;
    for (name, exp) in &u.factors {
        out = out.mul(units::lookup(&name.name)?.powi(*exp));
    }
    Some(out.dim)
}

fn const_expr(v: f64, span: Span) -> Expr {
    Expr {
        kind: ExprKind::Const(v),
        ty: Ty::Scalar(Dim::NONE),
        span,
    }
}

/// The unit vector along axis `k` of A, as a constant expression.
fn axis_const(k: usize, span: Span) -> Expr {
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
fn non_param_use(e: &Expr) -> Option<Span> {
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
fn collect_item_names<'x>(item: &'x ast::Item, out: &mut Vec<&'x ast::Ident>) {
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

fn collect_names<'x>(e: &'x ast::Expr, out: &mut Vec<&'x ast::Ident>) {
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
