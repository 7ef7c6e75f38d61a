//! Curl-free force fields: a `force` field is conservative only when its
//! crossed partial derivatives agree.

use imp_grammar::ast::Span;
use imp_runtime::program::{Expr as E, *};

use super::common::{Region, distance, round, show, state_at};
use crate::diag::Diag;
use crate::lower::Lowerer;
use crate::symbolic::{self, State};

/// Proves a force field curl-free: its crossed partial derivatives are
/// compared symbolically; where they do not simplify to the same tree they
/// are compared on a dense sample of the workspace.
pub(crate) fn check_curl(
    lw: &mut Lowerer<'_>,
    name: &str,
    force: &[E],
    region: &Region,
    span: Span,
) {
    let vars = [Var::X, Var::Y, Var::Z];
    let n = force.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    let mut residual: Vec<(usize, usize, E)> = Vec::new();
    for (i, j) in pairs {
        // curl component: ∂F_j/∂x_i − ∂F_i/∂x_j
        let a = symbolic::derivative(&force[j], vars[i]);
        let b = symbolic::derivative(&force[i], vars[j]);
        match (a, b) {
            (Some(a), Some(b)) => {
                let c = symbolic::simplify(E::Sub(Box::new(a), Box::new(b)));
                if c != E::Const(0.0) {
                    residual.push((i, j, c));
                }
            }
            _ => {
                // Not differentiable symbolically: finite differences on the sample.
                residual.push((i, j, E::Const(f64::NAN)));
            }
        }
    }
    if residual.is_empty() {
        return;
    }
    let per_axis = if n == 2 { 41 } else { 13 };
    // Nearest the centre first, so a uniform curl is reported at the centre.
    let center = region.center();
    let mut points = region.grid(per_axis);
    points.sort_by(|a, b| distance(a, &center).total_cmp(&distance(b, &center)));
    // The scale of the field's gradient, to tell curl from rounding.
    let mut worst: Option<(f64, Vec<f64>, usize, usize)> = None;
    let h = 1e-6 * region.diagonal().max(1e-3);
    for p in &points {
        let s = state_at(p);
        for (i, j, c) in &residual {
            let value = if c.is_nan_marker() {
                let fd = |k: usize, axis: usize| {
                    let (mut a, mut b) = (s, s);
                    a.x[axis] += h;
                    b.x[axis] -= h;
                    (symbolic::evaluate(&force[k], &a) - symbolic::evaluate(&force[k], &b))
                        / (2.0 * h)
                };
                fd(*j, *i) - fd(*i, *j)
            } else {
                symbolic::evaluate(c, &s)
            };
            let scale = gradient_scale(force, &s, h);
            if value.is_finite()
                && value.abs() > 1e-6 * scale.max(1e-9)
                && worst.as_ref().is_none_or(|w| value.abs() > w.0.abs())
            {
                worst = Some((value, p.clone(), *i, *j));
            }
        }
    }
    if let Some((value, point, i, j)) = worst {
        let axes = ["x", "y", "z"];
        lw.diags.push(Diag::Curl {
            name: name.to_string(),
            component: format!("∂F{}/∂{} − ∂F{}/∂{}", axes[j], axes[i], axes[i], axes[j]),
            curl: format!("{} N/m", round(value)),
            point: show(&point, "m"),
            span,
        });
    }
}

trait NanMarker {
    fn is_nan_marker(&self) -> bool;
}

impl NanMarker for E {
    fn is_nan_marker(&self) -> bool {
        matches!(self, E::Const(c) if c.is_nan())
    }
}

fn gradient_scale(force: &[E], s: &State, h: f64) -> f64 {
    let mut scale: f64 = 0.0;
    for f in force {
        for axis in 0..force.len() {
            let (mut a, mut b) = (*s, *s);
            a.x[axis] += h;
            b.x[axis] -= h;
            let d = (symbolic::evaluate(f, &a) - symbolic::evaluate(f, &b)) / (2.0 * h);
            if d.is_finite() {
                scale = scale.max(d.abs());
            }
        }
    }
    scale
}
