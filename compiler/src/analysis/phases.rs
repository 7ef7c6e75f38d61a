//! The supervisor's phase flow (issue 13 §6): every phase can be entered (E0454),
//! and a phase that waits for a condition which may never hold has a timeout
//! (W0433). Cycles and jumps that carry the wrong payload are the program
//! validator's (`Program::phase_flow`, E0455 and E0456 through `validate.rs`).

use imp_runtime::program::*;

use super::Sink;
use crate::diag::Diag;
use crate::number::quantity;
use crate::task::LoweredTask;

/// E0454 for every phase the supervisor can never enter, from the first phase
/// by the outcomes of [`Program::successors`].
pub(crate) fn check_reachable(lw: &mut Sink, task: &LoweredTask) {
    let program = &task.program;
    let flow = program.phase_flow();
    for (i, reachable) in flow.reachable.iter().enumerate() {
        if *reachable {
            continue;
        }
        let phase = &program.phases[i];
        let how = match i.checked_sub(1).map(|p| (p, &program.phases[p])) {
            Some((p, before)) if flow.reachable[p] => {
                let leads: Vec<String> = program
                    .successors(p)
                    .iter()
                    .map(|s| match s {
                        Step::Phase(to) => format!("`{}`", program.phases[*to].name),
                        Step::Done => "`done`".to_string(),
                        Step::Fail => "`fail`".to_string(),
                    })
                    .collect();
                format!(
                    "phase `{}` before it leads only to {}: name `{}` in one of its `then`s or another phase's, or remove it",
                    before.name,
                    if leads.is_empty() {
                        "the end of the run".to_string()
                    } else {
                        leads.join(" and ")
                    },
                    phase.name
                )
            }
            _ => format!(
                "no phase the supervisor enters leads to it: name `{}` in a `then`, or remove it",
                phase.name
            ),
        };
        lw.diags.push(Diag::PhaseUnreachable {
            phase: phase.name.clone(),
            how,
            span: task.phases.get(i).copied().unwrap_or(task.body),
        });
    }
}

/// W0433 for a phase with an `until` condition, no duration and no timeout,
/// whose condition may never hold (see [`may_never_hold`]).
pub(crate) fn check_timeouts(lw: &mut Sink, task: &LoweredTask) {
    let program = &task.program;
    let payloads = program.payloads();
    for (i, phase) in program.phases.iter().enumerate() {
        if phase.duration.is_some() {
            continue;
        }
        let Some(condition) = &phase.until else {
            continue;
        };
        let held = payloads.get(i).copied().unwrap_or(0.0) > 0.0;
        if let Some(why) = may_never_hold(condition, program, phase, held) {
            lw.diags.push(Diag::NoTimeout {
                phase: phase.name.clone(),
                why,
                span: task.phases.get(i).copied().unwrap_or(task.body),
            });
        }
    }
}

