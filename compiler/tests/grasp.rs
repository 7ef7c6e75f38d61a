//! `grasp` and `release` (issue 13 §5) against closed forms and balances.
//!
//! A grasp of a workpiece of mass m_w at rest by a hand moving at v is an inelastic
//! capture: the impulse acts on the arm and the workpiece alone, so the arm's
//! generalized momentum I(q) q̇ is conserved, and the kinetic energy lost is
//! ½ vᵀ (Λ − Λ (Λ + m_w)⁻¹ Λ) v with Λ the arm's own inertia at the end-point; along
//! an eigenvector of Λ of eigenvalue m_h that is ½ m_h m_w / (m_h + m_w) v². A
//! release takes no impulse and the workpiece leaves with ½ m_w v². With the
//! interface force measured, a held payload moves the rest point of a valley of
//! stiffness k by m_w g / k (eq. 10 at rest), and the damping a tolerance derives,
//! b = √(2 k m), takes m = M + m_w in the phases that hold it.

use imp_compiler::{NoFiles, compile};
use imp_runtime::program::{Field, Program, RobotSpec};
use imp_runtime::sim::{Plant, RunOptions, RuntimeError, run};
use imp_runtime::world::{Scaling, build_arm, with_tip_mass};
use nalgebra::{Matrix2, Vector2};

fn program(source: &str) -> Program {
    let compiled = compile(source, "grasp.imp", &NoFiles);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    compiled.programs[0].clone()
}

const ARM: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
    GRAVITY
}

endpoint {
    mass 2 kg
}
";

fn arm(gravity: bool) -> String {
    ARM.replace(
        "GRAVITY",
        if gravity {
            "gravity (0, -9.81) m/s^2"
        } else {
            ""
        },
    )
}

/// The spherical arm's reach joint moves the boom alone, along itself, with no
/// inertial coupling to yaw or pitch (the boom's centre lies on its axis): its
/// effective mass along the boom is m_h = the boom's mass, and a grasp while only
/// the reach moves loses ½ m_h m_w / (m_h + m_w) v² and leaves the reach at
/// v m_h / (m_h + m_w); the release after it carries off ½ m_w v'², q̇ unchanged.
#[test]
fn a_grasp_by_a_moving_hand_loses_the_inelastic_captures_closed_form() {
    let boom = 3.0;
    let workpiece = 0.8;
    let spec = RobotSpec::Spherical {
        name: "crane".to_string(),
        height: 0.4,
        travel: (0.2, 0.9),
        column_mass: 5.0,
        column_inertia: 0.2,
        boom_mass: boom,
        boom_length: 0.6,
        boom_inertia: None,
        friction: [0.0; 3],
        effort: [f64::INFINITY; 3],
        gravity: [0.0; 3],
        base: [0.0; 3],
    };
    let bare = build_arm(&spec, Scaling::default(), 0.0, None).expect("the arm");
    let mut loaded = with_tip_mass(&bare.chain, workpiece).expect("with the workpiece");
    let v = 0.4;
    let q = [0.3, 0.2, 0.6];
    let mut plant = Plant::new(bare.chain, bare.base, 3, &q, &[0.0, 0.0, v]);
    let (_, before) = plant.end_point().expect("end-point");
    assert!((before.norm() - v).abs() < 1e-12, "{before}");

    let lost = plant.change_payload(&mut loaded, true).expect("grasp");
    let expected = 0.5 * boom * workpiece / (boom + workpiece) * v * v;
    assert!(
        (lost - expected).abs() <= 1e-12 * expected,
        "lost {lost} J, closed form {expected} J"
    );
    let after = v * boom / (boom + workpiece);
    assert!(plant.qd[0].abs() < 1e-12 && plant.qd[1].abs() < 1e-12);
    assert!((plant.qd[2] - after).abs() < 1e-12, "{:?}", plant.qd);

    let carried = plant.change_payload(&mut loaded, false).expect("release");
    let expected = 0.5 * workpiece * after * after;
    assert!(
        (carried - expected).abs() <= 1e-12 * expected,
        "carried off {carried} J, ½ m_w v² = {expected} J"
    );
    assert!((plant.qd[2] - after).abs() < 1e-12, "a release keeps q̇");
}

