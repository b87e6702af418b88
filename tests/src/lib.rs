//! Shared helpers of the acceptance tests.

#![warn(missing_docs)]

use bentaxis::physics::reactions::{Member, Snapshot};
use generated::{
    BODIES, BodyMotion, Coords, FAMILY_SYSTEMS, GLOBAL_SYSTEM, OUTPUTS, OutputValue, Params,
};
use std::path::PathBuf;

pub use codegen::probe::Rng;

/// Every family's preludes of every group at one instant: what a caller of the
/// tables' member functions computes first, as the runtime does (each group's
/// where it calls that group).
#[derive(Clone, Copy, Debug)]
pub struct Preludes {
    /// The rates'.
    pub rates: generated::RatesPrelude,
    /// The rates' states tier, what the members share that reads the global
    /// states.
    pub rates_states: generated::RatesStates,
    /// The Jacobian's.
    pub jacobian: generated::JacobianPrelude,
    /// The reaction solve's.
    pub reactions: generated::ReactionsPrelude,
    /// The generalized forces' and inertia's.
    pub dynamics: generated::DynamicsPrelude,
}

impl Preludes {
    /// Nothing computed yet.
    pub const UNSET: Preludes = Preludes {
        rates: generated::RatesPrelude::UNSET,
        rates_states: generated::RatesStates::UNSET,
        jacobian: generated::JacobianPrelude::UNSET,
        reactions: generated::ReactionsPrelude::UNSET,
        dynamics: generated::DynamicsPrelude::UNSET,
    };

    /// `v`, reading these preludes.
    pub fn vars<'a>(&'a self, v: generated::Vars<'a>) -> generated::Vars<'a> {
        generated::Vars {
            rates_prelude: &self.rates,
            rates_states: &self.rates_states,
            jacobian_prelude: &self.jacobian,
            reactions_prelude: &self.reactions,
            dynamics_prelude: &self.dynamics,
            ..v
        }
    }
}

/// Every family's preludes of every group at one instant, from the global states
/// and runtime values.
pub fn preludes(p: &Params, q: &Coords, xg: &[f64], ug: &[f64]) -> Preludes {
    let v = generated::Vars {
        global: xg,
        ext_global: ug,
        ..generated::Vars::EMPTY
    };
    let mut out = Preludes::UNSET;
    for fs in &FAMILY_SYSTEMS {
        (fs.prelude_rates)(p, q, &v, &mut out.rates);
        (fs.prelude_jacobian)(p, q, &v, &mut out.jacobian);
    }
    for fr in &generated::FAMILY_REACTIONS {
        (fr.prelude)(p, q, &v, &mut out.reactions);
    }
    for scope in &generated::GENERALIZED {
        (scope.prelude)(p, q, &v, &mut out.dynamics);
    }
    // The states tier reads the rates' prelude.
    let rates = out.rates;
    let v = generated::Vars {
        rates_prelude: &rates,
        ..v
    };
    for fs in &FAMILY_SYSTEMS {
        (fs.states_rates)(p, q, &v, &mut out.rates_states);
    }
    out
}

/// One member's stages of every group at one instant: what the runtime computes
/// once per member and instant before the member's functions.
#[derive(Clone, Copy, Debug)]
pub struct MemberStages {
    /// The rates'.
    pub rates: generated::RatesMember,
    /// The reaction blocks' motion, what reads no acceleration.
    pub motion: generated::ReactionsMotion,
    /// The reaction blocks'.
    pub reactions: generated::ReactionsMember,
    /// The generalized forces' and inertia's.
    pub dynamics: generated::DynamicsMember,
}

impl MemberStages {
    /// Nothing computed yet.
    pub const UNSET: MemberStages = MemberStages {
        rates: generated::RatesMember::UNSET,
        motion: generated::ReactionsMotion::UNSET,
        reactions: generated::ReactionsMember::UNSET,
        dynamics: generated::DynamicsMember::UNSET,
    };

