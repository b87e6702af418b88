//! The tolerances of a Monte Carlo study (`bentaxis montecarlo --tolerances FILE`, or
//! a scenario's `[tolerances]` table): how each toleranced parameter is drawn.
//!
//! ```toml
//! Mp = { normal = "0.17 g" }              # a standard deviation about the nominal value
//! port_timing = { uniform = "0.2 deg" }   # uniform within ± this of the nominal value
//! barrel_unbalance = { range = ["0 kg*m", "20 g*mm"] }  # uniform between two values
//! ```
//!
//! A family's parameter (`Mp`, each piston's mass) is drawn for every member on its
//! own, about that member's own value if the parameter file gives one. Values are in
//! SI, or quantities with a unit of the parameter's dimension. A distribution that
//! reaches past the parameter's bound (a negative mass) is an error at its line; a
//! normal distribution counts as reaching six standard deviations. Each sample draws
//! from its own stream of the seed ([`Stream`]), in the order of the model's
//! parameters and members, so a study repeats exactly, and one sample's draws do not
//! depend on how many others there are or which thread ran them.

use crate::error::Error;
use crate::limits::MAX_INPUT_BYTES;
use crate::model::params::{check_feasible, members};
use generated::{PARAMS, Params};
use model_dsl::diag::{Code, Diagnostic, Diagnostics, closest};
use model_dsl::units::{Dim, parse_quantity};
use model_dsl::{Source, Span};
use toml::de::{DeTable, DeValue};

/// How far a normal distribution is taken to reach, in standard deviations: past
/// it lies 2e-9 of the draws.
pub const NORMAL_REACH: f64 = 6.0;

/// How one parameter is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// Normal about the nominal value, with this standard deviation.
    Normal(f64),
    /// Uniform within ± this of the nominal value.
    Uniform(f64),
    /// Uniform between two values, whatever the nominal one.
    Range(f64, f64),
}

impl Distribution {
    /// The key that names it in a file.
    pub fn key(self) -> &'static str {
        match self {
            Distribution::Normal(_) => "normal",
            Distribution::Uniform(_) => "uniform",
            Distribution::Range(..) => "range",
        }
    }

    /// The lowest and highest values it reaches about `nominal`.
    pub fn reach(self, nominal: f64) -> (f64, f64) {
        match self {
            Distribution::Normal(s) => (nominal - NORMAL_REACH * s, nominal + NORMAL_REACH * s),
            Distribution::Uniform(h) => (nominal - h, nominal + h),
            Distribution::Range(lo, hi) => (lo, hi),
        }
    }

    /// One draw about `nominal`.
    fn draw(self, nominal: f64, s: &mut Stream) -> f64 {
        match self {
            Distribution::Normal(sigma) => nominal + sigma * s.normal(),
            Distribution::Uniform(h) => nominal + h * (2.0 * s.uniform() - 1.0),
            Distribution::Range(lo, hi) => lo + (hi - lo) * s.uniform(),
        }
    }
}

/// One toleranced parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// The parameter, an index into [`PARAMS`].
    pub param: usize,
    /// How it is drawn.
    pub distribution: Distribution,
    /// Where the file names it.
    pub key: Span,
    /// Where the file gives its distribution.
    pub value: Span,
}

/// Every toleranced parameter, in the order of [`PARAMS`].
#[derive(Clone, Debug)]
pub struct Tolerances {
    /// The file (or scenario) they were read from; the spans are into it.
    pub source: Source,
    /// The toleranced parameters.
    pub entries: Vec<Tolerance>,
}

/// Two sets of tolerances are equal when they draw alike, wherever they were read.
impl PartialEq for Tolerances {
    fn eq(&self, other: &Tolerances) -> bool {
        let key = |t: &Tolerances| -> Vec<(usize, Distribution)> {
            t.entries
                .iter()
                .map(|e| (e.param, e.distribution))
                .collect()
        };
        key(self) == key(other)
    }
}

