//! Scenario files: one TOML file that states a study, one operating point or a
//! sweep, so that the file alone reproduces it.
//!
//! ```toml
//! description = "the reference pump at its design point"
//!
//! [drive]
//! speed_rpm = 1500                    # a number, an expression in t, or a list (a sweep)
//! yoke_deg = "20 + 10*sin(2*pi*5*t)"  # under [control], the command may also read w
//! torque_nm = "-0.3*w"                # makes the shaft free: a law in t and w (rad/s)
//! inertia = "40 kg*m^2"               # the drive line's, with torque_nm
//!
//! [boundary]                          # a steady operating point: either side held at a
//! discharge_pa = "25 MPa"             # fixed absolute pressure in place of its
//! suction_pa = "1.5 MPa"              # accumulator's gas
//!
//! [control]                           # makes the yoke free, held by its controller
//! kp = 2.0e8                          # (kp, ki, kd, lag: the reference gains if omitted)
//! p_max = "35 MPa"                    # the valve's supply (the HPA's PmaxH if omitted)
//!
//! [sampling]
//! duration = "0.24 s"                 # seconds, or a quantity with a unit
//! rate = "10 kHz"
//!
//! [solver]                            # method, rtol, start, friction, max_steps, max_wall_time
//! [analysis]                          # window, skip_revolutions
//! [outputs]                           # contributions, plots, report, format
//!
//! [pump]
//! params = "big_pump.toml"            # relative to this file; the reference pump if omitted
//! leakage = "gaps"                    # or "map", the seed's (the parameter file's if omitted)
//! [pump.overrides]
//! R = "40 mm"
//! ```
//!
//! Every key has the name and the values of the command-line flag it stands for, so
//! a flag given with `--scenario` overrides the file's key ([`Settings::or`]). Errors
//! name the key and point at its line; all of a file's errors are reported at once.
//! [`Study::to_toml`] writes the study a run ran, flags and file merged, so that
//! `DIR/scenario.toml` repeats it.

use crate::analysis::spectrum::Window;
use crate::analysis::summary::Analysis;
use crate::analysis::sweep::Point;
use crate::error::Error;
use crate::io::output::Format;
use crate::limits::MAX_INPUT_BYTES;
use crate::model::drive::{DEG, Drives, RPM};
use crate::model::drive::{Drive, Law};
use crate::model::params::Overrides;
use crate::physics::dynamics::{Controller, Coordinate, Forcing, Free};
use crate::run::simulate::{Method, Options, Start};
use crate::study::boundary::Boundary;
use crate::study::leakage::Leakage;
use clap::ValueEnum;
use model_dsl::diag::{Code, Diagnostic, Diagnostics, closest};
use model_dsl::params::ParamFile;
use model_dsl::units::{Dim, parse_quantity};
use model_dsl::{Source, Span};
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};

/// A shaft speed (rpm) or a yoke angle (degrees).
#[derive(Clone, Debug, PartialEq)]
pub enum Setting {
    /// One value, in the setting's unit (rpm, degrees).
    Number(f64),
    /// An expression in `t`, for one operating point.
    Expr(String),
    /// The values of a sweep.
    List(Vec<f64>),
}

/// A setting and where it was given: `None` for a flag, else the key and its place
/// (`` `drive.speed_rpm` at FILE:LINE ``).
#[derive(Clone, Debug, PartialEq)]
pub struct Given {
    /// The setting.
    pub setting: Setting,
    /// `None` for a flag; for a file's key, the key and its line:
    /// `` `drive.speed_rpm` at study.toml:8 ``.
    pub at: Option<String>,
}

/// Everything a study can state, each `None` where neither file nor flag says.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    /// The shaft speed in rpm (`--speed-rpm`, `drive.speed_rpm`).
    pub speed_rpm: Option<Given>,
    /// The yoke angle in degrees (`--yoke-deg`, `drive.yoke_deg`).
    pub yoke_deg: Option<Given>,
    /// Length of the run, s (`--duration`, `sampling.duration`).
    pub duration: Option<f64>,
    /// Output samples per second (`--rate`, `sampling.rate`).
    pub rate: Option<f64>,
    /// The parameter file (`--params`, or `pump.params` taken from the scenario file's
    /// directory); the reference pump if `None`.
    pub params: Option<PathBuf>,
    /// Parameters set over the parameter file's.
    pub overrides: Overrides,
    /// The integrator (`--method`, `solver.method`); BDF if `None`.
    pub method: Option<Method>,
    /// The integrator's relative tolerance (`--rtol`, `solver.rtol`); 1e-6 if `None`.
    pub rtol: Option<f64>,
    /// How the cylinders start (`--start`, `solver.start`); the seed's rule if `None`.
    pub start: Option<Start>,
    /// The most steps the integrator may take (`--max-steps`, `solver.max_steps`);
    /// two million if `None`.
    pub max_steps: Option<usize>,
    /// The most wall-clock time a run may take, s (`--max-wall-time`,
    /// `solver.max_wall_time`); no limit if `None`.
    pub max_wall_time: Option<f64>,
    /// Whether the joints' friction acts (`--friction`, `solver.friction`); on if `None`.
    pub friction: Option<bool>,
    /// The spectra's window (`--window`, `analysis.window`); rectangular if `None`.
    pub window: Option<Window>,
    /// Revolutions left out of the spectra at the start (`--skip-revolutions`,
    /// `analysis.skip_revolutions`); 1 if `None`.
    pub skip_revolutions: Option<usize>,
    /// Whether each case channel's harmonics are split into the model's sources
    /// (`--contributions`, `outputs.contributions`); on if `None`.
    pub contributions: Option<bool>,
    /// Whether SVG and PNG plots are written under `DIR/plots` (`--plots`,
    /// `outputs.plots`); on if `None`.
    pub plots: Option<bool>,
    /// Whether to write `DIR/report.html` (`--report`, `outputs.report`); off if `None`.
    pub report: Option<bool>,
    /// The tables' format (`--format`, `outputs.format`); CSV if `None`.
    pub format: Option<Format>,
    /// What the study is about, in words (a file's `description`; no flag sets it),
    /// kept in `scenario.toml` and a simulation's `summary.json`.
    pub description: Option<String>,
    /// The shaft's drive-line torque (N·m, in t and w): the shaft is free.
    pub torque_nm: Option<Given>,
    /// The drive line's inertia on the shaft, kg·m².
    pub drive_inertia: Option<f64>,
    /// The yoke's controller: the yoke is free, `yoke_deg` its command.
    pub control: Option<Control>,
    /// The sides held at fixed pressures (`--discharge-pa`, `--suction-pa`,
    /// `[boundary]`).
    pub boundary: Boundary,
    /// How the oil leaks (`--leakage`, `pump.leakage`); the parameter file's if `None`.
    pub leakage: Option<Leakage>,
}

