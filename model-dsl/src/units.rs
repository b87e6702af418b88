//! Physical dimensions and units. Every value in the language is carried in SI; a unit
//! is a scale to SI plus a dimension.

use std::fmt;
use std::ops::{Div, Mul};

/// Exponents of length, mass, time and temperature, stored doubled so that a square
/// root of any dimension is still a dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Dim([i8; 4]);

const BASE_NAMES: [&str; 4] = ["m", "kg", "s", "K"];

impl Dim {
    /// Dimensionless, written `1`: ratios, counts and angles.
    pub const NONE: Dim = Dim([0; 4]);
    /// Length, in m.
    pub const LENGTH: Dim = Dim([2, 0, 0, 0]);
    /// Mass, in kg.
    pub const MASS: Dim = Dim([0, 2, 0, 0]);
    /// Time, in s.
    pub const TIME: Dim = Dim([0, 0, 2, 0]);
    /// Temperature, in K.
    pub const TEMPERATURE: Dim = Dim([0, 0, 0, 2]);

    /// The largest exponent of a base unit a dimension may carry: past it the
    /// arithmetic saturates, and the checker refuses what is out of range.
    pub const MAX_EXPONENT: i8 = 32;

    /// Whether the dimension is [`Dim::NONE`].
    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }

    /// Whether every exponent is within ±[`Dim::MAX_EXPONENT`].
    pub fn in_range(self) -> bool {
        self.0
            .iter()
            .all(|e| e.unsigned_abs() <= 2 * Self::MAX_EXPONENT as u8)
    }

    /// The dimension raised to a whole power; an exponent past the range saturates
    /// (see [`Dim::in_range`]).
    pub fn powi(self, n: i32) -> Dim {
        let mut r = [0i8; 4];
        for (k, slot) in r.iter_mut().enumerate() {
            *slot = saturate(i64::from(self.0[k]) * i64::from(n));
        }
        Dim(r)
    }

    /// The dimension raised to a real power, if the result is still representable
    /// (all exponents whole or half).
    pub fn powf(self, p: f64) -> Option<Dim> {
        let mut r = [0i8; 4];
        for (k, slot) in r.iter_mut().enumerate() {
            let e = self.0[k] as f64 * p;
            if (e - e.round()).abs() > 1e-12 || e.abs() > f64::from(2 * Self::MAX_EXPONENT) {
                return None;
            }
            *slot = e.round() as i8;
        }
        Some(Dim(r))
    }
}

impl Mul for Dim {
    type Output = Dim;

    // Multiplying quantities adds the exponents of their dimensions.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Dim) -> Dim {
        let mut r = [0i8; 4];
        for (k, slot) in r.iter_mut().enumerate() {
            *slot = saturate(i64::from(self.0[k]) + i64::from(o.0[k]));
        }
        Dim(r)
    }
}

/// A doubled exponent held in range of its storage: anything past ±127 is past
/// [`Dim::MAX_EXPONENT`] anyway, and stays so.
fn saturate(e: i64) -> i8 {
    e.clamp(i64::from(i8::MIN + 1), i64::from(i8::MAX)) as i8
}

impl Div for Dim {
    type Output = Dim;

    fn div(self, o: Dim) -> Dim {
        self * o.powi(-1)
    }
}

impl Mul for Unit {
    type Output = Unit;

    fn mul(self, o: Unit) -> Unit {
        Unit {
            scale: self.scale * o.scale,
            dim: self.dim * o.dim,
        }
    }
}

impl Div for Unit {
    type Output = Unit;

    fn div(self, o: Unit) -> Unit {
        Unit {
            scale: self.scale / o.scale,
            dim: self.dim / o.dim,
        }
    }
}

impl fmt::Display for Dim {
    /// `1` for dimensionless, else a product such as `kg·m^2/s^2`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_none() {
            return write!(f, "1");
        }
        // The derived units an engineer reads more easily than their base form.
        const NAMED: [(&str, [i8; 4]); 5] = [
            ("N", [2, 2, -4, 0]),
            ("Pa", [-2, 2, -4, 0]),
            ("N·m", [4, 2, -4, 0]),
            ("W", [4, 2, -6, 0]),
            ("kg·m^2", [4, 2, 0, 0]),
        ];
        if let Some((name, _)) = NAMED.iter().find(|(_, raw)| *raw == self.0) {
            return write!(f, "{name}");
        }
        let term = |k: usize, e: i8| -> String {
            let name = BASE_NAMES[k];
            match e {
                2 => name.to_string(),
                _ if e % 2 == 0 => format!("{name}^{}", e / 2),
                _ => format!("{name}^({}/2)", e),
            }
        };
        let num: Vec<String> = (0..4)
            .filter(|&k| self.0[k] > 0)
            .map(|k| term(k, self.0[k]))
            .collect();
        let den: Vec<String> = (0..4)
            .filter(|&k| self.0[k] < 0)
            .map(|k| term(k, -self.0[k]))
            .collect();
        let num = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("·")
        };
        match den.len() {
            0 => write!(f, "{num}"),
            1 => write!(f, "{num}/{}", den[0]),
            _ => write!(f, "{num}/({})", den.join("·")),
        }
    }
}

