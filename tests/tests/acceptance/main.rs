//! The acceptance tests of bentaxis in one binary, a module per subject, so that a
//! fresh `cargo test` links one executable instead of one per file. Each module's
//! doc says what it holds to what; `cargo test -p bentaxis-tests --test acceptance
//! MODULE::` runs one subject.

mod case_forces;
mod closed_form_stroke;
mod contributions;
mod corpus;
mod cv_joint;
mod dynamics;
mod edit_locality;
mod emitted_code;
mod finite_differences;
mod force_terms;
mod free;
mod friction;
mod hydraulics;
mod index_names;
mod limits;
mod members;
mod model_json;
mod plots;
mod reactions;
mod reference;
mod regen;
mod robustness;
mod scenarios;
mod seed_figures;
mod solver_stats;
mod sweep;
mod tidy;
mod zero_yoke;
