//! Serial chains from URDF text: the movable joints between a base link and a tip link.
//!
//! Only kinematics, inertia, limits and joint dynamics are read (`urdf_xml` says what is
//! read and what is skipped). Bodies off the base–tip path (gripper fingers, sensors,
//! cameras) are locked at joint position zero and their inertia is lumped into the path
//! body they hang from. Links without `<inertial>` are massless; a chain whose joints
//! move no inertia still builds (its kinematics are defined), and the algorithms that
//! must invert the joint-space inertia refuse it, naming the joints (E0809).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use super::urdf_xml::{self, JointElement, JointType, LimitElement, LinkElement, RobotElement};
use super::{Chain, Joint, JointKind, JointLimits, RigidBody, RobotError};

impl Chain {
    /// Builds the serial chain from `base` (the URDF's root link when `None`) to `tip`.
    ///
    /// The world frame is the base link's frame. Fixed joints on the path fold into the
    /// placement of the next movable joint or into the tip frame; links above the first
    /// movable joint are part of the world and carry no dynamics. Gravity is
    /// `(0, 0, −9.81)` m/s²; change it with [`Chain::with_gravity`]. Joint names, limits,
    /// damping and friction come from the file; `continuous` joints are revolute joints
    /// without position limits.
    ///
    /// # Errors
    ///
    /// [`RobotError::MalformedUrdf`] for text that does not parse as XML or is not a tree,
    /// [`RobotError::MalformedUrdfElement`] for an element imp reads that is malformed,
    /// [`RobotError::UnknownLink`] for a `tip` or `base` the file lacks,
    /// [`RobotError::TipNotBelowBase`], [`RobotError::NoMovableJoint`],
    /// [`RobotError::UnsupportedJoint`] for a floating, planar or spherical joint on the
    /// path, and [`RobotError::InvalidParameter`] for non-finite or negative parameters.
    pub fn from_urdf_str(text: &str, tip: &str, base: Option<&str>) -> Result<Chain, RobotError> {
        let robot = urdf_xml::read(text)?;
        build(&robot, tip, base).map(|(chain, _)| chain)
    }

    /// Builds the chain as [`Chain::from_urdf_str`] does, with every link below the
    /// base and where it sits on the chain (links of other branches welded to a chain
    /// body at joint position zero, as their inertia is), in the file's order.
    ///
    /// # Errors
    ///
    /// As [`Chain::from_urdf_str`].
    pub fn from_urdf_str_with_links(
        text: &str,
        tip: &str,
        base: Option<&str>,
    ) -> Result<(Chain, Vec<LinkFrame>), RobotError> {
        let robot = urdf_xml::read(text)?;
        let (chain, attachment) = build(&robot, tip, base)?;
        let links = robot
            .links
            .iter()
            .zip(attachment)
            .filter_map(|(link, attachment)| {
                attachment.map(|a| LinkFrame {
                    name: link.name.clone(),
                    body: a.body,
                    pose: a.pose,
                })
            })
            .collect();
        Ok((chain, links))
    }

    /// Reads a URDF file and builds the chain as [`Chain::from_urdf_str`] does.
    ///
    /// # Errors
    ///
    /// [`RobotError::MalformedUrdf`] also when the file cannot be read.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        tip: &str,
        base: Option<&str>,
    ) -> Result<Chain, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|error| RobotError::MalformedUrdf {
            reason: format!("cannot read `{}`: {error}", path.display()),
        })?;
        Self::from_urdf_str(&text, tip, base)
    }
}

/// A link of a URDF and where it sits on the chain built from the file.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkFrame {
    /// The link's name in the file.
    pub name: String,
    /// The chain body the link is fixed in (the body joint `body` moves, from 0), or
    /// `None` for a link fixed to the world (the base and links welded to it).
    pub body: Option<usize>,
    /// The pose of the link's frame in that body's frame (the world frame for `None`).
    pub pose: Isometry3<f64>,
}

