//! Points moving along a [`program::Path`]: moving valley targets and invaders.
//!
//! Three timings (issue 13 §7): constant speed along a `line` or `polyline`; minimum
//! jerk along a polyline (`smooth`), the arc length s(τ) = L (10τ³ − 15τ⁴ + 6τ⁵) of
//! Flash and Hogan's minimum-jerk movement, τ = t/T, which starts and ends at rest with
//! zero acceleration and peaks at 1.875 L/T at τ = ½; and a `spline` through points, the
//! clamped cubic spline of the points against knot times proportional to the chord
//! length between them: C² at every interior knot, at rest at both ends.
//!
//! [`program::Path`]: crate::program::Path

use nalgebra::Vector3;

use crate::program::{Motion, Path};

use super::vector;

/// A path with its timing, ready to be sampled without allocation.
///
/// Lines and polylines are travelled once in `time` seconds (at constant speed, or by
/// minimum jerk) and the point then rests at the end; a spline likewise; a circle is
/// travelled counter-clockwise in the x–y plane once every `time` seconds, starting at
/// `center + (radius, 0, 0)`.
#[derive(Clone, Debug, PartialEq)]
pub struct MovingPoint {
    kind: Kind,
    /// s.
    time: f64,
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    /// Vertices (m, world frame) and the arc length at each, m; `smooth` for
    /// minimum-jerk timing, else constant speed.
    Polyline {
        points: Vec<Vector3<f64>>,
        arc: Vec<f64>,
        smooth: bool,
    },
    /// A clamped cubic spline: on knot interval i, the Hermite cubic from `points[i]`
    /// to `points[i + 1]` with velocities `velocities[i]`, `velocities[i + 1]` (m/s)
    /// over `knots[i]`–`knots[i + 1]` (s).
    Spline {
        points: Vec<Vector3<f64>>,
        velocities: Vec<Vector3<f64>>,
        knots: Vec<f64>,
    },
    Circle {
        center: Vector3<f64>,
        radius: f64,
    },
}

/// The minimum-jerk arc-length fraction s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its derivative
/// ds/dτ = 30τ²(1 − τ)², for τ in [0, 1].
fn minimum_jerk(tau: f64) -> (f64, f64) {
    let tau2 = tau * tau;
    let s = tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
    let one_minus = 1.0 - tau;
    (s, 30.0 * tau2 * one_minus * one_minus)
}

/// The peak of ds/dτ of [`minimum_jerk`], at τ = ½: 30/16.
pub const MINIMUM_JERK_PEAK: f64 = 1.875;

impl MovingPoint {
    /// Builds the sampler for `motion`.
    pub fn new(motion: &Motion) -> Self {
        let points = |points: &[Vec<f64>]| -> Vec<Vector3<f64>> {
            points.iter().map(|p| vector(p)).collect()
        };
        let kind = match &motion.path {
            Path::Line { from, to } => polyline(&[vector(from), vector(to)], false),
            Path::Polyline { points: p } => polyline(&points(p), false),
            Path::MinimumJerk { points: p } => polyline(&points(p), true),
            Path::Spline { points: p } => spline(&points(p), motion.time),
            Path::Circle { center, radius } => Kind::Circle {
                center: vector(center),
                radius: *radius,
            },
        };
        Self {
            kind,
            time: motion.time,
        }
    }

