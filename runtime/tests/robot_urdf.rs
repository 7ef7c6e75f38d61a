//! URDF loading: every example robot loads, off-path bodies are lumped, bad input is a coded error.

#[path = "common/robots.rs"]
mod robots;

use robots::{robots_dir, tip_of};

use approx::assert_relative_eq;
use imp_runtime::robot::{
    Chain, RigidBody, RobotError, Workspace, coriolis, forward_dynamics, forward_kinematics,
    gravity_torque, inverse_dynamics, jacobian, mass_matrix, mobility, tick,
};
use miette::Diagnostic;
use nalgebra::{Isometry3, Vector3};

#[test]
fn every_example_robot_loads_and_evaluates() {
    let mut count = 0;
    for entry in std::fs::read_dir(robots_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|ext| ext != "urdf") {
            continue;
        }
        let file = path.file_name().unwrap().to_str().unwrap().to_string();
        let chain = Chain::from_urdf_file(&path, tip_of(&file), None)
            .unwrap_or_else(|error| panic!("{file}: {error}"));
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        let q = vec![0.1; n];
        let qd = vec![0.2; n];
        tick(&chain, &mut ws, &q, &qd).unwrap();
        assert!(ws.tip_position().iter().all(|x| x.is_finite()), "{file}");
        assert!(ws.mass_matrix().iter().all(|x| x.is_finite()), "{file}");
        count += 1;
    }
    assert_eq!(
        count,
        robots::TIPS.len(),
        "every shipped URDF, and only those, is named in common/robots.rs"
    );
}

#[test]
fn panda_chain_has_seven_joints_and_franka_limits() {
    let text = include_str!("../../examples/robots/panda.urdf");
    let chain = Chain::from_urdf_str(text, "panda_hand_tcp", None).unwrap();
    let names: Vec<_> = chain.joint_names().collect();
    assert_eq!(
        names,
        (1..=7)
            .map(|i| format!("panda_joint{i}"))
            .collect::<Vec<_>>()
    );
    let joint4 = &chain.joints()[3];
    assert_eq!(
        (joint4.limits.lower, joint4.limits.upper),
        (-3.0718, -0.0698)
    );
    assert_eq!(joint4.limits.effort, 87.0);
    assert_eq!(chain.joints()[6].limits.velocity, 2.61);

    // At q = 0 the Panda stands straight up: the flange is 0.088 m forward, 0.333 + 0.316 +
    // 0.384 − 0.107 − 0.1034 m up (the hand points down), from Franka's DH table.
    let mut ws = Workspace::new(&chain);
    let tip = forward_kinematics(&chain, &mut ws, &[0.0; 7]).unwrap();
    assert_relative_eq!(
        tip.translation.vector,
        Vector3::new(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107 - 0.1034),
        epsilon = 1e-12
    );
    // The hand's z axis points down, and its x axis is turned −π/4 then flipped.
    let rotation = tip.rotation.to_rotation_matrix();
    assert_relative_eq!(rotation * Vector3::z(), -Vector3::z(), epsilon = 1e-12);
    let half = std::f64::consts::FRAC_1_SQRT_2;
    assert_relative_eq!(
        rotation * Vector3::x(),
        Vector3::new(half, half, 0.0),
        epsilon = 1e-12
    );
}

