//! Mechanical energy of the arm: kinetic co-energy ½ q̇ᵀ I q̇ (Appendix I) and gravitational potential.

use super::forward_kinematics::update_position;
use super::mass_matrix::mass_matrix;
use super::workspace::check_joint_vector;
use super::{Chain, RobotError, Workspace};

/// The kinetic co-energy E* = ½ q̇ᵀ I(q) q̇ of Appendix I, in J (equal to the kinetic energy
/// for a linkage).
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics), for both `q` and `qd`.
pub fn kinetic_energy(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<f64, RobotError> {
    check_joint_vector("q̇", qd, chain.n_joints())?;
    let inertia = mass_matrix(chain, ws, q)?;
    let mut energy = 0.0;
    for i in 0..qd.len() {
        for j in 0..qd.len() {
            energy += qd[i] * inertia[(i, j)] * qd[j];
        }
    }
    Ok(0.5 * energy)
}

/// The gravitational potential energy U(q) = −Σ mₖ gᵀ cₖ in J, zero when every centre of
/// mass is at the world origin; S(q) of eq. (11) is its gradient.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics).
pub fn potential_energy(chain: &Chain, ws: &mut Workspace, q: &[f64]) -> Result<f64, RobotError> {
    update_position(chain, ws, q)?;
    let gravity = chain.gravity();
    Ok(chain
        .bodies()
        .iter()
        .zip(&ws.com)
        .map(|(body, com)| -body.mass * gravity.dot(com))
        .sum())
}
