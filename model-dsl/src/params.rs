//! Parameter files: TOML whose keys are parameter names and whose values are numbers
//! in SI or strings with a unit (`R = "39 mm"`). Tables only group keys; every key
//! names one parameter wherever it stands, but for the tables under `member`: a
//! `[member.3]` table gives member 3 its own values of its family's parameters
//! (`Mp = "0.252 kg"`), which the others take at the nominal value given outside.

use crate::diag::{Code, Diagnostic, Diagnostics, closest};
use crate::span::{Source, Span};
use crate::units::{Dim, parse_quantity};
use std::collections::BTreeMap;
use toml::de::{DeTable, DeValue};

/// One value read from a parameter file.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamValue {
    /// In SI.
    pub value: f64,
    /// The dimension of the unit written, or `None` for a bare number (taken as SI).
    pub dim: Option<Dim>,
    /// The key in the file.
    pub key_span: Span,
    /// The value in the file.
    pub value_span: Span,
}

/// What a parameter file is checked against: one declared parameter.
#[derive(Clone, Debug)]
pub struct ParamSpec<'a> {
    /// The parameter's name, which is its key in the file.
    pub name: &'a str,
    /// The dimension of its unit, which a value written with a unit must have.
    pub dim: Dim,
    /// The model's default in SI, if it gives one.
    pub default: Option<f64>,
    /// A lower bound in SI, and whether it is strict.
    pub lower: Option<(f64, bool)>,
    /// Derived parameters are computed, never set.
    pub derived: bool,
    /// The family that declares it, whose members may each have their own value.
    pub family: Option<usize>,
}

/// A member's own value of a family's parameter, from a `[member.K]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct MemberValue {
    /// The member's index, `K`.
    pub member: u64,
    /// Where the table names it.
    pub member_span: Span,
    /// The parameter's name.
    pub name: String,
    /// Its value, with its spans.
    pub value: ParamValue,
}

/// The table whose subtables give members their own values.
pub const MEMBER_TABLE: &str = "member";

/// A parsed parameter file: the values it gives, not yet checked against a model.
#[derive(Clone, Debug)]
pub struct ParamFile {
    /// The file it was read from; every span is into its text.
    pub source: Source,
    /// Each value by parameter name, from every table.
    pub values: BTreeMap<String, ParamValue>,
    /// The members' own values, by member and then name.
    pub members: Vec<MemberValue>,
}

impl ParamFile {
    /// Parses a parameter file; reports invalid TOML, a value that is not a number or a
    /// quantity with a known unit, and a name given twice.
    pub fn parse(source: Source) -> Result<ParamFile, Diagnostic> {
        let table = DeTable::parse(&source.text).map_err(|e| {
            let span = e
                .span()
                .map_or(Span::new(0, 0), |r| Span::new(r.start, r.end));
            Diagnostic::new(Code::Syntax, "this parameter file is not valid TOML")
                .primary(span, e.message().to_string())
        })?;
        ParamFile::from_table(source.clone(), table.get_ref())
    }

    /// The parameters of one table of a larger document (a scenario's
    /// `[pump.overrides]`): `table`'s spans are into `source`.
    pub fn from_table(source: Source, table: &DeTable<'_>) -> Result<ParamFile, Diagnostic> {
        let mut values = BTreeMap::new();
        let mut first_seen: BTreeMap<String, Span> = BTreeMap::new();
        let mut members = Vec::new();
        let mut entries: Vec<_> = table.iter().collect();
        entries.sort_by_key(|(k, _)| k.span().start);
        for (key, value) in entries {
            match value.get_ref() {
                DeValue::Table(t) if key.get_ref() == MEMBER_TABLE => {
                    member_tables(t, &mut members)?
                }
                _ => flatten_entry(key, value, &mut values, &mut first_seen)?,
            }
        }
        Ok(ParamFile {
            source,
            values,
            members,
        })
    }

    /// The members' own values, checked as [`ParamFile::resolve`] checks them:
    /// `(member, index into specs, SI value, where the table names the member)`, by
    /// member and then key. Whether a member lies within its family is for the
    /// caller to check, once the family's bounds are known.
    pub fn member_values(&self, specs: &[ParamSpec]) -> Vec<(u64, usize, f64, Span)> {
        self.members
            .iter()
            .filter_map(|m| {
                let i = specs.iter().position(|s| s.name == m.name)?;
                Some((m.member, i, m.value.value, m.member_span))
            })
            .collect()
    }

