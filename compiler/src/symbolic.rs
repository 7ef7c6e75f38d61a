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
}

/// Evaluates a tree at a state.
pub fn evaluate(e: &E, s: &State) -> f64 {
    match e {
        E::Const(c) => *c,
        E::Var(v) => match v {
            Var::X => s.x[0],
            Var::Y => s.x[1],
            Var::Z => s.x[2],
            Var::Vx => s.v[0],
            Var::Vy => s.v[1],
            Var::Vz => s.v[2],
        },
        E::Neg(a) => -evaluate(a, s),
        E::Add(a, b) => evaluate(a, s) + evaluate(b, s),
        E::Sub(a, b) => evaluate(a, s) - evaluate(b, s),
        E::Mul(a, b) => evaluate(a, s) * evaluate(b, s),
        E::Div(a, b) => evaluate(a, s) / evaluate(b, s),
        E::Pow(a, p) => evaluate(a, s).powf(*p),
        E::Call(f, args) => {
            let a = args.first().map_or(f64::NAN, |x| evaluate(x, s));
            let b = args.get(1).map_or(f64::NAN, |x| evaluate(x, s));
            match f {
                Func::Sqrt => a.sqrt(),
                Func::Abs => a.abs(),
                Func::Sin => a.sin(),
                Func::Cos => a.cos(),
                Func::Tan => a.tan(),
                Func::Exp => a.exp(),
                Func::Ln => a.ln(),
                Func::Min => a.min(b),
                Func::Max => a.max(b),
                Func::Atan2 => a.atan2(b),
            }
        }
    }
}

/// The partial derivative of `e` with respect to `var`, simplified. `None`
/// where the derivative does not exist symbolically (`abs`, `min`, `max` at
/// their kinks are handled by the sampled check instead).
pub fn derivative(e: &E, var: Var) -> Option<E> {
    Some(simplify(d(e, var)?))
}

fn d(e: &E, var: Var) -> Option<E> {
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
            (E::Const(0.0), o) | (o, E::Const(0.0)) => o,
            (a, b) => add(a, b),
        },
        E::Sub(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) => E::Const(x - y),
            (o, E::Const(0.0)) => o,
            (E::Const(0.0), o) => simplify(neg(o)),
            (a, b) if a == b => E::Const(0.0),
            (a, b) => sub(a, b),
        },
        E::Mul(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) => E::Const(x * y),
            (E::Const(0.0), _) | (_, E::Const(0.0)) => E::Const(0.0),
            (E::Const(1.0), o) | (o, E::Const(1.0)) => o,
            (E::Const(x), E::Mul(c, o)) if matches!(*c, E::Const(_)) => {
                let E::Const(y) = *c else { unreachable!() };
                simplify(mul(E::Const(x * y), *o))
            }
            (a, b) => mul(a, b),
        },
        E::Div(a, b) => match (simplify(*a), simplify(*b)) {
            (E::Const(x), E::Const(y)) if y != 0.0 => E::Const(x / y),
            (E::Const(0.0), _) => E::Const(0.0),
            (o, E::Const(1.0)) => o,
            (a, b) => div(a, b),
        },
        E::Pow(a, p) => match simplify(*a) {
            _ if p == 0.0 => E::Const(1.0),
            a if p == 1.0 => a,
            E::Const(c) => E::Const(c.powf(p)),
            a => pow(a, p),
        },
        E::Call(f, args) => {
            let args: Vec<E> = args.into_iter().map(simplify).collect();
            if args.iter().all(|a| matches!(a, E::Const(_))) {
                let c = evaluate(&E::Call(f, args.clone()), &State::default());
                if c.is_finite() {
                    return E::Const(c);
                }
            }
            E::Call(f, args)
        }
        other => other,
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

    #[test]
    fn vectors_and_norms_scalarise() {
        let c = lower_src("-(2 N*s^2/m^2) * norm(v) * v", 2);
        assert_eq!(c.len(), 2);
        let s = State {
            x: [0.0; 3],
            v: [3.0, 4.0, 0.0],
        };
        assert!((evaluate(&c[0], &s) + 2.0 * 5.0 * 3.0).abs() < 1e-12);
        assert!((evaluate(&c[1], &s) + 2.0 * 5.0 * 4.0).abs() < 1e-12);
    }
}
