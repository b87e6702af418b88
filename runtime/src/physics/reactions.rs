//! The reaction solve at one instant, and the Newton–Euler balance recomputed from
//! the model's tables.
//!
//! [`Snapshot::solve`] runs the generated block solves: each family member's, then
//! the global ones with the members' reaction sums. [`Snapshot::residuals`] and
//! [`Snapshot::global_balance`] do not use the generated equations: they rebuild each
//! body's balance from its motion and mass properties ([`generated::BODIES`]), the
//! joints' geometry ([`generated::JOINTS`]), the loads ([`generated::LOADS`]) and the
//! solved components, so they check the solve rather than repeat it.

use generated::{
    BODIES, Coords, FAMILY_REACTIONS, GLOBAL_REACTIONS, JOINTS, LOADS, N_SOURCES, Params,
    REACTIONS, ReactionsMotion, Singular, Vars,
};

mod recent;
mod stages;

pub use recent::Recent;
pub use stages::{Changed, Motions, Stages};

/// One family member's hydraulic variables.
#[derive(Clone, Copy, Debug)]
pub struct Member<'a> {
    /// Its family, an index into [`generated::FAMILIES`].
    pub family: usize,
    /// Its member index.
    pub index: usize,
    /// Its hydraulic states; empty for a family without hydraulics.
    pub own: &'a [f64],
    /// Its runtime-function values, by slot of its family's
    /// [`generated::FamilySystem::externs`]; empty for a family without hydraulics.
    pub ext_own: &'a [f64],
}

/// Everything the reaction solve reads at one instant.
#[derive(Clone, Debug)]
pub struct Snapshot<'a> {
    /// The pump's parameters.
    pub p: &'a Params,
    /// The coordinates, with their rates and accelerations.
    pub q: Coords,
    /// Every member of a family with hydraulics or reactions.
    pub members: Vec<Member<'a>>,
    /// The global hydraulic states (the accumulators').
    pub global: &'a [f64],
    /// The global runtime-function values, by slot of
    /// [`generated::GlobalSystem::externs`].
    pub ext_global: &'a [f64],
    /// The hydraulic family sums.
    pub sums: &'a [f64],
    /// Whether the joints' friction acts (off: the seed's simplification, 4.3).
    pub friction: bool,
}

/// The reaction components at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Solved {
    /// Each member's slice, with its family and index: its components in the order
    /// of [`generated::FamilyReactions::reactions`], then its friction slots.
    pub family: Vec<(usize, usize, Vec<f64>)>,
    /// The global components, in the order of [`generated::GlobalReactions::reactions`],
    /// then the global friction slots.
    pub global: Vec<f64>,
    /// The reaction sums, by slot: the members' terms added up, for the global solve.
    pub sums: Vec<f64>,
    /// The solves the friction's fixed point took (1 without friction).
    pub iterations: usize,
}

/// Friction converges when an iterate changes the friction by at most this,
/// relative to the largest friction term (or absolutely, in N and N·m, below 1).
pub const FRICTION_TOLERANCE: f64 = 1e-10;

/// The most solves the friction's fixed point may take.
pub const FRICTION_ITERATIONS: usize = 50;

/// Why the reaction solve failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Failure {
    /// A block's pivot vanished: the joints cannot hold the bodies in this state.
    #[error(transparent)]
    Singular(#[from] Singular),
    /// The friction's fixed point did not converge.
    #[error(
        "the friction does not converge: after {iterations} solves an iterate still changes it by {change:.3e} against {scale:.3e}"
    )]
    Friction {
        /// The solves it took ([`FRICTION_ITERATIONS`]).
        iterations: usize,
        /// The largest change of a friction term in the last iterate, N or N·m.
        change: f64,
        /// The largest friction term, which the change is judged against.
        scale: f64,
    },
    /// The free coordinates' equations of motion are singular.
    #[error(
        "the free coordinates' equations of motion are singular: a pivot of {pivot:e} (a free coordinate without inertia, or a drive that cannot move its coordinate)"
    )]
    Motion {
        /// The pivot, at most 1e-14 of the matrix's largest entry, or NaN.
        pivot: f64,
    },
    /// The free coordinates' accelerations did not converge.
    #[error(
        "the free coordinates' accelerations do not converge: after {iterations} solves an iterate still changes them by {change:.3e} rad/s^2"
    )]
    Accelerations {
        /// The solves taken ([`crate::physics::dynamics::ACCELERATION_ITERATIONS`]).
        iterations: usize,
        /// The largest change of an acceleration in the last iterate, rad/s².
        change: f64,
    },
}

