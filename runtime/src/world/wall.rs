//! Walls: stiff spring–damper contacts on the end-point, active only when penetrating.

use nalgebra::Vector3;

use crate::field::vector;
use crate::program::Wall as WallSpec;

/// A plane with unit normal n (out of the wall, into free space) through p. With
/// penetration `δ = −n · (x − p) > 0` the wall pushes with `F = (k δ − c n·v)⁺ n`:
/// a spring–damper that can push but never pull (the force is clipped at zero, so
/// the contact releases cleanly). Its stored energy is `½ k δ²`.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    pub name: String,
    /// Unit normal, world frame.
    pub normal: Vector3<f64>,
    /// A point of the plane, m.
    pub through: Vector3<f64>,
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
}

impl Wall {
    /// Builds the wall from the program's description, normalising the normal.
    pub fn new(spec: &WallSpec) -> Self {
        Self {
            name: spec.name.clone(),
            normal: vector(&spec.normal)
                .try_normalize(0.0)
                .unwrap_or_else(Vector3::zeros),
            through: vector(&spec.through),
            stiffness: spec.stiffness,
            damping: spec.damping,
        }
    }

    /// Penetration depth δ, m (negative when clear of the wall).
    pub fn penetration(&self, x: &Vector3<f64>) -> f64 {
        -self.normal.dot(&(x - self.through))
    }

    /// Contact force on the end-point at position `x` (m) and velocity `v` (m/s), N.
    pub fn force(&self, x: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let depth = self.penetration(x);
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        let push = self.stiffness * depth - self.damping * self.normal.dot(v);
        self.normal * push.max(0.0)
    }

    /// Stored elastic energy, J.
    pub fn potential(&self, x: &Vector3<f64>) -> f64 {
        let depth = self.penetration(x);
        if depth <= 0.0 {
            0.0
        } else {
            0.5 * self.stiffness * depth * depth
        }
    }
}