/// The same capture on the two-link arm in a general direction: the loss is the
/// quadratic form of Λ − Λ (Λ + m_w)⁻¹ Λ, with Λ = (J I⁻¹ Jᵀ)⁻¹ from the
/// closed-form inertia of the two uniform rods (not the code's CRBA).
#[test]
fn a_grasp_on_the_two_link_arm_loses_the_quadratic_form_of_its_inertia() {
    let spec = program(&format!(
        "{}task t {{ valley v at (0.5 m, 0.3 m) stiffness 100 N/m damping 20 N*s/m }}",
        arm(false)
    ))
    .robot;
    let bare = build_arm(&spec, Scaling::default(), 0.0, None).expect("the arm");
    let workpiece = 0.5;
    let mut loaded = with_tip_mass(&bare.chain, workpiece).expect("with the workpiece");
    let (q1, q2) = (0.4_f64, 1.3_f64);
    let qd = [0.7, -0.9];
    let mut plant = Plant::new(bare.chain, bare.base, 2, &[q1, q2], &qd);
    let lost = plant.change_payload(&mut loaded, true).expect("grasp");

    let (m1, m2, l1, l2) = (2.0, 1.5, 0.5, 0.4);
    let c2 = q2.cos();
    let inertia = Matrix2::new(
        m1 * l1 * l1 / 3.0 + m2 * (l1 * l1 + l2 * l2 / 3.0 + l1 * l2 * c2),
        m2 * (l2 * l2 / 3.0 + l1 * l2 * c2 / 2.0),
        m2 * (l2 * l2 / 3.0 + l1 * l2 * c2 / 2.0),
        m2 * l2 * l2 / 3.0,
    );
    let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
    let jacobian = Matrix2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12);
    let lambda = (jacobian * inertia.try_inverse().expect("I") * jacobian.transpose())
        .try_inverse()
        .expect("Λ");
    let v = jacobian * Vector2::new(qd[0], qd[1]);
    let held = (lambda + Matrix2::identity() * workpiece)
        .try_inverse()
        .expect("Λ + m_w");
    let expected = 0.5 * (v.transpose() * (lambda - lambda * held * lambda) * v)[(0, 0)];
    assert!(
        (lost - expected).abs() <= 1e-9 * expected,
        "lost {lost} J, closed form {expected} J"
    );
    // Bounded as every capture is: more than nothing, less than ½ m_w v².
    assert!(lost > 0.0 && lost < 0.5 * workpiece * v.norm_squared());
}

/// A hand moving at about 0.2 m/s takes a workpiece at rest in zero gravity: the
/// run reports the capture's loss between 0 and ½ m_w v², and the energy verdict
/// judges both phases passive (the capture falls between them; a grasp is no
/// source of energy).
#[test]
fn a_grasp_by_a_moving_hand_is_no_passivity_violation() {
    let source = format!(
        "{}task pick {{
    damper air 10 N*s/m
    phase reach until reached near within 3 mm {{
        valley near at (0.55 m, 0.4 m) stiffness 300 N/m
    }}
    phase take for 1 s {{
        grasp part
        valley hold at (0.55 m, 0.4 m) stiffness 300 N/m damping 60 N*s/m
    }}
}}

