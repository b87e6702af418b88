//! The stages every reaction solve at one instant shares, and the motions the free
//! coordinates' iterates share at one instant's positions and velocities.

use super::{Member, Snapshot};
use generated::{
    Coords, FAMILY_REACTIONS, GLOBAL_REACTIONS, GlobalMotion, GlobalStage, ReactionsMember,
    ReactionsMotion, ReactionsPrelude, Vars,
};
use std::borrow::Cow;

/// What every solve at one instant shares: the families' prelude, each member's
/// motion and stage (in the order of the snapshot's members, family by family) and
/// the global stage. The friction's iterates and the sources' shares solve many
/// times at one instant; these are computed once for all of them
/// ([`Snapshot::stages`]).
pub struct Stages<'m> {
    pub(super) prelude: ReactionsPrelude,
    /// Borrowed from the caller that iterates the accelerations at them: they are
    /// kilobytes, and moving them in and out at every iterate cost as much as the
    /// global stage they spare.
    pub(super) motions: Cow<'m, Motions>,
    members: Vec<ReactionsMember>,
    pub(super) global: GlobalStage,
}

/// What the stages read that reads no acceleration: each member's motion and the
/// global one, the same for every acceleration at one instant's positions and
/// velocities. The free coordinates' accelerations are iterated there, a solve at
/// each iterate ([`Snapshot::motions`], [`Snapshot::stages_with`]), and their
/// generalized forces read them too.
#[derive(Clone)]
pub struct Motions {
    /// The prelude they were computed with: the iterates' too, where no family's
    /// prelude reads an acceleration ([`prelude_at_rest`]).
    prelude: ReactionsPrelude,
    /// The coordinates they were computed at: their positions and velocities are
    /// every snapshot's that reads them.
    at: Coords,
    members: Vec<ReactionsMotion>,
    pub(crate) global: GlobalMotion,
}

/// Whether `a` and `b` have the same positions and velocities.
fn same_motion(a: &Coords, b: &Coords) -> bool {
    a.values()
        .iter()
        .zip(b.values())
        .all(|(a, b)| a[0] == b[0] && a[1] == b[1])
}

/// Whether no family's reaction prelude reads an acceleration: then it is the same
/// for every iterate of the free coordinates' accelerations at one position and
/// velocity, and the motions' serves them all.
fn prelude_at_rest() -> bool {
    !FAMILY_REACTIONS
        .iter()
        .any(|fr| fr.prelude_reads_accelerations)
}

/// The member whose states differ from a kept evaluation's ([`Snapshot::motions_into`]),
/// as its family and index, or none.
pub type Changed = Option<(usize, usize)>;

/// No member's motion yet, the global one unset: a buffer to fill
/// ([`Snapshot::motions_into`]).
impl Default for Motions {
    fn default() -> Motions {
        Motions {
            prelude: ReactionsPrelude::UNSET,
            at: Coords::default(),
            members: Vec::new(),
            global: GlobalMotion::UNSET,
        }
    }
}

impl Stages<'_> {
    /// The motions these stages were computed from.
    pub fn motions(&self) -> &Motions {
        &self.motions
    }

    /// Each member's motion and stage, in the order of the family members
    /// ([`Snapshot::family_members`]).
    pub(super) fn members(&self) -> impl Iterator<Item = (&ReactionsMotion, &ReactionsMember)> {
        self.motions.members.iter().zip(&self.members)
    }
}

