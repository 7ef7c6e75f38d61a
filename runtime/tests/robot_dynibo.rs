//! Real URDFs against an independent implementation, the `dynibo` crate (a test oracle
//! only): the Panda (plain and as ROS writes it) and the files from example-robot-data in
//! `tests/fixtures/urdf/` (see its README): one with `package://` meshes, one with
//! massless links. (Romeo, whose file has `<texture>` materials, a massless gripper and a
//! link inertia that is not positive semi-definite, which dynibo refuses, is compared
//! with Pinocchio in `robot_pinocchio.rs`.)
//!
//! dynibo treats every movable joint off the base–tip path (fingers, the other limbs) as
//! one more degree of freedom; with those at zero position and velocity, its path-joint
//! blocks equal the chain with them locked, so this also checks the lumping of off-path
//! bodies. dynibo's gravity is 9.80665 m/s² along −z, so every comparison sets that
//! gravity on the chain explicitly. dynibo's own URDF reader is stricter than imp's (it
//! refuses `<texture>` and mimic joints), so it is handed the text with the visual,
//! collision and material elements and the `<mimic>` elements cut out, none of which
//! changes the dynamics.

use imp_runtime::robot::{
    Chain, JointKind, Workspace, coriolis, forward_kinematics, gravity_torque, inverse_dynamics,
    jacobian, jdot_qd, mass_matrix,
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

/// `text` without the elements that carry no dynamics and that dynibo's reader refuses.
fn for_the_oracle(text: &str) -> String {
    let document = roxmltree::Document::parse(text).unwrap();
    let mut cuts: Vec<std::ops::Range<usize>> = document
        .descendants()
        .filter(|node| {
            [
                "visual",
                "collision",
                "material",
                "mimic",
                "gazebo",
                "transmission",
            ]
            .contains(&node.tag_name().name())
        })
        .map(|node| node.range())
        .collect();
    cuts.sort_by_key(|range| range.start);
    let mut out = String::new();
    let mut at = 0;
    for cut in cuts {
        if cut.start >= at {
            out.push_str(&text[at..cut.start]);
            at = cut.end;
        }
    }
    out.push_str(&text[at..]);
    out
}

fn pair(path: &str, tip: &str) -> Pair {
    let text = std::fs::read_to_string(path).unwrap();
    let chain = Chain::from_urdf_str(&text, tip, None)
        .unwrap()
        .with_gravity(Vector3::new(0.0, 0.0, -DYNIBO_GRAVITY))
        .unwrap();

    let oracle_path = std::env::temp_dir().join(format!(
        "imp-robot-dynibo-{}-{}-{tip}.urdf",
        std::process::id(),
        path.rsplit('/').next().unwrap()
    ));
    std::fs::write(&oracle_path, for_the_oracle(&text)).unwrap();
    let oracle = dynibo::Robot::from_urdf(&oracle_path).unwrap();
    std::fs::remove_file(&oracle_path).ok();

    let names: Vec<&str> = chain.joint_names().collect();
    let dof_to_joint = (0..oracle.generalized_count())
        .map(|dof| {
            let name = oracle.joint_name(dof).unwrap();
            names.iter().position(|joint| *joint == name)
        })
        .collect::<Vec<_>>();
    assert_eq!(dof_to_joint.iter().flatten().count(), chain.n_joints());
    let tip = oracle.link_id(tip).unwrap();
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

/// Joint states for `chain`: rest, then three spread over each joint's range (±3 rad or
/// ±0.5 m where it has none), velocities up to 2.5 per second, from a fixed sequence.
fn states(chain: &Chain) -> Vec<(Vec<f64>, Vec<f64>)> {
    let n = chain.n_joints();
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut unit = move || {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut states = vec![(vec![0.0; n], vec![0.0; n])];
    for _ in 0..3 {
        let q = chain
            .joints()
            .iter()
            .map(|joint| {
                let default = if joint.kind == JointKind::Prismatic {
                    0.5
                } else {
                    3.0
                };
                let lower = joint.limits.lower.max(-default);
                let upper = joint.limits.upper.min(default);
                lower + (upper - lower) * unit()
            })
            .collect();
        let qd = (0..n).map(|_| 5.0 * unit() - 2.5).collect();
        states.push((q, qd));
    }
    states
}

fn assert_close(what: &str, got: f64, expected: f64) {
    assert!(
        (got - expected).abs() <= 1e-10 * (1.0 + expected.abs()),
        "{what}: imp {got}, dynibo {expected}"
    );
}

fn compare(path: &str, tip: &str) {
    let mut p = pair(path, tip);
    let g = p.dof_to_joint.len();
    let n = p.chain.n_joints();
    for (q, qd) in states(&p.chain) {
        let q_oracle = p.spread(&q);
        let (q, qd) = (q.as_slice(), qd.as_slice());
        let qd_oracle = p.spread(qd);

        // Tip pose.
        let pose = forward_kinematics(&p.chain, &mut p.ws, q).unwrap();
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
        let j = jacobian(&p.chain, &mut p.ws, q).unwrap().clone();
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
        let a = *jdot_qd(&p.chain, &mut p.ws, q, qd).unwrap();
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
        let m = mass_matrix(&p.chain, &mut p.ws, q).unwrap().clone();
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
        let qdd: Vec<f64> = (0..n)
            .map(|i| 0.5 * (i as f64 + 1.0) * (-1.0f64).powi(i as i32))
            .collect();
        let mut oracle_tau = vec![0.0; g];
        p.oracle
            .inverse_dynamics(&q_oracle, &qd_oracle, &p.spread(&qdd), &[], &mut oracle_tau)
            .unwrap();
        let c = coriolis(&p.chain, &mut p.ws, q, qd).unwrap().clone();
        let s = gravity_torque(&p.chain, &mut p.ws, q).unwrap().clone();
        let tau = inverse_dynamics(&p.chain, &mut p.ws, q, qd, &qdd)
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

fn example(file: &str) -> String {
    format!("{}/../examples/robots/{file}", env!("CARGO_MANIFEST_DIR"))
}

fn fixture(file: &str) -> String {
    format!("{}/tests/fixtures/urdf/{file}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn panda_agrees_with_dynibo() {
    compare(&example("panda.urdf"), "panda_hand_tcp");
}

#[test]
fn real_world_panda_agrees_with_dynibo() {
    compare(&example("panda_ros.urdf"), "panda_hand_tcp");
}

#[test]
fn ur5_with_package_meshes_agrees_with_dynibo() {
    compare(&fixture("ur5_robot.urdf"), "tool0");
}

#[test]
fn human_with_massless_virtual_links_agrees_with_dynibo() {
    // Hip, shoulder and wrist are chains of revolute joints through massless virtual links.
    for tip in ["left_hand", "right_foot"] {
        compare(&fixture("human.urdf"), tip);
    }
}

#[test]
fn double_pendulum_agrees_with_dynibo() {
    compare(&fixture("double_pendulum.urdf"), "link2");
}
