//! The reaction solve's tables: components, blocks, and each scope's solve.

use super::super::rust::RustFiles;
use super::super::solve::Factors;
use super::body_index;
use crate::stages::{Group, Holder};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// The reaction components and the solve of each scope, as tables.
    pub(super) fn reaction_tables(&self) -> TokenStream {
        let plan = self.plan;
        let model = plan.low.model;
        let count = proc_macro2::Literal::usize_unsuffixed;
        let n = plan.low.reaction_count();
        let infos = (0..n).map(|k| {
            let j = plan.low.reaction_joint(k);
            let joint = &model.joints[j];
            let c = k - plan.low.reaction_base(j);
            let (moment, dir) = if c < joint.force.len() {
                (false, &joint.force[c])
            } else {
                (true, &joint.moment[c - joint.force.len()])
            };
            let along = model.source.text.get(dir.span.range()).unwrap_or("?").to_string();
            let (name, source) = (&joint.name, super::super::provenance::of(model, joint.family, "joint", &joint.name));
            let family = match joint.family {
                Some(f) => {
                    let f = count(f);
                    quote!(Some(#f))
                }
                None => quote!(None),
            };
            let (fi, ti) = (body_index(joint.from), body_index(joint.to));
            quote!(ReactionInfo { joint: #name, family: #family, moment: #moment, along: #along, from: #fi, to: #ti, source: #source })
        });
        let families = plan.reactions.scopes.iter().filter_map(|s| {
            let f = s.family?;
            let index = &model.families[f].index;
            let solve = format_ident!("reactions_{}", index);
            let i = format_ident!("{}", crate::naming::index_ident(model, f));
            let (sums, first, n_sums) = match &s.sums {
                Some((name, first, n)) => {
                    let slots: Vec<usize> = (*first..first + n).collect();
                    let add = super::add_into_sums(&slots, self.call(name, None));
                    (quote!(|p, q, v, #i, sums| { #add }), *first, *n)
                }
                None => (quote!(|_, _, _, _, _| {}), 0, 0),
            };
            let nfr = s.friction.as_ref().map_or(0, |f| f.1);
            let friction = match &s.friction {
                Some((name, _)) => {
                    let call = self.call(name, None);
                    quote!(|p, q, v, #i, out| out.copy_from_slice(&#call))
                }
                None => quote!(|_, _, _, _, _| {}),
            };
            let prelude = self.filler(Holder::Prelude(Group::Reactions), s.family, false);
            let prelude_reads_accelerations = self
                .plan
                .stages
                .stages
                .iter()
                .find(|st| st.holder == Holder::Prelude(Group::Reactions) && st.family == s.family)
                .is_some_and(|st| {
                    !self
                        .symbols_read(
                            |f| f.name == st.function,
                            |sym| matches!(sym, crate::sym::Sym::Coord { order: 2, .. }).then_some(0),
                        )
                        .is_empty()
                });
            // The motion, then the blocks factored at it.
            let motion: Vec<_> = self.stage_call(Holder::Motion(Group::Reactions), s.family).into_iter().collect();
            let Factors { function, field, .. } = Factors::of(self.plan, s);
            let member_motion = quote! {
                |p, q, v, #i, out| {
                    #(#motion;)*
                    out.#field = crate::#function(p, q, &crate::Vars { reactions_motion: out, ..*v }, #i);
                }
            };
            let member_stage = self.filler(Holder::Member(Group::Reactions), s.family, true);
            // A model that declares sources weighs every term of a balance by its
            // source (they partition the terms), so the blocks' right-hand sides and the
            // sums vanish where these sources' weights do. Without sources every term
            // weighs 1 and the list is empty.
            let held: Vec<&String> = s
                .blocks
                .iter()
                .map(|b| &b.rhs)
                .chain(s.sums.as_ref().map(|(name, _, _)| name))
                .collect();
            let sources = self
                .symbols_read(
                    |f| held.contains(&&f.name),
                    |sym| match sym {
                        crate::sym::Sym::Source(k) => Some(*k as usize),
                        _ => None,
                    },
                )
                .into_iter()
                .map(count);
            let (f, nr, first, n_sums, n_friction) = (count(f), count(s.n + nfr), count(first), count(n_sums), count(nfr));
            let ids = plan.layout.family_reactions[s.family?].iter().map(|&k| count(k));
            Some(quote!(FamilyReactions {
                family: #f,
                reactions: &[#(#ids),*],
                first_sum: #first,
                n_sums: #n_sums,
                n_friction: #n_friction,
                sources: &[#(#sources),*],
                prelude: #prelude,
                prelude_reads_accelerations: #prelude_reads_accelerations,
                member_motion: #member_motion,
                member_stage: #member_stage,
                friction: #friction,
                solve: |p, q, v, i, lam| {
                    let lam: &mut [f64; #nr] = lam.try_into().expect("a slice of the family's reaction count");
                    crate::#solve(p, q, v, i, lam)
                },
                sums: #sums,
            }))
        });
        let families: Vec<_> = families.collect();
        let global = match plan.reactions.scopes.iter().find(|s| s.family.is_none()) {
            Some(s) => {
                let nfr = s.friction.as_ref().map_or(0, |f| f.1);
                let nr = count(s.n + nfr);
                let ids = plan.layout.global_reactions.iter().map(|&k| count(k));
                let ns = count(plan.reactions.n_sums);
                let friction = match &s.friction {
                    Some((name, _)) => {
                        let call = self.call(name, None);
                        quote!(|p, q, v, out| out.copy_from_slice(&#call))
                    }
                    None => quote!(|_, _, _, _| {}),
                };
                let nfr = count(nfr);
                let motion: Vec<_> = self
                    .stage_call(Holder::GlobalMotion, None)
                    .into_iter()
                    .collect();
                let Factors {
                    function, field, ..
                } = Factors::of(self.plan, s);
                let motion = quote! {
                    |p, q, v, out| {
                        #(#motion;)*
                        out.#field = crate::#function(p, q, &crate::Vars { global_motion: out, ..*v });
                    }
                };
                let stage = self.filler(Holder::Global, None, false);
                quote!(Some(GlobalReactions {
                    reactions: &[#(#ids),*],
                    n_sums: #ns,
                    n_friction: #nfr,
                    motion: #motion,
                    stage: #stage,
                    friction: #friction,
                    solve: |p, q, v, lam| {
                        let lam: &mut [f64; #nr] = lam.try_into().expect("a slice of the global reaction count");
                        crate::reactions_global(p, q, v, lam)
                    },
                }))
            }
            None => quote!(None),
        };
        let (n, nf) = (count(n), count(families.len()));
        quote! {
            /// One reaction component: the joint, whether it is a moment, its direction
            /// as the model writes it, and the bodies (index into [`BODIES`], `None`
            /// for the case) it acts between, with +λ on `to` and −λ on `from`.
            #[derive(Clone, Copy, Debug)]
            pub struct ReactionInfo {
                /// The joint it belongs to.
                pub joint: &'static str,
                /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
                pub family: Option<usize>,
                /// Whether it is a moment (else a force).
                pub moment: bool,
                /// Its direction, as the model writes it.
                pub along: &'static str,
                /// The body −λ acts on (an index into [`BODIES`]), `None` for the case.
                pub from: Option<usize>,
                /// The body +λ acts on, `None` for the case.
                pub to: Option<usize>,
                /// The model entity that declares it, as `file: item`.
                pub source: &'static str,
            }

            /// A pivot of a reaction block that vanished at run time.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Singular {
                /// The block that is singular.
                pub block: &'static str,
                /// The equation whose pivot vanished.
                pub equation: &'static str,
                /// The unknown it pivots on.
                pub unknown: &'static str,
                /// The pivot.
                pub pivot: f64,
                /// The largest coefficient of the block, to judge the pivot against.
                pub scale: f64,
            }

            impl std::fmt::Display for Singular {
                fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    write!(
                        f,
                        "reaction block `{}` is singular: the pivot of {} in {} is {:e} against coefficients up to {:e}",
                        self.block, self.unknown, self.equation, self.pivot, self.scale
                    )
                }
            }

            impl std::error::Error for Singular {}

            /// Fills a family member's reaction slice.
            pub type MemberSolve = fn(&Params, &Coords, &Vars, usize, &mut [f64]) -> Result<(), Singular>;

            /// A family's reaction solve, member by member.
            #[derive(Clone, Copy, Debug)]
            pub struct FamilyReactions {
                /// Its family, an index into [`crate::FAMILIES`].
                pub family: usize,
                /// Its components, as indices into [`REACTIONS`], in slice order.
                pub reactions: &'static [usize],
                /// The first reaction-sum slot its members add to.
                pub first_sum: usize,
                /// How many reaction-sum slots its members add to.
                pub n_sums: usize,
                /// Fills the family's prelude of the reaction solve from the global
                /// variables of `v`, for `solve`, `sums` and `friction` to read.
                pub prelude: PreludeFn<ReactionsPrelude>,
                /// Whether the prelude reads an acceleration. If it does not, it is
                /// the same for every iterate of the free coordinates'
                /// accelerations at one instant's positions and velocities, as the
                /// motion is.
                pub prelude_reads_accelerations: bool,
                /// Fills a member's motion in the reaction solve from the member's
                /// variables of `v` and the prelude, for `member_stage`, `solve`, `sums`
                /// and `friction` to read through `v.reactions_motion`: what the
                /// member's blocks share that reads no acceleration, the same for
                /// every iterate of the free coordinates' accelerations, and the
                /// blocks factored at it.
                pub member_motion: MemberStageFn<ReactionsMotion>,
                /// Fills a member's stage of the reaction solve from the member's
                /// variables of `v`, the prelude and the motion, for `solve` to read
                /// through `v.reactions_member`: what the member's blocks share at
                /// this instant.
                pub member_stage: MemberStageFn<ReactionsMember>,
                /// Fills the member's reaction slice; reads `v.reactions_member`.
                pub solve: MemberSolve,
                /// Adds the member's terms of the reaction sums into the sums (every
                /// slot, as [`GlobalReactions::n_sums`] counts them) at `first_sum` on;
                /// reads `v.lam_own`.
                pub sums: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
                /// The friction slots, which follow the reactions in the member's
                /// slice, and the function that evaluates them from `v.lam_own`.
                pub n_friction: usize,
                /// Evaluates the friction slots.
                pub friction: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
                /// The sources whose terms its blocks and sums hold, as indices into
                /// [`SOURCES`], ascending: the sources partition the terms and weigh
                /// each, so another source's share (its weight 1, every other 0) leaves
                /// the member's reactions and sums at zero. Empty for a model without
                /// sources, whose terms all weigh 1.
                pub sources: &'static [usize],
            }

            /// The global reaction solve; reads the reaction sums from `v.lam_sums`.
            #[derive(Clone, Copy, Debug)]
            pub struct GlobalReactions {
                /// Its components, as indices into [`REACTIONS`], in slice order.
                pub reactions: &'static [usize],
                /// How many reaction-sum slots it reads.
                pub n_sums: usize,
                /// The friction slots after the reactions, evaluated from `v.lam_global`.
                pub n_friction: usize,
                /// Evaluates the friction slots.
                pub friction: fn(&Params, &Coords, &Vars, &mut [f64]),
                /// Fills the global motion of the reaction solve from the global
                /// variables and the sums of `v`, for `stage`, `solve`, `friction`
                /// and the global generalized forces to read through
                /// `v.global_motion`: what they share that reads no acceleration,
                /// and the global blocks factored at it.
                pub motion: GlobalStageFn<GlobalMotion>,
                /// Fills the global stage of the reaction solve from the global
                /// variables and the sums of `v` and `v.global_motion`, for `solve`
                /// to read through `v.stage`: what the global blocks share at this
                /// instant.
                pub stage: GlobalStageFn<GlobalStage>,
                /// Fills the global reaction slice; reads `v.stage`.
                pub solve: fn(&Params, &Coords, &Vars, &mut [f64]) -> Result<(), Singular>,
            }

            /// Every reaction component of the model.
            pub static REACTIONS: [ReactionInfo; #n] = [#(#infos),*];
            /// The reaction solve of each family that has one.
            pub static FAMILY_REACTIONS: [FamilyReactions; #nf] = [#(#families),*];
            /// The global reaction solve, if the model has joints.
            pub static GLOBAL_REACTIONS: Option<GlobalReactions> = #global;

            /// The largest magnitude, for pivot guards.
            #[must_use]
            pub fn max_abs(xs: &[f64]) -> f64 {
                xs.iter().fold(0.0, |m, x| m.max(x.abs()))
            }

            /// Whether a pivot is finite and above `tolerance` relative to `scale`.
            #[must_use]
            pub fn usable(pivot: f64, scale: f64, tolerance: f64) -> bool {
                pivot.abs() > tolerance * scale
            }

            /// A reaction block: its coefficient pattern, and what its rows (equations)
            /// and columns (unknowns) are.
            #[derive(Clone, Copy, Debug)]
            pub struct BlockInfo {
                /// Its name, as the generated solve and its errors call it.
                pub name: &'static str,
                /// Its size: as many equations as unknowns.
                pub n: usize,
                /// The (row, column) of each coefficient that is not structurally zero.
                pub entries: &'static [(usize, usize)],
                /// What each row is, by entity and component.
                pub equations: &'static [&'static str],
                /// Which reaction each column is.
                pub unknowns: &'static [&'static str],
            }

            /// A reaction block factored at one position and velocity: its
            /// elimination's `K` values that every solve there reads, or, where a
            /// planned pivot vanished, its `E` coefficients for partial pivoting.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub enum Factored<const K: usize, const E: usize> {
                /// The planned elimination's multipliers, eliminated rows and pivots,
                /// in the order the block's solve reads them.
                Planned([f64; K]),
                /// The coefficients, for [`dense_solve`] at each solve.
                Dense([f64; E]),
            }

            impl<const K: usize, const E: usize> Factored<K, E> {
                /// Not yet factored: NaN, so that a solve before the factoring shows.
                pub const UNSET: Self = Factored::Planned([f64::NAN; K]);
            }

            /// Solves a reaction block by Gaussian elimination with partial pivoting:
            /// the fallback of the planned elimination at states where a planned pivot
            /// vanishes.
            ///
            /// # Errors
            /// A column without a pivot above [`crate::PIVOT_TOLERANCE`] relative to the
            /// block's largest coefficient.
            pub fn dense_solve<const N: usize>(info: &BlockInfo, e: &[f64], rhs: &[f64; N]) -> Result<[f64; N], Singular> {
                let mut a = [[0.0; N]; N];
                for (&(r, c), &v) in info.entries.iter().zip(e) {
                    a[r][c] = v;
                }
                let mut b = *rhs;
                let mut rows: [usize; N] = std::array::from_fn(|k| k);
                let scale = max_abs(e);
                for c in 0..N {
                    let p = (c..N)
                        .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
                        .unwrap_or(c);
                    if !usable(a[p][c], scale, crate::PIVOT_TOLERANCE) {
                        return Err(Singular { block: info.name, equation: info.equations[rows[p]], unknown: info.unknowns[c], pivot: a[p][c], scale });
                    }
                    a.swap(c, p);
                    b.swap(c, p);
                    rows.swap(c, p);
                    let (top, below) = a.split_at_mut(c + 1);
                    let pivot_row = &top[c];
                    for (k, row) in below.iter_mut().enumerate() {
                        let l = row[c] / pivot_row[c];
                        if l != 0.0 {
                            for (x, y) in row[c..].iter_mut().zip(&pivot_row[c..]) {
                                *x -= l * y;
                            }
                            b[c + 1 + k] -= l * b[c];
                        }
                    }
                }
                let mut x = [0.0; N];
                for r in (0..N).rev() {
                    let s: f64 = (r + 1..N).map(|k| a[r][k] * x[k]).sum();
                    x[r] = (b[r] - s) / a[r][r];
                }
                Ok(x)
            }
        }
    }
}
