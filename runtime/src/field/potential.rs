//! A user potential U(x, t) with the compiler's gradient: F = −∇U.

use nalgebra::Vector3;

use super::{FieldError, FieldState, compile_components};
use crate::expr::CompiledExpr;
use crate::program::Expr;

/// A user potential over `x, y, z` (m) and the phase's time `t` (s), J, and its
/// force `−∇U` (the gradient in x only), N, as the compiler differentiated it.
/// Conservative by construction at each fixed t; where U reads t, the field puts in
/// the power ∂U/∂t and is an active source.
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

    /// Whether U reads the time since the phase began.
    pub fn reads_time(&self) -> bool {
        self.potential.reads_time() || self.force.iter().any(CompiledExpr::reads_time)
    }

    /// U(x, t), J.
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
