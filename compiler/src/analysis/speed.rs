//! The energy and speed bound of each phase: from rest, ½ m v² cannot exceed
//! the energy the fields release, bounded rigorously (closed forms for
//! valleys, hills and joint fields; interval branch and bound for user
//! potentials and force fields), never from samples.

use imp_runtime::program::{Expr as E, *};

use super::Lowered;
use super::common::{Region, distance, motion_speed, norm, round};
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
    // moving reference keep injecting energy: from rest, the energy bound
    // does not hold for them.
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
    let total: f64 = parts.iter().map(|p| p.1).sum();
    let m_min = endpoint.mass.iter().copied().fold(f64::INFINITY, f64::min);
    let m_max = endpoint.mass.iter().copied().fold(0.0, f64::max);
    let dominant = parts
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|p| p.0.clone());
    let by_energy = (unbounded.is_none() && total.is_finite() && m_min > 0.0)
        .then(|| (2.0 * total / m_min).sqrt());
    let by_dissipation = dissipation_bound(lowered, region, m_min, m_max);
    match (by_energy, by_dissipation) {
        (Some(v), d) if d.as_ref().is_none_or(|d| v <= d.speed) => SpeedBound {
            phase: phase.name.clone(),
            speed: Some(v),
            energy: Some(total),
            dominant,
            rule: format!(
                "energy: from rest, 1/2 m v^2 <= {} J released by the fields (m = {} kg)",
                round(total),
                round(m_min)
            ),
        },
        (_, Some(d)) => SpeedBound {
            phase: phase.name.clone(),
            speed: Some(d.speed),
            energy: (unbounded.is_none() && total.is_finite()).then_some(total),
            dominant: Some(d.dominant),
            rule: format!(
                "dissipation: from rest, |v| <= sqrt(m_max/m_min) F/lambda = {} m/s with F = {} N \
                 the largest conservative, bias and reference-damping force and lambda = {} N*s/m \
                 the smallest damping eigenvalue (d/dt 1/2 m|v|^2 <= |v| F - lambda |v|^2)",
                round(d.speed),
                round(d.force),
                round(d.lambda)
            ),
        },
        _ => SpeedBound {
            phase: phase.name.clone(),
            speed: None,
            energy: None,
            dominant: unbounded.map(|u| u.primitive.name.clone()).or(dominant),
            rule: String::new(),
        },
    }
}

/// The dissipation bound of a phase, with what it was made of.
struct Dissipation {
    /// m/s.
    speed: f64,
    /// N.
    force: f64,
    /// N·s/m.
    lambda: f64,
    /// The primitive whose force contributes most.
    dominant: String,
}

/// A speed bound from dissipation: the commanded end-point obeys
/// M dv/dt = F (eq. 12 with no interface force), and when every direction is
/// damped with smallest eigenvalue λ of the summed linear damping and the
/// remaining force is bounded by F over the workspace,
/// d/dt ½ vᵀMv ≤ |v| F − λ |v|², which is negative whenever |v| > F/λ. The
/// kinetic energy from rest therefore never exceeds ½ m_max (F/λ)², so
/// |v| ≤ √(m_max/m_min) F/λ. Dampers with a moving reference v₀ and valleys
/// whose target moves add |D v₀| to F (their damping acts on v − v₀); hills,
/// invaders included, add their peak force. Nonlinear dampers are passive
/// (proved up to this bound, by induction on time) and only help. Joint-space
/// fields exert torques the bound does not see: phases with them get none.
fn dissipation_bound(
    lowered: &[Lowered<'_>],
    region: &Region,
    m_min: f64,
    m_max: f64,
) -> Option<Dissipation> {
    if !(m_min > 0.0 && m_max.is_finite()) {
        return None;
    }
    let n = region.lo.len();
    let mut damping = nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut parts = super::force::force_parts(lowered, region);
    for l in lowered {
        match &l.primitive.field {
            Field::Posture { .. } | Field::Barrier { .. } => return None,
            Field::Damper {
                damping: d,
                reference,
            } => {
                let d = matrix(d);
                if d.nrows() != n {
                    return None;
                }
                let v0 = nalgebra::DVector::from_column_slice(reference);
                if v0.len() == n {
                    parts.push((l.primitive.name.clone(), (&d * v0).norm()));
                }
                damping += d;
            }
            Field::Valley {
                damping: Some(matrix_rows),
                target,
                ..
            } => {
                let d = matrix(matrix_rows);
                if d.nrows() != n {
                    return None;
                }
                if let Target::Moving(m) = target {
                    let speed = motion_speed(m);
                    if !speed.is_finite() {
                        return None;
                    }
                    parts.push((
                        l.primitive.name.clone(),
                        largest_eigenvalue(matrix_rows) * speed,
                    ));
                }
                damping += d;
            }
            _ => {}
        }
    }
    let lambda = damping.symmetric_eigen().eigenvalues.min();
    let force: f64 = parts.iter().map(|p| p.1).sum();
    if !(lambda > 0.0 && force.is_finite()) {
        return None;
    }
    let dominant = parts
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or_else(String::new, |p| p.0.clone());
    let speed = (m_max / m_min).sqrt() * force / lambda;
    speed.is_finite().then_some(Dissipation {
        speed,
        force,
        lambda,
        dominant,
    })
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
