//! The hydraulics' tables: states, runtime functions and each scope's system.

use super::super::rust::RustFiles;
use crate::stages::{Group, Holder};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// The symbols that the functions `keep` admits read, as `pick` numbers them.
    pub(super) fn symbols_read(
        &self,
        keep: impl Fn(&crate::plan::Function) -> bool,
        pick: impl Fn(&crate::sym::Sym) -> Option<usize>,
    ) -> std::collections::BTreeSet<usize> {
        let plan = self.plan;
        let mut roots = Vec::new();
        for f in plan.functions.iter().filter(|f| keep(f)) {
            f.ret.roots(&mut roots);
        }
        plan.low
            .g
            .topo(&roots)
            .into_iter()
            .filter_map(|n| match plan.low.g.node(n) {
                crate::sym::Node::Sym(s) => pick(s),
                _ => None,
            })
            .collect()
    }

    /// For each runtime-function slot, whether any of these functions reads it.
    pub(super) fn read_by(&self, functions: &[String], slots: &[usize]) -> Vec<bool> {
        let read = self.symbols_read(
            |f| functions.contains(&f.name),
            |s| match s {
                crate::sym::Sym::Extern(k) => Some(*k as usize),
                _ => None,
            },
        );
        slots.iter().map(|k| read.contains(k)).collect()
    }

    /// For each of `states` (state ids), whether the mechanics read it: the reaction
    /// solve, the friction, the loads, the bodies' motion, mass and joints, and the free
    /// coordinates' generalized forces and inertia. A state they do not read (an oil
    /// volume kept for its balance) moves no free coordinate's acceleration.
    fn read_by_mechanics(&self, states: &[usize]) -> Vec<bool> {
        use crate::plan::Kind;
        let read = self.symbols_read(
            |f| {
                matches!(
                    f.kind,
                    Kind::Reaction
                        | Kind::Coefficients
                        | Kind::Friction
                        | Kind::Load
                        | Kind::Body
                        | Kind::Mass
                        | Kind::Joint
                        | Kind::Dynamics
                )
            },
            |s| match s {
                crate::sym::Sym::State(k) => Some(*k as usize),
                _ => None,
            },
        );
        states.iter().map(|k| read.contains(k)).collect()
    }

    /// The states, runtime functions and the family and global systems of the
    /// hydraulics, as tables.
    pub(super) fn system_tables(&self) -> TokenStream {
        let plan = self.plan;
        let model = plan.low.model;
        let layout = &plan.layout;
        let count = proc_macro2::Literal::usize_unsuffixed;
        let ids = |list: &[usize]| {
            let l = list.iter().map(|&k| count(k));
            quote!(&[#(#l),*])
        };
        let states = model.states.iter().map(|st| {
            let (name, unit, doc) = (&st.name, st.dim.to_string(), st.doc.clone().unwrap_or_default());
            let source = super::super::provenance::of(model, st.family, "state", &st.name);
            let family = match st.family {
                Some(f) => {
                    let f = count(f);
                    quote!(Some(#f))
                }
                None => quote!(None),
            };
            quote!(StateInfo { name: #name, family: #family, unit: #unit, doc: #doc, source: #source })
        });
        let externs = model.externs.iter().map(|e| {
            let (name, unit, doc) = (&e.name, e.dim.to_string(), e.doc.clone().unwrap_or_default());
            let source = super::super::provenance::of(model, None, "extern", &e.name);
            let args = e.args.iter().map(|(a, _)| a);
            quote!(ExternInfo { name: #name, args: &[#(#args),*], unit: #unit, doc: #doc, source: #source })
        });
        let slot_funcs = |slots: &[usize]| {
            ids(&slots
                .iter()
                .map(|&k| plan.low.externs[k].func)
                .collect::<Vec<_>>())
        };
        let has = |name: &str| plan.functions.iter().any(|f| f.name == name);
        let families = model.families.iter().enumerate().filter_map(|(f, fam)| {
            let index = &fam.index;
            let rates = format_ident!("family_{}_rates", index);
            if !has(&rates.to_string()) {
                return None;
            }
            let jacobian = format_ident!("family_{}_jacobian", index);
            let init = format_ident!("family_{}_init", index);
            let args = format_ident!("family_{}_extern_args", index);
            let (states, externs, sums) = (
                ids(&layout.family_states[f]),
                slot_funcs(&layout.family_externs[f]),
                ids(&layout.family_sums[f]),
            );
            let for_rates = self.read_by(
                &[rates.to_string(), jacobian.to_string(), init.to_string()],
                &layout.family_externs[f],
            );
            let mechanics = self.read_by_mechanics(&layout.family_states[f]);
            let i = format_ident!("{}", crate::naming::index_ident(model, f));
            let (init_call, rates_call, jacobian_call) = (
                self.call(&init.to_string(), None),
                self.call(&rates.to_string(), None),
                self.call(&jacobian.to_string(), None),
            );
            let (prelude_rates, states_rates, prelude_jacobian, member_rates) = (
                self.filler(Holder::Prelude(Group::Rates), Some(f), false),
                self.filler(Holder::States(Group::Rates), Some(f), false),
                self.filler(Holder::Prelude(Group::Jacobian), Some(f), false),
                self.filler(Holder::Member(Group::Rates), Some(f), true),
            );
            let add_terms = super::add_into_sums(&layout.family_sums[f], quote!(s));
            let f = count(f);
            Some(quote!(FamilySystem {
                family: #f,
                states: #states,
                externs: #externs,
                for_rates: &[#(#for_rates),*],
                read_by_mechanics: &[#(#mechanics),*],
                sums: #sums,
                extern_args: |p, q, i, out| out.copy_from_slice(&crate::#args(p, q, i)),
                prelude_rates: #prelude_rates,
                states_rates: #states_rates,
                prelude_jacobian: #prelude_jacobian,
                member_rates: #member_rates,
                init: |p, q, v, #i, out| out.copy_from_slice(&#init_call),
                rates: |p, q, v, #i, rates, sums| {
                    let (r, s) = #rates_call;
                    rates.copy_from_slice(&r);
                    #add_terms
                },
                jacobian: |p, q, v, #i, out| {
                    let (a, b, c, d) = #jacobian_call;
                    copy_rows(&a, out.rates_own);
                    copy_rows(&b, out.rates_global);
                    copy_rows(&c, out.sums_own);
                    copy_rows(&d, out.sums_global);
                },
            }))
        });
        let families: Vec<_> = families.collect();
        // The Jacobians' closures copy their blocks' rows: a model without hydraulics
        // has none.
        let copy_rows = (!families.is_empty() || has("global_rates")).then(|| {
            quote! {
                /// Copies rows into a row-major slice.
                fn copy_rows<const N: usize>(rows: &[[f64; N]], out: &mut [f64]) {
                    for (k, row) in rows.iter().enumerate() {
                        out[k * N..(k + 1) * N].copy_from_slice(row);
                    }
                }
            }
        });
        let global = if has("global_rates") {
            let (states, externs, n_sums) = (
                ids(&layout.global_states),
                slot_funcs(&layout.global_externs),
                count(plan.low.sums.len()),
            );
            let for_rates = self.read_by(
                &[
                    "global_rates".into(),
                    "global_jacobian".into(),
                    "global_init".into(),
                ],
                &layout.global_externs,
            );
            let mechanics = self.read_by_mechanics(&layout.global_states);
            quote!(Some(GlobalSystem {
                states: #states,
                externs: #externs,
                for_rates: &[#(#for_rates),*],
                read_by_mechanics: &[#(#mechanics),*],
                n_sums: #n_sums,
                extern_args: |p, q, out| out.copy_from_slice(&crate::global_extern_args(p, q)),
                init: |p, q, v, out| out.copy_from_slice(&crate::global_init(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources)),
                rates: |p, q, v, out| out.copy_from_slice(&crate::global_rates(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources)),
                jacobian: |p, q, v, states, sums| {
                    let (a, b) = crate::global_jacobian(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources);
                    copy_rows(&a, states);
                    copy_rows(&b, sums);
                },
            }))
        } else {
            quote!(None)
        };
        let holder_vars: Vec<_> = Holder::ALL
            .iter()
            .map(|h| format_ident!("{}", h.var()))
            .collect();
        let holder_types: Vec<_> = Holder::ALL
            .iter()
            .map(|h| format_ident!("{}", h.type_name()))
            .collect();
        let holder_docs = Holder::ALL.map(|h| match h {
            Holder::Prelude(g) => format!(" What the members share at this instant in their {}: the tables' prelude functions fill it before the members' calls read it.", g.name()),
            Holder::Member(g) => format!(" What the member's {} share at this instant: the member's table fills it before the member's calls read it.", g.name()),
            Holder::Motion(g) => format!(" What the member's {} share at these positions and velocities: the member's table fills it before the member stage and the member's calls read it.", g.name()),
            Holder::States(g) => format!(" What the members share in their {} that reads the global states: the tables' states functions fill it at every call, before the members' calls read it.", g.name()),
            Holder::Global => " What the global reaction blocks share at this instant: the global solve's `stage` fills it before the solves.".into(),
            Holder::GlobalMotion => " What the global reaction blocks share at these positions and velocities: the global solve's `motion` fills it before the stage.".into(),
        });
        let (ns, ne, nf) = (
            count(model.states.len()),
            count(model.externs.len()),
            count(families.len()),
        );
        quote! {
            /// Where a generated function reads the hydraulics and the reactions: a
            /// family member's own states, runtime values and reactions, the global
            /// ones, the family sums and the reaction sums.
            #[derive(Clone, Copy, Debug)]
            pub struct Vars<'a> {
                /// The member's hydraulic states.
                pub own: &'a [f64],
                /// The global hydraulic states.
                pub global: &'a [f64],
                /// The member's runtime-function values, slot by slot.
                pub ext_own: &'a [f64],
                /// The global runtime-function values.
                pub ext_global: &'a [f64],
                /// The family sums of the hydraulics.
                pub sums: &'a [f64],
                /// The member's reactions (and friction slots).
                pub lam_own: &'a [f64],
                /// The global reactions (and friction slots).
                pub lam_global: &'a [f64],
                /// The reaction sums over family members.
                pub lam_sums: &'a [f64],
                /// The weight of each source's terms in the reaction solve: all ones
                /// for the whole solve, one 1 for a source's contribution.
                pub sources: &'a [f64],
                #(#[doc = #holder_docs] pub #holder_vars: &'a #holder_types,)*
            }

            impl Default for Vars<'_> {
                fn default() -> Self {
                    Vars::EMPTY
                }
            }

            impl Vars<'_> {
                /// No hydraulics: what kinematic functions read.
                pub const EMPTY: Vars<'static> = Vars { own: &[], global: &[], ext_own: &[], ext_global: &[], sums: &[], lam_own: &[], lam_global: &[], lam_sums: &[], sources: &[1.0; N_SOURCES], #(#holder_vars: &#holder_types::UNSET),* };
            }

            /// A hydraulic state of the model (a chamber pressure, an accumulator volume).
            #[derive(Clone, Copy, Debug)]
            pub struct StateInfo {
                /// Its name in the model.
                pub name: &'static str,
                /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
                pub family: Option<usize>,
                /// The SI unit.
                pub unit: &'static str,
                /// The model's doc comment on it.
                pub doc: &'static str,
                /// The model entity that declares it, as `file: item`.
                pub source: &'static str,
            }

            /// A function of the model that the runtime computes.
            #[derive(Clone, Copy, Debug)]
            pub struct ExternInfo {
                /// Its name in the model.
                pub name: &'static str,
                /// The names of its arguments.
                pub args: &'static [&'static str],
                /// The SI unit of its value.
                pub unit: &'static str,
                /// The model's doc comment on it.
                pub doc: &'static str,
                /// The model entity that declares it, as `file: item`.
                pub source: &'static str,
            }

            /// A member's Jacobian blocks, each row-major.
            #[derive(Debug)]
            pub struct FamilyJacobian<'a> {
                /// d(own rates)/d(own states)
                pub rates_own: &'a mut [f64],
                /// d(own rates)/d(global states)
                pub rates_global: &'a mut [f64],
                /// d(own sum terms)/d(own states)
                pub sums_own: &'a mut [f64],
                /// d(own sum terms)/d(global states)
                pub sums_global: &'a mut [f64],
            }

            /// The hydraulics of one family's members.
            #[derive(Clone, Copy, Debug)]
            pub struct FamilySystem {
                /// For each of `externs`, whether the rates, their Jacobian or the
                /// initial values read it (the others serve outputs and loads).
                pub for_rates: &'static [bool],
                /// For each of `states`, whether the mechanics (the reaction solve,
                /// loads, bodies, generalized forces and inertia) read it: one they do
                /// not read moves no free coordinate's acceleration.
                pub read_by_mechanics: &'static [bool],
                /// Its family, an index into [`crate::FAMILIES`].
                pub family: usize,
                /// The member's states, as indices into [`STATES`].
                pub states: &'static [usize],
                /// The runtime function of each of the member's slots, as indices into
                /// [`EXTERNS`].
                pub externs: &'static [usize],
                /// The global sum each of the member's sum terms adds to.
                pub sums: &'static [usize],
                /// The arguments of the member's runtime-function calls, slot by slot.
                pub extern_args: fn(&Params, &Coords, usize, &mut [f64]),
                /// Fills the family's prelude of `rates` from the global variables of
                /// `v`: what its members share at one instant that reads no state.
                pub prelude_rates: PreludeFn<RatesPrelude>,
                /// Fills the family's states tier of `rates`, from the global states
                /// of `v` and its prelude of `rates`: what the members share that
                /// reads the global states, for every call.
                pub states_rates: PreludeFn<RatesStates>,
                /// Fills the family's prelude of `jacobian`.
                pub prelude_jacobian: PreludeFn<JacobianPrelude>,
                /// Fills one member's stage of `rates`, from the prelude of `rates`:
                /// what its rates compute before they read its states, the same for
                /// every iterate at one instant.
                pub member_rates: MemberStageFn<RatesMember>,
                /// The member's initial states.
                pub init: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
                /// The rates of the member's states into the first slice, and its sum
                /// terms added to the family sums in the second (every slot, as
                /// [`GlobalSystem::n_sums`] counts them) at the slots `sums` lists.
                pub rates: fn(&Params, &Coords, &Vars, usize, &mut [f64], &mut [f64]),
                /// The Jacobian blocks of the member's rates and sum terms.
                pub jacobian: fn(&Params, &Coords, &Vars, usize, &mut FamilyJacobian),
            }

            /// The hydraulics at global scope.
            #[derive(Clone, Copy, Debug)]
            pub struct GlobalSystem {
                /// As [`FamilySystem::for_rates`].
                pub for_rates: &'static [bool],
                /// As [`FamilySystem::read_by_mechanics`], for `states`.
                pub read_by_mechanics: &'static [bool],
                /// The global states, as indices into [`STATES`].
                pub states: &'static [usize],
                /// The runtime function of each global slot, as indices into [`EXTERNS`].
                pub externs: &'static [usize],
                /// How many family sums the global rates read.
                pub n_sums: usize,
                /// The arguments of the global runtime-function calls, slot by slot.
                pub extern_args: fn(&Params, &Coords, &mut [f64]),
                /// The initial global states.
                pub init: fn(&Params, &Coords, &Vars, &mut [f64]),
                /// The rates of the global states.
                pub rates: fn(&Params, &Coords, &Vars, &mut [f64]),
                /// d(rates)/d(global states) and d(rates)/d(sums), row-major.
                pub jacobian: fn(&Params, &Coords, &Vars, &mut [f64], &mut [f64]),
            }

            /// Every state of the model.
            pub static STATES: [StateInfo; #ns] = [#(#states),*];
            /// Every runtime function of the model.
            pub static EXTERNS: [ExternInfo; #ne] = [#(#externs),*];
            /// The hydraulics of each family that has any.
            pub static FAMILY_SYSTEMS: [FamilySystem; #nf] = [#(#families),*];
            /// The global hydraulics, if the model has any.
            pub static GLOBAL_SYSTEM: Option<GlobalSystem> = #global;

            #copy_rows
        }
    }
}
