//! The stages' structs, and the structs the runtime keeps them in once per instant:
//! `Prelude`, `MemberStage`, `GlobalStage`.

use super::super::rust::RustFiles;
use crate::stages::{Holder, Stage};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// A closure that fills `field` of the struct `holder` names (for a member stage,
    /// family `member`'s, whose index is among the closure's arguments), or does
    /// nothing when no stage is held there.
    pub(super) fn filler(&self, holder: Holder, field: &str, member: Option<usize>) -> TokenStream {
        let index: Vec<_> = member
            .map(|f| format_ident!("{}", self.plan.low.model.families[f].index))
            .into_iter()
            .collect();
        let stage = self
            .plan
            .stages
            .stages
            .iter()
            .find(|s| s.holder == holder && s.field == field);
        match stage {
            Some(stage) => {
                let call = self.call(&stage.function, None);
                let field = format_ident!("{}", field);
                quote!(|p, q, v, #(#index,)* out| out.#field = #call)
            }
            None => {
                let skip = index.iter().map(|_| quote!(_,));
                quote!(|_, _, _, #(#skip)* _| {})
            }
        }
    }

    /// The stages' structs, and the structs that hold them for the runtime.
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
        let holders = [Holder::Prelude, Holder::Member, Holder::Global].map(|h| {
            let held: Vec<&Stage> = stages.iter().filter(|s| s.holder == h).collect();
            let name = format_ident!("{}", h.type_name());
            let fields: Vec<_> = held.iter().map(|s| format_ident!("{}", s.field)).collect();
            let types: Vec<_> = held.iter().map(|s| format_ident!("{}", s.type_name)).collect();
            let doc = match h {
                Holder::Prelude => " What each family's members share at one instant, per group of functions the runtime calls together: it computes a group's prelude with the table's `prelude` function, once, before the members' calls.",
                Holder::Member => " What one member's functions share at one instant, per group: the runtime computes a group's with the family's `member_stage` (the reaction blocks') or `member_rates` (the rates'), once per member and instant, for every solve or iterate at that instant.",
                Holder::Global => " What the global reaction blocks share at one instant: the runtime computes it with the global solve's `stage`, once, for every solve at that instant.",
            };
            quote! {
                #[doc = #doc]
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct #name {
                    #(pub(crate) #fields: #types,)*
                }

                impl #name {
                    /// Nothing computed yet.
                    pub const UNSET: #name = #name { #(#fields: #types::UNSET,)* };
                }
            }
        });
        quote! {
            #(#structs)*

            #(#holders)*

            /// Computes one group's prelude into a `Prelude`, from the global
            /// variables of the `Vars`.
            pub type PreludeFn = fn(&Params, &Coords, &Vars, &mut Prelude);

            /// Computes one member's stage into a `MemberStage`, from the member's
            /// variables of the `Vars` and its family's prelude.
            pub type MemberStageFn = fn(&Params, &Coords, &Vars, usize, &mut MemberStage);

            /// Computes the global stage into a `GlobalStage`, from the global
            /// variables and the sums of the `Vars`.
            pub type GlobalStageFn = fn(&Params, &Coords, &Vars, &mut GlobalStage);
        }
    }
}