impl Solved {
    /// The slice of a joint's scope: member `index` of `family`, or the global one.
    pub fn slice(&self, family: Option<usize>, index: usize) -> &[f64] {
        match family {
            Some(f) => self
                .family
                .iter()
                .find(|(fam, i, _)| *fam == f && *i == index)
                .map_or(&[][..], |(_, _, l)| l.as_slice()),
            None => &self.global,
        }
    }

    /// Component `k` of [`REACTIONS`], of member `index` for a family joint.
    pub fn component(&self, k: usize, index: usize) -> f64 {
        Solved::in_slice(self.slice(REACTIONS[k].family, index), k)
    }

    /// Component `k` of [`REACTIONS`] in `slice`, its scope's slice
    /// ([`Solved::slice`]), which a caller reading many components of one joint
    /// finds once: NaN where the scope has none.
    fn in_slice(slice: &[f64], k: usize) -> f64 {
        slice.get(slot_of(k)).copied().unwrap_or(f64::NAN)
    }
}

/// Where component `k` of [`REACTIONS`] is in its scope's slice: found once for
/// every component, since the checks and the outputs ask for each at every sample.
fn slot_of(k: usize) -> usize {
    static SLOTS: std::sync::OnceLock<Vec<usize>> = std::sync::OnceLock::new();
    SLOTS.get_or_init(|| {
        (0..REACTIONS.len())
            .map(|k| {
                let listed = match REACTIONS[k].family {
                    Some(f) => {
                        FAMILY_REACTIONS
                            .iter()
                            .find(|fr| fr.family == f)
                            .expect("a family joint's family has a solve")
                            .reactions
                    }
                    None => {
                        GLOBAL_REACTIONS
                            .expect("a model with joints has a global solve")
                            .reactions
                    }
                };
                listed.iter().position(|&r| r == k).expect("listed")
            })
            .collect()
    })[k]
}

/// Where joint `j`'s components are in [`REACTIONS`]: the first, how many, and how
/// many of them are forces (they come before its moments). Found once: the checks
/// ask for every joint's at every sample.
#[derive(Clone, Copy, Debug)]
struct Span {
    first: usize,
    n: usize,
    n_force: usize,
}

fn span_of(j: usize) -> Span {
    static SPANS: std::sync::OnceLock<Vec<Span>> = std::sync::OnceLock::new();
    SPANS.get_or_init(|| {
        let mut first = 0;
        JOINTS
            .iter()
            .map(|joint| {
                let mine = REACTIONS[first..]
                    .iter()
                    .take_while(|r| r.joint == joint.name);
                let n = mine.clone().count();
                let n_force = mine.clone().filter(|r| !r.moment).count();
                // The checks read a joint's first `n_force` components as its forces.
                assert_eq!(
                    n_force,
                    mine.take_while(|r| !r.moment).count(),
                    "joint `{}` lists a force after a moment",
                    joint.name
                );
                let span = Span { first, n, n_force };
                first += n;
                span
            })
            .collect()
    })[j]
}

/// A body's balance: what is left of Σ forces − m·a and of Σ moments about the CG
/// − dH/dt, in A, and the largest force and moment term it sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// The body, an index into [`BODIES`].
    pub body: usize,
    /// The member index, for a family body.
    pub index: Option<usize>,
    /// What is left of Σ forces − m·a, N.
    pub force: [f64; 3],
    /// What is left of Σ moments about the CG − dH/dt, N·m.
    pub moment: [f64; 3],
    /// The largest force term summed (the weight, m·a, a joint's or a load's force), N.
    pub force_scale: f64,
    /// The largest moment term summed (dH/dt, a force's moment, a free moment), N·m.
    pub moment_scale: f64,
}

/// Moments are judged against the largest moment term, or the largest force times
/// this arm, whichever is larger: a body whose forces all pass near its CG (a cross
/// at a straight joint) has moment terms of round-off size.
pub const MOMENT_ARM: f64 = 0.01;

fn relative(force: &[f64; 3], moment: &[f64; 3], fs: f64, ms: f64) -> f64 {
    let fs = fs.max(f64::MIN_POSITIVE);
    let f = max_abs(force) / fs;
    let m = max_abs(moment) / ms.max(fs * MOMENT_ARM);
    f.max(m)
}

impl Residual {
    /// The larger of the force and the moment residual, each relative to its terms.
    pub fn relative(&self) -> f64 {
        relative(
            &self.force,
            &self.moment,
            self.force_scale,
            self.moment_scale,
        )
    }
}

