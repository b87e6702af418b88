//! Decides what the generator emits: one function per model entity (each body's
//! motion, each output, each closure residual, each requirement's margin) and the
//! derivation of the derived parameters, all as roots in one DAG.

use crate::lower::{Lowerer, Mat, Val};
use crate::sym::{F1, F2, Node, NodeId, Sym};
use model_dsl::ast::CmpOp;
use model_dsl::ir::{FrameRef, Model};
use model_dsl::{Diagnostic, Span, diag::Code};

/// The highest time derivative of a coordinate that the generated inputs carry.
pub const MAX_COORD_ORDER: u32 = 2;

/// What a function returns, as trees of DAG roots.
#[derive(Clone, Debug)]
pub enum Ret {
    /// One scalar.
    Scalar(NodeId),
    /// A vector.
    Vector([NodeId; 3]),
    /// A matrix, row-major.
    Matrix(Mat),
    /// A struct of the generated crate, with named fields.
    Struct(String, Vec<(String, Ret)>),
    /// An array of scalars, each with what it is (`p'`, `sum(Q_D)`).
    Array(Vec<(String, NodeId)>),
    /// An array of arrays of scalars: each row with what it is, and what each column
    /// is (a Jacobian's rows are rates, its columns states).
    Rows {
        /// Each row's label and scalars.
        rows: Vec<(String, Vec<NodeId>)>,
        /// Each column's label.
        columns: Vec<String>,
        /// Which axis is differentiated by the other, as the listing writes each
        /// entry.
        derivative: Derivative,
    },
    /// Parts, each with its name.
    Tuple(Vec<(&'static str, Ret)>),
}

/// How a [`Ret::Rows`] table's entries read as derivatives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Derivative {
    /// d(row)/d(column): a Jacobian's rows are rates, its columns states.
    RowByColumn,
    /// d(column)/d(row): the generalized forces' slot coefficients, a row per slot
    /// so that the runtime reads each slot's value once for every coordinate.
    ColumnByRow,
}

impl Ret {
    /// Appends every root of the value, in order.
    pub fn roots(&self, out: &mut Vec<NodeId>) {
        match self {
            Ret::Scalar(n) => out.push(*n),
            Ret::Vector(v) => out.extend(v),
            Ret::Matrix(m) => out.extend(m.iter().flatten()),
            Ret::Struct(_, fields) => {
                for (_, r) in fields {
                    r.roots(out);
                }
            }
            Ret::Array(v) => out.extend(v.iter().map(|(_, n)| *n)),
            Ret::Rows { rows, .. } => out.extend(rows.iter().flat_map(|(_, r)| r.iter().copied())),
            Ret::Tuple(parts) => {
                for (_, r) in parts {
                    r.roots(out);
                }
            }
        }
    }

    fn from_val(v: &Val) -> Ret {
        match v {
            Val::S(n) => Ret::Scalar(*n),
            Val::V(c) => Ret::Vector(*c),
            Val::M(m) => Ret::Matrix(*m),
        }
    }

