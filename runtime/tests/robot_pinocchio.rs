//! Real URDFs against Pinocchio: kinematics and dynamics recorded by `scripts/urdf_oracle.py`.
//!
//! The record `tests/fixtures/urdf/pinocchio.json` holds, for each file and tip, Pinocchio's
//! tip pose, Jacobian, joint-space inertia, C(q, q̇)q̇ and gravity torque at a few joint
//! states, computed by Pinocchio from the whole file (its own URDF reader, visuals,
//! textures and all) with the joints off the path locked at zero. Romeo's file is the one
//! imp refused before its reader skipped what it does not use (`<texture>`), and its
//! gripper hangs behind a massless link: every quantity that does not invert I(q) must
//! still agree.
//!
//! `IMP_PINOCCHIO_DIR=DIR cargo test -p imp-runtime --test robot_pinocchio -- --ignored`
//! compares every record in `DIR/*.json` instead (made by `scripts/urdf_oracle.py
//! --leaves DIR FILE.urdf …`, e.g. over all of example-robot-data), and prints the
//! largest difference.

use imp_runtime::robot::{
    Chain, Workspace, coriolis, forward_kinematics, gravity_torque, jacobian, mass_matrix,
};
use serde_json::Value;

fn fixtures() -> String {
    format!("{}/tests/fixtures/urdf", env!("CARGO_MANIFEST_DIR"))
}

fn numbers(value: &Value) -> Vec<f64> {
    match value {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        Value::Number(number) => vec![number.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

/// The largest difference between imp and Pinocchio over one record, relative to
/// 1 + |Pinocchio's value|.
fn compare(path: &str, record: &Value) -> f64 {
    let tip = record["tip"].as_str().unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let chain =
        Chain::from_urdf_str(&text, tip, None).unwrap_or_else(|e| panic!("{path} {tip}: {e}"));
    let names: Vec<&str> = chain.joint_names().collect();
    let expected_names: Vec<&str> = record["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|name| name.as_str().unwrap())
        .collect();
    assert_eq!(names, expected_names, "{path} {tip}");
    let n = names.len();
    let mut ws = Workspace::new(&chain);
    let mut worst: f64 = 0.0;
    for state in record["states"].as_array().unwrap() {
        let q = numbers(&state["q"]);
        let qd = numbers(&state["qd"]);
        let mut check = |what: &str, got: &[f64], expected: Vec<f64>| {
            assert_eq!(got.len(), expected.len(), "{what}");
            for (g, e) in got.iter().zip(&expected) {
                let difference = (g - e).abs() / (1.0 + e.abs());
                assert!(
                    difference <= 1e-11,
                    "{path} {tip} {what} at q = {q:?}: imp {g}, Pinocchio {e}"
                );
                worst = worst.max(difference);
            }
        };
        let pose = forward_kinematics(&chain, &mut ws, &q).unwrap();
        check(
            "tip position",
            pose.translation.vector.as_slice(),
            numbers(&state["position"]),
        );
        let rotation = pose.rotation.to_rotation_matrix();
        let rows: Vec<f64> = (0..3)
            .flat_map(|r| (0..3).map(move |c| (r, c)))
            .map(|(r, c)| rotation[(r, c)])
            .collect();
        check("tip rotation", &rows, numbers(&state["rotation"]));
        // Both Jacobians put the linear rows first, in world axes at the tip origin.
        let j = jacobian(&chain, &mut ws, &q).unwrap().clone();
        let rows: Vec<f64> = (0..6)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| j[(r, c)])
            .collect();
        check("Jacobian", &rows, numbers(&state["jacobian"]));
        let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
        let rows: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| m[(r, c)])
            .collect();
        check("I(q)", &rows, numbers(&state["mass_matrix"]));
        let c = coriolis(&chain, &mut ws, &q, &qd).unwrap().clone();
        check("C q̇", c.as_slice(), numbers(&state["coriolis"]));
        let s = gravity_torque(&chain, &mut ws, &q).unwrap().clone();
        check("S(q)", s.as_slice(), numbers(&state["gravity"]));
    }
    worst
}

#[test]
fn shipped_real_urdfs_agree_with_pinocchio() {
    let text = std::fs::read_to_string(format!("{}/pinocchio.json", fixtures())).unwrap();
    let record: Value = serde_json::from_str(&text).unwrap();
    let records = record["records"].as_array().unwrap();
    assert!(records.len() >= 7);
    for record in records {
        let path = format!("{}/{}", fixtures(), record["file"].as_str().unwrap());
        compare(&path, record);
    }
}

#[test]
#[ignore = "needs IMP_PINOCCHIO_DIR, a directory of records from scripts/urdf_oracle.py --leaves"]
fn every_recorded_urdf_agrees_with_pinocchio() {
    let dir = std::env::var("IMP_PINOCCHIO_DIR").expect("IMP_PINOCCHIO_DIR");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "json"))
        .collect();
    files.sort();
    let (mut chains, mut worst) = (0, 0.0f64);
    for file in &files {
        let value: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let path = value["path"].as_str().unwrap();
        for record in value["records"].as_array().unwrap() {
            worst = worst.max(compare(path, record));
            chains += 1;
        }
    }
    println!(
        "{} files, {chains} chains agree with Pinocchio; largest relative difference {worst:e}",
        files.len()
    );
}
