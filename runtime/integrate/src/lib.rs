//! Integrates an ODE system `x' = f(t, x)` with diffsol's methods, behind an
//! object-safe interface: the system is a `&dyn` [`Ode`], the integrator a `&mut dyn`
//! [`Stepper`] that [`with_stepper`] hands to a closure. The caller drives the steps
//! itself (sampling between them by interpolation, stopping on its own checks), and
//! none of diffsol's generic code is instantiated outside this crate.

#![warn(missing_docs)]

mod sparse_lu;
mod stepper;

pub use stepper::with_stepper;

/// An ODE system `x' = f(t, x)` with the product of its Jacobian and a vector.
pub trait Ode {
    /// The length of the state vector.
    fn len(&self) -> usize;
    /// Whether the state vector is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `dx = f(t, x)`.
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// `out = (∂f/∂x)(t, x) · v`.
    fn jacobian_times(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]);
}

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// Variable-order backward differentiation (stiff).
    Bdf,
    /// Fourth-order ESDIRK with an embedded third-order estimate (stiff).
    Esdirk34,
    /// TR-BDF2 (stiff).
    TrBdf2,
    /// Tsitouras 5(4), explicit: for comparison only, stiff systems need the others.
    Tsit45,
}

impl Method {
    /// The method's name, as a command line or a file writes it.
    pub fn name(self) -> &'static str {
        match self {
            Method::Bdf => "bdf",
            Method::Esdirk34 => "esdirk34",
            Method::TrBdf2 => "tr-bdf2",
            Method::Tsit45 => "tsit45",
        }
    }
}

/// How a system is integrated.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The method.
    pub method: Method,
    /// The relative tolerance.
    pub rtol: f64,
    /// Each state's absolute tolerance.
    pub atol: Vec<f64>,
    /// The integrator's own limit on the steps it takes; the caller usually keeps a
    /// stricter one with its own message.
    pub max_steps: usize,
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stepped {
    /// The time the step reached.
    pub t: f64,
    /// Whether that is the stop time ([`Stepper::set_stop_time`]).
    pub at_stop: bool,
}

/// The integrator's counts so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Statistics {
    /// Steps taken.
    pub steps: usize,
    /// Steps the error test rejected.
    pub error_test_failures: usize,
    /// Iterations of the nonlinear solver.
    pub nonlinear_iterations: usize,
}

/// An integrator part way through a run.
pub trait Stepper {
    /// Takes one step.
    ///
    /// # Errors
    /// The step failed (the error test or the Newton iteration could not be met).
    fn step(&mut self) -> Result<Stepped, Error>;
    /// The time and state of the last step.
    fn state(&self) -> (f64, &[f64]);
    /// The state at `t`, inside the last step, into `out`.
    ///
    /// # Errors
    /// `t` lies outside the last step.
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), Error>;
    /// Steps end exactly at `t`, which is then [`Stepped::at_stop`].
    ///
    /// # Errors
    /// `t` lies behind the integrator.
    fn set_stop_time(&mut self, t: f64) -> Result<(), Error>;
    /// The counts so far.
    fn statistics(&self) -> Statistics;
}

/// Why the integrator failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// diffsol's own error: a failed step, a singular Newton system, a time outside
    /// the last step.
    #[error(transparent)]
    Diffsol(#[from] diffsol::error::DiffsolError),
    /// The settings do not fit the system.
    #[error("{len} absolute tolerances for a system of {states} states")]
    Tolerances {
        /// The absolute tolerances given.
        len: usize,
        /// The system's states.
        states: usize,
    },
}
