//! `bentaxis simulate`: integrates the hydraulics along the driven coordinates with a
//! stiff, error-controlled method (diffsol) and the generated analytic Jacobian, and
//! samples every dynamic output at `k/rate`.

use crate::error::{Error, SolverCause, SolverFailed};
use crate::limits::{MAX_MEMORY, MAX_SAMPLES};
use crate::model::drive::Drives;
use crate::physics::dynamics::Coordinate;
use crate::physics::hydraulics::{Counters, Externs, System};
use crate::run::sampler::{self, Plan, Twin};
use generated::{Coords, OUTPUTS, OutputValue, Params, STATES};
use integrate::{Ode, Settings, Stepper};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Set by [`interrupt`]: every run in the process stops at its next step.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Stops every run in the process at its next step, with the time and the state
/// reached (a caller's interrupt: the Python package's on Ctrl-C). Runs started
/// after [`resume`] go on again.
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::Relaxed);
}

/// Lets runs go on after an [`interrupt`]; whether one was made.
pub fn resume() -> bool {
    INTERRUPTED.swap(false, Ordering::Relaxed)
}

/// The integration method (`--method`, a scenario's `solver.method`; `summary.json`
/// writes its [`Method::name`]).
pub use integrate::Method;

/// How the cylinders start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Start {
    /// The seed's rule: suction side at PmaxL, discharge side at PminH.
    Seed,
    /// Revolutions are run first, accumulators held at their initial state, until the
    /// cylinder pressures repeat from one revolution to the next.
    Periodic,
}

/// How a run is integrated, and what each sample records besides the outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The integrator (default: BDF).
    pub method: Method,
    /// The relative tolerance, above 0 and below 1e-2 (default: 1e-6); each absolute
    /// tolerance is it times its state's scale.
    pub rtol: f64,
    /// How the cylinders start (default: the seed's rule).
    pub start: Start,
    /// The integrator gives up after this many steps.
    pub max_steps: usize,
    /// The run stops once it has taken this long (`--max-wall-time`), if set.
    pub max_wall: Option<std::time::Duration>,
    /// The fastest a free shaft may turn, rad/s, if set: the study sets the fastest
    /// whose analysed orders the sampling rate resolves, and a shaft past it stops
    /// the run at once (a torque far beyond the pump's would otherwise drive it
    /// through ever shorter steps).
    pub max_speed: Option<f64>,
    /// Whether the joints' friction acts (off: the seed's simplification, 4.3).
    pub friction: bool,
    /// Whether each source's share of the case channels
    /// ([`generated::CASE_CHANNELS`]) is recorded at every sample
    /// ([`crate::physics::hydraulics::System::outputs_with_shares`]).
    pub contributions: bool,
    /// The threads that take the samples beside the integrator's (which of them
    /// takes which batch of samples does not change the record); `None`: one per
    /// core. A sweep, which runs its points on every core already, takes one.
    pub samplers: Option<usize>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            method: Method::Bdf,
            rtol: 1e-6,
            start: Start::Seed,
            max_steps: 2_000_000,
            max_wall: None,
            max_speed: None,
            friction: true,
            contributions: false,
            samplers: None,
        }
    }
}

/// The integrator's figures for a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Steps taken over the recorded run, a periodic start's not counted.
    pub steps: usize,
    /// Evaluations of the rates, from the system's [`Counters`]: a periodic start's and
    /// the free coordinates' finite differences included.
    pub rhs_evals: usize,
    /// Jacobians assembled, from the system's [`Counters`], a periodic start's included.
    pub jacobian_evals: usize,
    /// The reaction solves of the free coordinates' accelerations in those
    /// evaluations, one per iterate but the last, from the system's [`Counters`]: 0
    /// for a prescribed run.
    pub acceleration_iterates: usize,
    /// Steps the error test rejected over the recorded run.
    pub error_test_failures: usize,
    /// Iterations of the nonlinear solver over the recorded run.
    pub nonlinear_iterations: usize,
    /// Wall-clock time, from building the system through a periodic start to the last
    /// sample, s.
    pub wall_time_s: f64,
    /// Revolutions run before recording, for a periodic start.
    pub start_revolutions: usize,
}

