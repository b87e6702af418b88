//! A hash-consed expression DAG over `f64`.
//!
//! Every node is built through a constructor that folds constants and puts the node in
//! canonical form (flattened sums and products, like terms and like powers merged,
//! operands in a canonical order), so two equal expressions built in any order are the
//! same [`NodeId`]. The canonical order compares a structural hash computed from the
//! node's content, never from its id or address, so it does not depend on the order
//! in which the model was lowered.
//!
//! A symbol enters that hash by its [`Identity`]: what the symbol is (its kind,
//! dimension, bounds and description, or for a slot the expression it stands for),
//! never its name or its position in the model. Renaming a parameter or declaring
//! another one therefore moves no term of any sum; two symbols of one identity are
//! told apart by their order of declaration, which an insertion elsewhere keeps.

mod diff;
mod eval;

pub use diff::Wrt;

use std::collections::HashMap;

/// A node of a [`Graph`], by its position; equal ids are equal expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(u32);

impl NodeId {
    /// Its position in the graph.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A symbol: a leaf whose value the generated code reads from its inputs.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Sym {
    /// Parameter `k` of the model.
    Param(u32),
    /// The `order`-th time derivative of coordinate `coord`.
    Coord {
        /// The coordinate, an index into the model's coordinates.
        coord: u32,
        /// How many times it is differentiated in time.
        order: u32,
    },
    /// The index of family `k`.
    Index(u32),
    /// The value of state `k` (for a family state, the current member's).
    State(u32),
    /// The value of runtime-function call slot `k`.
    Extern(u32),
    /// The value of family-sum slot `k`.
    Sum(u32),
    /// The magnitude of reaction component `k` (for a family joint, the current
    /// member's).
    Reaction(u32),
    /// The value of reaction-sum slot `k`: a family's reactions and loads on a global
    /// body, summed over its members.
    ReactionSum(u32),
    /// Friction slot `k`: six per joint with friction (force, then moment, in A),
    /// computed from the reactions of the previous iterate.
    Friction(u32),
    /// The weight of source `k`'s terms in the reaction solve (1 in the whole solve).
    Source(u32),
    /// A free variable, used by tests and by expressions that are not part of a model.
    Var(u32),
}

/// A function of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum F1 {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `tan`.
    Tan,
    /// `asin`.
    Asin,
    /// `acos`.
    Acos,
    /// `atan`.
    Atan,
    /// `exp`.
    Exp,
    /// The natural logarithm.
    Ln,
    /// `|x|`.
    Abs,
    /// The sign: −1, 0 or 1.
    Sign,
}

/// A function of two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum F2 {
    /// `atan2(y, x)`.
    Atan2,
    /// The smaller argument.
    Min,
    /// The larger argument.
    Max,
}

impl F1 {
    /// The function's name, as the model language, the listing, `model.json` and
    /// Rust's `f64` methods (but for `sign`, which Rust calls `signum` with another
    /// value at zero) write it.
    pub fn name(self) -> &'static str {
        match self {
            F1::Sin => "sin",
            F1::Cos => "cos",
            F1::Tan => "tan",
            F1::Asin => "asin",
            F1::Acos => "acos",
            F1::Atan => "atan",
            F1::Exp => "exp",
            F1::Ln => "ln",
            F1::Abs => "abs",
            F1::Sign => "sign",
        }
    }
}

impl F2 {
    /// The function's name, as the model language, the listing, `model.json` and
    /// Rust's `f64` methods write it.
    pub fn name(self) -> &'static str {
        match self {
            F2::Atan2 => "atan2",
            F2::Min => "min",
            F2::Max => "max",
        }
    }
}

/// `a < b`, `a <= b`, … as the condition of a [`Node::Select`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Cmp {
    /// `a < b`.
    Lt,
    /// `a <= b`.
    Le,
    /// `a > b`.
    Gt,
    /// `a >= b`.
    Ge,
}

impl Cmp {
    /// Whether the comparison holds for `a` and `b`.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
        }
    }

    /// The comparison as Rust writes it.
    pub fn symbol(self) -> &'static str {
        match self {
            Cmp::Lt => "<",
            Cmp::Le => "<=",
            Cmp::Gt => ">",
            Cmp::Ge => ">=",
        }
    }
}

