//! Running a study: the one entry the command line, the benches and other programs
//! call. A study ([`Study`], from a scenario file and flags: [`scenario`]) is run
//! into an output directory: [`simulate()`] one operating point or transient,
//! [`sweep()`] a grid of them (reduced by [`mod@sweep`]), [`kinematics()`] the
//! motion alone (its files: [`kinematics_file`]), and [`report`] a run's page.

pub mod boundary;
pub mod kinematics_file;
pub mod leakage;
pub mod merge;
pub mod montecarlo;
pub mod sampling;
pub mod scenario;
pub mod sweep;
pub mod tolerances;

use crate::Error;
use crate::analysis::contributions::Contributions;
use crate::analysis::summary::{self, Analysis};
use crate::analysis::summary_file::Summary;
use crate::analysis::sweep::Point;
use crate::io::output;
use crate::io::run_dir::{self, RunDir};
use crate::physics::{hydraulics, kinematics};
use crate::render::{figures, report as page};
use crate::run::simulate::{self, Run};
use scenario::Study;
use std::path::Path;

/// Takes the run directory `out` for `command` and writes the study into it as
/// `scenario.toml`.
fn prepare(out: &Path, study: &Study, command: &str) -> Result<RunDir, Error> {
    let dir = RunDir::create(out, command)?;
    output::write_to(Some(&dir.staging().join("scenario.toml")), |w| {
        w.write_all(study.to_toml(command).as_bytes())
    })?;
    Ok(dir)
}

/// Writes `document` as the study's listing `name` (`sweep.json`,
/// `montecarlo.json`) into `dir`'s staging, the page if `report` asks for it, and
/// moves the run in. What failed is the study's result too (the listing says why):
/// the directory is complete either way, and then `failed` comes back as
/// `error(failed)`.
fn finish_listing(
    dir: RunDir,
    name: &str,
    document: &serde_json::Value,
    report: bool,
    failed: Vec<String>,
    error: impl FnOnce(Vec<String>) -> Error,
) -> Result<(), Error> {
    output::write_json(&dir.staging().join(name), document)?;
    if report {
        staged_report(&dir)?;
    }
    dir.finish()?;
    if failed.is_empty() {
        Ok(())
    } else {
        Err(error(failed))
    }
}

/// [`finish_listing`] of a sweep of `total` points, whole or merged from its parts.
fn finish_sweep(
    dir: RunDir,
    document: &serde_json::Value,
    report: bool,
    failed: Vec<String>,
    total: usize,
) -> Result<(), Error> {
    finish_listing(dir, "sweep.json", document, report, failed, |failed| {
        Error::Sweep { failed, total }
    })
}

/// Writes the page of the run staged in `dir` into it, as `report.html`.
fn staged_report(dir: &RunDir) -> Result<(), Error> {
    let staging = dir.staging();
    let files = dir.staged()?;
    let html = page::html(&page::RunFiles {
        dir: &staging,
        shown: dir.root(),
        files: &files,
    })?;
    output::write_to(Some(&staging.join("report.html")), |w| {
        w.write_all(html.as_bytes())
    })
}

/// What a `simulate` study produced: the run, its summary (as `summary.json` holds
/// it), its harmonics and its sources' shares.
pub struct Simulation {
    /// The sampled run.
    pub run: Run,
    /// Its summary, as written to `summary.json`.
    pub summary: Summary,
    /// Every column's shaft orders over the analysed revolutions, if the run has
    /// a whole one.
    pub harmonics: Option<summary::Harmonics>,
    /// The case forces' harmonics split by source, if the run recorded the
    /// sources' shares.
    pub contributions: Option<Contributions>,
    /// Whether the study asked for the split.
    split: bool,
    /// A transient's short-time spectra of the case channels.
    spectrograms: Option<Vec<(usize, crate::analysis::spectrum::Spectrogram)>>,
}

impl Simulation {
    /// `timeseries.csv`'s table.
    pub fn timeseries(&self) -> crate::io::table::Table {
        summary::timeseries(&self.run)
    }

    /// `harmonics.csv`'s table.
    pub fn harmonics_table(&self) -> crate::io::table::Table {
        summary::harmonics_table(&self.run, self.harmonics.as_ref())
    }

    /// `contributions.csv`'s table, if the study split the sources.
    pub fn contributions_table(&self) -> Option<crate::io::table::Table> {
        self.split
            .then(|| Contributions::table(self.contributions.as_ref(), &self.run))
    }
}