/// The whole moving assembly: the case reactions and the loads against the rate of
/// change of momentum, forces and moments about O.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Balance {
    /// What is left of the forces, N.
    pub force: [f64; 3],
    /// What is left of the moments about O, N·m.
    pub moment: [f64; 3],
    /// The largest force term: a body's weight − m·a, a case reaction's, a load's, N.
    pub force_scale: f64,
    /// The largest moment term about O: a body's, a case reaction's or a load's.
    pub moment_scale: f64,
}

impl Balance {
    /// As [`Residual::relative`].
    pub fn relative(&self) -> f64 {
        relative(
            &self.force,
            &self.moment,
            self.force_scale,
            self.moment_scale,
        )
    }
}

/// The largest difference between the friction in the slices (each scope's tail,
/// `lens` long: its members' in slice order, then the global) and `new` (the same,
/// end to end: [`Snapshot::friction_of`]), and the largest of the latter.
fn difference(s: &Solved, new: &[f64], lens: impl Iterator<Item = usize>) -> (f64, f64) {
    let (mut change, mut scale) = (0.0_f64, 0.0_f64);
    let slices = s.family.iter().map(|(_, _, l)| l).chain([&s.global]);
    let mut at = 0;
    for (lam, n) in slices.zip(lens) {
        let old = &lam[lam.len() - n..];
        // A comparison, not `f64::max`: the same value wherever neither is NaN
        // and the same one kept where the new is (the running values never are),
        // in one instruction where `max` takes five.
        for (o, n) in old.iter().zip(&new[at..at + n]) {
            let (d, a) = ((n - o).abs(), n.abs());
            if d > change {
                change = d;
            }
            if a > scale {
                scale = a;
            }
        }
        at += n;
    }
    (change, scale)
}

/// Sets the friction in the slices to `new`, as [`difference`] reads them.
fn set_friction(s: &mut Solved, new: &[f64], lens: impl Iterator<Item = usize>) {
    let slices = s
        .family
        .iter_mut()
        .map(|(_, _, l)| l)
        .chain([&mut s.global]);
    let mut at = 0;
    for (lam, n) in slices.zip(lens) {
        let end = lam.len();
        lam[end - n..].copy_from_slice(&new[at..at + n]);
        at += n;
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(s: f64, a: [f64; 3]) -> [f64; 3] {
    a.map(|x| s * x)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| (0..3).map(|k| m[r][k] * v[k]).sum())
}

fn transpose_times(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|c| (0..3).map(|k| m[k][c] * v[k]).sum())
}

/// A force with its point of application, or a free moment.
struct Term {
    at: [f64; 3],
    force: [f64; 3],
    moment: [f64; 3],
}

