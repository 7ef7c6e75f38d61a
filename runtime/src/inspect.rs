//! What `imp inspect` and `imp_robot.inspect` report of an arm at a joint state:
//! kinematics and dynamics of eq. (12) in one record, computed once here for both.

use nalgebra::Vector3;
use serde::Serialize;

use crate::robot::{
    self, Chain, RobotError, Workspace, coriolis, gravity_torque, gyration, jacobian, jdot_qd,
    mass_matrix, mobility,
};

/// Everything inspected, SI units, world frame; matrices are lists of rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inspection {
    /// Joint names in chain order.
    pub joints: Vec<String>,
    /// Tip origin X = L(q) plus the arm's base, m.
    pub position: [f64; 3],
    /// Translational Jacobian J(q), 3 × n (m/s per joint unit/s).
    pub jacobian: Vec<Vec<f64>>,
    /// J̇q̇ at the tip origin, m/s².
    pub jdot_qd: [f64; 3],
    /// The tip's orientation, world ← tip (issue 12).
    pub orientation: InspectedOrientation,
    /// Angular Jacobian J_ω(q), 3 × n (rad/s per joint unit/s), world axes.
    pub jacobian_angular: Vec<Vec<f64>>,
    /// The angular part of J̇q̇: the tip's angular acceleration at q̈ = 0, rad/s².
    pub jdot_qd_angular: [f64; 3],
    /// Joint-space inertia I(q), n × n.
    pub mass_matrix: Vec<Vec<f64>>,
    /// C(q, q̇)q̇, N·m or N per joint.
    pub coriolis: Vec<f64>,
    /// S(q), the torque that holds the arm still against gravity.
    pub gravity: Vec<f64>,
    /// W = J I⁻¹ Jᵀ, 1/kg (eq. 14).
    pub mobility: [[f64; 3]; 3],
    /// The ellipsoid of gyration.
    pub gyration: Gyration,
}

/// The tip's orientation, world ← tip.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InspectedOrientation {
    /// The unit quaternion `[w, x, y, z]`, w ≥ 0.
    pub quaternion: [f64; 4],
    /// The rotation matrix, as rows.
    pub matrix: [[f64; 3]; 3],
}

/// The eigen-decomposition of W.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gyration {
    /// Eigenvalues of W, ascending, 1/kg.
    pub eigenvalues: [f64; 3],
    /// `axes[i]` is the unit eigenvector of `eigenvalues[i]`.
    pub axes: [[f64; 3]; 3],
}

/// `x` with a negative zero turned positive, so that reports never show `-0`.
fn positive_zero(x: f64) -> f64 {
    x + 0.0
}

/// Evaluates every inspected quantity of `chain` at (`q`, `qd`); `base` (m, world
/// frame) is added to the tip position (a task's arm may stand away from the origin).
///
/// # Errors
///
/// [`RobotError`] (E08xx) for a state of the wrong size.
pub fn inspect(
    chain: &Chain,
    base: &Vector3<f64>,
    q: &[f64],
    qd: &[f64],
) -> Result<Inspection, RobotError> {
    let mut ws = Workspace::new(chain);
    let tip = robot::forward_kinematics(chain, &mut ws, q)?
        .translation
        .vector
        + base;
    let full = jacobian(chain, &mut ws, q)?.clone();
    let j = full.fixed_rows::<3>(0).into_owned();
    let j_angular = full.fixed_rows::<3>(3).into_owned();
    let orientation = ws.tip_orientation();
    let drift = *jdot_qd(chain, &mut ws, q, qd)?;
    let a = drift.fixed_rows::<3>(0).into_owned();
    let a_angular = drift.fixed_rows::<3>(3).into_owned();
    let m = mass_matrix(chain, &mut ws, q)?.clone();
    let c = coriolis(chain, &mut ws, q, qd)?.clone();
    let s = gravity_torque(chain, &mut ws, q)?.clone();
    let w = *mobility(chain, &mut ws, q)?;
    let g = *gyration(chain, &mut ws, q)?;
    let rows = |rows: usize, cols: usize, at: &dyn Fn(usize, usize) -> f64| {
        (0..rows)
            .map(|r| (0..cols).map(|c| positive_zero(at(r, c))).collect())
            .collect()
    };
    let n = chain.n_joints();
    Ok(Inspection {
        joints: chain.joint_names().map(str::to_string).collect(),
        position: [tip.x, tip.y, tip.z].map(positive_zero),
        jacobian: rows(3, n, &|r, c| j[(r, c)]),
        jdot_qd: [a.x, a.y, a.z].map(positive_zero),
        orientation: InspectedOrientation {
            quaternion: {
                let o = orientation.quaternion.quaternion();
                [o.w, o.i, o.j, o.k].map(positive_zero)
            },
            matrix: std::array::from_fn(|r| {
                std::array::from_fn(|c| positive_zero(orientation.matrix[(r, c)]))
            }),
        },
        jacobian_angular: rows(3, n, &|r, c| j_angular[(r, c)]),
        jdot_qd_angular: [a_angular.x, a_angular.y, a_angular.z].map(positive_zero),
        mass_matrix: rows(n, n, &|r, c| m[(r, c)]),
        coriolis: c.iter().copied().map(positive_zero).collect(),
        gravity: s.iter().copied().map(positive_zero).collect(),
        mobility: std::array::from_fn(|r| std::array::from_fn(|c| positive_zero(w[(r, c)]))),
        gyration: Gyration {
            eigenvalues: std::array::from_fn(|k| positive_zero(g.eigenvalues[k])),
            axes: std::array::from_fn(|k| std::array::from_fn(|r| positive_zero(g.axes[(r, k)]))),
        },
    })
}

