//! `bentaxis montecarlo`: the pump at one operating point, drawn again and again
//! within its tolerances ([`crate::study::tolerances`]); each sample's lines on the
//! case, and per channel and order their percentiles beside the nominal pump's.

use super::{Study, finish_listing, prepare};
use crate::Error;
use crate::analysis::montecarlo::{percentiles_table, samples_table, spreads};
use crate::analysis::sweep::{PointResult, reduce};
use crate::io::table::{Table, Values};
use crate::render::figures;
use crate::run::simulate;
use crate::study::sweep::run_point;
use crate::study::tolerances::Drawn;
use rayon::prelude::*;
use std::path::Path;

/// The samples a study draws when it says nothing.
pub const DEFAULT_SAMPLES: usize = 100;

/// The seed a study draws from when it says nothing.
pub const DEFAULT_SEED: u64 = 1;

/// One sample's pump and what its run gave.
struct Sample {
    /// 0 for the nominal pump, then 1 to N.
    index: u64,
    /// The values it drew (the nominal pump's own, for sample 0).
    drawn: Vec<Drawn>,
    /// Its reduced run, or why it has none.
    result: Result<PointResult, Error>,
}

/// Runs a Monte Carlo study into `out`: `parameters.csv` (each sample's draws), a
/// table per channel of every sample's orders, `percentiles.csv`, `montecarlo.json`
/// (the seed, the tolerances, every line's percentiles, each sample's draws and
/// summary or error), the plots and the page the study asks for. `done` is called as each sample ends. The
/// samples run in parallel; the nominal pump is sample 0.
///
/// # Errors
/// A study without tolerances, with a drive that is not one operating point, with
/// tolerances that reach non-physical values, or whose nominal pump fails; samples
/// that fail are written and then reported as [`Error::Samples`].
pub fn montecarlo(study: &Study, out: &Path, done: &(dyn Fn() + Sync)) -> Result<(), Error> {
    study.format.available()?;
    let tolerances = study.tolerances.as_ref().ok_or_else(|| Error::Setting {
        message: "a Monte Carlo study needs its tolerances: --tolerances FILE, or a [tolerances] table in the scenario".into(),
    })?;
    let point = match study.points()?.as_slice() {
        [point] => *point,
        points => {
            return Err(Error::Setting {
                message: format!(
                    "a Monte Carlo study runs one operating point, not {} (one speed and one yoke angle)",
                    points.len()
                ),
            });
        }
    };
    let samples = study.samples.unwrap_or(DEFAULT_SAMPLES);
    if samples == 0 {
        return Err(Error::Setting {
            message: "--samples (montecarlo.samples) must be at least 1".into(),
        });
    }
    let seed = study.seed.unwrap_or(DEFAULT_SEED);
    let p = study.pump()?;
    tolerances.check(&p)?;
    simulate::check_sampling(study.duration, study.rate, &study.options)?;
    super::check_resolution(
        point.speed_rpm.abs() * std::f64::consts::TAU / 60.0,
        study.rate,
        &study.analysis,
    )?;
    let nominal_values = tolerances.values(&p)?;
    let dir = prepare(out, study, "montecarlo")?;
    let staging = dir.staging();
    let out = staging.as_path();
    // As a sweep's points: each sample reduced to its summary and harmonics, on
    // every core, one sampler beside each integrator.
    let options = simulate::Options {
        contributions: false,
        samplers: Some(1),
        ..study.options
    };
    let run = |index: u64| -> Sample {
        let (drawn, pump) = match index {
            0 => (nominal_values.clone(), Ok(p.clone())),
            k => tolerances.draw(&p, seed, k),
        };
        let result = pump.and_then(|pump| {
            let run = run_point(&pump, point, study.duration, study.rate, &options)?;
            reduce(
                &pump,
                point,
                &run,
                study.duration,
                study.rate,
                &options,
                &study.analysis,
            )
        });
        done();
        Sample {
            index,
            drawn,
            result,
        }
    };
    let all: Vec<Sample> = (0..=samples as u64).into_par_iter().map(run).collect();
    let nominal = match &all[0].result {
        Ok(r) => r,
        Err(e) => {
            return Err(Error::Setting {
                message: format!(
                    "the nominal pump's run failed, so no sample can be set beside it: {e}"
                ),
            });
        }
    };
    let ok: Vec<(u64, &PointResult)> = all
        .iter()
        .filter_map(|s| s.result.as_ref().ok().map(|r| (s.index, r)))
        .collect();
    let drawn: Vec<&PointResult> = ok.iter().filter(|(k, _)| *k > 0).map(|(_, r)| *r).collect();
    for (c, column) in nominal.columns.iter().enumerate() {
        samples_table(&ok, c).write(out, column, study.format)?;
    }
    let spread = spreads(nominal, &drawn);
    percentiles_table(nominal, &spread).write(out, "percentiles", study.format)?;
    parameters_table(&all).write(out, "parameters", study.format)?;
    if study.plots && !drawn.is_empty() {
        figures::write_montecarlo(nominal, &drawn, &out.join("plots"))?;
    }
    let listing: Vec<serde_json::Value> = all
        .iter()
        .map(|s| {
            let mut entry = serde_json::json!({"sample": s.index});
            let values: serde_json::Map<String, serde_json::Value> = s
                .drawn
                .iter()
                .map(|d| (d.name.clone(), serde_json::json!(d.value)))
                .collect();
            entry["drawn"] = serde_json::Value::Object(values);
            match &s.result {
                Ok(r) => entry["summary"] = r.summary.to_json(),
                Err(e) => entry["error"] = serde_json::json!(e.to_string()),
            }
            entry
        })
        .collect();
    let failed: Vec<String> = all
        .iter()
        .filter_map(|s| {
            s.result
                .as_ref()
                .err()
                .map(|e| format!("sample {}: {e}", s.index))
        })
        .collect();
    let lines: Vec<serde_json::Value> = spread
        .iter()
        .map(|(c, k, s)| {
            serde_json::json!({
                "channel": nominal.columns[*c], "order": k, "nominal": s.nominal,
                "p5": s.at[0], "p50": s.at[1], "p95": s.at[2], "p99": s.at[3],
            })
        })
        .collect();
    let document = serde_json::json!({
        "speed_rpm": point.speed_rpm,
        "yoke_deg": point.yoke_deg,
        "seed": seed,
        "samples": samples,
        "failed": failed.len(),
        "tolerances": serde_json::to_value(tolerances.to_toml()).unwrap_or_default(),
        "lines": lines,
        "results": listing,
    });
    finish_listing(
        dir,
        "montecarlo.json",
        &document,
        study.report,
        failed,
        |failed| Error::Samples {
            failed,
            total: samples,
        },
    )
}

/// `DIR/parameters.csv`: a row per sample with whether it ran and every value it
/// drew (sample 0, the nominal pump, with its own values).
fn parameters_table(all: &[Sample]) -> Table {
    let names: Vec<String> = all
        .iter()
        .find(|s| !s.drawn.is_empty())
        .map(|s| s.drawn.iter().map(|d| d.name.clone()).collect())
        .unwrap_or_default();
    let mut table = Table::default()
        .with(
            "sample",
            Values::Int(all.iter().map(|s| s.index as i64).collect()),
        )
        .with(
            "ran",
            Values::Int(all.iter().map(|s| i64::from(s.result.is_ok())).collect()),
        );
    for (k, name) in names.iter().enumerate() {
        let values = all
            .iter()
            .map(|s| s.drawn.get(k).map_or(f64::NAN, |d| d.value))
            .collect();
        table = table.with(name.clone(), Values::Float(values));
    }
    table
}