impl<'a> Snapshot<'a> {
    pub(crate) fn member_vars(&self, m: &Member<'a>) -> Vars<'a> {
        Vars {
            own: m.own,
            global: self.global,
            ext_own: m.ext_own,
            ext_global: self.ext_global,
            sums: self.sums,
            ..Vars::EMPTY
        }
    }

    /// Every reaction component, block by block; with friction, as a fixed point:
    /// solve with the friction of the last iterate (none at first), evaluate the
    /// friction of the new reactions, until it no longer changes. The reactions
    /// returned are solved with exactly the friction in their slices.
    ///
    /// # Errors
    /// The first block whose pivot vanishes, or a friction that does not converge.
    pub fn solve(&self) -> Result<Solved, Failure> {
        self.solve_from(None)
    }

    /// As [`Snapshot::solve`], with the fixed point started from the friction of
    /// `start` (a nearby instant's solution), when it has the same shape.
    ///
    /// # Errors
    /// As [`Snapshot::solve`].
    pub fn solve_from(&self, start: Option<&Solved>) -> Result<Solved, Failure> {
        self.solve_staged(start, &self.stages())
    }

    /// As [`Snapshot::solve_from`], with this snapshot's `stages` computed once by
    /// the caller for this solve and others at the same instant.
    ///
    /// # Errors
    /// As [`Snapshot::solve`].
    pub fn solve_staged(&self, start: Option<&Solved>, stages: &Stages) -> Result<Solved, Failure> {
        let Some(gr) = GLOBAL_REACTIONS else {
            return Ok(Solved::default());
        };
        let mut s = Solved {
            family: self
                .family_members()
                .map(|(fr, m)| {
                    (
                        fr.family,
                        m.index,
                        vec![0.0; fr.reactions.len() + fr.n_friction],
                    )
                })
                .collect(),
            global: vec![0.0; gr.reactions.len() + gr.n_friction],
            sums: vec![0.0; gr.n_sums],
            iterations: 0,
        };
        if let Some(start) = start.filter(|st| {
            self.friction
                && st.global.len() == s.global.len()
                && st.family.len() == s.family.len()
                && st
                    .family
                    .iter()
                    .zip(&s.family)
                    .all(|(a, b)| a.2.len() == b.2.len())
        }) {
            s.global.copy_from_slice(&start.global);
            for (a, b) in s.family.iter_mut().zip(&start.family) {
                a.2.copy_from_slice(&b.2);
            }
        }
        let (mut change, mut scale) = (0.0, 0.0);
        while s.iterations < FRICTION_ITERATIONS {
            if !self.friction {
                s.iterations += 1;
                self.solve_weighted(&mut s, Vars::EMPTY.sources, stages)?;
                return Ok(s);
            }
            (change, scale) = self.friction_step(&mut s, stages)?;
            if change <= FRICTION_TOLERANCE * scale.max(1.0) {
                return Ok(s);
            }
        }
        Err(Failure::Friction {
            iterations: s.iterations,
            change,
            scale,
        })
    }

    /// One iterate of the friction's fixed point: the blocks solved with the friction
    /// in `s`'s slices, then, unless that friction already is what the solved
    /// reactions produce (to [`FRICTION_TOLERANCE`]), the slices set to it. Returns
    /// the friction's change and its scale, as [`Snapshot::solve_from`] judges them.
    /// A caller that moves the snapshot's accelerations between iterates (the free
    /// coordinates') converges both at once, with this snapshot's `stages`
    /// ([`Snapshot::stages_with`] the motions of the last).
    ///
    /// # Errors
    /// A block whose pivot vanishes.
    pub fn friction_step(&self, s: &mut Solved, stages: &Stages) -> Result<(f64, f64), Singular> {
        s.iterations += 1;
        self.solve_weighted(s, Vars::EMPTY.sources, stages)?;
        let friction = self.friction_of(s, stages);
        let (change, scale) = difference(s, &friction, self.friction_lens());
        if change > FRICTION_TOLERANCE * scale.max(1.0) {
            set_friction(s, &friction, self.friction_lens());
        }
        Ok((change, scale))
    }

    /// How far the friction in the slices of `s` (a solve of this snapshot) is from
    /// the friction the solved reactions produce: the largest difference, and the
    /// largest friction term.
    pub fn friction_residual(&self, s: &Solved) -> (f64, f64) {
        let friction = self.friction_of(s, &self.stages());
        difference(s, &friction, self.friction_lens())
    }

    /// Each family member with its family's solve, in slice order.
    fn family_members(
        &self,
    ) -> impl Iterator<Item = (&'static generated::FamilyReactions, &Member<'a>)> {
        FAMILY_REACTIONS.iter().flat_map(move |fr| {
            self.members
                .iter()
                .filter(move |m| m.family == fr.family)
                .map(move |m| (fr, m))
        })
    }

    /// Each source's share of the reactions `total` (a solve of this snapshot, with
    /// its `stages`): the blocks solved with only that source's terms, in the order
    /// of [`generated::SOURCES`]. The solve is linear in the terms for given
    /// friction, so with the friction in `total`'s slices held, the shares add up to
    /// `total`; the `friction` source's share is the response to that friction.
    /// `each` is handed each source's index, its weights (one 1, the others 0) and
    /// its share in turn, all solved in one scratch copy of `total`.
    ///
    /// # Errors
    /// A block whose pivot vanishes (it would have in `total`'s solve too).
    pub fn each_share(
        &self,
        total: &Solved,
        stages: &Stages,
        mut each: impl FnMut(usize, &[f64], &Solved),
    ) -> Result<(), Singular> {
        if N_SOURCES == 0 {
            return Ok(());
        }
        let gr = GLOBAL_REACTIONS.expect("a model with joints");
        let mut s = total.clone();
        for k in 0..N_SOURCES {
            let mut weights = [0.0; N_SOURCES];
            weights[k] = 1.0;
            // The reactions start from zero: a block's right-hand side is its rows
            // at the slice's values, less its unknowns' part, and starting from
            // `total` (or the last share) would leave its round-off in the share.
            // The friction after them stays `total`'s.
            for ((fr, _), (_, _, lam)) in self.family_members().zip(&mut s.family) {
                lam[..fr.reactions.len()].fill(0.0);
            }
            s.global[..gr.reactions.len()].fill(0.0);
            self.solve_weighted(&mut s, &weights, stages)?;
            each(k, &weights, &s);
        }
        Ok(())
    }

    /// One pass of the blocks, with the friction in the slices and each source's
    /// terms scaled by its weight.
    fn solve_weighted(
        &self,
        s: &mut Solved,
        weights: &[f64],
        stages: &Stages,
    ) -> Result<(), Singular> {
        let gr = GLOBAL_REACTIONS.expect("a model with joints");
        s.sums.iter_mut().for_each(|x| *x = 0.0);
        // A source's share (the whole solve weighs every source by 1, and a model
        // without sources has no weights).
        let share = weights.contains(&0.0);
        let each = self.family_members().zip(stages.members());
        // One `Vars` for every member, its fields set in turn (as in the rates).
        let mut v = Vars {
            sources: weights,
            reactions_prelude: &stages.prelude,
            ..self.global_vars()
        };
        for (((fr, m), (motion, member)), (_, _, lam)) in each.zip(&mut s.family) {
            // Another source's share: the member's blocks and sums hold none of its
            // terms, and its reactions are zero.
            if share && fr.sources.iter().all(|&k| weights[k] == 0.0) {
                lam[..fr.reactions.len()].fill(0.0);
                continue;
            }
            (v.own, v.ext_own, v.lam_own) = (m.own, m.ext_own, &[]);
            (v.reactions_motion, v.reactions_member) = (motion, member);
            (fr.solve)(self.p, &self.q, &v, m.index, lam)?;
            v.lam_own = lam;
            (fr.sums)(self.p, &self.q, &v, m.index, &mut s.sums);
        }
        let v = Vars {
            lam_sums: &s.sums,
            sources: weights,
            stage: &stages.global,
            global_motion: &stages.motions.global,
            ..self.global_vars()
        };
        (gr.solve)(self.p, &self.q, &v, &mut s.global)
    }

    /// Each scope's friction slots, its members' in slice order, then the global.
    fn friction_lens(&self) -> impl Iterator<Item = usize> + '_ {
        let gr = GLOBAL_REACTIONS.expect("a model with joints");
        self.family_members()
            .map(|(fr, _)| fr.n_friction)
            .chain([gr.n_friction])
    }

