//! Loading a parameter set: the file is checked against the model's declarations
//! (names, dimensions, bounds), then the geometry is checked for feasibility over the
//! coordinates' whole ranges.

use crate::error::{ClosureFails, Error, FamilyBounds, Infeasible};
use crate::limits::MAX_INPUT_BYTES;
use generated::{
    CLOSURES, COORDS, ClosureInfo, CoordRange, Coords, FAMILIES, N_COORDS, N_PARAMS, PARAMS,
    Params, REQUIREMENTS, RequireInfo,
};
use model_dsl::params::{ParamFile, ParamSpec};
use model_dsl::units::Dim;
use model_dsl::{Diagnostics, Source};
use rayon::prelude::*;

/// The reference pump, as shipped: checked for feasibility once per process (the
/// check evaluates every requirement over the coordinates' grid, tens of
/// milliseconds), cloned for each caller.
pub fn reference() -> Params {
    static REFERENCE: std::sync::OnceLock<Params> = std::sync::OnceLock::new();
    REFERENCE
        .get_or_init(|| {
            let p = shipped();
            check_feasible(&p).expect("the reference pump is feasible; a test holds it so");
            p
        })
        .clone()
}

/// The reference pump's file, read but not checked for feasibility: what a loader
/// sets its own values over, and checks once, as it ends.
fn shipped() -> Params {
    unchecked(Source::new(
        model_dsl::REFERENCE_PARAMS_PATH,
        model_shipped::REFERENCE_PARAMS,
    ))
    .expect("the reference pump's file is valid; a test holds it so")
}

/// Reads a parameter file, or the reference pump when `path` is `None`.
pub fn load(path: Option<&std::path::Path>) -> Result<Params, Error> {
    load_with(path, &Overrides::default(), |_| {})
}

/// Parameters set over a parameter file's, checked against their declarations
/// already (a scenario's `[pump.overrides]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Nominal values: `(index into [`PARAMS`], SI value)`, applied in order.
    pub values: Vec<(usize, f64)>,
    /// Members' own values: `(member, index into [`PARAMS`], SI value)`, applied in
    /// order after the file's.
    pub members: Vec<(u64, usize, f64)>,
}

impl Overrides {
    /// These after `under`'s: flags over a file.
    #[must_use]
    pub fn then(self, under: Overrides) -> Overrides {
        Overrides {
            values: [under.values, self.values].concat(),
            members: [under.members, self.members].concat(),
        }
    }

    /// Whether they set nothing.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty() && self.members.is_empty()
    }
}

/// As [`load`], with some parameters set over the file's (`overrides`); then `set`
/// changes the parameters (a study's boundary) before the derived ones are
/// computed. The members' own values, which copy the nominal ones they do not
/// give, are set last, the file's and then the overrides'. Feasibility is checked
/// once, of the result.
///
/// # Errors
/// As [`load`]; a member's own value for a member its family does not have.
pub fn load_with(
    path: Option<&std::path::Path>,
    overrides: &Overrides,
    set: impl FnOnce(&mut Params),
) -> Result<Params, Error> {
    let file = match path {
        None => None,
        Some(p) => {
            let text = crate::io::input::read_text(p, "parameter file", MAX_INPUT_BYTES)?;
            Some(Resolved::of(Source::new(p.display().to_string(), text))?)
        }
    };
    let mut values = match &file {
        None => shipped().values(),
        Some(f) => f.values,
    };
    for &(i, v) in &overrides.values {
        values[i] = v;
    }
    let mut params = Params::from_values(&values);
    set(&mut params);
    let mut params = Params::from_values(&params.values());
    if let Some(f) = &file {
        f.set_members(&mut params)?;
    }
    for &(member, k, value) in &overrides.members {
        set_member(&mut params, member, k, value).map_err(|outside| Error::Setting {
            message: format!(
                "`pump.overrides.member.{member}`: {outside}; give its `{}` in a member the family has",
                PARAMS[k].name
            ),
        })?;
    }
    check_feasible(&params)?;
    Ok(params)
}

/// Gives member `member` its own value of parameter `k` (a family's); if the family
/// has no such member, says why.
fn set_member(params: &mut Params, member: u64, k: usize, value: f64) -> Result<(), String> {
    let family = PARAMS[k]
        .family
        .expect("a file's check keeps only a family's parameters for its members");
    let range = members(params, family).map_err(|e| e.to_string())?;
    if !usize::try_from(member).is_ok_and(|m| range.contains(&m)) {
        return Err(format!(
            "there is no member {member} of the family over `{}`: its members are {} to {}",
            FAMILIES[family].index,
            range.start(),
            range.end()
        ));
    }
    let set = params.set_member(family, member as usize, PARAMS[k].name, value);
    debug_assert!(set, "a family's parameter is settable on its members");
    Ok(())
}

