//! The system's Jacobian: exact from the generated blocks for the hydraulics, by
//! differences of the rates for the free coordinates' accelerations.

use super::System;
use crate::physics::dynamics::Reuse;
use crate::physics::reactions::Solved;
use generated::{FamilyJacobian, JacobianPrelude, Vars};

/// How a difference of the Jacobian's evaluates the accelerations: from the
/// reactions `from` converged at the base state, and with the base's members'
/// motions and stages where it can ([`Reuse`]).
pub(super) struct Differenced<'d> {
    pub(super) from: &'d Solved,
    pub(super) reuse: Reuse<'d>,
}

/// How often the integrator's Jacobian computes the free coordinates' entries by
/// differences (the accelerations' rows, and the hydraulic rates' dependence on the
/// free positions and rates): at a system's first Jacobian and then every this many;
/// the others take them from the last Jacobian and compute only the hydraulics'
/// exact blocks. The Jacobian serves the Newton iteration's matrix alone, so a stale
/// entry slows the iteration at most, and these barely move it: with steps of
/// microseconds the mechanics' entries of `I − γhJ` are small against the identity,
/// and the integrator asks for most of its Jacobians where the ports' areas change (a
/// Newton solve that converged slowly), which the exact blocks follow. diffsol asks
/// for a new Jacobian after a failed Newton solve at most once per step attempt (at
/// the first failure, where the step is within a fifth of the Jacobian's), then cuts
/// the step: a failure that stale entries cause costs a shorter step, and the counts
/// here include those. Measured over the braking event's first 0.1 s (every 1 → 8 →
/// never after the first): 20,486 → 13,937 → 12,981 right-hand sides, 12,770 → 12,966
/// → 12,960 Newton iterations; the whole event 961,981 → 660,147 right-hand sides,
/// 616,084 → 616,863 iterations; for a free shaft of 0.001 kg·m² and a controlled
/// yoke, Newton iterations within 2 % of those with fresh entries.
pub(super) const FREE_COLUMNS_EVERY: usize = 8;

/// A Jacobian (row-major), the time and state it belongs to, and how many Jacobians
/// ago its free coordinates' entries were computed (0: by this one). The count runs
/// on over a system's life: a system integrated again (a periodic start's passes,
/// which take no free coordinates) starts from its last Jacobian's.
pub(super) struct CachedJacobian {
    t: f64,
    x: Vec<f64>,
    j: Vec<f64>,
    free_age: usize,
}