/// One value a sample drew: `Mp[3]` for member 3's own, or the parameter's name.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawn {
    /// The parameter, and the member in brackets for a family's.
    pub name: String,
    /// In SI.
    pub value: f64,
}

impl Tolerances {
    /// Reads a tolerance file.
    ///
    /// # Errors
    /// The file cannot be read; [`Error::Params`] with every error in it, each at its
    /// line.
    pub fn load(path: &std::path::Path) -> Result<Tolerances, Error> {
        let text = crate::io::input::read_text(path, "tolerance file", MAX_INPUT_BYTES)?;
        let source = Source::new(path.display().to_string(), text);
        let doc = DeTable::parse(&source.text).map_err(|e| {
            let span = e
                .span()
                .map_or(Span::new(0, 0), |s| Span::new(s.start, s.end));
            let d = Diagnostic::new(Code::Syntax, "this tolerance file is not valid TOML")
                .primary(span, e.message().to_string());
            rendered(&source, vec![d])
        })?;
        Tolerances::from_table(source.clone(), doc.get_ref()).map_err(|d| rendered(&source, d))
    }

    /// The tolerances a table gives (a file's, or a scenario's `[tolerances]`, with
    /// `table`'s spans into `source`).
    ///
    /// # Errors
    /// Every key that is not a base parameter and every distribution that is not
    /// one of [`Distribution`]'s, with a value of the parameter's dimension.
    pub fn from_table(source: Source, table: &DeTable<'_>) -> Result<Tolerances, Vec<Diagnostic>> {
        let mut diags = Vec::new();
        let mut entries = Vec::new();
        let names: Vec<&str> = PARAMS
            .iter()
            .filter(|p| !p.derived)
            .map(|p| p.name)
            .collect();
        for (key, value) in table {
            let key_span = span(key);
            let name = key.get_ref().as_ref();
            let Some(param) = PARAMS.iter().position(|p| p.name == name) else {
                let mut d = Diagnostic::new(
                    Code::UnknownName,
                    format!("a tolerance on an unknown parameter `{name}`"),
                )
                .primary(key_span, "the model declares no such parameter");
                if let Some(h) = closest(name, names.iter().copied()) {
                    d = d.note(format!("did you mean `{h}`?"));
                }
                diags.push(d);
                continue;
            };
            if PARAMS[param].derived {
                diags.push(
                    Diagnostic::new(
                        Code::Misplaced,
                        format!("`{name}` is derived from other parameters: tolerance those"),
                    )
                    .primary(key_span, "a derived parameter is not drawn"),
                );
                continue;
            }
            match distribution(name, value, Dim::from_raw(PARAMS[param].dim)) {
                Ok(distribution) => entries.push(Tolerance {
                    param,
                    distribution,
                    key: key_span,
                    value: span(value),
                }),
                Err(d) => diags.push(d),
            }
        }
        if !diags.is_empty() {
            // In the file's order, whatever order the table keeps its keys in.
            diags.sort_by_key(|d| d.primary_span().map(|s| s.start));
            return Err(diags);
        }
        entries.sort_by_key(|t| t.param);
        Ok(Tolerances { source, entries })
    }

    /// Checks every distribution against its parameter's bound about the pump's
    /// values (each member's own for a family's parameter).
    ///
    /// # Errors
    /// [`Error::Params`]: each distribution that reaches a non-physical value, at its
    /// line.
    pub fn check(&self, p: &Params) -> Result<(), Error> {
        let mut diags = Vec::new();
        for t in &self.entries {
            let info = &PARAMS[t.param];
            let Some((bound, strict)) = info.lower else {
                continue;
            };
            for (member, nominal) in nominals(p, t.param)? {
                let (lo, _) = t.distribution.reach(nominal);
                if lo < bound || (strict && lo == bound) {
                    let whose = member.map_or(String::new(), |m| format!(" for member {m}"));
                    let op = if strict { ">" } else { ">=" };
                    let unit = info.unit;
                    diags.push(
                        Diagnostic::new(
                            Code::Bound,
                            format!(
                                "non-physical value: the tolerance of `{}`{whose} reaches {lo:e} {unit}, but it must be {op} {bound} {unit}",
                                info.name
                            ),
                        )
                        .primary(t.value, format!("reaches {lo:e} {unit} from {} {unit}", short(nominal)))
                        .note(match t.distribution {
                            Distribution::Normal(_) => format!(
                                "a normal distribution is taken to reach {NORMAL_REACH} standard deviations; narrow it, or give a `range` that stays {op} {bound}"
                            ),
                            _ => format!("keep the distribution {op} {bound} {unit}"),
                        }),
                    );
                    break;
                }
            }
        }
        if diags.is_empty() {
            Ok(())
        } else {
            Err(rendered(&self.source, diags))
        }
    }

