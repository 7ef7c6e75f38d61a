//! Robot models against closed-form equations: the planar 2-link arm and the spherical arm.

use approx::assert_relative_eq;
use imp_runtime::robot::{
    self, Chain, PlanarLink, RigidBody, SphericalArm, Workspace, coriolis, forward_kinematics,
    gravity_torque, gyration, jacobian, jdot_qd, mass_matrix, mobility,
};
use nalgebra::{Matrix2, Matrix3, Vector3};

const L1: f64 = 0.5;
const L2: f64 = 0.4;
const M1: f64 = 2.0;
const M2: f64 = 1.5;
const G: f64 = 9.81;

fn two_link() -> Chain {
    Chain::planar(
        &[PlanarLink::uniform(L1, M1), PlanarLink::uniform(L2, M2)],
        Vector3::new(0.0, -G, 0.0),
    )
    .unwrap()
}

/// The textbook equations of a planar two-link arm of uniform rods in a vertical plane
/// (gravity along −y), e.g. Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, §7.
struct ClosedForm {
    position: [f64; 2],
    jacobian: [[f64; 2]; 2],
    jdot_qd: [f64; 2],
    mass: [[f64; 2]; 2],
    coriolis: [f64; 2],
    gravity: [f64; 2],
}

fn closed_form(q: [f64; 2], qd: [f64; 2]) -> ClosedForm {
    let (lc1, lc2) = (L1 / 2.0, L2 / 2.0);
    let (i1, i2) = (M1 * L1 * L1 / 12.0, M2 * L2 * L2 / 12.0);
    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let m11 = M1 * lc1 * lc1 + i1 + M2 * (L1 * L1 + lc2 * lc2 + 2.0 * L1 * lc2 * c2) + i2;
    let m12 = M2 * (lc2 * lc2 + L1 * lc2 * c2) + i2;
    let m22 = M2 * lc2 * lc2 + i2;
    let h = M2 * L1 * lc2 * s2;
    let w = qd[0] + qd[1];
    ClosedForm {
        position: [L1 * c1 + L2 * c12, L1 * s1 + L2 * s12],
        jacobian: [
            [-L1 * s1 - L2 * s12, -L2 * s12],
            [L1 * c1 + L2 * c12, L2 * c12],
        ],
        jdot_qd: [
            -L1 * c1 * qd[0] * qd[0] - L2 * c12 * w * w,
            -L1 * s1 * qd[0] * qd[0] - L2 * s12 * w * w,
        ],
        mass: [[m11, m12], [m12, m22]],
        coriolis: [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        ],
        gravity: [
            (M1 * lc1 + M2 * L1) * G * c1 + M2 * lc2 * G * c12,
            M2 * lc2 * G * c12,
        ],
    }
}

const STATES: [([f64; 2], [f64; 2]); 5] = [
    ([0.3, -0.7], [0.5, 1.1]),
    ([0.0, 0.0], [0.0, 0.0]),
    ([1.2, 2.1], [-2.0, 0.3]),
    ([-2.5, -1.0], [3.0, -4.0]),
    ([3.0, 2.9], [0.1, 0.2]),
];

#[test]
fn two_link_matches_closed_form() {
    let chain = two_link();
    let mut ws = Workspace::new(&chain);
    for (q, qd) in STATES {
        let expected = closed_form(q, qd);
        let tip = forward_kinematics(&chain, &mut ws, &q)
            .unwrap()
            .translation
            .vector;
        assert_relative_eq!(tip.x, expected.position[0], epsilon = 1e-14);
        assert_relative_eq!(tip.y, expected.position[1], epsilon = 1e-14);
        assert_eq!(tip.z, 0.0);

        let j = jacobian(&chain, &mut ws, &q).unwrap().clone();
        for row in 0..2 {
            for col in 0..2 {
                assert_relative_eq!(j[(row, col)], expected.jacobian[row][col], epsilon = 1e-14);
            }
        }
        // Planar: no z velocity; every angular velocity is along z at unit rate.
        for col in 0..2 {
            assert_eq!(j[(2, col)], 0.0);
            assert_relative_eq!(j[(5, col)], 1.0, epsilon = 1e-15);
            assert_relative_eq!(j[(3, col)], 0.0, epsilon = 1e-15);
        }

        let a = *jdot_qd(&chain, &mut ws, &q, &qd).unwrap();
        assert_relative_eq!(a[0], expected.jdot_qd[0], epsilon = 1e-13);
        assert_relative_eq!(a[1], expected.jdot_qd[1], epsilon = 1e-13);
        assert_relative_eq!(a[2], 0.0, epsilon = 1e-15);

        let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
        for row in 0..2 {
            for col in 0..2 {
                assert_relative_eq!(m[(row, col)], expected.mass[row][col], epsilon = 1e-14);
            }
        }
        let c = coriolis(&chain, &mut ws, &q, &qd).unwrap().clone();
        let s = gravity_torque(&chain, &mut ws, &q).unwrap().clone();
        for i in 0..2 {
            assert_relative_eq!(c[i], expected.coriolis[i], epsilon = 1e-13);
            assert_relative_eq!(s[i], expected.gravity[i], epsilon = 1e-13);
        }
    }
}

