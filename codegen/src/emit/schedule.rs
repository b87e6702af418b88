//! Turns the roots of one function into statements: which nodes become `let`
//! bindings (shared ones, named ones, large ones), in what order, under what names.
//! Both the Rust emitter and the equation listing render the same schedule.
//!
//! Order and names depend on what a statement computes, not on where it was met:
//! statements are sorted by their height in the DAG, then in canonical order, and a
//! temporary is named after a hash of its content (`t_3fa2c`). An edit of the model
//! then changes the statements that depend on it and no others: nothing is
//! renumbered after it.

use crate::sym::{F1, Graph, Node, NodeId, Sym};
use std::collections::{BTreeSet, HashMap};

/// A subtree larger than this many nodes is bound to a name even when it is used
/// once, so that no statement grows unreadably deep.
const INLINE_LIMIT: usize = 24;

pub struct Schedule {
    /// Bound nodes in evaluation order, with their names.
    pub stmts: Vec<(NodeId, String)>,
    pub names: HashMap<NodeId, String>,
    /// Coordinate derivatives read, as `(coord, order)`.
    pub coords: BTreeSet<(u32, u32)>,
    pub uses_index: bool,
    pub uses_params: bool,
}

impl Schedule {
    /// `model_names` are the names of the model's quantities, first one wins;
    /// `reserved` are identifiers a temporary must not take.
    pub fn new(
        g: &Graph,
        roots: &[NodeId],
        model_names: &HashMap<NodeId, String>,
        reserved: &BTreeSet<String>,
        inline_single_root: bool,
    ) -> Schedule {
        let order = g.topo(roots);
        let mut uses: HashMap<NodeId, usize> = HashMap::new();
        for &n in &order {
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
        let mut uses_index = false;
        let mut uses_params = false;
        for &n in &order {
            match g.node(n) {
                Node::Sym(Sym::Coord { coord, order }) => {
                    coords.insert((*coord, *order));
                }
                Node::Sym(Sym::Index(_)) => uses_index = true,
                Node::Sym(Sym::Param(_)) => uses_params = true,
                _ => {}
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
        // Height in the DAG: a function of the node's content alone, and children
        // are always lower than their parents.
        let mut height: HashMap<NodeId, usize> = HashMap::new();
        for &n in &order {
            let h = g
                .children(n)
                .iter()
                .map(|c| height[c] + 1)
                .max()
                .unwrap_or(0);
            height.insert(n, h);
        }
        let mut bound: Vec<NodeId> = bind.into_iter().collect();
        bound.sort_by(|a, b| height[a].cmp(&height[b]).then_with(|| g.cmp(*a, *b)));
        let mut taken: BTreeSet<String> = reserved.clone();
        let mut names = HashMap::new();
        let mut stmts = Vec::new();
        for n in bound {
            let name = match model_names.get(&n) {
                Some(m) if !taken.contains(m.as_str()) && !is_keyword(m) => m.clone(),
                Some(m) if !taken.contains(&format!("{m}_")) => format!("{m}_"),
                _ => {
                    let base = descriptive_name(g, n, &names)
                        .filter(|d| !is_keyword(d))
                        .unwrap_or_else(|| temporary_name(g.key(n)));
                    let mut name = base.clone();
                    let mut k = 2;
                    while taken.contains(&name) {
                        name = format!("{base}_{k}");
                        k += 1;
                    }
                    name
                }
            };
            taken.insert(name.clone());
            names.insert(n, name.clone());
            stmts.push((n, name));
        }
        Schedule {
            stmts,
            names,
            coords,
            uses_index,
            uses_params,
        }
    }
}

/// The longest name [`descriptive_name`] gives; longer ones read worse than a hash.
const DESCRIPTIVE_MAX: usize = 24;

/// A name that says what a simple temporary computes, from its operand's name:
/// `sin_phi`, `cos_half_theta`, `rp_sq`, `inv_V`. Like a hash, it depends on the
/// node's content alone; it holds the names it is made of, so a rename changes
/// only lines that hold the renamed name.
fn descriptive_name(g: &Graph, n: NodeId, names: &HashMap<NodeId, String>) -> Option<String> {
    let operand = |m: NodeId| -> Option<String> {
        if let Some(name) = names.get(&m) {
            return Some(name.clone());
        }
        match g.node(m) {
            Node::Sym(Sym::Param(_) | Sym::Index(_)) => Some(g.sym_name(match g.node(m) {
                Node::Sym(s) => s,
                _ => unreachable!(),
            })),
            Node::Sym(s @ Sym::Coord { order, .. }) => {
                let base = g.sym_name(s);
                let base = base.trim_end_matches('\'');
                Some(coord_binding(base, *order))
            }
            _ => None,
        }
    };
    let name = match g.node(n) {
        Node::F1(f, x) => format!("{}_{}", f1_word(*f), operand(*x)?),
        Node::Pow(b, e) => {
            let b = operand(*b)?;
            match g.as_const(*e)? {
                2.0 => format!("{b}_sq"),
                3.0 => format!("{b}_cube"),
                0.5 => format!("sqrt_{b}"),
                -1.0 => format!("inv_{b}"),
                -2.0 => format!("inv_{b}_sq"),
                -0.5 => format!("inv_sqrt_{b}"),
                _ => return None,
            }
        }
        Node::Mul(fs) if fs.len() == 2 => {
            let x = operand(fs[1])?;
            match g.as_const(fs[0])? {
                0.5 => format!("half_{x}"),
                2.0 => format!("twice_{x}"),
                -1.0 => format!("minus_{x}"),
                _ => return None,
            }
        }
        _ => return None,
    };
    (name.len() <= DESCRIPTIVE_MAX).then_some(name)
}

fn f1_word(f: F1) -> &'static str {
    match f {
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

/// A temporary's name: `t_` and five hex digits of its content key. Two
/// temporaries of one function share them about once in a million pairs; the
/// second then takes a suffix.
fn temporary_name(key: u64) -> String {
    format!("t_{:05x}", key >> 44)
}

pub fn is_keyword(s: &str) -> bool {
    matches!(
        s,
        "as" | "break"
            | "const"
            | "continue"
            | "crate"
            | "else"
            | "enum"
            | "extern"
            | "false"
            | "fn"
            | "for"
            | "if"
            | "impl"
            | "in"
            | "let"
            | "loop"
            | "match"
            | "mod"
            | "move"
            | "mut"
            | "pub"
            | "ref"
            | "return"
            | "self"
            | "Self"
            | "static"
            | "struct"
            | "super"
            | "trait"
            | "true"
            | "type"
            | "unsafe"
            | "use"
            | "where"
            | "while"
            | "async"
            | "await"
            | "dyn"
            | "abstract"
            | "become"
            | "box"
            | "do"
            | "final"
            | "macro"
            | "override"
            | "priv"
            | "typeof"
            | "unsized"
            | "virtual"
            | "yield"
            | "try"
            | "gen"
    )
}

/// The name a coordinate derivative is bound to in emitted code: `phi`, `phi_d`,
/// `phi_dd`.
pub fn coord_binding(name: &str, order: u32) -> String {
    match order {
        0 => name.to_string(),
        k => format!("{name}_{}", "d".repeat(k as usize)),
    }
}