/// The gains of the yoke's position controller ([`crate::physics::dynamics::Controller`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Pa per rad of error.
    pub kp: f64,
    /// Pa per rad·s of the error's integral.
    pub ki: f64,
    /// Pa·s per rad of the error's rate.
    pub kd: f64,
    /// The valve's time constant, s.
    pub lag: f64,
    /// The valve's supply pressure, Pa; the HPA's highest working pressure (`PmaxH`)
    /// if `None`.
    pub p_max: Option<f64>,
}

impl Control {
    /// The reference gains: a 30 Hz loop damped at 0.9 on the reference yoke's
    /// inertia (0.20 kg·m²) and the ram's lever (3.6e-5 N·m per Pa), behind a 2 ms
    /// valve (tested in `tests/tests/free.rs`).
    pub fn reference() -> Control {
        Control {
            kp: 2.0e8,
            ki: 7.5e9,
            kd: 1.9e6,
            lag: 2e-3,
            p_max: None,
        }
    }
}

/// A study with every setting decided.
#[derive(Clone, Debug, PartialEq)]
pub struct Study {
    /// The shaft speed in rpm, and where it was given.
    pub speed_rpm: Given,
    /// The yoke angle in degrees, and where it was given.
    pub yoke_deg: Given,
    /// Length of the run, s.
    pub duration: f64,
    /// Output samples per second.
    pub rate: f64,
    /// The parameter file; the reference pump if `None`.
    pub params: Option<PathBuf>,
    /// Parameters set over the parameter file's, applied in order.
    pub overrides: Overrides,
    /// How each run is integrated, and whether it records the sources' shares.
    pub options: Options,
    /// How the spectra and harmonics are taken.
    pub analysis: Analysis,
    /// Whether SVG and PNG plots are written under `DIR/plots`.
    pub plots: bool,
    /// Whether `DIR/report.html` is written.
    pub report: bool,
    /// The tables' format.
    pub format: Format,
    /// What the study is about, in words, kept in `scenario.toml` and a simulation's
    /// `summary.json`.
    pub description: Option<String>,
    /// The shaft's drive-line torque (N·m, in t and w), if the shaft is free.
    pub torque_nm: Option<Given>,
    /// The drive line's inertia on a free shaft, kg·m²; 0 if none was given.
    pub drive_inertia: f64,
    /// The yoke's controller, if the yoke is free.
    pub control: Option<Control>,
    /// The sides held at fixed pressures.
    pub boundary: Boundary,
    /// How the oil leaks; the parameter file's if `None`.
    pub leakage: Option<Leakage>,
}

impl Settings {
    /// Reads a scenario file.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be read; [`Error::Scenario`] with every error in it,
    /// each at its key's line.
    pub fn load(path: &Path) -> Result<Settings, Error> {
        let text = crate::io::input::read_text(path, "scenario file", MAX_INPUT_BYTES)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Settings::parse(&Source::new(path.display().to_string(), text), dir)
    }

    /// Reads a scenario from its text; relative paths in it are taken from `dir`.
    ///
    /// # Errors
    /// As [`Settings::load`].
    pub fn parse(source: &Source, dir: &Path) -> Result<Settings, Error> {
        let mut r = Reader {
            source,
            diags: Vec::new(),
        };
        let settings = match DeTable::parse(&source.text) {
            Ok(doc) => r.settings(doc.get_ref(), dir),
            Err(e) => {
                let span = e
                    .span()
                    .map_or(Span::new(0, 0), |s| Span::new(s.start, s.end));
                r.diags.push(
                    Diagnostic::new(Code::Syntax, "this scenario file is not valid TOML")
                        .primary(span, e.message().to_string()),
                );
                Settings::default()
            }
        };
        if r.diags.is_empty() {
            Ok(settings)
        } else {
            r.diags.sort_by_key(|d| d.primary_span().map(|s| s.start));
            let diagnostics = Diagnostics {
                diagnostics: r.diags,
            };
            Err(Error::Scenario {
                rendered: diagnostics.render(source),
                diagnostics,
            })
        }
    }

