//! The orientation of the tip: its rotation matrix, its unit quaternion and, for arms in
//! the x–y plane, its end angle φ.
//!
//! The angular rows of the task come from the algorithms already there: rows 3–5 of
//! [`jacobian`](super::jacobian) are the angular Jacobian `ω = J_ω(q) q̇` (3 × n, world
//! axes) and rows 3–5 of [`jdot_qd`](super::jdot_qd) its drift `J̇_ω q̇` (the angular
//! acceleration at q̈ = 0). [`Workspace::angular_jacobian`] and
//! [`Workspace::angular_jdot_qd`] view them. This file adds the orientation itself,
//! which the rotational fields of [`crate::field`] read.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};

use super::forward_kinematics::update_position;
use super::{Chain, RobotError, Workspace};

/// The orientation of the tip frame, world ← tip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orientation {
    /// The rotation matrix R: its columns are the tip frame's axes in world axes.
    pub matrix: Matrix3<f64>,
    /// The same rotation as a unit quaternion, in the hemisphere `w ≥ 0` (so that
    /// each rotation has one representative; at `w = 0` the first non-zero of
    /// x, y, z is positive).
    pub quaternion: UnitQuaternion<f64>,
}

impl Orientation {
    /// The quaternion's components `[w, x, y, z]` (the order of the trace and of
    /// `imp inspect`).
    pub fn wxyz(&self) -> [f64; 4] {
        let q = self.quaternion.quaternion();
        [q.w, q.i, q.j, q.k]
    }
}

/// Computes the orientation of the tip frame at joint positions `q` (rad or m, chain
/// order), world ← tip. Runs the position stage of
/// [`forward_kinematics`](super::forward_kinematics) unless it is up to date for `q`.
///
/// # Errors
///
/// As [`forward_kinematics`](super::forward_kinematics).
pub fn orientation(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<Orientation, RobotError> {
    update_position(chain, ws, q)?;
    Ok(ws.tip_orientation())
}

/// The unit quaternion of a rotation matrix, in the hemisphere `w ≥ 0` (see
/// [`Orientation::quaternion`]). `matrix` must be a rotation (orthonormal, det +1) up
/// to rounding; the quaternion is normalised.
pub fn quaternion_of(matrix: &Matrix3<f64>) -> UnitQuaternion<f64> {
    // nalgebra's conversion is Shepperd's method (branch on the largest of the trace
    // and the diagonal): accurate for every rotation, including half turns.
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*matrix));
    canonical(q)
}

/// `q` or `−q`, whichever lies in the hemisphere `w ≥ 0` (ties at `w = 0` broken by
/// the first non-zero of x, y, z): both are the same rotation.
pub fn canonical(q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let c = q.quaternion();
    let first = [c.w, c.i, c.j, c.k]
        .into_iter()
        .find(|v| *v != 0.0)
        .unwrap_or(1.0);
    if first < 0.0 {
        UnitQuaternion::new_unchecked(Quaternion::new(-c.w, -c.i, -c.j, -c.k))
    } else {
        q
    }
}

/// The end angle φ of an arm whose tip frame turns about the world z axis only (every
/// planar arm): the angle of the tip's x axis in the x–y plane, rad, counter-clockwise
/// seen from +z, in (−π, π]. For [`Chain::planar`] it is `Σ θᵢ` reduced to that range;
/// its rate is row 5 of the Jacobian, `φ̇ = Σ θ̇ᵢ`. For a tip that also tilts out of the
/// plane it is the angle of the x axis's projection.
pub fn end_angle(orientation: &Orientation) -> f64 {
    orientation.matrix[(1, 0)].atan2(orientation.matrix[(0, 0)])
}

impl Workspace {
    /// The orientation of the tip frame from the last evaluation at some q, world ← tip.
    pub fn tip_orientation(&self) -> Orientation {
        Orientation {
            matrix: self.tip_rotation,
            quaternion: quaternion_of(&self.tip_rotation),
        }
    }

    /// The 3 × n angular Jacobian `J_ω` of the tip: rows 3–5 of
    /// [`Workspace::jacobian`], mapping q̇ to the tip's angular velocity ω in rad/s,
    /// world axes.
    pub fn angular_jacobian(
        &self,
    ) -> nalgebra::MatrixView<'_, f64, nalgebra::U3, nalgebra::Dyn, nalgebra::U1, nalgebra::U6>
    {
        self.jacobian.fixed_rows::<3>(3)
    }

    /// The angular part of J̇q̇: the tip's angular acceleration at q̈ = 0, rad/s², world
    /// axes (rows 3–5 of [`Workspace::jdot_qd`]).
    pub fn angular_jdot_qd(&self) -> nalgebra::Vector3<f64> {
        self.jdot_qd.fixed_rows::<3>(3).into_owned()
    }
}
