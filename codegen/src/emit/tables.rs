//! `lib.rs` of the generated crate: the support types every module uses and the
//! tables that let the runtime walk the model's entities without naming them.

use super::rust::RustFiles;
use crate::plan::{Kind, Ret, Signature};
use model_dsl::ir::Model;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// For each runtime-function slot, whether any of these functions reads it.
    fn read_by(&self, functions: &[String], slots: &[usize]) -> Vec<bool> {
        let plan = self.plan;
        let mut roots = Vec::new();
        for f in plan
            .functions
            .iter()
            .filter(|f| functions.contains(&f.name))
        {
            f.ret.roots(&mut roots);
        }
        let read: std::collections::BTreeSet<usize> = plan
            .low
            .g
            .topo(&roots)
            .into_iter()
            .filter_map(|n| match plan.low.g.node(n) {
                crate::sym::Node::Sym(crate::sym::Sym::Extern(k)) => Some(*k as usize),
                _ => None,
            })
            .collect();
        slots.iter().map(|k| read.contains(k)).collect()
    }

    /// What the runtime may name of the model, typed, so that renaming or removing it
    /// in the model fails to compile where the runtime uses it: an id per output
    /// (found by name at compile time, so that an added output changes one line), the
    /// case channels, and a trait of the runtime functions the model declares.
    fn contract(&self) -> TokenStream {
        let model = self.plan.low.model;
        let names = model.outputs.iter().map(|o| o.name.as_str());
        let ids = model.outputs.iter().map(|o| {
            let id = format_ident!("{}", o.name.to_uppercase());
            let name = &o.name;
            let doc = format!(" `{}`: {}", o.name, o.doc.clone().unwrap_or_default());
            quote!(#[doc = #doc] pub const #id: OutputId = OutputId::named(#name);)
        });
        let case = model.outputs.iter().filter(|o| o.case).map(|o| {
            let id = format_ident!("{}", o.name.to_uppercase());
            quote!(output::#id)
        });
        let n_case =
            proc_macro2::Literal::usize_unsuffixed(model.outputs.iter().filter(|o| o.case).count());
        let n_outputs = proc_macro2::Literal::usize_unsuffixed(model.outputs.len());
        let coord_ids = model.coords.iter().enumerate().map(|(k, c)| {
            let id = format_ident!("{}", c.name.to_uppercase());
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            let doc = format!(" `{}`: {}", c.name, c.doc.clone().unwrap_or_default());
            quote!(#[doc = #doc] pub const #id: usize = #k;)
        });
        let methods: Vec<_> = model
            .externs
            .iter()
            .map(|e| {
                let m = format_ident!("{}", snake(&e.name));
                let args: Vec<_> = e.args.iter().map(|(a, _)| format_ident!("{}", a)).collect();
                let doc = format!(
                    " `{}`: {} [{}].",
                    e.name,
                    e.doc.clone().unwrap_or_default(),
                    e.dim
                );
                quote!(#[doc = #doc] fn #m(&self, #(#args: f64),*) -> f64;)
            })
            .collect();
        let arms = model.externs.iter().enumerate().map(|(k, e)| {
            let m = format_ident!("{}", snake(&e.name));
            let args = (0..e.args.len()).map(proc_macro2::Literal::usize_unsuffixed);
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            quote!(#k => self.#m(#(args[#args]),*),)
        });
        quote! {
            /// Every output's name, in the order of [`OUTPUTS`].
            pub const OUTPUT_NAMES: [&str; #n_outputs] = [#(#names),*];

            /// An output of the model: an index into [`OUTPUTS`].
            #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
            pub struct OutputId(pub usize);

            impl OutputId {
                /// The output named `name`; a name the model does not declare fails
                /// to compile where it is a constant.
                #[must_use]
                pub const fn named(name: &str) -> OutputId {
                    let mut k = 0;
                    while k < OUTPUT_NAMES.len() {
                        if str_eq(OUTPUT_NAMES[k], name) {
                            return OutputId(k);
                        }
                        k += 1;
                    }
                    panic!("the model declares no output of this name")
                }

                /// What the model declares about it.
                #[must_use]
                pub fn info(self) -> &'static OutputInfo {
                    &OUTPUTS[self.0]
                }
            }

            const fn str_eq(a: &str, b: &str) -> bool {
                let (a, b) = (a.as_bytes(), b.as_bytes());
                if a.len() != b.len() {
                    return false;
                }
                let mut k = 0;
                while k < a.len() {
                    if a[k] != b[k] {
                        return false;
                    }
                    k += 1;
                }
                true
            }

            /// Each output of the model, by name.
            #[allow(non_upper_case_globals)]
            pub mod output {
                use super::OutputId;
                #(#ids)*
            }

            /// Each coordinate of the model, as an index into [`COORDS`].
            pub mod coord {
                #(#coord_ids)*
            }

            /// The forces and moments on the case (`output case`), in declaration
            /// order: the channels the runtime analyses.
            pub const CASE_CHANNELS: [OutputId; #n_case] = [#(#case),*];

            /// The runtime functions the model declares (`extern`), which the runtime
            /// implements: a renamed or removed one fails to compile there.
            #[allow(non_snake_case)]
            pub trait RuntimeFunctions {
                #(#methods)*

                /// Runtime function `func` (an index into [`EXTERNS`]) at `args`.
                fn call(&self, func: usize, args: &[f64]) -> f64 {
                    match func {
                        #(#arms)*
                        _ => f64::NAN,
                    }
                }
            }
        }
    }

    /// A closure that fills the prelude `field` of a `Prelude`, or does nothing when
    /// the group has none.
    fn prelude_filler(&self, field: &str) -> TokenStream {
        match self
            .plan
            .stages
            .stages
            .iter()
            .find(|s| s.field.as_deref() == Some(field))
        {
            Some(stage) => {
                let call = self.call(&stage.function, None);
                let field = format_ident!("{}", field);
                quote!(|p, q, v, out| out.#field = #call)
            }
            None => quote!(|_, _, _, _| {}),
        }
    }

    /// The stages' structs, and the `Prelude` that holds every prelude the runtime
    /// computes.
    fn stage_types(&self) -> TokenStream {
        let stages = &self.plan.stages.stages;
        let structs = stages.iter().map(|s| {
            let ty = format_ident!("{}", s.type_name);
            let doc = format!(
                " The fields [`{}`] computes, named for what they compute.",
                s.function
            );
            let fields: Vec<_> = s.names.iter().map(|n| format_ident!("{}", n)).collect();
            quote! {
                #[doc = #doc]
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct #ty {
                    #(pub #fields: f64,)*
                }

                impl #ty {
                    /// Not yet computed: every field NaN, so that a read before the
                    /// stage is computed shows.
                    pub const UNSET: #ty = #ty { #(#fields: f64::NAN,)* };
                }
            }
        });
        let preludes: Vec<_> = stages.iter().filter(|s| s.field.is_some()).collect();
        let fields: Vec<_> = preludes
            .iter()
            .map(|s| format_ident!("{}", s.field.as_deref().expect("a prelude")))
            .collect();
        let types: Vec<_> = preludes
            .iter()
            .map(|s| format_ident!("{}", s.type_name))
            .collect();
        quote! {
            #(#structs)*

            /// What each family's members share at one instant, per group of
            /// functions the runtime calls together: it computes a group's prelude
            /// with the table's `prelude` function, once, before the members' calls.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Prelude {
                #(pub #fields: #types,)*
            }

            impl Prelude {
                /// Nothing computed yet.
                pub const UNSET: Prelude = Prelude { #(#fields: #types::UNSET,)* };
            }

            /// Computes one group's prelude into a `Prelude`, from the global
            /// variables of the `Vars`.
            pub type PreludeFn = fn(&Params, &Coords, &Vars, &mut Prelude);
        }
    }

    /// The free coordinates' scopes, the drives and the non-ideal components.
    fn dynamics_tables(&self) -> TokenStream {
        let plan = self.plan;
        let model = plan.low.model;
        let d = &plan.dynamics;
        let count = proc_macro2::Literal::usize_unsuffixed;
        let scopes = d.scopes.iter().map(|s| {
            let (force, inertia) = (format_ident!("{}", s.force), format_ident!("{}", s.inertia));
            match s.family {
                Some(f) => {
                    let f = count(f);
                    let index = format_ident!("{}", model.families[s.family.expect("a family")].index);
                    let (force, inertia) = (self.call(&s.force, None), self.call(&s.inertia, None));
                    let prelude = self.prelude_filler(&format!("{index}_dynamics"));
                    quote!(GeneralizedScope {
                        family: Some(#f),
                        prelude: #prelude,
                        force: |p, q, v, #index| #force,
                        inertia: |p, q, v, #index| #inertia,
                    })
                }
                None => quote!(GeneralizedScope {
                    family: None,
                    prelude: |_, _, _, _| {},
                    force: |p, q, v, _| crate::#force(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources),
                    inertia: |p, q, v, _| crate::#inertia(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources),
                }),
            }
        });
        let drives = d.drives.iter().map(|x| {
            let name = &model.joints[x.joint].name;
            let (j, c, k) = (count(x.joint), count(x.coord), count(x.component));
            quote!(DriveInfo { name: #name, joint: #j, coord: #c, component: #k })
        });
        let non_ideal = d.non_ideal.iter().map(|&k| count(k));
        let (ns, nd, nn) = (
            count(d.scopes.len()),
            count(d.drives.len()),
            count(d.non_ideal.len()),
        );
        let factors = match &d.factors {
            Some(f) => {
                let f = format_ident!("{}", f);
                quote!(Some(crate::#f))
            }
            None => quote!(None),
        };
        let n2 = count(model.coords.len() * model.coords.len());
        quote! {
            /// One scope's share of the free coordinates' equations: a member's (for a
            /// family, `i`) or the global bodies', loads' and joints'.
            #[derive(Clone, Copy, Debug)]
            pub struct GeneralizedScope {
                pub family: Option<usize>,
                /// Fills the scope's prelude from the global variables of `v`, for
                /// `force` and `inertia` to read; does nothing for the global scope.
                pub prelude: PreludeFn,
                /// The generalized force, per coordinate, that the drives must supply;
                /// reads the friction and the non-ideal components from the reaction
                /// slices of `v`.
                pub force: fn(&Params, &Coords, &Vars, usize) -> [f64; crate::N_COORDS],
                /// The generalized inertia, row-major: `∂force/∂q̈`.
                pub inertia: fn(&Params, &Coords, &Vars, usize) -> [f64; #n2],
            }

            /// A joint whose one component is a coordinate's generalized force.
            #[derive(Clone, Copy, Debug)]
            pub struct DriveInfo {
                pub name: &'static str,
                /// Index into [`JOINTS`].
                pub joint: usize,
                /// Index into [`COORDS`].
                pub coord: usize,
                /// Index into [`REACTIONS`].
                pub component: usize,
            }

            /// Every scope's generalized forces and inertia: their sums over the
            /// scopes (and a family's members) are the free coordinates' equations.
            pub static GENERALIZED: [GeneralizedScope; #ns] = [#(#scopes),*];
            /// The joints that drive the coordinates.
            pub static DRIVES: [DriveInfo; #nd] = [#(#drives),*];
            /// Each drive's partial velocity along its component, per coordinate.
            pub type DriveFactors = fn(&Params, &Coords) -> [[f64; crate::N_COORDS]; #nd];
            /// The drives' partial velocities, if the model has drives.
            pub static DRIVE_FACTORS: Option<DriveFactors> = #factors;
            /// Reaction components (into [`REACTIONS`]) whose constrained direction
            /// moves, so that they enter the generalized forces.
            pub static NON_IDEAL: [usize; #nn] = [#(#non_ideal),*];
        }
    }

    /// The reaction components and the solve of each scope, as tables.
    fn reaction_tables(&self) -> TokenStream {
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
            let (name, source) = (&joint.name, super::provenance::of(model, joint.family, "joint", &joint.name));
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
            let i = format_ident!("{}", index);
            let (sums, first, n_sums) = match &s.sums {
                Some((name, first, n)) => {
                    let call = self.call(name, None);
                    (quote!(|p, q, v, #i, out| out.copy_from_slice(&#call)), *first, *n)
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
            let prelude = self.prelude_filler(&format!("{index}_reactions"));
            let (f, nr, first, n_sums, n_friction) = (count(f), count(s.n + nfr), count(first), count(n_sums), count(nfr));
            let ids = plan.layout.family_reactions[s.family?].iter().map(|&k| count(k));
            Some(quote!(FamilyReactions {
                family: #f,
                reactions: &[#(#ids),*],
                first_sum: #first,
                n_sums: #n_sums,
                n_friction: #n_friction,
                prelude: #prelude,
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
                        let name = format_ident!("{}", name);
                        quote!(|p, q, v, out| out.copy_from_slice(&crate::#name(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources)))
                    }
                    None => quote!(|_, _, _, _| {}),
                };
                let nfr = count(nfr);
                quote!(Some(GlobalReactions {
                    reactions: &[#(#ids),*],
                    n_sums: #ns,
                    n_friction: #nfr,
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
                pub joint: &'static str,
                pub family: Option<usize>,
                pub moment: bool,
                pub along: &'static str,
                pub from: Option<usize>,
                pub to: Option<usize>,
                pub source: &'static str,
            }

            /// A pivot of a reaction block that vanished at run time.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Singular {
                pub block: &'static str,
                pub equation: &'static str,
                pub unknown: &'static str,
                pub pivot: f64,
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
                pub family: usize,
                /// Its components, as indices into [`REACTIONS`], in slice order.
                pub reactions: &'static [usize],
                /// The reaction-sum slots its members add to.
                pub first_sum: usize,
                pub n_sums: usize,
                /// Fills the family's prelude of the reaction solve from the global
                /// variables of `v`, for `solve`, `sums` and `friction` to read.
                pub prelude: PreludeFn,
                /// Fills the member's reaction slice.
                pub solve: MemberSolve,
                /// The member's terms of the reaction sums; reads `v.lam_own`.
                pub sums: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
                /// The friction slots, which follow the reactions in the member's
                /// slice, and the function that evaluates them from `v.lam_own`.
                pub n_friction: usize,
                pub friction: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
            }

            /// The global reaction solve; reads the reaction sums from `v.lam_sums`.
            #[derive(Clone, Copy, Debug)]
            pub struct GlobalReactions {
                pub reactions: &'static [usize],
                pub n_sums: usize,
                /// The friction slots after the reactions, evaluated from `v.lam_global`.
                pub n_friction: usize,
                pub friction: fn(&Params, &Coords, &Vars, &mut [f64]),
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
                pub name: &'static str,
                pub n: usize,
                pub entries: &'static [(usize, usize)],
                pub equations: &'static [&'static str],
                pub unknowns: &'static [&'static str],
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

    /// The states, runtime functions and the family and global systems of the
    /// hydraulics, as tables.
    fn system_tables(&self) -> TokenStream {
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
            let source = super::provenance::of(model, st.family, "state", &st.name);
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
            let source = super::provenance::of(model, None, "extern", &e.name);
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
            let i = format_ident!("{}", index);
            let (init_call, rates_call, jacobian_call) = (
                self.call(&init.to_string(), None),
                self.call(&rates.to_string(), None),
                self.call(&jacobian.to_string(), None),
            );
            let (prelude_rates, prelude_jacobian) = (
                self.prelude_filler(&format!("{index}_rates")),
                self.prelude_filler(&format!("{index}_jacobian")),
            );
            let f = count(f);
            Some(quote!(FamilySystem {
                family: #f,
                states: #states,
                externs: #externs,
                for_rates: &[#(#for_rates),*],
                sums: #sums,
                extern_args: |p, q, i, out| out.copy_from_slice(&crate::#args(p, q, i)),
                prelude_rates: #prelude_rates,
                prelude_jacobian: #prelude_jacobian,
                init: |p, q, v, #i, out| out.copy_from_slice(&#init_call),
                rates: |p, q, v, #i, rates, sums| {
                    let (r, s) = #rates_call;
                    rates.copy_from_slice(&r);
                    sums.copy_from_slice(&s);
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
            quote!(Some(GlobalSystem {
                states: #states,
                externs: #externs,
                for_rates: &[#(#for_rates),*],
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
                pub own: &'a [f64],
                pub global: &'a [f64],
                pub ext_own: &'a [f64],
                pub ext_global: &'a [f64],
                pub sums: &'a [f64],
                pub lam_own: &'a [f64],
                pub lam_global: &'a [f64],
                pub lam_sums: &'a [f64],
                /// The weight of each source's terms in the reaction solve: all ones
                /// for the whole solve, one 1 for a source's contribution.
                pub sources: &'a [f64],
                /// What the members share at this instant: a table's `prelude`
                /// function fills its group before the members' calls read it.
                pub prelude: &'a Prelude,
            }

            impl Default for Vars<'_> {
                fn default() -> Self {
                    Vars::EMPTY
                }
            }

            impl Vars<'_> {
                /// No hydraulics: what kinematic functions read.
                pub const EMPTY: Vars<'static> = Vars { own: &[], global: &[], ext_own: &[], ext_global: &[], sums: &[], lam_own: &[], lam_global: &[], lam_sums: &[], sources: &[1.0; N_SOURCES], prelude: &Prelude::UNSET };
            }

            #[derive(Clone, Copy, Debug)]
            pub struct StateInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                /// The SI unit.
                pub unit: &'static str,
                pub doc: &'static str,
                pub source: &'static str,
            }

            /// A function of the model that the runtime computes.
            #[derive(Clone, Copy, Debug)]
            pub struct ExternInfo {
                pub name: &'static str,
                pub args: &'static [&'static str],
                /// The SI unit of its value.
                pub unit: &'static str,
                pub doc: &'static str,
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
                /// `v`.
                pub prelude_rates: PreludeFn,
                /// Fills the family's prelude of `jacobian`.
                pub prelude_jacobian: PreludeFn,
                pub init: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
                /// The rates of the member's states and its sum terms.
                pub rates: fn(&Params, &Coords, &Vars, usize, &mut [f64], &mut [f64]),
                pub jacobian: fn(&Params, &Coords, &Vars, usize, &mut FamilyJacobian),
            }

            /// The hydraulics at global scope.
            #[derive(Clone, Copy, Debug)]
            pub struct GlobalSystem {
                /// As [`FamilySystem::for_rates`].
                pub for_rates: &'static [bool],
                pub states: &'static [usize],
                pub externs: &'static [usize],
                pub n_sums: usize,
                pub extern_args: fn(&Params, &Coords, &mut [f64]),
                pub init: fn(&Params, &Coords, &Vars, &mut [f64]),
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

            /// Copies rows into a row-major slice.
            fn copy_rows<const N: usize>(rows: &[[f64; N]], out: &mut [f64]) {
                for (k, row) in rows.iter().enumerate() {
                    out[k * N..(k + 1) * N].copy_from_slice(row);
                }
            }
        }
    }

    /// `lib.rs`: the crate docs and its modules. The modules are prettyplease's
    /// formatting, so rustfmt is told to leave them alone; this file is formatted the
    /// same by both.
    pub fn lib_module(&self, model_path: &str) -> String {
        let doc = [
            format!("The bentaxis pump model, generated from `{model_path}`."),
            String::new(),
            "Every function here is one entity of the model: a body's motion, an output, a"
                .to_string(),
            "closure residual or a feasibility margin. Parameters are runtime inputs in"
                .to_string(),
            "[`Params`]; the driven coordinates and their derivatives are in [`Coords`]."
                .to_string(),
            "The tables [`BODIES`], [`OUTPUTS`], [`CLOSURES`] and [`REQUIREMENTS`] list them."
                .to_string(),
            String::new(),
            "`EQUATIONS.md` beside this crate lists the same equations for review.".to_string(),
        ];
        let modules = [
            "checks",
            "dynamics",
            "hydraulics",
            "kinematics",
            "params",
            "reactions",
            "stages",
            "tables",
        ]
        .map(|m| format_ident!("{}", m));
        let items = quote! {
            #(
                #[rustfmt::skip]
                mod #modules;
            )*
            #(pub use #modules::*;)*

            /// The model file this crate was generated from.
            pub const MODEL_SOURCE: &str = #model_path;
        };
        // Family functions take a member's and the global states, runtime values and
        // reactions as separate slices, so that each reads only what it uses.
        super::rust::unparse_with_attrs(
            items,
            &doc,
            quote!(#![allow(non_snake_case, clippy::too_many_arguments)]),
        )
    }

    /// `tables.rs`: the support types and the entity tables.
    pub fn tables_module(&self) -> String {
        let model: &Model = self.plan.low.model;
        let entry = |kind: Kind| {
            self.plan
                .functions
                .iter()
                .filter(move |f| f.kind == kind)
                .map(move |f| {
                    let name = &f.entity;
                    let source = super::provenance::of_function(model, f);
                    let doc = f.doc.clone().unwrap_or_default();
                    let family = match f.family {
                        Some(k) => {
                            let k = proc_macro2::Literal::usize_unsuffixed(k);
                            quote!(Some(#k))
                        }
                        None => quote!(None),
                    };
                    let fname = format_ident!("{}", f.name);
                    let call = if f.family.is_some() {
                        quote!(crate::#fname(p, q, i))
                    } else {
                        quote!(crate::#fname(p, q))
                    };
                    let index = if f.family.is_some() {
                        quote!(i)
                    } else {
                        quote!(_)
                    };
                    (
                        f,
                        quote!(name: #name, family: #family, source: #source, doc: #doc,),
                        call,
                        index,
                    )
                })
        };
        let bodies: Vec<_> = entry(Kind::Body)
            .map(|(f, common, call, i)| {
                let mass = format_ident!("mass_{}", f.entity);
                let mass = if f.family.is_some() {
                    quote!(crate::#mass(p, q, i))
                } else {
                    quote!(crate::#mass(p, q))
                };
                quote!(BodyInfo { #common motion: |p, q, #i| #call, mass: |p, q, #i| #mass })
            })
            .collect();
        // A call through `Vars`, for functions that may read the hydraulics.
        let dynamic_call = |f: &crate::plan::Function| {
            let fname = format_ident!("{}", f.name);
            let (call, i) = match f.signature {
                Signature::Kinematic(Some(_)) => (quote!(crate::#fname(p, q, i)), quote!(i)),
                Signature::Kinematic(None) => (quote!(crate::#fname(p, q)), quote!(_)),
                Signature::Family(_) => (
                    quote!(crate::#fname(p, q, v.own, v.global, v.ext_own, v.ext_global, v.lam_own, v.sources, i)),
                    quote!(i),
                ),
                Signature::Global => (
                    quote!(crate::#fname(p, q, v.global, v.ext_global, v.sums, v.lam_global, v.lam_sums, v.sources)),
                    quote!(_),
                ),
                Signature::Prelude(_) | Signature::Member(_) | Signature::GlobalStage => {
                    unreachable!("stages are not entities of the tables")
                }
            };
            let v = if matches!(f.signature, Signature::Kinematic(_)) {
                quote!(_)
            } else {
                quote!(v)
            };
            (call, i, v)
        };
        let joints: Vec<_> = entry(Kind::Joint)
            .map(|(f, common, call, i)| {
                let joint = model
                    .joints
                    .iter()
                    .find(|j| j.name == f.entity)
                    .expect("a joint");
                let (from, to) = (body_index(joint.from), body_index(joint.to));
                let j = model.joints.iter().position(|x| x.name == f.entity).expect("a joint");
                let layout = &self.plan.layout;
                let friction = match self.plan.low.friction_joints().iter().position(|&x| x == j) {
                    Some(k) => {
                        let (_, pos) = layout
                            .access(&crate::sym::Sym::Friction((6 * k) as u32))
                            .expect("a friction slot has a place");
                        let pos = proc_macro2::Literal::usize_unsuffixed(pos);
                        quote!(Some(#pos))
                    }
                    None => quote!(None),
                };
                let drives = joint.drives.is_some();
                quote!(JointInfo { #common from: #from, to: #to, drives: #drives, friction: #friction, geometry: |p, q, #i| {
                    let (at, force, moment) = #call;
                    JointGeometry { at, force: force.to_vec(), moment: moment.to_vec() }
                } })
            })
            .collect();
        let loads: Vec<_> = entry(Kind::Load)
            .map(|(f, common, _, _)| {
                let load = model
                    .loads
                    .iter()
                    .find(|l| l.name == f.entity)
                    .expect("a load");
                let body = body_index(load.body);
                let (call, i, v) = dynamic_call(f);
                quote!(LoadInfo { #common body: #body, eval: |p, q, #v, #i| {
                    let (at, force, moment) = #call;
                    LoadValue { at, force, moment }
                } })
            })
            .collect();
        let outputs: Vec<_> = entry(Kind::Output)
            .map(|(f, common, _, _)| {
                let (call, i, v) = dynamic_call(f);
                let wrap = match &f.ret {
                    Ret::Scalar(_) => quote!(OutputValue::Scalar(#call)),
                    Ret::Vector(_) => quote!(OutputValue::Vector(#call)),
                    _ => quote!(OutputValue::Matrix(#call)),
                };
                let o = model
                    .outputs
                    .iter()
                    .find(|o| o.name == f.entity)
                    .expect("an output");
                let unit = o.value.ty.dim().to_string();
                let dynamic = !matches!(f.signature, Signature::Kinematic(_));
                let case = o.case;
                quote!(OutputInfo { #common unit: #unit, dynamic: #dynamic, case: #case, eval: |p, q, #v, #i| #wrap })
            })
            .collect();
        let closures: Vec<_> = entry(Kind::Closure)
            .map(|(_, common, call, i)| quote!(ClosureInfo { #common residual: |p, q, #i| #call }))
            .collect();
        let requires: Vec<_> = entry(Kind::Require)
            .map(|(f, common, call, i)| {
                let r = model.requires.iter().find(|r| r.name == f.entity).expect("a requirement");
                let blame = r.blame.iter().map(|k| model.params[*k].name.clone());
                let unit = r.lhs.ty.dim().to_string();
                quote!(RequireInfo { #common unit: #unit, blame: &[#(#blame),*], margin: |p, q, #i| #call })
            })
            .collect();
        let count = proc_macro2::Literal::usize_unsuffixed;
        let system = self.system_tables();
        let reactions = self.reaction_tables();
        let dynamics = self.dynamics_tables();
        let stage_types = self.stage_types();
        let contract = self.contract();
        let (nb, no, nc, nr) = (
            count(bodies.len()),
            count(outputs.len()),
            count(closures.len()),
            count(requires.len()),
        );
        let (nj, nl) = (count(joints.len()), count(loads.len()));
        let sources: Vec<_> = model
            .sources
            .iter()
            .map(|g| {
                let (name, doc) = (&g.name, g.doc.clone().unwrap_or_default());
                let source = super::provenance::of(model, None, "source", &g.name);
                quote!(SourceInfo { name: #name, source: #source, doc: #doc })
            })
            .collect();
        let ns = count(sources.len());
        let items = quote! {
            use crate::{Coords, Params};

            /// The motion of one rigid body at one instant, in SI. Vectors without a
            /// suffix are in frame A; `_body` ones are in the body's frame.
            #[derive(Clone, Copy, Debug, Default, PartialEq)]
            pub struct BodyMotion {
                /// The matrix from A to the body frame; its rows are the body's axes in A.
                pub rotation: [[f64; 3]; 3],
                /// Angular velocity, from skew(ω) = T·dTᵀ/dt.
                pub omega: [f64; 3],
                pub omega_body: [f64; 3],
                /// Angular acceleration: the time derivative of `omega`.
                pub alpha: [f64; 3],
                pub alpha_body: [f64; 3],
                /// Position of the CG from O.
                pub r_cg: [f64; 3],
                pub v_cg: [f64; 3],
                pub a_cg: [f64; 3],
                pub r_cg_body: [f64; 3],
                pub v_cg_body: [f64; 3],
                pub a_cg_body: [f64; 3],
            }

            /// How far a closure condition is from holding: the largest component of
            /// |lhs − rhs|, and the largest of |lhs| and |rhs| to judge it against.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Residual {
                pub error: f64,
                pub scale: f64,
            }

            /// A parameter's declaration.
            #[derive(Clone, Copy, Debug)]
            pub struct ParamInfo {
                pub name: &'static str,
                /// Doubled exponents of m, kg, s and K.
                pub dim: [i8; 4],
                /// The SI unit.
                pub unit: &'static str,
                pub doc: &'static str,
                /// In SI.
                pub default: Option<f64>,
                /// A lower bound in SI, and whether it is strict.
                pub lower: Option<(f64, bool)>,
                pub derived: bool,
                pub source: &'static str,
            }

            /// The range of a coordinate that feasibility checks sweep.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub enum CoordRange {
                Interval(f64, f64),
                /// `[0, period)`.
                Periodic(f64),
            }

            #[derive(Clone, Copy, Debug)]
            pub struct CoordInfo {
                pub name: &'static str,
                pub doc: &'static str,
                pub range: fn(&Params) -> CoordRange,
            }

            #[derive(Clone, Copy, Debug)]
            pub struct FamilyInfo {
                pub index: &'static str,
                pub source: &'static str,
                /// The parameters the bounds read.
                pub params: &'static [&'static str],
                /// Inclusive bounds of the index.
                pub bounds: fn(&Params) -> (f64, f64),
            }

            /// A rigid body; a family member's motion takes its index.
            #[derive(Clone, Copy, Debug)]
            pub struct BodyInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                pub source: &'static str,
                pub doc: &'static str,
                pub motion: fn(&Params, &Coords, usize) -> BodyMotion,
                pub mass: fn(&Params, &Coords, usize) -> MassProperties,
            }

            /// A body's mass, its inertia about the CG in the body frame, and its
            /// weight in A.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct MassProperties {
                pub mass: f64,
                pub inertia: [[f64; 3]; 3],
                pub weight: [f64; 3],
            }

            /// A joint: the bodies it acts between (indices into [`BODIES`], `None`
            /// for the case), with +λ on `to` and −λ on `from`, and its geometry.
            #[derive(Clone, Copy, Debug)]
            pub struct JointInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                pub source: &'static str,
                pub doc: &'static str,
                pub from: Option<usize>,
                pub to: Option<usize>,
                /// Whether its component is a coordinate's generalized force.
                pub drives: bool,
                /// Where its friction force and moment (six slots) are in its scope's
                /// reaction slice, if it has friction.
                pub friction: Option<usize>,
                pub geometry: fn(&Params, &Coords, usize) -> JointGeometry,
            }

            /// A joint's point and the unit directions of its force and moment
            /// components, in A, in the order of [`REACTIONS`].
            #[derive(Clone, Debug, PartialEq)]
            pub struct JointGeometry {
                pub at: [f64; 3],
                pub force: Vec<[f64; 3]>,
                pub moment: Vec<[f64; 3]>,
            }

            /// A load on a body: its point, force and moment in A.
            #[derive(Clone, Copy, Debug)]
            pub struct LoadInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                pub source: &'static str,
                pub doc: &'static str,
                pub body: Option<usize>,
                pub eval: fn(&Params, &Coords, &Vars, usize) -> LoadValue,
            }

            /// A load's point, force and moment, in A.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct LoadValue {
                pub at: [f64; 3],
                pub force: [f64; 3],
                pub moment: [f64; 3],
            }

            /// A group of the reaction solve's terms (`source` in the model), whose
            /// share of every reaction is the solve with only its terms.
            #[derive(Clone, Copy, Debug)]
            pub struct SourceInfo {
                pub name: &'static str,
                pub source: &'static str,
                pub doc: &'static str,
            }

            #[derive(Clone, Copy, Debug, PartialEq)]
            pub enum OutputValue {
                Scalar(f64),
                Vector([f64; 3]),
                Matrix([[f64; 3]; 3]),
            }

            #[derive(Clone, Copy, Debug)]
            pub struct OutputInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                pub source: &'static str,
                pub doc: &'static str,
                /// The SI unit.
                pub unit: &'static str,
                /// Whether it reads the hydraulics (states, runtime functions, sums).
                pub dynamic: bool,
                /// Whether it is a force or moment on the case (`output case`).
                pub case: bool,
                pub eval: fn(&Params, &Coords, &Vars, usize) -> OutputValue,
            }

            #[derive(Clone, Copy, Debug)]
            pub struct ClosureInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                pub source: &'static str,
                pub doc: &'static str,
                pub residual: fn(&Params, &Coords, usize) -> Residual,
            }

            /// A feasibility condition: it holds where the margin is not negative.
            #[derive(Clone, Copy, Debug)]
            pub struct RequireInfo {
                pub name: &'static str,
                pub family: Option<usize>,
                pub source: &'static str,
                pub doc: &'static str,
                /// The SI unit of the margin.
                pub unit: &'static str,
                /// The parameters to change when it fails.
                pub blame: &'static [&'static str],
                pub margin: fn(&Params, &Coords, usize) -> f64,
            }

            /// Every body of the model.
            pub static BODIES: [BodyInfo; #nb] = [#(#bodies),*];
            /// Every joint of the model.
            pub static JOINTS: [JointInfo; #nj] = [#(#joints),*];
            /// Every load of the model.
            pub static LOADS: [LoadInfo; #nl] = [#(#loads),*];
            /// How many sources the reaction solve's terms are split into.
            pub const N_SOURCES: usize = #ns;
            /// The sources, in the order of [`Vars::sources`].
            pub static SOURCES: [SourceInfo; N_SOURCES] = [#(#sources),*];
            /// Every output of the model.
            pub static OUTPUTS: [OutputInfo; #no] = [#(#outputs),*];

            #contract
            /// Every closure condition of the model.
            pub static CLOSURES: [ClosureInfo; #nc] = [#(#closures),*];
            /// Every feasibility requirement of the model.
            pub static REQUIREMENTS: [RequireInfo; #nr] = [#(#requires),*];

            #system

            #stage_types

            #reactions
            #dynamics

            /// The sign of `x`, with `sign(0) = 0` (unlike `f64::signum`).
            #[must_use]
            pub fn sign(x: f64) -> f64 {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        };
        super::rust::unparse_with_attrs(
            items,
            &["Support types and the tables of the model's entities.".to_string()],
            quote!(),
        )
    }
}

/// `A_webS` as a method name: `a_web_s`.
fn snake(name: &str) -> String {
    let mut out = String::new();
    for (k, c) in name.chars().enumerate() {
        if c.is_uppercase() {
            if k > 0 && !out.ends_with('_') {
                out.push('_');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

fn body_index(b: model_dsl::ir::BodyRef) -> TokenStream {
    match b {
        model_dsl::ir::BodyRef::Case => quote!(None),
        model_dsl::ir::BodyRef::Body(k) => {
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            quote!(Some(#k))
        }
    }
}
