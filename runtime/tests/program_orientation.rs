//! Programs with orientation (issue 12): `Program::validate` refuses every malformed
//! orientation valley with its code, version-1 programs without one load and mean what
//! they meant, and the simulator runs one (the 1:2:3 planar arm turning its end angle).

#[path = "run_helpers.rs"]
mod helpers;

use imp_runtime::program::*;
use imp_runtime::sim::{self, RunOptions};

/// A program the compiler wrote (a planar 2-link arm with phases, dampers and hills).
fn compiled() -> Program {
    Program::from_ron(include_str!("../../tests/compile/phases_and_sources.ron"))
        .expect("the compiled golden loads")
}

/// The code the loader gives the program, written as RON and read back.
fn refusal(p: &Program) -> String {
    let err = Program::from_ron(&p.to_ron()).expect_err("the loader must refuse it");
    miette::Diagnostic::code(&err).unwrap().to_string()
}

fn link(name: &str, length: f64, mass: f64) -> PlanarLinkSpec {
    PlanarLinkSpec {
        name: name.to_string(),
        length,
        mass,
        com: None,
        inertia: None,
        friction: 0.0,
        effort: f64::INFINITY,
        range: None,
    }
}

fn turn(phi: f64, k: f64, b: f64) -> Primitive {
    Primitive {
        name: "turn".to_string(),
        field: Field::Orientation {
            target: vec![(phi / 2.0).cos(), 0.0, 0.0, (phi / 2.0).sin()],
            stiffness: vec![vec![k]],
            damping: Some(vec![vec![b]]),
            schedule: None,
        },
        location: Location::default(),
    }
}

/// The 1:2:3 arm holding its end-point at the start position and turning its end
/// angle by −0.2 rad (towards a straighter elbow: +0.3 rad would lead it through the
/// singular configuration q₂ = 0), with tolerance-style gains (ζ = 1/√2 for both).
fn planar_turn() -> Program {
    let mut p = compiled();
    p.robot = RobotSpec::Planar {
        name: "arm".to_string(),
        links: vec![
            link("a", 0.2, 1.0),
            link("b", 0.4, 2.0),
            link("c", 0.6, 3.0),
        ],
        gravity: [0.0, -9.81, 0.0],
        base: [0.0, 0.0, 0.0],
    };
    let q0 = [0.4f64, 0.9, 0.8];
    let x0 = [
        0.2 * q0[0].cos() + 0.4 * (q0[0] + q0[1]).cos() + 0.6 * (q0[0] + q0[1] + q0[2]).cos(),
        0.2 * q0[0].sin() + 0.4 * (q0[0] + q0[1]).sin() + 0.6 * (q0[0] + q0[1] + q0[2]).sin(),
    ];
    let (mass, inertia, k, k_r) = (2.0f64, 0.05f64, 400.0f64, 2.0f64);
    p.endpoint = Endpoint {
        mass: vec![mass, mass],
        inertia: Some(inertia.into()),
    };
    let hold = Primitive {
        name: "hold".to_string(),
        field: Field::Valley {
            target: Target::Fixed(x0.to_vec()),
            stiffness: vec![vec![k, 0.0], vec![0.0, k]],
            damping: Some(vec![
                vec![(2.0 * k * mass).sqrt(), 0.0],
                vec![0.0, (2.0 * k * mass).sqrt()],
            ]),
            bound: None,
        },
        location: Location::default(),
    };
    let phi = q0.iter().sum::<f64>() - 0.2;
    p.phases.truncate(1);
    p.phases[0].primitives = vec![hold, turn(phi, k_r, (2.0 * k_r * inertia).sqrt())];
    p.phases[0].duration = None;
    p.phases[0].until = None;
    p.world.start_q = q0.to_vec();
    p.world.start_qd = vec![0.0; 3];
    p.world.noise = None;
    p.world.invaders = vec![];
    p.world.model_error = ModelError {
        mass: 0.0,
        length: 0.0,
        friction: 0.0,
    };
    p.world.force_sensing = false;
    p.world.duration = 3.0;
    p.world.dt = 0.001;
    p.certificates.passive = true;
    p.certificates.active_sources = vec![];
    p
}

