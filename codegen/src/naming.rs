//! Names for what the generator emits: a temporary is named after what it
//! computes, never after where it was met, so that an edit of the model renames
//! only what it changes. A node that a model quantity names takes that name; a
//! simple one a descriptive name (`sin_phi`, `cos_half_theta`, `rp_sq`); any other a
//! hash of its content (`t_3fa2c`).

use crate::sym::{Graph, Node, NodeId, Sym};
use std::collections::{BTreeSet, HashMap};

/// Names nodes one by one, each after the nodes it reads, avoiding the names
/// taken.
pub struct Namer<'a> {
    g: &'a Graph,
    model_names: &'a HashMap<NodeId, String>,
    taken: BTreeSet<String>,
    /// The names given so far, by node.
    pub names: HashMap<NodeId, String>,
}

impl<'a> Namer<'a> {
    /// `model_names` are the names of the model's quantities; `reserved` are
    /// identifiers no node may take.
    pub fn new(
        g: &'a Graph,
        model_names: &'a HashMap<NodeId, String>,
        reserved: &BTreeSet<String>,
    ) -> Namer<'a> {
        Namer {
            g,
            model_names,
            taken: reserved.clone(),
            names: HashMap::new(),
        }
    }

    /// A node that is read by the name `text` (a field of a stage, `pre.cos_theta`):
    /// descriptive names of the nodes above it use its last part.
    pub fn given(&mut self, n: NodeId, text: String) {
        self.names.insert(n, text);
    }

    /// Names `n`, after the nodes named before it.
    pub fn name(&mut self, n: NodeId) -> String {
        let g = self.g;
        let name = match self.model_names.get(&n) {
            Some(m) if !self.taken.contains(m.as_str()) && !is_keyword(m) => m.clone(),
            Some(m) if !self.taken.contains(&format!("{m}_")) => format!("{m}_"),
            _ => {
                let base = descriptive_name(g, n, &self.names)
                    .filter(|d| !is_keyword(d))
                    .unwrap_or_else(|| temporary_name(g.key(n)));
                let mut name = base.clone();
                let mut k = 2;
                while self.taken.contains(&name) {
                    name = format!("{base}_{k}");
                    k += 1;
                }
                name
            }
        };
        self.taken.insert(name.clone());
        self.names.insert(n, name.clone());
        name
    }
}

/// The names the model gives nodes (`let` quantities), the first one for a node
/// that several name.
pub fn model_names(low: &crate::lower::Lowerer) -> HashMap<NodeId, String> {
    let mut names = HashMap::new();
    for (n, name) in &low.names {
        names.entry(*n).or_insert_with(|| name.clone());
    }
    names
}

/// Each node's height in the DAG: a function of its content alone, and always
/// more than its children's. `order` lists children before parents. A power
/// with a whole and a fractional part counts one more, so that it comes after the
/// power of its fraction, from which the emitter may compute it.
pub fn heights(g: &Graph, order: &[NodeId]) -> HashMap<NodeId, usize> {
    let mut height: HashMap<NodeId, usize> = HashMap::new();
    for &n in order {
        let h = g
            .children(n)
            .iter()
            .filter_map(|c| height.get(c).map(|h| h + 1))
            .max()
            .unwrap_or(0);
        let mixed = match g.node(n) {
            Node::Pow(_, e) => g
                .as_const(*e)
                .is_some_and(|v| v.fract() != 0.0 && v.trunc() != 0.0),
            _ => false,
        };
        height.insert(n, h + usize::from(mixed));
    }
    height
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
            // A stage's field reads `pre.cos_theta`; the name is its last part.
            return Some(name.rsplit('.').next().unwrap_or(name).to_string());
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
        Node::F1(f, x) => format!("{}_{}", f.name(), operand(*x)?),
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

/// A temporary's name: `t_` and five hex digits of its content key. Two
/// temporaries of one function share them about once in a million pairs; the
/// second then takes a suffix.
fn temporary_name(key: u64) -> String {
    format!("t_{:05x}", key >> 44)
}

/// Whether `s` is a Rust keyword, which a generated name must not be.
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

/// The names the emitted functions and closures bind beside a family's index, in
/// the same parameter list or body: the parameters `p`, the coordinates `q`, the
/// states, runtime values and stages (`xf`, `uf`, `pre`, `mem`, …), a member's own
/// parameters (`own`). An index of one of these names
/// would be bound twice, or shadowed before it is read. (`f`, `family` and `motion`
/// are the frame's support functions' arguments beside theirs, a member's index
/// named `i` whatever the model calls it: listed, as the pump's index is `i`.) The test
/// `index_names::an_index_is_bound_beside_none_of_these` (acceptance) keeps the list
/// whole.
pub const BESIDE_INDEX: &[&str] = &[
    "f", "family", "gmo", "lam", "lf", "lg", "mem", "mot", "motion", "out", "own", "p", "pre", "q",
    "rates", "rs", "stg", "sts", "sums", "uf", "ug", "v", "w", "xf", "xg",
];

/// The Rust name of family `f`'s index: the model's name (`i`), or, where the
/// emitted code binds that name itself (a keyword, one of [`BESIDE_INDEX`], a
/// coordinate's binding), the name with `_` appended until it is free, as a model
/// quantity's is. The model's name stays in every name, document and listing built
/// from it (`reactions_p`, `family p`); only the variable is renamed.
pub fn index_ident(model: &model_dsl::ir::Model, f: usize) -> String {
    let taken = |name: &str| {
        is_keyword(name)
            || BESIDE_INDEX.contains(&name)
            || model.coords.iter().any(|c| {
                (0..=crate::plan::MAX_COORD_ORDER).any(|k| coord_binding(&c.name, k) == name)
            })
    };
    let mut name = model.families[f].index.clone();
    while taken(&name) {
        name.push('_');
    }
    name
}
