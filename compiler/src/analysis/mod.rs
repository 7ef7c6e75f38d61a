//! What the compiler proves before anything moves: gains from tolerances
//! (eqs. 32–33), symmetric and definite stiffness and damping, curl-free force
//! fields, passive dampers, dynamic stability, the speed bound, reachability,
//! and the certificates written into the program.

//!
//! One file per family: `gains` (eqs. 26, 30, 32–33), `definiteness`
//! (symmetry, definiteness), `curl`, `passivity` (nonlinear dampers),
//! `sources` (active sources), `stability`, `sampled` (the sampled loop
//! against dt), `rest` (rest points and traps),
//! `speed` (energy and speed bound), `reach` (reachability), `ranges`
//! (joint ranges bounding reachability), `orientation`
//! (orientation valleys: rotational gains and their proofs), `limits`
//! (`limit` and `workspace`); `common` holds what they share.

mod assumptions;
mod common;
mod contact;
mod curl;
mod definiteness;
mod force;
mod free;
pub(crate) mod gains;
mod limits;
mod orientation;
mod passivity;
mod phases;
mod ranges;
mod reach;
mod rest;
mod sampled;
mod sources;
mod speed;
mod stability;

use std::collections::HashSet;

use std::collections::HashMap;

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use common::{Region, apart, hill_peak_force, norm, number};
use definiteness::{check_definite, check_semidefinite, check_symmetric};
pub(crate) use orientation::{rotation_size, rotational_tolerance_gains};
use speed::Blame;

use crate::diag::{Diag, Motion, SpeedAboveLimit};
use crate::task::{LoweredTask, RobotInfo};

/// The help of E0506 when an active source leaves a phase without a bound.
const ACTIVE_HELP: &str = "a moving target, a hill that follows an invader and a damper with a moving reference are active sources: the energy they inject has no bound, so no speed can be promised in their phase or in the phases after it, which begin as fast as it leaves them; remove the limit, or drive the motion from a phase with fixed targets";

const SAMPLED_HELP: &str = "the controller holds each force for one period, and along a direction with no damping the held spring gains energy every period (W0501): damp that direction (a `damper`, a valley's `damping`, or a `tolerance` that derives it, eq. 33), or give the phase a duration (`for`, `after`) so its growth is bounded";

/// Where the analyses put what they find.
pub(crate) struct Sink {
    pub diags: Vec<Diag>,
}

/// One primitive of a phase as the analyses see it: the program's primitive
/// with its spans from the span table.
pub(crate) struct Lowered<'p> {
    pub primitive: &'p Primitive,
    pub head: Span,
    pub props: &'p crate::tree::Props,
    /// A valley's tolerance: force (N) and position (m) per axis.
    pub tolerance: &'p Option<(Vec<f64>, Vec<f64>)>,
}

/// A user potential or force field that reads `t` (issue 13 §7): an active source
/// whose power the speed bound counts, or E0124 where that power has no bound.
fn time_varying(lw: &mut Sink, l: &Lowered<'_>, region: &Region, active: &mut Vec<ActiveSource>) {
    let name = &l.primitive.name;
    if let Some((why, remedy)) = sources::unbounded_power(&l.primitive.field, region) {
        lw.diags.push(Diag::TimePower {
            name: name.clone(),
            why,
            remedy,
            time: number(region.time),
            span: sources::time_span(l),
        });
    }
    active.push(sources::time_varying(&l.primitive.field, name, region));
}