fn orientation(p: &mut Program) -> (&mut Vec<f64>, &mut Matrix, &mut Option<Matrix>) {
    p.phases
        .iter_mut()
        .flat_map(|ph| ph.primitives.iter_mut())
        .find_map(|prim| match &mut prim.field {
            Field::Orientation {
                target,
                stiffness,
                damping,
                ..
            } => Some((target, stiffness, damping)),
            _ => None,
        })
        .expect("the program has an orientation valley")
}

#[test]
fn a_planar_orientation_program_is_valid_and_round_trips() {
    let p = planar_turn();
    assert_eq!(p.violations(), Vec::new());
    assert!(p.has_orientation());
    assert_eq!(Program::from_ron(&p.to_ron()).unwrap(), p);
    assert_eq!(p.version, VERSION);
    // A version-1 program without orientation: no orientation, nothing changed.
    assert!(!compiled().has_orientation());
}

/// The same program written as `version` instead of the current version.
fn as_version(p: &Program, version: u32) -> String {
    let text = p.to_ron();
    let current = format!("version: {VERSION},");
    assert!(text.contains(&current), "the writer names its version");
    text.replacen(&current, &format!("version: {version},"), 1)
}

/// Version 2 added the orientation valley: a version-1 program without one reads as
/// it always did, one with an orientation valley cannot come from a version-1 writer
/// and is refused, and versions outside 1–2 are unknown.
#[test]
fn version_one_reads_when_it_has_no_orientation() {
    assert_eq!((OLDEST_VERSION, VERSION), (1, 2));
    // The golden has hills around spheres with a core, whose profile version 2
    // changed: a version-1 program with one is refused (E0925) …
    let cored = compiled();
    assert!(cored.hill_with_an_inside().is_some());
    let err = Program::from_ron(&as_version(&cored, 1)).unwrap_err();
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0925");
    // … and without them it reads as the same program.
    let mut plain = cored;
    for phase in &mut plain.phases {
        phase.primitives.retain(|p| match &p.field {
            Field::Hill { shape, .. } => !shape.has_inside(),
            _ => true,
        });
    }
    assert!(plain.hill_with_an_inside().is_none());
    let read = Program::from_ron(&as_version(&plain, 1)).expect("a version-1 program loads");
    assert_eq!(read.version, 1);
    assert_eq!(
        Program {
            version: VERSION,
            ..read
        },
        plain
    );

    let err = Program::from_ron(&as_version(&planar_turn(), 1)).unwrap_err();
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0903");
    assert!(err.to_string().contains("new in version 2"), "{err}");

    for version in [0, 3] {
        let err = Program::from_ron(&as_version(&plain, version)).unwrap_err();
        assert_eq!(err, ProgramError::UnknownVersion { found: version });
    }
}

/// A way to break a valid program.
type Breaker = fn(&mut Program);

#[test]
fn malformed_orientation_valleys_are_refused_with_codes() {
    let cases: [(&str, Breaker); 8] = [
        ("E0903", |p| p.endpoint.inertia = None),
        ("E0905", |p| p.endpoint.inertia = Some((-0.1).into())),
        ("E0903", |p| orientation(p).0.push(0.0)),
        ("E0903", |p| orientation(p).0[0] = 2.0),
        ("E0903", |p| *orientation(p).0 = vec![0.0, 1.0, 0.0, 0.0]),
        ("E0904", |p| orientation(p).0[3] = f64::NAN),
        ("E0906", |p| orientation(p).1[0][0] = -1.0),
        ("E0903", |p| {
            *orientation(p).1 = vec![vec![1.0, 0.0], vec![0.0, 1.0]]
        }),
    ];
    for (index, (code, break_it)) in cases.iter().enumerate() {
        let mut p = planar_turn();
        break_it(&mut p);
        assert_eq!(&refusal(&p), code, "case {index}: {:?}", p.violations());
    }
    let mut p = planar_turn();
    *orientation(&mut p).2 = Some(vec![vec![-0.5]]);
    assert_eq!(refusal(&p), "E0906");
}