/// The parsed tree: for every link, the joint that leads to it and the joints leaving it.
struct Tree<'a> {
    robot: &'a RobotElement,
    link_index: HashMap<&'a str, usize>,
    /// Index into `robot.joints` of the joint whose child is each link.
    parent_joint: Vec<Option<usize>>,
    /// Indices into `robot.joints` of the joints whose parent is each link.
    child_joints: Vec<Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a RobotElement) -> Result<Self, RobotError> {
        let malformed = |reason: String| RobotError::MalformedUrdf { reason };
        let mut link_index = HashMap::new();
        for (index, link) in robot.links.iter().enumerate() {
            if let Some(first) = link_index.insert(link.name.as_str(), index) {
                return Err(malformed(format!(
                    "link `{}` is defined twice, on lines {} and {}",
                    link.name, robot.links[first].line, link.line
                )));
            }
        }
        let mut joint_names = HashMap::new();
        for joint in &robot.joints {
            if let Some(first) = joint_names.insert(joint.name.as_str(), joint.line) {
                return Err(malformed(format!(
                    "joint `{}` is defined twice, on lines {first} and {}",
                    joint.name, joint.line
                )));
            }
        }
        let mut parent_joint = vec![None; robot.links.len()];
        let mut child_joints = vec![Vec::new(); robot.links.len()];
        for (index, joint) in robot.joints.iter().enumerate() {
            let find = |name: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    malformed(format!(
                        "joint `{}` (line {}) refers to link `{name}`, which is not defined",
                        joint.name, joint.line
                    ))
                })
            };
            let parent = find(&joint.parent)?;
            let child = find(&joint.child)?;
            if let Some(first) = parent_joint[child].replace(index) {
                return Err(malformed(format!(
                    "link `{}` is the child of two joints, `{}` (line {}) and `{}` (line {})",
                    joint.child,
                    robot.joints[first].name,
                    robot.joints[first].line,
                    joint.name,
                    joint.line
                )));
            }
            child_joints[parent].push(index);
        }
        Ok(Self {
            robot,
            link_index,
            parent_joint,
            child_joints,
        })
    }

    fn link(&self, name: &str) -> Result<usize, RobotError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::UnknownLink {
                name: name.to_string(),
                known: self
                    .robot
                    .links
                    .iter()
                    .map(|link| format!("`{}`", link.name))
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn parent_link(&self, link: usize) -> Option<usize> {
        self.parent_joint[link]
            .map(|joint| self.link_index[self.robot.joints[joint].parent.as_str()])
    }

    /// The topmost ancestor of `link`; an error when following parents loops.
    fn root_of(&self, mut link: usize) -> Result<usize, RobotError> {
        for _ in 0..=self.robot.links.len() {
            match self.parent_link(link) {
                Some(parent) => link = parent,
                None => return Ok(link),
            }
        }
        Err(RobotError::MalformedUrdf {
            reason: "the joints form a loop: a URDF must be a tree".into(),
        })
    }
}

fn is_movable(kind: JointType) -> bool {
    matches!(
        kind,
        JointType::Revolute | JointType::Continuous | JointType::Prismatic
    )
}

/// The link's inertia in its own frame; a link without `<inertial>` is massless.
fn link_body(link: &LinkElement) -> RigidBody {
    let Some(inertial) = &link.inertial else {
        return RigidBody::massless();
    };
    let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
    let inertia = Matrix3::new(
        ixx, ixy, ixz, //
        ixy, iyy, iyz, //
        ixz, iyz, izz,
    );
    let in_inertial_frame = RigidBody {
        mass: inertial.mass,
        com: Vector3::zeros(),
        inertia,
    };
    in_inertial_frame.transformed(&inertial.origin)
}

/// Where a link's inertia goes: the chain body it is welded to (None: the fixed world),
/// and the link frame's pose in that body's frame.
#[derive(Clone, Copy)]
struct Attachment {
    body: Option<usize>,
    pose: Isometry3<f64>,
}