    /// Sample `sample`'s pump: every toleranced parameter drawn from stream `sample`
    /// of `seed`, then checked for feasibility like any pump; and what it drew,
    /// whether or not the pump is feasible.
    ///
    /// # Errors
    /// The drawn pump is infeasible (the requirement it breaks and where).
    pub fn draw(&self, p: &Params, seed: u64, sample: u64) -> (Vec<Drawn>, Result<Params, Error>) {
        let mut stream = Stream::new(seed, sample);
        let mut values = p.values();
        let mut own = Vec::new();
        let mut drawn = Vec::new();
        for t in &self.entries {
            let name = PARAMS[t.param].name;
            let nominals = match nominals(p, t.param) {
                Ok(n) => n,
                Err(e) => return (drawn, Err(e)),
            };
            for (member, nominal) in nominals {
                let v = t.distribution.draw(nominal, &mut stream);
                match member {
                    None => {
                        values[t.param] = v;
                        drawn.push(Drawn {
                            name: name.to_string(),
                            value: v,
                        });
                    }
                    Some(m) => {
                        own.push((m, t.param, v));
                        drawn.push(Drawn {
                            name: format!("{name}[{m}]"),
                            value: v,
                        });
                    }
                }
            }
        }
        let mut q = Params::from_values(&values);
        // The parameter file's own values of the members, then the draws over them.
        for (name, member, v) in p.member_values() {
            let k = PARAMS
                .iter()
                .position(|i| i.name == name)
                .expect("a parameter");
            q.set_member(family_of(k), member, name, v);
        }
        for (member, k, v) in own {
            q.set_member(family_of(k), member, PARAMS[k].name, v);
        }
        let q = check_feasible(&q).map(|()| q);
        (drawn, q)
    }

    /// The pump's own values of the toleranced parameters, named as [`Drawn`]: the
    /// values a sample's draws are about.
    ///
    /// # Errors
    /// A family whose bounds are not whole numbers.
    pub fn values(&self, p: &Params) -> Result<Vec<Drawn>, Error> {
        let mut out = Vec::new();
        for t in &self.entries {
            let name = PARAMS[t.param].name;
            for (member, value) in nominals(p, t.param)? {
                let name = match member {
                    None => name.to_string(),
                    Some(m) => format!("{name}[{m}]"),
                };
                out.push(Drawn { name, value });
            }
        }
        Ok(out)
    }

    /// The tolerances as a scenario's `[tolerances]` table, in SI.
    pub fn to_toml(&self) -> toml::Table {
        use toml::Value;
        self.entries
            .iter()
            .map(|t| {
                let value = match t.distribution {
                    Distribution::Normal(v) | Distribution::Uniform(v) => Value::Float(v),
                    Distribution::Range(lo, hi) => {
                        Value::Array(vec![Value::Float(lo), Value::Float(hi)])
                    }
                };
                let mut d = toml::Table::new();
                d.insert(t.distribution.key().into(), value);
                (PARAMS[t.param].name.to_string(), Value::Table(d))
            })
            .collect()
    }
}

/// A value as a message shows it: 0 as 0, others in their shortest exponent form.
fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:e}")
    }
}