    /// The Rust type the function returns.
    pub fn rust_type(&self) -> String {
        match self {
            Ret::Scalar(_) => "f64".into(),
            Ret::Vector(_) => "[f64; 3]".into(),
            Ret::Matrix(_) => "[[f64; 3]; 3]".into(),
            Ret::Struct(name, _) => format!("crate::{name}"),
            Ret::Array(v) => format!("[f64; {}]", v.len()),
            Ret::Rows { rows, columns, .. } => {
                format!("[[f64; {}]; {}]", columns.len(), rows.len())
            }
            Ret::Tuple(parts) => format!(
                "({})",
                parts
                    .iter()
                    .map(|(_, r)| r.rust_type())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// What kind of entity a generated function computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A body's motion.
    Body,
    /// An output.
    Output,
    /// A closure condition's residual.
    Closure,
    /// A feasibility requirement's margin.
    Require,
    /// The hydraulics: rates, their Jacobian, initial values and runtime-function
    /// arguments.
    System,
    /// The reaction solve: one block of the Newton–Euler equations solved for its
    /// reaction components (its right-hand sides), or a family's reactions summed
    /// onto the global bodies.
    Reaction,
    /// A reaction block's coefficients: they read no acceleration, reaction or
    /// source weight, so the block is eliminated once per positions and velocities.
    Coefficients,
    /// A body's mass, inertia and weight.
    Mass,
    /// A joint's point and the directions of its components.
    Joint,
    /// A load's point, force and moment.
    Load,
    /// The friction of a scope's joints, from its reactions.
    Friction,
    /// Free coordinates: generalized forces, generalized inertia, drive factors.
    Dynamics,
    /// What a group of functions shares, computed once ([`crate::stages`]).
    Stage,
}

/// What a generated function takes, beyond the parameters and coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signature {
    /// `(p, q)`, or `(p, q, i)` for a member of a family; a member's body motions,
    /// joint geometry and loads also read the stages of its frame that they read,
    /// `(p, q, pre, mem, i)`.
    Kinematic(Option<usize>),
    /// `(p, q, xf, xg, uf, ug, lf, w, i)`: a member's own states, runtime values and
    /// reactions, the global states and runtime values, and the source weights; a
    /// function of a staged group also reads its stages, before `i`.
    Family(usize),
    /// `(p, q, xg, ug, sums, lg, rs)`: with the hydraulic sums, the global reactions
    /// and the reaction sums.
    Global,
    /// `(p, q, xg, ug)`: a family's prelude, what its members share at an instant.
    Prelude(usize),
    /// `(p, q, xf, xg, uf, ug, pre, i)`: a member's stage of its reaction blocks.
    Member(usize),
    /// `(p, q, xg, ug, sums)`: the global reaction blocks' stage.
    GlobalStage,
    /// `(p, q, pre, mot, i)`, or `(p, q, gmo)` for the global scope: a reaction
    /// block's coefficients, from the prelude and the motion alone.
    Coefficients(Option<usize>),
}

impl Kind {
    /// The word a listing and an error use for the kind.
    pub fn word(self) -> &'static str {
        match self {
            Kind::Body => "body",
            Kind::Output => "output",
            Kind::Closure => "closure",
            Kind::Require => "requirement",
            Kind::System => "hydraulics",
            Kind::Reaction => "reactions",
            Kind::Coefficients => "coefficients",
            Kind::Mass => "mass properties",
            Kind::Joint => "joint",
            Kind::Load => "load",
            Kind::Friction => "friction",
            Kind::Dynamics => "dynamics",
            Kind::Stage => "stage",
        }
    }
}

/// One emitted function.
#[derive(Clone, Debug)]
pub struct Function {
    /// What the function computes.
    pub kind: Kind,
    /// The model's name for the entity.
    pub entity: String,
    /// The Rust function name.
    pub name: String,
    /// The family it is a member function of, if any.
    pub family: Option<usize>,
    /// What it takes beyond the parameters and coordinates.
    pub signature: Signature,
    /// The declaration it comes from.
    pub span: Span,
    /// The model's description of the entity.
    pub doc: Option<String>,
    /// What it returns.
    pub ret: Ret,
}

/// Where the generated code finds states, runtime values and sums.
#[derive(Clone, Debug, Default)]
pub struct Layout {
    /// State ids of each family, in declaration order.
    pub family_states: Vec<Vec<usize>>,
    /// State ids at global scope.
    pub global_states: Vec<usize>,
    /// Runtime-function slots read by each family, and at global scope.
    pub family_externs: Vec<Vec<usize>>,
    /// Runtime-function slots read at global scope.
    pub global_externs: Vec<usize>,
    /// Sum slots of each family; a global function reads them all, in slot order.
    pub family_sums: Vec<Vec<usize>>,
    /// Reaction components of each family's joints, and of the global joints.
    pub family_reactions: Vec<Vec<usize>>,
    /// Reaction components of the global joints.
    pub global_reactions: Vec<usize>,
    /// Friction slots of each family's joints, and of the global joints.
    pub family_friction: Vec<Vec<usize>>,
    /// Friction slots of the global joints.
    pub global_friction: Vec<usize>,
}

impl Layout {
    /// The slice and position a symbol is read from in generated code.
    pub fn access(&self, s: &Sym) -> Option<(&'static str, usize)> {
        let find = |list: &[usize], k: u32| list.iter().position(|&x| x == k as usize);
        match s {
            Sym::State(k) => {
                for list in &self.family_states {
                    if let Some(j) = find(list, *k) {
                        return Some(("xf", j));
                    }
                }
                find(&self.global_states, *k).map(|j| ("xg", j))
            }
            Sym::Extern(k) => {
                for list in &self.family_externs {
                    if let Some(j) = find(list, *k) {
                        return Some(("uf", j));
                    }
                }
                find(&self.global_externs, *k).map(|j| ("ug", j))
            }
            Sym::Sum(k) => Some(("sums", *k as usize)),
            Sym::Reaction(k) => {
                let k = *k as usize;
                self.family_reactions
                    .iter()
                    .find_map(|list| find(list, k as u32))
                    .map(|j| ("lf", j))
                    .or_else(|| find(&self.global_reactions, k as u32).map(|j| ("lg", j)))
            }
            Sym::ReactionSum(k) => Some(("rs", *k as usize)),
            Sym::Source(k) => Some(("w", *k as usize)),
            // A scope's friction slots follow its reaction components in its slice.
            Sym::Friction(k) => {
                let k = *k as usize;
                self.family_friction
                    .iter()
                    .zip(&self.family_reactions)
                    .find_map(|(list, r)| find(list, k as u32).map(|j| ("lf", r.len() + j)))
                    .or_else(|| {
                        find(&self.global_friction, k as u32)
                            .map(|j| ("lg", self.global_reactions.len() + j))
                    })
            }
            _ => None,
        }
    }
}

/// What the model's entities become: one function each (a body's motion, an
/// output, a closure residual, a requirement's margin, the hydraulics), where the
/// generated code finds its inputs, and the derived parameters. The graph the
/// functions' nodes live in is the [`Lowerer`]'s, which later passes extend.
pub struct Plan {
    /// One function per entity.
    pub functions: Vec<Function>,
    /// Where the generated code finds its inputs.
    pub layout: Layout,
    /// Derived parameters in dependency order, with their definitions.
    pub derived: Vec<(usize, NodeId)>,
    /// Family bounds `(lo, hi)`, as functions of parameters.
    pub family_bounds: Vec<(NodeId, NodeId)>,
    /// Coordinate ranges: `(lo, hi)` or `(0, period)` with `periodic` set.
    pub coord_ranges: Vec<(NodeId, NodeId, bool)>,
}

/// Lowers the model and plans its functions: the first pass of the generator.
pub fn plan(model: &Model) -> Result<(Lowerer<'_>, Plan), Vec<Diagnostic>> {
    let mut low = Lowerer::new(model);
    let mut functions = Vec::new();
    for body in &model.bodies {
        let ret = body_motion(&mut low, body.frame, &body.cg);
        functions.push(Function {
            kind: Kind::Body,
            entity: body.name.clone(),
            name: format!("body_{}", body.name),
            family: body.family,
            signature: Signature::Kinematic(body.family),
            span: body.span,
            doc: body.doc.clone(),
            ret,
        });
    }
    for body in &model.bodies {
        let mass = low.expr(&body.mass, &[]).scalar();
        let inertia = low.expr(&body.inertia, &[]).matrix();
        let weight = match &model.gravity {
            Some(g) => low.expr(g, &[]).vector().map(|x| low.g.mul(&[mass, x])),
            None => [low.g.zero(); 3],
        };
        functions.push(Function {
            kind: Kind::Mass,
            entity: body.name.clone(),
            name: format!("mass_{}", body.name),
            family: body.family,
            signature: Signature::Kinematic(body.family),
            span: body.span,
            doc: Some("Mass, inertia about the CG in the body frame, and weight in A".into()),
            ret: Ret::Struct(
                "MassProperties".into(),
                vec![
                    ("mass".into(), Ret::Scalar(mass)),
                    ("inertia".into(), Ret::Matrix(inertia)),
                    ("weight".into(), Ret::Vector(weight)),
                ],
            ),
        });
    }
    for (j, joint) in model.joints.iter().enumerate() {
        let at = low.expr(&joint.at, &[]).vector();
        let (forces, moments) = low.joint_components(j);
        let dirs = |parts: Vec<(NodeId, [NodeId; 3])>, exprs: &[model_dsl::ir::Expr]| Ret::Rows {
            rows: parts
                .into_iter()
                .zip(exprs)
                .map(|((_, d), e)| (low.text(e).to_string(), d.to_vec()))
                .collect(),
            columns: axes(),
            derivative: Derivative::RowByColumn,
        };
        functions.push(Function {
            kind: Kind::Joint,
            entity: joint.name.clone(),
            name: format!("joint_{}", joint.name),
            family: joint.family,
            signature: Signature::Kinematic(joint.family),
            span: joint.span,
            doc: Some(
                "The joint's point, and the directions of its force and moment components, in A"
                    .into(),
            ),
            ret: Ret::Tuple(vec![
                ("at", Ret::Vector(at)),
                ("force", dirs(forces, &joint.force)),
                ("moment", dirs(moments, &joint.moment)),
            ]),
        });
    }
    for load in &model.loads {
        let zero = [low.g.zero(); 3];
        let at = low.expr(&load.at, &[]).vector();
        let force = load
            .force
            .as_ref()
            .map_or(zero, |e| low.expr(e, &[]).vector());
        let moment = load
            .moment
            .as_ref()
            .map_or(zero, |e| low.expr(e, &[]).vector());
        functions.push(Function {
            kind: Kind::Load,
            entity: load.name.clone(),
            name: format!("load_{}", load.name),
            family: load.family,
            signature: Signature::Kinematic(load.family),
            span: load.span,
            doc: Some("The load's point, force and moment, in A".into()),
            ret: Ret::Tuple(vec![
                ("at", Ret::Vector(at)),
                ("force", Ret::Vector(force)),
                ("moment", Ret::Vector(moment)),
            ]),
        });
    }
    for out in &model.outputs {
        let v = low.expr(&out.value, &[]);
        functions.push(Function {
            kind: Kind::Output,
            entity: out.name.clone(),
            name: format!("output_{}", out.name),
            family: out.family,
            signature: Signature::Kinematic(out.family),
            span: out.span,
            doc: out.doc.clone(),
            ret: Ret::from_val(&v),
        });
    }
    for c in &model.closures {
        let l = low.expr(&c.lhs, &[]).nodes();
        let r = low.expr(&c.rhs, &[]).nodes();
        let g = &mut low.g;
        let mut errors = Vec::new();
        let mut scales = Vec::new();
        for (a, b) in l.iter().zip(&r) {
            let d = g.sub(*a, *b);
            errors.push(g.f1(F1::Abs, d));
            scales.push(g.f1(F1::Abs, *a));
            scales.push(g.f1(F1::Abs, *b));
        }
        let error = max_of(g, &errors);
        let scale = max_of(g, &scales);
        functions.push(Function {
            kind: Kind::Closure,
            entity: c.name.clone(),
            name: format!("closure_{}", c.name),
            family: c.family,
            signature: Signature::Kinematic(c.family),
            span: c.span,
            doc: c.doc.clone(),
            ret: Ret::Struct(
                "Residual".into(),
                vec![
                    ("error".into(), Ret::Scalar(error)),
                    ("scale".into(), Ret::Scalar(scale)),
                ],
            ),
        });
    }
    for req in &model.requires {
        let l = low.expr(&req.lhs, &[]).scalar();
        let r = low.expr(&req.rhs, &[]).scalar();
        let margin = match req.op {
            CmpOp::Ge | CmpOp::Gt => low.g.sub(l, r),
            CmpOp::Le | CmpOp::Lt => low.g.sub(r, l),
        };
        functions.push(Function {
            kind: Kind::Require,
            entity: req.name.clone(),
            name: format!("require_{}", req.name),
            family: req.family,
            signature: Signature::Kinematic(req.family),
            span: req.span,
            doc: req.doc.clone(),
            ret: Ret::Scalar(margin),
        });
    }
    let mut system = system_functions(&mut low);
    let layout = layout(&low);
    // An output or a load that reads the hydraulics takes them as arguments.
    for f in functions
        .iter_mut()
        .filter(|f| matches!(f.kind, Kind::Output | Kind::Load))
    {
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        if low.reads_dynamic(&roots) {
            f.signature = match f.family {
                Some(fam) => Signature::Family(fam),
                None => Signature::Global,
            };
        }
    }
    functions.append(&mut system);
    let derived = derived_in_order(&mut low);
    let family_bounds = model
        .families
        .iter()
        .map(|f| (low.expr(&f.lo, &[]).scalar(), low.expr(&f.hi, &[]).scalar()))
        .collect();
    let coord_ranges = model
        .coords
        .iter()
        .map(|c| match &c.range {
            model_dsl::ir::CoordRange::Interval(lo, hi) => (
                low.expr(lo, &[]).scalar(),
                low.expr(hi, &[]).scalar(),
                false,
            ),
            model_dsl::ir::CoordRange::Periodic(p) => {
                (low.g.zero(), low.expr(p, &[]).scalar(), true)
            }
        })
        .collect();
    let plan = Plan {
        functions,
        layout,
        derived,
        family_bounds,
        coord_ranges,
    };
    plan.check_coordinate_orders(&low)?;
    plan.check_dynamic_uses(&low)?;
    check_finite(&low, &plan.functions, &plan.derived)?;
    Ok((low, plan))
}

/// The labels of A's axes, for the columns of a table of directions.
pub fn axes() -> Vec<String> {
    ["a1", "a2", "a3"].map(String::from).to_vec()
}

fn max_of(g: &mut crate::sym::Graph, xs: &[NodeId]) -> NodeId {
    let mut acc = xs[0];
    for &x in &xs[1..] {
        acc = g.f2(F2::Max, acc, x);
    }
    acc
}

fn body_motion(low: &mut Lowerer, frame: FrameRef, cg: &model_dsl::ir::Expr) -> Ret {
    let m = low.motion(frame, cg);
    let t = m.rotation;
    let r_body = low.mat_vec(&t, m.r_cg);
    let v_body = low.mat_vec(&t, m.v_cg);
    let a_body = low.mat_vec(&t, m.a_cg);
    let fields = [
        ("rotation", Ret::Matrix(t)),
        ("omega", Ret::Vector(m.omega)),
        ("omega_body", Ret::Vector(m.omega_body)),
        ("alpha", Ret::Vector(m.alpha)),
        ("alpha_body", Ret::Vector(m.alpha_body)),
        ("r_cg", Ret::Vector(m.r_cg)),
        ("v_cg", Ret::Vector(m.v_cg)),
        ("a_cg", Ret::Vector(m.a_cg)),
        ("r_cg_body", Ret::Vector(r_body)),
        ("v_cg_body", Ret::Vector(v_body)),
        ("a_cg_body", Ret::Vector(a_body)),
    ];
    Ret::Struct(
        "BodyMotion".into(),
        fields
            .into_iter()
            .map(|(f, r)| (f.to_string(), r))
            .collect(),
    )
}

/// The hydraulics' functions: for each family with states or sums, its members'
/// rates and summands, their Jacobian blocks, initial values and runtime-function
/// arguments; then the same at global scope.
fn system_functions(low: &mut Lowerer) -> Vec<Function> {
    let model = low.model;
    if model.states.is_empty() && low.sums.is_empty() {
        return Vec::new();
    }
    // Lower every rate and initial value first: that creates every sum and
    // runtime-function slot the functions below refer to.
    let rates: Vec<NodeId> = model
        .states
        .iter()
        .map(|s| low.expr(&s.rate, &[]).scalar())
        .collect();
    let inits: Vec<NodeId> = model
        .states
        .iter()
        .map(|s| low.expr(&s.init, &[]).scalar())
        .collect();
    for (k, st) in model.states.iter().enumerate() {
        if low.reads_states(&[inits[k]]) {
            low.errors.push(
                Diagnostic::new(
                    Code::Lowering,
                    format!("the initial value of `{}` depends on a state", st.name),
                )
                .primary(st.span, "states have no value before they are initialised"),
            );
        }
    }
    let span = model.states.first().map_or(Span::default(), |s| s.span);
    let globals: Vec<usize> = (0..model.states.len())
        .filter(|&k| model.states[k].family.is_none())
        .collect();
    let state = |k: usize| (model.states[k].name.clone(), Sym::State(k as u32));
    let rate = |k: usize| (format!("{}'", model.states[k].name), rates[k]);
    let init = |k: usize| (format!("{}(0)", model.states[k].name), inits[k]);
    let global_syms: Vec<(String, Sym)> = globals.iter().map(|&k| state(k)).collect();
    let sum_syms: Vec<(String, Sym)> = low
        .sums
        .iter()
        .enumerate()
        .map(|(k, s)| (s.label.clone(), Sym::Sum(k as u32)))
        .collect();
    let jac = |low: &mut Lowerer, fs: &[(String, NodeId)], wrt: &[(String, Sym)]| -> Ret {
        let rows = fs
            .iter()
            .map(|(label, f)| {
                let row = wrt
                    .iter()
                    .map(|(_, w)| low.g.diff(*f, &crate::sym::Wrt::Sym(w.clone())))
                    .collect();
                (label.clone(), row)
            })
            .collect();
        Ret::Rows {
            rows,
            columns: wrt.iter().map(|(l, _)| l.clone()).collect(),
            derivative: Derivative::RowByColumn,
        }
    };
    // Each runtime-function call's arguments, labelled `A_S(phi_i) ph`.
    let args_of = |low: &Lowerer, family: Option<usize>| -> Vec<(String, NodeId)> {
        low.externs
            .iter()
            .filter(|e| e.family == family)
            .flat_map(|e| {
                let names = &model.externs[e.func].args;
                e.args
                    .iter()
                    .zip(names)
                    .map(|(n, (arg, _))| (format!("{} {arg}", e.label), *n))
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let mut out = Vec::new();
    let mut push = |name: String,
                    entity: &str,
                    family: Option<usize>,
                    signature: Signature,
                    doc: &str,
                    ret: Ret| {
        out.push(Function {
            kind: Kind::System,
            entity: entity.to_string(),
            name,
            family,
            signature,
            span,
            doc: Some(doc.to_string()),
            ret,
        });
    };
    for f in 0..model.families.len() {
        let own: Vec<usize> = (0..model.states.len())
            .filter(|&k| model.states[k].family == Some(f))
            .collect();
        let summands: Vec<(String, NodeId)> = low
            .sums
            .iter()
            .filter(|s| s.family == f)
            .map(|s| (s.label.clone(), s.summand))
            .collect();
        if own.is_empty() && summands.is_empty() {
            continue;
        }
        let index = model.families[f].index.clone();
        let own_rates: Vec<(String, NodeId)> = own.iter().map(|&k| rate(k)).collect();
        let own_syms: Vec<(String, Sym)> = own.iter().map(|&k| state(k)).collect();
        let sig = Signature::Family(f);
        push(
            format!("family_{index}_rates"),
            &format!("rates over {index}"),
            Some(f),
            sig,
            "The rates of a member's states, and its terms of the family sums",
            Ret::Tuple(vec![
                ("rates", Ret::Array(own_rates.clone())),
                ("sum terms", Ret::Array(summands.clone())),
            ]),
        );
        let blocks = vec![
            ("rates by own states", jac(low, &own_rates, &own_syms)),
            ("rates by global states", jac(low, &own_rates, &global_syms)),
            ("sum terms by own states", jac(low, &summands, &own_syms)),
            (
                "sum terms by global states",
                jac(low, &summands, &global_syms),
            ),
        ];
        push(
            format!("family_{index}_jacobian"),
            &format!("jacobian over {index}"),
            Some(f),
            sig,
            "The derivatives of a member's rates and sum terms with respect to its own states and to the global states",
            Ret::Tuple(blocks),
        );
        push(
            format!("family_{index}_init"),
            &format!("initial values over {index}"),
            Some(f),
            sig,
            "A member's states at t = 0",
            Ret::Array(own.iter().map(|&k| init(k)).collect()),
        );
        push(
            format!("family_{index}_extern_args"),
            &format!("runtime-function arguments over {index}"),
            Some(f),
            Signature::Kinematic(Some(f)),
            "The arguments of each runtime-function call a member makes, in slot order",
            Ret::Array(args_of(low, Some(f))),
        );
    }
    let global_rates: Vec<(String, NodeId)> = globals.iter().map(|&k| rate(k)).collect();
    push(
        "global_rates".into(),
        "global rates",
        None,
        Signature::Global,
        "The rates of the global states",
        Ret::Array(global_rates.clone()),
    );
    let blocks = vec![
        (
            "rates by global states",
            jac(low, &global_rates, &global_syms),
        ),
        ("rates by sums", jac(low, &global_rates, &sum_syms)),
    ];
    push(
        "global_jacobian".into(),
        "global jacobian",
        None,
        Signature::Global,
        "The derivatives of the global rates with respect to the global states and to the family sums",
        Ret::Tuple(blocks),
    );
    push(
        "global_init".into(),
        "global initial values",
        None,
        Signature::Global,
        "The global states at t = 0",
        Ret::Array(globals.iter().map(|&k| init(k)).collect()),
    );
    push(
        "global_extern_args".into(),
        "global runtime-function arguments",
        None,
        Signature::Kinematic(None),
        "The arguments of each global runtime-function call, in slot order",
        Ret::Array(args_of(low, None)),
    );
    out
}

fn layout(low: &Lowerer) -> Layout {
    let model = low.model;
    let nf = model.families.len();
    Layout {
        family_states: (0..nf)
            .map(|f| {
                (0..model.states.len())
                    .filter(|&k| model.states[k].family == Some(f))
                    .collect()
            })
            .collect(),
        global_states: (0..model.states.len())
            .filter(|&k| model.states[k].family.is_none())
            .collect(),
        family_externs: (0..nf)
            .map(|f| {
                (0..low.externs.len())
                    .filter(|&k| low.externs[k].family == Some(f))
                    .collect()
            })
            .collect(),
        global_externs: (0..low.externs.len())
            .filter(|&k| low.externs[k].family.is_none())
            .collect(),
        family_sums: (0..nf)
            .map(|f| {
                (0..low.sums.len())
                    .filter(|&k| low.sums[k].family == f)
                    .collect()
            })
            .collect(),
        family_reactions: (0..nf)
            .map(|f| {
                (0..low.reaction_count())
                    .filter(|&k| model.joints[low.reaction_joint(k)].family == Some(f))
                    .collect()
            })
            .collect(),
        global_reactions: (0..low.reaction_count())
            .filter(|&k| model.joints[low.reaction_joint(k)].family.is_none())
            .collect(),
        family_friction: (0..nf).map(|f| friction_slots(low, Some(f))).collect(),
        global_friction: friction_slots(low, None),
    }
}

/// The friction slots of a scope's joints.
fn friction_slots(low: &Lowerer, family: Option<usize>) -> Vec<usize> {
    low.friction_joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| low.model.joints[**j].family == family)
        .flat_map(|(k, _)| 6 * k..6 * k + 6)
        .collect()
}

/// Derived parameters, each after the parameters it uses.
fn derived_in_order(low: &mut Lowerer) -> Vec<(usize, NodeId)> {
    let model = low.model;
    let defs: Vec<(usize, NodeId)> = model
        .params
        .iter()
        .enumerate()
        .filter_map(|(k, p)| p.derived.as_ref().map(|e| (k, low.expr(e, &[]).scalar())))
        .collect();
    let mut done = vec![false; model.params.len()];
    for (k, p) in model.params.iter().enumerate() {
        done[k] = p.derived.is_none();
    }
    let mut out = Vec::new();
    while out.len() < defs.len() {
        let before = out.len();
        for &(k, n) in &defs {
            if done[k] {
                continue;
            }
            let ready = low.g.topo(&[n]).iter().all(|&m| match low.g.node(m) {
                Node::Sym(Sym::Param(j)) => done[*j as usize],
                _ => true,
            });
            if ready {
                done[k] = true;
                out.push((k, n));
            }
        }
        assert!(
            out.len() > before,
            "the checker rejects cyclic derived parameters"
        );
    }
    out
}

/// A constant that folds to infinity or NaN (`1e200*1e200`) is a model error at the
/// entity that holds it, not a literal the emitter cannot write. Every pass checks
/// the functions it adds.
pub fn check_finite(
    low: &Lowerer,
    functions: &[Function],
    derived: &[(usize, NodeId)],
) -> Result<(), Vec<Diagnostic>> {
    let g = &low.g;
    let bad = |roots: &[NodeId]| {
        g.topo(roots)
            .into_iter()
            .any(|n| g.as_const(n).is_some_and(|v| !v.is_finite()))
    };
    let mut diags = Vec::new();
    for f in functions {
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        if bad(&roots) {
            diags.push(
                Diagnostic::new(
                    Code::NonFinite,
                    format!(
                        "{} `{}` holds a constant that folds to infinity or NaN",
                        f.kind.word(),
                        f.entity
                    ),
                )
                .primary(f.span, "a product or power of numbers here overflows")
                .note("write the constant in a range a 64-bit float holds (about 1e-308 to 1e308)"),
            );
        }
    }
    for (k, n) in derived {
        if bad(&[*n]) {
            let p = &low.model.params[*k];
            diags.push(
                Diagnostic::new(
                    Code::NonFinite,
                    format!(
                        "derived parameter `{}` holds a constant that folds to infinity or NaN",
                        p.name
                    ),
                )
                .primary(p.span, "a product or power of numbers here overflows"),
            );
        }
    }
    if diags.is_empty() { Ok(()) } else { Err(diags) }
}

impl Plan {
    /// Bodies, closures and requirements are geometry: they may not read the
    /// hydraulics. Errors the lowering found are reported here too.
    fn check_dynamic_uses(&self, low: &Lowerer) -> Result<(), Vec<Diagnostic>> {
        let mut diags = low.errors.clone();
        for f in &self.functions {
            if f.kind == Kind::System {
                let mut roots = Vec::new();
                f.ret.roots(&mut roots);
                let reads = low.g.topo(&roots).iter().any(|&n| {
                    matches!(
                        low.g.node(n),
                        Node::Sym(Sym::Reaction(_) | Sym::ReactionSum(_) | Sym::Friction(_))
                    )
                });
                if reads {
                    diags.push(
                        Diagnostic::new(
                            Code::Lowering,
                            "the hydraulics depend on a joint's reaction".to_string(),
                        )
                        .primary(
                            f.span,
                            "reactions are solved after the hydraulics, from their states",
                        ),
                    );
                }
                continue;
            }
            if !matches!(
                f.kind,
                Kind::Body | Kind::Closure | Kind::Require | Kind::Mass | Kind::Joint
            ) {
                continue;
            }
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            if low.reads_dynamic(&roots) {
                diags.push(
                    Diagnostic::new(
                        Code::Lowering,
                        format!(
                            "{} `{}` depends on a state, a runtime function, a sum or a reaction",
                            f.kind.word(),
                            f.entity
                        ),
                    )
                    .primary(
                        f.span,
                        "bodies, joints, closures and requirements are geometry of the coordinates alone",
                    ),
                );
            }
        }
        if diags.is_empty() { Ok(()) } else { Err(diags) }
    }

    /// A `der` that needs a coordinate derivative beyond what the inputs carry is a
    /// model error at the entity that asks for it.
    fn check_coordinate_orders(&self, low: &Lowerer) -> Result<(), Vec<Diagnostic>> {
        let mut diags = Vec::new();
        for f in &self.functions {
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            for n in low.g.topo(&roots) {
                if let Node::Sym(Sym::Coord { coord, order }) = low.g.node(n)
                    && *order > MAX_COORD_ORDER
                {
                    let name = &low.model.coords[*coord as usize].name;
                    diags.push(
                            Diagnostic::new(
                                Code::Lowering,
                                format!(
                                    "{} `{}` needs derivative {order} of `{name}`, but coordinates carry derivatives up to {MAX_COORD_ORDER}",
                                    f.kind.word(),
                                    f.entity
                                ),
                            )
                            .primary(f.span, "differentiated too often"),
                        );
                    break;
                }
            }
        }
        if diags.is_empty() { Ok(()) } else { Err(diags) }
    }
}
