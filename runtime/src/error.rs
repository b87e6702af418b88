//! The runtime's errors. Each names what was wrong and where: the file and line of a
//! bad parameter, the requirement an infeasible geometry breaks and the state at which
//! it breaks, the time and state at which a computation stopped being finite.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The parameter file does not parse or does not fit the model.
    #[error("{rendered}")]
    Params { rendered: String },

    #[error(transparent)]
    Infeasible(Box<Infeasible>),

    #[error(transparent)]
    FamilyBounds(Box<FamilyBounds>),

    #[error(transparent)]
    Closure(Box<ClosureFails>),

    /// The scenario file does not parse or has keys or values it cannot have.
    #[error("{rendered}")]
    Scenario { rendered: String },

    /// A drive expression does not parse or uses something it cannot.
    #[error("{what}: {rendered}")]
    Drive { what: String, rendered: String },

    /// A command-line value out of range.
    #[error("{message}")]
    Argument { message: String },

    #[error(transparent)]
    NonFinite(Box<NonFinite>),

    #[error(transparent)]
    Solver(Box<SolverFailed>),

    #[error(transparent)]
    Reactions(Box<ReactionsFailed>),

    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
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
#[error("the integrator ({method}) failed at t = {time:.9} s: {message}\n  state: {state}")]
pub struct SolverFailed {
    pub method: String,
    pub time: f64,
    pub state: String,
    pub message: String,
}

/// A reaction block's pivot vanished (the joints cannot hold the bodies in this
/// state), or the friction's fixed point did not converge.
#[derive(Debug, thiserror::Error)]
#[error("the reaction solve failed at t = {time:.9} s, {state}: {source}")]
pub struct ReactionsFailed {
    pub time: f64,
    pub state: String,
    pub source: crate::physics::reactions::Failure,
}