#[test]
fn off_path_bodies_are_lumped_into_the_body_they_hang_from() {
    let text = include_str!("../../examples/robots/panda.urdf");
    let chain = Chain::from_urdf_str(text, "panda_hand_tcp", None).unwrap();
    // The last chain body is link 7 with the hand and both fingers welded to it.
    let last = chain.bodies()[6];
    assert_relative_eq!(last.mass, 0.735522 + 0.73 + 2.0 * 0.015, epsilon = 1e-12);

    // Lumping by hand: link 7, the hand (flange 0.107 m up, turned −π/4, centre of mass
    // (−0.01, 0, 0.03)), and the fingers 0.0584 m beyond the hand frame.
    let link7 = RigidBody {
        mass: 0.735522,
        com: Vector3::new(1.0517e-2, -4.252e-3, 6.1597e-2),
        inertia: nalgebra::Matrix3::new(
            1.2516e-02, -4.28e-04, -1.196e-03, -4.28e-04, 1.0027e-02, -7.41e-04, -1.196e-03,
            -7.41e-04, 4.815e-03,
        ),
    };
    let hand_frame = Isometry3::new(
        Vector3::new(0.0, 0.0, 0.107),
        Vector3::new(0.0, 0.0, -std::f64::consts::FRAC_PI_4),
    );
    let hand = RigidBody {
        mass: 0.73,
        com: Vector3::new(-0.01, 0.0, 0.03),
        inertia: nalgebra::Matrix3::from_diagonal(&Vector3::new(0.001, 0.0025, 0.0017)),
    }
    .transformed(&hand_frame);
    let finger = RigidBody {
        mass: 0.015,
        com: Vector3::zeros(),
        inertia: nalgebra::Matrix3::from_diagonal(&Vector3::new(2.375e-6, 2.375e-6, 7.5e-7)),
    }
    .transformed(&(hand_frame * Isometry3::translation(0.0, 0.0, 0.0584)));
    let expected = link7.combined(&hand).combined(&finger).combined(&finger);
    assert_relative_eq!(last.com, expected.com, epsilon = 1e-12);
    assert_relative_eq!(last.inertia, expected.inertia, epsilon = 1e-12);
}

#[test]
fn real_world_urdf_loads_and_matches_the_plain_one_up_to_its_camera() {
    let plain = Chain::from_urdf_str(
        include_str!("../../examples/robots/panda.urdf"),
        "panda_hand_tcp",
        None,
    )
    .unwrap();
    // Meshes, materials, `package://` URIs, transmissions, Gazebo tags, a mimic joint, a
    // world link and a camera: all ignored or locked.
    let ros = Chain::from_urdf_str(
        include_str!("../../examples/robots/panda_ros.urdf"),
        "panda_hand_tcp",
        None,
    )
    .unwrap();
    assert_eq!(
        plain.joint_names().collect::<Vec<_>>(),
        ros.joint_names().collect::<Vec<_>>()
    );
    assert_eq!(ros.joints()[0].damping, 0.003);
    assert_eq!(ros.joints()[0].friction, 0.2);
    for i in 0..6 {
        assert_eq!(plain.bodies()[i], ros.bodies()[i]);
    }
    assert_relative_eq!(
        ros.bodies()[6].mass - plain.bodies()[6].mass,
        0.072,
        epsilon = 1e-12
    );
    let q = [0.3, -0.4, 0.5, -1.9, 0.2, 1.8, -0.6];
    let mut ws_plain = Workspace::new(&plain);
    let mut ws_ros = Workspace::new(&ros);
    let a = forward_kinematics(&plain, &mut ws_plain, &q)
        .unwrap()
        .translation
        .vector;
    let b = forward_kinematics(&ros, &mut ws_ros, &q)
        .unwrap()
        .translation
        .vector;
    assert_relative_eq!(a, b, epsilon = 1e-14);
}

#[test]
fn base_link_selects_a_sub_chain() {
    let text = include_str!("../../examples/robots/panda.urdf");
    let chain = Chain::from_urdf_str(text, "panda_link4", Some("panda_link2")).unwrap();
    assert_eq!(
        chain.joint_names().collect::<Vec<_>>(),
        ["panda_joint3", "panda_joint4"]
    );
    // The world frame is panda_link2's frame: at q = 0, link 4's origin is 0.316 m along
    // link 2's −y axis (joint 3's origin), then 0.0825 m along link 3's x axis.
    let mut ws = Workspace::new(&chain);
    let tip = forward_kinematics(&chain, &mut ws, &[0.0, 0.0])
        .unwrap()
        .translation
        .vector;
    assert_relative_eq!(tip, Vector3::new(0.0825, -0.316, 0.0), epsilon = 1e-12);
}