world {{
    start q (6.14 deg, 76.26 deg)
    workpiece part mass 0.5 kg at (0.553 m, 0.4 m)
    sensing force on
}}
",
        arm(false)
    );
    let result = run(&program(&source), &RunOptions::default()).expect("runs");
    let phases = &result.summary.phases;
    let change = phases[1]
        .payload
        .as_ref()
        .and_then(|p| p.change.as_ref())
        .expect("the grasp is reported");
    assert_eq!(change.kind, "grasp");
    assert!(change.speed > 0.1, "a moving hand: {} m/s", change.speed);
    assert!(
        change.energy_lost > 0.0 && change.energy_lost < 0.5 * 0.5 * change.speed.powi(2),
        "{} J at {} m/s",
        change.energy_lost,
        change.speed
    );
    assert_eq!(phases[1].payload.as_ref().map(|p| p.held), Some(0.5));
    for phase in phases {
        assert!(
            phase.active_sources.is_empty(),
            "{:?}",
            phase.active_sources
        );
        assert_eq!(
            phase.energy_never_rose,
            Some(true),
            "phase `{}`: rise {} J, tolerance {} J",
            phase.name,
            phase.energy_rise,
            phase.energy_tolerance
        );
    }
}

/// Held still by a valley of stiffness k with the interface force measured, the
/// end-point rests on the target before the grasp (the controller compensates
/// the arm's own weight) and m_w g / k below it after.
#[test]
fn a_grasped_payload_sags_the_rest_point_by_m_g_over_k() {
    let k = 2000.0;
    let source = format!(
        "{}task hold {{
    valley seat at (0.5 m, 0.35 m) stiffness {k} N/m damping 150 N*s/m
    phase before until reached within 0.1 mm and speed < 0.1 mm/s {{
    }}
    phase after for 3 s {{
        grasp part
    }}
}}

world {{
    start q (6.14 deg, 76.26 deg)
    workpiece part mass 0.5 kg at (0.5 m, 0.35 m)
    sensing force on
    duration 8 s
}}
",
        arm(true)
    );
    let program = program(&source);
    let options = RunOptions {
        trace: true,
        ..RunOptions::default()
    };
    let result = run(&program, &options).expect("runs");
    let trace = result.trace.as_ref().expect("a trace");
    let row = trace.row(trace.len() - 1);
    let at = |c: &str| row[trace.column_index(c).expect(c)];
    let sag = 0.35 - at("y");
    let expected = 0.5 * 9.81 / k;
    assert!(
        (sag - expected).abs() < 1e-3 * expected,
        "sag {sag} m, m g / k = {expected} m"
    );
    assert!((at("x") - 0.5).abs() < 1e-3 * expected, "x {}", at("x"));
    assert_eq!(at("payload"), 0.5);
    // Before the grasp, on the target.
    let before = &result.summary.phases[0];
    assert!(before.valleys[0].final_error < 1e-4);
}

/// The damping a tolerance derives follows the payload of each phase: √(2 k M)
/// before the grasp, √(2 k (M + m_w)) while held, √(2 k M) after the release.
#[test]
fn derived_damping_follows_the_payload_of_each_phase() {
    let source = format!(
        "{}task move {{
    valley seat at (0.5 m, 0.35 m) tolerance (force 10 N, position 2 mm)
    phase reach until reached within 1 mm {{
    }}
    phase carry for 1 s {{
        grasp part
    }}
    phase leave for 1 s {{
        release part
    }}
}}

world {{
    start q (6.14 deg, 76.26 deg)
    workpiece part mass 0.5 kg at (0.5 m, 0.35 m)
    sensing force on
}}
",
        arm(false)
    );
    let program = program(&source);
    let k: f64 = 10.0 / 2e-3;
    let damping = |phase: usize| {
        let seat = program.phases[phase]
            .primitives
            .iter()
            .find(|p| p.name == "seat")
            .expect("seat");
        let Field::Valley {
            damping: Some(d), ..
        } = &seat.field
        else {
            panic!("a damped valley")
        };
        d[0][0]
    };
    for (phase, mass) in [(0, 2.0), (1, 2.5), (2, 2.0)] {
        let expected = (2.0 * k * mass).sqrt();
        assert!(
            (damping(phase) - expected).abs() < 1e-9 * expected,
            "phase {phase}: {} N·s/m, √(2 k m) = {expected}",
            damping(phase)
        );
    }
    assert_eq!(program.payloads(), vec![0.0, 0.5, 0.0]);
    // Both derivations are in the program, told apart by their mass.
    let dampings: Vec<_> = program
        .derivations
        .iter()
        .filter(|d| d.quantity == "seat.damping")
        .collect();
    assert_eq!(dampings.len(), 2, "{dampings:?}");
}