/// A column of the time series: an output, and the member for a family output.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// The output, an index into [`OUTPUTS`].
    pub output: usize,
    /// The family member; 0 for a global output.
    pub member: usize,
    /// The output's name, the member's index for a family output, and the unit's suffix
    /// ([`unit_suffix`]): `p_cyl_3_pa`, `q_discharge_m3s`.
    pub name: String,
}

/// The sampled run.
pub struct Run {
    /// The sample times, `k/rate` from t = 0, s.
    pub time: Vec<f64>,
    /// The coordinates at each sample, with a free coordinate's solved acceleration.
    pub coords: Vec<Coords>,
    /// The time series' columns, in the order of the outputs table (a family output
    /// once per member).
    pub columns: Vec<Column>,
    /// `values[sample][column]`
    pub values: Vec<Vec<f64>>,
    /// The state vector at the first sample, t = 0 (after a periodic start's
    /// revolutions).
    pub first_state: Vec<f64>,
    /// The state vector at the integrator's last step: at the last sample, or past it
    /// by less than a step.
    pub last_state: Vec<f64>,
    /// The integrator's figures.
    pub stats: Stats,
    /// The largest relative residual, over the samples, of the moving assembly's
    /// balance against the case.
    pub global_balance: f64,
    /// The power of the joints' friction at each sample (negative: a loss).
    pub friction_power: Vec<f64>,
    /// The power of the non-driving reactions at each sample.
    pub constraint_power: Vec<f64>,
    /// The solves the friction's fixed point took at each sample.
    pub friction_iterations: Vec<usize>,
    /// `shares[sample][source][k]`: each source's share of case channel `k`
    /// ([`generated::CASE_CHANNELS`]), in the order of
    /// [`generated::SOURCES`]; empty unless [`Options::contributions`].
    pub shares: Vec<Vec<Vec<f64>>>,
    /// The moving parts' kinetic energy at each sample, with the free coordinates'
    /// drive lines ([`crate::physics::hydraulics::Outputs::kinetic`]), J; empty for a
    /// run without free coordinates.
    pub kinetic: Vec<f64>,
    /// The power the drive lines' force laws put in at each sample
    /// ([`crate::physics::hydraulics::Outputs::drive_power`]), W.
    pub drive_power: Vec<f64>,
    /// The power the position controllers put in at each sample, W.
    pub control_power: Vec<f64>,
    /// Whether any coordinate moved freely.
    pub free: bool,
}

impl Run {
    /// The index of the column with this name (`p_cyl_3_pa`, `q_discharge_m3s`).
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// One column over all samples.
    pub fn series(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.column(name)?;
        Some(self.values.iter().map(|row| row[c]).collect())
    }
}

/// `Pa` → `_pa`, `m^3/s` → `_m3s`, a share (`1`) → nothing: the unit part of a
/// time-series column name.
pub fn unit_suffix(unit: &str) -> String {
    match unit {
        "1" => String::new(),
        u => format!("_{}", u.to_lowercase().replace(['^', '/', '·'], "")),
    }
}

pub(super) fn scalar(v: &OutputValue) -> f64 {
    match v {
        OutputValue::Scalar(x) => *x,
        OutputValue::Vector(x) => x[0],
        OutputValue::Matrix(m) => m[0][0],
    }
}

/// Absolute tolerances: the relative tolerance times each state's own scale (a
/// pressure is measured in 0.1 MPa, a volume in cm³, a cylinder's oil in grams).
fn atol(x0: &[f64], sys: &System, rtol: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(x0.len());
    let units: Vec<&str> = state_units(sys);
    for (x, unit) in x0.iter().zip(units) {
        let typical = match unit {
            "Pa" => 1e5,
            "m^3" => 1e-6,
            "kg" => 1e-3,
            _ => 1.0,
        };
        out.push(rtol * x.abs().max(typical));
    }
    out
}

fn state_units(sys: &System) -> Vec<&'static str> {
    let mut units = Vec::with_capacity(sys.len);
    for fs in &generated::FAMILY_SYSTEMS {
        let n = crate::model::params::members(sys.p, fs.family)
            .map(|r| r.count())
            .unwrap_or(0);
        for _ in 0..n {
            units.extend(fs.states.iter().map(|&s| STATES[s].unit));
        }
    }
    if let Some(g) = generated::GLOBAL_SYSTEM {
        units.extend(g.states.iter().map(|&s| STATES[s].unit));
    }
    for _ in sys.free() {
        units.extend(["rad", "rad/s"]);
    }
    for _ in sys.controllers() {
        units.extend(["rad*s", "Pa"]);
    }
    units
}

