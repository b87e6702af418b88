//! The stages' structs, and the structs the runtime keeps them in once per instant:
//! a prelude and a member stage per group (`RatesPrelude`, `ReactionsMember`, …), the
//! reaction solve's motion (`ReactionsMotion`) and `GlobalStage`.

use super::super::rust::RustFiles;
use super::super::solve::Factors;
use crate::stages::{Group, Holder, Stage};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// A closure that fills family `family`'s stage (the global scope's for `None`)
    /// in the struct `holder` names, or does nothing when no stage is held there; a
    /// member stage's closure (`member`) takes the member's index among its
    /// arguments.
    pub(super) fn filler(
        &self,
        holder: Holder,
        family: Option<usize>,
        member: bool,
    ) -> TokenStream {
        let index: Vec<_> = family
            .filter(|_| member)
            .map(|f| format_ident!("{}", crate::naming::index_ident(self.plan.low.model, f)))
            .into_iter()
            .collect();
        match self.stage_call(holder, family) {
            Some(call) => quote!(|p, q, v, #(#index,)* out| #call),
            None => {
                let skip = index.iter().map(|_| quote!(_,));
                quote!(|_, _, _, #(#skip)* _| {})
            }
        }
    }

    /// The call that fills family `family`'s stage (the global scope's for `None`)
    /// in `out`, the struct `holder` names, if a stage is held there.
    pub(super) fn stage_call(&self, holder: Holder, family: Option<usize>) -> Option<TokenStream> {
        let stage = self
            .plan
            .stages
            .stages
            .iter()
            .find(|s| s.holder == holder && s.family == family)?;
        let field = format_ident!("{}", stage.field);
        Some(self.call(&stage.function, Some(&quote!(&mut out.#field))))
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
        let holders = Holder::ALL.map(|h| {
            let held: Vec<&Stage> = stages.iter().filter(|s| s.holder == h).collect();
            let name = format_ident!("{}", h.type_name());
            let mut fields: Vec<_> = held.iter().map(|s| format_ident!("{}", s.field)).collect();
            let mut types: Vec<TokenStream> = held
                .iter()
                .map(|s| {
                    let ty = format_ident!("{}", s.type_name);
                    quote!(#ty)
                })
                .collect();
            // The motions hold their scopes' factored blocks, computed with them.
            for s in &self.plan.reactions.scopes {
                if matches!((h, s.family), (Holder::Motion(Group::Reactions), Some(_)) | (Holder::GlobalMotion, None)) {
                    let f = Factors::of(self.plan, s);
                    let ty = f.ty;
                    fields.push(f.field);
                    types.push(quote!(crate::#ty));
                }
            }
            let doc = match h {
                Holder::Prelude(g) => format!(" What each family's members share at one instant in their {}, a field per family: the runtime computes it with the tables' prelude functions, once, before the members' calls.", g.name()),
                Holder::Member(g) => format!(" What one member's {} share at one instant, a field per family: the runtime computes it with the member's table, once per member and instant, for every call at that instant.", g.name()),
                Holder::Motion(g) => format!(" What one member's {} share at one instant that reads no acceleration, a field per family: the runtime computes it with the member's table before the member stage, once per member and positions and velocities, for every call and every iterate of the accelerations.", g.name()),
                Holder::States(g) => format!(" What each family's members share in their {} that reads the global states, a field per family: the runtime computes it with the tables' states functions at every call, after the prelude.", g.name()),
                Holder::Global => " What the global reaction blocks share at one instant: the runtime computes it with the global solve's `stage`, once, for every solve at that instant.".into(),
                Holder::GlobalMotion => " What the global reaction blocks share at one instant that reads no acceleration: the runtime computes it with the global solve's `motion` before its `stage`, once per positions and velocities, for every solve, every iterate of the accelerations and the global generalized forces.".into(),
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

            /// Computes a family's field of a group's prelude `T`, from the global
            /// variables of the `Vars`.
            pub type PreludeFn<T> = fn(&Params, &Coords, &Vars, &mut T);

            /// Computes a member's field of a group's member stage `T`, from the
            /// member's variables of the `Vars` and its family's prelude.
            pub type MemberStageFn<T> = fn(&Params, &Coords, &Vars, usize, &mut T);

            /// Computes a global stage `T` (`GlobalMotion`, `GlobalStage`), from the
            /// global variables and the sums of the `Vars`, and the global motion
            /// for the stage.
            pub type GlobalStageFn<T> = fn(&Params, &Coords, &Vars, &mut T);
        }
    }
}