fn family_of(k: usize) -> usize {
    PARAMS[k]
        .family
        .expect("a member's value is of a family's parameter")
}

/// The values a parameter is drawn about: one for a global parameter, each member's
/// own for a family's.
fn nominals(p: &Params, k: usize) -> Result<Vec<(Option<usize>, f64)>, Error> {
    match PARAMS[k].family {
        None => Ok(vec![(None, p.values()[k])]),
        Some(f) => {
            let name = PARAMS[k].name;
            Ok(members(p, f)?
                .map(|m| {
                    let own = p
                        .member_value(f, m, name)
                        .expect("a family's parameter is in its members' set");
                    (Some(m), own)
                })
                .collect())
        }
    }
}

fn span<T>(s: &toml::Spanned<T>) -> Span {
    Span::new(s.span().start, s.span().end)
}

fn rendered(source: &Source, diagnostics: Vec<Diagnostic>) -> Error {
    crate::model::params::rendered(Diagnostics { diagnostics }, source)
}

/// One parameter's distribution: `{ normal = S }`, `{ uniform = H }` or
/// `{ range = [LO, HI] }`, each value in SI or a quantity of dimension `dim`.
fn distribution(
    name: &str,
    value: &toml::Spanned<DeValue<'_>>,
    dim: Dim,
) -> Result<Distribution, Diagnostic> {
    let shape = || {
        Diagnostic::new(
            Code::Type,
            format!("the tolerance of `{name}` must be one of {{ normal = S }}, {{ uniform = H }}, {{ range = [LO, HI] }}"),
        )
        .primary(span(value), "not a distribution")
        .note("normal: a standard deviation about the nominal value; uniform: ± about it; range: between two values")
    };
    let DeValue::Table(t) = value.get_ref() else {
        return Err(shape());
    };
    let mut entries = t.iter();
    let (Some((key, v)), None) = (entries.next(), entries.next()) else {
        return Err(shape());
    };
    let positive = |x: f64, what: &str| {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(Diagnostic::new(
                Code::Bound,
                format!("the {what} of `{name}`'s tolerance must be positive, not {x}"),
            )
            .primary(span(v), "not positive"))
        }
    };
    match key.get_ref().as_ref() {
        "normal" => Ok(Distribution::Normal(positive(
            quantity(name, v, dim)?,
            "standard deviation",
        )?)),
        "uniform" => Ok(Distribution::Uniform(positive(
            quantity(name, v, dim)?,
            "half-width",
        )?)),
        "range" => {
            let DeValue::Array(a) = v.get_ref() else {
                return Err(shape());
            };
            let items: Vec<_> = a.iter().collect();
            let [lo, hi] = items.as_slice() else {
                return Err(shape());
            };
            let (lo, hi) = (quantity(name, lo, dim)?, quantity(name, hi, dim)?);
            if lo < hi {
                Ok(Distribution::Range(lo, hi))
            } else {
                Err(Diagnostic::new(
                    Code::Bound,
                    format!(
                        "the range of `{name}`'s tolerance must run from low to high: [{lo}, {hi}]"
                    ),
                )
                .primary(span(v), "empty or reversed"))
            }
        }
        _ => Err(shape()),
    }
}

/// A number in SI, or a quantity whose unit has dimension `dim`.
fn quantity(name: &str, v: &toml::Spanned<DeValue<'_>>, dim: Dim) -> Result<f64, Diagnostic> {
    let here = span(v);
    let x = match v.get_ref() {
        DeValue::Integer(i) => i.as_str().replace('_', "").parse::<f64>().ok(),
        DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
        DeValue::String(s) => {
            let (x, d) = parse_quantity(s).map_err(|e| {
                Diagnostic::new(
                    Code::Syntax,
                    format!("bad value in the tolerance of `{name}`: {e}"),
                )
                .primary(here, "here")
            })?;
            if d != dim {
                return Err(Diagnostic::new(
                    Code::Dimension,
                    format!(
                        "dimension mismatch: `{name}` is in {dim}, but the tolerance is in {d}"
                    ),
                )
                .primary(here, format!("this is in {d}")));
            }
            Some(x)
        }
        _ => None,
    };
    x.filter(|x| x.is_finite()).ok_or_else(|| {
        Diagnostic::new(
            Code::Type,
            format!(
                "the tolerance of `{name}` takes a finite number or a quantity such as \"0.2 deg\""
            ),
        )
        .primary(here, "not a finite number")
    })
}

