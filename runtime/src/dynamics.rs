//! Free coordinates: the generated generalized forces and inertia
//! ([`generated::GENERALIZED`]) summed over their scopes and a family's members, and
//! the drives' generalized forces ([`generated::DRIVES`]).
//!
//! The drives must supply `G(q, q̇, q̈)` per coordinate. For a prescribed
//! coordinate that is the drive's reaction (times its partial velocity); for a free
//! one the drive's force is given, and `M q̈ = Q − G(q̈ = 0)` gives the acceleration
//! ([`Generalized::accelerations`]).

use crate::reactions::{Snapshot, Solved};
use generated::{DRIVE_FACTORS, DRIVES, GENERALIZED, N_COORDS, Vars};

/// The generalized forces the drives must supply, per coordinate, and the
/// generalized inertia `∂G/∂q̈`, at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generalized {
    pub force: [f64; N_COORDS],
    pub inertia: [[f64; N_COORDS]; N_COORDS],
}

impl Snapshot<'_> {
    /// The generalized forces and inertia, with the friction and the non-ideal
    /// components ([`generated::NON_IDEAL`]) that `lam` holds.
    pub fn generalized(&self, lam: &Solved) -> Generalized {
        let mut out = Generalized {
            force: [0.0; N_COORDS],
            inertia: [[0.0; N_COORDS]; N_COORDS],
        };
        let mut add = |f: [f64; N_COORDS], m: &[f64]| {
            for k in 0..N_COORDS {
                out.force[k] += f[k];
                for l in 0..N_COORDS {
                    out.inertia[k][l] += m[k * N_COORDS + l];
                }
            }
        };
        for scope in &GENERALIZED {
            match scope.family {
                Some(f) => {
                    for m in self.members.iter().filter(|m| m.family == f) {
                        let v = Vars {
                            lam_own: lam.slice(Some(f), m.index),
                            ..self.member_vars(m)
                        };
                        add(
                            (scope.force)(self.p, &self.q, &v, m.index),
                            &(scope.inertia)(self.p, &self.q, &v, m.index),
                        );
                    }
                }
                None => {
                    let v = Vars {
                        global: self.global,
                        ext_global: self.ext_global,
                        sums: self.sums,
                        lam_global: &lam.global,
                        lam_sums: &lam.sums,
                        ..Vars::EMPTY
                    };
                    add(
                        (scope.force)(self.p, &self.q, &v, 0),
                        &(scope.inertia)(self.p, &self.q, &v, 0),
                    );
                }
            }
        }
        out
    }

    /// The generalized forces of the drives' reactions in `lam`: each drive's
    /// component times its partial velocities.
    pub fn drive_generalized(&self, lam: &Solved) -> [f64; N_COORDS] {
        drive_forces(self, |d| lam.component(DRIVES[d].component, 0))
    }
}

/// The generalized forces of drive forces `force(d)` (N or N·m, by [`DRIVES`]).
pub fn drive_forces(s: &Snapshot, force: impl Fn(usize) -> f64) -> [f64; N_COORDS] {
    let mut out = [0.0; N_COORDS];
    if let Some(factors) = DRIVE_FACTORS {
        for (d, g) in factors(s.p, &s.q).iter().enumerate() {
            let f = force(d);
            for k in 0..N_COORDS {
                out[k] += f * g[k];
            }
        }
    }
    out
}
