//! The linear damper: dissipation F = D (v₀ − v) (eq. 8, the D term).

use nalgebra::{Matrix3, Vector3};

use super::{FieldState, matrix, vector};

/// `F = D (v₀ − v)`, D symmetric positive semidefinite.
#[derive(Clone, Debug, PartialEq)]
pub struct Damper {
    /// D, N·s/m, world axes.
    pub damping: Matrix3<f64>,
    /// v₀, m/s, world frame.
    pub reference: Vector3<f64>,
}

impl Damper {
    /// Builds the damper from the program's fields.
    pub fn new(damping: &[Vec<f64>], reference: &[f64]) -> Self {
        Self {
            damping: matrix(damping),
            reference: vector(reference),
        }
    }

    /// Whether v₀ ≠ 0: a damper dragging towards a moving reference can do work.
    pub fn is_active(&self) -> bool {
        self.reference != Vector3::zeros()
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        self.damping * (self.reference - s.v)
    }
}
