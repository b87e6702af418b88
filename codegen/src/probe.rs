//! Probe states: the numbers the generator evaluates its equations at, to check
//! closures, plan pivots and classify constraints. Deterministic, so that regen is
//! reproducible.

use crate::plan::Plan;
use crate::sym::{Graph, NodeId, Sym};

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

    /// Uniform in `[lo, hi)`.
    pub fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// All parameter values: the given base values with the derived ones computed.
pub fn param_values(g: &Graph, plan: &Plan, base: &[f64]) -> Vec<f64> {
    let mut values = base.to_vec();
    for &(k, node) in &plan.derived {
        values[k] = eval(g, &[node], &values, &[], None)[0];
    }
    values
}

/// Evaluates nodes with parameter values, coordinate derivatives `coords[c][order]`
/// and a family index.
pub fn eval(
    g: &Graph,
    roots: &[NodeId],
    params: &[f64],
    coords: &[[f64; 3]],
    index: Option<f64>,
) -> Vec<f64> {
    eval_with(g, roots, params, coords, index, &|_| f64::NAN)
}

/// As [`eval`], with the values of states, runtime-function slots and sums from
/// `dynamic`.
pub fn eval_with(
    g: &Graph,
    roots: &[NodeId],
    params: &[f64],
    coords: &[[f64; 3]],
    index: Option<f64>,
    dynamic: &dyn Fn(&Sym) -> f64,
) -> Vec<f64> {
    g.eval(roots, &mut |s| match s {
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
pub fn random_coords(g: &Graph, plan: &Plan, params: &[f64], rng: &mut Rng) -> Vec<[f64; 3]> {
    plan.coord_ranges
        .iter()
        .map(|&(lo, hi, _)| {
            let b = eval(g, &[lo, hi], params, &[], None);
            [
                rng.between(b[0], b[1]),
                rng.between(-300.0, 300.0),
                rng.between(-3e4, 3e4),
            ]
        })
        .collect()
}

/// The indices of a family for these parameters.
pub fn family_members(g: &Graph, plan: &Plan, family: usize, params: &[f64]) -> Vec<f64> {
    let (lo, hi) = plan.family_bounds[family];
    let b = eval(g, &[lo, hi], params, &[], None);
    let (lo, hi) = (b[0].round() as i64, b[1].round() as i64);
    (lo..=hi.min(lo + 1000)).map(|k| k as f64).collect()
}