/// The chain, and where each link of the file sits on it (`None`: not below the base).
fn build(
    robot: &RobotElement,
    tip: &str,
    base: Option<&str>,
) -> Result<(Chain, Vec<Option<Attachment>>), RobotError> {
    let tree = Tree::new(robot)?;
    let tip_link = tree.link(tip)?;
    let base_link = match base {
        Some(name) => tree.link(name)?,
        None => tree.root_of(tip_link)?,
    };

    // The path: the joints from the tip up to the base, in base-to-tip order.
    let mut on_path = vec![false; robot.joints.len()];
    let mut link = tip_link;
    let mut steps = 0;
    while link != base_link {
        let Some(joint) = tree.parent_joint[link] else {
            return Err(RobotError::TipNotBelowBase {
                tip: tip.to_string(),
                base: robot.links[base_link].name.clone(),
            });
        };
        on_path[joint] = true;
        link = tree.link_index[robot.joints[joint].parent.as_str()];
        steps += 1;
        if steps > robot.links.len() {
            return Err(RobotError::MalformedUrdf {
                reason: "the joints form a loop: a URDF must be a tree".into(),
            });
        }
    }

    // Walk the tree below the base. A movable joint on the path starts a new chain body;
    // any other joint welds its child (at joint position zero) to the current body.
    let mut attachment: Vec<Option<Attachment>> = vec![None; robot.links.len()];
    let mut joints = Vec::new();
    let mut bodies: Vec<RigidBody> = Vec::new();
    attachment[base_link] = Some(Attachment {
        body: None,
        pose: Isometry3::identity(),
    });
    let mut stack = vec![base_link];
    while let Some(link) = stack.pop() {
        let Some(here) = attachment[link] else {
            continue;
        };
        let body = link_body(&robot.links[link]);
        let element = &robot.links[link];
        body.validate(&format!("link `{}` (line {})", element.name, element.line))?;
        if let Some(index) = here.body {
            bodies[index] = bodies[index].combined(&body.transformed(&here.pose));
        }
        for &joint_index in &tree.child_joints[link] {
            let joint = &robot.joints[joint_index];
            let child = tree.link_index[joint.child.as_str()];
            if attachment[child].is_some() {
                return Err(RobotError::MalformedUrdf {
                    reason: format!(
                        "link `{}` is reached twice: a URDF must be a tree",
                        joint.child
                    ),
                });
            }
            let origin = here.pose * joint.origin;
            if on_path[joint_index] && is_movable(joint.kind) {
                joints.push(chain_joint(joint, origin)?);
                bodies.push(RigidBody::massless());
                attachment[child] = Some(Attachment {
                    body: Some(bodies.len() - 1),
                    pose: Isometry3::identity(),
                });
            } else {
                let on_path_but_unsupported =
                    on_path[joint_index] && joint.kind != JointType::Fixed;
                if on_path_but_unsupported {
                    return Err(RobotError::UnsupportedJoint {
                        joint: joint.name.clone(),
                        kind: joint.kind.word().to_string(),
                    });
                }
                attachment[child] = Some(Attachment {
                    body: here.body,
                    pose: origin,
                });
            }
            stack.push(child);
        }
    }

    let Some(tip_attachment) = attachment[tip_link] else {
        return Err(RobotError::TipNotBelowBase {
            tip: tip.to_string(),
            base: robot.links[base_link].name.clone(),
        });
    };
    if tip_attachment.body.is_none() {
        return Err(RobotError::NoMovableJoint {
            base: robot.links[base_link].name.clone(),
            tip: tip.to_string(),
        });
    }
    let chain = Chain::new(
        joints,
        bodies,
        tip_attachment.pose,
        Vector3::new(0.0, 0.0, -9.81),
        tip,
    )?;
    Ok((chain, attachment))
}

fn chain_joint(joint: &JointElement, placement: Isometry3<f64>) -> Result<Joint, RobotError> {
    let invalid = |reason: String| RobotError::InvalidParameter {
        reason: format!("joint `{}` (line {}): {reason}", joint.name, joint.line),
    };
    let axis = joint.axis;
    if !axis.iter().all(|x| x.is_finite()) || axis.norm() < 1e-12 {
        return Err(invalid("the axis must be a finite, non-zero vector".into()));
    }
    let kind = match joint.kind {
        JointType::Prismatic => JointKind::Prismatic,
        _ => JointKind::Revolute,
    };
    let limit = &joint.limit;
    let limits = if joint.kind == JointType::Continuous {
        JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            ..limit_values(limit)
        }
    } else {
        limit_values(limit)
    };
    if limits.lower.is_nan() || limits.upper.is_nan() || limits.lower > limits.upper {
        return Err(invalid(format!(
            "lower limit {} is above upper limit {}",
            limits.lower, limits.upper
        )));
    }
    let (damping, friction) = (joint.damping, joint.friction);
    Ok(Joint {
        name: joint.name.clone(),
        kind,
        placement,
        axis: Unit::new_normalize(axis),
        limits,
        damping,
        friction,
    })
}

/// URDF limits, with the conventional "0 means unlimited" for velocity and effort, and
/// an all-zero position range (a limit element without lower and upper) as unlimited.
fn limit_values(limit: &LimitElement) -> JointLimits {
    let unlimited_if_zero = |value: f64| {
        if value == 0.0 {
            f64::INFINITY
        } else {
            value.abs()
        }
    };
    let (lower, upper) = if limit.lower == 0.0 && limit.upper == 0.0 {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (limit.lower, limit.upper)
    };
    JointLimits {
        lower,
        upper,
        velocity: unlimited_if_zero(limit.velocity),
        effort: unlimited_if_zero(limit.effort),
    }
}
