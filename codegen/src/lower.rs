//! Lowers checked model expressions into the DAG: scalars, 3-vectors and 3×3 matrices
//! of nodes. Named quantities, frames and function calls are lowered once and shared.

use crate::sym::{Cmp, F1, F2, Graph, Identity, Node, NodeId, Sym};
use model_dsl::ast::{Axis, CmpOp};
use model_dsl::ir::{Builtin, ExprKind, FrameDef, FrameRef, Model};
use std::collections::HashMap;

/// A lowered value.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    /// A scalar.
    S(NodeId),
    /// A vector, in the frame its expression is written in.
    V([NodeId; 3]),
    /// A 3×3 matrix, row-major.
    M([[NodeId; 3]; 3]),
}

impl Val {
    /// The scalar; the checker has made sure the value is one.
    pub fn scalar(&self) -> NodeId {
        match self {
            Val::S(n) => *n,
            _ => panic!("the checker guarantees a scalar here"),
        }
    }

    /// The vector; the checker has made sure the value is one.
    pub fn vector(&self) -> [NodeId; 3] {
        match self {
            Val::V(v) => *v,
            _ => panic!("the checker guarantees a vector here"),
        }
    }

    /// The matrix; the checker has made sure the value is one.
    pub fn matrix(&self) -> [[NodeId; 3]; 3] {
        match self {
            Val::M(m) => *m,
            _ => panic!("the checker guarantees a matrix here"),
        }
    }

    /// Every node of the value, row by row.
    pub fn nodes(&self) -> Vec<NodeId> {
        match self {
            Val::S(n) => vec![*n],
            Val::V(v) => v.to_vec(),
            Val::M(m) => m.iter().flatten().copied().collect(),
        }
    }
}

/// A 3×3 matrix of nodes, row-major.
pub type Mat = [[NodeId; 3]; 3];

/// A joint's components: each one's magnitude and unit direction in A.
pub type Components = Vec<(NodeId, [NodeId; 3])>;

/// A call of a runtime function with particular arguments: the runtime evaluates it
/// and the generated code reads its value.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternSlot {
    /// The runtime function called, an index into the model's externs.
    pub func: usize,
    /// The family whose index the arguments use, if any.
    pub family: Option<usize>,
    /// The arguments, as nodes.
    pub args: Vec<NodeId>,
    /// The call as the model writes it: `A_S(phi_i)`.
    pub label: String,
}

/// One scalar summed over the members of a family.
#[derive(Clone, Debug, PartialEq)]
pub struct SumSlot {
    /// The family summed over.
    pub family: usize,
    /// The summand, in terms of the member's index and states.
    pub summand: NodeId,
    /// The sum as the model writes it, with the component of a vector's:
    /// `sum(Q_D)`, `sum(F)[2]`.
    pub label: String,
}

/// The text of a declaration's description, or nothing.
fn doc(d: &Option<String>) -> &str {
    d.as_deref().unwrap_or("")
}

fn dim_word(d: model_dsl::units::Dim) -> String {
    format!("{:?}", d.raw())
}

/// Turns the checked model into nodes of one expression graph, remembering the runtime-function
/// calls and family sums it meets; later passes extend the same graph.
pub struct Lowerer<'m> {
    /// The checked model.
    pub model: &'m Model,
    /// The expression graph.
    pub g: Graph,
    /// Every distinct runtime-function call, by slot.
    pub externs: Vec<ExternSlot>,
    /// Every distinct family sum, by slot.
    pub sums: Vec<SumSlot>,
    /// Errors found while lowering, with the span of the expression.
    pub errors: Vec<model_dsl::Diagnostic>,
    lets: HashMap<(usize, Vec<NodeId>), Val>,
    frames: HashMap<usize, Mat>,
    /// The nodes that are the value of a named quantity, with its name: the emitter
    /// names its temporaries after them.
    pub names: Vec<(NodeId, String)>,
}

