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
/// force-bounded: the elastic part is `−K e` while `|K e| ≤ bound` and has
/// magnitude `bound` in the direction of `−K e` beyond.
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

    /// The elastic force only, N, for the error `e = x − x₀` (m).
    fn elastic(&self, error: &Vector3<f64>) -> Vector3<f64> {
        let linear = -(self.stiffness * error);
        match self.bound {
            Some(bound) => {
                let magnitude = linear.norm();
                if magnitude > bound {
                    linear * (bound / magnitude)
                } else {
                    linear
                }
            }
            None => linear,
        }
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        let (x0, v0) = self.target_at(s.phase_time);
        self.elastic(&(s.x - x0)) - self.damping * (s.v - v0)
    }

    /// Elastic potential, J: `½ eᵀ K e` for a linear valley. For a bounded valley
    /// it is the work against the force along the straight ray from the target,
    /// which is `½ eᵀ K e` inside the bound and grows linearly beyond it (for an
    /// isotropic K, exactly `b |e| − b²/2k`, the potential whose gradient is the force).
    pub fn potential(&self, s: &FieldState) -> f64 {
        let (x0, _) = self.target_at(s.phase_time);
        let e = s.x - x0;
        Self::potential_of(&e, &(self.stiffness * e), self.bound)
    }

    /// The potential for the error `e` with `K e` already formed.
    fn potential_of(e: &Vector3<f64>, ke: &Vector3<f64>, bound: Option<f64>) -> f64 {
        let along = e.dot(ke); // eᵀ K e
        let quadratic = 0.5 * along;
        let Some(bound) = bound else {
            return quadratic;
        };
        let ke = ke.norm();
        if ke <= bound || ke == 0.0 {
            return quadratic;
        }
        // Along the ray e(σ) = σ e, σ ∈ [0, 1], the force is linear until σ* = b / |K e|.
        let knee = bound / ke;
        0.5 * along * knee * knee + bound * (along / ke) * (1.0 - knee)
    }

    /// Force (N, world frame) and potential (J), the target and `K e` formed once.
    pub fn force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        let (x0, v0) = self.target_at(s.phase_time);
        let e = s.x - x0;
        let ke = self.stiffness * e;
        let linear = -ke;
        let elastic = match self.bound {
            Some(bound) => {
                let magnitude = linear.norm();
                if magnitude > bound {
                    linear * (bound / magnitude)
                } else {
                    linear
                }
            }
            None => linear,
        };
        (
            elastic - self.damping * (s.v - v0),
            Self::potential_of(&e, &ke, self.bound),
        )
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
}
