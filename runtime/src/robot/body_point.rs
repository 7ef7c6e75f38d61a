//! A point fixed in one body of the chain (a guard on a link): its world position, its
//! linear Jacobian, and the joint torque `Jᵀ F` of a force on it (Appendix I, `T = Jᵀ F`).

use nalgebra::{Matrix3xX, Vector3};

use super::forward_kinematics::update_position;
use super::{Chain, RobotError, Workspace};

/// Checks that `body` is one of the chain's bodies.
fn check_body(chain: &Chain, body: usize) -> Result<(), RobotError> {
    if body < chain.n_joints() {
        Ok(())
    } else {
        Err(RobotError::InvalidParameter {
            reason: format!(
                "body {body} does not exist: the chain has {} bodies, numbered from 0",
                chain.n_joints()
            ),
        })
    }
}

/// The world position (m, the chain's base frame) of the point `offset` (m, in the
/// frame of body `body`, the body joint `body` moves) at joint positions `q`.
///
/// # Errors
///
/// [`RobotError::InvalidParameter`] for a body the chain does not have, and the errors
/// of [`forward_kinematics`](super::forward_kinematics).
pub fn body_point(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    body: usize,
    offset: &Vector3<f64>,
) -> Result<Vector3<f64>, RobotError> {
    check_body(chain, body)?;
    update_position(chain, ws, q)?;
    Ok(body_point_fresh(ws, body, offset))
}

/// [`body_point`] from the position stage already in `ws`, for a body of its chain.
pub(crate) fn body_point_fresh(ws: &Workspace, body: usize, offset: &Vector3<f64>) -> Vector3<f64> {
    ws.origin[body] + ws.rotation[body] * offset
}

/// The 3 × n linear Jacobian of the point `offset` of body `body` at `q`, written into
/// `out`: `ẋ = J q̇` in m/s. Joint `i` up to `body` contributes `aᵢ × (x − pᵢ)`
/// (revolute, axis `aᵢ` through `pᵢ`) or `aᵢ` (prismatic); the joints beyond `body` do
/// not move the point, and their columns are zero. Returns the point's position.
///
/// # Errors
///
/// As [`body_point`], and [`RobotError::WrongJointCount`] when `out` does not have
/// one column per joint.
pub fn body_point_jacobian(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    body: usize,
    offset: &Vector3<f64>,
    out: &mut Matrix3xX<f64>,
) -> Result<Vector3<f64>, RobotError> {
    if out.ncols() != chain.n_joints() {
        return Err(RobotError::WrongJointCount {
            what: "Jacobian column",
            expected: chain.n_joints(),
            got: out.ncols(),
        });
    }
    let point = body_point(chain, ws, q, body, offset)?;
    for (i, constants) in chain.constants().iter().enumerate() {
        let column = if i > body {
            Vector3::zeros()
        } else if constants.revolute {
            ws.axis[i].cross(&(point - ws.origin[i]))
        } else {
            ws.axis[i]
        };
        out.set_column(i, &column);
    }
    Ok(point)
}

/// Adds `J(q)ᵀ force` into `torque` (N·m or N per joint) for a force (N, world frame) on
/// the point `point` (m, world frame) fixed in body `body`, with the position stage of
/// `ws` already computed at the state of `point` (by [`body_point`]). No allocation.
pub(crate) fn add_body_point_torque(
    chain: &Chain,
    ws: &Workspace,
    body: usize,
    point: &Vector3<f64>,
    force: &Vector3<f64>,
    torque: &mut [f64],
) {
    for (i, (constants, t)) in chain.constants().iter().zip(torque).enumerate() {
        if i > body {
            break;
        }
        *t += if constants.revolute {
            ws.axis[i].cross(&(point - ws.origin[i])).dot(force)
        } else {
            ws.axis[i].dot(force)
        };
    }
}