impl<'m> Lowerer<'m> {
    /// A lowerer with an empty graph for `model`.
    pub fn new(model: &'m Model) -> Lowerer<'m> {
        Lowerer {
            model,
            g: Graph::new(),
            lets: HashMap::new(),
            frames: HashMap::new(),
            names: Vec::new(),
            externs: Vec::new(),
            sums: Vec::new(),
            errors: Vec::new(),
        }
    }

    /// A parameter is what its declaration says of it, without its name.
    pub fn param(&mut self, id: usize) -> NodeId {
        let p = &self.model.params[id];
        let identity = Identity::of(&[
            "param",
            &dim_word(p.dim),
            &format!("{:?} {:?}", p.lower, p.default),
            if p.derived.is_some() {
                "derived"
            } else {
                "base"
            },
            doc(&p.doc),
        ]);
        let name = p.name.clone();
        self.g.sym(Sym::Param(id as u32), &name, identity)
    }

    /// The `order`-th time derivative of coordinate `id`, identified by its dimension, range kind
    /// and description (not its name).
    pub fn coord(&mut self, id: usize, order: u32) -> NodeId {
        let c = &self.model.coords[id];
        let range = match c.range {
            model_dsl::ir::CoordRange::Interval(..) => "interval",
            model_dsl::ir::CoordRange::Periodic(_) => "periodic",
        };
        let mut identity = Identity::of(&["coord", &dim_word(c.dim), range, doc(&c.doc)]);
        for _ in 0..order {
            identity = identity.with(&["der"]);
        }
        let name = format!("{}{}", c.name, "'".repeat(order as usize));
        self.g.sym(
            Sym::Coord {
                coord: id as u32,
                order,
            },
            &name,
            identity,
        )
    }

    /// A family's index is identified by its bounds.
    pub fn index(&mut self, family: usize) -> NodeId {
        let f = &self.model.families[family];
        let lo = self.expr(&f.lo, &[]).scalar();
        let hi = self.expr(&f.hi, &[]).scalar();
        let identity = Identity::of(&["index"]).with_nodes(&self.g, &[lo, hi]);
        let name = f.index.clone();
        self.g.sym(Sym::Index(family as u32), &name, identity)
    }

    /// The source text of a model expression.
    pub fn text(&self, e: &model_dsl::ir::Expr) -> &'m str {
        &self.model.source.text[e.span.range()]
    }

