//! The bentaxis runtime: evaluates the generated pump model ([`generated`]) along
//! driven trajectories and writes the results. Its rooms follow the layers a study
//! passes through:
//!
//! - [`model`]: what a study is given — the pump's parameters
//!   ([`model::params::load`], with the geometry's feasibility over the yoke range),
//!   drive expressions and laws in time ([`model::drive`]), and a study stated in a
//!   scenario file merged with the flags ([`study::scenario::Study`]).
//! - [`physics`]: the pump's motion along a trajectory
//!   ([`physics::kinematics::evaluate`]), the valve plate's port areas
//!   ([`physics::valve_plate`]), the hydraulics as a system of states
//!   ([`physics::hydraulics::System`]), the reaction solve and the balances that
//!   check it ([`physics::reactions::Snapshot`]), and free coordinates with the
//!   yoke's controller ([`physics::dynamics`]).
//! - [`run`]: one operating point or transient integrated with a stiff method and
//!   the generated Jacobian ([`run::simulate::simulate`]), and a grid of them in
//!   parallel ([`study::sweep::sweep`]).
//! - [`analysis`]: calibrated spectra and shaft-order harmonics
//!   ([`analysis::spectrum`]), a run's summary and tables ([`analysis::summary`],
//!   the file's type [`analysis::summary_file::Summary`]), and each case channel
//!   split into the model's sources ([`analysis::contributions`]). The spectra and
//!   the plots are crates of their own (`runtime/spectrum`, `runtime/plot`, as the
//!   integrators are `runtime/integrate`): nothing in them depends on the generated
//!   model, so a regen compiles neither again.
//! - [`io`]: input files that are regular and of a sane size ([`io::input`]), run
//!   directories that hold one complete run each ([`io::run_dir`]), single files
//!   written atomically or into a device, a FIFO or standard output
//!   ([`io::output`]), tables as CSV or Parquet ([`io::table`]), the parameter set
//!   as text ([`io::params_text`]).
//! - [`render`]: SVG and PNG plots ([`render::plot`], [`render::figures`]) and a
//!   run's HTML page ([`render::report`]).
//! - [`study`]: the one entry that runs a study into a directory, which the command
//!   line, the benches and other programs call.
//! - [`error::Error`]: what can go wrong, with where and at which state; [`limits`]:
//!   the bounds on the work a study may ask for.

#![warn(missing_docs)]

pub mod analysis;
pub mod cli;
pub mod error;
pub mod io;
pub mod limits;
pub mod model;
pub mod physics;
pub mod render;
pub mod run;
pub mod study;

pub use error::Error;

// A sample's reaction solve and outputs allocate small vectors by the hundred, on the
// sampler's threads, and the records are freed on another: glibc's allocator took
// 11.5 % of a run's CPU (`perf` of the 1 s case with defaults), mimalloc's per-thread
// heaps 3.8 %. Declared here, not in the command line's `main`, so that the benches,
// the tests and the Python module measure and run what the command line does.
// Built without its `madvise` for transparent huge pages (`no_thp`): a run's memory
// is short-lived and some 60 MB, and each first touch of a huge page had the kernel
// clear 2 MB of it, a time that varied from run to run (the 1 s case with defaults:
// system time 0.12 to 0.46 s with huge pages, 0.09 to 0.19 s without, eight runs
// of each alternately).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
