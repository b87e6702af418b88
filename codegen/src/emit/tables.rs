//! `lib.rs` of the generated crate: the support types every module uses and the
//! tables that let the runtime walk the model's entities without naming them.

use super::rust::RustFiles;
use crate::plan::{Kind, Ret, Signature};
use model_dsl::ir::Model;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_, '_> {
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
            let source = model.source.location(st.span);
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
            let source = model.source.location(e.span);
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
            let (states, externs, sums) =
                (ids(&layout.family_states[f]), slot_funcs(&layout.family_externs[f]), ids(&layout.family_sums[f]));
            let f = count(f);
            Some(quote!(FamilySystem {
                family: #f,
                states: #states,
                externs: #externs,
                sums: #sums,
                extern_args: |p, q, i, out| out.copy_from_slice(&crate::#args(p, q, i)),
                init: |p, q, v, i, out| out.copy_from_slice(&crate::#init(p, q, v.own, v.global, v.ext_own, v.ext_global, i)),
                rates: |p, q, v, i, rates, sums| {
                    let (r, s) = crate::#rates(p, q, v.own, v.global, v.ext_own, v.ext_global, i);
                    rates.copy_from_slice(&r);
                    sums.copy_from_slice(&s);
                },
                jacobian: |p, q, v, i, out| {
                    let (a, b, c, d) = crate::#jacobian(p, q, v.own, v.global, v.ext_own, v.ext_global, i);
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
            quote!(Some(GlobalSystem {
                states: #states,
                externs: #externs,
                n_sums: #n_sums,
                extern_args: |p, q, out| out.copy_from_slice(&crate::global_extern_args(p, q)),
                init: |p, q, v, out| out.copy_from_slice(&crate::global_init(p, q, v.global, v.ext_global, v.sums)),
                rates: |p, q, v, out| out.copy_from_slice(&crate::global_rates(p, q, v.global, v.ext_global, v.sums)),
                jacobian: |p, q, v, states, sums| {
                    let (a, b) = crate::global_jacobian(p, q, v.global, v.ext_global, v.sums);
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
            /// Where a generated function reads the hydraulics: a family member's own
            /// states and runtime values, the global ones, and the family sums.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Vars<'a> {
                pub own: &'a [f64],
                pub global: &'a [f64],
                pub ext_own: &'a [f64],
                pub ext_global: &'a [f64],
                pub sums: &'a [f64],
            }

            impl Vars<'_> {
                /// No hydraulics: what kinematic functions read.
                pub const EMPTY: Vars<'static> = Vars { own: &[], global: &[], ext_own: &[], ext_global: &[], sums: &[] };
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
                pub init: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
                /// The rates of the member's states and its sum terms.
                pub rates: fn(&Params, &Coords, &Vars, usize, &mut [f64], &mut [f64]),
                pub jacobian: fn(&Params, &Coords, &Vars, usize, &mut FamilyJacobian),
            }

            /// The hydraulics at global scope.
            #[derive(Clone, Copy, Debug)]
            pub struct GlobalSystem {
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
        let modules = ["checks", "hydraulics", "kinematics", "params", "tables"]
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
        super::rust::unparse_with_attrs(items, &doc, quote!(#![allow(non_snake_case)]))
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
                    let source = model.source.location(f.span);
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
            .map(|(_, common, call, i)| quote!(BodyInfo { #common motion: |p, q, #i| #call }))
            .collect();
        let outputs: Vec<_> = entry(Kind::Output)
            .map(|(f, common, _, _)| {
                let fname = format_ident!("{}", f.name);
                let (call, i) = match f.signature {
                    Signature::Kinematic(Some(_)) => (quote!(crate::#fname(p, q, i)), quote!(i)),
                    Signature::Kinematic(None) => (quote!(crate::#fname(p, q)), quote!(_)),
                    Signature::Family(_) => (
                        quote!(crate::#fname(p, q, v.own, v.global, v.ext_own, v.ext_global, i)),
                        quote!(i),
                    ),
                    Signature::Global => (quote!(crate::#fname(p, q, v.global, v.ext_global, v.sums)), quote!(_)),
                };
                let v = if matches!(f.signature, Signature::Kinematic(_)) { quote!(_) } else { quote!(v) };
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
                quote!(OutputInfo { #common unit: #unit, dynamic: #dynamic, eval: |p, q, #v, #i| #wrap })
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
        let (nb, no, nc, nr) = (
            count(bodies.len()),
            count(outputs.len()),
            count(closures.len()),
            count(requires.len()),
        );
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
            /// Every output of the model.
            pub static OUTPUTS: [OutputInfo; #no] = [#(#outputs),*];
            /// Every closure condition of the model.
            pub static CLOSURES: [ClosureInfo; #nc] = [#(#closures),*];
            /// Every feasibility requirement of the model.
            pub static REQUIREMENTS: [RequireInfo; #nr] = [#(#requires),*];

            #system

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
