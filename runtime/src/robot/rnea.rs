//! The recursive Newton–Euler algorithm (RNEA): C(q, q̇)q̇, the gravity torque S(q) of
//! eq. (11), and full inverse dynamics.

use nalgebra::{DVector, Vector3};

use super::forward_kinematics::update_position;
use super::velocity::update_velocity;
use super::workspace::{check_joint_vector, fresh};
use super::{Chain, RobotError, Workspace};

/// Computes C(q, q̇)q̇ of eq. (11): the joint torques (N·m or N) that the centrifugal and
/// Coriolis accelerations of the links demand when the arm moves at `qd` with q̈ = 0 and
/// no gravity.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics), for both `q` and `qd`.
pub fn coriolis<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DVector<f64>, RobotError> {
    update_velocity(chain, ws, q, qd)?;
    fill_coriolis(chain, ws);
    Ok(&ws.coriolis)
}

/// Computes the gravity torque S(q) of eq. (11) in N·m or N: the joint torques that hold
/// the arm still against the chain's gravity, S = ∂U/∂q with U the potential energy.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics).
pub fn gravity_torque<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DVector<f64>, RobotError> {
    update_position(chain, ws, q)?;
    fill_gravity(chain, ws);
    Ok(&ws.gravity)
}

/// Computes the inverse dynamics I(q) q̈ + C(q, q̇)q̇ + S(q) of eq. (11), without the
/// friction V(q̇): the joint torques (N·m or N) that produce `qdd` at state (`q`, `qd`).
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics), for `q`, `qd` and `qdd`.
pub fn inverse_dynamics<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'w DVector<f64>, RobotError> {
    update_velocity(chain, ws, q, qd)?;
    check_joint_vector("q̈", qdd, ws.n)?;

    // Forward pass: accelerations with q̈, and with the base accelerating at −g so that
    // every body also feels gravity.
    let mut parent_omega = Vector3::zeros();
    let mut parent_omega_dot = Vector3::zeros();
    let mut parent_acceleration = -chain.gravity();
    let mut parent_origin = Vector3::zeros();
    for (i, constants) in chain.constants().iter().enumerate() {
        let axis = ws.axis[i];
        let joint_velocity = axis * qd[i];
        let lever = ws.origin[i] - parent_origin;
        let mut acceleration = parent_acceleration
            + parent_omega_dot.cross(&lever)
            + parent_omega.cross(&parent_omega.cross(&lever));
        let omega_dot = if constants.revolute {
            parent_omega_dot + parent_omega.cross(&joint_velocity) + axis * qdd[i]
        } else {
            acceleration += 2.0 * parent_omega.cross(&joint_velocity) + axis * qdd[i];
            parent_omega_dot
        };
        ws.scratch_omega_dot[i] = omega_dot;
        ws.scratch_acceleration[i] = acceleration;
        parent_omega = ws.omega[i];
        parent_omega_dot = omega_dot;
        parent_acceleration = acceleration;
        parent_origin = ws.origin[i];
    }

    // Backward pass, as in `coriolis`.
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    for i in (0..ws.n).rev() {
        let lever = ws.com[i] - ws.origin[i];
        let omega = ws.omega[i];
        let omega_dot = ws.scratch_omega_dot[i];
        let com_acceleration = ws.scratch_acceleration[i]
            + omega_dot.cross(&lever)
            + omega.cross(&omega.cross(&lever));
        let body_force = com_acceleration * chain.bodies()[i].mass;
        let inertia = &ws.inertia[i];
        let body_moment =
            inertia * omega_dot + omega.cross(&(inertia * omega)) + ws.com[i].cross(&body_force);
        force += body_force;
        moment += body_moment;
        ws.inverse_dynamics[i] = project(
            chain.constants()[i].revolute,
            ws.axis[i],
            ws.origin[i],
            &force,
            &moment,
        );
    }
    Ok(&ws.inverse_dynamics)
}

/// The torque a joint transmits when the bodies beyond it need `force` and `moment`
/// (the moment about the world origin): the axial component of the moment about the
/// joint axis for a revolute joint, the axial force for a prismatic joint.
#[inline]
fn project(
    revolute: bool,
    axis: Vector3<f64>,
    origin: Vector3<f64>,
    force: &Vector3<f64>,
    moment: &Vector3<f64>,
) -> f64 {
    if revolute {
        axis.dot(&(moment - origin.cross(force)))
    } else {
        axis.dot(force)
    }
}

/// Fills the result from the stages already in the workspace, unless it is fresh.
pub(crate) fn fill_coriolis(chain: &Chain, ws: &mut Workspace) {
    if !ws.is_fresh(fresh::CORIOLIS) {
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for i in (0..ws.n).rev() {
            // Newton and Euler for body i: the force and the moment about the world
            // origin that produce its motion.
            let lever = ws.com[i] - ws.origin[i];
            let omega = ws.omega[i];
            let com_acceleration = ws.acceleration[i]
                + ws.omega_dot[i].cross(&lever)
                + omega.cross(&omega.cross(&lever));
            let body_force = com_acceleration * chain.bodies()[i].mass;
            let inertia = &ws.inertia[i];
            let body_moment = inertia * ws.omega_dot[i]
                + omega.cross(&(inertia * omega))
                + ws.com[i].cross(&body_force);
            force += body_force;
            moment += body_moment;
            ws.coriolis[i] = project(
                chain.constants()[i].revolute,
                ws.axis[i],
                ws.origin[i],
                &force,
                &moment,
            );
        }
        ws.fresh |= fresh::CORIOLIS;
    }
}

/// Fills the result from the stages already in the workspace, unless it is fresh.
pub(crate) fn fill_gravity(chain: &Chain, ws: &mut Workspace) {
    if !ws.is_fresh(fresh::GRAVITY) {
        // The supports must give every body the acceleration −g.
        let support = -*chain.gravity();
        // The mass-matrix pass leaves the composite masses and first moments behind.
        let composites_fresh = ws.is_fresh(fresh::MASS_MATRIX);
        let mut mass = 0.0;
        let mut first_moment = Vector3::zeros();
        for i in (0..ws.n).rev() {
            if composites_fresh {
                mass = ws.composite_mass[i];
                first_moment = ws.composite_first_moment[i];
            } else {
                let m = chain.bodies()[i].mass;
                mass += m;
                first_moment += ws.com[i] * m;
            }
            // The composite body i…n needs the force M·(−g) at its centre of mass h / M:
            // about the joint axis that is the moment (h − M p) × (−g).
            let axis = ws.axis[i];
            ws.gravity[i] = if chain.constants()[i].revolute {
                axis.dot(&(first_moment - ws.origin[i] * mass).cross(&support))
            } else {
                axis.dot(&support) * mass
            };
        }
        ws.fresh |= fresh::GRAVITY;
    }
}
