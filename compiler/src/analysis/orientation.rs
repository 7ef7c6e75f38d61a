//! What the compiler knows of orientation fields: the energy an orientation valley
//! can release, for the energy and speed bounds.
//!
//! The orientation valley's potential is `U = 2 εᵀ K ε` with `|ε| = sin(θ/2) ≤ 1`
//! (`imp_runtime::field::OrientationValley`), so it never exceeds `2 λmax(K)`
//! wherever the end-point is: the most it can release. The language for orientation
//! (and with it the definiteness proofs of K and D, W0501 for undamped rotational
//! directions and the angular speed bound ½ I ω² ≤ the energy released) is the next
//! step of issue 12; until then the compiler emits no orientation field and the
//! runtime's validator is what refuses an indefinite one in a loaded program.

use imp_runtime::program::Matrix;

use super::definiteness::largest_eigenvalue;

/// The largest potential an orientation valley of stiffness `stiffness` (N·m/rad, by
/// rows) can hold, J: `2 λmax(K)`.
pub(super) fn energy_range(stiffness: &Matrix) -> f64 {
    2.0 * largest_eigenvalue(stiffness).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `2 λmax` of a turned diag(3, 5, 11) is 22 J; of a planar 1 × 1 gain k, 2 k.
    #[test]
    fn energy_range_is_twice_the_largest_stiffness() {
        let (c, s) = (0.6f64, 0.8f64);
        // R diag(3, 11) Rᵀ in the x–y block, 5 about z.
        let k = vec![
            vec![3.0 * c * c + 11.0 * s * s, (3.0 - 11.0) * c * s, 0.0],
            vec![(3.0 - 11.0) * c * s, 3.0 * s * s + 11.0 * c * c, 0.0],
            vec![0.0, 0.0, 5.0],
        ];
        assert!((energy_range(&k) - 22.0).abs() < 1e-12);
        assert_eq!(energy_range(&vec![vec![4.0]]), 8.0);
    }
}
