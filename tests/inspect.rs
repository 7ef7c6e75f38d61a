//! `imp inspect` end to end: the built binary against closed-form equations and its errors.

use std::process::{Command, Output};

use serde_json::Value;

fn imp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("the imp binary runs")
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn matrix(value: &Value) -> Vec<Vec<f64>> {
    value.as_array().unwrap().iter().map(numbers).collect()
}

fn assert_close(what: &str, got: f64, expected: f64) {
    assert!(
        (got - expected).abs() <= 1e-12,
        "{what}: imp {got}, closed form {expected}"
    );
}

/// The done-when test of issue 4: the planar 2-link arm in a vertical plane against the
/// textbook equations (uniform rods: l₁ = 0.5 m, m₁ = 2 kg, l₂ = 0.4 m, m₂ = 1.5 kg).
#[test]
fn planar_two_link_json_agrees_with_the_closed_form() {
    let output = imp(&[
        "inspect",
        "--urdf",
        "examples/robots/planar2.urdf",
        "--tip",
        "tip",
        "--gravity",
        "0,-9.81,0",
        "--q",
        "0.3,-0.7",
        "--qd",
        "0.5,1.1",
        "--json",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert_eq!(
        stdout.trim().lines().count(),
        1,
        "exactly one JSON object: {stdout}"
    );
    let json: Value = serde_json::from_str(&stdout).unwrap();
    let keys: Vec<&str> = json
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let mut expected_keys = [
        "joints",
        "position",
        "jacobian",
        "jdot_qd",
        "orientation",
        "jacobian_angular",
        "jdot_qd_angular",
        "mass_matrix",
        "coriolis",
        "gravity",
        "mobility",
        "gyration",
    ];
    let mut sorted_keys = keys.clone();
    sorted_keys.sort_unstable();
    expected_keys.sort_unstable();
    assert_eq!(sorted_keys, expected_keys);
    assert_eq!(json["joints"], serde_json::json!(["shoulder", "elbow"]));

    let (l1, l2, m1, m2, g) = (0.5f64, 0.4f64, 2.0f64, 1.5f64, 9.81f64);
    let (lc1, lc2) = (l1 / 2.0, l2 / 2.0);
    let (i1, i2) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
    let (q1, q2, qd1, qd2) = (0.3f64, -0.7f64, 0.5f64, 1.1f64);
    let (s1, c1) = q1.sin_cos();
    let (s2, c2) = q2.sin_cos();
    let (s12, c12) = (q1 + q2).sin_cos();

    let position = numbers(&json["position"]);
    assert_close("x", position[0], l1 * c1 + l2 * c12);
    assert_close("y", position[1], l1 * s1 + l2 * s12);
    assert_close("z", position[2], 0.0);

    let jacobian = [
        [-l1 * s1 - l2 * s12, -l2 * s12],
        [l1 * c1 + l2 * c12, l2 * c12],
        [0.0, 0.0],
    ];
    let got = matrix(&json["jacobian"]);
    assert_eq!(got.len(), 3);
    for r in 0..3 {
        assert_eq!(got[r].len(), 2);
        for c in 0..2 {
            assert_close("J", got[r][c], jacobian[r][c]);
        }
    }

    let w = qd1 + qd2;
    let jdot_qd = numbers(&json["jdot_qd"]);
    assert_close("J̇q̇ x", jdot_qd[0], -l1 * c1 * qd1 * qd1 - l2 * c12 * w * w);
    assert_close("J̇q̇ y", jdot_qd[1], -l1 * s1 * qd1 * qd1 - l2 * s12 * w * w);
    assert_close("J̇q̇ z", jdot_qd[2], 0.0);

    // The planar tip turns about z by φ = q1 + q2: the quaternion (cos φ/2, 0, 0,
    // sin φ/2), ω = (0, 0, q̇1 + q̇2), and no angular acceleration at q̈ = 0.
    let phi = q1 + q2;
    let quaternion = numbers(&json["orientation"]["quaternion"]);
    let expected = [(phi / 2.0).cos(), 0.0, 0.0, (phi / 2.0).sin()];
    for (k, (got, want)) in quaternion.iter().zip(expected).enumerate() {
        assert_close(&format!("quaternion {k}"), *got, want);
    }
    let rotation = matrix(&json["orientation"]["matrix"]);
    let (s, c) = phi.sin_cos();
    let expected = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
    for r in 0..3 {
        for k in 0..3 {
            assert_close("R", rotation[r][k], expected[r][k]);
        }
    }
    let angular = matrix(&json["jacobian_angular"]);
    let expected = [[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]];
    for r in 0..3 {
        for k in 0..2 {
            assert_close("J_ω", angular[r][k], expected[r][k]);
        }
    }
    for (k, a) in numbers(&json["jdot_qd_angular"]).iter().enumerate() {
        assert_close(&format!("J̇_ω q̇ {k}"), *a, 0.0);
    }

    let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
    let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
    let m22 = m2 * lc2 * lc2 + i2;
    let mass = [[m11, m12], [m12, m22]];
    let got = matrix(&json["mass_matrix"]);
    for r in 0..2 {
        for c in 0..2 {
            assert_close("I", got[r][c], mass[r][c]);
        }
    }

    let h = m2 * l1 * lc2 * s2;
    let coriolis = numbers(&json["coriolis"]);
    assert_close("C q̇ 1", coriolis[0], -h * (2.0 * qd1 * qd2 + qd2 * qd2));
    assert_close("C q̇ 2", coriolis[1], h * qd1 * qd1);

    let gravity = numbers(&json["gravity"]);
    assert_close(
        "S 1",
        gravity[0],
        (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12,
    );
    assert_close("S 2", gravity[1], m2 * lc2 * g * c12);

    // W = J I⁻¹ Jᵀ with the 2 × 2 inverse written out.
    let det = m11 * m22 - m12 * m12;
    let y = [[m22 / det, -m12 / det], [-m12 / det, m11 / det]];
    let mut mobility = [[0.0; 3]; 3];
    for (r, row) in mobility.iter_mut().enumerate() {
        for (c, entry) in row.iter_mut().enumerate() {
            for a in 0..2 {
                for b in 0..2 {
                    *entry += jacobian[r][a] * y[a][b] * jacobian[c][b];
                }
            }
        }
    }
    let got = matrix(&json["mobility"]);
    for r in 0..3 {
        for c in 0..3 {
            assert_close("W", got[r][c], mobility[r][c]);
        }
    }

    // Eigenvalues of the symmetric planar block, and zero for the plane normal.
    let (a, b, d) = (mobility[0][0], mobility[0][1], mobility[1][1]);
    let mean = (a + d) / 2.0;
    let radius = (((a - d) / 2.0).powi(2) + b * b).sqrt();
    let eigenvalues = numbers(&json["gyration"]["eigenvalues"]);
    assert_close("λ₀", eigenvalues[0], 0.0);
    assert_close("λ₁", eigenvalues[1], mean - radius);
    assert_close("λ₂", eigenvalues[2], mean + radius);
    let axes = matrix(&json["gyration"]["axes"]);
    assert_close("z axis", axes[0][2].abs(), 1.0);
    // The major axis: (b, λ₂ − a) normalised, up to sign.
    let (ex, ey) = (b, mean + radius - a);
    let norm = (ex * ex + ey * ey).sqrt();
    let dot = (axes[2][0] * ex + axes[2][1] * ey) / norm;
    assert_close("major axis", dot.abs(), 1.0);
}

#[test]
fn human_output_is_a_table_and_qd_defaults_to_zero() {
    let output = imp(&[
        "inspect",
        "--urdf",
        "examples/robots/panda.urdf",
        "--tip",
        "panda_hand_tcp",
        "--q",
        "0,-0.785,0,-2.356,0,1.571,0.785",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    for needle in [
        "panda_joint1",
        "panda_joint7",
        "tip position X (m)",
        "inertia I(q)",
        "mobility W",
    ] {
        assert!(stdout.contains(needle), "missing {needle}:\n{stdout}");
    }
    // With q̇ = 0 every Coriolis entry is zero.
    let json: Value = serde_json::from_slice(
        &imp(&[
            "inspect",
            "--urdf",
            "examples/robots/panda.urdf",
            "--tip",
            "panda_hand_tcp",
            "--q",
            "0,-0.785,0,-2.356,0,1.571,0.785",
            "--json",
        ])
        .stdout,
    )
    .unwrap();
    assert!(numbers(&json["coriolis"]).iter().all(|&c| c == 0.0));
    // Default gravity is −9.81 m/s² along z: joint 1 (vertical axis) carries no load.
    assert!(numbers(&json["gravity"])[0].abs() < 1e-12);
    assert!(numbers(&json["gravity"])[1].abs() > 1.0);
}

#[test]
fn real_world_urdf_inspects() {
    let output = imp(&[
        "inspect",
        "--urdf",
        "examples/robots/panda_ros.urdf",
        "--tip",
        "panda_hand_tcp",
        "--base",
        "panda_link0",
        "--q",
        "0.1,-0.5,0.3,-2.0,0.2,1.5,0.4",
        "--qd",
        "0.3,0.2,-0.4,0.1,0.5,-0.3,0.8",
        "--json",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let json: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["joints"].as_array().unwrap().len(), 7);
    assert_eq!(matrix(&json["mass_matrix"]).len(), 7);
}

fn stderr_of(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn errors_are_coded_with_the_right_exit_status() {
    let planar = "examples/robots/planar2.urdf";
    let cases: [(&[&str], i32, &str); 7] = [
        (
            &["--urdf", planar, "--tip", "tip", "--q", "0.3"],
            1,
            "E0803",
        ),
        (
            &["--urdf", planar, "--tip", "hand", "--q", "0.3,0.1"],
            1,
            "E0801",
        ),
        (
            &["--urdf", "Cargo.toml", "--tip", "tip", "--q", "0.3,0.1"],
            1,
            "E0802",
        ),
        (
            &[
                "--urdf",
                "no/such/file.urdf",
                "--tip",
                "tip",
                "--q",
                "0.3,0.1",
            ],
            2,
            "cannot read",
        ),
        (&["--urdf", planar, "--q", "0.3,0.1"], 2, "--tip"),
        (
            &["--urdf", planar, "--tip", "tip", "--q", "0.3,x"],
            2,
            "invalid value",
        ),
        (&["no/such/task.imp", "--q", "0.3,0.1"], 2, "cannot read"),
    ];
    for (args, status, needle) in cases {
        let mut full = vec!["inspect"];
        full.extend_from_slice(args);
        let output = imp(&full);
        assert_eq!(
            output.status.code(),
            Some(status),
            "{args:?}: {}",
            stderr_of(&output)
        );
        assert!(output.stdout.is_empty(), "{args:?}");
        assert!(
            stderr_of(&output).contains(needle),
            "{args:?}: {}",
            stderr_of(&output)
        );
        assert!(!stderr_of(&output).contains("panicked"), "{args:?}");
    }
}

#[test]
fn a_task_file_inspects_the_robot_it_declares() {
    // examples/target_acquisition.imp declares the same two rods as
    // examples/robots/planar2.urdf: both routes must give the same numbers.
    let args = [
        "--q",
        "0.3,-0.7",
        "--qd",
        "0.5,1.1",
        "--gravity",
        "0,-9.81,0",
        "--json",
    ];
    let mut from_task = vec!["inspect", "examples/target_acquisition.imp"];
    from_task.extend_from_slice(&args);
    let mut from_urdf = vec![
        "inspect",
        "--urdf",
        "examples/robots/planar2.urdf",
        "--tip",
        "tip",
    ];
    from_urdf.extend_from_slice(&args);
    let a: Value = serde_json::from_slice(&imp(&from_task).stdout).expect("JSON from the task");
    let b: Value = serde_json::from_slice(&imp(&from_urdf).stdout).expect("JSON from the URDF");
    for key in ["position", "jdot_qd", "coriolis", "gravity"] {
        for (x, y) in numbers(&a[key]).iter().zip(numbers(&b[key])) {
            assert_close(key, *x, y);
        }
    }
    for key in ["jacobian", "mass_matrix", "mobility"] {
        for (r, s) in matrix(&a[key]).iter().zip(matrix(&b[key])) {
            for (x, y) in r.iter().zip(s) {
                assert_close(key, *x, y);
            }
        }
    }
}

/// The numbers after `label` on the first line of the human output that starts with it.
fn printed(stdout: &str, label: &str) -> Vec<f64> {
    let line = stdout
        .lines()
        .find_map(|l| l.trim_start().strip_prefix(label))
        .unwrap_or_else(|| panic!("no line `{label}`:\n{stdout}"));
    line.split_whitespace()
        .map(|n| n.parse().unwrap_or_else(|_| panic!("`{n}` in `{line}`")))
        .collect()
}

/// Four significant digits, as the human output prints them.
fn assert_printed(what: &str, got: f64, expected: f64) {
    assert!(
        (got - expected).abs() <= 5e-4 * expected.abs().max(1.0),
        "{what}: printed {got}, expected {expected}"
    );
}

/// Issue 12 §5: the human output has the tip's orientation as the language writes it,
/// `quat(w, x, y, z)` and `rpy(roll, pitch, yaw)` in degrees. On the planar two-link arm
/// the tip turns about z by φ = q1 + q2 (closed form); on the Panda the printed angles
/// rebuild the JSON's rotation matrix as Rz(yaw) Ry(pitch) Rx(roll), composed here by
/// hand, and at its ready pose the hand points straight down.
#[test]
fn the_human_output_prints_the_orientation_as_quaternion_and_rpy() {
    let planar = imp(&[
        "inspect",
        "--urdf",
        "examples/robots/planar2.urdf",
        "--tip",
        "tip",
        "--gravity",
        "0,-9.81,0",
        "--q",
        "0.3,-0.7",
    ]);
    assert!(
        planar.status.success(),
        "{}",
        String::from_utf8_lossy(&planar.stderr)
    );
    let stdout = String::from_utf8(planar.stdout).unwrap();
    assert!(stdout.contains("tip orientation (world ← tip)"), "{stdout}");
    let phi: f64 = 0.3 - 0.7;
    let expected = [(phi / 2.0).cos(), 0.0, 0.0, (phi / 2.0).sin()];
    let quaternion = printed(&stdout, "quaternion (w, x, y, z)");
    assert_eq!(quaternion.len(), 4, "{stdout}");
    for (k, (got, want)) in quaternion.iter().zip(expected).enumerate() {
        assert_printed(&format!("planar quaternion {k}"), *got, want);
    }
    let rpy = printed(&stdout, "rpy (deg; Rz(yaw) Ry(pitch) Rx(roll))");
    assert_eq!(rpy.len(), 3, "{stdout}");
    for (k, (got, want)) in rpy.iter().zip([0.0, 0.0, phi.to_degrees()]).enumerate() {
        assert_printed(&format!("planar rpy {k}"), *got, want);
    }

    let q = "0,-0.785398163,0,-2.35619449,0,1.570796327,0.785398163";
    let args = [
        "inspect",
        "--urdf",
        "examples/robots/panda.urdf",
        "--tip",
        "panda_hand_tcp",
        "--q",
        q,
    ];
    let human = imp(&args);
    assert!(
        human.status.success(),
        "{}",
        String::from_utf8_lossy(&human.stderr)
    );
    let stdout = String::from_utf8(human.stdout).unwrap();
    let json: Value =
        serde_json::from_slice(&imp(&[&args[..], &["--json"]].concat()).stdout).unwrap();
    for (k, (got, want)) in printed(&stdout, "quaternion (w, x, y, z)")
        .iter()
        .zip(numbers(&json["orientation"]["quaternion"]))
        .enumerate()
    {
        assert_printed(&format!("Panda quaternion {k}"), *got, want);
    }
    let rpy: Vec<f64> = printed(&stdout, "rpy (deg; Rz(yaw) Ry(pitch) Rx(roll))")
        .iter()
        .map(|a| a.to_radians())
        .collect();
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rebuilt = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ];
    // Four digits of an angle near 180° are 0.1°: each entry within 2e-3.
    let rotation = matrix(&json["orientation"]["matrix"]);
    for r in 0..3 {
        for c in 0..3 {
            assert!(
                (rebuilt[r][c] - rotation[r][c]).abs() < 2e-3,
                "Panda R[{r}][{c}]: from the printed rpy {}, imp {}",
                rebuilt[r][c],
                rotation[r][c]
            );
        }
    }
    // The ready pose: q6 = q2 − q4, so the hand's z axis is the world's −z.
    for (r, want) in [0.0, 0.0, -1.0].into_iter().enumerate() {
        assert_printed(&format!("hand axis {r}"), rotation[r][2], want);
    }
}
