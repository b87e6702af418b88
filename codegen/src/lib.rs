//! The bentaxis generator.
pub mod sym;
