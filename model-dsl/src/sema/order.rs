//! The second pass: lets, frames and derived parameters ordered so that each comes
//! after what it uses, every cycle reported once and its members poisoned (their
//! users report nothing more).

use super::names::{DeclKind, Names};
use crate::ast::ItemKind;
use crate::diag::{Code, Diagnostic};
use crate::span::Span;
use std::collections::BTreeMap;

/// The definitions in checking order, which are poisoned by a cycle, and the
/// cycles' diagnostics.
pub(super) struct Order {
    pub(super) order: Vec<usize>,
    pub(super) poisoned: Vec<bool>,
    pub(super) diags: Vec<Diagnostic>,
}

struct Orderer<'n, 'a> {
    names: &'n Names<'a>,
    poisoned: Vec<bool>,
    diags: Vec<Diagnostic>,
}

/// Orders the definitions of `names`.
pub(super) fn definitions(names: &Names) -> Order {
    let mut o = Orderer {
        names,
        poisoned: vec![false; names.decls.len()],
        diags: Vec::new(),
    };
    let order = o.order_definitions();
    Order {
        order,
        poisoned: o.poisoned,
        diags: o.diags,
    }
}

impl Orderer<'_, '_> {
    /// Orders lets, frames and derived parameters so that each comes after what it
    /// uses, reporting every cycle once.
    pub(super) fn order_definitions(&mut self) -> Vec<usize> {
        let defs: Vec<usize> = (0..self.names.decls.len())
            .filter(|&d| {
                matches!(
                    self.names.decls[d].kind,
                    DeclKind::Let | DeclKind::Frame | DeclKind::Derived
                )
            })
            .collect();
        let mut deps: BTreeMap<usize, Vec<(usize, Span)>> = BTreeMap::new();
        for &d in &defs {
            let decl = self.names.decls[d];
            let mut names = Vec::new();
            let args: Vec<&str> = match &decl.item.kind {
                ItemKind::Let { args, .. } => args.iter().map(|(a, _)| a.name.as_str()).collect(),
                _ => Vec::new(),
            };
            super::ir_util::collect_item_names(decl.item, &mut names);
            let mut list = Vec::new();
            for ident in names {
                if args.contains(&ident.name.as_str()) {
                    continue;
                }
                if let Some(&t) = self.names.by_name.get(&ident.name)
                    && t != usize::MAX
                    && matches!(
                        self.names.decls[t].kind,
                        DeclKind::Let | DeclKind::Frame | DeclKind::Derived
                    )
                {
                    list.push((t, ident.span));
                }
            }
            deps.insert(d, list);
        }
        // 0 = unvisited, 1 = on the stack, 2 = done.
        let mut state = vec![0u8; self.names.decls.len()];
        let mut order = Vec::new();
        let mut stack: Vec<(usize, Span)> = Vec::new();
        for &d in &defs {
            self.visit(d, &deps, &mut state, &mut stack, &mut order);
        }
        order
    }

    pub(super) fn visit(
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

    pub(super) fn report_cycle(
        &mut self,
        from: usize,
        to: usize,
        use_span: Span,
        stack: &[(usize, Span)],
    ) {
        // The cycle is `to → … → from → to`: the tail of the stack from `to`.
        let start = stack
            .iter()
            .position(|&(n, _)| n == to)
            .unwrap_or(stack.len());
        let mut links: Vec<(usize, Span)> = stack[start..].to_vec();
        links.push((from, use_span));
        let names: Vec<String> = links
            .iter()
            .map(|&(n, _)| format!("`{}`", self.names.name_of(n)))
            .chain(std::iter::once(format!("`{}`", self.names.name_of(to))))
            .collect();
        let mut diag = Diagnostic::new(
            Code::Cycle,
            format!("cyclic definition: {}", names.join(" → ")),
        );
        for (k, &(n, span)) in links.iter().enumerate() {
            let next = links.get(k + 1).map_or(to, |&(m, _)| m);
            let msg = format!(
                "`{}` uses `{}`",
                self.names.name_of(n),
                self.names.name_of(next)
            );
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
}
