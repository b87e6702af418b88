//! The runtime's errors. Each names what was wrong and where: the file and line of a
//! bad parameter, the requirement an infeasible geometry breaks and the state at which
//! it breaks, the time and state at which a computation stopped being finite.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The parameter file does not parse or does not fit the model.
    #[error("{rendered}")]
    Params { rendered: String },

    /// The geometry fails one of the model's feasibility requirements.
    #[error(
        "infeasible geometry: requirement `{requirement}` fails ({doc})\n  at {state}: margin {margin:.4e}{}\n  change {}\n  the requirement is declared at {source_location}",
        if unit == "1" { String::new() } else { format!(" {unit}") },
        blame.iter().map(|b| format!("`{b}`")).collect::<Vec<_>>().join(" or ")
    )]
    Infeasible {
        requirement: String,
        doc: String,
        margin: f64,
        unit: String,
        state: String,
        blame: Vec<String>,
        source_location: String,
    },

    /// A family's bounds are not whole numbers in order.
    #[error("parameter {} gives the family over `{index}` the bounds {lo}..{hi}; they must be whole numbers with {lo} <= {hi}", params.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", "))]
    FamilyBounds {
        index: String,
        params: Vec<String>,
        lo: f64,
        hi: f64,
    },

    /// A closure condition of the model does not hold for these parameters.
    #[error(
        "closure `{closure}` does not hold for these parameters at {state}: |lhs - rhs| = {error:.3e} against {scale:.3e} (declared at {source_location})"
    )]
    Closure {
        closure: String,
        state: String,
        error: f64,
        scale: f64,
        source_location: String,
    },

    /// A drive expression does not parse or uses something it cannot.
    #[error("{what}: {rendered}")]
    Drive { what: String, rendered: String },

    /// A command-line value out of range.
    #[error("{message}")]
    Argument { message: String },

    /// An evaluation produced NaN or infinity; nothing is written.
    #[error("{entity} (declared at {source_location}) is not finite at t = {time} s, {state}")]
    NonFinite {
        entity: String,
        source_location: String,
        time: f64,
        state: String,
    },

    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}