fn code(error: &RobotError) -> String {
    error.code().map(|c| c.to_string()).unwrap_or_default()
}

#[test]
fn bad_input_is_a_coded_error() {
    let panda = include_str!("../../examples/robots/panda.urdf");
    let planar = include_str!("../../examples/robots/planar2.urdf");

    let unknown = Chain::from_urdf_str(panda, "panda_hand_tpc", None).unwrap_err();
    assert_eq!(code(&unknown), "E0801");
    assert!(
        unknown
            .help()
            .unwrap()
            .to_string()
            .contains("`panda_hand_tcp`")
    );
    assert_eq!(
        code(&Chain::from_urdf_str(panda, "panda_link3", Some("nowhere")).unwrap_err()),
        "E0801"
    );

    for text in [
        "",
        "not xml at all",
        "<robot name=\"r\"><link name=\"a\"/>",
        "<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>",
        "<robot name=\"r\"><link name=\"a\"/><link name=\"a\"/></robot>",
    ] {
        let error = Chain::from_urdf_str(text, "a", None).unwrap_err();
        assert_eq!(code(&error), "E0802", "{text}: {error}");
    }

    assert_eq!(
        code(&Chain::from_urdf_str(panda, "panda_link2", Some("panda_link5")).unwrap_err()),
        "E0804"
    );
    assert_eq!(
        code(&Chain::from_urdf_str(panda, "panda_link0", None).unwrap_err()),
        "E0805"
    );
    let floating = planar.replace("type=\"revolute\"", "type=\"floating\"");
    assert_eq!(
        code(&Chain::from_urdf_str(&floating, "tip", None).unwrap_err()),
        "E0806"
    );
    let negative = planar.replace("<mass value=\"2.0\"/>", "<mass value=\"-2.0\"/>");
    assert_eq!(
        code(&Chain::from_urdf_str(&negative, "tip", None).unwrap_err()),
        "E0807"
    );
    let zero_axis = planar.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>");
    assert_eq!(
        code(&Chain::from_urdf_str(&zero_axis, "tip", None).unwrap_err()),
        "E0807"
    );
    let missing_file = Chain::from_urdf_file("/nonexistent/robot.urdf", "tip", None).unwrap_err();
    assert_eq!(code(&missing_file), "E0802");

    let chain = Chain::from_urdf_str(planar, "tip", None).unwrap();
    let mut ws = Workspace::new(&chain);
    let wrong = forward_kinematics(&chain, &mut ws, &[0.1]).unwrap_err();
    assert_eq!(code(&wrong), "E0803");
    assert_eq!(wrong.to_string(), "expected 2 q values, got 1");
    assert_eq!(
        code(&coriolis(&chain, &mut ws, &[0.1, 0.2], &[0.0; 3]).unwrap_err()),
        "E0803"
    );
    assert_eq!(
        code(&jacobian(&chain, &mut ws, &[f64::NAN, 0.2]).unwrap_err()),
        "E0810"
    );
    let other = Chain::from_urdf_str(panda, "panda_hand_tcp", None).unwrap();
    assert_eq!(
        code(&mass_matrix(&other, &mut ws, &[0.0; 7]).unwrap_err()),
        "E0808"
    );
}

#[test]
fn a_workspace_notices_a_changed_chain() {
    let planar = include_str!("../../examples/robots/planar2.urdf");
    let chain = Chain::from_urdf_str(planar, "tip", None).unwrap();
    let heavier = chain.clone().with_mass_scale(1.2).unwrap();
    let mut ws = Workspace::new(&chain);
    let q = [0.3, 0.4];
    let light = gravity_torque(&chain, &mut ws, &q).unwrap().clone();
    let heavy = gravity_torque(&heavier, &mut ws, &q).unwrap().clone();
    assert_relative_eq!(heavy, light * 1.2, epsilon = 1e-12);
}