/// Every parameter's declaration, in the order of [`PARAMS`], as the parameter-file
/// reader checks a file against it.
pub fn specs() -> Vec<ParamSpec<'static>> {
    PARAMS
        .iter()
        .map(|p| ParamSpec {
            name: p.name,
            dim: Dim::from_raw(p.dim),
            default: p.default,
            lower: p.lower,
            derived: p.derived,
            family: p.family,
        })
        .collect()
}

/// Parses, resolves and checks a parameter file's text.
///
/// # Errors
/// As [`load`], but for reading the file.
pub fn load_source(source: Source) -> Result<Params, Error> {
    let params = unchecked(source)?;
    check_feasible(&params)?;
    Ok(params)
}

/// A parameter file's text, parsed, resolved and checked against the declarations,
/// its members' own values set: all but the feasibility.
fn unchecked(source: Source) -> Result<Params, Error> {
    let file = Resolved::of(source)?;
    let mut params = Params::from_values(&file.values);
    file.set_members(&mut params)?;
    Ok(params)
}

/// A parameter file, checked against the declarations: every parameter's value (NaN
/// for the derived ones) and the members' own values.
struct Resolved {
    source: Source,
    values: [f64; N_PARAMS],
    /// `(member, index into PARAMS, SI value, where the file names the member)`.
    members: Vec<(u64, usize, f64, model_dsl::Span)>,
}

impl Resolved {
    fn of(source: Source) -> Result<Resolved, Error> {
        let file = ParamFile::parse(source.clone()).map_err(|d| rendered(d.into(), &source))?;
        let specs = specs();
        let values = file.resolve(&specs).map_err(|d| rendered(d, &source))?;
        Ok(Resolved {
            values: values.try_into().expect("one value per parameter"),
            members: file.member_values(&specs),
            source,
        })
    }

    /// Gives each member its own values, once the family's bounds are known: a
    /// member outside its family is an error at the table that names it.
    fn set_members(&self, params: &mut Params) -> Result<(), Error> {
        for &(member, k, value, span) in &self.members {
            set_member(params, member, k, value).map_err(|outside| {
                let info = &FAMILIES[PARAMS[k].family.unwrap_or_default()];
                let d = model_dsl::Diagnostic::new(model_dsl::diag::Code::Bound, outside)
                    .primary(span, "not a member of the family")
                    .note(format!(
                        "the family's bounds are set by {}",
                        info.params.join(", ")
                    ));
                rendered(d.into(), &self.source)
            })?;
        }
        Ok(())
    }
}

/// Diagnostics of a file as [`Error::Params`], rendered against its text.
pub(crate) fn rendered(d: Diagnostics, s: &Source) -> Error {
    Error::Params {
        rendered: d.render(s),
        diagnostics: d,
    }
}

/// The family members `lo..=hi` of family `f`.
pub fn members(p: &Params, f: usize) -> Result<std::ops::RangeInclusive<usize>, Error> {
    let info = &FAMILIES[f];
    let (lo, hi) = (info.bounds)(p);
    let whole = |x: f64| x.is_finite() && x.fract() == 0.0 && (0.0..1e6).contains(&x);
    if !(whole(lo) && whole(hi) && lo <= hi) {
        return Err(Error::FamilyBounds(Box::new(FamilyBounds {
            index: info.index.to_string(),
            params: info.params.iter().map(|s| s.to_string()).collect(),
            lo,
            hi,
        })));
    }
    Ok(lo as usize..=hi as usize)
}

/// Points per interval coordinate and per period of a periodic one.
const INTERVAL_POINTS: usize = 19;
const PERIODIC_POINTS: usize = 72;

/// Every state on the feasibility grid: positions only, at rest.
pub fn grid(p: &Params) -> Vec<Coords> {
    let axes: Vec<Vec<f64>> = COORDS
        .iter()
        .map(|c| match (c.range)(p) {
            CoordRange::Interval(lo, hi) => (0..INTERVAL_POINTS)
                .map(|k| lo + (hi - lo) * k as f64 / (INTERVAL_POINTS - 1) as f64)
                .collect(),
            CoordRange::Periodic(period) => (0..PERIODIC_POINTS)
                .map(|k| period * k as f64 / PERIODIC_POINTS as f64)
                .collect(),
        })
        .collect();
    let mut states = vec![Vec::<f64>::new()];
    for axis in &axes {
        states = states
            .into_iter()
            .flat_map(|s| {
                axis.iter().map(move |&v| {
                    let mut s = s.clone();
                    s.push(v);
                    s
                })
            })
            .collect();
    }
    states.into_iter().map(|s| coords_at_rest(&s)).collect()
}

/// Coordinates with these positions and no motion.
pub fn coords_at_rest(positions: &[f64]) -> Coords {
    let mut values = [[0.0; 3]; N_COORDS];
    for (slot, v) in values.iter_mut().zip(positions) {
        slot[0] = *v;
    }
    Coords::from_values(&values)
}

