//! Static equilibrium and traps (Hogan, Fig. 3c): where the summed field
//! holds the end-point at rest near each valley's target, and whether the
//! workspace holds another local minimum where it could be trapped.
//!
//! The fields are the runtime's own (`imp_runtime::field::FieldSet`), so the
//! compiler and the simulator agree on the physics by construction. The
//! search follows the static force (the negative gradient of the summed
//! potential, plus any constant forces) from each start until it stops.

use imp_runtime::field::{FieldSet, FieldState};
use imp_runtime::program::{Anchor, Field, Phase, Shape, Target, World};
use nalgebra::Vector3;

/// A rest point found by the search.
#[derive(Clone, Debug, PartialEq)]
pub struct RestPoint {
    pub x: Vec<f64>,
}

/// The result for one phase.
#[derive(Clone, Debug, Default)]
pub struct Equilibria {
    /// For each fixed valley target: (valley, target, rest point found from it).
    pub near_targets: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// Rest points farther than `separation` from every target's rest point.
    pub traps: Vec<Vec<f64>>,
}

/// Budget of field evaluations (one primitive's force at one point) for one
/// descent from each start of the trap search, and for the searches from the
/// targets together, so that compiling a task with thousands of primitives
/// stays fast.
const EVALUATION_BUDGET: usize = 4_000_000;

/// The fewest steps a descent from a target is given; a phase so large that
/// the budget cannot give every target this many searches from fewer targets.
const MIN_STEPS_NEAR: usize = 50;

/// The fewest steps a descent of the trap search is given; a phase so large
/// that the budget cannot give every start this many searches from a coarser
/// grid of starts (down to one, the middle of the box, and then none).
const MIN_STEPS_TRAP: usize = 20;

/// At most this many distinct valley targets are searched from, per phase.
const MAX_TARGETS: usize = 32;

