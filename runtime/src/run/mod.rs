//! A run: one operating point or transient integrated in time ([`simulate`]).

mod sampler;
pub mod simulate;
