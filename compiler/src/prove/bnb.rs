//! Branch and bound over a box of states: a rigorous upper bound of a
//! function's maximum to a stated tolerance, a proof that it stays at or below
//! a threshold, or a state that breaks the threshold (a counterexample
//! evaluated with the controller's own evaluator).
//!
//! Boxes are kept best first (highest enclosure upper end first). Each step
//! takes the box that may hold the largest value, splits it in half along
//! the side that is widest relative to the starting box, encloses both halves
//! and evaluates each at its centre. The largest centre value is a lower
//! bound of the maximum (attained at a known state); the highest upper end of
//! the boxes left is an upper bound. The search stops when the two meet to
//! the tolerance, when the threshold is settled either way, or when the
//! budget of box enclosures is spent.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use imp_runtime::expr::ExprState;

use super::enclose::StateBox;
use super::interval::Interval;

/// A real function of the state that can be enclosed over a box and
/// evaluated at a state exactly as the controller evaluates it.
pub trait Objective {
    /// An interval holding the function at every admitted state of `b`.
    fn enclose(&self, b: &StateBox) -> Interval;
    /// The function at `s`, computed as the controller computes it.
    fn at(&self, s: &ExprState) -> f64;
    /// Whether no state of `b` is admitted (the box is outside the set the
    /// property is about, for example beyond a speed bound). Default: none.
    fn excludes(&self, _b: &StateBox) -> bool {
        false
    }
    /// Whether the state `s` is admitted. Default: all.
    fn admits(&self, _s: &ExprState) -> bool {
        true
    }
}

/// How far a search may go: the number of box enclosures.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Enclosures (two per split).
    pub boxes: usize,
}

/// The result of [`maximize`].
#[derive(Clone, Debug)]
pub struct Maximum {
    /// A rigorous upper bound of the function over the admitted states (+∞
    /// when nothing finite could be shown, for example where the function
    /// may be undefined).
    pub upper: f64,
    /// The largest value found at a state, a lower bound of the maximum
    /// (−∞ when no admitted state was evaluated to a number).
    pub lower: f64,
    /// The state where `lower` was found.
    pub at: ExprState,
    /// Whether `upper − lower` reached the tolerance (or the threshold was
    /// settled) within the budget.
    pub settled: bool,
    /// Enclosures computed.
    pub boxes: usize,
}

/// The verdict of [`prove_at_most`].
#[derive(Clone, Debug)]
pub enum Verdict {
    /// `f ≤ upper ≤ threshold` at every admitted state of the box.
    Proved { upper: f64, boxes: usize },
    /// `f(at) = value > threshold` at an admitted state.
    Refuted { at: ExprState, value: f64 },
    /// Neither within the budget: `upper` is the best rigorous bound (maybe
    /// +∞), `lower` the largest value found, at `at`.
    Unsettled {
        upper: f64,
        lower: f64,
        at: ExprState,
    },
}

struct Node {
    upper: f64,
    b: StateBox,
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.upper.total_cmp(&other.upper) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    fn cmp(&self, other: &Self) -> Ordering {
        self.upper.total_cmp(&other.upper)
    }
}

/// The upper end an enclosure allows: +∞ where the function may be undefined.
fn upper_of(i: &Interval) -> f64 {
    if i.nan || i.hi.is_nan() {
        f64::INFINITY
    } else {
        i.hi
    }
}

fn centre(b: &StateBox) -> ExprState {
    let mut s = [0.0; imp_runtime::expr::STATE];
    for (x, i) in s.iter_mut().zip(b) {
        *x = i.mid();
    }
    s
}

