//! The end-point mobility W = J I⁻¹ Jᵀ and the ellipsoid of gyration (paper, Appendix I).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::cholesky::forward_substitute;
use super::forward_dynamics::update_cholesky;
use super::workspace::fresh;
use super::{Chain, Gyration, RobotError, Workspace, jacobian};

/// Computes the translational end-point mobility W(θ) = J Y Jᵀ with Y = I⁻¹ (Appendix I),
/// in 1/kg, world axes: from rest, a tip force F (N) causes the tip acceleration W F.
///
/// W is formed as Zᵀ Z with Z = L⁻¹ Jᵀ and I = L Lᵀ, so it is symmetric positive
/// semidefinite by construction. It loses rank where J does (the 2-link arm stretched or
/// folded) even though Y stays finite.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics); [`RobotError::SingularInertia`].
pub fn mobility<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w Matrix3<f64>, RobotError> {
    update_cholesky(chain, ws, q)?;
    jacobian(chain, ws, q)?;
    if !ws.is_fresh(fresh::MOBILITY) {
        for row in 0..3 {
            let mut column = ws.mobility_factor.column_mut(row);
            for i in 0..ws.n {
                column[i] = ws.jacobian[(row, i)];
            }
            forward_substitute(&ws.cholesky, column.as_mut_slice());
        }
        ws.mobility_factor
            .tr_mul_to(&ws.mobility_factor, &mut ws.mobility);
        ws.fresh |= fresh::MOBILITY;
    }
    Ok(&ws.mobility)
}

/// Computes the ellipsoid of gyration: eigenvalues (ascending, 1/kg) and unit eigenvectors
/// (world axes) of the mobility W. The principal axes of the ellipsoid lie along the
/// eigenvectors with lengths proportional to 1/√λ; a small eigenvalue is a direction of
/// large apparent mass (Appendix I, Fig. 5).
///
/// # Errors
///
/// As [`mobility`]; [`RobotError::NoConvergence`] when W is not finite.
pub fn gyration<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w Gyration, RobotError> {
    mobility(chain, ws, q)?;
    if !ws.is_fresh(fresh::GYRATION) {
        ws.gyration =
            decompose(&ws.mobility).ok_or(RobotError::NoConvergence { what: "mobility" })?;
        ws.fresh |= fresh::GYRATION;
    }
    Ok(&ws.gyration)
}

/// The eigen-decomposition of a symmetric 3 × 3 matrix, sorted and with signs fixed;
/// `None` when the iteration does not converge.
fn decompose(matrix: &Matrix3<f64>) -> Option<Gyration> {
    if !matrix.iter().all(|x| x.is_finite()) {
        return None;
    }
    let eigen = SymmetricEigen::try_new(*matrix, f64::EPSILON, 10_000)?;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let mut eigenvalues = Vector3::zeros();
    let mut axes = Matrix3::zeros();
    for (slot, &index) in order.iter().enumerate() {
        eigenvalues[slot] = eigen.eigenvalues[index];
        let mut axis = eigen.eigenvectors.column(index).into_owned();
        let largest = axis.iamax();
        if axis[largest] < 0.0 {
            axis = -axis;
        }
        axes.set_column(slot, &axis);
    }
    Some(Gyration { eigenvalues, axes })
}
