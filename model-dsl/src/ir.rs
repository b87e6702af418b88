//! The checked model: every name resolved, every expression typed and dimensioned, and
//! declarations in dependency order. This is what the generator lowers.

use crate::ast::{Axis, CmpOp};
use crate::span::{Source, Span};
use crate::units::Dim;

pub type ParamId = usize;
pub type CoordId = usize;
pub type FamilyId = usize;
pub type LetId = usize;
pub type FrameId = usize;
pub type BodyId = usize;
pub type StateId = usize;
pub type JointId = usize;
pub type ExternId = usize;

#[derive(Clone, Debug)]
pub struct Model {
    pub source: Source,
    /// Base parameters first in declaration order, then derived ones in dependency order.
    pub params: Vec<Param>,
    pub coords: Vec<Coord>,
    /// States of the hydraulics, in declaration order.
    pub states: Vec<State>,
    /// Functions the runtime computes.
    pub externs: Vec<Extern>,
    pub families: Vec<Family>,
    /// Named quantities and functions, in dependency order.
    pub lets: Vec<Let>,
    /// Frames, in dependency order.
    pub frames: Vec<Frame>,
    pub bodies: Vec<Body>,
    pub joints: Vec<Joint>,
    /// Equations left out of the reaction solve.
    pub assumptions: Vec<Assume>,
    pub loads: Vec<Load>,
    pub gravity: Option<Expr>,
    /// The groups the reaction solve's terms are split into for contributions;
    /// empty, or a partition of every load, inertia, the weights and the friction.
    pub sources: Vec<SourceGroup>,
    pub outputs: Vec<Output>,
    pub closures: Vec<Closure>,
    pub requires: Vec<Require>,
}