#[test]
fn two_link_mobility_matches_closed_form() {
    let chain = two_link();
    let mut ws = Workspace::new(&chain);
    for (q, qd) in STATES {
        let expected = closed_form(q, qd);
        let j = Matrix2::new(
            expected.jacobian[0][0],
            expected.jacobian[0][1],
            expected.jacobian[1][0],
            expected.jacobian[1][1],
        );
        let m = Matrix2::new(
            expected.mass[0][0],
            expected.mass[0][1],
            expected.mass[1][0],
            expected.mass[1][1],
        );
        // The 2 × 2 inverse written out: adj(M) / det(M).
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        let y = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det;
        let w_expected = j * y * j.transpose();
        let w = *mobility(&chain, &mut ws, &q).unwrap();
        for row in 0..2 {
            for col in 0..2 {
                assert_relative_eq!(w[(row, col)], w_expected[(row, col)], epsilon = 1e-12);
            }
        }
        for k in 0..3 {
            assert_eq!(w[(2, k)], 0.0);
            assert_eq!(w[(k, 2)], 0.0);
        }

        // Eigenvalues of the symmetric 2 × 2 block, plus the zero of the z axis.
        let (a, b, d) = (w_expected[(0, 0)], w_expected[(0, 1)], w_expected[(1, 1)]);
        let mean = (a + d) / 2.0;
        let radius = (((a - d) / 2.0).powi(2) + b * b).sqrt();
        let g = *gyration(&chain, &mut ws, &q).unwrap();
        assert_relative_eq!(g.eigenvalues[0], 0.0, epsilon = 1e-12);
        assert_relative_eq!(g.eigenvalues[1], mean - radius, epsilon = 1e-12);
        assert_relative_eq!(g.eigenvalues[2], mean + radius, epsilon = 1e-12);
        if g.eigenvalues[1] > 1e-9 {
            // Not stretched or folded: the null direction is the plane normal alone.
            assert_relative_eq!(g.axes.column(0).into_owned(), Vector3::z(), epsilon = 1e-12);
        }
        // Each axis is an eigenvector of W.
        for k in 0..3 {
            let axis = g.axes.column(k).into_owned();
            assert_relative_eq!(w * axis, axis * g.eigenvalues[k], epsilon = 1e-12);
            assert_relative_eq!(axis.norm(), 1.0, epsilon = 1e-12);
        }
    }
}

#[test]
fn two_link_mobility_is_singular_when_stretched_or_folded() {
    let chain = two_link();
    let mut ws = Workspace::new(&chain);
    for elbow in [0.0, std::f64::consts::PI] {
        for shoulder in [0.0, 0.7, -2.0] {
            let q = [shoulder, elbow];
            let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
            let y = m.clone().try_inverse().unwrap();
            assert!(y.iter().all(|x| x.is_finite()));
            assert!(m.determinant() > 1e-3);
            let g = *gyration(&chain, &mut ws, &q).unwrap();
            // Only one direction (across the arm) can be accelerated.
            assert!(g.eigenvalues[1].abs() < 1e-12, "{:?}", g.eigenvalues);
            assert!(g.eigenvalues[2] > 0.1);
        }
    }
    // Away from the singularity the planar block has full rank.
    let g = *gyration(&chain, &mut ws, &[0.3, 1.0]).unwrap();
    assert!(g.eigenvalues[1] > 1e-2);
}