#[test]
fn arbitrary_text_never_panics() {
    // Mutations of a valid file: truncations and byte flips.
    let text = include_str!("../../examples/robots/panda_ros.urdf");
    let bytes = text.as_bytes();
    for cut in (0..bytes.len()).step_by(97) {
        if let Ok(prefix) = std::str::from_utf8(&bytes[..cut]) {
            let _ = Chain::from_urdf_str(prefix, "panda_hand_tcp", None);
        }
    }
    for position in (0..bytes.len()).step_by(211) {
        for replacement in [b'<', b'"', b'0', b'-', b' '] {
            let mut mutated = bytes.to_vec();
            mutated[position] = replacement;
            if let Ok(mutated) = String::from_utf8(mutated) {
                let _ = Chain::from_urdf_str(&mutated, "panda_hand_tcp", None);
            }
        }
    }
}

fn fixture(file: &str) -> String {
    let path = format!("{}/tests/fixtures/urdf/{file}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).unwrap()
}

/// The error's message and its help.
fn message_and_help(error: &RobotError) -> (String, String) {
    (
        error.to_string(),
        error.help().map(|h| h.to_string()).unwrap_or_default(),
    )
}

#[test]
fn what_imp_ignores_never_stops_a_file() {
    // Romeo's file has `<material><texture/></material>` in its visuals (the element
    // that once made the whole file E0802); iCub's has the same. Unknown elements and
    // attributes anywhere, a texture with no filename, a mesh behind `package://`: all
    // skipped unread.
    let romeo = fixture("romeo_laas_small.urdf");
    assert!(romeo.contains("<texture"));
    let chain = Chain::from_urdf_str(&romeo, "l_wrist", None).unwrap();
    assert_eq!(chain.n_joints(), 8);

    let planar = include_str!("../../examples/robots/planar2.urdf");
    let decorated = planar
        .replace(
            "<link name=\"upper\">",
            "<link name=\"upper\" colour=\"red\"><visual><geometry><mesh filename=\"package://x/y.dae\"/></geometry><material name=\"m\"><texture/></material></visual><sensor type=\"camera\"><anything/></sensor>",
        )
        .replace(
            "<robot name=\"planar2\">",
            "<robot name=\"planar2\" xmlns:xacro=\"http://wiki.ros.org/xacro\"><material name=\"m\"><texture/></material><gazebo><plugin/></gazebo><xacro:property name=\"p\" value=\"1\"/>",
        )
        .replace(
            "<axis xyz=\"0 0 1\"/>",
            "<axis xyz=\"0 0 1\"/><calibration rising=\"0\"/><mimic joint=\"x\"/><safety_controller k_velocity=\"1\"/>",
        );
    let plain = Chain::from_urdf_str(planar, "tip", None).unwrap();
    let ignored = Chain::from_urdf_str(&decorated, "tip", None).unwrap();
    assert_eq!(plain.bodies(), ignored.bodies());
    assert_eq!(plain.joints()[1].placement, ignored.joints()[1].placement);
}

#[test]
fn a_malformed_element_is_named_at_its_line_and_column() {
    let planar = include_str!("../../examples/robots/planar2.urdf");
    let line_of = |needle: &str| {
        planar
            .lines()
            .position(|line| line.contains(needle))
            .unwrap()
            + 1
    };
    let fore_inertia = line_of("iyy=\"0.02\"");
    let elbow_axis = planar
        .lines()
        .enumerate()
        .filter(|(_, line)| line.contains("<axis"))
        .nth(1)
        .unwrap()
        .0
        + 1;
    let cases: Vec<(String, String, &str)> = vec![
        // An `<inertia>` without `izz`: the element's own line and column.
        (
            planar.replace(" iyz=\"0\" izz=\"0.02\"", " iyz=\"0\""),
            format!("line {fore_inertia}, column 7: `<inertia>` has no `izz` attribute"),
            "write all six moments in kg·m²",
        ),
        // A number that does not parse: the column of the attribute's value.
        (
            planar.replace("<mass value=\"1.5\"/>", "<mass value=\"1,5\"/>"),
            format!(
                "line {}, column 20: `value=\"1,5\"` of `<mass>` is not a finite number",
                line_of("<mass value=\"1.5\"/>")
            ),
            "write the mass in kg",
        ),
        (
            planar.replace("<mass value=\"1.5\"/>", "<mass value=\"1e999\"/>"),
            "`value=\"1e999\"` of `<mass>` is not a finite number".to_string(),
            "write the mass in kg",
        ),
        // A vector of two numbers.
        (
            {
                let mut lines: Vec<String> = planar.lines().map(String::from).collect();
                lines[elbow_axis - 1] = lines[elbow_axis - 1].replace("0 0 1", "0 1");
                lines.join("\n")
            },
            format!(
                "line {elbow_axis}, column 16: `xyz=\"0 1\"` of `<axis>` is not three finite numbers"
            ),
            "<axis xyz=\"0 0 1\"/>",
        ),
        // An unknown joint type, a missing child, an `<inertial>` without a mass, twice
        // an origin.
        (
            planar.replace("type=\"revolute\"", "type=\"hinge\""),
            "joint `shoulder` has unknown type `hinge`".to_string(),
            "`revolute`, `continuous`, `prismatic`, `fixed`, `floating`, `planar`",
        ),
        (
            planar.replace("<child link=\"fore\"/>", ""),
            "`<joint>` has no `<child>`".to_string(),
            "<child link=\"…\"/>",
        ),
        (
            planar.replace("<mass value=\"1.5\"/>", ""),
            "`<inertial>` has no `<mass>`".to_string(),
            "remove the `<inertial>` for a massless link",
        ),
        (
            planar.replace(
                "<origin xyz=\"0.5 0 0\" rpy=\"0 0 0\"/>",
                "<origin xyz=\"0.5 0 0\"/><origin xyz=\"0.6 0 0\"/>",
            ),
            format!(
                "`<joint>` has a second `<origin>` (the first is on line {})",
                line_of("<origin xyz=\"0.5 0 0\"")
            ),
            "keep one `<origin>` in each `<joint>`",
        ),
    ];
    for (text, message, help) in cases {
        let error = Chain::from_urdf_str(&text, "tip", None).unwrap_err();
        assert_eq!(code(&error), "E0812", "{error}");
        let (got, got_help) = message_and_help(&error);
        assert!(got.starts_with("malformed URDF element at line "), "{got}");
        assert!(got.contains(&message), "{got}\n  wanted {message}");
        assert!(got_help.contains(help), "{got_help}\n  wanted {help}");
    }
}

#[test]
fn xml_and_tree_errors_say_where() {
    let planar = include_str!("../../examples/robots/planar2.urdf");
    let cases = [
        (
            "<robot name=\"r\">\n  <link name=\"a\">\n</robot>".to_string(),
            "the XML does not parse at line 3, column 1: expected 'link' tag, not 'robot'",
        ),
        (
            "<sdf version=\"1.6\"/>".to_string(),
            "the root element at line 1, column 1 is `<sdf>`, not `<robot>`",
        ),
        (
            planar.replace("<link name=\"tip\"/>", "<link name=\"fore\"/>"),
            "link `fore` is defined twice, on lines 19 and 27",
        ),
        (
            planar.replace("name=\"tip_joint\"", "name=\"elbow\""),
            "joint `elbow` is defined twice, on lines 35 and 42",
        ),
        (
            planar.replace("<child link=\"fore\"/>", "<child link=\"forearm\"/>"),
            "joint `elbow` (line 35) refers to link `forearm`, which is not defined",
        ),
    ];
    for (text, message) in cases {
        let error = Chain::from_urdf_str(&text, "tip", None).unwrap_err();
        assert_eq!(code(&error), "E0802", "{error}");
        assert_eq!(error.to_string(), format!("malformed URDF: {message}"));
    }
}

#[test]
fn massless_links_load_and_only_an_inertia_that_cannot_be_inverted_is_refused() {
    // The human model's hips, shoulders and wrists are chains of revolute joints through
    // massless virtual links: the inertia is invertible, and forward dynamics is the
    // inverse of inverse dynamics.
    let human = Chain::from_urdf_str(&fixture("human.urdf"), "left_hand", None).unwrap();
    assert!(human.bodies().iter().any(|body| body.mass == 0.0));
    assert!(human.joints_moving_nothing().is_empty());
    let n = human.n_joints();
    let mut ws = Workspace::new(&human);
    let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.4).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.3 - 0.05 * i as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
    let tau = inverse_dynamics(&human, &mut ws, &q, &qd, &qdd)
        .unwrap()
        .clone();
    let back = forward_dynamics(&human, &mut ws, &q, &qd, tau.as_slice())
        .unwrap()
        .clone();
    for (a, b) in back.iter().zip(&qdd) {
        assert!((a - b).abs() < 1e-8, "{a} {b}");
    }

    // Romeo's gripper link has no `<inertial>` and a joint of its own: the chain builds,
    // its kinematics and inertia are defined (robot_pinocchio.rs compares them), and what
    // must invert I(q) refuses it, naming the joint. A joint that moves nothing has no
    // defined acceleration, so neither the plant nor the controller can run it; the
    // compiler refuses such a task before (E0509, `joints_moving_nothing`).
    let romeo = fixture("romeo_laas_small.urdf");
    let gripper = Chain::from_urdf_str(&romeo, "l_gripper", None).unwrap();
    assert_eq!(gripper.joints_moving_nothing(), ["l_gripper_joint"]);
    let n = gripper.n_joints();
    let mut ws = Workspace::new(&gripper);
    let zeros = vec![0.0; n];
    mass_matrix(&gripper, &mut ws, &zeros).unwrap();
    let refused = forward_dynamics(&gripper, &mut ws, &zeros, &zeros, &zeros).unwrap_err();
    assert_eq!(code(&refused), "E0809");
    let (message, help) = message_and_help(&refused);
    assert_eq!(
        message,
        "the joint-space inertia is not positive definite at this state: joint `l_gripper_joint` moves no mass or inertia"
    );
    assert!(help.contains("end the chain at a tip above them"), "{help}");
    assert_eq!(
        mobility(&gripper, &mut ws, &zeros).map(|_| ()).unwrap_err(),
        refused
    );
    // The wrist above it moves the arm's links: nothing to refuse.
    let wrist = Chain::from_urdf_str(&romeo, "l_wrist", None).unwrap();
    assert!(wrist.joints_moving_nothing().is_empty());
    let mut ws = Workspace::new(&wrist);
    let zeros = vec![0.0; wrist.n_joints()];
    forward_dynamics(&wrist, &mut ws, &zeros, &zeros, &zeros).unwrap();
}

