//! The `bentaxis` command line.

use bentaxis::simulate::{Method, Options, Start};
use bentaxis::{
    Error, contributions, hydraulics, kinematics, output, params, report, simulate, spectrum,
    summary,
};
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
    /// Integrate the hydraulics: cylinder pressures and flows, accumulators.
    Simulate {
        /// Shaft speed in rpm: a number or an expression in t (seconds).
        #[arg(long, allow_hyphen_values = true)]
        speed_rpm: String,
        /// Yoke angle in degrees: a number or an expression in t.
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: String,
        /// Length of the run in seconds.
        #[arg(long, allow_hyphen_values = true)]
        duration: f64,
        /// Output samples per second.
        #[arg(long, allow_hyphen_values = true)]
        rate: f64,
        /// A parameter file (TOML); the reference pump if omitted.
        #[arg(long)]
        params: Option<PathBuf>,
        /// The directory for timeseries.csv and summary.json.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value_t = MethodArg::Bdf)]
        method: MethodArg,
        /// Relative tolerance of the integrator.
        #[arg(long, default_value_t = 1e-6)]
        rtol: f64,
        /// How the cylinders start: the seed's rule, or a periodic steady state.
        #[arg(long, value_enum, default_value_t = StartArg::Seed)]
        start: StartArg,
        /// Friction at the joints: `off` reproduces the seed's simplification (4.3).
        #[arg(long, value_enum, default_value_t = Switch::On)]
        friction: Switch,
        /// The window of the spectra; whole revolutions make `rectangular` exact.
        #[arg(long, value_enum, default_value_t = WindowArg::Rectangular)]
        window: WindowArg,
        /// Revolutions left out of the spectra at the start (the start-up transient).
        #[arg(long, default_value_t = 1)]
        skip_revolutions: usize,
        /// Split each case force's harmonics into the model's sources
        /// (contributions.csv): one more reaction solve per source and sample.
        #[arg(long, value_enum, default_value_t = Switch::On)]
        contributions: Switch,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum WindowArg {
    Rectangular,
    Hann,
    Flattop,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Switch {
    On,
    Off,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Bdf,
    Esdirk34,
    TrBdf2,
    Tsit45,
}

#[derive(Clone, Copy, ValueEnum)]
enum StartArg {
    Seed,
    Periodic,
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

fn simulate_command(
    drives: &kinematics::Drives,
    p: &generated::Params,
    duration: f64,
    rate: f64,
    opts: &Options,
    analysis: &summary::Analysis,
    out: &std::path::Path,
) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {percent:>3}% of simulated time, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let externs = hydraulics::Externs::for_model(p)?;
    let run = simulate::simulate(p, drives, duration, rate, opts, externs, &|f| {
        bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64)
    });
    bar.finish_and_clear();
    let run = run?;
    let mut summary = summary::summarize(&run, p, opts, duration, rate)?;
    summary["harmonics"] = summary::harmonics_json(&run, analysis)?;
    if opts.contributions {
        use contributions::Contributions;
        let split = Contributions::of(&run, analysis);
        summary["contributions"] = Contributions::json(split.as_ref(), &run, opts.friction);
        output::write_to(Some(&out.join("contributions.csv")), |w| {
            Contributions::write_csv(split.as_ref(), &run, w)
        })?;
    }
    output::write_to(Some(&out.join("timeseries.csv")), |w| {
        summary::write_timeseries(&run, w)
    })?;
    output::write_to(Some(&out.join("harmonics.csv")), |w| {
        summary::write_harmonics(&run, analysis, w)
    })?;
    output::write_to(Some(&out.join("spectra.csv")), |w| {
        summary::write_spectra(&run, analysis, w)
    })?;
    output::write_to(Some(&out.join("summary.json")), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        writeln!(w)
    })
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
        Command::Simulate {
            speed_rpm,
            yoke_deg,
            duration,
            rate,
            params,
            out,
            method,
            rtol,
            start,
            friction,
            window,
            skip_revolutions,
            contributions,
        } => {
            let drives = kinematics::Drives::parse(&speed_rpm, &yoke_deg)?;
            let p = params::load(params.as_deref())?;
            let opts = Options {
                method: match method {
                    MethodArg::Bdf => Method::Bdf,
                    MethodArg::Esdirk34 => Method::Esdirk34,
                    MethodArg::TrBdf2 => Method::TrBdf2,
                    MethodArg::Tsit45 => Method::Tsit45,
                },
                rtol,
                start: match start {
                    StartArg::Seed => Start::Seed,
                    StartArg::Periodic => Start::Periodic,
                },
                friction: friction == Switch::On,
                contributions: contributions == Switch::On,
                ..Options::default()
            };
            let analysis = summary::Analysis {
                window: match window {
                    WindowArg::Rectangular => spectrum::Window::Rectangular,
                    WindowArg::Hann => spectrum::Window::Hann,
                    WindowArg::Flattop => spectrum::Window::FlatTop,
                },
                skip: skip_revolutions,
                ..summary::Analysis::default()
            };
            simulate_command(&drives, &p, duration, rate, &opts, &analysis, &out)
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