/// Describes a state vector for a message: each state's name and value.
pub(super) fn describe_state(sys: &System, x: &[f64]) -> String {
    let mut names = Vec::new();
    for fs in &generated::FAMILY_SYSTEMS {
        for i in crate::model::params::members(sys.p, fs.family)
            .into_iter()
            .flatten()
        {
            names.extend(fs.states.iter().map(|&s| format!("{}_{i}", STATES[s].name)));
        }
    }
    if let Some(g) = generated::GLOBAL_SYSTEM {
        names.extend(g.states.iter().map(|&s| STATES[s].name.to_string()));
    }
    for (k, _) in sys.free() {
        let name = generated::COORDS[k].name;
        names.push(name.to_string());
        names.push(format!("{name}'"));
    }
    for (k, _, _) in sys.controllers() {
        let name = generated::COORDS[k].name;
        names.push(format!("{name}_error_integral"));
        names.push(format!("{name}_control_pressure"));
    }
    names
        .iter()
        .zip(x)
        .map(|(n, v)| format!("{n} = {v:.6e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The columns of the time series, in the order of the outputs table.
fn columns(sys: &System, x0: &[f64]) -> Result<Vec<Column>, Error> {
    let outs = sys.outputs(0.0, x0)?.samples;
    Ok(outs
        .iter()
        .map(|(k, member, _)| {
            let info = &OUTPUTS[*k];
            let unit = unit_suffix(info.unit);
            let name = match info.family {
                Some(_) => format!("{}_{member}{unit}", info.name),
                None => format!("{}{unit}", info.name),
            };
            Column {
                output: *k,
                member: *member,
                name,
            }
        })
        .collect())
}

impl Ode for System<'_> {
    fn len(&self) -> usize {
        self.len
    }

    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        System::rhs(self, t, x, dx);
    }

    fn jacobian_times(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]) {
        System::jacobian_times(self, t, x, v, out);
    }
}

/// Integrates from `x0` over `[0, duration]`, calling `sample` at every `k/rate`.
fn integrate(
    sys: &System,
    x0: &[f64],
    duration: f64,
    rate: f64,
    opts: &Options,
    progress: &dyn Fn(f64),
    mut sample: impl FnMut(f64, &[f64]) -> Result<(), Error>,
) -> Result<(Vec<f64>, Stats), Error> {
    let fail = |t: f64, x: &[f64], cause: SolverCause| {
        Error::Solver(Box::new(SolverFailed {
            method: opts.method.name().to_string(),
            time: t,
            state: describe_state(sys, x),
            cause,
        }))
    };
    let settings = Settings {
        method: opts.method,
        rtol: opts.rtol,
        atol: atol(x0, sys, opts.rtol),
        // The runtime keeps its own step limit, with a message that says what it means.
        max_steps: opts.max_steps.saturating_add(1),
    };
    integrate::with_stepper(sys, x0, &settings, |solver| {
        drive(
            solver,
            sys,
            x0,
            duration,
            rate,
            opts,
            progress,
            &mut sample,
            &fail,
        )
    })
    .map_err(|e| fail(0.0, x0, e.into()))?
}

