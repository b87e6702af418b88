//! The hydraulics as one ODE system, assembled from the generated per-member and
//! global functions.
//!
//! The state vector holds each family member's states in turn (member 1's, then
//! member 2's, …), then the global states. A member's rates depend only on its own
//! states and the global ones, and the global rates on the global states and on sums
//! over the members, so the Jacobian is block-diagonal with a dense border; it is
//! assembled exactly from the generated blocks by the chain rule through the sums.
//!
//! A free coordinate ([`Coordinate::Free`]) adds its position and rate after the
//! global states; its acceleration solves the generated equations of motion
//! ([`crate::physics::dynamics`]) at every evaluation, and its Jacobian entries are finite
//! differences.

use crate::error::{Error, ReactionsFailed};
use crate::model::drive::Drive;
use crate::model::params::members;
use crate::physics::dynamics::{
    Controller, Coordinate, Forcing, MemberStages, Reuse, Until, accelerations,
};
use crate::physics::reactions::{self, Recent, Snapshot, Solved};
use crate::physics::valve_plate::{Geometry, Ports};
use generated::{
    Coords, EXTERNS, FAMILY_REACTIONS, FAMILY_SYSTEMS, FamilySystem, GLOBAL_SYSTEM, GlobalSystem,
    N_COORDS, Params, PreludeFn, RatesMember, RatesPrelude, RatesStates, RuntimeFunctions, Vars,
};
use std::cell::{Ref, RefCell};
use std::sync::Arc;

mod jacobian;
use jacobian::{CachedJacobian, Differenced};

/// One output's value: its index in the outputs table, the member (0 for a global
/// output) and the value.
pub type Sample = (usize, usize, generated::OutputValue);

/// Every dynamic output at one instant.
pub struct Outputs {
    /// The coordinates, with every free coordinate's acceleration solved.
    pub q: Coords,
    /// Every dynamic output and every global scalar output, in the order of the outputs
    /// table (a family output once per member).
    pub samples: Vec<Sample>,
    /// The relative residual of the moving assembly's balance against the case
    /// ([`reactions::Balance::relative`]).
    pub balance: f64,
    /// The power of the joints' friction ([`Snapshot::friction_power`]).
    pub friction_power: f64,
    /// The power of the non-driving reactions ([`Snapshot::constraint_power`]).
    pub constraint_power: f64,
    /// The solves the friction's fixed point took.
    pub iterations: usize,
    /// `[source][k]`: each source's share of output `shares_of[k]`
    /// ([`System::outputs_with_shares`]); empty when none is asked for.
    pub shares: Vec<Vec<f64>>,
    /// The kinetic energy of the moving parts, ½q̇ᵀMq̇ from the generated
    /// generalized inertia, with the free coordinates' drive lines; J. `None` for a
    /// run without free coordinates, whose drives supply whatever the motion needs.
    pub kinetic: Option<f64>,
    /// The power the drive lines' force laws put into the moving parts (the free
    /// shaft's torque times its speed), W; zero for prescribed coordinates, whose
    /// drives supply whatever the motion needs.
    pub drive_power: f64,
    /// The power the position controllers' drives (the ram) put in, W.
    pub control_power: f64,
}

/// Implementations of the model's runtime functions: the generated
/// [`RuntimeFunctions`] trait, so that a function the model renames or adds fails to
/// compile here rather than at a run. A clone shares the implementations (a run's
/// sampler evaluates them on its own thread).
#[derive(Clone)]
pub struct Externs(Arc<dyn RuntimeFunctions + Send + Sync>);

impl Externs {
    /// The runtime's own implementations: the port areas and the solid lands
    /// between ports, from the valve plate.
    pub fn for_model(p: &Params) -> Externs {
        Externs::new(Ports::new(
            Geometry {
                r2: p.R2,
                r3: p.R3,
                zeta_c: p.zeta_c,
                zeta_1: p.zeta_1,
                zeta_2: p.zeta_2,
                l45: p.L45,
                a45: p.A45,
                // The ports' orifice over the lands is the seed's leakage; with the
                // model's laminar gaps (`leakage_gaps`) a port over a land is sealed.
                h_leak: if p.leakage_gaps > 0.0 { 0.0 } else { p.h_leak },
            }
            .plate(),
        ))
    }

    /// Other implementations (a test's port areas, say).
    pub fn new(f: impl RuntimeFunctions + Send + Sync + 'static) -> Externs {
        Externs(Arc::new(f))
    }
}

/// The shaft angle as the integral of the speed, cached on a grid so that the
/// integrator can ask for it at any time in any order.
struct ShaftAngle {
    step: f64,
    /// `phi` at `k·step`.
    table: Vec<f64>,
}

/// Where one family member's states sit in the state vector.
#[derive(Clone, Copy, Debug)]
struct Member {
    system: usize,
    index: usize,
    offset: usize,
}

