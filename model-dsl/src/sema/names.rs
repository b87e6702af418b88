//! The first pass: every declared name, its kind and its family, with duplicates and
//! misplaced declarations reported. The later passes read this table; they never
//! change it.

use super::BUILTIN_NAMES;
use crate::ast::{self, ItemKind};
use crate::diag::{Code, Diagnostic};
use crate::ir::{Builtin, FamilyId};
use crate::span::Span;
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum DeclKind {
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
    pub(super) fn describe(self) -> &'static str {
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
pub(super) struct Decl<'a> {
    pub(super) kind: DeclKind,
    pub(super) id: usize,
    pub(super) family: Option<FamilyId>,
    pub(super) name_span: Span,
    pub(super) item: &'a ast::Item,
}

/// Every name the model declares, by pass 1.
pub(super) struct Names<'a> {
    pub(super) decls: Vec<Decl<'a>>,
    /// Each name's declaration; `usize::MAX` for a family's index.
    pub(super) by_name: BTreeMap<String, usize>,
    pub(super) families: Vec<(&'a ast::Item, &'a ast::Ident)>,
    pub(super) gravity_items: Vec<(&'a ast::Expr, Span)>,
    pub(super) source_items: Vec<&'a ast::Item>,
    pub(super) output_names: BTreeMap<String, Span>,
    /// How many declarations of each kind there are (derived parameters count as
    /// parameters: they share one id space).
    pub(super) counts: BTreeMap<DeclKind, usize>,
    pub(super) diags: Vec<Diagnostic>,
}

impl<'a> Names<'a> {
    /// Collects every declaration of `file`.
    pub(super) fn collect(file: &'a ast::File) -> Names<'a> {
        let mut n = Names {
            decls: Vec::new(),
            by_name: BTreeMap::new(),
            families: Vec::new(),
            gravity_items: Vec::new(),
            source_items: Vec::new(),
            output_names: BTreeMap::new(),
            counts: BTreeMap::new(),
            diags: Vec::new(),
        };
        for item in &file.items {
            n.item(item, None);
        }
        n
    }

    /// How many declarations of `kind` there are.
    pub(super) fn count(&self, kind: DeclKind) -> usize {
        self.counts.get(&kind).copied().unwrap_or(0)
    }

    /// Whether `name` is declared as a `kind`, whether or not its declaration
    /// checked: a use of a declaration with errors adds no error of its own.
    pub(super) fn declared_as(&self, name: &str, kind: DeclKind) -> bool {
        matches!(self.by_name.get(name), Some(&d) if d != usize::MAX && self.decls[d].kind == kind)
    }

    /// The name declaration `d` declares.
    pub(super) fn name_of(&self, d: usize) -> &str {
        item_name(self.decls[d].item).map_or("?", |(n, _)| n.name.as_str())
    }

    pub(super) fn item(&mut self, item: &'a ast::Item, family: Option<FamilyId>) {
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
                self.item(it, Some(f));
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
            && matches!(kind, DeclKind::Derived | DeclKind::Coord | DeclKind::Extern)
        {
            let what = match kind {
                DeclKind::Derived => "derived parameter",
                k => k.describe(),
            };
            let mut d = Diagnostic::new(
                Code::Misplaced,
                format!("a {what} cannot be declared inside a family"),
            )
            .primary(item.span, "move this declaration out of the `for` block");
            if kind == DeclKind::Derived {
                d = d.note(
                    "a family's parameters are set member by member; a quantity computed from them is a `let`",
                );
            }
            self.diags.push(d);
            return;
        }
        // Parameters share one id space; derived ones follow the base ones in `params`.
        let slot = if kind == DeclKind::Derived {
            DeclKind::Param
        } else {
            kind
        };
        let id = self.count(slot);
        self.counts.insert(slot, id + 1);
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
            self.counts.insert(slot, id);
        }
    }

    /// Outputs have a namespace of their own, so that `output x = x` reads naturally.
    pub(super) fn claim_output(&mut self, name: &ast::Ident) -> bool {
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
    pub(super) fn claim_name(&mut self, name: &ast::Ident, decl: Option<usize>) -> bool {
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
}

pub(super) fn item_name(item: &ast::Item) -> Option<(&ast::Ident, DeclKind)> {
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