    /// The friction the solved reactions produce: each member's, then the global,
    /// end to end in one vector (where a vector each cost the fixed point's iterate
    /// ten allocations).
    fn friction_of(&self, s: &Solved, stages: &Stages) -> Vec<f64> {
        let gr = GLOBAL_REACTIONS.expect("a model with joints");
        // Every solve of a snapshot has a slice per family member, in its order.
        debug_assert_eq!(s.family.len(), self.family_members().count());
        let mut out = vec![0.0; self.friction_lens().sum()];
        let mut at = 0;
        let each = self.family_members().zip(stages.members()).zip(&s.family);
        for (((fr, m), (motion, member)), (_, _, lam)) in each {
            let v = Vars {
                lam_own: lam,
                reactions_prelude: &stages.prelude,
                reactions_motion: motion,
                reactions_member: member,
                ..self.member_vars(m)
            };
            (fr.friction)(
                self.p,
                &self.q,
                &v,
                m.index,
                &mut out[at..at + fr.n_friction],
            );
            at += fr.n_friction;
        }
        let v = Vars {
            lam_global: &s.global,
            lam_sums: &s.sums,
            stage: &stages.global,
            global_motion: &stages.motions.global,
            ..self.global_vars()
        };
        (gr.friction)(self.p, &self.q, &v, &mut out[at..]);
        out
    }