#[allow(clippy::too_many_arguments)]
fn drive(
    solver: &mut dyn Stepper,
    sys: &System,
    x0: &[f64],
    duration: f64,
    rate: f64,
    opts: &Options,
    progress: &dyn Fn(f64),
    sample: &mut impl FnMut(f64, &[f64]) -> Result<(), Error>,
    fail: &dyn Fn(f64, &[f64], SolverCause) -> Error,
) -> Result<(Vec<f64>, Stats), Error> {
    let n_out = (duration * rate + 1e-9).floor() as usize;
    sample(0.0, x0)?;
    if n_out == 0 || duration <= 0.0 {
        return Ok((x0.to_vec(), Stats::default()));
    }
    solver
        .set_stop_time(duration)
        .map_err(|e| fail(0.0, x0, e.into()))?;
    let mut k = 1;
    let mut steps = 0;
    let mut last = x0.to_vec();
    let mut y = vec![0.0; x0.len()];
    let started = Instant::now();
    let shaft = sys
        .free()
        .find(|&(c, _)| c == generated::coord::PHI)
        .map(|(_, at)| at + 1);
    // Steps this short make no progress a run can use: a run that takes a thousand
    // of them in a row is stuck.
    let (tiny, mut tiny_run) = (duration * 1e-13, 0);
    let mut t_last = 0.0;
    while k <= n_out {
        let stepped = match solver.step() {
            Ok(r) => r,
            Err(e) => {
                let (t, x) = solver.state();
                return Err(fail(t, x, e.into()));
            }
        };
        steps += 1;
        let t_now = stepped.t;
        last.copy_from_slice(solver.state().1);
        let y_now = last.as_slice();
        if y_now.iter().any(|v| !v.is_finite()) {
            return Err(fail(
                t_now,
                y_now,
                SolverCause::Stopped("the state is no longer finite".to_string()),
            ));
        }
        if steps > opts.max_steps {
            return Err(fail(
                t_now,
                y_now,
                SolverCause::Stopped(format!(
                    "no convergence: {steps} steps reached only t = {t_now:.6e} s of {duration} s"
                )),
            ));
        }
        tiny_run = if t_now - t_last < tiny {
            tiny_run + 1
        } else {
            0
        };
        t_last = t_now;
        if tiny_run >= 1000 {
            return Err(fail(
                t_now,
                y_now,
                SolverCause::Stopped(format!(
                    "no progress: {tiny_run} steps in a row each shorter than {tiny:.1e} s"
                )),
            ));
        }
        if INTERRUPTED.load(Ordering::Relaxed) {
            return Err(fail(
                t_now,
                y_now,
                SolverCause::Stopped(format!("interrupted at t = {t_now:.6e} s of {duration} s")),
            ));
        }
        if let Some(budget) = opts.max_wall
            && started.elapsed() > budget
        {
            return Err(fail(
                t_now,
                y_now,
                SolverCause::Stopped(format!(
                    "the wall-clock budget of {} s ran out at t = {t_now:.6e} s of {duration} s",
                    budget.as_secs_f64()
                )),
            ));
        }
        if let (Some(at), Some(most)) = (shaft, opts.max_speed)
            && matches!(
                y_now[at].abs().partial_cmp(&most),
                None | Some(std::cmp::Ordering::Greater)
            )
        {
            let rpm = |w: f64| w * 60.0 / std::f64::consts::TAU;
            return Err(fail(
                t_now,
                y_now,
                SolverCause::Stopped(format!(
                    "the free shaft turns at {:.0} rpm, past the {:.0} rpm up to which the sampling rate resolves the analysed orders: raise --rate, or lower the torque",
                    rpm(y_now[at]),
                    rpm(most)
                )),
            ));
        }
        // Samples up to the solver's time are interpolated; one at that time (to
        // round-off) is the step's own state.
        while k <= n_out && (k as f64) / rate <= t_now * (1.0 + 1e-12) {
            let tk = (k as f64) / rate;
            if tk >= t_now {
                sample(tk, y_now)?;
            } else {
                solver
                    .interpolate(tk, &mut y)
                    .map_err(|e| fail(tk, y_now, e.into()))?;
                sample(tk, &y)?;
            }
            k += 1;
        }
        progress(t_now / duration);
        if stepped.at_stop {
            break;
        }
    }
    let st = solver.statistics();
    let Counters {
        rhs_evals,
        jacobian_evals,
        acceleration_iterates,
    } = sys.counters();
    Ok((
        last,
        Stats {
            steps: st.steps.max(steps),
            rhs_evals,
            jacobian_evals,
            acceleration_iterates,
            error_test_failures: st.error_test_failures,
            nonlinear_iterations: st.nonlinear_iterations,
            wall_time_s: 0.0,
            start_revolutions: 0,
        },
    ))
}