impl<'a> Snapshot<'a> {
    /// Every stage of the reaction solve at this instant, for
    /// [`Snapshot::solve_staged`] and [`Snapshot::each_share`].
    pub fn stages(&self) -> Stages<'static> {
        let mut motions = Motions::default();
        self.motions_into(&mut motions, None);
        self.stages_from(motions.prelude, Cow::Owned(motions))
    }

    /// Each member's motion at this snapshot's positions and velocities.
    pub fn motions(&self) -> Motions {
        let mut motions = Motions::default();
        self.motions_into(&mut motions, None);
        motions
    }

    /// As [`Snapshot::motions`], into `out`, whose vector and members are refilled
    /// in place: they are kilobytes, and the free coordinates' accelerations
    /// compute them at every evaluation. With `kept`, at a snapshot that differs
    /// from the one of the motions `kept` in the states of member `changed` (its
    /// family and index) alone, or of none: that member's motion and the global
    /// one are computed, every other member's is `kept`'s. A member's motion reads
    /// the positions and velocities, the global states and runtime values and its
    /// own (its generated signature), so the others' are the same to the bit.
    pub fn motions_into(&self, out: &mut Motions, kept: Option<(&Motions, Changed)>) {
        // The prelude reads the positions, velocities and global states, which a
        // kept evaluation shares.
        match kept {
            Some((kept, _)) => {
                debug_assert!(same_motion(&kept.at, &self.q), "kept at another motion");
                out.prelude = kept.prelude;
            }
            None => self.fill_prelude(&mut out.prelude),
        }
        out.at = self.q;
        let Motions {
            prelude,
            members,
            global,
            ..
        } = out;
        // Each generated motion writes every field of its family's part, so a
        // slot refilled holds nothing of the motion before it.
        members.resize(self.family_members().count(), ReactionsMotion::UNSET);
        for ((k, (fr, m)), motion) in self.family_members().enumerate().zip(members) {
            if let Some((kept, changed)) = kept
                && changed != Some((m.family, m.index))
            {
                *motion = kept.members[k];
                continue;
            }
            let v = Vars {
                reactions_prelude: prelude,
                ..self.member_vars(m)
            };
            (fr.member_motion)(self.p, &self.q, &v, m.index, motion);
        }
        if let Some(gr) = GLOBAL_REACTIONS {
            (gr.motion)(self.p, &self.q, &self.global_vars(), global);
        }
    }

    /// Every stage of the reaction solve at this instant from `motions`, computed
    /// at a snapshot with these positions and velocities and other accelerations.
    pub fn stages_with<'m>(&self, motions: &'m Motions) -> Stages<'m> {
        debug_assert!(
            same_motion(&motions.at, &self.q),
            "motions of another motion"
        );
        let prelude = if prelude_at_rest() {
            motions.prelude
        } else {
            self.prelude()
        };
        self.stages_from(prelude, Cow::Borrowed(motions))
    }

    /// The global variables and sums, the global stages' and scopes' inputs.
    pub(crate) fn global_vars(&self) -> Vars<'a> {
        Vars {
            global: self.global,
            ext_global: self.ext_global,
            sums: self.sums,
            ..Vars::EMPTY
        }
    }

    fn stages_from<'m>(&self, prelude: ReactionsPrelude, motions: Cow<'m, Motions>) -> Stages<'m> {
        let mut stages = Stages {
            prelude,
            motions,
            members: Vec::new(),
            global: GlobalStage::UNSET,
        };
        self.fill_stages(&mut stages);
        stages
    }

    /// Refills `stages` in place at this snapshot's accelerations: stages of a
    /// snapshot at these positions and velocities (their motions) and other
    /// accelerations, as the free coordinates' iterates move them. A fresh set at
    /// every iterate moved its kilobytes a dozen times.
    pub fn restage(&self, stages: &mut Stages) {
        debug_assert!(
            same_motion(&stages.motions.at, &self.q),
            "stages of another motion"
        );
        if !prelude_at_rest() {
            self.fill_prelude(&mut stages.prelude);
        }
        self.fill_stages(stages);
    }

    /// The members' stages and the global one from `stages`' prelude and motions,
    /// each filled where it is kept (a generated stage writes every field of its
    /// family's part).
    fn fill_stages(&self, stages: &mut Stages) {
        let Stages {
            prelude,
            motions,
            members,
            global,
        } = stages;
        members.resize(motions.members.len(), ReactionsMember::UNSET);
        let each = self.family_members().zip(&motions.members).zip(members);
        for (((fr, m), motion), stage) in each {
            let v = Vars {
                reactions_prelude: prelude,
                reactions_motion: motion,
                ..self.member_vars(m)
            };
            (fr.member_stage)(self.p, &self.q, &v, m.index, stage);
        }
        if let Some(gr) = GLOBAL_REACTIONS {
            let v = Vars {
                global_motion: &motions.global,
                ..self.global_vars()
            };
            (gr.stage)(self.p, &self.q, &v, global);
        }
    }

    /// Every family's prelude of the reaction solve: what the members' blocks,
    /// sums and friction share at this instant.
    fn prelude(&self) -> ReactionsPrelude {
        let mut prelude = ReactionsPrelude::UNSET;
        self.fill_prelude(&mut prelude);
        prelude
    }

    /// [`Snapshot::prelude`] into `out`, every family's part written.
    fn fill_prelude(&self, out: &mut ReactionsPrelude) {
        let v = Vars {
            global: self.global,
            ext_global: self.ext_global,
            ..Vars::EMPTY
        };
        for fr in &FAMILY_REACTIONS {
            (fr.prelude)(self.p, &self.q, &v, out);
        }
    }

    /// Member `m`'s motion in `motions` (this snapshot's, or one's at the same
    /// positions and velocities), which are in the order of its family members.
    pub(crate) fn motion_of<'m>(
        &self,
        motions: &'m Motions,
        m: &Member,
    ) -> Option<&'m ReactionsMotion> {
        self.family_members()
            .position(|(_, x)| x.family == m.family && x.index == m.index)
            .map(|k| &motions.members[k])
    }
}