    /// The value of model expression `e`, with `args` bound to the parameters of the function it is
    /// the body of.
    pub fn expr(&mut self, e: &model_dsl::ir::Expr, args: &[NodeId]) -> Val {
        use Val::*;
        match &e.kind {
            ExprKind::Const(v) => S(self.g.constant(*v)),
            ExprKind::Param(id) => S(self.param(*id)),
            ExprKind::Coord(id) => S(self.coord(*id, 0)),
            ExprKind::Index(f) => S(self.index(*f)),
            ExprKind::Arg(k) => S(args[*k]),
            ExprKind::Let(id) => self.let_value(*id, Vec::new()),
            ExprKind::Call(id, call_args) => {
                let vals: Vec<NodeId> = call_args
                    .iter()
                    .map(|a| self.expr(a, args).scalar())
                    .collect();
                self.let_value(*id, vals)
            }
            ExprKind::FrameAxis(f, k) => V(self.frame(*f)[*k]),
            ExprKind::Neg(a) => {
                let v = self.expr(a, args);
                self.map(&v, |g, n| g.neg(n))
            }
            ExprKind::Add(a, b) | ExprKind::Sub(a, b) => {
                let x = self.expr(a, args);
                let y = self.expr(b, args);
                let sub = matches!(e.kind, ExprKind::Sub(..));
                self.zip(
                    &x,
                    &y,
                    |g, p, q| if sub { g.sub(p, q) } else { g.add(&[p, q]) },
                )
            }
            ExprKind::Mul(a, b) => {
                let x = self.expr(a, args);
                let y = self.expr(b, args);
                self.mul(&x, &y)
            }
            ExprKind::Div(a, b) => {
                let x = self.expr(a, args);
                let d = self.expr(b, args).scalar();
                self.map(&x, |g, n| g.div(n, d))
            }
            ExprKind::Pow(a, b) => {
                let x = self.expr(a, args).scalar();
                let y = self.expr(b, args).scalar();
                S(self.g.pow(x, y))
            }
            ExprKind::Builtin(b, call_args) => {
                let vals: Vec<Val> = call_args.iter().map(|a| self.expr(a, args)).collect();
                self.builtin(*b, &vals)
            }
            ExprKind::Der(a, k) => {
                let v = self.expr(a, args);
                if self.reads_dynamic(&v.nodes()) {
                    self.errors.push(
                        model_dsl::Diagnostic::new(
                            model_dsl::diag::Code::Lowering,
                            "`der` of an expression that depends on a state, a runtime function or a sum",
                        )
                        .primary(e.span, "its rate is not known in closed form")
                        .note("differentiate the kinematic part, and use a state's own rate"),
                    );
                }
                let k = *k;
                self.map(&v, |g, n| g.der(n, k))
            }
            ExprKind::State(id) => {
                let st = &self.model.states[*id];
                let identity = Identity::of(&[
                    "state",
                    &dim_word(st.dim),
                    if st.family.is_some() {
                        "member"
                    } else {
                        "global"
                    },
                    doc(&st.doc),
                ]);
                let name = st.name.clone();
                S(self.g.sym(Sym::State(*id as u32), &name, identity))
            }
            ExprKind::Extern(id, call_args) => {
                let vals: Vec<NodeId> = call_args
                    .iter()
                    .map(|a| self.expr(a, args).scalar())
                    .collect();
                if self.reads_states(&vals) {
                    self.errors.push(
                        model_dsl::Diagnostic::new(
                            model_dsl::diag::Code::Lowering,
                            format!(
                                "the arguments of `{}` depend on a state",
                                self.model.externs[*id].name
                            ),
                        )
                        .primary(
                            e.span,
                            "a runtime function is evaluated before the states are known",
                        ),
                    );
                }
                let family = self.family_of(&vals);
                let func = &self.model.externs[*id];
                let identity = Identity::of(&["extern", &dim_word(func.dim), doc(&func.doc)])
                    .with_nodes(&self.g, &vals);
                let k = match self
                    .externs
                    .iter()
                    .position(|s| s.func == *id && s.args == vals)
                {
                    Some(k) => k,
                    None => {
                        let label = self.text(e).to_string();
                        self.externs.push(ExternSlot {
                            func: *id,
                            family,
                            args: vals,
                            label,
                        });
                        self.externs.len() - 1
                    }
                };
                let name = self.externs[k].label.clone();
                S(self.g.sym(Sym::Extern(k as u32), &name, identity))
            }
            ExprKind::Sum(f, inner) => {
                let v = self.expr(inner, args);
                let f = *f;
                let nodes = v.nodes();
                let mut out = Vec::new();
                let text = self.text(e);
                let vector = nodes.len() > 1;
                for (c, n) in nodes.into_iter().enumerate() {
                    let k = match self
                        .sums
                        .iter()
                        .position(|s| s.family == f && s.summand == n)
                    {
                        Some(k) => k,
                        None => {
                            let label = if vector {
                                format!("{text}[{c}]")
                            } else {
                                text.to_string()
                            };
                            self.sums.push(SumSlot {
                                family: f,
                                summand: n,
                                label,
                            });
                            self.sums.len() - 1
                        }
                    };
                    let identity = Identity::of(&["sum"]).with_nodes(&self.g, &[n]);
                    let name = self.sums[k].label.clone();
                    out.push(self.g.sym(Sym::Sum(k as u32), &name, identity));
                }
                match v {
                    Val::S(_) => S(out[0]),
                    Val::V(_) => V([out[0], out[1], out[2]]),
                    Val::M(_) => unreachable!("the checker sums only scalars and vectors"),
                }
            }
            ExprKind::BodyOmega(b) => V(match b {
                model_dsl::ir::BodyRef::Case => [self.g.zero(); 3],
                model_dsl::ir::BodyRef::Body(k) => {
                    let body = &self.model.bodies[*k];
                    self.motion(body.frame, &body.cg).omega
                }
            }),
            ExprKind::JointForce(j) => V(self.joint_force(*j)),
            ExprKind::JointMoment(j) => V(self.joint_moment(*j)),
            ExprKind::Vector(elems) => {
                let v: Vec<NodeId> = elems.iter().map(|x| self.expr(x, args).scalar()).collect();
                V([v[0], v[1], v[2]])
            }
            ExprKind::Matrix(rows) => {
                let mut m = [[self.g.zero(); 3]; 3];
                for (r, row) in rows.iter().enumerate() {
                    for (c, x) in row.iter().enumerate() {
                        m[r][c] = self.expr(x, args).scalar();
                    }
                }
                M(m)
            }
            ExprKind::In(v, f) => {
                let v = self.expr(v, args).vector();
                let t = self.frame(*f);
                V(self.transpose_times(&t, v))
            }
            ExprKind::If {
                lhs,
                op,
                rhs,
                then,
                els,
            } => {
                let a = self.expr(lhs, args).scalar();
                let b = self.expr(rhs, args).scalar();
                let t = self.expr(then, args);
                let f = self.expr(els, args);
                let c = match op {
                    CmpOp::Lt => Cmp::Lt,
                    CmpOp::Le => Cmp::Le,
                    CmpOp::Gt => Cmp::Gt,
                    CmpOp::Ge => Cmp::Ge,
                };
                self.zip(&t, &f, |g, x, y| g.select(c, a, b, x, y))
            }
        }
    }

