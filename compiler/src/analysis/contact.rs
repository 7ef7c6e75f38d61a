//! Contact tasks (issue 13): what a `press` can deliver (E0450), what it
//! assumes of the world (W0430), and how hard the end-point can hit a wall,
//! a patch or a box (E0572, the `impacts` certificate).
//!
//! A press is a valley along its normal whose target lies F/k behind the
//! contact (lowering, `lower/primitives.rs`). At rest against a surface the
//! controller of eq. (12), τ = I J⁻¹ M⁻¹ (F + F_int) − Jᵀ F_int + …, balances
//! the valley's force F against the contact force exactly when it measures
//! F_int: then the plant's `τ + Jᵀ F_wall = 0` gives F_wall = −F. Without the
//! measurement, τ = I J⁻¹ M⁻¹ F and the balance gives F_wall = −Λ M⁻¹ F with
//! Λ = J⁻ᵀ I J⁻¹ the arm's own inertia at the end-point: the contact force
//! is the setpoint scaled by Λ/m, which depends on the configuration
//! (`compiler/tests/press.rs` measures both).

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::common::{Region, norm};
use super::{Lowered, Sink, force};
use crate::diag::Diag;
use crate::number::quantity;

/// Per press, once: an error when its valley's `bound` is below the force it
/// asks for (E0450), and a warning when the world does not sense force
/// (W0430).
pub(crate) fn check_presses(
    lw: &mut Sink,
    program: &Program,
    phases: &[(&Phase, Vec<Lowered<'_>>)],
) {
    for press in &program.presses {
        let Some(l) = phases
            .iter()
            .flat_map(|(_, l)| l)
            .find(|l| l.primitive.name == press.primitive)
        else {
            continue;
        };
        // A bounded valley's force along its normal (K = k n nᵀ, λmax = k) is
        // k · depth up to the knee and `bound` beyond it, so against a rigid
        // surface the press settles at min(F, bound): exactly F only when the
        // bound is at least F.
        if let Field::Valley {
            bound: Some(bound), ..
        } = &l.primitive.field
            && *bound < press.force
        {
            let span = |p: &str| l.props.get(p).copied().unwrap_or(l.head);
            lw.diags.push(Diag::PressBeyondBound {
                name: press.primitive.clone(),
                force: quantity(press.force, "N"),
                bound: quantity(*bound, "N"),
                force_span: span("force"),
                span: span("bound"),
            });
        }
        if program.world.force_sensing {
            continue;
        }
        let depth = program
            .derivations
            .iter()
            .find(|d| d.quantity == format!("{}.depth", press.primitive))
            .and_then(|d| d.value.first().copied())
            .unwrap_or(0.0);
        lw.diags.push(Diag::PressWithoutSensing {
            name: press.primitive.clone(),
            force: quantity(press.force, "N"),
            depth: quantity(depth, "m"),
            span: l.head,
        });
    }
}

/// What the impact bound reads besides a phase's fields.
pub(crate) struct ImpactContext<'a> {
    pub program: &'a Program,
    /// The speed bound of every phase, in order.
    pub bounds: &'a [SpeedBound],
    /// The phase flow the bounds are chained by.
    pub flow: &'a super::phases::Flow,
    pub region: &'a Region,
    /// The bounds of |F| of the user fields, shared with the other analyses.
    pub forces: &'a force::ForceBounds,
    /// More joints than task coordinates: joint-space fields act in the
    /// null space and exert no end-point force.
    pub redundant: bool,
    /// Whether the world declares its start (else the first phase starts at
    /// rest, as the speed bound assumes).
    pub declared_start: bool,
    /// The `limit force` and its span, if declared.
    pub limit: Option<(f64, Span)>,
    /// The span of the world's wall statement, when there is one wall.
    pub wall_span: Option<Span>,
    /// The span of each finite surface's declaration, in the world's order.
    pub surface_spans: Vec<Option<Span>>,
}

/// The approach into each wall, phase by phase (issue 13 §3): the fastest
/// the end-point can move into the wall and the impact force that speed
/// gives, v (√(k_w m) + c_w), with an error (E0572) where that exceeds a
/// declared `limit force`.
///
/// The speed into the wall is at most the phase's speed bound (it bounds
/// |v| everywhere), and often much less by a second, one-dimensional bound
/// along the wall's inward normal u: when u is an eigenvector of the
/// commanded mass and of every linear damping of the phase (together d
/// along u), the commanded end-point obeys m u̇ = u · F − d (u · v) + u · F_walls
/// (eq. 12, F_int measured; F the fields), and walls whose normals do not
/// face this one only slow it, so with P an upper bound of u · F over the
/// workspace, u · v ≤ max(u · v₀, P / d) for as long as the phase lasts
/// (comparison with the linear equation m ẇ = P − d w). The phase enters
/// with u · v₀ at most 0 from a start at rest, or at most the speed into the
/// same wall that bounds each phase that leads to it (which holds until that
/// phase ends), the largest of them; a phase the supervisor never enters has
/// no approach.
///
/// The impact force: an end-point of mass m reaching a spring–damper wall at
/// v compresses it by at most v √(m / k_w) (its kinetic energy stored in the
/// spring), so the wall pushes with at most v √(k_w m) + c_w v. Fields that
/// keep pushing during the impact add to that their own force, which the
/// `limit force` proof (E0530) bounds.
pub(crate) fn check_impacts(
    lw: &mut Sink,
    ctx: &ImpactContext<'_>,
    phases: &[(&Phase, Vec<Lowered<'_>>)],
) -> Vec<Impact> {
    let program = ctx.program;
    let world = &program.world;
    let start_at_rest = !ctx.declared_start || world.start_qd.iter().all(|q| *q == 0.0);
    let mut impacts = Vec::new();
    let payloads = program.payloads();
    for wall in &world.walls {
        let Some(w) = unit(&wall.normal, program.space) else {
            continue;
        };
        // A wall the workspace does not reach cannot be hit.
        let reaches = ctx
            .region
            .corners()
            .iter()
            .any(|c| dot(&w, &sub(c, &wall.through)) <= 0.0);
        if !reaches {
            continue;
        }
        // The speed into the wall at the start of each phase: zero from a
        // start at rest, the start's own phase bound otherwise, and then the
        // largest bound of the phases that lead to it (each holds until its
        // phase ends), each phase after all of those.
        let start_entry = if start_at_rest {
            Some(0.0)
        } else {
            ctx.bounds.first().and_then(|b| b.speed)
        };
        let mut into: Vec<Option<f64>> = vec![None; phases.len()];
        let mut found: Vec<Option<Impact>> = vec![None; phases.len()];
        for &i in &ctx.flow.order {
            let Some((phase, lowered)) = phases.get(i) else {
                continue;
            };
            let ways_in = &ctx.flow.entered_by[i];
            let entry = if ways_in.is_empty() {
                start_entry
            } else {
                ways_in
                    .iter()
                    .map(|(from, _)| into[*from])
                    .try_fold(0.0, |a: f64, b| b.map(|b| a.max(b)))
            };
            let own = ctx.bounds.get(i).and_then(|b| b.speed);
            // What the phase holds (issue 13 §5).
            let workpiece = payloads.get(i).copied().unwrap_or(0.0);
            let along = approach_bound(ctx, lowered, wall, &w, workpiece)
                .zip(entry)
                .map(|(a, v0)| (v0.max(a.push / a.damping), a, v0));
            let (speed, rule) = match (own, along) {
                (Some(v), Some((a, _, _))) if v <= a => (v, "the phase's speed bound".to_string()),
                (_, Some((a, parts, v0))) => (
                    a,
                    format!(
                        "damped approach: at most {} toward the wall against {} along its normal, so v <= max(v0, P / d) with v0 = {} at the phase's start",
                        quantity(parts.push, "N"),
                        quantity(parts.damping, "N*s/m"),
                        quantity(v0, "m/s")
                    ),
                ),
                (Some(v), None) => (v, "the phase's speed bound".to_string()),
                (None, None) => continue,
            };
            into[i] = Some(speed);
            // The mass the wall stops: the commanded mass along the normal
            // and the workpiece the phase holds (eq. 10).
            let mass = w
                .iter()
                .zip(&program.endpoint.mass)
                .map(|(n, m)| n * n * m)
                .sum::<f64>()
                + workpiece;
            let bounded_by = if rule.starts_with("damped approach") {
                "the damped approach, P / d".to_string()
            } else {
                "the phase's speed bound".to_string()
            };
            let force = impact_force(
                lw,
                ctx,
                Hit {
                    phase: &phase.name,
                    wall: format!("wall `{}`", wall.name),
                    speed,
                    mass,
                    stiffness: wall.gains.stiffness,
                    damping: wall.gains.damping,
                    bounded_by,
                    kind: "wall",
                    wall_span: ctx.wall_span,
                },
            );
            found[i] = Some(Impact {
                phase: phase.name.clone(),
                wall: wall.name.clone(),
                speed,
                force,
                rule,
            });
        }
        impacts.extend(found.into_iter().flatten());
    }
    for (i, surface) in world.surfaces.iter().enumerate() {
        let span = ctx.surface_spans.get(i).copied().flatten();
        impacts.extend(surface_impacts(lw, ctx, phases, surface, span, &payloads));
    }
    impacts
}

/// The impact on a finite surface (issue 13 §5), phase by phase: a patch or a
/// box pushes along the direction from its nearest point, which turns over
/// its edges and corners, so no one direction carries the one-dimensional
/// damped approach of [`check_impacts`]; the speed into it is the phase's
/// speed bound, and the mass it stops the largest commanded mass along any
/// axis plus the workpiece the phase holds. The impact force is then
/// v (√(k_s m) + c_s), as on a wall, with E0572 above a declared `limit force`.
/// A surface farther from the workspace than half its diagonal is never hit.
fn surface_impacts(
    lw: &mut Sink,
    ctx: &ImpactContext<'_>,
    phases: &[(&Phase, Vec<Lowered<'_>>)],
    surface: &Surface,
    span: Option<Span>,
    payloads: &[f64],
) -> Vec<Impact> {
    let program = ctx.program;
    let (center, size) = match &surface.shape {
        SurfaceShape::Patch { center, size, .. } | SurfaceShape::Box { center, size, .. } => {
            (center, size)
        }
    };
    let reach = 0.5 * norm(size);
    let outside: Vec<f64> = center
        .iter()
        .zip(ctx.region.lo.iter().zip(&ctx.region.hi))
        .map(|(c, (lo, hi))| (lo - c).max(c - hi).max(0.0))
        .collect();
    if norm(&outside) > reach {
        return Vec::new();
    }
    let heaviest = program.endpoint.mass.iter().copied().fold(0.0, f64::max);
    let mut impacts = Vec::new();
    for (i, (phase, _)) in phases.iter().enumerate() {
        let Some(speed) = ctx.bounds.get(i).and_then(|b| b.speed) else {
            continue;
        };
        let mass = heaviest + payloads.get(i).copied().unwrap_or(0.0);
        let force = impact_force(
            lw,
            ctx,
            Hit {
                phase: &phase.name,
                wall: format!("{} `{}`", surface_head(&surface.shape), surface.name),
                speed,
                mass,
                stiffness: surface.gains.stiffness,
                damping: surface.gains.damping,
                bounded_by: format!(
                    "the phase's speed bound (a {} pushes along the direction from its nearest point, not one normal)",
                    surface_head(&surface.shape)
                ),
                kind: surface_head(&surface.shape),
                wall_span: span,
            },
        );
        impacts.push(Impact {
            phase: phase.name.clone(),
            wall: surface.name.clone(),
            speed,
            force,
            rule: "the phase's speed bound".to_string(),
        });
    }
    impacts
}

/// One phase's approach into a wall or a finite surface, for [`impact_force`].
struct Hit<'a> {
    phase: &'a str,
    /// What it hits, with its kind, as E0572 names it: "wall `table`".
    wall: String,
    /// The bound of the speed into it, m/s.
    speed: f64,
    /// The mass it stops, kg.
    mass: f64,
    /// Its contact stiffness k_w, N/m, and damping c_w, N·s/m.
    stiffness: f64,
    damping: f64,
    /// What bounds the speed, as E0572's help says it.
    bounded_by: String,
    /// "wall", "patch" or "box", and where it is declared (E0572's second label).
    kind: &'static str,
    wall_span: Option<Span>,
}

/// The peak impact force of a spring–damper contact hit at `hit.speed`,
/// F = v (√(k_w m) + c_w) (issue 13 §3), with E0572 when it exceeds the
/// task's declared `limit force`: the one rule for walls and finite surfaces.
fn impact_force(lw: &mut Sink, ctx: &ImpactContext<'_>, hit: Hit<'_>) -> f64 {
    let per_speed = (hit.stiffness * hit.mass).sqrt() + hit.damping;
    let force = hit.speed * per_speed;
    if let Some((limit, limit_span)) = ctx.limit
        && force > limit * (1.0 + 1e-9)
    {
        let (force_shown, limit_shown) = crate::number::apart(force, limit);
        lw.diags.push(Diag::ImpactForce {
            phase: hit.phase.to_string(),
            wall: hit.wall,
            speed: quantity(hit.speed, "m/s"),
            force: format!("{force_shown} N"),
            limit: format!("{limit_shown} N"),
            gentle: quantity(limit / per_speed, "m/s"),
            how: format!(
                "here √(k_w m) + c_w = √({} · {}) + {}, and the speed is bounded by {}",
                quantity(hit.stiffness, "N/m"),
                quantity(hit.mass, "kg"),
                quantity(hit.damping, "N*s/m"),
                hit.bounded_by
            ),
            span: limit_span,
            kind: hit.kind,
            wall_span: hit.wall_span,
        });
    }
    force
}

/// What pushes the end-point into a wall and what damps it there.
struct Approach {
    /// An upper bound of u · F over the workspace, N.
    push: f64,
    /// The damping along u, N·s/m (positive).
    damping: f64,
}

/// The push and damping along the inward normal u = −w of `wall` in a phase,
/// when the one-dimensional bound of [`check_impacts`] applies: `None` when
/// u is not an eigenvector of the mass or of a linear damping, a damper is
/// nonlinear, another wall can push toward this one, the controller's model
/// is not the arm (model error, or a workpiece it does not sense), or
/// nothing damps along u.
fn approach_bound(
    ctx: &ImpactContext<'_>,
    lowered: &[Lowered<'_>],
    wall: &Wall,
    w: &[f64],
    workpiece: f64,
) -> Option<Approach> {
    let program = ctx.program;
    let world = &program.world;
    let u: Vec<f64> = w.iter().map(|x| -x).collect();
    let e = &world.model_error;
    if e.mass != 0.0 || e.length != 0.0 || e.friction != 0.0 {
        return None;
    }
    if workpiece > 0.0 && !world.force_sensing {
        return None;
    }
    // u an eigenvector of the diagonal mass: equal masses along its axes.
    let masses: Vec<f64> = u
        .iter()
        .zip(&program.endpoint.mass)
        .filter(|(c, _)| c.abs() > 1e-12)
        .map(|(_, m)| *m)
        .collect();
    if masses
        .iter()
        .any(|m| (m - masses[0]).abs() > 1e-12 * masses[0].abs())
    {
        return None;
    }
    // Other walls push along their normals n_o; with the interface force
    // measured that slows the approach when n_o · w ≥ 0; without it a wall
    // acts through the arm's mobility W, and only −wᵀ W w ≤ 0 is known.
    // A finite surface can push in any direction from its nearest point.
    if !world.surfaces.is_empty() {
        return None;
    }
    for other in world.walls.iter().filter(|o| o.name != wall.name) {
        let Some(n) = unit(&other.normal, program.space) else {
            continue;
        };
        let compatible = if world.force_sensing {
            dot(&n, w) >= -1e-12
        } else {
            n.iter().zip(w).all(|(a, b)| (a - b).abs() <= 1e-12)
        };
        if !compatible {
            return None;
        }
    }
    let corners = ctx.region.corners();
    let mut push = 0.0;
    let mut damping = 0.0;
    // The damping along u of a linear damping matrix, when u is its
    // eigenvector.
    let along = |d: &Matrix| -> Option<f64> {
        let du: Vec<f64> = d.iter().map(|row| dot(row, &u)).collect();
        let delta = dot(&u, &du);
        let scale = d.iter().flatten().fold(1.0_f64, |s, x| s.max(x.abs()));
        let off = du
            .iter()
            .zip(&u)
            .map(|(a, b)| (a - delta * b).abs())
            .fold(0.0, f64::max);
        // A rounding residue of a projected (free) direction is no gain.
        let delta = if delta.abs() <= 1e-12 * scale {
            0.0
        } else {
            delta
        };
        (off <= 1e-9 * scale).then_some(delta)
    };
    for l in lowered {
        let field = &l.primitive.field;
        match field {
            Field::Valley {
                target,
                stiffness,
                damping: d,
                bound,
            } => {
                if let Some(d) = d {
                    damping += along(d)?;
                }
                // u · K (t − x) = λ u · (t − x) when K u = λ u, largest at the
                // corner farthest from the wall (nothing when the valley is
                // free along u, wherever its target); else the valley's
                // largest force.
                push += match (target, along(stiffness)) {
                    (_, Some(0.0)) => 0.0,
                    (Target::Fixed(t), Some(lambda)) => {
                        let farthest = corners
                            .iter()
                            .map(|c| dot(&u, &sub(t, c)))
                            .fold(0.0, f64::max);
                        let linear = lambda * farthest;
                        bound.map_or(linear, |b| b.min(linear))
                    }
                    _ => force::primitive_force(field, ctx.region, &corners, ctx.forces),
                };
            }
            Field::Damper {
                damping: d,
                reference,
            } => {
                let delta = along(d)?;
                damping += delta;
                // D (v₀ − v) pushes with δ u · v₀ along u.
                push += (delta * dot(&u, reference)).max(0.0);
            }
            Field::NonlinearDamper { .. } => return None,
            Field::Bias { force } => push += dot(&u, force).max(0.0),
            Field::Hill { .. } | Field::Potential { .. } | Field::ForceField { .. } => {
                push += force::primitive_force(field, ctx.region, &corners, ctx.forces);
            }
            // A torque (eq. 12 with orientation, M = diag(m, m, m, I, I, I)) turns the
            // end-point and pushes nothing along u: the commanded translational and
            // rotational dynamics are decoupled, and without sensing a wall's force
            // reaches the translation through W's translational block only.
            Field::Orientation { .. }
            | Field::RotationalDamper { .. }
            | Field::BiasTorque { .. } => {}
            Field::Posture { .. } | Field::Barrier { .. } => {
                if !ctx.redundant {
                    return None;
                }
            }
        }
    }
    // A sensed workpiece's weight, m_w g (eq. 10).
    if workpiece > 0.0 {
        let gravity = match &program.robot {
            RobotSpec::Planar { gravity, .. }
            | RobotSpec::Spherical { gravity, .. }
            | RobotSpec::Urdf { gravity, .. } => *gravity,
        };
        push += (workpiece * dot(&u, &gravity)).max(0.0);
    }
    (damping > 0.0 && push.is_finite()).then_some(Approach { push, damping })
}

/// W0431 per phase that holds a payload under gravity (issue 13 §5): when every
/// valley of the phase is force-bounded and their bounds together are below the
/// payload's weight m_w |g|, nothing holds the workpiece up. The controller
/// compensates the arm's own weight (eq. 12, S(q)) but not the workpiece's, which
/// at rest the fields alone must balance: the end-point sags from its target until
/// the valleys push with m_w |g|, which bounded below that they never do, and falls.
pub(crate) fn check_payload_bounds(
    lw: &mut Sink,
    program: &Program,
    phases: &[(&Phase, Vec<Lowered<'_>>)],
) {
    let gravity = match &program.robot {
        RobotSpec::Planar { gravity, .. }
        | RobotSpec::Spherical { gravity, .. }
        | RobotSpec::Urdf { gravity, .. } => *gravity,
    };
    let g = norm(&gravity[..program.space.min(3)]);
    if g == 0.0 {
        return;
    }
    for ((phase, lowered), payload) in phases.iter().zip(program.payloads()) {
        let weight = payload * g;
        if weight <= 0.0 {
            continue;
        }
        let mut total = 0.0;
        let mut largest: Option<(f64, &Lowered<'_>)> = None;
        let mut unbounded = false;
        for l in lowered {
            if let Field::Valley { bound, .. } = &l.primitive.field {
                match bound {
                    Some(b) => {
                        total += b;
                        if largest.is_none_or(|(top, _)| *b > top) {
                            largest = Some((*b, l));
                        }
                    }
                    None => unbounded = true,
                }
            }
        }
        let Some((_, valley)) = largest else {
            sag(lw, program, phase, lowered, payload, &gravity);
            continue;
        };
        if unbounded || total >= weight {
            sag(lw, program, phase, lowered, payload, &gravity);
            continue;
        }
        let span = valley.props.get("bound").copied().unwrap_or(valley.head);
        lw.diags.push(Diag::BoundBelowPayload {
            phase: phase.name.clone(),
            name: valley.primitive.name.clone(),
            bound: quantity(total, "N"),
            weight: quantity(weight, "N"),
            payload: quantity(payload, "kg"),
            g: quantity(g, "m/s^2"),
            span,
        });
    }
}

/// W0432: a phase of one valley that holds a payload under gravity and waits for
/// `reached … within X` of it, when the payload's static sag is more than X. With
/// the interface force measured the end-point at rest obeys K e = m_w g (eq. 10 at
/// rest, the arm's own weight compensated by eq. 12), so it settles
/// |K⁻¹ m_w g| from the target: for a scalar stiffness m_w |g| / k. Farther than
/// the condition waits for, the phase never ends on it (the pick-and-place
/// hung lifting 0.5 kg on 300 N/m: 16 mm against 3 mm).
fn sag(
    lw: &mut Sink,
    program: &Program,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    payload: f64,
    gravity: &[f64; 3],
) {
    if !program.world.force_sensing {
        return;
    }
    let Some(within) = phase.until.as_ref().and_then(reached_within) else {
        return;
    };
    let valleys: Vec<&Lowered<'_>> = lowered
        .iter()
        .filter(|l| matches!(l.primitive.field, Field::Valley { .. }))
        .collect();
    let [valley] = valleys[..] else {
        return;
    };
    let Field::Valley { stiffness, .. } = &valley.primitive.field else {
        return;
    };
    let n = program.space;
    let k = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        stiffness
            .get(i)
            .and_then(|r| r.get(j))
            .copied()
            .unwrap_or(0.0)
    });
    let w = nalgebra::DVector::from_fn(n, |i, _| payload * gravity[i]);
    let Some(e) = k.clone().lu().solve(&w) else {
        return;
    };
    let sag = e.norm();
    if !sag.is_finite() || sag <= within {
        return;
    }
    let span = valley
        .props
        .get("stiffness")
        .or_else(|| valley.props.get("tolerance"))
        .copied()
        .unwrap_or(valley.head);
    let weight = payload * norm(&gravity[..n]);
    lw.diags.push(Diag::PayloadSag {
        phase: phase.name.clone(),
        name: valley.primitive.name.clone(),
        sag: quantity(sag, "m"),
        within: quantity(within, "m"),
        weight: quantity(weight, "N"),
        payload: quantity(payload, "kg"),
        stiffness: quantity(weight / within, "N/m"),
        span,
    });
}

/// The tolerance of a phase condition that waits for `reached`: the condition
/// itself, or either side of an `and` (which needs both).
fn reached_within(condition: &Condition) -> Option<f64> {
    match condition {
        Condition::Reached { within, .. } => Some(*within),
        Condition::And(a, b) => reached_within(a).or_else(|| reached_within(b)),
        _ => None,
    }
}

/// `v` normalised, in `space` coordinates (`None` for a zero vector).
fn unit(v: &[f64], space: usize) -> Option<Vec<f64>> {
    let v: Vec<f64> = (0..space)
        .map(|i| v.get(i).copied().unwrap_or(0.0))
        .collect();
    let n = norm(&v);
    (n > 0.0 && n.is_finite()).then(|| v.iter().map(|x| x / n).collect())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}
