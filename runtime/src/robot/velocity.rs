//! The velocity stage: body angular velocities and the accelerations that q̇ alone causes.

use nalgebra::Vector3;

use super::forward_kinematics::update_position;
use super::workspace::{check_joint_vector, fresh, same_values};
use super::{Chain, RobotError, Workspace};

/// Runs the position stage for `q` and the velocity stage for `q̇` unless they are up to date.
///
/// The velocity stage is the forward pass of the recursive Newton–Euler algorithm at
/// q̈ = 0 and without gravity: for every body its angular velocity ω, its angular
/// acceleration ω̇ and the acceleration of its origin, world frame. These are the
/// "centrifugal and coriolis accelerations" behind C(θ, ω) of eq. (11) and G(θ, ω) of
/// eq. (12).
pub(crate) fn update_velocity(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<(), RobotError> {
    update_position(chain, ws, q)?;
    if ws.is_fresh(fresh::VELOCITY) && same_values(qd, &ws.qd) {
        return Ok(());
    }
    check_joint_vector("q̇", qd, ws.n)?;
    ws.fresh &= !fresh::VELOCITY_DEPENDENT;
    ws.qd.copy_from_slice(qd);

    // The base is fixed: zero velocity and acceleration at every point of it.
    let mut parent_omega = Vector3::zeros();
    let mut parent_omega_dot = Vector3::zeros();
    let mut parent_acceleration = Vector3::zeros();
    let mut parent_origin = Vector3::zeros();
    for (i, constants) in chain.constants().iter().enumerate() {
        let axis = ws.axis[i];
        let joint_velocity = axis * qd[i];

        // The lever from the parent origin rotates with the parent body.
        let lever = ws.origin[i] - parent_origin;
        let mut acceleration = parent_acceleration
            + parent_omega_dot.cross(&lever)
            + parent_omega.cross(&parent_omega.cross(&lever));
        let (omega, omega_dot) = if constants.revolute {
            // The axis turns with the parent: d(a q̇)/dt = ω_parent × a q̇ at q̈ = 0.
            (
                parent_omega + joint_velocity,
                parent_omega_dot + parent_omega.cross(&joint_velocity),
            )
        } else {
            // Sliding along a turning axis adds the Coriolis acceleration 2 ω × a q̇.
            acceleration += 2.0 * parent_omega.cross(&joint_velocity);
            (parent_omega, parent_omega_dot)
        };
        ws.omega[i] = omega;
        ws.omega_dot[i] = omega_dot;
        ws.acceleration[i] = acceleration;
        parent_omega = omega;
        parent_omega_dot = omega_dot;
        parent_acceleration = acceleration;
        parent_origin = ws.origin[i];
    }
    ws.fresh |= fresh::VELOCITY;
    Ok(())
}
