//! The syntax tree of a model file, exactly as written, with spans.

use crate::span::Span;

/// A name as written, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The name's text.
    pub name: String,
    /// Where the name stands in the source.
    pub span: Span,
}

/// A parsed model file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct File {
    /// The top-level declarations, in source order.
    pub items: Vec<Item>,
}

/// A member of a `source`: `NAME` or `NAME(ARG)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceMember {
    /// A load's name, or `inertia`, `weight` or `friction`.
    pub name: Ident,
    /// The body of `inertia(BODY)`; `None` for the other members.
    pub arg: Option<Ident>,
}

/// One declaration, with its span and its doc string.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// What the declaration declares.
    pub kind: ItemKind,
    /// The whole declaration.
    pub span: Span,
    /// The string written at the end of the declaration, if any.
    pub doc: Option<String>,
}

/// The kinds of declaration, one per keyword.
#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// `param NAME: UNIT [> BOUND | >= BOUND] [= DEFAULT]`
    Param {
        /// The parameter's name, which is also its key in parameter files.
        name: Ident,
        /// The parameter's unit; a bound or default written without units is in it.
        unit: UnitExpr,
        /// `> BOUND` or `>= BOUND`: a lower bound that every value must respect.
        bound: Option<(CmpOp, Expr)>,
        /// `= DEFAULT`: a constant used when a parameter file gives no value.
        default: Option<Expr>,
    },
    /// `derived NAME: UNIT = EXPR`, a function of parameters only.
    Derived {
        /// The parameter's name; parameter files cannot set it.
        name: Ident,
        /// The unit, which the value's dimension must match.
        unit: UnitExpr,
        /// The defining expression, of parameters only.
        value: Expr,
    },
    /// `coord NAME: UNIT in LO..HI` or `coord NAME: UNIT periodic PERIOD`: a generalized
    /// coordinate driven from outside, with the range that feasibility checks sweep.
    Coord {
        /// The coordinate's name.
        name: Ident,
        /// The unit of the coordinate and of its range or period.
        unit: UnitExpr,
        /// `in LO..HI` or `periodic PERIOD`.
        range: CoordRange,
    },
    /// `state NAME: UNIT init = EXPR rate = EXPR`: a state of the hydraulics, with its
    /// value at t = 0 and its time derivative.
    State {
        /// The state's name.
        name: Ident,
        /// The unit of the state's value; its rate is in this unit per second.
        unit: UnitExpr,
        /// `init = EXPR`: the value at t = 0.
        init: Expr,
        /// `rate = EXPR`: the time derivative.
        rate: Expr,
    },
    /// `extern NAME(ARG: UNIT, ...): UNIT`: a function the runtime computes (such as a
    /// port area from the valve plate's geometry); its arguments may not depend on states.
    Extern {
        /// The function's name, which the runtime implements.
        name: Ident,
        /// Each argument's name and unit, in the order written.
        args: Vec<(Ident, UnitExpr)>,
        /// The unit of the result.
        unit: UnitExpr,
    },
    /// `let NAME[(ARG: UNIT, ...)][: UNIT] = EXPR`, a named quantity or a function.
    Let {
        /// The quantity's or function's name.
        name: Ident,
        /// `(ARG: UNIT, ...)`: each argument's name and unit; empty for a plain quantity.
        args: Vec<(Ident, UnitExpr)>,
        /// `: UNIT`, the unit the value must have, if written.
        unit: Option<UnitExpr>,
        /// The defining expression after `=`.
        value: Expr,
    },
    /// `frame NAME = Tz(a) * Tx(b) * PARENT` or `frame NAME = rows(u, v, w)`.
    Frame {
        /// The frame's name.
        name: Ident,
        /// The definition after `=`.
        def: FrameDef,
    },
    /// `body NAME { frame = F  mass = M  cg = R  inertia = J }`
    Body {
        /// The body's name.
        name: Ident,
        /// The fields in the order written; the checker requires each of `frame`, `mass`,
        /// `cg` and `inertia` once.
        fields: Vec<Field>,
    },
    /// `joint NAME: FROM -> TO at POINT { force along U, ...  moment along V, ... }`:
    /// the reaction that FROM exerts on TO, with the components it carries.
    Joint {
        /// The joint's name, which `force(J)` and `moment(J)` take.
        name: Ident,
        /// FROM: the body that exerts the reaction, or `case`.
        from: Ident,
        /// TO: the body that receives the reaction, or `case`.
        to: Ident,
        /// POINT: where the reaction acts, a position in A.
        at: Expr,
        /// The directions after `force along`, in the order written.
        force: Vec<Expr>,
        /// The directions after `moment along`, in the order written.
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
        /// The assumption's name.
        name: Ident,
        /// BODY: the body whose equations are left out.
        body: Ident,
        /// The axes after `force along`, whose force balance is left out.
        force: Vec<Expr>,
        /// The axes after `moment along`, whose moment balance is left out.
        moment: Vec<Expr>,
    },
    /// `load NAME: BODY at POINT { force = F  moment = M }`, an applied force term.
    Load {
        /// The load's name, which a `source` may list.
        name: Ident,
        /// BODY: the body the load acts on.
        body: Ident,
        /// POINT: where the force acts, a position in A.
        at: Expr,
        /// The `force` and `moment` fields in the order written; each is optional.
        fields: Vec<Field>,
    },
    /// `gravity = G`, the acceleration of gravity in frame A.
    Gravity {
        /// G: a vector in A, in m/s^2.
        value: Expr,
    },
    /// `source NAME: MEMBER, ...`: a group of the terms the reaction solve balances,
    /// whose share of every reaction is reported on its own (a contribution). A
    /// member is a load's name, `inertia(BODY)`, `weight` or `friction`.
    Source {
        /// The group's name, as the contributions report it.
        name: Ident,
        /// The members after `:`, in the order written.
        members: Vec<SourceMember>,
    },
    /// `output [case] NAME[: UNIT] = EXPR`; `case` marks a force or moment on the
    /// case, which the runtime analyses (statistics, harmonics, sources).
    Output {
        /// The output's name; outputs have a namespace of their own.
        name: Ident,
        /// Whether `case` is written before the name.
        case: bool,
        /// `: UNIT`, the unit the value must have, if written.
        unit: Option<UnitExpr>,
        /// The expression after `=`.
        value: Expr,
    },
    /// `closure NAME: LHS == RHS`, a loop-closure condition that the closed forms of the
    /// model must satisfy; the generator verifies it.
    Closure {
        /// The closure's name.
        name: Ident,
        /// The left side of `==`.
        lhs: Expr,
        /// The right side of `==`.
        rhs: Expr,
    },
    /// `require NAME: LHS >= RHS blame P, ...`, a feasibility condition on the geometry,
    /// checked over the coordinate ranges when parameters are loaded.
    Require {
        /// The requirement's name.
        name: Ident,
        /// The left side of the comparison.
        lhs: Expr,
        /// The comparison; any of `<`, `<=`, `>` and `>=`.
        op: CmpOp,
        /// The right side of the comparison.
        rhs: Expr,
        /// The parameters named after `blame`: the ones to change when it fails.
        blame: Vec<Ident>,
    },
    /// `for i in LO..HI { ... }`, an indexed family of declarations.
    For {
        /// The index variable, `i`.
        index: Ident,
        /// LO: the first value of the index.
        lo: Expr,
        /// HI: the last value of the index; the range includes it.
        hi: Expr,
        /// The declarations inside the braces; none of them is a `for`.
        items: Vec<Item>,
    },
}

