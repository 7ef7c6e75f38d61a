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
//! **When.** `ε = ε_max (1 − r/ρ)²` for `r < ρ` and zero above, with
//! `ρ =` [`SINGULAR_THRESHOLD`], `ε_max =` [`SINGULAR_INERTIA`] and
//! `r = λ_min / λ_max` of `M^½ W M^½`, `W = J I⁻¹ Jᵀ` the end-point mobility
//! (Appendix I): the inverse condition number of the task-space inertia `M^½ Λ M^½`
//! (`Λ = W⁻¹`), how much heavier the arm is in its heaviest end-point direction than
//! in its lightest, relative to the commanded mass. `r` is dimensionless and does not
//! depend on the arm's size: scaling every length by `s` and every mass by `m` scales
//! `J` by `s` and `I` by `m s²`, hence `W` by `1/m`, uniformly, and leaves `r` as it
//! was (a revolute and a prismatic joint may sit in one arm: `W` is in the task space,
//! so the joint units do not enter either). The eigenvalues of `I⁻¹ Jᵀ M J` are those
//! of `W M`, so `B ⪰ (r λ_max + ε) I` with `λ_max = λ_max(W M)`: near a singular
//! configuration (`r → 0`) the closed loop keeps at least the fraction
//! `ε → ε_max` of the arm's inertia in every joint direction, and the joint
//! accelerations and rates stay bounded (`½ ε q̇ᵀ I q̇ ≤ E`). Along a singular
//! direction (`J n = 0`) the terms in J vanish and the arm moves as its own free
//! dynamics (`−c`) plus the joint fields. Away from singular configurations
//! (`r ≥ ρ`) nothing changes. `ε̇` is a central difference of `ε` along `q̇`.
//!
//! **When, at speed.** The controller forms its torque at the tick and holds it over
//! the control period `dt`, and the bound `B ⪰ (r λ_max + ε) I` holds only for the
//! configuration the tick formed B at. A tick with `ε = 0` commands eq. (12) as
//! written, `q̈ = J⁻¹ (M⁻¹ (F + F_int) − G)`, whose size is `|G| / σ_min(J)` with
//! `|G| ~ |q̇|²`; approaching a singular configuration eq. (12) itself spins the joints
//! up (`q̇ = J⁻¹ ẋ`), so the step of one period grows as the distance to the onset
//! shrinks. Taken at `q` alone, the last unregularised tick is the one whose own
//! period crosses into `r < ρ`: the next tick finds the arm inside, fast, with ε
//! jumping from 0 in one period and the held eq. (12) having done work no damping of
//! that tick paid for (measured, seed 2 of `run_singular_pose.rs` at 1 ms: q̇ at
//! 100 rad/s where θ₂ = 0.19 and r = 0.11 ≥ ρ, then 1.8·10³ rad/s one period later
//! and E1011). So (R) must be engaged *before* the period in which the arm can cross
//! into `r < ρ`, and that depends on speed. The tick takes
//!
//! ```text
//! ε_k = max(ε(q_k), ε(q_k + H q̇_k)),        H = 2 dt            ([`held_epsilon`])
//! ```
//!
//! Why `2 dt`: the period ends at `q_{k+1} = q_k + dt q̄` with `q̄ = q̇_k + ½ dt q̈_k`
//! its average rate. A tick left unregularised has `r ≥ ρ` at `q_k` and at
//! `q_k + H q̇_k`, so its period ends on that segment whenever `q̄` is along `q̇_k` and
//! `dt |q̄| ≤ H |q̇_k|`: with `H = dt` only periods that do not speed up are covered,
//! and the spin-up that precedes a singular configuration is exactly a period that
//! does; `H = 2 dt` covers every period whose average rate is up to twice the tick's
//! (the joints at most tripling their rate within it), and the period after it starts
//! regularised. A longer horizon regularises more ordinary configurations for no gain
//! (measured on seed 2 at 1 ms: `H = dt` rises 58 J, `2 dt` nothing, `3 dt` 0.78 J).
//! In effect the threshold is speed-dependent, `r(q + H q̇) < ρ`, i.e. about
//! `r < ρ + H |ṙ|` with `ṙ` the rate of r along q̇; at rest and as dt → 0 it is
//! `r < ρ`, so (R) in continuous time, and the derivation above (any `ε(t) ≥ 0` whose
//! growth is paid), are unchanged. ε depends on the tick's q̇ as well as q; the
//! storage is `½ ε_k q̇ᵀ I q̇` at the tick, and the controller reports that.
//!
//! **Paying for ε's growth over the period.** From tick k to k + 1 the storage's ε
//! goes from `ε_k` to `ε_{k+1} = max(ε(q_{k+1}), ε(q_{k+1} + H q̇_{k+1}))`. With the
//! tick's q̇ held (`q_{k+1} ≈ q_k + dt q̇_k`) that is
//! `max(ε(q_k + dt q̇_k), ε(q_k + (dt + H) q̇_k))`, and the tick takes
//! `ε̇ ≥ (that − ε_k)⁺ / dt` ([`held_epsilon_rate`]), so the joint damping
//! `−½ ε̇⁺ I q̇` of (R), held over the period, removes `½ (ε_{k+1} − ε_k)⁺ q̇ᵀ I q̇`,
//! the storage's growth at the tick's speed. What q̇'s change within the period adds
//! (ε at `q_{k+1} + H q̇_{k+1}` instead of `+ H q̇_k`, of order `dt H |q̈| |∇ε|`)
//! needs the q̈ the tick is solving for; the prediction of the held period
//! ([`super::prediction`]) forms ε at its predicted `(q⁺, q̇⁺)` by the same
//! [`held_epsilon`], so its K⁺ is the next tick's storage and the passivity controller
//! takes out what the period would gain beyond it. One rule in both places: a
//! look-ahead in the law but not in the prediction mispredicts K⁺ by
//! `½ (ε_{k+1} − ε(q⁺)) q̇⁺ᵀ I q̇⁺` at every tick near the onset (stop 26 tried
//! `H = dt` in the law alone: the planar sweep and the UR5's elbow went over their
//! tolerances; with the rule in both, the same `H = dt` keeps both sweeps within
//! theirs).
//!
//! **Redundant arms.** With more joints than task coordinates, eq. (12) becomes
//! `Jᵀ W⁻¹` (see `Controller::stage_impedance`) and the joint fields act through the
//! projector `N = 1 − Jᵀ Λ J I⁻¹`. That law is the motion of a mechanism whose
//! inertia is
//!
//! ```text
//! B = Jᵀ M J + P,        P = I − Jᵀ Λ J = N I,
//! ```
//!
//! the commanded end-point mass plus the arm's own inertia in its null space
//! (`½ q̇ᵀ P q̇ = ½ q̇ᵀ I q̇ − ½ vᵀ Λ v`, the null-space kinetic energy): indeed
//! `J̄ᵀ B = M J` with `J̄ = I⁻¹ Jᵀ Λ`, so `B q̈ = Jᵀ (F − M G) + N z` makes the
//! end-point obey `M ẍ = F` for any `z`, since `J̄ᵀ N = 0`. Near a singular
//! configuration Λ is unbounded and P jumps; so Λ is formed damped,
//! `Λ_μ = (W + μ² 1)⁻¹` (μ² of `damping_shift`, zero when W is well conditioned), and
//! with it `P_μ = I − Jᵀ Λ_μ J ⪰ 0`, `N_μ = 1 − Jᵀ Λ_μ J I⁻¹`, the end-point-consistent
//! velocity `J̄_μ v` and the null-space velocity `q̇_n = q̇ − J̄_μ v = N_μᵀ q̇` (so
//! `P_μ q̇ = I q̇_n`). The controller commands
//!
//! ```text
//! B q̈ = Jᵀ (F + F_int − M G) + N_μ (τ_j − c − κ) − ε c − ½ ε̇⁺ I q̇,
//! B = Jᵀ M J + P_μ + ε I,                                                (R')
//! ```
//!
//! with ε as above and `κ` the workless correction that makes the null-space inertia's
//! Coriolis power exact: any `κ` with `q̇_nᵀ (c + κ) = ½ q̇ᵀ Ṗ_μ q̇` will do, and the
//! controller takes the one along `I q̇_n`,
//! `κ = (½ q̇ᵀ Ṗ_μ q̇ − q̇_nᵀ c) I q̇_n / (q̇_nᵀ I q̇_n)`, with `q̇ᵀ Ṗ_μ q̇` the rate of
//! `q̇ᵀ P_μ(q) q̇` along `q̇` at fixed `q̇` (a central difference). It is bounded: the
//! bracket vanishes with `q̇_n`, since `q̇ᵀ P_μ(q') q̇ ≥ 0` has its minimum 0 at `q'
//! = q` when `q̇_n = 0`. (Without it, `N c` alone leaves the power
//! `½ q̇ᵀ Ṗ q̇ − q̇_nᵀ c`, non-zero when the null space and the end-point move
//! together.) With the storage
//! `E = ½ vᵀ M v + ½ q̇ᵀ P_μ q̇ + ½ ε q̇ᵀ I q̇ + U(x) + U_j(q)`, as for (R):
//!
//! ```text
//! dE/dt = q̇ᵀ B q̈ + ½ q̇ᵀ Ḃ q̇ + U̇ + U̇_j
//!       = vᵀ F_d + vᵀ F_int + q̇_nᵀ τ_d − τ_elasticᵀ J̄_μ v − ½ (ε̇⁺ − ε̇) q̇ᵀ I q̇,
//! ```
//!
//! using `½ q̇ᵀ d(Jᵀ M J)/dt q̇ = vᵀ M G`, `q̇ᵀ N_μ = q̇_nᵀ` and the skew symmetry of
//! `İ − 2C`. The joint fields' damping acts on `q̇_n` (`q̇_nᵀ τ_d ≤ 0`); the
//! remaining `−τ_elasticᵀ J̄_μ v` is the priority power the tick reports
//! (`TickReport::priority_power`): the work the end-point's motion does on the
//! joint fields' potential, which the actuators supply. So (R') is passive with
//! storage E, the priority work counted as supplied, at every configuration. `B` is
//! positive definite: in the coordinates `I^½`, with `Z = I^-½ Jᵀ = U Σ Vᵀ`, it is 1
//! in the null space of `Zᵀ` and `μ²/(σᵢ² + μ²) + m σᵢ² + ε` along `uᵢ` (for
//! isotropic M), where `m σᵢ² = λᵢ(W M)`. Away from singular configurations
//! (`μ = 0`, `ε = 0`), (R') is `I q̈ = Jᵀ Λ (a − G) + N (τ_j − c)` of
//! `stage_impedance` plus the null-space motion of `−κ` alone.
//!
//! Discretisation: the torque is held over the control period, as everywhere; the
//! regularisation keeps `q̈` bounded so that the hold stays faithful. Where the
//! period is known (the simulator says it), ε looks ahead over it ("When, at
//! speed") and ε̇ is at least the held rate, ε's growth
//! over the period the torque is held ([`held_epsilon_rate`]): near the onset ε grows
//! convexly, and the rate at the tick alone leaves most of a fast approach's growth
//! unpaid; likewise a redundant arm pays for the null-space inertia's growth over
//! the held period ([`held_null_space_rate`]), which κ's rate at the tick leaves
//! unpaid where μ² switches on. What the hold still adds is the sampled controller's
//! own work: the controller predicts it on the model for the period it is about to
//! hold ([`super::prediction`]), and the passivity observer and controller of
//! [`super::passivity`] take it out in the same tick where it would exceed what the
//! verdict tolerates; every run of the sweep stays within its tolerance
//! (`run_singular.rs`).
//!
//! **The pose task.** With the orientation commanded ([`super::pose`]) the task has
//! `d = space + r` coordinates, the velocity `(v, ω) = J_d q̇` and the apparent inertia
//! `M = diag(m, m, m, I, I, I)` of eq. (4) (`diag(m, m, I)` for the plane's (x, y, φ)),
//! constant in world axes. Nothing above used that `x` is a position: the storage's
//! rate needs only `d/dt (½ V_dᵀ M V_d) = V_dᵀ M (J_d q̈ + J̇_d q̇)`, true for any
//! `V_d = J_d q̇` and constant M, holonomic or not (ω is not the rate of any three
//! coordinates, and `J_ω` is no coordinate's Jacobian; `½ ωᵀ I ω` has no gyroscopic
//! term because I is commanded constant in world axes, see [`super::pose`]). So (R)
//! and (R') hold as written with `J → J_d`, `G → J̇_d q̇`, `F → (F, τ)` (the fields'
//! force and torque) and `F_int → (f_int, τ_int)`, and the same derivation gives
//! `dE/dt ≤ V_dᵀ F_int,d` with the storage
//! `E = ½ vᵀ M v + ½ ωᵀ I ω + ½ q̇ᵀ P_μ q̇ + ½ ε q̇ᵀ I q̇ + U(x) + U_r(R) + U_j(q)`,
//! the rotational fields' potential `U_r` included (their elastic torque is `−∂U_r`
//! along ω, so `U̇_r = −ωᵀ τ_elastic`).
//!
//! W mixes units in the pose task (1/kg, 1/(kg·m), 1/(kg·m²)), and so would `W + μ² 1`
//! and the eigenvalues of W. Both tasks are therefore formed in mass-scaled task
//! coordinates, `V̂ = M^½ V_d`: the Jacobian `Ĵ = M^½ J_d`, the commanded inertia 1,
//! the force `F̂ = M^-½ F_d`, the drift `Ĝ = M^½ J̇_d q̇` and the mobility
//! `Ŵ = Ĵ I⁻¹ Ĵᵀ = M^½ W M^½`, dimensionless. Then `Ĵᵀ Ĵ = J_dᵀ M J_d`,
//! `Ĵᵀ F̂ = J_dᵀ F_d`, `Ĵᵀ Ĝ = J_dᵀ M J̇_d q̇`, `½ V̂ᵀ V̂ = ½ V_dᵀ M V_d`, so (R) is
//! unchanged, and (R')'s `Λ_μ = M^½ (Ŵ + μ² 1)⁻¹ M^½` with `μ² = ρ λ_max(Ŵ) (1 − r/ρ)²`
//! (dimensionless) is the damped task inertia in the pose's units. r is taken per
//! block of Ŵ (translation and rotation, [`Layout::conditioning`]), and the pose
//! task in space switches on at its own [`POSE_THRESHOLD`]. The position task is the layout
//! with `M^½` kept out of the Jacobian (its masses enter as `mass`, its W is
//! `robot::mobility`'s and its shift in 1/kg, as before); the pose task is the layout
//! of the task rows scaled by `√M` with `mass = 1` ([`Layout`]). One implementation
//! serves both, over the task dimension `D` (3 for the position task and the plane's
//! (x, y, φ), 6 for the pose in space).
//!
//! Near the wrist singularity of a 6-joint arm (the UR5's θ₅ = 0, two wrist axes on
//! one line) the rotation block loses rank, at the elbow stretched and the shoulder
//! over the base the translation block does: every one is a zero of r and gets ε and
//! its held rate, the prediction and the passivity observer as the position task's
//! do (`run_singular_pose.rs`).
//!
//! [`TickReport::joint_kinetic_energy`]: super::TickReport::joint_kinetic_energy

