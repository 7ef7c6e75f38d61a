//! Unit tests of lowering: the program the checked tree maps to, checked
//! against the paper's rules computed by hand, and the diagnostics only
//! lowering can report, by their text.

use imp_runtime::program::{Field, Program};

/// The tests' shared arm and end-point (`compiler/tests/common/preamble.rs`).
const ROBOT: &str = crate::preamble::PLANAR_ARM;

fn program(rest: &str) -> Program {
    let source = format!("{ROBOT}{rest}");
    let c = crate::compile(&source, "t.imp", &super::NoFiles);
    let errors: Vec<String> = c
        .diags
        .iter()
        .filter(|d| d.is_error())
        .map(ToString::to_string)
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    c.programs.into_iter().next().expect("one program")
}

fn fields(p: &Program, phase: usize) -> Vec<&Field> {
    p.phases[phase]
        .primitives
        .iter()
        .map(|p| &p.field)
        .collect()
}

#[test]
fn tolerance_gains_follow_eqs_32_and_33() {
    let p = program(
        "task t { valley v at (0.5 m, 0.3 m) tolerance (force 10 N, position 1 mm) }\nworld { workpiece part mass 0.5 kg }",
    );
    let Field::Valley {
        stiffness, damping, ..
    } = fields(&p, 0)[0]
    else {
        panic!()
    };
    // k = F_tol / X_tol = 10 N / 1 mm; b = sqrt(2 k m) with m the end-point
    // mass plus the workpiece, 2.5 kg.
    let k = 10.0 / 0.001;
    let b = (2.0 * k * 2.5f64).sqrt();
    assert!((stiffness[0][0] - k).abs() < 1e-9 && stiffness[0][1] == 0.0);
    let d = damping.as_ref().expect("a derived damping");
    assert!((d[1][1] - b).abs() < 1e-9, "{d:?}");
    assert_eq!(p.derivations.len(), 2, "{:?}", p.derivations);
}

#[test]
fn admittance_rules_follow_eqs_26_and_30() {
    let p = program(
        "task t {
            valley v at (0.5 m, 0.3 m) stiffness 100 N/m
            damper a admittance 0.02 m/N/s power
            damper b admittance 0.02 m/N/s manipulation weight 3 N^2*s^2/m^2
        }",
    );
    let f = fields(&p, 0);
    let (Field::Damper { damping: a, .. }, Field::Damper { damping: b, .. }) = (f[1], f[2]) else {
        panic!()
    };
    // Z = 1/Y (eq. 26) and Z = p² Y (eq. 30).
    assert!((a[0][0] - 50.0).abs() < 1e-9, "{a:?}");
    assert!((b[1][1] - 0.06).abs() < 1e-12, "{b:?}");
}

#[test]
fn every_phase_has_the_task_primitives_first() {
    let p = program(
        "task t {
            damper air 10 N*s/m
            phase a for 1 s { valley v at (0.5 m, 0.3 m) stiffness 100 N/m }
            phase b { valley w at (0.4 m, 0.3 m) stiffness 100 N/m }
        }",
    );
    let names = |i: usize| -> Vec<&str> {
        p.phases[i]
            .primitives
            .iter()
            .map(|p| p.name.as_str())
            .collect()
    };
    assert_eq!((names(0), names(1)), (vec!["air", "v"], vec!["air", "w"]));
    assert_eq!(p.phases[0].duration, Some(1.0));
    // The location is the primitive's name: `w` on line 12 (the fourth
    // after the preamble's eight), after 12 spaces and `phase b { valley `.
    assert_eq!(
        (
            p.phases[1].primitives[1].location.line,
            p.phases[1].primitives[1].location.column
        ),
        (12, 30)
    );
}

#[test]
fn joint_space_primitives_cover_their_joints() {
    let p = program(
        "task t {
            valley v at (0.5 m, 0.3 m) stiffness 100 N/m
            posture r q (0 deg, 90 deg) stiffness 2 N*m/rad
            barrier b joints range (-170 deg, 170 deg) margin 10 deg height 0.2 J
        }",
    );
    let f = fields(&p, 0);
    let Field::Posture {
        stiffness, damping, ..
    } = f[1]
    else {
        panic!()
    };
    assert_eq!(
        (stiffness.as_slice(), damping.as_slice()),
        (&[2.0, 2.0][..], &[0.0, 0.0][..])
    );
    let Field::Barrier { joints, .. } = f[2] else {
        panic!()
    };
    assert_eq!(joints, &[0, 1]);
}

#[test]
fn a_limit_in_a_definition_limits_the_task() {
    // Lowering once read limits from the task's own statements only.
    let p = program(
        "def slow() = limit speed 100 m/s
        task t {
            valley v at (0.5 m, 0.3 m) stiffness 100 N/m
            damper air 10 N*s/m
            use s = slow()
        }",
    );
    assert_eq!(p.limits.speed, Some(100.0));
}

/// The Panda's URDF, from memory.
struct Panda;

impl super::Files for Panda {
    fn read(&self, path: &str) -> Result<String, String> {
        match path {
            "robots/panda.urdf" => {
                Ok(include_str!("../../../examples/robots/panda.urdf").to_string())
            }
            other => Err(format!("no `{other}`")),
        }
    }
}

