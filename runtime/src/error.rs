//! The runtime's errors. Each names what was wrong and where: the file and line of a
//! bad parameter, the requirement an infeasible geometry breaks and the state at which
//! it breaks, the time and state at which a computation stopped being finite.

use std::path::PathBuf;

/// What can go wrong, by kind; each names what was wrong and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The parameter file does not parse or does not fit the model; `rendered`
    /// shows the diagnostics with their source excerpts.
    #[error("{rendered}")]
    Params {
        rendered: String,
        diagnostics: model_dsl::Diagnostics,
    },

    /// The geometry fails one of the model's feasibility requirements.
    #[error(transparent)]
    Infeasible(Box<Infeasible>),

    /// A family's bounds from the parameters are not whole numbers in order.
    #[error(transparent)]
    FamilyBounds(Box<FamilyBounds>),

    /// A closure condition of the model does not hold for these parameters.
    #[error(transparent)]
    Closure(Box<ClosureFails>),

    /// The scenario file does not parse or has keys or values it cannot have.
    #[error("{rendered}")]
    Scenario {
        rendered: String,
        diagnostics: model_dsl::Diagnostics,
    },

    /// A drive expression does not parse or uses something it cannot.
    #[error("{what}: {rendered}")]
    Drive {
        what: String,
        rendered: String,
        diagnostic: Box<model_dsl::Diagnostic>,
    },

    /// A setting of the study, or a combination of them, it cannot run with: a
    /// duration or rate out of range, a missing drive, a free coordinate where
    /// the study needs prescribed ones.
    #[error("{message}")]
    Setting { message: String },

    /// The model lacks what the runtime needs of it (hydraulics, an output a
    /// table reports).
    #[error("{message}")]
    Model { message: String },

    /// A free coordinate left the range the geometry is checked over.
    #[error(transparent)]
    LeftRange(Box<LeftRange>),

    /// A periodic start did not settle.
    #[error(
        "the periodic start did not settle within {revolutions} revolutions (to {tolerance:e} of the states)"
    )]
    Unsettled { revolutions: usize, tolerance: f64 },

    /// A file is not what bentaxis writes.
    #[error("{}: not the {what} bentaxis writes: {detail}", path.display())]
    Unreadable {
        path: PathBuf,
        what: &'static str,
        detail: String,
    },

    /// This build lacks what the study asks for.
    #[error("{message}")]
    Unavailable { message: String },

    /// A plot could not be drawn.
    #[error("the plot `{title}` could not be drawn: {message}")]
    Plot { title: String, message: String },

    /// Operating points of a sweep failed; the others are written.
    #[error("{} of {total} operating points failed (the others are written):\n  {}", failed.len(), failed.join("\n  "))]
    Sweep { failed: Vec<String>, total: usize },

    /// An evaluation produced NaN or infinity.
    #[error(transparent)]
    NonFinite(Box<NonFinite>),

    /// The integrator stopped.
    #[error(transparent)]
    Solver(Box<SolverFailed>),

    /// The reaction solve failed.
    #[error(transparent)]
    Reactions(Box<ReactionsFailed>),

    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A free coordinate left its range, at a time and state.
#[derive(Debug, thiserror::Error)]
#[error(
    "the free coordinate `{coordinate}` left its range {lo:.6} to {hi:.6} at t = {time:.9} s: it is {value:.6}\n  state: {state}"
)]
pub struct LeftRange {
    pub coordinate: String,
    pub lo: f64,
    pub hi: f64,
    pub value: f64,
    pub time: f64,
    pub state: String,
}

/// The geometry fails one of the model's feasibility requirements.
#[derive(Debug, thiserror::Error)]
#[error(
    "infeasible geometry: requirement `{requirement}` fails ({doc})\n  at {state}: margin {margin:.4e}{}\n  change {}\n  the requirement is declared in {}: `{source_location}`",
    if unit == "1" { String::new() } else { format!(" {unit}") },
    blame.iter().map(|b| format!("`{b}`")).collect::<Vec<_>>().join(" or "),
    generated::MODEL_SOURCE
)]
pub struct Infeasible {
    pub requirement: String,
    pub doc: String,
    pub margin: f64,
    pub unit: String,
    pub state: String,
    pub blame: Vec<String>,
    pub source_location: String,
}

/// A family's bounds are not whole numbers in order.
#[derive(Debug, thiserror::Error)]
#[error("parameter {} gives the family over `{index}` the bounds {lo}..{hi}; they must be whole numbers with {lo} <= {hi}", params.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", "))]
pub struct FamilyBounds {
    pub index: String,
    pub params: Vec<String>,
    pub lo: f64,
    pub hi: f64,
}

/// A closure condition of the model does not hold for these parameters.
#[derive(Debug, thiserror::Error)]
#[error(
    "closure `{closure}` does not hold for these parameters at {state}: |lhs - rhs| = {error:.3e} against {scale:.3e} (declared in {}: `{source_location}`)",
    generated::MODEL_SOURCE
)]
pub struct ClosureFails {
    pub closure: String,
    pub state: String,
    pub error: f64,
    pub scale: f64,
    pub source_location: String,
}

/// An evaluation produced NaN or infinity; nothing is written.
#[derive(Debug, thiserror::Error)]
#[error(
    "{entity} (declared in {}: `{source_location}`) is not finite at t = {time} s, {state}",
    generated::MODEL_SOURCE
)]
pub struct NonFinite {
    pub entity: String,
    pub source_location: String,
    pub time: f64,
    pub state: String,
}

/// The integrator stopped: it could not converge, or the state stopped being finite.
#[derive(Debug, thiserror::Error)]
#[error("the integrator ({method}) failed at t = {time:.9} s: {cause}\n  state: {state}")]
pub struct SolverFailed {
    pub method: String,
    pub time: f64,
    pub state: String,
    #[source]
    pub cause: SolverCause,
}

/// Why the integrator stopped.
#[derive(Debug, thiserror::Error)]
pub enum SolverCause {
    /// diffsol's own error: a failed step, a singular Newton system.
    #[error(transparent)]
    Diffsol(#[from] diffsol::error::DiffsolError),
    /// The run's own check: a state that is not finite, no progress.
    #[error("{0}")]
    Stopped(String),
}

/// A reaction block's pivot vanished (the joints cannot hold the bodies in this
/// state), or the friction's fixed point did not converge.
#[derive(Debug, thiserror::Error)]
#[error("the reaction solve failed at t = {time:.9} s, {state}: {source}")]
pub struct ReactionsFailed {
    pub time: f64,
    pub state: String,
    #[source]
    pub source: crate::physics::reactions::Failure,
}