    /// Checks each value given against its declaration and returns them as
    /// `(index into specs, SI value)`, in key order: the values that replace others.
    /// The members' own values, checked alike, are [`ParamFile::member_values`].
    pub fn overrides(&self, specs: &[ParamSpec]) -> Result<Vec<(usize, f64)>, Diagnostics> {
        let diags = self.check_values(specs);
        if !diags.is_empty() {
            return Err(Diagnostics { diagnostics: diags });
        }
        Ok(self
            .values
            .iter()
            .filter_map(|(key, v)| {
                let i = specs.iter().position(|s| s.name == key)?;
                Some((i, v.value))
            })
            .collect())
    }

    /// Checks the file against the declared parameters and returns one SI value per
    /// spec, in the order given: the file's value, else the model default.
    pub fn resolve(&self, specs: &[ParamSpec]) -> Result<Vec<f64>, Diagnostics> {
        let mut diags = self.check_values(specs);
        let mut out = Vec::with_capacity(specs.len());
        let mut missing = Vec::new();
        for s in specs {
            let v = if s.derived {
                Some(f64::NAN)
            } else {
                self.values.get(s.name).map(|v| v.value).or(s.default)
            };
            match v {
                Some(v) => out.push(v),
                None => {
                    missing.push(s.name);
                    out.push(f64::NAN);
                }
            }
        }
        if !missing.is_empty() {
            let end = self.source.text.len();
            let list: Vec<String> = missing.iter().map(|m| format!("`{m}`")).collect();
            diags.push(
                Diagnostic::new(
                    Code::UnknownName,
                    format!(
                        "{} parameter(s) have no value: {}",
                        missing.len(),
                        list.join(", ")
                    ),
                )
                .primary(Span::new(end, end), "add them to this file")
                .note("the model gives these parameters no default"),
            );
        }
        if diags.is_empty() {
            Ok(out)
        } else {
            diags.sort_by_key(|d| d.primary_span().map(|s| s.start));
            Err(Diagnostics { diagnostics: diags })
        }
    }

    /// Each value given, against its declaration: the name, whether it may be set,
    /// its dimension and its bound.
    fn check_values(&self, specs: &[ParamSpec]) -> Vec<Diagnostic> {
        let mut diags = Vec::new();
        let names: Vec<&str> = specs
            .iter()
            .filter(|s| !s.derived)
            .map(|s| s.name)
            .collect();
        let own: Vec<&str> = specs
            .iter()
            .filter(|s| s.family.is_some())
            .map(|s| s.name)
            .collect();
        for m in &self.members {
            let key = &m.name;
            match specs.iter().find(|s| s.name == *key) {
                Some(s) if s.family.is_none() => {
                    let list: Vec<String> = own.iter().map(|n| format!("`{n}`")).collect();
                    diags.push(
                        Diagnostic::new(
                            Code::Misplaced,
                            format!(
                                "`{key}` is the same for every member: a member can only have its own value of its family's parameters"
                            ),
                        )
                        .primary(m.value.key_span, "give it outside the `member` tables")
                        .note(if list.is_empty() {
                            "the model declares no parameter in a family".to_string()
                        } else {
                            format!("a member may have its own {}", list.join(", "))
                        }),
                    );
                }
                _ => diags.extend(check_value(key, &m.value, specs, &own)),
            }
        }
        for (key, v) in &self.values {
            diags.extend(check_value(key, v, specs, &names));
        }
        diags
    }
}

/// One value given, against its declaration: the name, whether it may be set, its
/// dimension and its bound. `names` are the names that could have been meant.
fn check_value(key: &str, v: &ParamValue, specs: &[ParamSpec], names: &[&str]) -> Vec<Diagnostic> {
    let mut diags = Vec::new();
    match specs.iter().find(|s| s.name == key) {
        None => {
            let mut d = Diagnostic::new(Code::UnknownName, format!("unknown parameter `{key}`"))
                .primary(v.key_span, "the model declares no such parameter");
            if let Some(h) = closest(key, names.iter().copied()) {
                d = d.note(format!("did you mean `{h}`?"));
            }
            diags.push(d);
        }
        Some(s) if s.derived => diags.push(
            Diagnostic::new(
                Code::Misplaced,
                format!("`{key}` is derived from other parameters and cannot be set"),
            )
            .primary(v.key_span, "remove this line"),
        ),
        Some(s) => {
            if let Some(dim) = v.dim
                && dim != s.dim
            {
                diags.push(
                    Diagnostic::new(
                        Code::Dimension,
                        format!(
                            "dimension mismatch: `{key}` is in {}, but the value is in {dim}",
                            s.dim
                        ),
                    )
                    .primary(v.value_span, format!("this is in {dim}")),
                );
            }
            if !v.value.is_finite() {
                diags.push(
                    Diagnostic::new(Code::Type, format!("`{key}` is not a finite number"))
                        .primary(v.value_span, "not finite"),
                );
            } else if let Some((lo, strict)) = s.lower
                && (v.value < lo || (strict && v.value == lo))
            {
                let op = if strict { ">" } else { ">=" };
                // A pure number is written without its unit, 1.
                let unit = match s.dim.to_string().as_str() {
                    "1" => String::new(),
                    d => format!(" {d}"),
                };
                diags.push(
                    Diagnostic::new(
                        Code::Bound,
                        format!(
                            "non-physical value: `{key}` must be {op} {lo}{unit}, but it is {}{unit}",
                            v.value
                        ),
                    )
                    .primary(v.value_span, format!("must be {op} {lo}")),
                );
            }
        }
    }
    diags
}

