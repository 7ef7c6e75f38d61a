//! The valley: an attractive elastic field with its bottom at a (possibly moving) target.

use nalgebra::{Matrix3, Vector3};

use super::{FieldState, MovingPoint, matrix, vector};
use crate::program::Target;

/// Where the valley's bottom is.
#[derive(Clone, Debug, PartialEq)]
pub enum ValleyTarget {
    /// A fixed point, m, world frame.
    Fixed(Vector3<f64>),
    /// Successive targets along a path, timed from the start of the phase: a
    /// time-varying potential (the paper's "successive target locations").
    Moving(MovingPoint),
}

/// `F = −K e − D ė` with `e = x − x₀(t)` (eq. 8 with E and D linear), optionally
/// force-bounded.
///
/// A bounded valley stays an elastic field (eq. 8: a force that is minus the
/// gradient of a potential, so it cannot generate energy). With the quadratic
/// energy `U = ½ eᵀ K e`, its potential is `P = h(U)`, where `h(U) = U` up to the
/// knee `U₀ = bound² / (2 λ)` (λ the largest eigenvalue of K) and
/// `h(U) = 2 √(U₀ U) − U₀` beyond. The force is `−∇P = −h'(U) K e` with
/// `h'(U) = min(1, √(U₀ / U))`, and since `|K e|² = eᵀ K² e ≤ 2 λ U`, its magnitude
/// never exceeds `bound`. For an isotropic K this is exactly "linear until
/// `|K e| = bound`, then magnitude `bound`" with the potential `b |e| − b²/2k`;
/// for an anisotropic K the saturation follows the energy's level sets, so the
/// force in a soft direction saturates below `bound` (scaling `−K e` to length
/// `bound` direction by direction would not be a gradient, and would inject
/// energy around a closed path).
#[derive(Clone, Debug, PartialEq)]
pub struct Valley {
    /// The bottom x₀(t).
    pub target: ValleyTarget,
    /// K, N/m, world axes (zero rows and columns on unused axes).
    pub stiffness: Matrix3<f64>,
    /// D, N·s/m, world axes.
    pub damping: Matrix3<f64>,
    /// N; `None` for a linear valley.
    pub bound: Option<f64>,
    /// The knee `U₀ = bound² / (2 λmax(K))`, J, for a bounded valley: the energy
    /// `½ eᵀ K e` beyond which the force saturates. Infinite when K is zero.
    knee: Option<f64>,
}

impl Valley {
    /// Builds the valley from the program's fields.
    pub fn new(
        target: &Target,
        stiffness: &[Vec<f64>],
        damping: Option<&[Vec<f64>]>,
        bound: Option<f64>,
    ) -> Self {
        Self {
            target: match target {
                Target::Fixed(x) => ValleyTarget::Fixed(vector(x)),
                Target::Moving(motion) => ValleyTarget::Moving(MovingPoint::new(motion)),
            },
            stiffness: matrix(stiffness),
            damping: damping.map(matrix).unwrap_or_else(Matrix3::zeros),
            bound,
            knee: bound.map(|b| knee_energy(&matrix(stiffness), b)),
        }
    }

    /// The target position (m) and velocity (m/s) at phase time `t` s.
    pub fn target_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        match &self.target {
            ValleyTarget::Fixed(x) => (*x, Vector3::zeros()),
            ValleyTarget::Moving(m) => m.at(t),
        }
    }

    /// Whether the target moves (an active source: a moving potential can do work).
    pub fn is_moving(&self) -> bool {
        matches!(self.target, ValleyTarget::Moving(_))
    }

    /// The elastic force (N) and potential (J) for the error `e = x − x₀` (m).
    fn elastic(&self, error: &Vector3<f64>) -> (Vector3<f64>, f64) {
        let ke = self.stiffness * error;
        let energy = 0.5 * error.dot(&ke); // U = ½ eᵀ K e
        match self.knee {
            Some(knee) if energy > knee => {
                let slope = (knee / energy).sqrt(); // h'(U)
                (-ke * slope, bounded_energy(knee, energy))
            }
            _ => (-ke, energy),
        }
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        self.force_and_potential(s).0
    }

    /// Elastic potential, J: `½ eᵀ K e` for a linear valley, `h(½ eᵀ K e)` for a
    /// bounded one (see [`Valley`]).
    pub fn potential(&self, s: &FieldState) -> f64 {
        let (x0, _) = self.target_at(s.phase_time);
        self.elastic(&(s.x - x0)).1
    }

    /// Force (N, world frame) and potential (J), the target and `K e` formed once.
    pub fn force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        let (x0, v0) = self.target_at(s.phase_time);
        let (elastic, potential) = self.elastic(&(s.x - x0));
        (elastic - self.damping * (s.v - v0), potential)
    }
}

/// A bounded valley's potential h(U), J, for the linear valley's U (J) and the
/// knee U₀ (J): U up to the knee, 2 √(U₀ U) − U₀ beyond it (see [`Valley`]).
/// h is increasing, continuous with its slope at the knee, and its force
/// |∇h| = h'(U) |K e| never exceeds the bound. Everything that reasons about a
/// bounded valley's energy (the compiler's speed bound) uses this one map.
pub fn bounded_energy(knee: f64, energy: f64) -> f64 {
    if energy <= knee {
        energy
    } else {
        2.0 * (knee * energy).sqrt() - knee
    }
}

/// The inverse of [`bounded_energy`]: the linear valley's U (J) at which the
/// bounded valley's potential is `value` (J).
pub fn unbounded_energy(knee: f64, value: f64) -> f64 {
    if value <= knee {
        value
    } else {
        (value + knee) * (value + knee) / (4.0 * knee)
    }
}

