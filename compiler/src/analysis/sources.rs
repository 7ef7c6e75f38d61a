//! Active sources: primitives that can inject energy (a moving target, a hill
//! carried by a moving invader, a damper with a moving reference, a bias
//! force, a bias torque), for the passivity certificate.

use imp_runtime::program::*;

use super::common::{Region, motion_speed, norm, number, vector};
use super::definiteness::{largest_eigenvalue, matrix};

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
