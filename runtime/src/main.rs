//! The `bentaxis` command line.

use bentaxis::scenario::{Given, Setting, Settings, Study};
use bentaxis::simulate::{Method, Start};
use bentaxis::spectrum::Window;
use bentaxis::{
    Error, contributions, figures, hydraulics, kinematics, output, params, report, review,
    simulate, summary, sweep,
};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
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
        speed_rpm: Option<String>,
        /// Yoke angle in degrees: a number or an expression in t, e.g. "20 + 10*sin(2*pi*5*t)".
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: Option<String>,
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
        speed_rpm: Option<String>,
        /// Yoke angle in degrees: a number or an expression in t.
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: Option<String>,
        /// The directory for timeseries.csv, summary.json, the spectra and
        /// scenario.toml, the study as run.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        study: StudyArgs,
        /// Split each case force's harmonics into the model's sources
        /// (contributions.csv): one more reaction solve per source and sample
        /// [default: on].
        #[arg(long, value_enum)]
        contributions: Option<Switch>,
        /// The drive line's torque on the shaft in N·m, an expression in t and w
        /// (the shaft speed, rad/s): the shaft then moves freely, from --speed-rpm.
        #[arg(long, allow_hyphen_values = true)]
        torque_nm: Option<String>,
        /// The drive line's inertia on a free shaft, kg·m² [default: 0].
        #[arg(long)]
        drive_inertia: Option<f64>,
        /// Hold the yoke with the reference position controller on the ram
        /// pressure, commanded by --yoke-deg: the yoke then moves freely.
        #[arg(long, value_enum)]
        yoke_control: Option<Switch>,
    },
    /// Simulate every combination of shaft speed and yoke angle, in parallel, and
    /// tabulate each channel's mean and shaft orders against them.
    Sweep {
        /// Shaft speeds in rpm, comma-separated: `1000,1500,2000`.
        #[arg(long)]
        speed_rpm: Option<String>,
        /// Yoke angles in degrees, comma-separated: `5,10,20,30,40`.
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: Option<String>,
        /// The directory for one table per channel, sweep.json and scenario.toml,
        /// the study as run.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        study: StudyArgs,
    },
    /// Write one self-contained HTML page of a `simulate` run (its summary, the
    /// harmonic and contribution tables, a transient's energy and the plots) or of a
    /// `sweep` (every operating point's figures or error, and the plots).
    Report {
        /// The directory `simulate --out` or `sweep --out` wrote.
        dir: PathBuf,
        /// Where to write the page; DIR/report.html if omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// The pump and the samples of a run, from a scenario file and the flags over it.
#[derive(clap::Args)]
struct SamplingArgs {
    /// A scenario file (TOML) that states the study; each flag given overrides the
    /// file's key of the same name.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Length of the run in seconds.
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Output samples per second.
    #[arg(long, allow_hyphen_values = true)]
    rate: Option<f64>,
    /// A parameter file (TOML); the reference pump if omitted.
    #[arg(long)]
    params: Option<PathBuf>,
}

impl SamplingArgs {
    /// The flags given, over the scenario file's settings.
    fn settings(&self, flags: Settings) -> Result<Settings, Error> {
        let file = match &self.scenario {
            Some(path) => Settings::load(path)?,
            None => Settings::default(),
        };
        let flags = Settings {
            duration: self.duration,
            rate: self.rate,
            params: self.params.clone(),
            ..flags
        };
        Ok(flags.or(file))
    }
}

/// What a study runs with, at one operating point or at each of a sweep.
#[derive(clap::Args)]
struct StudyArgs {
    #[command(flatten)]
    sampling: SamplingArgs,
    /// The integrator [default: bdf].
    #[arg(long, value_enum)]
    method: Option<Method>,
    /// Relative tolerance of the integrator [default: 1e-6].
    #[arg(long)]
    rtol: Option<f64>,
    /// How the cylinders start: the seed's rule, or a periodic steady state
    /// [default: seed].
    #[arg(long, value_enum)]
    start: Option<Start>,
    /// Friction at the joints: `off` reproduces the seed's simplification (4.3)
    /// [default: on].
    #[arg(long, value_enum)]
    friction: Option<Switch>,
    /// The window of the spectra; whole revolutions make `rectangular` exact
    /// [default: rectangular].
    #[arg(long, value_enum)]
    window: Option<Window>,
    /// Revolutions left out of the spectra at the start (the start-up transient)
    /// [default: 1].
    #[arg(long)]
    skip_revolutions: Option<usize>,
    /// SVG and PNG plots under DIR/plots [default: on].
    #[arg(long, value_enum)]
    plots: Option<Switch>,
    /// DIR/report.html, as `bentaxis report` writes it [default: off].
    #[arg(long, value_enum)]
    report: Option<Switch>,
    /// The tables' format; summaries are JSON. Parquet needs a build with
    /// `--features parquet` [default: csv].
    #[arg(long, value_enum)]
    format: Option<output::Format>,
}

impl StudyArgs {
    /// The flags given, over the scenario file's settings.
    fn settings(&self, flags: Settings) -> Result<Settings, Error> {
        self.sampling.settings(Settings {
            method: self.method,
            rtol: self.rtol,
            start: self.start,
            friction: self.friction.map(Switch::on),
            window: self.window,
            skip_revolutions: self.skip_revolutions,
            plots: self.plots.map(Switch::on),
            report: self.report.map(Switch::on),
            format: self.format,
            ..flags
        })
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Switch {
    On,
    Off,
}

impl Switch {
    fn on(self) -> bool {
        self == Switch::On
    }
}

/// A drive flag's text, as one operating point's expression.
fn expression(text: Option<String>) -> Option<Given> {
    text.map(|t| Given {
        setting: Setting::Expr(t),
        at: None,
    })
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

/// Creates the output directory and writes the study into it as `scenario.toml`.
fn prepare(out: &Path, study: &Study, command: &str) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.to_path_buf(),
        source,
    })?;
    output::write_to(Some(&out.join("scenario.toml")), |w| {
        w.write_all(study.to_toml(command).as_bytes())
    })
}

fn simulate_command(study: &Study, out: &Path) -> Result<(), Error> {
    study.format.available()?;
    let drives = study.drives()?;
    let torque = study.torque()?;
    let p = study.pump()?;
    let (duration, rate, opts, analysis) =
        (study.duration, study.rate, &study.options, &study.analysis);
    drives.check_yoke_range(&p, duration)?;
    prepare(out, study, "simulate")?;
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {percent:>3}% of simulated time, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let externs = hydraulics::Externs::for_model(&p);
    let progress = |f: f64| bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    let run = if study.is_free() {
        let coordinates = study.coordinates(&p, &drives, torque.as_ref());
        simulate::simulate_coordinates(&p, coordinates, duration, rate, opts, externs, &progress)
    } else {
        simulate::simulate(&p, &drives, duration, rate, opts, externs, &progress)
    };
    bar.finish_and_clear();
    let run = run?;
    let harmonics = summary::column_harmonics(&run, analysis);
    let mut summary = summary::summarize(
        &run,
        &p,
        opts,
        (duration, rate),
        analysis,
        harmonics.as_ref(),
    )?;
    if let Some(d) = &study.description {
        summary.description = Some(d.clone());
    }
    if let Some(e) = summary::energy(&run, &p)? {
        summary.energy = Some(e);
    }
    // A transient's lines move: its short-time spectra show them through the run.
    if run.free {
        let sgs = summary::spectrograms(&run);
        summary::spectrogram_table(&run, &sgs).write(out, "spectrogram", study.format)?;
        if study.plots {
            figures::write_transient(&run, &sgs, &out.join("plots"))?;
        }
    }
    let split = contributions::Contributions::of(&run, analysis, harmonics.as_ref());
    if study.plots
        && let Some((rev, table)) = &harmonics
    {
        figures::write_run(&run, rev, table, split.as_ref(), &out.join("plots"))?;
    }
    let format = study.format;
    if opts.contributions {
        use contributions::Contributions;
        summary.contributions = Some(Contributions::json(split.as_ref(), &run, opts.friction));
        Contributions::table(split.as_ref(), &run).write(out, "contributions", format)?;
    }
    summary::timeseries(&run).write(out, "timeseries", format)?;
    summary::harmonics_table(&run, harmonics.as_ref()).write(out, "harmonics", format)?;
    summary::spectra_table(&run, analysis).write(out, "spectra", format)?;
    output::write_to(Some(&out.join("summary.json")), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary.to_json())?;
        writeln!(w)
    })?;
    if study.report {
        write_report(out, None)?;
    }
    Ok(())
}

