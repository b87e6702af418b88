//! Turns the roots of one function into statements: which nodes become `let`
//! bindings (shared ones, named ones, large ones), in what order, under what names.
//! Both the Rust emitter and the equation listing render the same schedule.

use crate::sym::{Graph, Node, NodeId, Sym};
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
        let mut taken: BTreeSet<String> = reserved.clone();
        let mut names = HashMap::new();
        let mut stmts = Vec::new();
        let mut counter = 0;
        for &n in &order {
            if !bind.contains(&n) {
                continue;
            }
            let name = match model_names.get(&n) {
                Some(m) if !taken.contains(m.as_str()) && !is_keyword(m) => m.clone(),
                Some(m) if !taken.contains(&format!("{m}_")) => format!("{m}_"),
                _ => loop {
                    let t = format!("t{counter}");
                    counter += 1;
                    if !taken.contains(&t) {
                        break t;
                    }
                },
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