    /// The terms acting on body `b` (member `index`) at `frame`: joint components
    /// with the side's sign, loads.
    fn terms_on(&self, frame: &Frame, b: usize, index: Option<usize>, lam: &Solved) -> Vec<Term> {
        // A family entity on a family body acts on its own member only.
        let acts =
            |family: Option<usize>, i: usize| family.is_none() || index.is_none_or(|k| k == i);
        let mut out = Vec::new();
        for (j, joint) in JOINTS.iter().enumerate() {
            let Span { first, n, n_force } = span_of(j);
            let sign = if joint.to == Some(b) {
                1.0
            } else if joint.from == Some(b) {
                -1.0
            } else {
                continue;
            };
            for (i, g) in frame.geometry[j]
                .iter()
                .filter(|(i, _)| acts(joint.family, *i))
            {
                let slice = lam.slice(joint.family, *i);
                if let Some(pos) = joint.friction {
                    out.push(Term {
                        at: g.at,
                        force: scale(sign, [slice[pos], slice[pos + 1], slice[pos + 2]]),
                        moment: scale(sign, [slice[pos + 3], slice[pos + 4], slice[pos + 5]]),
                    });
                }
                for c in 0..n {
                    let l = sign * Solved::in_slice(slice, first + c);
                    if c < n_force {
                        out.push(Term {
                            at: g.at,
                            force: scale(l, g.force[c]),
                            moment: [0.0; 3],
                        });
                    } else {
                        out.push(Term {
                            at: g.at,
                            force: [0.0; 3],
                            moment: scale(l, g.moment[c - n_force]),
                        });
                    }
                }
            }
        }
        for (l, load) in LOADS.iter().enumerate().filter(|(_, l)| l.body == Some(b)) {
            for (_, v) in frame.loads[l].iter().filter(|(i, _)| acts(load.family, *i)) {
                out.push(Term {
                    at: v.at,
                    force: v.force,
                    moment: v.moment,
                });
            }
        }
        out
    }

    /// Every body's balance, each family body once per member.
    pub fn residuals(&self, lam: &Solved) -> Vec<Residual> {
        let frame = self.frame(&self.motions());
        let mut out = Vec::new();
        for (b, body) in BODIES.iter().enumerate() {
            for &(k, ref m) in &frame.motions[b] {
                let i = body.family.map(|_| k);
                let mp = (body.mass)(self.p, &self.q, k);
                let c = m.r_cg;
                let inertial = scale(mp.mass, m.a_cg);
                let i_omega = mat_vec(&mp.inertia, m.omega_body);
                let rate = transpose_times(
                    &m.rotation,
                    add(
                        mat_vec(&mp.inertia, m.alpha_body),
                        cross(m.omega_body, i_omega),
                    ),
                );
                let mut force = sub(mp.weight, inertial);
                let mut moment = scale(-1.0, rate);
                let mut fs = norm(mp.weight).max(norm(inertial));
                let mut ms = norm(rate);
                for t in self.terms_on(&frame, b, i, lam) {
                    let lever = cross(sub(t.at, c), t.force);
                    force = add(force, t.force);
                    moment = add(moment, add(lever, t.moment));
                    fs = fs.max(norm(t.force));
                    ms = ms.max(norm(lever)).max(norm(t.moment));
                }
                out.push(Residual {
                    body: b,
                    index: i,
                    force,
                    moment,
                    force_scale: fs,
                    moment_scale: ms,
                });
            }
        }
        out
    }

