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

/// One of the disjoint parts a sweep's grid is cut into, for running them apart
/// (a cluster's array job): part `k` of `n` (from 1) holds every point whose index
/// in the grid, from 0, leaves `k - 1` when divided by `n`, so that the parts take
/// fast and slow speeds alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which part, from 1.
    pub k: usize,
    /// Of how many.
    pub n: usize,
}

impl Shard {
    /// `K/N`, with 1 <= K <= N.
    ///
    /// # Errors
    /// Text that is not two whole numbers so, naming `what` (the flag or key).
    pub fn parse(what: &str, text: &str) -> Result<Shard, String> {
        let bad = || {
            format!(
                "{what} takes K/N, the K-th of N parts of the grid with 1 <= K <= N (`2/8`); `{text}` is not one"
            )
        };
        let (k, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// The points of `grid` this part holds, with their indices in it.
    pub fn select(self, grid: &[Point]) -> Vec<(usize, Point)> {
        grid.iter()
            .copied()
            .enumerate()
            .filter(|(i, _)| i % self.n == self.k - 1)
            .collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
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
