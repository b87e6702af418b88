//! The typed contract between the model and the runtime: output ids, the case
//! channels, coordinate ids and the trait of the runtime functions.

use super::super::rust::RustFiles;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// What the runtime may name of the model, typed, so that renaming or removing it
    /// in the model fails to compile where the runtime uses it: an id per output
    /// (found by name at compile time, so that an added output changes one line), the
    /// case channels, and a trait of the runtime functions the model declares.
    pub(super) fn contract(&self) -> TokenStream {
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
        // A model without runtime functions reads no arguments.
        let args = if model.externs.is_empty() {
            quote!(_args)
        } else {
            quote!(args)
        };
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

            /// Each coordinate of the model, as an index into [`crate::COORDS`].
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
                fn call(&self, func: usize, #args: &[f64]) -> f64 {
                    match func {
                        #(#arms)*
                        _ => f64::NAN,
                    }
                }
            }
        }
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
