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
    BODIES, Coords, FAMILY_REACTIONS, GLOBAL_REACTIONS, JOINTS, LOADS, Params, REACTIONS, Singular,
    Vars,
};

/// One family member's hydraulic variables.
#[derive(Clone, Copy, Debug)]
pub struct Member<'a> {
    pub family: usize,
    pub index: usize,
    pub own: &'a [f64],
    pub ext_own: &'a [f64],
}

/// Everything the reaction solve reads at one instant.
#[derive(Clone, Debug)]
pub struct Snapshot<'a> {
    pub p: &'a Params,
    pub q: Coords,
    pub members: Vec<Member<'a>>,
    pub global: &'a [f64],
    pub ext_global: &'a [f64],
    /// The hydraulic family sums.
    pub sums: &'a [f64],
}

/// The reaction components at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Solved {
    /// Each member's components, in the order of its family's
    /// [`generated::FamilyReactions::reactions`], with its family and index.
    pub family: Vec<(usize, usize, Vec<f64>)>,
    /// The global components, in the order of [`generated::GlobalReactions::reactions`].
    pub global: Vec<f64>,
    pub sums: Vec<f64>,
}

impl Solved {
    /// Component `k` of [`REACTIONS`], of member `index` for a family joint.
    pub fn component(&self, k: usize, index: usize) -> f64 {
        match REACTIONS[k].family {
            Some(f) => {
                let fr = FAMILY_REACTIONS
                    .iter()
                    .find(|fr| fr.family == f)
                    .expect("a family joint's family has a solve");
                let pos = fr.reactions.iter().position(|&r| r == k).expect("listed");
                self.family
                    .iter()
                    .find(|(fam, i, _)| *fam == f && *i == index)
                    .map_or(f64::NAN, |(_, _, l)| l[pos])
            }
            None => {
                let gr = GLOBAL_REACTIONS.expect("a model with joints has a global solve");
                let pos = gr.reactions.iter().position(|&r| r == k).expect("listed");
                self.global[pos]
            }
        }
    }
}

