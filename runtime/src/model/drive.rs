//! Drive expressions: the shaft speed and the yoke angle as functions of time, given
//! on the command line (`"1500 + 2000*t"`, `"20 + 10*sin(2*pi*5*t)"`).
//!
//! An expression is evaluated on second-order jets (value, first and second time
//! derivative), so the rates and accelerations it implies are exact, not finite
//! differences. The shaft angle is the integral of the speed, by Gauss–Legendre
//! quadrature over each sample interval (exact for polynomials up to degree 9).

use crate::error::Error;
use generated::Params;
use model_dsl::ast::{BinOp, Expr, ExprKind};
use model_dsl::diag::{Code, Diagnostic, closest};
use model_dsl::{Source, parser::parse_expression};

/// A value with its first and second derivatives in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// The value.
    pub v: f64,
    /// Its first derivative in time.
    pub d1: f64,
    /// Its second derivative in time.
    pub d2: f64,
}

impl Jet {
    /// A value that does not change in time: both derivatives zero.
    pub fn constant(v: f64) -> Jet {
        Jet {
            v,
            d1: 0.0,
            d2: 0.0,
        }
    }

    /// Applies a function given its value and first two derivatives at `self.v`.
    fn chain(self, f: f64, df: f64, ddf: f64) -> Jet {
        Jet {
            v: f,
            d1: df * self.d1,
            d2: ddf * self.d1 * self.d1 + df * self.d2,
        }
    }

    fn add(self, o: Jet) -> Jet {
        Jet {
            v: self.v + o.v,
            d1: self.d1 + o.d1,
            d2: self.d2 + o.d2,
        }
    }

    fn sub(self, o: Jet) -> Jet {
        Jet {
            v: self.v - o.v,
            d1: self.d1 - o.d1,
            d2: self.d2 - o.d2,
        }
    }

    fn mul(self, o: Jet) -> Jet {
        Jet {
            v: self.v * o.v,
            d1: self.d1 * o.v + self.v * o.d1,
            d2: self.d2 * o.v + 2.0 * self.d1 * o.d1 + self.v * o.d2,
        }
    }

    fn div(self, o: Jet) -> Jet {
        let q = self.v / o.v;
        let q1 = (self.d1 - q * o.d1) / o.v;
        let q2 = (self.d2 - 2.0 * q1 * o.d1 - q * o.d2) / o.v;
        Jet {
            v: q,
            d1: q1,
            d2: q2,
        }
    }

    fn pow(self, o: Jet) -> Jet {
        if o.d1 == 0.0 && o.d2 == 0.0 {
            let (x, c) = (self.v, o.v);
            let p = |e: f64| if e == 0.0 { 1.0 } else { x.powf(e) };
            return self.chain(p(c), c * p(c - 1.0), c * (c - 1.0) * p(c - 2.0));
        }
        // x^y = exp(y ln x)
        let ln = self.chain(self.v.ln(), 1.0 / self.v, -1.0 / (self.v * self.v));
        let e = o.mul(ln);
        e.chain(e.v.exp(), e.v.exp(), e.v.exp())
    }

    fn atan2(y: Jet, x: Jet) -> Jet {
        let r2 = x.v * x.v + y.v * y.v;
        let n = x.v * y.d1 - y.v * x.d1;
        let d1 = n / r2;
        let n1 = x.v * y.d2 - y.v * x.d2;
        let r21 = 2.0 * (x.v * x.d1 + y.v * y.d1);
        Jet {
            v: y.v.atan2(x.v),
            d1,
            d2: (n1 * r2 - n * r21) / (r2 * r2),
        }
    }
}

/// A checked drive expression in `t`.
#[derive(Clone, Debug)]
pub struct Drive {
    expr: Expr,
    /// The factor from the expression's unit (rpm, deg) to SI.
    scale: f64,
    /// The value at every time and speed, in SI, of an expression that reads
    /// neither: evaluated once, where the integrator asks at every new time (and a
    /// shaft's angle integrates its speed by five evaluations).
    steady: Option<Jet>,
}