impl System<'_> {
    /// The Jacobian d(rhs)/dx, row-major: exact from the generated blocks for the
    /// hydraulics, by differences for the free coordinates (`free_columns`).
    pub fn jacobian(&self, t: f64, x: &[f64]) -> Vec<f64> {
        let mut j = self.hydraulic_jacobian(t, x);
        self.free_columns(t, x, &mut j, true);
        j
    }

    /// The integrator's Jacobian at `(t, x)`: the hydraulics' blocks, with the free
    /// coordinates' columns computed afresh or taken from `last` as
    /// [`FREE_COLUMNS_EVERY`] says.
    fn newton_jacobian(&self, t: f64, x: &[f64], last: Option<&CachedJacobian>) -> CachedJacobian {
        let mut j = self.hydraulic_jacobian(t, x);
        let free_age = match last {
            Some(last) if last.free_age + 1 < FREE_COLUMNS_EVERY => {
                for (c, rows) in self.free_entries() {
                    for r in rows {
                        j[r * self.len + c] = last.j[r * self.len + c];
                    }
                }
                last.free_age + 1
            }
            _ => {
                self.free_columns(t, x, &mut j, true);
                0
            }
        };
        CachedJacobian {
            t,
            x: x.to_vec(),
            j,
            free_age,
        }
    }

    /// The Jacobian with the hydraulics' exact blocks and zeros where the free
    /// coordinates' entries go ([`System::free_entries`]).
    fn hydraulic_jacobian(&self, t: f64, x: &[f64]) -> Vec<f64> {
        self.counters.borrow_mut().jacobian_evals += 1;
        let n = self.len;
        let g0 = self.global_offset;
        let ng = self.global.states.len();
        let ns = self.global.n_sums;
        let at = self.at(t, x);
        let (q, ug) = (at.q, at.global.clone());
        let sums = self.sums(&at, x, |_, _| {});
        let v = Vars {
            global: &x[g0..g0 + ng],
            ext_global: &ug,
            sums: &sums,
            ..Vars::EMPTY
        };
        let mut d_global = vec![0.0; ng * ng];
        let mut d_sums = vec![0.0; ng * ns];
        (self.global.jacobian)(self.p, &q, &v, &mut d_global, &mut d_sums);
        let mut j = vec![0.0; n * n];
        for r in 0..ng {
            j[(g0 + r) * n + g0..(g0 + r) * n + g0 + ng]
                .copy_from_slice(&d_global[r * ng..(r + 1) * ng]);
        }
        let xg = &x[g0..g0 + ng];
        let mut prelude = JacobianPrelude::UNSET;
        self.prelude(&q, xg, &ug, |fs| fs.prelude_jacobian, &mut prelude);
        for (mi, m) in self.members.iter().enumerate() {
            let fs = self.family(m);
            let (no, nt) = (fs.states.len(), fs.sums.len());
            let uf = &at.members[mi];
            let own = &x[m.offset..m.offset + no];
            let v = Vars {
                own,
                global: xg,
                ext_own: uf,
                ext_global: &ug,
                jacobian_prelude: &prelude,
                ..Vars::EMPTY
            };
            let (mut ro, mut rg, mut so, mut sg) = (
                vec![0.0; no * no],
                vec![0.0; no * ng],
                vec![0.0; nt * no],
                vec![0.0; nt * ng],
            );
            let mut blocks = FamilyJacobian {
                rates_own: &mut ro,
                rates_global: &mut rg,
                sums_own: &mut so,
                sums_global: &mut sg,
            };
            (fs.jacobian)(self.p, &q, &v, m.index, &mut blocks);
            for r in 0..no {
                let row = (m.offset + r) * n;
                j[row + m.offset..row + m.offset + no].copy_from_slice(&ro[r * no..(r + 1) * no]);
                j[row + g0..row + g0 + ng].copy_from_slice(&rg[r * ng..(r + 1) * ng]);
            }
            // The global rates see this member through its sum terms.
            for r in 0..ng {
                let row = (g0 + r) * n;
                for (k, &s) in fs.sums.iter().enumerate() {
                    let h = d_sums[r * ns + s];
                    if h == 0.0 {
                        continue;
                    }
                    for c in 0..no {
                        j[row + m.offset + c] += h * so[k * no + c];
                    }
                    for c in 0..ng {
                        j[row + g0 + c] += h * sg[k * ng + c];
                    }
                }
            }
        }
        j
    }

    /// The entries that the free coordinates bring, as columns and their rows: every
    /// row of a free state's column, and the free states' rows of every hydraulic
    /// column the mechanics read (the others' are exactly zero: no acceleration reads
    /// them).
    fn free_entries(&self) -> impl Iterator<Item = (usize, std::ops::Range<usize>)> + '_ {
        let (n, f0) = (self.len, self.free_offset);
        (0..n).filter_map(move |c| {
            if c < f0 {
                self.mechanical[c].then_some((c, f0..n))
            } else {
                Some((c, 0..n))
            }
        })
    }

    /// The Jacobian's entries that the free coordinates bring
    /// ([`System::free_entries`]), by forward differences of the rates; none without
    /// free coordinates. The accelerations of each difference take two solves from
    /// the reactions converged at `x` ([`Until::Solves`]), where converging each
    /// would cost three or four.
    ///
    /// With `reuse_members`, a difference in one member's states takes every other
    /// member's motions and stages from the base evaluation's, and one in a free
    /// state that moves no coordinate (a controller's) takes them all (the same
    /// bits: a unit test compares the columns both ways).
    fn free_columns(&self, t: f64, x: &[f64], j: &mut [f64], reuse_members: bool) {
        let (n, f0) = (self.len, self.free_offset);
        if f0 == n {
            return;
        }
        let mut base = vec![0.0; n];
        self.rhs(t, x, &mut base);
        // Without a solution at `x` the differences converge each of theirs.
        let from = if base[f0..].iter().all(|v| v.is_finite()) {
            self.recent_reactions.borrow().last().cloned()
        } else {
            None
        };
        // The base keeps its members' motions and stages: a difference in one
        // member's states computes that member's alone.
        let mut kept = None;
        if let Some(from) = &from {
            let keep = Differenced {
                from,
                reuse: Reuse::Keep(&mut kept),
            };
            self.rates(t, x, &mut base, Some(keep));
        }
        let q = self.coords(t, x);
        let mut moved = x.to_vec();
        let mut rates = vec![0.0; n];
        for (c, rows) in self.free_entries() {
            let floor = if c < f0 { 1e-6 } else { 1.0 };
            let h = 1e-7 * x[c].abs().max(floor);
            moved[c] = x[c] + h;
            // A member's states change that member's motion and stages alone; a
            // free state that moves no coordinate (a controller's) changes none.
            let changed = if c < self.global_offset {
                self.member_of(c).map(Some)
            } else if c >= f0 && self.coords(t, &moved) == q {
                Some(None)
            } else {
                None
            };
            let reuse = match (&kept, changed) {
                (Some(kept), Some(changed)) if reuse_members => Reuse::Members(kept, changed),
                _ => Reuse::Compute,
            };
            let differenced = from.as_ref().map(|from| Differenced { from, reuse });
            self.rates(t, &moved, &mut rates, differenced);
            moved[c] = x[c];
            for r in rows {
                j[r * n + c] = (rates[r] - base[r]) / h;
            }
        }
    }

    /// The member whose states hold state `c`, as its family and index.
    fn member_of(&self, c: usize) -> Option<(usize, usize)> {
        self.members.iter().find_map(|m| {
            let fs = self.family(m);
            (m.offset..m.offset + fs.states.len())
                .contains(&c)
                .then_some((fs.family, m.index))
        })
    }

    /// `J·v` at `(t, x)`, reusing the last Jacobian while the state is the same.
    pub fn jacobian_times(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]) {
        let fresh = matches!(&*self.jacobian.borrow(), Some(c) if c.t == t && c.x.as_slice() == x);
        if !fresh {
            let next = self.newton_jacobian(t, x, self.jacobian.borrow().as_ref());
            *self.jacobian.borrow_mut() = Some(next);
        }
        let cache = self.jacobian.borrow();
        let j = &cache.as_ref().expect("just computed").j;
        let n = self.len;
        out.fill(0.0);
        // The integrator assembles its matrix from products with unit vectors, one
        // per column: the columns that `v` leaves out are skipped, not multiplied.
        for (c, &vc) in v.iter().enumerate() {
            if vc == 0.0 {
                continue;
            }
            for (r, o) in out.iter_mut().enumerate() {
                *o += j[r * n + c] * vc;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use super::FREE_COLUMNS_EVERY;
    use crate::model::drive::{DEG, RPM};
    use crate::physics::dynamics::{Controller, Free};

    /// The free coordinates' Jacobian columns with the members' motions and stages
    /// taken from the base where one member's states differ, or a controller's,
    /// are those computed afresh, to the bit, for a free shaft with friction and a
    /// yoke under a constant force or a controller (the rods' moving spin
    /// constraint the accelerations iterate on too).
    #[test]
    fn a_member_s_difference_takes_the_others_from_the_base_to_the_bit() {
        let p = crate::model::params::reference();
        let (speed, yoke) = (Drive::constant(1500.0, RPM), Drive::constant(30.0, DEG));
        let free = |start: [f64; 2], force| {
            Coordinate::Free(Free {
                force,
                inertia: 1.0,
                start,
            })
        };
        let law = |force: f64| Forcing::Law(Arc::new(move |_: f64, _: &Coords| force));
        let command = Drive::constant(25.0, DEG);
        let gains = crate::study::scenario::Control::reference();
        let controller = Forcing::Controller(Controller {
            command: &command,
            kp: gains.kp,
            ki: gains.ki,
            kd: gains.kd,
            lag: gains.lag,
            area: p.ARAM,
            p_max: p.PmaxH,
        });
        for yoke_force in [law(-2.0e4), controller] {
            let columns = |reuse_members: bool| {
                let coordinates = vec![
                    free([0.0, speed.at(0.0).v], law(-100.0)),
                    free([yoke.at(0.0).v, 0.0], yoke_force.clone()),
                ];
                let mut sys = System::with_coordinates(&p, coordinates, Externs::for_model(&p))
                    .expect("the reference pump");
                sys.friction = true;
                let x: Vec<f64> = sys
                    .initial()
                    .iter()
                    .enumerate()
                    .map(|(k, v)| v * (1.0 + 0.01 * (k % 7) as f64))
                    .collect();
                let n = sys.len;
                // A base whose accelerations solve, so that the differences start
                // from its reactions and keep its members' motions.
                let mut dx = vec![0.0; n];
                sys.rhs(1e-4, &x, &mut dx);
                assert!(dx.iter().all(|v| v.is_finite()));
                let mut j = vec![0.0; n * n];
                sys.free_columns(1e-4, &x, &mut j, reuse_members);
                (j, sys)
            };
            let ((reused, sys), (fresh, _)) = (columns(true), columns(false));
            let (n, f0) = (sys.len, sys.free_offset);
            // The comparison means something only if a member's pressure moves the
            // accelerations, and a controller's pressure the yoke's acceleration.
            let member = (0..sys.global_offset)
                .find(|&c| sys.mechanical[c])
                .expect("a member state the mechanics read");
            assert!((f0..n).any(|r| reused[r * n + member] != 0.0));
            if let Some((k, at, _)) = sys.controllers().next() {
                let (_, yoke) = sys.free().find(|&(c, _)| c == k).expect("a free yoke");
                assert_ne!(reused[(yoke + 1) * n + at + 1], 0.0);
            }
            for (k, (a, b)) in reused.iter().zip(&fresh).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "J[{}][{}]: {a:e} reused, {b:e} afresh",
                    k / n,
                    k % n
                );
            }
        }
    }

    /// The integrator's Jacobians (`jacobian_times`) compute the free coordinates'
    /// entries at the first and at every [`FREE_COLUMNS_EVERY`]-th after, evaluating
    /// the rates for their differences only then, and take the last ones' in between;
    /// the computed entries are the exact Jacobian's there (to its differences' warm
    /// start), and the hydraulics' blocks are those at each one's own state, to the bit.
    #[test]
    fn the_integrator_s_jacobians_compute_the_free_entries_every_so_often() {
        let p = crate::model::params::reference();
        let (speed, yoke) = (Drive::constant(1500.0, RPM), Drive::constant(30.0, DEG));
        let shaft = Coordinate::Free(Free {
            force: Forcing::Law(Arc::new(|_: f64, _: &Coords| -100.0)),
            inertia: 1.0,
            start: [0.0, speed.at(0.0).v],
        });
        let sys = System::with_coordinates(
            &p,
            vec![shaft, Coordinate::Position(&yoke)],
            Externs::for_model(&p),
        )
        .expect("the reference pump");
        let n = sys.len;
        let free: Vec<usize> = sys
            .free_entries()
            .flat_map(|(c, rows)| rows.map(move |r| r * n + c))
            .collect();
        let (_, angle) = sys.free().next().expect("a free shaft");
        let x0 = sys.initial();
        let (mut unit, mut product) = (vec![0.0; n], vec![0.0; n]);
        unit[0] = 1.0;
        let mut computed: Option<Vec<f64>> = None;
        for k in 0..=FREE_COLUMNS_EVERY {
            // A time and state that move from each Jacobian to the next, the shaft's
            // angle with them.
            let t = 1e-4 * (1 + k) as f64;
            let mut x: Vec<f64> = x0
                .iter()
                .enumerate()
                .map(|(i, v)| v * (1.0 + 1e-3 * (k * (1 + i % 5)) as f64))
                .collect();
            x[angle] += 0.01 * k as f64;
            let before = sys.counters();
            sys.jacobian_times(t, &x, &unit, &mut product);
            let after = sys.counters();
            let fresh = k % FREE_COLUMNS_EVERY == 0;
            assert_eq!(
                after.jacobian_evals,
                before.jacobian_evals + 1,
                "Jacobian {k}"
            );
            assert_eq!(
                after.rhs_evals > before.rhs_evals,
                fresh,
                "Jacobian {k}'s differences"
            );
            // The cached Jacobian (the field), not a call of `System::jacobian`.
            let cache = sys.jacobian.borrow();
            let next = cache.as_ref().expect("the Jacobian just cached");
            assert_eq!(next.free_age, k % FREE_COLUMNS_EVERY, "Jacobian {k}");
            let blocks = sys.hydraulic_jacobian(t, &x);
            for (e, (a, b)) in next.j.iter().zip(&blocks).enumerate() {
                if !free.contains(&e) {
                    assert_eq!(
                        a.to_bits(),
                        b.to_bits(),
                        "Jacobian {k}, J[{}][{}]",
                        e / n,
                        e % n
                    );
                }
            }
            let entries: Vec<f64> = free.iter().map(|&e| next.j[e]).collect();
            if fresh {
                let exact = sys.jacobian(t, &x);
                for &e in &free {
                    // Against the largest free entry of its row: the exact blocks
                    // in a hydraulic row can be far larger.
                    let scale = free
                        .iter()
                        .filter(|&&f| f / n == e / n)
                        .fold(f64::MIN_POSITIVE, |m, &f| m.max(exact[f].abs()));
                    assert!(
                        (next.j[e] - exact[e]).abs() <= 1e-6 * scale,
                        "Jacobian {k}, J[{}][{}]: {:e} against {:e}",
                        e / n,
                        e % n,
                        next.j[e],
                        exact[e]
                    );
                }
                // At another state they are other numbers.
                if let Some(then) = &computed {
                    assert_ne!(&entries, then, "Jacobian {k}");
                }
                computed = Some(entries);
            } else {
                assert_eq!(Some(&entries), computed.as_ref(), "Jacobian {k}");
            }
        }
    }
}
