//! `lib.rs` of the generated crate: the support types every module uses and the
//! tables that let the runtime walk the model's entities without naming them.

use super::rust::RustFiles;
use crate::plan::{Kind, Ret};
use model_dsl::ir::Model;
use quote::{format_ident, quote};

impl RustFiles<'_, '_> {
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
        let modules = ["checks", "kinematics", "params", "tables"].map(|m| format_ident!("{}", m));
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
            .map(|(f, common, call, i)| {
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
                quote!(OutputInfo { #common unit: #unit, eval: |p, q, #i| #wrap })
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
                pub eval: fn(&Params, &Coords, usize) -> OutputValue,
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