const FUNCTIONS: &[&str] = &[
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "exp", "ln", "abs", "sign",
    "min", "max",
];

impl Drive {
    /// Parses `text`; `what` names it in errors (`--speed-rpm`), `scale` converts its
    /// unit to SI.
    pub fn parse(text: &str, what: &str, scale: f64) -> Result<Drive, Error> {
        Drive::checked(text, scale).map_err(|d| bad_expression(d, text, what))
    }

    /// As [`Drive::parse`], with the error's spans into `text`, for a caller that
    /// reports it where `text` stands (a scenario file).
    pub fn checked(text: &str, scale: f64) -> Result<Drive, Diagnostic> {
        Drive::checked_with(text, scale, DRIVE_NAMES)
    }

    /// As [`Drive::parse`], for a controller's command, which may also read the shaft
    /// speed `w` (rad/s): the controller evaluates it where the speed is known
    /// ([`Drive::at_speed`]).
    ///
    /// # Errors
    /// As [`Drive::parse`].
    pub fn parse_command(text: &str, what: &str, scale: f64) -> Result<Drive, Error> {
        Drive::checked_command(text, scale).map_err(|d| bad_expression(d, text, what))
    }

    /// As [`Drive::parse_command`], with the error's spans into `text`.
    pub fn checked_command(text: &str, scale: f64) -> Result<Drive, Diagnostic> {
        Drive::checked_with(text, scale, LAW_NAMES)
    }

    fn checked_with(text: &str, scale: f64, names: &[(&str, &str)]) -> Result<Drive, Diagnostic> {
        let expr = parse_expression(text)?;
        check(&expr, names)?;
        Ok(Drive::from_expr(expr, scale))
    }

    fn from_expr(expr: Expr, scale: f64) -> Drive {
        let mut d = Drive {
            expr,
            scale,
            steady: None,
        };
        if !reads(&d.expr, "t") && !reads(&d.expr, "w") {
            d.steady = Some(d.evaluated(0.0, f64::NAN));
        }
        d
    }

    /// Whether the expression reads the shaft speed `w` (only a command can).
    pub fn reads_speed(&self) -> bool {
        reads(&self.expr, "w")
    }

    /// A constant, in the unit `scale` converts to SI.
    pub fn constant(value: f64, scale: f64) -> Drive {
        let expr = Expr {
            kind: ExprKind::Num { value, unit: None },
            span: model_dsl::Span::default(),
        };
        Drive::from_expr(expr, scale)
    }

    /// The value and its two derivatives at time `t`, in SI.
    pub fn at(&self, t: f64) -> Jet {
        // A drive expression cannot name the speed (`check` refuses it).
        self.at_speed(t, f64::NAN)
    }

    /// As [`Drive::at`] for a command that reads the shaft speed, at speed `w`
    /// (rad/s). The derivatives are those in `t` at that speed: the speed's own rate
    /// is the acceleration the command's controller is part of solving.
    pub fn at_speed(&self, t: f64, w: f64) -> Jet {
        self.steady.unwrap_or_else(|| self.evaluated(t, w))
    }

    fn evaluated(&self, t: f64, w: f64) -> Jet {
        let j = eval(
            &self.expr,
            Env {
                t: Jet {
                    v: t,
                    d1: 1.0,
                    d2: 0.0,
                },
                w,
            },
        );
        Jet {
            v: j.v * self.scale,
            d1: j.d1 * self.scale,
            d2: j.d2 * self.scale,
        }
    }

    /// The integral of the value from `a` to `b`: five-point Gauss–Legendre.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        const X: [f64; 5] = [
            0.0,
            -0.538_469_310_105_683_1,
            0.538_469_310_105_683_1,
            -0.906_179_845_938_664,
            0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_47,
            0.478_628_670_499_366_47,
            0.236_926_885_056_189_08,
            0.236_926_885_056_189_08,
        ];
        let (m, h) = ((a + b) / 2.0, (b - a) / 2.0);
        h * X
            .iter()
            .zip(W)
            .map(|(x, w)| w * self.at(m + h * x).v)
            .sum::<f64>()
    }
}

