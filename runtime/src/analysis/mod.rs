//! What a run is reduced to: calibrated spectra and shaft-order harmonics
//! ([`spectrum`]), the summary and the tables of a run ([`summary`], the file's type
//! in [`summary_file`]), and each case channel split into the model's sources
//! ([`contributions`]), a sweep's points reduced to tables ([`sweep`]), and the
//! cylinders' free air and vapour revolution by revolution ([`cavitation`]).

pub mod cavitation;
pub mod contributions;
pub mod montecarlo;
pub mod summary;
pub mod summary_file;
pub mod sweep;

// Its own crate (`runtime/spectrum`), so that a regen does not compile rustfft again.
pub use spectrum;