/// The coordinates and runtime-function values at one time.
#[derive(Clone)]
pub struct AtTime {
    t: f64,
    q: Coords,
    /// Whether every runtime function is evaluated, or only the hydraulics' own.
    full: bool,
    global: Vec<f64>,
    members: Vec<Vec<f64>>,
    /// The rates' prelude and each member's stage of its rates
    /// ([`FamilySystem::member_rates`]), filled by the first evaluation of the rates
    /// at this time: every later iterate reads them.
    rates: RefCell<RatesInstant>,
}

/// What the rates read that stays the same for every iterate at one time, refilled
/// in place at each new time.
#[derive(Clone)]
struct RatesInstant {
    /// Whether the prelude and the stages are this time's.
    filled: bool,
    /// Every family's prelude of the rates.
    prelude: RatesPrelude,
    /// Each member's stage of its rates.
    members: Vec<RatesMember>,
}

/// Counts of what the integrator asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Evaluations of the rates ([`System::rhs`]), the finite differences of the free
    /// coordinates' Jacobian columns included.
    pub rhs_evals: usize,
    /// Jacobians assembled ([`System::jacobian`], or the integrator's, which
    /// `jacobian_times` caches), not the products with a cached one.
    pub jacobian_evals: usize,
    /// The reaction solves of the free coordinates' accelerations over every
    /// evaluation of the rates, one per iterate but the last
    /// ([`crate::physics::dynamics::accelerations`]).
    pub acceleration_iterates: usize,
}

/// The hydraulics and the free coordinates as one ODE system: the state vector's
/// layout, each coordinate's motion, and the caches the integrator's calls share.
pub struct System<'a> {
    /// The pump's parameters.
    pub p: &'a Params,
    /// Each coordinate, in the order of [`generated::COORDS`].
    pub coordinates: Vec<Coordinate<'a>>,
    externs: Externs,
    members: Vec<Member>,
    global: GlobalSystem,
    /// Where the global states start.
    pub global_offset: usize,
    /// Where the free coordinates' positions and rates start, after the global
    /// states: the hydraulic states are `..free_offset`.
    pub free_offset: usize,
    /// The length of the state vector: the hydraulic states, then each free coordinate's
    /// position and rate, then each controller's error integral and pressure.
    pub len: usize,
    angle: RefCell<ShaftAngle>,
    counters: RefCell<Counters>,
    /// The last Jacobian, with the time and state it was computed at.
    jacobian: RefCell<Option<CachedJacobian>>,
    /// The runtime-function values at the last time asked for: they depend on the
    /// coordinates alone, and the integrator asks at one time many times over.
    at_time: RefCell<Option<AtTime>>,
    /// Whether the joints' friction acts in the reaction solve.
    pub friction: bool,
    /// The tolerance the free coordinates' accelerations are solved to
    /// ([`crate::physics::dynamics::tolerance_for`]); the strictest unless set.
    pub tolerance: f64,
    /// The last reaction solutions, one per time: the friction's fixed point starts
    /// from the newest, or (the accelerations' at a new time) from the polynomial
    /// through them ([`Recent::start`]).
    recent_reactions: RefCell<Recent>,
    /// Why the last evaluation of the rates failed.
    failure: RefCell<Option<Error>>,
    /// A member's rates while the sums are added up: refilled at every
    /// right-hand side, whose allocations were a twentieth of its time.
    member_rates: RefCell<Vec<f64>>,
    /// What the free coordinates' accelerations refill at every evaluation.
    scratch: RefCell<MemberStages>,
    /// Each controlled coordinate's holding pressure at the start.
    biases: Vec<f64>,
    /// For each hydraulic state, whether the mechanics read it
    /// ([`FamilySystem::read_by_mechanics`]): the free coordinates' accelerations
    /// depend on no other.
    mechanical: Vec<bool>,
}