/// Whether `e` reads the variable `name`.
fn reads(e: &Expr, name: &str) -> bool {
    match &e.kind {
        ExprKind::Name(id) => id.name == name,
        ExprKind::Num { .. } => false,
        ExprKind::Neg(a) => reads(a, name),
        ExprKind::Bin { lhs, rhs, .. } => reads(lhs, name) || reads(rhs, name),
        ExprKind::If {
            lhs,
            rhs,
            then,
            els,
            ..
        } => [lhs, rhs, then, els].into_iter().any(|x| reads(x, name)),
        ExprKind::Call { args, .. } => args.iter().any(|a| reads(a, name)),
        ExprKind::Vector(_) | ExprKind::Member { .. } | ExprKind::In { .. } => false,
    }
}

/// A drive force as an expression in `t` (seconds) and `w` (the shaft speed, rad/s):
/// a torque in N·m or a force in N, times `scale`.
#[derive(Clone, Debug)]
pub struct Law {
    expr: Expr,
    scale: f64,
}

impl Law {
    /// Parses `text`; `what` names it in errors.
    pub fn parse(text: &str, what: &str, scale: f64) -> Result<Law, Error> {
        Law::checked(text, scale).map_err(|d| bad_expression(d, text, what))
    }

    /// As [`Law::parse`], with the error's spans into `text`.
    pub fn checked(text: &str, scale: f64) -> Result<Law, Diagnostic> {
        let expr = parse_expression(text)?;
        check(&expr, LAW_NAMES)?;
        Ok(Law { expr, scale })
    }

    /// A constant, times `scale`.
    pub fn constant(value: f64, scale: f64) -> Law {
        Law {
            expr: Drive::constant(value, 1.0).expr,
            scale,
        }
    }

    /// The value at time `t` and shaft speed `w`.
    pub fn at(&self, t: f64, w: f64) -> f64 {
        self.scale
            * eval(
                &self.expr,
                Env {
                    t: Jet::constant(t),
                    w,
                },
            )
            .v
    }
}

/// A drive expression's diagnostic as an error naming `what` (`--speed-rpm`), rendered
/// against its `text`.
fn bad_expression(d: Diagnostic, text: &str, what: &str) -> Error {
    Error::Drive {
        what: format!("bad expression for {what}"),
        rendered: format!("\n{}", d.render(&Source::new(what, text))),
        diagnostic: Box::new(d),
    }
}

/// The names a drive expression knows besides `pi`, with what they are.
const DRIVE_NAMES: &[(&str, &str)] = &[("t", "seconds")];

/// The names a drive law knows besides `pi`.
const LAW_NAMES: &[(&str, &str)] = &[("t", "seconds"), ("w", "the shaft speed, rad/s")];

