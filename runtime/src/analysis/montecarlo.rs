//! A Monte Carlo study's samples reduced for tables and plots: each channel's
//! shaft-order amplitudes per sample, and per channel and order their percentiles
//! beside the nominal pump's line.

use crate::analysis::sweep::PointResult;
use crate::io::table::{Table, Values};

/// The percentiles a study reports of every line, in per cent.
pub const PERCENTILES: [f64; 4] = [5.0, 50.0, 95.0, 99.0];

/// The `q`-th percentile (0 to 100) of values sorted ascending, interpolated
/// linearly between the order statistics (Hyndman and Fan's definition 7, numpy's
/// default): the smallest value at 0, the largest at 100. NaN if there are none.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 100.0) / 100.0;
            let (k, f) = (h.floor() as usize, h.fract());
            if k + 1 >= n {
                sorted[n - 1]
            } else {
                sorted[k] + f * (sorted[k + 1] - sorted[k])
            }
        }
    }
}

/// One line's distribution over the samples.
#[derive(Clone, Debug, PartialEq)]
pub struct Spread {
    /// The nominal pump's amplitude.
    pub nominal: f64,
    /// The amplitude at each of [`PERCENTILES`].
    pub at: [f64; 4],
}

/// The spread of channel `channel`'s order `order` (0 the mean) over `samples`.
pub fn spread(
    nominal: &PointResult,
    samples: &[&PointResult],
    channel: usize,
    order: usize,
) -> Spread {
    let mut values: Vec<f64> = samples
        .iter()
        .map(|r| r.harmonics[channel][order].amplitude)
        .collect();
    values.sort_by(f64::total_cmp);
    Spread {
        nominal: nominal.harmonics[channel][order].amplitude,
        at: PERCENTILES.map(|q| percentile(&values, q)),
    }
}

/// `DIR/<column>.csv` for one channel: a row per sample (0 the nominal pump) with
/// its mean and the amplitude of every shaft order.
pub fn samples_table(results: &[(u64, &PointResult)], channel: usize) -> Table {
    let orders = results.first().map_or(0, |r| r.1.harmonics[channel].len());
    let mut table = Table::default().with(
        "sample",
        Values::Int(results.iter().map(|r| r.0 as i64).collect()),
    );
    for k in 0..orders {
        let name = if k == 0 {
            "mean".to_string()
        } else {
            format!("order_{k}")
        };
        let amplitude = results
            .iter()
            .map(|r| r.1.harmonics[channel][k].amplitude)
            .collect();
        table = table.with(name, Values::Float(amplitude));
    }
    table
}

/// Every channel's spread at every shaft order from 1: `(channel index, order,
/// spread)`, by channel and then order. The table and `montecarlo.json` both read it.
pub fn spreads(nominal: &PointResult, samples: &[&PointResult]) -> Vec<(usize, usize, Spread)> {
    (0..nominal.columns.len())
        .flat_map(|c| {
            (1..nominal.harmonics[c].len()).map(move |k| (c, k, spread(nominal, samples, c, k)))
        })
        .collect()
}

/// `DIR/percentiles.csv`: a row per channel and shaft order (from 1) with the
/// nominal pump's amplitude and the samples' percentiles, from [`spreads`].
pub fn percentiles_table(nominal: &PointResult, lines: &[(usize, usize, Spread)]) -> Table {
    let (mut channel, mut order, mut at) = (Vec::new(), Vec::new(), vec![Vec::new(); 5]);
    for (c, k, s) in lines {
        channel.push(nominal.columns[*c].clone());
        order.push(*k as i64);
        at[0].push(s.nominal);
        for (column, v) in at[1..].iter_mut().zip(s.at) {
            column.push(v);
        }
    }
    let mut table = Table::default()
        .with("channel", Values::Text(channel))
        .with("order", Values::Int(order));
    let names = ["nominal", "p5", "p50", "p95", "p99"];
    for (name, values) in names.iter().zip(at) {
        table = table.with(*name, Values::Float(values));
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition against values worked by hand, and numpy's
    /// `percentile([1, 2, 4, 8], [5, 50, 95, 99])`: 1.15, 3.0, 7.4, 7.88.
    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let x = [1.0, 2.0, 4.0, 8.0];
        let got = PERCENTILES.map(|q| percentile(&x, q));
        for (g, want) in got.iter().zip([1.15, 3.0, 7.4, 7.88]) {
            assert!((g - want).abs() < 1e-12, "{got:?}");
        }
        assert_eq!(percentile(&x, 0.0), 1.0);
        assert_eq!(percentile(&x, 100.0), 8.0);
        assert_eq!(percentile(&[3.0], 95.0), 3.0);
        assert!(percentile(&[], 50.0).is_nan());
    }
}
