//! The per-tick bundle: everything the controller of eq. (12) needs at one state.

use super::jacobian::fill_jacobian;
use super::jdot_qd::fill_jdot_qd;
use super::mass_matrix::fill_mass_matrix;
use super::rnea::{fill_coriolis, fill_gravity};
use super::velocity::update_velocity;
use super::{Chain, RobotError, Workspace};

/// Computes, at state (`q`, `qd`), the tip pose X = L(q), the Jacobian J(q), J̇q̇ = G(θ, ω),
/// the inertia I(q), C(q, q̇)q̇ and S(q) of eqs. (11)–(12), running each kinematic stage once.
/// Read the results from the workspace accessors ([`Workspace::tip_position`],
/// [`Workspace::jacobian`], [`Workspace::jdot_qd`], [`Workspace::mass_matrix`],
/// [`Workspace::coriolis`], [`Workspace::gravity`]).
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics), for both `q` and `qd`.
pub fn tick(chain: &Chain, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<(), RobotError> {
    update_velocity(chain, ws, q, qd)?;
    fill_jacobian(chain, ws);
    fill_jdot_qd(ws);
    fill_mass_matrix(chain, ws);
    fill_coriolis(chain, ws);
    fill_gravity(chain, ws);
    Ok(())
}