    /// These settings where they say something, `under`'s elsewhere: flags over a
    /// file. Overrides apply in order, `under`'s first.
    #[must_use]
    pub fn or(self, under: Settings) -> Settings {
        Settings {
            speed_rpm: self.speed_rpm.or(under.speed_rpm),
            yoke_deg: self.yoke_deg.or(under.yoke_deg),
            duration: self.duration.or(under.duration),
            rate: self.rate.or(under.rate),
            params: self.params.or(under.params),
            overrides: self.overrides.then(under.overrides),
            method: self.method.or(under.method),
            rtol: self.rtol.or(under.rtol),
            max_steps: self.max_steps.or(under.max_steps),
            max_wall_time: self.max_wall_time.or(under.max_wall_time),
            start: self.start.or(under.start),
            friction: self.friction.or(under.friction),
            window: self.window.or(under.window),
            skip_revolutions: self.skip_revolutions.or(under.skip_revolutions),
            contributions: self.contributions.or(under.contributions),
            plots: self.plots.or(under.plots),
            report: self.report.or(under.report),
            format: self.format.or(under.format),
            description: self.description.or(under.description),
            torque_nm: self.torque_nm.or(under.torque_nm),
            drive_inertia: self.drive_inertia.or(under.drive_inertia),
            control: self.control.or(under.control),
            boundary: self.boundary.or(under.boundary),
            leakage: self.leakage.or(under.leakage),
        }
    }

    /// Decides every setting: the defaults where nothing was said.
    ///
    /// # Errors
    /// A setting with no default that nothing gave.
    pub fn study(self) -> Result<Study, Error> {
        let required = |flag: &str, key: &str| Error::Setting {
            message: format!("no {flag}: give it, or `{key}` in a --scenario file"),
        };
        if let Some(w) = self.max_wall_time
            && !(w.is_finite() && w > 0.0 && w < 1e9)
        {
            return Err(Error::Setting {
                message: format!(
                    "the wall-clock budget (--max-wall-time, `solver.max_wall_time`) must be a positive number of seconds, not {w}"
                ),
            });
        }
        if self.start == Some(Start::Periodic)
            && (self.torque_nm.is_some() || self.control.is_some())
        {
            return Err(Error::Setting {
                message: "a periodic start holds the operating point, so it needs every coordinate prescribed; start free coordinates with `--start seed`".into(),
            });
        }
        if self.max_steps == Some(0) {
            return Err(Error::Setting {
                message:
                    "the step budget (--max-steps, `solver.max_steps`) must be at least one step"
                        .into(),
            });
        }
        if let Some(j) = self.drive_inertia
            && !(j.is_finite() && j >= 0.0)
        {
            return Err(Error::Setting {
                message: format!(
                    "the drive line's inertia (--drive-inertia, `drive.inertia`) must be a finite, non-negative number of kg·m², not {j}"
                ),
            });
        }
        if self.drive_inertia.is_some() && self.torque_nm.is_none() {
            return Err(Error::Setting {
                message: "a drive line's inertia needs its torque: the shaft is free only under a given torque (--torque-nm, or `drive.torque_nm`; 0 for a coasting drive line)".into(),
            });
        }
        let defaults = Options::default();
        let analysis = Analysis::default();
        Ok(Study {
            speed_rpm: self
                .speed_rpm
                .ok_or_else(|| required("--speed-rpm", "drive.speed_rpm"))?,
            yoke_deg: self
                .yoke_deg
                .ok_or_else(|| required("--yoke-deg", "drive.yoke_deg"))?,
            duration: self
                .duration
                .ok_or_else(|| required("--duration", "sampling.duration"))?,
            rate: self
                .rate
                .ok_or_else(|| required("--rate", "sampling.rate"))?,
            params: self.params,
            overrides: self.overrides,
            options: Options {
                method: self.method.unwrap_or(defaults.method),
                rtol: self.rtol.unwrap_or(defaults.rtol),
                start: self.start.unwrap_or(defaults.start),
                max_steps: self.max_steps.unwrap_or(defaults.max_steps),
                max_wall: self.max_wall_time.map(std::time::Duration::from_secs_f64),
                friction: self.friction.unwrap_or(defaults.friction),
                contributions: self.contributions.unwrap_or(true),
                ..defaults
            },
            analysis: Analysis {
                window: self.window.unwrap_or(analysis.window),
                skip: self.skip_revolutions.unwrap_or(analysis.skip),
                ..analysis
            },
            plots: self.plots.unwrap_or(true),
            report: self.report.unwrap_or(false),
            format: self.format.unwrap_or(Format::Csv),
            description: self.description,
            torque_nm: self.torque_nm,
            drive_inertia: self.drive_inertia.unwrap_or(0.0),
            control: self.control,
            boundary: self.boundary.checked()?,
            leakage: self.leakage,
        })
    }
}

const SECTIONS: &[&str] = &[
    "description",
    "drive",
    "control",
    "boundary",
    "sampling",
    "solver",
    "analysis",
    "outputs",
    "pump",
];

/// What an expression-valued key takes.
#[derive(Clone, Copy)]
enum Takes {
    /// A drive expression in t, in a unit `scale` converts to SI, or a sweep's list.
    Drive(f64),
    /// As `Drive`, for the yoke, whose controller's command may read the shaft speed w.
    Command(f64),
    /// A drive law in t and w.
    Law,
}

