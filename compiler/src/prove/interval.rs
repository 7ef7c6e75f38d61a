//! Closed intervals of reals with outward rounding: every operation returns an
//! interval that contains the exact result for every point of its operands, and
//! so also the value the controller's round-to-nearest evaluation computes.
//!
//! Rust gives no control of the rounding mode, so each result is computed
//! with round-to-nearest and then moved outwards: for `+ − × ÷` and `sqrt`
//! (correctly rounded by IEEE 754) by one ulp exactly when an error-free
//! transformation (TwoSum, or the FMA residual) shows the result inexact on
//! that side, so exact results stay exact; by [`LIBM_ULPS`] ulps for the library functions
//! (`exp`, `ln`, `sin`, `cos`, `tan`, `atan2`, `powf`, `powi`), whose error is
//! documented at one or two ulps on the platforms we build for. An endpoint of
//! ±∞ means the interval is unbounded on that side (or the value overflows).
//! `nan` marks an interval over which the expression may be undefined (a square
//! root of a negative number, `0/0`, `∞ − ∞`): a proof never concludes from one.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Ulps of slack around a library function's result (glibc and the Rust
/// `libm` document at most 1–2 ulps for the functions used here; `powi` by
/// repeated multiplication errs by at most one rounding per multiplication,
/// which [`Interval::powi`] adds on top).
pub const LIBM_ULPS: u32 = 4;

/// A closed interval `[lo, hi]` of reals (units those of the expression it
/// encloses), possibly unbounded, possibly marked as maybe undefined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end; `-∞` when unbounded below.
    pub lo: f64,
    /// Upper end; `+∞` when unbounded above.
    pub hi: f64,
    /// The enclosed expression may be undefined (NaN) somewhere in the box.
    pub nan: bool,
}

/// One ulp down (towards −∞), keeping infinities.
fn down(x: f64) -> f64 {
    if x.is_finite() { x.next_down() } else { x }
}

/// One ulp up (towards +∞), keeping infinities.
fn up(x: f64) -> f64 {
    if x.is_finite() { x.next_up() } else { x }
}

/// Below this magnitude an error-free transformation may lose its exactness
/// to underflow; results there are widened unconditionally.
const TINY: f64 = 1e-290;

/// `a + b` rounded down and up: the round-to-nearest sum, moved one ulp
/// where the exact error (Knuth's TwoSum) says the sum is above or below it.
fn add_round(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    if !s.is_finite() {
        // An overflow of finite operands: the controller gets ±∞ too.
        let lo = if s == f64::INFINITY && a.is_finite() && b.is_finite() {
            f64::MAX
        } else {
            s
        };
        let hi = if s == f64::NEG_INFINITY && a.is_finite() && b.is_finite() {
            f64::MIN
        } else {
            s
        };
        return (lo, hi);
    }
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    if err > 0.0 {
        (s, up(s))
    } else if err < 0.0 {
        (down(s), s)
    } else {
        (s, s)
    }
}

/// `a × b` rounded down and up, by the exact error of the product (FMA).
fn mul_round(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    if !p.is_finite() || !a.is_finite() || !b.is_finite() {
        let lo = if p == f64::INFINITY && a.is_finite() && b.is_finite() {
            f64::MAX
        } else {
            p
        };
        let hi = if p == f64::NEG_INFINITY && a.is_finite() && b.is_finite() {
            f64::MIN
        } else {
            p
        };
        return (lo, hi);
    }
    if p.abs() < TINY {
        return (down(p), up(p));
    }
    let err = a.mul_add(b, -p);
    if err > 0.0 {
        (p, up(p))
    } else if err < 0.0 {
        (down(p), p)
    } else {
        (p, p)
    }
}

