//! Robot models: serial chains of revolute and prismatic joints, kinematics and dynamics.
//!
//! A [`Chain`] is an immutable model, built by [`Chain::planar`], [`Chain::spherical`],
//! [`Chain::from_urdf_str`] or [`Chain::new`]. A [`Workspace`] holds every buffer the
//! algorithms write; it is allocated once per chain, and no algorithm allocates after.
//! Each algorithm is a function `(chain, workspace, inputs)` in a file of its own and
//! returns a reference to its result inside the workspace. All quantities are SI and in
//! the world frame (the chain's base frame) unless a doc comment says otherwise.
//!
//! The equation of motion is the paper's eq. (11),
//! `I(θ) dω/dt + C(θ, ω) + V(ω) + S(θ) = T`, with I from [`mass_matrix`], C from
//! [`coriolis`], V from [`friction_torque`] and S from [`gravity_torque`].
//!
//! ```
//! use imp_runtime::robot::{self, Chain, PlanarLink, Workspace};
//! use nalgebra::Vector3;
//!
//! // The paper's two-link arm in a vertical plane.
//! let arm = Chain::planar(
//!     &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)],
//!     Vector3::new(0.0, -9.81, 0.0),
//! )?;
//! let mut ws = Workspace::new(&arm);
//! robot::tick(&arm, &mut ws, &[0.3, -0.7], &[0.5, 1.1])?;
//! let x = ws.tip_position(); // m, world frame
//! let j = ws.linear_jacobian(); // 3 × 2
//! let s = ws.gravity(); // N·m, holds the arm still
//! assert!((x.x - (0.5 * 0.3f64.cos() + 0.4 * (-0.4f64).cos())).abs() < 1e-12);
//! assert_eq!(j.ncols(), 2);
//! assert!(s[0] > 0.0);
//! # Ok::<(), imp_runtime::robot::RobotError>(())
//! ```

mod body;
mod body_point;
mod chain;
pub(crate) mod cholesky;
mod energy;
mod error;
mod forward_dynamics;
mod forward_kinematics;
mod friction;
mod jacobian;
mod jdot_qd;
mod mass_matrix;
mod mobility;
mod orientation;
mod planar;
mod rnea;
mod spherical;
mod tick;
mod urdf;
mod urdf_xml;
mod velocity;
mod workspace;

pub use body::RigidBody;
pub(crate) use body_point::{add_body_point_torque, body_point_fresh};
pub use body_point::{body_point, body_point_jacobian};
pub use chain::{Chain, Joint, JointKind, JointLimits};
pub use energy::{kinetic_energy, potential_energy};
pub use error::RobotError;
pub use forward_dynamics::{forward_dynamics, solve_mass_matrix};
pub use forward_kinematics::forward_kinematics;
pub use friction::friction_torque;
pub use jacobian::jacobian;
pub use jdot_qd::jdot_qd;
pub use mass_matrix::mass_matrix;
pub use mobility::{gyration, mobility};
pub use orientation::{Orientation, canonical, end_angle, orientation, quaternion_of};
pub use planar::PlanarLink;
pub use rnea::{coriolis, gravity_torque, inverse_dynamics};
pub use spherical::SphericalArm;
pub use tick::tick;
pub use urdf::LinkFrame;
pub use workspace::{Gyration, Workspace};
