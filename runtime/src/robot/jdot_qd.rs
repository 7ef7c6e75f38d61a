//! J̇q̇: the acceleration of the tip at q̈ = 0, the term G(θ, ω) of eq. (12).

use nalgebra::Vector6;

use super::velocity::update_velocity;
use super::workspace::fresh;
use super::{Chain, RobotError, Workspace};

/// Computes J̇(q, q̇) q̇ at the tip, world axes.
///
/// Rows 0–2: the classical (not spatial) acceleration of the tip origin in m/s² when the
/// joints move at `qd` with q̈ = 0, i.e. dV/dt = J q̈ + J̇ q̇ with q̈ = 0 (G(θ, ω) of eq. 12).
/// Rows 3–5: the tip's angular acceleration in rad/s² under the same conditions.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics), for both `q` and `qd`.
pub fn jdot_qd<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w Vector6<f64>, RobotError> {
    update_velocity(chain, ws, q, qd)?;
    fill_jdot_qd(ws);
    Ok(&ws.jdot_qd)
}

/// Fills the result from the stages already in the workspace, unless it is fresh.
pub(crate) fn fill_jdot_qd(ws: &mut Workspace) {
    if !ws.is_fresh(fresh::JDOT_QD) {
        let last = ws.n - 1;
        let omega = ws.omega[last];
        let omega_dot = ws.omega_dot[last];
        let lever = ws.tip_position - ws.origin[last];
        let linear =
            ws.acceleration[last] + omega_dot.cross(&lever) + omega.cross(&omega.cross(&lever));
        ws.jdot_qd.fixed_rows_mut::<3>(0).copy_from(&linear);
        ws.jdot_qd.fixed_rows_mut::<3>(3).copy_from(&omega_dot);
        ws.fresh |= fresh::JDOT_QD;
    }
}
