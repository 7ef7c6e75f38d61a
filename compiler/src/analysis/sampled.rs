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
//! sampled by the controller. A direction with no damping at all is W0501's,
//! and there the loop gains energy every period by the determinant
//! D = 1 + k·dt²/2m: [`energy_growth`] finds such directions and the factor
//! that the speed bound puts on the stored energy (`speed.rs`). The spin's
//! loop I ω̇ = τ holds its torque the same way, so the same growth, with the
//! orientation valleys' stiffness Σ R₀ K R₀ᵀ and the rotational damping for k
//! and b and the inertia I for m, is what the angular speed bound puts on the
//! spin's energy (`speed.rs`'s `SampledLoop::angular`). E0570 and E0571 check
//! both loops with one function ([`sampled_limits`]): the position's
//! `k·dt/2 < b < 2·m/dt` ([`check_phase`]) and the spin's
//! `k_r·dt/2 < b_r < 2·I/dt` about each principal axis ([`check_spin`]).

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::common::vector;
use super::definiteness::eigen;
use super::{Lowered, Sink};
use crate::diag::{Diag, Motion};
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

/// `1/√mᵢ` for each of `n` directions (a missing mass reads 1): the scaling of
/// the mass-scaled coordinates both the sampled-data limits and the energy growth
/// judge.
fn inverse_root_masses(mass: &[f64], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 1.0 / mass.get(i).copied().unwrap_or(1.0).sqrt())
        .collect()
}

/// `M^-½ A M^-½`, symmetrised, with `inv_sqrt` from [`inverse_root_masses`].
fn mass_scaled(a: &Matrix, inv_sqrt: &[f64]) -> Matrix {
    let n = a.len();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| 0.5 * (a[i][j] + a[j][i]) * inv_sqrt[i] * inv_sqrt[j])
                .collect()
        })
        .collect()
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
    let inv_sqrt = inverse_root_masses(mass, n);
    let (ks, ds) = (mass_scaled(k, &inv_sqrt), mass_scaled(d, &inv_sqrt));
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

/// A direction along which a phase's sampled loop gains energy every period:
/// a stiff direction with no damping at all (see [`energy_growth`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Gain {
    /// Unit, world frame.
    pub direction: Vec<f64>,
    /// The phase's stiffness along it, N/m, and the commanded mass, kg.
    pub stiffness: f64,
    pub mass: f64,
    /// θ = ω·dt with ω = √(k/m): the angle one period turns the swing.
    pub theta: f64,
}

impl Gain {
    /// D = 1 + k·dt²/2m = 1 + θ²/2, the factor by which the invariant energy Q of
    /// [`energy_growth`] grows each period.
    pub(crate) fn per_period(&self) -> f64 {
        1.0 + 0.5 * self.theta * self.theta
    }

    /// κ = (1 + θ/4)/(1 − θ/4), the most the stored energy ½kx² + ½mv² can be
    /// against D^n times the start's after n periods; `None` for θ ≥ 4, where
    /// the recursion's eigenvalues are real and Q is not definite.
    pub(crate) fn spread(&self) -> Option<f64> {
        (self.theta < 4.0).then(|| (1.0 + 0.25 * self.theta) / (1.0 - 0.25 * self.theta))
    }

    /// The bound κ·Dⁿ on the energy's growth over `periods` periods (`None`
    /// where there is none, or it overflows).
    pub(crate) fn over(&self, periods: f64) -> Option<f64> {
        let g = self.spread()? * (periods * (0.5 * self.theta * self.theta).ln_1p()).exp();
        g.is_finite().then_some(g)
    }
}

/// What the sampled loop does to a phase's stored energy.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Growth {
    /// No stiff direction is without damping: the loop gains nothing the
    /// continuous energy argument misses beyond E0570's bound.
    None,
    /// Stiff directions with no damping, each a mode of its own.
    Modes(Vec<Gain>),
    /// A direction with no damping that the stiffness couples to damped ones
    /// (unit, world frame): its energy has no closed form here.
    Coupled(Vec<f64>),
}

