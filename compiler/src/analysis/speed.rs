//! The energy and speed bound of each phase: from rest, ½ m v² cannot exceed
//! the energy the fields release.

use imp_runtime::program::{Expr as E, *};

use super::common::{Region, distance, norm, state_at};
use super::definiteness::{largest_eigenvalue, matrix};
use super::reach::target_points;
use crate::lower::{Lowered, RobotInfo};
use crate::symbolic;

/// From rest, ½ m v² cannot exceed the energy the fields can release: valleys
/// over the workspace (or up to their force bound), hills by their height,
/// user potentials by their range over the workspace, joint-space fields by
/// their range over the joints, bias forces by the work they do across the
/// workspace.
pub(crate) fn speed_bound(
    phase: &Phase,
    lowered: &[Lowered],
    region: &Region,
    info: &RobotInfo,
    endpoint: &Endpoint,
) -> SpeedBound {
    let corners = region.corners();
    let mut parts: Vec<(String, f64)> = Vec::new();
    for l in lowered {
        let name = l.primitive.name.clone();
        let energy = match &l.primitive.field {
            Field::Valley {
                target,
                stiffness,
                bound,
                ..
            } => {
                let targets = target_points(target);
                match bound {
                    None => {
                        let k = matrix(stiffness);
                        let mut worst: f64 = 0.0;
                        for t in &targets {
                            for c in &corners {
                                let e = nalgebra::DVector::from_iterator(
                                    c.len(),
                                    c.iter().zip(t).map(|(a, b)| a - b),
                                );
                                worst = worst.max(0.5 * (e.transpose() * &k * &e)[(0, 0)]);
                            }
                        }
                        worst
                    }
                    Some(b) => {
                        let k = largest_eigenvalue(stiffness);
                        let d = targets
                            .iter()
                            .flat_map(|t| corners.iter().map(move |c| distance(c, t)))
                            .fold(0.0, f64::max);
                        if k * d <= *b {
                            0.5 * k * d * d
                        } else {
                            b * d - b * b / (2.0 * k)
                        }
                    }
                }
            }
            Field::Hill { height, .. } => *height,
            Field::Potential { potential, .. } => {
                let per_axis = if region.lo.len() == 2 { 41 } else { 13 };
                let values: Vec<f64> = region
                    .grid(per_axis)
                    .iter()
                    .map(|p| symbolic::evaluate(potential, &state_at(p)))
                    .filter(|u| u.is_finite())
                    .collect();
                let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let min = values.iter().copied().fold(f64::INFINITY, f64::min);
                if values.is_empty() { 0.0 } else { max - min }
            }
            Field::ForceField { force } => field_energy_range(force, region),
            Field::Bias { force } => norm(force) * region.diagonal(),
            Field::Posture { q, stiffness, .. } => q
                .iter()
                .enumerate()
                .map(|(i, q0)| {
                    let (lo, hi) = info.ranges.get(i).copied().flatten().unwrap_or(
                        if info.prismatic.get(i) == Some(&true) {
                            (0.0, info.reach.1)
                        } else {
                            (q0 - std::f64::consts::PI, q0 + std::f64::consts::PI)
                        },
                    );
                    let dq = (q0 - lo).abs().max((hi - q0).abs());
                    0.5 * stiffness.get(i).copied().unwrap_or(0.0) * dq * dq
                })
                .sum(),
            Field::Barrier { joints, height, .. } => height * joints.len() as f64,
            Field::Damper { .. } | Field::NonlinearDamper { .. } => 0.0,
        };
        if energy > 0.0 {
            parts.push((name, energy));
        }
    }
    // A moving target, a hill carried by an invader and a damper with a
    // moving reference keep injecting energy: from rest, nothing bounds the
    // speed they can build up.
    let unbounded = lowered.iter().find(|l| match &l.primitive.field {
        Field::Valley { target, .. } => matches!(target, Target::Moving(_)),
        Field::Hill { shape, .. } => matches!(
            shape,
            Shape::Point {
                center: Anchor::Invader(_)
            } | Shape::Sphere {
                center: Anchor::Invader(_),
                ..
            }
        ),
        Field::Damper { reference, .. } => norm(reference) > 0.0,
        _ => false,
    });
    if let Some(source) = unbounded {
        return SpeedBound {
            phase: phase.name.clone(),
            speed: None,
            energy: None,
            dominant: Some(source.primitive.name.clone()),
        };
    }
    let total: f64 = parts.iter().map(|p| p.1).sum();
    let mass = endpoint.mass.iter().copied().fold(f64::INFINITY, f64::min);
    let dominant = parts
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|p| p.0.clone());
    SpeedBound {
        phase: phase.name.clone(),
        speed: (total.is_finite() && mass > 0.0).then(|| (2.0 * total / mass).sqrt()),
        energy: total.is_finite().then_some(total),
        dominant,
    }
}

/// The range of the potential of a curl-free force field over the region:
/// U(p) = −∫ F · dl along the straight line from the region's centre.
fn field_energy_range(force: &[E], region: &Region) -> f64 {
    let c = region.center();
    let per_axis = if c.len() == 2 { 21 } else { 9 };
    let mut min: f64 = 0.0;
    let mut max: f64 = 0.0;
    for p in region.grid(per_axis) {
        let steps = 32;
        let mut u = 0.0;
        for k in 0..steps {
            // Midpoint rule along the segment.
            let t = (k as f64 + 0.5) / steps as f64;
            let x: Vec<f64> = c.iter().zip(&p).map(|(a, b)| a + t * (b - a)).collect();
            let s = state_at(&x);
            let dl: Vec<f64> = c
                .iter()
                .zip(&p)
                .map(|(a, b)| (b - a) / steps as f64)
                .collect();
            u -= force
                .iter()
                .zip(&dl)
                .map(|(f, d)| symbolic::evaluate(f, &s) * d)
                .sum::<f64>();
        }
        if u.is_finite() {
            min = min.min(u);
            max = max.max(u);
        }
    }
    max - min
}
