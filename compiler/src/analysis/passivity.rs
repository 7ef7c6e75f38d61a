//! Passivity of nonlinear dampers: v · F(x, v) ≤ 0 for every velocity up to
//! the phase's proved speed bound and every position of the workspace, proved
//! by interval branch and bound (exactly, for polynomial dampers), not sampled.

use imp_grammar::ast::Span;
use imp_runtime::expr::ExprState;
use imp_runtime::program::{Expr as E, Func, Var};

use super::Sink;
use super::common::{Region, number, vector};
use crate::diag::Diag;
use crate::prove::{self, Budget, Interval, Objective, PolyObjective, StateBox, Verdict};

/// The power a passive damper may inject by rounding, W: v · F ≤ this is
/// what "passive" is proved to.
pub(crate) const POWER_TOLERANCE: f64 = 1e-9;

/// Boxes the branch and bound may enclose per damper.
const PASSIVITY_BUDGET: Budget = Budget { boxes: 20_000 };

/// v · F restricted to the ball |v| ≤ `top`.
struct Power {
    inner: PolyObjective,
    top: f64,
    n: usize,
}

impl Objective for Power {
    fn enclose(&self, b: &StateBox) -> Interval {
        self.inner.enclose(b)
    }
    fn at(&self, s: &ExprState) -> f64 {
        self.inner.at(s)
    }
    fn excludes(&self, b: &StateBox) -> bool {
        // The nearest point of the box to v = 0 is beyond the ball.
        let near: f64 = b[3..3 + self.n]
            .iter()
            .map(|i| {
                let d = if i.contains_zero() {
                    0.0
                } else {
                    i.lo.abs().min(i.hi.abs())
                };
                d * d
            })
            .sum();
        near > self.top * self.top * (1.0 + 1e-12)
    }
    fn admits(&self, s: &ExprState) -> bool {
        let v2: f64 = s[3..3 + self.n].iter().map(|v| v * v).sum();
        v2 <= self.top * self.top
    }
}

/// Proves a nonlinear damper passive: v · F(x, v) ≤ [`POWER_TOLERANCE`] for
/// |v| up to `top` (m/s: the largest proved speed bound of the phases it is
/// in; 1 m/s for a force homogeneous in v, which then covers every speed)
/// and every x of the workspace. A state where it injects power is
/// E0504; a damper neither proved nor refuted within the budget, or one in a
/// phase whose speed has no bound, is W0520. Returns the speed up to which
/// the damper was proved passive (m/s; infinite for a homogeneous force),
/// or `None` when it was not.
pub(crate) fn check_nonlinear_damper(
    lw: &mut Sink,
    name: &str,
    force: &[E],
    top: Option<f64>,
    region: &Region,
    span: Span,
) -> Option<f64> {
    let n = force.len();
    let property = format!("the damper `{name}` is passive");
    // A force positively homogeneous in v (F(x, s v) = sᵏ F(x, v) for s > 0,
    // as linear, quadratic and cubic dampers are) is passive at every speed
    // when it is on the unit ball: no speed bound is needed.
    let homogeneous = force
        .iter()
        .map(degree)
        .try_fold(None, |d: Option<f64>, k| {
            let k = k?;
            match d {
                Some(d) if d != k => None,
                _ => Some(Some(k)),
            }
        });
    let is_homogeneous = matches!(homogeneous, Some(Some(_)));
    let top = match (top.filter(|t| t.is_finite()), homogeneous) {
        (_, Some(Some(_))) => Some(1.0),
        (t, _) => t,
    };
    let Some(top) = top else {
        lw.diags.push(Diag::NotProved {
            property,
            reason: "its phase has no proved speed bound, so no range of velocities covers every speed it may see".to_string(),
            span,
        });
        return None;
    };
    let top = top.max(1e-3);
    // v · F, summed in the order the controller's power would be.
    let vel = [Var::Vx, Var::Vy, Var::Vz];
    let power = force
        .iter()
        .zip(vel)
        .map(|(f, v)| E::Mul(Box::new(E::Var(v)), Box::new(f.clone())))
        .reduce(|a, b| E::Add(Box::new(a), Box::new(b)));
    let power = power?;
    let Ok(inner) = PolyObjective::new(&power) else {
        lw.diags.push(Diag::NotProved {
            property,
            reason: "its force is too deep to evaluate".to_string(),
            span,
        });
        return None;
    };
    let limit = vec![top; n];
    let low: Vec<f64> = limit.iter().map(|t| -t).collect();
    let b = prove::restrict(region.states(&low, &limit), &[&power]);
    let objective = Power { inner, top, n };
    match prove::prove_at_most(&objective, &b, POWER_TOLERANCE, PASSIVITY_BUDGET) {
        Verdict::Proved { .. } => {
            return Some(if is_homogeneous { f64::INFINITY } else { top });
        }
        Verdict::Refuted { at, value } => lw.diags.push(Diag::ActiveDamper {
            name: name.to_string(),
            velocity: vector(&at[3..3 + n], "m/s"),
            power: format!("{} W", number(value)),
            span,
        }),
        Verdict::Unsettled { upper, .. } => lw.diags.push(Diag::NotProved {
            property,
            reason: format!(
                "for speeds up to {} m/s its power v · F is bounded by {} W, not by the tolerance of {POWER_TOLERANCE} W, and no velocity injecting more was found",
                number(top),
                number(upper)
            ),
            span,
        }),
    }
    None
}

/// The degree k of positive homogeneity of `e` in the velocity (positions and
/// constants are of degree 0), or `None` when it is not homogeneous.
fn degree(e: &E) -> Option<f64> {
    Some(match e {
        E::Const(_) => 0.0,
        E::Var(v) => match v {
            Var::Vx | Var::Vy | Var::Vz => 1.0,
            _ => 0.0,
        },
        E::Neg(a) => degree(a)?,
        E::Add(a, b) | E::Sub(a, b) => {
            let (a, b) = (degree(a)?, degree(b)?);
            if a != b {
                return None;
            }
            a
        }
        E::Mul(a, b) => degree(a)? + degree(b)?,
        E::Div(a, b) => degree(a)? - degree(b)?,
        E::Pow(a, p) => degree(a)? * p,
        E::Call(Func::Sqrt, args) if args.len() == 1 => degree(&args[0])? / 2.0,
        E::Call(Func::Abs, args) if args.len() == 1 => degree(&args[0])?,
        E::Call(_, args) => {
            // Any other function keeps homogeneity only of degree-0 arguments.
            if args.iter().all(|a| degree(a) == Some(0.0)) {
                0.0
            } else {
                return None;
            }
        }
    })
}