/// The directions along which the sampled loop gains energy, for summed
/// stiffness `k` (N/m) and damping `d` (N·s/m), the commanded mass per axis
/// `mass` (kg) and the period `dt` (s).
///
/// In the scaled coordinates z = M^{1/2} x the linear part is z̈ = −K̃ z − D̃ ż
/// (K̃ = M^-1/2 K M^-1/2, D̃ likewise). D̃ is positive semidefinite, so a
/// direction u with uᵀD̃u = 0 has D̃u = 0; where u is also an eigenvector of
/// K̃ (K̃u = ω²u), both leave the span of u and its orthogonal complement
/// invariant, and the mode along u moves by itself, undamped. With y = ω·(u·z),
/// w = u·ż and θ = ω·dt the held-force recursion of the module documentation
/// is along it
///
/// ```text
/// y' = (1 − θ²/2) y + θ w,   w' = −θ y + w,   determinant D = 1 + θ²/2 = 1 + k·dt²/2m
/// ```
///
/// (the Jury determinant 1 − c + a/2 with no damping, c = 0: Colgate and
/// Schenkel's sampled spring, which with nothing to remove the k·Δx²/2 the
/// held force does beyond what the potential stores, gains every period).
/// The mode's energy E = ½kx² + ½mv² = ½(y² + w²) does not grow by exactly
/// D each period (how much depends on where in the swing the tick falls),
/// but the quadratic form
///
/// ```text
/// Q(y, w) = y² − (θ/2)·y·w + w²,   Q(y', w') = D·Q(y, w)
/// ```
///
/// does, exactly (expand: the cross terms cancel; the unit test holds the
/// recursion to it). Q's eigenvalues against y² + w² are 1 ± θ/4, so for
/// θ < 4 (complex eigenvalues, the swing) (1 − θ/4)·2E ≤ Q ≤ (1 + θ/4)·2E and
/// after n periods
///
/// ```text
/// E_n ≤ Q_n / 2(1 − θ/4) = Dⁿ Q_0 / 2(1 − θ/4) ≤ κ·Dⁿ·E_0,   κ = (1 + θ/4)/(1 − θ/4)
/// ```
///
/// which is the paper's energy argument ("the total energy may never
/// increase") with the hold's injection counted: it is the closed form, not a
/// bound that grows with n by more than Dⁿ. A direction with no damping whose
/// stiffness couples it to damped ones (K̃u ≠ ω²u) is not a mode of its own:
/// `Coupled`. A direction with no stiffness is not sampled (D = 1: the
/// end-point coasts). Covered as for E0570: the valleys' linear stiffness
/// and the linear damping; the caller leaves out a phase with a nonlinear
/// damper, whose damping the sums do not count.
pub(crate) fn energy_growth(k: &Matrix, d: &Matrix, mass: &[f64], dt: f64) -> Growth {
    let n = k.len();
    if !(dt.is_finite() && dt > 0.0) || n == 0 {
        return Growth::None;
    }
    let inv_sqrt = inverse_root_masses(mass, n);
    let (ks, ds) = (mass_scaled(k, &inv_sqrt), mass_scaled(d, &inv_sqrt));
    let k_scale = eigen(&ks).iter().fold(0.0f64, |a, p| a.max(p.0.abs()));
    if k_scale <= 0.0 {
        return Growth::None;
    }
    // The null space of D̃, to the eigen solver's rounding.
    let d_pairs = eigen(&ds);
    let d_scale = d_pairs.iter().fold(0.0f64, |a, p| a.max(p.0.abs()));
    let null: Vec<Vec<f64>> = d_pairs
        .into_iter()
        .filter(|p| p.0 <= 1e-9 * d_scale)
        .map(|p| p.1)
        .collect();
    if null.is_empty() {
        return Growth::None;
    }
    // K̃ on that null space, whose eigenvectors are the candidate modes (this
    // picks them out when K̃ has a repeated eigenvalue).
    let r = null.len();
    let apply = |u: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| ks[i][j] * u[j]).sum())
            .collect()
    };
    let on_null: Matrix = (0..r)
        .map(|a| {
            let ku = apply(&null[a]);
            (0..r)
                .map(|b| (0..n).map(|i| null[b][i] * ku[i]).sum())
                .collect()
        })
        .collect();
    let mut modes = Vec::new();
    for (omega2, w) in eigen(&on_null) {
        let u: Vec<f64> = (0..n)
            .map(|i| (0..r).map(|a| w[a] * null[a][i]).sum())
            .collect();
        let physical = |u: &[f64]| -> (Vec<f64>, f64) {
            let w: Vec<f64> = (0..n).map(|i| u[i] * inv_sqrt[i]).collect();
            let len2: f64 = w.iter().map(|x| x * x).sum();
            let len = len2.sqrt();
            (w.iter().map(|x| x / len).collect(), 1.0 / len2)
        };
        let ku = apply(&u);
        let residual = (0..n)
            .map(|i| (ku[i] - omega2 * u[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if residual > 1e-9 * k_scale {
            return Growth::Coupled(physical(&u).0);
        }
        if omega2 <= 1e-12 * k_scale {
            continue;
        }
        let (direction, factor) = physical(&u);
        modes.push(Gain {
            direction,
            stiffness: omega2 * factor,
            mass: factor,
            theta: omega2.sqrt() * dt,
        });
    }
    if modes.is_empty() {
        Growth::None
    } else {
        Growth::Modes(modes)
    }
}

/// A phase's linear gains as the sampled loop sees them: the summed
/// stiffness of its valleys (N/m) and the summed linear damping of its valleys
/// and dampers (N·s/m), `n`×`n`, and whether it has a nonlinear damper (whose
/// damping neither sum counts).
pub(crate) fn linear_gains(lowered: &[Lowered<'_>], n: usize) -> (Matrix, Matrix, bool) {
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
    (k, d, nonlinear)
}

/// Checks the position's loop of one phase: sums its valleys' stiffness and its
/// linear damping, and reports E0570 or E0571 for a direction that breaks
/// `k·dt/2 < b < 2·m/dt`, labelled at the primitive that contributes most along
/// it (its stiffness for the spring's bound, its damping for the damper's) and
/// at the world's `dt` when it was written (`dt_span`).
pub(crate) fn check_phase(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    mass: &[f64],
    dt: f64,
    dt_span: Option<Span>,
) {
    let n = mass.len();
    let (k, d, nonlinear) = linear_gains(lowered, n);
    let contribution = |l: &Lowered<'_>, bound: Bound| -> Option<Matrix> {
        match (&l.primitive.field, bound) {
            (Field::Valley { stiffness, .. }, Bound::Spring) => Some(stiffness.clone()),
            (
                Field::Valley {
                    damping: Some(m), ..
                },
                Bound::Damper,
            )
            | (Field::Damper { damping: m, .. }, Bound::Damper) => Some(m.clone()),
            _ => None,
        }
    };
    let held = Held {
        motion: Motion::Linear,
        k,
        d,
        mass: mass.to_vec(),
        spring_checked: !nonlinear,
        contribution: &contribution,
    };
    report(lw, phase, lowered, &held, dt, dt_span);
}

/// Checks the spin's loop of one phase (a task with orientation): the
/// orientation valleys' stiffness `Σ R₀ K R₀ᵀ` and the rotational damping
/// `Σ R₀ D R₀ᵀ + D_dampers` in world axes (`orientation::world_stiffness`,
/// `orientation::world_damping`) on the commanded inertia I about each axis
/// (`per_axis`, kg·m²). The loop `I ω̇ = τ` holds its torque over each period as
/// the position's holds its force, so the conditions are the same with I for m:
/// `k_r·dt/2 < b_r < 2·I/dt` about each principal axis, reported as E0570 and
/// E0571 with the spin's numbers and labelled, for both bounds, at the damping
/// of the primitive that damps most about the axis.
pub(crate) fn check_spin(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    per_axis: &[f64],
    space: usize,
    dt: f64,
    dt_span: Option<Span>,
) {
    use super::orientation::{world_damping, world_stiffness};
    let contribution = |l: &Lowered<'_>, _: Bound| -> Option<Matrix> {
        matches!(
            l.primitive.field,
            Field::Orientation { .. } | Field::RotationalDamper { .. }
        )
        .then(|| world_damping(std::slice::from_ref(l), space))
    };
    let held = Held {
        motion: Motion::Angular,
        k: world_stiffness(lowered, space),
        d: world_damping(lowered, space),
        mass: per_axis.to_vec(),
        spring_checked: true,
        contribution: &contribution,
    };
    report(lw, phase, lowered, &held, dt, dt_span);
}

/// One loop of a phase as [`report`] checks it: the summed stiffness and damping
/// and the mass (or inertia) per axis, and each primitive's share of the gain a
/// bound's label points at (`None`: it has none).
struct Held<'a> {
    motion: Motion,
    k: Matrix,
    d: Matrix,
    mass: Vec<f64>,
    spring_checked: bool,
    contribution: &'a dyn Fn(&Lowered<'_>, Bound) -> Option<Matrix>,
}

