//! `bentaxis sweep`: the same study at every combination of shaft speed and yoke
//! angle, run in parallel, reduced to one table per channel of its mean and shaft
//! orders at each operating point (the data behind the seed's figures against
//! yoke angle and speed, 4-42, 4-44, 4-77, …).

use crate::error::Error;
use crate::hydraulics::Externs;
use crate::kinematics::Drives;
use crate::simulate::{Options, Run, simulate};
use crate::spectrum::Harmonic;
use crate::summary::{Analysis, column_harmonics};
use crate::table::{Table, Values};
use generated::{CASE_CHANNELS, OutputId, Params, output};
use rayon::prelude::*;

/// The channels a sweep tabulates: the forces on the case, then the pump's flows.
pub fn channels() -> Vec<OutputId> {
    let mut c = CASE_CHANNELS.to_vec();
    c.extend([output::Q_DISCHARGE, output::Q_SUCTION]);
    c
}

/// One operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub speed_rpm: f64,
    pub yoke_deg: f64,
}

/// What a sweep keeps of one operating point's run.
#[derive(Clone, Debug)]
pub struct PointResult {
    pub point: Point,
    /// The time-series column name of each channel of [`channels`].
    pub columns: Vec<String>,
    /// `harmonics[channel][order]`, order 0 the mean.
    pub harmonics: Vec<Vec<Harmonic>>,
    /// The run's `summary.json`.
    pub summary: crate::summary_file::Summary,
}

/// A list of numbers such as `5,10,20,30,40`.
///
/// # Errors
/// An entry that is not a finite number, or an empty list.
pub fn parse_list(flag: &str, text: &str) -> Result<Vec<f64>, Error> {
    let values: Result<Vec<f64>, Error> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::Argument {
                    message: format!(
                        "{flag} takes a comma-separated list of numbers, such as `5,10,20`; `{}` is not one",
                        s.trim()
                    ),
                })
        })
        .collect();
    let values = values?;
    if values.is_empty() {
        return Err(Error::Argument {
            message: format!("{flag} lists no values"),
        });
    }
    Ok(values)
}

/// Every combination, speeds outermost.
pub fn grid(speeds_rpm: &[f64], yokes_deg: &[f64]) -> Vec<Point> {
    speeds_rpm
        .iter()
        .flat_map(|&s| {
            yokes_deg.iter().map(move |&y| Point {
                speed_rpm: s,
                yoke_deg: y,
            })
        })
        .collect()
}

/// One operating point's run, as `bentaxis simulate` makes it.
///
/// # Errors
/// As [`simulate`].
pub fn run_point(
    p: &Params,
    point: Point,
    duration: f64,
    rate: f64,
    opts: &Options,
) -> Result<Run, Error> {
    let drives = Drives::constant(point.speed_rpm, point.yoke_deg);
    simulate(
        p,
        &drives,
        duration,
        rate,
        opts,
        Externs::for_model(p),
        &|_| {},
    )
}

/// What [`sweep`] keeps of a run.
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
        return Err(Error::Argument {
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
            .ok_or_else(|| Error::Argument {
                message: format!(
                    "the run has no column of output `{}`, which `sweep` tabulates",
                    id.info().name
                ),
            })?;
        columns.push(run.columns[c].name.clone());
        lines.push(table[c].clone());
    }
    let summary = crate::summary::summarize(run, p, opts, (duration, rate), a, harmonics.as_ref())?;
    Ok(PointResult {
        point,
        columns,
        harmonics: lines,
        summary,
    })
}

/// Every point, in parallel; `done` is called as each one ends. The results are in
/// the order of `points`, each the point's own error if it failed.
pub fn sweep(
    p: &Params,
    points: &[Point],
    duration: f64,
    rate: f64,
    opts: &Options,
    a: &Analysis,
    done: &(dyn Fn() + Sync),
) -> Vec<Result<PointResult, Error>> {
    points
        .par_iter()
        .map(|&point| {
            let r = run_point(p, point, duration, rate, opts)
                .and_then(|run| reduce(p, point, &run, duration, rate, opts, a));
            done();
            r
        })
        .collect()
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