/// A node of the expression graph; its children are earlier nodes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// The bits of an `f64`; `-0.0` is stored as `0.0`.
    Const(u64),
    /// A symbol.
    Sym(Sym),
    /// At least two terms, in the canonical order of their bases (coefficients
    /// aside); a constant term comes first.
    Add(Vec<NodeId>),
    /// At least two factors, in canonical order; a constant coefficient comes first.
    Mul(Vec<NodeId>),
    /// `base^exponent`.
    Pow(NodeId, NodeId),
    /// A function of one argument.
    F1(F1, NodeId),
    /// A function of two arguments.
    F2(F2, NodeId, NodeId),
    /// `if a cmp b { x } else { y }`
    Select(Cmp, [NodeId; 4]),
}

/// What a symbol is, as a hash of its meaning: the canonical order and the names of
/// temporaries depend on it, so it must not include the symbol's name or position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Identity(u64);

impl Identity {
    /// The identity made of `words`, in order.
    pub fn of(words: &[&str]) -> Identity {
        Identity(words.iter().fold(SEED, |h, w| mix(h, hash_str(w))))
    }

    /// This identity refined by more words.
    pub fn with(self, words: &[&str]) -> Identity {
        Identity(words.iter().fold(self.0, |h, w| mix(h, hash_str(w))))
    }

    /// This identity refined by the content keys of nodes.
    pub fn with_nodes(self, g: &Graph, nodes: &[NodeId]) -> Identity {
        Identity(nodes.iter().fold(self.0, |h, n| mix(h, g.key(*n))))
    }

    /// This identity refined by a number.
    pub fn with_number(self, k: u64) -> Identity {
        Identity(mix(self.0, k))
    }
}

/// The DAG. Nodes are never removed; ids stay valid for the graph's life.
#[derive(Default)]
pub struct Graph {
    nodes: Vec<Node>,
    keys: Vec<u64>,
    intern: HashMap<Node, NodeId>,
    sym_names: HashMap<Sym, String>,
    sym_ids: HashMap<Sym, Identity>,
    memo: HashMap<(NodeId, Wrt), NodeId>,
    /// Each sum with its products multiplied out where that takes no more
    /// operations ([`Graph::multiplied_out`]).
    multiplied: HashMap<NodeId, NodeId>,
}

/// The most terms a sum is multiplied out to ([`Graph::multiplied_out`]): a vector
/// rotated into a frame and back is a few dozen.
const MULTIPLIED_TERMS: usize = 64;

