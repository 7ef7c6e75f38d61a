//! Forward kinematics X = L(q): the pose of every body and of the tip in the world frame.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::workspace::{check_joint_vector, fresh, same_values};
use super::{Chain, RobotError, Workspace};

/// Computes the world pose of the tip frame at joint positions `q` (rad or m, chain order).
///
/// The tip origin is X = L(q) of the paper (Appendix I). Also fills the position stage
/// every other algorithm reads: body orientations and origins, joint axes, centres of mass
/// and world-axis inertias.
///
/// # Errors
///
/// [`RobotError::WrongJointCount`] or [`RobotError::NonFinite`] for a bad `q`,
/// [`RobotError::WorkspaceMismatch`] for a workspace of another size.
pub fn forward_kinematics<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w Isometry3<f64>, RobotError> {
    update_position(chain, ws, q)?;
    Ok(&ws.tip)
}

/// Runs the position stage unless it is already up to date for `chain` and `q`.
pub(crate) fn update_position(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<(), RobotError> {
    ws.adopt(chain)?;
    if ws.is_fresh(fresh::POSITION) && same_values(q, &ws.q) {
        return Ok(());
    }
    check_joint_vector("q", q, ws.n)?;
    ws.fresh = 0;
    ws.q.copy_from_slice(q);

    // Walk from the base to the tip, composing each joint's fixed placement and motion.
    let mut parent_rotation = Matrix3::identity();
    let mut parent_origin = Vector3::zeros();
    for (i, (constants, body)) in chain.constants().iter().zip(chain.bodies()).enumerate() {
        let joint_rotation = parent_rotation * constants.placement_rotation;
        let joint_origin = parent_origin + parent_rotation * constants.placement_translation;
        let axis = joint_rotation * constants.axis;
        let (rotation, origin) = if constants.revolute {
            // Rodrigues' formula: exp([a]× θ) = I + sin θ [a]× + (1 − cos θ) [a]×².
            let (sin, cos) = q[i].sin_cos();
            let motion = Matrix3::identity()
                + constants.axis_cross * sin
                + constants.axis_cross_squared * (1.0 - cos);
            (joint_rotation * motion, joint_origin)
        } else {
            (joint_rotation, joint_origin + axis * q[i])
        };
        ws.rotation[i] = rotation;
        ws.origin[i] = origin;
        ws.axis[i] = axis;
        ws.com[i] = origin + rotation * body.com;
        ws.inertia[i] = rotation * body.inertia * rotation.transpose();
        parent_rotation = rotation;
        parent_origin = origin;
    }

    // The tip frame is fixed in the last body.
    let tip_rotation = parent_rotation * chain.tip_rotation();
    let tip_origin = parent_origin + parent_rotation * chain.tip().translation.vector;
    ws.tip_rotation = tip_rotation;
    ws.tip = Isometry3::from_parts(
        Translation3::from(tip_origin),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(tip_rotation)),
    );
    ws.fresh = fresh::POSITION;
    Ok(())
}