/// `a ÷ b` (b ≠ 0) rounded down and up, by the exact remainder a − q b (FMA).
fn div_round(a: f64, b: f64) -> (f64, f64) {
    let q = a / b;
    if !q.is_finite() || !a.is_finite() || !b.is_finite() {
        let lo = if q == f64::INFINITY && a.is_finite() {
            f64::MAX
        } else {
            q
        };
        let hi = if q == f64::NEG_INFINITY && a.is_finite() {
            f64::MIN
        } else {
            q
        };
        return (lo, hi);
    }
    if q.abs() < TINY || a.abs() < TINY {
        return (down(q), up(q));
    }
    // a/b = q + r/b exactly; the sign of r/b says where the true quotient is.
    let r = (-q).mul_add(b, a);
    let side = r * b.signum();
    if side > 0.0 {
        (q, up(q))
    } else if side < 0.0 {
        (down(q), q)
    } else {
        (q, q)
    }
}

/// `√a` (a ≥ 0) rounded down and up, by the sign of r² − a (FMA).
fn sqrt_round(a: f64) -> (f64, f64) {
    let r = a.sqrt();
    if !r.is_finite() || r < TINY {
        return (down(r).max(0.0), up(r));
    }
    let e = r.mul_add(r, -a);
    if e > 0.0 {
        (down(r), r)
    } else if e < 0.0 {
        (r, up(r))
    } else {
        (r, r)
    }
}

fn down_by(mut x: f64, ulps: u32) -> f64 {
    for _ in 0..ulps {
        x = down(x);
    }
    x
}

fn up_by(mut x: f64, ulps: u32) -> f64 {
    for _ in 0..ulps {
        x = up(x);
    }
    x
}

