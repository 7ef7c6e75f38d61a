//! A constant bias force: an active source.

use nalgebra::Vector3;

use super::{FieldState, vector};

/// `F = F_b`, constant, N, world frame. Its potential is `−F_b · x` (J), so
/// the energy column stays a true energy, but the compiler lists it as an active
/// source: it can feed energy without bound along an unconstrained direction.
#[derive(Clone, Debug, PartialEq)]
pub struct Bias {
    pub force: Vector3<f64>,
}

impl Bias {
    /// Builds the bias from the program's vector.
    pub fn new(force: &[f64]) -> Self {
        Self {
            force: vector(force),
        }
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, _s: &FieldState) -> Vector3<f64> {
        self.force
    }

    /// `−F_b · x`, J.
    pub fn potential(&self, s: &FieldState) -> f64 {
        -self.force.dot(&s.x)
    }
}
