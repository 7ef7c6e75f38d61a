//! The energy and speed bound of each phase: ½ m v² cannot exceed the
//! energy the fields release plus the kinetic energy at the start, bounded
//! rigorously (closed forms for valleys, hills and joint fields; interval
//! branch and bound for user potentials and force fields), never from
//! samples. A bound holds either for any start at rest in the workspace, or,
//! for the first phase of a world that declares its start, for that start.

use imp_runtime::field::{FieldSet, FieldState, TaskField};
use imp_runtime::program::{Expr as E, *};
use nalgebra::Vector3;

use super::Lowered;
use super::common::{Region, distance, motion_speed, norm, round};
use super::definiteness::{largest_eigenvalue, matrix};
use super::reach::target_points;
use crate::prove::{self, Budget, PolyObjective};
use crate::task::RobotInfo;

/// The state a world declares the run to start from, as the controller's
/// model of the arm sees it.
pub(crate) struct Start {
    /// End-point position X₀, m, and velocity V₀ = J q̇₀, m/s, world frame.
    x: Vector3<f64>,
    v: Vector3<f64>,
    /// Joint positions (rad or m) and the arm's joint limits.
    q: Vec<f64>,
    joint_limits: Vec<(f64, f64)>,
    /// The world's invaders, by name, at their positions at t = 0, m.
    invader_names: Vec<String>,
    invaders: Vec<Vector3<f64>>,
}

/// The declared start of `world` (`None` when the world declares none, when
/// a model error in lengths puts the real end-point elsewhere than the
/// controller's model says, or when the world's white noise keeps injecting
/// energy without bound: a bound tight to the start would then only measure
/// the noise).
pub(crate) fn start_state(info: &RobotInfo, world: &World, declared: bool) -> Option<Start> {
    if !declared || world.model_error.length != 0.0 || world.noise.is_some() {
        return None;
    }
    let nominal = imp_runtime::world::Scaling {
        mass: 0.0,
        length: 0.0,
        friction: 0.0,
    };
    let arm = imp_runtime::world::build_arm(&info.spec, nominal, 0.0, info.urdf.as_deref()).ok()?;
    let mut ws = imp_runtime::robot::Workspace::new(&arm.chain);
    let tip = imp_runtime::robot::forward_kinematics(&arm.chain, &mut ws, &world.start_q).ok()?;
    let x = arm.base + tip.translation.vector;
    let j = imp_runtime::robot::jacobian(&arm.chain, &mut ws, &world.start_q).ok()?;
    let qd = nalgebra::DVector::from_column_slice(&world.start_qd);
    if qd.len() != j.ncols() {
        return None;
    }
    let v: Vector3<f64> = j.fixed_rows::<3>(0) * qd;
    (x.iter().chain(v.iter()).all(|c| c.is_finite())).then(|| Start {
        x,
        v,
        q: world.start_q.clone(),
        joint_limits: arm.limits.clone(),
        invader_names: world.invaders.iter().map(|i| i.name.clone()).collect(),
        invaders: world
            .invaders
            .iter()
            .map(|i| imp_runtime::field::MovingPoint::new(&i.motion).at(0.0).0)
            .collect(),
    })
}

/// One candidate bound: its speed, the energy it rests on, the primitive
/// that contributes most, and its rule for `--explain`.
struct Candidate {
    speed: f64,
    energy: Option<f64>,
    dominant: Option<String>,
    rule: String,
}

