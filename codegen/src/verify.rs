//! Checks the model's closure conditions numerically before anything is emitted: the
//! closed forms the modeller wrote must satisfy the loop conditions they stand for.

use crate::plan::{Kind, Plan};
use crate::sym::{Node, NodeId, Sym};
use model_dsl::{Diagnostic, diag::Code};

/// Relative tolerance of a closure residual.
pub const CLOSURE_TOLERANCE: f64 = 1e-9;

/// How many random states each closure is checked at.
const STATES: usize = 64;

/// A deterministic generator, so that regen is reproducible.
pub struct Rng(u64);

impl Rng {
    /// Seeds through splitmix64, so that small seeds do not start with small draws.
    pub fn new(seed: u64) -> Rng {
        let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        Rng((z ^ (z >> 31)).max(1))
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// All parameter values: the given base values with the derived ones computed.
pub fn param_values(plan: &Plan, base: &[f64]) -> Vec<f64> {
    let mut values = base.to_vec();
    for &(k, node) in &plan.derived {
        values[k] = eval(plan, &[node], &values, &[], None)[0];
    }
    values
}

/// Evaluates nodes with parameter values, coordinate derivatives `coords[c][order]`
/// and a family index.
pub fn eval(
    plan: &Plan,
    roots: &[NodeId],
    params: &[f64],
    coords: &[[f64; 3]],
    index: Option<f64>,
) -> Vec<f64> {
    eval_with(plan, roots, params, coords, index, &|_| f64::NAN)
}

/// As [`eval`], with the values of states, runtime-function slots and sums from
/// `dynamic`.
pub fn eval_with(
    plan: &Plan,
    roots: &[NodeId],
    params: &[f64],
    coords: &[[f64; 3]],
    index: Option<f64>,
    dynamic: &dyn Fn(&Sym) -> f64,
) -> Vec<f64> {
    plan.low.g.eval(roots, &mut |s| match s {
        Sym::Param(k) => params[*k as usize],
        Sym::Coord { coord, order } => coords
            .get(*coord as usize)
            .and_then(|c| c.get(*order as usize))
            .copied()
            .unwrap_or(f64::NAN),
        Sym::Index(_) => index.unwrap_or(f64::NAN),
        Sym::Var(_) => f64::NAN,
        // Closures and pivots are checked in the whole solve, every source acting.
        Sym::Source(_) => 1.0,
        Sym::State(_)
        | Sym::Extern(_)
        | Sym::Sum(_)
        | Sym::Reaction(_)
        | Sym::ReactionSum(_)
        | Sym::Friction(_) => dynamic(s),
    })
}

/// A random state inside the coordinates' ranges, with rates of a few thousand rpm.
pub fn random_coords(plan: &Plan, params: &[f64], rng: &mut Rng) -> Vec<[f64; 3]> {
    plan.coord_ranges
        .iter()
        .map(|&(lo, hi, _)| {
            let b = eval(plan, &[lo, hi], params, &[], None);
            [
                rng.between(b[0], b[1]),
                rng.between(-300.0, 300.0),
                rng.between(-3e4, 3e4),
            ]
        })
        .collect()
}

/// The indices of a family for these parameters.
pub fn family_members(plan: &Plan, family: usize, params: &[f64]) -> Vec<f64> {
    let (lo, hi) = plan.family_bounds[family];
    let b = eval(plan, &[lo, hi], params, &[], None);
    let (lo, hi) = (b[0].round() as i64, b[1].round() as i64);
    (lo..=hi.min(lo + 1000)).map(|k| k as f64).collect()
}

/// The worst state found for a closure.
struct Violation {
    error: f64,
    scale: f64,
    index: f64,
    coords: Vec<[f64; 3]>,
}

pub fn verify_closures(plan: &Plan, params: &[f64]) -> Vec<Diagnostic> {
    let model = plan.low.model;
    let mut diags = Vec::new();
    let mut rng = Rng::new(0x005e_ed0f_c105_u64);
    for f in plan.functions.iter().filter(|f| f.kind == Kind::Closure) {
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        let members = match f.family {
            Some(fam) => family_members(plan, fam, params),
            None => vec![f64::NAN],
        };
        let mut worst: Option<Violation> = None;
        for _ in 0..STATES {
            let coords = random_coords(plan, params, &mut rng);
            for &i in &members {
                let v = eval(plan, &roots, params, &coords, f.family.map(|_| i));
                let (error, scale) = (v[0], v[1]);
                let bad = error.is_nan() || error > CLOSURE_TOLERANCE * scale + 1e-14;
                if bad
                    && worst
                        .as_ref()
                        .is_none_or(|w| error > w.error || error.is_nan())
                {
                    worst = Some(Violation {
                        error,
                        scale,
                        index: i,
                        coords: coords.clone(),
                    });
                }
            }
        }
        if let Some(Violation {
            error,
            scale,
            index: i,
            coords,
        }) = worst
        {
            let state: Vec<String> = model
                .coords
                .iter()
                .zip(&coords)
                .map(|(c, v)| {
                    format!(
                        "{} = {:.6} ({}' = {:.3}, {}'' = {:.1})",
                        c.name, v[0], c.name, v[1], c.name, v[2]
                    )
                })
                .collect();
            let mut note = format!("at {}", state.join(", "));
            if let Some(fam) = f.family {
                note.push_str(&format!(", {} = {i}", model.families[fam].index));
            }
            diags.push(
                Diagnostic::new(
                    Code::Closure,
                    format!(
                        "closure `{}` does not hold: |lhs - rhs| = {error:.3e} against a scale of {scale:.3e}",
                        f.entity
                    ),
                )
                .primary(f.span, "the closed forms of the model do not satisfy this condition")
                .note(note)
                .note(format!("the tolerance is {CLOSURE_TOLERANCE:e} relative, at random states with the parameters regen checks against")),
            );
        }
    }
    diags
}

/// Whether any emitted function reads a symbol of this kind; used by tests.
pub fn reads(plan: &Plan, roots: &[NodeId], pred: impl Fn(&Sym) -> bool) -> bool {
    plan.low
        .g
        .topo(roots)
        .iter()
        .any(|&n| matches!(plan.low.g.node(n), Node::Sym(s) if pred(s)))
}