fn check(e: &Expr, names: &[(&str, &str)]) -> Result<(), Diagnostic> {
    let unsupported = |what: &str| {
        Err(Diagnostic::new(
            Code::Syntax,
            format!("{what} are not allowed in a drive expression"),
        )
        .primary(e.span, "here")
        .note("write a number or an expression in t, such as `1500 + 2000*t`"))
    };
    match &e.kind {
        ExprKind::Num { unit: Some(_), .. } => unsupported("units"),
        ExprKind::Num { .. } => Ok(()),
        ExprKind::Name(id) if id.name == "pi" || names.iter().any(|n| n.0 == id.name) => Ok(()),
        ExprKind::Name(id) => {
            let known: Vec<String> = names
                .iter()
                .map(|(n, what)| format!("`{n}` ({what})"))
                .collect();
            let mut d = Diagnostic::new(Code::UnknownName, format!("unknown name `{}`", id.name))
                .primary(
                    id.span,
                    format!("a drive expression knows {} and `pi`", known.join(", ")),
                );
            let candidates = names.iter().map(|n| n.0).chain(["pi"]);
            if let Some(h) = closest(&id.name, candidates) {
                d = d.note(format!("did you mean `{h}`?"));
            }
            Err(d)
        }
        ExprKind::Call { func, args } => {
            let arity = match func.name.as_str() {
                "atan2" | "min" | "max" => 2,
                f if FUNCTIONS.contains(&f) => 1,
                _ => {
                    let mut d = Diagnostic::new(
                        Code::UnknownName,
                        format!("unknown function `{}`", func.name),
                    )
                    .primary(func.span, "not a function of drive expressions");
                    if let Some(h) = closest(&func.name, FUNCTIONS.iter().copied()) {
                        d = d.note(format!("did you mean `{h}`?"));
                    }
                    return Err(d);
                }
            };
            if args.len() != arity {
                return Err(Diagnostic::new(
                    Code::Arity,
                    format!(
                        "`{}` takes {arity} argument(s), not {}",
                        func.name,
                        args.len()
                    ),
                )
                .primary(e.span, "wrong number of arguments"));
            }
            args.iter().try_for_each(|a| check(a, names))
        }
        ExprKind::Neg(a) => check(a, names),
        ExprKind::Bin { lhs, rhs, .. } => check(lhs, names).and_then(|_| check(rhs, names)),
        ExprKind::If {
            lhs,
            rhs,
            then,
            els,
            ..
        } => [lhs, rhs, then, els]
            .into_iter()
            .try_for_each(|x| check(x, names)),
        ExprKind::Vector(_) => unsupported("vectors"),
        ExprKind::Member { .. } | ExprKind::In { .. } => unsupported("frames"),
    }
}

/// The values of a law's names: the time as a jet, the shaft speed as a number.
#[derive(Clone, Copy)]
struct Env {
    t: Jet,
    w: f64,
}

fn eval(e: &Expr, env: Env) -> Jet {
    match &e.kind {
        ExprKind::Num { value, .. } => Jet::constant(*value),
        ExprKind::Name(id) if id.name == "t" => env.t,
        ExprKind::Name(id) if id.name == "w" => Jet::constant(env.w),
        ExprKind::Name(_) => Jet::constant(std::f64::consts::PI),
        ExprKind::Neg(a) => Jet::constant(0.0).sub(eval(a, env)),
        ExprKind::Bin { op, lhs, rhs } => {
            let (a, b) = (eval(lhs, env), eval(rhs, env));
            match op {
                BinOp::Add => a.add(b),
                BinOp::Sub => a.sub(b),
                BinOp::Mul => a.mul(b),
                BinOp::Div => a.div(b),
                BinOp::Pow => a.pow(b),
            }
        }
        ExprKind::If {
            lhs,
            op,
            rhs,
            then,
            els,
        } => {
            if op.holds(eval(lhs, env).v, eval(rhs, env).v) {
                eval(then, env)
            } else {
                eval(els, env)
            }
        }
        ExprKind::Call { func, args } => {
            let a = eval(&args[0], env);
            let x = a.v;
            match func.name.as_str() {
                "sin" => a.chain(x.sin(), x.cos(), -x.sin()),
                "cos" => a.chain(x.cos(), -x.sin(), -x.cos()),
                "tan" => {
                    let s = 1.0 / (x.cos() * x.cos());
                    a.chain(x.tan(), s, 2.0 * s * x.tan())
                }
                "asin" => {
                    let r = 1.0 - x * x;
                    a.chain(x.asin(), 1.0 / r.sqrt(), x / (r * r.sqrt()))
                }
                "acos" => {
                    let r = 1.0 - x * x;
                    a.chain(x.acos(), -1.0 / r.sqrt(), -x / (r * r.sqrt()))
                }
                "atan" => {
                    let r = 1.0 + x * x;
                    a.chain(x.atan(), 1.0 / r, -2.0 * x / (r * r))
                }
                "sqrt" => a.chain(x.sqrt(), 0.5 / x.sqrt(), -0.25 / (x * x.sqrt())),
                "exp" => a.chain(x.exp(), x.exp(), x.exp()),
                "ln" => a.chain(x.ln(), 1.0 / x, -1.0 / (x * x)),
                "abs" => {
                    let s = if x > 0.0 {
                        1.0
                    } else if x < 0.0 {
                        -1.0
                    } else {
                        0.0
                    };
                    a.chain(x.abs(), s, 0.0)
                }
                "sign" => Jet::constant(if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }),
                "atan2" => Jet::atan2(a, eval(&args[1], env)),
                "min" | "max" => {
                    let b = eval(&args[1], env);
                    let take_a = if func.name == "min" {
                        a.v <= b.v
                    } else {
                        a.v >= b.v
                    };
                    if take_a { a } else { b }
                }
                other => unreachable!("checked: `{other}` is a drive function"),
            }
        }
        ExprKind::Vector(_) | ExprKind::Member { .. } | ExprKind::In { .. } => {
            unreachable!("checked: drive expressions are scalar")
        }
    }
}

