//! Active sources: primitives that can inject energy (a moving target, a hill
//! carried by a moving invader, a damper with a moving reference, a bias
//! force, a bias torque, a user potential or force field that reads the time
//! `t`), for the passivity certificate.

use imp_grammar::ast::Span;
use imp_runtime::expr::state_index;
use imp_runtime::program::{Expr as E, *};

use super::Lowered;
use super::common::{Region, motion_speed, norm, number, vector};
use super::definiteness::{largest_eigenvalue, matrix};
use crate::prove::{self, Budget, PolyObjective};
use crate::symbolic;

/// Boxes the branch and bound may enclose per bound of ∂U/∂t or |∂F/∂t|.
const RATE_BUDGET: Budget = Budget { boxes: 4_000 };

/// Whether a user field's expressions read the time since the phase began, `t`
/// (issue 13 §7): a potential, a force field or a nonlinear damper's force.
pub(crate) fn reads_time(field: &Field) -> bool {
    let t = state_index(Var::T);
    let any = |es: &[E]| es.iter().any(|e| prove::reads(e, t));
    match field {
        Field::Potential { potential, force } => prove::reads(potential, t) || any(force),
        Field::ForceField { force } | Field::NonlinearDamper { force } => any(force),
        _ => false,
    }
}

/// Where a field's expression is written, for a diagnostic about its `t`.
pub(crate) fn time_span(l: &Lowered<'_>) -> Span {
    let prop = match l.primitive.field {
        Field::Potential { .. } => "potential",
        _ => "force",
    };
    l.props.get(prop).copied().unwrap_or(l.head)
}

/// What bounds the power a time-varying field puts in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rate {
    /// At most this, W.
    Bounded(f64),
    /// The derivative by `t` has no symbolic form (`abs`, `min`, `max` of `t`).
    NoDerivative,
    /// The derivative is too deep for the runtime's evaluator.
    TooDeep,
    /// Its enclosure over the workspace and the phase's times is not finite.
    Unbounded,
}

/// A rigorous upper bound of the power a time-varying field puts in, W, over the
/// region and every time 0 ≤ t ≤ `region.time` (+∞ where it cannot be bounded; 0
/// for a field that does not read `t`). See [`rate`].
pub(crate) fn time_power(field: &Field, region: &Region) -> f64 {
    match rate(field, region) {
        Rate::Bounded(p) => p,
        _ => f64::INFINITY,
    }
}

/// The power bound of a time-varying field, or why it has none.
///
/// With the storage E = ½ vᵀMv + U(x, t), dE/dt = v · F_others + ∂U/∂t: a
/// potential puts in at most max ∂U/∂t. A force field curl-free at each t has the
/// potential U_c(x, t) = −∫ F · dl along the segment from any point c of the region
/// to x, and ∂U_c/∂t = −∫ ∂F/∂t · dl is at most max |∂F/∂t| times the region's
/// diagonal. The derivative is symbolic, its bound interval branch and bound.
pub(crate) fn rate(field: &Field, region: &Region) -> Rate {
    if !reads_time(field) {
        return Rate::Bounded(0.0);
    }
    let upper = |e: &E| -> Rate {
        let b = prove::restrict(region.states(&[], &[]), &[e]);
        let Ok(f) = PolyObjective::new(e) else {
            return Rate::TooDeep;
        };
        let m = prove::maximize(&f, &b, 1e-6, RATE_BUDGET);
        let top = m.upper.max(m.lower);
        if top.is_finite() {
            Rate::Bounded(top.max(0.0))
        } else {
            Rate::Unbounded
        }
    };
    match field {
        Field::Potential { potential, .. } => match symbolic::derivative(potential, Var::T) {
            Some(rate) => upper(&rate),
            None => Rate::NoDerivative,
        },
        Field::ForceField { force } => {
            let rates: Option<Vec<E>> = force
                .iter()
                .map(|f| symbolic::derivative(f, Var::T))
                .collect();
            let Some(rates) = rates else {
                return Rate::NoDerivative;
            };
            let squares = rates
                .into_iter()
                .map(|r| E::Pow(Box::new(r), 2.0))
                .reduce(|a, b| E::Add(Box::new(a), Box::new(b)));
            let Some(squares) = squares else {
                return Rate::Bounded(0.0);
            };
            match upper(&E::Call(Func::Sqrt, vec![squares])) {
                Rate::Bounded(most) => Rate::Bounded(most * region.diagonal()),
                other => other,
            }
        }
        // A nonlinear damper is proved passive at every t: it puts nothing in.
        _ => Rate::Bounded(0.0),
    }
}