#[test]
fn every_shipped_real_urdf_loads_at_every_leaf() {
    // Each link no joint leaves is a tip; every chain to one builds (or has no movable
    // joint, E0805) and evaluates its kinematics.
    for file in [
        "romeo_laas_small.urdf",
        "ur5_robot.urdf",
        "human.urdf",
        "double_pendulum.urdf",
    ] {
        let text = fixture(file);
        let document = roxmltree::Document::parse(&text).unwrap();
        let parents: Vec<&str> = document
            .descendants()
            .filter(|node| node.has_tag_name("parent"))
            .filter_map(|node| node.attribute("link"))
            .collect();
        let mut chains = 0;
        for link in document.root_element().children() {
            let Some(tip) = link.attribute("name").filter(|_| link.has_tag_name("link")) else {
                continue;
            };
            if parents.contains(&tip) {
                continue;
            }
            match Chain::from_urdf_str(&text, tip, None) {
                Ok(chain) => {
                    let mut ws = Workspace::new(&chain);
                    let q = vec![0.2; chain.n_joints()];
                    tick(&chain, &mut ws, &q, &q).unwrap();
                    chains += 1;
                }
                Err(error) => assert_eq!(code(&error), "E0805", "{file} {tip}: {error}"),
            }
        }
        assert!(chains > 0, "{file}");
    }
}