/// The planar turn with its orientation valley replaced by a rotational damper and a
/// bias torque (issue 12): a task with orientation without an orientation valley.
fn planar_spin() -> Program {
    let mut p = planar_turn();
    p.phases[0]
        .primitives
        .retain(|prim| !prim.field.is_rotational());
    for (name, field) in [
        (
            "spin",
            Field::RotationalDamper {
                damping: vec![vec![0.5]],
            },
        ),
        ("twist", Field::BiasTorque { torque: vec![0.1] }),
    ] {
        p.phases[0].primitives.push(Primitive {
            name: name.to_string(),
            field,
            location: Location::default(),
        });
    }
    p
}

/// Version 2 added the rotational damper and the bias torque too: a program with
/// either is a task with orientation (it needs the inertia), round-trips, is refused as
/// a version-1 program naming what is new (E0903), and malformed ones are refused
/// with their codes.
#[test]
fn rotational_dampers_and_bias_torques_are_version_two_fields() {
    let p = planar_spin();
    assert_eq!(p.violations(), Vec::new());
    assert!(p.has_orientation());
    assert_eq!(Program::from_ron(&p.to_ron()).unwrap(), p);
    let err = Program::from_ron(&as_version(&p, 1)).unwrap_err();
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0903");
    assert!(err.to_string().contains("rotational dampers"), "{err}");
    let mut torque_only = p.clone();
    torque_only.phases[0]
        .primitives
        .retain(|prim| !matches!(prim.field, Field::RotationalDamper { .. }));
    let err = Program::from_ron(&as_version(&torque_only, 1)).unwrap_err();
    assert!(err.to_string().contains("bias torques"), "{err}");

    let cases: [(&str, Breaker); 5] = [
        ("E0903", |p| p.endpoint.inertia = None),
        ("E0906", |p| set_spin(p, vec![vec![-0.5]])),
        ("E0903", |p| {
            set_spin(p, vec![vec![0.5, 0.0], vec![0.0, 0.5]])
        }),
        ("E0903", |p| set_twist(p, vec![0.0, 0.0, 0.1])),
        ("E0904", |p| set_twist(p, vec![f64::INFINITY])),
    ];
    for (index, (code, break_it)) in cases.iter().enumerate() {
        let mut p = planar_spin();
        break_it(&mut p);
        assert_eq!(&refusal(&p), code, "case {index}: {:?}", p.violations());
    }
}

/// A per-axis end-point inertia (version 2) is written as a list of three, reads back
/// as it was written beside a version-2 program's scalar one, and is refused on a
/// planar task (which turns about z alone, E0903), with a value that is not positive
/// (E0905), and in a version-1 program (E0903, naming it).
#[test]
fn a_per_axis_inertia_is_a_version_two_field() {
    let mut p = planar_turn();
    p.endpoint.inertia = Some(Inertia::Axes([0.05, 0.05, 0.05]));
    assert_eq!(refusal(&p), "E0903");
    assert!(
        p.violations()
            .iter()
            .any(|v| format!("{v:?}").contains("planar task turns about z alone")),
        "{:?}",
        p.violations()
    );

    // On a spatial program (the Panda holding a valley).
    let q = [0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8];
    let mut spatial = helpers::program(
        helpers::panda_robot(),
        3,
        2.0,
        vec![helpers::phase(
            "hold",
            vec![helpers::valley("v", &[0.4, 0.0, 0.4], 200.0, 40.0)],
        )],
        helpers::world(&q, 1.0),
    );
    assert_eq!(spatial.violations(), Vec::new());
    spatial.endpoint.inertia = Some(Inertia::Axes([0.03, 0.05, 0.08]));
    let text = spatial.to_ron();
    assert!(text.contains("inertia: Some((0.03, 0.05, 0.08))"), "{text}");
    assert_eq!(
        Program::from_ron(&text).unwrap().endpoint.inertia,
        spatial.endpoint.inertia
    );
    spatial.endpoint.inertia = Some(Inertia::Isotropic(0.05));
    let text = spatial.to_ron();
    assert!(text.contains("inertia: Some(0.05)"), "{text}");
    assert_eq!(
        Program::from_ron(&text).unwrap().endpoint.inertia,
        spatial.endpoint.inertia
    );

    spatial.endpoint.inertia = Some(Inertia::Axes([0.03, 0.0, 0.08]));
    let err = Program::from_ron(&spatial.to_ron()).unwrap_err();
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0905");

    spatial.endpoint.inertia = Some(Inertia::Axes([0.03, 0.05, 0.08]));
    let err = Program::from_ron(&as_version(&spatial, 1)).unwrap_err();
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0903");
    assert!(
        err.to_string().contains("per-axis end-point inertia"),
        "{err}"
    );
}

