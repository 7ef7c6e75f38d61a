//! The rotational damper: dissipation on the end-point's spin, τ = −D ω (eq. 8's D
//! term applied to rotation, as [`super::Damper`] is for translation).

use nalgebra::{Matrix3, Vector3};

use super::RotationState;

/// `τ = −D ω` (N·m, **world axes**), with ω the end-point's angular velocity (rad/s,
/// world axes) and D (N·m·s/rad, world axes) symmetric positive semidefinite, so the
/// power `τ · ω = −ωᵀ D ω` is never positive: it only dissipates. A planar arm's D is
/// about z alone (its end angle φ is its one rotational coordinate).
#[derive(Clone, Debug, PartialEq)]
pub struct RotationalDamper {
    /// D, N·m·s/rad, world axes.
    pub damping: Matrix3<f64>,
}

impl RotationalDamper {
    /// Builds the damper from the program's matrix by rows: 3 × 3 in world axes, or
    /// 1 × 1 (about z) for a planar task.
    pub fn new(damping: &[Vec<f64>]) -> Self {
        Self {
            damping: super::orientation::rotational_matrix(damping),
        }
    }

    /// Torque on the end-point, N·m, world axes.
    pub fn torque(&self, s: &RotationState) -> Vector3<f64> {
        -(self.damping * s.omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn spinning(omega: Vector3<f64>) -> RotationState {
        RotationState {
            phase_time: 0.0,
            orientation: UnitQuaternion::identity(),
            omega,
        }
    }

    /// The planar 1 × 1 damper acts about z only: τ = (0, 0, −b ω_z) whatever the other
    /// components of ω; a 3 × 3 one is −D ω, and its power −ωᵀ D ω is never positive.
    #[test]
    fn the_torque_opposes_the_spin() {
        let planar = RotationalDamper::new(&[vec![0.5]]);
        let tau = planar.torque(&spinning(Vector3::new(3.0, -2.0, 4.0)));
        assert_eq!(tau, Vector3::new(0.0, 0.0, -2.0));
        let d = vec![
            vec![2.0, 0.5, 0.0],
            vec![0.5, 1.0, 0.25],
            vec![0.0, 0.25, 3.0],
        ];
        let spatial = RotationalDamper::new(&d);
        for omega in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-0.3, 0.7, 0.2),
            Vector3::new(0.0, -1.0, 5.0),
        ] {
            let tau = spatial.torque(&spinning(omega));
            let expected =
                Vector3::from_fn(|i, _| -(0..3).map(|j| d[i][j] * omega[j]).sum::<f64>());
            assert!((tau - expected).norm() < 1e-15);
            assert!(tau.dot(&omega) < 0.0);
        }
    }
}
