//! Free coordinates: the generated generalized forces and inertia
//! ([`generated::GENERALIZED`]) summed over their scopes and a family's members, and
//! the drives' generalized forces ([`generated::DRIVES`]).
//!
//! The drives must supply `G(q, q̇, q̈)` per coordinate. For a prescribed
//! coordinate that is the drive's reaction (times its partial velocity); for a free
//! one the drive's force is given, and `M q̈ = Q − G(q̈ = 0)` gives the acceleration
//! ([`accelerations`]).

use crate::model::drive::Drive;
use crate::physics::reactions::{Changed, FRICTION_TOLERANCE, Failure, Motions, Snapshot, Solved};
use generated::{
    Coords, DRIVE_FACTORS, DRIVES, DynamicsMember, DynamicsPrelude, GENERALIZED, GlobalMotion,
    N_COORDS, NON_IDEAL, ReactionsMotion, Vars,
};

/// How a coordinate moves.
#[derive(Clone)]
pub enum Coordinate<'a> {
    /// Its position is given in time (the yoke angle); its drive's force is a
    /// reaction.
    Position(&'a Drive),
    /// Its rate is given in time and its position integrates it from 0 (the shaft).
    Rate(&'a Drive),
    /// Its drive's force is given, and it moves as the equations of motion say.
    Free(Free<'a>),
}

impl<'a> Coordinate<'a> {
    /// The controller that holds this coordinate, if one does.
    pub fn controller(&self) -> Option<&Controller<'a>> {
        match self {
            Coordinate::Free(Free {
                force: Forcing::Controller(c),
                ..
            }) => Some(c),
            _ => None,
        }
    }
}

/// A drive force as a function of time and the coordinates.
/// Shared, so that a run's sampler, on its own thread, holds the same law.
pub type ForceLaw<'a> = std::sync::Arc<dyn Fn(f64, &Coords) -> f64 + Send + Sync + 'a>;

/// What moves a free coordinate's drive.
#[derive(Clone)]
pub enum Forcing<'a> {
    /// The force of the coordinate's drive (its joint in [`DRIVES`]: N·m for the
    /// shaft's torque, N for the ram's force) at `t` and the coordinates.
    Law(ForceLaw<'a>),
    /// A position controller's pressure on an area ([`Controller`]).
    Controller(Controller<'a>),
}

/// A position controller: a PID on the coordinate's error from its command sets a
/// pressure, which reaches the drive (the ram) through a first-order valve lag and
/// acts on `area`. Its states are the error's integral and the lagged pressure.
///
/// The rate term is needed: on the yoke's inertia a pressure is a force on a double
/// integrator, and a PI alone leaves the loop without damping.
#[derive(Clone)]
pub struct Controller<'a> {
    /// The commanded position (rad, by the drive's scale).
    pub command: &'a Drive,
    /// Proportional gain, Pa per rad of error.
    pub kp: f64,
    /// Integral gain, Pa per rad·s of the error's integral.
    pub ki: f64,
    /// Derivative gain, Pa·s per rad of the error's rate.
    pub kd: f64,
    /// The valve's time constant, s.
    pub lag: f64,
    /// The area the pressure acts on, m².
    pub area: f64,
    /// The supply pressure, the most the valve can command (its least is the tank's,
    /// 0), Pa.
    pub p_max: f64,
}

impl Controller<'_> {
    /// The pressure the valve is commanded at `t` and shaft speed `w` with the
    /// coordinate at `(q, q̇)` and the error's integral `integral`, from `bias` (the
    /// pressure that holds the start), within the valve's range; and the error's rate
    /// of integration, zero while the command is held at a limit the error pushes it
    /// beyond (so that the integral does not wind up).
    pub fn command(&self, t: f64, w: f64, q: [f64; 3], integral: f64, bias: f64) -> (f64, f64) {
        let c = self.command.at_speed(t, w);
        let error = c.v - q[0];
        let wanted = bias + self.kp * error + self.ki * integral + self.kd * (c.d1 - q[1]);
        let held = (wanted > self.p_max && error * self.ki > 0.0)
            || (wanted < 0.0 && error * self.ki < 0.0);
        (
            wanted.clamp(0.0, self.p_max),
            if held { 0.0 } else { error },
        )
    }
}

