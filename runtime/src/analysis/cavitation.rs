//! Free air and vapour in the cylinders, per cylinder and revolution: how long each
//! cylinder held more than a threshold share of its volume of either, and how much at
//! most. The shares are the model's outputs `gas_cyl` and `vapour_cyl`.

use serde::{Deserialize, Serialize};

/// The share of a cylinder's volume above which free air or vapour counts as
/// present: a ten-thousandth, well above the rounding of their onsets in the model
/// (`dX_air`, `dp_vap`) and well below anything that softens the oil.
pub const THRESHOLD: f64 = 1e-4;

/// Free air and vapour over a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cavitation {
    /// The share of a cylinder's volume above which free air or vapour counts.
    pub threshold: f64,
    /// Whether any cylinder held more free air than `threshold`.
    pub free_air: bool,
    /// Whether any cylinder held more vapour than `threshold`: the oil boiled.
    pub vapour: bool,
    /// The largest share of free air in any cylinder at any sample.
    pub gas_max: f64,
    /// The largest share of vapour in any cylinder at any sample.
    pub vapour_max: f64,
    /// When each revolution of the shaft began, from the first sample, s; the last
    /// one may be partial.
    pub revolutions_from_s: Vec<f64>,
    /// Each cylinder's figures, revolution by revolution.
    pub cylinders: Vec<Cylinder>,
}

/// One cylinder's free air and vapour, one entry per revolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// The cylinder's number, from 1.
    pub cylinder: usize,
    /// How long it held more free air than the threshold, s.
    pub gas_s: Vec<f64>,
    /// The largest share of free air.
    pub gas_max: Vec<f64>,
    /// How long it held more vapour than the threshold, s.
    pub vapour_s: Vec<f64>,
    /// The largest share of vapour.
    pub vapour_max: Vec<f64>,
}

/// The figures of the series `gas[i]` and `vapour[i]` of each cylinder `i`, sampled at
/// `time` with the shaft at `phi`.
pub fn of(time: &[f64], phi: &[f64], gas: &[Vec<f64>], vapour: &[Vec<f64>]) -> Cavitation {
    // Each sample's revolution, counted once for every cylinder's two series.
    let turn: Vec<usize> = phi
        .iter()
        .map(|a| ((a - phi[0]).abs() / std::f64::consts::TAU).floor() as usize)
        .collect();
    let revolutions = turn.last().map_or(0, |last| last + 1);
    let mut from = vec![f64::NAN; revolutions];
    for (k, &r) in turn.iter().enumerate() {
        if from[r].is_nan() {
            from[r] = time[k] - time[0];
        }
    }
    let per_revolution = |x: &[f64]| {
        let mut longest = vec![0.0; revolutions];
        let mut most = vec![0.0_f64; revolutions];
        for (&v, &r) in x.iter().zip(&turn) {
            most[r] = most[r].max(v);
        }
        for k in 1..x.len() {
            longest[turn[k]] += above(x[k - 1], x[k]) * (time[k] - time[k - 1]);
        }
        (longest, most)
    };
    let cylinders: Vec<Cylinder> = gas
        .iter()
        .zip(vapour)
        .enumerate()
        .map(|(i, (g, v))| {
            let (gas_s, gas_max) = per_revolution(g);
            let (vapour_s, vapour_max) = per_revolution(v);
            Cylinder {
                cylinder: i + 1,
                gas_s,
                gas_max,
                vapour_s,
                vapour_max,
            }
        })
        .collect();
    let peak = |f: fn(&Cylinder) -> &Vec<f64>| {
        cylinders
            .iter()
            .flat_map(|c| f(c).iter().copied())
            .fold(0.0, f64::max)
    };
    let (gas_max, vapour_max) = (peak(|c| &c.gas_max), peak(|c| &c.vapour_max));
    Cavitation {
        threshold: THRESHOLD,
        free_air: gas_max > THRESHOLD,
        vapour: vapour_max > THRESHOLD,
        gas_max,
        vapour_max,
        revolutions_from_s: from,
        cylinders,
    }
}

/// The part of a sample interval in which a share that goes linearly from `a` to `b`
/// is above the threshold.
fn above(a: f64, b: f64) -> f64 {
    match (a > THRESHOLD, b > THRESHOLD) {
        (true, true) => 1.0,
        (false, false) => 0.0,
        (true, false) => (a - THRESHOLD) / (a - b),
        (false, true) => (b - THRESHOLD) / (b - a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_share_over_the_threshold_counts_its_time_and_peak_per_revolution() {
        // Two revolutions of 1 s, 11 samples each, a triangle of free air in the
        // second that is above the threshold from 1.4 s to 1.6 s.
        let time: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
        let phi: Vec<f64> = time.iter().map(|t| t * std::f64::consts::TAU).collect();
        let gas: Vec<f64> = time
            .iter()
            .map(|&t| (THRESHOLD * (1.0 - 5.0 * (t - 1.5).abs()) * 2.0).max(0.0))
            .collect();
        let c = of(
            &time,
            &phi,
            &[gas, vec![0.0; 21]],
            &[vec![0.0; 21], vec![0.0; 21]],
        );
        assert_eq!(
            c.revolutions_from_s.len(),
            3,
            "the last sample starts a third"
        );
        assert!((c.revolutions_from_s[1] - 1.0).abs() < 1e-12);
        let first = &c.cylinders[0];
        assert_eq!(first.gas_s[0], 0.0);
        assert!((first.gas_s[1] - 0.2).abs() < 1e-12, "{:?}", first.gas_s);
        assert!((first.gas_max[1] - 2.0 * THRESHOLD).abs() < 1e-15);
        assert!(c.free_air && !c.vapour);
        assert_eq!(c.cylinders[1].gas_max, vec![0.0; 3]);
    }
}
