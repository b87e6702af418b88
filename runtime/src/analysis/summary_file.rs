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
    /// The lowest pressure in any cylinder over every sample of the run, Pa.
    #[serde(with = "real")]
    pub min_cylinder_pressure_pa: f64,
    /// The highest pressure in any cylinder over every sample of the run, Pa.
    #[serde(with = "real")]
    pub max_cylinder_pressure_pa: f64,
    /// The cylinders' free air and vapour, per cylinder and revolution.
    pub cavitation: crate::analysis::cavitation::Cavitation,
    /// The parameter `p_vap`, the oil's vapour pressure, below which no cylinder goes, Pa.
    pub vapour_pressure_pa: f64,
    /// The residual of the oil's mass at the end of the run: the sum over the
    /// cylinders of the oil each holds (its mass state, which only the flows change)
    /// less the oil its pressure stands for (`m_drift_cyl`), kg.
    #[serde(with = "real")]
    pub oil_mass_balance_kg: f64,
    /// The largest of that sum over the samples, kg. A sample between two steps of the
    /// integrator is interpolated, each state on its own, and where free air is
    /// released or taken back the mass moves 1300 times more per pascal than the
    /// liquid's, so there the interpolants can stand for different oil by far more than
    /// the integrator's steps do.
    #[serde(with = "real")]
    pub oil_mass_drift_max_kg: f64,
    /// The oil moved over the run: the mass that passed each cylinder's port, in or
    /// out (the total variation of its mass, at the output rate), summed over the
    /// cylinders, kg.
    #[serde(with = "real")]
    pub oil_mass_moved_kg: f64,
    /// `oil_mass_balance_kg` over `oil_mass_moved_kg` (0 when no oil moved).
    #[serde(with = "real")]
    pub oil_mass_balance_relative: f64,
    /// Steps the integrator took over the recorded run, a periodic start's not counted.
    pub steps: usize,
    /// Evaluations of the rates, with a periodic start's and those of the free
    /// coordinates' finite differences.
    pub rhs_evals: usize,
    /// Jacobians assembled, with a periodic start's.
    pub jacobian_evals: usize,
    /// The reaction solves of the free coordinates' accelerations over those
    /// evaluations of the rates, one per iterate but the last: 0 for a prescribed run.
    pub acceleration_iterates: usize,
    /// Steps the integrator's error test rejected over the recorded run.
    pub error_test_failures: usize,
    /// Iterations of the integrator's nonlinear solver over the recorded run.
    pub nonlinear_iterations: usize,
    /// Wall-clock time of the simulation, from building the system through a periodic
    /// start to the last sample, s.
    pub wall_time_s: f64,
    /// The integrator, by its `--method` name.
    pub method: String,
    /// The integrator's relative tolerance.
    pub rtol: f64,
    /// How the cylinders started: `seed` or `periodic`.
    pub start: String,
    /// Revolutions a periodic start ran before recording; 0 for a `seed` start.
    pub start_revolutions: usize,
    /// The simulated time asked for, s.
    pub duration_s: f64,
    /// Output samples per second, Hz.
    pub rate_hz: f64,
    /// The samples recorded, the one at t = 0 included.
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
    /// How many solves the friction's fixed point took per sample.
    pub friction_iterations: FrictionIterations,
    /// Where the drive's power goes, over whole revolutions.
    pub power_balance: PowerBalance,
    /// The scenario's description, when the study has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// For a run with free coordinates: where the kinetic energy went.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<Energy>,
    /// The case channels' harmonics over the analysis window.
    pub harmonics: Harmonics,
    /// Each case channel's strongest orders split into the model's sources.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contributions: Option<Contributions>,
}

/// A channel's mean and root mean square.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Time average over the whole revolutions from the first sample, by the
    /// trapezoidal rule, in the channel's unit.
    #[serde(with = "real")]
    pub mean: f64,
    /// Root mean square of the samples over those revolutions, in the channel's unit.
    #[serde(with = "real")]
    pub rms: f64,
}

/// How many solves the friction's fixed point took per sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionIterations {
    /// The most solves at one sample; `None` for a run without samples.
    pub max: Option<usize>,
    /// The mean number of solves per sample.
    #[serde(with = "real")]
    pub mean: f64,
}

/// Where the drive's power goes, as means over whole revolutions, W.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PowerBalance {
    /// Power the drive supplies to the shaft, and the ram to the yoke.
    #[serde(with = "real")]
    pub shaft_w: f64,
    /// Power the pistons do on the oil.
    #[serde(with = "real")]
    pub pistons_w: f64,
    /// Hydraulic power delivered: into the discharge kidney, less what the suction
    /// kidney gives.
    #[serde(with = "real")]
    pub delivered_w: f64,
    /// Power lost across the ports and notches.
    #[serde(with = "real")]
    pub throttling_w: f64,
    /// Power that compresses the oil in the cylinders.
    #[serde(with = "real")]
    pub compression_w: f64,
    /// Power lost by leakage, from cylinder pressure to the suction kidney.
    #[serde(with = "real")]
    pub leakage_w: f64,
    /// Power the valve plate's film takes from the barrel by its drag.
    #[serde(with = "real")]
    pub film_w: f64,
    /// Power the joints' friction takes (positive: a loss).
    #[serde(with = "real")]
    pub friction_w: f64,
    /// Power taken by the joints whose constrained direction moves (the rods'
    /// prescribed spin).
    #[serde(with = "real")]
    pub constraint_w: f64,
    /// What `shaft_w` leaves after `delivered_w` and the losses, % of `|shaft_w|`: the
    /// bodies' energy rate, zero over whole revolutions. `pistons_w` is not subtracted:
    /// the hydraulic terms split it.
    #[serde(with = "real")]
    pub residual_pct: f64,
    /// The whole revolutions the means are taken over.
    pub revolutions: usize,
    /// How to read it: the losses' sign, what `constraint_w` and the residual are.
    pub note: String,
}