impl Interval {
    /// Every real, maybe undefined.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
        nan: true,
    };

    /// `[lo, hi]`; a NaN end or `lo > hi` gives [`Interval::ENTIRE`].
    pub fn new(lo: f64, hi: f64) -> Self {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Self::ENTIRE;
        }
        Self { lo, hi, nan: false }
    }

    /// The degenerate interval `[x, x]` (a NaN `x` gives [`Interval::ENTIRE`]).
    pub fn point(x: f64) -> Self {
        Self::new(x, x)
    }

    fn with_nan(mut self, nan: bool) -> Self {
        self.nan |= nan;
        self
    }

    /// Whether `x` lies in the interval (a NaN `x` only if it may be undefined).
    pub fn contains(&self, x: f64) -> bool {
        if x.is_nan() {
            return self.nan;
        }
        self.lo <= x && x <= self.hi
    }

    /// Whether zero lies in the interval.
    pub fn contains_zero(&self) -> bool {
        self.lo <= 0.0 && 0.0 <= self.hi
    }

    /// `hi − lo`, rounded up.
    pub fn width(&self) -> f64 {
        up(self.hi - self.lo)
    }

    /// The midpoint, inside the interval (0 for an unbounded one).
    pub fn mid(&self) -> f64 {
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return match (self.lo.is_finite(), self.hi.is_finite()) {
                (true, false) => self.lo.max(0.0),
                (false, true) => self.hi.min(0.0),
                _ => 0.0,
            };
        }
        (0.5 * self.lo + 0.5 * self.hi).clamp(self.lo, self.hi)
    }

    /// The largest absolute value in the interval.
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The smallest interval holding both.
    pub fn hull(&self, other: &Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
            nan: self.nan || other.nan,
        }
    }

    /// A result computed with round-to-nearest ends, widened by `ulps` each side.
    fn widened(lo: f64, hi: f64, ulps: u32, nan: bool) -> Self {
        if lo.is_nan() || hi.is_nan() {
            return Self::ENTIRE;
        }
        Self {
            lo: down_by(lo, ulps),
            hi: up_by(hi, ulps),
            nan,
        }
    }

    /// `−a`, exact.
    fn negation(self) -> Self {
        Self {
            lo: -self.hi,
            hi: -self.lo,
            nan: self.nan,
        }
    }

    /// `a + b`. `∞ + (−∞)` can only arise from two unbounded operands and
    /// marks the result maybe undefined.
    fn sum(self, b: Self) -> Self {
        let nan = self.nan || b.nan;
        let lo = add_round(self.lo, b.lo).0;
        let hi = add_round(self.hi, b.hi).1;
        let undefined = (self.hi == f64::INFINITY && b.lo == f64::NEG_INFINITY)
            || (self.lo == f64::NEG_INFINITY && b.hi == f64::INFINITY);
        if lo.is_nan() || hi.is_nan() {
            return Self::ENTIRE;
        }
        Self {
            lo,
            hi,
            nan: nan || undefined,
        }
    }

    /// `a − b`.
    fn difference(self, b: Self) -> Self {
        self.sum(b.negation())
    }

    /// `a × b`. A product `0 × ∞` of ends may be an overflowed value times
    /// zero at run time, which IEEE makes NaN: the result is then entire.
    fn product(self, b: Self) -> Self {
        let nan = self.nan || b.nan;
        // 0 × ∞ is NaN at run time, and a zero may lie inside an interval
        // whose ends multiply to numbers.
        let infinite = |i: &Interval| i.lo.is_infinite() || i.hi.is_infinite();
        if (self.contains_zero() && infinite(&b)) || (b.contains_zero() && infinite(&self)) {
            return Self::ENTIRE;
        }
        let products = [
            mul_round(self.lo, b.lo),
            mul_round(self.lo, b.hi),
            mul_round(self.hi, b.lo),
            mul_round(self.hi, b.hi),
        ];
        if products.iter().any(|p| p.0.is_nan() || p.1.is_nan()) {
            return Self::ENTIRE;
        }
        let lo = products.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let hi = products
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        Self { lo, hi, nan }
    }

    /// `a ÷ b`. A divisor interval holding zero gives every real (and maybe
    /// undefined when the dividend holds zero too, `0/0`).
    fn quotient(self, b: Self) -> Self {
        let nan = self.nan || b.nan;
        if b.contains_zero() {
            return Self {
                lo: f64::NEG_INFINITY,
                hi: f64::INFINITY,
                nan: nan || self.contains_zero() || !self.lo.is_finite() || !self.hi.is_finite(),
            };
        }
        let quotients = [
            div_round(self.lo, b.lo),
            div_round(self.lo, b.hi),
            div_round(self.hi, b.lo),
            div_round(self.hi, b.hi),
        ];
        if quotients.iter().any(|q| q.0.is_nan() || q.1.is_nan()) {
            return Self::ENTIRE;
        }
        let lo = quotients.iter().map(|q| q.0).fold(f64::INFINITY, f64::min);
        let hi = quotients
            .iter()
            .map(|q| q.1)
            .fold(f64::NEG_INFINITY, f64::max);
        Self { lo, hi, nan }
    }

    /// `|a|`, exact.
    pub fn abs(self) -> Self {
        let (lo, hi) = if self.lo >= 0.0 {
            (self.lo, self.hi)
        } else if self.hi <= 0.0 {
            (-self.hi, -self.lo)
        } else {
            (0.0, self.mag())
        };
        Self {
            lo,
            hi,
            nan: self.nan,
        }
    }

    /// `min(a, b)` with IEEE `f64::min` semantics: NaN loses, so the result
    /// is undefined only where both may be.
    pub fn min(self, b: Self) -> Self {
        Self {
            lo: self.lo.min(b.lo),
            hi: self.hi.min(b.hi),
            nan: self.nan && b.nan,
        }
        .loosen_for_nan(self, b)
    }

    /// `max(a, b)`, like [`Interval::min`].
    pub fn max(self, b: Self) -> Self {
        Self {
            lo: self.lo.max(b.lo),
            hi: self.hi.max(b.hi),
            nan: self.nan && b.nan,
        }
        .loosen_for_nan(self, b)
    }

    /// Where one operand of `min`/`max` may be NaN, the result may be the
    /// other operand alone: take the hull with it.
    fn loosen_for_nan(self, a: Self, b: Self) -> Self {
        let mut r = self;
        if a.nan {
            r = r.hull(&Self { nan: r.nan, ..b });
        }
        if b.nan {
            r = r.hull(&Self { nan: r.nan, ..a });
        }
        r
    }

    /// `√a`; the part below zero is undefined.
    pub fn sqrt(self) -> Self {
        if self.hi < 0.0 {
            return Self::ENTIRE;
        }
        let nan = self.nan || self.lo < 0.0;
        let lo = sqrt_round(self.lo.max(0.0)).0;
        let hi = sqrt_round(self.hi).1;
        Self { lo, hi, nan }.clamp_below(0.0)
    }

    /// `eˣ`, increasing.
    pub fn exp(self) -> Self {
        Self::widened(self.lo.exp(), self.hi.exp(), LIBM_ULPS, self.nan).clamp_below(0.0)
    }

    /// `ln a`; the part at or below zero is undefined (`ln 0 = −∞`).
    pub fn ln(self) -> Self {
        if self.hi < 0.0 {
            return Self::ENTIRE;
        }
        let nan = self.nan || self.lo < 0.0;
        let lo = self.lo.max(0.0);
        Self::widened(lo.ln(), self.hi.ln(), LIBM_ULPS, nan)
    }

    /// Clamp the lower end up to `floor` (for results known non-negative).
    fn clamp_below(mut self, floor: f64) -> Self {
        self.lo = self.lo.max(floor);
        self.hi = self.hi.max(floor);
        self
    }

    /// Clamp both ends into `[-1, 1]` (for sine and cosine).
    fn clamp_unit(mut self) -> Self {
        self.lo = self.lo.clamp(-1.0, 1.0);
        self.hi = self.hi.clamp(-1.0, 1.0);
        self
    }

    /// Whether `[lo, hi]` may hold a point `phase + k·period` for an integer
    /// `k`. Errs towards yes: the computed quotient is off by a few ulps at
    /// most, and saying yes only widens the result.
    fn may_hold(&self, phase: f64, period: f64) -> bool {
        let k = ((self.lo - phase) / period).floor();
        // Candidates k and k + 1 around the lower end; allow for rounding.
        let slack = 1e-12 * (1.0 + self.lo.abs().max(self.hi.abs()));
        [k - 1.0, k, k + 1.0, k + 2.0].iter().any(|k| {
            let p = phase + k * period;
            p >= self.lo - slack && p <= self.hi + slack
        })
    }

    /// `sin a`: monotone pieces between the extremes at π/2 + kπ.
    pub fn sin(self) -> Self {
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return Self {
                lo: -1.0,
                hi: 1.0,
                nan: true,
            };
        }
        if self.hi - self.lo >= TAU {
            return Self {
                lo: -1.0,
                hi: 1.0,
                nan: self.nan,
            };
        }
        let (a, b) = (self.lo.sin(), self.hi.sin());
        let mut r = Self::widened(a.min(b), a.max(b), LIBM_ULPS, self.nan);
        if self.may_hold(FRAC_PI_2, TAU) {
            r.hi = 1.0;
        }
        if self.may_hold(-FRAC_PI_2, TAU) {
            r.lo = -1.0;
        }
        r.clamp_unit()
    }

    /// `cos a`: maxima at 2kπ, minima at π + 2kπ.
    pub fn cos(self) -> Self {
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return Self {
                lo: -1.0,
                hi: 1.0,
                nan: true,
            };
        }
        if self.hi - self.lo >= TAU {
            return Self {
                lo: -1.0,
                hi: 1.0,
                nan: self.nan,
            };
        }
        let (a, b) = (self.lo.cos(), self.hi.cos());
        let mut r = Self::widened(a.min(b), a.max(b), LIBM_ULPS, self.nan);
        if self.may_hold(0.0, TAU) {
            r.hi = 1.0;
        }
        if self.may_hold(PI, TAU) {
            r.lo = -1.0;
        }
        r.clamp_unit()
    }

    /// `tan a`: increasing between the poles at π/2 + kπ; an interval that
    /// may hold a pole gives every real.
    pub fn tan(self) -> Self {
        if !self.lo.is_finite() || !self.hi.is_finite() || self.hi - self.lo >= PI {
            return Self::ENTIRE;
        }
        if self.may_hold(FRAC_PI_2, PI) {
            return Self {
                lo: f64::NEG_INFINITY,
                hi: f64::INFINITY,
                nan: self.nan,
            };
        }
        Self::widened(self.lo.tan(), self.hi.tan(), LIBM_ULPS, self.nan)
    }

    /// `atan2(y, x)` with `self = y`. Over a box that neither holds the origin
    /// nor meets the branch cut (x ≤ 0, y = 0) the angle is continuous and
    /// its extremes lie at corners; otherwise `[−π, π]`.
    pub fn atan2(self, x: Self) -> Self {
        let y = self;
        let nan = y.nan || x.nan;
        let full = Self::widened(-PI, PI, 1, nan);
        if !y.lo.is_finite() || !y.hi.is_finite() || !x.lo.is_finite() || !x.hi.is_finite() {
            return full;
        }
        if y.contains_zero() && x.lo <= 0.0 {
            return full;
        }
        let corners = [
            y.lo.atan2(x.lo),
            y.lo.atan2(x.hi),
            y.hi.atan2(x.lo),
            y.hi.atan2(x.hi),
        ];
        let lo = corners.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let r = Self::widened(lo, hi, LIBM_ULPS, nan);
        Self {
            lo: r.lo.max(full.lo),
            hi: r.hi.min(full.hi),
            nan,
        }
    }

    /// `aⁿ` for an integer `n`, enclosing `f64::powi` (one rounding per
    /// multiplication: `|n|` of them, plus the library slack).
    pub fn powi(self, n: i32) -> Self {
        if n == 0 {
            // powi(x, 0) is 1 for every x, NaN included.
            return Self {
                lo: 1.0,
                hi: 1.0,
                nan: false,
            };
        }
        let ulps = n.unsigned_abs() + LIBM_ULPS;
        let magnitude = |lo: f64, hi: f64| -> Self {
            // |a| in [lo, hi] with 0 <= lo: |a|^|n|, increasing.
            let m = n.unsigned_abs() as i32;
            Self::widened(lo.powi(m), hi.powi(m), ulps, false).clamp_below(0.0)
        };
        let positive = if n > 0 {
            if n % 2 == 0 {
                let a = self.abs();
                magnitude(a.lo, a.hi)
            } else {
                // Odd powers are increasing.
                let m = n;
                Self::widened(self.lo.powi(m), self.hi.powi(m), ulps, false)
            }
        } else {
            // a^(−m) = 1 / a^m.
            let m = -n;
            let base = self.powi(m);
            return Self::point(1.0)
                .quotient(base)
                .with_nan(self.nan)
                .widen_by(ulps);
        };
        positive.with_nan(self.nan)
    }

    fn widen_by(self, ulps: u32) -> Self {
        Self {
            lo: down_by(self.lo, ulps),
            hi: up_by(self.hi, ulps),
            nan: self.nan,
        }
    }

    /// `aᵖ` for a real `p` by `f64::powf`: defined for `a ≥ 0` (a negative
    /// base is undefined unless `p` is an integer, see [`Interval::powi`]).
    pub fn powf(self, p: f64) -> Self {
        if p == p.trunc() && p.abs() <= f64::from(i32::MAX) {
            // powf of an integer exponent agrees with the exact power.
            return self.powi(p as i32).widen_by(LIBM_ULPS);
        }
        if self.hi < 0.0 {
            return Self::ENTIRE;
        }
        let nan = self.nan || self.lo < 0.0;
        let lo = self.lo.max(0.0);
        let (a, b) = (lo.powf(p), self.hi.powf(p));
        let r = Self::widened(a.min(b), a.max(b), LIBM_ULPS, nan).clamp_below(0.0);
        // IEEE pow(−∞, p) of a non-integer p is +∞ for p > 0 and +0 for p < 0.
        if self.lo == f64::NEG_INFINITY {
            return r.hull(&Self::point(if p > 0.0 { f64::INFINITY } else { 0.0 }));
        }
        r
    }
}

