//! The `bentaxis` command line.

use bentaxis::simulate::{Method, Options, Start};
use bentaxis::{
    Error, contributions, figures, hydraulics, kinematics, output, params, report, review,
    simulate, spectrum, summary, sweep,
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
        #[command(flatten)]
        sampling: SamplingArgs,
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
        /// The directory for timeseries.csv, summary.json and the spectra.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        study: StudyArgs,
        /// Split each case force's harmonics into the model's sources
        /// (contributions.csv): one more reaction solve per source and sample.
        #[arg(long, value_enum, default_value_t = Switch::On)]
        contributions: Switch,
        /// SVG and PNG plots of the case forces under DIR/plots.
        #[arg(long, value_enum, default_value_t = Switch::On)]
        plots: Switch,
    },
    /// Simulate every combination of shaft speed and yoke angle, in parallel, and
    /// tabulate each channel's mean and shaft orders against them.
    Sweep {
        /// Shaft speeds in rpm, comma-separated: `1000,1500,2000`.
        #[arg(long)]
        speed_rpm: String,
        /// Yoke angles in degrees, comma-separated: `5,10,20,30,40`.
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: String,
        /// The directory for one table per channel and sweep.json.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        study: StudyArgs,
        /// SVG and PNG plots of each channel against yoke angle and speed under
        /// DIR/plots.
        #[arg(long, value_enum, default_value_t = Switch::On)]
        plots: Switch,
    },
    /// Write one self-contained HTML page of a `simulate` run: its summary, the
    /// harmonic and contribution tables and the plots.
    Report {
        /// The directory `simulate --out` wrote.
        dir: PathBuf,
        /// Where to write the page; DIR/report.html if omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// The pump and the samples of a run.
#[derive(clap::Args)]
struct SamplingArgs {
    /// Length of the run in seconds.
    #[arg(long, allow_hyphen_values = true)]
    duration: f64,
    /// Output samples per second.
    #[arg(long, allow_hyphen_values = true)]
    rate: f64,
    /// A parameter file (TOML); the reference pump if omitted.
    #[arg(long)]
    params: Option<PathBuf>,
}

/// What a study runs with, at one operating point or at each of a sweep.
#[derive(clap::Args)]
struct StudyArgs {
    #[command(flatten)]
    sampling: SamplingArgs,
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
}

impl StudyArgs {
    fn options(&self) -> Options {
        Options {
            method: match self.method {
                MethodArg::Bdf => Method::Bdf,
                MethodArg::Esdirk34 => Method::Esdirk34,
                MethodArg::TrBdf2 => Method::TrBdf2,
                MethodArg::Tsit45 => Method::Tsit45,
            },
            rtol: self.rtol,
            start: match self.start {
                StartArg::Seed => Start::Seed,
                StartArg::Periodic => Start::Periodic,
            },
            friction: self.friction == Switch::On,
            ..Options::default()
        }
    }

    fn analysis(&self) -> summary::Analysis {
        summary::Analysis {
            window: match self.window {
                WindowArg::Rectangular => spectrum::Window::Rectangular,
                WindowArg::Hann => spectrum::Window::Hann,
                WindowArg::Flattop => spectrum::Window::FlatTop,
            },
            skip: self.skip_revolutions,
            ..summary::Analysis::default()
        }
    }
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
    study: &StudyArgs,
    opts: &Options,
    out: &std::path::Path,
    plots: bool,
) -> Result<(), Error> {
    let (duration, rate, analysis) = (
        study.sampling.duration,
        study.sampling.rate,
        &study.analysis(),
    );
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
    let harmonics = summary::column_harmonics(&run, analysis);
    summary["harmonics"] = summary::harmonics_json(&run, analysis, harmonics.as_ref())?;
    let split = contributions::Contributions::of(&run, analysis, harmonics.as_ref());
    if plots && let Some((rev, table)) = &harmonics {
        figures::write_run(&run, rev, table, split.as_ref(), &out.join("plots"))?;
    }
    if opts.contributions {
        use contributions::Contributions;
        summary["contributions"] = Contributions::json(split.as_ref(), &run, opts.friction);
        output::write_to(Some(&out.join("contributions.csv")), |w| {
            Contributions::write_csv(split.as_ref(), &run, w)
        })?;
    }
    output::write_to(Some(&out.join("timeseries.csv")), |w| {
        summary::write_timeseries(&run, w)
    })?;
    output::write_to(Some(&out.join("harmonics.csv")), |w| {
        summary::write_harmonics(&run, harmonics.as_ref(), w)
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
            sampling,
            format,
            out,
        } => {
            let drives = kinematics::Drives::parse(&speed_rpm, &yoke_deg)?;
            let p = params::load(sampling.params.as_deref())?;
            drives.check_yoke_range(&p, sampling.duration)?;
            let traj = kinematics::trajectory(&drives, sampling.duration, sampling.rate)?;
            let rec = kinematics::evaluate(&p, &traj)?;
            output::write_to(out.as_deref(), |w| match format {
                DataFormat::Json => output::write_json(&rec, w),
                DataFormat::Csv => output::write_csv(&rec, w),
            })
        }
        Command::Simulate {
            speed_rpm,
            yoke_deg,
            out,
            study,
            contributions,
            plots,
        } => {
            let drives = kinematics::Drives::parse(&speed_rpm, &yoke_deg)?;
            let p = params::load(study.sampling.params.as_deref())?;
            let opts = Options {
                contributions: contributions == Switch::On,
                ..study.options()
            };
            simulate_command(&drives, &p, &study, &opts, &out, plots == Switch::On)
        }
        Command::Report { dir, out } => {
            let page = review::html(&dir)?;
            let path = out.unwrap_or_else(|| dir.join("report.html"));
            output::write_to(Some(&path), |w| w.write_all(page.as_bytes()))
        }
        Command::Sweep {
            speed_rpm,
            yoke_deg,
            out,
            study,
            plots,
        } => {
            let speeds = sweep::parse_list("--speed-rpm", &speed_rpm)?;
            let yokes = sweep::parse_list("--yoke-deg", &yoke_deg)?;
            let p = params::load(study.sampling.params.as_deref())?;
            sweep_command(
                &p,
                &sweep::grid(&speeds, &yokes),
                &study,
                &out,
                plots == Switch::On,
            )
        }
    }
}

fn sweep_command(
    p: &generated::Params,
    points: &[sweep::Point],
    study: &StudyArgs,
    out: &std::path::Path,
    plots: bool,
) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let bar = indicatif::ProgressBar::new(points.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} operating points, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let (opts, analysis) = (study.options(), study.analysis());
    let results = sweep::sweep(
        p,
        points,
        study.sampling.duration,
        study.sampling.rate,
        &opts,
        &analysis,
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    let mut ok = Vec::new();
    let mut listing = Vec::new();
    let mut failed = Vec::new();
    for (point, r) in points.iter().zip(results) {
        let mut entry =
            serde_json::json!({"speed_rpm": point.speed_rpm, "yoke_deg": point.yoke_deg});
        match r {
            Ok(r) => {
                entry["summary"] = r.summary.clone();
                ok.push(r);
            }
            Err(e) => {
                entry["error"] = serde_json::json!(e.to_string());
                failed.push(format!("{} rpm, {}°: {e}", point.speed_rpm, point.yoke_deg));
            }
        }
        listing.push(entry);
    }
    if let Some(first) = ok.first() {
        for (c, column) in first.columns.iter().enumerate() {
            output::write_to(Some(&out.join(format!("{column}.csv"))), |w| {
                sweep::write_table(&ok, c, w)
            })?;
        }
    }
    if plots && !ok.is_empty() {
        figures::write_sweep(&ok, &out.join("plots"))?;
    }
    output::write_to(Some(&out.join("sweep.json")), |w| {
        serde_json::to_writer_pretty(&mut *w, &serde_json::json!({"points": listing}))?;
        writeln!(w)
    })?;
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Argument {
            message: format!(
                "{} of {} operating points failed (the others are written):\n  {}",
                failed.len(),
                points.len(),
                failed.join("\n  ")
            ),
        })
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
