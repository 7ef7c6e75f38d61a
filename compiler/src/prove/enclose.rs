//! Interval evaluation of a program expression over a box of states: an
//! enclosure of every value the controller's `CompiledExpr::eval` can return
//! at a state in the box (the natural interval extension, with outward
//! rounding from [`Interval`]).
//!
//! The operations follow `imp_runtime::expr` one for one: a constant
//! exponent that is an integer of magnitude at most 16 is `powi`, any other is
//! `powf`; `min`/`max` are IEEE `f64::min`/`max`.

use imp_runtime::program::{Expr, Func};

use super::interval::Interval;

/// A box of states `[x, y, z, vx, vy, vz, t]` (m, m/s, world frame, and s since the
/// phase began); an unused variable is a degenerate interval.
pub type StateBox = [Interval; imp_runtime::expr::STATE];

/// Deepest expression tree enclosed; deeper trees give [`Interval::ENTIRE`]
/// (the runtime refuses trees this deep at load anyway).
pub const MAX_DEPTH: usize = 256;

use imp_runtime::expr::state_index as var_index;

/// The runtime's rule for a constant exponent (`imp_runtime::expr::power`).
fn power(base: Interval, exponent: f64) -> Interval {
    if exponent == exponent.trunc() && exponent.abs() <= 16.0 {
        base.powi(exponent as i32)
    } else {
        base.powf(exponent)
    }
}

/// An interval holding `e` at every state of `b`.
pub fn enclose(e: &Expr, b: &StateBox) -> Interval {
    enclose_at(e, b, 0)
}

fn enclose_at(e: &Expr, b: &StateBox, depth: usize) -> Interval {
    if depth > MAX_DEPTH {
        return Interval::ENTIRE;
    }
    let go = |x: &Expr| enclose_at(x, b, depth + 1);
    match e {
        Expr::Const(c) => Interval::point(*c),
        Expr::Var(v) => b[var_index(*v)],
        Expr::Neg(a) => -go(a),
        Expr::Add(x, y) => go(x) + go(y),
        Expr::Sub(x, y) => go(x) - go(y),
        Expr::Mul(x, y) => {
            // x · x is a square: tighter, and never negative.
            if x == y { go(x).powi(2) } else { go(x) * go(y) }
        }
        Expr::Div(x, y) => go(x) / go(y),
        Expr::Pow(a, p) => power(go(a), *p),
        Expr::Call(f, args) => {
            let arg = |i: usize| args.get(i).map_or(Interval::ENTIRE, go);
            // A call with the wrong arity is refused by the runtime; enclose it
            // as anything.
            let arity = match f {
                Func::Min | Func::Max | Func::Atan2 => 2,
                _ => 1,
            };
            if args.len() != arity {
                return Interval::ENTIRE;
            }
            match f {
                Func::Sqrt => arg(0).sqrt(),
                Func::Abs => arg(0).abs(),
                Func::Sin => arg(0).sin(),
                Func::Cos => arg(0).cos(),
                Func::Tan => arg(0).tan(),
                Func::Exp => arg(0).exp(),
                Func::Ln => arg(0).ln(),
                Func::Min => arg(0).min(arg(1)),
                Func::Max => arg(0).max(arg(1)),
                Func::Atan2 => arg(0).atan2(arg(1)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::expr::CompiledExpr;
    use imp_runtime::program::Var;

    fn b(e: Expr) -> Box<Expr> {
        Box::new(e)
    }

    fn unit_box() -> StateBox {
        [
            Interval::new(-1.0, 1.0),
            Interval::new(0.0, 2.0),
            Interval::point(0.0),
            Interval::new(-3.0, 3.0),
            Interval::point(0.0),
            Interval::point(0.0),
            Interval::point(0.0),
        ]
    }

    #[test]
    fn a_quadratic_bowl_has_its_closed_form_range() {
        // U = x² + (y − 1)² over [−1, 1] × [0, 2] is [0, 2].
        let u = Expr::Add(
            b(Expr::Pow(b(Expr::Var(Var::X)), 2.0)),
            b(Expr::Pow(
                b(Expr::Sub(b(Expr::Var(Var::Y)), b(Expr::Const(1.0)))),
                2.0,
            )),
        );
        let r = enclose(&u, &unit_box());
        assert_eq!(r.lo, 0.0);
        assert!(r.hi >= 2.0 && r.hi < 2.0 + 1e-14, "{r:?}");
        assert!(!r.nan);
    }

    #[test]
    fn the_enclosure_holds_the_controllers_value_at_sampled_states() {
        // F = sin(x) · exp(y) / (1 + vx²) − atan2(y, x + 2)
        let f = Expr::Sub(
            b(Expr::Div(
                b(Expr::Mul(
                    b(Expr::Call(Func::Sin, vec![Expr::Var(Var::X)])),
                    b(Expr::Call(Func::Exp, vec![Expr::Var(Var::Y)])),
                )),
                b(Expr::Add(
                    b(Expr::Const(1.0)),
                    b(Expr::Pow(b(Expr::Var(Var::Vx)), 2.0)),
                )),
            )),
            b(Expr::Call(
                Func::Atan2,
                vec![
                    Expr::Var(Var::Y),
                    Expr::Add(b(Expr::Var(Var::X)), b(Expr::Const(2.0))),
                ],
            )),
        );
        let r = enclose(&f, &unit_box());
        let c = CompiledExpr::compile(&f).unwrap();
        for i in 0..=10 {
            for j in 0..=10 {
                for k in 0..=10 {
                    let s = [
                        -1.0 + 0.2 * i as f64,
                        0.2 * j as f64,
                        0.0,
                        -3.0 + 0.6 * k as f64,
                        0.0,
                        0.0,
                        0.0,
                    ];
                    assert!(r.contains(c.eval(&s)));
                }
            }
        }
        // Its true range is about [−2.87, 2.29]; the natural extension is
        // wider, but not absurdly so.
        assert!(r.lo > -10.0 && r.hi < 10.0, "{r:?}");
    }
}