    /// Every body's motion, every joint's geometry and every load at this instant,
    /// each family entity once per member: what [`Snapshot::checks`] reads many
    /// times over. A member's entities read its frame (what they share), computed
    /// once for all of them, and its frame reads its reaction motion in `solved`
    /// (this snapshot's) where the two compute the same kinematics.
    fn frame(&self, solved: &Motions) -> Frame {
        let (p, q) = (self.p, &self.q);
        // Each entity's instances, so that its list is allocated once.
        let count = |family: Option<usize>| match family {
            None => 1,
            Some(f) => self.members.iter().filter(|m| m.family == f).count(),
        };
        let mut motions: Vec<_> = BODIES
            .iter()
            .map(|b| Vec::with_capacity(count(b.family)))
            .collect();
        let mut geometry: Vec<_> = JOINTS
            .iter()
            .map(|j| Vec::with_capacity(count(j.family)))
            .collect();
        let mut loads: Vec<_> = LOADS
            .iter()
            .map(|l| Vec::with_capacity(count(l.family)))
            .collect();
        let mut at = generated::Frame::UNSET;
        let mut fill = |at: &generated::Frame, member: Option<&Member<'a>>| {
            let (family, i) = member.map_or((None, 0), |m| (Some(m.family), m.index));
            let v = at.with(member.map_or_else(|| self.global_vars(), |m| self.member_vars(m)));
            for (b, body) in BODIES
                .iter()
                .enumerate()
                .filter(|(_, b)| b.family == family)
            {
                motions[b].push((i, (body.motion)(p, q, &v, i)));
            }
            for (j, joint) in JOINTS
                .iter()
                .enumerate()
                .filter(|(_, j)| j.family == family)
            {
                geometry[j].push((i, (joint.geometry)(p, q, &v, i)));
            }
            for (l, load) in LOADS.iter().enumerate().filter(|(_, l)| l.family == family) {
                loads[l].push((i, (load.eval)(p, q, &v, i)));
            }
        };
        fill(&at, None);
        for f in 0..generated::FAMILIES.len() {
            let mut members = self.members.iter().filter(|m| m.family == f).peekable();
            if members.peek().is_some() {
                at.fill_prelude(p, q, f);
            }
            for m in members {
                // A member of a family without reactions has no motion, and its frame
                // reads none.
                let motion = self.motion_of(solved, m);
                at.fill_member(p, q, f, m.index, motion.unwrap_or(&ReactionsMotion::UNSET));
                fill(&at, Some(m));
            }
        }
        Frame {
            motions,
            geometry,
            loads,
        }
    }

    /// The balance of the moving assembly against the case, the friction's power and
    /// the constraints' power, from one frame of the bodies' motions, the joints'
    /// geometry and the loads, which reads the members' `motions` (this snapshot's,
    /// [`Stages::motions`] of the solve that gave `lam`).
    pub fn checks(&self, lam: &Solved, motions: &Motions) -> Checks {
        let frame = self.frame(motions);
        Checks {
            balance: self.global_balance_in(&frame, lam),
            friction_power: self.friction_power_in(&frame, lam),
            constraint_power: self.constraint_power_in(&frame, lam),
        }
    }

    /// The power of the reactions of every joint that does not drive a coordinate:
    /// zero for ideal joints, whose components act only along directions the
    /// kinematics keeps still. A joint whose constrained direction moves (the rods'
    /// prescribed spin, say) shows here.
    pub fn constraint_power(&self, lam: &Solved) -> f64 {
        self.constraint_power_in(&self.frame(&self.motions()), lam)
    }

    fn constraint_power_in(&self, frame: &Frame, lam: &Solved) -> f64 {
        let mut total = 0.0;
        for (j, joint) in JOINTS.iter().enumerate() {
            let Span { first, n, n_force } = span_of(j);
            if joint.drives {
                continue;
            }
            for (i, g) in &frame.geometry[j] {
                let (dv, dw) = self.relative_motion(frame, joint.from, joint.to, g.at, *i);
                let slice = lam.slice(joint.family, *i);
                for c in 0..n {
                    let l = Solved::in_slice(slice, first + c);
                    let (d, rel) = if c < n_force {
                        (g.force[c], dv)
                    } else {
                        (g.moment[c - n_force], dw)
                    };
                    total += l * (0..3).map(|k| d[k] * rel[k]).sum::<f64>();
                }
            }
        }
        total
    }

    /// The velocity at `at` and the angular velocity of body `to` relative to `from`,
    /// member `i`'s.
    fn relative_motion(
        &self,
        frame: &Frame,
        from: Option<usize>,
        to: Option<usize>,
        at: [f64; 3],
        i: usize,
    ) -> ([f64; 3], [f64; 3]) {
        let motion = |b: Option<usize>| match b {
            None => ([0.0; 3], [0.0; 3]),
            Some(b) => {
                // A member the frame does not hold (a family body seen from a global
                // joint) is computed here.
                let computed;
                let mo = match frame.motion(b, i) {
                    Some(mo) => mo,
                    None => {
                        computed = BODIES[b].motion_at(self.p, &self.q, i);
                        &computed
                    }
                };
                (add(mo.v_cg, cross(mo.omega, sub(at, mo.r_cg))), mo.omega)
            }
        };
        let (v_to, w_to) = motion(to);
        let (v_from, w_from) = motion(from);
        (sub(v_to, v_from), sub(w_to, w_from))
    }

    /// The power of every joint's friction: its force against the velocity of the
    /// second body's point relative to the first's, its moment against their relative
    /// angular velocity. Negative: friction takes power out. Zero without friction,
    /// `lam` being a solve of this snapshot's.
    pub fn friction_power(&self, lam: &Solved) -> f64 {
        self.friction_power_in(&self.frame(&self.motions()), lam)
    }

    fn friction_power_in(&self, frame: &Frame, lam: &Solved) -> f64 {
        // Without friction a solve leaves every slot at zero, and each term is zero.
        if !self.friction {
            return 0.0;
        }
        let mut total = 0.0;
        for (j, joint) in JOINTS.iter().enumerate() {
            let Some(pos) = joint.friction else {
                continue;
            };
            for (i, g) in &frame.geometry[j] {
                let slice = lam.slice(joint.family, *i);
                let f = [slice[pos], slice[pos + 1], slice[pos + 2]];
                let m = [slice[pos + 3], slice[pos + 4], slice[pos + 5]];
                let (dv, dw) = self.relative_motion(frame, joint.from, joint.to, g.at, *i);
                total += (0..3).map(|k| f[k] * dv[k] + m[k] * dw[k]).sum::<f64>();
            }
        }
        total
    }

    /// The case reactions and all loads against the momentum of every body, about O.
    pub fn global_balance(&self, lam: &Solved) -> Balance {
        self.global_balance_in(&self.frame(&self.motions()), lam)
    }

    fn global_balance_in(&self, frame: &Frame, lam: &Solved) -> Balance {
        let mut force = [0.0; 3];
        let mut moment = [0.0; 3];
        let (mut fs, mut ms) = (0.0_f64, 0.0_f64);
        let mut push = |f: [f64; 3], m: [f64; 3], fs: &mut f64, ms: &mut f64| {
            force = add(force, f);
            moment = add(moment, m);
            *fs = fs.max(norm(f));
            *ms = ms.max(norm(m));
        };
        // Rate of change of momentum, with weights moved to this side.
        for (body, motions) in BODIES.iter().zip(&frame.motions) {
            for &(i, m) in motions {
                let mp = (body.mass)(self.p, &self.q, i);
                let net = sub(mp.weight, scale(mp.mass, m.a_cg));
                let i_omega = mat_vec(&mp.inertia, m.omega_body);
                let rate = transpose_times(
                    &m.rotation,
                    add(
                        mat_vec(&mp.inertia, m.alpha_body),
                        cross(m.omega_body, i_omega),
                    ),
                );
                push(net, sub(cross(m.r_cg, net), rate), &mut fs, &mut ms);
            }
        }
        for (j, joint) in JOINTS.iter().enumerate() {
            let Span { first, n, n_force } = span_of(j);
            if joint.from.is_some() && joint.to.is_some() {
                continue;
            }
            // On the moving parts: +λ if the case is the first body.
            let sign = if joint.from.is_none() { 1.0 } else { -1.0 };
            for &(i, ref g) in &frame.geometry[j] {
                let slice = lam.slice(joint.family, i);
                if let Some(pos) = joint.friction {
                    let f = scale(sign, [slice[pos], slice[pos + 1], slice[pos + 2]]);
                    let m = scale(sign, [slice[pos + 3], slice[pos + 4], slice[pos + 5]]);
                    push(f, add(cross(g.at, f), m), &mut fs, &mut ms);
                }
                for c in 0..n {
                    let l = sign * Solved::in_slice(slice, first + c);
                    if c < n_force {
                        let f = scale(l, g.force[c]);
                        push(f, cross(g.at, f), &mut fs, &mut ms);
                    } else {
                        push([0.0; 3], scale(l, g.moment[c - n_force]), &mut fs, &mut ms);
                    }
                }
            }
        }
        for (_, load) in frame.loads.iter().flatten() {
            let generated::LoadValue {
                at,
                force: f,
                moment: m,
            } = *load;
            push(f, add(cross(at, f), m), &mut fs, &mut ms);
        }
        Balance {
            force,
            moment,
            force_scale: fs,
            moment_scale: ms,
        }
    }
}

