//! Field expressions as symbolic trees: lowering a checked expression over the
//! end-point's state into one `program::Expr` per component (SI constants
//! folded), symbolic differentiation, simplification and evaluation.
//!
//! Differentiation is what proves fields curl-free: the crossed partial
//! derivatives of a force field are compared symbolically (footnote to eq. 8:
//! the elastic field must be curl-free), and a potential's force is its exact
//! gradient, so the runtime never differentiates numerically.

use std::collections::HashMap;

use imp_grammar::ast::{BinaryOp, Expr, ExprKind, UnaryOp};
use imp_runtime::expr::CompiledExpr;
use imp_runtime::program::{Expr as E, Func, Var};

use crate::eval::{Q, Val};
use crate::units::resolve_unit;

/// A lowered value: a scalar or a vector of scalar trees.
pub type Components = Vec<E>;

/// Lowers a (checked) expression to its components. Names resolve to the
/// constant values in `names` or to the state variables; `space` is the
/// task-space size. Returns `None` for anything the checker would have
/// rejected.
pub fn lower(e: &Expr, names: &HashMap<String, Val>, space: usize) -> Option<Components> {
    let unit = |u: &Option<imp_grammar::ast::Unit>| u.as_ref().map_or(1.0, |u| resolve_unit(u).0);
    Some(match &e.kind {
        ExprKind::Number { value, unit: u, .. } => vec![E::Const(value * unit(u))],
        ExprKind::Vector { elems, unit: u } => {
            let s = unit(u);
            let mut out = Vec::new();
            for el in elems {
                let c = lower(el, names, space)?;
                if c.len() != 1 {
                    return None;
                }
                out.push(mul(E::Const(s), c.into_iter().next()?));
            }
            out
        }
        ExprKind::Paren { inner, unit: u } => {
            let s = unit(u);
            lower(inner, names, space)?
                .into_iter()
                .map(|c| mul(E::Const(s), c))
                .collect()
        }
        ExprKind::Matrix { .. } => return None,
        ExprKind::Name(n) => {
            if let Some(v) = names.get(n) {
                return constant(v);
            }
            let axes = [Var::X, Var::Y, Var::Z];
            let vel = [Var::Vx, Var::Vy, Var::Vz];
            match n.as_str() {
                "x" => vec![E::Var(Var::X)],
                "y" => vec![E::Var(Var::Y)],
                "z" => vec![E::Var(Var::Z)],
                "vx" => vec![E::Var(Var::Vx)],
                "vy" => vec![E::Var(Var::Vy)],
                "vz" => vec![E::Var(Var::Vz)],
                "t" => vec![E::Var(Var::T)],
                "p" => axes[..space].iter().map(|v| E::Var(*v)).collect(),
                "v" => vel[..space].iter().map(|v| E::Var(*v)).collect(),
                _ => return None,
            }
        }
        ExprKind::Unary { op, operand } => {
            let c = lower(operand, names, space)?;
            match op {
                UnaryOp::Pos => c,
                UnaryOp::Neg => c.into_iter().map(neg).collect(),
            }
        }
        ExprKind::Binary { op, lhs, rhs } => {
            let a = lower(lhs, names, space)?;
            let b = lower(rhs, names, space)?;
            match op {
                BinaryOp::Add | BinaryOp::Sub if a.len() == b.len() => a
                    .into_iter()
                    .zip(b)
                    .map(|(x, y)| {
                        if *op == BinaryOp::Add {
                            add(x, y)
                        } else {
                            sub(x, y)
                        }
                    })
                    .collect(),
                BinaryOp::Mul if b.len() == 1 => {
                    let s = b.into_iter().next()?;
                    a.into_iter().map(|x| mul(x, s.clone())).collect()
                }
                BinaryOp::Mul if a.len() == 1 => {
                    let s = a.into_iter().next()?;
                    b.into_iter().map(|x| mul(s.clone(), x)).collect()
                }
                BinaryOp::Div if b.len() == 1 => {
                    let s = b.into_iter().next()?;
                    a.into_iter().map(|x| div(x, s.clone())).collect()
                }
                BinaryOp::Pow if a.len() == 1 && b.len() == 1 => {
                    let E::Const(p) = simplify(b.into_iter().next()?) else {
                        return None;
                    };
                    vec![pow(a.into_iter().next()?, p)]
                }
                _ => return None,
            }
        }
        ExprKind::Call { func, args } => {
            let args: Vec<Components> = args
                .iter()
                .map(|a| lower(a, names, space))
                .collect::<Option<_>>()?;
            let scalar = |i: usize| -> Option<E> {
                let c = args.get(i)?;
                (c.len() == 1).then(|| c[0].clone())
            };
            let f1 = |f: Func| -> Option<Components> { Some(vec![E::Call(f, vec![scalar(0)?])]) };
            let f2 = |f: Func| -> Option<Components> {
                Some(vec![E::Call(f, vec![scalar(0)?, scalar(1)?])])
            };
            match func.name.as_str() {
                "sqrt" => f1(Func::Sqrt)?,
                "abs" => f1(Func::Abs)?,
                "sin" => f1(Func::Sin)?,
                "cos" => f1(Func::Cos)?,
                "tan" => f1(Func::Tan)?,
                "exp" => f1(Func::Exp)?,
                "ln" => f1(Func::Ln)?,
                "min" => f2(Func::Min)?,
                "max" => f2(Func::Max)?,
                "atan2" => f2(Func::Atan2)?,
                "norm" => {
                    let sum = args
                        .first()?
                        .iter()
                        .cloned()
                        .map(|c| pow(c, 2.0))
                        .reduce(add)?;
                    vec![E::Call(Func::Sqrt, vec![sum])]
                }
                "dot" => {
                    let (a, b) = (args.first()?, args.get(1)?);
                    if a.len() != b.len() {
                        return None;
                    }
                    vec![
                        a.iter()
                            .cloned()
                            .zip(b.iter().cloned())
                            .map(|(x, y)| mul(x, y))
                            .reduce(add)?,
                    ]
                }
                _ => return None,
            }
        }
    })
}

