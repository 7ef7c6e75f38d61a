//! The velocity-dependent joint forces V(q̇) of eq. (11): viscous damping and Coulomb friction.

use nalgebra::DVector;

use super::workspace::check_joint_vector;
use super::{Chain, RobotError, Workspace};

/// Computes V(q̇) in N·m or N: `damping · q̇ + friction · sign(q̇)` per joint, with
/// sign(0) = 0, so a joint at rest feels no friction torque.
///
/// # Errors
///
/// [`RobotError::WrongJointCount`] or [`RobotError::NonFinite`] for a bad `qd`,
/// [`RobotError::WorkspaceMismatch`] for a workspace of another size.
pub fn friction_torque<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    qd: &[f64],
) -> Result<&'w DVector<f64>, RobotError> {
    ws.adopt(chain)?;
    check_joint_vector("q̇", qd, ws.n)?;
    for (i, joint) in chain.joints().iter().enumerate() {
        let sign = if qd[i] > 0.0 {
            1.0
        } else if qd[i] < 0.0 {
            -1.0
        } else {
            0.0
        };
        ws.friction[i] = joint.damping * qd[i] + joint.friction * sign;
    }
    Ok(&ws.friction)
}
