//! Guards: spheres fixed on the arm's links that a phase's hills push on, as they push on
//! the end-point (issue 12 §4: the end-effector, and the arm, "has extent and shape").
//!
//! A hill `h` acts on guard `g` with the potential `U_h(x_g(q))` of its shape grown by the
//! guard's radius ([`Hill::force_and_potential_on_sphere`]), a function of the joint
//! positions alone through the guard's forward kinematics `x_g(q)`. Its joint torque is
//! the negative gradient over q, `−∂U/∂q = J_g(q)ᵀ F_h(x_g)` (Appendix I, `T = Jᵀ F`),
//! with `J_g` the guard point's own Jacobian. Summed over hills and guards this is a
//! conservative joint-space field: passive like every hill, whatever the mechanism.

use nalgebra::Vector3;

use super::{FieldSet, FieldState, Hill};
use crate::program::Guard;
use crate::robot::{self, Chain, RobotError, Workspace};

/// One guard, resolved: a sphere of `radius` m centred at `offset` (m) in the frame of
/// chain body `body`.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardPoint {
    pub name: String,
    /// The chain body (from 0) the sphere is fixed in.
    pub body: usize,
    /// The centre in that body's frame, m.
    pub offset: Vector3<f64>,
    /// m.
    pub radius: f64,
}

impl GuardPoint {
    /// The guard of a program.
    pub fn new(guard: &Guard) -> Self {
        Self {
            name: guard.name.clone(),
            body: guard.body,
            offset: Vector3::from(guard.offset),
            radius: guard.radius,
        }
    }

    /// The guard's clearance from a hill's shape, m: the distance from the shape to the
    /// sphere's surface (negative when they overlap), with the centre at `s.x`.
    pub fn clearance(&self, hill: &Hill, s: &FieldState) -> f64 {
        hill.signed_distance(s).0 - self.radius
    }
}

/// What the hills of `fields` do to the guards at joint positions `q`: adds
/// `Σ_g J_g(q)ᵀ Σ_h F_h(x_g)` to `torque` (N·m or N per joint) and returns
/// `Σ_g Σ_h U_h(x_g)` (J). Each guard's centre, m in world axes (`base` plus the
/// chain's position), is written to `centres`. `phase_time` and `invaders` are those of
/// the end-point's [`FieldState`].
///
/// # Errors
///
/// As [`robot::forward_kinematics`] for a bad `q`; [`RobotError::InvalidParameter`] for
/// a guard on a body the chain does not have.
#[allow(clippy::too_many_arguments)]
pub fn guard_torque(
    guards: &[GuardPoint],
    fields: &FieldSet,
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    base: &Vector3<f64>,
    state: &FieldState,
    centres: &mut [Vector3<f64>],
    torque: &mut [f64],
) -> Result<f64, RobotError> {
    check_guards(guards, chain)?;
    robot::forward_kinematics(chain, ws, q)?;
    Ok(add_guard_torque(
        guards, fields, chain, ws, base, state, centres, torque,
    ))
}

/// Checks that every guard is on a body of `chain`.
///
/// # Errors
///
/// [`RobotError::InvalidParameter`] naming the first guard that is not.
pub fn check_guards(guards: &[GuardPoint], chain: &Chain) -> Result<(), RobotError> {
    match guards.iter().find(|g| g.body >= chain.n_joints()) {
        None => Ok(()),
        Some(g) => Err(RobotError::InvalidParameter {
            reason: format!(
                "guard `{}` is on body {}, but the chain has {} bodies, numbered from 0",
                g.name,
                g.body,
                chain.n_joints()
            ),
        }),
    }
}

/// [`guard_torque`] with the position stage of `ws` already computed at the state and
/// the guards checked against the chain ([`check_guards`]): the controller's tick.
/// Allocates nothing.
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_guard_torque(
    guards: &[GuardPoint],
    fields: &FieldSet,
    chain: &Chain,
    ws: &Workspace,
    base: &Vector3<f64>,
    state: &FieldState,
    centres: &mut [Vector3<f64>],
    torque: &mut [f64],
) -> f64 {
    let mut potential = 0.0;
    for (guard, centre) in guards.iter().zip(centres.iter_mut()) {
        let point = robot::body_point_fresh(ws, guard.body, &guard.offset);
        *centre = base + point;
        let at = FieldState {
            x: *centre,
            v: Vector3::zeros(),
            ..*state
        };
        let mut force = Vector3::zeros();
        for (_, hill) in fields.hills() {
            let (f, u) = hill.force_and_potential_on_sphere(&at, guard.radius);
            force += f;
            potential += u;
        }
        if force != Vector3::zeros() {
            robot::add_body_point_torque(chain, ws, guard.body, &point, &force, torque);
        }
    }
    potential
}
