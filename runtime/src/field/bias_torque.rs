//! A constant bias torque: an active source on the end-point's orientation, as
//! [`super::Bias`] is on its position.

use nalgebra::Vector3;

use super::RotationState;

/// `τ = τ_b`, constant, N·m, **world axes** (a planar task's about z alone).
///
/// Unlike a bias force it has no potential: a constant torque does the work `τ_b · ∫ ω dt`,
/// which on SO(3) depends on the path and not only on the orientation reached (turns
/// do not commute), and even about one axis grows without end as the end-point spins.
/// So it stores nothing (its potential is zero), and the compiler and the run summary
/// list it as an active source whose energy is not bounded.
#[derive(Clone, Debug, PartialEq)]
pub struct BiasTorque {
    pub torque: Vector3<f64>,
}

impl BiasTorque {
    /// Builds the bias from the program's vector: three components (world axes), or
    /// one (about z) for a planar task.
    pub fn new(torque: &[f64]) -> Self {
        let torque = match torque {
            [z] => Vector3::new(0.0, 0.0, *z),
            _ => super::vector(torque),
        };
        Self { torque }
    }

    /// Torque on the end-point, N·m, world axes.
    pub fn torque(&self, _s: &RotationState) -> Vector3<f64> {
        self.torque
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One component is the turn about z of a planar task; three are world axes.
    #[test]
    fn one_component_is_about_z() {
        assert_eq!(BiasTorque::new(&[0.3]).torque, Vector3::new(0.0, 0.0, 0.3));
        assert_eq!(
            BiasTorque::new(&[0.1, -0.2, 0.3]).torque,
            Vector3::new(0.1, -0.2, 0.3)
        );
    }
}
