//! The bounds on the work a study may ask for, in one place: past them a study is
//! refused before it runs, with the figure it asked for and the limit.

/// The most samples a run, or a kinematics study, records.
pub const MAX_SAMPLES: usize = 10_000_000;

/// The most memory a run's or a kinematics study's record may take, bytes: a sixth
/// of this machine's kind, and room for a sweep's runs side by side.
pub const MAX_MEMORY: u64 = 4 << 30;

/// The largest parameter or scenario file bentaxis reads: such a file is a few
/// kilobytes, and a thousand times that is not one.
pub const MAX_INPUT_BYTES: u64 = 4 << 20;

/// The largest file of a run's or a sweep's own that bentaxis reads back (a
/// summary, a sweep part's table, a plot for a report): such files are some tens of
/// megabytes at most (a time series, which may be far larger, is not read back).
pub const MAX_OUTPUT_BYTES: u64 = 1 << 30;

/// `bytes` in GiB, for messages.
pub fn gib(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1u32 << 30)
}