#[test]
fn planar_urdf_equals_planar_constructor() {
    let text = include_str!("../../examples/robots/planar2.urdf");
    let from_urdf = Chain::from_urdf_str(text, "tip", None)
        .unwrap()
        .with_gravity(Vector3::new(0.0, -G, 0.0))
        .unwrap();
    let built = two_link();
    let mut ws_urdf = Workspace::new(&from_urdf);
    let mut ws_built = Workspace::new(&built);
    assert_eq!(
        from_urdf.joint_names().collect::<Vec<_>>(),
        ["shoulder", "elbow"]
    );
    for (q, qd) in STATES {
        robot::tick(&from_urdf, &mut ws_urdf, &q, &qd).unwrap();
        robot::tick(&built, &mut ws_built, &q, &qd).unwrap();
        assert_relative_eq!(
            ws_urdf.tip_position(),
            ws_built.tip_position(),
            epsilon = 1e-14
        );
        assert_relative_eq!(ws_urdf.jacobian(), ws_built.jacobian(), epsilon = 1e-14);
        assert_relative_eq!(
            ws_urdf.mass_matrix(),
            ws_built.mass_matrix(),
            epsilon = 1e-14
        );
        assert_relative_eq!(ws_urdf.coriolis(), ws_built.coriolis(), epsilon = 1e-13);
        assert_relative_eq!(ws_urdf.gravity(), ws_built.gravity(), epsilon = 1e-13);
    }
}

fn spherical_arm() -> SphericalArm {
    SphericalArm {
        shoulder_height: 0.4,
        forearm_length: 0.6,
        turret: RigidBody {
            mass: 5.0,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * 0.05,
        },
        boom: RigidBody {
            mass: 2.0,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * 0.02,
        },
        forearm: RigidBody::uniform_rod(0.6, 3.0),
    }
}

#[test]
fn spherical_arm_matches_closed_form() {
    let arm = spherical_arm();
    let chain = Chain::spherical(&arm, Vector3::new(0.0, 0.0, -G)).unwrap();
    let mut ws = Workspace::new(&chain);
    for q in [[0.0f64, 0.0, 0.0], [0.7, 0.4, 0.1], [-2.0, -0.9, -0.15]] {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let r = q[2] + arm.forearm_length;
        let expected = Vector3::new(r * c1 * c2, r * s1 * c2, arm.shoulder_height + r * s2);
        let tip = forward_kinematics(&chain, &mut ws, &q)
            .unwrap()
            .translation
            .vector;
        assert_relative_eq!(tip, expected, epsilon = 1e-14);

        // Columns: ∂X/∂q₁, ∂X/∂q₂, ∂X/∂q₃ of the spherical coordinates.
        let j: Matrix3<f64> = jacobian(&chain, &mut ws, &q)
            .unwrap()
            .fixed_view::<3, 3>(0, 0)
            .into_owned();
        let expected_j = Matrix3::new(
            -r * s1 * c2,
            -r * c1 * s2,
            c1 * c2, //
            r * c1 * c2,
            -r * s1 * s2,
            s1 * c2, //
            0.0,
            r * c2,
            s2,
        );
        assert_relative_eq!(j, expected_j, epsilon = 1e-14);

        // Gravity: the forearm's centre of mass is at distance q₃ + L/2 from the shoulder.
        let rc = q[2] + arm.forearm_length / 2.0;
        let m3 = arm.forearm.mass;
        let s = gravity_torque(&chain, &mut ws, &q).unwrap().clone();
        assert_relative_eq!(s[0], 0.0, epsilon = 1e-13);
        assert_relative_eq!(s[1], m3 * G * rc * c2, epsilon = 1e-13);
        assert_relative_eq!(s[2], m3 * G * s2, epsilon = 1e-13);

        // Inertia: the slider's reach term and the boom pitch term, written out.
        let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
        let rod = m3 * arm.forearm_length.powi(2) / 12.0;
        let pitch = arm.boom.inertia[(1, 1)] + rod + m3 * rc * rc;
        assert_relative_eq!(m[(1, 1)], pitch, epsilon = 1e-13);
        assert_relative_eq!(m[(2, 2)], m3, epsilon = 1e-13);
        assert_relative_eq!(m[(1, 2)], 0.0, epsilon = 1e-13);
        assert_relative_eq!(m[(0, 2)], 0.0, epsilon = 1e-13);
        // Yaw: turret, boom (isotropic) and the tilted rod.
        let yaw = arm.turret.inertia[(2, 2)]
            + arm.boom.inertia[(2, 2)]
            + rod * c2 * c2
            + m3 * (rc * c2).powi(2);
        assert_relative_eq!(m[(0, 0)], yaw, epsilon = 1e-13);
    }
}

