//! `summary.json` as one type: the writer builds it and the report reads it back, so
//! that a key the one writes is a key the other reads, and a file that does not hold
//! what `simulate` writes is refused with the key that is wrong.
//!
//! A number that is not finite (a ripple over a zero mean flow) is written as `null`
//! and read back as NaN.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `f64` fields that may be `null` on disk, for NaN.
mod real {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// The summary of one `simulate` run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Mean flow delivered into the HPA over the last revolution, L/min.
    #[serde(with = "real")]
    pub mean_flow_lpm: f64,
    /// Peak-to-peak of the delivered flow over the last revolution, % of its mean.
    #[serde(with = "real")]
    pub flow_ripple_pct: f64,
    /// The window of the flow's figures, s.
    pub ripple_window_s: [f64; 2],
    /// Whether that window is a whole revolution.
    pub full_revolution: bool,
    #[serde(with = "real")]
    pub min_cylinder_pressure_pa: f64,
    #[serde(with = "real")]
    pub max_cylinder_pressure_pa: f64,
    /// Whether a cylinder went below the vapour pressure.
    pub cavitation: bool,
    pub vapour_pressure_pa: f64,
    /// The residual of the oil's conservation, m³, and the oil moved, m³.
    #[serde(with = "real")]
    pub oil_volume_balance_m3: f64,
    #[serde(with = "real")]
    pub oil_volume_moved_m3: f64,
    #[serde(with = "real")]
    pub oil_volume_balance_relative: f64,
    pub steps: usize,
    pub rhs_evals: usize,
    pub jacobian_evals: usize,
    pub error_test_failures: usize,
    pub nonlinear_iterations: usize,
    pub wall_time_s: f64,
    /// The integrator, its relative tolerance and its start.
    pub method: String,
    pub rtol: f64,
    pub start: String,
    pub start_revolutions: usize,
    pub duration_s: f64,
    pub rate_hz: f64,
    pub samples: usize,
    /// Each case channel's mean and rms over whole revolutions, by column name.
    pub reactions: BTreeMap<String, Stat>,
    /// The window of the reactions' figures, s.
    pub reactions_window_s: [Option<f64>; 2],
    /// The largest residual of the moving assembly's balance against the case.
    #[serde(with = "real")]
    pub global_balance_residual: f64,
    /// Whether the joints' friction acts.
    pub friction: bool,
    pub friction_iterations: FrictionIterations,
    pub power_balance: PowerBalance,
    /// The scenario's description, when the study has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// For a run with free coordinates: where the kinetic energy went.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<Energy>,
    pub harmonics: Harmonics,
    /// Each case channel's strongest orders split into the model's sources.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contributions: Option<Contributions>,
}

/// A channel's mean and root mean square.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    #[serde(with = "real")]
    pub mean: f64,
    #[serde(with = "real")]
    pub rms: f64,
}

/// How many solves the friction's fixed point took per sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionIterations {
    pub max: Option<usize>,
    #[serde(with = "real")]
    pub mean: f64,
}

/// Where the drive's power goes, as means over whole revolutions, W.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PowerBalance {
    #[serde(with = "real")]
    pub shaft_w: f64,
    #[serde(with = "real")]
    pub pistons_w: f64,
    #[serde(with = "real")]
    pub delivered_w: f64,
    #[serde(with = "real")]
    pub throttling_w: f64,
    #[serde(with = "real")]
    pub compression_w: f64,
    #[serde(with = "real")]
    pub leakage_w: f64,
    #[serde(with = "real")]
    pub film_w: f64,
    #[serde(with = "real")]
    pub friction_w: f64,
    #[serde(with = "real")]
    pub constraint_w: f64,
    #[serde(with = "real")]
    pub residual_pct: f64,
    pub revolutions: usize,
    pub note: String,
}

/// Where a transient's kinetic energy went, J.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    #[serde(with = "real")]
    pub kinetic_start_j: f64,
    #[serde(with = "real")]
    pub kinetic_end_j: f64,
    #[serde(with = "real")]
    pub kinetic_lost_j: f64,
    #[serde(with = "real")]
    pub hpa_stored_j: f64,
    #[serde(with = "real")]
    pub lpa_stored_j: f64,
    #[serde(with = "real")]
    pub stored_j: f64,
    #[serde(with = "real")]
    pub stored_fraction_of_kinetic_lost: f64,
    #[serde(with = "real")]
    pub losses_j: f64,
    pub note: String,
}

/// The case channels' harmonics: the window, and each channel's mean and strongest
/// orders; only a note for a run shorter than a revolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Harmonics {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub revolutions: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resampled_in_angle: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<BTreeMap<String, ChannelHarmonics>>,
}

/// One channel's mean and its five strongest orders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelHarmonics {
    pub mean: Option<f64>,
    pub strongest: Vec<Line>,
}

/// One spectral line: its shaft order, frequency and amplitude.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Line {
    pub order: usize,
    #[serde(with = "real")]
    pub hz: f64,
    #[serde(with = "real")]
    pub amplitude: f64,
}

/// The case channels' strongest orders split into the model's sources.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contributions {
    /// How the split is made.
    pub method: String,
    pub sources: Vec<SourceDoc>,
    /// For each channel, its mean and strongest orders, each with every source's
    /// share.
    pub channels: BTreeMap<String, Vec<SplitLine>>,
}

/// A source of the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceDoc {
    pub name: String,
    pub doc: String,
}

/// One order of a channel, with each source's amplitude and fraction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitLine {
    pub order: usize,
    #[serde(with = "real")]
    pub hz: f64,
    #[serde(with = "real")]
    pub amplitude: f64,
    pub sources: BTreeMap<String, Share>,
}

/// A source's part of one line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Share {
    #[serde(with = "real")]
    pub amplitude: f64,
    #[serde(with = "real")]
    pub fraction: f64,
}

impl Summary {
    /// The summary as JSON, with its keys in order, as `summary.json` holds it.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a summary serialises")
    }
}