use nalgebra::{Const, DMatrix, DVector, Dyn, Matrix6xX, OMatrix, SMatrix, SVector};

use super::damped::{pad_unused_of, shifted_solve_of, symmetric_range};
use crate::robot::{self, Chain, RobotError, Workspace, cholesky};

/// A task matrix (`D × D`: the mobility, the closed loop's task block), a task vector
/// and the task rows of the Jacobian (`D × n`), over the task dimension `D`.
pub type TaskMatrix<const D: usize> = SMatrix<f64, D, D>;
pub type TaskVector<const D: usize> = SVector<f64, D>;
pub type TaskJacobian<const D: usize> = OMatrix<f64, Const<D>, Dyn>;

/// ρ: the regularisation starts where the inverse condition number r of the
/// mass-weighted mobility `M^½ W M^½` falls below 0.1 (the arm's apparent end-point
/// mass in its heaviest direction more than ten times that in its lightest). The
/// onset is wide on purpose: approaching a singular configuration at speed, eq. (12)
/// as written spins the joints up (q̇ ~ v/σ_min(J)) before ε engages, and a 1 ms
/// sample-and-hold then injects energy (`run_singular.rs`). At speed the onset is
/// also looked ahead over [`LOOK_AHEAD`] control periods ([`held_epsilon`]).
pub const SINGULAR_THRESHOLD: f64 = 0.1;