/// Why a field's time variation has no power bound, for E0124, and the remedy
/// (`None` when it has a bound).
pub(crate) fn unbounded_power(field: &Field, region: &Region) -> Option<(String, &'static str)> {
    let rate_name = match field {
        Field::Potential { .. } => "∂U/∂t",
        _ => "|∂F/∂t|",
    };
    Some(match rate(field, region) {
        Rate::Bounded(p) if p.is_finite() => return None,
        Rate::Bounded(_) | Rate::Unbounded => (
            format!(
                "{rate_name} has no finite bound over the workspace and those times (it overflows, or divides by zero)"
            ),
            "write a time dependence whose derivative stays finite over the phase, such as `sin(t * 2 rad/s)` or a polynomial in `t`",
        ),
        Rate::NoDerivative => (
            format!("{rate_name} has no symbolic form: `abs`, `min` and `max` of `t` have none"),
            "write it smoothly, for example `(1 - exp(-t / 1 s))` for a ramp that levels off",
        ),
        Rate::TooDeep => (
            format!(
                "{rate_name} is nested too deep for the controller's evaluator ({} values at once)",
                imp_runtime::expr::MAX_STACK
            ),
            "write the expression in fewer levels",
        ),
    })
}

/// A user potential or force field that reads `t`: it puts in at most
/// [`time_power`] W, so at most that times the longest phase it can act in, J.
pub(crate) fn time_varying(field: &Field, name: &str, region: &Region) -> ActiveSource {
    let power = time_power(field, region);
    let bounded = power.is_finite();
    let energy = power * region.time;
    let (rate, of) = match field {
        Field::Potential { .. } => ("∂U/∂t", "its potential"),
        _ => ("|∂F/∂t| times the workspace diagonal", "its force"),
    };
    ActiveSource {
        primitive: name.to_string(),
        kind: "time-varying field".to_string(),
        energy: (bounded && energy.is_finite()).then_some(energy),
        power: bounded.then_some(power),
        note: if bounded {
            format!(
                "{of} changes with the time t: it puts in at most {rate} = {} W over the workspace, for t up to the {} s its phases last",
                number(power),
                number(region.time)
            )
        } else {
            format!("{of} changes with the time t, and {rate} has no bound over the workspace")
        },
    }
}

/// A valley whose target moves: its power is at most its force times the
/// target's speed, W.
pub(crate) fn moving_target(
    name: &str,
    motion: &Motion,
    stiffness: &Matrix,
    bound: Option<f64>,
    region: &Region,
) -> ActiveSource {
    let speed = motion_speed(motion);
    let force = bound.unwrap_or_else(|| largest_eigenvalue(stiffness) * region.diagonal());
    ActiveSource {
        primitive: name.to_string(),
        kind: "moving target".to_string(),
        energy: None,
        power: Some(force * speed),
        note: format!(
            "the target moves at {}{}; the valley's force is at most {} N{}",
            if timed(motion).is_empty() {
                ""
            } else {
                "up to "
            },
            pace(motion, speed),
            number(force),
            if bound.is_some() {
                " (its bound)"
            } else {
                " over the workspace"
            }
        ),
    }
}

/// How a motion's timing sets its peak speed, for `--explain`: nothing at constant
/// speed (the peak is the length over the time), else the rule (issue 13 §7).
fn timed(motion: &Motion) -> String {
    match &motion.path {
        Path::MinimumJerk { points } => {
            let length: f64 = points
                .windows(2)
                .map(|w| super::common::distance(&w[0], &w[1]))
                .sum();
            format!(
                " (minimum jerk: peak 1.875 L/T, L = {} m, T = {} s)",
                number(length),
                number(motion.time)
            )
        }
        Path::Spline { .. } => " (the spline's peak speed)".to_string(),
        _ => String::new(),
    }
}