/// Walks a scenario document, collecting every error instead of stopping at the first.
struct Reader<'s> {
    source: &'s Source,
    diags: Vec<Diagnostic>,
}

type Entry<'t, 'i> = (
    &'t toml::Spanned<std::borrow::Cow<'i, str>>,
    &'t toml::Spanned<DeValue<'i>>,
);

fn span_of<T>(s: &toml::Spanned<T>) -> Span {
    Span::new(s.span().start, s.span().end)
}

impl Reader<'_> {
    fn settings(&mut self, doc: &DeTable<'_>, dir: &Path) -> Settings {
        let mut s = Settings::default();
        self.known(doc, "", SECTIONS);
        if let Some((_, v)) = self.entry(doc, "description") {
            s.description = self.string(v, "description");
        }
        let drive = ["speed_rpm", "yoke_deg", "torque_nm", "inertia"];
        let mut yoke_reads_speed = None;
        if let Some(t) = self.section(doc, "drive", &drive) {
            yoke_reads_speed = self
                .entry(t, "yoke_deg")
                .and_then(|(_, v)| match v.get_ref() {
                    DeValue::String(text) => Drive::checked_command(text, DEG)
                        .is_ok_and(|d| d.reads_speed())
                        .then(|| span_of(v)),
                    _ => None,
                });
            s.speed_rpm = self.setting(t, "drive", "speed_rpm", Takes::Drive(RPM));
            s.yoke_deg = self.setting(t, "drive", "yoke_deg", Takes::Command(DEG));
            s.torque_nm = self.setting(t, "drive", "torque_nm", Takes::Law);
            let inertia = Dim::MASS * Dim::LENGTH.powi(2);
            s.drive_inertia = self.quantity(t, "drive", "inertia", inertia, 0.0, false);
            if let (Some(_), None) = (self.entry(t, "inertia"), self.entry(t, "torque_nm")) {
                let (k, _) = self.entry(t, "inertia").expect("just found");
                let d = Diagnostic::new(
                    Code::Misplaced,
                    "a drive line's inertia needs its torque: the shaft is free only under a given torque",
                )
                .primary(span_of(k), "no `torque_nm` beside it")
                .note("give `torque_nm` (an expression in t and w, the shaft speed in rad/s; 0 for a coasting drive line)");
                self.push(d);
            }
        }
        let control = ["kp", "ki", "kd", "lag", "p_max"];
        if let Some(t) = self.section(doc, "control", &control) {
            let r = Control::reference();
            let kp = self.gain(t, "kp", r.kp);
            let ki = self.gain(t, "ki", r.ki);
            let kd = self.gain(t, "kd", r.kd);
            let lag = match self.entry(t, "lag") {
                None => Some(r.lag),
                Some(_) => self.quantity(t, "control", "lag", Dim::TIME, 0.0, true),
            };
            let pressure = Dim::MASS / (Dim::LENGTH * Dim::TIME.powi(2));
            let p_max = self.quantity(t, "control", "p_max", pressure, 0.0, true);
            let given = self.entry(t, "p_max").is_some();
            if let (Some(kp), Some(ki), Some(kd), Some(lag)) = (kp, ki, kd, lag)
                && (p_max.is_some() || !given)
            {
                s.control = Some(Control {
                    kp,
                    ki,
                    kd,
                    lag,
                    p_max,
                });
            }
        }
        if let (Some(span), None) = (yoke_reads_speed, doc.get("control")) {
            let d = Diagnostic::new(
                Code::Misplaced,
                "the yoke's command reads the shaft speed `w`, which only the yoke's controller can follow",
            )
            .primary(span, "reads `w`")
            .note("add a [control] table (the yoke is then free, held by its controller), or write the angle in t alone");
            self.push(d);
        }
        if let Some(t) = self.section(doc, "boundary", &["discharge_pa", "suction_pa"]) {
            let pressure = Dim::MASS / (Dim::LENGTH * Dim::TIME.powi(2));
            s.boundary = Boundary {
                discharge_pa: self.quantity(t, "boundary", "discharge_pa", pressure, 0.0, true),
                suction_pa: self.quantity(t, "boundary", "suction_pa", pressure, 0.0, true),
            };
        }
        if let Some(t) = self.section(doc, "sampling", &["duration", "rate"]) {
            s.duration = self.quantity(t, "sampling", "duration", Dim::TIME, 0.0, false);
            s.rate = self.quantity(t, "sampling", "rate", Dim::TIME.powi(-1), 0.0, true);
        }
        let solver = [
            "method",
            "rtol",
            "start",
            "friction",
            "max_steps",
            "max_wall_time",
        ];
        if let Some(t) = self.section(doc, "solver", &solver) {
            s.method = self.choice(t, "solver", "method");
            s.rtol = self.quantity(t, "solver", "rtol", Dim::NONE, 0.0, true);
            s.max_steps = self.whole(t, "solver", "max_steps");
            s.max_wall_time = self.quantity(t, "solver", "max_wall_time", Dim::TIME, 0.0, true);
            s.start = self.choice(t, "solver", "start");
            s.friction = self.flag(t, "solver", "friction");
        }
        if let Some(t) = self.section(doc, "analysis", &["window", "skip_revolutions"]) {
            s.window = self.choice(t, "analysis", "window");
            s.skip_revolutions = self.whole(t, "analysis", "skip_revolutions");
        }
        let outputs = ["contributions", "plots", "report", "format"];
        if let Some(t) = self.section(doc, "outputs", &outputs) {
            s.contributions = self.flag(t, "outputs", "contributions");
            s.plots = self.flag(t, "outputs", "plots");
            s.report = self.flag(t, "outputs", "report");
            s.format = self.choice(t, "outputs", "format");
        }
        if let Some(t) = self.section(doc, "pump", &["params", "leakage", "overrides"]) {
            s.leakage = self.choice(t, "pump", "leakage");
            if let Some((_, v)) = self.entry(t, "params") {
                s.params = self.string(v, "pump.params").map(|p| dir.join(p));
            }
            if let Some(o) = self.section(t, "overrides", &[]) {
                s.overrides = self.overrides(o);
            }
        }
        s
    }

    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn entry<'t, 'i>(&self, table: &'t DeTable<'i>, key: &str) -> Option<Entry<'t, 'i>> {
        table.iter().find(|(k, _)| k.get_ref() == key)
    }

    /// Reports the keys of `table` that are not in `known` (none are checked when
    /// `known` is empty: the table's keys are names from elsewhere).
    fn known(&mut self, table: &DeTable<'_>, section: &str, known: &[&str]) {
        if known.is_empty() {
            return;
        }
        for (k, _) in table.iter() {
            let key: &str = k.get_ref();
            if known.contains(&key) {
                continue;
            }
            let place = if section.is_empty() {
                "at the top of a scenario".to_string()
            } else {
                format!("in [{section}]")
            };
            let mut d = Diagnostic::new(Code::UnknownName, format!("unknown key `{key}` {place}"))
                .primary(span_of(k), "not a scenario key");
            d = match closest(key, known.iter().copied()) {
                Some(h) => d.note(format!("did you mean `{h}`?")),
                None => d.note(format!(
                    "the keys here are {}",
                    known
                        .iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            };
            self.push(d);
        }
    }

    fn section<'t, 'i>(
        &mut self,
        table: &'t DeTable<'i>,
        key: &str,
        known: &[&str],
    ) -> Option<&'t DeTable<'i>> {
        let (_, v) = self.entry(table, key)?;
        match v.get_ref() {
            DeValue::Table(t) => {
                self.known(t, key, known);
                Some(t)
            }
            other => {
                let d = Diagnostic::new(
                    Code::Type,
                    format!("`{key}` must be a table, not {}", a(other.type_str())),
                )
                .primary(span_of(v), format!("write it as [{key}] and keys under it"));
                self.push(d);
                None
            }
        }
    }

    fn wrong(&mut self, v: &toml::Spanned<DeValue<'_>>, key: &str, wanted: &str) {
        let d = Diagnostic::new(
            Code::Type,
            format!(
                "`{key}` must be {wanted}, not {}",
                a(v.get_ref().type_str())
            ),
        )
        .primary(span_of(v), "here");
        self.push(d);
    }

    fn string(&mut self, v: &toml::Spanned<DeValue<'_>>, key: &str) -> Option<String> {
        match v.get_ref() {
            DeValue::String(s) => Some(s.to_string()),
            _ => {
                self.wrong(v, key, "a string");
                None
            }
        }
    }

    fn number(&mut self, v: &toml::Spanned<DeValue<'_>>, key: &str) -> Option<f64> {
        let text = match v.get_ref() {
            DeValue::Integer(i) => i.as_str(),
            DeValue::Float(f) => f.as_str(),
            _ => {
                self.wrong(v, key, "a number");
                return None;
            }
        };
        let parsed = text.replace('_', "").parse::<f64>().ok();
        if parsed.is_none_or(|x| !x.is_finite()) {
            let d = Diagnostic::new(Code::Type, format!("`{key}` is not a finite number"))
                .primary(span_of(v), "here");
            self.push(d);
            return None;
        }
        parsed
    }

    /// A number in SI, or a string with a unit of dimension `dim`, above `lower`
    /// (or at it, unless `strict`).
    fn quantity(
        &mut self,
        t: &DeTable<'_>,
        section: &str,
        key: &str,
        dim: Dim,
        lower: f64,
        strict: bool,
    ) -> Option<f64> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        let value = match v.get_ref() {
            DeValue::String(s) => match parse_quantity(s) {
                Ok((x, d)) if d == dim => Some(x),
                Ok((_, d)) => {
                    let msg = format!(
                        "dimension mismatch: `{name}` is in {dim}, but the value is in {d}"
                    );
                    self.push(
                        Diagnostic::new(Code::Dimension, msg)
                            .primary(span_of(v), format!("this is in {d}")),
                    );
                    None
                }
                Err(e) => {
                    let msg = format!("bad value for `{name}`: {e}");
                    self.push(Diagnostic::new(Code::UnknownUnit, msg).primary(span_of(v), "here"));
                    None
                }
            },
            _ => self.number(v, &name),
        }?;
        if value < lower || (strict && value == lower) {
            let op = if strict { ">" } else { ">=" };
            let msg =
                format!("non-physical value: `{name}` must be {op} {lower}, but it is {value}");
            self.push(
                Diagnostic::new(Code::Bound, msg)
                    .primary(span_of(v), format!("must be {op} {lower}")),
            );
            return None;
        }
        Some(value)
    }

    fn whole(&mut self, t: &DeTable<'_>, section: &str, key: &str) -> Option<usize> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        match v.get_ref() {
            DeValue::Integer(i) if i.radix() == 10 => {
                let n = i.as_str().replace('_', "").parse::<usize>().ok();
                if n.is_none() {
                    let msg = format!(
                        "`{name}` must be a whole number, 0 or more, not {}",
                        i.as_str()
                    );
                    self.push(Diagnostic::new(Code::Bound, msg).primary(span_of(v), "here"));
                }
                n
            }
            _ => {
                self.wrong(v, &name, "a whole number, 0 or more");
                None
            }
        }
    }

    fn flag(&mut self, t: &DeTable<'_>, section: &str, key: &str) -> Option<bool> {
        let (_, v) = self.entry(t, key)?;
        match v.get_ref() {
            DeValue::Boolean(b) => Some(*b),
            _ => {
                self.wrong(v, &format!("{section}.{key}"), "true or false");
                None
            }
        }
    }

    /// One of a flag's values, by the flag's own names.
    fn choice<T: ValueEnum>(&mut self, t: &DeTable<'_>, section: &str, key: &str) -> Option<T> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        let text = self.string(v, &name)?;
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|x| x.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        if let Some(x) = T::value_variants()
            .iter()
            .find(|x| x.to_possible_value().is_some_and(|p| p.get_name() == text))
        {
            return Some(x.clone());
        }
        let mut d = Diagnostic::new(Code::UnknownName, format!("`{name}` cannot be `{text}`"))
            .primary(span_of(v), "not one of the choices");
        d = d.note(format!(
            "the choices are {}",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        if let Some(h) = closest(&text, names.iter().map(String::as_str)) {
            d = d.note(format!("did you mean `{h}`?"));
        }
        self.push(d);
        None
    }

    /// Reports an expression's error where the expression stands: a string written
    /// without escapes stands in the file as it parsed, one quote on, so the error
    /// can point into it.
    fn bad_expression(&mut self, d: Diagnostic, text: &str, span: Span, name: &str) {
        let raw = &self.source.text[span.range()];
        let inner = raw.len() == text.len() + 2 && raw[1..raw.len() - 1] == *text;
        let d = if inner {
            d.shifted(span.start + 1)
        } else {
            Diagnostic {
                labels: Vec::new(),
                ..d
            }
            .primary(span, "in this expression")
        };
        self.push(Diagnostic {
            message: format!("bad expression for `{name}`: {}", d.message),
            ..d
        });
    }

    /// A controller gain in SI, or `default` when the key is absent.
    fn gain(&mut self, t: &DeTable<'_>, key: &str, default: f64) -> Option<f64> {
        match self.entry(t, key) {
            None => Some(default),
            Some((_, v)) => self.number(v, &format!("control.{key}")),
        }
    }

    /// A setting that takes an expression: a number, an expression (checked here,
    /// its errors at their place in the file) or, for a drive, a list of numbers.
    fn setting(
        &mut self,
        t: &DeTable<'_>,
        section: &str,
        key: &str,
        takes: Takes,
    ) -> Option<Given> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        let span = span_of(v);
        let setting = match v.get_ref() {
            DeValue::Integer(_) | DeValue::Float(_) => Setting::Number(self.number(v, &name)?),
            DeValue::String(s) => {
                let checked = match takes {
                    Takes::Drive(scale) => Drive::checked(s, scale).map(drop),
                    Takes::Command(scale) => Drive::checked_command(s, scale).map(drop),
                    Takes::Law => Law::checked(s, 1.0).map(drop),
                };
                if let Err(d) = checked {
                    self.bad_expression(d, s, span, &name);
                    return None;
                }
                Setting::Expr(s.to_string())
            }
            DeValue::Array(items) if matches!(takes, Takes::Drive(_) | Takes::Command(_)) => {
                let values: Option<Vec<f64>> =
                    items.iter().map(|x| self.number(x, &name)).collect();
                let values = values?;
                if values.is_empty() {
                    let d = Diagnostic::new(Code::Type, format!("`{name}` lists no values"))
                        .primary(span, "empty");
                    self.push(d);
                    return None;
                }
                Setting::List(values)
            }
            _ => {
                let wanted = match takes {
                    Takes::Drive(_) => "a number, an expression in t or a list of numbers",
                    Takes::Command(_) => {
                        "a number, an expression in t (and w, under [control]) or a list of numbers"
                    }
                    Takes::Law => "a number or an expression in t and w",
                };
                self.wrong(v, &name, wanted);
                return None;
            }
        };
        Some(Given {
            setting,
            at: Some(format!("`{name}` at {}", self.source.location(span))),
        })
    }

    fn overrides(&mut self, t: &DeTable<'_>) -> Overrides {
        let specs = crate::model::params::specs();
        let checked = ParamFile::from_table(self.source.clone(), t)
            .map_err(Diagnostics::from)
            .and_then(|f| {
                Ok(Overrides {
                    values: f.overrides(&specs)?,
                    members: f
                        .member_values(&specs)
                        .into_iter()
                        .map(|(member, k, v, _)| (member, k, v))
                        .collect(),
                })
            });
        match checked {
            Ok(o) => o,
            Err(d) => {
                self.diags.extend(d.diagnostics);
                Overrides::default()
            }
        }
    }
}

