//! Sampled-data stability: each phase's stiffness and damping against the
//! control period dt (E0570, E0571).
//!
//! The controller is a sampled system. At each tick t_k it evaluates the
//! fields at the measured state and the torque that makes the end-point
//! behave like `M dV/dt = F` (eq. 12); the plant then integrates the arm with
//! that torque held until the next tick (zero-order hold, `runtime/src/sim/
//! plant.rs`). Linearised about a rest point, along a direction d with
//! stiffness k, damping b and commanded mass m, the end-point is a mass under
//! a force held over each period:
//!
//! ```text
//! x_{k+1} = x_k + dt v_k + dt²/2 u_k,   v_{k+1} = v_k + dt u_k,   u_k = −(k x_k + b v_k)/m
//! ```
//!
//! With a = k dt²/m and c = b dt/m the transition matrix has trace 2 − a/2 − c
//! and determinant 1 − c + a/2. The Jury (Schur–Cohn) conditions for both
//! roots of z² − T z + D inside the unit circle are |D| < 1, 1 − T + D > 0 and
//! 1 + T + D > 0, that is a > 0 and
//!
//! ```text
//! k·dt/2 < b < 2·m/dt
//! ```
//!
//! which together imply ω·dt < 2 with ω = √(k/m), the discrete limit of the
//! sampled spring. The lower bound is the passivity condition of Colgate and
//! Schenkel for a virtual spring sampled with a zero-order hold (J. E.
//! Colgate, G. Schenkel, "Passivity of a class of sampled-data systems:
//! application to haptic interfaces", J. Robotic Systems 14(1), 1997: b >
//! K·T/2 + |B|), here with the controller's own damper as the dissipation:
//! over one period the held spring force does k·Δx²/2 more work than the
//! continuous potential stores (the hold lags by half a period, which acts as
//! a negative damping −k·dt/2), and the damper, held too, removes b·v_k·Δx ≈
//! b·v²·dt. Below the bound the energy grows every swing. The upper bound is
//! the sampled damper's own limit: with b·dt/m > 2 the held damping force
//! reverses the velocity by more than it had, every period.
//!
//! What it covers: the linear part of every valley (a force-bounded valley's
//! stiffness near its bottom, a moving valley's stiffness about its target)
//! and the linear damping of valleys and dampers, summed per phase; the mass
//! is the commanded end-point mass M plus the workpiece the phase holds when the
//! controller senses the interface force (eq. 10: the loop then moves M + m_w;
//! issue 13 §5), else M alone (a workpiece only adds mass, which leaves the lower
//! bound unchanged and loosens the upper one). For an anisotropic M
//! the directions are the eigenvectors of M^-1/2 K M^-1/2; along each the
//! damping is the projection of the phase's damping on it, which is exact when
//! the damping shares the stiffness's directions (a scalar damping, the
//! damping a tolerance derives, per-axis gains). Not covered: hills, user
//! potentials and force fields (their stiffness depends on the position),
//! joint-space primitives, and nonlinear dampers (a phase with one is not
//! checked against the lower bound, since its damping is not counted). Walls
//! are continuous springs of the plant, integrated between ticks, and are not
//! sampled by the controller. A direction with no damping at all is W0501's.

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::common::vector;
use super::definiteness::eigen;
use super::{Lowered, Sink};
use crate::diag::Diag;
use crate::number::Scale;

/// One direction of a phase where the sampled loop is unstable, as found by
/// [`sampled_limits`]: the direction (unit, world frame) and the phase's
/// stiffness (N/m), damping (N·s/m) and mass (kg) along it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Violation {
    pub direction: Vec<f64>,
    pub stiffness: f64,
    pub damping: f64,
    pub mass: f64,
    /// Which bound breaks.
    pub bound: Bound,
}

/// The bound of `k·dt/2 < b < 2·m/dt` that a direction breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Bound {
    /// b ≤ k·dt/2: the held spring injects more than the damper removes.
    Spring,
    /// b ≥ 2·m/dt: the held damper overshoots.
    Damper,
}

