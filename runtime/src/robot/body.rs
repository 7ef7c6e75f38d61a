//! Rigid-body inertia: mass, centre of mass and rotational inertia, and how to lump bodies.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::RobotError;

/// The inertia of one rigid body, expressed in the frame of the body it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in m, in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass in kg·m², axes of the body frame.
    pub inertia: Matrix3<f64>,
}

impl RigidBody {
    /// A body with no mass and no inertia (a massless frame).
    pub fn massless() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// A thin uniform rod of `mass` kg from the body origin to `length` m along the body x axis.
    ///
    /// Its centre of mass is at `length / 2`; its inertia about that point is `m L² / 12`
    /// about the body y and z axes and zero about the rod's own axis.
    pub fn uniform_rod(length: f64, mass: f64) -> Self {
        let transverse = mass * length * length / 12.0;
        Self {
            mass,
            com: Vector3::new(length / 2.0, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0, transverse, transverse)),
        }
    }

    /// Checks that every number is finite, the mass non-negative and the inertia symmetric.
    pub(crate) fn validate(&self, what: &str) -> Result<(), RobotError> {
        let finite = self.mass.is_finite()
            && self.com.iter().all(|x| x.is_finite())
            && self.inertia.iter().all(|x| x.is_finite());
        if !finite {
            return Err(RobotError::InvalidParameter {
                reason: format!("{what}: mass, centre of mass and inertia must be finite"),
            });
        }
        if self.mass < 0.0 {
            return Err(RobotError::InvalidParameter {
                reason: format!("{what}: mass {} kg is negative", self.mass),
            });
        }
        let asymmetry = (self.inertia - self.inertia.transpose()).amax();
        if asymmetry > 1e-9 * (1.0 + self.inertia.amax()) {
            return Err(RobotError::InvalidParameter {
                reason: format!("{what}: the inertia tensor is not symmetric"),
            });
        }
        Ok(())
    }

    /// This body as seen from another frame: `pose` is the pose of this body's frame in that frame.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let rotation = pose.rotation.to_rotation_matrix();
        let rotation = rotation.matrix();
        Self {
            mass: self.mass,
            com: (pose * nalgebra::Point3::from(self.com)).coords,
            inertia: rotation * self.inertia * rotation.transpose(),
        }
    }

    /// The single rigid body equal to `self` and `other` welded together (same frame).
    ///
    /// The centre of mass is the mass-weighted mean; the inertia about it follows from the
    /// parallel-axis theorem. Two massless bodies give a massless body at the origin.
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 {
            (self.com * self.mass + other.com * other.mass) / mass
        } else {
            Vector3::zeros()
        };
        let shift = |body: &Self| {
            let d = body.com - com;
            body.inertia + body.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        Self {
            mass,
            com,
            inertia: shift(self) + shift(other),
        }
    }
}
