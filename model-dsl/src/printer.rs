//! Prints a syntax tree back to model text with the fewest parentheses that keep its
//! shape, so that parse → print → parse gives the same tree.

use crate::ast::*;
use std::fmt::Write;

/// Prints a file as model text, each declaration with its doc string and the contents
/// of its braces indented by four spaces. Comments are not kept.
pub fn print_file(file: &File) -> String {
    let mut out = String::new();
    for item in &file.items {
        print_item(&mut out, item, 0);
    }
    out
}

fn print_item(out: &mut String, item: &Item, indent: usize) {
    let pad = "    ".repeat(indent);
    out.push_str(&pad);
    match &item.kind {
        ItemKind::Param {
            name,
            unit,
            bound,
            default,
        } => {
            write!(out, "param {}: {}", name.name, unit_text(unit)).unwrap();
            if let Some((op, b)) = bound {
                write!(out, " {} {}", op.symbol(), wrap(b, 1)).unwrap();
            }
            if let Some(d) = default {
                write!(out, " = {}", expr_text(d)).unwrap();
            }
        }
        ItemKind::Derived { name, unit, value } => {
            write!(
                out,
                "derived {}: {} = {}",
                name.name,
                unit_text(unit),
                expr_text(value)
            )
            .unwrap();
        }
        ItemKind::Coord { name, unit, range } => {
            write!(out, "coord {}: {} ", name.name, unit_text(unit)).unwrap();
            match range {
                CoordRange::Interval(lo, hi) => {
                    write!(out, "in {}..{}", expr_text(lo), expr_text(hi)).unwrap()
                }
                CoordRange::Periodic(p) => write!(out, "periodic {}", expr_text(p)).unwrap(),
            }
        }
        ItemKind::State {
            name,
            unit,
            init,
            rate,
        } => write!(
            out,
            "state {}: {} init = {} rate = {}",
            name.name,
            unit_text(unit),
            expr_text(init),
            expr_text(rate)
        )
        .unwrap(),
        ItemKind::Extern { name, args, unit } => {
            let list: Vec<String> = args
                .iter()
                .map(|(a, u)| format!("{}: {}", a.name, unit_text(u)))
                .collect();
            write!(
                out,
                "extern {}({}): {}",
                name.name,
                list.join(", "),
                unit_text(unit)
            )
            .unwrap();
        }
        ItemKind::Let {
            name,
            args,
            unit,
            value,
        } => {
            write!(out, "let {}", name.name).unwrap();
            if !args.is_empty() {
                let list: Vec<String> = args
                    .iter()
                    .map(|(a, u)| format!("{}: {}", a.name, unit_text(u)))
                    .collect();
                write!(out, "({})", list.join(", ")).unwrap();
            }
            if let Some(u) = unit {
                write!(out, ": {}", unit_text(u)).unwrap();
            }
            write!(out, " = {}", expr_text(value)).unwrap();
        }
        ItemKind::Frame { name, def } => {
            write!(out, "frame {} = ", name.name).unwrap();
            match def {
                FrameDef::Chain { factors, parent } => {
                    for (axis, angle) in factors {
                        write!(out, "{}({}) * ", axis.name(), expr_text(angle)).unwrap();
                    }
                    out.push_str(&parent.name);
                }
                FrameDef::Rows(rows) => {
                    let list: Vec<String> = rows.iter().map(expr_text).collect();
                    write!(out, "rows({})", list.join(", ")).unwrap();
                }
            }
        }
        ItemKind::Body { name, fields } => {
            write!(out, "body {} ", name.name).unwrap();
            print_fields(out, fields, &pad);
        }
        ItemKind::Joint {
            name,
            from,
            to,
            at,
            force,
            moment,
            drives,
            friction,
        } => {
            writeln!(
                out,
                "joint {}: {} -> {} at {} {{",
                name.name,
                from.name,
                to.name,
                expr_text(at)
            )
            .unwrap();
            for (kw, list) in [("force", force), ("moment", moment)] {
                if !list.is_empty() {
                    let list: Vec<String> = list.iter().map(expr_text).collect();
                    writeln!(out, "{pad}    {kw} along {}", list.join(", ")).unwrap();
                }
            }
            for (kw, e) in [("force", &friction.force), ("moment", &friction.moment)] {
                if let Some(e) = e {
                    writeln!(out, "{pad}    friction {kw} = {}", expr_text(e)).unwrap();
                }
            }
            write!(out, "{pad}}}").unwrap();
            if let Some(c) = drives {
                write!(out, " drives {}", c.name).unwrap();
            }
        }
        ItemKind::Assume {
            name,
            body,
            force,
            moment,
        } => {
            write!(out, "assume {}: {} ignores", name.name, body.name).unwrap();
            for (kw, list) in [("force", force), ("moment", moment)] {
                if !list.is_empty() {
                    let list: Vec<String> = list.iter().map(expr_text).collect();
                    write!(out, " {kw} along {}", list.join(", ")).unwrap();
                }
            }
        }
        ItemKind::Load {
            name,
            body,
            at,
            fields,
        } => {
            write!(
                out,
                "load {}: {} at {} ",
                name.name,
                body.name,
                expr_text(at)
            )
            .unwrap();
            print_fields(out, fields, &pad);
        }
        ItemKind::Gravity { value } => write!(out, "gravity = {}", expr_text(value)).unwrap(),
        ItemKind::Source { name, members } => {
            let members: Vec<String> = members
                .iter()
                .map(|m| match &m.arg {
                    Some(a) => format!("{}({})", m.name.name, a.name),
                    None => m.name.name.clone(),
                })
                .collect();
            write!(out, "source {}: {}", name.name, members.join(", ")).unwrap();
        }
        ItemKind::Output {
            name,
            case,
            unit,
            value,
        } => {
            let case = if *case { "case " } else { "" };
            write!(out, "output {case}{}", name.name).unwrap();
            if let Some(u) = unit {
                write!(out, ": {}", unit_text(u)).unwrap();
            }
            write!(out, " = {}", expr_text(value)).unwrap();
        }
        ItemKind::Closure { name, lhs, rhs } => write!(
            out,
            "closure {}: {} == {}",
            name.name,
            expr_text(lhs),
            expr_text(rhs)
        )
        .unwrap(),
        ItemKind::Require {
            name,
            lhs,
            op,
            rhs,
            blame,
        } => {
            let blame: Vec<&str> = blame.iter().map(|b| b.name.as_str()).collect();
            write!(
                out,
                "require {}: {} {} {} blame {}",
                name.name,
                expr_text(lhs),
                op.symbol(),
                expr_text(rhs),
                blame.join(", ")
            )
            .unwrap();
        }
        ItemKind::For {
            index,
            lo,
            hi,
            items,
        } => {
            writeln!(
                out,
                "for {} in {}..{} {{",
                index.name,
                expr_text(lo),
                expr_text(hi)
            )
            .unwrap();
            for it in items {
                print_item(out, it, indent + 1);
            }
            write!(out, "{pad}}}").unwrap();
        }
    }
    if let Some(doc) = &item.doc {
        write!(out, " \"{doc}\"").unwrap();
    }
    out.push('\n');
}

