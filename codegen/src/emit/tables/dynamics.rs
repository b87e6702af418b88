//! The free coordinates' tables: scopes, drives and non-ideal components.

use super::super::rust::RustFiles;
use crate::stages::{Group, Holder};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

impl RustFiles<'_> {
    /// The free coordinates' scopes, the drives and the non-ideal components.
    pub(super) fn dynamics_tables(&self) -> TokenStream {
        let plan = self.plan;
        let model = plan.low.model;
        let d = &plan.dynamics;
        let count = proc_macro2::Literal::usize_unsuffixed;
        let scopes = d.scopes.iter().map(|s| {
            // The slots' positions and the filler of their coefficients, given how the
            // scope names its member index.
            let slots = |index: TokenStream| match &s.slots {
                Some((name, at)) => {
                    let (call, at) = (self.call(name, None), at.iter().map(|&k| count(k)));
                    quote!(
                        slots: &[#(#at),*],
                        coefficients: |p, q, v, #index, out| out.copy_from_slice(#call.as_flattened()),
                    )
                }
                None => quote!(slots: &[], coefficients: |_, _, _, _, _| {},),
            };
            let (force, inertia) = (self.call(&s.force, None), self.call(&s.inertia, None));
            match s.family {
                Some(f) => {
                    let index = format_ident!("{}", crate::naming::index_ident(model, f));
                    let f = count(f);
                    let prelude = self.filler(Holder::Prelude(Group::Dynamics), s.family, false);
                    let member_stage = self.filler(Holder::Member(Group::Dynamics), s.family, true);
                    let slots = slots(quote!(#index));
                    quote!(GeneralizedScope {
                        family: Some(#f),
                        prelude: #prelude,
                        member_stage: #member_stage,
                        force: |p, q, v, #index| #force,
                        inertia: |p, q, v, #index| #inertia,
                        #slots
                    })
                }
                None => {
                    let slots = slots(quote!(_));
                    quote!(GeneralizedScope {
                        family: None,
                        prelude: |_, _, _, _| {},
                        member_stage: |_, _, _, _, _| {},
                        force: |p, q, v, _| #force,
                        inertia: |p, q, v, _| #inertia,
                        #slots
                    })
                }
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
                /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
                pub family: Option<usize>,
                /// Fills the scope's prelude from the global variables of `v`, for
                /// `force` and `inertia` to read; does nothing for the global scope.
                pub prelude: PreludeFn<DynamicsPrelude>,
                /// Fills one member's stage of `force` and `inertia` from the prelude:
                /// what they compute before they read the reactions and the
                /// accelerations, the same for every iterate of the accelerations at
                /// one instant; does nothing for the global scope.
                pub member_stage: MemberStageFn<DynamicsMember>,
                /// The generalized force, per coordinate, that the drives must supply,
                /// at zero accelerations and reaction slots: `G0` of
                /// `G = G0 + M q̈ + Σ C s`.
                pub force: fn(&Params, &Coords, &Vars, usize) -> [f64; crate::N_COORDS],
                /// The generalized inertia, row-major: `M = ∂G/∂q̈`.
                pub inertia: fn(&Params, &Coords, &Vars, usize) -> [f64; #n2],
                /// The slots of the scope's reaction slice (`v.lam_own` of a member,
                /// `v.lam_global`) that `G` reads: its friction and non-ideal
                /// components, by position.
                pub slots: &'static [usize],
                /// Fills `out` with `C = ∂G/∂s`, row-major: a row per slot of
                /// `slots`, a column per coordinate.
                pub coefficients: fn(&Params, &Coords, &Vars, usize, &mut [f64]),
            }

            /// A joint whose one component is a coordinate's generalized force.
            #[derive(Clone, Copy, Debug)]
            pub struct DriveInfo {
                /// Its name in the model.
                pub name: &'static str,
                /// Index into [`JOINTS`].
                pub joint: usize,
                /// Index into [`crate::COORDS`].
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
}