/// The shaft speed (rpm) and the yoke angle (degrees) as drive expressions.
pub struct Drives {
    /// The shaft speed, written in rpm; [`Drive::at`] gives it in rad/s.
    pub speed: Drive,
    /// The yoke angle, written in degrees; [`Drive::at`] gives it in rad.
    pub yoke: Drive,
}

/// One rpm in rad/s: the shaft speed's unit in drives.
pub const RPM: f64 = std::f64::consts::TAU / 60.0;
/// One degree in rad: the yoke angle's unit in drives.
pub const DEG: f64 = std::f64::consts::PI / 180.0;

impl Drives {
    /// The drives from their expressions: rpm and degrees, in `t`.
    ///
    /// # Errors
    /// An expression that does not parse or does not check, with where.
    pub fn parse(speed_rpm: &str, yoke_deg: &str) -> Result<Drives, Error> {
        Ok(Drives {
            speed: Drive::parse(speed_rpm, "--speed-rpm", RPM)?,
            yoke: Drive::parse(yoke_deg, "--yoke-deg", DEG)?,
        })
    }

    /// A constant speed and yoke angle.
    pub fn constant(speed_rpm: f64, yoke_deg: f64) -> Drives {
        Drives {
            speed: Drive::constant(speed_rpm, RPM),
            yoke: Drive::constant(yoke_deg, DEG),
        }
    }