fn constant(v: &Val) -> Option<Components> {
    let c = |q: &Q| E::Const(q.value);
    match v {
        Val::Num(q) => Some(vec![c(q)]),
        Val::Vector(qs) => Some(qs.iter().map(c).collect()),
        _ => None,
    }
}

fn neg(a: E) -> E {
    E::Neg(Box::new(a))
}
fn add(a: E, b: E) -> E {
    E::Add(Box::new(a), Box::new(b))
}
fn sub(a: E, b: E) -> E {
    E::Sub(Box::new(a), Box::new(b))
}
fn mul(a: E, b: E) -> E {
    E::Mul(Box::new(a), Box::new(b))
}
fn div(a: E, b: E) -> E {
    E::Div(Box::new(a), Box::new(b))
}
fn pow(a: E, p: f64) -> E {
    E::Pow(Box::new(a), p)
}

/// The values of the state variables, for evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub struct State {
    pub x: [f64; 3],
    pub v: [f64; 3],
    /// The time since the phase began, s.
    pub t: f64,
}

/// Evaluates a tree at a state with the controller's evaluator
/// (`imp_runtime::expr::CompiledExpr`), so that every sample the analyses take
/// is the value the controller will compute, to the bit. A tree the runtime
/// refuses (wrong arity, too deep) evaluates to NaN.
pub fn evaluate(e: &E, s: &State) -> f64 {
    let state = [s.x[0], s.x[1], s.x[2], s.v[0], s.v[1], s.v[2], s.t];
    CompiledExpr::compile(e).map_or(f64::NAN, |c| c.eval(&state))
}

/// The value of a constant tree as the runtime computes it, when finite:
/// folding a constant never changes the bits the controller would compute.
fn fold(e: &E) -> Option<f64> {
    let c = CompiledExpr::compile(e)
        .ok()?
        .eval(&[0.0; imp_runtime::expr::STATE]);
    c.is_finite().then_some(c)
}

/// The partial derivative of `e` with respect to `var`, simplified. `None`
/// where the derivative does not exist symbolically: `abs`, `min` and `max`
/// of arguments that read `var` (the analyses then say the property is not
/// proved).
pub fn derivative(e: &E, var: Var) -> Option<E> {
    Some(simplify(d(e, var)?))
}

