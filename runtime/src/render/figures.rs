//! The figures `simulate` and `sweep` draw beside their data ([`crate::render::plot`]): a
//! case channel's time history, its harmonics, its sources' shares, and across a
//! sweep its strongest orders against yoke angle and its Campbell diagram.

use crate::analysis::contributions::Contributions;
use crate::analysis::spectrum::{Harmonic, Revolutions};
use crate::analysis::sweep::PointResult;
use crate::error::Error;
use crate::render::plot::{Figure, Mark, Series};
use crate::run::simulate::Run;
use generated::{OUTPUTS, SOURCES};
use rayon::prelude::*;
use std::path::Path;

/// Writes `DIR/NAME.svg` and `DIR/NAME.png`, each atomically.
fn write(figure: &Figure, dir: &Path, name: &str) -> Result<(), Error> {
    figure.with_svg(|svg| {
        crate::io::output::write_to(Some(&dir.join(format!("{name}.svg"))), |w| {
            w.write_all(svg.as_bytes())
        })
    })??;
    let png = figure.png()?;
    crate::io::output::write_to(Some(&dir.join(format!("{name}.png"))), |w| {
        w.write_all(&png)
    })
}

/// Draws every one of `items` with `draw`, on any core: every file is its own, so
/// the order they are written in changes nothing, and the error told, if some fail,
/// is the first in the items' order, as when they were drawn one after another.
fn each<T: Send>(
    items: impl ParallelIterator<Item = T>,
    draw: impl Fn(T) -> Result<(), Error> + Sync + Send,
) -> Result<(), Error> {
    match items.map(draw).find_map_first(Result::err) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// `f_thrust_a3_n` → `f_thrust_a3 [N]`.
fn label(run: &Run, column: usize) -> String {
    let info = &OUTPUTS[run.columns[column].output];
    format!("{} [{}]", info.name, info.unit)
}

/// A channel over the analysis window's revolutions.
pub fn time_history(run: &Run, column: usize, rev: &Revolutions) -> Figure {
    let points = (rev.start..=rev.start + rev.len)
        .map(|k| (run.time[k], run.values[k][column]))
        .collect();
    Figure {
        title: format!(
            "{} over {} revolutions",
            run.columns[column].name, rev.turns
        ),
        x_label: "time [s]".into(),
        y_label: label(run, column),
        series: vec![Series::new(label(run, column), Mark::Line, points)],
        log_y: None,
        integer_x: false,
        colour_scale: None,
        panels: Vec::new(),
    }
}

/// A channel's shaft orders as lines at their frequencies; the mean in the title.
pub fn spectrum(run: &Run, column: usize, lines: &[Harmonic]) -> Figure {
    let mean = lines.first().map_or(0.0, |h| h.amplitude);
    let points = lines.iter().skip(1).map(|h| (h.hz, h.amplitude)).collect();
    Figure {
        title: format!(
            "{}: shaft orders (mean {mean:.4e})",
            run.columns[column].name
        ),
        x_label: "frequency [Hz]".into(),
        y_label: format!("amplitude, {}", label(run, column)),
        series: vec![Series::new("amplitude", Mark::Stem, points)],
        log_y: None,
        integer_x: false,
        colour_scale: None,
        panels: Vec::new(),
    }
}

/// Each source's amplitude at a channel's orders, the sources side by side.
pub fn contributions(run: &Run, split: &Contributions, k: usize) -> Figure {
    let column = split.columns[k];
    let n = SOURCES.len() as f64;
    let series = SOURCES
        .iter()
        .enumerate()
        .map(|(s, info)| {
            let offset = (s as f64 - (n - 1.0) / 2.0) * 0.8 / n;
            let points = split.shares[k][s]
                .iter()
                .skip(1)
                .map(|h| (h.order as f64 + offset, h.amplitude))
                .collect();
            Series::new(info.name, Mark::Stem, points)
        })
        .collect();
    Figure {
        title: format!(
            "{}: each source's share of every order (four decades)",
            run.columns[column].name
        ),
        x_label: "shaft order".into(),
        y_label: format!("amplitude, {}", label(run, column)),
        series,
        log_y: Some(4),
        integer_x: true,
        colour_scale: None,
        panels: Vec::new(),
    }
}

/// `f_thrust_a3_n [N]`: a sweep's channel `channel` of [`crate::analysis::sweep::channels`].
fn sweep_label(results: &[PointResult], channel: usize) -> String {
    let unit = crate::analysis::sweep::channels()[channel].info().unit;
    format!("{} [{unit}]", results[0].columns[channel])
}

/// The orders with the largest amplitude anywhere in the sweep.
fn strongest_orders(results: &[PointResult], channel: usize, n: usize) -> Vec<usize> {
    let orders = results[0].harmonics[channel].len();
    let mut best: Vec<(usize, f64)> = (1..orders)
        .map(|o| {
            let a = results
                .iter()
                .map(|r| r.harmonics[channel][o].amplitude)
                .fold(0.0, f64::max);
            (o, a)
        })
        .collect();
    best.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut out: Vec<usize> = best.into_iter().take(n).map(|b| b.0).collect();
    out.sort_unstable();
    out
}

/// The strongest orders' amplitudes against yoke angle (the seed's figures 4-42,
/// 4-44): small multiples, a panel per order with a line per speed, so that no panel
/// holds more lines than there are speeds.
pub fn against_yoke(results: &[PointResult], channel: usize) -> Figure {
    let mut speeds: Vec<f64> = results.iter().map(|r| r.point.speed_rpm).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let name = &results[0].columns[channel];
    let panels = strongest_orders(results, channel, 3)
        .into_iter()
        .map(|order| {
            let series = speeds
                .iter()
                .map(|&s| {
                    let mut points: Vec<(f64, f64)> = results
                        .iter()
                        .filter(|r| r.point.speed_rpm == s)
                        .map(|r| (r.point.yoke_deg, r.harmonics[channel][order].amplitude))
                        .collect();
                    points.sort_by(|a, b| a.0.total_cmp(&b.0));
                    Series::new(format!("{s} rpm"), Mark::Line, points)
                })
                .collect();
            Figure::new(
                format!("order {order}"),
                "yoke angle [deg]".into(),
                format!("amplitude, {}", sweep_label(results, channel)),
                series,
            )
        })
        .collect();
    Figure {
        panels,
        ..Figure::new(
            format!("{name}: strongest orders against yoke angle"),
            String::new(),
            String::new(),
            Vec::new(),
        )
    }
}

/// Frequency against speed at one yoke angle, each order's amplitude as a circle's
/// area, with the lines of the strongest orders.
pub fn campbell(results: &[PointResult], channel: usize, yoke_deg: f64) -> Figure {
    let at: Vec<&PointResult> = results
        .iter()
        .filter(|r| r.point.yoke_deg == yoke_deg)
        .collect();
    let largest = at
        .iter()
        .flat_map(|r| r.harmonics[channel].iter().skip(1).map(|h| h.amplitude))
        .fold(f64::MIN_POSITIVE, f64::max);
    let bubbles = Series {
        name: "amplitude (area)".into(),
        points: at
            .iter()
            .flat_map(|r| {
                // At a sweep's constant speed, each order's frequency is the order
                // times the speed: what a sweep's tables hold is enough to draw it.
                r.harmonics[channel].iter().skip(1).map(|h| {
                    (
                        r.point.speed_rpm,
                        h.order as f64 * r.point.speed_rpm / 60.0,
                        18.0 * (h.amplitude / largest).sqrt(),
                    )
                })
            })
            .collect(),
        mark: Mark::Bubble,
    };
    let (lo, hi) = at.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), r| {
        (a.min(r.point.speed_rpm), b.max(r.point.speed_rpm))
    });
    let mut series = vec![bubbles];
    for order in strongest_orders(results, channel, 3) {
        let f = |rpm: f64| order as f64 * rpm / 60.0;
        series.push(Series::new(
            format!("order {order}"),
            Mark::Line,
            vec![(lo, f(lo)), (hi, f(hi))],
        ));
    }
    Figure {
        title: format!(
            "{}: Campbell diagram at {yoke_deg}°",
            results[0].columns[channel]
        ),
        x_label: "shaft speed [rpm]".into(),
        y_label: "frequency [Hz]".into(),
        series,
        log_y: None,
        integer_x: false,
        colour_scale: None,
        panels: Vec::new(),
    }
}