/// The range of a coordinate, as written.
#[derive(Clone, Debug, PartialEq)]
pub enum CoordRange {
    /// `in LO..HI`: the ends of the range that feasibility checks sweep.
    Interval(Expr, Expr),
    /// `periodic PERIOD`: a coordinate whose values repeat with this period.
    Periodic(Expr),
}

/// `key = value` inside a body or load block.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// The key, such as `mass` or `force`.
    pub key: Ident,
    /// The expression after `=`.
    pub value: Expr,
}

/// The definition of a frame, after `frame NAME =`.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameDef {
    /// Elementary rotations in the seed's matrix order, then the parent frame:
    /// `Tz(a) * Tx(b) * P` is the matrix `Tz(a)·Tx(b)·T_P`.
    Chain {
        /// The rotations `Tx(..)`, `Ty(..)` and `Tz(..)` in the order written, each
        /// with its angle.
        factors: Vec<(Axis, Expr)>,
        /// The frame written last: `A` or a declared frame.
        parent: Ident,
    },
    /// The three axes written as vectors in frame A.
    Rows(Vec<Expr>),
}

/// The axis of an elementary rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// About the first axis: `Tx`.
    X,
    /// About the second axis: `Ty`.
    Y,
    /// About the third axis: `Tz`.
    Z,
}

impl Axis {
    /// The rotation's name as written: `Tx`, `Ty` or `Tz`.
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
    /// The whole unit.
    pub span: Span,
}

/// An expression as written, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What the expression is.
    pub kind: ExprKind,
    /// The expression's text, including any parentheses around it.
    pub span: Span,
}

/// A binary arithmetic operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`, which groups to the right and binds tighter than unary `-`: `-a^b` is
    /// `-(a^b)`.
    Pow,
}

impl BinOp {
    /// The operator as written.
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

/// A comparison, in a parameter's bound, a requirement or an `if`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl CmpOp {
    /// Whether `a op b` holds.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
        }
    }

    /// The comparison as written.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number, optionally with a unit: `2`, `38 [mm]`.
    Num {
        /// The number as written, before any conversion to SI.
        value: f64,
        /// The unit in `[...]`, if written.
        unit: Option<UnitExpr>,
    },
    /// A name: of a declaration, a function argument, a family index, `pi`, `A` or
    /// `case`.
    Name(Ident),
    /// `f(x, ...)`: a built-in, a `let` with arguments or a runtime function.
    Call {
        /// The function's name.
        func: Ident,
        /// The arguments, in the order written.
        args: Vec<Expr>,
    },
    /// `-x`
    Neg(Box<Expr>),
    /// `lhs op rhs`
    Bin {
        /// The operator.
        op: BinOp,
        /// The left operand.
        lhs: Box<Expr>,
        /// The right operand.
        rhs: Box<Expr>,
    },
    /// `[a, b, c]`; a vector of three vectors is a matrix given by rows.
    Vector(Vec<Expr>),
    /// `F.e1`: an axis of a frame, as a unit vector in A.
    Member {
        /// What stands before the `.`; the checker accepts only a frame's name.
        base: Box<Expr>,
        /// The axis after the `.`: `e1`, `e2` or `e3`.
        field: Ident,
    },
    /// `v in F`: a vector given by its components in frame F.
    In {
        /// The vector of components.
        value: Box<Expr>,
        /// The frame the components are in.
        frame: Ident,
    },
    /// `if a < b then x else y`
    If {
        /// The left side of the comparison.
        lhs: Box<Expr>,
        /// The comparison.
        op: CmpOp,
        /// The right side of the comparison.
        rhs: Box<Expr>,
        /// The value where the comparison holds.
        then: Box<Expr>,
        /// The value where it does not.
        els: Box<Expr>,
    },
}

/// A joint's friction terms.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Friction {
    /// `friction force = F`, if written.
    pub force: Option<Expr>,
    /// `friction moment = M`, if written.
    pub moment: Option<Expr>,
}