/// A named unit: its SI scale and dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// The value of one of this unit in SI: 1e-3 for `mm`.
    pub scale: f64,
    /// The unit's dimension.
    pub dim: Dim,
}

impl Unit {
    /// The unit `1`: dimensionless, with scale 1.
    pub const ONE: Unit = Unit {
        scale: 1.0,
        dim: Dim::NONE,
    };

    /// `value` in this unit, in SI. Sub-units divide (9 mm is 9/1000 m, exactly
    /// 0.009) rather than multiply by an inexact 0.001.
    pub fn to_si(self, value: f64) -> f64 {
        let inverse = 1.0 / self.scale;
        if self.scale < 1.0 && inverse.fract() == 0.0 {
            value / inverse
        } else {
            value * self.scale
        }
    }

    /// The unit raised to a whole power: `mm^2` from `mm`.
    pub fn powi(self, n: i32) -> Unit {
        Unit {
            scale: self.scale.powi(n),
            dim: self.dim.powi(n),
        }
    }
}

/// Looks up a unit symbol. Angles are dimensionless (radians are 1).
pub fn lookup(name: &str) -> Option<Unit> {
    use std::f64::consts::PI;
    let l = Dim::LENGTH;
    let m = Dim::MASS;
    let t = Dim::TIME;
    let force = m.mul(l).div(t.powi(2));
    let pressure = force.div(l.powi(2));
    let energy = force.mul(l);
    let u = |scale: f64, dim: Dim| Some(Unit { scale, dim });
    match name {
        "1" => u(1.0, Dim::NONE),
        "m" => u(1.0, l),
        "mm" => u(1e-3, l),
        "cm" => u(1e-2, l),
        "um" => u(1e-6, l),
        "km" => u(1e3, l),
        "kg" => u(1.0, m),
        "g" => u(1e-3, m),
        "s" => u(1.0, t),
        "ms" => u(1e-3, t),
        "us" => u(1e-6, t),
        "min" => u(60.0, t),
        "h" => u(3600.0, t),
        "Hz" => u(1.0, t.powi(-1)),
        "kHz" => u(1e3, t.powi(-1)),
        "N" => u(1.0, force),
        "kN" => u(1e3, force),
        "Pa" => u(1.0, pressure),
        "kPa" => u(1e3, pressure),
        "MPa" => u(1e6, pressure),
        "GPa" => u(1e9, pressure),
        "bar" => u(1e5, pressure),
        "J" => u(1.0, energy),
        "W" => u(1.0, energy.div(t)),
        "kW" => u(1e3, energy.div(t)),
        "K" => u(1.0, Dim::TEMPERATURE),
        "rad" => u(1.0, Dim::NONE),
        "deg" => u(PI / 180.0, Dim::NONE),
        "rev" => u(2.0 * PI, Dim::NONE),
        "rpm" => u(2.0 * PI / 60.0, t.powi(-1)),
        "L" => u(1e-3, l.powi(3)),
        "mL" => u(1e-6, l.powi(3)),
        "cc" => u(1e-6, l.powi(3)),
        "percent" => u(1e-2, Dim::NONE),
        _ => None,
    }
}

/// Every unit symbol, for "did you mean" hints.
pub const UNIT_NAMES: &[&str] = &[
    "m", "mm", "cm", "um", "km", "kg", "g", "s", "ms", "us", "min", "h", "Hz", "kHz", "N", "kN",
    "Pa", "kPa", "MPa", "GPa", "bar", "J", "W", "kW", "K", "rad", "deg", "rev", "rpm", "L", "mL",
    "cc", "percent",
];

/// Errors from [`parse_unit`] and [`parse_quantity`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// A unit symbol that [`lookup`] does not know.
    #[error("unknown unit `{name}`{}", hint.as_ref().map(|h| format!("; did you mean `{h}`?")).unwrap_or_default())]
    Unknown {
        /// The symbol as written.
        name: String,
        /// The closest known symbol, if one is close enough.
        hint: Option<String>,
    },
    /// A unit expression that does not parse.
    #[error("malformed unit `{text}`: {reason}")]
    Malformed {
        /// The unit expression as written.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A quantity that is not a number followed by a unit.
    #[error("malformed quantity `{text}`: expected a number followed by a unit, as in `38 mm`")]
    Quantity {
        /// The quantity as written.
        text: String,
    },
}

