//! `lib.rs` of the generated crate: the support types every module uses and the
//! tables that let the runtime walk the model's entities without naming them.

mod contract;
mod dynamics;
mod frame;
mod reactions;
mod stages;
mod support;
mod system;

use super::rust::RustFiles;
use crate::plan::{Kind, Ret, Signature};
use model_dsl::ir::Model;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// The `Vars` argument of an entity's table entry: `v` if its call reads the
    /// hydraulics or a stage (a member's frame), else `_`.
    fn vars_binding(&self, f: &crate::plan::Function) -> TokenStream {
        let stages = self
            .plan
            .stages
            .reads
            .get(&f.name)
            .is_some_and(|r| !r.is_empty());
        if stages || !matches!(f.signature, Signature::Kinematic(_)) {
            quote!(v)
        } else {
            quote!(_)
        }
    }

    /// `lib.rs`: the crate docs and its modules, each re-exported but those in
    /// `empty` (a model without hydraulics has no hydraulic functions). The modules
    /// are prettyplease's formatting, so rustfmt is told to leave them alone; this
    /// file is formatted the same by both.
    pub fn lib_module(&self, model_path: &str, empty: &[&str]) -> String {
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
        ];
        let exported = modules
            .iter()
            .filter(|m| !empty.contains(m))
            .map(|m| format_ident!("{}", m));
        let modules = modules.map(|m| format_ident!("{}", m));
        let items = quote! {
            #(
                #[rustfmt::skip]
                mod #modules;
            )*
            #(pub use #exported::*;)*

            /// The model file this crate was generated from.
            pub const MODEL_SOURCE: &str = #model_path;
        };
        // Family functions take a member's and the global states, runtime values and
        // reactions as separate slices, so that each reads only what it uses.
        super::rust::unparse_with_attrs(
            items,
            &doc,
            quote!(#![warn(missing_docs)] #![allow(non_snake_case, clippy::too_many_arguments)]),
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
                    // A member's body motion or joint geometry reads its frame from `v`.
                    let call = self.call(&f.name, None);
                    let index = match f.family {
                        Some(k) => {
                            let id = format_ident!("{}", crate::naming::index_ident(model, k));
                            quote!(#id)
                        }
                        None => quote!(_),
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
                    quote!(crate::#mass(p, q, #i))
                } else {
                    quote!(crate::#mass(p, q))
                };
                let v = self.vars_binding(f);
                quote!(BodyInfo { #common motion: |p, q, #v, #i| #call, mass: |p, q, #i| #mass })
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
                Signature::Prelude(_)
                | Signature::Member(_)
                | Signature::GlobalStage
                | Signature::Coefficients(_) => {
                    unreachable!("stages and blocks are not entities of the tables")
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
                let v = self.vars_binding(f);
                quote!(JointInfo { #common from: #from, to: #to, drives: #drives, friction: #friction, geometry: |p, q, #v, #i| {
                    let (at, force, moment) = #call;
                    JointGeometry { at, force: Directions::new(&force), moment: Directions::new(&moment) }
                } })
            })
            .collect();
        let loads: Vec<_> = entry(Kind::Load)
            .map(|(f, common, call, index)| {
                let load = model
                    .loads
                    .iter()
                    .find(|l| l.name == f.entity)
                    .expect("a load");
                let body = body_index(load.body);
                // A member's load reads its frame, and its hydraulics if it has any,
                // from `v`.
                let (call, i, v) = match f.family {
                    Some(_) => (call, index, self.vars_binding(f)),
                    None => dynamic_call(f),
                };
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
        let frame = self.frame_tables();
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
        let support = support::support_types();
        let most = model
            .joints
            .iter()
            .map(|j| j.force.len().max(j.moment.len()))
            .max()
            .unwrap_or(0);
        let most = count(most);
        let items = quote! {
            use crate::{Coords, Params};

            #support

            /// Every body of the model.
            pub static BODIES: [BodyInfo; #nb] = [#(#bodies),*];
            /// Every joint of the model.
            pub static JOINTS: [JointInfo; #nj] = [#(#joints),*];
            /// The most force or moment directions a joint of the model has.
            pub const MAX_DIRECTIONS: usize = #most;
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

            #frame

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

/// Statements that add `terms` (an expression of an array of `slots.len()` floats, a
/// member's terms) into `sums` at `slots`, in order: a member's table entry adds them
/// itself, so that the loop over members keeps no scratch of them. The array is given
/// the slots' length, so that a mismatch fails to compile.
pub(super) fn add_into_sums(slots: &[usize], terms: TokenStream) -> TokenStream {
    let count = proc_macro2::Literal::usize_unsuffixed;
    let n = count(slots.len());
    let into = match slots {
        [] => return quote!(let _: [f64; 0] = #terms;),
        [first, ..] if slots.windows(2).all(|w| w[1] == w[0] + 1) => {
            let (from, to) = (count(*first), count(first + slots.len()));
            quote!(sums[#from..#to].iter_mut())
        }
        _ => quote!([#(#slots),*].into_iter().map(|slot| &mut sums[slot])),
    };
    quote! {
        let terms: [f64; #n] = #terms;
        for (slot, term) in #into.zip(terms) {
            *slot += term;
        }
    }
}

/// A body reference as the tables write it: `None` for the case, else the index into
/// `BODIES`.
pub(super) fn body_index(b: model_dsl::ir::BodyRef) -> TokenStream {
    match b {
        model_dsl::ir::BodyRef::Case => quote!(None),
        model_dsl::ir::BodyRef::Body(k) => {
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            quote!(Some(#k))
        }
    }
}
