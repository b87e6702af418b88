//! Line breaking for emitted expressions, shared by the Rust and the listing.
//!
//! An expression is laid out from its structure alone: a sum, a product or a list
//! breaks, one operand per line, when its *nominal* width passes a limit. A name
//! counts with the width of its kind (a parameter, a temporary, a reaction slot),
//! not its own, so that no expression breaks differently because a name grew
//! longer: a rename changes exactly the lines that hold the name, and a changed
//! term of a long sum is one changed line.

/// A sum, or a chain of any other operator, breaks when its nominal width passes
/// this: with the statement's head and indent, lines stay near 120 characters.
const CHAIN_WIDTH: usize = 84;

/// A product breaks only when longer: its factors read best on one line.
const PRODUCT_WIDTH: usize = 96;

/// A list (an array, arguments, a struct's fields) breaks past this width.
const LIST_WIDTH: usize = 84;

/// The width a temporary's name counts for.
pub const NOMINAL_TEMPORARY: usize = 10;

/// The width a model name (a parameter, a coordinate) counts for.
pub const NOMINAL_SYMBOL: usize = 8;

/// The width a slot's label counts for in the listing (`friction(bore).force.a1`).
pub const NOMINAL_SLOT: usize = 20;

/// The indent of each level of a broken expression.
const INDENT: &str = "    ";

/// An expression as a tree of breakable pieces.
#[derive(Clone, Debug, PartialEq)]
pub enum Doc {
    /// Text that never breaks (a name, a number, an operator), with the width it
    /// counts for when breaking is decided.
    Atom(String, usize),
    /// Pieces printed one after another (`-x`, `x.sin()`, `(…)`); each piece may
    /// break inside.
    Cat(Vec<Doc>),
    /// `first op operand op operand …`: when broken, each `op operand` starts a
    /// line of its own, one level in.
    Chain {
        first: Box<Doc>,
        rest: Vec<(&'static str, Doc)>,
        product: bool,
    },
    /// `open item, item close`: when broken, one item per line, one level in, each
    /// followed by a comma. `pad` puts spaces inside the delimiters on one line
    /// (`S { a: x }`).
    List {
        open: String,
        items: Vec<Doc>,
        close: String,
        pad: bool,
    },
    /// `if cond { then } else { els }`, Rust's conditional expression.
    If(Box<Doc>, Box<Doc>, Box<Doc>),
    /// A branch's own statements, `let name = value;` one a line, then its value:
    /// it always breaks.
    Block(Vec<(String, Doc)>, Box<Doc>),
}

impl Doc {
    /// Text that counts with its own width: numbers, operators, fixed words.
    pub fn atom(s: impl Into<String>) -> Doc {
        let s = s.into();
        let w = s.chars().count();
        Doc::Atom(s, w)
    }

    /// A name that counts with the nominal width of its kind, whatever its length.
    pub fn name(s: impl Into<String>, nominal: usize) -> Doc {
        Doc::Atom(s.into(), nominal)
    }

    pub fn cat(parts: Vec<Doc>) -> Doc {
        Doc::Cat(parts)
    }

    /// `(doc)`.
    pub fn paren(doc: Doc) -> Doc {
        Doc::Cat(vec![Doc::atom("("), doc, Doc::atom(")")])
    }

    /// A list in square brackets.
    pub fn array(items: Vec<Doc>) -> Doc {
        Doc::List {
            open: "[".into(),
            items,
            close: "]".into(),
            pad: false,
        }
    }

    /// The expression's nominal width on one line: what breaking is decided on.
    pub fn width(&self) -> usize {
        match self {
            Doc::Atom(_, w) => *w,
            Doc::Cat(parts) => parts.iter().map(Doc::width).sum(),
            Doc::Chain { first, rest, .. } => {
                first.width()
                    + rest
                        .iter()
                        .map(|(op, d)| op.len() + d.width())
                        .sum::<usize>()
            }
            Doc::List {
                open, items, close, ..
            } => open.len() + close.len() + items.iter().map(|d| d.width() + 2).sum::<usize>(),
            Doc::If(c, t, e) => 16 + c.width() + t.width() + e.width(),
            Doc::Block(stmts, value) => {
                value.width()
                    + stmts
                        .iter()
                        .map(|(name, d)| 10 + name.len() + d.width())
                        .sum::<usize>()
            }
        }
    }

    /// The expression on one line.
    pub fn flat(&self) -> String {
        let mut out = String::new();
        self.write_flat(&mut out);
        out
    }