fn set_spin(p: &mut Program, damping: Matrix) {
    for prim in &mut p.phases[0].primitives {
        if let Field::RotationalDamper { damping: d } = &mut prim.field {
            d.clone_from(&damping);
        }
    }
}

fn set_twist(p: &mut Program, torque: Vec<f64>) {
    for prim in &mut p.phases[0].primitives {
        if let Field::BiasTorque { torque: t } = &mut prim.field {
            t.clone_from(&torque);
        }
    }
}

/// The simulator runs the orientation program: the end angle settles on its target
/// (the 4.3 % overshoot of ζ = 1/√2 on the way), the position stays, and the energy
/// verdict of the passive phase holds.
#[test]
fn the_simulator_turns_the_planar_end_angle() {
    let p = planar_turn();
    let result = sim::run(
        &p,
        &RunOptions {
            duration: None,
            dt: None,
            seed: None,
            trace: true,
            trace_every: 1,
            urdf: None,
            max_steps: None,
        },
    )
    .unwrap();
    let trace = result.trace.expect("a trace");
    let columns = trace.columns();
    let at = |name: &str| columns.iter().position(|c| c == name).unwrap();
    let (q1, q2, q3, x, y) = (at("q1"), at("q2"), at("q3"), at("x"), at("y"));
    let target = 0.4 + 0.9 + 0.8 - 0.2;
    let mut overshoot = 0.0f64;
    for i in 0..trace.len() {
        let row = trace.row(i);
        overshoot = overshoot.max((target - row[q1] - row[q2] - row[q3]) / 0.2);
    }
    let last = trace.row(trace.len() - 1);
    let first = trace.row(0);
    assert!((last[q1] + last[q2] + last[q3] - target).abs() < 1e-3);
    assert!((last[x] - first[x]).hypot(last[y] - first[y]) < 1e-4);
    // At 0.2 rad the spring k (1 − cos) is slightly softer than linear: the overshoot
    // is near, not at, e^{−π}.
    assert!(
        (overshoot - (-std::f64::consts::PI).exp()).abs() < 0.01,
        "overshoot {overshoot}"
    );
    let phase = &result.summary.phases[0];
    assert_eq!(phase.energy_never_rose, Some(true), "{phase:?}");

    // The trace's end angle is the planar arm's φ = q1 + q2 + q3 (wrapped to ±π), its
    // angular velocity q̇1 + q̇2 + q̇3; the summary's angular error is |φ − φ₀| at the end.
    let (phi, wz, qd1) = (at("phi"), at("wz"), at("qd1"));
    assert_eq!(columns.last().map(String::as_str), Some("tz"));
    for i in (0..trace.len()).step_by(97) {
        let row = trace.row(i);
        let sum = row[q1] + row[q2] + row[q3];
        let wrapped = sum - std::f64::consts::TAU * (sum / std::f64::consts::TAU).round();
        assert!(
            (row[phi] - wrapped).abs() < 1e-9,
            "row {i}: φ {} against {wrapped}",
            row[phi]
        );
        let rate = row[qd1] + row[qd1 + 1] + row[qd1 + 2];
        assert!(
            (row[wz] - rate).abs() < 1e-9,
            "row {i}: ω {} against {rate}",
            row[wz]
        );
    }
    let turned = &phase.orientation_valleys;
    assert_eq!(turned.len(), 1);
    assert_eq!(turned[0].name, "turn");
    assert!((turned[0].initial_error - 0.2).abs() < 1e-9, "{turned:?}");
    let final_phi = last[q1] + last[q2] + last[q3];
    assert!(
        (turned[0].final_error - (final_phi - target).abs()).abs() < 1e-9,
        "{turned:?}"
    );
    assert!(turned[0].settling_time.is_some(), "{turned:?}");
}
