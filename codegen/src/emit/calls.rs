//! How generated code calls a generated function: the arguments its signature takes,
//! from the inputs a caller holds (`p`, `q`, `v: &Vars`, `i`, and the stages it has
//! computed). The tables and the reaction drivers call through it.

use super::Input;
use crate::plan::Signature;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// A call of generated function `name` from code that holds its inputs in
/// `p`, `q`, `v: &Vars` and `i`: the arguments its signature takes, in order.
/// `place` is what the call fills: the scope's reaction slice (a driver passes the
/// slice it fills, in place of `v.lam_own` or `v.lam_global`), or the struct a
/// stage's function writes its stage into, which every stage call names. A stage is
/// read from where the runtime keeps it (`v.rates_prelude`, `v.reactions_member`,
/// `v.stage` and the like).
pub fn call(input: &Input, name: &str, place: Option<&TokenStream>) -> TokenStream {
    let f = input
        .functions
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("no generated function `{name}`"));
    let id = format_ident!("{}", name);
    let stages: Vec<TokenStream> = input
        .stages
        .reads
        .get(name)
        .into_iter()
        .flatten()
        .map(|rd| {
            let stage = &input.stages.stages[rd.stage];
            let holder = format_ident!("{}", stage.holder.var());
            let field = format_ident!("{}", stage.field);
            quote!(&v.#holder.#field)
        })
        .collect();
    let lf = place.cloned().unwrap_or(quote!(v.lam_own));
    let lg = place.cloned().unwrap_or(quote!(v.lam_global));
    let out = || place.unwrap_or_else(|| panic!("the call of stage `{name}` names no place"));
    let index = f
        .family
        .map(|fam| format_ident!("{}", crate::naming::index_ident(input.low.model, fam)));
    let i = index.iter();
    match f.signature {
        Signature::Kinematic(_) | Signature::Coefficients(_) => {
            quote!(crate::#id(p, q #(, #stages)* #(, #i)*))
        }
        Signature::Family(_) => {
            quote!(crate::#id(p, q, v.own, v.global, v.ext_own, v.ext_global, #lf, v.sources #(, #stages)* #(, #i)*))
        }
        Signature::Global => {
            quote!(crate::#id(p, q, v.global, v.ext_global, v.sums, #lg, v.lam_sums, v.sources #(, #stages)*))
        }
        Signature::Prelude(_) => {
            let out = out();
            quote!(crate::#id(p, q, v.global, v.ext_global #(, #stages)*, #out))
        }
        Signature::Member(_) => {
            let out = out();
            quote!(crate::#id(p, q, v.own, v.global, v.ext_own, v.ext_global #(, #stages)* #(, #i)*, #out))
        }
        Signature::GlobalStage => {
            let out = out();
            quote!(crate::#id(p, q, v.global, v.ext_global, v.sums #(, #stages)*, #out))
        }
    }
}
