//! Turns the roots of one function into statements: which nodes become `let`
//! bindings (shared ones, named ones, large ones), in what order, under what names.
//! Both the Rust emitter and the equation listing render the same schedule.
//!
//! Names depend on what a statement computes, and order on that and on what reads
//! it: statements are sorted by their height in the DAG; among those of one height
//! the function's outputs come after the others, in their order, and the others in
//! the order a walk from the outputs first reaches them ([`first_reached`]). A
//! temporary is named for its content ([`crate::naming`]). An edit of the model then
//! changes the statements that depend on it, and a changed statement keeps its place
//! while its readers keep theirs: nothing is renumbered after it, and a new hash does
//! not move it past its neighbours.
//!
//! A statement that only one branch of a conditional reads is computed in that
//! branch ([`Schedule::branch`]): the general form of an imperfect pump's geometry
//! costs nothing to the pump whose imperfections are zero, which takes the other
//! branch.

use super::factor;
use crate::naming::{Namer, heights};
use crate::sym::{Graph, Node, NodeId, Sym};
use std::collections::{BTreeSet, HashMap};

/// A subtree larger than this many nodes is bound to a name even when it is used
/// once, so that no statement grows unreadably deep.
const INLINE_LIMIT: usize = 24;

/// One branch of a conditional: the `Select` node, and whether it is the branch
/// taken when the condition holds.
pub type Branch = (NodeId, bool);

pub struct Schedule {
    /// Bound nodes in evaluation order, with their names.
    pub stmts: Vec<(NodeId, String)>,
    /// The innermost branch of a conditional that every read of a bound node lies in,
    /// for the bound nodes that only a branch reads; the others are computed in the
    /// function's body.
    pub branch: HashMap<NodeId, Branch>,
    /// Every named node: the bound ones and the given ones.
    pub names: HashMap<NodeId, String>,
    /// Coordinate derivatives read, as `(coord, order)`.
    pub coords: BTreeSet<(u32, u32)>,
    /// Every symbol the function reads itself (not through a given node).
    pub syms: BTreeSet<Sym>,
    /// The arithmetic operations the function does itself.
    pub ops: usize,
    /// The bindings of the given nodes it reads (`pre` for `pre.cos_theta`).
    pub bindings: BTreeSet<String>,
}

