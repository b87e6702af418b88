//! The checked model: every name resolved, every expression typed and dimensioned, and
//! no cycle among the definitions. This is what the generator lowers.

use crate::ast::{Axis, CmpOp};
use crate::span::{Source, Span};
use crate::units::Dim;

/// An index into [`Model::params`].
pub type ParamId = usize;
/// An index into [`Model::coords`].
pub type CoordId = usize;
/// An index into [`Model::families`].
pub type FamilyId = usize;
/// An index into [`Model::lets`].
pub type LetId = usize;
/// An index into [`Model::frames`].
pub type FrameId = usize;
/// An index into [`Model::bodies`].
pub type BodyId = usize;
/// An index into [`Model::states`].
pub type StateId = usize;
/// An index into [`Model::joints`].
pub type JointId = usize;
/// An index into [`Model::externs`].
pub type ExternId = usize;

/// A checked model: every declaration of one source, grouped by kind.
#[derive(Clone, Debug)]
pub struct Model {
    /// The source the model was checked from; every span is into its text.
    pub source: Source,
    /// Every parameter, base and derived, in declaration order: a [`ParamId`] is a position
    /// here. The generator orders the derived ones by dependency.
    pub params: Vec<Param>,
    /// The coordinates driven from outside, in declaration order.
    pub coords: Vec<Coord>,
    /// States of the hydraulics, in declaration order.
    pub states: Vec<State>,
    /// Functions the runtime computes.
    pub externs: Vec<Extern>,
    /// The indexed families, in the order of their first `for` blocks.
    pub families: Vec<Family>,
    /// Named quantities and functions, in declaration order (their uses may come first).
    pub lets: Vec<Let>,
    /// Frames, in declaration order.
    pub frames: Vec<Frame>,
    /// Rigid bodies, in declaration order.
    pub bodies: Vec<Body>,
    /// Joints, in declaration order.
    pub joints: Vec<Joint>,
    /// Equations left out of the reaction solve.
    pub assumptions: Vec<Assume>,
    /// Applied force terms, in declaration order.
    pub loads: Vec<Load>,
    /// The acceleration of gravity, a vector in A in m/s^2, if the model declares it.
    pub gravity: Option<Expr>,
    /// The groups the reaction solve's terms are split into for contributions;
    /// empty, or a partition of every load, inertia, the weights and the friction.
    pub sources: Vec<SourceGroup>,
    /// Outputs, in declaration order.
    pub outputs: Vec<Output>,
    /// Loop-closure conditions, in declaration order.
    pub closures: Vec<Closure>,
    /// Feasibility conditions, in declaration order.
    pub requires: Vec<Require>,
}

