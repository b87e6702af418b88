//! How the pump's oil leaks, as a study chooses it (`--leakage`, `pump.leakage`): the
//! seed's volumetric-efficiency map or the laminar gaps, the model's `leakage_gaps`.

/// The leakage paths of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Leakage {
    /// The seed's volumetric-efficiency map (3.222) and the ports' turbulent orifice
    /// over the lands.
    Map,
    /// Laminar flow through the pistons' annuli and across the valve plate's lands.
    Gaps,
}

impl Leakage {
    /// Sets the pump's choice.
    pub fn set(self, p: &mut generated::Params) {
        p.leakage_gaps = match self {
            Leakage::Map => 0.0,
            Leakage::Gaps => 1.0,
        };
    }
}