impl Schedule {
    /// `model_names` are the names of the model's quantities, first one wins;
    /// `reserved` are identifiers a temporary must not take; `given` are nodes the
    /// function reads by name (a stage's fields), which it does not compute.
    pub fn new(
        g: &Graph,
        roots: &[NodeId],
        model_names: &HashMap<NodeId, String>,
        reserved: &BTreeSet<String>,
        inline_single_root: bool,
        given: &HashMap<NodeId, String>,
    ) -> Schedule {
        let order = g.topo_until(roots, &|n| given.contains_key(&n));
        let mut uses: HashMap<NodeId, usize> = HashMap::new();
        for &n in &order {
            if given.contains_key(&n) {
                continue;
            }
            for c in g.children(n) {
                *uses.entry(c).or_default() += 1;
            }
        }
        for &r in roots {
            *uses.entry(r).or_default() += 1;
        }
        let mut size: HashMap<NodeId, usize> = HashMap::new();
        let mut bind: BTreeSet<NodeId> = BTreeSet::new();
        let mut coords = BTreeSet::new();
        let mut syms = BTreeSet::new();
        let mut ops = 0;
        let mut bindings = BTreeSet::new();
        for &n in &order {
            if let Some(text) = given.get(&n) {
                size.insert(n, 1);
                bindings.insert(text.split('.').next().unwrap_or(text).to_string());
                continue;
            }
            ops += g.ops_of(n);
            if let Node::Sym(s) = g.node(n) {
                if let Sym::Coord { coord, order } = s {
                    coords.insert((*coord, *order));
                }
                syms.insert(s.clone());
            }
            let atomic = matches!(g.node(n), Node::Const(_) | Node::Sym(_));
            let inline_size = 1 + g
                .children(n)
                .iter()
                .map(|c| if bind.contains(c) { 1 } else { size[c] })
                .sum::<usize>();
            let shared = uses[&n] > 1;
            let named = model_names.contains_key(&n);
            if !atomic && (shared || named || inline_size > INLINE_LIMIT) {
                bind.insert(n);
                size.insert(n, 1);
            } else {
                size.insert(n, inline_size);
            }
        }
        if inline_single_root && roots.len() == 1 && uses[&roots[0]] == 1 {
            bind.remove(&roots[0]);
        }
        // A sum is written with its common factors taken out: the operations are
        // the ones written, not the graph's flat form's.
        let inline = |t: NodeId| !bind.contains(&t) && !given.contains_key(&t);
        for &n in &order {
            if let (false, Node::Add(terms)) = (given.contains_key(&n), g.node(n)) {
                ops -= factor::flat_ops(g, terms, inline)
                    - factor::ops(&factor::factored(g, terms, inline));
            }
        }
        let height = heights(g, &order);
        // A function's outputs keep their own order among the statements of their
        // height: a changed output's name moves no other output's lines.
        let reached = first_reached(g, roots, given);
        let mut bound: Vec<NodeId> = bind.into_iter().collect();
        bound.sort_by_cached_key(|n| (height[n], roots.iter().position(|r| r == n), reached[n]));
        let mut namer = Namer::new(g, model_names, reserved);
        for (n, text) in given {
            namer.given(*n, text.clone());
        }
        let stmts: Vec<(NodeId, String)> = bound.into_iter().map(|n| (n, namer.name(n))).collect();
        let region = regions(g, &order, roots, given);
        let branch = stmts
            .iter()
            .filter_map(|(n, _)| region.innermost(n).map(|b| (*n, b)))
            .collect();
        Schedule {
            stmts,
            branch,
            names: namer.names,
            coords,
            syms,
            ops,
            bindings,
        }
    }

    /// The statements of each branch, in evaluation order; the function's body holds
    /// the others.
    pub fn blocks(&self) -> HashMap<Branch, Vec<(NodeId, String)>> {
        let mut out: HashMap<Branch, Vec<(NodeId, String)>> = HashMap::new();
        for (n, name) in &self.stmts {
            if let Some(b) = self.branch.get(n) {
                out.entry(*b).or_default().push((*n, name.clone()));
            }
        }
        out
    }

    /// Whether the function reads a family's index itself.
    pub fn uses_index(&self) -> bool {
        self.syms.iter().any(|s| matches!(s, Sym::Index(_)))
    }

    /// Whether the function reads a parameter that each member may set on its own
    /// (`own[k]` for parameter `k`).
    pub fn uses_own(&self, own: &[bool]) -> bool {
        self.syms
            .iter()
            .any(|s| matches!(s, Sym::Param(k) if own[*k as usize]))
    }

    /// Whether the function reads a parameter itself.
    pub fn uses_params(&self) -> bool {
        self.syms.iter().any(|s| matches!(s, Sym::Param(_)))
    }
}

/// The order in which a walk from `roots` (in order, each node before its operands,
/// in their order) first reaches each node: a statement keeps its place among the
/// statements of its height while its readers do.
fn first_reached(
    g: &Graph,
    roots: &[NodeId],
    given: &HashMap<NodeId, String>,
) -> HashMap<NodeId, usize> {
    let mut rank = HashMap::new();
    let mut stack: Vec<NodeId> = roots.iter().rev().copied().collect();
    while let Some(n) = stack.pop() {
        if rank.contains_key(&n) {
            continue;
        }
        rank.insert(n, rank.len());
        if given.contains_key(&n) {
            continue;
        }
        stack.extend(
            g.children(n)
                .into_iter()
                .rev()
                .filter(|c| !rank.contains_key(c)),
        );
    }
    rank
}

