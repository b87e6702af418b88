//! The bentaxis generator.
//!
//! Reads the checked model ([`model_dsl::ir::Model`]), lowers it into one hash-consed
//! expression DAG ([`sym::Graph`]), derives every body's motion by exact symbolic
//! differentiation ([`plan`]), verifies the model's closure conditions
//! ([`verify`]), assembles and structures the Newton–Euler equations of every body
//! into closed-form reaction solves ([`reactions`]), derives the free coordinates'
//! generalized forces and inertia by virtual power ([`dynamics`]), and emits the
//! generated crate and its equation listing ([`emit`]).
//!
//! Entry point: [`generate`].

#![warn(missing_docs)]

pub mod dynamics;
pub mod emit;
pub mod lower;
pub mod mechanics;
pub mod naming;
pub mod plan;
pub mod probe;
pub mod reactions;
pub mod stages;
pub mod sym;
pub mod verify;

use model_dsl::params::{ParamFile, ParamSpec};
use model_dsl::{Diagnostics, Source};

/// What regen produces.
pub struct Generated {
    /// Every generated file, with its path.
    pub files: Vec<emit::Emitted>,
    /// Each emitted function with its operation count.
    pub functions: Vec<(String, emit::Stats)>,
    /// The size of the expression DAG.
    pub nodes: usize,
}

/// Why regen could not produce the generated tree.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The model file has errors; `rendered` shows them with their source excerpts.
    #[error("{rendered}")]
    Model {
        /// The diagnostics with their source excerpts.
        rendered: String,
        /// The diagnostics themselves, with their spans.
        diagnostics: Diagnostics,
    },
    /// The reference parameter file has errors.
    #[error("{rendered}")]
    Params {
        /// The diagnostics with their source excerpts.
        rendered: String,
        /// The diagnostics themselves, with their spans.
        diagnostics: Diagnostics,
    },
}

/// The parameter specs of a model, for checking a parameter file against it.
pub fn param_specs(model: &model_dsl::ir::Model) -> Vec<ParamSpec<'_>> {
    model
        .params
        .iter()
        .map(|p| ParamSpec {
            name: &p.name,
            dim: p.dim,
            default: p.default,
            lower: p.lower,
            derived: p.derived.is_some(),
            family: p.family,
        })
        .collect()
}

/// Generates the crate from a model and the parameter file its closures are verified
/// with.
pub fn generate(model_source: Source, params_source: Source) -> Result<Generated, Error> {
    let model_err = |d: Diagnostics, src: &Source| Error::Model {
        rendered: d.render(src),
        diagnostics: d,
    };
    let model = model_dsl::load(model_source.clone()).map_err(|d| model_err(d, &model_source))?;
    let params_err = |d: Diagnostics| Error::Params {
        rendered: d.render(&params_source),
        diagnostics: d,
    };
    let file = ParamFile::parse(params_source.clone()).map_err(|d| params_err(d.into()))?;
    let base = file.resolve(&param_specs(&model)).map_err(params_err)?;
    let err =
        |d: Vec<model_dsl::Diagnostic>| model_err(Diagnostics { diagnostics: d }, &model_source);
    let (mut low, plan) = plan::plan(&model).map_err(err)?;
    let values = probe::param_values(&low.g, &plan, &base);
    let closure_errors = verify::verify_closures(&low, &plan, &values);
    if !closure_errors.is_empty() {
        return Err(err(closure_errors));
    }
    let reactions = reactions::build(&plan, &mut low, &values).map_err(err)?;
    let dynamics = dynamics::build(&plan, &mut low, &values).map_err(err)?;
    plan::check_finite(&low, &reactions.functions, &[]).map_err(err)?;
    plan::check_finite(&low, &dynamics.functions, &[]).map_err(err)?;
    let forms = stages::affine_forms(&mut low, &plan, &reactions, &dynamics);
    let stages = stages::build(&low, &plan, &reactions, &dynamics, &forms);
    // The stages compute new nodes too: the fields' affine forms.
    plan::check_finite(&low, &stages.functions, &[]).map_err(err)?;
    let input = emit::Input::new(&low, &plan, &reactions, &dynamics, &stages);
    let out = emit::emit(&input, &model_source.name);
    Ok(Generated {
        files: out.files,
        functions: out.functions,
        nodes: low.g.len(),
    })
}
