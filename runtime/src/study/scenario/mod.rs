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
//! [pump.overrides.member.3]           # a member's own value of its family's parameter
//! Mp = "0.252 kg"
//!
//! [tolerances]                        # `bentaxis montecarlo`: how each pump is drawn
//! Mp = { normal = "0.17 g" }          # (see `crate::study::tolerances`)
//! [montecarlo]
//! samples = 200
//! seed = 1
//!
//! [sweep]
//! shard = "2/8"                       # `bentaxis sweep`: the 2nd of 8 parts of the grid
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
use crate::study::sweep::Shard;
use crate::study::tolerances::Tolerances;
use clap::ValueEnum;
use model_dsl::diag::{Code, Diagnostic, Diagnostics, closest};
use model_dsl::params::ParamFile;
use model_dsl::units::{Dim, parse_quantity};
use model_dsl::{Source, Span};
use std::path::{Path, PathBuf};
use toml::de::DeTable;

mod reader;
mod written;

use reader::Reader;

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
    /// How a Monte Carlo study draws its pumps (`--tolerances`, `[tolerances]`).
    pub tolerances: Option<Tolerances>,
    /// A Monte Carlo study's number of drawn pumps (`--samples`, `montecarlo.samples`).
    pub samples: Option<usize>,
    /// A Monte Carlo study's seed (`--seed`, `montecarlo.seed`).
    pub seed: Option<u64>,
    /// The part of a sweep's grid this run holds (`--shard K/N`, `sweep.shard`).
    pub shard: Option<Shard>,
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
    /// How a Monte Carlo study draws its pumps (`--tolerances`, `[tolerances]`).
    pub tolerances: Option<Tolerances>,
    /// A Monte Carlo study's number of drawn pumps (`--samples`, `montecarlo.samples`).
    pub samples: Option<usize>,
    /// A Monte Carlo study's seed (`--seed`, `montecarlo.seed`).
    pub seed: Option<u64>,
    /// The part of a sweep's grid this run holds (`--shard K/N`, `sweep.shard`).
    pub shard: Option<Shard>,
    /// What the study chose where it was not told (the length and rate of a run),
    /// each a line for its user.
    pub chosen: Vec<String>,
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
            tolerances: self.tolerances.or(under.tolerances),
            samples: self.samples.or(under.samples),
            seed: self.seed.or(under.seed),
            shard: self.shard.or(under.shard),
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
        let speed_rpm = self
            .speed_rpm
            .ok_or_else(|| required("--speed-rpm", "drive.speed_rpm"))?;
        let yoke_deg = self
            .yoke_deg
            .ok_or_else(|| required("--yoke-deg", "drive.yoke_deg"))?;
        let (duration, rate, chosen) = crate::study::sampling::choose(
            Some(&speed_rpm),
            self.torque_nm.is_some(),
            self.skip_revolutions.unwrap_or(analysis.skip),
            analysis.max_order,
            (self.duration, self.rate),
            &required,
        )?;
        Ok(Study {
            speed_rpm,
            yoke_deg,
            duration,
            rate,
            chosen,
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
            tolerances: self.tolerances,
            samples: self.samples,
            seed: self.seed,
            shard: self.shard,
        })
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
}
