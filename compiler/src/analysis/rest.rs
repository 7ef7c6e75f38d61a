//! Rest points: hills that shift a valley's rest point beyond its tolerance,
//! and traps (Fig. 3c).

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::common::{Region, distance, vector};
use super::{Lowered, Sink};
use crate::diag::Diag;

/// Warns when hills shift a valley's rest point by more than its position
/// tolerance, and when the workspace holds another rest point where the
/// end-point can be trapped (Fig. 3c). Returns whether the search ran (a
/// phase with no valley has no rest point to look for).
pub(crate) fn rest_points(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    world: &World,
    space: usize,
    region: &Region,
) -> bool {
    let tolerance = |name: &str| {
        lowered
            .iter()
            .find(|l| l.primitive.name == name)
            .and_then(|l| l.tolerance.as_ref())
            .map(|(_, x)| x.iter().copied().fold(0.0, f64::max))
    };
    let separation = lowered
        .iter()
        .filter_map(|l| l.tolerance.as_ref())
        .map(|(_, x)| 2.0 * x.iter().copied().fold(0.0, f64::max))
        .fold(0.01 * region.diagonal(), f64::max);
    let Some(found) =
        crate::equilibrium::equilibria(phase, world, space, &region.lo, &region.hi, separation)
    else {
        return false;
    };
    let head = |name: &str| {
        lowered
            .iter()
            .find(|l| l.primitive.name == name)
            .map_or(Span::default(), |l| l.head)
    };
    for (name, target, rest) in &found.near_targets {
        let shift = distance(target, rest);
        if let Some(tol) = tolerance(name)
            && shift > tol
        {
            lw.diags.push(Diag::ShiftedRest {
                name: name.clone(),
                phase: phase.name.clone(),
                shift: crate::number::quantity(shift, "m"),
                tolerance: crate::number::quantity(tol, "m"),
                rest: vector(rest, "m"),
                span: head(name),
            });
        }
    }
    // With free directions (issue 13 §1) the valleys rest on a line or a
    // plane, not at a point: a rest point where the valleys themselves pull
    // with (numerically) no force is on that floor, not a trap, since a trap
    // is where a hill's push balances a valley's pull (at least k times the
    // search's separation).
    let pull = |x: &[f64]| -> (f64, f64) {
        let mut force = vec![0.0; space];
        let mut scale = 0.0f64;
        for l in lowered {
            if let Field::Valley {
                target: Target::Fixed(x0),
                stiffness,
                ..
            } = &l.primitive.field
            {
                for (i, row) in stiffness.iter().enumerate().take(space) {
                    for (j, k) in row.iter().enumerate().take(space) {
                        force[i] -= k * (x[j] - x0.get(j).copied().unwrap_or(0.0));
                        scale = scale.max(k.abs());
                    }
                }
            }
        }
        (force.iter().map(|f| f * f).sum::<f64>().sqrt(), scale)
    };
    let on_floor = |x: &[f64]| {
        let (f, k) = pull(x);
        f <= 1e-6 * k * region.diagonal()
    };
    if let Some(trap) = found.traps.iter().find(|t| !on_floor(t)) {
        let first_valley = found
            .near_targets
            .first()
            .map_or_else(String::new, |t| t.0.clone());
        lw.diags.push(Diag::Trap {
            phase: phase.name.clone(),
            point: vector(trap, "m"),
            span: head(&first_valley),
        });
    }
    true
}
