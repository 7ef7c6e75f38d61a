//! Robot models from a program's [`RobotSpec`]: the plant (the arm as it is) and the
//! controller's model of it (the arm as the controller believes it to be).

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::program::{ModelError, RobotSpec};
use crate::robot::{Chain, PlanarLink, RigidBody, RobotError, SphericalArm};

/// An arm built from a spec: the chain and what the chain does not carry.
#[derive(Clone, Debug)]
pub struct Arm {
    pub chain: Chain,
    /// Position of the chain's base in the world, m: the end-point is `base + L(q)`.
    pub base: Vector3<f64>,
    /// Effort limit per joint, N·m or N (infinite when not given).
    pub effort: Vec<f64>,
    /// Position limits (lower, upper) per joint, rad or m (infinite when not given).
    pub limits: Vec<(f64, f64)>,
}

/// Relative scalings of an arm's parameters: 0 is the arm as specified.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scaling {
    /// Masses and inertias are multiplied by `1 + mass`.
    pub mass: f64,
    /// Link lengths (planar), shoulder height and boom length (spherical) by `1 + length`.
    pub length: f64,
    /// Joint friction by `1 + friction`.
    pub friction: f64,
}

impl From<&ModelError> for Scaling {
    fn from(e: &ModelError) -> Self {
        Self {
            mass: e.mass,
            length: e.length,
            friction: e.friction,
        }
    }
}

/// Builds the arm of `spec`, scaled by `scaling`, with a point mass of `tip_mass`
/// kg (a grasped workpiece, eqs. 9–10) rigidly attached at the end-point.
///
/// `urdf` is the URDF text for a [`RobotSpec::Urdf`] (the caller reads the file);
/// URDF arms are scaled in mass and friction only.
///
/// # Errors
///
/// [`RobotError`] from building the chain; [`RobotError::MalformedUrdf`] when a URDF
/// spec comes without its text.
pub fn build_arm(
    spec: &RobotSpec,
    scaling: Scaling,
    tip_mass: f64,
    urdf: Option<&str>,
) -> Result<Arm, RobotError> {
    let m = 1.0 + scaling.mass;
    let l = 1.0 + scaling.length;
    let fr = 1.0 + scaling.friction;
    let arm = match spec {
        RobotSpec::Planar {
            links,
            gravity,
            base,
            ..
        } => {
            let planar: Vec<PlanarLink> = links
                .iter()
                .map(|link| {
                    let length = link.length * l;
                    let mass = link.mass * m;
                    PlanarLink {
                        length,
                        mass,
                        com: Some(link.com.map_or(length / 2.0, |c| c * l)),
                        inertia: Some(
                            link.inertia
                                .map_or(mass * length * length / 12.0, |i| i * m * l * l),
                        ),
                    }
                })
                .collect();
            let chain = Chain::planar(&planar, Vector3::from(*gravity))?;
            let damping: Vec<f64> = links.iter().map(|link| link.friction * fr).collect();
            Arm {
                chain: with_damping(chain, &damping)?,
                base: Vector3::from(*base),
                effort: links
                    .iter()
                    .map(|link| positive_or_inf(link.effort))
                    .collect(),
                limits: links
                    .iter()
                    .map(|link| link.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)))
                    .collect(),
            }
        }
        RobotSpec::Spherical {
            height,
            travel,
            column_mass,
            column_inertia,
            boom_mass,
            boom_length,
            boom_inertia,
            friction,
            effort,
            gravity,
            base,
            ..
        } => {
            // The reach joint value is the distance from the shoulder to the end-point;
            // the sliding boom's outer end carries the end-point, so its centre is half
            // a boom length behind the reach.
            let boom_length = boom_length * l;
            let boom_mass = boom_mass * m;
            let boom_inertia = boom_inertia
                .map_or(boom_mass * boom_length * boom_length / 12.0, |i| {
                    i * m * l * l
                });
            let column_inertia = column_inertia * m;
            let arm = SphericalArm {
                shoulder_height: height * l,
                forearm_length: 0.0,
                turret: RigidBody {
                    mass: column_mass * m,
                    com: Vector3::zeros(),
                    inertia: Matrix3::from_diagonal(&Vector3::new(
                        column_inertia,
                        column_inertia,
                        column_inertia,
                    )),
                },
                boom: RigidBody::massless(),
                forearm: RigidBody {
                    mass: boom_mass,
                    com: Vector3::new(-boom_length / 2.0, 0.0, 0.0),
                    inertia: Matrix3::from_diagonal(&Vector3::new(0.0, boom_inertia, boom_inertia)),
                },
            };
            let chain = Chain::spherical(&arm, Vector3::from(*gravity))?;
            let damping: Vec<f64> = friction.iter().map(|f| f * fr).collect();
            Arm {
                chain: with_damping(chain, &damping)?,
                base: Vector3::from(*base),
                effort: effort.iter().map(|e| positive_or_inf(*e)).collect(),
                limits: vec![
                    (f64::NEG_INFINITY, f64::INFINITY),
                    (f64::NEG_INFINITY, f64::INFINITY),
                    *travel,
                ],
            }
        }
        RobotSpec::Urdf {
            path,
            tip,
            base,
            gravity,
            ..
        } => {
            let text = urdf.ok_or_else(|| RobotError::MalformedUrdf {
                reason: format!("the text of `{path}` was not provided"),
            })?;
            let chain = Chain::from_urdf_str(text, tip, base.as_deref())?
                .with_gravity(Vector3::from(*gravity))?
                .with_mass_scale(m)?;
            let effort = chain
                .joints()
                .iter()
                .map(|j| positive_or_inf(j.limits.effort))
                .collect();
            let limits = chain
                .joints()
                .iter()
                .map(|j| (j.limits.lower, j.limits.upper))
                .collect();
            let damping: Vec<f64> = chain.joints().iter().map(|j| j.damping * fr).collect();
            Arm {
                chain: with_damping(chain, &damping)?,
                base: Vector3::zeros(),
                effort,
                limits,
            }
        }
    };
    if tip_mass > 0.0 {
        Ok(Arm {
            chain: with_tip_mass(&arm.chain, tip_mass)?,
            ..arm
        })
    } else {
        Ok(arm)
    }
}