    /// `v`, reading these stages.
    pub fn vars<'a>(&'a self, v: generated::Vars<'a>) -> generated::Vars<'a> {
        generated::Vars {
            rates_member: &self.rates,
            reactions_motion: &self.motion,
            reactions_member: &self.reactions,
            dynamics_member: &self.dynamics,
            ..v
        }
    }
}

/// Member `i` of `family`: its stages of every group at one instant, from its
/// variables and the preludes in `v` ([`preludes`]).
pub fn member_stages(
    p: &Params,
    q: &Coords,
    v: &generated::Vars,
    family: usize,
    i: usize,
) -> MemberStages {
    let mut out = MemberStages::UNSET;
    for fs in FAMILY_SYSTEMS.iter().filter(|fs| fs.family == family) {
        (fs.member_rates)(p, q, v, i, &mut out.rates);
    }
    for fr in generated::FAMILY_REACTIONS
        .iter()
        .filter(|fr| fr.family == family)
    {
        (fr.member_motion)(p, q, v, i, &mut out.motion);
    }
    // The reaction blocks' member stage and the generalized forces' read the motion.
    let v = generated::Vars {
        reactions_motion: &out.motion,
        ..*v
    };
    for fr in generated::FAMILY_REACTIONS
        .iter()
        .filter(|fr| fr.family == family)
    {
        (fr.member_stage)(p, q, &v, i, &mut out.reactions);
    }
    for scope in generated::GENERALIZED
        .iter()
        .filter(|s| s.family == Some(family))
    {
        (scope.member_stage)(p, q, &v, i, &mut out.dynamics);
    }
    out
}

/// A member's rates and its sum terms, in the order of [`FamilySystem::sums`], through
/// its family's table entry (which adds the terms into the family sums).
///
/// [`FamilySystem::sums`]: generated::FamilySystem::sums
pub fn member_rates(
    fs: &generated::FamilySystem,
    p: &Params,
    q: &Coords,
    v: &generated::Vars,
    i: usize,
) -> (Vec<f64>, Vec<f64>) {
    let n_sums = generated::GLOBAL_SYSTEM.map_or(0, |g| g.n_sums);
    let (mut rates, mut sums) = (vec![0.0; fs.states.len()], vec![0.0; n_sums]);
    (fs.rates)(p, q, v, i, &mut rates, &mut sums);
    (rates, fs.sums.iter().map(|&s| sums[s]).collect())
}

/// The names of the case channels (`output case` in the model), in order.
pub fn case_channel_names() -> Vec<&'static str> {
    generated::CASE_CHANNELS
        .iter()
        .map(|id| id.info().name)
        .collect()
}

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the workspace root")
        .to_path_buf()
}

/// The reference parameters of the shipped model.
pub fn reference() -> Params {
    bentaxis::model::params::reference()
}

/// Holds `rendered` (the diagnostics of corpus file `name`) to the `.stderr` file at
/// `expected`, or with `BLESS` set writes it there.
pub fn check_expected(name: &str, rendered: &str, expected: &std::path::Path) {
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(expected, rendered).unwrap();
        return;
    }
    let want = std::fs::read_to_string(expected).unwrap_or_else(|_| {
        panic!(
            "{} is missing; run with BLESS=1 to create it. The output is:\n{rendered}",
            expected.display()
        )
    });
    assert!(
        rendered == want,
        "{name}: the diagnostics changed.\n--- expected\n{want}\n--- got\n{rendered}\nrun with BLESS=1 to accept"
    );
}

/// The motion of body `name` (member `i` of its family, if it has one).
pub fn motion(p: &Params, name: &str, q: &Coords, i: usize) -> BodyMotion {
    let info = BODIES
        .iter()
        .find(|b| b.name == name)
        .unwrap_or_else(|| panic!("no body `{name}`"));
    info.motion_at(p, q, i)
}

/// The value of output `name` (member `i` of its family), outside the hydraulics.
pub fn output(p: &Params, name: &str, q: &Coords, i: usize) -> OutputValue {
    let info = OUTPUTS
        .iter()
        .find(|o| o.name == name)
        .unwrap_or_else(|| panic!("no output `{name}`"));
    (info.eval)(p, q, &generated::Vars::EMPTY, i)
}

