//! Checks the model's closure conditions numerically before anything is emitted: the
//! closed forms the modeller wrote must satisfy the loop conditions they stand for.

use crate::lower::Lowerer;
use crate::plan::{Kind, Plan};
use crate::probe::{Rng, eval, family_members, random_coords};
use model_dsl::{Diagnostic, diag::Code};

/// Relative tolerance of a closure residual.
pub const CLOSURE_TOLERANCE: f64 = 1e-9;

/// How many random states each closure is checked at.
const STATES: usize = 64;

/// The worst state found for a closure.
struct Violation {
    error: f64,
    scale: f64,
    index: f64,
    coords: Vec<[f64; 3]>,
}

/// Each closure checked at random states: a diagnostic for every one that does not
/// hold, at its worst state.
pub fn verify_closures(low: &Lowerer, plan: &Plan, params: &[f64]) -> Vec<Diagnostic> {
    let model = low.model;
    let g = &low.g;
    let mut diags = Vec::new();
    let mut rng = Rng::new(0x005e_ed0f_c105_u64);
    for f in plan.functions.iter().filter(|f| f.kind == Kind::Closure) {
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        let members = match f.family {
            Some(fam) => family_members(g, plan, fam, params),
            None => vec![f64::NAN],
        };
        let mut worst: Option<Violation> = None;
        for _ in 0..STATES {
            let coords = random_coords(g, plan, params, &mut rng);
            for &i in &members {
                let v = eval(g, &roots, params, &coords, f.family.map(|_| i));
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