/// The sampled-loop conditions of the module documentation for summed
/// stiffness `k` (N/m) and damping `d` (N·s/m) matrices, the commanded mass
/// per axis `mass` (kg) and the period `dt` (s). `spring_checked` is false
/// when the phase has damping the sum does not count (a nonlinear damper):
/// then only the damper's bound is checked. Returns every direction that
/// breaks a bound, at most one per bound (the worst).
pub(crate) fn sampled_limits(
    k: &Matrix,
    d: &Matrix,
    mass: &[f64],
    dt: f64,
    spring_checked: bool,
) -> Vec<Violation> {
    let n = k.len();
    let inv_sqrt: Vec<f64> = (0..n)
        .map(|i| 1.0 / mass.get(i).copied().unwrap_or(1.0).sqrt())
        .collect();
    // M^-1/2 A M^-1/2, symmetrised.
    let scaled = |a: &Matrix| -> Matrix {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| 0.5 * (a[i][j] + a[j][i]) * inv_sqrt[i] * inv_sqrt[j])
                    .collect()
            })
            .collect()
    };
    let (ks, ds) = (scaled(k), scaled(d));
    let quad = |a: &Matrix, u: &[f64]| -> f64 {
        (0..n)
            .map(|i| (0..n).map(|j| u[i] * a[i][j] * u[j]).sum::<f64>())
            .sum()
    };
    // A direction u of the scaled coordinates as a unit world direction, and
    // the factor 1/|M^-1/2 u|² that turns scaled gains into physical ones
    // along it (dᵀ K d = uᵀ K̃ u / |M^-1/2 u|², dᵀ M d = 1 / |M^-1/2 u|²).
    let physical = |u: &[f64]| -> (Vec<f64>, f64) {
        let w: Vec<f64> = (0..n).map(|i| u[i] * inv_sqrt[i]).collect();
        let len2: f64 = w.iter().map(|x| x * x).sum();
        let len = len2.sqrt();
        (w.iter().map(|x| x / len).collect(), 1.0 / len2)
    };
    let mut found = Vec::new();

    // Lower bound along each stiff direction: β > ω² dt / 2 with ω² the
    // eigenvalue of K̃ and β the damping of D̃ along its eigenvector. The worst
    // direction is the one with the smallest ratio β / (ω² dt / 2).
    if spring_checked {
        let mut worst: Option<(f64, Violation)> = None;
        for (omega2, u) in eigen(&ks) {
            let beta = quad(&ds, &u);
            // No stiffness: nothing sampled to inject; no damping: W0501's.
            if omega2 <= 0.0 || beta <= 0.0 {
                continue;
            }
            let ratio = beta / (0.5 * omega2 * dt);
            if ratio <= 1.0 && worst.as_ref().is_none_or(|(r, _)| ratio < *r) {
                let (direction, factor) = physical(&u);
                worst = Some((
                    ratio,
                    Violation {
                        direction,
                        stiffness: omega2 * factor,
                        damping: beta * factor,
                        mass: factor,
                        bound: Bound::Spring,
                    },
                ));
            }
        }
        found.extend(worst.map(|(_, v)| v));
    }

    // Upper bound along the most damped direction: μ dt < 2 with μ the largest
    // eigenvalue of D̃.
    if let Some((mu, u)) = eigen(&ds).into_iter().last()
        && mu * dt >= 2.0
    {
        let (direction, factor) = physical(&u);
        found.push(Violation {
            stiffness: quad(&ks, &u) * factor,
            damping: mu * factor,
            mass: factor,
            direction,
            bound: Bound::Damper,
        });
    }
    found
}