#[cfg(test)]
mod tests {
    use crate::model::drive::Drives;
    use crate::physics::dynamics::Coordinate;
    use crate::physics::hydraulics::{Externs, System};
    use generated::Coords;

    /// The iterates' stages at other accelerations, from the motions (whose prelude
    /// they take where no family's prelude reads an acceleration) or refilled in
    /// place, are those computed afresh there, to the bit.
    #[test]
    fn the_iterates_stages_are_those_computed_afresh() {
        let p = crate::model::params::reference();
        // An accelerating shaft and a moving yoke: accelerations that are not zero.
        let drives = Drives::parse("1500 + 2000*t", "30 + 200*t").expect("drives");
        let coordinates = vec![
            Coordinate::Rate(&drives.speed),
            Coordinate::Position(&drives.yoke),
        ];
        let mut sys = System::with_coordinates(&p, coordinates, Externs::for_model(&p))
            .expect("the reference pump");
        sys.friction = true;
        let x = sys.initial();
        let (at, sums) = sys.instant(1e-3, &x).expect("an instant");
        let s = sys.snapshot(&at, &x, &sums).expect("a snapshot");
        let motions = s.motions();
        let mut moved = s.clone();
        let mut values = s.q.values();
        values[0][2] += 1.0e3;
        values[1][2] -= 50.0;
        moved.q = Coords::from_values(&values);
        let fresh = moved.stages();
        let mut refilled = s.stages_with(&motions);
        moved.restage(&mut refilled);
        // The reference pump's prelude reads no acceleration: the motions' serves.
        assert!(super::prelude_at_rest());
        let bits = |x: &dyn std::fmt::Debug| format!("{x:?}");
        for stages in [moved.stages_with(&motions), refilled] {
            assert_eq!(bits(&stages.prelude), bits(&fresh.prelude));
            assert_eq!(bits(&stages.members), bits(&fresh.members));
            assert_eq!(bits(&stages.global), bits(&fresh.global));
        }
        // The accelerations reach the stages: the comparison means something.
        assert_ne!(bits(&s.stages().members), bits(&fresh.members));
    }
}