/// A parameter: a `param`, set by parameter files, or a `derived` one, computed.
#[derive(Clone, Debug)]
pub struct Param {
    /// The parameter's name, which is also its key in parameter files.
    pub name: String,
    /// The dimension of its unit; its values are in SI.
    pub dim: Dim,
    /// The unit as written in the model, for documentation.
    pub unit: String,
    /// The default value in SI, if the model gives one.
    pub default: Option<f64>,
    /// A lower bound in SI that every value must respect; `true` if strict.
    pub lower: Option<(f64, bool)>,
    /// For a derived parameter, its definition in terms of other parameters.
    pub derived: Option<Expr>,
    /// The family it is declared in: each member may then have its own value (a
    /// parameter file's `[member.K]` tables), and only the family's declarations read it.
    pub family: Option<FamilyId>,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A generalized coordinate driven from outside.
#[derive(Clone, Debug)]
pub struct Coord {
    /// The coordinate's name.
    pub name: String,
    /// The dimension of its unit (1 for an angle); its values are in SI.
    pub dim: Dim,
    /// The range that feasibility checks sweep, or the period.
    pub range: CoordRange,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// The range of a coordinate: functions of parameters, in the coordinate's dimension.
#[derive(Clone, Debug)]
pub enum CoordRange {
    /// The lowest and the highest value.
    Interval(Expr, Expr),
    /// The period after which its values repeat.
    Periodic(Expr),
}

/// A state of the hydraulics, integrated in time.
#[derive(Clone, Debug)]
pub struct State {
    /// The state's name.
    pub name: String,
    /// A family state has one value per member.
    pub family: Option<FamilyId>,
    /// The dimension of its value; `rate` is in this per second.
    pub dim: Dim,
    /// The value at t = 0.
    pub init: Expr,
    /// The time derivative.
    pub rate: Expr,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A function the runtime computes, such as a port area.
#[derive(Clone, Debug)]
pub struct Extern {
    /// The function's name, which the runtime implements.
    pub name: String,
    /// Each argument's name and dimension, in order.
    pub args: Vec<(String, Dim)>,
    /// The dimension of the result.
    pub dim: Dim,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// An indexed family: the declarations of every `for` block with one index and bounds.
#[derive(Clone, Debug)]
pub struct Family {
    /// The index variable, `i`.
    pub index: String,
    /// The first value of the index, a function of parameters.
    pub lo: Expr,
    /// The last value of the index; the range includes it.
    pub hi: Expr,
    /// The first `for` block of the family.
    pub span: Span,
}

/// A named quantity or, with arguments, a function.
#[derive(Clone, Debug)]
pub struct Let {
    /// The quantity's or function's name.
    pub name: String,
    /// The family it is declared in, if any: then it has one value per member.
    pub family: Option<FamilyId>,
    /// Argument names and dimensions; empty for a plain quantity.
    pub args: Vec<(String, Dim)>,
    /// Its definition; a function's reads its arguments through [`ExprKind::Arg`].
    pub value: Expr,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A frame named in an expression or a declaration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameRef {
    /// Frame A.
    Inertial,
    /// A declared frame.
    Frame(FrameId),
}

/// How a frame is defined.
#[derive(Clone, Debug)]
pub enum FrameDef {
    /// Elementary rotations in the seed's matrix order, then the parent frame:
    /// `Tz(a) * Tx(b) * P` is the matrix `Tz(a)·Tx(b)·T_P`.
    Chain {
        /// The rotations in the order written, each with its angle (dimensionless).
        factors: Vec<(Axis, Expr)>,
        /// The frame the rotations start from.
        parent: FrameRef,
    },
    /// The frame's three axes as dimensionless vectors in A: the rows of its matrix.
    Rows([Expr; 3]),
}

/// A frame; its matrix maps components in A to components in the frame.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The frame's name.
    pub name: String,
    /// The family it is declared in, if any: then it has one value per member.
    pub family: Option<FamilyId>,
    /// Its definition.
    pub def: FrameDef,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A rigid body.
#[derive(Clone, Debug)]
pub struct Body {
    /// The body's name.
    pub name: String,
    /// The family it is declared in, if any: then there is one body per member.
    pub family: Option<FamilyId>,
    /// The frame the body turns with; `inertia` is written in its axes.
    pub frame: FrameRef,
    /// The mass, a scalar in kg.
    pub mass: Expr,
    /// The position of the centre of gravity, a vector in A, in m.
    pub cg: Expr,
    /// The inertia tensor about the centre of gravity, in the axes of `frame`, in kg·m^2.
    pub inertia: Expr,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A body named by a joint, an assumption, a load or `omega`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BodyRef {
    /// The pump case, fixed in frame A.
    Case,
    /// A declared body.
    Body(BodyId),
}

/// A joint: the reaction that its first body exerts on its second, with the components
/// it carries.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// The family it is declared in, if any: then there is one joint per member.
    pub family: Option<FamilyId>,
    /// The body that exerts the reaction.
    pub from: BodyRef,
    /// The body that receives the reaction; never the same as `from`.
    pub to: BodyRef,
    /// The point where the reaction acts, a position in A, in m.
    pub at: Expr,
    /// The directions of the force components it carries, dimensionless vectors in A;
    /// at most three.
    pub force: Vec<Expr>,
    /// The directions of the moment components it carries, likewise.
    pub moment: Vec<Expr>,
    /// The coordinate whose generalized force this joint's one component is.
    pub drives: Option<CoordId>,
    /// The friction force and moment on the second body, in A.
    pub friction_force: Option<Expr>,
    /// The friction moment on the second body, in A, in N·m.
    pub friction_moment: Option<Expr>,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A body's equations along some axes of a frame, left out of the reaction solve.
#[derive(Clone, Debug)]
pub struct Assume {
    /// The assumption's name.
    pub name: String,
    /// The family it is declared in, if any: then it holds for every member.
    pub family: Option<FamilyId>,
    /// The body whose equations are left out; never the case.
    pub body: BodyRef,
    /// The frame whose axes `force` and `moment` index.
    pub frame: FrameRef,
    /// Axes (0-based) of `frame` whose force balance is left out.
    pub force: Vec<usize>,
    /// Axes whose moment balance is left out.
    pub moment: Vec<usize>,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A group of the terms the reaction solve balances: since the solve is linear in
/// them, each group's share of every reaction is a solve with only that group.
#[derive(Clone, Debug)]
pub struct SourceGroup {
    /// The group's name, as the contributions report it.
    pub name: String,
    /// Indices into [`Model::loads`].
    pub loads: Vec<usize>,
    /// Bodies whose inertia (−m·a and −dH/dt) is in the group.
    pub inertia: Vec<BodyId>,
    /// Whether the weights of every body are.
    pub weight: bool,
    /// Whether the friction of every joint is.
    pub friction: bool,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// An applied force term on one body.
#[derive(Clone, Debug)]
pub struct Load {
    /// The load's name.
    pub name: String,
    /// The family it is declared in, if any: then there is one load per member.
    pub family: Option<FamilyId>,
    /// The body the load acts on.
    pub body: BodyRef,
    /// The point where the force acts, a position in A, in m.
    pub at: Expr,
    /// The force, a vector in A, in N, if given.
    pub force: Option<Expr>,
    /// A moment applied besides the force's own, a vector in A, in N·m, if given.
    pub moment: Option<Expr>,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A named value the generated code computes and reports.
#[derive(Clone, Debug)]
pub struct Output {
    /// The output's name; outputs have a namespace of their own.
    pub name: String,
    /// The family it is declared in, if any: then it has one value per member.
    pub family: Option<FamilyId>,
    /// A force or moment on the case (`output case`): the runtime reports its
    /// statistics, harmonics and sources.
    pub case: bool,
    /// The value; its type carries the dimension, checked against the unit if one is
    /// written.
    pub value: Expr,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A loop-closure condition, `lhs == rhs`, that the generator verifies.
#[derive(Clone, Debug)]
pub struct Closure {
    /// The closure's name.
    pub name: String,
    /// The family it is declared in, if any: then it holds for every member.
    pub family: Option<FamilyId>,
    /// The left side.
    pub lhs: Expr,
    /// The right side, of the same type as the left.
    pub rhs: Expr,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A feasibility condition on the geometry, checked over the coordinates' ranges when
/// parameters are loaded.
#[derive(Clone, Debug)]
pub struct Require {
    /// The requirement's name.
    pub name: String,
    /// The family it is declared in, if any: then it holds for every member.
    pub family: Option<FamilyId>,
    /// Feasible when `lhs op rhs`.
    pub lhs: Expr,
    /// The comparison.
    pub op: CmpOp,
    /// The right side, a scalar of the same dimension as `lhs`.
    pub rhs: Expr,
    /// The parameters to change when it fails, in the order written.
    pub blame: Vec<ParamId>,
    /// The doc string written at the end of the declaration, if any.
    pub doc: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// The type of a value: a scalar, a 3-vector or a 3×3 matrix, each with a dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    /// A scalar in this dimension.
    Scalar(Dim),
    /// A 3-vector whose components are in this dimension.
    Vector(Dim),
    /// A 3×3 matrix whose entries are in this dimension.
    Matrix(Dim),
}

impl Ty {
    /// The dimension, whatever the shape.
    pub fn dim(self) -> Dim {
        match self {
            Ty::Scalar(d) | Ty::Vector(d) | Ty::Matrix(d) => d,
        }
    }