/// Checks one phase: sums its valleys' stiffness and its linear damping, and
/// reports E0570 or E0571 for a direction that breaks `k·dt/2 < b < 2·m/dt`,
/// labelled at the primitive that contributes most along it and at the
/// world's `dt` when it was written (`dt_span`).
pub(crate) fn check_phase(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    mass: &[f64],
    dt: f64,
    dt_span: Option<Span>,
) {
    let n = mass.len();
    let mut k = vec![vec![0.0; n]; n];
    let mut d = vec![vec![0.0; n]; n];
    let mut nonlinear = false;
    let add = |sum: &mut Matrix, m: &Matrix| {
        for (i, row) in sum.iter_mut().enumerate() {
            for (j, s) in row.iter_mut().enumerate() {
                *s += m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0);
            }
        }
    };
    for l in lowered {
        match &l.primitive.field {
            Field::Valley {
                stiffness, damping, ..
            } => {
                add(&mut k, stiffness);
                if let Some(m) = damping {
                    add(&mut d, m);
                }
            }
            Field::Damper { damping, .. } => add(&mut d, damping),
            Field::NonlinearDamper { .. } => nonlinear = true,
            _ => {}
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return;
    }
    for v in sampled_limits(&k, &d, mass, dt, !nonlinear) {
        // The primitive that contributes most along the direction: stiffness
        // for the spring's bound, damping for the damper's.
        let along = |m: &Matrix| -> f64 {
            (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            v.direction[i]
                                * m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0)
                                * v.direction[j]
                        })
                        .sum::<f64>()
                })
                .sum()
        };
        let contribution = |l: &Lowered<'_>| -> f64 {
            match (&l.primitive.field, v.bound) {
                (Field::Valley { stiffness, .. }, Bound::Spring) => along(stiffness),
                (
                    Field::Valley {
                        damping: Some(m), ..
                    },
                    Bound::Damper,
                )
                | (Field::Damper { damping: m, .. }, Bound::Damper) => along(m),
                _ => f64::NEG_INFINITY,
            }
        };
        let Some(dominant) = lowered
            .iter()
            .max_by(|a, b| contribution(a).total_cmp(&contribution(b)))
        else {
            continue;
        };
        let slot = match v.bound {
            Bound::Spring => "stiffness",
            Bound::Damper => "damping",
        };
        let span = dominant
            .props
            .get(slot)
            .or_else(|| dominant.props.get(""))
            .copied()
            .unwrap_or(dominant.head);
        let direction = vector(&v.direction, "");
        let time = |s: f64| Scale::for_values("s", &[s]).quantity(s);
        let damping = |values: &[f64]| Scale::for_values("N*s/m", values);
        match v.bound {
            Bound::Spring => {
                let limit = 0.5 * v.stiffness * dt;
                let b = damping(&[v.damping, limit]);
                let stiffness = Scale::for_values("N/m", &[v.stiffness, 2.0 * v.damping / dt]);
                lw.diags.push(Diag::SampledSpring {
                    phase: phase.name.clone(),
                    direction,
                    damping: b.quantity(v.damping),
                    limit: b.quantity(limit),
                    stiffness: stiffness.quantity(v.stiffness),
                    stiffness_max: stiffness.quantity(2.0 * v.damping / dt),
                    dt: time(dt),
                    dt_max: time(2.0 * v.damping / v.stiffness),
                    name: dominant.primitive.name.clone(),
                    span,
                    dt_span,
                });
            }
            Bound::Damper => {
                let limit = 2.0 * v.mass / dt;
                let b = damping(&[v.damping, limit]);
                lw.diags.push(Diag::SampledDamper {
                    phase: phase.name.clone(),
                    direction,
                    damping: b.quantity(v.damping),
                    limit: b.quantity(limit),
                    mass: format!("{} kg", crate::number::number(v.mass)),
                    dt: time(dt),
                    dt_max: time(2.0 * v.mass / v.damping),
                    name: dominant.primitive.name.clone(),
                    span,
                    dt_span,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diag(values: &[f64]) -> Matrix {
        let n = values.len();
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if i == j { values[i] } else { 0.0 })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn the_bounds_are_k_dt_over_2_and_2_m_over_dt() {
        // k = 10 kN/m, dt = 10 ms: the spring's bound is b > 50 N·s/m; m = 2 kg:
        // the damper's bound is b < 400 N·s/m.
        let k = diag(&[1e4, 1e4]);
        let m = [2.0, 2.0];
        let at = |b: f64| sampled_limits(&k, &diag(&[b, b]), &m, 0.01, true);
        assert!(at(50.5).is_empty());
        assert!(at(399.0).is_empty());
        let below = at(49.5);
        assert_eq!(below.len(), 1);
        assert_eq!(below[0].bound, Bound::Spring);
        assert!((below[0].stiffness - 1e4).abs() < 1e-6);
        assert!((below[0].damping - 49.5).abs() < 1e-9);
        let above = at(401.0);
        assert_eq!(above.len(), 1);
        assert_eq!(above[0].bound, Bound::Damper);
        assert!((above[0].mass - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_worst_direction_is_named_with_its_own_gains() {
        // Stiff along y only: 40 kN/m against 100 N·s/m breaks 200 N·s/m at 10 ms.
        let k = diag(&[100.0, 4e4]);
        let d = diag(&[100.0, 100.0]);
        let found = sampled_limits(&k, &d, &[2.0, 2.0], 0.01, true);
        assert_eq!(found.len(), 1);
        assert!(found[0].direction[1].abs() > 0.999_999);
        assert!((found[0].stiffness - 4e4).abs() < 1e-6);
        // An anisotropic mass scales neither bound's ratio b/k along an axis.
        let found = sampled_limits(&k, &d, &[2.0, 5.0], 0.01, true);
        assert!((found[0].stiffness - 4e4).abs() < 1e-6);
        assert!((found[0].damping - 100.0).abs() < 1e-9);
        assert!((found[0].mass - 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_discrete_loop_is_stable_exactly_inside_the_bounds() {
        // Independent of the closed form: iterate the held-force recursion of
        // the module documentation and watch the energy over many periods.
        let grows = |k: f64, b: f64, m: f64, dt: f64| {
            let (mut x, mut v) = (1e-2, 0.0);
            let e0 = 0.5 * k * x * x;
            for _ in 0..2_000 {
                let u = -(k * x + b * v) / m;
                x += dt * v + 0.5 * dt * dt * u;
                v += dt * u;
            }
            0.5 * k * x * x + 0.5 * m * v * v > e0
        };
        for (k, m, dt) in [(1e4, 2.0, 0.01), (3e5, 0.5, 1e-3), (50.0, 8.0, 0.1)] {
            let spring = 0.5 * k * dt;
            let damper = 2.0 * m / dt;
            if spring < damper {
                assert!(!grows(k, 1.05 * spring, m, dt));
                assert!(grows(k, 0.95 * spring, m, dt));
                assert!(!grows(k, 0.95 * damper, m, dt));
                assert!(grows(k, 1.05 * damper, m, dt));
                let check = |b: f64| sampled_limits(&diag(&[k]), &diag(&[b]), &[m], dt, true);
                assert!(check(1.05 * spring).is_empty());
                assert!(!check(0.95 * spring).is_empty());
                assert!(check(0.95 * damper).is_empty());
                assert!(!check(1.05 * damper).is_empty());
            }
        }
    }
}