    /// Whether any of the nodes reads a state, a runtime function or a sum.
    pub fn reads_dynamic(&self, roots: &[NodeId]) -> bool {
        self.g.topo(roots).iter().any(|&n| {
            matches!(
                self.g.node(n),
                Node::Sym(
                    Sym::State(_)
                        | Sym::Extern(_)
                        | Sym::Sum(_)
                        | Sym::Reaction(_)
                        | Sym::ReactionSum(_)
                        | Sym::Friction(_)
                )
            )
        })
    }

    /// Whether any of the nodes reads a state or a sum of states.
    pub fn reads_states(&self, roots: &[NodeId]) -> bool {
        self.g
            .topo(roots)
            .iter()
            .any(|&n| matches!(self.g.node(n), Node::Sym(Sym::State(_) | Sym::Sum(_))))
    }

    /// The family whose index the nodes use, if any.
    pub fn family_of(&self, roots: &[NodeId]) -> Option<usize> {
        self.g
            .topo(roots)
            .iter()
            .find_map(|&n| match self.g.node(n) {
                Node::Sym(Sym::Index(f)) => Some(*f as usize),
                Node::Sym(Sym::State(k)) => self.model.states[*k as usize].family,
                Node::Sym(Sym::Extern(k)) => self.externs[*k as usize].family,
                Node::Sym(Sym::Reaction(k)) => {
                    self.model.joints[self.reaction_joint(*k as usize)].family
                }
                Node::Sym(Sym::Friction(k)) => {
                    self.model.joints[self.friction_joints()[*k as usize / 6]].family
                }
                _ => None,
            })
    }

    /// The first reaction component of joint `j`: components are numbered joint by
    /// joint, forces before moments, in declaration order.
    pub fn reaction_base(&self, j: usize) -> usize {
        self.model.joints[..j]
            .iter()
            .map(|x| x.force.len() + x.moment.len())
            .sum()
    }

    /// The number of reaction components of the model.
    pub fn reaction_count(&self) -> usize {
        self.reaction_base(self.model.joints.len())
    }

    /// The joint reaction component `k` belongs to.
    pub fn reaction_joint(&self, k: usize) -> usize {
        let mut base = 0;
        for (j, x) in self.model.joints.iter().enumerate() {
            base += x.force.len() + x.moment.len();
            if k < base {
                return j;
            }
        }
        panic!("reaction component {k} is numbered from the model's joints")
    }

    /// The joints with friction, in declaration order: friction slot group `k` (six
    /// slots: force, then moment, in A) belongs to the `k`-th of them.
    pub fn friction_joints(&self) -> Vec<usize> {
        (0..self.model.joints.len())
            .filter(|&j| {
                let joint = &self.model.joints[j];
                joint.friction_force.is_some() || joint.friction_moment.is_some()
            })
            .collect()
    }

    /// A joint is identified by its point and its components' directions.
    fn joint_identity(&mut self, j: usize) -> Identity {
        let joint = &self.model.joints[j];
        let mut nodes = self.expr(&joint.at, &[]).vector().to_vec();
        for d in joint.force.iter().chain(&joint.moment) {
            nodes.extend(self.expr(d, &[]).vector());
        }
        Identity::of(&["joint", doc(&joint.doc)]).with_nodes(&self.g, &nodes)
    }

    /// The six friction slots of joint `j`, as symbols, if it has friction: force,
    /// then moment, along A's axes.
    pub fn friction_slots(&mut self, j: usize) -> Option<[NodeId; 6]> {
        let k = self.friction_joints().iter().position(|&x| x == j)?;
        let name = self.model.joints[j].name.clone();
        let identity = self.joint_identity(j).with(&["friction"]);
        Some(std::array::from_fn(|c| {
            let part = if c < 3 { "force" } else { "moment" };
            self.g.sym(
                Sym::Friction((6 * k + c) as u32),
                &format!("friction({name}).{part}.a{}", c % 3 + 1),
                identity.with_number(c as u64),
            )
        }))
    }

