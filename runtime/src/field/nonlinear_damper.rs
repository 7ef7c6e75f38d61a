//! The nonlinear damper: F = f(v, t), one compiled expression per axis, with
//! v · f(v, t) ≤ 0 proved by the compiler at every t of its phases (the force opposes
//! motion).

use nalgebra::Vector3;

use super::{FieldError, FieldState, compile_components};
use crate::expr::CompiledExpr;
use crate::program::Expr;

/// `F = f(v, t)` over `vx, vy, vz` (m/s) and the phase's time `t` (s), N per axis,
/// world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct NonlinearDamper {
    force: Vec<CompiledExpr>,
}

impl NonlinearDamper {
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

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        let state = s.expr_state();
        Vector3::from_fn(|i, _| self.force.get(i).map_or(0.0, |e| e.eval(&state)))
    }
}