/// Describes a state for a message: `phi = 180.00 deg, theta = 45.00 deg, i = 3`.
pub fn describe(q: &Coords, index: Option<(&str, usize)>) -> String {
    let values = q.values();
    let mut parts: Vec<String> = COORDS
        .iter()
        .zip(&values)
        .map(|(c, v)| format!("{} = {:.2} deg", c.name, v[0].to_degrees()))
        .collect();
    for (c, v) in COORDS.iter().zip(&values) {
        if v[1] != 0.0 || v[2] != 0.0 {
            parts.push(format!(
                "{0}' = {1:.6e} rad/s, {0}'' = {2:.6e} rad/s^2",
                c.name, v[1], v[2]
            ));
        }
    }
    if let Some((name, i)) = index {
        parts.push(format!("{name} = {i}"));
    }
    parts.join(", ")
}

/// Checks that every coordinate's range holds a value, then every requirement and
/// every closure over the whole grid. The first failure, at its worst state, is the
/// error.
pub fn check_feasible(p: &Params) -> Result<(), Error> {
    for c in &COORDS {
        if let CoordRange::Interval(lo, hi) = (c.range)(p)
            && matches!(
                lo.partial_cmp(&hi),
                None | Some(std::cmp::Ordering::Greater)
            )
        {
            return Err(Error::EmptyRange {
                coordinate: c.name.to_string(),
                lo,
                hi,
                params: c.params.iter().map(|s| s.to_string()).collect(),
                source_location: c.source.to_string(),
            });
        }
    }
    for f in 0..FAMILIES.len() {
        members(p, f)?;
    }
    let grid = grid(p);
    // Each requirement and closure over the grid on every core; the first that
    // fails, in declaration order, is the error, as one after another would find.
    let requirements: Vec<Result<(), Error>> = REQUIREMENTS
        .par_iter()
        .map(|req| requirement_holds(p, req, &grid))
        .collect();
    requirements.into_iter().collect::<Result<(), Error>>()?;
    let closures: Vec<Result<(), Error>> = CLOSURES
        .par_iter()
        .map(|c| closure_holds(p, c, &grid))
        .collect();
    closures.into_iter().collect()
}

/// Requirement `req`'s margin at every state of `grid`, for every member: the
/// worst negative (or NaN) one is the error.
fn requirement_holds(p: &Params, req: &RequireInfo, grid: &[Coords]) -> Result<(), Error> {
    let mut worst: Option<(f64, String)> = None;
    for_each_member(p, req.family, |i, name| {
        for q in grid {
            let m = (req.margin)(p, q, i);
            let bad = m.is_nan() || m < 0.0;
            if bad && worst.as_ref().is_none_or(|(w, _)| m < *w || m.is_nan()) {
                worst = Some((m, describe(q, name.map(|n| (n, i)))));
            }
        }
    })?;
    match worst {
        None => Ok(()),
        Some((margin, state)) => Err(Error::Infeasible(Box::new(Infeasible {
            requirement: req.name.to_string(),
            doc: req.doc.to_string(),
            margin,
            unit: req.unit.to_string(),
            state,
            blame: req.blame.iter().map(|s| s.to_string()).collect(),
            source_location: req.source.to_string(),
        }))),
    }
}

/// Closure condition `c`'s residual at every state of `grid`, for every member:
/// the largest one beyond round-off (or NaN) is the error.
fn closure_holds(p: &Params, c: &ClosureInfo, grid: &[Coords]) -> Result<(), Error> {
    let mut worst: Option<(f64, f64, String)> = None;
    for_each_member(p, c.family, |i, name| {
        for q in grid {
            let r = (c.residual)(p, q, i);
            let ok = r.error <= 1e-9 * r.scale + 1e-14;
            if !ok
                && worst
                    .as_ref()
                    .is_none_or(|(e, _, _)| r.error > *e || r.error.is_nan())
            {
                worst = Some((r.error, r.scale, describe(q, name.map(|n| (n, i)))));
            }
        }
    })?;
    match worst {
        None => Ok(()),
        Some((error, scale, state)) => Err(Error::Closure(Box::new(ClosureFails {
            closure: c.name.to_string(),
            state,
            error,
            scale,
            source_location: c.source.to_string(),
        }))),
    }
}

/// Runs `f` for each member of a family (or once, with index 0, outside families).
pub fn for_each_member(
    p: &Params,
    family: Option<usize>,
    mut f: impl FnMut(usize, Option<&'static str>),
) -> Result<(), Error> {
    match family {
        None => f(0, None),
        Some(fam) => {
            for i in members(p, fam)? {
                f(i, Some(FAMILIES[fam].index));
            }
        }
    }
    Ok(())
}
