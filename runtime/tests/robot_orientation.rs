//! The tip's orientation, angular Jacobian and angular J̇q̇ against independent truth:
//! finite differences of the quaternion of forward kinematics on every shipped URDF,
//! and closed forms for planar and spherical arms.

#[path = "common/robots.rs"]
mod robots;

use imp_runtime::robot::{
    Chain, PlanarLink, Workspace, end_angle, forward_kinematics, jacobian, jdot_qd, orientation,
    quaternion_of,
};
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Every shipped URDF, driven from its tip (`common/robots.rs`).
fn shipped_urdfs() -> Vec<(String, Chain)> {
    let mut files: Vec<_> = std::fs::read_dir(robots::robots_dir())
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "urdf"))
        .collect();
    files.sort();
    assert!(
        files.len() >= robots::TIPS.len(),
        "the shipped URDFs are missing"
    );
    files
        .iter()
        .map(|path| {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(path).unwrap();
            let tip = robots::tip_of(&name);
            let chain = Chain::from_urdf_str(&text, tip, None)
                .unwrap_or_else(|e| panic!("{name} (tip `{tip}`): {e}"));
            (name, chain)
        })
        .collect()
}

/// Deterministic pseudo-random states, joint values in (−1.5, 1.5) and rates in (−2, 2).
fn states(n: usize, count: usize, mut seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..count)
        .map(|_| {
            let q = (0..n).map(|_| 1.5 * next()).collect();
            let qd = (0..n).map(|_| 2.0 * next()).collect();
            (q, qd)
        })
        .collect()
}

fn along(q: &[f64], direction: &[f64], t: f64) -> Vec<f64> {
    q.iter().zip(direction).map(|(a, b)| a + t * b).collect()
}

/// The quaternion of forward kinematics at `q`, straight from the pose nalgebra builds.
fn fk_quaternion(chain: &Chain, ws: &mut Workspace, q: &[f64]) -> Quaternion<f64> {
    *forward_kinematics(chain, ws, q)
        .unwrap()
        .rotation
        .quaternion()
}

/// `b` or `−b`, whichever is nearer `a`: the same rotation on the same sheet.
fn aligned(a: &Quaternion<f64>, b: Quaternion<f64>) -> Quaternion<f64> {
    if a.dot(&b) < 0.0 { -b } else { b }
}

/// The angular velocity along the joint path `q + t·direction` at t = 0, from central
/// differences of the quaternion: ω = 2 (dQ/dt) Q* (its vector part), world axes.
fn omega_by_difference(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    direction: &[f64],
    h: f64,
) -> Vector3<f64> {
    let centre = fk_quaternion(chain, ws, q);
    let plus = aligned(&centre, fk_quaternion(chain, ws, &along(q, direction, h)));
    let minus = aligned(&centre, fk_quaternion(chain, ws, &along(q, direction, -h)));
    let rate = (plus - minus) / (2.0 * h);
    (rate * centre.conjugate()).vector() * 2.0
}

fn assert_close(what: &str, robot: &str, got: f64, expected: f64, tolerance: f64) {
    assert!(
        (got - expected).abs() <= tolerance * (1.0 + expected.abs()),
        "{robot}: {what}: got {got}, expected {expected}"
    );
}

#[test]
fn orientation_is_the_rotation_of_forward_kinematics_in_one_hemisphere() {
    for (name, chain) in shipped_urdfs() {
        let mut ws = Workspace::new(&chain);
        for (q, _) in states(chain.n_joints(), 8, 0x9e37_79b9_7f4a_7c15) {
            let pose = forward_kinematics(&chain, &mut ws, &q).unwrap();
            let o = orientation(&chain, &mut ws, &q).unwrap();
            let from_quaternion = o.quaternion.to_rotation_matrix();
            let expected = pose.rotation.to_rotation_matrix();
            for (a, b) in from_quaternion
                .matrix()
                .iter()
                .zip(expected.matrix().iter())
            {
                assert_close("quaternion's rotation", &name, *a, *b, 1e-12);
            }
            assert_eq!(o.matrix, *ws.tip_rotation(), "{name}");
            let [w, x, y, z] = o.wxyz();
            assert!(w >= 0.0, "{name}: w = {w}");
            assert!(
                (w * w + x * x + y * y + z * z - 1.0).abs() < 1e-14,
                "{name}"
            );
        }
    }
}

#[test]
fn angular_jacobian_is_the_quaternion_rate_on_every_shipped_urdf() {
    let h = 1e-6;
    for (name, chain) in shipped_urdfs() {
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        for (q, qd) in states(n, 8, 0x2545_f491_4f6c_dd1d) {
            jacobian(&chain, &mut ws, &q).unwrap();
            let angular = ws.angular_jacobian().into_owned();
            assert_eq!(angular.nrows(), 3);
            assert_eq!(angular.ncols(), n);
            // Column by column, and along a random direction (J_ω q̇).
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                let omega = omega_by_difference(&chain, &mut ws, &q, &e, h);
                for k in 0..3 {
                    assert_close("J_ω column", &name, angular[(k, i)], omega[k], 1e-8);
                }
            }
            let omega = omega_by_difference(&chain, &mut ws, &q, &qd, h);
            let mapped = angular * nalgebra::DVector::from_column_slice(&qd);
            for k in 0..3 {
                assert_close("J_ω q̇", &name, mapped[k], omega[k], 1e-8);
            }
        }
    }
}