    /// How reaction component `c` of joint `j` reads: `bore.force(Dp.e1)`.
    pub fn component_label(&self, j: usize, c: usize) -> String {
        let joint = &self.model.joints[j];
        let nf = joint.force.len();
        let (part, dir) = if c < nf {
            ("force", &joint.force[c])
        } else {
            ("moment", &joint.moment[c - nf])
        };
        format!("{}.{part}({})", joint.name, self.text(dir))
    }

    /// The magnitude of reaction component `c` of joint `j`.
    pub fn reaction(&mut self, j: usize, c: usize) -> NodeId {
        let k = self.reaction_base(j) + c;
        let joint = &self.model.joints[j];
        let nf = joint.force.len();
        let (part, dir) = if c < nf {
            ("force", joint.force[c].clone())
        } else {
            ("moment", joint.moment[c - nf].clone())
        };
        let d = self.expr(&dir, &[]).vector();
        let identity = self.joint_identity(j).with(&[part]).with_nodes(&self.g, &d);
        let name = self.component_label(j, c);
        self.g.sym(Sym::Reaction(k as u32), &name, identity)
    }

    /// The joint's components as `(magnitude, unit direction in A)`: forces, then
    /// moments.
    pub fn joint_components(&mut self, j: usize) -> (Components, Components) {
        let joint = &self.model.joints[j];
        let (nf, force, moment) = (joint.force.len(), joint.force.clone(), joint.moment.clone());
        let part = |low: &mut Lowerer, dirs: &[model_dsl::ir::Expr], offset: usize| {
            dirs.iter()
                .enumerate()
                .map(|(c, d)| {
                    let lam = low.reaction(j, offset + c);
                    (lam, low.expr(d, &[]).vector())
                })
                .collect::<Vec<_>>()
        };
        let f = part(self, &force, 0);
        let m = part(self, &moment, nf);
        (f, m)
    }

    fn resultant(&mut self, parts: &[(NodeId, [NodeId; 3])]) -> [NodeId; 3] {
        let mut out = [self.g.zero(); 3];
        for (lam, dir) in parts {
            for k in 0..3 {
                let t = self.g.mul(&[*lam, dir[k]]);
                out[k] = self.g.add(&[out[k], t]);
            }
        }
        out
    }

    /// The force joint `j` exerts on its second body, in A.
    pub fn joint_force(&mut self, j: usize) -> [NodeId; 3] {
        let (f, _) = self.joint_components(j);
        self.resultant(&f)
    }

    /// The moment joint `j` exerts on its second body, in A.
    pub fn joint_moment(&mut self, j: usize) -> [NodeId; 3] {
        let (_, m) = self.joint_components(j);
        self.resultant(&m)
    }

    fn let_value(&mut self, id: usize, args: Vec<NodeId>) -> Val {
        if let Some(v) = self.lets.get(&(id, args.clone())) {
            return v.clone();
        }
        let def = &self.model.lets[id];
        let v = self.expr(&def.value, &args);
        if args.is_empty() {
            let name = def.name.clone();
            match &v {
                Val::S(n) => self.names.push((*n, name)),
                Val::V(c) => {
                    for (k, n) in c.iter().enumerate() {
                        self.names.push((*n, format!("{name}_{}", k + 1)));
                    }
                }
                Val::M(_) => {}
            }
        }
        self.lets.insert((id, args), v.clone());
        v
    }

    /// The rotation matrix of a frame: rows are its axes in A.
    pub fn frame(&mut self, f: FrameRef) -> Mat {
        let id = match f {
            FrameRef::Inertial => return self.identity(),
            FrameRef::Frame(id) => id,
        };
        if let Some(m) = self.frames.get(&id) {
            return *m;
        }
        let m = match &self.model.frames[id].def {
            FrameDef::Chain { factors, parent } => {
                let mut m = self.frame(*parent);
                for (axis, angle) in factors.iter().rev() {
                    let a = self.expr(angle, &[]).scalar();
                    let r = self.elementary(*axis, a);
                    m = self.matmul(&r, &m);
                }
                m
            }
            FrameDef::Rows(rows) => {
                let r: Vec<[NodeId; 3]> = rows.iter().map(|x| self.expr(x, &[]).vector()).collect();
                [r[0], r[1], r[2]]
            }
        };
        self.frames.insert(id, m);
        m
    }