fn d(e: &E, var: Var) -> Option<E> {
    // A subtree that does not read `var` has derivative zero, kinks or not
    // (`abs(y)` differentiated by x).
    if free_of(e, var) {
        return Some(E::Const(0.0));
    }
    Some(match e {
        E::Const(_) => E::Const(0.0),
        E::Var(v) => E::Const(if *v == var { 1.0 } else { 0.0 }),
        E::Neg(a) => neg(d(a, var)?),
        E::Add(a, b) => add(d(a, var)?, d(b, var)?),
        E::Sub(a, b) => sub(d(a, var)?, d(b, var)?),
        E::Mul(a, b) => add(
            mul(d(a, var)?, (**b).clone()),
            mul((**a).clone(), d(b, var)?),
        ),
        E::Div(a, b) => div(
            sub(
                mul(d(a, var)?, (**b).clone()),
                mul((**a).clone(), d(b, var)?),
            ),
            pow((**b).clone(), 2.0),
        ),
        E::Pow(a, p) => mul(mul(E::Const(*p), pow((**a).clone(), p - 1.0)), d(a, var)?),
        E::Call(f, args) => {
            let a = args.first()?.clone();
            let da = d(&a, var)?;
            let outer = match f {
                Func::Sqrt => div(E::Const(0.5), E::Call(Func::Sqrt, vec![a])),
                Func::Sin => E::Call(Func::Cos, vec![a]),
                Func::Cos => neg(E::Call(Func::Sin, vec![a])),
                Func::Tan => pow(E::Call(Func::Cos, vec![a]), -2.0),
                Func::Exp => E::Call(Func::Exp, vec![a]),
                Func::Ln => div(E::Const(1.0), a),
                Func::Atan2 => {
                    // d atan2(y, x) = (x dy − y dx) / (x² + y²)
                    let b = args.get(1)?.clone();
                    let db = d(&b, var)?;
                    return Some(div(
                        sub(mul(b.clone(), da), mul(a.clone(), db)),
                        add(pow(b, 2.0), pow(a, 2.0)),
                    ));
                }
                Func::Abs | Func::Min | Func::Max => return None,
            };
            mul(outer, da)
        }
    })
}

/// Folds constants and removes identities (x + 0, x · 1, x · 0, x^1).
pub fn simplify(e: E) -> E {
    match e {
        E::Neg(a) => match simplify(*a) {
            E::Const(c) => E::Const(-c),
            E::Neg(inner) => *inner,
            a => neg(a),
        },
        E::Add(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) => E::Const(x + y),
            (E::Const(0.0), o) | (o, E::Const(0.0)) if has_var(&o) => o,
            (a, b) => add(a, b),
        },
        E::Sub(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) => E::Const(x - y),
            (o, E::Const(0.0)) if has_var(&o) => o,
            (E::Const(0.0), o) if has_var(&o) => simplify(neg(o)),
            (a, b) if a == b && has_var(&a) => E::Const(0.0),
            (a, b) => sub(a, b),
        },
        E::Mul(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) => E::Const(x * y),
            (E::Const(0.0), o) | (o, E::Const(0.0)) if has_var(&o) => E::Const(0.0),
            (E::Const(1.0), o) | (o, E::Const(1.0)) => o,
            (E::Const(x), E::Mul(c, o)) if matches!(*c, E::Const(_)) && has_var(&o) => {
                let E::Const(y) = *c else { unreachable!() };
                simplify(mul(E::Const(x * y), *o))
            }
            (a, b) => mul(a, b),
        },
        E::Div(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) if (x / y).is_finite() => E::Const(x / y),
            (E::Const(0.0), o) if has_var(&o) => E::Const(0.0),
            (o, E::Const(1.0)) => o,
            (a, b) => div(a, b),
        },
        E::Pow(a, p) => match simplify(*a) {
            _ if p == 0.0 => E::Const(1.0),
            a if p == 1.0 => a,
            E::Const(c) => match fold(&pow(E::Const(c), p)) {
                Some(v) => E::Const(v),
                None => pow(E::Const(c), p),
            },
            a => pow(a, p),
        },
        E::Call(f, args) => {
            let args: Vec<E> = args.into_iter().map(simplify).collect();
            if args.iter().all(|a| matches!(a, E::Const(_)))
                && let Some(c) = fold(&E::Call(f, args.clone()))
            {
                return E::Const(c);
            }
            E::Call(f, args)
        }
        other => other,
    }
}

