//! Passive through singular configurations: the regularisation of eq. (12) that a
//! square arm switches to near a singular configuration, and why it injects no energy.
//!
//! **Eq. (12) as a mechanical system.** With an exact model, eq. (12) makes a square
//! arm's end-point obey `M ẍ = F + F_int` (with `ẍ = J q̈ + G`, `G = J̇ q̇`). In joint
//! coordinates that is
//!
//! ```text
//! (Jᵀ M J) q̈ + Jᵀ M G = Jᵀ (F + F_int) + τ_j,
//! ```
//!
//! the motion of a mechanism whose inertia is `B₀ = Jᵀ M J` (its kinetic energy is
//! `½ q̇ᵀ B₀ q̇ = ½ ẋᵀ M ẋ`) and whose Coriolis torque is `Jᵀ M G` (Lagrange's equations
//! of `½ ẋᵀ M ẋ`, since `∂(J q̇)/∂q = J̇` for the Jacobian of a position); `τ_j` are
//! the joint-space fields. At a singular configuration `B₀` loses rank, so solving
//! for `q̈` (the `J⁻¹` of eq. 12) commands joint accelerations of order `|G| / σ_min(J)`,
//! unbounded at speed: this is where a fixed-step simulation, or a real amplifier,
//! diverges, and where a damped inverse `Jᵀ (J Jᵀ + μ²)⁻¹` alone leaves `G` partly
//! uncompensated and the potential's work unbalanced, so that energy can rise.
//!
//! **The regularisation.** Add a fraction `ε(t) ≥ 0` of the arm's own inertia
//! `I(q)`: `B = Jᵀ M J + ε I`, positive definite whenever `ε > 0`, and command
//!
//! ```text
//! B q̈ = Jᵀ (F + F_int) + τ_j − Jᵀ M G − ε c(q, q̇) − ½ ε̇⁺ I q̇          (R)
//! ```
//!
//! with `c = C(q, q̇) q̇` the model's Coriolis and centrifugal torque and
//! `ε̇⁺ = max(ε̇, 0)`. The torque that realises (R) on the arm
//! (`I q̈ + c + S + V = τ + Jᵀ F_int`, eq. 11) is eq. (12)'s own
//! `τ = I q̈ + c + V + S − Jᵀ F_int`. At `ε = 0`, (R) is eq. (12) exactly.
//!
//! **No energy is injected.** Take the storage
//! `E = ½ ẋᵀ M ẋ + ½ ε q̇ᵀ I q̇ + U(x) + U_j(q)`. With `ẍ = J q̈ + G` and
//! `q̇ᵀ c = ½ q̇ᵀ İ q̇` (the skew symmetry of `İ − 2C`),
//!
//! ```text
//! dE/dt = q̇ᵀ (B q̈ + Jᵀ M G + ε c) + ½ ε̇ q̇ᵀ I q̇ + U̇ + U̇_j
//!       = ẋᵀ F_d + q̇ᵀ τ_d + ẋᵀ F_int − ½ (ε̇⁺ − ε̇) q̇ᵀ I q̇
//!       ≤ ẋᵀ F_int,
//! ```
//!
//! where `F_d` and `τ_d` are the dissipative parts of the task and joint fields
//! (`ẋᵀ F_d ≤ 0`, `q̇ᵀ τ_d ≤ 0`; the elastic parts are `−∇U`, `−∇U_j` and cancel
//! `U̇ + U̇_j`). So the closed loop is passive from `F_int` to `ẋ` with storage E at
//! every configuration, singular or not; without an interface force E never rises.
//! The term `−½ ε̇⁺ I q̇` is joint damping that pays for `ε` growing (a heavier
//! regulariser moving at the same speed stores more energy); when `ε` shrinks no
//! anti-damping is added and E falls by `½ |ε̇| q̇ᵀ I q̇`. The controller reports the
//! regulariser's share `½ ε q̇ᵀ I q̇` as [`TickReport::joint_kinetic_energy`], and the
//! simulator counts it in the total energy.
//!
//! **When.** `ε = ε_max (1 − μ/ρ)²` for `μ < ρ` and zero above, with
//! `ρ =` [`SINGULAR_THRESHOLD`], `ε_max =` [`SINGULAR_INERTIA`] and
//! `μ = λ_min(M^½ W M^½)`, `W = J I⁻¹ Jᵀ` the end-point mobility (Appendix I): the
//! smallest ratio of the commanded mass to the arm's apparent mass. The eigenvalues of
//! `I⁻¹ Jᵀ M J` are those of `W M`, so `B ⪰ (μ + ε) I` with `μ + ε` bounded below
//! (by `ρ (1 − ρ/4)` for `ε_max = 1`): the closed loop is never much lighter than the
//! arm itself in any joint direction, and the joint accelerations and rates stay
//! bounded (`½ (μ + ε) q̇ᵀ I q̇ ≤ E`). Along a singular direction (`J n = 0`) the terms in J
//! vanish and the arm moves as its own free dynamics (`−c`) plus the joint fields.
//! Away from singular configurations (`μ ≥ ρ`) nothing changes. `ε̇` is a forward
//! difference of `ε` along `q̇`.
//!
//! Discretisation: the torque is held over the control period, as everywhere; the
//! regularisation keeps `q̈` bounded so that the hold stays faithful, and the
//! simulator's sample-and-hold estimate covers the remainder.
//!
//! [`TickReport::joint_kinetic_energy`]: super::TickReport::joint_kinetic_energy

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::damped::{eigenvalue_range, pad_unused, shifted_solve};
use crate::robot::{self, Chain, RobotError, Workspace};