/// Where each node of a function is read: in its body (region 0), or within a branch
/// of a conditional, a region nested in the conditional's own.
struct Regions {
    /// Each region's enclosing region and the branch that opens it; region 0 is the
    /// body.
    opened: Vec<(usize, Option<Branch>)>,
    depth: Vec<usize>,
    index: HashMap<(usize, Branch), usize>,
    of: HashMap<NodeId, usize>,
}

impl Regions {
    fn child(&mut self, r: usize, b: Branch) -> usize {
        if let Some(&k) = self.index.get(&(r, b)) {
            return k;
        }
        let k = self.opened.len();
        self.opened.push((r, Some(b)));
        self.depth.push(self.depth[r] + 1);
        self.index.insert((r, b), k);
        k
    }

    /// The innermost region that holds both.
    fn common(&self, mut a: usize, mut b: usize) -> usize {
        while a != b {
            if self.depth[a] >= self.depth[b] {
                a = self.opened[a].0;
            } else {
                b = self.opened[b].0;
            }
        }
        a
    }

    fn read_in(&mut self, n: NodeId, r: usize) {
        let merged = match self.of.get(&n) {
            Some(&old) => self.common(old, r),
            None => r,
        };
        self.of.insert(n, merged);
    }

    /// The branch that opens the region `n` is read in, unless that is the body.
    fn innermost(&self, n: &NodeId) -> Option<Branch> {
        match self.of.get(n) {
            Some(&r) => self.opened[r].1,
            None => None,
        }
    }
}

/// The region of every node in `order` (children before parents): a conditional's
/// condition is read where the conditional is, each branch's value in that branch.
fn regions(
    g: &Graph,
    order: &[NodeId],
    roots: &[NodeId],
    given: &HashMap<NodeId, String>,
) -> Regions {
    let mut r = Regions {
        opened: vec![(0, None)],
        depth: vec![0],
        index: HashMap::new(),
        of: HashMap::new(),
    };
    for &root in roots {
        r.read_in(root, 0);
    }
    // In reverse, every node comes after all the nodes that read it.
    for &n in order.iter().rev() {
        if given.contains_key(&n) {
            continue;
        }
        let at = r.of[&n];
        match g.node(n) {
            Node::Select(_, [a, b, then, els]) => {
                r.read_in(*a, at);
                r.read_in(*b, at);
                let yes = r.child(at, (n, true));
                r.read_in(*then, yes);
                let no = r.child(at, (n, false));
                r.read_in(*els, no);
            }
            _ => {
                for c in g.children(n) {
                    r.read_in(c, at);
                }
            }
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sym::Identity;

    /// A power written from its named fraction (`x^-1.5` as `x^-0.5 / x`) comes
    /// after it, though the walk from the outputs reaches it first: the heights put
    /// it a level above ([`heights`]).
    #[test]
    fn a_power_comes_after_the_fraction_it_is_written_from() {
        let mut g = Graph::new();
        let x = g.sym(Sym::Var(0), "x", Identity::of(&["x"]));
        let y = g.sym(Sym::Var(1), "y", Identity::of(&["y"]));
        let s = g.add(&[x, y]);
        let a = {
            let e = g.constant(-1.5);
            g.pow(s, e)
        };
        let b = {
            let e = g.constant(-0.5);
            g.pow(s, e)
        };
        // Each read twice, so that both are bound; the outputs reach `a` first.
        let roots = [
            g.mul(&[a, y]),
            g.mul(&[a, x]),
            g.mul(&[b, x]),
            g.mul(&[b, y]),
        ];
        let no = HashMap::new();
        let sched = Schedule::new(&g, &roots, &no, &BTreeSet::new(), false, &no);
        let at = |n: NodeId| sched.stmts.iter().position(|(m, _)| *m == n);
        assert!(at(b).unwrap() < at(a).unwrap(), "{:?}", sched.stmts);
    }
}