/// `J̇_ω q̇` is the angular acceleration along `q(t) = q + t q̇` (q̈ = 0). The truth here
/// uses forward kinematics alone: ω(t) by differences of the quaternion, then ω̇ by a
/// difference of ω(t), never the Jacobian.
#[test]
fn angular_jdot_qd_is_the_angular_acceleration_on_every_shipped_urdf() {
    let (outer, inner) = (1e-4, 1e-6);
    for (name, chain) in shipped_urdfs() {
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        for (q, qd) in states(n, 8, 0x51_7cc1_b727_220a) {
            let drift = jdot_qd(&chain, &mut ws, &q, &qd)
                .unwrap()
                .fixed_rows::<3>(3)
                .into_owned();
            assert_eq!(drift, ws.angular_jdot_qd());
            let plus = omega_by_difference(&chain, &mut ws, &along(&q, &qd, outer), &qd, inner);
            let minus = omega_by_difference(&chain, &mut ws, &along(&q, &qd, -outer), &qd, inner);
            let expected = (plus - minus) / (2.0 * outer);
            for k in 0..3 {
                assert_close("J̇_ω q̇", &name, drift[k], expected[k], 1e-5);
            }
        }
    }
}

/// The paper's 1:2:3 arm: the end angle is Σθ, the quaternion a turn of Σθ about z,
/// the angular Jacobian rows (0…0; 0…0; 1…1) and the angular drift zero.
#[test]
fn planar_arm_orientation_has_the_closed_form() {
    let chain = Chain::planar(
        &[
            PlanarLink::uniform(0.2, 1.0),
            PlanarLink::uniform(0.4, 2.0),
            PlanarLink::uniform(0.6, 3.0),
        ],
        Vector3::new(0.0, -9.81, 0.0),
    )
    .unwrap();
    let mut ws = Workspace::new(&chain);
    for (q, qd) in states(3, 16, 0x1234_5678_9abc_def1) {
        let sum: f64 = q.iter().sum();
        let o = orientation(&chain, &mut ws, &q).unwrap();
        let wrapped =
            (sum + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!((end_angle(&o) - wrapped).abs() < 1e-12, "φ = Σθ at {q:?}");
        let [w, x, y, z] = o.wxyz();
        let (half_sin, half_cos) = (sum / 2.0).sin_cos();
        let sign = if half_cos < 0.0 { -1.0 } else { 1.0 };
        assert!((w - sign * half_cos).abs() < 1e-12);
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
        assert!((z - sign * half_sin).abs() < 1e-12);
        jdot_qd(&chain, &mut ws, &q, &qd).unwrap();
        jacobian(&chain, &mut ws, &q).unwrap();
        let angular = ws.angular_jacobian();
        for i in 0..3 {
            assert_eq!(angular[(0, i)], 0.0);
            assert_eq!(angular[(1, i)], 0.0);
            assert_eq!(angular[(2, i)], 1.0);
        }
        assert_eq!(ws.angular_jdot_qd(), Vector3::zeros());
    }
}

/// The spherical arm's tip turns by yaw about z, then by pitch about −y:
/// R = Rz(q₁) Ry(−q₂), whatever the reach; ω = q̇₁ z − q̇₂ (Rz(q₁) y).
#[test]
fn spherical_arm_orientation_has_the_closed_form() {
    let text = include_str!("../../examples/robots/spherical.urdf");
    let chain = Chain::from_urdf_str(text, "tip", None).unwrap();
    let mut ws = Workspace::new(&chain);
    for (q, qd) in states(3, 16, 0x0dd_ba11_cafe_f00d) {
        let o = orientation(&chain, &mut ws, &q).unwrap();
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), q[0])
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -q[1]);
        for (a, b) in o.matrix.iter().zip(expected.matrix().iter()) {
            assert!((a - b).abs() < 1e-12, "R at {q:?}");
        }
        jacobian(&chain, &mut ws, &q).unwrap();
        let omega = ws.angular_jacobian() * nalgebra::DVector::from_column_slice(&qd);
        let pitch_axis = Rotation3::from_axis_angle(&Vector3::z_axis(), q[0]) * Vector3::y();
        let expected = Vector3::z() * qd[0] - pitch_axis * qd[1];
        assert!((Vector3::new(omega[0], omega[1], omega[2]) - expected).norm() < 1e-12);
    }
}

/// The quaternion of a rotation matrix near and at half turns (where the trace is −1
/// and a trace-only formula divides by zero), against the axis–angle it was built from.
#[test]
fn quaternion_of_half_turns_is_exact() {
    let axes = [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.3, -0.4, 0.86),
        Vector3::new(-0.7, 0.1, -0.2),
    ];
    for axis in axes {
        let axis = nalgebra::Unit::new_normalize(axis);
        for angle in [
            0.0,
            1e-9,
            0.5,
            3.0,
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI,
        ] {
            let truth = UnitQuaternion::from_axis_angle(&axis, angle);
            let matrix: Matrix3<f64> = *truth.to_rotation_matrix().matrix();
            let q = quaternion_of(&matrix);
            let t = truth.quaternion();
            let same = (q.quaternion() - t).norm().min((q.quaternion() + t).norm());
            assert!(
                same < 1e-12,
                "axis {axis:?}, angle {angle}: {q:?} vs {truth:?}"
            );
            assert!(q.w >= 0.0);
        }
    }
}
