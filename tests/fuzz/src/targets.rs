//! The inputs bentaxis reads, each through its whole pipeline: a model through the
//! parser, the checker, the printer and the generator; a parameter file through
//! resolution and the feasibility sweep; a scenario file through the study it
//! states, its drives and grid, and (for some) a short run into a scratch
//! directory; a drive expression through parsing, evaluation and integration.
//! Any error is a fine outcome; a panic, or a broken invariant, is a finding.

use bentaxis::study::scenario::Settings;
use model_dsl::Source;
use std::path::Path;

/// What is fuzzed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// The model language.
    Model,
    /// Parameter files, against the shipped model.
    Params,
    /// Scenario files.
    Scenario,
    /// Drive expressions and torque laws.
    Drive,
}

impl Target {
    /// Every target, in the order a worker takes them.
    pub const ALL: [Target; 4] = [
        Target::Model,
        Target::Params,
        Target::Scenario,
        Target::Drive,
    ];

    /// Its name in reports and in a replay's key.
    pub fn name(self) -> &'static str {
        match self {
            Target::Model => "model",
            Target::Params => "params",
            Target::Scenario => "scenario",
            Target::Drive => "drive",
        }
    }

    /// The target of a name.
    pub fn named(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// How far an input went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Refused with an error (the usual end of a mutant).
    Refused,
    /// Accepted by the cheap stages.
    Accepted,
    /// Through the expensive last stage too: generated, run.
    Deep,
}

/// Runs `text` through `target`'s pipeline; `deep` lets it take the expensive last
/// stage, and `scratch` is a directory it may write a run into.
///
/// # Errors
/// A broken invariant, in words (a panic is caught by the caller).
pub fn run(target: Target, text: &str, deep: bool, scratch: &Path) -> Result<Outcome, String> {
    match target {
        Target::Model => model(text, deep),
        Target::Params => params(text),
        Target::Scenario => scenario(text, deep, scratch),
        Target::Drive => drive(text),
    }
}

/// Parse, check, print and parse again, and generate when `deep`.
fn model(text: &str, deep: bool) -> Result<Outcome, String> {
    let source = Source::new("mutant.bax", text);
    let Ok(file) = model_dsl::parser::parse(text) else {
        return Ok(Outcome::Refused);
    };
    // What the parser takes, the printer gives back in a form it takes again.
    let printed = model_dsl::printer::print_file(&file);
    let again = model_dsl::parser::parse(&printed)
        .map_err(|d| format!("the printed model does not parse: {}", d.message))?;
    if model_dsl::printer::print_file(&again) != printed {
        return Err("print → parse → print changes the text".into());
    }
    if model_dsl::load(source.clone()).is_err() {
        return Ok(Outcome::Refused);
    }
    if !deep {
        return Ok(Outcome::Accepted);
    }
    // The pump's mutants carry the pump's parameter names; the corpus's carry
    // their values as defaults.
    let params = if text.contains("param N:") {
        model_shipped::REFERENCE_PARAMS
    } else {
        ""
    };
    match codegen::generate(source, Source::new("params.toml", params)) {
        Ok(_) => Ok(Outcome::Deep),
        Err(_) => Ok(Outcome::Refused),
    }
}

/// Resolve against the shipped model and sweep the geometry.
fn params(text: &str) -> Result<Outcome, String> {
    match bentaxis::model::params::load_source(Source::new("mutant.toml", text)) {
        Ok(p) => {
            // An accepted parameter set evaluates finitely at the reference state.
            let q = generated::Coords::default();
            for b in &generated::BODIES {
                let m = b.motion_at(&p, &q, 1);
                if m.r_cg.iter().any(|x| x.is_nan()) {
                    return Err(format!("body `{}` is NaN at rest", b.name));
                }
            }
            Ok(Outcome::Accepted)
        }
        Err(_) => Ok(Outcome::Refused),
    }
}

/// The study a scenario states, its drives, grid and pump; when `deep`, a short run
/// of it into `scratch`.
fn scenario(text: &str, deep: bool, scratch: &Path) -> Result<Outcome, String> {
    let source = Source::new("mutant.toml", text);
    let Ok(settings) = Settings::parse(&source, scratch) else {
        return Ok(Outcome::Refused);
    };
    let Ok(mut study) = settings.study() else {
        return Ok(Outcome::Refused);
    };
    // The written study reads back as the same study.
    let written = study.to_toml("simulate");
    if let Ok(back) = Settings::parse(&Source::new("written.toml", written.clone()), scratch) {
        if back.study().is_err() {
            return Err(format!(
                "the study as written does not read back:\n{written}"
            ));
        }
    } else {
        return Err(format!(
            "the study as written is not a scenario:\n{written}"
        ));
    }
    let drives = study.drives();
    let _ = study.torque();
    let points = study.points();
    if study.pump().is_err() || drives.is_err() {
        return Ok(Outcome::Refused);
    }
    if !deep {
        return Ok(Outcome::Accepted);
    }
    // A short, cheap run of it: what it states, but a few milliseconds long.
    study.duration = study.duration.min(0.004);
    study.rate = study.rate.min(20_000.0);
    study.plots = false;
    study.report = false;
    study.options.contributions = false;
    study.options.max_wall = Some(std::time::Duration::from_secs(5));
    let out = scratch.join("run");
    let done = if points.is_ok_and(|p| p.len() > 1) {
        bentaxis::study::sweep(&study, &out, &|| {}).is_ok()
    } else {
        bentaxis::study::simulate(&study, &out, &|_| {}).is_ok()
    };
    if done {
        bentaxis::io::run_dir::complete(&out)
            .map_err(|e| format!("a run that succeeded is not complete: {e}"))?;
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(if done {
        Outcome::Deep
    } else {
        Outcome::Refused
    })
}

/// Parse as a drive and as a torque law, and evaluate and integrate them.
fn drive(text: &str) -> Result<Outcome, String> {
    let mut accepted = false;
    if let Ok(d) = bentaxis::model::drive::Drive::parse(text, "--speed-rpm", 1.0) {
        accepted = true;
        for t in [0.0, 1e-3, 0.25, 1.0, 1e6, -1.0] {
            let _ = d.at(t);
        }
        let _ = d.integral(0.0, 0.5);
    }
    if let Ok(law) = bentaxis::model::drive::Law::parse(text, "--torque-nm", 1.0) {
        accepted = true;
        for (t, w) in [(0.0, 0.0), (0.1, 157.0), (1e3, -1e3)] {
            let _ = law.at(t, w);
        }
    }
    if let Ok(d) = bentaxis::model::drive::Drives::parse(text, "20") {
        static PUMP: std::sync::OnceLock<generated::Params> = std::sync::OnceLock::new();
        let p = PUMP.get_or_init(bentaxis::model::params::reference);
        let _ = d.check_yoke_range(p, 0.1);
        let _ = bentaxis::physics::kinematics::trajectory(&d, 0.01, 1000.0);
    }
    Ok(if accepted {
        Outcome::Accepted
    } else {
        Outcome::Refused
    })
}
