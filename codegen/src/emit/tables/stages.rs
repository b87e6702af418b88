//! The stages' structs and the `Prelude` the runtime computes once per instant.

use super::super::rust::RustFiles;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// A closure that fills the prelude `field` of a `Prelude`, or does nothing when
    /// the group has none.
    pub(super) fn prelude_filler(&self, field: &str) -> TokenStream {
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
    pub(super) fn stage_types(&self) -> TokenStream {
        let stages = &self.plan.stages.stages;
        let structs = stages.iter().map(|s| {
            let ty = format_ident!("{}", s.type_name);
            let doc = format!(
                " The fields [`crate::{}`] computes, named for what they compute.",
                s.function
            );
            let fields: Vec<_> = s.names.iter().map(|n| format_ident!("{}", n)).collect();
            quote! {
                #[doc = #doc]
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct #ty {
                    #(pub(crate) #fields: f64,)*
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
                #(pub(crate) #fields: #types,)*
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
}
