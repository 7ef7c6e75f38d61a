//! An in-place Cholesky factorisation I = L Lᵀ and its solves, without allocation.

use nalgebra::DMatrix;

/// Overwrites the lower triangle of `matrix` with L such that the original equals L Lᵀ.
///
/// Returns `Err(j)` (leaving `matrix` partly overwritten) when the matrix is not
/// numerically positive definite: pivot `j` is not positive, or not finite, relative to
/// the size of the diagonal — row `j` depends on the rows before it.
pub(crate) fn factor_in_place(matrix: &mut DMatrix<f64>) -> Result<(), usize> {
    let n = matrix.nrows();
    let scale = (0..n).map(|i| matrix[(i, i)].abs()).fold(0.0, f64::max);
    let tolerance = scale * 1e-14;
    for j in 0..n {
        let mut pivot = matrix[(j, j)];
        for k in 0..j {
            pivot -= matrix[(j, k)] * matrix[(j, k)];
        }
        if !(pivot > tolerance && pivot.is_finite()) {
            return Err(j);
        }
        let pivot = pivot.sqrt();
        matrix[(j, j)] = pivot;
        for i in (j + 1)..n {
            let mut value = matrix[(i, j)];
            for k in 0..j {
                value -= matrix[(i, k)] * matrix[(j, k)];
            }
            matrix[(i, j)] = value / pivot;
        }
    }
    Ok(())
}

/// Solves L y = b in place (`values` holds b on entry, y on exit).
pub(crate) fn forward_substitute(factor: &DMatrix<f64>, values: &mut [f64]) {
    let n = factor.nrows();
    for i in 0..n {
        let mut value = values[i];
        for k in 0..i {
            value -= factor[(i, k)] * values[k];
        }
        values[i] = value / factor[(i, i)];
    }
}

/// Solves Lᵀ x = y in place.
pub(crate) fn backward_substitute(factor: &DMatrix<f64>, values: &mut [f64]) {
    let n = factor.nrows();
    for i in (0..n).rev() {
        let mut value = values[i];
        for k in (i + 1)..n {
            value -= factor[(k, i)] * values[k];
        }
        values[i] = value / factor[(i, i)];
    }
}