/// Why `condition` of `phase` may never hold, when that can be told from the
/// program alone (`None`: it may hold, or nothing is known):
///
/// - a force above a positive value in a world with nothing that pushes on the
///   end-point (no wall, no noise, no workpiece held in the phase): the
///   interface force is zero throughout;
/// - `reached` or `distance to … <` a press's valley: its target lies behind
///   the surface by design (F/k deep), where the end-point does not go;
/// - a coordinate compared with a value on the other side of every fixed
///   valley target of the phase: the valleys draw the end-point away from it,
///   and it holds only if the end-point happens to pass there on its way.
///
/// `and` may never hold if either side may not; `or` if both may not.
pub(crate) fn may_never_hold(
    condition: &Condition,
    program: &Program,
    phase: &Phase,
    held: bool,
) -> Option<String> {
    // Conditions nest at most as deep as the parser allows (`MAX_EXPR_DEPTH`).
    match condition {
        Condition::And(a, b) => may_never_hold(a, program, phase, held)
            .or_else(|| may_never_hold(b, program, phase, held)),
        Condition::Or(a, b) => {
            let a = may_never_hold(a, program, phase, held)?;
            let b = may_never_hold(b, program, phase, held)?;
            Some(format!("{a}, and {b}"))
        }
        Condition::Compare {
            metric: Metric::Force,
            op: Comparison::Gt | Comparison::Ge,
            value,
        }
        | Condition::Force {
            op: Comparison::Gt | Comparison::Ge,
            value,
            ..
        } if *value > 0.0 => {
            let world = &program.world;
            let pushed = !world.walls.is_empty()
                || !world.surfaces.is_empty()
                || world.noise.as_ref().is_some_and(|n| n.strength > 0.0)
                || held;
            (!pushed).then(|| {
                format!(
                    "it waits for an interface force above {}, but no wall, surface, noise or held workpiece pushes on the end-point, so the force stays zero",
                    quantity(*value, "N")
                )
            })
        }
        Condition::Reached {
            valley: Some(name), ..
        }
        | Condition::DistanceTo {
            name,
            op: Comparison::Lt | Comparison::Le,
            ..
        } if program.presses.iter().any(|p| &p.primitive == name) => Some(format!(
            "`{name}` is a press, whose target lies behind the surface it presses on, where the end-point does not go"
        )),
        Condition::Position { axis, op, value } => {
            let targets: Vec<f64> = phase
                .primitives
                .iter()
                .filter_map(|p| match &p.field {
                    Field::Valley {
                        target: Target::Fixed(t),
                        ..
                    } => t.get(*axis).copied(),
                    _ => None,
                })
                .collect();
            let valleys = phase
                .primitives
                .iter()
                .filter(|p| matches!(p.field, Field::Valley { .. }))
                .count();
            let holds_at = |t: f64| match op {
                Comparison::Gt => t > *value,
                Comparison::Ge => t >= *value,
                Comparison::Lt => t < *value,
                Comparison::Le => t <= *value,
            };
            let axis_name = ["x", "y", "z"].get(*axis).copied().unwrap_or("?");
            (!targets.is_empty()
                && targets.len() == valleys
                && !targets.iter().any(|t| holds_at(*t)))
            .then(|| {
                format!(
                    "every valley of the phase draws the end-point to {axis_name} = {}, where `{axis_name} {} {}` does not hold",
                    targets
                        .iter()
                        .map(|t| quantity(*t, "m"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    match op {
                        Comparison::Gt => ">",
                        Comparison::Ge => ">=",
                        Comparison::Lt => "<",
                        Comparison::Le => "<=",
                    },
                    quantity(*value, "m")
                )
            })
        }
        _ => None,
    }
}

/// The phase flow as the bounds chain it (issue 13 §6): the supervisor's flow of
/// [`Program::phase_flow`] and [`Program::outcomes`], ordered so that a bound that
/// rests on how a phase begins has every phase that can lead to it bounded first.
pub(crate) struct Flow {
    /// The phases the supervisor can enter, each after every phase that can go to
    /// it (a topological order; among the ready ones, program order). A phase on a
    /// cycle (refused, E0455) and every phase only it leads to are left out.
    pub order: Vec<usize>,
    /// Per phase, the endings it is entered by: `(from, by_condition)`, each from
    /// a phase the supervisor can enter. The first phase is also entered at the
    /// start of the run.
    pub entered_by: Vec<Vec<(usize, bool)>>,
    /// Per phase, whether the supervisor can enter it.
    pub reachable: Vec<bool>,
}

impl Flow {
    /// The flow of `program`'s phases.
    pub(crate) fn of(program: &Program) -> Self {
        let n = program.phases.len();
        let reachable = program.phase_flow().reachable;
        let mut entered_by: Vec<Vec<(usize, bool)>> = vec![Vec::new(); n];
        for from in (0..n).filter(|i| reachable[*i]) {
            for (by_condition, step) in program.outcomes(from) {
                if let Step::Phase(to) = step {
                    entered_by[to].push((from, by_condition));
                }
            }
        }
        // Kahn's algorithm over the phases the supervisor can enter, taking the
        // earliest ready phase each time, so a flow without jumps keeps program
        // order.
        let mut waiting: Vec<usize> = entered_by
            .iter()
            .map(|edges| {
                let mut from: Vec<usize> = edges.iter().map(|e| e.0).collect();
                from.dedup();
                from.len()
            })
            .collect();
        let mut ready: std::collections::BTreeSet<usize> = (0..n)
            .filter(|i| reachable[*i] && waiting[*i] == 0)
            .collect();
        let mut order = Vec::with_capacity(n);
        while let Some(next) = ready.pop_first() {
            order.push(next);
            let mut to: Vec<usize> = program
                .successors(next)
                .into_iter()
                .filter_map(|s| match s {
                    Step::Phase(p) => Some(p),
                    _ => None,
                })
                .collect();
            to.sort_unstable();
            to.dedup();
            for p in to {
                waiting[p] -= 1;
                if waiting[p] == 0 {
                    ready.insert(p);
                }
            }
        }
        Self {
            order,
            entered_by,
            reachable,
        }
    }
}