    fn identity(&mut self) -> Mat {
        let (o, z) = (self.g.one(), self.g.zero());
        [[o, z, z], [z, o, z], [z, z, o]]
    }

    /// `Tx`, `Ty`, `Tz`: the matrix that maps components in the parent to the child.
    fn elementary(&mut self, axis: Axis, a: NodeId) -> Mat {
        let c = self.g.f1(F1::Cos, a);
        let s = self.g.f1(F1::Sin, a);
        let ns = self.g.neg(s);
        let (o, z) = (self.g.one(), self.g.zero());
        match axis {
            Axis::X => [[o, z, z], [z, c, s], [z, ns, c]],
            Axis::Y => [[c, z, ns], [z, o, z], [s, z, c]],
            Axis::Z => [[c, s, z], [ns, c, z], [z, z, o]],
        }
    }

    /// The product `a·b`.
    pub fn matmul(&mut self, a: &Mat, b: &Mat) -> Mat {
        let mut out = *a;
        for (r, row) in out.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                let terms: Vec<NodeId> = (0..3).map(|k| self.g.mul(&[a[r][k], b[k][c]])).collect();
                *cell = self.g.add(&terms);
            }
        }
        out
    }

    /// The product `m·v`.
    pub fn mat_vec(&mut self, m: &Mat, v: [NodeId; 3]) -> [NodeId; 3] {
        let mut out = v;
        for (r, cell) in out.iter_mut().enumerate() {
            let terms: Vec<NodeId> = (0..3).map(|k| self.g.mul(&[m[r][k], v[k]])).collect();
            *cell = self.g.add(&terms);
        }
        out
    }

    /// The product `mᵀ·v`.
    pub fn transpose_times(&mut self, m: &Mat, v: [NodeId; 3]) -> [NodeId; 3] {
        let mut out = v;
        for (c, cell) in out.iter_mut().enumerate() {
            let terms: Vec<NodeId> = (0..3).map(|k| self.g.mul(&[m[k][c], v[k]])).collect();
            *cell = self.g.add(&terms);
        }
        out
    }

    /// The dot product `a·b`.
    pub fn dot(&mut self, a: [NodeId; 3], b: [NodeId; 3]) -> NodeId {
        let terms: Vec<NodeId> = (0..3).map(|k| self.g.mul(&[a[k], b[k]])).collect();
        self.g.add(&terms)
    }

    /// The cross product `a×b`.
    pub fn cross(&mut self, a: [NodeId; 3], b: [NodeId; 3]) -> [NodeId; 3] {
        let mut out = a;
        for (k, cell) in out.iter_mut().enumerate() {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let p = self.g.mul(&[a[i], b[j]]);
            let q = self.g.mul(&[a[j], b[i]]);
            *cell = self.g.sub(p, q);
        }
        out
    }

    fn map(&mut self, v: &Val, mut f: impl FnMut(&mut Graph, NodeId) -> NodeId) -> Val {
        match v {
            Val::S(n) => Val::S(f(&mut self.g, *n)),
            Val::V(c) => Val::V(c.map(|n| f(&mut self.g, n))),
            Val::M(m) => Val::M(m.map(|row| row.map(|n| f(&mut self.g, n)))),
        }
    }

    fn zip(
        &mut self,
        a: &Val,
        b: &Val,
        mut f: impl FnMut(&mut Graph, NodeId, NodeId) -> NodeId,
    ) -> Val {
        match (a, b) {
            (Val::S(x), Val::S(y)) => Val::S(f(&mut self.g, *x, *y)),
            (Val::V(x), Val::V(y)) => {
                let mut out = *x;
                for k in 0..3 {
                    out[k] = f(&mut self.g, x[k], y[k]);
                }
                Val::V(out)
            }
            (Val::M(x), Val::M(y)) => {
                let mut out = *x;
                for r in 0..3 {
                    for c in 0..3 {
                        out[r][c] = f(&mut self.g, x[r][c], y[r][c]);
                    }
                }
                Val::M(out)
            }
            _ => panic!("the checker guarantees operands of one shape"),
        }
    }

    fn mul(&mut self, a: &Val, b: &Val) -> Val {
        match (a, b) {
            (Val::S(s), other) | (other, Val::S(s)) => {
                let s = *s;
                self.map(other, |g, n| g.mul(&[s, n]))
            }
            (Val::M(m), Val::V(v)) => Val::V(self.mat_vec(m, *v)),
            (Val::M(x), Val::M(y)) => Val::M(self.matmul(x, y)),
            _ => panic!("the checker rejects vector products written with `*`"),
        }
    }

    fn builtin(&mut self, b: Builtin, vals: &[Val]) -> Val {
        use Builtin::*;
        let f1 = |f: F1| f;
        let scalar_fn = match b {
            Sin => Some(f1(F1::Sin)),
            Cos => Some(F1::Cos),
            Tan => Some(F1::Tan),
            Asin => Some(F1::Asin),
            Acos => Some(F1::Acos),
            Atan => Some(F1::Atan),
            Exp => Some(F1::Exp),
            Ln => Some(F1::Ln),
            Abs => Some(F1::Abs),
            Sign => Some(F1::Sign),
            _ => None,
        };
        if let Some(f) = scalar_fn {
            return Val::S(self.g.f1(f, vals[0].scalar()));
        }
        match b {
            Sqrt => Val::S(self.g.sqrt(vals[0].scalar())),
            Atan2 | Min | Max => {
                let f = match b {
                    Atan2 => F2::Atan2,
                    Min => F2::Min,
                    _ => F2::Max,
                };
                Val::S(self.g.f2(f, vals[0].scalar(), vals[1].scalar()))
            }
            Dot => Val::S(self.dot(vals[0].vector(), vals[1].vector())),
            Cross => Val::V(self.cross(vals[0].vector(), vals[1].vector())),
            Norm => {
                let v = vals[0].vector();
                let d = self.dot(v, v);
                Val::S(self.g.sqrt(d))
            }
            Unit => {
                let v = vals[0].vector();
                let d = self.dot(v, v);
                let n = self.g.sqrt(d);
                Val::V(v.map(|c| self.g.div(c, n)))
            }
            Diag => {
                let z = self.g.zero();
                let (a, b2, c) = (vals[0].scalar(), vals[1].scalar(), vals[2].scalar());
                Val::M([[a, z, z], [z, b2, z], [z, z, c]])
            }
            Transpose => {
                let m = vals[0].matrix();
                Val::M([0, 1, 2].map(|r| [0, 1, 2].map(|c| m[c][r])))
            }
            _ => unreachable!("scalar functions are handled above"),
        }
    }
}