/// Runs whole revolutions at the starting operating point, holding the global states
/// (the accumulators) at their initial values, until the members' states at the end
/// of a revolution repeat those at its start to 1e-6.
fn periodic_start(sys: &System, x0: &[f64], opts: &Options) -> Result<(Vec<f64>, usize), Error> {
    if sys.free_offset != sys.len {
        return Err(Error::Setting {
            message: "a periodic start holds the operating point, so it needs every coordinate prescribed; start free coordinates with `--start seed`".to_string(),
        });
    }
    let w = sys.coords(0.0, x0).phi[1];
    if w == 0.0 || !w.is_finite() {
        return Err(Error::Setting {
            message: "a periodic start needs a turning shaft at t = 0".to_string(),
        });
    }
    let period = std::f64::consts::TAU / w.abs();
    // The revolutions are integrated ten times tighter than the run, and the start
    // is settled when a revolution changes the states by ten times the run's
    // tolerance: a threshold at the integrator's own noise is met only by chance.
    let inner = Options {
        start: Start::Seed,
        rtol: opts.rtol / 10.0,
        ..*opts
    };
    let settled = 10.0 * opts.rtol;
    let mut x = x0.to_vec();
    for rev in 1..=40 {
        let (end, _) = integrate(
            sys,
            &x,
            period,
            1.0 / period,
            &inner,
            &|_| {},
            |_, _| Ok(()),
        )?;
        let g0 = sys.global_offset;
        let change = (0..g0)
            .map(|k| (end[k] - x[k]).abs() / x[k].abs().max(1e5))
            .fold(0.0, f64::max);
        x[..g0].copy_from_slice(&end[..g0]);
        if change < settled {
            return Ok((x, rev));
        }
    }
    Err(Error::Unsettled {
        revolutions: 40,
        tolerance: settled,
    })
}

/// The run's length, sampling and tolerance, checked.
///
/// # Errors
/// [`Error::Setting`] naming the value that is out of range.
pub fn check_sampling(duration: f64, rate: f64, opts: &Options) -> Result<(), Error> {
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(Error::Setting {
            message: format!("--duration must be a non-negative number of seconds, not {duration}"),
        });
    }
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::Setting {
            message: format!("--rate must be a positive number of samples per second, not {rate}"),
        });
    }
    if !(opts.rtol > 0.0 && opts.rtol < 1e-2) {
        return Err(Error::Setting {
            message: format!(
                "the relative tolerance must lie between 0 and 1e-2, not {}",
                opts.rtol
            ),
        });
    }
    let samples = (duration * rate).floor() + 1.0;
    if samples > MAX_SAMPLES as f64 {
        return Err(Error::Setting {
            message: format!(
                "{duration} s at {rate} samples per second is {samples:.0} samples; a run may hold at most {MAX_SAMPLES}: lower --rate or --duration"
            ),
        });
    }
    Ok(())
}

/// What the record of a run of `samples` samples of `columns` columns takes, about,
/// bytes: each sample's row, coordinates and energies, the sources' shares with
/// contributions, and the time-series table built from them.
fn footprint(samples: usize, columns: usize, contributions: bool) -> u64 {
    // A vector's header and the allocator's own share of its block.
    const VEC: usize = 40;
    let f = std::mem::size_of::<f64>();
    let row = VEC + columns * f;
    let shares = if contributions {
        VEC + generated::SOURCES.len() * (VEC + generated::CASE_CHANNELS.len() * f)
    } else {
        0
    };
    let scalars = 6 * f + std::mem::size_of::<Coords>();
    let table = columns * f;
    (samples as u64) * (row + shares + scalars + table) as u64
}

/// Simulates the hydraulics and samples every dynamic output.
pub fn simulate(
    p: &Params,
    drives: &Drives,
    duration: f64,
    rate: f64,
    opts: &Options,
    externs: Externs,
    progress: &dyn Fn(f64),
) -> Result<Run, Error> {
    check_sampling(duration, rate, opts)?;
    drives.check_yoke_range(p, duration)?;
    simulate_coordinates(
        p,
        vec![
            Coordinate::Rate(&drives.speed),
            Coordinate::Position(&drives.yoke),
        ],
        duration,
        rate,
        opts,
        externs,
        progress,
    )
}