/// The figures of one run, under `dir`: each case channel's time history, orders
/// and (if split) sources.
///
/// # Errors
/// A figure that cannot be drawn or written.
pub fn write_run(
    run: &Run,
    rev: &Revolutions,
    table: &[Vec<Harmonic>],
    split: Option<&Contributions>,
    dir: &Path,
) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    // Each channel's figures are drawn and encoded on their own core.
    each(generated::CASE_CHANNELS.par_iter(), |id| {
        let Some(c) = run.columns.iter().position(|col| col.output == id.0) else {
            return Ok(());
        };
        let base = &run.columns[c].name;
        write(&time_history(run, c, rev), dir, &format!("time_{base}"))?;
        write(&spectrum(run, c, &table[c]), dir, &format!("orders_{base}"))?;
        if let Some(split) = split
            && let Some(k) = split.columns.iter().position(|&x| x == c)
        {
            write(
                &contributions(run, split, k),
                dir,
                &format!("sources_{base}"),
            )?;
        }
        Ok(())
    })
}

/// A channel's short-time spectrum: time against frequency, each cell's colour its
/// amplitude on a 60 dB scale below the largest line (the mean left out).
pub fn spectrogram(
    run: &Run,
    column: usize,
    sg: &crate::analysis::spectrum::Spectrogram,
) -> Figure {
    let largest = sg
        .amplitude
        .iter()
        .flat_map(|a| a.iter().skip(1))
        .fold(0.0_f64, |m, &x| m.max(x.abs()));
    let (dt, df) = (
        sg.time
            .get(1)
            .zip(sg.time.first())
            .map_or(1.0, |(b, a)| b - a),
        sg.frequency.get(1).map_or(1.0, |f| *f),
    );
    let points = sg
        .time
        .iter()
        .enumerate()
        .flat_map(|(k, t)| {
            sg.frequency.iter().enumerate().skip(1).map(move |(b, f)| {
                let db = 20.0 * (sg.amplitude[k][b].abs() / largest).log10();
                (*t, *f, ((db + 60.0) / 60.0).clamp(0.0, 1.0))
            })
        })
        .collect();
    Figure {
        title: format!(
            "{}: short-time spectrum, colour 0 to -60 dB of {largest:.3e} {}",
            run.columns[column].name, OUTPUTS[run.columns[column].output].unit
        ),
        x_label: "time [s]".into(),
        y_label: "frequency [Hz]".into(),
        series: vec![Series {
            name: "amplitude".into(),
            points,
            mark: Mark::Cell {
                width: dt,
                height: df,
            },
        }],
        log_y: None,
        integer_x: false,
        colour_scale: Some((-60.0, 0.0, "dB".into())),
        panels: Vec::new(),
    }
}

