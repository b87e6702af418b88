//! Semantic analysis, in passes: `names` collects every declaration (pass 1),
//! `order` orders the definitions and reports cycles (pass 2), and `check` checks
//! every declaration's types and dimensions (pass 3: `items`, `sources`,
//! `exprs`, `calls`, `constants`). Produces [`crate::ir::Model`].

mod calls;
mod check;
mod constants;
mod exprs;
mod ir_util;
mod items;
mod names;
mod order;
mod sources;

pub use ir_util::ir_const;

use crate::ast;
use crate::diag::{Diagnostic, Diagnostics};
use crate::ir::*;
use crate::span::Source;
use crate::units::Dim;

/// Names that the language itself defines.
pub(super) const BUILTIN_NAMES: &[&str] = &["A", "case", "pi"];

/// The scope an expression is checked in.
#[derive(Clone, Copy)]
pub(super) struct Scope<'s> {
    pub(super) family: Option<FamilyId>,
    pub(super) args: &'s [(String, Dim)],
}

pub(super) const GLOBAL: Scope<'static> = Scope {
    family: None,
    args: &[],
};

pub(super) type CResult<T> = Result<T, Option<Diagnostic>>;

/// Checks a parsed model: its names, the order of its definitions, and every
/// declaration's types and dimensions.
pub fn check(source: Source, file: &ast::File) -> Result<Model, Diagnostics> {
    let names = names::Names::collect(file);
    let order = order::definitions(&names);
    let mut c = check::Checker::new(&names, &order);
    let model = c.check_all(source, &order.order);
    let mut diags: Vec<Diagnostic> = names.diags.to_vec();
    diags.extend(order.diags);
    diags.extend(c.diags);
    if diags.is_empty() {
        Ok(model)
    } else {
        diags.sort_by_key(|d| d.primary_span().map(|s| s.start));
        Err(Diagnostics { diagnostics: diags })
    }
}