/// Finds the equilibria of a phase over the box `lo`–`hi`. `None` when the
/// phase has no fixed valley or its fields cannot be built.
pub fn equilibria(
    phase: &Phase,
    world: &World,
    space: usize,
    lo: &[f64],
    hi: &[f64],
    separation: f64,
) -> Option<Equilibria> {
    let invaders: Vec<String> = world.invaders.iter().map(|i| i.name.clone()).collect();
    // The static picture: cartesian fields only, without hills carried by
    // invaders (they pass through) and without moving targets.
    let mut static_phase = phase.clone();
    static_phase.primitives.retain(|p| match &p.field {
        Field::Posture { .. } | Field::Barrier { .. } => false,
        Field::Valley { target, .. } => matches!(target, Target::Fixed(_)),
        Field::Hill { shape, .. } => !matches!(
            shape,
            Shape::Point {
                center: Anchor::Invader(_)
            } | Shape::Sphere {
                center: Anchor::Invader(_),
                ..
            }
        ),
        // At rest a damper with no reference velocity exerts D (0 − 0), exactly
        // zero: leaving it out changes no sum by a bit and saves its evaluation.
        Field::Damper { reference, .. } => reference.iter().any(|r| *r != 0.0),
        _ => true,
    });
    let fields = FieldSet::new(&static_phase, &invaders, &[]).ok()?;
    // Invaders at their starting points; the static picture is at t = 0.
    let invader_positions: Vec<Vector3<f64>> = world
        .invaders
        .iter()
        .map(|i| imp_runtime::field::MovingPoint::new(&i.motion).at(0.0).0)
        .collect();
    let targets: Vec<(String, Vec<f64>)> = phase
        .primitives
        .iter()
        .filter_map(|p| match &p.field {
            Field::Valley {
                target: Target::Fixed(x),
                ..
            } => Some((p.name.clone(), x.clone())),
            _ => None,
        })
        .collect();
    if targets.is_empty() {
        return None;
    }
    // The stiffest valley sets the step: x += F / k is a Newton step for it.
    let k = phase
        .primitives
        .iter()
        .filter_map(|p| match &p.field {
            Field::Valley { stiffness, .. } => Some(
                (0..stiffness.len())
                    .map(|i| stiffness[i][i])
                    .fold(0.0, f64::max),
            ),
            _ => None,
        })
        .fold(0.0, f64::max)
        .max(1e-9);
    let size = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| (b - a).abs())
        .fold(0.0, f64::max)
        .max(1e-3);
    let force = |x: &[f64]| -> Vector3<f64> {
        let mut p = Vector3::zeros();
        for (d, v) in p.iter_mut().zip(x) {
            *d = *v;
        }
        let s = FieldState {
            phase_time: 0.0,
            x: p,
            v: Vector3::zeros(),
            invaders: &invader_positions,
        };
        fields.task_force(&s)
    };
    // The budget counts every primitive of the phase, though the static
    // picture evaluates fewer: a bound on the work, with the same steps as
    // when every primitive was evaluated.
    let n_fields = phase.primitives.len().max(1);
    // Steepest descent with an adaptive step: the step grows while the force
    // keeps its direction and halves when it reverses (an overshoot), so a
    // stiff hill next to a soft valley neither stalls nor oscillates.
    let descend = |start: &[f64], steps: usize| -> Option<Vec<f64>> {
        let mut x = start.to_vec();
        let mut alpha = 1.0 / k;
        let mut previous: Option<Vector3<f64>> = None;
        let cap = size / 20.0;
        for _ in 0..steps {
            let f = force(&x);
            if let Some(p) = previous {
                if p.dot(&f) < 0.0 {
                    alpha *= 0.5;
                } else {
                    alpha = (alpha * 1.2).min(1e3 / k);
                }
            }
            previous = Some(f);
            let mut step: Vec<f64> = (0..space).map(|i| alpha * f[i]).collect();
            let length = step.iter().map(|s| s * s).sum::<f64>().sqrt();
            if length > cap {
                step.iter_mut().for_each(|s| *s *= cap / length);
            }
            for (xi, si) in x.iter_mut().zip(&step) {
                *xi += si;
            }
            if !x.iter().all(|v| v.is_finite()) {
                return None;
            }
            if length < 1e-10 * size {
                return Some(x);
            }
        }
        // Not settled: no rest point found from here.
        None
    };
    let mut result = Equilibria::default();
    // Valleys sharing a target share its rest point; the search from each
    // distinct target shares the evaluation budget.
    let mut distinct: Vec<(String, Vec<f64>)> = Vec::new();
    for (name, target) in &targets {
        if !distinct.iter().any(|(_, t)| t == target) {
            distinct.push((name.clone(), target.clone()));
        }
    }
    // A phase too large for every target to get `MIN_STEPS_NEAR` steps within
    // the budget is searched from fewer targets (at least one), so that the
    // cost stays linear in the number of primitives.
    let affordable = (EVALUATION_BUDGET / (MIN_STEPS_NEAR * n_fields)).max(1);
    distinct.truncate(MAX_TARGETS.min(affordable));
    let steps_near =
        (EVALUATION_BUDGET / (distinct.len().max(1) * n_fields)).clamp(MIN_STEPS_NEAR, 2_000);
    for (name, target) in &distinct {
        if let Some(rest) = descend(target, steps_near) {
            result
                .near_targets
                .push((name.clone(), target.clone(), rest));
        }
    }
    // Trap search from a grid of starts, within the evaluation budget: a phase
    // too large for every start to get `MIN_STEPS_TRAP` steps is searched from
    // a coarser grid, and a phase too large for even one start not at all.
    let mut per_axis: usize = if space == 2 { 9 } else { 5 };
    let affordable = EVALUATION_BUDGET / (MIN_STEPS_TRAP * n_fields);
    while per_axis > 0 && per_axis.pow(space as u32) > affordable {
        per_axis -= 1;
    }
    let starts = per_axis.pow(space as u32);
    let steps = (EVALUATION_BUDGET / (starts.max(1) * n_fields)).clamp(MIN_STEPS_TRAP, 2_000);
    let known: Vec<Vec<f64>> = result.near_targets.iter().map(|t| t.2.clone()).collect();
    for i in 0..starts {
        let mut k_index = i;
        let start: Vec<f64> = (0..space)
            .map(|axis| {
                let step = k_index % per_axis;
                k_index /= per_axis;
                lo[axis] + (hi[axis] - lo[axis]) * (step as f64 + 0.5) / per_axis as f64
            })
            .collect();
        let Some(rest) = descend(&start, steps) else {
            continue;
        };
        // A saddle attracts only starts exactly on its stable line: nudged
        // off it, the search runs away. A minimum pulls every nudge back.
        let nudge = 1e-3 * size;
        let is_minimum = (0..2 * space).all(|d| {
            let mut p = rest.clone();
            p[d / 2] += if d % 2 == 0 { nudge } else { -nudge };
            descend(&p, steps).is_some_and(|back| distance(&back, &rest) <= separation)
        });
        if !is_minimum {
            continue;
        }
        let inside = rest
            .iter()
            .zip(lo.iter().zip(hi))
            .all(|(x, (a, b))| *x >= a.min(*b) - 1e-9 && *x <= a.max(*b) + 1e-9);
        let far = |p: &Vec<f64>| distance(p, &rest) > separation;
        if inside && known.iter().all(far) && result.traps.iter().all(far) {
            result.traps.push(rest);
        }
    }
    Some(result)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}
