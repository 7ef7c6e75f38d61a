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
mod poly;

pub use bnb::{Budget, Maximum, Objective, Verdict, maximize, prove_at_most};
pub use enclose::{StateBox, enclose};
pub use interval::Interval;
pub use poly::Poly;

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

/// One expression as an [`Objective`] whose enclosure is the bound of its
/// exact polynomial expansion ([`Poly`]) where it has one, else the interval
/// extension of its tree; values at states are the controller's.
#[derive(Clone, Debug)]
pub struct PolyObjective {
    poly: Option<Poly>,
    expr: ExprObjective,
}

impl PolyObjective {
    /// # Errors
    ///
    /// The runtime's refusal of the tree (wrong arity, too deep).
    pub fn new(expr: &Expr) -> Result<Self, ExprError> {
        Ok(Self {
            poly: Poly::from_expr(expr),
            expr: ExprObjective::new(expr)?,
        })
    }

    /// Whether the expression expanded to a polynomial.
    pub fn is_polynomial(&self) -> bool {
        self.poly.is_some()
    }
}

impl Objective for PolyObjective {
    fn enclose(&self, b: &StateBox) -> Interval {
        match &self.poly {
            // Both enclose the function: their intersection does too.
            Some(p) => {
                let a = p.bound(b);
                let t = self.expr.enclose(b);
                if t.nan {
                    a
                } else {
                    Interval {
                        lo: a.lo.max(t.lo),
                        hi: a.hi.min(t.hi),
                        nan: false,
                    }
                }
            }
            None => self.expr.enclose(b),
        }
    }
    fn at(&self, s: &ExprState) -> f64 {
        self.expr.at(s)
    }
}

/// Whether `e` reads the state variable with index `k` (0–6: x, y, z, vx,
/// vy, vz, t; [`imp_runtime::expr::state_index`]).
pub fn reads(e: &Expr, k: usize) -> bool {
    match e {
        Expr::Const(_) => false,
        Expr::Var(v) => imp_runtime::expr::state_index(*v) == k,
        Expr::Neg(a) | Expr::Pow(a, _) => reads(a, k),
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
            reads(a, k) || reads(b, k)
        }
        Expr::Call(_, args) => args.iter().any(|a| reads(a, k)),
    }
}

/// `b` with every variable that none of `exprs` reads pinned to the middle
/// of its side, so that the search never splits a side that cannot matter.
pub fn restrict(mut b: StateBox, exprs: &[&Expr]) -> StateBox {
    for (k, side) in b.iter_mut().enumerate() {
        if !exprs.iter().any(|e| reads(e, k)) {
            *side = Interval::point(side.mid());
        }
    }
    b
}

/// The box `lo ≤ p ≤ hi` (m, task space, world frame; unused axes 0) times
/// `vlo ≤ v ≤ vhi` (m/s), at the phase's start (t = 0; [`during`] widens it).
pub fn state_box(lo: &[f64], hi: &[f64], vlo: &[f64], vhi: &[f64]) -> StateBox {
    let mut b = [Interval::point(0.0); imp_runtime::expr::STATE];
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

/// `b` over the times `0 ≤ t ≤ time` since the phase began (s): the interval a
/// field that reads `t` is proved over (issue 13 §7).
pub fn during(mut b: StateBox, time: f64) -> StateBox {
    let t = imp_runtime::expr::state_index(imp_runtime::program::Var::T);
    b[t] = Interval::new(0.0, time.max(0.0));
    b
}

#[cfg(test)]
pub(crate) mod tests;
