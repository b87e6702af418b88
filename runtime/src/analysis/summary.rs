//! `summary.json` of a simulation: flow, ripple, pressures, cavitation, the oil
//! balance, the integrator's figures, the reactions on the case, the balance of the
//! moving assembly and where the drive's power goes.

use crate::analysis::summary_file::{
    ChannelHarmonics, Energy, FrictionIterations, Harmonics as HarmonicsSummary, Line,
    PowerBalance, Stat, Summary,
};
use crate::error::Error;
use crate::io::table::{Table, Values};
use crate::run::simulate::{Options, Run};
use generated::{CASE_CHANNELS, OutputId, Params, output};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The columns of an output (one per member for a family output).
fn columns_of(run: &Run, id: OutputId) -> Result<Vec<usize>, Error> {
    let cols: Vec<usize> = (0..run.columns.len())
        .filter(|&c| run.columns[c].output == id.0)
        .collect();
    if cols.is_empty() {
        return Err(Error::Model {
            message: format!(
                "the run has no column of output `{}`, which `simulate` reports",
                id.info().name
            ),
        });
    }
    Ok(cols)
}

/// The samples of the last full revolution of the shaft, or all of them if the run
/// is shorter than a revolution.
pub fn last_revolution(run: &Run) -> (std::ops::Range<usize>, bool) {
    let n = run.time.len();
    let Some(end) = run.coords.last().map(|q| q.phi[0]) else {
        return (0..0, false);
    };
    let start = run
        .coords
        .iter()
        .position(|q| q.phi[0] >= end - std::f64::consts::TAU);
    match start {
        Some(s) if run.coords[0].phi[0] <= end - std::f64::consts::TAU => (s..n, true),
        _ => (0..n, false),
    }
}

/// The samples of the most whole revolutions from the first sample, the last
/// revolution's end included, and their count; all samples and 0 if the run is
/// shorter than a revolution.
pub fn whole_revolutions(run: &Run) -> (std::ops::Range<usize>, usize) {
    let phi: Vec<f64> = run.coords.iter().map(|q| q.phi[0]).collect();
    match crate::analysis::spectrum::revolutions(&phi, 0) {
        Some(r) => (r.start..r.start + r.len + 1, r.turns),
        None => (0..run.time.len(), 0),
    }
}

/// The time average of a column over a window, by the trapezoidal rule.
fn mean_over(run: &Run, window: &std::ops::Range<usize>, col: usize) -> f64 {
    let x: Vec<f64> = run.values.iter().map(|r| r[col]).collect();
    series_mean(&run.time, &x, window)
}

/// The time average of a series over a window, by the trapezoidal rule.
fn series_mean(time: &[f64], x: &[f64], window: &std::ops::Range<usize>) -> f64 {
    let (a, b) = (window.start, window.end);
    if b <= a + 1 {
        return x.get(a).copied().unwrap_or(f64::NAN);
    }
    let sum: f64 = (a..b - 1)
        .map(|k| 0.5 * (time[k + 1] - time[k]) * (x[k] + x[k + 1]))
        .sum();
    sum / (time[b - 1] - time[a])
}