    /// The same shape in dimension `d`.
    pub fn with_dim(self, d: Dim) -> Ty {
        match self {
            Ty::Scalar(_) => Ty::Scalar(d),
            Ty::Vector(_) => Ty::Vector(d),
            Ty::Matrix(_) => Ty::Matrix(d),
        }
    }

    /// The shape with its article, for messages: `a scalar`, `a vector` or `a matrix`.
    pub fn kind(self) -> &'static str {
        match self {
            Ty::Scalar(_) => "a scalar",
            Ty::Vector(_) => "a vector",
            Ty::Matrix(_) => "a matrix",
        }
    }
}

impl std::fmt::Display for Ty {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} in {}", self.kind(), self.dim())
    }
}

/// A checked expression.
#[derive(Clone, Debug)]
pub struct Expr {
    /// What the expression computes, with every name resolved.
    pub kind: ExprKind,
    /// Its type; a bare `0` takes the dimension of whatever it meets.
    pub ty: Ty,
    /// The source text it was checked from.
    pub span: Span,
}

/// A built-in function of the language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// `sin(x)`, of a dimensionless x.
    Sin,
    /// `cos(x)`, of a dimensionless x.
    Cos,
    /// `tan(x)`, of a dimensionless x.
    Tan,
    /// `asin(x)`, in radians.
    Asin,
    /// `acos(x)`, in radians.
    Acos,
    /// `atan(x)`, in radians.
    Atan,
    /// `atan2(y, x)`: the angle of the point (x, y), of two scalars in one dimension.
    Atan2,
    /// `exp(x)`, of a dimensionless x.
    Exp,
    /// `ln(x)`, the natural logarithm of a dimensionless x.
    Ln,
    /// `sqrt(x)`, in the square root of x's dimension.
    Sqrt,
    /// `abs(x)`, in x's dimension.
    Abs,
    /// `sign(x)`, dimensionless.
    Sign,
    /// `min(a, b)`, of two scalars in one dimension.
    Min,
    /// `max(a, b)`, of two scalars in one dimension.
    Max,
    /// `dot(u, v)`, the scalar product of two vectors.
    Dot,
    /// `cross(u, v)`, the vector product of two vectors.
    Cross,
    /// `norm(v)`, the length of a vector, in its dimension.
    Norm,
    /// `unit(v)`, the dimensionless vector of length one along v.
    Unit,
    /// `diag(a, b, c)`, the diagonal matrix of three scalars in one dimension.
    Diag,
    /// `transpose(M)`, of a matrix.
    Transpose,
}

impl Builtin {
    /// The built-in function called `name`, if any; `der`, `sum`, `force`, `moment` and
    /// `omega` are not among these, since the checker treats each on its own.
    pub fn lookup(name: &str) -> Option<Builtin> {
        use Builtin::*;
        Some(match name {
            "sin" => Sin,
            "cos" => Cos,
            "tan" => Tan,
            "asin" => Asin,
            "acos" => Acos,
            "atan" => Atan,
            "atan2" => Atan2,
            "exp" => Exp,
            "ln" => Ln,
            "sqrt" => Sqrt,
            "abs" => Abs,
            "sign" => Sign,
            "min" => Min,
            "max" => Max,
            "dot" => Dot,
            "cross" => Cross,
            "norm" => Norm,
            "unit" => Unit,
            "diag" => Diag,
            "transpose" => Transpose,
            _ => return None,
        })
    }

