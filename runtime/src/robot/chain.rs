//! The robot model: an immutable serial chain of revolute and prismatic joints.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use super::{RigidBody, RobotError};

/// Source of chain identities, so a workspace notices when it is handed another chain.
static NEXT_CHAIN_ID: AtomicU64 = AtomicU64::new(1);

fn next_chain_id() -> u64 {
    NEXT_CHAIN_ID.fetch_add(1, Ordering::Relaxed)
}

/// Per-joint constants derived once from a [`Joint`], in the form the algorithms use.
#[derive(Debug, Clone)]
pub(crate) struct JointConstants {
    /// Rotation of the placement, parent body frame ← joint frame.
    pub placement_rotation: Matrix3<f64>,
    /// Whether the placement rotation differs from the identity.
    pub placement_rotates: bool,
    /// Translation of the placement, m, parent body frame.
    pub placement_translation: Vector3<f64>,
    /// Unit joint axis, joint frame.
    pub axis: Vector3<f64>,
    /// Cross-product matrix `[a]×` of the axis, for Rodrigues' formula.
    pub axis_cross: Matrix3<f64>,
    /// `[a]×²`.
    pub axis_cross_squared: Matrix3<f64>,
    /// Whether the joint is revolute.
    pub revolute: bool,
    /// The axis as a coordinate axis, when it is one (the usual case), for a cheaper rotation.
    pub coordinate_axis: Option<(usize, f64)>,
    /// Whether the moved body's inertia is diagonal in its frame (rods, most URDF links).
    pub inertia_diagonal: bool,
}

impl JointConstants {
    fn of(joint: &Joint, body: &RigidBody) -> Self {
        let axis = joint.axis.into_inner();
        let axis_cross = axis.cross_matrix();
        let placement_rotation = *joint.placement.rotation.to_rotation_matrix().matrix();
        Self {
            placement_rotation,
            placement_rotates: placement_rotation != Matrix3::identity(),
            placement_translation: joint.placement.translation.vector,
            axis,
            axis_cross,
            axis_cross_squared: axis_cross * axis_cross,
            revolute: joint.kind == JointKind::Revolute,
            inertia_diagonal: body.inertia == Matrix3::from_diagonal(&body.inertia.diagonal()),
            coordinate_axis: (0..3).find_map(|k| {
                let mut unit = Vector3::zeros();
                unit[k] = axis[k].signum();
                (axis == unit).then_some((k, axis[k]))
            }),
        }
    }
}

/// How a joint moves its child body relative to its parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis; the joint value is an angle in rad.
    Revolute,
    /// Translation along the joint axis; the joint value is a length in m.
    Prismatic,
}

/// Position, velocity and effort limits of one joint, in the joint's own units.
///
/// Missing limits are infinite. The models record the limits; enforcing them is the
/// controller's and the simulator's business.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest joint position, rad or m.
    pub lower: f64,
    /// Highest joint position, rad or m.
    pub upper: f64,
    /// Largest joint speed, rad/s or m/s.
    pub velocity: f64,
    /// Largest actuator effort, N·m or N.
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: Self = Self {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::NONE
    }
}

/// One movable joint of a serial chain and what it needs for the friction term V(q̇) of eq. (11).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint's name (from the URDF, or generated: `joint1`, `joint2`, …).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Pose of the joint frame in the frame of the previous body (the world frame for
    /// the first joint), at joint value zero.
    pub placement: Isometry3<f64>,
    /// Unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
    /// Viscous damping coefficient, N·m·s/rad (revolute) or N·s/m (prismatic).
    pub damping: f64,
    /// Coulomb friction magnitude, N·m (revolute) or N (prismatic).
    pub friction: f64,
}

impl Joint {
    /// A joint with no limits, no damping and no friction.
    pub fn new(
        name: impl Into<String>,
        kind: JointKind,
        placement: Isometry3<f64>,
        axis: Unit<Vector3<f64>>,
    ) -> Self {
        Self {
            name: name.into(),
            kind,
            placement,
            axis,
            limits: JointLimits::NONE,
            damping: 0.0,
            friction: 0.0,
        }
    }
}

/// A serial chain of `n` movable joints, each moving one rigid body, ending at a tip frame.
///
/// Body `i` is rigidly attached to the frame of joint `i` after its motion. The world frame
/// is the chain's base frame. The model is immutable once built: all per-call scratch lives
/// in a [`Workspace`](super::Workspace).
#[derive(Debug, Clone)]
pub struct Chain {
    joints: Vec<Joint>,
    bodies: Vec<RigidBody>,
    tip: Isometry3<f64>,
    gravity: Vector3<f64>,
    tip_name: String,
    /// Identity of this parameter set; a clone shares it, any change makes a new one.
    id: u64,
    constants: Vec<JointConstants>,
    tip_rotation: Matrix3<f64>,
    tip_rotates: bool,
}

