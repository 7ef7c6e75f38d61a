//! The task's `limit` and `workspace` statements, and targets outside the
//! declared workspace.

use imp_grammar::ast::{self, Span, Stmt};
use imp_runtime::program::*;

use super::common::show;
use super::reach::target_points;
use crate::diag::Diag;
use crate::lower::{Lowerer, clause, scalar, vector};

/// The task's `limit` and `workspace` statements, and the span of the speed limit.
pub(crate) fn limits(lw: &mut Lowerer<'_>, body: &ast::Block) -> (Limits, Option<Span>) {
    let mut limits = Limits::default();
    let mut span = None;
    for stmt in &body.stmts {
        let Stmt::Statement(s) = stmt else { continue };
        match s.head.name.as_str() {
            "limit" => {
                if let Some(v) = clause(s, "speed")
                    && let Some(x) = scalar(&eval_value(lw, v))
                    && limits.speed.is_none_or(|old| x < old)
                {
                    limits.speed = Some(x);
                    span = Some(v.span());
                }
                if let Some(v) = clause(s, "force")
                    && let Some(x) = scalar(&eval_value(lw, v))
                {
                    limits.force = Some(limits.force.map_or(x, |old: f64| old.min(x)));
                }
            }
            "workspace" => {
                let from = clause(s, "from").map(|v| vector(&eval_value(lw, v)));
                let to = clause(s, "to").map(|v| vector(&eval_value(lw, v)));
                if let (Some(a), Some(b)) = (from, to) {
                    limits.workspace = Some((a, b));
                }
            }
            _ => {}
        }
    }
    (limits, span)
}

fn eval_value(lw: &mut Lowerer<'_>, v: &ast::Value) -> crate::eval::Val {
    match v {
        ast::Value::Expr(e) => lw.eval(e, crate::eval::Context::Constant),
        _ => crate::eval::Val::Error,
    }
}

/// the curl checks all assume the task stays in it.
pub(crate) fn check_in_workspace(
    lw: &mut Lowerer<'_>,
    name: &str,
    t: &Target,
    workspace: &Option<(Vec<f64>, Vec<f64>)>,
    span: Span,
) {
    let Some((a, b)) = workspace else { return };
    let points = target_points(t);
    let outside = points.iter().find(|p| {
        p.iter()
            .zip(a.iter().zip(b))
            .any(|(x, (lo, hi))| *x < lo.min(*hi) - 1e-12 || *x > lo.max(*hi) + 1e-12)
    });
    if let Some(p) = outside {
        lw.diags.push(Diag::OutsideWorkspace {
            name: name.to_string(),
            point: show(p, "m"),
            from: show(a, "m"),
            to: show(b, "m"),
            span,
        });
    }
}
