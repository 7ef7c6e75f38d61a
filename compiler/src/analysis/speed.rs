//! The energy and speed bound of each phase: from rest, ½ m v² cannot exceed
//! the energy the fields release, bounded rigorously (closed forms for
//! valleys, hills and joint fields; interval branch and bound for user
//! potentials and force fields), never from samples.

use imp_runtime::program::{Expr as E, *};

use super::Lowered;
use super::common::{Region, distance, norm};
use super::definiteness::{largest_eigenvalue, matrix};
use super::reach::target_points;
use crate::prove::{self, Budget, PolyObjective};
use crate::task::RobotInfo;

/// From rest, ½ m v² cannot exceed the energy the fields can release: valleys
/// over the workspace (or up to their force bound), hills by their height,
/// user potentials by their range over the workspace, joint-space fields by
/// their range over the joints, bias forces by the work they do across the
/// workspace.
pub(crate) fn speed_bound(
    phase: &Phase,
    lowered: &[Lowered<'_>],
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
            Field::Potential { potential, .. } => potential_range(potential, region),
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

/// Boxes the branch and bound may enclose per bound.
const ENERGY_BUDGET: Budget = Budget { boxes: 4_000 };

/// A rigorous upper bound of max − min of a user potential over the region,
/// J (interval branch and bound; +∞ where it cannot be bounded).
fn potential_range(potential: &E, region: &Region) -> f64 {
    let b = prove::restrict(
        prove::state_box(&region.lo, &region.hi, &[], &[]),
        &[potential],
    );
    let upper = |e: &E| -> f64 {
        let Ok(f) = PolyObjective::new(e) else {
            return f64::INFINITY;
        };
        let m = prove::maximize(&f, &b, 1e-3 * region.diagonal().max(1e-3), ENERGY_BUDGET);
        m.upper.max(m.lower)
    };
    let max = upper(potential);
    let neg_min = upper(&E::Neg(Box::new(potential.clone())));
    let range = max + neg_min;
    if range.is_nan() {
        f64::INFINITY
    } else {
        range.max(0.0)
    }
}

/// A rigorous upper bound of the energy a curl-free force field can release
/// in the region, J: |U(p) − U(q)| = |∫ F · dl| ≤ max |F| · |p − q| along the
/// straight segment, so at most the largest |F| over the box times its diagonal.
fn field_energy_range(force: &[E], region: &Region) -> f64 {
    super::force::max_force(force, region) * region.diagonal()
}