/// An effort limit of zero or less (or NaN) means "not given".
fn positive_or_inf(effort: f64) -> f64 {
    if effort > 0.0 { effort } else { f64::INFINITY }
}

/// The same chain with the given viscous joint damping, N·m·s/rad or N·s/m.
fn with_damping(chain: Chain, damping: &[f64]) -> Result<Chain, RobotError> {
    let mut joints = chain.joints().to_vec();
    for (joint, d) in joints.iter_mut().zip(damping) {
        joint.damping = *d;
    }
    Chain::new(
        joints,
        chain.bodies().to_vec(),
        *chain.tip(),
        *chain.gravity(),
        chain.tip_name(),
    )
}

/// The same chain with a point mass of `mass` kg at the tip frame's origin, lumped
/// into the last body.
pub fn with_tip_mass(chain: &Chain, mass: f64) -> Result<Chain, RobotError> {
    let mut bodies = chain.bodies().to_vec();
    let point = RigidBody {
        mass,
        com: Vector3::zeros(),
        inertia: Matrix3::zeros(),
    };
    let tip = Isometry3::from_parts(
        Translation3::from(chain.tip().translation.vector),
        UnitQuaternion::identity(),
    );
    if let Some(last) = bodies.last_mut() {
        *last = last.combined(&point.transformed(&tip));
    }
    Chain::new(
        chain.joints().to_vec(),
        bodies,
        *chain.tip(),
        *chain.gravity(),
        chain.tip_name(),
    )
}
