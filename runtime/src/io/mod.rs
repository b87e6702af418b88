//! Files: atomic writes and the kinematics' JSON and CSV ([`output`]), tables as CSV
//! or Parquet ([`table`]), and the parameter set as `bentaxis params` prints it
//! ([`params_text`]).

pub mod output;
pub mod params_text;
pub mod table;
