//! The shipped pump model and its reference parameter set, as text.
//!
//! They live apart from `model-dsl`, the language, because a file that a crate
//! embeds rebuilds that crate when it changes: a model edit then rebuilds this
//! crate of two constants, not the parser and everything downstream of it twice.
//! Their paths, relative to the workspace root, are `model_dsl::PUMP_MODEL_PATH`
//! and `model_dsl::REFERENCE_PARAMS_PATH`.

#![warn(missing_docs)]

/// The text of the shipped pump model (`model-dsl/models/pump.bax`).
pub const PUMP_MODEL: &str = include_str!("../../models/pump.bax");
/// The reference pump's parameter file (`model-dsl/models/reference.toml`).
pub const REFERENCE_PARAMS: &str = include_str!("../../models/reference.toml");