/// A body's motion as nodes: rotation, angular velocity (skew(ω) = T·dTᵀ/dt) and
/// acceleration, and the CG's position, velocity and acceleration, in A and in the
/// body frame.
pub struct Motion {
    /// The matrix from A to the body frame.
    pub rotation: Mat,
    /// Angular velocity, in A.
    pub omega: [NodeId; 3],
    /// Angular velocity, in the body frame.
    pub omega_body: [NodeId; 3],
    /// Angular acceleration, in A.
    pub alpha: [NodeId; 3],
    /// Angular acceleration, in the body frame.
    pub alpha_body: [NodeId; 3],
    /// Position of the CG from O, in A.
    pub r_cg: [NodeId; 3],
    /// Velocity of the CG, in A.
    pub v_cg: [NodeId; 3],
    /// Acceleration of the CG, in A.
    pub a_cg: [NodeId; 3],
}

impl Lowerer<'_> {
    /// A body's motion, from its frame and its CG's position.
    pub fn motion(&mut self, frame: FrameRef, cg: &model_dsl::ir::Expr) -> Motion {
        let low = self;
        let t = low.frame(frame);
        let dt = t.map(|row| row.map(|n| low.g.der(n, 1)));
        // W = T·dTᵀ; ω_body = (W32, W13, W21).
        let w = |low: &mut Lowerer, r: usize, c: usize| {
            let terms: Vec<NodeId> = (0..3).map(|k| low.g.mul(&[t[r][k], dt[c][k]])).collect();
            low.g.add(&terms)
        };
        let omega_body = [w(low, 2, 1), w(low, 0, 2), w(low, 1, 0)];
        let omega = low.transpose_times(&t, omega_body);
        let alpha = omega.map(|n| low.g.der(n, 1));
        let alpha_body = low.mat_vec(&t, alpha);
        let r_cg = low.expr(cg, &[]).vector();
        let v_cg = r_cg.map(|n| low.g.der(n, 1));
        let a_cg = v_cg.map(|n| low.g.der(n, 1));
        Motion {
            rotation: t,
            omega,
            omega_body,
            alpha,
            alpha_body,
            r_cg,
            v_cg,
            a_cg,
        }
    }
}
