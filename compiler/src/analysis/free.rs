//! Free directions (issue 13 §1): where a phase's valleys exert no restoring
//! force, and the damping that brings the end-point to rest there.
//!
//! A valley's stiffness may be positive semidefinite: along a zero
//! eigenvalue n (written as a zero gain, or named by `free n`) it exerts no
//! force, so its potential ½ eᵀ K e is still conservative and never negative
//! (curl-free and passive as before), but nothing holds the end-point at the
//! target along n. In a phase, a valley's free direction is a direction with
//! no restoring force when the phase's summed valley stiffness has none along
//! it either (nᵀ K n = 0; K is semidefinite, so K n = 0). Along it the
//! end-point is a damped mass: with damping b > 0 along n its velocity there
//! decays as e^(−b t / m) and it comes to rest wherever it is; with none it
//! keeps the velocity it had, which W0501 reports (the phase's summed damping
//! has a zero eigenvalue). `imp compile --explain` lists every such direction
//! with the damping along it.

use std::collections::HashMap;

use imp_runtime::program::*;

use super::Lowered;
use super::common::vector;
use crate::number::Scale;

/// The certificate lines of one phase: per direction with no restoring
/// force, the valleys free along it and the linear damping there.
pub(crate) fn free_reasons(
    phase: &Phase,
    lowered: &[Lowered<'_>],
    free_directions: &HashMap<String, Vec<Vec<f64>>>,
) -> Vec<String> {
    let n = phase
        .primitives
        .iter()
        .find_map(|p| match &p.field {
            Field::Valley { stiffness, .. } => Some(stiffness.len()),
            _ => None,
        })
        .unwrap_or(0);
    let along = |m: &Matrix, d: &[f64]| -> f64 {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| d[i] * m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0) * d[j])
                    .sum::<f64>()
            })
            .sum()
    };
    // The phase's summed valley stiffness and linear damping.
    let mut k_largest = 0.0f64;
    let mut directions: Vec<(Vec<f64>, Vec<&str>)> = Vec::new();
    for l in lowered {
        if let Field::Valley { stiffness, .. } = &l.primitive.field {
            k_largest = k_largest.max(stiffness.iter().flatten().fold(0.0, |a, x| a.max(x.abs())));
            for d in free_directions.get(&l.primitive.name).into_iter().flatten() {
                let name = l.primitive.name.as_str();
                match directions.iter_mut().find(|(e, _)| {
                    e.iter().zip(d).map(|(a, b)| a * b).sum::<f64>().abs() > 1.0 - 1e-9
                }) {
                    Some((_, names)) => names.push(name),
                    None => directions.push((d.clone(), vec![name])),
                }
            }
        }
    }
    let mut lines = Vec::new();
    for (d, names) in directions {
        let (mut k, mut b, mut nonlinear) = (0.0, 0.0, false);
        for l in lowered {
            match &l.primitive.field {
                Field::Valley {
                    stiffness, damping, ..
                } => {
                    k += along(stiffness, &d);
                    b += damping.as_ref().map_or(0.0, |m| along(m, &d));
                }
                Field::Damper { damping, .. } => b += along(damping, &d),
                Field::NonlinearDamper { .. } => nonlinear = true,
                _ => {}
            }
        }
        // Another valley holds the end-point along it: not free in the phase.
        if k > 1e-12 * k_largest {
            continue;
        }
        let valleys = names
            .iter()
            .map(|v| format!("`{v}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let damped = if b > 0.0 {
            format!(
                "damped there by {} (the velocity along it decays, the end-point comes to rest wherever it is)",
                Scale::for_values("N*s/m", &[b]).quantity(b)
            )
        } else if nonlinear {
            "no linear damping there; only the nonlinear dampers can bring it to rest (see W0501 or W0520 if they cannot)".to_string()
        } else {
            "not damped there: the end-point keeps whatever velocity it has along it (W0501)"
                .to_string()
        };
        lines.push(format!(
            "proved (closed form, eigenvalues): in phase `{}` no valley exerts a restoring force along {} (free in {valleys}); {damped}",
            phase.name,
            vector(&d, ""),
        ));
    }
    lines
}
