//! Constants and units: a unit expression's value, a constant's value in SI, and the
//! small helpers over checked expressions (zeros, constants, uses of parameters).

use super::GLOBAL;
use super::check::Checker;
use super::ir_util::{collect_names, ir_const};
use crate::ast;
use crate::diag::closest;
use crate::diag::{Code, Diagnostic};
use crate::ir::*;
use crate::units::{self, Dim, Unit};
use std::ops::Mul;

impl Checker<'_> {
    pub(super) fn unit(&mut self, u: &ast::UnitExpr) -> Result<Unit, ()> {
        let mut out = Unit::ONE;
        for (name, exp) in &u.factors {
            match units::lookup(&name.name) {
                Some(unit) => out = out.mul(unit.powi(*exp)),
                None => {
                    let hint = closest(&name.name, units::UNIT_NAMES.iter().copied());
                    let mut d =
                        Diagnostic::new(Code::UnknownUnit, format!("unknown unit `{}`", name.name))
                            .primary(name.span, "not a unit");
                    if let Some(h) = hint {
                        d = d.note(format!("did you mean `{h}`?"));
                    }
                    self.diags.push(d);
                    return Err(());
                }
            }
        }
        if !out.dim.in_range() {
            self.diags.push(super::exprs::out_of_range(out.dim, u.span));
            return Err(());
        }
        Ok(out)
    }

    /// Evaluates a constant expression (numbers, units, `pi`, arithmetic and scalar
    /// functions) and checks its dimension.
    pub(super) fn constant(&mut self, e: &ast::Expr, dim: Dim, what: &str) -> Result<f64, ()> {
        let mut names = Vec::new();
        collect_names(e, &mut names);
        if let Some(id) = names
            .iter()
            .find(|id| id.name != "pi" && Builtin::lookup(&id.name).is_none())
        {
            self.diags.push(
                Diagnostic::new(Code::Misplaced, format!("{what} must be a constant"))
                    .primary(id.span, "a constant cannot refer to other names")
                    .note("write a number with its unit, such as `38 [mm]`; use `derived` for a value computed from parameters"),
            );
            return Err(());
        }
        let v = self.expr(e, GLOBAL).map_err(|d| {
            if let Some(d) = d {
                self.diags.push(d);
            }
        })?;
        if !self.expect_dim(&v, dim, what) {
            return Err(());
        }
        match ir_const(&v) {
            Some(x) if !x.is_finite() => {
                self.diags.push(
                    Diagnostic::new(Code::NonFinite, format!("{what} is not finite"))
                        .primary(e.span, "this overflows to infinity or is not a number"),
                );
                Err(())
            }
            Some(x) => Ok(x),
            None => {
                self.diags.push(
                    Diagnostic::new(Code::Misplaced, format!("{what} must be a constant"))
                        .primary(e.span, "this depends on other names"),
                );
                Err(())
            }
        }
    }
}