/// Every body's motion, every joint's geometry and every load at one instant, by
/// member index (0 for a global entity).
struct Frame {
    /// `[body]`: each instance's member index and motion.
    motions: Vec<Vec<(usize, generated::BodyMotion)>>,
    /// `[joint]`: each instance's member index and geometry.
    geometry: Vec<Vec<(usize, generated::JointGeometry)>>,
    /// `[load]`: each instance's member index and value.
    loads: Vec<Vec<(usize, generated::LoadValue)>>,
}

impl Frame {
    /// The motion of body `b` for member `i`; a global body's whatever `i`.
    fn motion(&self, b: usize, i: usize) -> Option<&generated::BodyMotion> {
        let all = &self.motions[b];
        match all.as_slice() {
            [(0, m)] => Some(m),
            _ => all.iter().find(|(k, _)| *k == i).map(|(_, m)| m),
        }
    }
}

/// The checks of a solve at one instant ([`Snapshot::checks`]).
#[derive(Clone, Copy, Debug)]
pub struct Checks {
    /// The moving assembly's balance against the case ([`Snapshot::global_balance`]).
    pub balance: Balance,
    /// The friction's power ([`Snapshot::friction_power`]).
    pub friction_power: f64,
    /// The non-driving reactions' power ([`Snapshot::constraint_power`]).
    pub constraint_power: f64,
}
