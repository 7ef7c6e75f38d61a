//! The per-tick bundle: everything the controller of eq. (12) needs at one state.

use super::{
    Chain, RobotError, Workspace, coriolis, gravity_torque, jacobian, jdot_qd, mass_matrix,
};

/// Computes, at state (`q`, `qd`), the tip pose X = L(q), the Jacobian J(q), J̇q̇ = G(θ, ω),
/// the inertia I(q), C(q, q̇)q̇ and S(q) of eqs. (11)–(12), sharing the kinematic stages.
/// Read the results from the workspace accessors ([`Workspace::tip`],
/// [`Workspace::jacobian`], [`Workspace::jdot_qd`], [`Workspace::mass_matrix`],
/// [`Workspace::coriolis`], [`Workspace::gravity`]).
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics), for both `q` and `qd`.
pub fn tick(chain: &Chain, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<(), RobotError> {
    jacobian(chain, ws, q)?;
    jdot_qd(chain, ws, q, qd)?;
    mass_matrix(chain, ws, q)?;
    coriolis(chain, ws, q, qd)?;
    gravity_torque(chain, ws, q)?;
    Ok(())
}
