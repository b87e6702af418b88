//! The sampling a study runs with when it does not give one: enough whole revolutions
//! for the spectra after the skipped start, and a rate that draws the highest shaft
//! order analysed with several samples per period. Only a shaft turned at given,
//! constant speeds has them; a speed in t or a free shaft's run has its length and
//! rate from its user.

use crate::error::Error;
use crate::study::scenario::{Given, Setting};

/// The revolutions analysed after the skipped ones, when the length is chosen.
pub const ANALYSED_REVOLUTIONS: usize = 5;

/// Samples per period of the highest shaft order analysed, when the rate is chosen.
pub const SAMPLES_PER_PERIOD: f64 = 10.0;

/// The run's length and rate: each given, or chosen from the speeds with a note
/// that says so.
///
/// # Errors
/// A length or rate not given for a shaft whose speed is not constant numbers
/// (`required` names the flag and key), or a speed of zero.
pub fn choose(
    speed: Option<&Given>,
    free: bool,
    skip: usize,
    max_order: usize,
    given: (Option<f64>, Option<f64>),
    required: &dyn Fn(&str, &str) -> Error,
) -> Result<(f64, f64, Vec<String>), Error> {
    let speeds: Option<Vec<f64>> = match speed.map(|g| &g.setting) {
        _ if free => None,
        Some(Setting::Number(v)) => Some(vec![v.abs()]),
        Some(Setting::List(v)) => Some(v.iter().map(|x| x.abs()).collect()),
        // An expression that is a number (`--speed-rpm 1500`) is a constant speed.
        Some(Setting::Expr(text)) => text.trim().parse::<f64>().ok().map(|v| vec![v.abs()]),
        None => None,
    };
    let mut notes = Vec::new();
    let slowest = speeds
        .as_ref()
        .map(|s| s.iter().copied().fold(f64::INFINITY, f64::min));
    let fastest = speeds
        .as_ref()
        .map(|s| s.iter().copied().fold(0.0, f64::max));
    let turning = |rpm: Option<f64>, flag: &str, key: &str| match rpm {
        Some(r) if r > 0.0 && r.is_finite() => Ok(r),
        _ => Err(required(flag, key)),
    };
    let duration = match given.0 {
        Some(d) => d,
        None => {
            let rpm = turning(slowest, "--duration", "sampling.duration")?;
            let revolutions = skip + ANALYSED_REVOLUTIONS;
            let d = revolutions as f64 * 60.0 / rpm;
            // A speed so slow that its revolutions take no finite time has none.
            if !d.is_finite() {
                return Err(required("--duration", "sampling.duration"));
            }
            notes.push(format!(
                "--duration {d} s (chosen: {revolutions} revolutions at {rpm} rpm, {skip} left out of the spectra and {ANALYSED_REVOLUTIONS} analysed)"
            ));
            d
        }
    };
    let rate = match given.1 {
        Some(r) => r,
        None => {
            let rpm = turning(fastest, "--rate", "sampling.rate")?;
            let hz = max_order.max(1) as f64 * rpm / 60.0;
            let r = (SAMPLES_PER_PERIOD * hz / 1000.0).ceil() * 1000.0;
            if !r.is_finite() {
                return Err(required("--rate", "sampling.rate"));
            }
            notes.push(format!(
                "--rate {r} samples/s (chosen: at least {SAMPLES_PER_PERIOD} per period of shaft order {max_order}, {hz} Hz at {rpm} rpm)"
            ));
            r
        }
    };
    Ok((duration, rate, notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn number(v: f64) -> Given {
        Given {
            setting: Setting::Number(v),
            at: None,
        }
    }

    fn required(flag: &str, key: &str) -> Error {
        Error::Setting {
            message: format!("{flag} {key}"),
        }
    }

    #[test]
    fn the_design_point_gets_six_revolutions_at_ten_kilohertz() {
        let (d, r, notes) =
            choose(Some(&number(1500.0)), false, 1, 40, (None, None), &required).unwrap();
        assert!((d - 0.24).abs() < 1e-15 && r == 10_000.0, "{d} {r}");
        assert_eq!(notes.len(), 2);
        let list = Given {
            setting: Setting::List(vec![1000.0, 2000.0]),
            at: None,
        };
        let (d, r, _) = choose(Some(&list), false, 2, 40, (None, None), &required).unwrap();
        assert!((d - 7.0 * 0.06).abs() < 1e-15 && r == 14_000.0, "{d} {r}");
        let (d, r, notes) = choose(
            Some(&number(1500.0)),
            false,
            1,
            40,
            (Some(0.5), Some(4e3)),
            &required,
        )
        .unwrap();
        assert!(d == 0.5 && r == 4e3 && notes.is_empty());
    }

    #[test]
    fn a_number_written_as_an_expression_is_a_constant_speed() {
        let text = Given {
            setting: Setting::Expr(" 1500 ".into()),
            at: None,
        };
        let (d, _, _) = choose(Some(&text), false, 1, 40, (None, None), &required).unwrap();
        assert!((d - 0.24).abs() < 1e-15);
    }

    #[test]
    fn a_varying_or_free_speed_needs_its_own() {
        let expr = Given {
            setting: Setting::Expr("1500 + 2000*t".into()),
            at: None,
        };
        for (speed, free) in [
            (Some(&expr), false),
            (Some(&number(1500.0)), true),
            (None, false),
        ] {
            let e = choose(speed, free, 1, 40, (None, Some(1e4)), &required).unwrap_err();
            assert!(e.to_string().contains("--duration"), "{e}");
        }
        let e = choose(Some(&number(0.0)), false, 1, 40, (None, None), &required).unwrap_err();
        assert!(e.to_string().contains("--duration"), "{e}");
        // Speeds whose revolutions or whose orders no finite number measures (the
        // fuzzer's 1e-310 rpm) have no default either.
        let e = choose(Some(&number(1e-310)), false, 1, 40, (None, None), &required).unwrap_err();
        assert!(e.to_string().contains("--duration"), "{e}");
        let e = choose(
            Some(&number(1e307)),
            false,
            1,
            40,
            (Some(1.0), None),
            &required,
        )
        .unwrap_err();
        assert!(e.to_string().contains("--rate"), "{e}");
    }
}
