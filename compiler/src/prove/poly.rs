//! Polynomials in the state with interval coefficients: the closed form that
//! settles linear and polynomial fields without samples. An expression that
//! is a polynomial (constants, variables, `+ − ×`, division by a constant,
//! small natural powers, and `sqrt(q)²ᵏ` of a sum of even squares `q`, as
//! `norm(v)²` lowers) is expanded exactly; coefficients are intervals with
//! outward rounding, so a sum that cancels mathematically (the crossed
//! partials of a gradient) leaves coefficients within rounding of zero, and
//! the bound of the polynomial over a box holds every value it takes there.

use std::collections::BTreeMap;

use imp_runtime::program::{Expr, Func};

use super::enclose::StateBox;
use super::interval::Interval;

/// Exponents of `[x, y, z, vx, vy, vz, t]`.
type Monomial = [u8; imp_runtime::expr::STATE];

/// Largest total degree and number of terms expanded; beyond them an
/// expression is not treated as a polynomial.
const MAX_DEGREE: u32 = 12;
const MAX_TERMS: usize = 256;

/// A polynomial with interval coefficients (units those of the expression).
#[derive(Clone, Debug, PartialEq)]
pub struct Poly {
    terms: BTreeMap<Monomial, Interval>,
}

use imp_runtime::expr::state_index as var_index;

impl Poly {
    fn constant(c: Interval) -> Self {
        let mut terms = BTreeMap::new();
        terms.insert([0; imp_runtime::expr::STATE], c);
        Self { terms }
    }

    fn as_constant(&self) -> Option<Interval> {
        match self.terms.len() {
            0 => Some(Interval::point(0.0)),
            1 => self.terms.get(&[0; imp_runtime::expr::STATE]).copied(),
            _ => None,
        }
    }

    fn add(mut self, other: &Poly, sign: f64) -> Option<Self> {
        for (m, c) in &other.terms {
            let c = if sign < 0.0 { -*c } else { *c };
            let entry = self.terms.entry(*m).or_insert(Interval::point(0.0));
            *entry = *entry + c;
        }
        (self.terms.len() <= MAX_TERMS).then_some(self)
    }

    fn mul(&self, other: &Poly) -> Option<Self> {
        let mut terms: BTreeMap<Monomial, Interval> = BTreeMap::new();
        for (a, ca) in &self.terms {
            for (b, cb) in &other.terms {
                let mut m = [0u8; imp_runtime::expr::STATE];
                let mut degree = 0u32;
                for k in 0..6 {
                    m[k] = a[k].checked_add(b[k])?;
                    degree += u32::from(m[k]);
                }
                if degree > MAX_DEGREE {
                    return None;
                }
                let entry = terms.entry(m).or_insert(Interval::point(0.0));
                *entry = *entry + *ca * *cb;
            }
            if terms.len() > MAX_TERMS {
                return None;
            }
        }
        Some(Self { terms })
    }

    fn pow(&self, n: u32) -> Option<Self> {
        let mut r = Self::constant(Interval::point(1.0));
        for _ in 0..n {
            r = r.mul(self)?;
        }
        Some(r)
    }

    /// Whether every term is an even monomial with a non-negative coefficient
    /// (so the polynomial is never negative, and `sqrt(p)²ᵏ = pᵏ`).
    fn is_sum_of_even_squares(&self) -> bool {
        self.terms
            .iter()
            .all(|(m, c)| c.lo >= 0.0 && m.iter().all(|e| e % 2 == 0))
    }