impl Study {
    /// The pump: the parameter file (or the reference pump) with the overrides, the
    /// boundary and the leakage set, then checked for feasibility.
    ///
    /// # Errors
    /// As [`crate::model::params::load_with`].
    pub fn pump(&self) -> Result<generated::Params, Error> {
        crate::model::params::load_with(self.params.as_deref(), &self.overrides, |p| {
            self.boundary.set(p);
            if let Some(l) = self.leakage {
                l.set(p);
            }
        })
    }

    /// The drives of one operating point.
    ///
    /// # Errors
    /// A list of values (a sweep), or an expression that does not parse.
    pub fn drives(&self) -> Result<Drives, Error> {
        let one = |g: &Given, flag: &str, scale: f64, command: bool| match &g.setting {
            Setting::Number(v) => Ok(Drive::constant(*v, scale)),
            Setting::Expr(text) if command => Drive::parse_command(text, flag, scale),
            Setting::Expr(text) => Drive::parse(text, flag, scale),
            Setting::List(v) => Err(Error::Setting {
                message: format!(
                    "{} lists {} values, which is a sweep: run `bentaxis sweep`, or give {flag} with one value",
                    g.at.as_deref().unwrap_or(flag),
                    v.len()
                ),
            }),
        };
        let speed = one(&self.speed_rpm, "--speed-rpm", RPM, false)?;
        let yoke = one(&self.yoke_deg, "--yoke-deg", DEG, true)?;
        if yoke.reads_speed() && self.control.is_none() {
            return Err(Error::Setting {
                message: format!(
                    "{} reads the shaft speed `w`, which only the yoke's controller can follow: add a [control] table, or write the angle in t alone",
                    self.yoke_deg.at.as_deref().unwrap_or("--yoke-deg")
                ),
            });
        }
        Ok(Drives { speed, yoke })
    }

