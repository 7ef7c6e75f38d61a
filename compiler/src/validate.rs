//! The runtime's validator on the `.imp` source: every way a lowered program
//! is not runnable (`Program::violations`, the single definition) becomes a
//! diagnostic with a code at the span the value came from, so the compiler
//! never writes a program the loader would refuse.

use imp_grammar::ast::Span;
use imp_runtime::program::{Place, Problem, Violation};

use crate::diag::Diag;
use crate::task::LoweredTask;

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
            Diag::NoEndpointInertia { span }
        }
        Problem::NotFinite(x) if x.is_nan() => Diag::NotANumber { what, span },
        Problem::NotFinite(_) => Diag::Overflow { what, span },
        Problem::NotPositive(x) => Diag::OutOfRange {
            what: format!("{what} must be positive, not {}", crate::explain::round(x)),
            help: "masses, lengths, inertias, radii, heights, margins, tolerances and time steps are positive".to_string(),
            span,
            label: "not positive".to_string(),
        },
        Problem::Negative(x) => Diag::OutOfRange {
            what: format!("{what} must not be negative, not {}", crate::explain::round(x)),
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
        Place::Phase { phase, .. } => task.phases.get(*phase).copied().unwrap_or(fallback),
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