/// ρ for the pose task in space (6 coordinates; the plane's (x, y, φ) takes
/// [`SINGULAR_THRESHOLD`]): r (see [`Layout::conditioning`]) of a 6-joint arm's
/// rotation block is anisotropic in ordinary configurations, its three wrist joints
/// moving very different inertias (measured: the UR5 at `ur5_carry.imp`'s start
/// r = 0.068, at (0.3, −1.2, 1.5, −1.6, −1.4, 0.4) 0.067; the Panda at
/// `panda_down.imp`'s and `panda_insert.imp`'s starts 0.16, the plane's 1:2:3 arm at
/// `planar_end_angle.imp`'s 0.43), and ρ = 0.1 would regularise the UR5 everywhere.
/// With ρ = 0.03 the UR5's ordinary configurations lie above 2ρ, where nothing is
/// formed; its wrist at θ₅ = 0.1 rad has r = 0.010 (regularised), at 0.3 rad 0.015.
pub const POSE_THRESHOLD: f64 = 0.03;

/// ε at the singular configuration itself (r = 0): the closed loop has the arm's
/// whole inertia in its singular direction, so that the end-point momentum the
/// singular direction takes over moves the joints no faster than it would move the
/// arm itself.
pub const SINGULAR_INERTIA: f64 = 1.0;

/// The look-ahead of the start of (R), in control periods: ε of a tick is
/// `max(ε(q), ε(q + H q̇))` with `H = 2 dt`, the shortest horizon that covers a
/// period in which the joints speed up (see the module documentation, "When, at
/// speed"; measured: with `H = dt` seed 2 of `run_singular_pose.rs` at 1 ms rises
/// 58 J, with `H = 3 dt` 0.78 J, with `H = 2 dt` nothing).
pub const LOOK_AHEAD: f64 = 2.0;

/// The joint-space step along q̇, rad (or m), of the central differences for ε̇ and
/// `q̇ᵀ Ṗ_μ q̇`.
const RATE_STEP: f64 = 1e-5;

/// The task coordinates the regularisation acts on, over the task dimension `D`
/// (see the module documentation, "The pose task"): for each coordinate the row of
/// the spatial Jacobian behind it (0–2 linear, 3–5 angular) and its scale, and how
/// many are used (`dim ≤ D`; the rest is padding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout<const D: usize> {
    rows: [usize; D],
    scale: TaskVector<D>,
    dim: usize,
    /// The position task: W is `robot::mobility`'s, unscaled (the masses enter as
    /// `mass`).
    translational: bool,
    /// ρ, where the regularisation starts: [`SINGULAR_THRESHOLD`] for the position
    /// task, [`POSE_THRESHOLD`] for the pose task.
    threshold: f64,
}

impl Layout<3> {
    /// The position task in `space` (2 or 3) coordinates: the linear rows, unscaled.
    pub fn position(space: usize) -> Self {
        Self {
            rows: [0, 1, 2],
            scale: TaskVector::<3>::repeat(1.0),
            dim: space,
            translational: true,
            threshold: SINGULAR_THRESHOLD,
        }
    }
}

impl<const D: usize> Layout<D> {
    /// The pose task: the Jacobian rows `rows` (the first `dim` used), each scaled by
    /// `scale` (√M: √kg for a linear row, √(kg·m²) for an angular one), the commanded
    /// inertia then 1.
    pub fn pose(rows: [usize; D], scale: TaskVector<D>, dim: usize) -> Self {
        Self {
            rows,
            scale,
            dim,
            translational: false,
            threshold: if dim == 6 {
                POSE_THRESHOLD
            } else {
                SINGULAR_THRESHOLD
            },
        }
    }