    /// The drive line's torque, if the shaft is free.
    ///
    /// # Errors
    /// An expression that does not parse (a flag's; a file's is checked on reading).
    pub fn torque(&self) -> Result<Option<Law>, Error> {
        let Some(g) = &self.torque_nm else {
            return Ok(None);
        };
        let law = match &g.setting {
            Setting::Number(v) => Law::constant(*v, 1.0),
            Setting::Expr(text) => Law::parse(text, "--torque-nm", 1.0)?,
            Setting::List(_) => {
                return Err(Error::Setting {
                    message: "the drive line's torque is one expression, not a list".into(),
                });
            }
        };
        // A law that is not a number where the run starts (`0/0`, `1/w` from rest)
        // would stop the integrator at its first step with less to say.
        let w0 = self.drives()?.speed.at(0.0).v;
        let t0 = law.at(0.0, w0);
        if !t0.is_finite() {
            return Err(Error::Setting {
                message: format!(
                    "{} is {t0} at the start (t = 0, w = {w0} rad/s): a torque must be a finite number of N·m",
                    g.at.as_deref().unwrap_or("--torque-nm")
                ),
            });
        }
        Ok(Some(law))
    }

    /// Whether a coordinate moves freely (the shaft under a torque, the yoke under
    /// its controller).
    pub fn is_free(&self) -> bool {
        self.torque_nm.is_some() || self.control.is_some()
    }