/// The knee energy `U₀ = bound² / (2 λmax(K))`, J (infinite for a zero K: the
/// field is then zero and never saturates).
fn knee_energy(stiffness: &Matrix3<f64>, bound: f64) -> f64 {
    let symmetric = 0.5 * (stiffness + stiffness.transpose());
    let largest = symmetric.symmetric_eigenvalues().max();
    if largest > 0.0 {
        bound * bound / (2.0 * largest)
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(x: Vector3<f64>) -> FieldState<'static> {
        FieldState {
            phase_time: 0.0,
            x,
            v: Vector3::zeros(),
            invaders: &[],
        }
    }

    /// h and its inverse: h(U) = U up to the knee, h(U₀) = U₀ with slope 1 there
    /// (continuous force), h(4 U₀) = 3 U₀ (2·√(U₀·4U₀) − U₀), and the inverse
    /// undoes h on both sides of the knee.
    #[test]
    fn the_bounded_energy_map_and_its_inverse() {
        let knee = 0.3;
        assert_eq!(bounded_energy(knee, 0.1), 0.1);
        assert_eq!(bounded_energy(knee, knee), knee);
        assert!((bounded_energy(knee, 4.0 * knee) - 3.0 * knee).abs() < 1e-15);
        let h = 1e-7;
        let slope = (bounded_energy(knee, knee + h) - bounded_energy(knee, knee)) / h;
        assert!((slope - 1.0).abs() < 1e-6, "{slope}");
        for u in [0.01, 0.2, 0.3, 0.5, 7.0, 1e4] {
            let back = unbounded_energy(knee, bounded_energy(knee, u));
            assert!((back - u).abs() <= 1e-12 * u, "{u} → {back}");
        }
    }

    #[test]
    fn bounded_force_is_minus_the_gradient_of_the_potential() {
        let k = vec![vec![100.0, 0.0], vec![0.0, 100.0]];
        let valley = Valley::new(&Target::Fixed(vec![0.1, 0.2]), &k, None, Some(5.0));
        let h = 1e-7;
        for x in [
            Vector3::new(0.12, 0.21, 0.0),
            Vector3::new(0.4, -0.3, 0.0),
            Vector3::new(-1.0, 2.0, 0.0),
        ] {
            let f = valley.force(&state(x));
            for axis in 0..2 {
                let mut dx = Vector3::zeros();
                dx[axis] = h;
                let g = (valley.potential(&state(x + dx)) - valley.potential(&state(x - dx)))
                    / (2.0 * h);
                assert!((f[axis] + g).abs() < 1e-6, "axis {axis} at {x:?}");
            }
            assert!(f.norm() <= 5.0 + 1e-12);
        }
    }

    /// The anisotropic valley of a failing passivity case (k = 548.8 and 50 N/m,
    /// bound 2 N, axes turned by 0.4356 rad): its force must still be minus the
    /// gradient of its potential, and bounded.
    fn anisotropic() -> Valley {
        let (c, s) = (0.4356_f64.cos(), 0.4356_f64.sin());
        let (k1, k2) = (548.8, 50.0);
        let k = vec![
            vec![k1 * c * c + k2 * s * s, (k1 - k2) * c * s],
            vec![(k1 - k2) * c * s, k1 * s * s + k2 * c * c],
        ];
        Valley::new(&Target::Fixed(vec![0.3, 0.1]), &k, None, Some(2.0))
    }

    #[test]
    fn anisotropic_bounded_force_is_minus_the_gradient_and_bounded() {
        let valley = anisotropic();
        let h = 1e-7;
        for i in 0..40 {
            let a = f64::from(i) * 0.7;
            let r = 0.001 + 0.02 * f64::from(i);
            let x = Vector3::new(0.3 + r * a.cos(), 0.1 + r * a.sin(), 0.0);
            let f = valley.force(&state(x));
            for axis in 0..2 {
                let mut dx = Vector3::zeros();
                dx[axis] = h;
                let g = (valley.potential(&state(x + dx)) - valley.potential(&state(x - dx)))
                    / (2.0 * h);
                assert!(
                    (f[axis] + g).abs() < 1e-5,
                    "axis {axis} at {x:?}: {f:?} vs {g}"
                );
            }
            assert!(
                f.norm() <= 2.0 * (1.0 + 1e-12),
                "|F| = {} at {x:?}",
                f.norm()
            );
        }
    }

    /// An elastic field does no net work around a closed path (eq. 8): the work
    /// around a circle through the saturated region, by the midpoint rule on
    /// 20 000 segments, vanishes to the rule's accuracy. (Scaling `−K e` to length
    /// `bound` direction by direction, the field this replaced, does 0.017 J of work
    /// on this loop.)
    #[test]
    fn anisotropic_bounded_valley_does_no_work_around_a_loop() {
        let valley = anisotropic();
        let centre = Vector3::new(0.35, 0.05, 0.0);
        let radius = 0.12;
        let segments = 20_000;
        let point = |i: usize| {
            let a = std::f64::consts::TAU * i as f64 / segments as f64;
            centre + radius * Vector3::new(a.cos(), a.sin(), 0.0)
        };
        let mut work = 0.0;
        let mut magnitude = 0.0;
        for i in 0..segments {
            let (a, b) = (point(i), point(i + 1));
            let f = valley.force(&state(0.5 * (a + b)));
            work += f.dot(&(b - a));
            magnitude += f.norm() * (b - a).norm();
        }
        assert!(magnitude > 0.5, "the loop crosses the field: {magnitude} J");
        assert!(work.abs() < 1e-6, "work around the loop {work} J");
    }
}
