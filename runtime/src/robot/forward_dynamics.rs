//! Forward dynamics q̈ = I⁻¹(τ − C q̇ − S − V(q̇)) of eq. (11), by Cholesky factorisation.

use nalgebra::DVector;

use super::cholesky::{backward_substitute, factor_in_place, forward_substitute};
use super::mass_matrix::mass_matrix;
use super::workspace::{check_joint_vector, fresh};
use super::{Chain, RobotError, Workspace, coriolis, friction_torque, gravity_torque};

/// Computes the joint acceleration q̈ (rad/s² or m/s²) that joint torques `tau` (N·m or N)
/// produce at state (`q`, `qd`): eq. (11) solved for dω/dt, with T_act + T_int = `tau`.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics) for `q`, `qd` and `tau`;
/// [`RobotError::SingularInertia`] when I(q) is not positive definite.
pub fn forward_dynamics<'w>(
    chain: &Chain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>, RobotError> {
    ws.adopt(chain)?;
    check_joint_vector("τ", tau, ws.n)?;
    update_cholesky(chain, ws, q)?;
    coriolis(chain, ws, q, qd)?;
    gravity_torque(chain, ws, q)?;
    friction_torque(chain, ws, qd)?;

    // The right-hand side τ − C q̇ − S − V, then two triangular solves.
    for (i, torque) in tau.iter().enumerate() {
        ws.qdd[i] = torque - ws.coriolis[i] - ws.gravity[i] - ws.friction[i];
    }
    forward_substitute(&ws.cholesky, ws.qdd.as_mut_slice());
    backward_substitute(&ws.cholesky, ws.qdd.as_mut_slice());
    Ok(&ws.qdd)
}

/// Overwrites `values` (a joint-space force, N·m or N) with I(q)⁻¹ `values`: the joint
/// acceleration that force causes from rest, Y = I⁻¹ being the mobility of Appendix I.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics); [`RobotError::WrongJointCount`]
/// for `values` of the wrong length; [`RobotError::SingularInertia`].
pub fn solve_mass_matrix(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    values: &mut [f64],
) -> Result<(), RobotError> {
    ws.adopt(chain)?;
    if values.len() != ws.n {
        return Err(RobotError::WrongJointCount {
            what: "force",
            expected: ws.n,
            got: values.len(),
        });
    }
    update_cholesky(chain, ws, q)?;
    forward_substitute(&ws.cholesky, values);
    backward_substitute(&ws.cholesky, values);
    Ok(())
}

/// Factors I(q) = L Lᵀ into the workspace unless the factor is already up to date.
pub(crate) fn update_cholesky(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<(), RobotError> {
    mass_matrix(chain, ws, q)?;
    if !ws.is_fresh(fresh::CHOLESKY) {
        ws.cholesky.copy_from(&ws.mass_matrix);
        if let Err(pivot) = factor_in_place(&mut ws.cholesky) {
            return Err(RobotError::SingularInertia {
                joints: singular_joints(chain, ws, pivot),
            });
        }
        ws.fresh |= fresh::CHOLESKY;
    }
    Ok(())
}

/// Which joints make I(q) singular, in words: those whose diagonal entry is zero (they
/// move no mass and no rotational inertia: a massless end link, a point mass on its own
/// axis), or else the joint at the failed Cholesky pivot, whose motion moves only what
/// the joints before it move. Runs only on the error path, so it may allocate.
fn singular_joints(chain: &Chain, ws: &Workspace, pivot: usize) -> String {
    let names: Vec<&str> = chain.joint_names().collect();
    let scale = (0..ws.n)
        .map(|i| ws.mass_matrix[(i, i)].abs())
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    let quote = |i: usize| format!("`{}`", names.get(i).copied().unwrap_or("?"));
    let non_finite: Vec<String> = (0..ws.n)
        .filter(|&i| !ws.mass_matrix.row(i).iter().all(|x| x.is_finite()))
        .map(quote)
        .collect();
    if !non_finite.is_empty() {
        return format!("its entries for {} are not finite", non_finite.join(", "));
    }
    let still: Vec<String> = (0..ws.n)
        .filter(|&i| ws.mass_matrix[(i, i)] <= scale * 1e-14)
        .map(quote)
        .collect();
    match still.len() {
        0 => format!(
            "joint {} moves nothing that the joints before it do not",
            quote(pivot)
        ),
        1 => format!("joint {} moves no mass or inertia", still[0]),
        _ => format!("joints {} move no mass or inertia", still.join(", ")),
    }
}
