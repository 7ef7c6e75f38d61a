//! What the compiler proves before anything moves: gains from tolerances
//! (eqs. 32–33), symmetric and definite stiffness and damping, curl-free force
//! fields, passive dampers, dynamic stability, the speed bound, reachability,
//! and the certificates written into the program.

//!
//! One file per family: `gains` (eqs. 26, 30, 32–33), `definiteness`
//! (symmetry, definiteness), `curl`, `passivity` (nonlinear dampers),
//! `sources` (active sources), `stability`, `rest` (rest points and traps),
//! `speed` (energy and speed bound), `reach` (reachability), `limits`
//! (`limit` and `workspace`); `common` holds what they share.

mod common;
mod curl;
mod definiteness;
mod force;
mod gains;
mod limits;
mod passivity;
mod reach;
mod rest;
mod sources;
mod speed;
mod stability;

use std::collections::HashSet;

use imp_grammar::ast;
use imp_runtime::program::*;

pub use common::round;
use common::{Region, hill_peak_force, norm};
use definiteness::{check_definite, check_semidefinite, check_symmetric};

use crate::diag::Diag;
use crate::lower::{Lowered, Lowerer, RobotInfo};

pub(crate) fn analyse(
    lw: &mut Lowerer<'_>,
    task: &str,
    info: &RobotInfo,
    endpoint: Endpoint,
    world: World,
    mut phases: Vec<(Phase, Vec<Lowered>)>,
    body: &ast::Block,
) -> Option<Program> {
    let space = lw.space;
    let n_joints = info.prismatic.len();
    let workpiece = world.workpiece.as_ref().map_or(0.0, |w| w.mass);
    let (limits, speed_span) = limits::limits(lw, body);
    let region = match &limits.workspace {
        Some((lo, hi)) => Region {
            lo: lo.iter().zip(hi).map(|(a, b)| a.min(*b)).collect(),
            hi: lo.iter().zip(hi).map(|(a, b)| a.max(*b)).collect(),
        },
        None => Region {
            lo: info.center.iter().map(|c| c - info.reach.1).collect(),
            hi: info.center.iter().map(|c| c + info.reach.1).collect(),
        },
    };
    let mut derivations: Vec<Derivation> = Vec::new();
    let mut nonlinear_dampers: Vec<(String, ast::Span)> = Vec::new();
    let mut unproved_fields: HashSet<String> = HashSet::new();
    let mut checked: HashSet<String> = HashSet::new();
    let mut active: Vec<ActiveSource> = Vec::new();
    let mut hill_peaks: Vec<(String, f64)> = Vec::new();
    let mut reasons: Vec<String> = Vec::new();

    for (phase, lowered) in &mut phases {
        for l in lowered.iter_mut() {
            let first = checked.insert(l.primitive.name.clone());
            let name = l.primitive.name.clone();
            let span = |p: &str| l.props.get(p).copied().unwrap_or(l.head);
            match &mut l.primitive.field {
                Field::Valley {
                    target,
                    stiffness,
                    damping,
                    bound,
                } => {
                    if let Some(tolerance) = &l.tolerance {
                        gains::tolerance_gains(
                            &name,
                            tolerance,
                            l.props.contains_key("stiffness"),
                            stiffness,
                            damping,
                            &endpoint,
                            workpiece,
                            space,
                            first,
                            &mut derivations,
                        );
                    }
                    if first {
                        check_symmetric(
                            lw,
                            &name,
                            "stiffness",
                            "N/m",
                            stiffness,
                            span("stiffness"),
                        );
                        check_definite(lw, &name, stiffness, span("stiffness"));
                        if let Some(d) = damping {
                            check_symmetric(lw, &name, "damping", "N*s/m", d, span("damping"));
                            check_semidefinite(lw, &name, d, span("damping"));
                        }
                        let at = span(if matches!(target, Target::Fixed(_)) {
                            "at"
                        } else {
                            "path"
                        });
                        reach::check_reachable(lw, info, &name, target, at);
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
                        hill_peaks.push((name.clone(), hill_peak_force(*height, *radius)));
                        if let Shape::Point {
                            center: Anchor::Invader(i),
                        }
                        | Shape::Sphere {
                            center: Anchor::Invader(i),
                            ..
                        } = shape
                            && let Some(inv) = world.invaders.iter().find(|v| &v.name == i)
                        {
                            active.push(sources::moving_invader(&name, inv, *height, *radius));
                        }
                    }
                }
                Field::Damper { damping, reference } => {
                    if first && let Some((y, weight)) = l.admittance {
                        let written = l.props.contains_key("") || l.props.contains_key("damping");
                        derivations.push(gains::admittance_derivation(
                            &name,
                            y,
                            weight,
                            written.then(|| damping[0][0]),
                            space,
                        ));
                    }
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
                }
                Field::Bias { force } => {
                    if first {
                        active.push(sources::bias(&name, force, &region));
                    }
                }
                Field::Barrier { joints, .. } => {
                    if joints.is_empty() {
                        *joints = (0..n_joints).collect();
                    }
                }
                Field::Potential { .. } | Field::Posture { .. } => {}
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
        phase.primitives = lowered.iter().map(|l| l.primitive.clone()).collect();
    }

    // Nonlinear dampers are proved passive for every speed up to the largest
    // proved speed bound of the phases they are in (by induction on time: the
    // bound holds as long as the dampers are passive below it).
    let bounds: Vec<SpeedBound> = phases
        .iter()
        .map(|(phase, lowered)| speed::speed_bound(phase, lowered, &region, info, &endpoint))
        .collect();
    for (name, at) in &nonlinear_dampers {
        let mut top: Option<f64> = Some(0.0);
        let mut force: Option<Vec<Expr>> = None;
        for ((_, lowered), bound) in phases.iter().zip(&bounds) {
            for l in lowered {
                if &l.primitive.name == name
                    && let Field::NonlinearDamper { force: f } = &l.primitive.field
                {
                    force.get_or_insert_with(|| f.clone());
                    top = match (top, bound.speed) {
                        (Some(t), Some(v)) => Some(t.max(v)),
                        _ => None,
                    };
                }
            }
        }
        if let Some(force) = force {
            passivity::check_nonlinear_damper(lw, name, &force, top, &region, *at);
        }
    }

    // Per phase: dynamic stability and the speed bound.
    let mut speed_bounds = Vec::new();
    // An indefinite or active damper is already an error; warning that it
    // leaves a direction undamped would only repeat it.
    let dampers_valid = !lw.diags.iter().any(|d| {
        matches!(
            d,
            Diag::NotSemidefinite { .. } | Diag::ActiveDamper { .. } | Diag::NotSymmetric { .. }
        )
    });
    for ((phase, lowered), bound) in phases.iter().zip(bounds) {
        if dampers_valid {
            stability::stability(lw, phase, lowered, space);
        }
        if !lw.diags.iter().any(Diag::is_error) {
            rest::rest_points(lw, phase, lowered, &world, space, &region);
        }
        if let (Some(limit), None) = (limits.speed, bound.speed) {
            lw.diags.push(Diag::SpeedUnprovable {
                phase: phase.name.clone(),
                limit: round(limit),
                active: bound.dominant.clone().unwrap_or_default(),
                span: speed_span.unwrap_or(body.span),
            });
        }
        if let (Some(limit), Some(v)) = (limits.speed, bound.speed)
            && v > limit * (1.0 + 1e-9)
        {
            let dominant = bound.dominant.clone().unwrap_or_default();
            let limit_span = speed_span.unwrap_or(body.span);
            // Labelled at the primitive that releases most of the energy, with
            // a second label at the limit it breaks.
            let span = lowered
                .iter()
                .find(|l| l.primitive.name == dominant)
                .map_or(limit_span, |l| l.head);
            lw.diags.push(Diag::SpeedLimit {
                phase: phase.name.clone(),
                bound: round(v),
                limit: round(limit),
                energy: round(bound.energy.unwrap_or(0.0)),
                dominant,
                span,
                limit_span,
            });
        }
        if let Some(limit) = limits.force {
            let at = force::force_limit_span(body).unwrap_or(body.span);
            force::check_force_limit(&mut lw.diags, phase, lowered, &region, limit, at);
        }
        speed_bounds.push(bound);
    }

    // The certificate.
    let passive = active.is_empty();
    if passive {
        reasons.push(
            "no active sources: no bias force, no moving target, no moving invader, no moving damper reference"
                .to_string(),
        );
    }
    for a in &active {
        reasons.push(format!(
            "`{}` is an active source ({}): {}",
            a.primitive, a.kind, a.note
        ));
    }
    reasons.push(
        "every stiffness is symmetric positive definite and every damper positive semidefinite"
            .to_string(),
    );
    let fields: Vec<&str> = checked_names(&phases, |f| matches!(f, Field::ForceField { .. }))
        .into_iter()
        .filter(|n| !unproved_fields.contains(*n))
        .collect();
    if !fields.is_empty() {
        reasons.push(format!(
            "the force fields {} are proved curl-free: every crossed difference of partial derivatives is within {} N/m at every point of the workspace",
            fields
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
            curl::CURL_TOLERANCE
        ));
    }

    let mut world_final = world;
    if world_final.start_qd.len() != world_final.start_q.len() {
        world_final.start_qd = vec![0.0; world_final.start_q.len()];
    }

    Some(Program {
        version: VERSION,
        source: lw.file.to_string(),
        task: task.to_string(),
        space,
        robot: info.spec.clone(),
        endpoint,
        phases: phases.into_iter().map(|(p, _)| p).collect(),
        limits,
        world: world_final,
        certificates: Certificates {
            passive,
            reasons,
            speed_bounds,
            active_sources: active,
            hill_peaks,
        },
        derivations,
    })
}

fn checked_names(phases: &[(Phase, Vec<Lowered>)], pick: impl Fn(&Field) -> bool) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for (p, _) in phases {
        for prim in &p.primitives {
            if pick(&prim.field) && !names.contains(&prim.name.as_str()) {
                names.push(&prim.name);
            }
        }
    }
    names
}