/// Mean and rms of each reaction channel over whole revolutions.
fn reaction_stats(
    run: &Run,
    window: &std::ops::Range<usize>,
) -> Result<BTreeMap<String, Stat>, Error> {
    let mut out = BTreeMap::new();
    for id in CASE_CHANNELS {
        let c = columns_of(run, id)?[0];
        let mean = mean_over(run, window, c);
        let n = window.len().max(1) as f64;
        let rms = (window
            .clone()
            .map(|k| run.values[k][c].powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        out.insert(run.columns[c].name.clone(), Stat { mean, rms });
    }
    Ok(out)
}

/// Where the drive's power goes, as means over whole revolutions.
fn power_balance(
    run: &Run,
    window: &std::ops::Range<usize>,
    turns: usize,
) -> Result<PowerBalance, Error> {
    let mean = |id: OutputId| -> Result<f64, Error> {
        Ok(mean_over(run, window, columns_of(run, id)?[0]))
    };
    let shaft = mean(output::POWER_SHAFT)? + mean(output::POWER_RAM)?;
    let pistons = mean(output::POWER_PISTONS)?;
    let delivered = mean(output::POWER_DELIVERED)?;
    let throttling = mean(output::POWER_THROTTLING)?;
    let compression = mean(output::POWER_COMPRESSION)?;
    let leakage = mean(output::POWER_LEAKAGE)?;
    let film = mean(output::POWER_FILM)?;
    let friction = -series_mean(&run.time, &run.friction_power, window);
    let constraint = -series_mean(&run.time, &run.constraint_power, window);
    // The rods' prescribed spin is not exactly the shaft's (frame CR), so once the
    // ball friction loads it, the cup's spin constraint does work: it is listed as
    // constraint_w rather than hidden in the residual.
    let accounted = delivered + throttling + compression + leakage + film + friction + constraint;
    Ok(PowerBalance {
        shaft_w: shaft,
        pistons_w: pistons,
        delivered_w: delivered,
        throttling_w: throttling,
        compression_w: compression,
        leakage_w: leakage,
        film_w: film,
        friction_w: friction,
        constraint_w: constraint,
        residual_pct: 100.0 * (shaft - accounted) / shaft.abs(),
        revolutions: turns,
        note: "losses are positive; constraint_w is the work of joints whose constrained direction moves (the rods' prescribed spin); the residual is the mean rate of the bodies' kinetic and potential energy, zero over whole revolutions".into(),
    })
}

/// The summary of a run: its flow, pressures, oil balance, integrator figures,
/// case channels' statistics, harmonics (from `harmonics`, taken with `analysis`)
/// and power balance; the energy and contributions are added where they apply.
pub fn summarize(
    run: &Run,
    p: &Params,
    opts: &Options,
    (duration, rate): (f64, f64),
    analysis: &Analysis,
    harmonics: Option<&Harmonics>,
) -> Result<Summary, Error> {
    let discharge = columns_of(run, output::Q_DISCHARGE)?[0];
    let pressures = columns_of(run, output::P_CYL)?;
    let held = columns_of(run, output::M_CYL)?;
    let drift = columns_of(run, output::M_DRIFT_CYL)?;
    let (window, full) = last_revolution(run);
    let q: Vec<f64> = window.clone().map(|k| run.values[k][discharge]).collect();
    let mean = q.iter().sum::<f64>() / q.len().max(1) as f64;
    let (lo, hi) = q
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let ripple = if mean != 0.0 {
        100.0 * (hi - lo) / mean.abs()
    } else {
        f64::NAN
    };
    let mut pmin = f64::INFINITY;
    let mut pmax = f64::NEG_INFINITY;
    for row in &run.values {
        for &c in &pressures {
            pmin = pmin.min(row[c]);
            pmax = pmax.max(row[c]);
        }
    }
    let drift_at = |row: &Vec<f64>| drift.iter().map(|&c| row[c].abs()).sum::<f64>();
    let balance = run.values.last().map_or(0.0, drift_at);
    let drift_max = run.values.iter().map(drift_at).fold(0.0, f64::max);
    let moved: f64 = held
        .iter()
        .map(|&m| {
            run.values
                .windows(2)
                .map(|pair| (pair[1][m] - pair[0][m]).abs())
                .sum::<f64>()
        })
        .sum();
    let series = |c: &usize| run.values.iter().map(|row| row[*c]).collect::<Vec<f64>>();
    let phi: Vec<f64> = run.coords.iter().map(|q| q.phi[0]).collect();
    let cavitation = crate::analysis::cavitation::of(
        &run.time,
        &phi,
        &columns_of(run, output::GAS_CYL)?
            .iter()
            .map(series)
            .collect::<Vec<_>>(),
        &columns_of(run, output::VAPOUR_CYL)?
            .iter()
            .map(series)
            .collect::<Vec<_>>(),
    );
    let t_window = (
        run.time[window.start],
        run.time[window.end.saturating_sub(1)],
    );
    let s = &run.stats;
    let (whole, turns) = whole_revolutions(run);
    let reactions = reaction_stats(run, &whole)?;
    let power = power_balance(run, &whole, turns)?;
    Ok(Summary {
        mean_flow_lpm: mean * 60_000.0,
        flow_ripple_pct: ripple,
        ripple_window_s: [t_window.0, t_window.1],
        full_revolution: full,
        min_cylinder_pressure_pa: pmin,
        max_cylinder_pressure_pa: pmax,
        cavitation,
        vapour_pressure_pa: p.p_vap,
        oil_mass_balance_kg: balance,
        oil_mass_drift_max_kg: drift_max,
        oil_mass_moved_kg: moved,
        oil_mass_balance_relative: if moved > 0.0 { balance / moved } else { 0.0 },
        steps: s.steps,
        rhs_evals: s.rhs_evals,
        jacobian_evals: s.jacobian_evals,
        acceleration_iterates: s.acceleration_iterates,
        error_test_failures: s.error_test_failures,
        nonlinear_iterations: s.nonlinear_iterations,
        wall_time_s: s.wall_time_s,
        method: opts.method.name().to_string(),
        rtol: opts.rtol,
        start: match opts.start {
            crate::run::simulate::Start::Seed => "seed",
            crate::run::simulate::Start::Periodic => "periodic",
        }
        .to_string(),
        start_revolutions: s.start_revolutions,
        duration_s: duration,
        rate_hz: rate,
        samples: run.time.len(),
        reactions,
        reactions_window_s: [run.time.get(whole.start).copied(), run.time.last().copied()],
        global_balance_residual: run.global_balance,
        friction: opts.friction,
        friction_iterations: FrictionIterations {
            max: run.friction_iterations.iter().max().copied(),
            mean: run.friction_iterations.iter().sum::<usize>() as f64
                / run.friction_iterations.len().max(1) as f64,
        },
        power_balance: power,
        description: None,
        energy: None,
        harmonics: harmonics_json(run, analysis, harmonics)?,
        contributions: None,
    })
}

/// For a run with free coordinates: the kinetic energy the moving parts and their
/// drive lines lost, against what the accumulators' gas stored (polytropic work,
/// (pV − p₀V₀)/(n − 1)), what the run's losses took (the time integrals of the
/// throttling, leakage, film, friction, compression and moving constraints' powers)
/// and what the free coordinates' drives took (the shaft's torque law, the yoke's
/// controller). `None` for a prescribed run, whose drive supplies whatever the
/// motion needs.
///
/// # Errors
/// A channel the model does not have.
pub fn energy(run: &Run, p: &Params) -> Result<Option<Energy>, Error> {
    if !run.free || run.time.len() < 2 {
        return Ok(None);
    }
    let column = |id: OutputId| -> Result<Vec<f64>, Error> {
        let c = columns_of(run, id)?[0];
        Ok(run.values.iter().map(|row| row[c]).collect())
    };
    // −∫P dV of a side: the polytropic gas's (pV − p₀V₀)/(n − 1), or a held side's
    // −P ΔV (its accumulator's state then counts the oil the boundary took).
    let gas = |pressure: OutputId, volume: OutputId, held: f64| -> Result<f64, Error> {
        let (pr, v) = (column(pressure)?, column(volume)?);
        let last = pr.len() - 1;
        Ok(if held > 0.0 {
            -held * (v[last] - v[0])
        } else {
            (pr[last] * v[last] - pr[0] * v[0]) / (p.n_poly - 1.0)
        })
    };
    let integral = |values: &[f64]| -> f64 {
        (1..values.len())
            .map(|k| 0.5 * (values[k] + values[k - 1]) * (run.time[k] - run.time[k - 1]))
            .sum()
    };
    let (k0, k1) = (run.kinetic[0], run.kinetic[run.kinetic.len() - 1]);
    let hpa = gas(output::P_HPA, output::V_GAS_HPA, p.p_discharge)?;
    let lpa = gas(output::P_LPA, output::V_GAS_LPA, p.p_suction)?;
    let mut losses = 0.0;
    for id in [
        output::POWER_THROTTLING,
        output::POWER_LEAKAGE,
        output::POWER_LOAD,
        output::POWER_FILM,
        output::POWER_COMPRESSION,
    ] {
        losses += integral(&column(id)?);
    }
    losses -= integral(&run.friction_power) + integral(&run.constraint_power);
    let lost = k0 - k1;
    let (drive, control) = (-integral(&run.drive_power), -integral(&run.control_power));
    let accounted = hpa + lpa + losses + drive + control;
    Ok(Some(Energy {
        kinetic_start_j: k0,
        kinetic_end_j: k1,
        kinetic_lost_j: lost,
        hpa_stored_j: hpa,
        lpa_stored_j: lpa,
        stored_j: hpa + lpa,
        stored_fraction_of_kinetic_lost: if lost != 0.0 { (hpa + lpa) / lost } else { f64::NAN },
        losses_j: losses,
        drive_j: drive,
        control_j: control,
        residual_j: lost - accounted,
        residual_relative: if lost != 0.0 { (lost - accounted) / lost.abs() } else { f64::NAN },
        note: "kinetic: the moving parts' ½q̇ᵀMq̇ from the generated generalized inertia, with the drive lines; stored: the accumulators' polytropic gas work (the LPA's is negative as it gives oil), or a held side's −PΔV; losses: throttling, leakage, the load orifice, the valve plate's film, the joints' friction, the work that compresses the cylinders' oil (the flows carry it into the kidneys, whose accumulators take volumes, not that energy) and the moving constraints' work (the rods' prescribed spin); drive: the work the drive line's torque law takes from the shaft (−∫τω dt, positive when it takes); control: the same for the yoke's controller (the ram); the residual is what none of these accounts for (the oil's own compression, the constraints' work, the time integrals' error)".into(),
    }))
}

/// The time series: `time_s, phi_rad, theta_rad, omega_shaft_rad_s`, then every
/// column of the run.
pub fn timeseries(run: &Run) -> Table {
    let coord =
        |f: fn(&generated::Coords) -> f64| Values::Float(run.coords.iter().map(f).collect());
    let mut table = Table::default()
        .with("time_s", Values::Float(run.time.clone()))
        .with("phi_rad", coord(|q| q.phi[0]))
        .with("theta_rad", coord(|q| q.theta[0]))
        .with("omega_shaft_rad_s", coord(|q| q.phi[1]));
    for (c, column) in run.columns.iter().enumerate() {
        let values = run.values.iter().map(|row| row[c]).collect();
        table = table.with(column.name.clone(), Values::Float(values));
    }
    table
}

/// How the spectra of a run are taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Analysis {
    /// The spectral window (default: rectangular, exact over whole revolutions).
    pub window: crate::analysis::spectrum::Window,
    /// Revolutions left out at the start, for the start-up transient.
    pub skip: usize,
    /// The highest shaft order in the harmonic tables.
    pub max_order: usize,
}

impl Default for Analysis {
    fn default() -> Analysis {
        Analysis {
            window: crate::analysis::spectrum::Window::Rectangular,
            skip: 1,
            max_order: 40,
        }
    }
}

/// The whole revolutions the spectra are taken over: after `skip` of them, or after
/// none when the run is too short for that.
pub fn analysis_revolutions(
    run: &Run,
    a: &Analysis,
) -> Option<crate::analysis::spectrum::Revolutions> {
    let phi: Vec<f64> = run.coords.iter().map(|q| q.phi[0]).collect();
    crate::analysis::spectrum::revolutions(&phi, a.skip)
        .or_else(|| crate::analysis::spectrum::revolutions(&phi, 0))
}

/// The revolutions the harmonics are taken over, and each column's harmonics
/// (`[column][order]`).
pub type Harmonics = (
    crate::analysis::spectrum::Revolutions,
    Vec<Vec<crate::analysis::spectrum::Harmonic>>,
);

/// Each column's harmonics over whole revolutions, with the window they were taken
/// over; `None` for a run shorter than a revolution. The writers below take it
/// computed once.
pub fn column_harmonics(run: &Run, a: &Analysis) -> Option<Harmonics> {
    let rev = analysis_revolutions(run, a)?;
    let table = {
        let grid = angle_grid(run, &rev);
        (0..run.columns.len())
            .into_par_iter()
            .map(|c| {
                let x: Vec<f64> = run.values.iter().map(|r| r[c]).collect();
                grid.harmonics(&run.time, &x, a.max_order, a.window)
            })
            .collect()
    };
    Some((rev, table))
}

/// Uniform shaft angle over `rev` for the run's columns and shares, all sampled at
/// its samples' angles: built once for the columns' harmonics, and once again for
/// the sources' shares, when they are split.
pub fn angle_grid(
    run: &Run,
    rev: &crate::analysis::spectrum::Revolutions,
) -> crate::analysis::spectrum::AngleGrid {
    let phi: Vec<f64> = run.coords.iter().map(|q| q.phi[0]).collect();
    crate::analysis::spectrum::AngleGrid::new(&phi, rev.clone())
}

/// `harmonics.csv`: one row per column and shaft order, the amplitude calibrated
/// (order 0 is the mean).
pub fn harmonics_table(run: &Run, harmonics: Option<&Harmonics>) -> Table {
    let lines: Vec<(usize, &crate::analysis::spectrum::Harmonic)> = harmonics
        .map(|(_, table)| {
            table
                .iter()
                .enumerate()
                .flat_map(|(c, lines)| lines.iter().map(move |h| (c, h)))
                .collect()
        })
        .unwrap_or_default();
    let float = |f: fn(&crate::analysis::spectrum::Harmonic) -> f64| {
        Values::Float(lines.iter().map(|(_, h)| f(h)).collect())
    };
    Table::default()
        .with(
            "channel",
            Values::Text(
                lines
                    .iter()
                    .map(|(c, _)| run.columns[*c].name.clone())
                    .collect(),
            ),
        )
        .with(
            "order",
            Values::Int(lines.iter().map(|(_, h)| h.order as i64).collect()),
        )
        .with("frequency_hz", float(|h| h.hz))
        .with("amplitude", float(|h| h.amplitude))
        .with("phase_rad", float(|h| h.phase))
}

/// `spectra`: every column's amplitude spectrum over the analysis window, one row
/// per frequency (no rows for a run shorter than the window).
pub fn spectra_table(run: &Run, a: &Analysis) -> Table {
    let spectra: Vec<crate::analysis::spectrum::Spectrum> = match analysis_revolutions(run, a) {
        None => Vec::new(),
        Some(rev) => {
            let dt = (run.time[rev.start + rev.len] - run.time[rev.start]) / rev.len as f64;
            // Each column's spectrum on whichever core is free: they are independent,
            // and the run waits for them after its last step.
            (0..run.columns.len())
                .into_par_iter()
                .map(|c| {
                    let x: Vec<f64> = (rev.start..rev.start + rev.len)
                        .map(|k| run.values[k][c])
                        .collect();
                    crate::analysis::spectrum::spectrum(&x, dt, a.window)
                })
                .collect()
        }
    };
    let frequency = spectra.first().map(|s| s.frequency.clone());
    let mut table =
        Table::default().with("frequency_hz", Values::Float(frequency.unwrap_or_default()));
    for (c, column) in run.columns.iter().enumerate() {
        let amplitude = spectra.get(c).map(|s| s.amplitude.clone());
        table = table.with(
            column.name.clone(),
            Values::Float(amplitude.unwrap_or_default()),
        );
    }
    table
}

/// For `summary.json`: the window, and for each case channel its mean and its five
/// strongest shaft orders.
fn harmonics_json(
    run: &Run,
    a: &Analysis,
    harmonics: Option<&Harmonics>,
) -> Result<HarmonicsSummary, Error> {
    let Some((rev, table)) = harmonics else {
        return Ok(HarmonicsSummary {
            note: Some("the run is shorter than one revolution".into()),
            window: None,
            revolutions: None,
            from_s: None,
            to_s: None,
            resampled_in_angle: None,
            channels: None,
        });
    };
    let mut channels = BTreeMap::new();
    for id in CASE_CHANNELS {
        let c = columns_of(run, id)?[0];
        let lines = &table[c];
        let mut strongest: Vec<&crate::analysis::spectrum::Harmonic> =
            lines.iter().filter(|h| h.order > 0).collect();
        strongest.sort_by(|x, y| y.amplitude.total_cmp(&x.amplitude));
        channels.insert(
            run.columns[c].name.clone(),
            ChannelHarmonics {
                mean: lines.first().map(|h| h.amplitude).filter(|m| m.is_finite()),
                strongest: strongest
                    .iter()
                    .take(5)
                    .map(|h| Line {
                        order: h.order,
                        hz: h.hz,
                        amplitude: h.amplitude,
                    })
                    .collect(),
            },
        );
    }
    Ok(HarmonicsSummary {
        note: None,
        window: Some(a.window.name().to_string()),
        revolutions: Some(rev.turns),
        from_s: Some(run.time[rev.start]),
        to_s: Some(run.time[rev.start + rev.len]),
        resampled_in_angle: Some(!rev.uniform),
        channels: Some(channels),
    })
}

/// Segment length, hop (s) and highest frequency (Hz) of the case channels'
/// short-time spectra ([`spectrograms`]): a 0.05 s Hann segment resolves 20 Hz, a
/// sixth of the shaft's frequency at 1200 rpm.
pub const SPECTROGRAM: (f64, f64, f64) = (0.05, 0.0125, 2000.0);

/// Each case channel's short-time spectrum through the run, bins up to
/// [`SPECTROGRAM`]'s highest frequency: (column, spectrogram).
pub fn spectrograms(run: &Run) -> Vec<(usize, crate::analysis::spectrum::Spectrogram)> {
    if run.time.len() < 2 {
        return Vec::new();
    }
    let dt = run.time[1] - run.time[0];
    let (segment, hop, max_hz) = SPECTROGRAM;
    let (length, step) = (
        (segment / dt).round() as usize,
        ((hop / dt).round() as usize).max(1),
    );
    CASE_CHANNELS
        .iter()
        .filter_map(|id| {
            let c = run.columns.iter().position(|col| col.output == id.0)?;
            let x: Vec<f64> = run.values.iter().map(|row| row[c]).collect();
            let mut sg = crate::analysis::spectrum::spectrogram(
                &x,
                dt,
                length,
                step,
                crate::analysis::spectrum::Window::Hann,
            );
            let bins = sg.frequency.iter().take_while(|&&f| f <= max_hz).count();
            sg.frequency.truncate(bins);
            for a in &mut sg.amplitude {
                a.truncate(bins);
            }
            Some((c, sg))
        })
        .collect()
}

/// `spectrogram`: one row per case channel, segment and bin.
pub fn spectrogram_table(
    run: &Run,
    sgs: &[(usize, crate::analysis::spectrum::Spectrogram)],
) -> Table {
    let (mut channel, mut time, mut frequency, mut amplitude) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (c, sg) in sgs {
        for (k, t) in sg.time.iter().enumerate() {
            for (b, f) in sg.frequency.iter().enumerate() {
                channel.push(run.columns[*c].name.clone());
                time.push(*t);
                frequency.push(*f);
                amplitude.push(sg.amplitude[k][b]);
            }
        }
    }
    Table::default()
        .with("channel", Values::Text(channel))
        .with("time_s", Values::Float(time))
        .with("frequency_hz", Values::Float(frequency))
        .with("amplitude", Values::Float(amplitude))
}