impl Chain {
    /// Builds a chain from its joints, the body each joint moves, and the tip frame.
    ///
    /// `tip` is the pose of the tip frame in the frame of the last body; `gravity` is the
    /// gravitational acceleration in m/s², world frame (for example `(0, 0, -9.81)`).
    ///
    /// # Errors
    ///
    /// [`RobotError::NoMovableJoint`] for an empty chain, [`RobotError::InvalidParameter`]
    /// when the counts differ or a number is not finite or out of range.
    pub fn new(
        joints: Vec<Joint>,
        bodies: Vec<RigidBody>,
        tip: Isometry3<f64>,
        gravity: Vector3<f64>,
        tip_name: impl Into<String>,
    ) -> Result<Self, RobotError> {
        let tip_name = tip_name.into();
        if joints.is_empty() {
            return Err(RobotError::NoMovableJoint {
                base: "world".into(),
                tip: tip_name,
            });
        }
        if joints.len() != bodies.len() {
            return Err(RobotError::InvalidParameter {
                reason: format!(
                    "{} joints but {} bodies: each joint moves exactly one body",
                    joints.len(),
                    bodies.len()
                ),
            });
        }
        for (joint, body) in joints.iter().zip(&bodies) {
            body.validate(&format!("body of joint `{}`", joint.name))?;
            let placement_finite = joint
                .placement
                .to_homogeneous()
                .iter()
                .all(|x| x.is_finite());
            let axis_finite = joint.axis.iter().all(|x| x.is_finite());
            if !placement_finite || !axis_finite {
                return Err(RobotError::InvalidParameter {
                    reason: format!("joint `{}`: placement and axis must be finite", joint.name),
                });
            }
            let friction_ok = joint.damping.is_finite()
                && joint.friction.is_finite()
                && joint.damping >= 0.0
                && joint.friction >= 0.0;
            if !friction_ok {
                return Err(RobotError::InvalidParameter {
                    reason: format!(
                        "joint `{}`: damping and friction must be finite and non-negative",
                        joint.name
                    ),
                });
            }
        }
        if !tip.to_homogeneous().iter().all(|x| x.is_finite()) {
            return Err(RobotError::InvalidParameter {
                reason: "the tip frame must be finite".into(),
            });
        }
        if !gravity.iter().all(|x| x.is_finite()) {
            return Err(RobotError::InvalidParameter {
                reason: "gravity must be finite".into(),
            });
        }
        let constants = joints
            .iter()
            .zip(&bodies)
            .map(|(joint, body)| JointConstants::of(joint, body))
            .collect();
        Ok(Self {
            joints,
            bodies,
            tip,
            gravity,
            tip_name,
            id: next_chain_id(),
            constants,
            tip_rotation: *tip.rotation.to_rotation_matrix().matrix(),
            tip_rotates: *tip.rotation.to_rotation_matrix().matrix() != Matrix3::identity(),
        })
    }

    /// Number of movable joints `n`: the length of q, q̇, τ.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// The joints in chain order, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The body moved by each joint, in chain order.
    pub fn bodies(&self) -> &[RigidBody] {
        &self.bodies
    }

    /// Pose of the tip frame in the frame of the last body.
    pub fn tip(&self) -> &Isometry3<f64> {
        &self.tip
    }

    /// Name of the tip frame (the URDF tip link, or `tip`).
    pub fn tip_name(&self) -> &str {
        &self.tip_name
    }

    /// Gravitational acceleration in m/s², world frame.
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|joint| joint.name.as_str())
    }

    /// The joints that move no mass and no inertia at any joint state: every body from
    /// the joint's own out to the tip is massless (a URDF tool link without
    /// `<inertial>` on a joint of its own). With any of them the joint-space inertia is
    /// singular everywhere, and the algorithms that invert it refuse the chain (E0809).
    pub fn joints_moving_nothing(&self) -> Vec<&str> {
        let empty = |body: &RigidBody| body.mass == 0.0 && body.inertia == Matrix3::zeros();
        let moving_something = self
            .bodies
            .iter()
            .rposition(|body| !empty(body))
            .map_or(0, |last| last + 1);
        self.joints[moving_something..]
            .iter()
            .map(|joint| joint.name.as_str())
            .collect()
    }

    /// The same chain under another gravitational acceleration (m/s², world frame).
    ///
    /// # Errors
    ///
    /// [`RobotError::InvalidParameter`] when `gravity` is not finite.
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Result<Self, RobotError> {
        if !gravity.iter().all(|x| x.is_finite()) {
            return Err(RobotError::InvalidParameter {
                reason: "gravity must be finite".into(),
            });
        }
        self.gravity = gravity;
        self.id = next_chain_id();
        Ok(self)
    }

    /// The same chain with every body's mass and inertia multiplied by `factor`
    /// (a model error such as `model error mass +20%` is `factor = 1.2`).
    ///
    /// # Errors
    ///
    /// [`RobotError::InvalidParameter`] when `factor` is negative or not finite.
    pub fn with_mass_scale(mut self, factor: f64) -> Result<Self, RobotError> {
        if !(factor.is_finite() && factor >= 0.0) {
            return Err(RobotError::InvalidParameter {
                reason: format!("mass scale {factor} must be finite and non-negative"),
            });
        }
        for body in &mut self.bodies {
            body.mass *= factor;
            body.inertia *= factor;
        }
        self.id = next_chain_id();
        Ok(self)
    }
}

impl Chain {
    /// Whether `other` has the same parameters (joints, bodies, tip frame, gravity), so
    /// that every algorithm gives both the same results to the bit. A clone of either
    /// can then stand for both, and their workspaces can share results
    /// ([`Workspace::copy_results_from`](super::Workspace::copy_results_from)).
    pub fn same_model(&self, other: &Chain) -> bool {
        self.id == other.id
            || (self.joints == other.joints
                && self.bodies == other.bodies
                && self.tip == other.tip
                && self.gravity == other.gravity)
    }

    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    pub(crate) fn constants(&self) -> &[JointConstants] {
        &self.constants
    }

    pub(crate) fn tip_rotation(&self) -> &Matrix3<f64> {
        &self.tip_rotation
    }

    pub(crate) fn tip_rotates(&self) -> bool {
        self.tip_rotates
    }
}