    /// Each coordinate's motion: the shaft free under `torque` (from the drives'
    /// speed at t = 0) or at the drives' speed; the yoke free under its controller
    /// (commanded by the drives' yoke angle, acting on the ram's area) or at that
    /// angle.
    pub fn coordinates<'a>(
        &self,
        p: &generated::Params,
        drives: &'a Drives,
        torque: Option<&'a Law>,
    ) -> Vec<Coordinate<'a>> {
        let shaft = match torque {
            Some(law) => Coordinate::Free(Free {
                force: Forcing::Law(std::sync::Arc::new(move |t, q| law.at(t, q.phi[1]))),
                inertia: self.drive_inertia,
                start: [0.0, drives.speed.at(0.0).v],
            }),
            None => Coordinate::Rate(&drives.speed),
        };
        let yoke = match &self.control {
            Some(c) => {
                let start = drives.yoke.at_speed(0.0, drives.speed.at(0.0).v);
                Coordinate::Free(Free {
                    force: Forcing::Controller(Controller {
                        command: &drives.yoke,
                        kp: c.kp,
                        ki: c.ki,
                        kd: c.kd,
                        lag: c.lag,
                        area: p.ARAM,
                        p_max: c.p_max.unwrap_or(p.PmaxH),
                    }),
                    inertia: 0.0,
                    start: [start.v, start.d1],
                })
            }
            None => Coordinate::Position(&drives.yoke),
        };
        vec![shaft, yoke]
    }

    /// The operating points of a sweep: every combination, speeds outermost.
    ///
    /// # Errors
    /// An expression in t, which a sweep cannot take.
    pub fn points(&self) -> Result<Vec<Point>, Error> {
        if self.is_free() {
            return Err(Error::Setting {
                message: "a sweep runs prescribed operating points; a free shaft (`torque_nm`) or a controlled yoke (`[control]`) is for `bentaxis simulate`".into(),
            });
        }
        let values = |g: &Given, flag: &str| match &g.setting {
            Setting::Number(v) => Ok(vec![*v]),
            Setting::List(v) => Ok(v.clone()),
            Setting::Expr(text) => Err(Error::Setting {
                message: format!(
                    "{} is the expression `{text}`; a sweep takes numbers (`bentaxis simulate` takes expressions in t)",
                    g.at.as_deref().unwrap_or(flag)
                ),
            }),
        };
        Ok(crate::study::sweep::grid(
            &values(&self.speed_rpm, "--speed-rpm")?,
            &values(&self.yoke_deg, "--yoke-deg")?,
        ))
    }

    /// The study as a scenario file: given to `bentaxis COMMAND --scenario`, it
    /// repeats this study. Paths are absolute; overrides are in SI.
    pub fn to_toml(&self, command: &str) -> String {
        use toml::{Table, Value};
        let setting = |g: &Given| match &g.setting {
            Setting::Number(v) => Value::Float(*v),
            Setting::Expr(s) => Value::String(s.clone()),
            Setting::List(v) => Value::Array(v.iter().map(|x| Value::Float(*x)).collect()),
        };
        let table = |entries: Vec<(&str, Value)>| {
            Value::Table(
                entries
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect::<Table>(),
            )
        };
        let o = &self.options;
        let mut doc = Table::new();
        if let Some(d) = &self.description {
            doc.insert("description".into(), Value::String(d.clone()));
        }
        let mut drive = vec![
            ("speed_rpm", setting(&self.speed_rpm)),
            ("yoke_deg", setting(&self.yoke_deg)),
        ];
        if let Some(torque) = &self.torque_nm {
            drive.push(("torque_nm", setting(torque)));
            drive.push(("inertia", Value::Float(self.drive_inertia)));
        }
        doc.insert("drive".into(), table(drive));
        if let Some(c) = &self.control {
            doc.insert(
                "control".into(),
                table(
                    vec![
                        ("kp", Value::Float(c.kp)),
                        ("ki", Value::Float(c.ki)),
                        ("kd", Value::Float(c.kd)),
                        ("lag", Value::Float(c.lag)),
                    ]
                    .into_iter()
                    .chain(c.p_max.map(|x| ("p_max", Value::Float(x))))
                    .collect(),
                ),
            );
        }
        let boundary: Vec<_> = [
            ("discharge_pa", self.boundary.discharge_pa),
            ("suction_pa", self.boundary.suction_pa),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, Value::Float(v))))
        .collect();
        if !boundary.is_empty() {
            doc.insert("boundary".into(), table(boundary));
        }
        doc.insert(
            "sampling".into(),
            table(vec![
                ("duration", Value::Float(self.duration)),
                ("rate", Value::Float(self.rate)),
            ]),
        );
        doc.insert(
            "solver".into(),
            table(
                vec![
                    ("method", value_name(&o.method)),
                    ("rtol", Value::Float(o.rtol)),
                    ("start", value_name(&o.start)),
                    ("friction", Value::Boolean(o.friction)),
                    ("max_steps", Value::Integer(o.max_steps as i64)),
                ]
                .into_iter()
                .chain(
                    o.max_wall
                        .map(|d| ("max_wall_time", Value::Float(d.as_secs_f64()))),
                )
                .collect(),
            ),
        );
        doc.insert(
            "analysis".into(),
            table(vec![
                ("window", value_name(&self.analysis.window)),
                (
                    "skip_revolutions",
                    Value::Integer(self.analysis.skip as i64),
                ),
            ]),
        );
        doc.insert(
            "outputs".into(),
            table(vec![
                ("contributions", Value::Boolean(o.contributions)),
                ("plots", Value::Boolean(self.plots)),
                ("report", Value::Boolean(self.report)),
                ("format", value_name(&self.format)),
            ]),
        );
        let mut pump = Table::new();
        if let Some(p) = &self.params {
            let p = std::path::absolute(p).unwrap_or_else(|_| p.clone());
            pump.insert("params".into(), Value::String(p.display().to_string()));
        }
        if let Some(l) = &self.leakage {
            pump.insert("leakage".into(), value_name(l));
        }
        let mut overrides: Table = self
            .overrides
            .values
            .iter()
            .map(|&(i, v)| (generated::PARAMS[i].name.to_string(), Value::Float(v)))
            .collect();
        let mut members = Table::new();
        for &(member, k, v) in &self.overrides.members {
            let own = members
                .entry(member.to_string())
                .or_insert_with(|| Value::Table(Table::new()));
            if let Value::Table(own) = own {
                own.insert(generated::PARAMS[k].name.to_string(), Value::Float(v));
            }
        }
        if !members.is_empty() {
            overrides.insert(
                model_dsl::params::MEMBER_TABLE.into(),
                Value::Table(members),
            );
        }
        if !overrides.is_empty() {
            pump.insert("overrides".into(), Value::Table(overrides));
        }
        if !pump.is_empty() {
            doc.insert("pump".into(), Value::Table(pump));
        }
        format!(
            "# The study as run, flags and scenario file merged; overrides are in SI.\n\
             # `bentaxis {command} --scenario THIS_FILE --out DIR` repeats it.\n\n{}",
            toml::to_string(&doc).expect("a table of plain values serializes")
        )
    }
}

/// A TOML type's name with its article: "an integer", "a string".
fn a(kind: &str) -> String {
    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {kind}")
}

/// The command-line name of a choice, which is also its name in a scenario file.
fn value_name<T: ValueEnum>(v: &T) -> toml::Value {
    toml::Value::String(
        v.to_possible_value()
            .map(|p| p.get_name().to_string())
            .unwrap_or_default(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scenario's names for choices are the flags', and the summary's.
    #[test]
    fn choice_names_are_the_names_the_summary_writes() {
        let name = |v: toml::Value| v.as_str().unwrap().to_string();
        for m in Method::value_variants() {
            assert_eq!(name(value_name(m)), m.name());
        }
        for w in Window::value_variants() {
            assert_eq!(name(value_name(w)), w.name());
        }
    }
}
