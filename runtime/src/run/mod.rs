//! A run: one operating point or transient integrated in time ([`simulate`]).

pub mod simulate;