/// The scalar of `v`; panics on another shape.
pub fn scalar(v: OutputValue) -> f64 {
    match v {
        OutputValue::Scalar(x) => x,
        other => panic!("expected a scalar, got {other:?}"),
    }
}

/// The vector of `v`; panics on another shape.
pub fn vector(v: OutputValue) -> [f64; 3] {
    match v {
        OutputValue::Vector(x) => x,
        other => panic!("expected a vector, got {other:?}"),
    }
}

/// The Euclidean norm of `v`.
pub fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `a − b`.
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a × b`.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `Tᵀ v`: a vector given in a body frame, in A.
pub fn transpose_times(t: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|c| (0..3).map(|k| t[k][c] * v[k]).sum())
}

/// `T v`: a vector given in A, in the body frame.
pub fn times(t: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| (0..3).map(|k| t[r][k] * v[k]).sum())
}

/// Asserts `|got − want|∞ <= tol · max(‖want‖, floor)`.
#[track_caller]
pub fn assert_close(got: [f64; 3], want: [f64; 3], tol: f64, floor: f64, what: &str) {
    let err = sub(got, want).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = norm(want).max(floor);
    assert!(
        err <= tol * scale,
        "{what}: got {got:?}, want {want:?} (error {err:.3e}, allowed {:.3e})",
        tol * scale
    );
}

/// One revolution per minute, in rad/s.
pub const RPM: f64 = std::f64::consts::TAU / 60.0;

/// Hydraulic variables of a state: cylinder pressures of up to 35 MPa.
pub struct Hydraulics {
    /// Each member's states: a cylinder pressure, then small flows.
    pub own: Vec<Vec<f64>>,
    /// Each member's runtime-function values (port areas up to 1.5 cm²).
    pub ext_own: Vec<Vec<f64>>,
    /// The global states.
    pub global: Vec<f64>,
    /// The family sums, zero.
    pub sums: Vec<f64>,
}

impl Hydraulics {
    /// Random pressures and port areas for the nine members.
    pub fn random(rng: &mut Rng) -> Hydraulics {
        let fs = &FAMILY_SYSTEMS[0];
        let gs = GLOBAL_SYSTEM.unwrap();
        Hydraulics {
            own: (0..9)
                .map(|_| {
                    (0..fs.states.len())
                        .map(|k| {
                            if k == 0 {
                                rng.between(1e5, 3.5e7)
                            } else {
                                rng.between(-1e-5, 1e-5)
                            }
                        })
                        .collect()
                })
                .collect(),
            ext_own: (0..9)
                .map(|_| {
                    (0..fs.externs.len())
                        .map(|_| rng.between(0.0, 1.5e-4))
                        .collect()
                })
                .collect(),
            global: vec![0.015; gs.states.len()],
            sums: vec![0.0; gs.n_sums],
        }
    }

    /// A snapshot of these variables at `(p, q)`, with friction.
    pub fn snapshot<'a>(&'a self, p: &'a Params, q: Coords) -> Snapshot<'a> {
        self.snapshot_with(p, q, true)
    }

    /// A snapshot of these variables at `(p, q)`, with or without friction.
    pub fn snapshot_with<'a>(&'a self, p: &'a Params, q: Coords, friction: bool) -> Snapshot<'a> {
        Snapshot {
            p,
            q,
            members: (0..9)
                .map(|k| Member {
                    family: 0,
                    index: k + 1,
                    own: &self.own[k],
                    ext_own: &self.ext_own[k],
                })
                .collect(),
            global: &self.global,
            ext_global: &[],
            sums: &self.sums,
            friction,
        }
    }
}

/// Coordinates anywhere in the yoke's range, with rates and accelerations beyond
/// what a run meets.
pub fn random_coords(rng: &mut Rng) -> Coords {
    Coords {
        phi: [
            rng.between(0.0, 6.3),
            rng.between(-400.0, 400.0),
            rng.between(-1e4, 1e4),
        ],
        theta: [
            rng.between(0.0, 0.7),
            rng.between(-5.0, 5.0),
            rng.between(-500.0, 500.0),
        ],
    }
}
