//! `summary.json` of a simulation: flow, ripple, pressures, cavitation, the oil
//! balance and the integrator's figures.

use crate::error::Error;
use crate::simulate::{Options, Run};
use generated::{OUTPUTS, Params};
use serde_json::{Value, json};

/// The columns of an output (one per member for a family output).
fn columns_of(run: &Run, name: &str) -> Result<Vec<usize>, Error> {
    let cols: Vec<usize> = (0..run.columns.len())
        .filter(|&c| OUTPUTS[run.columns[c].output].name == name)
        .collect();
    if cols.is_empty() {
        return Err(Error::Argument {
            message: format!("the model has no output `{name}`, which `simulate` reports"),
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

/// The trapezoidal integral of a column over all samples.
fn integral(run: &Run, col: usize, f: impl Fn(f64) -> f64) -> f64 {
    run.time
        .windows(2)
        .enumerate()
        .map(|(k, w)| 0.5 * (w[1] - w[0]) * (f(run.values[k][col]) + f(run.values[k + 1][col])))
        .sum()
}

pub fn summarize(
    run: &Run,
    p: &Params,
    opts: &Options,
    duration: f64,
    rate: f64,
) -> Result<Value, Error> {
    let discharge = columns_of(run, "q_discharge")?[0];
    let suction = columns_of(run, "q_suction")?[0];
    let pressures = columns_of(run, "p_cyl")?;
    let (hpa, lpa) = (
        columns_of(run, "v_gas_hpa")?[0],
        columns_of(run, "v_gas_lpa")?[0],
    );
    let intake = columns_of(run, "w_cyl")?;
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
    let (first, last) = (&run.values[0], &run.values[run.values.len() - 1]);
    let delta = |c: usize| last[c] - first[c];
    let balance = delta(hpa) + delta(lpa) - intake.iter().map(|&c| delta(c)).sum::<f64>();
    let moved = integral(run, discharge, f64::abs) + integral(run, suction, f64::abs);
    let t_window = (
        run.time[window.start],
        run.time[window.end.saturating_sub(1)],
    );
    let s = &run.stats;
    Ok(json!({
        "mean_flow_lpm": mean * 60_000.0,
        "flow_ripple_pct": ripple,
        "ripple_window_s": [t_window.0, t_window.1],
        "full_revolution": full,
        "min_cylinder_pressure_pa": pmin,
        "max_cylinder_pressure_pa": pmax,
        "cavitation": pmin < p.p_vap,
        "vapour_pressure_pa": p.p_vap,
        "oil_volume_balance_m3": balance,
        "oil_volume_moved_m3": moved,
        "oil_volume_balance_relative": if moved > 0.0 { balance.abs() / moved } else { 0.0 },
        "steps": s.steps,
        "rhs_evals": s.rhs_evals,
        "jacobian_evals": s.jacobian_evals,
        "error_test_failures": s.error_test_failures,
        "nonlinear_iterations": s.nonlinear_iterations,
        "wall_time_s": s.wall_time_s,
        "method": opts.method.name(),
        "rtol": opts.rtol,
        "start": match opts.start { crate::simulate::Start::Seed => "seed", crate::simulate::Start::Periodic => "periodic" },
        "start_revolutions": s.start_revolutions,
        "duration_s": duration,
        "rate_hz": rate,
        "samples": run.time.len(),
    }))
}

/// `time_s, phi_rad, theta_rad, omega_shaft_rad_s,` then every column of the run.
pub fn write_timeseries(run: &Run, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut header = vec!["time_s", "phi_rad", "theta_rad", "omega_shaft_rad_s"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    header.extend(run.columns.iter().map(|c| c.name.clone()));
    writeln!(out, "{}", header.join(","))?;
    for (k, t) in run.time.iter().enumerate() {
        let q = &run.coords[k];
        write!(out, "{t:?},{:?},{:?},{:?}", q.phi[0], q.theta[0], q.phi[1])?;
        for v in &run.values[k] {
            write!(out, ",{v:?}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}