/// ½ m v² cannot exceed the energy the fields can release plus the start's
/// kinetic energy. For any start at rest in the workspace the fields release
/// at most: valleys over the workspace (or up to their force bound), hills
/// their height, user potentials their range over the workspace, joint-space
/// fields their range over the joints, bias forces the work they do across
/// the workspace. From a declared start X₀ (the first phase of a world that
/// declares one, `start`) they release at most U(X₀) − min U: each valley,
/// hill and joint field its potential at the start (their minimum is zero),
/// a user potential its value there less a rigorous lower bound of its
/// minimum, a force field or bias force its largest force times the farthest
/// the end-point can get from X₀ in the workspace. The smallest of these
/// bounds and of the dissipation bound is the phase's bound, and its rule
/// says which held and for which start.
pub(crate) fn speed_bound(
    phase: &Phase,
    lowered: &[Lowered<'_>],
    region: &Region,
    info: &RobotInfo,
    endpoint: &Endpoint,
    start: Option<&Start>,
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
    let dominant = |parts: &[(String, f64)]| {
        parts
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|p| p.0.clone())
    };
    // A declared start outside the workspace is not one the bounds over the
    // workspace cover.
    let start = start.filter(|s| {
        (0..region.lo.len()).all(|k| s.x[k] >= region.lo[k] - 1e-9 && s.x[k] <= region.hi[k] + 1e-9)
    });
    // The start's kinetic energy, ½ V₀ᵀ M V₀ ≤ ½ m_max |V₀|², and |V₀|.
    let n = region.lo.len();
    let v0 = start.map_or(0.0, |s| s.v.rows(0, n).norm());
    let kinetic = 0.5 * m_max * v0 * v0;
    let whom = if v0 > 0.0 {
        format!(
            "for any start in the workspace at the declared start's speed |v0| = {} m/s",
            round(v0)
        )
    } else {
        "for any start at rest in the workspace".to_string()
    };
    let mut candidates: Vec<Candidate> = Vec::new();
    if unbounded.is_none() && total.is_finite() && m_min > 0.0 {
        let e = total + kinetic;
        candidates.push(Candidate {
            speed: (2.0 * e / m_min).sqrt(),
            energy: Some(e),
            dominant: dominant(&parts),
            rule: format!(
                "energy, {whom}: 1/2 m v^2 <= {} J released by the fields{} (m = {} kg)",
                round(total),
                if kinetic > 0.0 {
                    format!(" + {} J at the start", round(kinetic))
                } else {
                    String::new()
                },
                round(m_min)
            ),
        });
        if let Some(s) = start
            && let Some(from_start) = start_energy(phase, region, s)
        {
            let released: f64 = from_start.iter().map(|p| p.1).sum();
            let e = released + kinetic;
            if e.is_finite() {
                candidates.push(Candidate {
                    speed: (2.0 * e / m_min).sqrt(),
                    energy: Some(e),
                    dominant: dominant(&from_start),
                    rule: format!(
                        "energy, for the declared start x0 = {} m{}: 1/2 m v^2 <= U(x0) - min U{} = {} J (m = {} kg)",
                        // Rounding leaves a coordinate of 1e-16 m as it is.
                        super::common::show(
                            &s.x.as_slice()[..n]
                                .iter()
                                .map(|c| if c.abs() < 1e-12 { 0.0 } else { *c })
                                .collect::<Vec<_>>(),
                            ""
                        ),
                        if v0 > 0.0 {
                            format!(" with |v0| = {} m/s", round(v0))
                        } else {
                            " at rest".to_string()
                        },
                        if v0 > 0.0 { " + 1/2 m_max |v0|^2" } else { "" },
                        round(e),
                        round(m_min)
                    ),
                });
            }
        }
    }
    if let Some(d) = dissipation_bound(lowered, region, m_min, m_max) {
        // KE never exceeds max(KE₀, ½ m_max (F/λ)²).
        let speed = d.speed.max((m_max / m_min).sqrt() * v0);
        candidates.push(Candidate {
            speed,
            energy: (unbounded.is_none() && total.is_finite()).then_some(total + kinetic),
            dominant: Some(d.dominant),
            rule: format!(
                "dissipation, {whom}: |v| <= sqrt(m_max/m_min) max(|v0|, F/lambda) = {} m/s with F = {} N \
                 the largest conservative, bias and reference-damping force and lambda = {} N*s/m \
                 the smallest damping eigenvalue (d/dt 1/2 m|v|^2 <= |v| F - lambda |v|^2)",
                round(speed),
                round(d.force),
                round(d.lambda)
            ),
        });
    }
    match candidates
        .into_iter()
        .filter(|c| c.speed.is_finite())
        .min_by(|a, b| a.speed.total_cmp(&b.speed))
    {
        Some(c) => SpeedBound {
            phase: phase.name.clone(),
            speed: Some(c.speed),
            energy: c.energy,
            dominant: c.dominant,
            rule: c.rule,
        },
        None => SpeedBound {
            phase: phase.name.clone(),
            speed: None,
            energy: None,
            dominant: unbounded
                .map(|u| u.primitive.name.clone())
                .or(dominant(&parts)),
            rule: String::new(),
        },
    }
}

/// What each primitive of a phase can release from the start X₀, J (see
/// [`speed_bound`]); `None` where the runtime's fields cannot be built.
fn start_energy(phase: &Phase, region: &Region, start: &Start) -> Option<Vec<(String, f64)>> {
    let fields = FieldSet::new(phase, &start.invader_names, &start.joint_limits).ok()?;
    let state = FieldState {
        phase_time: 0.0,
        x: start.x,
        v: start.v,
        invaders: &start.invaders,
    };
    let n = region.lo.len();
    let x0 = &start.x.as_slice()[..n];
    let farthest = region
        .corners()
        .iter()
        .map(|c| distance(c, x0))
        .fold(0.0, f64::max);
    let mut parts = Vec::new();
    for (name, field) in &fields.task {
        let primitive = phase.primitives.iter().find(|p| &p.name == name)?;
        let energy = match (&primitive.field, field) {
            (Field::Potential { potential, .. }, TaskField::Potential(f)) => {
                f.potential(&state) + potential_extremes(potential, region).1
            }
            (Field::ForceField { force }, _) => super::force::max_force(force, region) * farthest,
            (Field::Bias { force }, _) => norm(force) * farthest,
            (Field::Valley { .. } | Field::Hill { .. }, f) => f.potential(&state).max(0.0),
            _ => 0.0,
        };
        if energy > 0.0 {
            parts.push((name.clone(), energy));
        }
    }
    for (name, field) in &fields.joint {
        let energy = field.potential(&start.q);
        if energy > 0.0 {
            parts.push((name.clone(), energy));
        }
    }
    parts.iter().all(|p| p.1.is_finite()).then_some(parts)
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
    let (max, neg_min) = potential_extremes(potential, region);
    let range = max + neg_min;
    if range.is_nan() {
        f64::INFINITY
    } else {
        range.max(0.0)
    }
}

/// Rigorous upper bounds of max U and of −min U over the region, J (+∞ where
/// they cannot be bounded).
fn potential_extremes(potential: &E, region: &Region) -> (f64, f64) {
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
    let nan_to_infinity = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    (
        nan_to_infinity(upper(potential)),
        nan_to_infinity(upper(&E::Neg(Box::new(potential.clone())))),
    )
}

/// A rigorous upper bound of the energy a curl-free force field can release
/// in the region, J: |U(p) − U(q)| = |∫ F · dl| ≤ max |F| · |p − q| along the
/// straight segment, so at most the largest |F| over the box times its diagonal.
fn field_energy_range(force: &[E], region: &Region) -> f64 {
    super::force::max_force(force, region) * region.diagonal()
}
