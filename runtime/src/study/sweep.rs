//! `bentaxis sweep`: the same study at every combination of shaft speed and yoke
//! angle, run in parallel, reduced to one table per channel of its mean and shaft
//! orders at each operating point (the data behind the seed's figures against
//! yoke angle and speed, 4-42, 4-44, 4-77, …).

use crate::analysis::summary::Analysis;
use crate::analysis::sweep::{Point, PointResult, reduce};
use crate::error::Error;
use crate::model::drive::Drives;
use crate::physics::hydraulics::Externs;
use crate::run::simulate::{Options, Run, simulate};
use generated::Params;
use rayon::prelude::*;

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
                .ok_or_else(|| Error::Setting {
                    message: format!(
                        "{flag} takes a comma-separated list of numbers, such as `5,10,20`; `{}` is not one",
                        s.trim()
                    ),
                })
        })
        .collect();
    let values = values?;
    if values.is_empty() {
        return Err(Error::Setting {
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
