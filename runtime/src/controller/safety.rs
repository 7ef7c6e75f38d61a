//! The controller's guard against non-finite or absurd numbers, and the safe command
//! it falls back to.
//!
//! Every tick checks, in order, the measured state (before any kinematics), the summed
//! field force and joint-space field torque (after the fields stage) and the torque of
//! eq. (12) (after the impedance stage). A value that is NaN, infinite or beyond the
//! limits below is a [`Fault`]: the tick then commands the **safe torque** instead of
//! eq. (12) and reports the fault; no code path turns a bad number into a torque.
//!
//! **The safe torque** is gravity compensation plus joint damping proportional to the
//! model's inertia,
//!
//! ```text
//! τ_safe = S(q) − λ I(q) q̇,        λ = SAFE_DAMPING_RATE,
//! ```
//!
//! with no friction compensation. *Why it is passive.* With the arm's equations of
//! motion `I(q) q̈ + c(q, q̇) + S(q) + V(q̇) = τ` (eq. 11) and the model exact, the
//! gravity terms cancel and the kinetic energy `T = ½ q̇ᵀ I q̇` obeys
//!
//! ```text
//! dT/dt = q̇ᵀ I q̈ + ½ q̇ᵀ İ q̇ = q̇ᵀ (τ − c − S − V) + ½ q̇ᵀ İ q̇
//!       = −λ q̇ᵀ I q̇ − q̇ᵀ V(q̇) + q̇ᵀ (½ İ q̇ − c)
//!       = −2 λ T − q̇ᵀ V(q̇)  ≤ 0,
//! ```
//!
//! because `q̇ᵀ (½ İ q̇ − c(q, q̇)) = 0` for every mechanical system (the power of the
//! Coriolis and centrifugal forces is zero: `İ − 2C` is skew-symmetric) and friction
//! dissipates (`q̇ᵀ V(q̇) ≥ 0`). The arm therefore coasts to rest with its kinetic
//! energy decaying at least as fast as `e^(−2λt)`, never rising, wherever it is; it
//! neither falls under gravity nor is pulled anywhere. With model error the gravity
//! residual `S_model − S_real` is a conservative joint torque (the gradient of the
//! difference of two potentials), so the total energy, with that potential, still
//! never rises.
//!
//! When the measured state itself is at fault nothing can be computed from it: the
//! tick holds the gravity torque of the last good state (zero before the first). A
//! constant torque is the gradient of the linear potential `−τᵀ q`, so holding it
//! injects no energy either.

use crate::robot::Workspace;

/// Joint positions (rad or m) and velocities (rad/s or m/s) beyond this magnitude
/// are refused as absurd: no arm turns a million radians a second, and sines of
/// angles that large have lost every digit of their meaning.
pub const STATE_LIMIT: f64 = 1e6;

/// End-point forces (N: the summed field force and the measured interface force)
/// beyond this magnitude are refused as absurd.
pub const FORCE_LIMIT: f64 = 1e9;

/// Joint torques (N·m or N: joint-space field torques and the torque of eq. 12
/// before saturation) beyond this magnitude are refused as absurd.
pub const TORQUE_LIMIT: f64 = 1e9;

/// The rate λ of the safe command's joint damping `−λ I(q) q̇`, 1/s: the kinetic
/// energy decays at least as `e^(−2λt)` (a time constant of 50 ms).
pub const SAFE_DAMPING_RATE: f64 = 10.0;

/// Which measured quantity a [`Fault::State`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateSlot {
    /// Joint positions.
    Q,
    /// Joint velocities.
    Qd,
    /// The measured interface force.
    InterfaceForce,
    /// The measured interface torque of a task with orientation (issue 12).
    InterfaceTorque,
}

impl StateSlot {
    /// The name used in messages and in the serve protocol: `q`, `qd`, `f_int`,
    /// `tau_int`.
    pub fn name(self) -> &'static str {
        match self {
            StateSlot::Q => "q",
            StateSlot::Qd => "qd",
            StateSlot::InterfaceForce => "f_int",
            StateSlot::InterfaceTorque => "tau_int",
        }
    }

    /// The limit values of this slot are held to.
    pub fn limit(self) -> f64 {
        match self {
            StateSlot::Q | StateSlot::Qd => STATE_LIMIT,
            StateSlot::InterfaceForce => FORCE_LIMIT,
            StateSlot::InterfaceTorque => TORQUE_LIMIT,
        }
    }
}

/// A number the controller refused, and where it came from. The tick that finds one
/// commands the safe torque (see the module documentation) and reports it in
/// [`TickReport::fault`](super::TickReport::fault).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// A measured value (`slot[index]`) that is not finite or beyond its limit.
    State {
        slot: StateSlot,
        index: usize,
        value: f64,
    },
    /// The force of the task field at `index` of the phase's
    /// [`FieldSet::task`](crate::field::FieldSet::task) list, N (its largest
    /// component, or NaN).
    TaskField { index: usize, value: f64 },
    /// The torque of the joint-space field at `index` of
    /// [`FieldSet::joint`](crate::field::FieldSet::joint), N·m or N.
    JointField { index: usize, value: f64 },
    /// The torque of eq. (12) for joint `joint`, before saturation, N·m or N.
    Torque { joint: usize, value: f64 },
    /// The torque of the rotational field at `index` of
    /// [`FieldSet::rotation`](crate::field::FieldSet::rotation) on the end-point's
    /// orientation, N·m (its largest component, or NaN).
    RotationField { index: usize, value: f64 },
}

/// Whether `value` is finite and within `limit` in magnitude.
pub fn admissible(value: f64, limit: f64) -> bool {
    value.is_finite() && value.abs() <= limit
}

/// The first value of `values` that is not [`admissible`], with its index.
pub fn first_inadmissible(values: &[f64], limit: f64) -> Option<(usize, f64)> {
    values
        .iter()
        .position(|v| !admissible(*v, limit))
        .map(|i| (i, values[i]))
}

/// The component of largest magnitude of a force, NaN first: what a fault reports.
pub fn worst_component(values: impl Iterator<Item = f64>) -> f64 {
    let mut worst = 0.0f64;
    for v in values {
        if v.is_nan() {
            return v;
        }
        if v.abs() > worst.abs() {
            worst = v;
        }
    }
    worst
}

/// Writes `τ_safe = S(q) − λ I(q) q̇` into `torque`, from the gravity and inertia the
/// kinematics stage left in `ws` for the state (`q`, `qd`).
pub fn safe_torque(ws: &Workspace, qd: &[f64], torque: &mut [f64]) {
    let inertia = ws.mass_matrix();
    let gravity = ws.gravity();
    for (i, slot) in torque.iter_mut().enumerate() {
        let mut damping = 0.0;
        for (j, rate) in qd.iter().enumerate() {
            damping += inertia[(i, j)] * rate;
        }
        *slot = gravity[i] - SAFE_DAMPING_RATE * damping;
    }
}
