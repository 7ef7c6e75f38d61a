//! The Panda against an independent implementation, the `dynibo` crate (a test oracle only).
//!
//! dynibo treats the finger joints as two more degrees of freedom; with them at zero
//! position and velocity, its arm-joint blocks equal the chain with the fingers locked, so
//! this also checks the lumping of off-path bodies. dynibo's gravity is 9.80665 m/s² along
//! −z, so every comparison sets that gravity on the chain explicitly.

use imp_runtime::robot::{
    Chain, Workspace, coriolis, forward_kinematics, gravity_torque, inverse_dynamics, jacobian,
    jdot_qd, mass_matrix,
};
use nalgebra::Vector3;

const DYNIBO_GRAVITY: f64 = 9.80665;

struct Pair {
    chain: Chain,
    ws: Workspace,
    oracle: dynibo::Robot,
    /// For each dynibo degree of freedom, the chain joint it is (None: a finger).
    dof_to_joint: Vec<Option<usize>>,
    tip: dynibo::LinkId,
}

fn pair(file: &str) -> Pair {
    let path = format!("{}/../examples/robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let chain = Chain::from_urdf_str(&text, "panda_hand_tcp", None)
        .unwrap()
        .with_gravity(Vector3::new(0.0, 0.0, -DYNIBO_GRAVITY))
        .unwrap();

    // dynibo rejects mimic constraints; the fingers stay at zero, so dropping it is exact.
    let without_mimic: String = text
        .lines()
        .filter(|line| !line.contains("<mimic"))
        .collect::<Vec<_>>()
        .join("\n");
    let oracle_path =
        std::env::temp_dir().join(format!("imp-robot-dynibo-{}-{file}", std::process::id()));
    std::fs::write(&oracle_path, without_mimic).unwrap();
    let oracle = dynibo::Robot::from_urdf(&oracle_path).unwrap();
    std::fs::remove_file(&oracle_path).ok();

    let names: Vec<&str> = chain.joint_names().collect();
    let dof_to_joint = (0..oracle.generalized_count())
        .map(|dof| {
            let name = oracle.joint_name(dof).unwrap();
            names.iter().position(|joint| *joint == name)
        })
        .collect::<Vec<_>>();
    assert_eq!(dof_to_joint.iter().flatten().count(), 7);
    let tip = oracle.link_id("panda_hand_tcp").unwrap();
    let ws = Workspace::new(&chain);
    Pair {
        chain,
        ws,
        oracle,
        dof_to_joint,
        tip,
    }
}

impl Pair {
    /// A chain-order vector spread into dynibo's order, zero at the fingers.
    fn spread(&self, values: &[f64]) -> Vec<f64> {
        self.dof_to_joint
            .iter()
            .map(|joint| joint.map_or(0.0, |j| values[j]))
            .collect()
    }
}

fn states() -> Vec<([f64; 7], [f64; 7])> {
    vec![
        ([0.0; 7], [0.0; 7]),
        (
            [0.1, -0.5, 0.3, -2.0, 0.2, 1.5, 0.4],
            [0.3, 0.2, -0.4, 0.1, 0.5, -0.3, 0.8],
        ),
        (
            [-1.2, 0.9, -2.1, -0.8, 2.4, 3.0, -2.2],
            [-1.5, 2.0, 0.7, -1.9, 2.5, -2.2, 1.1],
        ),
        (
            [2.5, -1.6, 1.9, -3.0, -2.6, 0.1, 2.8],
            [2.1, -2.1, 2.1, 2.1, -2.6, 2.6, -2.6],
        ),
    ]
}

fn assert_close(what: &str, got: f64, expected: f64) {
    assert!(
        (got - expected).abs() <= 1e-10 * (1.0 + expected.abs()),
        "{what}: imp {got}, dynibo {expected}"
    );
}

fn compare(file: &str) {
    let mut p = pair(file);
    let g = p.dof_to_joint.len();
    for (q, qd) in states() {
        let q_oracle = p.spread(&q);
        let qd_oracle = p.spread(&qd);

        // Tip pose.
        let pose = forward_kinematics(&p.chain, &mut p.ws, &q).unwrap();
        let oracle_pose = p.oracle.forward_kinematics(&q_oracle, p.tip).unwrap();
        let t = oracle_pose.translation.vector;
        for (k, expected) in [t.x, t.y, t.z].into_iter().enumerate() {
            assert_close("tip position", pose.translation.vector[k], expected);
        }
        let rotation = pose.rotation.to_rotation_matrix();
        let oracle_rotation = oracle_pose.rotation.to_rotation_matrix();
        for row in 0..3 {
            for col in 0..3 {
                assert_close(
                    "tip rotation",
                    rotation[(row, col)],
                    oracle_rotation[(row, col)],
                );
            }
        }

        // Jacobian: dynibo is angular-first and column-major.
        let mut oracle_jacobian = vec![0.0; 6 * g];
        p.oracle
            .jacobian(&q_oracle, p.tip, &mut oracle_jacobian)
            .unwrap();
        let j = jacobian(&p.chain, &mut p.ws, &q).unwrap().clone();
        for (dof, joint) in p.dof_to_joint.iter().enumerate() {
            let Some(joint) = *joint else { continue };
            for k in 0..3 {
                assert_close("angular J", j[(3 + k, joint)], oracle_jacobian[dof * 6 + k]);
                assert_close("linear J", j[(k, joint)], oracle_jacobian[dof * 6 + 3 + k]);
            }
        }

        // J̇q̇ from dynibo's J̇, and its classical linear acceleration at q̈ = 0.
        let mut oracle_jdot = vec![0.0; 6 * g];
        p.oracle
            .jacobian_derivative(&q_oracle, &qd_oracle, p.tip, &mut oracle_jdot)
            .unwrap();
        let a = *jdot_qd(&p.chain, &mut p.ws, &q, &qd).unwrap();
        for k in 0..6 {
            let row = if k < 3 { 3 + k } else { k - 3 };
            let expected: f64 = (0..g)
                .map(|dof| oracle_jdot[dof * 6 + row] * qd_oracle[dof])
                .sum();
            assert_close("J̇q̇", a[k], expected);
        }

        // Inertia.
        let mut oracle_mass = vec![0.0; g * g];
        p.oracle.mass_matrix(&q_oracle, &mut oracle_mass).unwrap();
        let m = mass_matrix(&p.chain, &mut p.ws, &q).unwrap().clone();
        for (row_dof, row) in p.dof_to_joint.iter().enumerate() {
            for (col_dof, col) in p.dof_to_joint.iter().enumerate() {
                if let (Some(row), Some(col)) = (row, col) {
                    assert_close("I(q)", m[(*row, *col)], oracle_mass[col_dof * g + row_dof]);
                }
            }
        }

        // C q̇, gravity and full inverse dynamics.
        let mut oracle_c = vec![0.0; g];
        p.oracle
            .velocity_product_forces(&q_oracle, &qd_oracle, &mut oracle_c)
            .unwrap();
        let mut oracle_s = vec![0.0; g];
        p.oracle.gravity(&q_oracle, &[], &mut oracle_s).unwrap();
        let qdd = [0.5, -1.0, 1.5, -2.0, 2.5, -3.0, 3.5];
        let mut oracle_tau = vec![0.0; g];
        p.oracle
            .inverse_dynamics(&q_oracle, &qd_oracle, &p.spread(&qdd), &[], &mut oracle_tau)
            .unwrap();
        let c = coriolis(&p.chain, &mut p.ws, &q, &qd).unwrap().clone();
        let s = gravity_torque(&p.chain, &mut p.ws, &q).unwrap().clone();
        let tau = inverse_dynamics(&p.chain, &mut p.ws, &q, &qd, &qdd)
            .unwrap()
            .clone();
        for (dof, joint) in p.dof_to_joint.iter().enumerate() {
            let Some(joint) = *joint else { continue };
            assert_close("C q̇", c[joint], oracle_c[dof]);
            assert_close("S(q)", s[joint], oracle_s[dof]);
            assert_close("τ", tau[joint], oracle_tau[dof]);
        }
    }
}

#[test]
fn panda_agrees_with_dynibo() {
    compare("panda.urdf");
}

#[test]
fn real_world_panda_agrees_with_dynibo() {
    compare("panda_ros.urdf");
}