impl Inspection {
    /// The name of the first quantity with a value that is not finite, if any: finite
    /// joint values can still overflow the model's arithmetic (`q̇ = 1e308`), and such
    /// a result is refused, never reported as NaN.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        fn finite<'a>(mut values: impl Iterator<Item = &'a f64>) -> bool {
            values.all(|v| v.is_finite())
        }
        let checks: [(&'static str, bool); 11] = [
            ("the tip position", finite(self.position.iter())),
            ("the Jacobian", finite(self.jacobian.iter().flatten())),
            ("J̇q̇", finite(self.jdot_qd.iter())),
            (
                "the tip orientation",
                finite(self.orientation.quaternion.iter())
                    && finite(self.orientation.matrix.iter().flatten()),
            ),
            (
                "the angular Jacobian",
                finite(self.jacobian_angular.iter().flatten()),
            ),
            ("the angular J̇q̇", finite(self.jdot_qd_angular.iter())),
            (
                "the inertia I(q)",
                finite(self.mass_matrix.iter().flatten()),
            ),
            ("the Coriolis torque C(q, q̇)q̇", finite(self.coriolis.iter())),
            ("the gravity torque S(q)", finite(self.gravity.iter())),
            ("the mobility W", finite(self.mobility.iter().flatten())),
            (
                "the ellipsoid of gyration",
                finite(self.gyration.eigenvalues.iter())
                    && finite(self.gyration.axes.iter().flatten()),
            ),
        ];
        checks.iter().find(|(_, ok)| !ok).map(|(what, _)| *what)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planar two-link arm of unit links at q = (0, π/2): closed forms.
    #[test]
    fn a_two_link_arm_at_a_right_angle() {
        let link = robot::PlanarLink::uniform(1.0, 1.0);
        let chain = Chain::planar(&[link, link], Vector3::new(0.0, -9.81, 0.0)).expect("a chain");
        let base = Vector3::new(0.5, 0.0, 0.0);
        let r = inspect(
            &chain,
            &base,
            &[0.0, std::f64::consts::FRAC_PI_2],
            &[0.0, 0.0],
        )
        .expect("inspected");
        // The tip at (1, 1) from the shoulder, plus the base.
        assert!((r.position[0] - 1.5).abs() < 1e-12 && (r.position[1] - 1.0).abs() < 1e-12);
        // J = [[-sin q1 - sin(q1+q2), -sin(q1+q2)], [cos q1 + cos(q1+q2), cos(q1+q2)]].
        assert!((r.jacobian[0][0] + 1.0).abs() < 1e-12 && (r.jacobian[0][1] + 1.0).abs() < 1e-12);
        assert!((r.jacobian[1][0] - 1.0).abs() < 1e-12 && r.jacobian[1][1].abs() < 1e-12);
        assert!(r.first_non_finite().is_none());
        assert_eq!(r.joints.len(), 2);
        // No negative zero survives.
        assert!(
            r.jacobian
                .iter()
                .flatten()
                .all(|v| !(*v == 0.0 && v.is_sign_negative()))
        );
    }
}