    /// Checks that the yoke angle stays in the model's range for `theta` (the range
    /// the geometry's feasibility is checked over) at every `duration/1000` over the
    /// run, and at its ends.
    ///
    /// # Errors
    /// The first time it leaves the range, with the angle and the range.
    pub fn check_yoke_range(&self, p: &Params, duration: f64) -> Result<(), Error> {
        let info = &generated::COORDS[generated::coord::THETA];
        let generated::CoordRange::Interval(lo, hi) = (info.range)(p) else {
            return Ok(());
        };
        // A command that follows the shaft's speed has no angle before the run: the
        // run checks the controlled yoke's range as it goes.
        if self.yoke.reads_speed() {
            return Ok(());
        }
        let steps = 1000;
        for k in 0..=steps {
            let t = duration * k as f64 / steps as f64;
            let th = self.yoke.at(t).v;
            if !(lo - 1e-12..=hi + 1e-12).contains(&th) {
                let deg = 180.0 / std::f64::consts::PI;
                return Err(Error::Setting {
                    message: format!(
                        "--yoke-deg gives {:.4}° at t = {t} s, outside the yoke's range {:.4}° to {:.4}° (theta_min, theta_max in the parameters)",
                        th * deg,
                        lo * deg,
                        hi * deg
                    ),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences: a small step for the first derivative, a larger one for
    /// the second, whose round-off grows as 1/h².
    fn fd(d: &Drive, t: f64) -> (f64, f64) {
        let (h1, h2) = (1e-5, 1e-4);
        let first = (d.at(t + h1).v - d.at(t - h1).v) / (2.0 * h1);
        let (a, b, c) = (d.at(t - h2).v, d.at(t).v, d.at(t + h2).v);
        (first, (c - 2.0 * b + a) / (h2 * h2))
    }

    #[test]
    fn derivatives_are_exact() {
        for text in [
            "1500 + 2000*t",
            "20 + 10*sin(2*pi*5*t)",
            "sqrt(1 + t^2) * exp(-t) / (2 + cos(t))",
            "atan2(sin(3*t), 2 + cos(t)) + t^2.5 + ln(1 + t)",
            "if t < 0.5 then 1 else 2 + t",
        ] {
            let d = Drive::parse(text, "test", 1.0).unwrap();
            for &t in &[0.13, 0.41, 0.77] {
                let j = d.at(t);
                let (d1, d2) = fd(&d, t);
                assert!(
                    (j.d1 - d1).abs() < 1e-6 * (1.0 + d1.abs()),
                    "{text}: {} vs {d1}",
                    j.d1
                );
                assert!(
                    (j.d2 - d2).abs() < 1e-4 * (1.0 + d2.abs()),
                    "{text}: {} vs {d2}",
                    j.d2
                );
            }
        }
    }

    /// A controller's command may read the shaft speed; its derivatives are those in
    /// t at that speed. A drive may not, and says what it knows.
    #[test]
    fn a_command_reads_the_shaft_speed() {
        let c =
            Drive::parse_command("max(2, min(2 + 140*t, 2 + 28*(w - 114)/6))", "c", 1.0).unwrap();
        assert!(c.reads_speed());
        let fast = c.at_speed(0.1, 150.0);
        assert_eq!((fast.v, fast.d1), (16.0, 140.0));
        let slow = c.at_speed(0.1, 116.0);
        assert!(
            (slow.v - 2.0 - 28.0 / 3.0).abs() < 1e-12 && slow.d1 == 0.0,
            "{slow:?}"
        );
        assert_eq!(c.at_speed(0.1, 100.0).v, 2.0);
        assert!(
            !Drive::parse_command("2 + 140*t", "c", 1.0)
                .unwrap()
                .reads_speed()
        );
        let e = Drive::parse("30 - w", "--yoke-deg", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown name `w`"), "{e}");
    }

    /// An expression that reads neither the time nor the speed is evaluated once and
    /// gives, at every time and speed, the bits its evaluation gives; one that reads
    /// either is evaluated where it is asked.
    #[test]
    fn a_steady_drive_is_its_evaluation_everywhere() {
        for (text, steady) in [
            ("1500", true),
            ("30*pi/180 + sqrt(2)", true),
            ("if 1 < 2 then 3 else 4", true),
            ("1500 + 0*t", false),
        ] {
            let d = Drive::parse(text, "test", 0.1047).unwrap();
            assert_eq!(d.steady.is_some(), steady, "{text}");
            let bits = |j: Jet| [j.v, j.d1, j.d2].map(f64::to_bits);
            for &(t, w) in &[(0.0, 0.0), (0.37, 120.0), (1e6, f64::NAN)] {
                assert_eq!(
                    bits(d.at_speed(t, w)),
                    bits(d.evaluated(t, w)),
                    "{text} at {t}"
                );
            }
        }
        let c = Drive::parse_command("2 + w", "c", 1.0).unwrap();
        assert!(c.steady.is_none());
        assert_eq!(c.at_speed(0.0, 5.0).v, 7.0);
    }

    #[test]
    fn integral_is_exact_for_polynomials() {
        let d = Drive::parse("3 + 2*t - 5*t^3 + t^7", "test", 1.0).unwrap();
        let exact = |t: f64| 3.0 * t + t * t - 1.25 * t.powi(4) + t.powi(8) / 8.0;
        let v = d.integral(0.2, 0.9);
        assert!((v - (exact(0.9) - exact(0.2))).abs() < 1e-14);
    }

    #[test]
    fn bad_expressions_are_reported() {
        let e = Drive::parse("1500 + 2000*tt", "--speed-rpm", 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown name `tt`") && e.contains("did you mean `t`?"),
            "{e}"
        );
        let e = Drive::parse("1500 +", "--speed-rpm", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected an expression"), "{e}");
        let e = Drive::parse("sinn(t)", "--yoke-deg", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `sin`?"), "{e}");
    }
}