/// E0570 and E0571 for one loop of a phase: [`sampled_limits`] over its gains,
/// each violation labelled at the primitive with the most of
/// [`Held::contribution`] along its direction.
fn report(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    held: &Held<'_>,
    dt: f64,
    dt_span: Option<Span>,
) {
    if !(dt.is_finite() && dt > 0.0) {
        return;
    }
    let n = held.mass.len();
    let spin = held.motion == Motion::Angular;
    for v in sampled_limits(&held.k, &held.d, &held.mass, dt, held.spring_checked) {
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
        let share = |l: &Lowered<'_>| -> f64 {
            (held.contribution)(l, v.bound).map_or(f64::NEG_INFINITY, |m| along(&m))
        };
        let Some(dominant) = lowered
            .iter()
            .filter(|l| (held.contribution)(l, v.bound).is_some())
            .max_by(|a, b| share(a).total_cmp(&share(b)))
        else {
            continue;
        };
        // The span of the gain the label names: the position's stiffness or
        // damping; the spin's rotational damping (a valley's, or a rotational
        // damper's), or the tolerance it was derived from.
        let slots: &[&str] = match (held.motion, v.bound) {
            (Motion::Linear, Bound::Spring) => &["stiffness", ""],
            (Motion::Linear, Bound::Damper) => &["damping", ""],
            (Motion::Angular, _) => &["rotational damping", "rotational", "tolerance", ""],
        };
        let span = slots
            .iter()
            .find_map(|slot| dominant.props.get(slot))
            .copied()
            .unwrap_or(dominant.head);
        let name = &dominant.primitive.name;
        let direction = match (held.motion, n) {
            (Motion::Linear, _) => format!("along {}", vector(&v.direction, "")),
            (Motion::Angular, 1) => "about z".to_string(),
            (Motion::Angular, _) => format!("about {}", vector(&v.direction, "")),
        };
        let (k_unit, b_unit, m_unit) = if spin {
            ("N*m/rad", "N*m*s/rad", "kg*m^2")
        } else {
            ("N/m", "N*s/m", "kg")
        };
        let (what, gain) = if spin {
            (
                format!("rotational damping {direction}"),
                "rotational damping",
            )
        } else {
            (format!("damping {direction}"), "damping")
        };
        let time = |s: f64| Scale::for_values("s", &[s]).quantity(s);
        let damping = |values: &[f64]| Scale::for_values(b_unit, values);
        let mass = format!("{} {m_unit}", crate::number::number(v.mass));
        match v.bound {
            Bound::Spring => {
                let limit = 0.5 * v.stiffness * dt;
                let b = damping(&[v.damping, limit]);
                let stiffness = Scale::for_values(k_unit, &[v.stiffness, 2.0 * v.damping / dt]);
                let label = if spin {
                    format!(
                        "`{name}` damps the spin most {direction} (k = {}, I = {mass})",
                        stiffness.quantity(v.stiffness)
                    )
                } else {
                    format!("`{name}` is the stiffest {direction}")
                };
                lw.diags.push(Diag::SampledSpring {
                    phase: phase.name.clone(),
                    what,
                    held: if spin { "torque" } else { "force" },
                    gain,
                    damping: b.quantity(v.damping),
                    limit: b.quantity(limit),
                    stiffness: stiffness.quantity(v.stiffness),
                    stiffness_max: stiffness.quantity(2.0 * v.damping / dt),
                    dt: time(dt),
                    dt_max: time(2.0 * v.damping / v.stiffness),
                    label,
                    span,
                    dt_span,
                });
            }
            Bound::Damper => {
                let limit = 2.0 * v.mass / dt;
                let b = damping(&[v.damping, limit]);
                let label = if spin {
                    format!("`{name}` damps the spin most {direction} (I = {mass})")
                } else {
                    format!("`{name}` damps most {direction}")
                };
                lw.diags.push(Diag::SampledDamper {
                    phase: phase.name.clone(),
                    what,
                    m: if spin { "I" } else { "m" },
                    velocity: if spin { "angular velocity" } else { "velocity" },
                    gain,
                    damping: b.quantity(v.damping),
                    limit: b.quantity(limit),
                    mass,
                    dt: time(dt),
                    dt_max: time(2.0 * v.mass / v.damping),
                    label,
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

    /// The held-force recursion with no damping, in the scaled coordinates of
    /// [`energy_growth`]: (y, w) → (y', w').
    fn undamped_step(theta: f64, (y, w): (f64, f64)) -> (f64, f64) {
        ((1.0 - 0.5 * theta * theta) * y + theta * w, -theta * y + w)
    }

    #[test]
    fn the_undamped_recursion_grows_q_by_d_and_the_energy_within_kappa_d_n() {
        // Independent of the derivation: iterate the physical recursion
        // x' = x + dt v + dt²/2 u, v' = v + dt u, u = −k x/m, from starts all
        // round the swing, and hold the energy to κ Dⁿ E₀ at every period, the
        // invariant form to Dⁿ Q₀, and the bound within κ of the worst start.
        for (k, m, dt) in [(400.0, 2.0, 1e-3), (1e4, 2.0, 1e-3), (50.0, 0.5, 0.05)] {
            let gain = Gain {
                direction: vec![1.0],
                stiffness: k,
                mass: m,
                theta: (k / m).sqrt() * dt,
            };
            let (theta, d) = (gain.theta, gain.per_period());
            assert!((d - (1.0 + k * dt * dt / (2.0 * m))).abs() < 1e-15);
            let kappa = gain.spread().expect("θ < 4");
            let periods = 3_000;
            let mut worst: f64 = 0.0;
            for start in 0..16 {
                let phase = f64::from(start) * std::f64::consts::PI / 8.0;
                let (mut x, mut v) = (1e-2 * phase.cos(), 1e-2 * (k / m).sqrt() * phase.sin());
                let energy = |x: f64, v: f64| 0.5 * k * x * x + 0.5 * m * v * v;
                let omega = (k / m).sqrt();
                let q = |x: f64, v: f64| {
                    let (y, w) = (omega * x, v);
                    y * y - 0.5 * theta * y * w + w * w
                };
                let (e0, q0) = (energy(x, v), q(x, v));
                for i in 1..=periods {
                    let u = -k * x / m;
                    x += dt * v + 0.5 * dt * dt * u;
                    v += dt * u;
                    let dn = d.powi(i);
                    assert!((q(x, v) / (dn * q0) - 1.0).abs() < 1e-9, "Q after {i}");
                    let ratio = energy(x, v) / e0;
                    assert!(ratio <= kappa * dn * (1.0 + 1e-12), "{ratio} > κ Dⁿ");
                    worst = worst.max(ratio / dn);
                }
            }
            // The bound is reached to within its own spread κ: no start gains
            // less than Dⁿ/κ against it, and the worst comes near.
            assert!(
                worst > 1.0 && worst <= kappa * (1.0 + 1e-12),
                "{worst} {kappa}"
            );
            assert!(
                worst - 1.0 > 0.9 * (kappa - 1.0),
                "{worst} against κ = {kappa}"
            );
            let over = gain.over(f64::from(periods)).expect("a bound");
            assert!((over / (kappa * d.powi(periods)) - 1.0).abs() < 1e-9);
            // The scaled step is the same recursion.
            let (y, w) = undamped_step(theta, (1.0, 0.0));
            assert!((y * y - 0.5 * theta * y * w + w * w - d).abs() < 1e-12);
        }
    }

    #[test]
    fn only_a_stiff_direction_with_no_damping_gains() {
        let m = [2.0, 2.0];
        // Damped everywhere: nothing gains.
        let k = diag(&[400.0, 400.0]);
        assert_eq!(
            energy_growth(&k, &diag(&[2.0, 2.0]), &m, 1e-3),
            Growth::None
        );
        // Undamped along y only, with a repeated stiffness eigenvalue: the mode
        // found is y's, whatever basis the eigen solver returns for K.
        match energy_growth(&k, &diag(&[40.0, 0.0]), &m, 1e-3) {
            Growth::Modes(g) => {
                assert_eq!(g.len(), 1);
                assert!(
                    g[0].direction[1].abs() > 1.0 - 1e-12,
                    "{:?}",
                    g[0].direction
                );
                assert!((g[0].stiffness - 400.0).abs() < 1e-9);
                assert!((g[0].mass - 2.0).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
        // No damping at all: both directions gain.
        match energy_growth(&diag(&[400.0, 900.0]), &diag(&[0.0, 0.0]), &m, 1e-3) {
            Growth::Modes(g) => assert_eq!(g.len(), 2),
            other => panic!("{other:?}"),
        }
        // Free and undamped along x: it coasts, nothing sampled gains.
        assert_eq!(
            energy_growth(&diag(&[0.0, 500.0]), &diag(&[0.0, 40.0]), &m, 1e-3),
            Growth::None
        );
        // Undamped along y, which a full stiffness couples to the damped x.
        let coupled = vec![vec![400.0, 100.0], vec![100.0, 400.0]];
        assert!(matches!(
            energy_growth(&coupled, &diag(&[40.0, 0.0]), &m, 1e-3),
            Growth::Coupled(_)
        ));
    }
}