#[test]
fn a_urdf_arm_checks_its_joint_counts() {
    let source = "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand_tcp\"
endpoint { mass 3 kg }
task t { valley v at (0.45 m, 0.2 m, 0.3 m) stiffness 100 N/m\n damper air 60 N*s/m }
world { start q (0 deg, -30 deg, 0 deg, -120 deg, 0 deg, 100 deg, 45 deg) qd (0 rad/s, 1 rad/s) }";
    let c = crate::compile(source, "t.imp", &Panda);
    let text: Vec<String> = c
        .diags
        .iter()
        .filter(|d| d.is_error())
        .map(ToString::to_string)
        .collect();
    // A `qd` of the wrong length was once replaced by zeros without a word.
    assert_eq!(text.len(), 1, "{text:?}");
    assert!(text[0].contains("start qd"), "{text:?}");
}

#[test]
fn a_barrier_needs_a_joint_and_a_range() {
    // Both once compiled: a barrier on joints without a range is never
    // active, and a joint the URDF arm lacks failed only when run.
    let source = format!(
        "{ROBOT}task t {{ valley v at (0.5 m, 0.3 m) stiffness 100 N/m\n damper air 10 N*s/m\n barrier b joints margin 10 deg height 0.2 J }}"
    );
    let c = crate::compile(&source, "t.imp", &super::NoFiles);
    let text: Vec<String> = c.diags.iter().map(ToString::to_string).collect();
    assert_eq!(text, ["`barrier` needs `range`"], "{text:?}");
    let source = "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand_tcp\"
endpoint { mass 3 kg }
task t { valley v at (0.45 m, 0.2 m, 0.3 m) stiffness 100 N/m\n damper air 60 N*s/m\n barrier b joint 9 margin 5 deg height 0.1 J }";
    let c = crate::compile(source, "t.imp", &Panda);
    let text: Vec<String> = c.diags.iter().map(ToString::to_string).collect();
    assert_eq!(text, ["joint 9 does not exist"], "{text:?}");
    // With a joint of the arm, whose URDF gives it limits, it compiles.
    let source = source.replace("joint 9", "joint 4");
    assert!(!crate::compile(&source, "t.imp", &Panda).has_errors());
}

/// Romeo's URDF (example-robot-data), whose grippers hang on joints of their own behind
/// massless links.
struct Romeo;

impl super::Files for Romeo {
    fn read(&self, path: &str) -> Result<String, String> {
        match path {
            "romeo.urdf" => Ok(include_str!(
                "../../../runtime/tests/fixtures/urdf/romeo_laas_small.urdf"
            )
            .to_string()),
            other => Err(format!("no `{other}`")),
        }
    }
}

#[test]
fn a_urdf_joint_that_moves_nothing_is_refused_by_name() {
    let task = |tip: &str| {
        format!(
            "robot romeo = urdf \"romeo.urdf\" tip \"{tip}\"
endpoint {{ mass 2 kg }}
task t {{ valley v at (0.1 m, 0.3 m, 0.2 m) stiffness 100 N/m\n damper air 30 N*s/m }}"
        )
    };
    let refused = crate::compile(&task("l_gripper"), "t.imp", &Romeo);
    let text: Vec<String> = refused.diags.iter().map(ToString::to_string).collect();
    assert!(
        text.iter().any(|t| t.contains(
            "joint `l_gripper_joint` moves no mass or inertia, so the joint-space inertia cannot be inverted"
        )),
        "{text:?}"
    );
    // The wrist above it: the chain is usable (whatever the task's other checks say).
    let wrist = crate::compile(&task("l_wrist"), "t.imp", &Romeo);
    let text: Vec<String> = wrist.diags.iter().map(ToString::to_string).collect();
    assert!(
        !text.iter().any(|t| t.contains("cannot be used")),
        "{text:?}"
    );
}

/// `noise torque S_r` stands alone (issue 12): a white-noise torque with no force
/// noise, its force strength zero; a `noise` with neither strength is E0403.
#[test]
fn a_noise_torque_stands_alone() {
    let source = "robot arm = planar {\n    link a length 0.2 m, mass 1 kg\n    link b length 0.4 m, mass 2 kg\n    link c length 0.6 m, mass 3 kg\n}\nendpoint {\n    mass 2 kg\n    inertia 0.05 kg*m^2\n}\ntask t {\n    valley v at (0.6 m, 0.5 m) stiffness 200 N/m damping 40 N*s/m orientation 60 deg rotational stiffness 5 N*m/rad rotational damping 1 N*m*s/rad\n}\nworld {\n    sensing force on\n    NOISE\n}\n";
    let compile =
        |noise: &str| crate::compile(&source.replace("NOISE", noise), "t.imp", &super::NoFiles);
    let c = compile("noise torque 0.0001 N^2*m^2*s seed 3");
    assert!(c.diags.iter().all(|d| !d.is_error()), "{:?}", c.diags);
    let noise = c.programs[0].world.noise.clone().expect("a noise");
    assert_eq!(
        (noise.strength, noise.torque, noise.seed),
        (0.0, Some(1e-4), 3)
    );

    let c = compile("noise seed 3");
    let codes: Vec<String> = c
        .diags
        .iter()
        .filter_map(|d| miette::Diagnostic::code(d).map(|c| c.to_string()))
        .collect();
    assert_eq!(codes, ["E0403"], "{:?}", c.diags);
    assert!(c.diags[0].to_string().contains("`strength` or `torque`"));
}
