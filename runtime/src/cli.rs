//! The `bentaxis` command line: its flags, and the studies they state. The binary
//! runs [`main`]; the Python package states its studies through [`study()`], so that
//! a keyword argument means what its flag means and is refused as it is.

use crate::analysis::spectrum::Window;
use crate::run::simulate::{Method, Start};
use crate::study::boundary::Boundary;
use crate::study::leakage::Leakage;
use crate::study::scenario::{Given, Setting, Settings, Study};
use crate::{Error, io::output, io::params_text, model::params, study, study::sweep};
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
        /// Where to write: a file (a symlink is followed; a device or a FIFO is
        /// written as it is), or `-` or nothing for standard output.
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
        /// Run only the K-th of N disjoint parts of the grid (1 <= K <= N), e.g.
        /// `--shard $SLURM_ARRAY_TASK_ID/8`; `bentaxis merge` joins the parts.
        #[arg(long)]
        shard: Option<String>,
        #[command(flatten)]
        study: StudyArgs,
    },
    /// Join the parts of a sharded sweep (`sweep --shard K/N`) into the directory
    /// the whole sweep would have written.
    Merge {
        /// The parts' directories, all N of them, in any order.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The directory for the whole sweep.
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw the pump again and again within its tolerances and simulate each at one
    /// operating point: every sample's lines on the case, and per channel and order
    /// their percentiles beside the nominal pump's.
    Montecarlo {
        /// Shaft speed in rpm.
        #[arg(long)]
        speed_rpm: Option<f64>,
        /// Yoke angle in degrees.
        #[arg(long, allow_hyphen_values = true)]
        yoke_deg: Option<f64>,
        /// The tolerances (TOML): each key a parameter, each value
        /// `{ normal = SIGMA }`, `{ uniform = HALF_WIDTH }` or `{ range = [LO, HI] }`;
        /// the scenario's [tolerances] if omitted.
        #[arg(long)]
        tolerances: Option<PathBuf>,
        /// The number of pumps drawn, besides the nominal one [default: 100].
        #[arg(long)]
        samples: Option<usize>,
        /// The seed the draws come from: the same seed draws the same pumps
        /// [default: 1].
        #[arg(long)]
        seed: Option<u64>,
        /// The directory for the tables, montecarlo.json and scenario.toml, the
        /// study as run.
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
        /// Where to write the page: a file, or `-` for standard output;
        /// DIR/report.html (listed in the run's manifest) if omitted.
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
    /// The most steps the integrator may take before the run stops [default:
    /// 2000000].
    #[arg(long)]
    max_steps: Option<usize>,
    /// The most wall-clock seconds a run may take before it stops with the time
    /// and the state reached [default: no limit].
    #[arg(long)]
    max_wall_time: Option<f64>,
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
    /// Hold the discharge side at this absolute pressure, Pa, in place of the HPA's
    /// gas: with `--start periodic`, a steady operating point [default: the HPA].
    #[arg(long)]
    discharge_pa: Option<f64>,
    /// Hold the suction side at this absolute pressure, Pa, in place of the LPA's gas
    /// [default: the LPA].
    #[arg(long)]
    suction_pa: Option<f64>,
    /// How the oil leaks: the seed's efficiency map, or laminar flow through the
    /// pistons' annuli and the valve plate's lands [default: the parameter file's
    /// `leakage_gaps`, the map for the reference pump].
    #[arg(long, value_enum)]
    leakage: Option<Leakage>,
}

impl StudyArgs {
    /// The flags given, over the scenario file's settings.
    fn settings(&self, flags: Settings) -> Result<Settings, Error> {
        self.sampling.settings(Settings {
            method: self.method,
            rtol: self.rtol,
            start: self.start,
            max_steps: self.max_steps,
            max_wall_time: self.max_wall_time,
            friction: self.friction.map(Switch::on),
            window: self.window,
            skip_revolutions: self.skip_revolutions,
            plots: self.plots.map(Switch::on),
            report: self.report.map(Switch::on),
            format: self.format,
            boundary: Boundary {
                discharge_pa: self.discharge_pa,
                suction_pa: self.suction_pa,
            },
            leakage: self.leakage,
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

/// Refuses `--out -` for a command that writes a directory of files.
fn directory(command: &str, out: &Path) -> Result<(), Error> {
    if out.as_os_str() == "-" {
        return Err(Error::Setting {
            message: format!(
                "`{command}` writes a directory of files; `--out -` (standard output) is for `kinematics` and `report`"
            ),
        });
    }
    Ok(())
}

/// Runs a `simulate` study with a progress bar on a terminal.
fn simulate_command(study: &Study, out: &Path) -> Result<(), Error> {
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {percent:>3}% of simulated time, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let progress = |f: f64| bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    let done = study::simulate(study, out, &progress);
    bar.finish_and_clear();
    done.map(|_| ())
}

/// Runs a `sweep` study with a progress bar on a terminal.
fn sweep_command(study: &Study, out: &Path) -> Result<(), Error> {
    let points = study.points()?.len();
    let bar = indicatif::ProgressBar::new(points as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} operating points, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let done = study::sweep(study, out, &|| bar.inc(1));
    bar.finish_and_clear();
    done
}

/// Runs a Monte Carlo study with a progress bar on a terminal.
fn montecarlo_command(study: &Study, out: &Path) -> Result<(), Error> {
    let samples = study.samples.unwrap_or(study::montecarlo::DEFAULT_SAMPLES);
    let bar = indicatif::ProgressBar::new(samples as u64 + 1);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} pumps, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template"),
    );
    let done = study::montecarlo::montecarlo(study, out, &|| bar.inc(1));
    bar.finish_and_clear();
    done
}

/// Says on standard error where the run's files are, and its page if it has one.
fn finished(study: &Study, out: &Path) {
    if study.report {
        eprintln!("bentaxis: open {}", out.join("report.html").display());
    } else {
        eprintln!("bentaxis: wrote {}", out.display());
    }
}

/// Says on standard error what the study chose where it was not told.
fn announce(study: &Study) {
    for line in &study.chosen {
        eprintln!("bentaxis: {line}");
    }
}

fn kinematics_study(
    speed_rpm: Option<String>,
    yoke_deg: Option<String>,
    sampling: &SamplingArgs,
) -> Result<Study, Error> {
    sampling
        .settings(Settings {
            speed_rpm: expression(speed_rpm),
            yoke_deg: expression(yoke_deg),
            ..Settings::default()
        })?
        .study()
}

fn simulate_study(
    speed_rpm: Option<String>,
    yoke_deg: Option<String>,
    study: &StudyArgs,
    contributions: Option<Switch>,
    torque_nm: Option<String>,
    drive_inertia: Option<f64>,
    yoke_control: Option<Switch>,
) -> Result<Study, Error> {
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
            study.control = Some(crate::study::scenario::Control::reference());
        }
        Some(Switch::Off) => study.control = None,
        _ => {}
    }
    Ok(study)
}

/// The study that `bentaxis simulate ARGS` or `bentaxis kinematics ARGS` states
/// (`args` begin with the command; `--out` may be left out), and what it chose
/// where it was not told.
///
/// # Errors
/// What the command line refuses, with its message: an unknown flag, a bad value,
/// a study that cannot be stated.
pub fn study(args: &[String]) -> Result<Study, Error> {
    let mut argv = vec!["bentaxis".to_string()];
    argv.extend(args.iter().cloned());
    if args.first().is_some_and(|c| c == "simulate") && !args.iter().any(|a| a == "--out") {
        // In memory, nothing is written; the flag is the command line's to require.
        argv.extend(["--out".to_string(), ".".to_string()]);
    }
    let cli = Cli::try_parse_from(argv).map_err(|e| Error::Setting {
        message: e.render().to_string().trim_end().to_string(),
    })?;
    match cli.command {
        Command::Simulate {
            speed_rpm,
            yoke_deg,
            study,
            contributions,
            torque_nm,
            drive_inertia,
            yoke_control,
            ..
        } => simulate_study(
            speed_rpm,
            yoke_deg,
            &study,
            contributions,
            torque_nm,
            drive_inertia,
            yoke_control,
        ),
        Command::Kinematics {
            speed_rpm,
            yoke_deg,
            sampling,
            ..
        } => kinematics_study(speed_rpm, yoke_deg, &sampling),
        _ => Err(Error::Setting {
            message: "a study is stated by `simulate` or `kinematics` flags".into(),
        }),
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Params { params, format } => {
            let p = params::load(params.as_deref())?;
            output::write_to(None, |out| match format {
                ParamsFormat::Json => params_text::params_json(&p, out),
                ParamsFormat::Toml => params_text::params_toml(&p, out),
            })
        }
        Command::Kinematics {
            speed_rpm,
            yoke_deg,
            sampling,
            format,
            out,
        } => {
            let study = kinematics_study(speed_rpm, yoke_deg, &sampling)?;
            announce(&study);
            let out = out.filter(|p| p.as_os_str() != "-");
            study::kinematics(&study, out.as_deref(), matches!(format, DataFormat::Csv))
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
            directory("simulate", &out)?;
            let study = simulate_study(
                speed_rpm,
                yoke_deg,
                &study,
                contributions,
                torque_nm,
                drive_inertia,
                yoke_control,
            )?;
            announce(&study);
            simulate_command(&study, &out)?;
            finished(&study, &out);
            Ok(())
        }
        Command::Report { dir, out } => {
            let to = match out {
                None => study::PageTo::Run,
                Some(p) if p.as_os_str() == "-" => study::PageTo::Stdout,
                Some(p) => study::PageTo::File(p),
            };
            study::report(&dir, &to)
        }
        Command::Sweep {
            speed_rpm,
            yoke_deg,
            out,
            shard,
            study,
        } => {
            directory("sweep", &out)?;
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
                    shard: shard
                        .map(|s| sweep::Shard::parse("--shard", &s))
                        .transpose()
                        .map_err(|message| Error::Setting { message })?,
                    ..Settings::default()
                })?
                .study()?;
            announce(&study);
            sweep_command(&study, &out)?;
            finished(&study, &out);
            Ok(())
        }
        Command::Merge { dirs, out } => {
            directory("merge", &out)?;
            study::merge::merge(&dirs, &out)
        }
        Command::Montecarlo {
            speed_rpm,
            yoke_deg,
            tolerances,
            samples,
            seed,
            out,
            study,
        } => {
            directory("montecarlo", &out)?;
            let number = |v: Option<f64>| {
                v.map(|v| Given {
                    setting: Setting::Number(v),
                    at: None,
                })
            };
            let tolerances = tolerances
                .map(|path| study::tolerances::Tolerances::load(&path))
                .transpose()?;
            let study = study
                .settings(Settings {
                    speed_rpm: number(speed_rpm),
                    yoke_deg: number(yoke_deg),
                    tolerances,
                    samples,
                    seed,
                    ..Settings::default()
                })?
                .study()?;
            announce(&study);
            montecarlo_command(&study, &out)?;
            finished(&study, &out);
            Ok(())
        }
    }
}

/// The `bentaxis` program: parses the command line, runs it, and reports an error
/// on standard error with a failing exit code.
pub fn main() -> ExitCode {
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