/// The side to split: the widest relative to the starting box; `None` when
/// every side is already as narrow as floating point allows.
fn split_axis(b: &StateBox, start: &StateBox) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for k in 0..6 {
        let (lo, hi) = (b[k].lo, b[k].hi);
        let mid = b[k].mid();
        if !(lo < mid && mid < hi) {
            continue;
        }
        let w0 = start[k].hi - start[k].lo;
        let rel = if w0 > 0.0 && w0.is_finite() {
            (hi - lo) / w0
        } else {
            1.0
        };
        if best.is_none_or(|(_, r)| rel > r) {
            best = Some((k, rel));
        }
    }
    best.map(|(k, _)| k)
}

/// The maximum of `f` over `region` to within `tolerance` (same units as
/// `f`), or as close as `budget` allows. With `threshold`, stops as soon as
/// the maximum is shown to be at most `threshold` or a state above it is
/// found.
fn search(
    f: &dyn Objective,
    region: &StateBox,
    tolerance: f64,
    threshold: Option<f64>,
    budget: Budget,
) -> Maximum {
    let mut heap = BinaryHeap::new();
    let mut lower = f64::NEG_INFINITY;
    let mut at = centre(region);
    let mut boxes = 0usize;
    let consider =
        |b: StateBox, heap: &mut BinaryHeap<Node>, lower: &mut f64, at: &mut ExprState| {
            if f.excludes(&b) {
                return;
            }
            let s = centre(&b);
            if f.admits(&s) {
                let v = f.at(&s);
                if v > *lower {
                    *lower = v;
                    *at = s;
                }
            }
            let upper = upper_of(&f.enclose(&b));
            heap.push(Node { upper, b });
        };
    boxes += 1;
    consider(*region, &mut heap, &mut lower, &mut at);
    loop {
        let Some(top) = heap.peek() else {
            // No admitted state at all: the maximum is vacuous.
            return Maximum {
                upper: lower,
                lower,
                at,
                settled: true,
                boxes,
            };
        };
        let upper = top.upper.max(lower);
        let done = match threshold {
            Some(c) => upper <= c || lower > c,
            None => upper - lower <= tolerance,
        };
        if done {
            return Maximum {
                upper,
                lower,
                at,
                settled: true,
                boxes,
            };
        }
        if boxes + 2 > budget.boxes {
            return Maximum {
                upper,
                lower,
                at,
                settled: false,
                boxes,
            };
        }
        let Some(node) = heap.pop() else { continue };
        let Some(k) = split_axis(&node.b, region) else {
            // As narrow as it gets and still unsettled: its enclosure is all
            // we can say of it.
            return Maximum {
                upper,
                lower,
                at,
                settled: false,
                boxes,
            };
        };
        let mid = node.b[k].mid();
        let mut left = node.b;
        let mut right = node.b;
        left[k] = Interval::new(node.b[k].lo, mid);
        right[k] = Interval::new(mid, node.b[k].hi);
        boxes += 2;
        consider(left, &mut heap, &mut lower, &mut at);
        consider(right, &mut heap, &mut lower, &mut at);
    }
}

/// A rigorous upper bound of `f` over the admitted states of `region`, within
/// `tolerance` of a value `f` attains (same units as `f`) when settled.
pub fn maximize(f: &dyn Objective, region: &StateBox, tolerance: f64, budget: Budget) -> Maximum {
    search(f, region, tolerance, None, budget)
}