/// Whether a tree reads a state variable. The identities `0 · a = 0`,
/// `0 / a = 0`, `a − a = 0`, `0 + a = a` and `0 − a = −a` are applied only to
/// such trees: on a constant
/// tree they could hide a NaN the runtime would compute (`0 · ∞`) or flip the
/// sign of a zero, and a
/// constant tree is folded or kept as the runtime would evaluate it.
fn has_var(e: &E) -> bool {
    match e {
        E::Const(_) => false,
        E::Var(_) => true,
        E::Neg(a) | E::Pow(a, _) => has_var(a),
        E::Add(a, b) | E::Sub(a, b) | E::Mul(a, b) | E::Div(a, b) => has_var(a) || has_var(b),
        E::Call(_, args) => args.iter().any(has_var),
    }
}

/// Whether a tree certainly does not depend on `var`.
pub fn free_of(e: &E, var: Var) -> bool {
    match e {
        E::Const(_) => true,
        E::Var(v) => *v != var,
        E::Neg(a) | E::Pow(a, _) => free_of(a, var),
        E::Add(a, b) | E::Sub(a, b) | E::Mul(a, b) | E::Div(a, b) => {
            free_of(a, var) && free_of(b, var)
        }
        E::Call(_, args) => args.iter().all(|a| free_of(a, var)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lower_src(src: &str, space: usize) -> Components {
        let e = imp_grammar::parse_expr(src).unwrap();
        lower(&e, &HashMap::new(), space).unwrap()
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let cases = [
            "0.5 * 3 N/m * (x^2 + y^2)",
            "sin(x / 1 m) * exp(y / 1 m) * 1 J",
            "sqrt(x^2 + y^2 + 1 m^2) * 2 N",
            "atan2(y, x) * 1 J / 1 rad",
            "ln(x / 1 m) * (y / 1 m)^3 * 1 J",
            "x * y / (1 m + x^2 / 1 m)",
        ];
        let s = State {
            x: [0.7, 0.4, 0.0],
            v: [0.0; 3],
            t: 0.0,
        };
        for src in cases {
            let u = lower_src(src, 2).remove(0);
            for (i, var) in [Var::X, Var::Y].into_iter().enumerate() {
                let du = derivative(&u, var).unwrap();
                let h = 1e-6;
                let (mut a, mut b) = (s, s);
                a.x[i] += h;
                b.x[i] -= h;
                let fd = (evaluate(&u, &a) - evaluate(&u, &b)) / (2.0 * h);
                let exact = evaluate(&du, &s);
                assert!(
                    (fd - exact).abs() < 1e-6 * (1.0 + exact.abs()),
                    "{src}: d/d{var:?} {exact} vs {fd}"
                );
            }
        }
    }

    #[test]
    fn a_rotational_field_has_curl_and_a_gradient_field_has_none() {
        let swirl = lower_src("(-(2 N/m) * y, (2 N/m) * x)", 2);
        let curl = simplify(sub(
            derivative(&swirl[1], Var::X).unwrap(),
            derivative(&swirl[0], Var::Y).unwrap(),
        ));
        assert_eq!(curl, E::Const(4.0));
        let gradient = lower_src("(-(2 N/m) * x, -(3 N/m) * y)", 2);
        let curl = simplify(sub(
            derivative(&gradient[1], Var::X).unwrap(),
            derivative(&gradient[0], Var::Y).unwrap(),
        ));
        assert_eq!(curl, E::Const(0.0));
    }

    /// Replaces every variable of a tree by a constant.
    fn constants_only(e: E, c: f64) -> E {
        let go = |a: Box<E>| Box::new(constants_only(*a, c));
        match e {
            E::Var(_) => E::Const(c),
            E::Const(_) => e,
            E::Neg(a) => E::Neg(go(a)),
            E::Pow(a, p) => E::Pow(go(a), p),
            E::Add(a, b) => E::Add(go(a), go(b)),
            E::Sub(a, b) => E::Sub(go(a), go(b)),
            E::Mul(a, b) => E::Mul(go(a), go(b)),
            E::Div(a, b) => E::Div(go(a), go(b)),
            E::Call(f, args) => {
                E::Call(f, args.into_iter().map(|a| constants_only(a, c)).collect())
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(500))]

        /// Folding never changes what the controller computes: a constant
        /// tree simplifies to the bits `CompiledExpr` gives for it unfolded
        /// (or stays a tree that evaluates to the same bits).
        #[test]
        fn folding_is_bit_equal_to_the_runtime(seed in proptest::prelude::any::<u64>(), c in -3.0f64..3.0) {
            let mut rng = crate::prove::tests::Rng(seed);
            let e = constants_only(crate::prove::tests::random_expr(&mut rng, 5), c);
            let Ok(direct) = CompiledExpr::compile(&e) else { return Ok(()) };
            let direct = direct.eval(&[0.0; imp_runtime::expr::STATE]);
            let folded = simplify(e.clone());
            let Ok(after) = CompiledExpr::compile(&folded) else { return Ok(()) };
            let after = after.eval(&[0.0; imp_runtime::expr::STATE]);
            proptest::prop_assert!(
                direct.to_bits() == after.to_bits() || (direct.is_nan() && after.is_nan()),
                "{e:?}: {direct} unfolded, {after} folded to {folded:?}"
            );
        }

        /// The symbolic derivative agrees with central differences of the
        /// controller's evaluator on random smooth trees.
        #[test]
        fn derivatives_agree_with_the_runtime_on_random_trees(seed in proptest::prelude::any::<u64>()) {
            let mut rng = crate::prove::tests::Rng(seed);
            let e = crate::prove::tests::random_expr(&mut rng, 4);
            // By a coordinate and by the time in the phase (issue 13 §7).
            let (var, k) = if seed % 2 == 0 { (Var::X, 0) } else { (Var::T, 6) };
            let Some(de) = derivative(&e, var) else { return Ok(()) };
            let (Ok(f), Ok(df)) = (CompiledExpr::compile(&e), CompiledExpr::compile(&de)) else {
                return Ok(());
            };
            let s = [0.37, -0.61, 0.23, 0.52, -0.44, 0.71, 0.29];
            let central = |h: f64| {
                let (mut a, mut b) = (s, s);
                a[k] += h;
                b[k] -= h;
                (f.eval(&a) - f.eval(&b)) / (2.0 * h)
            };
            let (coarse, fine) = (central(1e-5), central(1e-6));
            let exact = df.eval(&s);
            let scale = 1.0 + exact.abs() + f.eval(&s).abs();
            // Where two step sizes disagree the tree is not smooth enough near
            // s (a pole, a kink of the generator's choosing) for differences
            // to be a truth; elsewhere they must match the derivative.
            let smooth = (coarse - fine).abs() <= 1e-5 * scale;
            // A step lost to rounding (x added to 1e48) measures nothing.
            let resolved = {
                let (mut a, mut b) = (s, s);
                a[k] += 1e-6;
                b[k] -= 1e-6;
                f.eval(&a) != f.eval(&b)
            };
            let smooth = smooth && resolved;
            if exact.is_finite() && fine.is_finite() && scale < 1e6 && smooth {
                proptest::prop_assert!(
                    (fine - exact).abs() <= 1e-4 * scale,
                    "{e:?}: d/dx {exact} vs {fine}"
                );
            }
        }
    }

    #[test]
    fn vectors_and_norms_scalarise() {
        let c = lower_src("-(2 N*s^2/m^2) * norm(v) * v", 2);
        assert_eq!(c.len(), 2);
        let s = State {
            x: [0.0; 3],
            v: [3.0, 4.0, 0.0],
            t: 0.0,
        };
        assert!((evaluate(&c[0], &s) + 2.0 * 5.0 * 3.0).abs() < 1e-12);
        assert!((evaluate(&c[1], &s) + 2.0 * 5.0 * 4.0).abs() < 1e-12);
    }
}