#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub dim: Dim,
    /// The unit as written in the model, for documentation.
    pub unit: String,
    /// The default value in SI, if the model gives one.
    pub default: Option<f64>,
    /// A lower bound in SI that every value must respect; `true` if strict.
    pub lower: Option<(f64, bool)>,
    /// For a derived parameter, its definition in terms of other parameters.
    pub derived: Option<Expr>,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Coord {
    pub name: String,
    pub dim: Dim,
    pub range: CoordRange,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum CoordRange {
    Interval(Expr, Expr),
    Periodic(Expr),
}

#[derive(Clone, Debug)]
pub struct State {
    pub name: String,
    /// A family state has one value per member.
    pub family: Option<FamilyId>,
    pub dim: Dim,
    /// The value at t = 0.
    pub init: Expr,
    /// The time derivative.
    pub rate: Expr,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Extern {
    pub name: String,
    pub args: Vec<(String, Dim)>,
    pub dim: Dim,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Family {
    /// The index variable, `i`.
    pub index: String,
    pub lo: Expr,
    pub hi: Expr,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Let {
    pub name: String,
    pub family: Option<FamilyId>,
    /// Argument names and dimensions; empty for a plain quantity.
    pub args: Vec<(String, Dim)>,
    pub value: Expr,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameRef {
    /// Frame A.
    Inertial,
    Frame(FrameId),
}

#[derive(Clone, Debug)]
pub enum FrameDef {
    Chain {
        factors: Vec<(Axis, Expr)>,
        parent: FrameRef,
    },
    Rows([Expr; 3]),
}

#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    pub family: Option<FamilyId>,
    pub def: FrameDef,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub family: Option<FamilyId>,
    pub frame: FrameRef,
    pub mass: Expr,
    pub cg: Expr,
    pub inertia: Expr,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BodyRef {
    /// The pump case, fixed in frame A.
    Case,
    Body(BodyId),
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub family: Option<FamilyId>,
    pub from: BodyRef,
    pub to: BodyRef,
    pub at: Expr,
    pub force: Vec<Expr>,
    pub moment: Vec<Expr>,
    /// The coordinate whose generalized force this joint's one component is.
    pub drives: Option<CoordId>,
    /// The friction force and moment on the second body, in A.
    pub friction_force: Option<Expr>,
    pub friction_moment: Option<Expr>,
    pub doc: Option<String>,
    pub span: Span,
}

/// A body's equations along some axes of a frame, left out of the reaction solve.
#[derive(Clone, Debug)]
pub struct Assume {
    pub name: String,
    pub family: Option<FamilyId>,
    pub body: BodyRef,
    pub frame: FrameRef,
    /// Axes (0-based) of `frame` whose force balance is left out.
    pub force: Vec<usize>,
    /// Axes whose moment balance is left out.
    pub moment: Vec<usize>,
    pub doc: Option<String>,
    pub span: Span,
}

/// A group of the terms the reaction solve balances: since the solve is linear in
/// them, each group's share of every reaction is a solve with only that group.
#[derive(Clone, Debug)]
pub struct SourceGroup {
    pub name: String,
    /// Indices into [`Model::loads`].
    pub loads: Vec<usize>,
    /// Bodies whose inertia (−m·a and −dH/dt) is in the group.
    pub inertia: Vec<BodyId>,
    /// Whether the weights of every body are.
    pub weight: bool,
    /// Whether the friction of every joint is.
    pub friction: bool,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Load {
    pub name: String,
    pub family: Option<FamilyId>,
    pub body: BodyRef,
    pub at: Expr,
    pub force: Option<Expr>,
    pub moment: Option<Expr>,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Output {
    pub name: String,
    pub family: Option<FamilyId>,
    /// A force or moment on the case (`output case`): the runtime reports its
    /// statistics, harmonics and sources.
    pub case: bool,
    pub value: Expr,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Closure {
    pub name: String,
    pub family: Option<FamilyId>,
    pub lhs: Expr,
    pub rhs: Expr,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Require {
    pub name: String,
    pub family: Option<FamilyId>,
    /// Feasible when `lhs op rhs`.
    pub lhs: Expr,
    pub op: CmpOp,
    pub rhs: Expr,
    pub blame: Vec<ParamId>,
    pub doc: Option<String>,
    pub span: Span,
}

/// The type of a value: a scalar, a 3-vector or a 3×3 matrix, each with a dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Scalar(Dim),
    Vector(Dim),
    Matrix(Dim),
}

impl Ty {
    pub fn dim(self) -> Dim {
        match self {
            Ty::Scalar(d) | Ty::Vector(d) | Ty::Matrix(d) => d,
        }
    }

    pub fn with_dim(self, d: Dim) -> Ty {
        match self {
            Ty::Scalar(_) => Ty::Scalar(d),
            Ty::Vector(_) => Ty::Vector(d),
            Ty::Matrix(_) => Ty::Matrix(d),
        }
    }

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

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub ty: Ty,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Exp,
    Ln,
    Sqrt,
    Abs,
    Sign,
    Min,
    Max,
    Dot,
    Cross,
    Norm,
    Unit,
    Diag,
    Transpose,
}

impl Builtin {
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

#[derive(Clone, Debug)]
pub enum ExprKind {
    Const(f64),
    Param(ParamId),
    Coord(CoordId),
    /// The index of the enclosing family, as a number.
    Index(FamilyId),
    /// Argument `k` of the enclosing function.
    Arg(usize),
    Let(LetId),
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
    Neg(Box<Expr>),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    Div(Box<Expr>, Box<Expr>),
    Pow(Box<Expr>, Box<Expr>),
    Builtin(Builtin, Vec<Expr>),
    /// The `n`-th total time derivative.
    Der(Box<Expr>, u32),
    Vector(Vec<Expr>),
    /// A matrix given by its rows.
    Matrix(Vec<Vec<Expr>>),
    /// A vector given by its components in a frame, re-expressed in A.
    In(Box<Expr>, FrameRef),
    If {
        lhs: Box<Expr>,
        op: CmpOp,
        rhs: Box<Expr>,
        then: Box<Expr>,
        els: Box<Expr>,
    },
}
