//! Robot algorithms against finite differences of simpler quantities, for every example arm.
//!
//! J = ∂X/∂q (and the angular rows from ∂R/∂q), J̇q̇ = d(J q̇)/dt along q̇, S = ∂U/∂q, and
//! C q̇ from the Lagrangian identity C(q, q̇)q̇ = İ q̇ − ½ ∂(q̇ᵀ I q̇)/∂q.

use imp_runtime::robot::{
    Chain, Joint, JointKind, PlanarLink, RigidBody, Workspace, coriolis, forward_kinematics,
    gravity_torque, jacobian, jdot_qd, mass_matrix, potential_energy,
};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Unit, Vector3};

/// Central-difference step; errors are O(h²) ≈ 1e-10 relative.
const H: f64 = 1e-5;

fn robots() -> Vec<(&'static str, Chain)> {
    let urdf = |text: &str, tip: &str| Chain::from_urdf_str(text, tip, None).unwrap();
    vec![
        ("oblique", oblique_chain()),
        (
            "planar3",
            Chain::planar(
                &[
                    PlanarLink::uniform(0.2, 1.0),
                    PlanarLink::uniform(0.4, 2.0),
                    PlanarLink {
                        length: 0.6,
                        mass: 3.0,
                        com: Some(0.45),
                        inertia: Some(0.05),
                    },
                ],
                Vector3::new(0.0, -9.81, 0.0),
            )
            .unwrap(),
        ),
        (
            "spherical",
            urdf(include_str!("../../examples/robots/spherical.urdf"), "tip"),
        ),
        (
            "panda",
            urdf(
                include_str!("../../examples/robots/panda.urdf"),
                "panda_hand_tcp",
            ),
        ),
        (
            "panda_ros",
            urdf(
                include_str!("../../examples/robots/panda_ros.urdf"),
                "panda_hand_tcp",
            )
            // A tilted gravity exercises every component.
            .with_gravity(Vector3::new(1.0, -2.0, -9.0))
            .unwrap(),
        ),
    ]
}

/// A chain with oblique revolute and prismatic axes and rotated placements.
fn oblique_chain() -> Chain {
    let body = |mass: f64, com: [f64; 3], diagonal: [f64; 3]| RigidBody {
        mass,
        com: Vector3::from(com),
        inertia: Matrix3::from_diagonal(&Vector3::from(diagonal)),
    };
    let joints = vec![
        Joint::new(
            "a",
            JointKind::Revolute,
            Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.3, -0.5, 0.2)),
            Unit::new_normalize(Vector3::new(1.0, 2.0, -0.5)),
        ),
        Joint::new(
            "b",
            JointKind::Prismatic,
            Isometry3::new(Vector3::new(0.0, 0.4, 0.1), Vector3::new(-0.4, 0.1, 0.9)),
            Unit::new_normalize(Vector3::new(-0.3, 0.2, 1.0)),
        ),
        Joint::new(
            "c",
            JointKind::Revolute,
            Isometry3::new(Vector3::new(0.25, 0.0, -0.1), Vector3::new(0.0, 1.1, 0.0)),
            Unit::new_normalize(Vector3::new(0.0, -1.0, 1.0)),
        ),
        Joint::new(
            "d",
            JointKind::Revolute,
            Isometry3::new(Vector3::new(0.0, 0.1, 0.2), Vector3::new(0.2, 0.0, 0.4)),
            Vector3::x_axis(),
        ),
    ];
    let bodies = vec![
        body(1.5, [0.1, 0.0, 0.05], [0.02, 0.03, 0.01]),
        body(0.8, [0.0, 0.1, 0.0], [0.005, 0.004, 0.006]),
        body(1.1, [0.05, -0.02, 0.1], [0.01, 0.012, 0.008]),
        body(0.6, [0.0, 0.03, 0.07], [0.004, 0.002, 0.003]),
    ];
    let tip = Isometry3::new(Vector3::new(0.1, 0.05, 0.2), Vector3::new(0.2, 0.3, -0.1));
    Chain::new(joints, bodies, tip, Vector3::new(0.5, -1.0, -9.7), "tool").unwrap()
}

/// Deterministic pseudo-random states in a box that avoids the joint limits' extremes.
fn states(n: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..4)
        .map(|_| {
            let q = (0..n).map(|_| 0.25 * next() * 4.0).collect();
            let qd = (0..n).map(|_| 1.5 * next()).collect();
            (q, qd)
        })
        .collect()
}

fn shifted(q: &[f64], direction: &[f64], step: f64) -> Vec<f64> {
    q.iter().zip(direction).map(|(a, b)| a + step * b).collect()
}