/// What a `simulate` study runs with, checked before it starts.
struct Checked {
    drives: crate::model::drive::Drives,
    torque: Option<crate::model::drive::Law>,
    pump: generated::Params,
    options: simulate::Options,
}

fn check(study: &Study) -> Result<Checked, Error> {
    study.format.available()?;
    let drives = study.drives()?;
    let torque = study.torque()?;
    let pump = study.pump()?;
    let (duration, rate, analysis) = (study.duration, study.rate, &study.analysis);
    let mut options = study.options;
    simulate::check_sampling(duration, rate, &options)?;
    drives.check_yoke_range(&pump, duration)?;
    if torque.is_some() {
        // A free shaft's speed is known only as it runs: past the fastest the rate
        // resolves, the run stops.
        options.max_speed = Some(resolved_speed(rate, analysis));
        check_resolution(drives.speed.at(0.0).v.abs(), rate, analysis)?;
    } else {
        check_resolution(fastest(&drives, duration), rate, analysis)?;
    }
    Ok(Checked {
        drives,
        torque,
        pump,
        options,
    })
}

/// Runs a checked `simulate` study and analyses it, in memory.
fn compute(
    study: &Study,
    c: &Checked,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation, Error> {
    let (duration, rate, analysis) = (study.duration, study.rate, &study.analysis);
    let (p, opts) = (&c.pump, &c.options);
    let externs = hydraulics::Externs::for_model(p);
    let run = if study.is_free() {
        let coordinates = study.coordinates(p, &c.drives, c.torque.as_ref());
        simulate::simulate_coordinates(p, coordinates, duration, rate, opts, externs, progress)
    } else {
        simulate::simulate(p, &c.drives, duration, rate, opts, externs, progress)
    }?;
    let harmonics = summary::column_harmonics(&run, analysis);
    let mut summary = summary::summarize(
        &run,
        p,
        opts,
        (duration, rate),
        analysis,
        harmonics.as_ref(),
    )?;
    summary.description = study.description.clone();
    summary.energy = summary::energy(&run, p)?;
    // A transient's lines move: its short-time spectra show them through the run.
    let spectrograms = run.free.then(|| summary::spectrograms(&run));
    let split = Contributions::of(&run, analysis, harmonics.as_ref());
    if opts.contributions {
        summary.contributions = Some(Contributions::json(split.as_ref(), &run, opts.friction));
    }
    Ok(Simulation {
        run,
        summary,
        harmonics,
        contributions: split,
        split: opts.contributions,
        spectrograms,
    })
}

/// Runs a `simulate` study in memory, writing nothing: what [`simulate()`] writes,
/// as values (the Python package's `simulate`).
///
/// # Errors
/// As [`simulate()`], but for writing files.
pub fn simulate_in_memory(
    study: &Study,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation, Error> {
    let checked = check(study)?;
    compute(study, &checked, progress)
}

/// Runs a `simulate` study into `out`: `timeseries`, `harmonics`, `spectra`,
/// `contributions` and a transient's `spectrogram` tables, `summary.json`, the
/// plots and the page the study asks for. `progress` hears the fraction of the
/// simulated time done.
///
/// # Errors
/// A study that cannot run (its drives leave the yoke's range, its format is not
/// built in), an integration that fails, or a file that cannot be written.
pub fn simulate(
    study: &Study,
    out: &Path,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation, Error> {
    let checked = check(study)?;
    let dir = prepare(out, study, "simulate")?;
    let staging = dir.staging();
    let out = staging.as_path();
    let sim = compute(study, &checked, progress)?;
    let (run, format) = (&sim.run, study.format);
    // The plots (with the spectrogram's table, written before them as it was) and
    // the other tables are written side by side: each is spread over the cores, and
    // either's serial stretches (a file's write, a figure's encoding) leave them
    // idle. Each file is its own, so the order changes no byte; the first part's
    // error, if both fail, is the one told, as when it came first.
    let plots = || -> Result<(), Error> {
        if let Some(sgs) = &sim.spectrograms {
            summary::spectrogram_table(run, sgs).write(out, "spectrogram", format)?;
            if study.plots {
                figures::write_transient(run, sgs, &out.join("plots"))?;
            }
        }
        if study.plots
            && let Some((rev, table)) = &sim.harmonics
        {
            figures::write_run(
                run,
                rev,
                table,
                sim.contributions.as_ref(),
                &out.join("plots"),
            )?;
        }
        Ok(())
    };
    let tables = || -> Result<(), Error> {
        if let Some(table) = sim.contributions_table() {
            table.write(out, "contributions", format)?;
        }
        let series = sim.timeseries().write(out, "timeseries", format)?;
        // The largest file, digested on another core while the others are written.
        let (digested, rest) = rayon::join(
            || dir.digest(&series),
            || -> Result<(), Error> {
                sim.harmonics_table().write(out, "harmonics", format)?;
                summary::spectra_table(run, &study.analysis).write(out, "spectra", format)?;
                output::write_json(&out.join("summary.json"), &sim.summary.to_json())
            },
        );
        // The other tables' error first, as when the digest came in `finish`.
        rest?;
        digested
    };
    let (plotted, written) = rayon::join(plots, tables);
    plotted?;
    written?;
    if study.report {
        staged_report(&dir)?;
    }
    dir.finish()?;
    Ok(sim)
}

/// The fastest shaft speed, rad/s, whose harmonics up to the analysed order the
/// sampling rate resolves: that order's frequency at most half the rate.
pub fn resolved_speed(rate: f64, analysis: &Analysis) -> f64 {
    std::f64::consts::PI * rate / analysis.max_order.max(1) as f64
}

/// Refuses a shaft speed `fastest` (rad/s) whose analysed orders `rate` does not
/// resolve, naming the rate that would.
fn check_resolution(fastest: f64, rate: f64, analysis: &Analysis) -> Result<(), Error> {
    if !fastest.is_finite() {
        return Err(Error::Setting {
            message: format!("the shaft speed is not a finite number over the run ({fastest})"),
        });
    }
    // The highest order at exactly half the rate is the spectrum's last bin; the
    // slack is the round-off of a speed given in rpm.
    if fastest <= resolved_speed(rate, analysis) * (1.0 + 1e-9) {
        return Ok(());
    }
    let order = analysis.max_order.max(1) as f64;
    let hz = order * fastest / std::f64::consts::TAU;
    Err(Error::Setting {
        message: format!(
            "the shaft reaches {:.0} rpm, where shaft order {order} (the highest analysed) is at {hz:.0} Hz: a rate of {rate} samples per second resolves up to {:.0} Hz; use --rate {:.0} or more",
            fastest * 60.0 / std::f64::consts::TAU,
            rate / 2.0,
            (2.0 * hz * (1.0 - 1e-9)).ceil()
        ),
    })
}

/// The fastest the drives turn the shaft over `[0, duration]`, rad/s, from the
/// speed at up to 100,001 instants.
fn fastest(drives: &crate::model::drive::Drives, duration: f64) -> f64 {
    let n = 100_000;
    (0..=n)
        .map(|k| drives.speed.at(duration * k as f64 / n as f64).v.abs())
        .fold(0.0, |m: f64, w| {
            if m.is_nan() || w.is_nan() {
                f64::NAN
            } else {
                m.max(w)
            }
        })
}

/// Where `bentaxis report` writes the page.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PageTo {
    /// `report.html` in the run directory, which its manifest then lists.
    Run,
    /// A file (a symlink is followed; a device or a FIFO is written as it is).
    File(std::path::PathBuf),
    /// Standard output.
    Stdout,
}

/// Writes the page of the complete run in `dir`.
///
/// # Errors
/// A directory that holds no complete run ([`Error::Incomplete`]), or whose files
/// are not what `simulate` or `sweep` writes, or a page that cannot be written.
pub fn report(dir: &Path, to: &PageTo) -> Result<(), Error> {
    let manifest = run_dir::complete(dir)?;
    // A page written before is not part of what it shows.
    let files: Vec<String> = manifest
        .files
        .into_iter()
        .map(|f| f.path)
        .filter(|f| f != "report.html")
        .collect();
    let html = page::html(&page::RunFiles {
        dir,
        shown: dir,
        files: &files,
    })?;
    let write = |w: &mut dyn std::io::Write| w.write_all(html.as_bytes());
    match to {
        PageTo::Run => run_dir::amend(dir, "report.html", write),
        // A page written into the run directory becomes one of its files.
        PageTo::File(path) if in_dir(dir, path) => {
            let name = path.file_name().map(|n| n.to_string_lossy().to_string());
            run_dir::amend(dir, name.as_deref().unwrap_or("report.html"), write)
        }
        PageTo::File(path) => output::write_to(Some(path), write),
        PageTo::Stdout => output::write_to(None, write),
    }
}

/// Whether `file` would be written directly into the directory `dir`.
fn in_dir(dir: &Path, file: &Path) -> bool {
    let parent = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    matches!(
        (parent.canonicalize(), dir.canonicalize()),
        (Ok(a), Ok(b)) if a == b
    )
}

/// The motion a `kinematics` study samples, as its JSON file holds it.
///
/// # Errors
/// As [`kinematics()`], but for writing.
pub fn kinematics_json(study: &Study) -> Result<String, Error> {
    let rec = motion(study)?;
    let mut bytes = Vec::new();
    kinematics_file::write_json(&rec, &mut bytes).map_err(|source| Error::Io {
        path: "kinematics.json".into(),
        source,
    })?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

fn motion(study: &Study) -> Result<kinematics::Record, Error> {
    if study.is_free() {
        return Err(Error::Setting {
            message: "kinematics samples prescribed motion; a free shaft (`torque_nm`) or a controlled yoke (`[control]`) moves as `bentaxis simulate` integrates it".into(),
        });
    }
    let drives = study.drives()?;
    let p = study.pump()?;
    drives.check_yoke_range(&p, study.duration)?;
    let traj = kinematics::trajectory(&drives, study.duration, study.rate)?;
    kinematics::evaluate(&p, &traj)
}

/// Samples a study's prescribed motion and writes it to `out` (standard output if
/// `None`) as JSON or CSV.
///
/// # Errors
/// A study with free coordinates, drives that leave the yoke's range, or a file
/// that cannot be written.
pub fn kinematics(study: &Study, out: Option<&Path>, csv: bool) -> Result<(), Error> {
    let rec = motion(study)?;
    output::write_to(out, |w| {
        if csv {
            kinematics_file::write_csv(&rec, w)
        } else {
            kinematics_file::write_json(&rec, w)
        }
    })
}

/// Runs a `sweep` study into `out`: a table per channel, `sweep.json` with every
/// point's summary or error, the plots and the page the study asks for. `done`
/// hears each operating point as it finishes. The points that run are written
/// even when others fail.
///
/// # Errors
/// A study that cannot run, a file that cannot be written, or operating points that
/// failed (named, with their errors).
pub fn sweep(study: &Study, out: &Path, done: &(dyn Fn() + Sync)) -> Result<(), Error> {
    study.format.available()?;
    let grid = study.points()?;
    let chosen: Vec<(usize, Point)> = match study.shard {
        Some(shard) => shard.select(&grid),
        None => grid.iter().copied().enumerate().collect(),
    };
    if chosen.is_empty() {
        return Err(Error::Setting {
            message: format!(
                "--shard {} holds no point of a grid of {}: use at most {} parts",
                study.shard.map_or(String::new(), |s| s.to_string()),
                grid.len(),
                grid.len()
            ),
        });
    }
    let points: Vec<Point> = chosen.iter().map(|(_, p)| *p).collect();
    let p = study.pump()?;
    simulate::check_sampling(study.duration, study.rate, &study.options)?;
    let rpm = std::f64::consts::TAU / 60.0;
    let top = points.iter().map(|x| x.speed_rpm.abs()).fold(0.0, f64::max);
    check_resolution(top * rpm, study.rate, &study.analysis)?;
    let dir = prepare(out, study, "sweep")?;
    let staging = dir.staging();
    let out = staging.as_path();
    // A sweep reduces each point to its summary and harmonics; the sources' shares
    // at every sample would cost nine more reaction solves each and be thrown away.
    // Its points run on every core, each with one sampler beside its integrator.
    let options = simulate::Options {
        contributions: false,
        samplers: Some(1),
        ..study.options
    };
    let results = sweep::sweep(
        &p,
        &points,
        study.duration,
        study.rate,
        &options,
        &study.analysis,
        done,
    );
    let mut ok = Vec::new();
    let mut listing = Vec::new();
    let mut failed = Vec::new();
    for (&(index, point), r) in chosen.iter().zip(results) {
        let mut entry = serde_json::json!({
            "index": index, "speed_rpm": point.speed_rpm, "yoke_deg": point.yoke_deg
        });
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
            crate::analysis::sweep::table(&ok, c).write(out, column, study.format)?;
        }
    }
    if study.plots && !ok.is_empty() {
        figures::write_sweep(&ok, &out.join("plots"))?;
    }
    let mut document = serde_json::json!({"points": listing});
    if let Some(shard) = study.shard {
        document["shard"] = serde_json::json!({"k": shard.k, "n": shard.n, "grid": grid.len()});
    }
    finish_sweep(dir, &document, study.report, failed, points.len())
}
