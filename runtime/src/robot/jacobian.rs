//! The spatial Jacobian of the tip origin, V = J(q) q̇ (Appendix I), in world axes.

use nalgebra::{Matrix6xX, Vector3};

use super::forward_kinematics::update_position;
use super::workspace::fresh;
use super::{Chain, RobotError, Workspace};

/// Computes the 6 × n Jacobian of the tip at `q`, world axes.
///
/// Rows 0–2 are the translational Jacobian J(θ) of the paper (tip-origin velocity in m/s
/// per unit joint velocity); rows 3–5 map q̇ to the tip's angular velocity in rad/s.
/// A revolute column is `(a × (X − p), a)` with `a` the world joint axis and `p` a point on
/// it; a prismatic column is `(a, 0)`. [`Workspace::linear_jacobian`] views rows 0–2.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics).
pub fn jacobian<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w Matrix6xX<f64>, RobotError> {
    update_position(chain, ws, q)?;
    fill_jacobian(chain, ws);
    Ok(&ws.jacobian)
}

/// Fills the result from the stages already in the workspace, unless it is fresh.
pub(crate) fn fill_jacobian(chain: &Chain, ws: &mut Workspace) {
    if !ws.is_fresh(fresh::JACOBIAN) {
        let tip = ws.tip_position;
        for (i, constants) in chain.constants().iter().enumerate() {
            let axis = ws.axis[i];
            let (linear, angular) = if constants.revolute {
                (axis.cross(&(tip - ws.origin[i])), axis)
            } else {
                (axis, Vector3::zeros())
            };
            let mut column = ws.jacobian.column_mut(i);
            column.fixed_rows_mut::<3>(0).copy_from(&linear);
            column.fixed_rows_mut::<3>(3).copy_from(&angular);
        }
        ws.fresh |= fresh::JACOBIAN;
    }
}
