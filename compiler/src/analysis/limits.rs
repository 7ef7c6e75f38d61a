//! Limits: targets outside the declared `workspace`, a workspace with no
//! extent, a start outside it (lowering reads the `limit` and `workspace`
//! statements into the program's `Limits`).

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
    let outside = match t {
        // A spline's curve, enclosed: how far it gets beyond the box, at most the
        // farthest any control point of a piece gets (the excess over a box is
        // convex), refined to a point of the curve.
        Target::Moving(Motion {
            path: Path::Spline { points },
            ..
        }) => {
            let n = a.len().min(b.len());
            let beyond = |q: &nalgebra::Vector3<f64>| {
                (0..n)
                    .map(|k| (a[k].min(b[k]) - q[k]).max(q[k] - a[k].max(b[k])))
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            let (excess, at) = super::reach::spline_max(points, &beyond, &|piece| {
                piece.iter().map(beyond).fold(f64::NEG_INFINITY, f64::max)
            });
            // The bound is at most 1e-12 m above the curve's largest excess; a
            // written point is allowed 1e-12 m too.
            (excess > 2e-12).then(|| at.as_slice()[..n].to_vec())
        }
        _ => target_points(t).into_iter().find(|p| {
            p.iter()
                .zip(a.iter().zip(b))
                .any(|(x, (lo, hi))| *x < lo.min(*hi) - 1e-12 || *x > lo.max(*hi) + 1e-12)
        }),
    };
    if let Some(p) = outside {
        lw.diags.push(Diag::OutsideWorkspace {
            name: name.to_string(),
            point: vector(&p, "m"),
            from: vector(a, "m"),
            to: vector(b, "m"),
            span,
        });
    }
}

/// E0551 for a declared workspace with no extent along an axis: no motion
/// fits in it, and every proof over it would be about a point.
pub(crate) fn check_extent(
    lw: &mut Sink,
    workspace: &Option<(Vec<f64>, Vec<f64>)>,
    span: Span,
) -> bool {
    let Some((a, b)) = workspace else {
        return true;
    };
    let flat = a.iter().zip(b).position(|(lo, hi)| lo == hi);
    if let Some(k) = flat {
        lw.diags.push(Diag::FlatWorkspace {
            from: vector(a, "m"),
            to: vector(b, "m"),
            axis: ["x", "y", "z"].get(k).copied().unwrap_or("z"),
            span,
        });
        return false;
    }
    true
}

/// W0540 for a world whose start (`x0`, m) is outside the declared
/// workspace: the proofs over the workspace do not cover that run.
pub(crate) fn check_start(
    lw: &mut Sink,
    x0: &[f64],
    workspace: &Option<(Vec<f64>, Vec<f64>)>,
    span: Span,
) {
    let Some((a, b)) = workspace else { return };
    let outside = x0
        .iter()
        .zip(a.iter().zip(b))
        .any(|(x, (lo, hi))| *x < lo.min(*hi) - 1e-9 || *x > lo.max(*hi) + 1e-9);
    if outside {
        lw.diags.push(Diag::StartOutsideWorkspace {
            point: vector(x0, "m"),
            from: vector(a, "m"),
            to: vector(b, "m"),
            span,
        });
    }
}