/// A sample's own stream of random numbers: SplitMix64 (Steele, Lea and Flood,
/// "Fast splittable pseudorandom number generators", OOPSLA 2014) started at the
/// seed and the sample mixed, so that every sample draws the same numbers however
/// the samples are shared among threads.
#[derive(Clone, Debug)]
pub struct Stream(u64);

impl Stream {
    /// Sample `sample`'s stream of `seed`.
    pub fn new(seed: u64, sample: u64) -> Stream {
        let mut s = Stream(seed);
        let base = s.next_u64();
        Stream(base ^ sample.wrapping_mul(0xD1B5_4A32_D192_ED03))
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1): never 0, so that a logarithm of it is finite.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal, by the Box–Muller transform.
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streams' draws have the distributions' moments, and a sample's stream
    /// does not depend on the others.
    #[test]
    fn draws_have_the_distributions_moments() {
        let n = 200_000;
        let mut s = Stream::new(7, 3);
        let xs: Vec<f64> = (0..n).map(|_| s.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        let mut s = Stream::new(7, 4);
        let us: Vec<f64> = (0..n).map(|_| s.uniform()).collect();
        let mean = us.iter().sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.005 && us.iter().all(|&u| u > 0.0 && u < 1.0));
        let a: Vec<f64> = (0..5).map(|_| Stream::new(7, 3).uniform()).collect();
        assert!(a.iter().all(|&x| x == a[0]));
        assert_ne!(Stream::new(7, 3).uniform(), Stream::new(7, 4).uniform());
        assert_ne!(Stream::new(7, 3).uniform(), Stream::new(8, 3).uniform());
    }

    fn parse(text: &str) -> Result<Tolerances, String> {
        let source = Source::new("t.toml", text);
        let doc = DeTable::parse(text).unwrap();
        Tolerances::from_table(source.clone(), doc.get_ref())
            .map_err(|d| Diagnostics { diagnostics: d }.render(&source))
    }

    #[test]
    fn a_file_reads_each_distribution_in_si_or_with_its_unit() {
        let t = parse(
            "Mp = { normal = \"0.5 g\" }\nport_timing = { uniform = \"0.2 deg\" }\n\
             barrel_unbalance = { range = [0, \"20 g*mm\"] }\n",
        )
        .unwrap();
        let of = |name: &str| {
            t.entries
                .iter()
                .find(|e| PARAMS[e.param].name == name)
                .unwrap()
                .distribution
        };
        assert_eq!(of("Mp"), Distribution::Normal(5e-4));
        assert_eq!(
            of("port_timing"),
            Distribution::Uniform(0.2_f64.to_radians())
        );
        match of("barrel_unbalance") {
            Distribution::Range(lo, hi) => assert!(lo == 0.0 && (hi - 2e-5).abs() < 1e-18),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_tolerances_are_errors_at_their_line() {
        for (text, wanted) in [
            ("Mpp = { normal = 1e-3 }", "unknown parameter `Mpp`"),
            ("Ac = { normal = 1e-6 }", "derived"),
            ("Mp = { normal = \"1 mm\" }", "dimension mismatch"),
            ("Mp = { gauss = 1e-3 }", "must be one of"),
            ("Mp = 1e-3", "must be one of"),
            ("Mp = { normal = -1e-3 }", "must be positive"),
            ("Mp = { range = [2, 1] }", "low to high"),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(wanted) && e.contains("t.toml:1:"), "{text}: {e}");
        }
    }
}