/// The `[member.K]` tables: each key a member's index, each table its own values.
fn member_tables(table: &DeTable<'_>, out: &mut Vec<MemberValue>) -> Result<(), Diagnostic> {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    for (key, value) in entries {
        let key_span = Span::new(key.span().start, key.span().end);
        let member: u64 = key.get_ref().parse().map_err(|_| {
            Diagnostic::new(
                Code::Syntax,
                format!(
                    "`{MEMBER_TABLE}.{}` does not name a member: a member's table is `[{MEMBER_TABLE}.K]` with K its index",
                    key.get_ref()
                ),
            )
            .primary(key_span, "not a member's index")
        })?;
        let DeValue::Table(t) = value.get_ref() else {
            return Err(Diagnostic::new(
                Code::Type,
                format!("`{MEMBER_TABLE}.{member}` must be a table of the member's own values"),
            )
            .primary(key_span, "not a table"));
        };
        let mut values = BTreeMap::new();
        flatten(t, &mut values, &mut BTreeMap::new())?;
        out.extend(values.into_iter().map(|(name, value)| MemberValue {
            member,
            member_span: key_span,
            name,
            value,
        }));
    }
    Ok(())
}

fn flatten(
    table: &DeTable<'_>,
    out: &mut BTreeMap<String, ParamValue>,
    seen: &mut BTreeMap<String, Span>,
) -> Result<(), Diagnostic> {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    for (key, value) in entries {
        flatten_entry(key, value, out, seen)?;
    }
    Ok(())
}

fn flatten_entry(
    key: &toml::Spanned<std::borrow::Cow<'_, str>>,
    value: &toml::Spanned<DeValue<'_>>,
    out: &mut BTreeMap<String, ParamValue>,
    seen: &mut BTreeMap<String, Span>,
) -> Result<(), Diagnostic> {
    let key_span = Span::new(key.span().start, key.span().end);
    let value_span = Span::new(value.span().start, value.span().end);
    let name = key.get_ref().to_string();
    let (v, dim) = match value.get_ref() {
        DeValue::Table(t) => return flatten(t, out, seen),
        DeValue::Integer(i) => (parse_number(i.as_str(), value_span)?, None),
        DeValue::Float(f) => (parse_number(f.as_str(), value_span)?, None),
        DeValue::String(s) => {
            let (v, d) = parse_quantity(s).map_err(|e| {
                let code = match e {
                    crate::units::UnitError::Unknown { .. } => Code::UnknownUnit,
                    _ => Code::Syntax,
                };
                Diagnostic::new(code, format!("bad value for `{name}`: {e}"))
                    .primary(value_span, "here")
            })?;
            (v, Some(d))
        }
        other => {
            return Err(Diagnostic::new(
                Code::Type,
                format!(
                    "`{name}` must be a number or a quantity such as \"38 mm\", not a {}",
                    other.type_str()
                ),
            )
            .primary(value_span, "here"));
        }
    };
    if let Some(first) = seen.get(&name) {
        return Err(
            Diagnostic::new(Code::Duplicate, format!("`{name}` is given more than once"))
                .primary(key_span, "given again here")
                .secondary(*first, "first given here"),
        );
    }
    seen.insert(name.clone(), key_span);
    out.insert(
        name,
        ParamValue {
            value: v,
            dim,
            key_span,
            value_span,
        },
    );
    Ok(())
}

fn parse_number(text: &str, span: Span) -> Result<f64, Diagnostic> {
    text.replace('_', "").parse::<f64>().map_err(|_| {
        Diagnostic::new(Code::Syntax, format!("malformed number `{text}`")).primary(span, "here")
    })
}
