//! A user force field F(x, t), proved curl-free at each t by the compiler; its
//! potential is recovered by a line integral.

use nalgebra::Vector3;

use super::{FieldError, FieldState, compile_components};
use crate::expr::CompiledExpr;
use crate::program::Expr;

/// Nodes and weights of 8-point Gauss–Legendre quadrature on [0, 1].
const GAUSS: [(f64, f64); 8] = {
    // On [−1, 1]: ±0.1834346424956498 (0.3626837833783620), ±0.5255324099163290
    // (0.3137066458778873), ±0.7966664774136267 (0.2223810344533745),
    // ±0.9602898564975363 (0.1012285362903763); mapped by s = (1 + ξ) / 2, w / 2.
    const N: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let mut out = [(0.0, 0.0); 8];
    let mut i = 0;
    while i < 4 {
        out[2 * i] = ((1.0 - N[i]) / 2.0, W[i] / 2.0);
        out[2 * i + 1] = ((1.0 + N[i]) / 2.0, W[i] / 2.0);
        i += 1;
    }
    out
};

/// `F(x, t)` over `x, y, z` (m) and the phase's time `t` (s), N per axis, world frame.
///
/// Its potential is `U(x, t) = −∫₀¹ F(σ x, t) · x dσ`, the work against the field along
/// the straight line from the world origin (zero there), by 8-point Gauss–Legendre
/// quadrature: exact for polynomial fields up to degree 15, and path-independent
/// because the field is curl-free.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceField {
    force: Vec<CompiledExpr>,
}

impl ForceField {
    /// Compiles the per-axis expressions.
    ///
    /// # Errors
    ///
    /// [`FieldError::Expr`] for an expression that cannot be compiled.
    pub fn new(force: &[Expr]) -> Result<Self, FieldError> {
        Ok(Self {
            force: compile_components(force)?,
        })
    }

    fn at(&self, x: &Vector3<f64>, v: &Vector3<f64>, t: f64) -> Vector3<f64> {
        let state = [x[0], x[1], x[2], v[0], v[1], v[2], t];
        Vector3::from_fn(|i, _| self.force.get(i).map_or(0.0, |e| e.eval(&state)))
    }

    /// Whether F reads the time since the phase began.
    pub fn reads_time(&self) -> bool {
        self.force.iter().any(CompiledExpr::reads_time)
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        self.at(&s.x, &s.v, s.phase_time)
    }

    /// U(x, t), J, zero at the world origin at every t (the line integral at the
    /// phase's time).
    pub fn potential(&self, s: &FieldState) -> f64 {
        let mut work = 0.0;
        for (node, weight) in GAUSS {
            work += weight * self.at(&(s.x * node), &s.v, s.phase_time).dot(&s.x);
        }
        -work
    }
}