/// A free coordinate's drive and start.
#[derive(Clone)]
pub struct Free<'a> {
    /// What drives it: a force law or a position controller.
    pub force: Forcing<'a>,
    /// An inertia that moves with the coordinate besides the pump's own, added to
    /// the generalized inertia's diagonal: for the shaft, the drive line reflected to
    /// it (kg·m²).
    pub inertia: f64,
    /// Position and rate at t = 0.
    pub start: [f64; 2],
}

/// The accelerations converge when what is left of an iterate's change of them
/// (`remaining`) is within a tolerance, relative to the largest of them and of each
/// generalized force over its inertia (or absolutely, in rad/s², below 1), and what is
/// left of their friction's last change likewise
/// ([`crate::physics::reactions::FRICTION_TOLERANCE`]'s measure): this one at the
/// strictest.
pub const ACCELERATION_TOLERANCE: f64 = 1e-10;

/// The tolerance of the accelerations under an integrator of relative tolerance
/// `rtol`: a hundredth of it, where their error is lost in the integrator's, between
/// [`ACCELERATION_TOLERANCE`] (a reference run's) and 1e-8, so that the Jacobian's
/// differences of the rates (steps of 1e-7 of a state) keep their digits. At the
/// default rtol of 1e-6 an evaluation takes about one iterate fewer than at 1e-10,
/// each a reaction solve.
pub fn tolerance_for(rtol: f64) -> f64 {
    (1e-2 * rtol).clamp(ACCELERATION_TOLERANCE, 1e-8)
}

/// The most reaction solves the accelerations may take.
pub const ACCELERATION_ITERATIONS: usize = 30;

/// Where [`accelerations`] stops iterating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Until {
    /// Once an iterate changes the accelerations and their friction by at most this
    /// ([`tolerance_for`]), relative.
    Converged(f64),
    /// After this many solves of the equations of motion, a reaction solve between
    /// each two, however much the last one changed. From a converged solution's
    /// reactions this is a smooth map of the state near it, whose differences give
    /// the Jacobian: the converged solution's differences would carry the iterates'
    /// error, up to the tolerance, into each quotient.
    Solves(usize),
}

/// The members' reaction motions and stages of the generalized forces at one
/// evaluation of the accelerations (some 36 kB with the pump's nine members), which
/// read its positions and velocities, global states and each member's own: the
/// scratch every evaluation refills in place (a fresh vector for each, filled with
/// placeholders first, cost as much again), and the copy a Jacobian's base keeps for
/// the evaluations whose state differs in one member's states alone (a cylinder's
/// pressure), which compute that member's and take the others', or in none of these
/// (a controller's states), which take them all.
#[derive(Clone, Default)]
pub struct MemberStages {
    /// In the order of the snapshot's family members ([`Snapshot::motions`]).
    motions: Motions,
    /// In the order of the snapshot's members.
    members: Vec<DynamicsMember>,
}

