//! The support types every generated module uses: a body's motion, the entity
//! tables' rows, a residual, a margin.

use proc_macro2::TokenStream;
use quote::quote;

/// The support types, as items of the generated `tables.rs`.
pub(super) fn support_types() -> TokenStream {
    quote! {
        /// The motion of one rigid body at one instant, in SI. Vectors without a
        /// suffix are in frame A; `_body` ones are in the body's frame.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct BodyMotion {
            /// The matrix from A to the body frame; its rows are the body's axes in A.
            pub rotation: [[f64; 3]; 3],
            /// Angular velocity, from skew(ω) = T·dTᵀ/dt.
            pub omega: [f64; 3],
            /// `omega` in the body frame.
            pub omega_body: [f64; 3],
            /// Angular acceleration: the time derivative of `omega`.
            pub alpha: [f64; 3],
            /// `alpha` in the body frame.
            pub alpha_body: [f64; 3],
            /// Position of the CG from O.
            pub r_cg: [f64; 3],
            /// Velocity of the CG.
            pub v_cg: [f64; 3],
            /// Acceleration of the CG.
            pub a_cg: [f64; 3],
            /// `r_cg` in the body frame.
            pub r_cg_body: [f64; 3],
            /// `v_cg` in the body frame.
            pub v_cg_body: [f64; 3],
            /// `a_cg` in the body frame.
            pub a_cg_body: [f64; 3],
        }

        /// How far a closure condition is from holding: the largest component of
        /// |lhs − rhs|, and the largest of |lhs| and |rhs| to judge it against.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Residual {
            /// The largest component of |lhs − rhs|.
            pub error: f64,
            /// The largest of |lhs| and |rhs|, to judge `error` against.
            pub scale: f64,
        }

        /// A parameter's declaration.
        #[derive(Clone, Copy, Debug)]
        pub struct ParamInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// Doubled exponents of m, kg, s and K.
            pub dim: [i8; 4],
            /// The SI unit.
            pub unit: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// In SI.
            pub default: Option<f64>,
            /// A lower bound in SI, and whether it is strict.
            pub lower: Option<(f64, bool)>,
            /// Whether the model computes it from other parameters (a file may not set it).
            pub derived: bool,
            /// The family that declares it (an index into [`crate::FAMILIES`]), whose
            /// members may each have their own value ([`crate::Params::set_member`]).
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
        }

        /// The range of a coordinate that feasibility checks sweep.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum CoordRange {
            /// `[lo, hi]`.
            Interval(f64, f64),
            /// `[0, period)`.
            Periodic(f64),
        }

        /// A generalized coordinate of the model.
        #[derive(Clone, Copy, Debug)]
        pub struct CoordInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// The parameters its range reads.
            pub params: &'static [&'static str],
            /// The range feasibility checks sweep, from the parameters.
            pub range: fn(&Params) -> CoordRange,
        }

        /// A family: the members one declaration repeats over an index.
        #[derive(Clone, Copy, Debug)]
        pub struct FamilyInfo {
            /// The name of its index (`i`).
            pub index: &'static str,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The parameters the bounds read.
            pub params: &'static [&'static str],
            /// Inclusive bounds of the index.
            pub bounds: fn(&Params) -> (f64, f64),
        }

        /// A rigid body; a family member's motion takes its index.
        #[derive(Clone, Copy, Debug)]
        pub struct BodyInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// Its motion at one instant; takes the member's frame ([`Frame::vars`])
            /// and index (0 outside a family).
            pub motion: fn(&Params, &Coords, &Vars, usize) -> BodyMotion,
            /// Its mass properties; takes the member index.
            pub mass: fn(&Params, &Coords, usize) -> MassProperties,
        }

        /// A body's mass, its inertia about the CG in the body frame, and its
        /// weight in A.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct MassProperties {
            /// Mass, kg.
            pub mass: f64,
            /// Inertia about the CG in the body frame, kg·m².
            pub inertia: [[f64; 3]; 3],
            /// Weight in A, N.
            pub weight: [f64; 3],
        }

        /// A joint: the bodies it acts between (indices into [`BODIES`], `None`
        /// for the case), with +λ on `to` and −λ on `from`, and its geometry.
        #[derive(Clone, Copy, Debug)]
        pub struct JointInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// The body −λ acts on (an index into [`BODIES`]), `None` for the case.
            pub from: Option<usize>,
            /// The body +λ acts on, `None` for the case.
            pub to: Option<usize>,
            /// Whether its component is a coordinate's generalized force.
            pub drives: bool,
            /// Where its friction force and moment (six slots) are in its scope's
            /// reaction slice, if it has friction.
            pub friction: Option<usize>,
            /// Its point and component directions; takes the member's frame
            /// ([`Frame::vars`]) and index.
            pub geometry: fn(&Params, &Coords, &Vars, usize) -> JointGeometry,
        }

        /// A joint's point and the unit directions of its force and moment
        /// components, in A, in the order of [`REACTIONS`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct JointGeometry {
            /// The point the joint acts at.
            pub at: [f64; 3],
            /// The unit direction of each force component.
            pub force: Directions,
            /// The unit direction of each moment component.
            pub moment: Directions,
        }

        /// A joint's component directions, read as a slice: held in place (a
        /// sample's checks take every joint's geometry), at most
        /// [`MAX_DIRECTIONS`] of them.
        #[derive(Clone, Copy)]
        pub struct Directions {
            len: usize,
            held: [[f64; 3]; MAX_DIRECTIONS],
        }

        impl Directions {
            /// The directions `dirs` (a joint's, as the model declares them).
            ///
            /// # Panics
            /// More than [`MAX_DIRECTIONS`] of them, which no joint of the model has.
            #[must_use]
            pub fn new(dirs: &[[f64; 3]]) -> Directions {
                assert!(dirs.len() <= MAX_DIRECTIONS, "{} directions, at most MAX_DIRECTIONS = {MAX_DIRECTIONS}", dirs.len());
                let mut held = [[0.0; 3]; MAX_DIRECTIONS];
                held[..dirs.len()].copy_from_slice(dirs);
                Directions { len: dirs.len(), held }
            }
        }

        impl std::ops::Deref for Directions {
            type Target = [[f64; 3]];
            fn deref(&self) -> &[[f64; 3]] {
                &self.held[..self.len]
            }
        }

        impl PartialEq for Directions {
            fn eq(&self, other: &Directions) -> bool {
                **self == **other
            }
        }

        impl std::fmt::Debug for Directions {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_list().entries(self.iter()).finish()
            }
        }

        /// A load on a body: its point, force and moment in A.
        #[derive(Clone, Copy, Debug)]
        pub struct LoadInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// The body it acts on (an index into [`BODIES`]), `None` for the case.
            pub body: Option<usize>,
            /// Its value; takes the member's hydraulics and frame ([`Frame::vars`])
            /// and its index.
            pub eval: fn(&Params, &Coords, &Vars, usize) -> LoadValue,
        }

        /// A load's point, force and moment, in A.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct LoadValue {
            /// The point it acts at.
            pub at: [f64; 3],
            /// Its force.
            pub force: [f64; 3],
            /// Its moment about `at`.
            pub moment: [f64; 3],
        }

        /// A group of the reaction solve's terms (`source` in the model), whose
        /// share of every reaction is the solve with only its terms.
        #[derive(Clone, Copy, Debug)]
        pub struct SourceInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
        }

        /// An output's value, by its type in the model.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum OutputValue {
            /// A scalar.
            Scalar(f64),
            /// A vector, in A.
            Vector([f64; 3]),
            /// A matrix, row-major.
            Matrix([[f64; 3]; 3]),
        }

        /// An output of the model: what a run records.
        #[derive(Clone, Copy, Debug)]
        pub struct OutputInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// The SI unit.
            pub unit: &'static str,
            /// Whether it reads the hydraulics (states, runtime functions, sums).
            pub dynamic: bool,
            /// Whether it is a force or moment on the case (`output case`).
            pub case: bool,
            /// Its value; takes the member index.
            pub eval: fn(&Params, &Coords, &Vars, usize) -> OutputValue,
        }

        /// A closure condition: an identity the kinematics must satisfy.
        #[derive(Clone, Copy, Debug)]
        pub struct ClosureInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// How far it is from holding; takes the member index.
            pub residual: fn(&Params, &Coords, usize) -> Residual,
        }

        /// A feasibility condition: it holds where the margin is not negative.
        #[derive(Clone, Copy, Debug)]
        pub struct RequireInfo {
            /// Its name in the model.
            pub name: &'static str,
            /// The family it belongs to (an index into [`crate::FAMILIES`]), if any.
            pub family: Option<usize>,
            /// The model entity that declares it, as `file: item`.
            pub source: &'static str,
            /// The model's doc comment on it.
            pub doc: &'static str,
            /// The SI unit of the margin.
            pub unit: &'static str,
            /// The parameters to change when it fails.
            pub blame: &'static [&'static str],
            /// Its margin, not negative where it holds; takes the member index.
            pub margin: fn(&Params, &Coords, usize) -> f64,
        }
    }
}
