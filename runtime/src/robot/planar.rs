//! Planar N-link arms: revolute joints about the world z axis, links in the x–y plane.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::{Chain, Joint, JointKind, RigidBody, RobotError};

/// One link of a planar arm.
///
/// The link runs from its joint to the next joint (or the tip) along the link's own x axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarLink {
    /// Length from this link's joint to the next joint, in m.
    pub length: f64,
    /// Mass in kg.
    pub mass: f64,
    /// Distance of the centre of mass from the link's joint along the link, in m;
    /// `None` for a uniform rod (`length / 2`).
    pub com: Option<f64>,
    /// Moment of inertia about the axis through the centre of mass normal to the plane,
    /// in kg·m²; `None` for a uniform thin rod (`mass · length² / 12`).
    pub inertia: Option<f64>,
}

impl PlanarLink {
    /// A thin uniform rod of `length` m and `mass` kg.
    pub fn uniform(length: f64, mass: f64) -> Self {
        Self {
            length,
            mass,
            com: None,
            inertia: None,
        }
    }
}

impl Chain {
    /// A planar arm of revolute joints about the world z axis, the first at the world origin.
    ///
    /// At q = 0 every link points along +x; joint angles are measured from the previous
    /// link, counter-clockwise seen from +z (rad). The tip is the far end of the last link.
    /// `gravity` is in m/s², world frame; an arm in a vertical plane uses `(0, -9.81, 0)`,
    /// a horizontal (SCARA-like) arm `(0, 0, -9.81)` or zero. Joints are named
    /// `joint1 … jointN`; rotational inertia about the link's own axis is zero, so
    /// out-of-plane inertia is that of a thin rod.
    ///
    /// # Errors
    ///
    /// [`RobotError::NoMovableJoint`] for no links, [`RobotError::InvalidParameter`] for a
    /// length or mass that is negative or not finite.
    pub fn planar(links: &[PlanarLink], gravity: Vector3<f64>) -> Result<Chain, RobotError> {
        let mut joints = Vec::with_capacity(links.len());
        let mut bodies = Vec::with_capacity(links.len());
        let mut previous_length = 0.0;
        for (index, link) in links.iter().enumerate() {
            let finite = link.length.is_finite()
                && link.com.is_none_or(f64::is_finite)
                && link.inertia.is_none_or(f64::is_finite);
            let in_range = link.length >= 0.0 && link.inertia.is_none_or(|i| i >= 0.0);
            if !finite || !in_range {
                return Err(RobotError::InvalidParameter {
                    reason: format!(
                        "planar link {}: length, centre of mass and inertia must be finite, length and inertia non-negative",
                        index + 1
                    ),
                });
            }
            let placement = Isometry3::from_parts(
                Translation3::new(previous_length, 0.0, 0.0),
                UnitQuaternion::identity(),
            );
            joints.push(Joint::new(
                format!("joint{}", index + 1),
                JointKind::Revolute,
                placement,
                Vector3::z_axis(),
            ));
            let com = link.com.unwrap_or(link.length / 2.0);
            let inertia = link
                .inertia
                .unwrap_or(link.mass * link.length * link.length / 12.0);
            bodies.push(RigidBody {
                mass: link.mass,
                com: Vector3::new(com, 0.0, 0.0),
                inertia: Matrix3::from_diagonal(&Vector3::new(0.0, inertia, inertia)),
            });
            previous_length = link.length;
        }
        let tip = Isometry3::from_parts(
            Translation3::new(previous_length, 0.0, 0.0),
            UnitQuaternion::identity(),
        );
        Chain::new(joints, bodies, tip, gravity, "tip")
    }
}