/// The sampled damper's limit 2 m / dt (E0571) takes m = M + m_w in a phase that
/// holds the workpiece with the interface force measured: a damper between
/// 2 M / dt and 2 (M + m_w) / dt is refused only where the hand is empty. The run
/// confirms the held loop is stable: its energy never rises.
#[test]
fn the_sampled_damper_limit_follows_the_payload() {
    let task = |grasped: &str| {
        format!(
            "{}task t {{
    phase reach until reached near within 1 mm and speed < 1 mm/s {{
        valley near at (0.55 m, 0.4 m) stiffness 300 N/m damping 40 N*s/m
    }}
    phase take for 1 s {{
        {grasped}
        valley hold at (0.50 m, 0.4 m) stiffness 300 N/m
        damper thick 4500 N*s/m
    }}
}}

world {{
    start q (6.14 deg, 76.26 deg)
    workpiece part mass 0.5 kg at (0.55 m, 0.4 m)
    sensing force on
}}
",
            arm(false)
        )
    };
    let codes = |source: &str| -> Vec<String> {
        compile(source, "t.imp", &NoFiles)
            .diags
            .iter()
            .filter_map(|d| miette::Diagnostic::code(d).map(|c| c.to_string()))
            .collect()
    };
    // Without the grasp the workpiece would need `at` removed to be held from the
    // start; an empty hand in both phases: refused.
    let empty = task("")
        .replace(" at (0.55 m, 0.4 m)\n", "\n")
        .replace("    workpiece part mass 0.5 kg\n", "");
    assert!(
        codes(&empty).contains(&"E0571".to_string()),
        "{:?}",
        codes(&empty)
    );
    let held = task("grasp part");
    assert!(
        !codes(&held).contains(&"E0571".to_string()),
        "{:?}",
        codes(&held)
    );
    let result = run(&program(&held), &RunOptions::default()).expect("runs");
    let take = &result.summary.phases[1];
    assert_eq!(take.energy_never_rose, Some(true), "{take:?}");
}

/// A grasp where the end-point is not at the workpiece ends the run with E1050 and
/// the distance.
#[test]
fn a_grasp_away_from_the_workpiece_ends_the_run() {
    let source = format!(
        "{}task pick {{
    damper air 30 N*s/m
    phase reach for 0.1 s {{
        valley near at (0.55 m, 0.4 m) stiffness 300 N/m
    }}
    phase take for 1 s {{
        grasp part
        valley hold at (0.55 m, 0.4 m) stiffness 300 N/m
    }}
}}

world {{
    start q (6.14 deg, 76.26 deg)
    workpiece part mass 0.5 kg at (0.55 m, 0.4 m)
}}
",
        arm(false)
    );
    let program = program(&source);
    let error = run(&program, &RunOptions::default()).expect_err("the grasp misses");
    let RuntimeError::GraspMissed {
        phase,
        workpiece,
        t,
        distance_mm,
        ..
    } = &error
    else {
        panic!("{error:?}")
    };
    assert_eq!((phase.as_str(), workpiece.as_str()), ("take", "part"));
    assert!((t - 0.1).abs() < 1e-9);
    // The start's end-point is 50 mm from the workpiece; 0.1 s of a 300 N/m
    // valley closes only part of that.
    assert!(
        *distance_mm > 5.0 && *distance_mm < 50.0,
        "{distance_mm} mm"
    );
    assert_eq!(
        miette::Diagnostic::code(&error).map(|c| c.to_string()),
        Some("E1050".to_string())
    );
}