/// Parses a unit expression written as text, such as `kg*m^2`, `m/s^2` or `N.m`.
pub fn parse_unit(text: &str) -> Result<Unit, UnitError> {
    let text = text.trim();
    if text.is_empty() || text == "1" {
        return Ok(Unit::ONE);
    }
    let malformed = |reason: &str| UnitError::Malformed {
        text: text.to_string(),
        reason: reason.to_string(),
    };
    let mut result = Unit::ONE;
    let mut divide = false;
    let mut rest = text;
    loop {
        let end = rest.find(['*', '/', '.', '·']).unwrap_or(rest.len());
        let (atom, tail) = rest.split_at(end);
        let (name, exp) = match atom.split_once('^') {
            Some((n, e)) => (
                n.trim(),
                e.trim()
                    .trim_matches(|c| c == '(' || c == ')')
                    .parse::<i32>()
                    .map_err(|_| malformed("exponents are whole numbers"))?,
            ),
            None => (atom.trim(), 1),
        };
        if name.is_empty() {
            return Err(malformed("missing unit name"));
        }
        let unit = lookup(name).ok_or_else(|| UnitError::Unknown {
            name: name.to_string(),
            hint: crate::diag::closest(name, UNIT_NAMES.iter().copied()).map(str::to_string),
        })?;
        let unit = unit.powi(exp);
        result = if divide {
            result.div(unit)
        } else {
            result.mul(unit)
        };
        let mut chars = tail.chars();
        match chars.next() {
            None => return Ok(result),
            Some('/') => divide = true,
            Some(_) => divide = false,
        }
        rest = chars.as_str();
    }
}

/// Parses a quantity written as text, such as `38 mm` or `1.6 GPa`, into an SI value
/// and its dimension. A bare number is already SI.
pub fn parse_quantity(text: &str) -> Result<(f64, Dim), UnitError> {
    let t = text.trim();
    let split = t
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '+'
                || c == '-'
                || ((c == 'e' || c == 'E')
                    && t[i + 1..]
                        .starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+')))
        })
        .map_or(t.len(), |(i, _)| i);
    let (num, unit) = t.split_at(split);
    let value: f64 = num.trim().parse().map_err(|_| UnitError::Quantity {
        text: text.to_string(),
    })?;
    let unit = parse_unit(unit)?;
    Ok((unit.to_si(value), unit.dim))
}

impl Dim {
    /// The doubled exponents, as stored in generated code.
    pub fn raw(self) -> [i8; 4] {
        self.0
    }

    /// The dimension of doubled exponents, as [`Dim::raw`] gives them.
    pub fn from_raw(raw: [i8; 4]) -> Dim {
        Dim(raw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compound_units() {
        let u = parse_unit("kg*m^2").unwrap();
        assert_eq!(u.dim, Dim::MASS.mul(Dim::LENGTH.powi(2)));
        let p = parse_unit("N/mm^2").unwrap();
        assert_eq!(p.dim, lookup("Pa").unwrap().dim);
        assert!((p.scale - 1e6).abs() < 1e-6);
        assert_eq!(
            parse_unit("m/s^2").unwrap().dim,
            Dim::LENGTH.div(Dim::TIME.powi(2))
        );
    }

    #[test]
    fn quantities() {
        let (v, d) = parse_quantity("38 mm").unwrap();
        assert_eq!(v, 0.038);
        assert_eq!(parse_quantity("9 mm").unwrap().0, 0.009);
        assert_eq!(d, Dim::LENGTH);
        let (v, _) = parse_quantity("1.5e-3").unwrap();
        assert_eq!(v, 1.5e-3);
        assert!(matches!(
            parse_quantity("3 mmm"),
            Err(UnitError::Unknown { .. })
        ));
    }

    #[test]
    fn dimension_display() {
        assert_eq!(Dim::MASS.mul(Dim::LENGTH.powi(2)).to_string(), "kg·m^2");
        assert_eq!(
            (Dim::MASS * Dim::LENGTH / Dim::TIME.powi(2)).to_string(),
            "N"
        );
        assert_eq!(Dim::LENGTH.div(Dim::TIME.powi(2)).to_string(), "m/s^2");
        assert_eq!(Dim::LENGTH.powf(0.5).unwrap().to_string(), "m^(1/2)");
    }
}