/// ρ: the regularisation starts where the arm's apparent end-point mass in some
/// direction exceeds the commanded mass a little over three times (μ < 0.3). The
/// onset is wide on purpose: approaching a singular configuration at speed, eq. (12)
/// as written spins the joints up (q̇ ~ v/σ_min(J)) before ε engages, and a 1 ms
/// sample-and-hold then injects energy; with ρ = 0.05 a 5 m/s passage of the 2-link
/// arm rose 99 J above a 25 J start, with ρ = 0.3 by 1.5 J (`run_singular.rs`).
pub const SINGULAR_THRESHOLD: f64 = 0.3;

/// ε at the singular configuration itself (μ = 0): the closed loop has the arm's
/// whole inertia in its singular direction, so that the end-point momentum the
/// singular direction takes over moves the joints no faster than it would move the
/// arm itself.
pub const SINGULAR_INERTIA: f64 = 1.0;

/// The joint-space step along q̇, rad (or m), of the forward difference for ε̇.
const RATE_STEP: f64 = 1e-6;

/// The regularisation of one tick: ε (dimensionless) and its rate ε̇ (1/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Regularisation {
    pub epsilon: f64,
    pub rate: f64,
}

impl Regularisation {
    /// The regulariser's kinetic energy ½ ε q̇ᵀ I q̇, J.
    pub fn kinetic_energy(&self, inertia: &DMatrix<f64>, qd: &[f64]) -> f64 {
        if self.epsilon == 0.0 {
            return 0.0;
        }
        let n = qd.len();
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += qd[i] * inertia[(i, j)] * qd[j];
            }
        }
        0.5 * self.epsilon * e
    }
}

/// μ = λ_min(M^½ W M^½) at `q`: the smallest ratio of commanded to apparent mass.
///
/// # Errors
///
/// As [`robot::mobility`].
pub fn mass_ratio(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    mass: &Vector3<f64>,
    space: usize,
) -> Result<f64, RobotError> {
    let w = robot::mobility(chain, ws, q)?;
    let mut scaled = Matrix3::zeros();
    for i in 0..space {
        for j in 0..space {
            scaled[(i, j)] = mass[i].sqrt() * w[(i, j)] * mass[j].sqrt();
        }
    }
    pad_unused(&mut scaled, space);
    let (smallest, _) = eigenvalue_range(&scaled);
    Ok(if smallest.is_finite() {
        smallest.max(0.0)
    } else {
        0.0
    })
}

/// ε for the mass ratio μ: `ε_max (1 − μ/ρ)²` below ρ, zero above (continuous,
/// with a continuous slope, at ρ).
pub fn epsilon_of(mu: f64) -> f64 {
    let below = (1.0 - mu / SINGULAR_THRESHOLD).max(0.0);
    SINGULAR_INERTIA * below * below
}

/// ε and ε̇ at the state (`q`, `qd`); ε̇ by a forward difference along `qd`, formed
/// only near the threshold, with `probe` and `probe_q` as scratch.
///
/// # Errors
///
/// As [`robot::mobility`].
#[allow(clippy::too_many_arguments)]
pub fn regularisation(
    chain: &Chain,
    ws: &mut Workspace,
    probe: &mut Workspace,
    probe_q: &mut [f64],
    q: &[f64],
    qd: &[f64],
    mass: &Vector3<f64>,
    space: usize,
) -> Result<Regularisation, RobotError> {
    let mu = mass_ratio(chain, ws, q, mass, space)?;
    let epsilon = epsilon_of(mu);
    let speed = qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if mu >= 2.0 * SINGULAR_THRESHOLD || speed == 0.0 {
        return Ok(Regularisation { epsilon, rate: 0.0 });
    }
    let h = RATE_STEP / speed;
    for ((p, q), qd) in probe_q.iter_mut().zip(q).zip(qd) {
        *p = q + h * qd;
    }
    let ahead = epsilon_of(mass_ratio(chain, probe, probe_q, mass, space)?);
    let rate = (ahead - epsilon) / h;
    Ok(Regularisation {
        epsilon,
        rate: if rate.is_finite() { rate } else { 0.0 },
    })
}

/// q̈ of (R): `B⁻¹ (Jᵀ force + τ_j − Jᵀ M G − ε c − ½ ε̇⁺ I q̇)` with
/// `B = Jᵀ M J + ε I`; `jp` is J padded on unused axes (3 × 3), `force` the
/// end-point force F + F_int (N), `tau_joint` the joint fields' torque.
#[allow(clippy::too_many_arguments)]
pub fn regularised_acceleration(
    jp: &Matrix3<f64>,
    inertia: &DMatrix<f64>,
    coriolis: &DVector<f64>,
    qd: &[f64],
    mass: &Vector3<f64>,
    force: Vector3<f64>,
    tau_joint: Vector3<f64>,
    drift: Vector3<f64>,
    regularisation: &Regularisation,
    space: usize,
) -> Vector3<f64> {
    let n = qd.len();
    let epsilon = regularisation.epsilon;
    let damping = 0.5 * regularisation.rate.max(0.0);
    let mut b = Matrix3::identity();
    let mut rhs = Vector3::zeros();
    for i in 0..n {
        for j in 0..n {
            let mut task = 0.0;
            for r in 0..space {
                task += jp[(r, i)] * mass[r] * jp[(r, j)];
            }
            b[(i, j)] = task + epsilon * inertia[(i, j)];
        }
        let mut t = tau_joint[i] - epsilon * coriolis[i];
        for r in 0..space {
            t += jp[(r, i)] * (force[r] - mass[r] * drift[r]);
        }
        for j in 0..n {
            t -= damping * inertia[(i, j)] * qd[j];
        }
        rhs[i] = t;
    }
    shifted_solve(&b, 0.0, &rhs)
}
