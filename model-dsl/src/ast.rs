//! The syntax tree of a model file, exactly as written, with spans.

use crate::span::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A parsed model file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct File {
    pub items: Vec<Item>,
}

/// A member of a `source`: `NAME` or `NAME(ARG)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceMember {
    pub name: Ident,
    pub arg: Option<Ident>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub kind: ItemKind,
    /// The whole declaration.
    pub span: Span,
    /// The string written at the end of the declaration, if any.
    pub doc: Option<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// `param NAME: UNIT [> BOUND | >= BOUND] [= DEFAULT]`
    Param {
        name: Ident,
        unit: UnitExpr,
        bound: Option<(CmpOp, Expr)>,
        default: Option<Expr>,
    },
    /// `derived NAME: UNIT = EXPR`, a function of parameters only.
    Derived {
        name: Ident,
        unit: UnitExpr,
        value: Expr,
    },
    /// `coord NAME: UNIT in LO..HI` or `coord NAME: UNIT periodic PERIOD`: a generalized
    /// coordinate driven from outside, with the range that feasibility checks sweep.
    Coord {
        name: Ident,
        unit: UnitExpr,
        range: CoordRange,
    },
    /// `state NAME: UNIT init = EXPR rate = EXPR`: a state of the hydraulics, with its
    /// value at t = 0 and its time derivative.
    State {
        name: Ident,
        unit: UnitExpr,
        init: Expr,
        rate: Expr,
    },
    /// `extern NAME(ARG: UNIT, ...): UNIT`: a function the runtime computes (such as a
    /// port area from the valve plate's geometry); its arguments may not depend on states.
    Extern {
        name: Ident,
        args: Vec<(Ident, UnitExpr)>,
        unit: UnitExpr,
    },
    /// `let NAME[(ARG: UNIT, ...)][: UNIT] = EXPR`, a named quantity or a function.
    Let {
        name: Ident,
        args: Vec<(Ident, UnitExpr)>,
        unit: Option<UnitExpr>,
        value: Expr,
    },
    /// `frame NAME = Tz(a) * Tx(b) * PARENT` or `frame NAME = rows(u, v, w)`.
    Frame { name: Ident, def: FrameDef },
    /// `body NAME { frame = F  mass = M  cg = R  inertia = J }`
    Body { name: Ident, fields: Vec<Field> },
    /// `joint NAME: FROM -> TO at POINT { force along U, ...  moment along V, ... }`:
    /// the reaction that FROM exerts on TO, with the components it carries.
    Joint {
        name: Ident,
        from: Ident,
        to: Ident,
        at: Expr,
        force: Vec<Expr>,
        moment: Vec<Expr>,
        /// `drives COORD`: the joint's one component is the generalized force of
        /// that coordinate (the input torque of phi, the ram force of theta).
        drives: Option<Ident>,
        /// `friction force = F` and `friction moment = M`: what the joint's friction
        /// exerts on its second body, in A (the first body takes the opposite).
        /// They may depend on the reactions, through `force(J)` and `moment(J)`.
        friction: Friction,
    },
    /// `assume NAME: BODY ignores force along U, ... moment along V, ...`: a body
    /// whose equations along those axes are left out of the reaction solve (a planar
    /// mechanism's out-of-plane balance, say).
    Assume {
        name: Ident,
        body: Ident,
        force: Vec<Expr>,
        moment: Vec<Expr>,
    },
    /// `load NAME: BODY at POINT { force = F  moment = M }`, an applied force term.
    Load {
        name: Ident,
        body: Ident,
        at: Expr,
        fields: Vec<Field>,
    },
    /// `gravity = G`, the acceleration of gravity in frame A.
    Gravity { value: Expr },
    /// `source NAME: MEMBER, ...`: a group of the terms the reaction solve balances,
    /// whose share of every reaction is reported on its own (a contribution). A
    /// member is a load's name, `inertia(BODY)`, `weight` or `friction`.
    Source {
        name: Ident,
        members: Vec<SourceMember>,
    },
    /// `output [case] NAME[: UNIT] = EXPR`; `case` marks a force or moment on the
    /// case, which the runtime analyses (statistics, harmonics, sources).
    Output {
        name: Ident,
        case: bool,
        unit: Option<UnitExpr>,
        value: Expr,
    },
    /// `closure NAME: LHS == RHS`, a loop-closure condition that the closed forms of the
    /// model must satisfy; the generator verifies it.
    Closure { name: Ident, lhs: Expr, rhs: Expr },
    /// `require NAME: LHS >= RHS blame P, ...`, a feasibility condition on the geometry,
    /// checked over the coordinate ranges when parameters are loaded.
    Require {
        name: Ident,
        lhs: Expr,
        op: CmpOp,
        rhs: Expr,
        blame: Vec<Ident>,
    },
    /// `for i in LO..HI { ... }`, an indexed family of declarations.
    For {
        index: Ident,
        lo: Expr,
        hi: Expr,
        items: Vec<Item>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum CoordRange {
    Interval(Expr, Expr),
    Periodic(Expr),
}

/// `key = value` inside a body or load block.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub key: Ident,
    pub value: Expr,
}

#[derive(Clone, Debug, PartialEq)]
pub enum FrameDef {
    /// Elementary rotations in the seed's matrix order, then the parent frame:
    /// `Tz(a) * Tx(b) * P` is the matrix `Tz(a)·Tx(b)·T_P`.
    Chain {
        factors: Vec<(Axis, Expr)>,
        parent: Ident,
    },
    /// The three axes written as vectors in frame A.
    Rows(Vec<Expr>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "Tx",
            Axis::Y => "Ty",
            Axis::Z => "Tz",
        }
    }
}

/// A unit as written: `kg*m^2`, `m/s^2`, `1`.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitExpr {
    /// `(name, exponent)`; a divided factor has a negative exponent.
    pub factors: Vec<(Ident, i32)>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number, optionally with a unit: `2`, `38 [mm]`.
    Num {
        value: f64,
        unit: Option<UnitExpr>,
    },
    Name(Ident),
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    Neg(Box<Expr>),
    Bin {
        op: BinOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    /// `[a, b, c]`; a vector of three vectors is a matrix given by rows.
    Vector(Vec<Expr>),
    /// `F.e1`: an axis of a frame, as a unit vector in A.
    Member {
        base: Box<Expr>,
        field: Ident,
    },
    /// `v in F`: a vector given by its components in frame F.
    In {
        value: Box<Expr>,
        frame: Ident,
    },
    /// `if a < b then x else y`
    If {
        lhs: Box<Expr>,
        op: CmpOp,
        rhs: Box<Expr>,
        then: Box<Expr>,
        els: Box<Expr>,
    },
}

/// A joint's friction terms.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Friction {
    pub force: Option<Expr>,
    pub moment: Option<Expr>,
}
