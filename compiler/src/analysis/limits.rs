//! Limits: targets outside the declared `workspace` (lowering reads the
//! `limit` and `workspace` statements into the program's `Limits`).

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::Sink;
use super::common::vector;
use super::reach::target_points;
use crate::diag::Diag;

/// A target outside the declared workspace: the speed bound, the traps and
/// the curl checks all assume the task stays in it.
pub(crate) fn check_in_workspace(
    lw: &mut Sink,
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
            point: vector(p, "m"),
            from: vector(a, "m"),
            to: vector(b, "m"),
            span,
        });
    }
}
