//! The runtime's validator on the `.imp` source: every way a lowered program
//! is not runnable (`Program::violations`, the single definition) becomes a
//! diagnostic with a code at the span the value came from, so the compiler
//! never writes a program the loader would refuse.

use imp_grammar::ast::Span;
use imp_runtime::program::{Place, Problem, RobotSpec, Violation};
use imp_runtime::sim::{RunOptions, RuntimeError, Simulation};
use miette::Diagnostic as _;

use crate::diag::Diag;
use crate::task::{LoweredTask, RobotInfo};

/// Maps every violation of the task's program to a diagnostic, except those
/// the analyses report better themselves (a finite matrix that is not
/// symmetric or definite: E0501–E0503). Where the end-point, robot or world
/// are invalid, the primitives' violations (their gains derive from them) are
/// not reported again, and each span gets its first violation only (one
/// mistake, one diagnostic: a zero tolerance makes stiffness and damping
/// infinite).
pub(crate) fn validate(task: &LoweredTask) -> Vec<Diag> {
    let violations = task.program.violations();
    let upstream = violations
        .iter()
        .any(|v| matches!(v.place, Place::Item { section, .. } if section != "limit"));
    let mut diags = Vec::new();
    for v in &violations {
        if upstream && matches!(v.place, Place::Primitive { .. }) {
            continue;
        }
        match v.problem {
            Problem::NotSymmetric(..) | Problem::NotDefinite(_) | Problem::NotSemidefinite(_) => {}
            _ => {
                let d = diagnostic(task, v);
                if !diags.iter().any(|old: &Diag| old.span() == d.span()) {
                    diags.push(d);
                }
            }
        }
    }
    diags
}

/// The diagnostic for one violation, at its source.
pub(crate) fn diagnostic(task: &LoweredTask, v: &Violation) -> Diag {
    let span = span_of(task, &v.place);
    let what = v.what.clone();
    match v.problem {
        // A task with orientation needs the I of eq. (4) (issue 12).
        Problem::Size(_)
            if matches!(&v.place, Place::Item { section: "endpoint", slot } if slot == "inertia") =>
        {
            Diag::NoEndpointInertia {
                what: rotational_field(&task.program).to_string(),
                span,
            }
        }
        // Grasps and releases out of order, and where a workpiece waits (issue 13 §5).
        Problem::Size(ref problem)
            if matches!(&v.place, Place::Phase { slot, .. } if *slot == "grasp" || *slot == "release") =>
        {
            Diag::PayloadSequence {
                what,
                problem: problem.clone(),
                fix: if problem.contains("already held") {
                    "release it in a phase before this one, or remove this `grasp`".to_string()
                } else {
                    "grasp it in a phase before this one, or remove this `release`".to_string()
                },
                span,
            }
        }
        // The phase flow (issue 13 §6): a cycle, or a jump with the wrong payload.
        Problem::Size(ref problem)
            if matches!(&v.place, Place::Phase { slot, .. } if slot.ends_with(" then")) =>
        {
            match problem.strip_prefix("the phases form a cycle: ") {
                Some(cycle) => Diag::PhaseCycle {
                    cycle: cycle.to_string(),
                    span,
                },
                None if problem.starts_with("goes to phase") => Diag::PayloadFlow {
                    what,
                    problem: problem.clone(),
                    span,
                },
                None => Diag::Unrunnable {
                    message: v.message(),
                    span,
                },
            }
        }
        Problem::Size(ref problem)
            if matches!(&v.place, Place::Item { section: "world", slot } if slot == "workpiece") =>
        {
            Diag::WorkpieceAt {
                what,
                problem: problem.clone(),
                span,
            }
        }
        Problem::NotFinite(x) if x.is_nan() => Diag::NotANumber { what, span },
        Problem::NotFinite(_) => Diag::Overflow { what, span },
        Problem::NotPositive(x) => Diag::OutOfRange {
            what: format!("{what} must be positive, not {}", crate::number::number(x)),
            help: "masses, lengths, inertias, radii, heights, margins, tolerances and time steps are positive".to_string(),
            span,
            label: "not positive".to_string(),
        },
        Problem::Negative(x) => Diag::OutOfRange {
            what: format!("{what} must not be negative, not {}", crate::number::number(x)),
            help: "gains, friction and noise strengths are zero or positive".to_string(),
            span,
            label: "negative".to_string(),
        },
        _ => Diag::Unrunnable {
            message: v.message(),
            span,
        },
    }
}

/// The span a place's value came from: the property, else what it was
/// derived from (a tolerance, an admittance, the head's value), else the
/// statement or the task.
fn span_of(task: &LoweredTask, place: &Place) -> Span {
    let fallback = task.body;
    match place {
        Place::Program => fallback,
        Place::Item { section, slot } => task
            .items
            .get(&format!("{section}.{slot}"))
            .or_else(|| task.items.get(*section))
            .copied()
            .unwrap_or(fallback),
        Place::Phase { phase, slot } => task
            .items
            .get(&format!("phase.{phase}.{slot}"))
            .or_else(|| task.phases.get(*phase))
            .copied()
            .unwrap_or(fallback),
        Place::Primitive { phase, index, slot } => {
            let Some(p) = task.spans.get(*phase).and_then(|s| s.get(*index)) else {
                return fallback;
            };
            [*slot, "", "tolerance", "admittance"]
                .iter()
                .find_map(|s| p.props.get(*s))
                .copied()
                .unwrap_or(p.head)
        }
    }
}

