//! The paper's spherical-coordinate arm: base yaw, shoulder pitch, prismatic reach.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::{Chain, Joint, JointKind, RigidBody, RobotError};

/// Parameters of a spherical-coordinate arm (the manipulator of the paper's Fig. 4).
///
/// Joint 1 (`yaw`, rad) turns the turret about the world z axis at the world origin.
/// Joint 2 (`pitch`, rad) tilts the boom about the turret's horizontal axis at the
/// shoulder, `shoulder_height` m above the origin; positive pitch raises the arm.
/// Joint 3 (`reach`, m) slides the forearm out along the boom. At q = 0 the arm points
/// along world +x, and the tip is `forearm_length` m from the shoulder, so the tip is at
/// `(q₃ + L)·(cos q₁ cos q₂, sin q₁ cos q₂, sin q₂) + (0, 0, h)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalArm {
    /// Height of the shoulder above the base origin along world z, in m.
    pub shoulder_height: f64,
    /// Distance from the shoulder to the tip at reach q₃ = 0, in m.
    pub forearm_length: f64,
    /// The turret, moved by the yaw joint; its frame has its origin at the shoulder.
    pub turret: RigidBody,
    /// The boom, moved by the pitch joint; frame at the shoulder, x along the arm.
    pub boom: RigidBody,
    /// The sliding forearm, moved by the reach joint; frame at the shoulder when q₃ = 0,
    /// x along the arm. A uniform rod is `RigidBody::uniform_rod(forearm_length, mass)`.
    pub forearm: RigidBody,
}

impl Chain {
    /// The spherical-coordinate arm; joints are named `yaw`, `pitch`, `reach`.
    ///
    /// `gravity` is in m/s², world frame (normally `(0, 0, -9.81)`).
    ///
    /// # Errors
    ///
    /// [`RobotError::InvalidParameter`] for a parameter that is not finite or a negative mass.
    pub fn spherical(arm: &SphericalArm, gravity: Vector3<f64>) -> Result<Chain, RobotError> {
        if !(arm.shoulder_height.is_finite() && arm.forearm_length.is_finite()) {
            return Err(RobotError::InvalidParameter {
                reason: "spherical arm: shoulder height and forearm length must be finite".into(),
            });
        }
        let shoulder = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, arm.shoulder_height),
            UnitQuaternion::identity(),
        );
        let joints = vec![
            Joint::new("yaw", JointKind::Revolute, shoulder, Vector3::z_axis()),
            // Rotation about −y turns +x towards +z: positive pitch raises the arm.
            Joint::new(
                "pitch",
                JointKind::Revolute,
                Isometry3::identity(),
                -Vector3::y_axis(),
            ),
            Joint::new(
                "reach",
                JointKind::Prismatic,
                Isometry3::identity(),
                Vector3::x_axis(),
            ),
        ];
        let bodies = vec![arm.turret, arm.boom, arm.forearm];
        let tip = Isometry3::from_parts(
            Translation3::new(arm.forearm_length, 0.0, 0.0),
            UnitQuaternion::identity(),
        );
        Chain::new(joints, bodies, tip, gravity, "tip")
    }
}