/// A body's balance: what is left of Σ forces − m·a and of Σ moments about the CG
/// − dH/dt, in A, and the largest force and moment term it sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    pub body: usize,
    /// The member index, for a family body.
    pub index: Option<usize>,
    pub force: [f64; 3],
    pub moment: [f64; 3],
    pub force_scale: f64,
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
    pub force: [f64; 3],
    pub moment: [f64; 3],
    /// The largest force of a case reaction or a load.
    pub force_scale: f64,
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
    fn member_vars(&self, m: &Member<'a>) -> Vars<'a> {
        Vars {
            own: m.own,
            global: self.global,
            ext_own: m.ext_own,
            ext_global: self.ext_global,
            sums: self.sums,
            ..Vars::EMPTY
        }
    }

    /// Every reaction component, block by block.
    ///
    /// # Errors
    /// The first block whose pivot vanishes.
    pub fn solve(&self) -> Result<Solved, Singular> {
        let Some(gr) = GLOBAL_REACTIONS else {
            return Ok(Solved::default());
        };
        let mut rs = vec![0.0; gr.n_sums];
        let mut family = Vec::new();
        for fr in &FAMILY_REACTIONS {
            for m in self.members.iter().filter(|m| m.family == fr.family) {
                let v = self.member_vars(m);
                let mut lam = vec![0.0; fr.reactions.len()];
                (fr.solve)(self.p, &self.q, &v, m.index, &mut lam)?;
                let mut terms = vec![0.0; fr.n_sums];
                let v = Vars { lam_own: &lam, ..v };
                (fr.sums)(self.p, &self.q, &v, m.index, &mut terms);
                for (k, t) in terms.iter().enumerate() {
                    rs[fr.first_sum + k] += t;
                }
                family.push((fr.family, m.index, lam));
            }
        }
        let mut global = vec![0.0; gr.reactions.len()];
        let v = Vars {
            global: self.global,
            ext_global: self.ext_global,
            sums: self.sums,
            lam_sums: &rs,
            ..Vars::EMPTY
        };
        (gr.solve)(self.p, &self.q, &v, &mut global)?;
        Ok(Solved {
            family,
            global,
            sums: rs,
        })
    }

    /// The instances of body or joint family `family`: one for a global entity.
    fn instances(&self, family: Option<usize>) -> Vec<Option<&Member<'a>>> {
        match family {
            None => vec![None],
            Some(f) => self
                .members
                .iter()
                .filter(|m| m.family == f)
                .map(Some)
                .collect(),
        }
    }

    /// The terms acting on body `b` (member `index`): joint components with the
    /// side's sign, loads.
    fn terms_on(&self, b: usize, index: Option<usize>, lam: &Solved) -> Vec<Term> {
        let mut out = Vec::new();
        let mut component = 0;
        for joint in &JOINTS {
            let first = component;
            let n_force = REACTIONS[first..]
                .iter()
                .take_while(|r| r.joint == joint.name && !r.moment)
                .count();
            let n = REACTIONS[first..]
                .iter()
                .take_while(|r| r.joint == joint.name)
                .count();
            component += n;
            let sign = if joint.to == Some(b) {
                1.0
            } else if joint.from == Some(b) {
                -1.0
            } else {
                continue;
            };
            for inst in self.instances(joint.family) {
                // A family joint on a family body acts on its own member only.
                let i = inst.map_or(0, |m| m.index);
                if joint.family.is_some() && index.is_some() && index != Some(i) {
                    continue;
                }
                let g = (joint.geometry)(self.p, &self.q, i);
                for c in 0..n {
                    let l = sign * lam.component(first + c, i);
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
        for load in LOADS.iter().filter(|l| l.body == Some(b)) {
            for inst in self.instances(load.family) {
                let i = inst.map_or(0, |m| m.index);
                if load.family.is_some() && index.is_some() && index != Some(i) {
                    continue;
                }
                let v = match inst {
                    Some(m) => self.member_vars(m),
                    None => Vars {
                        global: self.global,
                        ext_global: self.ext_global,
                        sums: self.sums,
                        ..Vars::EMPTY
                    },
                };
                let generated::LoadValue { at, force, moment } =
                    (load.eval)(self.p, &self.q, &v, i);
                out.push(Term { at, force, moment });
            }
        }
        out
    }

    /// Every body's balance, each family body once per member.
    pub fn residuals(&self, lam: &Solved) -> Vec<Residual> {
        let mut out = Vec::new();
        for (b, body) in BODIES.iter().enumerate() {
            for inst in self.instances(body.family) {
                let i = inst.map(|m| m.index);
                let m = (body.motion)(self.p, &self.q, i.unwrap_or(0));
                let mp = (body.mass)(self.p, &self.q, i.unwrap_or(0));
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
                for t in self.terms_on(b, i, lam) {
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

    /// The case reactions and all loads against the momentum of every body, about O.
    pub fn global_balance(&self, lam: &Solved) -> Balance {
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
        for body in &BODIES {
            for inst in self.instances(body.family) {
                let i = inst.map_or(0, |m| m.index);
                let m = (body.motion)(self.p, &self.q, i);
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
        let mut component = 0;
        for joint in &JOINTS {
            let first = component;
            let n = REACTIONS[first..]
                .iter()
                .take_while(|r| r.joint == joint.name)
                .count();
            let n_force = REACTIONS[first..first + n]
                .iter()
                .filter(|r| !r.moment)
                .count();
            component += n;
            if joint.from.is_some() && joint.to.is_some() {
                continue;
            }
            // On the moving parts: +λ if the case is the first body.
            let sign = if joint.from.is_none() { 1.0 } else { -1.0 };
            for inst in self.instances(joint.family) {
                let i = inst.map_or(0, |m| m.index);
                let g = (joint.geometry)(self.p, &self.q, i);
                for c in 0..n {
                    let l = sign * lam.component(first + c, i);
                    if c < n_force {
                        let f = scale(l, g.force[c]);
                        push(f, cross(g.at, f), &mut fs, &mut ms);
                    } else {
                        push([0.0; 3], scale(l, g.moment[c - n_force]), &mut fs, &mut ms);
                    }
                }
            }
        }
        for load in &LOADS {
            for inst in self.instances(load.family) {
                let i = inst.map_or(0, |m| m.index);
                let v = match inst {
                    Some(m) => self.member_vars(m),
                    None => Vars {
                        global: self.global,
                        ext_global: self.ext_global,
                        sums: self.sums,
                        ..Vars::EMPTY
                    },
                };
                let generated::LoadValue {
                    at,
                    force: f,
                    moment: m,
                } = (load.eval)(self.p, &self.q, &v, i);
                push(f, add(cross(at, f), m), &mut fs, &mut ms);
            }
        }
        Balance {
            force,
            moment,
            force_scale: fs,
            moment_scale: ms,
        }
    }
}
