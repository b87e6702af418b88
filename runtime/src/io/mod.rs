//! Files: reading inputs that are regular files of a sane size ([`input`]), run
//! directories that hold one complete run each ([`run_dir`]), writing a file
//! atomically or to a device, a FIFO or standard output ([`output`]), tables as CSV
//! or Parquet ([`table`]), and the parameter set as `bentaxis params` prints it
//! ([`params_text`]).

pub mod input;
pub mod output;
pub mod params_text;
pub mod run_dir;
pub mod table;
