//! Forward dynamics q̈ = I⁻¹(τ − C q̇ − S − V(q̇)) of eq. (11), by Cholesky factorisation.

use nalgebra::DVector;

use super::cholesky::{backward_substitute, factor_in_place, forward_substitute};
use super::mass_matrix::mass_matrix;
use super::workspace::{check_joint_vector, fresh};
use super::{Chain, RobotError, Workspace, coriolis, friction_torque, gravity_torque};

/// Computes the joint acceleration q̈ (rad/s² or m/s²) that joint torques `tau` (N·m or N)
/// produce at state (`q`, `qd`): eq. (11) solved for dω/dt, with T_act + T_int = `tau`.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics) for `q`, `qd` and `tau`;
/// [`RobotError::SingularInertia`] when I(q) is not positive definite.
pub fn forward_dynamics<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>, RobotError> {
    ws.adopt(chain)?;
    check_joint_vector("τ", tau, ws.n)?;
    update_cholesky(chain, ws, q)?;
    coriolis(chain, ws, q, qd)?;
    gravity_torque(chain, ws, q)?;
    friction_torque(chain, ws, qd)?;

    // The right-hand side τ − C q̇ − S − V, then two triangular solves.
    for (i, torque) in tau.iter().enumerate() {
        ws.qdd[i] = torque - ws.coriolis[i] - ws.gravity[i] - ws.friction[i];
    }
    forward_substitute(&ws.cholesky, ws.qdd.as_mut_slice());
    backward_substitute(&ws.cholesky, ws.qdd.as_mut_slice());
    Ok(&ws.qdd)
}

/// Overwrites `values` (a joint-space force, N·m or N) with I(q)⁻¹ `values`: the joint
/// acceleration that force causes from rest, Y = I⁻¹ being the mobility of Appendix I.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics); [`RobotError::WrongJointCount`]
/// for `values` of the wrong length; [`RobotError::SingularInertia`].
pub fn solve_mass_matrix(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    values: &mut [f64],
) -> Result<(), RobotError> {
    ws.adopt(chain)?;
    if values.len() != ws.n {
        return Err(RobotError::WrongJointCount {
            what: "force",
            expected: ws.n,
            got: values.len(),
        });
    }
    update_cholesky(chain, ws, q)?;
    forward_substitute(&ws.cholesky, values);
    backward_substitute(&ws.cholesky, values);
    Ok(())
}

/// Factors I(q) = L Lᵀ into the workspace unless the factor is already up to date.
pub(crate) fn update_cholesky(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<(), RobotError> {
    mass_matrix(chain, ws, q)?;
    if !ws.is_fresh(fresh::CHOLESKY) {
        ws.cholesky.copy_from(&ws.mass_matrix);
        if !factor_in_place(&mut ws.cholesky) {
            return Err(RobotError::SingularInertia);
        }
        ws.fresh |= fresh::CHOLESKY;
    }
    Ok(())
}