    /// Position (m) and velocity (m/s) at time `t` s after the motion began, world frame.
    pub fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let t = t.max(0.0);
        match &self.kind {
            Kind::Polyline {
                points,
                arc,
                smooth,
            } => {
                let total = *arc.last().unwrap_or(&0.0);
                if points.len() < 2
                    || total <= 0.0
                    || self.time.is_nan()
                    || self.time <= 0.0
                    || t >= self.time
                {
                    let end = points.last().copied().unwrap_or_else(Vector3::zeros);
                    return (end, Vector3::zeros());
                }
                // The arc length travelled and its rate: L t/T and L/T at constant
                // speed, L s(τ) and L s'(τ)/T by minimum jerk.
                let (s, speed) = if *smooth {
                    let (fraction, rate) = minimum_jerk(t / self.time);
                    (total * fraction, total * rate / self.time)
                } else {
                    let speed = total / self.time;
                    (speed * t, speed)
                };
                // The segment holding arc length s (few vertices: a linear scan).
                let mut i = 0;
                while i + 2 < points.len() && arc[i + 1] < s {
                    i += 1;
                }
                let length = arc[i + 1] - arc[i];
                let direction = if length > 0.0 {
                    (points[i + 1] - points[i]) / length
                } else {
                    Vector3::zeros()
                };
                (points[i] + direction * (s - arc[i]), direction * speed)
            }
            Kind::Spline {
                points,
                velocities,
                knots,
            } => {
                let end = *knots.last().unwrap_or(&0.0);
                if points.len() < 2 || t >= end {
                    let last = points.last().copied().unwrap_or_else(Vector3::zeros);
                    return (last, Vector3::zeros());
                }
                let mut i = 0;
                while i + 2 < points.len() && knots[i + 1] <= t {
                    i += 1;
                }
                hermite(
                    [points[i], points[i + 1]],
                    [velocities[i], velocities[i + 1]],
                    knots[i + 1] - knots[i],
                    t - knots[i],
                )
            }
            Kind::Circle { center, radius } => {
                if self.time.is_nan() || self.time <= 0.0 {
                    return (center + Vector3::new(*radius, 0.0, 0.0), Vector3::zeros());
                }
                let omega = std::f64::consts::TAU / self.time;
                let (sin, cos) = (omega * t).sin_cos();
                (
                    center + Vector3::new(radius * cos, radius * sin, 0.0),
                    Vector3::new(-radius * omega * sin, radius * omega * cos, 0.0),
                )
            }
        }
    }
}

impl MovingPoint {
    /// The highest speed the point reaches, m/s: L/T at constant speed, 1.875 L/T by
    /// minimum jerk, 2πr/T around a circle, and for a spline an upper bound of the
    /// largest |v| over its knot intervals, proved, not sampled ([`quartic_peak`]: |v|²
    /// is a quartic on each interval, bounded by its Bernstein coefficients and refined
    /// by subdivision to 1e-12 of its maximum). Infinite for a path that moves in no
    /// time.
    pub fn peak_speed(&self) -> f64 {
        let length = self.length();
        if length == 0.0 {
            return 0.0;
        }
        if self.time.is_nan() || self.time <= 0.0 {
            return f64::INFINITY;
        }
        match &self.kind {
            Kind::Polyline { smooth, .. } => {
                let factor = if *smooth { MINIMUM_JERK_PEAK } else { 1.0 };
                factor * length / self.time
            }
            Kind::Circle { .. } => length / self.time,
            Kind::Spline {
                points,
                velocities,
                knots,
            } => (0..points.len().saturating_sub(1))
                .map(|i| {
                    // The velocity is the quadratic Bézier curve 3 (b_{k+1} − b_k) / h
                    // of the segment's control points ([`bezier`]): v₀,
                    // 3 (p₁ − p₀)/h − v₀ − v₁, v₁, written out so that no difference
                    // of nearly equal positions loses digits.
                    let h = knots[i + 1] - knots[i];
                    let (v0, v1) = (velocities[i], velocities[i + 1]);
                    let c = [v0, (points[i + 1] - points[i]) * (3.0 / h) - v0 - v1, v1];
                    quartic_peak(c).sqrt()
                })
                .fold(0.0, f64::max),
        }
    }

    /// The length of the path, m (a circle's circumference; a spline's polygon of
    /// points, which its curve is no shorter than).
    pub fn length(&self) -> f64 {
        match &self.kind {
            Kind::Polyline { arc, .. } => *arc.last().unwrap_or(&0.0),
            Kind::Circle { radius, .. } => std::f64::consts::TAU * radius.abs(),
            Kind::Spline { points, .. } => points.windows(2).map(|w| (w[1] - w[0]).norm()).sum(),
        }
    }
}

