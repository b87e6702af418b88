//! The bentaxis model language.
//!
//! A model file declares a pump once: its parameters, the coordinates driven from
//! outside, named quantities, frames, rigid bodies, indexed families, joints, force
//! terms, outputs, closure conditions and feasibility requirements. This crate turns
//! the text into a checked [`ir::Model`] and reports every error with its span.
//!
//! Entry points:
//! - [`load`]: parse and check a model source; [`parse`](parser::parse) and
//!   [`check`](sema::check) are the two stages.
//! - [`printer::print_file`]: print a syntax tree back to text.
//! - [`params::ParamFile`]: read a parameter file (TOML with units).
//! - [`PUMP_MODEL_PATH`] and [`REFERENCE_PARAMS_PATH`]: where the shipped pump model
//!   and its reference parameter set are; their text is the `model-shipped` crate's.

#![warn(missing_docs)]

pub mod ast;
pub mod diag;
pub mod ir;
pub mod lexer;
pub mod params;
pub mod parser;
pub mod printer;
pub mod sema;
pub mod span;
pub mod units;

pub use diag::{Diagnostic, Diagnostics};
pub use span::{Source, Span};

/// The path of the shipped pump model, relative to the workspace root.
pub const PUMP_MODEL_PATH: &str = "model-dsl/models/pump.bax";
/// The path of the reference pump's parameter file, relative to the workspace root.
pub const REFERENCE_PARAMS_PATH: &str = "model-dsl/models/reference.toml";

/// Parses and checks a model.
pub fn load(source: Source) -> Result<ir::Model, Diagnostics> {
    let file = parser::parse(&source.text)?;
    sema::check(source, &file)
}
