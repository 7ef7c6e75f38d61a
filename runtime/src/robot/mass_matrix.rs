//! The joint-space inertia I(q) of eq. (11) by the composite-rigid-body algorithm (CRBA).

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::forward_kinematics::update_position;
use super::workspace::fresh;
use super::{Chain, RobotError, Workspace};

/// Computes the symmetric positive (semi)definite joint-space inertia I(q), n × n, in
/// kg·m² (revolute–revolute), kg·m (mixed) or kg (prismatic–prismatic).
///
/// The kinetic co-energy is ½ q̇ᵀ I(q) q̇ (Appendix I). Entry (i, j) with j ≤ i is the
/// power that joint j's unit motion does against the momentum of the composite body
/// i…n moving with joint i's unit motion; all spatial quantities are taken about the
/// world origin, in world axes.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics).
pub fn mass_matrix<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>, RobotError> {
    update_position(chain, ws, q)?;
    fill_mass_matrix(chain, ws);
    Ok(&ws.mass_matrix)
}

fn compute(chain: &Chain, ws: &mut Workspace) {
    let n = ws.n;

    // Backward pass: the composite body i…n as total mass, first moment of mass and
    // rotational inertia about the world origin.
    let mut mass = 0.0;
    let mut first_moment = Vector3::zeros();
    let mut inertia = Matrix3::zeros();
    for i in (0..n).rev() {
        let m = chain.bodies()[i].mass;
        let c = ws.com[i];
        mass += m;
        first_moment += c * m;
        // Parallel axis: m (|c|² E − c cᵀ), written out for its six distinct entries.
        let mc = c * m;
        let (xx, yy, zz) = (mc.x * c.x, mc.y * c.y, mc.z * c.z);
        let (xy, xz, yz) = (-mc.x * c.y, -mc.x * c.z, -mc.y * c.z);
        inertia += ws.inertia[i] + Matrix3::new(yy + zz, xy, xz, xy, xx + zz, yz, xz, yz, xx + yy);
        ws.composite_mass[i] = mass;
        ws.composite_first_moment[i] = first_moment;
        ws.composite_inertia[i] = inertia;
    }

    // The spatial motion of every joint at unit speed.
    for (i, constants) in chain.constants().iter().enumerate() {
        let (angular, linear) = unit_motion(constants.revolute, ws.axis[i], ws.origin[i]);
        ws.motion_angular[i] = angular;
        ws.motion_linear[i] = linear;
    }

    // For each joint i, the momentum (L about the origin, P) of composite body i moving
    // with joint i's unit motion, then its projection on the motion of every joint j ≤ i.
    for i in 0..n {
        let angular = ws.motion_angular[i];
        let linear = ws.motion_linear[i];
        let m = ws.composite_mass[i];
        let h = ws.composite_first_moment[i];
        let angular_momentum = ws.composite_inertia[i] * angular + h.cross(&linear);
        let linear_momentum = linear * m + angular.cross(&h);
        for j in 0..=i {
            let value = ws.motion_angular[j].dot(&angular_momentum)
                + ws.motion_linear[j].dot(&linear_momentum);
            ws.mass_matrix[(i, j)] = value;
            ws.mass_matrix[(j, i)] = value;
        }
    }
}

/// The spatial motion of a joint at unit speed: angular velocity and the velocity of the
/// body point that is at the world origin.
#[inline]
fn unit_motion(
    revolute: bool,
    axis: Vector3<f64>,
    origin: Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    if revolute {
        // v(0) = a × (0 − p) = p × a.
        (axis, origin.cross(&axis))
    } else {
        (Vector3::zeros(), axis)
    }
}

/// Fills the result from the stages already in the workspace, unless it is fresh.
pub(crate) fn fill_mass_matrix(chain: &Chain, ws: &mut Workspace) {
    if !ws.is_fresh(fresh::MASS_MATRIX) {
        compute(chain, ws);
        ws.fresh |= fresh::MASS_MATRIX;
    }
}
