//! Dynamic stability: every phase with an elastic field damps every direction.
//!
//! Proved, not sampled: the linear damping of valleys and dampers is summed
//! in closed form; a nonlinear damper F(x, v) adds its damping at small
//! speeds, −∂F/∂v at v = 0, whose entries are enclosed by interval
//! arithmetic over the workspace, and Weyl's inequality bounds the smallest
//! eigenvalue of the interval matrix.

use imp_grammar::ast::Span;
use imp_runtime::program::{Expr as E, *};

use super::common::{Region, vector};
use super::definiteness::{eigen, symmetric_part};
use super::{Lowered, Sink};
use crate::diag::Diag;
use crate::prove::{self, Interval};
use crate::symbolic;

/// How a phase's damping was settled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Damped {
    /// No elastic field: nothing to damp.
    NothingElastic,
    /// Every direction damped, from linear gains alone (closed form).
    Exact,
    /// Every direction damped, with a nonlinear damper's interval bound.
    Bounded,
    /// An undamped direction (W0501) or not settled (W0520).
    Failed,
}

/// Warns when an elastic field has no dissipation along some direction: the
/// end-point can oscillate without end (Hogan: "the complete impedance must
/// be planned, not just the elastic behavior"). A direction is damped when
/// the smallest eigenvalue of the symmetric part of the summed damping at
/// small speeds is positive at every point of the workspace.
pub(crate) fn stability(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    space: usize,
    region: &Region,
) -> Damped {
    let mut lo = vec![vec![0.0; space]; space];
    let mut hi = vec![vec![0.0; space]; space];
    let mut elastic: Option<Span> = None;
    // Passive nonlinear dampers whose damping at v = 0 has no finite
    // enclosure: their linearisation is positive semidefinite (v · F ≤ 0 near
    // v = 0), so leaving them out can only understate the damping.
    let mut left_out: Vec<&str> = Vec::new();
    let add = |lo: &mut Matrix, hi: &mut Matrix, m: &Matrix| {
        for i in 0..space {
            for j in 0..space {
                let v = m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0);
                lo[i][j] += v;
                hi[i][j] += v;
            }
        }
    };
    for l in lowered {
        match &l.primitive.field {
            Field::Valley { damping, .. } => {
                elastic.get_or_insert(l.head);
                if let Some(m) = damping {
                    add(&mut lo, &mut hi, m);
                }
            }
            Field::Hill { .. } | Field::Potential { .. } | Field::ForceField { .. } => {
                elastic.get_or_insert(l.head);
            }
            Field::Damper { damping, .. } => add(&mut lo, &mut hi, damping),
            Field::NonlinearDamper { force } => match small_speed_damping(force, space, region) {
                Some(d) => {
                    for i in 0..space {
                        for j in 0..space {
                            lo[i][j] += d[i][j].lo;
                            hi[i][j] += d[i][j].hi;
                        }
                    }
                }
                None => left_out.push(&l.primitive.name),
            },
            _ => {}
        }
    }
    let Some(span) = elastic else {
        return Damped::NothingElastic;
    };
    // Centre and radius of the interval matrix; Weyl: every matrix within
    // the radius has λmin within ‖R‖₂ ≤ ‖R‖_F of the centre's.
    let centre: Matrix = (0..space)
        .map(|i| (0..space).map(|j| 0.5 * (lo[i][j] + hi[i][j])).collect())
        .collect();
    let radius: f64 = (0..space)
        .flat_map(|i| (0..space).map(move |j| (i, j)))
        .map(|(i, j)| {
            // The symmetric part's entry (D_ij + D_ji)/2 has the mean radius.
            0.25 * ((hi[i][j] - lo[i][j]) + (hi[j][i] - lo[j][i]))
        })
        .map(|r| r * r)
        .sum::<f64>()
        .sqrt();
    let pairs = eigen(&symmetric_part(&centre));
    let scale = pairs.last().map_or(0.0, |p| p.0.abs());
    let threshold = 1e-9 * scale.max(1e-12);
    let Some((l, dir)) = pairs.first() else {
        return Damped::Exact;
    };
    // The eigen solver's own rounding, relative to the largest eigenvalue.
    let slack = 1e-12 * scale + radius * (1.0 + 1e-12);
    if l - slack > threshold {
        return if radius > 0.0 {
            Damped::Bounded
        } else {
            Damped::Exact
        };
    }
    if l + slack <= threshold && left_out.is_empty() {
        lw.diags.push(Diag::Undamped {
            phase: phase.name.clone(),
            direction: vector(dir, ""),
            span,
        });
        return Damped::Failed;
    }
    let reason = if left_out.is_empty() {
        format!(
            "the smallest eigenvalue of the damping at small speeds lies within {} N*s/m of zero over the workspace, and its sign was not settled",
            super::common::number(slack)
        )
    } else {
        format!(
            "the damping at small speeds of {} has no finite bound at v = 0 over the workspace, and without it the direction {} is undamped",
            left_out
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
            vector(dir, "")
        )
    };
    lw.diags.push(Diag::NotProved {
        property: format!("every direction of phase `{}` is damped", phase.name),
        reason,
        span,
    });
    Damped::Failed
}

/// The damping matrix of a nonlinear damper at small speeds,
/// D_ji = −∂F_j/∂v_i at v = 0, enclosed over the workspace (positions in the
/// region, velocity zero); `None` where a derivative has no symbolic form
/// or no finite enclosure.
fn small_speed_damping(force: &[E], space: usize, region: &Region) -> Option<Vec<Vec<Interval>>> {
    let vel = [Var::Vx, Var::Vy, Var::Vz];
    let at_rest = region.states(&[0.0; 3], &[0.0; 3]);
    let mut d = vec![vec![Interval::point(0.0); space]; space];
    for (j, f) in force.iter().enumerate().take(space) {
        for (i, v) in vel.iter().enumerate().take(space) {
            let derivative = symbolic::derivative(f, *v)?;
            let e = prove::enclose(&derivative, &prove::restrict(at_rest, &[&derivative]));
            if e.nan || !e.lo.is_finite() || !e.hi.is_finite() {
                return None;
            }
            d[j][i] = Interval::new(-e.hi, -e.lo);
        }
    }
    Some(d)
}