    /// The task coordinates used.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// r, the inverse condition number the regularisation switches on by, of the task
    /// mobility `w` ([`Layout::mobility`]) with commanded masses `mass`: for the
    /// position task [`conditioning`]; for the pose task the smaller of the inverse
    /// condition numbers of its two diagonal blocks, the rotational mobility `Ŵ_ωω`
    /// and the Schur complement `S_v = Ŵ_vv − Ŵ_vω Ŵ_ωω⁻¹ Ŵ_ωv` (the inverse of the
    /// task inertia's translational block, `S_v = (Λ̂_vv)⁻¹`).
    ///
    /// **Why not the whole Ŵ's.** The whole Ŵ's eigenvalues mix translation and
    /// rotation: they depend on the ratio of the commanded m to the commanded I, and on
    /// the point the linear velocity is taken at, through the coupling `v = v_c + ω ×
    /// p`; a real arm's tool offset makes Ŵ ill-conditioned in ordinary
    /// configurations (the UR5 at `ur5_carry.imp`'s start: 0.054 with the blocks each
    /// divided by its mean diagonal, 0.046 at (0.3, −1.2, 1.5, −1.6, −1.4, 0.4); the
    /// Panda 0.011), and ρ = 0.1 would regularise every tick of every pose task. Moving
    /// the point by p transforms `W` as `T W Tᵀ` with `T = [1, −[p]×; 0, 1]`, which
    /// leaves `W_ωω` and `(Λ_vv)⁻¹` unchanged; each block is in one unit, and the
    /// commanded inertia, isotropic per block, scales it without changing its
    /// conditioning. And `det W = det S_v · det W_ωω`, so r is zero exactly where J_d
    /// loses rank: the rotation block at a wrist singularity, `S_v` at the elbow's and
    /// the shoulder's. So r is the arm's, as the position task's is (for which it is
    /// the same number, with no rotation block), scale-free and dimensionless; the
    /// plane's (x, y, φ) switches on at the position task's ρ, the pose in space at
    /// [`POSE_THRESHOLD`].
    pub fn conditioning(&self, w: &TaskMatrix<D>, mass: &TaskVector<D>) -> f64 {
        if self.translational {
            return conditioning(w, mass, self.dim);
        }
        let (mut linear, mut angular) = ([0usize; 3], [0usize; 3]);
        let (mut n_linear, mut n_angular) = (0, 0);
        for k in 0..self.dim {
            if self.rows[k] < 3 {
                linear[n_linear] = k;
                n_linear += 1;
            } else {
                angular[n_angular] = k;
                n_angular += 1;
            }
        }
        let block = |rows: &[usize], cols: &[usize]| {
            nalgebra::Matrix3::from_fn(|i, j| {
                if i < rows.len() && j < cols.len() {
                    w[(rows[i], cols[j])]
                } else {
                    0.0
                }
            })
        };
        let (linear, angular) = (&linear[..n_linear], &angular[..n_angular]);
        let mut rotation = block(angular, angular);
        super::damped::pad_unused(&mut rotation, angular.len());
        let Some(inverse) = rotation.try_inverse() else {
            return 0.0;
        };
        let coupling = block(linear, angular);
        let mut schur = block(linear, linear) - coupling * inverse * coupling.transpose();
        super::damped::pad_unused(&mut schur, linear.len());
        let ratio = |a: &nalgebra::Matrix3<f64>| {
            let (smallest, largest) = super::damped::eigenvalue_range(a);
            let r = smallest.max(0.0) / largest;
            if r.is_finite() { r.min(1.0) } else { 0.0 }
        };
        ratio(&schur).min(ratio(&rotation))
    }

    /// μ² of (R') for the task mobility `w` and commanded masses `mass`:
    /// [`null_space_shift`] with the layout's r and ρ.
    pub fn null_space_shift(&self, w: &TaskMatrix<D>, mass: &TaskVector<D>) -> f64 {
        shift_for(w, self.conditioning(w, mass), self.threshold)
    }

    /// ε for the inverse condition number r: `ε_max (1 − r/ρ)²` below the layout's ρ.
    pub fn epsilon(&self, r: f64) -> f64 {
        epsilon_below(r, self.threshold)
    }

    /// The layout's ρ.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// The row of the spatial Jacobian behind coordinate `k`, and its scale.
    pub fn row(&self, k: usize) -> (usize, f64) {
        (self.rows[k], self.scale[k])
    }

    /// `Ĵ x` on the used coordinates, from the spatial Jacobian `full`.
    pub fn velocity(&self, full: &Matrix6xX<f64>, x: &[f64]) -> TaskVector<D> {
        let mut v = TaskVector::<D>::zeros();
        for (j, x) in x.iter().enumerate() {
            for k in 0..self.dim {
                v[k] += self.scale[k] * full[(self.rows[k], j)] * x;
            }
        }
        v
    }

    /// The task mobility at `q`, padded on unused coordinates so it stays invertible:
    /// the translational `W = J I⁻¹ Jᵀ` (1/kg) of the position task, or the scaled
    /// `Ŵ = Ĵ I⁻¹ Ĵᵀ` of the pose task (dimensionless; `column` holds n scratch values).
    ///
    /// # Errors
    ///
    /// As [`robot::mobility`].
    pub fn mobility(
        &self,
        chain: &Chain,
        ws: &mut Workspace,
        q: &[f64],
        column: &mut [f64],
    ) -> Result<TaskMatrix<D>, RobotError> {
        let mut w = TaskMatrix::<D>::zeros();
        if self.translational {
            let full = robot::mobility(chain, ws, q)?;
            for i in 0..self.dim {
                for j in 0..self.dim {
                    w[(i, j)] = full[(i, j)];
                }
            }
            pad_unused_of(&mut w, self.dim);
            return Ok(w);
        }
        let n = chain.n_joints();
        for b in 0..self.dim {
            {
                let full = robot::jacobian(chain, ws, q)?;
                for j in 0..n {
                    column[j] = self.scale[b] * full[(self.rows[b], j)];
                }
            }
            robot::solve_mass_matrix(chain, ws, q, &mut column[..n])?;
            let full = ws.jacobian();
            for a in 0..=b {
                let mut value = 0.0;
                for j in 0..n {
                    value += self.scale[a] * full[(self.rows[a], j)] * column[j];
                }
                w[(a, b)] = value;
                w[(b, a)] = value;
            }
        }
        pad_unused_of(&mut w, self.dim);
        Ok(w)
    }
}

/// The regularisation of one tick: ε (dimensionless) and its rate ε̇ (1/s), and the
/// inverse condition number r it was formed from (dimensionless, see [`conditioning`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Regularisation {
    pub epsilon: f64,
    pub rate: f64,
    pub conditioning: f64,
}

impl Regularisation {
    /// The regulariser's kinetic energy ½ ε q̇ᵀ I q̇, J.
    pub fn kinetic_energy(&self, inertia: &DMatrix<f64>, qd: &[f64]) -> f64 {
        if self.epsilon == 0.0 {
            return 0.0;
        }
        0.5 * self.epsilon * quadratic(inertia, qd)
    }

    /// Whether the loop is regularised: ε or its rate positive.
    pub fn active(&self) -> bool {
        self.epsilon > 0.0 || self.rate > 0.0
    }
}

/// `xᵀ A x`.
pub(super) fn quadratic(a: &DMatrix<f64>, x: &[f64]) -> f64 {
    let n = x.len();
    let mut e = 0.0;
    for i in 0..n {
        for j in 0..n {
            e += x[i] * a[(i, j)] * x[j];
        }
    }
    e
}