/// E0550: the simulator's own setup and first control tick on the finished
/// program (`Simulation::new` and one `step`, the code `imp run` runs), so
/// that a program the runtime would refuse before it moves (a model error of
/// −100 %, a bias force beyond the controller's limit, a start whose joint
/// values are absurd) is refused here, at its source, with the runtime's
/// reason.
pub(crate) fn preflight(task: &LoweredTask, info: &RobotInfo) -> Option<Diag> {
    // The compiler does no IO: a URDF robot runs on the text lowering read.
    if matches!(task.program.robot, RobotSpec::Urdf { .. }) && info.urdf.is_none() {
        return None;
    }
    let options = RunOptions {
        urdf: info.urdf.clone(),
        max_steps: Some(u64::MAX),
        ..RunOptions::default()
    };
    let error = match Simulation::new(&task.program, &options) {
        Ok(mut sim) => sim.step().err()?,
        Err(e) => e,
    };
    // What the run's step decides (`imp run --dt`, `--max-steps`) is the
    // run's business, not the program's: a wall too stiff or an invader too
    // fast for the declared step runs at a smaller one. A condition decided
    // before the run is refused by `imp run` itself, before anything moves
    // (E1024).
    // Without a declared start the run starts at the default one, which no
    // one chose: what it would meet there is `imp run`'s to say.
    let start_dependent = matches!(
        error,
        RuntimeError::Mismatch { .. }
            | RuntimeError::UnsafeState { .. }
            | RuntimeError::StartInsideWall { .. }
            | RuntimeError::StartInsideHill { .. }
            // A first phase's grasp at the start (issue 13 §5).
            | RuntimeError::GraspMissed { .. }
    );
    if start_dependent && !task.items.contains_key("world.start") {
        return None;
    }
    if matches!(
        error,
        RuntimeError::Options { .. }
            // A primitive the runtime cannot build is one lowering refused.
            | RuntimeError::Primitive { .. }
            | RuntimeError::WallTooStiff { .. }
            | RuntimeError::InvaderTooFast { .. }
            | RuntimeError::DecidedCondition { .. }
    ) {
        return None;
    }
    let item = |key: &str| {
        task.items
            .get(key)
            .or_else(|| task.items.get(key.split('.').next().unwrap_or(key)))
            .copied()
    };
    let primitive = |name: &str| {
        task.program
            .phases
            .iter()
            .zip(&task.spans)
            .flat_map(|(p, s)| p.primitives.iter().zip(s))
            .find(|(p, _)| p.name == name)
            .map(|(_, s)| s.head)
    };
    let phase = |name: &str| {
        task.program
            .phases
            .iter()
            .zip(&task.phases)
            .find(|(p, _)| p.name == name)
            .map(|(_, s)| *s)
    };
    let (span, label) = match &error {
        RuntimeError::Primitive { primitive: p, .. }
        | RuntimeError::UnsafeField { primitive: p, .. } => {
            (primitive(p), "the field the controller refuses")
        }
        RuntimeError::StartInsideHill { hill, .. } => {
            (primitive(hill), "the end-point starts inside it")
        }
        RuntimeError::UnknownValley { phase: p, .. }
        | RuntimeError::DecidedCondition { phase: p, .. } => (phase(p), "in this phase"),
        RuntimeError::ModelErrorRange { .. } => (item("world.model"), "refused by the simulator"),
        RuntimeError::WallTooStiff { .. } => (item("world.wall"), "refused by the simulator"),
        RuntimeError::InvaderTooFast { .. } => (item("world.invader"), "refused by the simulator"),
        RuntimeError::Mismatch { .. }
        | RuntimeError::UnsafeState { .. }
        | RuntimeError::StartInsideWall { .. } => {
            (item("world.start"), "the start the simulator refuses")
        }
        _ => (item("robot"), "refused by the simulator"),
    };
    let code = error.code().map_or_else(String::new, |c| c.to_string());
    // The runtime's help speaks of a run; here nothing has moved: the compiler
    // ran the setup and first tick `imp run` would, and refuses what they
    // refuse. An error met by holding a safe torque gives that torque and the
    // remedy apart, and the help says what `imp run` would do.
    let help = match error.safe_torque() {
        Some((torque, remedy)) => format!(
            "`imp run` would stop at once, holding {}; {remedy}",
            torque.words()
        ),
        None => error.help().map_or_else(String::new, |h| h.to_string()),
    };
    Some(Diag::WouldNotRun {
        code,
        message: error.to_string(),
        help,
        span: span.unwrap_or(task.body),
        label: label.to_string(),
    })
}

/// The first rotational field of a program, in words, for E0431: what needs the
/// end-point inertia.
fn rotational_field(program: &imp_runtime::program::Program) -> &'static str {
    use imp_runtime::program::Field;
    let first = program
        .phases
        .iter()
        .flat_map(|p| &p.primitives)
        .find(|p| p.field.is_rotational());
    match first.map(|p| &p.field) {
        Some(Field::RotationalDamper { .. }) => "a rotational damper",
        Some(Field::BiasTorque { .. }) => "a bias torque",
        _ => "a valley with an orientation",
    }
}