/// A transient's motion and charge over the whole run: the shaft's speed, the yoke
/// angle and the HPA's pressure.
pub fn transient(run: &Run) -> Vec<(String, Figure)> {
    let mut out = Vec::new();
    let series = |f: &dyn Fn(usize) -> f64| {
        run.time
            .iter()
            .enumerate()
            .map(|(k, t)| (*t, f(k)))
            .collect::<Vec<_>>()
    };
    let line = |name: &str, y: &str, points| Figure {
        title: format!("{name} through the run"),
        x_label: "time [s]".into(),
        y_label: y.into(),
        series: vec![Series::new(name, Mark::Line, points)],
        log_y: None,
        integer_x: false,
        colour_scale: None,
        panels: Vec::new(),
    };
    let rpm = 60.0 / std::f64::consts::TAU;
    out.push((
        "time_shaft_speed".to_string(),
        line(
            "shaft speed",
            "speed [rpm]",
            series(&|k| run.coords[k].phi[1] * rpm),
        ),
    ));
    out.push((
        "time_yoke_angle".to_string(),
        line(
            "yoke angle",
            "angle [deg]",
            series(&|k| run.coords[k].theta[0].to_degrees()),
        ),
    ));
    if let Some(c) = run
        .columns
        .iter()
        .position(|c| c.output == generated::output::P_HPA.0)
    {
        out.push((
            "time_p_hpa".to_string(),
            line(
                "HPA pressure",
                "pressure [MPa]",
                series(&|k| run.values[k][c] * 1e-6),
            ),
        ));
    }
    out
}

/// The figures of a transient run under `dir`: its motion and each case
/// channel's short-time spectrum.
///
/// # Errors
/// A figure that cannot be drawn or written.
pub fn write_transient(
    run: &Run,
    sgs: &[(usize, crate::analysis::spectrum::Spectrogram)],
    dir: &Path,
) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    // Each figure on its own core, as a run's are ([`write_run`]): a whole braking
    // event's fourteen spectrograms took 0.4 s one after another. One iterator of
    // both kinds, so that the spectrograms need not wait for the last of the others.
    enum Drawing<'a> {
        Drawn(&'a (String, Figure)),
        Spectrogram(&'a (usize, crate::analysis::spectrum::Spectrogram)),
    }
    let drawn = transient(run);
    let spectrograms = sgs.par_iter().filter(|(_, sg)| !sg.time.is_empty());
    each(
        drawn
            .par_iter()
            .map(Drawing::Drawn)
            .chain(spectrograms.map(Drawing::Spectrogram)),
        |drawing| match drawing {
            Drawing::Drawn((name, figure)) => write(figure, dir, name),
            Drawing::Spectrogram((c, sg)) => {
                let name = format!("spectrogram_{}", run.columns[*c].name);
                write(&spectrogram(run, *c, sg), dir, &name)
            }
        },
    )
}