/// The position task's mobility W = J I⁻¹ Jᵀ (eq. 12's inverse end-point inertia,
/// 1/kg) restricted to the first `space` task axes: rows and columns of unused axes
/// cleared, then padded so W stays invertible ([`Layout::position`]).
///
/// # Errors
///
/// As [`robot::mobility`].
pub fn task_mobility(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    space: usize,
) -> Result<TaskMatrix<3>, RobotError> {
    Layout::position(space).mobility(chain, ws, q, &mut [])
}

/// r = λ_min / λ_max of `M^½ W M^½` for a task mobility `w` (padded, see
/// [`Layout::mobility`]) and commanded masses `mass` (kg; 1 for the pose layout,
/// whose Ŵ is scaled already): dimensionless, in [0, 1], zero at a singular
/// configuration and unchanged when the arm is scaled.
pub fn conditioning<const D: usize>(w: &TaskMatrix<D>, mass: &TaskVector<D>, dim: usize) -> f64 {
    let mut scaled = TaskMatrix::<D>::zeros();
    for i in 0..dim {
        for j in 0..dim {
            scaled[(i, j)] = mass[i].sqrt() * w[(i, j)] * mass[j].sqrt();
        }
    }
    pad_unused_of(&mut scaled, dim);
    let (smallest, largest) = symmetric_range(&scaled);
    let r = smallest.max(0.0) / largest;
    if r.is_finite() { r.min(1.0) } else { 0.0 }
}

/// ε for the inverse condition number r: `ε_max (1 − r/ρ)²` below ρ, zero above
/// (continuous, with a continuous slope, at ρ).
pub fn epsilon_of(r: f64) -> f64 {
    epsilon_below(r, SINGULAR_THRESHOLD)
}

/// `ε_max (1 − r/ρ)²` below `threshold` = ρ, zero above.
fn epsilon_below(r: f64, threshold: f64) -> f64 {
    let below = (1.0 - r / threshold).max(0.0);
    SINGULAR_INERTIA * below * below
}

/// μ²: the diagonal shift a redundant arm's task mobility W is inverted with (1/kg
/// for the position task, dimensionless for the pose task's Ŵ),
/// `μ² = ρ λ_max(W) (1 − r/ρ)²` below the threshold and zero above (continuous, with a
/// continuous slope), so that `Λ_μ = (W + μ²)⁻¹` and with it the closed loop's
/// inertia `P_μ` change as smoothly as ε does, over the same configurations: a
/// narrower onset makes `Ṗ_μ` too fast for the control period.
pub fn null_space_shift<const D: usize>(
    w: &TaskMatrix<D>,
    mass: &TaskVector<D>,
    dim: usize,
) -> f64 {
    shift_for(w, conditioning(w, mass, dim), SINGULAR_THRESHOLD)
}

/// `ρ λ_max(W) (1 − r/ρ)²` for the inverse condition number r and ρ = `threshold`.
fn shift_for<const D: usize>(w: &TaskMatrix<D>, r: f64, threshold: f64) -> f64 {
    let (_, largest) = symmetric_range(w);
    let below = (1.0 - r / threshold).max(0.0);
    let shift = threshold * largest * below * below;
    if shift.is_finite() { shift } else { 1.0 }
}

/// The scratch the probes of the regularisation's rates use: a second workspace, the
/// probed joint state and one joint-space column.
#[derive(Clone, Debug)]
pub struct Probe {
    pub ws: Workspace,
    pub q: Vec<f64>,
    pub column: Vec<f64>,
}

impl Probe {
    /// Scratch for `chain`.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.n_joints();
        Self {
            ws: Workspace::new(chain),
            q: vec![0.0; n],
            column: vec![0.0; n],
        }
    }

    /// ε at `q` (the probed state is `q` itself, not [`Probe::q`]).
    fn epsilon_at<const D: usize>(
        &mut self,
        layout: &Layout<D>,
        chain: &Chain,
        q: &[f64],
        mass: &TaskVector<D>,
    ) -> Result<f64, RobotError> {
        let w = layout.mobility(chain, &mut self.ws, q, &mut self.column)?;
        Ok(layout.epsilon(layout.conditioning(&w, mass)))
    }

    /// ε at `q + step q̇`.
    fn epsilon_along<const D: usize>(
        &mut self,
        layout: &Layout<D>,
        chain: &Chain,
        q: &[f64],
        qd: &[f64],
        step: f64,
        mass: &TaskVector<D>,
    ) -> Result<f64, RobotError> {
        let mut probe_q = std::mem::take(&mut self.q);
        probe_state(&mut probe_q, q, qd, step);
        let epsilon = self.epsilon_at(layout, chain, &probe_q, mass);
        self.q = probe_q;
        epsilon
    }
}

/// The step h (s) of a central difference along `qd`: [`RATE_STEP`] over the fastest
/// joint rate; `None` at rest.
fn rate_step(qd: &[f64]) -> Option<f64> {
    let speed = qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (speed > 0.0).then(|| RATE_STEP / speed)
}

/// `q + sign h q̇` into `probe_q`.
fn probe_state(probe_q: &mut [f64], q: &[f64], qd: &[f64], step: f64) {
    for ((p, q), qd) in probe_q.iter_mut().zip(q).zip(qd) {
        *p = q + step * qd;
    }
}

/// ε and ε̇ at the state (`q`, `qd`) for the task `layout` with commanded masses
/// `mass` (1 for the pose layout); ε̇ by a central difference along `qd`, formed only
/// near the threshold, with `probe` as scratch. With the control period known
/// (`period > 0`, s), ε̇ is at least the held rate [`held_epsilon_rate`]: what ε grows
/// by over the period the torque is held.
///
/// # Errors
///
/// As [`robot::mobility`].
#[allow(clippy::too_many_arguments)]
pub fn regularisation<const D: usize>(
    layout: &Layout<D>,
    chain: &Chain,
    ws: &mut Workspace,
    probe: &mut Probe,
    q: &[f64],
    qd: &[f64],
    mass: &TaskVector<D>,
    period: f64,
) -> Result<Regularisation, RobotError> {
    let w = layout.mobility(chain, ws, q, &mut probe.column)?;
    regularisation_at(&w, layout, chain, probe, q, qd, mass, period)
}

