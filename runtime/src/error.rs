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
        /// The diagnostics rendered with excerpts of the file: the message.
        rendered: String,
        /// The diagnostics themselves, each with its code and spans into the file.
        diagnostics: model_dsl::Diagnostics,
    },

    /// The geometry fails one of the model's feasibility requirements.
    #[error(transparent)]
    Infeasible(Box<Infeasible>),

    /// A family's bounds from the parameters are not whole numbers in order.
    #[error(transparent)]
    FamilyBounds(Box<FamilyBounds>),

    /// A coordinate's range, from the parameters, is empty.
    #[error(
        "the range of the coordinate `{coordinate}` is empty: it runs from {lo} to {hi} (declared in model-dsl/models/pump.bax: `{source_location}`); change {}",
        params.join(", ")
    )]
    EmptyRange {
        /// The coordinate.
        coordinate: String,
        /// The lower end the parameters give, SI.
        lo: f64,
        /// The upper end, SI: below `lo`.
        hi: f64,
        /// The parameters the range reads.
        params: Vec<String>,
        /// The model entity that declares the coordinate.
        source_location: String,
    },

    /// A closure condition of the model does not hold for these parameters.
    #[error(transparent)]
    Closure(Box<ClosureFails>),

    /// The scenario file does not parse or has keys or values it cannot have.
    #[error("{rendered}")]
    Scenario {
        /// The diagnostics rendered with excerpts of the file: the message.
        rendered: String,
        /// The diagnostics themselves, each with its code and spans into the file.
        diagnostics: model_dsl::Diagnostics,
    },

    /// A drive expression does not parse or uses something it cannot.
    #[error("{what}: {rendered}")]
    Drive {
        /// `bad expression for` and the flag or key that gave it (`--speed-rpm`).
        what: String,
        /// The diagnostic rendered against the expression's text, from a new line.
        rendered: String,
        /// The diagnostic itself, its spans into the expression's text.
        diagnostic: Box<model_dsl::Diagnostic>,
    },

    /// A setting of the study, or a combination of them, it cannot run with: a
    /// duration or rate out of range, a missing drive, a free coordinate where
    /// the study needs prescribed ones.
    #[error("{message}")]
    Setting {
        /// What is wrong, naming the flag or key and what it takes.
        message: String,
    },

    /// The model lacks what the runtime needs of it (hydraulics, an output a
    /// table reports).
    #[error("{message}")]
    Model {
        /// What the model lacks, and what needs it.
        message: String,
    },

    /// A free coordinate left the range the geometry is checked over.
    #[error(transparent)]
    LeftRange(Box<LeftRange>),

    /// A periodic start did not settle.
    #[error(
        "the periodic start did not settle within {revolutions} revolutions (to {tolerance:e} of the states)"
    )]
    Unsettled {
        /// The revolutions run without settling.
        revolutions: usize,
        /// The largest change of a member's state over a revolution that counts as
        /// settled, relative to the state (to 1e5 at least): ten times the run's
        /// relative tolerance.
        tolerance: f64,
    },

    /// A file is not what bentaxis writes.
    #[error("{}: not the {what} bentaxis writes: {detail}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What it should be: `summary.json`, `sweep.json`.
        what: &'static str,
        /// The parser's message; for `summary.json`, with the key it failed at.
        detail: String,
    },

    /// An input file that is not one bentaxis reads: not a regular file, too large,
    /// not text.
    #[error("{}: the {what} {reason}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What it was given as: `parameter file`, `scenario file`.
        what: &'static str,
        /// Why it is refused: `is a character device, not a regular file`.
        reason: String,
    },

    /// Another run holds the output directory.
    #[error("{}: another bentaxis run is writing this directory ({holder}); wait for it, or choose another --out", path.display())]
    Busy {
        /// The run directory.
        path: PathBuf,
        /// Who holds it, as it wrote itself into the lock: command, process, start.
        holder: String,
    },

    /// The output directory holds files that no bentaxis run wrote, which a run
    /// will not remove.
    #[error(
        "{}: it holds {} that no bentaxis run wrote ({}{}); choose an empty or new directory for --out",
        path.display(),
        if files.len() == 1 { "a file" } else { "files" },
        files.iter().take(5).map(String::as_str).collect::<Vec<_>>().join(", "),
        if files.len() > 5 { format!(" and {} more", files.len() - 5) } else { String::new() }
    )]
    Foreign {
        /// The run directory.
        path: PathBuf,
        /// The files, relative to it.
        files: Vec<String>,
    },

    /// A directory that does not hold a complete run.
    #[error("{}: not a complete bentaxis run: {reason}", path.display())]
    Incomplete {
        /// The directory.
        path: PathBuf,
        /// Why: no manifest, a file missing or changed since the run.
        reason: String,
    },

    /// This build lacks what the study asks for.
    #[error("{message}")]
    Unavailable {
        /// What is missing, and how to build it in.
        message: String,
    },

    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::DrawError),

    /// Operating points of a sweep failed; the others are written.
    #[error("{} of {total} operating points failed (the others are written):\n  {}", failed.len(), failed.join("\n  "))]
    Sweep {
        /// Each failed point with its error: `1500 rpm, 20°: …`.
        failed: Vec<String>,
        /// The number of operating points in the sweep.
        total: usize,
    },

    /// Samples of a Monte Carlo study failed; the others are written.
    #[error("{} of {total} samples failed (the others are written; montecarlo.json has each one's draws):\n  {}", failed.len(), failed.join("\n  "))]
    Samples {
        /// Each failed sample with its error: `sample 17: …`.
        failed: Vec<String>,
        /// The number of samples drawn.
        total: usize,
    },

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
        /// The file or directory; `<stdout>` for standard output.
        path: PathBuf,
        /// The error of the read or write.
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
    /// The coordinate's name in the model (`theta`).
    pub coordinate: String,
    /// The low end of its range, in its SI unit (rad for an angle).
    pub lo: f64,
    /// The high end of its range, in the same unit.
    pub hi: f64,
    /// Its value at that sample, in the same unit.
    pub value: f64,
    /// The time of the sample it was found outside at, s.
    pub time: f64,
    /// The state vector there as text: each state's name and value.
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
    /// The requirement's name in the model.
    pub requirement: String,
    /// The model's doc comment on it.
    pub doc: String,
    /// Its margin at the worst state of the grid, in `unit`: negative, or NaN.
    pub margin: f64,
    /// The SI unit of the margin; `1` for a pure number.
    pub unit: String,
    /// The worst state as text: the coordinates, and a family requirement's member.
    pub state: String,
    /// The parameters to change for it to hold.
    pub blame: Vec<String>,
    /// Its declaration in the model file: `requirement NAME`, or
    /// `family i / requirement NAME`.
    pub source_location: String,
}

