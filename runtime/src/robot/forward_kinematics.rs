//! Forward kinematics X = L(q): the pose of every body and of the tip in the world frame.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::chain::JointConstants;
use super::workspace::{check_joint_vector, fresh, same_values};
use super::{Chain, RobotError, Workspace};

/// Computes the world pose of the tip frame at joint positions `q` (rad or m, chain order).
///
/// The tip origin is X = L(q) of the paper (Appendix I). Also fills the position stage
/// every other algorithm reads: body orientations and origins, joint axes, centres of mass
/// and world-axis inertias.
///
/// # Errors
///
/// [`RobotError::WrongJointCount`] or [`RobotError::NonFinite`] for a bad `q`,
/// [`RobotError::WorkspaceMismatch`] for a workspace of another size.
pub fn forward_kinematics(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<Isometry3<f64>, RobotError> {
    update_position(chain, ws, q)?;
    Ok(ws.tip())
}

/// Runs the position stage unless it is already up to date for `chain` and `q`.
pub(crate) fn update_position(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<(), RobotError> {
    ws.adopt(chain)?;
    if ws.is_fresh(fresh::POSITION) && same_values(q, &ws.q) {
        return Ok(());
    }
    check_joint_vector("q", q, ws.n)?;
    ws.fresh = 0;
    ws.q.copy_from_slice(q);

    // Walk from the base to the tip, composing each joint's fixed placement and motion.
    let mut parent_rotation = Matrix3::identity();
    let mut parent_origin = Vector3::zeros();
    for (i, (constants, body)) in chain.constants().iter().zip(chain.bodies()).enumerate() {
        // Most placements (every planar one) do not rotate: skip the product then.
        let joint_rotation = if constants.placement_rotates {
            parent_rotation * constants.placement_rotation
        } else {
            parent_rotation
        };
        let joint_origin = parent_origin + parent_rotation * constants.placement_translation;
        let axis = joint_rotation * constants.axis;
        let (rotation, origin) = if constants.revolute {
            (rotate(&joint_rotation, constants, q[i]), joint_origin)
        } else {
            (joint_rotation, joint_origin + axis * q[i])
        };
        ws.rotation[i] = rotation;
        ws.origin[i] = origin;
        ws.axis[i] = axis;
        ws.com[i] = origin + rotation * body.com;
        ws.inertia[i] = if constants.inertia_diagonal {
            diagonal_congruence(&rotation, &body.inertia)
        } else {
            congruence(&rotation, &body.inertia)
        };
        parent_rotation = rotation;
        parent_origin = origin;
    }

    // The tip frame is fixed in the last body.
    ws.tip_rotation = if chain.tip_rotates() {
        parent_rotation * chain.tip_rotation()
    } else {
        parent_rotation
    };
    ws.tip_position = parent_origin + parent_rotation * chain.tip().translation.vector;
    ws.fresh = fresh::POSITION;
    Ok(())
}

/// `frame · exp([a]× θ)`: the joint frame turned by θ about its axis `a`.
#[inline]
fn rotate(frame: &Matrix3<f64>, constants: &JointConstants, angle: f64) -> Matrix3<f64> {
    let (sin, cos) = angle.sin_cos();
    match constants.coordinate_axis {
        // About a coordinate axis only two columns of the frame mix.
        Some((axis, sign)) => {
            let sin = sin * sign;
            match axis {
                0 => turn::<1, 2>(frame, cos, sin),
                1 => turn::<2, 0>(frame, cos, sin),
                _ => turn::<0, 1>(frame, cos, sin),
            }
        }
        // Rodrigues' formula: exp([a]× θ) = I + sin θ [a]× + (1 − cos θ) [a]×².
        None => {
            frame
                * (Matrix3::identity()
                    + constants.axis_cross * sin
                    + constants.axis_cross_squared * (1.0 - cos))
        }
    }
}

/// `frame` turned by the angle (cos, sin) about its third axis, the one that is neither
/// `A` nor `B`: column A becomes `cos·a + sin·b`, column B becomes `cos·b − sin·a`.
#[inline(always)]
fn turn<const A: usize, const B: usize>(frame: &Matrix3<f64>, cos: f64, sin: f64) -> Matrix3<f64> {
    let mut turned = *frame;
    for row in 0..3 {
        let (a, b) = (frame[(row, A)], frame[(row, B)]);
        turned[(row, A)] = cos * a + sin * b;
        turned[(row, B)] = cos * b - sin * a;
    }
    turned
}

/// `R I Rᵀ` for a symmetric `I`, computing each of the six distinct entries once.
#[inline]
fn congruence(rotation: &Matrix3<f64>, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let ri = rotation * inertia;
    let entry = |r: usize, c: usize| ri.row(r).dot(&rotation.row(c));
    let (xx, yy, zz) = (entry(0, 0), entry(1, 1), entry(2, 2));
    let (xy, xz, yz) = (entry(0, 1), entry(0, 2), entry(1, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// `R I Rᵀ` for a diagonal `I = diag(λ)`: the sum of `λₖ rₖ rₖᵀ` over the columns `rₖ` of
/// `R` whose moment is not zero.
#[inline]
fn diagonal_congruence(rotation: &Matrix3<f64>, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let (mut xx, mut yy, mut zz, mut xy, mut xz, mut yz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..3 {
        let moment = inertia[(k, k)];
        if moment != 0.0 {
            let r = rotation.column(k);
            let scaled = r * moment;
            xx += scaled.x * r.x;
            yy += scaled.y * r.y;
            zz += scaled.z * r.z;
            xy += scaled.x * r.y;
            xz += scaled.x * r.z;
            yz += scaled.y * r.z;
        }
    }
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}