/// [`regularisation`] with the task mobility `w` at `q` already formed (the pose
/// task forms it in its kinematics stage).
///
/// # Errors
///
/// As [`robot::mobility`].
#[allow(clippy::too_many_arguments)]
pub fn regularisation_at<const D: usize>(
    w: &TaskMatrix<D>,
    layout: &Layout<D>,
    chain: &Chain,
    probe: &mut Probe,
    q: &[f64],
    qd: &[f64],
    mass: &TaskVector<D>,
    period: f64,
) -> Result<Regularisation, RobotError> {
    let r = layout.conditioning(w, mass);
    let at_q = layout.epsilon(r);
    let Some(dt) = held_period(period, qd) else {
        // No period to look ahead over: ε is ε(q), its rate the central difference.
        let Some(h) = rate_step(qd).filter(|_| r < 2.0 * layout.threshold) else {
            return Ok(Regularisation {
                epsilon: at_q,
                rate: 0.0,
                conditioning: r,
            });
        };
        let ahead = probe.epsilon_along(layout, chain, q, qd, h, mass)?;
        let behind = probe.epsilon_along(layout, chain, q, qd, -h, mass)?;
        return Ok(Regularisation {
            epsilon: at_q,
            rate: (ahead - behind) / (2.0 * h),
            conditioning: r,
        });
    };
    // The rule at the tick looks ahead over the horizon H.
    let epsilon = held_epsilon_along(layout, chain, probe, q, qd, mass, dt, 0.0, Some(at_q))?;
    let held = held_epsilon_rate(layout, chain, probe, q, qd, mass, dt, epsilon)?;
    let Some(h) = rate_step(qd).filter(|_| r < 2.0 * layout.threshold || epsilon > 0.0) else {
        return Ok(Regularisation {
            epsilon,
            rate: held,
            conditioning: r,
        });
    };
    let ahead = held_epsilon_along(layout, chain, probe, q, qd, mass, dt, h, None)?;
    let behind = held_epsilon_along(layout, chain, probe, q, qd, mass, dt, -h, None)?;
    Ok(Regularisation {
        epsilon,
        rate: ((ahead - behind) / (2.0 * h)).max(held),
        conditioning: r,
    })
}

/// The control period `period` when ε looks ahead from it: positive and finite, and
/// the arm moving (`qd` not all zero); `None` otherwise, where ε is ε(q).
fn held_period(period: f64, qd: &[f64]) -> Option<f64> {
    (period.is_finite() && period > 0.0 && qd.iter().any(|v| *v != 0.0)).then_some(period)
}

/// The ε of a tick, the one rule [`regularisation`], (R') and the prediction of the
/// held period ([`super::prediction`]) all take: `max(ε(q), ε(q + H q̇))` with the
/// horizon `H =` [`LOOK_AHEAD`]` · dt`, `at_q = ε(q)` already formed and
/// `dt = period` the control period (ε(q) alone where the period is not known or the
/// arm is at rest). See the module documentation, "When, at speed".
///
/// # Errors
///
/// As [`robot::mobility`].
#[allow(clippy::too_many_arguments)]
pub fn held_epsilon<const D: usize>(
    layout: &Layout<D>,
    chain: &Chain,
    probe: &mut Probe,
    q: &[f64],
    qd: &[f64],
    mass: &TaskVector<D>,
    period: f64,
    at_q: f64,
) -> Result<f64, RobotError> {
    match held_period(period, qd) {
        Some(dt) => held_epsilon_along(layout, chain, probe, q, qd, mass, dt, 0.0, Some(at_q)),
        None => Ok(at_q),
    }
}

/// [`held_epsilon`] at `q + step q̇` with the tick's q̇ held: `max(ε(q + step q̇),
/// ε(q + (step + H) q̇))`, `dt > 0` the control period; `here` is ε(q + step q̇) when
/// it is formed already.
#[allow(clippy::too_many_arguments)]
fn held_epsilon_along<const D: usize>(
    layout: &Layout<D>,
    chain: &Chain,
    probe: &mut Probe,
    q: &[f64],
    qd: &[f64],
    mass: &TaskVector<D>,
    dt: f64,
    step: f64,
    here: Option<f64>,
) -> Result<f64, RobotError> {
    let here = match here {
        Some(here) => here,
        None => probe.epsilon_along(layout, chain, q, qd, step, mass)?,
    };
    Ok(here.max(probe.epsilon_along(layout, chain, q, qd, step + horizon(dt), mass)?))
}

/// The look-ahead horizon `H = LOOK_AHEAD dt` of [`held_epsilon`] for the control
/// period `dt`, s.
fn horizon(dt: f64) -> f64 {
    LOOK_AHEAD * dt
}

/// The held rate of ε, 1/s: over the control period `dt`, the growth of the rule
/// [`held_epsilon`] from the tick's `epsilon` to the configuration the period
/// reaches at the tick's q̇, `(max(ε(q + dt q̇), ε(q + (dt + H) q̇)) − epsilon)⁺ / dt`.
///
/// **Why.** (R) pays for a growing regulariser with the joint damping `½ ε̇⁺ I q̇`:
/// the regulariser's kinetic energy `½ ε q̇ᵀ I q̇` grows by `½ Δε q̇ᵀ I q̇` as ε grows,
/// and the damping removes `½ ε̇ dt q̇ᵀ I q̇` over a period. The tick's torque is held
/// for the whole period, but ε grows convexly near the onset of the regularisation
/// (`ε_max (1 − r/ρ)²`): approaching a singular configuration at speed, ε goes from
/// 0.001 to 0.024 in one 1 ms period, and the instantaneous rate at the tick pays for
/// a small part of it. The sampled loop then gains the rest, up to 0.75 J in one
/// period (`run_passivity.rs`, the case a random seed found). Taking ε̇ at least the
/// forward difference over the held period pays for the period's whole growth at the
/// tick's q̇ (the rest, of order `dt² |q̈|`, is in the prediction); as dt → 0 it is
/// the instantaneous rate, so (R) in continuous time is unchanged.
#[allow(clippy::too_many_arguments)]
fn held_epsilon_rate<const D: usize>(
    layout: &Layout<D>,
    chain: &Chain,
    probe: &mut Probe,
    q: &[f64],
    qd: &[f64],
    mass: &TaskVector<D>,
    dt: f64,
    epsilon: f64,
) -> Result<f64, RobotError> {
    let end = held_epsilon_along(layout, chain, probe, q, qd, mass, dt, dt, None)?;
    Ok((end - epsilon).max(0.0) / dt)
}

/// q̈ of (R): `B⁻¹ (Jᵀ force + τ_j − Jᵀ M G − ε c − ½ ε̇⁺ I q̇)` with
/// `B = Jᵀ M J + ε I`; `jp` is the task Jacobian padded to `D × D` (unused
/// coordinates and joints padded with the identity; the pose layout's Ĵ, its masses
/// 1), `force` the end-point force F + F_int (N; the pose layout's F̂),
/// `tau_joint` the joint fields' torque, `dim` the task coordinates used.
#[allow(clippy::too_many_arguments)]
pub fn regularised_acceleration<const D: usize>(
    jp: &TaskMatrix<D>,
    inertia: &DMatrix<f64>,
    coriolis: &DVector<f64>,
    qd: &[f64],
    mass: &TaskVector<D>,
    force: TaskVector<D>,
    tau_joint: TaskVector<D>,
    drift: TaskVector<D>,
    regularisation: &Regularisation,
    dim: usize,
) -> TaskVector<D> {
    let n = qd.len();
    let epsilon = regularisation.epsilon;
    let damping = 0.5 * regularisation.rate.max(0.0);
    let mut b = TaskMatrix::<D>::identity();
    let mut rhs = TaskVector::<D>::zeros();
    for i in 0..n {
        for j in 0..n {
            let mut task = 0.0;
            for r in 0..dim {
                task += jp[(r, i)] * mass[r] * jp[(r, j)];
            }
            b[(i, j)] = task + epsilon * inertia[(i, j)];
        }
        let mut t = tau_joint[i] - epsilon * coriolis[i];
        for r in 0..dim {
            t += jp[(r, i)] * (force[r] - mass[r] * drift[r]);
        }
        for j in 0..n {
            t -= damping * inertia[(i, j)] * qd[j];
        }
        rhs[i] = t;
    }
    shifted_solve_of(&b, 0.0, &rhs)
}