    /// Every function name the language defines, these and the ones it treats on
    /// their own, for "did you mean" hints.
    pub const NAMES: &'static [&'static str] = &[
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "exp",
        "ln",
        "sqrt",
        "abs",
        "sign",
        "min",
        "max",
        "dot",
        "cross",
        "norm",
        "unit",
        "diag",
        "transpose",
        "der",
        "sum",
        "force",
        "moment",
        "omega",
    ];
}

/// The kinds of checked expression.
#[derive(Clone, Debug)]
pub enum ExprKind {
    /// A number in SI, the unit written already applied; also `pi`.
    Const(f64),
    /// A parameter's value, base or derived.
    Param(ParamId),
    /// A coordinate's value.
    Coord(CoordId),
    /// The index of the enclosing family, as a number.
    Index(FamilyId),
    /// Argument `k` of the enclosing function.
    Arg(usize),
    /// The value of a `let` without arguments (for a family's, this member's).
    Let(LetId),
    /// A call of a `let` with arguments; the arguments are in order.
    Call(LetId, Vec<Expr>),
    /// The value of a state (for a family state, this member's).
    State(StateId),
    /// A call of a runtime function.
    Extern(ExternId, Vec<Expr>),
    /// The sum over the members of a family of a family quantity.
    Sum(FamilyId, Box<Expr>),
    /// The force of a joint's reaction (from its first body on its second), in A.
    JointForce(JointId),
    /// The moment of a joint's reaction, in A.
    JointMoment(JointId),
    /// A body's angular velocity in A (zero for the case).
    BodyOmega(BodyRef),
    /// Axis `k` (0-based) of a frame, as a unit vector in A.
    FrameAxis(FrameRef, usize),
    /// `-x`.
    Neg(Box<Expr>),
    /// `a + b`, of two values of one type.
    Add(Box<Expr>, Box<Expr>),
    /// `a - b`, of two values of one type.
    Sub(Box<Expr>, Box<Expr>),
    /// `a * b`: a scalar times any value, or a matrix times a vector or a matrix.
    Mul(Box<Expr>, Box<Expr>),
    /// `a / b`, by a scalar.
    Div(Box<Expr>, Box<Expr>),
    /// `a ^ b`, of two scalars; the exponent is dimensionless, and a constant when the
    /// base has a dimension.
    Pow(Box<Expr>, Box<Expr>),
    /// A call of a built-in function; the arguments are in order.
    Builtin(Builtin, Vec<Expr>),
    /// The `n`-th total time derivative.
    Der(Box<Expr>, u32),
    /// A vector given by its three components in A.
    Vector(Vec<Expr>),
    /// A matrix given by its rows.
    Matrix(Vec<Vec<Expr>>),
    /// A vector given by its components in a frame, re-expressed in A.
    In(Box<Expr>, FrameRef),
    /// `if a < b then x else y`, with any comparison.
    If {
        /// The left side of the comparison, a scalar.
        lhs: Box<Expr>,
        /// The comparison.
        op: CmpOp,
        /// The right side of the comparison, a scalar of the same dimension.
        rhs: Box<Expr>,
        /// The value where the comparison holds.
        then: Box<Expr>,
        /// The value where it does not, of the same type.
        els: Box<Expr>,
    },
}