/// The figures of a sweep, under `dir`: each channel against yoke angle, and its
/// Campbell diagram at the largest yoke angle swept at more than one speed.
///
/// # Errors
/// A figure that cannot be drawn or written.
pub fn write_sweep(results: &[PointResult], dir: &Path) -> Result<(), Error> {
    let Some(first) = results.first() else {
        return Ok(());
    };
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let yoke = results
        .iter()
        .map(|r| r.point.yoke_deg)
        .filter(|&y| results.iter().filter(|r| r.point.yoke_deg == y).count() > 1)
        .fold(None, |m: Option<f64>, y| Some(m.map_or(y, |m| m.max(y))));
    each(first.columns.par_iter().enumerate(), |(c, name)| {
        write(&against_yoke(results, c), dir, &format!("yoke_{name}"))?;
        if let Some(y) = yoke {
            write(&campbell(results, c, y), dir, &format!("campbell_{name}"))?;
        }
        Ok(())
    })
}

/// The highest order a Monte Carlo figure shows: past two piston orders of the
/// reference pump the lines are too weak to read.
const MONTECARLO_ORDERS: usize = 20;

/// Each shaft order's spread over a Monte Carlo study's samples, the bar from P5 to
/// P95 with P50 and P99 on it, beside the nominal pump's line.
pub fn montecarlo(nominal: &PointResult, samples: &[&PointResult], channel: usize) -> Figure {
    use crate::analysis::montecarlo::spread;
    let top = nominal.harmonics[channel]
        .len()
        .saturating_sub(1)
        .min(MONTECARLO_ORDERS);
    let spreads: Vec<(f64, crate::analysis::montecarlo::Spread)> = (1..=top)
        .map(|k| (k as f64, spread(nominal, samples, channel, k)))
        .collect();
    let points = |f: &dyn Fn(&crate::analysis::montecarlo::Spread) -> (f64, f64)| {
        spreads
            .iter()
            .map(|(k, s)| {
                let (y, z) = f(s);
                (*k, y, z)
            })
            .collect::<Vec<_>>()
    };
    let series = vec![
        Series {
            name: format!("P5 to P95 of {} samples", samples.len()),
            mark: Mark::Band { width: 0.5 },
            points: points(&|s| (s.at[2], s.at[0])),
        },
        Series {
            name: "P50".into(),
            mark: Mark::Bubble,
            points: points(&|s| (s.at[1], 4.0)),
        },
        Series {
            name: "P99".into(),
            mark: Mark::Bubble,
            points: points(&|s| (s.at[3], 3.0)),
        },
        Series {
            name: "nominal pump".into(),
            mark: Mark::Bubble,
            points: spreads
                .iter()
                .map(|(k, s)| (k + 0.35, s.nominal, 4.0))
                .collect(),
        },
    ];
    Figure {
        title: format!(
            "{}: shaft orders over the samples",
            nominal.columns[channel]
        ),
        x_label: "shaft order".into(),
        y_label: format!(
            "amplitude, {}",
            sweep_label(std::slice::from_ref(nominal), channel)
        ),
        series,
        log_y: Some(6),
        integer_x: true,
        colour_scale: None,
        panels: Vec::new(),
    }
}

/// Writes a Monte Carlo study's figure of every channel under `dir`, as SVG and
/// PNG: `orders_<column>`.
///
/// # Errors
/// A figure that cannot be drawn or written.
pub fn write_montecarlo(
    nominal: &PointResult,
    samples: &[&PointResult],
    dir: &Path,
) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    each(nominal.columns.par_iter().enumerate(), |(c, name)| {
        write(
            &montecarlo(nominal, samples, c),
            dir,
            &format!("orders_{name}"),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Of several figures that fail, the first in order is told, however the cores
    /// took them: here the later failure comes first in time, while the core with
    /// the earlier one is still drawing a figure before it (on a pool of its own, of
    /// four threads, so that the test does not depend on the machine's cores).
    #[test]
    fn the_first_failure_in_order_is_told() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .expect("a pool");
        pool.install(|| {
            for _ in 0..20 {
                let told = each((0..64).into_par_iter(), |k| match k {
                    1 => {
                        std::thread::sleep(std::time::Duration::from_millis(5));
                        Ok(())
                    }
                    5 => Err(Error::Setting {
                        message: "figure 5".into(),
                    }),
                    40 => Err(Error::Setting {
                        message: "figure 40".into(),
                    }),
                    _ => Ok(()),
                });
                assert!(
                    matches!(&told, Err(Error::Setting { message }) if message == "figure 5"),
                    "{told:?}"
                );
            }
            assert!(each((0..64).into_par_iter(), |_| Ok(())).is_ok());
        });
    }
}