/// What the redundant arm's closed loop (R') needs of a tick, besides the model's
/// workspace at the state: the task `layout`, the state, the task Jacobian (the
/// layout's rows, rows beyond its `dim` zero), the task mobility W and its damping
/// shift μ² (as the velocity split used them), the null-space velocity
/// `q̇_n = q̇ − J̄_μ v`, the commanded masses (kg; 1 for the pose layout), the
/// end-point force `F + F_int` (N; F̂ for the pose layout), the joint fields' torque
/// (at `q̇_n`) and the drift `G = J̇ q̇` (m/s²; Ĝ for the pose layout).
#[derive(Clone, Copy, Debug)]
pub struct RedundantTick<'a, const D: usize> {
    pub layout: Layout<D>,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub jacobian: &'a TaskJacobian<D>,
    pub mobility: &'a TaskMatrix<D>,
    pub shift: f64,
    pub null_qd: &'a [f64],
    pub mass: &'a TaskVector<D>,
    pub force: TaskVector<D>,
    pub tau_joint: &'a [f64],
    pub drift: TaskVector<D>,
    /// The control period, s (zero when not known): ε̇ is at least its held rate
    /// ([`held_epsilon_rate`]).
    pub period: f64,
}

/// What (R') gave: ε and ε̇, and the kinetic energy the closed loop keeps in joint
/// motion, `½ q̇ᵀ P_μ q̇ + ½ ε q̇ᵀ I q̇`, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RedundantResult {
    pub regularisation: Regularisation,
    pub joint_kinetic_energy: f64,
}

/// The buffers of (R') for an arm of n joints, allocated once.
#[derive(Clone, Debug)]
pub struct RedundantLoop {
    b: DMatrix<f64>,
    rhs: Vec<f64>,
    z: Vec<f64>,
}

impl RedundantLoop {
    /// Buffers for `n_joints` joints.
    pub fn new(n_joints: usize) -> Self {
        Self {
            b: DMatrix::zeros(n_joints, n_joints),
            rhs: vec![0.0; n_joints],
            z: vec![0.0; n_joints],
        }
    }

    /// q̈ of (R') into `qdd`, from the model's workspace `ws` at the tick's state
    /// (kinematics stage done) and `probe` as scratch for the central differences.
    ///
    /// # Errors
    ///
    /// As [`robot::mobility`]. A B that cannot be factored (it is positive definite by
    /// construction: only numbers that are not finite fail) gives a NaN `qdd`, which
    /// the tick's torque check refuses; so does a rate or a κ that is not finite (it is
    /// not replaced by zero, which would drop its term from the torque silently).
    pub fn acceleration<const D: usize>(
        &mut self,
        chain: &Chain,
        ws: &mut Workspace,
        probe: &mut Probe,
        tick: &RedundantTick<D>,
        qdd: &mut [f64],
    ) -> Result<RedundantResult, RobotError> {
        let n = tick.q.len();
        let dim = tick.layout.dim;
        let jac = tick.jacobian;
        let lambda = damped_inverse(tick.mobility, tick.shift);
        let r = tick.layout.conditioning(tick.mobility, tick.mass);
        let at_q = tick.layout.epsilon(r);
        let held = held_period(tick.period, tick.qd);
        let epsilon = held_epsilon(
            &tick.layout,
            chain,
            probe,
            tick.q,
            tick.qd,
            tick.mass,
            tick.period,
            at_q,
        )?;
        let inertia = ws.mass_matrix();
        // 2 T_n = q̇ᵀ P_μ q̇ = q̇ᵀ I q̇ − vᵀ Λ_μ v at the state, and the rates of it and
        // of ε along q̇ by central differences.
        let v = velocity(jac, tick.qd, dim);
        let kinetic = quadratic(inertia, tick.qd);
        let null_twice = (kinetic - v.dot(&(lambda * v))).max(0.0);
        let (mut p_rate, mut epsilon_rate) = (0.0, 0.0);
        if let Some(h) = rate_step(tick.qd) {
            let ahead = probe_values(chain, probe, tick, h)?;
            let behind = probe_values(chain, probe, tick, -h)?;
            p_rate = (ahead.0 - behind.0) / (2.0 * h);
            epsilon_rate = (ahead.1 - behind.1) / (2.0 * h);
        }
        if let Some(dt) = held {
            epsilon_rate = epsilon_rate.max(held_epsilon_rate(
                &tick.layout,
                chain,
                probe,
                tick.q,
                tick.qd,
                tick.mass,
                dt,
                epsilon,
            )?);
        }
        // The held rate of the null-space inertia (see [`held_null_space_rate`]): the
        // part of the period's growth of ½ q̇ᵀ P_μ q̇ that κ's rate at the tick does not
        // pay for is paid by the joint damper of ε̇, like ε's own growth.
        let null_rate = held_null_space_rate(chain, probe, tick, kinetic - v.dot(&(lambda * v)))?;
        if let Some(held) = null_rate
            && kinetic > 0.0
        {
            epsilon_rate += (held - p_rate).max(0.0) / kinetic;
        }
        let inertia = ws.mass_matrix();
        let coriolis = ws.coriolis();
        // κ along I q̇_n: q̇_nᵀ (c + κ) = ½ q̇ᵀ Ṗ_μ q̇.
        let null_norm = quadratic(inertia, tick.null_qd);
        let defect = 0.5 * p_rate
            - tick
                .null_qd
                .iter()
                .zip(coriolis.iter())
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let kappa_gain = if null_norm > 1e-12 * kinetic && null_norm > 0.0 {
            defect / null_norm
        } else {
            0.0
        };
        // z = τ_j − c − κ, then N_μ z = z − Jᵀ Λ_μ J I⁻¹ z.
        for i in 0..n {
            let mut i_qn = 0.0;
            for j in 0..n {
                i_qn += inertia[(i, j)] * tick.null_qd[j];
            }
            self.z[i] = tick.tau_joint[i] - coriolis[i] - kappa_gain * i_qn;
        }
        self.rhs.copy_from_slice(&self.z);
        robot::solve_mass_matrix(chain, ws, tick.q, &mut self.rhs)?;
        let jz = velocity(jac, &self.rhs, dim);
        let back = lambda * jz;
        let inertia = ws.mass_matrix();
        let coriolis = ws.coriolis();
        let damping = 0.5 * epsilon_rate.max(0.0);
        // B = Jᵀ (M − Λ_μ) J + (1 + ε) I and the right-hand side of (R').
        for i in 0..n {
            for j in 0..n {
                let mut task = 0.0;
                for a in 0..dim {
                    for c in 0..dim {
                        let m = if a == c { tick.mass[a] } else { 0.0 };
                        task += jac[(a, i)] * (m - lambda[(a, c)]) * jac[(c, j)];
                    }
                }
                self.b[(i, j)] = task + (1.0 + epsilon) * inertia[(i, j)];
            }
            let mut t = self.z[i] - epsilon * coriolis[i];
            for a in 0..dim {
                t += jac[(a, i)] * (tick.force[a] - tick.mass[a] * tick.drift[a] - back[a]);
            }
            for j in 0..n {
                t -= damping * inertia[(i, j)] * tick.qd[j];
            }
            self.rhs[i] = t;
        }
        if cholesky::factor_in_place(&mut self.b).is_err() {
            // B is positive definite whenever I is; only numbers that are not finite
            // get here, and the NaN makes the tick's torque check command the safe
            // torque with a coded fault.
            qdd.fill(f64::NAN);
        } else {
            qdd.copy_from_slice(&self.rhs);
            cholesky::forward_substitute(&self.b, qdd);
            cholesky::backward_substitute(&self.b, qdd);
        }
        Ok(RedundantResult {
            regularisation: Regularisation {
                epsilon,
                rate: epsilon_rate,
                conditioning: r,
            },
            joint_kinetic_energy: 0.5 * null_twice + 0.5 * epsilon * kinetic,
        })
    }
}