    fn write_flat(&self, out: &mut String) {
        match self {
            Doc::Atom(s, _) => out.push_str(s),
            Doc::Cat(parts) => parts.iter().for_each(|p| p.write_flat(out)),
            Doc::Chain { first, rest, .. } => {
                first.write_flat(out);
                for (op, d) in rest {
                    out.push_str(op);
                    d.write_flat(out);
                }
            }
            Doc::List {
                open,
                items,
                close,
                pad,
            } => {
                out.push_str(open);
                if *pad && !items.is_empty() {
                    out.push(' ');
                }
                for (k, item) in items.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    item.write_flat(out);
                }
                if *pad && !items.is_empty() {
                    out.push(' ');
                }
                out.push_str(close);
            }
            Doc::If(c, t, e) => {
                out.push_str("if ");
                c.write_flat(out);
                out.push_str(" { ");
                t.write_flat(out);
                out.push_str(" } else { ");
                e.write_flat(out);
                out.push_str(" }");
            }
            Doc::Block(stmts, value) => {
                for (name, d) in stmts {
                    out.push_str(&format!("let {name} = "));
                    d.write_flat(out);
                    out.push_str("; ");
                }
                value.write_flat(out);
            }
        }
    }

    /// The expression laid out, its continuation lines indented by `level` levels
    /// and more; the first line carries no indent (it follows `let x = `).
    pub fn render(&self, level: usize) -> String {
        let mut out = String::new();
        self.write(level, &mut out);
        out
    }

    fn breaks(&self) -> bool {
        match self {
            Doc::Atom(..) | Doc::Cat(_) => false,
            Doc::Chain { product, .. } => {
                self.width() > if *product { PRODUCT_WIDTH } else { CHAIN_WIDTH }
            }
            Doc::List { .. } => self.width() > LIST_WIDTH,
            Doc::If(_, t, e) => {
                self.width() > LIST_WIDTH
                    || matches!(**t, Doc::Block(..))
                    || matches!(**e, Doc::Block(..))
            }
            Doc::Block(..) => true,
        }
    }

    fn write(&self, level: usize, out: &mut String) {
        if !self.breaks() {
            if let Doc::Cat(parts) = self {
                return parts.iter().for_each(|p| p.write(level, out));
            }
            return self.write_flat(out);
        }
        let newline = |out: &mut String, level: usize| {
            out.push('\n');
            for _ in 0..level {
                out.push_str(INDENT);
            }
        };
        match self {
            Doc::Chain { first, rest, .. } => {
                first.write(level + 1, out);
                for (op, d) in rest {
                    newline(out, level + 1);
                    out.push_str(op.trim_start());
                    d.write(level + 1, out);
                }
            }
            Doc::List {
                open, items, close, ..
            } => {
                out.push_str(open);
                for item in items {
                    newline(out, level + 1);
                    item.write(level + 1, out);
                    out.push(',');
                }
                newline(out, level);
                out.push_str(close);
            }
            Doc::If(c, t, e) => {
                out.push_str("if ");
                c.write(level + 1, out);
                out.push_str(" {");
                newline(out, level + 1);
                t.write(level + 1, out);
                newline(out, level);
                out.push_str("} else {");
                newline(out, level + 1);
                e.write(level + 1, out);
                newline(out, level);
                out.push('}');
            }
            Doc::Block(stmts, value) => {
                for (name, d) in stmts {
                    out.push_str(&format!("let {name} = "));
                    d.write(level, out);
                    out.push(';');
                    newline(out, level);
                }
                value.write(level, out);
            }
            Doc::Atom(..) | Doc::Cat(_) => unreachable!("atoms and concatenations never break"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(names: &[&str]) -> Doc {
        Doc::Chain {
            first: Box::new(Doc::name(names[0], 8)),
            rest: names[1..]
                .iter()
                .map(|n| (" + ", Doc::name(*n, 8)))
                .collect(),
            product: false,
        }
    }

    #[test]
    fn a_short_sum_stays_on_its_line() {
        assert_eq!(sum(&["a", "b", "c"]).render(0), "a + b + c");
    }

    #[test]
    fn a_long_sum_breaks_one_term_per_line() {
        let names: Vec<String> = (0..12).map(|k| format!("x{k}")).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let text = sum(&refs).render(1);
        assert_eq!(text.lines().count(), 12);
        assert!(text.lines().skip(1).all(|l| l.starts_with("        + x")));
    }

    #[test]
    fn breaking_ignores_the_length_of_names() {
        let short: Vec<String> = (0..12).map(|k| format!("x{k}")).collect();
        let long: Vec<String> = (0..12).map(|k| format!("a_very_long_name_{k}")).collect();
        let lines = |v: &[String]| {
            let r: Vec<&str> = v.iter().map(String::as_str).collect();
            sum(&r).render(0).lines().count()
        };
        assert_eq!(lines(&short), lines(&long));
        let few = ["a_very_long_name_that_is_long", "another_very_long_name"];
        assert_eq!(sum(&few).render(0).lines().count(), 1);
    }

    #[test]
    fn a_long_list_breaks_one_item_per_line() {
        let items = (0..11).map(|k| Doc::name(format!("x{k}"), 8)).collect();
        let text = Doc::array(items).render(0);
        assert!(text.starts_with("[\n    x0,\n"), "{text}");
        assert!(text.ends_with("x10,\n]"), "{text}");
    }
}