    /// The polynomial of `e`, or `None` where `e` is not one (or too big).
    pub fn from_expr(e: &Expr) -> Option<Self> {
        Some(match e {
            Expr::Const(c) => Self::constant(Interval::point(*c)),
            Expr::Var(v) => {
                let mut m = [0u8; imp_runtime::expr::STATE];
                m[var_index(*v)] = 1;
                let mut terms = BTreeMap::new();
                terms.insert(m, Interval::point(1.0));
                Self { terms }
            }
            Expr::Neg(a) => Self::constant(Interval::point(0.0)).add(&Self::from_expr(a)?, -1.0)?,
            Expr::Add(a, b) => Self::from_expr(a)?.add(&Self::from_expr(b)?, 1.0)?,
            Expr::Sub(a, b) => Self::from_expr(a)?.add(&Self::from_expr(b)?, -1.0)?,
            Expr::Mul(a, b) => Self::from_expr(a)?.mul(&Self::from_expr(b)?)?,
            Expr::Div(a, b) => {
                let d = Self::from_expr(b)?.as_constant()?;
                if d.contains_zero() {
                    return None;
                }
                let inverse = Interval::point(1.0) / d;
                Self::from_expr(a)?.mul(&Self::constant(inverse))?
            }
            Expr::Pow(a, p) => {
                if *p < 0.0 || *p != p.trunc() || *p > f64::from(MAX_DEGREE) {
                    return None;
                }
                let n = *p as u32;
                // sqrt(q)^(2k) = q^k where q is never negative.
                if let Expr::Call(Func::Sqrt, args) = &**a
                    && n.is_multiple_of(2)
                    && let [q] = args.as_slice()
                {
                    let q = Self::from_expr(q)?;
                    if q.is_sum_of_even_squares() {
                        return q.pow(n / 2);
                    }
                    return None;
                }
                Self::from_expr(a)?.pow(n)?
            }
            Expr::Call(..) => return None,
        })
    }

    /// An interval holding the polynomial at every state of `b`.
    pub fn bound(&self, b: &StateBox) -> Interval {
        let mut sum = Interval::point(0.0);
        for (m, c) in &self.terms {
            let mut term = *c;
            for k in 0..6 {
                if m[k] > 0 {
                    term = term * b[k].powi(i32::from(m[k]));
                }
            }
            sum = sum + term;
        }
        sum
    }

    /// Whether the polynomial reads the variable with this index (0–5) in a
    /// term whose coefficient may be non-zero.
    pub fn reads(&self, k: usize) -> bool {
        self.terms
            .iter()
            .any(|(m, c)| m[k] > 0 && !(c.lo == 0.0 && c.hi == 0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::{derivative, simplify};
    use imp_runtime::program::Var;

    fn lower(src: &str) -> Vec<Expr> {
        let e = imp_grammar::parse_expr(src).unwrap();
        crate::symbolic::lower(&e, &std::collections::HashMap::new(), 2).unwrap()
    }

    fn unit_box() -> StateBox {
        crate::prove::state_box(&[-1.0, -1.0], &[1.0, 1.0], &[-3.0, -3.0], &[3.0, 3.0])
    }

    #[test]
    fn crossed_partials_of_a_gradient_cancel_to_rounding() {
        // F = −∇(k (x − ½)² y / 2 + k y² / 2) written by hand, k = 20 N/m.
        let f = lower(
            "(-(20 N/m) * (x - 0.5 m) * (y / 1 m), -(20 N/m) * (x - 0.5 m)^2 / (2 m) - (20 N/m) * y)",
        );
        let r = simplify(Expr::Sub(
            Box::new(derivative(&f[1], Var::X).unwrap()),
            Box::new(derivative(&f[0], Var::Y).unwrap()),
        ));
        assert_ne!(r, Expr::Const(0.0), "the tree alone does not cancel");
        let p = Poly::from_expr(&r).unwrap();
        let b = p.bound(&unit_box());
        assert!(b.mag() < 1e-12, "{b:?}");
    }

    #[test]
    fn a_cubic_damper_expands_through_the_norm() {
        // v · F for F = −9 v + |v|² v: −9 |v|² + |v|⁴, at v = (3, 4): −225 + 625.
        let f = lower("-(9 N*s/m) * v + (1 N*s^3/m^3) * norm(v)^2 * v");
        let power = Expr::Add(
            Box::new(Expr::Mul(
                Box::new(Expr::Var(Var::Vx)),
                Box::new(f[0].clone()),
            )),
            Box::new(Expr::Mul(
                Box::new(Expr::Var(Var::Vy)),
                Box::new(f[1].clone()),
            )),
        );
        let p = Poly::from_expr(&power).unwrap();
        let at = crate::prove::state_box(&[0.0, 0.0], &[0.0, 0.0], &[3.0, 4.0], &[3.0, 4.0]);
        let v = p.bound(&at);
        assert!(v.contains(400.0) && v.width() < 1e-10, "{v:?}");
        assert!(!p.reads(0) && p.reads(3));
    }

    #[test]
    fn non_polynomials_are_refused() {
        for src in [
            "sin(x / 1 m) * 1 N",
            "(1 N) / (x / 1 m)",
            "(x / 1 m)^0.5 * 1 N",
        ] {
            let e = lower(src).remove(0);
            assert!(Poly::from_expr(&e).is_none(), "{src}");
        }
    }
}