/// Where an evaluation of the accelerations gets its members' motions and stages.
pub enum Reuse<'k> {
    /// It computes them.
    Compute,
    /// It computes them and keeps them here.
    Keep(&'k mut Option<MemberStages>),
    /// It computes member `(family, index)`'s (if one is named) and takes every
    /// other's from an evaluation at the same time, positions, velocities and
    /// global states, whose state differs in that member's states alone (or in no
    /// member's).
    Members(&'k MemberStages, Changed),
}

/// The drive of each coordinate, if it has one.
pub fn drive_of(coord: usize) -> Option<usize> {
    DRIVES.iter().position(|d| d.coord == coord)
}

/// Every free coordinate's acceleration at the snapshot (whose free accelerations
/// are a first guess), under its drive's force `forces[k]`, and the reactions there.
/// The generalized forces are linear in the accelerations for given friction and
/// reactions of the moving constraints ([`generated::NON_IDEAL`]), so each iterate
/// solves for the accelerations exactly and a reaction solve updates those; without
/// friction and moving constraints one iterate is exact. They have converged when
/// what is left of an iterate's change of the accelerations is within the tolerance,
/// and what is left of the friction's change at the reaction solve before it
/// likewise (`remaining`, at the rate the friction's changes fall): the reactions
/// that gave these accelerations are then the solution, and the iterate solves no
/// reactions again.
/// A prescribed coordinate's drive force is solved alongside. The members'
/// motions and stages are computed, kept or taken from a kept evaluation as
/// `reuse` says, and refilled in `scratch`. Returns the coordinates, the reactions
/// and the reaction solves taken.
///
/// # Errors
/// A reaction block's pivot vanishes, the equations of motion are singular, or the
/// iterates do not converge ([`Until::Converged`]).
pub fn accelerations(
    s: &Snapshot,
    coordinates: &[Coordinate],
    forces: &[f64; N_COORDS],
    start: Option<&Solved>,
    until: Until,
    reuse: Reuse,
    scratch: &mut MemberStages,
) -> Result<(Coords, Solved, usize), Failure> {
    let mut values = s.q.values();
    let needs_reactions = s.friction || !NON_IDEAL.is_empty();
    // Nearby instants' reactions (the caller's start: the recent evaluations') are a
    // close first guess of the friction and the moving constraints; without one,
    // solve at the guess.
    // The members' motions read no acceleration: one evaluation serves the
    // generalized forces and the reaction solve of every iterate.
    let MemberStages { motions, members } = scratch;
    let kept = match &reuse {
        Reuse::Members(kept, changed) => Some((*kept, *changed)),
        Reuse::Compute | Reuse::Keep(_) => None,
    };
    s.motions_into(motions, kept.map(|(k, changed)| (&k.motions, changed)));
    let motions = &*motions;
    let stages = s.dynamics_stages_from(
        motions,
        kept.map(|(k, changed)| (k.members.as_slice(), changed)),
        std::mem::take(members),
    );
    if let Reuse::Keep(out) = reuse {
        *out = Some(MemberStages {
            motions: motions.clone(),
            members: stages.members.clone(),
        });
    }
    // The generalized forces' parts (their rest, inertia and slots' coefficients)
    // and the drives' partial velocities depend on the positions and velocities
    // alone: one evaluation serves every iterate.
    let affine = s.affine(&stages);
    *members = stages.members;
    let mut lam = match (needs_reactions, start) {
        (false, _) => Solved::default(),
        (true, Some(last)) => last.clone(),
        (true, None) => s.solve()?,
    };
    let mut change = f64::INFINITY;
    // Whether what is left of the friction's error after the last reaction solve is
    // within the tolerance.
    let mut settled = false;
    // The friction's last change (relative to its scale), and the rate at which its
    // changes fall once two are known.
    let mut last_friction: Option<f64> = None;
    let mut rate: Option<f64> = None;
    let factors = DRIVE_FACTORS.map(|f| f(s.p, &s.q));
    // The snapshot at each iterate's accelerations, and its reaction stages.
    let mut moved = s.clone();
    let mut staged = None;
    for iterate in 1..=ACCELERATION_ITERATIONS {
        let g = Generalized {
            force: affine.force(&Coords::from_values(&values), &lam),
            inertia: affine.inertia,
        };
        let mut a = [[0.0; N_COORDS]; N_COORDS];
        let mut b = [0.0; N_COORDS];
        for (k, bk) in b.iter_mut().enumerate() {
            *bk = -g.force[k];
        }
        for (l, c) in coordinates.iter().enumerate() {
            let d = drive_of(l);
            let g_d = |k: usize| match (&factors, d) {
                (Some(f), Some(d)) => f[d][k],
                _ => 0.0,
            };
            match c {
                Coordinate::Free(free) => {
                    let force = forces[l];
                    for k in 0..N_COORDS {
                        a[k][l] = g.inertia[k][l];
                        b[k] += force * g_d(k);
                    }
                    a[l][l] += free.inertia;
                    b[l] -= free.inertia * values[l][2];
                }
                // The drive's force is the unknown of this column.
                Coordinate::Position(_) | Coordinate::Rate(_) if d.is_some() => {
                    for (k, row) in a.iter_mut().enumerate() {
                        row[l] = -g_d(k);
                    }
                }
                Coordinate::Position(_) | Coordinate::Rate(_) => {}
            }
        }
        // A prescribed coordinate that nothing drives has its motion imposed: its
        // own equation is left out and its unknown is an identity.
        for (l, c) in coordinates.iter().enumerate() {
            if !matches!(c, Coordinate::Free(_)) && drive_of(l).is_none() {
                for row in a.iter_mut() {
                    row[l] = 0.0;
                }
                a[l] = [0.0; N_COORDS];
                a[l][l] = 1.0;
                b[l] = 0.0;
            }
        }
        // The accelerations' round-off is that of the generalized forces over the
        // inertia: the scale the change is measured against.
        let mut scale = 1.0_f64;
        for (l, c) in coordinates.iter().enumerate() {
            if matches!(c, Coordinate::Free(_)) {
                scale = scale.max(g.force[l].abs() / a[l][l].abs());
            }
        }
        let u = solve(a, b)?;
        change = 0.0;
        for (l, c) in coordinates.iter().enumerate() {
            if matches!(c, Coordinate::Free(_)) {
                values[l][2] += u[l];
                change = change.max(u[l].abs());
                scale = scale.max(values[l][2].abs());
            }
        }
        if !needs_reactions || until == Until::Solves(iterate) {
            // Every iterate before this one solved the reactions once.
            return Ok((Coords::from_values(&values), lam, iterate - 1));
        }
        if let Until::Converged(tolerance) = until
            && settled
            && remaining(change, rate) <= tolerance * scale
        {
            return Ok((Coords::from_values(&values), lam, iterate - 1));
        }
        moved.q = Coords::from_values(&values);
        // With friction, one iterate of its fixed point per iterate of the
        // accelerations: both converge together, where solving the friction to its
        // tolerance at every guess of the accelerations took four solves each.
        let stages = match &mut staged {
            Some(stages) => {
                moved.restage(stages);
                stages
            }
            None => staged.insert(moved.stages_with(motions)),
        };
        // The friction's change and its scale, with friction.
        let friction = if s.friction {
            lam.iterations = 0;
            Some(moved.friction_step(&mut lam, stages)?)
        } else {
            lam = moved.solve_staged(Some(&lam), stages)?;
            None
        };
        settled = match (until, friction) {
            (Until::Converged(_), None) => true,
            (Until::Converged(tolerance), Some((f_change, f_scale))) => {
                let relative = f_change / f_scale.max(1.0);
                // A rate from changes that happened (a step within the friction's own
                // tolerance writes nothing back), and from a first change already
                // small: a large jump from another state's reactions can hide a
                // slower part. In a trace of the braking event's first 0.02 s the
                // second change was 100 to 250 times smaller than the first, the
                // third 500 to 10,000 times smaller than the second; but from states
                // 0.1 away (the acceptance test's), a rate taken from any first change
                // left the accelerations 1.2e-8 from the converged ones, against a
                // tolerance of 1e-8 (1.5e-9 with this bound, 1.8e-10 without a rate).
                let happened = |c: f64| c > FRICTION_TOLERANCE;
                rate = last_friction
                    .filter(|&last| happened(last) && happened(relative))
                    .filter(|&last| last <= tolerance.sqrt())
                    .map(|last| relative / last)
                    .filter(|r| *r < 1.0);
                last_friction = Some(relative);
                remaining(relative, rate) <= tolerance
            }
            (Until::Solves(_), _) => false,
        };
    }
    Err(Failure::Accelerations {
        iterations: ACCELERATION_ITERATIONS,
        change,
    })
}

/// What is left of an iteration's error after a change `change`, where its changes
/// fall at `rate` (the friction's fixed point contracts linearly near its solution,
/// and the accelerations, one iteration with it, follow its changes): the sum of the
/// changes to come, `change·ρ/(1 − ρ)`; without a rate, the change. It is capped at
/// the change itself, the test before the rate was known: where ρ ≥ 1/2 the test is
/// that one, and no evaluation takes more solves than it did. Near the solution the
/// friction's changes fall by a factor of 100 or more per reaction solve, so that a
/// change of 1e-7 leaves some 1e-9 to come, where the change alone would have taken
/// another solve to fall below a tolerance of 1e-8.
fn remaining(change: f64, rate: Option<f64>) -> f64 {
    match rate {
        Some(r) => change.min(change * r / (1.0 - r)),
        None => change,
    }
}

/// Solves `a u = b` by Gaussian elimination with partial pivoting.
fn solve(
    mut a: [[f64; N_COORDS]; N_COORDS],
    mut b: [f64; N_COORDS],
) -> Result<[f64; N_COORDS], Failure> {
    let scale = a.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    for c in 0..N_COORDS {
        let p = (c..N_COORDS)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .expect("a column");
        let pivot = a[p][c];
        if pivot.is_nan() || pivot.abs() <= 1e-14 * scale {
            return Err(Failure::Motion { pivot });
        }
        a.swap(c, p);
        b.swap(c, p);
        let row = a[c];
        for r in c + 1..N_COORDS {
            let f = a[r][c] / row[c];
            for (x, y) in a[r][c..].iter_mut().zip(&row[c..]) {
                *x -= f * y;
            }
            b[r] -= f * b[c];
        }
    }
    let mut u = [0.0; N_COORDS];
    for c in (0..N_COORDS).rev() {
        let rest: f64 = (c + 1..N_COORDS).map(|k| a[c][k] * u[k]).sum();
        u[c] = (b[c] - rest) / a[c][c];
    }
    Ok(u)
}

/// The generalized forces the drives must supply, per coordinate, and the
/// generalized inertia `∂G/∂q̈`, at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generalized {
    /// `G` of each coordinate in the order of [`generated::COORDS`], N·m for an angle.
    pub force: [f64; N_COORDS],
    /// `∂G/∂q̈`: `inertia[k][l]` is ∂G_k/∂q̈_l (kg·m² for angles).
    pub inertia: [[f64; N_COORDS]; N_COORDS],
}

