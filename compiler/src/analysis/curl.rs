//! Curl-free force fields: a `force` field is conservative only when its
//! crossed partial derivatives agree (footnote to eq. 8) at every point of the
//! workspace, not only at samples.

use imp_grammar::ast::Span;
use imp_runtime::program::{Expr as E, *};

use super::Sink;
use super::common::{Region, number, vector};
use crate::diag::Diag;
use crate::prove::{self, Budget, Objective, PolyObjective, Verdict};
use crate::symbolic;

/// A field is curl-free when every crossed difference
/// |∂Fj/∂xi − ∂Fi/∂xj| stays within this, N/m, over the whole workspace: an
/// absolute threshold in the field's own units (a loop of 1 m² gains at most
/// 1 mJ), far above the rounding of any field the runtime can hold and far
/// below a curl that matters.
pub(crate) const CURL_TOLERANCE: f64 = 1e-3;

/// Boxes the branch and bound may enclose per crossed difference.
const CURL_BUDGET: Budget = Budget { boxes: 6_000 };

/// How a field's curl was settled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CurlProof {
    /// Every crossed difference is zero as a tree or as an exact polynomial.
    Exact,
    /// Bounded within [`CURL_TOLERANCE`] by interval branch and bound.
    Bounded,
    /// Refuted (E0502) or not settled (W0520).
    Failed,
}

/// Proves a force field curl-free over the workspace: each crossed
/// difference is zero symbolically (its tree, or its polynomial expansion
/// within rounding), or is bounded by interval branch and bound over the
/// workspace box; a state where it exceeds the tolerance is E0502, and a
/// difference neither proved nor refuted within the budget is W0520.
pub(crate) fn check_curl(
    lw: &mut Sink,
    name: &str,
    force: &[E],
    region: &Region,
    span: Span,
) -> CurlProof {
    let vars = [Var::X, Var::Y, Var::Z];
    let axes = ["x", "y", "z"];
    let n = force.len();
    let mut proof = CurlProof::Exact;
    let region_box = region.states(&[], &[]);
    for i in 0..n {
        for j in i + 1..n {
            let component = format!("∂F{}/∂{} − ∂F{}/∂{}", axes[j], axes[i], axes[i], axes[j]);
            // curl component: ∂F_j/∂x_i − ∂F_i/∂x_j
            let (Some(a), Some(b)) = (
                symbolic::derivative(&force[j], vars[i]),
                symbolic::derivative(&force[i], vars[j]),
            ) else {
                lw.diags.push(Diag::NotProved {
                    property: format!("the force field `{name}` is curl-free"),
                    reason: format!(
                        "{component} has no symbolic form (`abs`, `min` or `max` of a coordinate it is differentiated by)"
                    ),
                    span,
                });
                return CurlProof::Failed;
            };
            let residual = symbolic::simplify(E::Sub(Box::new(a), Box::new(b)));
            if residual == E::Const(0.0) {
                continue;
            }
            let Ok(objective) = PolyObjective::new(&E::Call(Func::Abs, vec![residual.clone()]))
            else {
                lw.diags.push(Diag::NotProved {
                    property: format!("the force field `{name}` is curl-free"),
                    reason: format!("{component} is too deep to evaluate"),
                    span,
                });
                return CurlProof::Failed;
            };
            // A polynomial difference: its exact expansion settles it at once
            // when it cancels (and the search below when it does not).
            let poly = prove::Poly::from_expr(&residual);
            let b = prove::restrict(region_box, &[&residual]);
            if let Some(p) = &poly
                && p.bound(&b).mag() <= CURL_TOLERANCE
            {
                continue;
            }
            match prove::prove_at_most(&objective, &b, CURL_TOLERANCE, CURL_BUDGET) {
                Verdict::Proved { .. } => {
                    if proof == CurlProof::Exact {
                        proof = CurlProof::Bounded;
                    }
                }
                Verdict::Refuted { at, .. } => {
                    // The signed difference at the state, as the controller's
                    // evaluator computes the derivative trees.
                    let value =
                        prove::ExprObjective::new(&residual).map_or(f64::NAN, |r| r.at(&at));
                    lw.diags.push(Diag::Curl {
                        name: name.to_string(),
                        component,
                        curl: format!("{} N/m", number(value)),
                        point: vector(&at[..n], "m"),
                        span,
                    });
                    return CurlProof::Failed;
                }
                Verdict::Unsettled { upper, .. } => {
                    lw.diags.push(Diag::NotProved {
                        property: format!("the force field `{name}` is curl-free"),
                        reason: format!(
                            "|{component}| is bounded by {} N/m over the workspace, not within the tolerance of {CURL_TOLERANCE} N/m, and no point above the tolerance was found",
                            number(upper)
                        ),
                        span,
                    });
                    return CurlProof::Failed;
                }
            }
        }
    }
    proof
}
