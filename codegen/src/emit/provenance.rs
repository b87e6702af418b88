//! Provenance: every generated item names the model entity it comes from, without
//! a line number (`family i / body piston`, `load hose_discharge`), so that an edit
//! that only moves lines changes nothing under `generated/`. Diagnostics at regen
//! time keep `file:line:col`.

use crate::plan::{Function, Kind};
use model_dsl::ir::Model;

/// The entity `word name`, inside its family if it has one.
pub fn of(model: &Model, family: Option<usize>, word: &str, name: &str) -> String {
    match family {
        Some(k) => format!("family {} / {word} {name}", model.families[k].index),
        None => format!("{word} {name}"),
    }
}

/// The entity a generated function comes from. A body's mass properties come from
/// the body; functions the generator assembles from many entities (a reaction block,
/// the hydraulics) are named by what they compute.
pub fn of_function(model: &Model, f: &Function) -> String {
    let word = match f.kind {
        Kind::Mass => "body",
        Kind::Coefficients => "reactions",
        k => k.word(),
    };
    of(model, f.family, word, &f.entity)
}