/// The generalized forces at one instant's positions and velocities as the parts
/// they are affine in: `G = G0 + M q̈ + Σ C s`, the slots `s` a solve's friction and
/// non-ideal components. The generator splits them so: each iterate of the
/// accelerations then costs the products, not the forces' expressions again.
pub struct Affine {
    /// `G0`, summed over the scopes and members.
    rest: [f64; N_COORDS],
    /// `M`, summed likewise: `inertia[k][l]` is ∂G_k/∂q̈_l.
    pub inertia: [[f64; N_COORDS]; N_COORDS],
    /// `C` of each part, row-major: a row per slot, a column per coordinate.
    coefficients: Vec<f64>,
    /// The scope members whose forces read slots.
    parts: Vec<SlotRows>,
}

/// One scope member's slots: where its coefficients start in
/// [`Affine::coefficients`], and the positions in its reaction slice that they
/// multiply.
struct SlotRows {
    family: Option<usize>,
    index: usize,
    slots: &'static [usize],
    start: usize,
}

impl Affine {
    /// The generalized forces at the accelerations of `q` with the slots of `lam`.
    /// A solve without a scope's slice (one that needed none: no friction, no moving
    /// constraint) leaves its slots at zero.
    pub fn force(&self, q: &Coords, lam: &Solved) -> [f64; N_COORDS] {
        let values = q.values();
        let mut out = self.rest;
        for (o, row) in out.iter_mut().zip(&self.inertia) {
            for (m, v) in row.iter().zip(&values) {
                *o += m * v[2];
            }
        }
        for part in &self.parts {
            let slice = lam.slice(part.family, part.index);
            if slice.is_empty() {
                continue;
            }
            let c = &self.coefficients[part.start..part.start + N_COORDS * part.slots.len()];
            // Slot by slot, each slot's value read once for every coordinate (a read
            // per coordinate and slot cost more than the products); each coordinate's
            // force still adds its terms in the slots' order.
            for (row, &at) in c.as_chunks::<N_COORDS>().0.iter().zip(part.slots) {
                let s = slice[at];
                for (o, c) in out.iter_mut().zip(row) {
                    *o += c * s;
                }
            }
        }
        out
    }
}