/// A motion's peak speed in words: `0.1581 m/s`, with its rule when the timing is
/// not constant.
fn pace(motion: &Motion, speed: f64) -> String {
    format!("{} m/s{}", number(speed), timed(motion))
}

/// An orientation valley whose target turns at ω₀ = θ/T: its elastic torque is at most
/// 2 λmax(K) (|τ| ≤ 2 λmax(K) |ε|, |ε| ≤ 1) and its damping's drag towards ω₀ injects
/// at most D ω₀ · ω₀ / 4, so its power is at most `2 λmax(K) ω₀ + λmax(D) ω₀² / 4`, W.
pub(crate) fn turning_target(
    name: &str,
    stiffness: &Matrix,
    damping: Option<&Matrix>,
    speed: f64,
) -> ActiveSource {
    let torque = 2.0 * largest_eigenvalue(stiffness);
    let drag = damping.map_or(0.0, largest_eigenvalue);
    ActiveSource {
        primitive: name.to_string(),
        kind: "turning target".to_string(),
        energy: None,
        power: Some(torque * speed + 0.25 * drag * speed * speed),
        note: format!(
            "the target turns at {} rad/s; the valley's torque is at most {} N*m (2 lambda_max(K))",
            number(speed),
            number(torque)
        ),
    }
}

/// A hill that follows a moving invader: its power is at most its peak force
/// times the invader's speed, W.
pub(crate) fn moving_invader(name: &str, invader: &Invader, peak: f64) -> ActiveSource {
    let speed = motion_speed(&invader.motion);
    ActiveSource {
        primitive: name.to_string(),
        kind: "moving invader".to_string(),
        energy: None,
        power: Some(peak * speed),
        note: format!(
            "follows `{}` at up to {}; its force is at most {} N",
            invader.name,
            pace(&invader.motion, speed),
            number(peak)
        ),
    }
}

/// D (v₀ − v) with v₀ ≠ 0 drives the end-point towards v₀, like a conveyor:
/// it can inject at most D v₀ · v₀ / 4 of power, W.
pub(crate) fn moving_reference(name: &str, damping: &Matrix, reference: &[f64]) -> ActiveSource {
    let v0 = nalgebra::DVector::from_column_slice(reference);
    let push = matrix(damping) * &v0;
    ActiveSource {
        primitive: name.to_string(),
        kind: "moving reference".to_string(),
        energy: None,
        power: Some(0.25 * push.dot(&v0)),
        note: format!(
            "drags the end-point towards {}; at most D v₀ · v₀ / 4 of power",
            vector(reference, "m/s")
        ),
    }
}

/// A constant bias force: the work it does is at most its magnitude times the
/// workspace diagonal, J.
pub(crate) fn bias(name: &str, force: &[f64], region: &Region) -> ActiveSource {
    let f = norm(force);
    ActiveSource {
        primitive: name.to_string(),
        kind: "bias force".to_string(),
        energy: Some(f * region.diagonal()),
        power: None,
        note: format!(
            "{} N times the distance travelled, at most the {} m diagonal of the workspace",
            number(f),
            number(region.diagonal())
        ),
    }
}

/// A constant bias torque (issue 12): its work `τ_b · ∫ ω dt` has no bound, since no
/// workspace bounds how far the end-point turns (a torque larger than its valleys can
/// hold spins it up without end), and neither has its power `τ_b · ω`.
pub(crate) fn bias_torque(name: &str, torque: &[f64]) -> ActiveSource {
    ActiveSource {
        primitive: name.to_string(),
        kind: "bias torque".to_string(),
        energy: None,
        power: None,
        note: format!(
            "{} N*m times the angle turned, which no workspace bounds",
            number(norm(torque))
        ),
    }
}
