//! The sides of the pump a study holds at fixed pressures: the steady operating
//! point's boundary, read from `--discharge-pa`, `--suction-pa` and a scenario's
//! `[boundary]`, set on the model's `p_discharge` and `p_suction`.

use crate::error::Error;

/// Either side of the pump held at a fixed absolute pressure, Pa, in place of its
/// accumulator's gas (the model's `p_discharge` and `p_suction`); `None` keeps the
/// accumulator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Boundary {
    /// The discharge side's pressure (`--discharge-pa`, `boundary.discharge_pa`).
    pub discharge_pa: Option<f64>,
    /// The suction side's pressure (`--suction-pa`, `boundary.suction_pa`).
    pub suction_pa: Option<f64>,
}

impl Boundary {
    /// These sides where they are given, `under`'s elsewhere.
    #[must_use]
    pub fn or(self, under: Boundary) -> Boundary {
        Boundary {
            discharge_pa: self.discharge_pa.or(under.discharge_pa),
            suction_pa: self.suction_pa.or(under.suction_pa),
        }
    }

    /// Sets the pump's parameters of the sides given.
    pub fn set(&self, p: &mut generated::Params) {
        if let Some(v) = self.discharge_pa {
            p.p_discharge = v;
        }
        if let Some(v) = self.suction_pa {
            p.p_suction = v;
        }
    }

    /// The sides given, checked: a finite, positive absolute pressure each.
    pub(crate) fn checked(self) -> Result<Boundary, Error> {
        for (value, flag, key) in [
            (self.discharge_pa, "--discharge-pa", "boundary.discharge_pa"),
            (self.suction_pa, "--suction-pa", "boundary.suction_pa"),
        ] {
            if let Some(v) = value
                && !(v.is_finite() && v > 0.0)
            {
                return Err(Error::Setting {
                    message: format!(
                        "a held side's pressure ({flag}, `{key}`) is absolute: a finite number of Pa above 0, not {v}"
                    ),
                });
            }
        }
        Ok(self)
    }
}