/// Where a transient's kinetic energy went, J.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    /// The moving parts' kinetic energy at the first sample, with the free coordinates'
    /// drive lines, J.
    #[serde(with = "real")]
    pub kinetic_start_j: f64,
    /// The same at the last sample, J.
    #[serde(with = "real")]
    pub kinetic_end_j: f64,
    /// `kinetic_start_j − kinetic_end_j`, J.
    #[serde(with = "real")]
    pub kinetic_lost_j: f64,
    /// The polytropic work stored in the HPA's gas from the first sample to the last,
    /// (pV − p₀V₀)/(n − 1), J.
    #[serde(with = "real")]
    pub hpa_stored_j: f64,
    /// The same for the LPA (negative as it gives oil), J.
    #[serde(with = "real")]
    pub lpa_stored_j: f64,
    /// `hpa_stored_j + lpa_stored_j`, J.
    #[serde(with = "real")]
    pub stored_j: f64,
    /// `stored_j` over `kinetic_lost_j`; `null` when no kinetic energy was lost.
    #[serde(with = "real")]
    pub stored_fraction_of_kinetic_lost: f64,
    /// The time integrals over the run of the throttling, leakage, film and friction
    /// losses, of the work that compresses the cylinders' oil (which the flows carry
    /// into the kidneys) and of the moving constraints' work, J.
    #[serde(with = "real")]
    pub losses_j: f64,
    /// The work the drive line's torque law takes from the shaft, −∫τω dt: positive
    /// when it takes (a road load), negative when it drives, J.
    #[serde(with = "real")]
    pub drive_j: f64,
    /// The same for the position controllers' drives (the ram on the yoke), J.
    #[serde(with = "real")]
    pub control_j: f64,
    /// `kinetic_lost_j − (stored_j + losses_j + drive_j + control_j)`: what the
    /// figures leave unaccounted, J.
    #[serde(with = "real")]
    pub residual_j: f64,
    /// `residual_j` over `|kinetic_lost_j|`; `null` when no kinetic energy was lost.
    #[serde(with = "real")]
    pub residual_relative: f64,
    /// What each figure counts.
    pub note: String,
}

/// The case channels' harmonics: the window, and each channel's mean and strongest
/// orders; only a note for a run shorter than a revolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Harmonics {
    /// Why there are no harmonics: set, alone, only for a run shorter than a revolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// The spectral window (`rectangular`, `hann`, `flattop`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<String>,
    /// The whole revolutions the harmonics are taken over.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub revolutions: Option<usize>,
    /// The time of the window's first sample, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    /// The time of the window's end: the sample that closes its last revolution, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_s: Option<f64>,
    /// Whether the samples were resampled at uniform shaft angle (order tracking), as
    /// they are unless they are uniform in angle already.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resampled_in_angle: Option<bool>,
    /// Each case channel's mean and strongest orders, by column name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<BTreeMap<String, ChannelHarmonics>>,
}

/// One channel's mean and its five strongest orders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelHarmonics {
    /// The channel's mean over the window (order 0), in its unit; `None` if not finite.
    pub mean: Option<f64>,
    /// The five strongest orders above 0, strongest first.
    pub strongest: Vec<Line>,
}

/// One spectral line: its shaft order, frequency and amplitude.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Line {
    /// The shaft order: cycles per revolution.
    pub order: usize,
    /// Its frequency at the window's mean shaft speed, Hz.
    #[serde(with = "real")]
    pub hz: f64,
    /// Calibrated amplitude, in the channel's unit.
    #[serde(with = "real")]
    pub amplitude: f64,
}

/// The case channels' strongest orders split into the model's sources.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contributions {
    /// How the split is made.
    pub method: String,
    /// The model's sources, in the order of [`generated::SOURCES`].
    pub sources: Vec<SourceDoc>,
    /// For each channel, its mean and strongest orders, each with every source's
    /// share.
    pub channels: BTreeMap<String, Vec<SplitLine>>,
}

/// A source of the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceDoc {
    /// Its name in the model, the key of its [`Share`] in every [`SplitLine`].
    pub name: String,
    /// The model's doc comment on it.
    pub doc: String,
}

/// One order of a channel, with each source's amplitude and fraction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitLine {
    /// The shaft order; 0 is the mean, listed first.
    pub order: usize,
    /// Its frequency at the window's mean shaft speed, Hz.
    #[serde(with = "real")]
    pub hz: f64,
    /// The channel's calibrated amplitude at this order, all sources together.
    #[serde(with = "real")]
    pub amplitude: f64,
    /// Each source's part of it, by source name.
    pub sources: BTreeMap<String, Share>,
}

/// A source's part of one line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Share {
    /// The source's own calibrated amplitude at this order, in the channel's unit.
    #[serde(with = "real")]
    pub amplitude: f64,
    /// The part of the line along its phase that the source makes up; all sources'
    /// fractions add up to 1 ([`crate::analysis::contributions::fraction`]).
    #[serde(with = "real")]
    pub fraction: f64,
}

impl Summary {
    /// The summary as JSON, with its keys in order, as `summary.json` holds it.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a summary serialises")
    }
}