/// Points along the curve of `spline(points)`, `per_interval` to each knot interval and
/// the last point (m): the curve does not depend on the time taken (the knots scale with
/// it), and may bulge beyond the polygon of its points, so analyses that need the
/// places a spline passes read them here.
pub fn spline_curve(points: &[Vec<f64>], per_interval: usize) -> Vec<Vec<f64>> {
    let dimension = points.iter().map(Vec::len).max().unwrap_or(0).min(3);
    let point = MovingPoint::new(&Motion {
        path: Path::Spline {
            points: points.to_vec(),
        },
        time: 1.0,
    });
    let Kind::Spline { knots, .. } = &point.kind else {
        return Vec::new();
    };
    let mut curve = Vec::new();
    for w in knots.windows(2) {
        for k in 0..per_interval.max(1) {
            let t = w[0] + (w[1] - w[0]) * k as f64 / per_interval.max(1) as f64;
            curve.push(point.at(t).0.as_slice()[..dimension].to_vec());
        }
    }
    curve.push(point.at(1.0).0.as_slice()[..dimension].to_vec());
    curve
}

/// The control points of a Hermite segment as a cubic Bézier curve over the
/// segment's parameter s = u/h ∈ [0, 1]: `[p₀, p₀ + h v₀/3, p₁ − h v₁/3, p₁]` (m). The
/// segment lies in their convex hull, and so does every piece of it
/// ([`split_bezier`]).
fn bezier(ends: [Vector3<f64>; 2], slopes: [Vector3<f64>; 2], h: f64) -> [Vector3<f64>; 4] {
    [
        ends[0],
        ends[0] + slopes[0] * (h / 3.0),
        ends[1] - slopes[1] * (h / 3.0),
        ends[1],
    ]
}

/// The two halves of a cubic Bézier curve (de Casteljau at s = ½), each again a
/// cubic Bézier curve over its own [0, 1].
pub fn split_bezier(b: &[Vector3<f64>; 4]) -> ([Vector3<f64>; 4], [Vector3<f64>; 4]) {
    let m01 = (b[0] + b[1]) * 0.5;
    let m12 = (b[1] + b[2]) * 0.5;
    let m23 = (b[2] + b[3]) * 0.5;
    let a = (m01 + m12) * 0.5;
    let c = (m12 + m23) * 0.5;
    let mid = (a + c) * 0.5;
    ([b[0], m01, a, mid], [mid, c, m23, b[3]])
}

/// Every knot interval of the curve of `spline(points)` as a cubic Bézier curve (m,
/// world frame; the curve does not depend on the time taken, since the knots scale
/// with it). The curve lies in the union of the convex hulls of their control points,
/// which is what the compiler's reach and workspace checks enclose it by.
pub fn spline_beziers(points: &[Vec<f64>]) -> Vec<[Vector3<f64>; 4]> {
    let point = MovingPoint::new(&Motion {
        path: Path::Spline {
            points: points.to_vec(),
        },
        time: 1.0,
    });
    let Kind::Spline {
        points,
        velocities,
        knots,
    } = &point.kind
    else {
        return Vec::new();
    };
    (0..points.len().saturating_sub(1))
        .map(|i| {
            bezier(
                [points[i], points[i + 1]],
                [velocities[i], velocities[i + 1]],
                knots[i + 1] - knots[i],
            )
        })
        .collect()
}