/// As [`simulate`], with each coordinate prescribed or free
/// ([`crate::physics::dynamics::Coordinate`]). A free yoke that leaves the model's range
/// stops the run with the time and the state.
///
/// # Errors
/// As [`simulate`]; also a free coordinate whose accelerations cannot be solved.
pub fn simulate_coordinates(
    p: &Params,
    coordinates: Vec<Coordinate>,
    duration: f64,
    rate: f64,
    opts: &Options,
    externs: Externs,
    progress: &dyn Fn(f64),
) -> Result<Run, Error> {
    check_sampling(duration, rate, opts)?;
    let start = Instant::now();
    let mut sys = System::with_coordinates(p, coordinates, externs)?;
    sys.friction = opts.friction;
    sys.tolerance = crate::physics::dynamics::tolerance_for(opts.rtol);
    let mut x0 = sys.initial();
    // The record's size is known before any integration, a periodic start's too.
    let columns = columns(&sys, &x0)?;
    let samples = (duration * rate + 1e-9).floor() as usize + 1;
    let bytes = footprint(samples, columns.len(), opts.contributions);
    if bytes > MAX_MEMORY {
        return Err(Error::Setting {
            message: format!(
                "the run would record {samples} samples of {} columns{}, about {:.1} GiB; a run may take at most {} GiB: lower --rate or --duration{}",
                columns.len(),
                if opts.contributions {
                    " and their sources' shares"
                } else {
                    ""
                },
                crate::limits::gib(bytes),
                MAX_MEMORY >> 30,
                if opts.contributions {
                    ", or turn --contributions off"
                } else {
                    ""
                }
            ),
        });
    }
    let mut start_revolutions = 0;
    if opts.start == Start::Periodic {
        let (x, revs) = periodic_start(&sys, &x0, opts)?;
        x0 = x;
        start_revolutions = revs;
    }
    let share_outputs: Vec<usize> = if opts.contributions {
        generated::CASE_CHANNELS.iter().map(|id| id.0).collect()
    } else {
        Vec::new()
    };
    // A free coordinate must stay in the range the geometry is checked over.
    let ranges: Vec<(usize, f64, f64)> = sys
        .free()
        .filter_map(|(k, _)| match (generated::COORDS[k].range)(p) {
            generated::CoordRange::Interval(lo, hi) => Some((k, lo, hi)),
            generated::CoordRange::Periodic(_) => None,
        })
        .collect();
    let plan = Plan {
        share_outputs: &share_outputs,
        ranges: &ranges,
        columns: &columns,
    };
    let twin = Twin {
        p,
        coordinates: sys.coordinates.clone(),
        externs: sys.externs().clone(),
        friction: sys.friction,
        tolerance: sys.tolerance,
    };
    let samplers = opts.samplers.unwrap_or_else(sampler::cores).max(1);
    let ((last_state, mut stats), record) = sampler::alongside(twin, &plan, samplers, |sample| {
        // A failed evaluation of the rates says why the integrator stopped.
        integrate(&sys, &x0, duration, rate, opts, progress, sample)
            .map_err(|e| sys.take_failure().unwrap_or(e))
    })?;
    stats.wall_time_s = start.elapsed().as_secs_f64();
    stats.start_revolutions = start_revolutions;
    Ok(Run {
        time: record.time,
        coords: record.coords,
        columns,
        values: record.values,
        first_state: record.first_state,
        last_state,
        stats,
        global_balance: record.global_balance,
        friction_power: record.friction_power,
        constraint_power: record.constraint_power,
        friction_iterations: record.friction_iterations,
        shares: record.shares,
        kinetic: record.kinetic,
        drive_power: record.drive_power,
        control_power: record.control_power,
        free: sys.free_offset < sys.len,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::drive::Drives;

    /// The record does not depend on how many samplers took the samples: three
    /// samplers give what one gives, bit for bit, over batches and a partial last one.
    #[test]
    fn the_samplers_change_nothing() {
        let p = crate::model::params::reference();
        let drives = Drives::constant(1500.0, 30.0);
        let record = |samplers: usize| {
            let coordinates = vec![
                Coordinate::Rate(&drives.speed),
                Coordinate::Position(&drives.yoke),
            ];
            let opts = Options {
                contributions: true,
                samplers: Some(samplers),
                ..Options::default()
            };
            let externs = Externs::for_model(&p);
            simulate_coordinates(&p, coordinates, 0.06, 10_000.0, &opts, externs, &|_| {}).unwrap()
        };
        let (one, three) = (record(1), record(3));
        assert_eq!(one.time.len(), 601);
        assert!(one.time.windows(2).all(|w| w[0] < w[1]), "in sample order");
        assert_eq!(one.time, three.time);
        assert_eq!(one.values, three.values);
        assert_eq!(one.shares, three.shares);
        assert_eq!(one.friction_power, three.friction_power);
        assert_eq!(one.friction_iterations, three.friction_iterations);
        assert_eq!(one.first_state, three.first_state);
        assert_eq!(one.last_state, three.last_state);
    }
}