fn unit(n: usize, i: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[i] = 1.0;
    e
}

fn assert_close(what: &str, robot: &str, got: f64, expected: f64, tolerance: f64) {
    let scale = 1.0 + expected.abs();
    assert!(
        (got - expected).abs() <= tolerance * scale,
        "{robot}: {what}: got {got}, finite difference {expected}"
    );
}

#[test]
fn jacobian_is_the_derivative_of_the_tip_pose() {
    for (name, chain) in robots() {
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        for (q, _) in states(n) {
            let j = jacobian(&chain, &mut ws, &q).unwrap().clone();
            let rotation: Matrix3<f64> = *forward_kinematics(&chain, &mut ws, &q)
                .unwrap()
                .rotation
                .to_rotation_matrix()
                .matrix();
            for i in 0..n {
                let e = unit(n, i);
                let plus = forward_kinematics(&chain, &mut ws, &shifted(&q, &e, H)).unwrap();
                let minus = forward_kinematics(&chain, &mut ws, &shifted(&q, &e, -H)).unwrap();
                let velocity = (plus.translation.vector - minus.translation.vector) / (2.0 * H);
                // Ṙ Rᵀ = [ω]×.
                let r_dot = (plus.rotation.to_rotation_matrix().matrix()
                    - minus.rotation.to_rotation_matrix().matrix())
                    / (2.0 * H);
                let omega_cross = r_dot * rotation.transpose();
                let omega = Vector3::new(
                    omega_cross[(2, 1)],
                    omega_cross[(0, 2)],
                    omega_cross[(1, 0)],
                );
                for k in 0..3 {
                    assert_close("linear Jacobian", name, j[(k, i)], velocity[k], 1e-8);
                    assert_close("angular Jacobian", name, j[(3 + k, i)], omega[k], 1e-8);
                }
            }
        }
    }
}

#[test]
fn jdot_qd_is_the_derivative_of_j_qd_along_qd() {
    for (name, chain) in robots() {
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        for (q, qd) in states(n) {
            let a = *jdot_qd(&chain, &mut ws, &q, &qd).unwrap();
            let qd_vector = DVector::from_column_slice(&qd);
            let j_plus = jacobian(&chain, &mut ws, &shifted(&q, &qd, H))
                .unwrap()
                .clone();
            let j_minus = jacobian(&chain, &mut ws, &shifted(&q, &qd, -H))
                .unwrap()
                .clone();
            let expected = (j_plus - j_minus) / (2.0 * H) * qd_vector;
            for k in 0..6 {
                assert_close("J̇q̇", name, a[k], expected[k], 1e-7);
            }
        }
    }
}

#[test]
fn gravity_torque_is_the_gradient_of_the_potential() {
    for (name, chain) in robots() {
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        for (q, _) in states(n) {
            let s = gravity_torque(&chain, &mut ws, &q).unwrap().clone();
            for i in 0..n {
                let e = unit(n, i);
                let plus = potential_energy(&chain, &mut ws, &shifted(&q, &e, H)).unwrap();
                let minus = potential_energy(&chain, &mut ws, &shifted(&q, &e, -H)).unwrap();
                assert_close("S = ∂U/∂q", name, s[i], (plus - minus) / (2.0 * H), 1e-8);
            }
        }
    }
}

#[test]
fn coriolis_satisfies_the_lagrangian_identity() {
    for (name, chain) in robots() {
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        for (q, qd) in states(n) {
            let c = coriolis(&chain, &mut ws, &q, &qd).unwrap().clone();
            let qd_vector = DVector::from_column_slice(&qd);

            // İ q̇, with İ the derivative of I along the motion q̇.
            let m_plus = mass_matrix(&chain, &mut ws, &shifted(&q, &qd, H))
                .unwrap()
                .clone();
            let m_minus = mass_matrix(&chain, &mut ws, &shifted(&q, &qd, -H))
                .unwrap()
                .clone();
            let m_dot: DMatrix<f64> = (m_plus - m_minus) / (2.0 * H);
            let first = &m_dot * &qd_vector;

            // ½ ∂(q̇ᵀ I(q) q̇)/∂qᵢ.
            for i in 0..n {
                let e = unit(n, i);
                let energy = |ws: &mut Workspace, step: f64| {
                    let m = mass_matrix(&chain, ws, &shifted(&q, &e, step)).unwrap();
                    qd_vector.dot(&(m * &qd_vector))
                };
                let gradient = (energy(&mut ws, H) - energy(&mut ws, -H)) / (2.0 * H);
                assert_close("C q̇", name, c[i], first[i] - 0.5 * gradient, 1e-7);
            }
        }
    }
}