/// Proves what can be proved about a finished program: reads it and its span
/// table, changes nothing, and returns the diagnostics and the certificates.
pub(crate) fn analyse(task: &LoweredTask, info: &RobotInfo) -> (Vec<Diag>, Certificates) {
    let program = &task.program;
    let mut sink = Sink { diags: Vec::new() };
    let lw = &mut sink;
    let space = program.space;
    let n_joints = info.prismatic.len();
    let world = &program.world;
    let limits = &program.limits;
    let speed_span = task.speed_span;
    let phases: Vec<(&Phase, Vec<Lowered<'_>>)> = program
        .phases
        .iter()
        .zip(&task.spans)
        .map(|(phase, spans)| {
            let lowered = phase
                .primitives
                .iter()
                .zip(spans)
                .map(|(primitive, s)| Lowered {
                    primitive,
                    head: s.head,
                    props: &s.props,
                    tolerance: &s.tolerance,
                })
                .collect();
            (phase, lowered)
        })
        .collect();
    // A field that reads `t` is proved over every time its phases can reach: the
    // longest of their durations. A phase with none could last without end, and
    // the energy a time-varying field puts in with it (E0123).
    let mut time: f64 = 0.0;
    for (phase, lowered) in &phases {
        for l in lowered {
            if !sources::reads_time(&l.primitive.field) {
                continue;
            }
            match phase.duration {
                Some(d) => time = time.max(d),
                None => lw.diags.push(Diag::TimeUnbounded {
                    name: l.primitive.name.clone(),
                    phase: phase.name.clone(),
                    span: sources::time_span(l),
                }),
            }
        }
    }
    let region = match &limits.workspace {
        Some((lo, hi)) => Region {
            lo: lo.iter().zip(hi).map(|(a, b)| a.min(*b)).collect(),
            hi: lo.iter().zip(hi).map(|(a, b)| a.max(*b)).collect(),
            time,
        },
        None => Region {
            lo: info.center.iter().map(|c| c - info.reach.1).collect(),
            hi: info.center.iter().map(|c| c + info.reach.1).collect(),
            time,
        },
    };
    let mut nonlinear_dampers: Vec<(String, Span)> = Vec::new();
    let mut unproved_fields: HashSet<String> = HashSet::new();
    let mut checked: HashSet<String> = HashSet::new();
    let mut active: Vec<ActiveSource> = Vec::new();
    let mut hill_peaks: Vec<(String, f64)> = Vec::new();
    let mut reasons: Vec<String> = Vec::new();
    // The joints' ranges, for the arms the two-link closed form does not
    // cover.
    let mut ranges = match &info.spec {
        RobotSpec::Planar { links, .. } if links.len() == 2 => None,
        _ => ranges::Ranges::new(info, space),
    };
    // Per valley, its free directions (zero eigenvalues of its stiffness).
    let mut free_directions: HashMap<String, Vec<Vec<f64>>> = HashMap::new();

    for (_, lowered) in &phases {
        for l in lowered {
            let first = checked.insert(l.primitive.name.clone());
            let name = l.primitive.name.clone();
            let span = |p: &str| l.props.get(p).copied().unwrap_or(l.head);
            match &l.primitive.field {
                Field::Valley {
                    target,
                    stiffness,
                    damping,
                    bound,
                } => {
                    if first {
                        check_symmetric(
                            lw,
                            &name,
                            "stiffness",
                            "N/m",
                            stiffness,
                            span("stiffness"),
                        );
                        let free = check_definite(lw, &name, stiffness, span("stiffness"));
                        if !free.is_empty() {
                            free_directions.insert(name.clone(), free);
                        }
                        if let Some(d) = damping {
                            check_symmetric(lw, &name, "damping", "N*s/m", d, span("damping"));
                            check_semidefinite(lw, &name, d, span("damping"));
                        }
                        let at = span(if matches!(target, Target::Fixed(_)) {
                            "at"
                        } else {
                            "path"
                        });
                        reach::check_reachable(lw, info, &mut ranges, &name, target, at);
                        limits::check_in_workspace(lw, &name, target, &limits.workspace, at);
                        if let Target::Moving(motion) = target {
                            active.push(sources::moving_target(
                                &name, motion, stiffness, *bound, &region,
                            ));
                        }
                    }
                }
                Field::Hill {
                    shape,
                    radius,
                    height,
                } => {
                    if first {
                        hill_peaks.push((name.clone(), hill_peak_force(shape, *height, *radius)));
                        if let Shape::Point {
                            center: Anchor::Invader(i),
                        }
                        | Shape::Sphere {
                            center: Anchor::Invader(i),
                            ..
                        } = shape
                            && let Some(inv) = world.invaders.iter().find(|v| &v.name == i)
                        {
                            active.push(sources::moving_invader(
                                &name,
                                inv,
                                hill_peak_force(shape, *height, *radius),
                            ));
                        }
                    }
                }
                Field::Damper { damping, reference } => {
                    if first {
                        let s = if l.props.contains_key("") {
                            span("")
                        } else {
                            span("damping")
                        };
                        check_symmetric(lw, &name, "damping", "N*s/m", damping, s);
                        check_semidefinite(lw, &name, damping, s);
                        if norm(reference) > 0.0 {
                            active.push(sources::moving_reference(&name, damping, reference));
                        }
                    }
                }
                Field::NonlinearDamper { .. } => {
                    // Proved after the speed bounds, up to the largest of them.
                    if first {
                        nonlinear_dampers.push((name.clone(), span("force")));
                    }
                }
                Field::ForceField { force } => {
                    if first
                        && curl::check_curl(lw, &name, force, &region, span("force"))
                            == curl::CurlProof::Failed
                    {
                        unproved_fields.insert(name.clone());
                    }
                    if first && sources::reads_time(&l.primitive.field) {
                        time_varying(lw, l, &region, &mut active);
                    }
                }
                Field::Potential { .. } => {
                    if first && sources::reads_time(&l.primitive.field) {
                        time_varying(lw, l, &region, &mut active);
                    }
                }
                Field::Bias { force } => {
                    if first {
                        active.push(sources::bias(&name, force, &region));
                    }
                }
                Field::Barrier { .. } | Field::Posture { .. } => {}
                Field::Orientation {
                    target,
                    stiffness,
                    damping,
                    schedule: Some(schedule),
                } => {
                    if first {
                        orientation::check_gains(lw, l);
                        let speed = orientation::schedule_speed(target, Some(schedule));
                        active.push(sources::turning_target(
                            &name,
                            stiffness,
                            damping.as_ref(),
                            speed,
                        ));
                    }
                }
                Field::Orientation { .. } | Field::RotationalDamper { .. } => {
                    if first {
                        orientation::check_gains(lw, l);
                    }
                }
                Field::BiasTorque { torque } => {
                    if first {
                        active.push(sources::bias_torque(&name, torque));
                    }
                }
            }
            if first
                && let Field::Posture { q, .. } = &l.primitive.field
                && q.len() != n_joints
            {
                lw.diags.push(Diag::JointCount {
                    slot: "q".to_string(),
                    expected: n_joints,
                    found: q.len(),
                    span: span("q"),
                });
            }
        }
    }

    // Nonlinear dampers are proved passive for every speed up to the largest
    // proved speed bound of the phases they are in (by induction on time: the
    // bound holds as long as the dampers are passive below it).
    // The run starts where the world says: a declared start outside a
    // declared workspace is one the proofs do not cover.
    let workspace_span = task
        .items
        .get("limit.workspace")
        .copied()
        .unwrap_or(task.body);
    if limits::check_extent(lw, &limits.workspace, workspace_span)
        && task.items.contains_key("world.start")
        && let Some(s) = speed::start_state(info, world, true)
    {
        limits::check_start(lw, &s.end_point(space), &limits.workspace, workspace_span);
    }
    let start = speed::start_state(info, world, task.items.contains_key("world.start"));
    // A declared start outside the workspace is not one the bounds over the
    // workspace cover.
    let start = start.filter(|s| s.inside(&region));
    let redundant = n_joints > space;
    // Each user field's bound of |F| is computed once, for every bound that
    // reads it.
    let forces = force::ForceBounds::default();
    let noisy = world.noise.is_some();
    // The declared start is where the first phase begins; a later phase
    // begins in the state in which a phase that leads to it ended, by the
    // ending that leads there (issue 13 §6): the join of those exits where
    // several lead to it, each phase bounded after all of them (the flow is
    // acyclic, E0455).
    let flow = phases::Flow::of(program);
    let mut bounds: Vec<Option<SpeedBound>> = vec![None; phases.len()];
    let mut exits: Vec<Option<speed::Exits>> = (0..phases.len()).map(|_| None).collect();
    let mut blames: Vec<Option<speed::Blame>> = vec![None; phases.len()];
    let mut angular_blames: Vec<Option<speed::Blame>> = vec![None; phases.len()];
    // The weight m_w g of the workpiece a phase holds (issue 13 §5) pushes the
    // end-point like a bias force (eq. 10; the controller compensates the arm's own
    // weight only): the speed bound counts the energy and force it adds, as the
    // run lists it among the active sources.
    let gravity = match &program.robot {
        RobotSpec::Planar { gravity, .. }
        | RobotSpec::Spherical { gravity, .. }
        | RobotSpec::Urdf { gravity, .. } => *gravity,
    };
    let weights: Vec<Option<Primitive>> = program
        .payloads()
        .iter()
        .map(|m| {
            let force: Vec<f64> = gravity.iter().take(space).map(|g| m * g).collect();
            (norm(&force) > 0.0).then(|| Primitive {
                name: "workpiece weight".to_string(),
                field: Field::Bias { force },
                location: Location::default(),
            })
        })
        .collect();
    let no_props = crate::tree::Props::default();
    let no_tolerance = None;
    for &i in &flow.order {
        let (Some((phase, lowered)), Some(weight)) = (phases.get(i), weights.get(i)) else {
            continue;
        };
        let ways_in: Vec<&speed::Exit> = flow.entered_by[i]
            .iter()
            .filter_map(|(from, by_condition)| exits[*from].as_ref().map(|e| e.by(*by_condition)))
            .collect();
        let joined = speed::Exit::join(&ways_in);
        let entry = match (&joined, &start) {
            (Some(e), _) => speed::Entry::After(e),
            // Only the first phase is entered by no other (the order holds no
            // other without a way in).
            (None, Some(s)) => speed::Entry::Declared(s),
            (None, None) => speed::Entry::Rest,
        };
        let mut with_weight: Vec<Lowered<'_>> = lowered
            .iter()
            .map(|l| Lowered {
                primitive: l.primitive,
                head: l.head,
                props: l.props,
                tolerance: l.tolerance,
            })
            .collect();
        if let Some(w) = weight {
            with_weight.push(Lowered {
                primitive: w,
                head: task.body,
                props: &no_props,
                tolerance: &no_tolerance,
            });
        }
        let (bound, next) = speed::speed_bound(
            phase,
            &with_weight,
            &region,
            info,
            &program.endpoint,
            entry,
            redundant,
            noisy,
            &forces,
            program.world.dt,
            !program.guards.is_empty(),
        );
        bounds[i] = Some(bound);
        blames[i] = next.by_duration.blame().cloned();
        angular_blames[i] = next.by_duration.angular_blame().cloned();
        exits[i] = Some(next);
    }
    // A phase the supervisor never enters (E0454), or one on a cycle (E0455),
    // has no state to begin in and no bound: nothing runs in it.
    let entered: Vec<bool> = bounds.iter().map(Option::is_some).collect();
    let bounds: Vec<SpeedBound> = bounds
        .into_iter()
        .zip(phases.iter())
        .zip(&flow.reachable)
        .map(|((bound, (phase, _)), reachable)| {
            bound.unwrap_or_else(|| SpeedBound {
                phase: phase.name.clone(),
                speed: None,
                energy: None,
                dominant: None,
                rule: if *reachable {
                    "none: the phase lies on a cycle of phases (E0455), so no order bounds the phases that lead to it first".to_string()
                } else {
                    "none: the supervisor never enters this phase (E0454), so nothing moves in it".to_string()
                },
                angular: None,
            })
        })
        .collect();
    // One pass over the phases gathers each damper's force and the largest
    // bound over the phases it is in (a search per damper would be quadratic).
    let mut tops: HashMap<&str, (&[Expr], Option<f64>)> = HashMap::new();
    for (((_, lowered), bound), _) in phases
        .iter()
        .zip(&bounds)
        .zip(&entered)
        .filter(|(_, entered)| **entered)
    {
        for l in lowered {
            if let Field::NonlinearDamper { force: f } = &l.primitive.field {
                let entry = tops
                    .entry(l.primitive.name.as_str())
                    .or_insert((f.as_slice(), Some(0.0)));
                entry.1 = match (entry.1, bound.speed) {
                    (Some(t), Some(v)) => Some(t.max(v)),
                    _ => None,
                };
            }
        }
    }
    let mut passive_dampers: Vec<(String, f64)> = Vec::new();
    for (name, at) in &nonlinear_dampers {
        if let Some((force, top)) = tops.get(name.as_str())
            && let Some(up_to) =
                passivity::check_nonlinear_damper(lw, name, force, *top, &region, *at)
        {
            passive_dampers.push((name.clone(), up_to));
        }
    }

    // Per phase: dynamic stability and the speed bound.
    let mut speed_bounds = Vec::new();
    if let Some(limit) = limits.angular_speed
        && program.endpoint.inertia.is_none()
    {
        // Without orientation the controller does not hold the spin.
        lw.diags.push(Diag::AngularSpeedUnprovable {
            place: String::new(),
            limit: number(limit),
            why: "the task does not control the end-point's orientation".to_string(),
            help: "the controller holds the spin only in a task with orientation: give a valley an `orientation` (or add a rotational damper) and the end-point an `inertia`, or remove the limit".to_string(),
            span: task
                .items
                .get("limit.rotational speed")
                .copied()
                .unwrap_or(task.body),
        });
    }
    // An indefinite or active damper is already an error; warning that it
    // leaves a direction undamped would only repeat it.
    let dampers_valid = !lw.diags.iter().any(|d| {
        matches!(
            d,
            Diag::NotSemidefinite { .. } | Diag::ActiveDamper { .. } | Diag::NotSymmetric { .. }
        )
    });
    let mut damped: Vec<stability::Damped> = Vec::new();
    let mut rest_searched = true;
    let payloads = program.payloads();
    for ((((((phase, lowered), bound), blame), angular_blame), payload), entered) in phases
        .iter()
        .zip(bounds)
        .zip(blames)
        .zip(angular_blames)
        .zip(&payloads)
        .zip(entered.iter().copied())
    {
        if dampers_valid {
            damped.push(stability::stability(lw, phase, lowered, space, &region));
            orientation::rotational_stability(lw, phase, lowered, space);
            // The mass the sampled loop moves: the commanded end-point mass and, when
            // the controller senses it, the workpiece the phase holds (eq. 10, issue
            // 13 §5); unsensed, M alone, the tighter upper bound.
            let held = if world.force_sensing { *payload } else { 0.0 };
            let mass: Vec<f64> = program.endpoint.mass.iter().map(|m| m + held).collect();
            sampled::check_phase(
                lw,
                phase,
                lowered,
                &mass,
                world.dt,
                task.items.get("world.dt").copied(),
            );
            // The spin's loop, on the commanded inertia alone (a workpiece adds
            // no rotational inertia to the controller's model).
            if let Some(inertia) = program.endpoint.inertia {
                let per_axis = orientation::SpinInertia::of(inertia, space).per_axis(space);
                sampled::check_spin(
                    lw,
                    phase,
                    lowered,
                    &per_axis,
                    space,
                    world.dt,
                    task.items.get("world.dt").copied(),
                );
            }
        }
        let searched = !lw.diags.iter().any(Diag::is_error)
            && rest::rest_points(lw, phase, lowered, world, space, &region);
        rest_searched &= searched;
        let limit_span = speed_span.unwrap_or(task.body);
        // The head of a primitive by name: of this phase, else of the phase
        // before it blames (a later phase's bound may rest on it).
        let head_of = |name: &str| {
            lowered
                .iter()
                .chain(phases.iter().flat_map(|p| p.1.iter()))
                .find(|l| l.primitive.name == name)
                .map(|l| l.head)
        };
        // A phase left without a bound by its sampled spring, and no limit to
        // say so (E0506 does where there is one): W0541, beside W0501 (not
        // where an invalid damper already is the error).
        if let (None, None, true, Some(b)) = (limits.speed, bound.speed, entered, &blame)
            && dampers_valid
            && let Some(why) = &b.sampled
            && b.phase == phase.name
            // A coupled phase's spin that leaves both bounds unbounded is named once,
            // about the spin, below.
            && angular_blame.as_ref().is_none_or(|a| a.source != b.source)
        {
            lw.diags.push(Diag::sampled_unbounded(
                Motion::Linear,
                phase.name.clone(),
                why.clone(),
                head_of(&b.source).unwrap_or(task.body),
            ));
        }
        // The same of the spin, with no `limit rotational speed` (E0563 says so
        // where there is one).
        if let (None, true, Some(b)) = (limits.angular_speed, entered, &angular_blame)
            && dampers_valid
            && let Some(why) = &b.sampled
        {
            lw.diags.push(Diag::sampled_unbounded(
                Motion::Angular,
                phase.name.clone(),
                why.clone(),
                head_of(&b.source).unwrap_or(task.body),
            ));
        }
        if let (Some(limit), None, true) = (limits.speed, bound.speed, entered) {
            // No bound: an active source keeps injecting energy (in this
            // phase or one before), a sampled spring with no damping gains
            // without end, or the energy overflows.
            let (why, help, span) = match &blame {
                Some(Blame {
                    sampled: Some(why),
                    phase: at,
                    ..
                }) if *at == phase.name => (why.clone(), SAMPLED_HELP.to_string(), limit_span),
                Some(Blame {
                    source,
                    sampled: Some(_),
                    phase: at,
                }) => (
                    format!(
                        "`{source}` is sampled with no damping in phase `{at}` before it, so this phase may begin at any speed"
                    ),
                    SAMPLED_HELP.to_string(),
                    limit_span,
                ),
                Some(b) if b.phase == phase.name => (
                    format!("`{}` keeps injecting energy", b.source),
                    ACTIVE_HELP.to_string(),
                    limit_span,
                ),
                Some(b) => (
                    format!(
                        "`{}` keeps injecting energy in phase `{}` before it, so this phase may begin at any speed",
                        b.source, b.phase
                    ),
                    ACTIVE_HELP.to_string(),
                    limit_span,
                ),
                None => {
                    let most = bound.dominant.clone().unwrap_or_default();
                    (
                        format!(
                            "the energy the fields can release has no finite bound (`{most}` releases most)"
                        ),
                        "the energy a valley releases grows with the square of its distance from the target: bound its force with `bound`, lower its stiffness, or declare a smaller `workspace`".to_string(),
                        head_of(&most).unwrap_or(limit_span),
                    )
                }
            };
            lw.diags.push(Diag::SpeedUnprovable {
                phase: phase.name.clone(),
                limit: number(limit),
                why,
                help,
                span,
            });
        }
        if let (Some(limit), Some(v)) = (limits.speed, bound.speed)
            && v > limit * (1.0 + 1e-9)
        {
            let dominant = bound.dominant.clone().unwrap_or_default();
            // Labelled at the primitive that contributes most, with a second
            // label at the limit it breaks.
            let span = head_of(&dominant).unwrap_or(limit_span);
            let (bound_shown, limit_shown) = apart(v, limit);
            lw.diags.push(Diag::SpeedLimit(SpeedAboveLimit {
                motion: Motion::Linear,
                phase: phase.name.clone(),
                bound: bound_shown,
                limit: limit_shown,
                how: format!(
                    "the bound is by {}",
                    bound.rule.split(':').next().unwrap_or_default()
                ),
                dominant,
                span,
                limit_span,
            }));
        }
        if let Some(limit) = limits.angular_speed
            && program.endpoint.inertia.is_some()
            && entered
        {
            let at = task
                .items
                .get("limit.rotational speed")
                .copied()
                .unwrap_or(task.body);
            orientation::check_angular_limit(
                lw,
                &phase.name,
                &bound,
                limit,
                at,
                &head_of,
                angular_blame.is_some(),
            );
        }
        if let Some(limit) = limits.force {
            let at = task.items.get("limit.force").copied().unwrap_or(task.body);
            force::check_force_limit(&mut lw.diags, phase, lowered, &region, limit, at, &forces);
        }
        speed_bounds.push(bound);
    }

    assumptions::check_sensing(lw, &program.derivations, &phases, world, &task.items);
    phases::check_reachable(lw, task);
    phases::check_timeouts(lw, task);
    contact::check_presses(lw, program, &phases);
    contact::check_payload_bounds(lw, program, &phases);
    let impacts = contact::check_impacts(
        lw,
        &contact::ImpactContext {
            program,
            bounds: &speed_bounds,
            flow: &flow,
            region: &region,
            forces: &forces,
            redundant,
            declared_start: task.items.contains_key("world.start"),
            limit: limits.force.map(|f| {
                (
                    f,
                    task.items.get("limit.force").copied().unwrap_or(task.body),
                )
            }),
            wall_span: (world.walls.len() == 1)
                .then(|| task.items.get("world.wall").copied())
                .flatten(),
            surface_spans: world
                .surfaces
                .iter()
                .map(|s| task.items.get(&format!("surface.{}", s.name)).copied())
                .collect(),
        },
        &phases,
    );

    // The certificate: each line says how it was settled, "proved" (closed
    // form, exact symbolic or interval bound over the whole workspace) or
    // "checked on samples".
    let passive = active.is_empty();
    if passive {
        reasons.push(
            "proved (exact): no active sources: no bias force, no moving target, no moving invader, no moving damper reference"
                .to_string(),
        );
    }
    for a in &active {
        reasons.push(format!(
            "`{}` is an active source ({}): {}",
            a.primitive, a.kind, a.note
        ));
    }
    if free_directions.is_empty() {
        reasons.push(
            "proved (closed form, eigenvalues): every stiffness is symmetric positive definite and every linear damper positive semidefinite"
                .to_string(),
        );
    } else {
        reasons.push(
            "proved (closed form, eigenvalues): every stiffness is symmetric positive semidefinite (a valley's potential ½ eᵀ K e is conservative and never negative; it is definite but along the free directions below) and every linear damper positive semidefinite"
                .to_string(),
        );
        for (phase, lowered) in &phases {
            reasons.extend(free::free_reasons(phase, lowered, &free_directions));
        }
    }
    let rotational_dampers: Vec<String> = phases
        .iter()
        .flat_map(|(_, lowered)| lowered.iter())
        .filter(|l| matches!(l.primitive.field, Field::RotationalDamper { .. }))
        .map(|l| format!("`{}`", l.primitive.name))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    if !rotational_dampers.is_empty() {
        reasons.push(format!(
            "proved (closed form, eigenvalues): the rotational dampers are symmetric positive semidefinite, so their torque −D ω has power −ωᵀ D ω <= 0: {}",
            rotational_dampers.join(", ")
        ));
    }
    if !passive_dampers.is_empty() {
        let list: Vec<String> = passive_dampers
            .iter()
            .map(|(n, v)| {
                if v.is_finite() {
                    format!("`{n}` up to {} m/s", number(*v))
                } else {
                    format!("`{n}` at every speed")
                }
            })
            .collect();
        reasons.push(format!(
            "proved (interval branch and bound): the nonlinear dampers are passive, v · F <= {:e} W at every point of the workspace: {}",
            passivity::POWER_TOLERANCE,
            list.join(", ")
        ));
    }
    if !damped.is_empty() && !damped.contains(&stability::Damped::Failed) {
        if damped.contains(&stability::Damped::Bounded) {
            reasons.push(
                "proved (interval bound of the damping at small speeds): every phase with an elastic field damps every direction"
                    .to_string(),
            );
        } else if damped.contains(&stability::Damped::Exact) {
            reasons.push(
                "proved (closed form, eigenvalues): every phase with an elastic field damps every direction"
                    .to_string(),
            );
        }
    }
    let fields: Vec<&str> = checked_names(&phases, |f| matches!(f, Field::ForceField { .. }))
        .into_iter()
        .filter(|n| !unproved_fields.contains(*n))
        .collect();
    if !fields.is_empty() {
        reasons.push(format!(
            "proved (symbolic or interval branch and bound): the force fields {} are curl-free: every crossed difference of partial derivatives is within {} N/m at every point of the workspace",
            fields
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
            curl::CURL_TOLERANCE
        ));
    }

    if rest_searched
        && !lw
            .diags
            .iter()
            .any(|d| matches!(d, Diag::ShiftedRest { .. } | Diag::Trap { .. }))
    {
        reasons.push(
            "checked on samples: no trap and no shifted rest point, found by following the static field from starts spread over the workspace"
                .to_string(),
        );
    }
    // Last, when nothing else refuses the task: the simulator's own setup and
    // first tick, so that no program it would refuse is written.
    if !lw.diags.iter().any(Diag::is_error)
        && let Some(d) = crate::validate::preflight(task, info)
    {
        lw.diags.push(d);
    }
    let certificates = Certificates {
        passive,
        reasons,
        speed_bounds,
        active_sources: active,
        hill_peaks,
        impacts,
    };
    (sink.diags, certificates)
}

fn checked_names<'p>(
    phases: &[(&'p Phase, Vec<Lowered<'p>>)],
    pick: impl Fn(&Field) -> bool,
) -> Vec<&'p str> {
    let mut names: Vec<&str> = Vec::new();
    let mut seen: HashSet<&str> = HashSet::new();
    for (p, _) in phases {
        for prim in &p.primitives {
            if pick(&prim.field) && seen.insert(&prim.name) {
                names.push(&prim.name);
            }
        }
    }
    names
}
