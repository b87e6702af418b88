//! The bentaxis runtime: evaluates the generated pump model ([`generated`]) along
//! driven trajectories and writes the results.
//!
//! Entry points:
//! - [`params::load`]: read and check a parameter file ([`params::reference`] is the
//!   shipped reference pump), including the geometry's feasibility over the yoke
//!   range ([`params::check_feasible`]).
//! - [`kinematics::Drives::parse`] and [`kinematics::trajectory`]: the shaft speed
//!   and yoke angle as expressions in time, with exact derivatives ([`drive`]).
//! - [`kinematics::evaluate`]: every body's motion and every output at every sample.
//! - [`output::write_json`], [`output::write_csv`], [`report`]: results on disk,
//!   written atomically ([`output::write_to`]).
//! - [`simulate::simulate`]: the hydraulics integrated with a stiff method and the
//!   generated Jacobian ([`hydraulics::System`]), port areas from the valve plate's
//!   geometry ([`valve_plate`]); [`summary`] writes `summary.json` and the time series.
//! - [`reactions::Snapshot`]: the generated reaction solve at one instant, and every
//!   body's balance and the whole assembly's rebuilt from the tables to check it;
//!   [`hydraulics::System::reactions`] along a run.
//! - [`spectrum`]: calibrated spectra and shaft-order harmonics over whole
//!   revolutions; [`contributions::Contributions`]: each case channel's harmonics
//!   split into the model's sources.
//! - [`sweep::sweep`]: a study at every combination of speed and yoke angle, in
//!   parallel, reduced to tables of each channel's orders.
//! - [`plot::Figure`]: SVG and PNG plots with an embedded font; [`figures`] draws
//!   a run's and a sweep's.
//! - [`review::html`]: one self-contained HTML page of a run, for a review.
//! - [`scenario::Settings`]: a study stated in a scenario file, merged with the
//!   command line's flags into a [`scenario::Study`].
//! - [`simulate::simulate_coordinates`]: a run with each coordinate prescribed or
//!   free ([`dynamics::Coordinate`]): a free shaft under a drive-line torque law
//!   ([`drive::Law`]), a yoke held by its controller ([`dynamics::Controller`]);
//!   [`dynamics::accelerations`] solves the generated equations of motion, and
//!   [`summary::energy`] and [`summary::spectrograms`] describe a transient.
//! - [`error::Error`]: what can go wrong, with where and at which state.

pub mod contributions;
pub mod drive;
pub mod dynamics;
pub mod error;
pub mod figures;
pub mod hydraulics;
pub mod kinematics;
pub mod output;
pub mod params;
pub mod plot;
pub mod reactions;
pub mod report;
pub mod review;
pub mod scenario;
pub mod simulate;
pub mod spectrum;
pub mod summary;
pub mod summary_file;
pub mod sweep;
pub mod table;
pub mod valve_plate;

pub use error::Error;
