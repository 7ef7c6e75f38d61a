//! A user potential U(x) with the compiler's gradient: F = −∇U.

use nalgebra::Vector3;

use super::{FieldError, FieldState, compile_components};
use crate::expr::CompiledExpr;
use crate::program::Expr;

/// A user potential over `x, y, z` (m), J, and its force `−∇U`, N, as the
/// compiler differentiated it. Conservative by construction.
#[derive(Clone, Debug, PartialEq)]
pub struct PotentialField {
    potential: CompiledExpr,
    force: Vec<CompiledExpr>,
}

impl PotentialField {
    /// Compiles the potential and its force.
    ///
    /// # Errors
    ///
    /// [`FieldError::Expr`] for an expression that cannot be compiled.
    pub fn new(potential: &Expr, force: &[Expr]) -> Result<Self, FieldError> {
        Ok(Self {
            potential: CompiledExpr::compile(potential).map_err(FieldError::Expr)?,
            force: compile_components(force)?,
        })
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        let state = s.expr_state();
        Vector3::from_fn(|i, _| self.force.get(i).map_or(0.0, |e| e.eval(&state)))
    }

    /// U(x), J.
    pub fn potential(&self, s: &FieldState) -> f64 {
        self.potential.eval(&s.expr_state())
    }

    /// Force (N, world frame) and potential (J) from one expression state.
    pub fn force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        let state = s.expr_state();
        (
            Vector3::from_fn(|i, _| self.force.get(i).map_or(0.0, |e| e.eval(&state))),
            self.potential.eval(&state),
        )
    }
}
