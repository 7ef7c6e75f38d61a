//! Rigorous bounds over the workspace: interval arithmetic over the program's
//! expression trees and a branch and bound that proves `f ≤ c` at every state
//! of a box, finds a state where it fails, or says it was not settled within
//! its budget. The analyses (curl, passivity, speed and force bounds) state
//! their properties as [`Objective`]s and ask this module.
//!
//! One evaluator: every value at a state is computed by the runtime's
//! [`CompiledExpr`], the code the controller runs; the intervals of
//! [`enclose`] follow its operations one for one and contain its results
//! (tested in `tests::enclosures_contain_the_controllers_values`).

mod bnb;
mod enclose;
mod interval;

pub use bnb::{Budget, Maximum, Objective, Verdict, maximize, prove_at_most};
pub use enclose::{StateBox, enclose};
pub use interval::Interval;

use imp_runtime::expr::{CompiledExpr, ExprError, ExprState};
use imp_runtime::program::Expr;

/// One expression as an [`Objective`]: enclosed by [`enclose`], evaluated by
/// the controller's [`CompiledExpr`].
#[derive(Clone, Debug)]
pub struct ExprObjective {
    expr: Expr,
    compiled: CompiledExpr,
}

impl ExprObjective {
    /// # Errors
    ///
    /// The runtime's refusal of the tree (wrong arity, too deep).
    pub fn new(expr: &Expr) -> Result<Self, ExprError> {
        Ok(Self {
            expr: expr.clone(),
            compiled: CompiledExpr::compile(expr)?,
        })
    }
}

impl Objective for ExprObjective {
    fn enclose(&self, b: &StateBox) -> Interval {
        enclose(&self.expr, b)
    }
    fn at(&self, s: &ExprState) -> f64 {
        self.compiled.eval(s)
    }
}

/// The box `lo ≤ p ≤ hi` (m, task space, world frame; unused axes 0) times
/// `vlo ≤ v ≤ vhi` (m/s).
pub fn state_box(lo: &[f64], hi: &[f64], vlo: &[f64], vhi: &[f64]) -> StateBox {
    let mut b = [Interval::point(0.0); 6];
    for k in 0..3 {
        if let (Some(a), Some(c)) = (lo.get(k), hi.get(k)) {
            b[k] = Interval::new(a.min(*c), a.max(*c));
        }
        if let (Some(a), Some(c)) = (vlo.get(k), vhi.get(k)) {
            b[3 + k] = Interval::new(a.min(*c), a.max(*c));
        }
    }
    b
}

#[cfg(test)]
pub(crate) mod tests;
