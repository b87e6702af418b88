//! The frame's tables: each family's prelude and member stage of its bodies'
//! motions and joints' geometry (`FAMILY_FRAMES`), and `Frame`, which holds one
//! member's for the runtime, with the member's motion in the reaction solve, which
//! the frame reads where the two compute the same kinematics.

use super::super::rust::RustFiles;
use crate::stages::{Group, Holder};
use proc_macro2::TokenStream;
use quote::quote;

impl RustFiles<'_> {
    /// `FAMILY_FRAMES` and `Frame`.
    pub(super) fn frame_tables(&self) -> TokenStream {
        let model = self.plan.low.model;
        let families = (0..model.families.len()).map(|f| {
            let prelude = self.filler(Holder::Prelude(Group::Frame), Some(f), false);
            let member = self.filler(Holder::Member(Group::Frame), Some(f), true);
            let reactions = self.filler(Holder::Prelude(Group::Reactions), Some(f), false);
            let motion = self.filler(Holder::Motion(Group::Reactions), Some(f), true);
            quote!(FamilyFrame { prelude: #prelude, member: #member, reactions: #reactions, motion: #motion })
        });
        let nf = proc_macro2::Literal::usize_unsuffixed(model.families.len());
        let layout = self.plan.layout;
        let widest = layout
            .family_states
            .iter()
            .chain(&layout.family_externs)
            .chain([&layout.global_states, &layout.global_externs])
            .map(Vec::len)
            .max()
            .unwrap_or(0);
        let widest = proc_macro2::Literal::usize_unsuffixed(widest);
        quote! {
            /// What [`Frame::of`]'s reaction motion reads for the states and runtime
            /// values: as many NaN as a member or the global scope has of either.
            static NO_VALUES: [f64; #widest] = [f64::NAN; #widest];

            /// What a family's bodies' motions, joints' geometry and loads share: its prelude
            /// (what every member shares) and a member's stage (what two or more of
            /// the member's entities share).
            #[derive(Clone, Copy, Debug)]
            pub struct FamilyFrame {
                /// Fills the family's prelude of the frame.
                pub prelude: PreludeFn<FramePrelude>,
                /// Fills a member's stage of the frame, from `v.frame_prelude` and the
                /// member's reaction motion, `v.reactions_motion`.
                pub member: MemberStageFn<FrameMember>,
                /// Fills the family's prelude of the reaction solve, for
                /// [`Frame::of_with`]'s motion.
                pub reactions: PreludeFn<ReactionsPrelude>,
                /// Fills a member's reaction motion alone (the solve's factors
                /// aside), for [`Frame::of_with`].
                pub motion: MemberStageFn<ReactionsMotion>,
            }

            /// Each family's frame, in the order of [`crate::FAMILIES`].
            pub static FAMILY_FRAMES: [FamilyFrame; #nf] = [#(#families),*];

            /// One member's frame: what its bodies' motions, its joints' geometry and
            /// its loads share, which [`BodyInfo::motion`], [`JointInfo::geometry`]
            /// and [`LoadInfo::eval`] read through [`Frame::vars`] (a load with the
            /// member's hydraulics). A global entity reads none of it.
            #[derive(Clone, Debug)]
            pub struct Frame<'m> {
                /// The family's prelude.
                pub prelude: FramePrelude,
                /// The member's stage.
                pub member: FrameMember,
                /// The member's motion in the reaction solve, which the stage and the
                /// entities read what they share of: a solve's own, borrowed by
                /// [`Frame::fill_member`] (with the solve's factors it is some
                /// kilobytes a member), or computed by [`Frame::of_with`].
                pub motion: std::borrow::Cow<'m, ReactionsMotion>,
                /// The family's prelude of the reaction solve, which
                /// [`Frame::of_with`] computes the motion from (the solve's own is
                /// not held).
                pub reactions: ReactionsPrelude,
            }

            impl<'m> Frame<'m> {
                /// Nothing computed yet: a read shows as NaN.
                pub const UNSET: Frame<'m> = Frame {
                    prelude: FramePrelude::UNSET,
                    member: FrameMember::UNSET,
                    motion: std::borrow::Cow::Borrowed(&ReactionsMotion::UNSET),
                    reactions: ReactionsPrelude::UNSET,
                };

                /// Member `i` of `family`'s frame without states or runtime values: its
                /// reaction motion reads NaN for them, which the bodies' motions and
                /// the joints' geometry do not read (a field of the motion that they
                /// read is kinematic, and computed from what it reads alone); nothing
                /// to compute for a global entity.
                #[must_use]
                pub fn of(p: &Params, q: &Coords, family: Option<usize>, i: usize) -> Frame<'m> {
                    Frame::of_with(p, q, family, i, &Frame::no_values())
                }

                /// Member `i`'s frame, of family `f` as this one is, at this frame's
                /// instant and without states ([`Frame::of`]), from this frame's
                /// preludes: a family's members computed one after the other.
                #[must_use]
                pub fn for_member(&self, p: &Params, q: &Coords, f: usize, i: usize) -> Frame<'m> {
                    let mut frame = self.clone();
                    frame.fill_own(p, q, f, i, &Frame::no_values());
                    frame
                }

                /// Every state and runtime value NaN.
                fn no_values() -> Vars<'static> {
                    Vars {
                        own: &NO_VALUES,
                        global: &NO_VALUES,
                        ext_own: &NO_VALUES,
                        ext_global: &NO_VALUES,
                        ..Vars::EMPTY
                    }
                }

                /// Member `i` of `family`'s frame, its reaction motion computed from
                /// the states and runtime values of `v` (a member's hydraulics).
                #[must_use]
                pub fn of_with(p: &Params, q: &Coords, family: Option<usize>, i: usize, v: &Vars) -> Frame<'m> {
                    let mut frame = Frame::UNSET;
                    let Some(f) = family else {
                        return frame;
                    };
                    (FAMILY_FRAMES[f].reactions)(p, q, v, &mut frame.reactions);
                    frame.fill_prelude(p, q, f);
                    frame.fill_own(p, q, f, i, v);
                    frame
                }

                /// Member `i`'s motion, from the reaction prelude held and the values
                /// of `v`, then its stage.
                fn fill_own(&mut self, p: &Params, q: &Coords, f: usize, i: usize, v: &Vars) {
                    let v = Vars { reactions_prelude: &self.reactions, ..*v };
                    (FAMILY_FRAMES[f].motion)(p, q, &v, i, self.motion.to_mut());
                    self.fill_stage(p, q, f, i);
                }

                /// Fills family `f`'s prelude: once per instant for all its members.
                pub fn fill_prelude(&mut self, p: &Params, q: &Coords, f: usize) {
                    (FAMILY_FRAMES[f].prelude)(p, q, &Vars::EMPTY, &mut self.prelude);
                }

                /// Fills member `i` of family `f`'s stage after the family's prelude,
                /// from its motion in the reaction solve (the solve's at this instant),
                /// which the frame borrows.
                pub fn fill_member(&mut self, p: &Params, q: &Coords, f: usize, i: usize, motion: &'m ReactionsMotion) {
                    self.motion = std::borrow::Cow::Borrowed(motion);
                    self.fill_stage(p, q, f, i);
                }

                /// Fills member `i` of family `f`'s stage from the prelude and the
                /// motion held.
                fn fill_stage(&mut self, p: &Params, q: &Coords, f: usize, i: usize) {
                    let v = Vars { frame_prelude: &self.prelude, reactions_motion: &self.motion, ..Vars::EMPTY };
                    (FAMILY_FRAMES[f].member)(p, q, &v, i, &mut self.member);
                }

                /// The `Vars` an entity reads the frame through.
                #[must_use]
                pub fn vars(&self) -> Vars<'_> {
                    self.with(Vars::EMPTY)
                }

                /// `v` (a member's hydraulics, say) with this frame.
                #[must_use]
                pub fn with<'a>(&'a self, v: Vars<'a>) -> Vars<'a> {
                    Vars {
                        frame_prelude: &self.prelude,
                        frame_member: &self.member,
                        reactions_motion: &self.motion,
                        ..v
                    }
                }
            }

            impl BodyInfo {
                /// Its motion at one instant, member `i`'s, computing the member's frame
                /// for it alone.
                #[must_use]
                pub fn motion_at(&self, p: &Params, q: &Coords, i: usize) -> BodyMotion {
                    (self.motion)(p, q, &Frame::of(p, q, self.family, i).vars(), i)
                }
            }

            impl LoadInfo {
                /// Its value at one instant, member `i`'s, from the hydraulics and
                /// reactions of `v`, computing the member's frame for it alone.
                #[must_use]
                pub fn eval_at(&self, p: &Params, q: &Coords, v: &Vars, i: usize) -> LoadValue {
                    let frame = Frame::of_with(p, q, self.family, i, v);
                    (self.eval)(p, q, &frame.with(*v), i)
                }
            }

            impl JointInfo {
                /// Its point and component directions at one instant, member `i`'s,
                /// computing the member's frame for it alone.
                #[must_use]
                pub fn geometry_at(&self, p: &Params, q: &Coords, i: usize) -> JointGeometry {
                    (self.geometry)(p, q, &Frame::of(p, q, self.family, i).vars(), i)
                }
            }
        }
    }
}
