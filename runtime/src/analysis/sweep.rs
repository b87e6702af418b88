//! A sweep's operating points reduced for tables and plots: each point's case
//! channels and flows, their harmonics and the run's summary, and one table per
//! channel against speed and yoke angle.

use crate::analysis::spectrum::Harmonic;
use crate::analysis::summary::{Analysis, column_harmonics};
use crate::error::Error;
use crate::io::table::{Table, Values};
use crate::run::simulate::{Options, Run};
use generated::{CASE_CHANNELS, OutputId, Params, output};

/// The channels a sweep tabulates: the forces on the case, then the pump's flows.
pub fn channels() -> Vec<OutputId> {
    let mut c = CASE_CHANNELS.to_vec();
    c.extend([output::Q_DISCHARGE, output::Q_SUCTION]);
    c
}

/// One operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Shaft speed, rpm.
    pub speed_rpm: f64,
    /// Yoke angle, degrees.
    pub yoke_deg: f64,
}

/// What a sweep keeps of one operating point's run.
#[derive(Clone, Debug)]
pub struct PointResult {
    /// The operating point.
    pub point: Point,
    /// The time-series column name of each channel of [`channels`].
    pub columns: Vec<String>,
    /// `harmonics[channel][order]`, order 0 the mean.
    pub harmonics: Vec<Vec<Harmonic>>,
    /// The run's `summary.json`.
    pub summary: crate::analysis::summary_file::Summary,
}

/// What a sweep ([`crate::study::sweep()`]) keeps of a run.
///
/// # Errors
/// A channel the model does not have, or a run shorter than a revolution.
pub fn reduce(
    p: &Params,
    point: Point,
    run: &Run,
    duration: f64,
    rate: f64,
    opts: &Options,
    a: &Analysis,
) -> Result<PointResult, Error> {
    let harmonics = column_harmonics(run, a);
    let Some((_, table)) = &harmonics else {
        return Err(Error::Setting {
            message: format!(
                "--duration {duration} s is shorter than one revolution at {} rpm",
                point.speed_rpm
            ),
        });
    };
    let mut columns = Vec::new();
    let mut lines = Vec::new();
    for id in channels() {
        let c = run
            .columns
            .iter()
            .position(|c| c.output == id.0)
            .ok_or_else(|| Error::Model {
                message: format!(
                    "the run has no column of output `{}`, which `sweep` tabulates",
                    id.info().name
                ),
            })?;
        columns.push(run.columns[c].name.clone());
        lines.push(table[c].clone());
    }
    let summary =
        crate::analysis::summary::summarize(run, p, opts, (duration, rate), a, harmonics.as_ref())?;
    Ok(PointResult {
        point,
        columns,
        harmonics: lines,
        summary,
    })
}

/// `DIR/<column>.csv` (or `.parquet`) for one channel: a row per operating point with its speed,
/// yoke angle, mean and the amplitude of every shaft order.
pub fn table(results: &[PointResult], channel: usize) -> Table {
    let orders = results.first().map_or(0, |r| r.harmonics[channel].len());
    let mut table = Table::default()
        .with(
            "speed_rpm",
            Values::Float(results.iter().map(|r| r.point.speed_rpm).collect()),
        )
        .with(
            "yoke_deg",
            Values::Float(results.iter().map(|r| r.point.yoke_deg).collect()),
        );
    for k in 0..orders {
        let name = if k == 0 {
            "mean".to_string()
        } else {
            format!("order_{k}")
        };
        let amplitude = results
            .iter()
            .map(|r| r.harmonics[channel][k].amplitude)
            .collect();
        table = table.with(name, Values::Float(amplitude));
    }
    table
}