fn write_report(dir: &Path, out: Option<PathBuf>) -> Result<(), Error> {
    let page = review::html(dir)?;
    let path = out.unwrap_or_else(|| dir.join("report.html"));
    output::write_to(Some(&path), |w| w.write_all(page.as_bytes()))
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
            let study = sampling
                .settings(Settings {
                    speed_rpm: expression(speed_rpm),
                    yoke_deg: expression(yoke_deg),
                    ..Settings::default()
                })?
                .study()?;
            if study.is_free() {
                return Err(Error::Argument {
                    message: "kinematics samples prescribed motion; a free shaft (`torque_nm`) or a controlled yoke (`[control]`) moves as `bentaxis simulate` integrates it".into(),
                });
            }
            let drives = study.drives()?;
            let p = study.pump()?;
            drives.check_yoke_range(&p, study.duration)?;
            let traj = kinematics::trajectory(&drives, study.duration, study.rate)?;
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
            torque_nm,
            drive_inertia,
            yoke_control,
        } => {
            let mut study = study
                .settings(Settings {
                    speed_rpm: expression(speed_rpm),
                    yoke_deg: expression(yoke_deg),
                    contributions: contributions.map(Switch::on),
                    torque_nm: expression(torque_nm),
                    drive_inertia,
                    ..Settings::default()
                })?
                .study()?;
            match yoke_control {
                Some(Switch::On) if study.control.is_none() => {
                    study.control = Some(bentaxis::scenario::Control::reference());
                }
                Some(Switch::Off) => study.control = None,
                _ => {}
            }
            simulate_command(&study, &out)
        }
        Command::Report { dir, out } => write_report(&dir, out),
        Command::Sweep {
            speed_rpm,
            yoke_deg,
            out,
            study,
        } => {
            let list = |flag: &str, text: Option<String>| -> Result<Option<Given>, Error> {
                text.map(|t| {
                    Ok(Given {
                        setting: Setting::List(sweep::parse_list(flag, &t)?),
                        at: None,
                    })
                })
                .transpose()
            };
            let study = study
                .settings(Settings {
                    speed_rpm: list("--speed-rpm", speed_rpm)?,
                    yoke_deg: list("--yoke-deg", yoke_deg)?,
                    ..Settings::default()
                })?
                .study()?;
            sweep_command(&study, &out)
        }
    }
}

fn sweep_command(study: &Study, out: &Path) -> Result<(), Error> {
    study.format.available()?;
    let points = study.points()?;
    let p = study.pump()?;
    prepare(out, study, "sweep")?;
    let bar = indicatif::ProgressBar::new(points.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} operating points, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let results = sweep::sweep(
        &p,
        &points,
        study.duration,
        study.rate,
        &study.options,
        &study.analysis,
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
                entry["summary"] = r.summary.to_json();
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
            sweep::table(&ok, c).write(out, column, study.format)?;
        }
    }
    if study.plots && !ok.is_empty() {
        figures::write_sweep(&ok, &out.join("plots"))?;
    }
    output::write_to(Some(&out.join("sweep.json")), |w| {
        serde_json::to_writer_pretty(&mut *w, &serde_json::json!({"points": listing}))?;
        writeln!(w)
    })?;
    if study.report {
        write_report(out, None)?;
    }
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
            // Diagnostics of a file carry their own `error[E…]:` header.
            let text = e.to_string();
            if text.starts_with("error[") {
                eprint!("{text}");
            } else {
                eprintln!("error: {text}");
            }
            ExitCode::FAILURE
        }
    }
}
