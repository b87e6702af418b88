//! The `bentaxis` command line.

use bentaxis::{Error, kinematics, output, params, report};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

/// bentaxis: noise-source analysis of bent-axis piston pumps.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the parameter set in SI units.
    Params {
        /// A parameter file (TOML); the reference pump if omitted.
        #[arg(long)]
        params: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = ParamsFormat::Json)]
        format: ParamsFormat,
    },
    /// Sample the motion of every part along a driven trajectory.
    Kinematics {
        /// Shaft speed in rpm: a number or an expression in t (seconds), e.g. "1500 + 2000*t".
        #[arg(long, allow_hyphen_values = true)]
        speed_rpm: String,
        /// Yoke angle in degrees: a number or an expression in t, e.g. "20 + 10*sin(2*pi*5*t)".
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: String,
        /// Length of the run in seconds.
        #[arg(long, allow_hyphen_values = true)]
        duration: f64,
        /// Samples per second.
        #[arg(long, allow_hyphen_values = true)]
        rate: f64,
        /// A parameter file (TOML); the reference pump if omitted.
        #[arg(long)]
        params: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = DataFormat::Json)]
        format: DataFormat,
        /// Where to write; standard output if omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum ParamsFormat {
    Json,
    Toml,
}

#[derive(Clone, Copy, ValueEnum)]
enum DataFormat {
    Json,
    Csv,
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Params { params, format } => {
            let p = params::load(params.as_deref())?;
            output::write_to(None, |out| match format {
                ParamsFormat::Json => report::params_json(&p, out),
                ParamsFormat::Toml => report::params_toml(&p, out),
            })
        }
        Command::Kinematics {
            speed_rpm,
            yoke_deg,
            duration,
            rate,
            params,
            format,
            out,
        } => {
            let drives = kinematics::Drives::parse(&speed_rpm, &yoke_deg)?;
            let p = params::load(params.as_deref())?;
            let traj = kinematics::trajectory(&drives, duration, rate)?;
            let rec = kinematics::evaluate(&p, &traj)?;
            output::write_to(out.as_deref(), |w| match format {
                DataFormat::Json => output::write_json(&rec, w),
                DataFormat::Csv => output::write_csv(&rec, w),
            })
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