impl<'a> System<'a> {
    /// The system with the shaft speed and the yoke angle prescribed.
    pub fn new(
        p: &'a Params,
        speed: &'a Drive,
        yoke: &'a Drive,
        externs: Externs,
    ) -> Result<System<'a>, Error> {
        System::with_coordinates(
            p,
            vec![Coordinate::Rate(speed), Coordinate::Position(yoke)],
            externs,
        )
    }

    /// The system with each coordinate prescribed or free.
    pub fn with_coordinates(
        p: &'a Params,
        coordinates: Vec<Coordinate<'a>>,
        externs: Externs,
    ) -> Result<System<'a>, Error> {
        if coordinates.len() != N_COORDS {
            return Err(Error::Setting {
                message: format!(
                    "{} coordinates are given, but the model has {N_COORDS}",
                    coordinates.len()
                ),
            });
        }
        if coordinates
            .iter()
            .filter(|c| matches!(c, Coordinate::Rate(_)))
            .count()
            > 1
        {
            return Err(Error::Setting {
                message: "one coordinate at most is driven by its rate (the shaft, whose angle integrates its speed)".into(),
            });
        }
        for (k, c) in coordinates.iter().enumerate() {
            if matches!(c, Coordinate::Free(_)) && crate::physics::dynamics::drive_of(k).is_none() {
                return Err(Error::Setting {
                    message: format!(
                        "`{}` cannot move freely: no joint of the model `drives` it, so nothing applies its force",
                        generated::COORDS[k].name
                    ),
                });
            }
        }
        let global = GLOBAL_SYSTEM.ok_or_else(|| Error::Model {
            message: "the model declares no hydraulics (no `state`)".to_string(),
        })?;
        let mut members = Vec::new();
        let mut offset = 0;
        for (k, fs) in FAMILY_SYSTEMS.iter().enumerate() {
            for i in members_of(p, fs)? {
                members.push(Member {
                    system: k,
                    index: i,
                    offset,
                });
                offset += fs.states.len();
            }
        }
        let free_offset = offset + global.states.len();
        let n_free = coordinates
            .iter()
            .filter(|c| matches!(c, Coordinate::Free(_)))
            .count();
        let n_controllers = coordinates
            .iter()
            .filter(|c| c.controller().is_some())
            .count();
        let mut mechanical = Vec::with_capacity(free_offset);
        for m in &members {
            mechanical.extend_from_slice(FAMILY_SYSTEMS[m.system].read_by_mechanics);
        }
        mechanical.extend_from_slice(global.read_by_mechanics);
        let mut sys = System {
            p,
            mechanical,
            coordinates,
            externs,
            members,
            global,
            global_offset: offset,
            free_offset,
            len: free_offset + 2 * n_free + 2 * n_controllers,
            biases: vec![0.0; N_COORDS],
            angle: RefCell::new(ShaftAngle {
                step: 1e-3,
                table: vec![0.0],
            }),
            counters: RefCell::new(Counters::default()),
            jacobian: RefCell::new(None),
            at_time: RefCell::new(None),
            friction: true,
            tolerance: crate::physics::dynamics::ACCELERATION_TOLERANCE,
            recent_reactions: RefCell::new(Recent::default()),
            failure: RefCell::new(None),
            member_rates: RefCell::new(Vec::new()),
            scratch: RefCell::new(MemberStages::default()),
        };
        sys.biases = sys.holding_pressures()?;
        Ok(sys)
    }

    /// For each controlled coordinate, the pressure that holds it still at the
    /// start (its generalized force with no acceleration, through its drive).
    fn holding_pressures(&self) -> Result<Vec<f64>, Error> {
        let mut out = vec![0.0; N_COORDS];
        if self.controllers().next().is_none() {
            return Ok(out);
        }
        let x = self.initial_without_controllers();
        let at = self.at_full(0.0, &x);
        let sums = self.sums(&at, &x, |_, _| {});
        let s = self.snapshot(&at, &x, &sums)?;
        let lam = s.solve().map_err(|e| reactions_failed(&at, e))?;
        let g = s.generalized(&lam).force;
        let factors = generated::DRIVE_FACTORS.map(|f| f(self.p, &at.q));
        for (k, _, c) in self.controllers() {
            let d = crate::physics::dynamics::drive_of(k)
                .expect("checked: a free coordinate has a drive");
            let gk = factors.map_or(0.0, |f| f[d][k]);
            out[k] = g[k] / (gk * c.area);
            if !out[k].is_finite() {
                return Err(Error::Setting {
                    message: format!(
                        "the controller of `{}` cannot hold it at the start: its drive does not move it there",
                        generated::COORDS[k].name
                    ),
                });
            }
        }
        Ok(out)
    }

    /// The controlled coordinates, each with the position of its two controller
    /// states (the error's integral, the lagged pressure) and its controller.
    pub fn controllers(&self) -> impl Iterator<Item = (usize, usize, &Controller<'a>)> + '_ {
        let first = self.free_offset + 2 * self.free().count();
        self.coordinates
            .iter()
            .enumerate()
            .filter_map(|(k, c)| Some((k, c.controller()?)))
            .enumerate()
            .map(move |(n, (k, c))| (k, first + 2 * n, c))
    }

    /// The force of each free coordinate's drive at `(t, x)` with coordinates `q`.
    fn drive_forces(&self, t: f64, x: &[f64], q: &Coords) -> [f64; N_COORDS] {
        let mut out = [0.0; N_COORDS];
        for (k, c) in self.coordinates.iter().enumerate() {
            if let Coordinate::Free(crate::physics::dynamics::Free {
                force: Forcing::Law(law),
                ..
            }) = c
            {
                out[k] = law(t, q);
            }
        }
        for (k, at, c) in self.controllers() {
            out[k] = x[at + 1] * c.area;
        }
        out
    }

    /// Forgets the recent reaction solutions, so that the next solve's friction starts
    /// afresh: a sampler does at each batch, whichever batch it took before.
    pub fn forget_reactions(&self) {
        self.recent_reactions.borrow_mut().clear();
    }

    /// For each hydraulic state, in state-vector order, whether the mechanics read it
    /// ([`FamilySystem::read_by_mechanics`]).
    pub fn mechanical(&self) -> &[bool] {
        &self.mechanical
    }

    /// The runtime functions this system evaluates.
    pub fn externs(&self) -> &Externs {
        &self.externs
    }

    /// What the integrator has asked for so far, over every run on this system.
    pub fn counters(&self) -> Counters {
        *self.counters.borrow()
    }

    /// The free coordinates, with the position of each one's position in the state.
    pub fn free(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.coordinates
            .iter()
            .enumerate()
            .filter(|(_, c)| matches!(c, Coordinate::Free(_)))
            .enumerate()
            .map(|(f, (k, _))| (k, self.free_offset + 2 * f))
    }

    /// The coordinates at `(t, x)`: a prescribed one from its drive (a rate drive
    /// integrated from 0), a free one's position and rate from the state,
    /// with its acceleration left at zero ([`System::accelerated`] solves it).
    pub fn coords(&self, t: f64, x: &[f64]) -> Coords {
        let mut values = [[0.0; 3]; N_COORDS];
        for (k, c) in self.coordinates.iter().enumerate() {
            match c {
                Coordinate::Position(d) => {
                    let j = d.at(t);
                    values[k] = [j.v, j.d1, j.d2];
                }
                Coordinate::Rate(d) => {
                    let j = d.at(t);
                    values[k] = [self.angle(d, t), j.v, j.d1];
                }
                Coordinate::Free(_) => {}
            }
        }
        for (k, at) in self.free() {
            values[k] = [x[at], x[at + 1], 0.0];
        }
        Coords::from_values(&values)
    }

    /// The integral of `rate` from 0 to `t` (one coordinate at most is driven by
    /// its rate: the shaft).
    fn angle(&self, rate: &Drive, t: f64) -> f64 {
        // A time far past the table's end, such as an integrator's first trial step
        // on a system nearly at rest, is integrated from that end rather than
        // tabulated: the table would take the memory of every step up to it.
        const AHEAD: usize = 1 << 16;
        let mut a = self.angle.borrow_mut();
        let k = (t / a.step).floor().max(0.0) as usize;
        let end = a.table.len() - 1;
        if k > end + AHEAD {
            return a.table[end] + rate.integral(end as f64 * a.step, t);
        }
        while a.table.len() <= k {
            let j = a.table.len();
            let next = a.table[j - 1] + rate.integral((j - 1) as f64 * a.step, j as f64 * a.step);
            a.table.push(next);
        }
        a.table[k] + rate.integral(k as f64 * a.step, t)
    }

    fn family(&self, m: &Member) -> &'static FamilySystem {
        &FAMILY_SYSTEMS[m.system]
    }

    /// The values of runtime functions `funcs` at their arguments, into `out`; a slot
    /// that `wanted` leaves out is NaN, so that a read of it cannot pass unnoticed.
    fn extern_values(
        &self,
        funcs: &[usize],
        args: &[f64],
        wanted: Option<&[bool]>,
        out: &mut Vec<f64>,
    ) {
        out.clear();
        let mut at = 0;
        for (k, &f) in funcs.iter().enumerate() {
            let n = EXTERNS[f].args.len();
            out.push(if wanted.is_none_or(|w| w[k]) {
                self.externs.0.call(f, &args[at..at + n])
            } else {
                f64::NAN
            });
            at += n;
        }
    }

    /// The global runtime values into `out`, `args` a scratch buffer.
    fn global_externs(&self, q: &Coords, full: bool, args: &mut Vec<f64>, out: &mut Vec<f64>) {
        let g = &self.global;
        args.resize(g.externs.iter().map(|&f| EXTERNS[f].args.len()).sum(), 0.0);
        (g.extern_args)(self.p, q, args);
        self.extern_values(g.externs, args, (!full).then_some(g.for_rates), out);
    }

    /// Member `m`'s runtime values into `out`, `args` a scratch buffer.
    fn member_externs(
        &self,
        q: &Coords,
        m: &Member,
        full: bool,
        args: &mut Vec<f64>,
        out: &mut Vec<f64>,
    ) {
        let fs = self.family(m);
        args.resize(fs.externs.iter().map(|&f| EXTERNS[f].args.len()).sum(), 0.0);
        (fs.extern_args)(self.p, q, m.index, args);
        self.extern_values(fs.externs, args, (!full).then_some(fs.for_rates), out);
    }

    /// The coordinates and the runtime-function values the hydraulics read at
    /// `(t, x)`, from the cache when the time and the coordinates are the last ones
    /// asked for (without free coordinates, the time alone).
    fn at(&self, t: f64, x: &[f64]) -> Ref<'_, AtTime> {
        self.at_with(t, x, false)
    }

    /// As [`System::at`], with every runtime function: outputs and loads read the
    /// ones the hydraulics do not (the lands between ports).
    fn at_full(&self, t: f64, x: &[f64]) -> Ref<'_, AtTime> {
        self.at_with(t, x, true)
    }

    /// The cached values, borrowed: a caller that evaluates the rates again (the
    /// free coordinates' differences) lets go of them first.
    fn at_with(&self, t: f64, x: &[f64], full: bool) -> Ref<'_, AtTime> {
        // Without free coordinates the coordinates are the drives' at `t`: every
        // iterate at one time reads them from the cache without evaluating the drives.
        let prescribed = self.free().next().is_none();
        let same = |a: &AtTime| a.t == t && (a.full || !full);
        if prescribed && matches!(&*self.at_time.borrow(), Some(a) if same(a)) {
            return Ref::map(self.at_time.borrow(), |a| a.as_ref().expect("just checked"));
        }
        let q = self.coords(t, x);
        let hit = matches!(
            &*self.at_time.borrow(),
            Some(a) if same(a) && a.q == q
        );
        if !hit {
            // Refilled in place: the integrator asks at a new time at every step.
            let mut slot = self.at_time.borrow_mut();
            let a = slot.get_or_insert_with(|| AtTime {
                t,
                q,
                full,
                global: Vec::new(),
                members: vec![Vec::new(); self.members.len()],
                rates: RefCell::new(RatesInstant {
                    filled: false,
                    prelude: RatesPrelude::UNSET,
                    members: vec![RatesMember::UNSET; self.members.len()],
                }),
            });
            (a.t, a.q, a.full) = (t, q, full);
            let mut args = Vec::new();
            self.global_externs(&q, full, &mut args, &mut a.global);
            for (m, out) in self.members.iter().zip(&mut a.members) {
                self.member_externs(&q, m, full, &mut args, out);
            }
            a.rates.get_mut().filled = false;
        }
        Ref::map(self.at_time.borrow(), |a| a.as_ref().expect("just filled"))
    }

    /// The states at t = 0: the free coordinates' from their start, a controller's
    /// integral at zero and its pressure at the holding pressure.
    pub fn initial(&self) -> Vec<f64> {
        let mut x = self.initial_without_controllers();
        for (k, at, _) in self.controllers() {
            x[at] = 0.0;
            x[at + 1] = self.biases[k];
        }
        x
    }

    fn initial_without_controllers(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.len];
        for (k, at) in self.free() {
            if let Coordinate::Free(f) = &self.coordinates[k] {
                x[at] = f.start[0];
                x[at + 1] = f.start[1];
            }
        }
        let q = self.coords(0.0, &x);
        let (mut args, mut ug, mut uf) = (Vec::new(), Vec::new(), Vec::new());
        self.global_externs(&q, false, &mut args, &mut ug);
        for m in &self.members {
            let fs = self.family(m);
            self.member_externs(&q, m, false, &mut args, &mut uf);
            let v = Vars {
                ext_own: &uf,
                ext_global: &ug,
                ..Vars::EMPTY
            };
            (fs.init)(
                self.p,
                &q,
                &v,
                m.index,
                &mut x[m.offset..m.offset + fs.states.len()],
            );
        }
        let v = Vars {
            ext_global: &ug,
            ..Vars::EMPTY
        };
        (self.global.init)(self.p, &q, &v, &mut x[self.global_offset..self.free_offset]);
        x
    }

    /// Every family's prelude of one group (`pick` chooses it from the family's
    /// table) into `out`: what the members share at this instant, computed once for
    /// all.
    fn prelude<T>(
        &self,
        q: &Coords,
        xg: &[f64],
        ug: &[f64],
        pick: impl Fn(&FamilySystem) -> PreludeFn<T>,
        out: &mut T,
    ) {
        let v = Vars {
            global: xg,
            ext_global: ug,
            ..Vars::EMPTY
        };
        for fs in &FAMILY_SYSTEMS {
            pick(fs)(self.p, q, &v, out);
        }
    }

    /// Evaluates every member at `(t, x)`: the callback receives each member with its
    /// rates, and the family sums are returned.
    fn sums(&self, at: &AtTime, x: &[f64], mut each: impl FnMut(&Member, &[f64])) -> Vec<f64> {
        let (q, ug) = (&at.q, at.global.as_slice());
        let xg = &x[self.global_offset..self.free_offset];
        let mut sums = vec![0.0; self.global.n_sums];
        let mut instant = at.rates.borrow_mut();
        // The prelude and the member stages read no state: the same for every
        // iterate at this time.
        if !instant.filled {
            let RatesInstant {
                filled,
                prelude,
                members,
            } = &mut *instant;
            *prelude = RatesPrelude::UNSET;
            self.prelude(q, xg, ug, |fs| fs.prelude_rates, prelude);
            let mut v = Vars {
                global: xg,
                ext_global: ug,
                rates_prelude: prelude,
                ..Vars::EMPTY
            };
            for ((m, uf), stage) in self.members.iter().zip(&at.members).zip(members) {
                v.ext_own = uf;
                *stage = RatesMember::UNSET;
                (self.family(m).member_rates)(self.p, q, &v, m.index, stage);
            }
            *filled = true;
        }
        let (prelude, stages) = (&instant.prelude, &instant.members);
        // What the members share that reads the global states, at every iterate.
        let mut states = RatesStates::UNSET;
        let v = Vars {
            global: xg,
            ext_global: ug,
            rates_prelude: prelude,
            ..Vars::EMPTY
        };
        for fs in &FAMILY_SYSTEMS {
            (fs.states_rates)(self.p, q, &v, &mut states);
        }
        let mut rates = self.member_rates.borrow_mut();
        // Built once, each member's fields set in turn: a `Vars` is twenty-two
        // fields, and building one per member and call was a third of what the rates
        // execute outside the generated functions.
        let mut v = Vars {
            rates_states: &states,
            ..v
        };
        for ((m, uf), stage) in self.members.iter().zip(&at.members).zip(stages) {
            let fs = self.family(m);
            v.own = &x[m.offset..m.offset + fs.states.len()];
            v.ext_own = uf;
            v.rates_member = stage;
            rates.resize(fs.states.len(), 0.0);
            (fs.rates)(self.p, q, &v, m.index, &mut rates, &mut sums);
            each(m, &rates);
        }
        sums
    }

    /// The time derivative of the state. A free coordinate whose acceleration
    /// cannot be solved makes its rates NaN, which stops the integrator at that
    /// time and state; [`System::take_failure`] says why.
    pub fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.rates(t, x, dx, None);
    }

    /// As [`System::rhs`]; with `from`, the accelerations are those of a fixed
    /// number of iterates from its reactions ([`System::accelerated_from`]).
    fn rates(&self, t: f64, x: &[f64], dx: &mut [f64], from: Option<Differenced>) {
        self.counters.borrow_mut().rhs_evals += 1;
        // Free coordinates' accelerations read the loads, which read every runtime
        // function.
        let at = self.at_with(t, x, self.free_offset < self.len);
        let sums = self.sums(&at, x, |m, rates| {
            dx[m.offset..m.offset + rates.len()].copy_from_slice(rates);
        });
        let q = at.q;
        let v = Vars {
            global: &x[self.global_offset..self.free_offset],
            ext_global: &at.global,
            sums: &sums,
            ..Vars::EMPTY
        };
        (self.global.rates)(
            self.p,
            &q,
            &v,
            &mut dx[self.global_offset..self.free_offset],
        );
        if self.free_offset == self.len {
            return;
        }
        let q = match self.accelerated_from(&at, x, &sums, from) {
            Ok(q) => q,
            Err(e) => {
                // The first failure is the cause; later ones follow from it.
                self.failure.borrow_mut().get_or_insert(e);
                dx[self.free_offset..].fill(f64::NAN);
                return;
            }
        };
        let values = q.values();
        for (k, at) in self.free() {
            dx[at] = values[k][1];
            dx[at + 1] = values[k][2];
        }
        for (k, at, c) in self.controllers() {
            let (target, error) = c.command(t, q.phi[1], values[k], x[at], self.biases[k]);
            dx[at] = error;
            dx[at + 1] = (target - x[at + 1]) / c.lag;
        }
    }

    /// The coordinates at `at` with every free coordinate's acceleration solved.
    ///
    /// # Errors
    /// The reaction solve fails, or the accelerations do not converge.
    pub fn accelerated(&self, at: &AtTime, x: &[f64], sums: &[f64]) -> Result<Coords, Error> {
        self.accelerated_from(at, x, sums, None)
    }

    /// As [`System::accelerated`], started from the recent evaluations' reactions
    /// (drawn through them at a new time, [`Recent::start`]) and converged to
    /// [`System::tolerance`]; or, with `from` (a converged solution's
    /// reactions near `x`, and what of the base evaluation's members' motions and
    /// stages to keep or take), two solves of the equations of motion with a
    /// reaction solve between them ([`Until::Solves`]), for the Jacobian's
    /// differences, which leave the last evaluation's reactions as they were.
    fn accelerated_from(
        &self,
        at: &AtTime,
        x: &[f64],
        sums: &[f64],
        from: Option<Differenced>,
    ) -> Result<Coords, Error> {
        if self.free_offset == self.len {
            return Ok(at.q);
        }
        let snapshot = self.snapshot(at, x, sums)?;
        let forces = self.drive_forces(at.t, x, &at.q);
        // Borrowed, not copied here: the solve copies its start once.
        let mut recent = self.recent_reactions.borrow_mut();
        let differenced = from.is_some();
        let (start, until, reuse) = match from {
            Some(d) => (Some(d.from), Until::Solves(2), d.reuse),
            None => (
                recent.start(at.t),
                Until::Converged(self.tolerance),
                Reuse::Compute,
            ),
        };
        let (q, lam, solves) = accelerations(
            &snapshot,
            &self.coordinates,
            &forces,
            start,
            until,
            reuse,
            &mut self.scratch.borrow_mut(),
        )
        .map_err(|e| reactions_failed(at, e))?;
        drop(recent);
        self.counters.borrow_mut().acceleration_iterates += solves;
        if !differenced {
            self.recent_reactions.borrow_mut().keep(at.t, lam);
        }
        Ok(q)
    }

    /// Why the last evaluation of the rates failed, if it did.
    pub fn take_failure(&self) -> Option<Error> {
        self.failure.borrow_mut().take()
    }

    /// The reaction solve's inputs at `(t, x)`: every member of a family with
    /// hydraulics or reactions, with its states and runtime values.
    pub fn snapshot<'s>(
        &'s self,
        at: &'s AtTime,
        x: &'s [f64],
        sums: &'s [f64],
    ) -> Result<Snapshot<'s>, Error> {
        let mut all: Vec<reactions::Member> = self
            .members
            .iter()
            .enumerate()
            .map(|(mi, m)| {
                let fs = self.family(m);
                reactions::Member {
                    family: fs.family,
                    index: m.index,
                    own: &x[m.offset..m.offset + fs.states.len()],
                    ext_own: &at.members[mi],
                }
            })
            .collect();
        for fr in &FAMILY_REACTIONS {
            if FAMILY_SYSTEMS.iter().any(|fs| fs.family == fr.family) {
                continue;
            }
            for i in members(self.p, fr.family)? {
                all.push(reactions::Member {
                    family: fr.family,
                    index: i,
                    own: &[],
                    ext_own: &[],
                });
            }
        }
        Ok(Snapshot {
            p: self.p,
            q: at.q,
            members: all,
            global: &x[self.global_offset..self.free_offset],
            ext_global: &at.global,
            sums,
            friction: self.friction,
        })
    }

    /// The coordinates, every runtime value and the sums at `(t, x)`.
    pub fn instant(&self, t: f64, x: &[f64]) -> Result<(AtTime, Vec<f64>), Error> {
        let mut at = self.at_full(t, x).clone();
        let sums = self.sums(&at, x, |_, _| {});
        at.q = self.accelerated(&at, x, &sums)?;
        Ok((at, sums))
    }

    /// Every reaction component at `(t, x)`.
    pub fn reactions(&self, t: f64, x: &[f64]) -> Result<Solved, Error> {
        let (at, sums) = self.instant(t, x)?;
        let snapshot = self.snapshot(&at, x, &sums)?;
        self.solve_reactions(&at, &snapshot, &snapshot.stages())
    }

    /// The reactions of `snapshot` (at `at`), started from the last solve's friction.
    fn solve_reactions(
        &self,
        at: &AtTime,
        snapshot: &Snapshot,
        stages: &reactions::Stages,
    ) -> Result<Solved, Error> {
        let recent = self.recent_reactions.borrow();
        let solved = snapshot.solve_staged(recent.last(), stages);
        drop(recent);
        if let Ok(s) = &solved {
            self.recent_reactions.borrow_mut().keep(at.t, s.clone());
        }
        solved.map_err(|e| reactions_failed(at, e))
    }

    /// Every dynamic output and every global scalar output at `(t, x)`, with the
    /// coordinates, in the order of the outputs table (a family output once per
    /// member).
    pub fn outputs(&self, t: f64, x: &[f64]) -> Result<Outputs, Error> {
        self.outputs_with_shares(t, x, &[])
    }

    /// As [`System::outputs`], with each source's share ([`Snapshot::each_share`]) of
    /// the global scalar outputs `shares_of` (indices into [`generated::OUTPUTS`]) in
    /// [`Outputs::shares`]. The outputs must be linear in the reactions (a case
    /// force, say) for the shares to add up to the output.
    ///
    /// # Errors
    /// As [`System::outputs`].
    pub fn outputs_with_shares(
        &self,
        t: f64,
        x: &[f64],
        shares_of: &[usize],
    ) -> Result<Outputs, Error> {
        let (at, sums) = self.instant(t, x)?;
        let (q, ug) = (at.q, at.global.clone());
        let xg = &x[self.global_offset..self.free_offset];
        // One snapshot and one set of stages for the solve and the sources' shares.
        let snapshot = self.snapshot(&at, x, &sums)?;
        let stages = snapshot.stages();
        let lam = self.solve_reactions(&at, &snapshot, &stages)?;
        let global_output = |o: usize, lam: &Solved, sources: &[f64]| {
            let v = Vars {
                global: xg,
                ext_global: &ug,
                sums: &sums,
                lam_global: &lam.global,
                lam_sums: &lam.sums,
                sources,
                ..Vars::EMPTY
            };
            (generated::OUTPUTS[o].eval)(self.p, &q, &v, 0)
        };
        let mut shares = Vec::new();
        if !shares_of.is_empty() {
            snapshot
                .each_share(&lam, &stages, |_, weights, share| {
                    shares.push(
                        shares_of
                            .iter()
                            .map(|&o| match global_output(o, share, weights) {
                                generated::OutputValue::Scalar(x) => x,
                                _ => f64::NAN,
                            })
                            .collect(),
                    );
                })
                .map_err(|e| reactions_failed(&at, e.into()))?;
        }
        // Only a free run's energy balance reads the kinetic energy, and its inertia
        // costs a tenth of a sample.
        let kinetic = (self.free_offset < self.len).then(|| {
            let inertia = snapshot.generalized_inertia(&snapshot.dynamics_stages(stages.motions()));
            let values = q.values();
            let mut kinetic = 0.0;
            for (k, row) in inertia.iter().enumerate() {
                for (l, m) in row.iter().enumerate() {
                    kinetic += 0.5 * values[k][1] * m * values[l][1];
                }
                if let Coordinate::Free(f) = &self.coordinates[k] {
                    kinetic += 0.5 * f.inertia * values[k][1] * values[k][1];
                }
            }
            kinetic
        });
        let (drive_power, control_power) = self.drive_powers(t, x, &q);
        let checks = snapshot.checks(&lam, stages.motions());
        let mut out = Vec::new();
        let externs = &at.members;
        for (k, info) in generated::OUTPUTS
            .iter()
            .enumerate()
            .filter(|(_, o)| o.dynamic || o.family.is_none())
        {
            match info.family {
                Some(f) => {
                    for (mi, m) in self.members.iter().enumerate() {
                        let fs = self.family(m);
                        if fs.family != f {
                            continue;
                        }
                        let own = &x[m.offset..m.offset + fs.states.len()];
                        let lam_own = lam
                            .family
                            .iter()
                            .find(|(fam, i, _)| *fam == f && *i == m.index)
                            .map_or(&[][..], |(_, _, l)| l.as_slice());
                        let v = Vars {
                            own,
                            global: xg,
                            ext_own: &externs[mi],
                            ext_global: &ug,
                            lam_own,
                            ..Vars::EMPTY
                        };
                        out.push((k, m.index, (info.eval)(self.p, &q, &v, m.index)));
                    }
                }
                None => {
                    // A global kinematic output is a column too, if it is a number
                    // (the ram's travel, the film's power).
                    let value = global_output(k, &lam, Vars::EMPTY.sources);
                    if info.dynamic || matches!(value, generated::OutputValue::Scalar(_)) {
                        out.push((k, 0, value));
                    }
                }
            }
        }
        Ok(Outputs {
            q,
            samples: out,
            balance: checks.balance.relative(),
            friction_power: checks.friction_power,
            constraint_power: checks.constraint_power,
            iterations: lam.iterations,
            shares,
            kinetic,
            drive_power,
            control_power,
        })
    }

    /// The power the free coordinates' force laws and, apart, their controllers put
    /// into the moving parts at `(t, x)` with the coordinates `q`: each drive's force
    /// times its partial velocities against the rates.
    fn drive_powers(&self, t: f64, x: &[f64], q: &Coords) -> (f64, f64) {
        let Some(factors) = generated::DRIVE_FACTORS.map(|f| f(self.p, q)) else {
            return (0.0, 0.0);
        };
        let forces = self.drive_forces(t, x, q);
        let values = q.values();
        let (mut laws, mut controllers) = (0.0, 0.0);
        for (l, c) in self.coordinates.iter().enumerate() {
            let (Coordinate::Free(free), Some(d)) = (c, crate::physics::dynamics::drive_of(l))
            else {
                continue;
            };
            let rate: f64 = (0..N_COORDS).map(|k| factors[d][k] * values[k][1]).sum();
            match free.force {
                Forcing::Law(_) => laws += forces[l] * rate,
                Forcing::Controller(_) => controllers += forces[l] * rate,
            }
        }
        (laws, controllers)
    }
}

fn reactions_failed(at: &AtTime, source: reactions::Failure) -> Error {
    Error::Reactions(Box::new(ReactionsFailed {
        time: at.t,
        state: crate::model::params::describe(&at.q, None),
        source,
    }))
}

fn members_of(p: &Params, fs: &FamilySystem) -> Result<std::ops::RangeInclusive<usize>, Error> {
    members(p, fs.family)
}