#[test]
fn spherical_urdf_equals_spherical_constructor() {
    let text = include_str!("../../examples/robots/spherical.urdf");
    let from_urdf = Chain::from_urdf_str(text, "tip", None).unwrap();
    let built = Chain::spherical(&spherical_arm(), Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let mut ws_urdf = Workspace::new(&from_urdf);
    let mut ws_built = Workspace::new(&built);
    let reach = &from_urdf.joints()[2];
    assert_eq!(reach.kind, imp_runtime::robot::JointKind::Prismatic);
    assert_eq!(reach.limits.lower, -0.2);
    assert_eq!(reach.limits.upper, 0.3);
    assert_eq!(reach.limits.effort, 200.0);
    assert_eq!(reach.limits.velocity, 0.5);
    assert_eq!(reach.damping, 5.0);
    assert_eq!(reach.friction, 1.0);
    for (q, qd) in [
        ([0.3, 0.2, 0.1], [0.5, -0.4, 0.2]),
        ([-1.0, 0.9, -0.1], [1.5, 0.3, -0.6]),
    ] {
        robot::tick(&from_urdf, &mut ws_urdf, &q, &qd).unwrap();
        robot::tick(&built, &mut ws_built, &q, &qd).unwrap();
        assert_relative_eq!(
            ws_urdf.tip_position(),
            ws_built.tip_position(),
            epsilon = 1e-14
        );
        assert_relative_eq!(ws_urdf.jacobian(), ws_built.jacobian(), epsilon = 1e-14);
        assert_relative_eq!(ws_urdf.jdot_qd(), ws_built.jdot_qd(), epsilon = 1e-13);
        assert_relative_eq!(
            ws_urdf.mass_matrix(),
            ws_built.mass_matrix(),
            epsilon = 1e-13
        );
        assert_relative_eq!(ws_urdf.coriolis(), ws_built.coriolis(), epsilon = 1e-13);
        assert_relative_eq!(ws_urdf.gravity(), ws_built.gravity(), epsilon = 1e-13);
    }
}

/// A chain with oblique axes and rotated placements, built directly.
fn skew_chain() -> Chain {
    use imp_runtime::robot::{Joint, JointKind};
    use nalgebra::{Isometry3, Unit};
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
    ];
    let bodies = vec![
        body(1.5, [0.1, 0.0, 0.05], [0.02, 0.03, 0.01]),
        body(0.8, [0.0, 0.1, 0.0], [0.005, 0.004, 0.006]),
        body(1.1, [0.05, -0.02, 0.1], [0.01, 0.012, 0.008]),
    ];
    let tip = Isometry3::new(Vector3::new(0.1, 0.05, 0.2), Vector3::new(0.2, 0.3, -0.1));
    Chain::new(joints, bodies, tip, Vector3::new(0.5, -1.0, -9.7), "tool").unwrap()
}

#[test]
fn oblique_axes_compose_like_isometries() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    let chain = skew_chain();
    let mut ws = Workspace::new(&chain);
    for q in [[0.0, 0.0, 0.0], [0.7, 0.15, -1.3], [-2.4, -0.3, 2.9]] {
        // Compose with nalgebra's own axis-angle rotations and translations.
        let mut pose = Isometry3::identity();
        for (joint, &value) in chain.joints().iter().zip(&q) {
            let motion = match joint.kind {
                imp_runtime::robot::JointKind::Revolute => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&joint.axis, value),
                ),
                imp_runtime::robot::JointKind::Prismatic => Isometry3::from_parts(
                    Translation3::from(joint.axis.into_inner() * value),
                    UnitQuaternion::identity(),
                ),
            };
            pose = pose * joint.placement * motion;
        }
        let expected = pose * chain.tip();
        let got = forward_kinematics(&chain, &mut ws, &q).unwrap();
        assert_relative_eq!(
            got.translation.vector,
            expected.translation.vector,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            got.rotation.to_rotation_matrix().matrix(),
            expected.rotation.to_rotation_matrix().matrix(),
            epsilon = 1e-14
        );
    }
}
