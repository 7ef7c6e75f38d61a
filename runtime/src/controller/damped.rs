//! Damped inversion of the small symmetric matrices of the controller (J Jᵀ and the
//! end-point mobility W), so that a singular configuration never produces NaN.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector};

/// Damping starts when the smallest eigenvalue of J Jᵀ (or of W) falls below this
/// fraction of the largest: a condition number of J above 100.
///
/// Above the threshold the matrix is inverted exactly, so eq. (12) holds as
/// written. Below it, `μ² = ε − λ_min` (with `ε = DAMPING_THRESHOLD · λ_max`) is
/// added to the diagonal before inverting: the effective smallest eigenvalue is held
/// at ε, which bounds the joint rates (for J Jᵀ) and the apparent mass `W⁻¹` (for W)
/// that the controller may command, and makes the inverse continuous across the
/// threshold (μ² = 0 there).
pub const DAMPING_THRESHOLD: f64 = 1e-4;

/// The smallest and largest eigenvalues of a symmetric 3 × 3 matrix, in closed form
/// (the trigonometric method of O. K. Smith, 1961): no iteration, no allocation.
pub fn eigenvalue_range(a: &Matrix3<f64>) -> (f64, f64) {
    let p1 = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    if p1 == 0.0 {
        let d = [a[(0, 0)], a[(1, 1)], a[(2, 2)]];
        return (d[0].min(d[1]).min(d[2]), d[0].max(d[1]).max(d[2]));
    }
    let q = a.trace() / 3.0;
    let p2 = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (a - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let largest = q + 2.0 * p * phi.cos();
    let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    (smallest, largest)
}

/// The diagonal shift μ² ≥ 0 for a symmetric positive semidefinite `a`, per
/// [`DAMPING_THRESHOLD`]. Zero when `a` is well conditioned.
pub fn damping_shift(a: &Matrix3<f64>) -> f64 {
    let (smallest, largest) = eigenvalue_range(a);
    if largest.is_nan() || largest <= 0.0 || largest.is_infinite() {
        // A zero (or broken) matrix: shift by one so the inverse stays finite.
        return 1.0;
    }
    let floor = DAMPING_THRESHOLD * largest;
    if smallest >= floor {
        0.0
    } else {
        floor - smallest.max(0.0)
    }
}

/// `(a + μ² 1)⁻¹ b` for symmetric positive semidefinite `a`, by a closed-form 3 × 3
/// inverse.
///
/// Never a silent zero: if the shifted matrix is still singular (with `μ² > 0` only
/// when `a` holds numbers that are not finite; with `μ² = 0` the callers solve only
/// matrices that are positive definite by construction) or the solution is not finite,
/// the answer is NaN, which the tick's torque check refuses: the controller commands
/// its safe torque and reports a coded fault (E1010), instead of commanding no
/// acceleration as a zero would.
pub fn shifted_solve(
    a: &Matrix3<f64>,
    shift: f64,
    b: &nalgebra::Vector3<f64>,
) -> nalgebra::Vector3<f64> {
    let shifted = a + Matrix3::identity() * shift;
    shifted
        .try_inverse()
        .map(|inverse| inverse * b)
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .unwrap_or_else(|| nalgebra::Vector3::repeat(f64::NAN))
}

/// The LU solve `J⁻¹ b` of eq. (12) as written (a square, padded Jacobian), or NaN,
/// never a silent zero. The controller takes that solve only where the task-space
/// inertia is well conditioned (`r ≥ ρ`, see [`singular`](super::singular), or μ² = 0
/// for the pose task), so that J is invertible; only numbers that are not finite get
/// a `None` or a non-finite solution, and the tick's torque check then commands the
/// safe torque with a coded fault (E1010).
pub fn exact_or_nan<const D: usize>(
    solution: Option<nalgebra::SVector<f64, D>>,
) -> nalgebra::SVector<f64, D> {
    solution
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .unwrap_or_else(|| nalgebra::SVector::repeat(f64::NAN))
}

/// Makes a matrix whose rows and columns beyond `space` are zero (a planar task in
/// 3-D storage) invertible without changing its spectrum's range: the unused
/// diagonal entries become the mean eigenvalue of the used block.
pub fn pad_unused(a: &mut Matrix3<f64>, space: usize) {
    if space >= 3 {
        return;
    }
    let mean = (0..space).map(|i| a[(i, i)]).sum::<f64>() / space as f64;
    for i in space..3 {
        for j in 0..3 {
            a[(i, j)] = 0.0;
            a[(j, i)] = 0.0;
        }
        a[(i, i)] = mean;
    }
}

/// The smallest and largest eigenvalues of a symmetric `D × D` matrix (`D ≤ 6`): the
/// closed form of [`eigenvalue_range`] for `D = 3` (the position task, and the planar
/// task (x, y, φ)), nalgebra's symmetric eigenvalues otherwise (the 6-D pose task),
/// padded into 6 × 6 with the mean of the diagonal, which lies inside the spectrum.
/// No allocation.
pub fn symmetric_range<const D: usize>(a: &SMatrix<f64, D, D>) -> (f64, f64) {
    if D == 3 {
        return eigenvalue_range(&Matrix3::from_fn(|i, j| a[(i, j)]));
    }
    let mean = (0..D).map(|i| a[(i, i)]).sum::<f64>() / D as f64;
    let padded = Matrix6::from_fn(|i, j| {
        if i < D && j < D {
            a[(i, j)]
        } else if i == j {
            mean
        } else {
            0.0
        }
    });
    let e = padded.symmetric_eigenvalues();
    (e.min(), e.max())
}

/// [`shifted_solve`] for a `D × D` task matrix: `(a + μ² 1)⁻¹ b`, NaN (never a silent
/// zero) when the shifted matrix cannot be inverted or the solution is not finite.
/// For `D = 3` it is [`shifted_solve`] itself (the same closed-form inverse).
pub fn shifted_solve_of<const D: usize>(
    a: &SMatrix<f64, D, D>,
    shift: f64,
    b: &SVector<f64, D>,
) -> SVector<f64, D> {
    let shifted = a + SMatrix::<f64, D, D>::identity() * shift;
    shifted
        .try_inverse()
        .map(|inverse| inverse * b)
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .unwrap_or_else(|| SVector::repeat(f64::NAN))
}

/// [`pad_unused`] for a `D × D` task matrix whose coordinates from `dim` on are unused.
pub fn pad_unused_of<const D: usize>(a: &mut SMatrix<f64, D, D>, dim: usize) {
    if dim >= D {
        return;
    }
    let mean = (0..dim).map(|i| a[(i, i)]).sum::<f64>() / dim as f64;
    for i in dim..D {
        for j in 0..D {
            a[(i, j)] = 0.0;
            a[(j, i)] = 0.0;
        }
        a[(i, i)] = mean;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SymmetricEigen;

    #[test]
    fn closed_form_eigenvalues_match_an_iterative_solver() {
        let m = nalgebra::Matrix3::new(2.0, 0.3, -0.1, 0.3, 1.0, 0.05, -0.1, 0.05, 0.001);
        let (lo, hi) = eigenvalue_range(&m);
        let e = SymmetricEigen::new(m).eigenvalues;
        assert!((lo - e.min()).abs() < 1e-12);
        assert!((hi - e.max()).abs() < 1e-12);
    }

    #[test]
    fn the_shift_is_zero_when_well_conditioned_and_bounds_the_inverse_otherwise() {
        let good = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 0.5, 0.2));
        assert_eq!(damping_shift(&good), 0.0);
        let singular = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 0.5, 0.0));
        let shift = damping_shift(&singular);
        assert!((shift - DAMPING_THRESHOLD).abs() < 1e-15);
        let x = shifted_solve(&singular, shift, &nalgebra::Vector3::new(0.0, 0.0, 1.0));
        assert!((x[2] - 1.0 / DAMPING_THRESHOLD).abs() < 1e-6);
    }

    /// A matrix that cannot be inverted gives NaN, never the zero that would command
    /// no acceleration: the controller's torque check turns NaN into its coded safe
    /// command.
    #[test]
    fn an_impossible_solve_is_nan_not_zero() {
        let singular = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 0.5, 0.0));
        let b = nalgebra::Vector3::new(1.0, 1.0, 1.0);
        assert!(shifted_solve(&singular, 0.0, &b).iter().all(|x| x.is_nan()));
        let broken = Matrix3::from_element(f64::NAN);
        assert!(shifted_solve(&broken, 1.0, &b).iter().all(|x| x.is_nan()));
        // The exact solve of eq. (12): J of a 2-link arm stretched out (q2 = 0), its
        // two columns parallel, padded on z.
        let stretched = Matrix3::new(0.0, 0.0, 0.0, 0.9, 0.4, 0.0, 0.0, 0.0, 1.0);
        assert!(
            exact_or_nan(stretched.lu().solve(&b))
                .iter()
                .all(|x| x.is_nan())
        );
        let six = nalgebra::Matrix6::<f64>::zeros();
        let b6 = nalgebra::Vector6::repeat(1.0);
        assert!(exact_or_nan(six.lu().solve(&b6)).iter().all(|x| x.is_nan()));
        // An invertible J solves exactly.
        let bent = Matrix3::new(-0.3, -0.2, 0.0, 0.7, 0.1, 0.0, 0.0, 0.0, 1.0);
        let x = exact_or_nan(bent.lu().solve(&b));
        assert!((bent * x - b).norm() < 1e-12);
    }
}