/// Proves `f ≤ threshold` at every admitted state of `region`, or finds a
/// state where `f > threshold`, or says neither was settled within `budget`.
pub fn prove_at_most(
    f: &dyn Objective,
    region: &StateBox,
    threshold: f64,
    budget: Budget,
) -> Verdict {
    let m = search(f, region, 0.0, Some(threshold), budget);
    if m.lower > threshold {
        Verdict::Refuted {
            at: m.at,
            value: m.lower,
        }
    } else if m.settled && m.upper <= threshold {
        Verdict::Proved {
            upper: m.upper,
            boxes: m.boxes,
        }
    } else {
        Verdict::Unsettled {
            upper: m.upper,
            lower: m.lower,
            at: m.at,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prove::ExprObjective;
    use imp_runtime::program::{Expr, Func, Var};

    fn b(e: Expr) -> Box<Expr> {
        Box::new(e)
    }

    fn square(lo: f64, hi: f64) -> StateBox {
        let z = Interval::point(0.0);
        [Interval::new(lo, hi), Interval::new(lo, hi), z, z, z, z, z]
    }

    #[test]
    fn the_maximum_of_a_ripple_is_found_between_any_grid_points() {
        // f = cos(π x / 0.02) · (1 − y²): maximum 1 at x = 0.04 k, y = 0.
        let f = Expr::Mul(
            b(Expr::Call(
                Func::Cos,
                vec![Expr::Mul(
                    b(Expr::Const(std::f64::consts::PI / 0.02)),
                    b(Expr::Var(Var::X)),
                )],
            )),
            b(Expr::Sub(
                b(Expr::Const(1.0)),
                b(Expr::Pow(b(Expr::Var(Var::Y)), 2.0)),
            )),
        );
        let f = ExprObjective::new(&f).unwrap();
        let m = maximize(&f, &square(-0.5, 0.5), 1e-6, Budget { boxes: 200_000 });
        assert!(m.settled, "{m:?}");
        assert!(m.upper >= 1.0 && m.upper <= 1.0 + 1e-6, "{m:?}");
        assert!(m.lower <= 1.0 && m.lower >= 1.0 - 1e-6);
    }

    #[test]
    fn a_narrow_bump_is_refuted_and_a_bound_above_it_proved() {
        // f = 4 exp(−((x − 0.0137)² + (y + 0.2031)²) / 0.003²): peak 4 at a
        // point no coarse grid holds.
        let sq = |v: Var, c: f64| Expr::Pow(b(Expr::Sub(b(Expr::Var(v)), b(Expr::Const(c)))), 2.0);
        let f = Expr::Mul(
            b(Expr::Const(4.0)),
            b(Expr::Call(
                Func::Exp,
                vec![Expr::Neg(b(Expr::Div(
                    b(Expr::Add(b(sq(Var::X, 0.0137)), b(sq(Var::Y, -0.2031)))),
                    b(Expr::Const(0.003f64.powi(2))),
                )))],
            )),
        );
        let f = ExprObjective::new(&f).unwrap();
        let region = square(-0.5, 0.5);
        match prove_at_most(&f, &region, 3.9, Budget { boxes: 100_000 }) {
            Verdict::Refuted { value, at } => {
                assert!(value > 3.9 && value <= 4.0);
                assert!((at[0] - 0.0137).abs() < 0.003 && (at[1] + 0.2031).abs() < 0.003);
            }
            v => panic!("{v:?}"),
        }
        match prove_at_most(&f, &region, 4.0 + 1e-9, Budget { boxes: 100_000 }) {
            Verdict::Proved { upper, .. } => assert!(upper <= 4.0 + 1e-9),
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn an_exhausted_budget_is_unsettled_not_proved() {
        // x − x is 0 everywhere, but the natural interval extension over a
        // box of width w is [−w, w]: at the threshold 0 no box is ever shown
        // below it, and no state above it.
        let f = Expr::Sub(b(Expr::Var(Var::X)), b(Expr::Var(Var::X)));
        let f = ExprObjective::new(&f).unwrap();
        let v = prove_at_most(&f, &square(-1.0, 1.0), 0.0, Budget { boxes: 1000 });
        assert!(matches!(v, Verdict::Unsettled { .. }), "{v:?}");
    }

    #[test]
    fn undefined_values_are_never_proved_bounded() {
        // sqrt(x) over [−1, 1] is undefined for x < 0.
        let f = Expr::Call(Func::Sqrt, vec![Expr::Var(Var::X)]);
        let f = ExprObjective::new(&f).unwrap();
        let v = prove_at_most(&f, &square(-1.0, 1.0), 10.0, Budget { boxes: 1000 });
        assert!(matches!(v, Verdict::Unsettled { .. }), "{v:?}");
    }
}