/// A family's bounds are not whole numbers in order.
#[derive(Debug, thiserror::Error)]
#[error("parameter {} gives the family over `{index}` the bounds {lo}..{hi}; they must be whole numbers with {lo} <= {hi}", params.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", "))]
pub struct FamilyBounds {
    /// The name of the family's index (`i`).
    pub index: String,
    /// The parameters the bounds read.
    pub params: Vec<String>,
    /// The lower bound the parameters give.
    pub lo: f64,
    /// The upper bound the parameters give.
    pub hi: f64,
}

/// A closure condition of the model does not hold for these parameters.
#[derive(Debug, thiserror::Error)]
#[error(
    "closure `{closure}` does not hold for these parameters at {state}: |lhs - rhs| = {error:.3e} against {scale:.3e} (declared in {}: `{source_location}`)",
    generated::MODEL_SOURCE
)]
pub struct ClosureFails {
    /// The closure's name in the model.
    pub closure: String,
    /// The worst state as text: the coordinates, and a family closure's member.
    pub state: String,
    /// The largest component of |lhs − rhs| there.
    pub error: f64,
    /// The largest of |lhs| and |rhs| there, which `error` is judged against: the
    /// closure holds to 1e-9 of it (plus 1e-14).
    pub scale: f64,
    /// Its declaration in the model file (`closure NAME`).
    pub source_location: String,
}

/// An evaluation produced NaN or infinity; nothing is written.
#[derive(Debug, thiserror::Error)]
#[error(
    "{entity} (declared in {}: `{source_location}`) is not finite at t = {time} s, {state}",
    generated::MODEL_SOURCE
)]
pub struct NonFinite {
    /// What was not finite, by name: a body's motion, an output, a time-series column.
    pub entity: String,
    /// Its declaration in the model file (`body NAME`, `family i / output NAME`).
    pub source_location: String,
    /// The time of the sample, s.
    pub time: f64,
    /// The state there as text: the coordinates (and member) along a trajectory, the
    /// state vector in a simulation.
    pub state: String,
}

/// The integrator stopped: it could not converge, or the state stopped being finite.
#[derive(Debug, thiserror::Error)]
#[error("the integrator ({method}) failed at t = {time:.9} s: {cause}\n  state: {state}")]
pub struct SolverFailed {
    /// The integrator's name (`bdf`).
    pub method: String,
    /// The integrator's time when it stopped, s.
    pub time: f64,
    /// The state vector then as text: each state's name and value.
    pub state: String,
    /// Why it stopped.
    #[source]
    pub cause: SolverCause,
}

/// Why the integrator stopped.
#[derive(Debug, thiserror::Error)]
pub enum SolverCause {
    /// The integrator's own error: a failed step, a singular Newton system (diffsol's
    /// error is its source).
    #[error(transparent)]
    Integrator(#[from] integrate::Error),
    /// The run's own check: a state that is not finite, no progress.
    #[error("{0}")]
    Stopped(String),
}

/// A reaction block's pivot vanished (the joints cannot hold the bodies in this
/// state), or the friction's fixed point did not converge.
#[derive(Debug, thiserror::Error)]
#[error("the reaction solve failed at t = {time:.9} s, {state}: {source}")]
pub struct ReactionsFailed {
    /// The time of the evaluation, s.
    pub time: f64,
    /// The coordinates there as text; a moving one's rate and acceleration too.
    pub state: String,
    /// Why the solve failed.
    #[source]
    pub source: crate::physics::reactions::Failure,
}