/// An upper bound of the largest value over s ∈ [0, 1] of |c(s)|², c the quadratic
/// Bézier curve of control points `c`: |c|² is a quartic whose Bernstein coefficients
/// are `c₀·c₀, c₀·c₁, (c₀·c₂ + 2 c₁·c₁)/3, c₁·c₂, c₂·c₂` (products of Bernstein
/// polynomials, B²ᵢ B²ⱼ = C(2,i) C(2,j)/C(4,i+j) B⁴ᵢ₊ⱼ), and a Bernstein polynomial lies
/// below its largest coefficient. Pieces are split at their middle (de Casteljau)
/// until their bound is within 1e-12 of the best value found at a point, or 4096
/// pieces were examined; the bound is that best value raised by the 1e-12, or the
/// largest bound left if larger, raised again by 1e-12 for the rounding of the
/// coefficients (a few ulps each).
fn quartic_peak(c: [Vector3<f64>; 3]) -> f64 {
    let bound = |c: &[Vector3<f64>; 3]| {
        [
            c[0].dot(&c[0]),
            c[0].dot(&c[1]),
            (c[0].dot(&c[2]) + 2.0 * c[1].dot(&c[1])) / 3.0,
            c[1].dot(&c[2]),
            c[2].dot(&c[2]),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    };
    let value = |c: &[Vector3<f64>; 3]| {
        let mid = (c[0] + c[1] * 2.0 + c[2]) * 0.25;
        c[0].norm_squared()
            .max(c[2].norm_squared())
            .max(mid.norm_squared())
    };
    let mut best = value(&c);
    let mut pending = vec![c];
    let mut left: f64 = 0.0;
    let mut examined = 0;
    while let Some(piece) = pending.pop() {
        let upper = bound(&piece);
        if upper <= best * (1.0 + 1e-12) {
            continue;
        }
        examined += 1;
        if examined > 4096 || !upper.is_finite() {
            left = left.max(upper);
            continue;
        }
        let m01 = (piece[0] + piece[1]) * 0.5;
        let m12 = (piece[1] + piece[2]) * 0.5;
        let mid = (m01 + m12) * 0.5;
        let halves = [[piece[0], m01, mid], [mid, m12, piece[2]]];
        for h in halves {
            best = best.max(value(&h));
            pending.push(h);
        }
    }
    (best * (1.0 + 1e-12)).max(left) * (1.0 + 1e-12)
}

/// The cubic Hermite segment from `ends[0]` to `ends[1]` with velocities `slopes` (m/s)
/// over `h` s, at `u` s into it: position (m) and velocity (m/s).
fn hermite(
    ends: [Vector3<f64>; 2],
    slopes: [Vector3<f64>; 2],
    h: f64,
    u: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let s = u / h;
    let (s2, s3) = (s * s, s * s * s);
    let position = ends[0] * (2.0 * s3 - 3.0 * s2 + 1.0)
        + slopes[0] * (h * (s3 - 2.0 * s2 + s))
        + ends[1] * (-2.0 * s3 + 3.0 * s2)
        + slopes[1] * (h * (s3 - s2));
    let velocity = (ends[0] - ends[1]) * ((6.0 * s2 - 6.0 * s) / h)
        + slopes[0] * (3.0 * s2 - 4.0 * s + 1.0)
        + slopes[1] * (3.0 * s2 - 2.0 * s);
    (position, velocity)
}

/// The clamped cubic spline through `points` over `time` s: knot times proportional to
/// the chord length between successive points (so the point does not rush through
/// short spans and crawl along long ones), zero velocity at both ends, and at each
/// interior knot the velocity that makes the acceleration continuous (C²): de Boor's
/// tridiagonal system
/// `h_i v_{i−1} + 2 (h_{i−1} + h_i) v_i + h_{i−1} v_{i+1}
///  = 3 (h_i (p_i − p_{i−1}) / h_{i−1} + h_{i−1} (p_{i+1} − p_i) / h_i)`,
/// strictly diagonally dominant, solved by the Thomas algorithm. Repeated successive
/// points are one point; a spline of fewer than two distinct points, or of no time,
/// rests at its last point.
fn spline(points: &[Vector3<f64>], time: f64) -> Kind {
    let mut distinct: Vec<Vector3<f64>> = Vec::with_capacity(points.len());
    for p in points {
        if distinct.last() != Some(p) {
            distinct.push(*p);
        }
    }
    let chords: Vec<f64> = distinct.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let total: f64 = chords.iter().sum();
    let n = distinct.len();
    if n < 2 || !(total > 0.0 && total.is_finite() && time > 0.0 && time.is_finite()) {
        return Kind::Spline {
            points: distinct.last().copied().into_iter().collect(),
            velocities: vec![Vector3::zeros(); n.min(1)],
            knots: vec![0.0; n.min(1)],
        };
    }
    let mut knots = Vec::with_capacity(n);
    let mut travelled = 0.0;
    knots.push(0.0);
    for c in &chords {
        travelled += c;
        knots.push(time * travelled / total);
    }
    let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
    // Unknowns v_1 … v_{n−2}; v_0 = v_{n−1} = 0 (clamped at rest).
    let mut velocities = vec![Vector3::zeros(); n];
    let inner = n - 2;
    if inner > 0 {
        let mut diagonal = vec![0.0; inner];
        let mut upper = vec![0.0; inner];
        let mut rhs = vec![Vector3::zeros(); inner];
        for k in 0..inner {
            let i = k + 1;
            diagonal[k] = 2.0 * (h[i - 1] + h[i]);
            upper[k] = h[i - 1];
            rhs[k] = (distinct[i] - distinct[i - 1]) * (3.0 * h[i] / h[i - 1])
                + (distinct[i + 1] - distinct[i]) * (3.0 * h[i - 1] / h[i]);
        }
        // Forward sweep: the lower coefficient of row k is h[k + 1].
        for k in 1..inner {
            let factor = h[k + 1] / diagonal[k - 1];
            diagonal[k] -= factor * upper[k - 1];
            let previous = rhs[k - 1];
            rhs[k] -= previous * factor;
        }
        // Back substitution.
        let mut next = Vector3::zeros();
        for k in (0..inner).rev() {
            let v = (rhs[k] - next * upper[k]) / diagonal[k];
            velocities[k + 1] = v;
            next = v;
        }
    }
    Kind::Spline {
        points: distinct,
        velocities,
        knots,
    }
}

fn polyline(points: &[Vector3<f64>], smooth: bool) -> Kind {
    let mut arc = Vec::with_capacity(points.len());
    let mut length = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            length += (p - points[i - 1]).norm();
        }
        arc.push(length);
    }
    Kind::Polyline {
        points: points.to_vec(),
        arc,
        smooth,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_is_travelled_at_constant_speed_then_rests() {
        let m = MovingPoint::new(&Motion {
            path: Path::Polyline {
                points: vec![vec![0.0, 0.0], vec![3.0, 0.0], vec![3.0, 4.0]],
            },
            time: 7.0,
        });
        let (p, v) = m.at(5.0);
        assert!((p - Vector3::new(3.0, 2.0, 0.0)).norm() < 1e-12);
        assert!((v - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        let (p, v) = m.at(9.0);
        assert_eq!(p, Vector3::new(3.0, 4.0, 0.0));
        assert_eq!(v, Vector3::zeros());
    }

    #[test]
    fn circle_velocity_is_the_derivative_of_position() {
        let m = MovingPoint::new(&Motion {
            path: Path::Circle {
                center: vec![0.4, 0.3],
                radius: 0.1,
            },
            time: 4.0,
        });
        let h = 1e-6;
        let (p, v) = m.at(1.3);
        let fd = (m.at(1.3 + h).0 - m.at(1.3 - h).0) / (2.0 * h);
        assert!((v - fd).norm() < 1e-8);
        assert!(((p - Vector3::new(0.4, 0.3, 0.0)).norm() - 0.1).abs() < 1e-12);
    }

    fn moving(path: Path, time: f64) -> MovingPoint {
        MovingPoint::new(&Motion { path, time })
    }

    /// Minimum jerk along a line against its closed form: s(τ) = L (10τ³ − 15τ⁴ + 6τ⁵),
    /// ṡ = (L/T) 30τ²(1 − τ)², at rest at both ends, peak 1.875 L/T at τ = ½.
    #[test]
    fn minimum_jerk_follows_its_closed_form_along_a_line() {
        let (length, time) = (0.5, 2.0);
        let m = moving(
            Path::MinimumJerk {
                points: vec![vec![0.1, 0.2], vec![0.4, 0.6]],
            },
            time,
        );
        let direction = Vector3::new(0.6, 0.8, 0.0);
        for k in 0..=20 {
            let tau = k as f64 / 20.0;
            let (p, v) = m.at(tau * time);
            let s = length * (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5));
            let speed = length / time * 30.0 * tau * tau * (1.0 - tau).powi(2);
            assert!((p - (Vector3::new(0.1, 0.2, 0.0) + direction * s)).norm() < 1e-12);
            assert!((v - direction * speed).norm() < 1e-12, "τ = {tau}");
        }
        assert_eq!(m.at(0.0).1, Vector3::zeros());
        assert_eq!(m.at(time).1, Vector3::zeros());
        let (_, v_mid) = m.at(time / 2.0);
        assert!((v_mid.norm() - 1.875 * length / time).abs() < 1e-12);
        assert!((m.peak_speed() - 1.875 * length / time).abs() < 1e-15);
        // And the velocity is the derivative of the position.
        let h = 1e-6;
        let fd = (m.at(0.7 + h).0 - m.at(0.7 - h).0) / (2.0 * h);
        assert!((m.at(0.7).1 - fd).norm() < 1e-8);
    }

    /// Along a polyline the minimum-jerk arc length is measured along the whole path:
    /// at τ = ½ the point is halfway along it, whichever segment that falls in.
    #[test]
    fn minimum_jerk_along_a_polyline_is_measured_along_the_whole_path() {
        let m = moving(
            Path::MinimumJerk {
                points: vec![vec![0.0, 0.0], vec![3.0, 0.0], vec![3.0, 4.0]],
            },
            7.0,
        );
        let (p, v) = m.at(3.5);
        assert!((p - Vector3::new(3.0, 0.5, 0.0)).norm() < 1e-12);
        assert!((v - Vector3::new(0.0, 1.875 * 7.0 / 7.0, 0.0)).norm() < 1e-12);
        assert!((m.peak_speed() - 1.875).abs() < 1e-15);
        assert_eq!(m.at(9.0), (Vector3::new(3.0, 4.0, 0.0), Vector3::zeros()));
    }

    /// A spline of two points is the clamped cubic a + (b − a)(3τ² − 2τ³), peak speed
    /// 1.5 L/T at τ = ½.
    #[test]
    fn a_two_point_spline_is_the_clamped_cubic() {
        let m = moving(
            Path::Spline {
                points: vec![vec![0.0, 0.0], vec![0.3, 0.4]],
            },
            2.0,
        );
        for k in 0..=10 {
            let tau = k as f64 / 10.0;
            let (p, v) = m.at(tau * 2.0);
            let along = 3.0 * tau * tau - 2.0 * tau.powi(3);
            let rate = (6.0 * tau - 6.0 * tau * tau) / 2.0;
            assert!((p - Vector3::new(0.3, 0.4, 0.0) * along).norm() < 1e-12);
            assert!((v - Vector3::new(0.3, 0.4, 0.0) * rate).norm() < 1e-12);
        }
        assert!((m.peak_speed() - 1.5 * 0.5 / 2.0).abs() < 1e-12);
    }

    /// Three equally spaced collinear points at knots 0, T/2, T: the interior velocity
    /// solves 4h v₁ = 3 (d + d), so v₁ = 1.5 d/h = 1.5 L/T, and on each interval the
    /// speed d/h (3s − 1.5s²) rises to it: the peak is 1.5 L/T, at the middle knot.
    #[test]
    fn a_spline_through_three_collinear_points_peaks_at_the_middle_knot() {
        let m = moving(
            Path::Spline {
                points: vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![2.0, 0.0]],
            },
            4.0,
        );
        let (p, v) = m.at(2.0);
        assert!((p - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((v - Vector3::new(1.5 * 2.0 / 4.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((m.peak_speed() - 0.75).abs() < 1e-12);
    }

    /// A spline through uneven points passes through each at its chord-length knot
    /// time, starts and ends at rest, has a continuous velocity and acceleration at
    /// every interior knot (finite differences from both sides), and no sample of its
    /// speed exceeds the peak it reports.
    #[test]
    fn a_spline_interpolates_its_points_and_is_c2_at_its_knots() {
        let points = [
            vec![0.0, 0.0],
            vec![0.1, 0.3],
            vec![0.5, 0.35],
            vec![0.55, -0.1],
            vec![0.9, 0.0],
        ];
        let time = 3.0;
        let m = moving(
            Path::Spline {
                points: points.to_vec(),
            },
            time,
        );
        let p = |i: usize| Vector3::new(points[i][0], points[i][1], 0.0);
        let chords: Vec<f64> = (0..4).map(|i| (p(i + 1) - p(i)).norm()).collect();
        let total: f64 = chords.iter().sum();
        let mut knot = 0.0;
        for (i, chord) in chords.iter().enumerate() {
            assert!((m.at(knot).0 - p(i)).norm() < 1e-12, "point {i}");
            knot += time * chord / total;
        }
        assert!((m.at(knot).0 - p(4)).norm() < 1e-12, "the last point");
        assert!(m.at(0.0).1.norm() < 1e-15 && m.at(time).1.norm() < 1e-15);
        let h = 1e-5;
        let mut knot = 0.0;
        for c in &chords[..3] {
            knot += time * c / total;
            let (before, after) = (m.at(knot - h), m.at(knot + h));
            assert!((before.1 - after.1).norm() < 1e-3, "velocity at {knot}");
            // Acceleration from each side by one-sided differences of the velocity.
            let a_before = (m.at(knot - h).1 - m.at(knot - 2.0 * h).1) / h;
            let a_after = (m.at(knot + 2.0 * h).1 - m.at(knot + h).1) / h;
            assert!(
                (a_before - a_after).norm() < 1e-2 * (1.0 + a_before.norm()),
                "acceleration at {knot}"
            );
        }
        let peak = m.peak_speed();
        let sampled = (0..=30_000)
            .map(|k| m.at(time * k as f64 / 30_000.0).1.norm())
            .fold(0.0, f64::max);
        assert!(sampled <= peak * (1.0 + 1e-12), "{sampled} > {peak}");
        assert!(peak <= sampled * (1.0 + 1e-6), "{peak} ≫ {sampled}");
    }

    /// The Bézier pieces are the curve: evaluated by Bernstein polynomials (and each
    /// half of a split piece over its own [0, 1]) they give the sampler's positions,
    /// and no position leaves the box of their control points.
    #[test]
    fn spline_beziers_are_the_curve_and_enclose_it() {
        let points = vec![
            vec![0.0, 0.0],
            vec![0.1, 0.3],
            vec![0.5, 0.35],
            vec![0.55, -0.1],
        ];
        let m = moving(
            Path::Spline {
                points: points.clone(),
            },
            1.0,
        );
        let Kind::Spline { knots, .. } = &m.kind else {
            panic!("a spline")
        };
        let knots = knots.clone();
        let bernstein = |b: &[Vector3<f64>; 4], s: f64| {
            let r = 1.0 - s;
            b[0] * (r * r * r)
                + b[1] * (3.0 * r * r * s)
                + b[2] * (3.0 * r * s * s)
                + b[3] * (s * s * s)
        };
        for (i, b) in spline_beziers(&points).iter().enumerate() {
            let (left, right) = split_bezier(b);
            let (lo, hi) = b.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(lo, hi), q| (lo.inf(q), hi.sup(q)),
            );
            for k in 0..=100 {
                let s = k as f64 / 100.0;
                let t = knots[i] + s * (knots[i + 1] - knots[i]);
                let at = m.at(t).0;
                assert!((bernstein(b, s) - at).norm() < 1e-12, "piece {i} at {s}");
                let half = if s <= 0.5 {
                    bernstein(&left, 2.0 * s)
                } else {
                    bernstein(&right, 2.0 * s - 1.0)
                };
                assert!((half - at).norm() < 1e-12, "halves of piece {i} at {s}");
                assert!((0..3).all(|j| at[j] >= lo[j] - 1e-15 && at[j] <= hi[j] + 1e-15));
            }
        }
    }

    /// Degenerate paths rest and report no speed, or an infinite one for no time.
    #[test]
    fn degenerate_splines_rest() {
        let m = moving(
            Path::Spline {
                points: vec![vec![0.2, 0.1], vec![0.2, 0.1]],
            },
            1.0,
        );
        assert_eq!(m.at(0.5), (Vector3::new(0.2, 0.1, 0.0), Vector3::zeros()));
        assert_eq!(m.peak_speed(), 0.0);
        let quick = moving(
            Path::MinimumJerk {
                points: vec![vec![0.0, 0.0], vec![0.1, 0.0]],
            },
            0.0,
        );
        assert_eq!(quick.peak_speed(), f64::INFINITY);
    }
}