// FNV-1a over 64-bit words: a content hash that is the same on every machine and
// every toolchain, unlike std's hasher.
fn mix(h: u64, word: u64) -> u64 {
    let mut h = h;
    for byte in word.to_le_bytes() {
        h ^= byte as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

const SEED: u64 = 0xcbf2_9ce4_8422_2325;

/// The sum of `xs` added in order of value: the same bits whatever order they came in.
fn ordered_sum(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs.iter().sum()
}

fn hash_str(s: &str) -> u64 {
    s.bytes().fold(SEED, |h, b| mix(h, b as u64))
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// The node `id` stands for.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }

    /// How many nodes the graph holds.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph holds no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The structural hash that defines the canonical order.
    pub fn key(&self, id: NodeId) -> u64 {
        self.keys[id.index()]
    }

    /// The display name given to a symbol.
    pub fn sym_name(&self, s: &Sym) -> String {
        self.sym_names
            .get(s)
            .cloned()
            .unwrap_or_else(|| format!("{s:?}"))
    }

    /// The identity a symbol was created with.
    pub fn sym_identity(&self, s: &Sym) -> Identity {
        self.sym_ids[s]
    }

    /// Canonical comparison: by structural hash, then by structure for two different
    /// nodes with one hash (symbols of one identity, in declaration order).
    pub fn cmp(&self, a: NodeId, b: NodeId) -> std::cmp::Ordering {
        if a == b {
            return std::cmp::Ordering::Equal;
        }
        self.key(a)
            .cmp(&self.key(b))
            .then_with(|| self.cmp_structure(a, b))
    }

    fn cmp_structure(&self, a: NodeId, b: NodeId) -> std::cmp::Ordering {
        use std::cmp::Ordering::*;
        let rank = |n: &Node| match n {
            Node::Const(_) => 0,
            Node::Sym(_) => 1,
            Node::Add(_) => 2,
            Node::Mul(_) => 3,
            Node::Pow(..) => 4,
            Node::F1(..) => 5,
            Node::F2(..) => 6,
            Node::Select(..) => 7,
        };
        let (na, nb) = (self.node(a), self.node(b));
        let by_list = |x: &[NodeId], y: &[NodeId]| {
            for (p, q) in x.iter().zip(y) {
                let o = self.cmp(*p, *q);
                if o != Equal {
                    return o;
                }
            }
            x.len().cmp(&y.len())
        };
        rank(na).cmp(&rank(nb)).then_with(|| match (na, nb) {
            (Node::Const(x), Node::Const(y)) => f64::from_bits(*x).total_cmp(&f64::from_bits(*y)),
            (Node::Sym(x), Node::Sym(y)) => x.cmp(y),
            (Node::Add(x), Node::Add(y)) | (Node::Mul(x), Node::Mul(y)) => by_list(x, y),
            (Node::Pow(x1, x2), Node::Pow(y1, y2)) => by_list(&[*x1, *x2], &[*y1, *y2]),
            (Node::F1(f, x), Node::F1(g, y)) => f.cmp(g).then_with(|| self.cmp(*x, *y)),
            (Node::F2(f, x1, x2), Node::F2(g, y1, y2)) => {
                f.cmp(g).then_with(|| by_list(&[*x1, *x2], &[*y1, *y2]))
            }
            (Node::Select(c, x), Node::Select(d, y)) => c.cmp(d).then_with(|| by_list(x, y)),
            _ => Equal,
        })
    }

    fn content_key(&self, n: &Node) -> u64 {
        let kids = |tag: u64, list: &[NodeId]| {
            list.iter()
                .fold(mix(SEED, tag), |h, k| mix(h, self.key(*k)))
        };
        match n {
            Node::Const(bits) => mix(mix(SEED, 1), *bits),
            Node::Sym(s) => mix(mix(SEED, 2), self.sym_ids[s].0),
            Node::Add(t) => kids(3, t),
            Node::Mul(f) => kids(4, f),
            Node::Pow(b, e) => kids(5, &[*b, *e]),
            Node::F1(f, x) => mix(kids(6, &[*x]), *f as u64),
            Node::F2(f, x, y) => mix(kids(7, &[*x, *y]), *f as u64),
            Node::Select(c, args) => mix(kids(8, args), *c as u64),
        }
    }

    fn intern(&mut self, n: Node) -> NodeId {
        if let Some(&id) = self.intern.get(&n) {
            return id;
        }
        let key = self.content_key(&n);
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(n.clone());
        self.keys.push(key);
        self.intern.insert(n, id);
        id
    }

    /// The node `n`, if the graph holds it: a lookup that creates nothing.
    pub fn find(&self, n: &Node) -> Option<NodeId> {
        self.intern.get(n).copied()
    }

    /// The constant `v`, if the graph holds it.
    pub fn find_constant(&self, v: f64) -> Option<NodeId> {
        let v = if v == 0.0 { 0.0 } else { v };
        self.find(&Node::Const(v.to_bits()))
    }

    // ------------------------------------------------------------ leaves

    /// The constant `v`; `-0.0` is `0.0`.
    pub fn constant(&mut self, v: f64) -> NodeId {
        let v = if v == 0.0 { 0.0 } else { v };
        self.intern(Node::Const(v.to_bits()))
    }

    /// The symbol `s`, shown as `name`, ordered by `identity`; the first name and
    /// identity given to a symbol stay.
    pub fn sym(&mut self, s: Sym, name: &str, identity: Identity) -> NodeId {
        self.sym_names
            .entry(s.clone())
            .or_insert_with(|| name.to_string());
        self.sym_ids.entry(s.clone()).or_insert(identity);
        self.intern(Node::Sym(s))
    }

    /// The value of `id`, if it is a constant.
    pub fn as_const(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(*b)),
            _ => None,
        }
    }

    /// The constant 0.
    pub fn zero(&mut self) -> NodeId {
        self.constant(0.0)
    }

    /// The constant 1.
    pub fn one(&mut self) -> NodeId {
        self.constant(1.0)
    }

    // ------------------------------------------------------------ sums

    /// The sum of `terms`, flattened, with like terms collected, constants folded and
    /// the terms in the canonical order of their bases; its products of sums
    /// multiplied out where the terms then cancel into no more operations
    /// (a vector turned into a frame and back, for one).
    pub fn add(&mut self, terms: &[NodeId]) -> NodeId {
        let sum = self.collected(terms);
        self.multiplied_out(sum)
    }

    /// `sum` with the sums among its terms' factors multiplied out, where the terms
    /// then cancel or merge into no more operations ([`Graph::own_ops`]). A vector
    /// turned into a frame and back (`Rᵀ·R·v`) or a rotation's rates (`Ṙ·Rᵀ`) is
    /// written as products of the rotations' sums, and only multiplied out do its
    /// terms cancel and meet `sin² + cos²`. The terms are multiplied out together or
    /// not at all, and nothing past [`MULTIPLIED_TERMS`] terms, so a sum built from
    /// groups that cancel on their own can end in another form than the same terms
    /// built flat (as the collection of like terms already could); built from the
    /// same terms in another order it ends in the same. The result is multiplied out
    /// again until nothing changes (a product can merge back into a sum, `√s·√s`
    /// into `s`). The choice reads the sum alone, so an edit elsewhere does not
    /// change it.
    fn multiplied_out(&mut self, sum: NodeId) -> NodeId {
        let Node::Add(terms) = self.node(sum) else {
            return sum;
        };
        if let Some(&done) = self.multiplied.get(&sum) {
            return done;
        }
        let terms = terms.clone();
        // Provisional: a form that multiplies out back into this sum stops here.
        self.multiplied.insert(sum, sum);
        let mut flat = Vec::new();
        let mut grew = false;
        for &t in &terms {
            match self.expanded(t, MULTIPLIED_TERMS) {
                Some(list) if flat.len() + list.len() <= MULTIPLIED_TERMS => {
                    grew |= list != [t];
                    flat.extend(list);
                }
                _ => {
                    grew = false;
                    break;
                }
            }
        }
        let mut best = sum;
        if grew {
            let candidate = self.collected(&flat);
            if self.own_ops(candidate) <= self.own_ops(sum) {
                best = candidate;
            }
        }
        let out = if best == sum {
            sum
        } else {
            self.multiplied_out(best)
        };
        self.multiplied.insert(sum, out);
        out
    }

    /// The terms of `t` multiplied out: each product's sum factors (and squares of
    /// sums) distributed, recursively; `None` past `limit` terms.
    fn expanded(&mut self, t: NodeId, limit: usize) -> Option<Vec<NodeId>> {
        match self.node(t).clone() {
            Node::Add(ts) => {
                let mut out = Vec::new();
                for x in ts {
                    out.extend(self.expanded(x, limit)?);
                    if out.len() > limit {
                        return None;
                    }
                }
                Some(out)
            }
            Node::Mul(fs) => self.expanded_product(t, &fs, limit),
            _ => self.expanded_product(t, &[t], limit),
        }
    }

    /// The product `t` of `factors` multiplied out; `[t]` when no factor is a sum or
    /// a sum's square.
    fn expanded_product(
        &mut self,
        t: NodeId,
        factors: &[NodeId],
        limit: usize,
    ) -> Option<Vec<NodeId>> {
        let square_of_sum = |g: &Graph, f: NodeId| match g.node(f) {
            Node::Pow(b, e)
                if g.as_const(*e) == Some(2.0) && matches!(g.node(*b), Node::Add(_)) =>
            {
                Some(*b)
            }
            _ => None,
        };
        if !factors
            .iter()
            .any(|&f| matches!(self.node(f), Node::Add(_)) || square_of_sum(self, f).is_some())
        {
            return Some(vec![t]);
        }
        let mut partial: Vec<Vec<NodeId>> = vec![Vec::new()];
        for &f in factors {
            let (options, times) = match (self.node(f), square_of_sum(self, f)) {
                (Node::Add(_), _) => (self.expanded(f, limit)?, 1),
                (_, Some(b)) => (self.expanded(b, limit)?, 2),
                _ => (vec![f], 1),
            };
            for _ in 0..times {
                if partial.len() * options.len() > limit {
                    return None;
                }
                partial = partial
                    .iter()
                    .flat_map(|p| {
                        options.iter().map(move |&o| {
                            let mut q = p.clone();
                            q.push(o);
                            q
                        })
                    })
                    .collect();
            }
        }
        Some(partial.iter().map(|p| self.mul(p)).collect())
    }

    /// The operations of `sum` itself and of its terms' products and powers, the
    /// sums among their factors (and a power's base) counted as given: those may
    /// be shared elsewhere and computed anyway, so a form that takes no more of
    /// these saves or breaks even whatever the rest of the function reads. The
    /// listing's factoring rewrites the sum afterwards, so its written count can
    /// still move by a few.
    fn own_ops(&self, sum: NodeId) -> usize {
        let stop = |k: NodeId| k != sum && !matches!(self.node(k), Node::Mul(_) | Node::Pow(..));
        self.topo_until(&[sum], &stop)
            .iter()
            .filter(|&&k| !stop(k))
            .map(|&k| self.ops_of(k))
            .sum()
    }

    /// The sum of `terms`, flattened, with like terms collected, constants folded
    /// and the terms in the canonical order of their bases.
    fn collected(&mut self, terms: &[NodeId]) -> NodeId {
        let mut flat = Vec::new();
        for &t in terms {
            match self.node(t) {
                Node::Add(inner) => flat.extend(inner.iter().copied()),
                _ => flat.push(t),
            }
        }
        let mut constants = Vec::new();
        let mut parts: Vec<(f64, NodeId)> = Vec::new();
        for t in flat {
            if let Some(c) = self.as_const(t) {
                constants.push(c);
                continue;
            }
            parts.push(self.split_coefficient(t));
        }
        // Like terms are merged with their coefficients in order of value, so the
        // rounding does not depend on the order the terms came in.
        parts.sort_by(|a, b| self.cmp(a.1, b.1).then(a.0.total_cmp(&b.0)));
        let mut merged: Vec<(f64, NodeId)> = Vec::new();
        for (c, base) in parts {
            match merged.last_mut() {
                Some((mc, mb)) if *mb == base => *mc += c,
                _ => merged.push((c, base)),
            }
        }
        merged.retain(|(c, _)| *c != 0.0);
        self.pythagoras(&mut merged);
        let mut rest = Vec::new();
        for (c, base) in merged {
            match self.as_const(base) {
                Some(k) => constants.push(c * k),
                None => rest.push((c, base)),
            }
        }
        let constant = ordered_sum(constants);
        let mut out: Vec<NodeId> = Vec::new();
        if constant != 0.0 {
            out.push(self.constant(constant));
        }
        for (c, base) in rest {
            let k = self.constant(c);
            out.push(self.mul(&[k, base]));
        }
        // The terms stay in the order of their bases: a changed coefficient leaves
        // its term where it stood.
        match out.len() {
            0 => self.zero(),
            1 => out[0],
            _ => self.intern(Node::Add(out)),
        }
    }

    /// `c * rest` for a product with a constant coefficient, else `1 * t`.
    fn split_coefficient(&mut self, t: NodeId) -> (f64, NodeId) {
        if let Node::Mul(factors) = self.node(t)
            && let Some(c) = self.as_const(factors[0])
        {
            let rest: Vec<NodeId> = factors[1..].to_vec();
            let base = if rest.len() == 1 {
                rest[0]
            } else {
                self.intern(Node::Mul(rest))
            };
            return (c, base);
        }
        (1.0, t)
    }

    /// Merges `c·m·sin(u)^2 + c·m·cos(u)^2` into `c·m`, repeatedly. The rotation
    /// matrices' `T·dTᵀ` collapses to the closed-form rates this way.
    fn pythagoras(&mut self, terms: &mut Vec<(f64, NodeId)>) {
        loop {
            let mut found = None;
            'outer: for a in 0..terms.len() {
                let Some((u, rest)) = self.split_trig_square(terms[a].1, F1::Sin) else {
                    continue;
                };
                for b in 0..terms.len() {
                    if b == a || terms[b].0 != terms[a].0 {
                        continue;
                    }
                    if let Some((v, rest2)) = self.split_trig_square(terms[b].1, F1::Cos)
                        && v == u
                        && rest2 == rest
                    {
                        found = Some((a, b, rest));
                        break 'outer;
                    }
                }
            }
            let Some((a, b, rest)) = found else {
                return;
            };
            let c = terms[a].0;
            let (hi, lo) = (a.max(b), a.min(b));
            terms.remove(hi);
            terms.remove(lo);
            let (c2, base) = self.split_coefficient(rest);
            let c = c * c2;
            if let Some(k) = self.as_const(base) {
                // The whole term collapsed to a constant; fold it into a term `k·1`.
                let one = self.one();
                terms.push((c * k, one));
            } else {
                terms.push((c, base));
            }
            terms.sort_by(|x, y| self.cmp(x.1, y.1));
            let mut merged: Vec<(f64, NodeId)> = Vec::new();
            for (c, base) in terms.drain(..) {
                match merged.last_mut() {
                    Some((mc, mb)) if *mb == base => *mc += c,
                    _ => merged.push((c, base)),
                }
            }
            merged.retain(|(c, _)| *c != 0.0);
            *terms = merged;
        }
    }

    /// If `t` is `rest · f(u)^2`, returns `(u, rest)`.
    fn split_trig_square(&mut self, t: NodeId, f: F1) -> Option<(NodeId, NodeId)> {
        let factors: Vec<NodeId> = match self.node(t) {
            Node::Mul(fs) => fs.clone(),
            _ => vec![t],
        };
        for (k, &fac) in factors.iter().enumerate() {
            if let Node::Pow(base, exp) = self.node(fac)
                && self.as_const(*exp) == Some(2.0)
                && let Node::F1(g, u) = self.node(*base)
                && *g == f
            {
                let u = *u;
                let rest: Vec<NodeId> = factors
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .map(|(_, x)| *x)
                    .collect();
                let rest = self.mul(&rest);
                return Some((u, rest));
            }
        }
        None
    }

    /// `a − b`.
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// `−a`.
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        let m = self.constant(-1.0);
        self.mul(&[m, a])
    }

    // ------------------------------------------------------------ products

    /// A product in canonical form. A number times a sum is distributed over the
    /// sum's terms (`-(a + b)` is `-a - b`), so that sums that cancel term by term
    /// are seen to cancel.
    pub fn mul(&mut self, factors: &[NodeId]) -> NodeId {
        let mut flat = Vec::new();
        for &f in factors {
            match self.node(f) {
                Node::Mul(inner) => flat.extend(inner.iter().copied()),
                _ => flat.push(f),
            }
        }
        let mut numbers = Vec::new();
        let mut parts: Vec<(NodeId, NodeId)> = Vec::new();
        for f in flat {
            if let Some(c) = self.as_const(f) {
                numbers.push(c);
                continue;
            }
            let (base, exp) = match self.node(f) {
                Node::Pow(b, e) => (*b, *e),
                _ => (f, self.one()),
            };
            parts.push((base, exp));
        }
        numbers.sort_by(f64::total_cmp);
        let mut coef: f64 = numbers.iter().product();
        if coef == 0.0 {
            return self.zero();
        }
        parts.sort_by(|a, b| self.cmp(a.0, b.0).then_with(|| self.cmp(a.1, b.1)));
        // Merge like bases whose exponents are both numbers.
        let mut merged: Vec<(NodeId, NodeId)> = Vec::new();
        for (base, exp) in parts {
            if let Some((mb, me)) = merged.last_mut()
                && *mb == base
                && let (Some(x), Some(y)) = (self.as_const(*me), self.as_const(exp))
            {
                *me = self.constant(x + y);
                continue;
            }
            merged.push((base, exp));
        }
        let mut out = Vec::new();
        for (base, exp) in merged {
            if self.as_const(exp) == Some(0.0) {
                continue;
            }
            let p = self.pow(base, exp);
            match self.as_const(p) {
                Some(c) => coef *= c,
                None => match self.node(p) {
                    // A power that distributed into a product (`(2x)^2`) re-enters.
                    Node::Mul(_) => {
                        let inner = self.mul(&[p]);
                        let (c, rest) = self.split_coefficient(inner);
                        coef *= c;
                        match self.node(rest) {
                            Node::Mul(fs) => out.extend(fs.clone()),
                            _ => out.push(rest),
                        }
                    }
                    _ => out.push(p),
                },
            }
        }
        if coef == 0.0 {
            return self.zero();
        }
        if coef != 1.0
            && let [single] = out[..]
            && let Node::Add(terms) = self.node(single)
        {
            let terms = terms.clone();
            let k = self.constant(coef);
            let scaled: Vec<NodeId> = terms.iter().map(|&t| self.mul(&[k, t])).collect();
            return self.add(&scaled);
        }
        out.sort_by(|a, b| self.cmp(*a, *b));
        if coef != 1.0 || out.is_empty() {
            let c = self.constant(coef);
            out.insert(0, c);
        }
        match out.len() {
            1 => out[0],
            _ => self.intern(Node::Mul(out)),
        }
    }

    /// `a / b`, as `a · b^−1`.
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        let m = self.constant(-1.0);
        let inv = self.pow(b, m);
        self.mul(&[a, inv])
    }

    /// `base^exp`, with constants folded; a whole power of a power or of a product, and
    /// a power of a square root, merge into one.
    pub fn pow(&mut self, base: NodeId, exp: NodeId) -> NodeId {
        let e = self.as_const(exp);
        if let (Some(b), Some(e)) = (self.as_const(base), e) {
            let v = b.powf(e);
            if v.is_finite() && (e.fract() == 0.0 || b >= 0.0) {
                return self.constant(v);
            }
        }
        match e {
            Some(0.0) => return self.one(),
            Some(1.0) => return base,
            _ => {}
        }
        if self.as_const(base) == Some(1.0) {
            return self.one();
        }
        if let Some(e) = e {
            match self.node(base).clone() {
                // (x^a)^e = x^(a e) when e is whole, or when a = 1/2 (x >= 0 there).
                Node::Pow(x, a) => {
                    if let Some(a) = self.as_const(a)
                        && (e.fract() == 0.0 || a == 0.5)
                    {
                        let ae = self.constant(a * e);
                        return self.pow(x, ae);
                    }
                }
                Node::Mul(fs) if e.fract() == 0.0 => {
                    let parts: Vec<NodeId> = fs
                        .iter()
                        .map(|&f| {
                            let k = self.constant(e);
                            self.pow(f, k)
                        })
                        .collect();
                    return self.mul(&parts);
                }
                _ => {}
            }
        }
        self.intern(Node::Pow(base, exp))
    }

    /// `base^n` for an integer `n`.
    pub fn powi(&mut self, base: NodeId, n: i32) -> NodeId {
        let e = self.constant(n as f64);
        self.pow(base, e)
    }

    /// `√x`, as `x^0.5`.
    pub fn sqrt(&mut self, x: NodeId) -> NodeId {
        let h = self.constant(0.5);
        self.pow(x, h)
    }

    // ------------------------------------------------------------ functions

    /// `f(x)`, folded when `x` is a constant; an odd or even `f` of a negated argument
    /// takes the sign out, and `abs(abs(x))` is `abs(x)`.
    pub fn f1(&mut self, f: F1, x: NodeId) -> NodeId {
        if let Some(v) = self.as_const(x) {
            let r = eval::apply_f1(f, v);
            if r.is_finite() {
                return self.constant(r);
            }
        }
        // Odd and even functions of a negated argument.
        if let Node::Mul(fs) = self.node(x).clone()
            && let Some(c) = self.as_const(fs[0])
            && c < 0.0
        {
            let pos = {
                let k = self.constant(-c);
                let mut rest = fs[1..].to_vec();
                rest.push(k);
                self.mul(&rest)
            };
            match f {
                F1::Sin | F1::Tan | F1::Asin | F1::Atan | F1::Sign => {
                    let inner = self.f1(f, pos);
                    return self.neg(inner);
                }
                F1::Cos | F1::Abs => return self.f1(f, pos),
                _ => {}
            }
        }
        if f == F1::Abs
            && let Node::F1(F1::Abs, _) = self.node(x)
        {
            return x;
        }
        self.intern(Node::F1(f, x))
    }

    /// `f(x, y)`, folded when both are constants; the min or max of one node is it.
    pub fn f2(&mut self, f: F2, x: NodeId, y: NodeId) -> NodeId {
        if let (Some(a), Some(b)) = (self.as_const(x), self.as_const(y)) {
            let r = eval::apply_f2(f, a, b);
            if r.is_finite() {
                return self.constant(r);
            }
        }
        if x == y && matches!(f, F2::Min | F2::Max) {
            return x;
        }
        self.intern(Node::F2(f, x, y))
    }

    /// `if a c b { then } else { els }`, folded when both branches are one node or the
    /// condition compares constants.
    pub fn select(&mut self, c: Cmp, a: NodeId, b: NodeId, then: NodeId, els: NodeId) -> NodeId {
        if then == els {
            return then;
        }
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return if c.holds(x, y) { then } else { els };
        }
        self.intern(Node::Select(c, [a, b, then, els]))
    }

    /// The operands of a node, in order.
    pub fn children(&self, id: NodeId) -> Vec<NodeId> {
        match self.node(id) {
            Node::Const(_) | Node::Sym(_) => Vec::new(),
            Node::Add(t) | Node::Mul(t) => t.clone(),
            Node::Pow(a, b) | Node::F2(_, a, b) => vec![*a, *b],
            Node::F1(_, a) => vec![*a],
            Node::Select(_, args) => args.to_vec(),
        }
    }

    /// Every node reachable from `roots`, children before parents, in a deterministic
    /// order (depth first, operands in order).
    pub fn topo(&self, roots: &[NodeId]) -> Vec<NodeId> {
        self.topo_until(roots, &|_| false)
    }

    /// As [`Graph::topo`], but the nodes `stop` holds are leaves: they are listed,
    /// their operands are not.
    pub fn topo_until(&self, roots: &[NodeId], stop: &dyn Fn(NodeId) -> bool) -> Vec<NodeId> {
        let mut seen = vec![false; self.len()];
        let mut out = Vec::new();
        let mut stack: Vec<(NodeId, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        while let Some((n, expanded)) = stack.pop() {
            if expanded {
                out.push(n);
                continue;
            }
            if seen[n.index()] {
                continue;
            }
            seen[n.index()] = true;
            stack.push((n, true));
            if stop(n) {
                continue;
            }
            for c in self.children(n).into_iter().rev() {
                if !seen[c.index()] {
                    stack.push((c, false));
                }
            }
        }
        out
    }

    /// The arithmetic operations of node `n` itself.
    pub fn ops_of(&self, n: NodeId) -> usize {
        match self.node(n) {
            Node::Const(_) | Node::Sym(_) => 0,
            Node::Add(t) | Node::Mul(t) => t.len() - 1,
            Node::Pow(..) | Node::F1(..) | Node::F2(..) => 1,
            Node::Select(..) => 2,
        }
    }

    /// The arithmetic operations needed to evaluate `roots` once, sharing every
    /// common subexpression.
    pub fn op_count(&self, roots: &[NodeId]) -> usize {
        self.topo(roots).iter().map(|&n| self.ops_of(n)).sum()
    }
}

#[cfg(test)]
mod tests;
