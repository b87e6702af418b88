//! The check of the `source` declarations: they partition every load, every body's
//! inertia, the weights and the friction, so that the contributions add up.

use super::check::Checker;
use super::names::DeclKind;
use crate::ast::ItemKind;
use crate::diag::{Code, Diagnostic};
use crate::ir::*;
use crate::span::Span;
use std::collections::BTreeMap;

impl Checker<'_> {
    /// The sources, checked to partition every load, every body's inertia, the
    /// weights and the friction: then the contributions add up to the whole.
    pub(super) fn check_sources(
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
        for item in self.names.source_items.clone() {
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
                        None if self.names.declared_as(&b.name, DeclKind::Body) => continue,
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
                    (n, None) if self.names.declared_as(n, DeclKind::Load) => continue,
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
            let span = self
                .names
                .gravity_items
                .first()
                .map_or(out[0].span, |g| g.1);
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
}