/// `(W + μ² 1)⁻¹`, or NaN if it cannot be formed (never for a finite padded mobility:
/// μ² > 0 wherever W is singular), which the tick's torque check refuses with a coded
/// fault; never a silent zero.
pub(super) fn damped_inverse<const D: usize>(w: &TaskMatrix<D>, shift: f64) -> TaskMatrix<D> {
    (w + TaskMatrix::<D>::identity() * shift)
        .try_inverse()
        .filter(|m| m.iter().all(|x| x.is_finite()))
        .unwrap_or_else(|| TaskMatrix::<D>::repeat(f64::NAN))
}

/// `J x` on the task coordinates used.
fn velocity<const D: usize>(jac: &TaskJacobian<D>, x: &[f64], dim: usize) -> TaskVector<D> {
    let mut v = TaskVector::<D>::zeros();
    for (j, x) in x.iter().enumerate() {
        for i in 0..dim {
            v[i] += jac[(i, j)] * x;
        }
    }
    v
}

/// The held rate of `q̇ᵀ P_μ q̇`, W·2 (J/s, twice the power): over the control period
/// `dt`, `(q̇ᵀ P_μ(q + dt q̇) q̇ − q̇ᵀ P_μ(q) q̇) / dt` at the tick's `q̇`, with
/// `at_tick = q̇ᵀ P_μ(q) q̇`; `None` when the period is not known, at rest, or where
/// neither end of the period is damped (μ² = 0 at q and at q + dt q̇: away from
/// singular configurations, where (R') is eq. (12) and κ's rate is left as it was).
///
/// **Why.** The closed loop (R') keeps `½ q̇ᵀ P_μ q̇` in its null-space motion, and κ
/// pays for that storage's change at the rate at the tick, `½ q̇ᵀ Ṗ_μ q̇`. The tick's
/// torque is held for the period, and `P_μ = I − Jᵀ (W + μ²)⁻¹ J` changes convexly
/// where μ² switches on (`ρ λ_max (1 − r/ρ)²`): a fast approach to a singular
/// configuration moves μ² from 10⁻⁴ to 3.5·10⁻³ in one 1 ms period, the end-point's
/// heaviest direction loses a few per cent of its apparent mass to the null space,
/// and the sampled loop gained 0.71 J in that one period (`run_singular.rs`, the
/// 3-link arm from (−0.7, 0.02, −0.02) rad at 5 m/s; with the held rate no period
/// of that run gains more than 57 mJ). The difference
/// `(held − rate at the tick)⁺` is paid for by the joint damper `−½ ε̇⁺ I q̇` of ε's
/// growth, its rate raised by `(held − rate)⁺ / q̇ᵀ I q̇` (power `−½ (held − rate)⁺`):
/// it only dissipates, and as dt → 0 the held rate is the rate at the tick, so (R')
/// in continuous time is unchanged. Damping rather than a larger κ: κ acts along
/// `I q̇_n` alone and cannot remove the energy where the null-space velocity is
/// small, which is where `P_μ` grows fastest (q̇ᵀ P_μ(q') q̇ has its minimum at q).
fn held_null_space_rate<const D: usize>(
    chain: &Chain,
    probe: &mut Probe,
    tick: &RedundantTick<D>,
    at_tick: f64,
) -> Result<Option<f64>, RobotError> {
    let period = tick.period;
    if !(period.is_finite() && period > 0.0) || tick.qd.iter().all(|v| *v == 0.0) {
        return Ok(None);
    }
    let (later, _, shift) = probe_values_with_shift(chain, probe, tick, period)?;
    if tick.shift <= 0.0 && shift <= 0.0 {
        return Ok(None);
    }
    Ok(Some((later - at_tick) / period))
}

/// At the probed configuration `q' = q + step q̇`: `q̇ᵀ P_μ(q') q̇` (with its own μ²)
/// and the tick's ε rule there ([`held_epsilon`] at q', the tick's q̇ held).
fn probe_values<const D: usize>(
    chain: &Chain,
    probe: &mut Probe,
    tick: &RedundantTick<D>,
    step: f64,
) -> Result<(f64, f64), RobotError> {
    let (p, at, _) = probe_values_with_shift(chain, probe, tick, step)?;
    let epsilon = match held_period(tick.period, tick.qd) {
        Some(dt) => {
            let (layout, mass) = (&tick.layout, tick.mass);
            held_epsilon_along(
                layout,
                chain,
                probe,
                tick.q,
                tick.qd,
                mass,
                dt,
                step,
                Some(at),
            )?
        }
        None => at,
    };
    Ok((p, epsilon))
}

/// [`probe_values`] and the μ² at `q'`.
fn probe_values_with_shift<const D: usize>(
    chain: &Chain,
    probe: &mut Probe,
    tick: &RedundantTick<D>,
    step: f64,
) -> Result<(f64, f64, f64), RobotError> {
    let layout = &tick.layout;
    probe_state(&mut probe.q, tick.q, tick.qd, step);
    let w = layout.mobility(chain, &mut probe.ws, &probe.q, &mut probe.column)?;
    let r = layout.conditioning(&w, tick.mass);
    let shift = shift_for(&w, r, layout.threshold);
    let lambda = damped_inverse(&w, shift);
    let epsilon = layout.epsilon(r);
    let full = robot::jacobian(chain, &mut probe.ws, &probe.q)?;
    let v = layout.velocity(full, tick.qd);
    let kinetic = quadratic(robot::mass_matrix(chain, &mut probe.ws, &probe.q)?, tick.qd);
    Ok((kinetic - v.dot(&(lambda * v)), epsilon, shift))
}
