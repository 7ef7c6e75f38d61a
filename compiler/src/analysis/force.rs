//! `limit force F`: the summed elastic field force of each phase is proved to
//! stay within F at every point of the workspace, or the task is refused.

use imp_grammar::ast::Span;
use imp_runtime::program::{Expr as E, *};

use super::Lowered;
use super::common::{Region, apart, distance, hill_peak_force, norm, round};
use super::definiteness::largest_eigenvalue;
use super::reach::target_points;
use crate::diag::Diag;
use crate::prove::{self, Budget, Objective, PolyObjective};

/// Boxes the branch and bound may enclose per user field.
const FORCE_BUDGET: Budget = Budget { boxes: 4_000 };

/// A rigorous upper bound of |F(x)| over the region for a force given per
/// component, N (+∞ where it cannot be bounded).
pub(crate) fn max_force(force: &[E], region: &Region) -> f64 {
    let squares = force
        .iter()
        .map(|f| E::Pow(Box::new(f.clone()), 2.0))
        .reduce(|a, b| E::Add(Box::new(a), Box::new(b)));
    let Some(squares) = squares else { return 0.0 };
    let norm = E::Call(Func::Sqrt, vec![squares]);
    let b = prove::restrict(prove::state_box(&region.lo, &region.hi, &[], &[]), &[&norm]);
    let Ok(f) = PolyObjective::new(&norm) else {
        return f64::INFINITY;
    };
    let centre = f.at(&b.map(|i| i.mid())).abs();
    let scale = if centre.is_finite() && centre > 0.0 {
        centre
    } else {
        1.0
    };
    let m = prove::maximize(&f, &b, 1e-3 * scale, FORCE_BUDGET);
    let upper = m.upper.max(m.lower);
    if upper.is_nan() { f64::INFINITY } else { upper }
}

/// The largest elastic force each primitive of a phase can exert anywhere in
/// the region, N: a valley its `bound`, or its largest stiffness eigenvalue
/// times the farthest distance from its target; a hill its peak force; a
/// potential or force field the interval bound of |F|; a bias force its size.
/// Dampers (velocity-dependent) and joint-space fields (torques) are not
/// end-point field forces and contribute nothing.
pub(crate) fn force_parts(lowered: &[Lowered<'_>], region: &Region) -> Vec<(String, f64)> {
    let corners = region.corners();
    lowered
        .iter()
        .map(|l| {
            (
                l.primitive.name.clone(),
                primitive_force(&l.primitive.field, region, &corners),
            )
        })
        .filter(|p| p.1 > 0.0)
        .collect()
}

/// The largest elastic force one field can exert anywhere in the region, N
/// (see [`force_parts`]); `corners` are the region's.
pub(crate) fn primitive_force(field: &Field, region: &Region, corners: &[Vec<f64>]) -> f64 {
    match field {
        Field::Valley {
            target,
            stiffness,
            bound,
            ..
        } => {
            let d = corners
                .iter()
                .map(|c| farthest(target, c))
                .fold(0.0, f64::max);
            let linear = largest_eigenvalue(stiffness) * d;
            bound.map_or(linear, |b| b.min(linear))
        }
        Field::Hill {
            shape,
            height,
            radius,
        } => hill_peak_force(shape, *height, *radius),
        Field::Potential { force, .. } | Field::ForceField { force } => max_force(force, region),
        Field::Bias { force } => norm(force),
        _ => 0.0,
    }
}

/// The farthest a valley's target gets from a point, m: a fixed target's
/// distance, a line's or polyline's farthest vertex (distance to a point is
/// convex along a segment), a circle's centre distance plus its radius.
pub(crate) fn farthest(target: &Target, c: &[f64]) -> f64 {
    match target {
        Target::Moving(m) => match &m.path {
            Path::Circle { center, radius } => distance(c, center) + radius,
            _ => target_points(target)
                .iter()
                .map(|t| distance(c, t))
                .fold(0.0, f64::max),
        },
        Target::Fixed(t) => distance(c, t),
    }
}

/// E0530 when the summed bound of a phase's field forces exceeds the limit:
/// |Σ Fᵢ| ≤ Σ max |Fᵢ|, so a sum within the limit is a proof.
pub(crate) fn check_force_limit(
    diags: &mut Vec<Diag>,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    region: &Region,
    limit: f64,
    limit_span: Span,
) {
    let parts = force_parts(lowered, region);
    let total: f64 = parts.iter().map(|p| p.1).sum();
    if total <= limit * (1.0 + 1e-9) {
        return;
    }
    let Some((name, most)) = parts.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return;
    };
    let span = lowered
        .iter()
        .find(|l| &l.primitive.name == name)
        .map_or(limit_span, |l| l.head);
    let (bound, limit) = apart(total, limit);
    diags.push(Diag::ForceLimit {
        phase: phase.name.clone(),
        bound,
        limit,
        dominant: name.clone(),
        contribution: round(*most),
        span,
        limit_span,
    });
}