fn print_fields(out: &mut String, fields: &[Field], pad: &str) {
    out.push_str("{\n");
    for f in fields {
        writeln!(out, "{pad}    {} = {}", f.key.name, expr_text(&f.value)).unwrap();
    }
    write!(out, "{pad}}}").unwrap();
}

/// A unit as model text, such as `kg*m^2`, `m/s^2` or `1/s`.
pub fn unit_text(u: &UnitExpr) -> String {
    let mut s = String::new();
    for (k, (name, exp)) in u.factors.iter().enumerate() {
        if k > 0 {
            s.push(if *exp < 0 { '/' } else { '*' });
        } else if *exp < 0 {
            s.push_str("1/");
        }
        s.push_str(&name.name);
        if exp.abs() != 1 {
            write!(s, "^{}", exp.abs()).unwrap();
        }
    }
    s
}

/// Binding strength: `if` 0, `+ -` 1, `* /` 2, unary `-` 3, `^` 4, postfix 5, atoms 6.
fn level(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::If { .. } => 0,
        ExprKind::Bin { op, .. } => match op {
            BinOp::Add | BinOp::Sub => 1,
            BinOp::Mul | BinOp::Div => 2,
            BinOp::Pow => 4,
        },
        ExprKind::Neg(_) => 3,
        ExprKind::Member { .. } | ExprKind::In { .. } => 5,
        _ => 6,
    }
}

fn wrap(e: &Expr, min_level: u8) -> String {
    let t = expr_text(e);
    if level(e) < min_level {
        format!("({t})")
    } else {
        t
    }
}

/// An expression as model text, with the fewest parentheses that keep its shape.
pub fn expr_text(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Num { value, unit } => match unit {
            Some(u) => format!("{} [{}]", num_text(*value), unit_text(u)),
            None => num_text(*value),
        },
        ExprKind::Name(id) => id.name.clone(),
        ExprKind::Call { func, args } => {
            let list: Vec<String> = args.iter().map(expr_text).collect();
            format!("{}({})", func.name, list.join(", "))
        }
        ExprKind::Neg(inner) => format!("-{}", wrap(inner, 3)),
        ExprKind::Bin { op, lhs, rhs } => {
            let l = level(e);
            match op {
                BinOp::Pow => format!("{}^{}", wrap(lhs, 5), wrap(rhs, 3)),
                _ => format!("{} {} {}", wrap(lhs, l), op.symbol(), wrap(rhs, l + 1)),
            }
        }
        ExprKind::Vector(elems) => {
            let list: Vec<String> = elems.iter().map(expr_text).collect();
            format!("[{}]", list.join(", "))
        }
        ExprKind::Member { base, field } => format!("{}.{}", wrap(base, 5), field.name),
        ExprKind::In { value, frame } => format!("{} in {}", wrap(value, 5), frame.name),
        ExprKind::If {
            lhs,
            op,
            rhs,
            then,
            els,
        } => format!(
            "if {} {} {} then {} else {}",
            wrap(lhs, 1),
            op.symbol(),
            wrap(rhs, 1),
            expr_text(then),
            expr_text(els)
        ),
    }
}

/// A number in the shorter of its plain and its scientific forms, both the shortest
/// text that reads back as the same `f64`: `1500`, `1e-4`, `1e200` (whose plain
/// form has 201 digits).
fn num_text(v: f64) -> String {
    let (plain, sci) = (format!("{v}"), format!("{v:e}"));
    if sci.len() < plain.len() { sci } else { plain }
}

#[cfg(test)]
mod tests {
    use super::num_text;

    #[test]
    fn numbers_print_short_and_read_back() {
        for (v, text) in [
            (1500.0, "1500"),
            (1e-4, "1e-4"),
            (1e200, "1e200"),
            (0.5, "0.5"),
            (1.25e-7, "1.25e-7"),
        ] {
            assert_eq!(num_text(v), text);
            assert_eq!(text.parse::<f64>().unwrap(), v);
        }
    }
}