macro_rules! binary_op {
    ($trait:ident, $method:ident, $body:ident) => {
        impl std::ops::$trait for Interval {
            type Output = Interval;
            fn $method(self, b: Interval) -> Interval {
                self.$body(b)
            }
        }
    };
}

binary_op!(Add, add, sum);
binary_op!(Sub, sub, difference);
binary_op!(Mul, mul, product);
binary_op!(Div, div, quotient);

impl std::ops::Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        self.negation()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Unary = fn(f64) -> f64;
    type Binary = fn(f64, f64) -> f64;

    /// Points spread over an interval, its ends included.
    fn samples(i: &Interval) -> Vec<f64> {
        (0..=64)
            .map(|k| (i.lo + (i.hi - i.lo) * k as f64 / 64.0).clamp(i.lo, i.hi))
            .collect()
    }

    fn intervals() -> Vec<Interval> {
        let ends = [-7.3, -2.0, -0.5, 0.0, 0.3, 1.0, 2.5, 11.0];
        let mut out = Vec::new();
        for (i, a) in ends.iter().enumerate() {
            for b in &ends[i..] {
                out.push(Interval::new(*a, *b));
            }
        }
        out
    }

    #[test]
    fn unary_functions_enclose_their_values_on_samples() {
        for i in intervals() {
            let cases: [(Interval, Unary); 8] = [
                (i.sqrt(), f64::sqrt),
                (i.exp(), f64::exp),
                (i.ln(), f64::ln),
                (i.sin(), f64::sin),
                (i.cos(), f64::cos),
                (i.tan(), f64::tan),
                (i.abs(), f64::abs),
                (-i, |x: f64| -x),
            ];
            for (k, (r, f)) in cases.iter().enumerate() {
                for x in samples(&i) {
                    assert!(
                        r.contains(f(x)),
                        "case {k} on {i:?} at {x}: {} not in {r:?}",
                        f(x)
                    );
                }
            }
            for n in [-3, -2, -1, 0, 1, 2, 3, 4, 7] {
                let r = i.powi(n);
                for x in samples(&i) {
                    assert!(r.contains(x.powi(n)), "powi {n} on {i:?} at {x}");
                }
            }
            for p in [0.5, 1.5, -0.5, 2.0, 3.0] {
                let r = i.powf(p);
                for x in samples(&i) {
                    assert!(r.contains(x.powf(p)), "powf {p} on {i:?} at {x}");
                }
            }
        }
    }

    #[test]
    fn binary_operations_enclose_their_values_on_samples() {
        for a in intervals() {
            for b in intervals() {
                let cases: [(Interval, Binary); 7] = [
                    (a + b, |x, y| x + y),
                    (a - b, |x, y| x - y),
                    (a * b, |x, y| x * y),
                    (a / b, |x, y| x / y),
                    (a.min(b), f64::min),
                    (a.max(b), f64::max),
                    (a.atan2(b), f64::atan2),
                ];
                for (k, (r, f)) in cases.iter().enumerate() {
                    for x in samples(&a).iter().step_by(8) {
                        for y in samples(&b).iter().step_by(8) {
                            let v = f(*x, *y);
                            assert!(
                                r.contains(v),
                                "case {k}: {a:?} {b:?} at {x} {y}: {v} not in {r:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn known_ranges_are_tight_and_rounded_outwards() {
        // sin over [0, π] reaches 1 at π/2 and stays above −1e-15.
        let s = Interval::new(0.0, PI).sin();
        assert_eq!(s.hi, 1.0);
        assert!(s.lo < 0.0 && s.lo > -1e-15);
        // cos over [−1, 1] has its maximum 1 inside.
        let c = Interval::new(-1.0, 1.0).cos();
        assert_eq!(c.hi, 1.0);
        assert!((c.lo - 1f64.cos()).abs() < 1e-15 && c.lo < 1f64.cos());
        // 0.1 + 0.2 is not representable: the result straddles the real 0.3.
        let r = Interval::point(0.1) + Interval::point(0.2);
        assert!(r.lo < r.hi && r.lo <= 0.3 && r.hi >= 0.3);
        // x² over [−2, 1] is [0, 4], not [−2, 4].
        let q = Interval::new(-2.0, 1.0).powi(2);
        assert_eq!(q.lo, 0.0);
        assert!(q.hi >= 4.0 && q.hi < 4.0 + 1e-14);
        // Undefined parts are marked.
        assert!(Interval::new(-1.0, 4.0).sqrt().nan);
        assert!(!Interval::new(0.0, 4.0).sqrt().nan);
        assert!((Interval::new(-1.0, 1.0) / Interval::new(-1.0, 1.0)).nan);
        assert!(Interval::new(1.0, 2.0).tan().contains(1e300));
        // An exact sum is not widened: 0 + 0 stays 0.
        assert_eq!(
            Interval::point(0.0) + Interval::point(0.0),
            Interval::point(0.0)
        );
    }
}
