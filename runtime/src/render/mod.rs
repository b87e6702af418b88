//! What a person looks at: SVG and PNG plots ([`plot`]), a run's and a sweep's
//! figures ([`figures`]), and one self-contained HTML page of a run ([`report`]).

pub mod figures;
pub mod report;

// Its own crate (`runtime/plot`), so that a regen does not compile plotters again.
pub use plot;