/// What every evaluation of the generalized forces and inertia at one instant's
/// positions and velocities shares: each family scope's prelude and each member's
/// stage (in the order of [`Snapshot::members`]), which read neither the reactions
/// nor the accelerations, and each member's motion, which the reaction solve
/// computes for the same positions and velocities and the generalized forces read
/// rather than compute the member's kinematics again. The iterates of the
/// accelerations compute them once.
pub struct DynamicsStages<'m> {
    prelude: DynamicsPrelude,
    members: Vec<DynamicsMember>,
    motions: Vec<&'m ReactionsMotion>,
    global: &'m GlobalMotion,
}

impl Snapshot<'_> {
    /// The stages of the generalized forces and inertia at this instant's positions
    /// and velocities, with the members' `motions` there: they hold for any
    /// accelerations and reactions.
    pub fn dynamics_stages<'m>(&self, motions: &'m Motions) -> DynamicsStages<'m> {
        self.dynamics_stages_from(motions, None, Vec::new())
    }

    /// As [`Snapshot::dynamics_stages`], the members' stages refilled in place in
    /// `members`; with `kept`, each member's stage but `changed`'s (if any) taken from it
    /// (stages in the order of the snapshot's members), as
    /// [`Snapshot::motions_into`] takes the motions: a member's stage reads the
    /// positions and velocities, the global states and runtime values, its own and
    /// its motion.
    fn dynamics_stages_from<'m>(
        &self,
        motions: &'m Motions,
        kept: Option<(&[DynamicsMember], Changed)>,
        mut members: Vec<DynamicsMember>,
    ) -> DynamicsStages<'m> {
        let mut prelude = DynamicsPrelude::UNSET;
        for scope in GENERALIZED.iter().filter(|s| s.family.is_some()) {
            (scope.prelude)(self.p, &self.q, &self.global_vars(), &mut prelude);
        }
        let global_motion = &motions.global;
        // A family without a reaction solve has no motion, and its stage reads none.
        let motions: Vec<&ReactionsMotion> = self
            .members
            .iter()
            .map(|m| {
                self.motion_of(motions, m)
                    .unwrap_or(&ReactionsMotion::UNSET)
            })
            .collect();
        // Each stage is filled where the vector keeps it: they are kilobytes. A
        // generated stage writes every field of its family's part.
        members.resize(self.members.len(), DynamicsMember::UNSET);
        let each = self.members.iter().zip(&motions).zip(&mut members);
        for (k, ((m, motion), stage)) in each.enumerate() {
            if let Some((kept, changed)) = kept
                && changed != Some((m.family, m.index))
            {
                *stage = kept[k];
                continue;
            }
            let v = Vars {
                dynamics_prelude: &prelude,
                reactions_motion: motion,
                ..self.member_vars(m)
            };
            for scope in GENERALIZED.iter().filter(|s| s.family == Some(m.family)) {
                (scope.member_stage)(self.p, &self.q, &v, m.index, stage);
            }
        }
        DynamicsStages {
            prelude,
            members,
            motions,
            global: global_motion,
        }
    }

    /// Calls `f` with every scope of [`GENERALIZED`], its variables (the stages) and
    /// its member index.
    fn each_scope(
        &self,
        stages: &DynamicsStages,
        mut f: impl FnMut(&generated::GeneralizedScope, &Vars, usize),
    ) {
        for scope in &GENERALIZED {
            match scope.family {
                Some(fam) => {
                    let each = self.members.iter().zip(&stages.members);
                    for ((m, stage), motion) in each.zip(&stages.motions) {
                        if m.family != fam {
                            continue;
                        }
                        let v = Vars {
                            dynamics_prelude: &stages.prelude,
                            reactions_motion: motion,
                            dynamics_member: stage,
                            ..self.member_vars(m)
                        };
                        f(scope, &v, m.index);
                    }
                }
                None => {
                    let v = Vars {
                        global_motion: stages.global,
                        ..self.global_vars()
                    };
                    f(scope, &v, 0);
                }
            }
        }
    }

    /// The generalized forces and inertia, with the accelerations of this snapshot's
    /// coordinates and the friction and the non-ideal components
    /// ([`generated::NON_IDEAL`]) that `lam` holds.
    pub fn generalized(&self, lam: &Solved) -> Generalized {
        let affine = self.affine(&self.dynamics_stages(&self.motions()));
        Generalized {
            force: affine.force(&self.q, lam),
            inertia: affine.inertia,
        }
    }

    /// The generalized forces at this instant's positions and velocities, as what
    /// they are affine in, with this instant's `stages`.
    pub fn affine(&self, stages: &DynamicsStages) -> Affine {
        // Sized once: a vector grown scope by scope reallocated some ten times.
        let (mut parts, mut coefficients) = (0, 0);
        self.each_scope(stages, |scope, _, _| {
            if !scope.slots.is_empty() {
                parts += 1;
                coefficients += N_COORDS * scope.slots.len();
            }
        });
        let mut out = Affine {
            rest: [0.0; N_COORDS],
            inertia: self.generalized_inertia(stages),
            coefficients: Vec::with_capacity(coefficients),
            parts: Vec::with_capacity(parts),
        };
        self.each_scope(stages, |scope, v, i| {
            for (o, g) in out
                .rest
                .iter_mut()
                .zip((scope.force)(self.p, &self.q, v, i))
            {
                *o += g;
            }
            if !scope.slots.is_empty() {
                let start = out.coefficients.len();
                out.coefficients
                    .resize(start + N_COORDS * scope.slots.len(), 0.0);
                (scope.coefficients)(self.p, &self.q, v, i, &mut out.coefficients[start..]);
                out.parts.push(SlotRows {
                    family: scope.family,
                    index: i,
                    slots: scope.slots,
                    start,
                });
            }
        });
        out
    }

    /// The generalized inertia alone, with this instant's `stages`.
    pub fn generalized_inertia(&self, stages: &DynamicsStages) -> [[f64; N_COORDS]; N_COORDS] {
        let mut out = [[0.0; N_COORDS]; N_COORDS];
        self.each_scope(stages, |scope, v, i| {
            let m = (scope.inertia)(self.p, &self.q, v, i);
            for (k, row) in out.iter_mut().enumerate() {
                for (l, x) in row.iter_mut().enumerate() {
                    *x += m[k * N_COORDS + l];
                }
            }
        });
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

#[cfg(test)]
mod tests {
    use super::remaining;

    /// What is left after a change is the sum of the changes to come at the rate, no
    /// more than the change itself, and the change without a rate.
    #[test]
    fn what_is_left_is_the_sum_of_the_changes_to_come() {
        assert_eq!(remaining(1e-6, None), 1e-6);
        let rate = 0.01_f64;
        let to_come: f64 = (1..40).map(|k| 1e-6 * rate.powi(k)).sum();
        let left = remaining(1e-6, Some(rate));
        assert!(
            (left - to_come).abs() <= 1e-14 * to_come,
            "{left:e} against {to_come:e}"
        );
        assert_eq!(remaining(1e-6, Some(0.9)), 1e-6);
    }
}
