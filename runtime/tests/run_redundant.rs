//! Redundancy and singularity: the 3-link arm (links 1:2:3) converges to its valley
//! with bounded joint motion, its posture valley acting only in the null space; the
//! 2-link arm driven through its stretched (singular) configuration produces no NaN.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Field, Motion, Path, Target};
use imp_runtime::sim::{RunOptions, run};

#[test]
fn the_redundant_arm_converges_with_bounded_joints() {
    let q0 = [deg(20.0), deg(30.0), deg(60.0)];
    let target = [0.60, 0.50];
    let posture = prim(
        "relaxed",
        Field::Posture {
            q: vec![deg(30.0), deg(40.0), deg(50.0)],
            stiffness: vec![2.0; 3],
            damping: vec![0.5; 3],
        },
    );
    let barrier = prim(
        "limits",
        Field::Barrier {
            joints: vec![0, 1, 2],
            range: Some((deg(-150.0), deg(150.0))),
            margin: deg(10.0),
            height: 0.2,
        },
    );
    let p = program(
        three_link(),
        2,
        3.0,
        vec![phase(
            "reach",
            vec![
                valley("target", &target, 300.0, 0.0),
                damper("air", 2, 60.0),
                posture,
                barrier,
            ],
        )],
        world(&q0, 6.0),
    );
    let r = run(
        &p,
        &RunOptions {
            trace: true,
            ..Default::default()
        },
    )
    .unwrap();
    let phase = &r.summary.phases[0];
    assert!(
        phase.valleys[0].final_error < 1e-4,
        "final error {}",
        phase.valleys[0].final_error
    );
    let trace = r.trace.unwrap();
    let qd_columns: Vec<usize> = (1..=3)
        .map(|i| trace.column_index(&format!("qd{i}")).unwrap())
        .collect();
    let q_columns: Vec<usize> = (1..=3)
        .map(|i| trace.column_index(&format!("q{i}")).unwrap())
        .collect();
    let mut fastest: f64 = 0.0;
    for i in 0..trace.len() {
        let row = trace.row(i);
        for (&c, &cq) in qd_columns.iter().zip(&q_columns) {
            fastest = fastest.max(row[c].abs());
            assert!(row[cq].abs() < deg(150.0), "joint left its range");
        }
    }
    // Bounded, not fast: the null space moves as the free arm does under the posture
    // valley (its own Coriolis torque, damping on the null-space velocity only),
    // which peaks near 7 rad/s on this reach.
    assert!(fastest < 10.0, "joint speed {fastest} rad/s");
    // At the end the null-space motion has stopped too.
    let last = trace.row(trace.len() - 1);
    for &c in &qd_columns {
        assert!(
            last[c].abs() < 1e-3,
            "joint still moving at {} rad/s",
            last[c]
        );
    }
}

#[test]
fn the_two_link_arm_through_its_singularity_produces_no_nan() {
    let q0 = [deg(10.0), deg(30.0)];
    // A target that travels out of reach (0.9 m) and back: the arm stretches straight.
    let motion = Motion {
        path: Path::Polyline {
            points: vec![vec![0.7, 0.2], vec![1.1, 0.3], vec![0.6, 0.1]],
        },
        time: 3.0,
    };
    let p = program(
        two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        vec![phase(
            "stretch",
            vec![prim(
                "follow",
                Field::Valley {
                    target: Target::Moving(motion),
                    stiffness: diag(&[400.0, 400.0]),
                    damping: Some(diag(&[40.0, 40.0])),
                    bound: None,
                },
            )],
        )],
        world(&q0, 5.0),
    );
    let r = run(
        &p,
        &RunOptions {
            trace: true,
            ..Default::default()
        },
    )
    .unwrap();
    let trace = r.trace.unwrap();
    assert!(
        trace.data().iter().all(|v| v.is_finite()),
        "a NaN or infinity in the trace"
    );
    // The arm did reach (nearly) straight: |q2| small at some point.
    let iq2 = trace.column_index("q2").unwrap();
    let straightest = (0..trace.len())
        .map(|i| trace.row(i)[iq2].abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        straightest < deg(5.0),
        "closest to straight: {} deg",
        straightest.to_degrees()
    );
    // And it came back to the final target.
    assert!(r.summary.phases[0].valleys[0].final_error < 1e-3);
}

/// The energy of the null space: a 3-link arm whose end-point sits at the bottom of
/// a stiff valley while an undamped posture valley swings the joints through the
/// null space. The continuous closed loop conserves the total energy (end-point,
/// fields and the null-space kinetic energy ½ q̇ᵀ I q̇ − ½ vᵀ W⁻¹ v); what the run
/// shows is the zero-order hold of the posture torque, a negative damping of order
/// ω² dt that vanishes with the step (an undamped sampled spring, b = 0 < k·dt/2):
/// the energy verdict, which tolerates the integration error and one period's hold
/// but not their accumulation over the run, reports it as a rise, and a step four
/// times shorter cuts it about fourfold.
#[test]
fn motion_in_the_null_space_conserves_its_energy() {
    let q0 = [deg(20.0), deg(50.0), deg(40.0)];
    let lengths = [0.2, 0.4, 0.6];
    let target = planar_tip(&lengths, &q0);
    let rest = [deg(45.0), deg(10.0), deg(40.0)];
    let stiffness = 2.0;
    let mut rises = vec![];
    for dt in [1e-3, 2.5e-4] {
        let mut w = world(&q0, 4.0);
        w.dt = dt;
        let p = program(
            three_link(),
            2,
            3.0,
            vec![phase(
                "hold",
                vec![
                    valley("seat", &target, 2000.0, 2.0 * (2000.0f64 * 3.0).sqrt()),
                    prim(
                        "swing",
                        Field::Posture {
                            q: rest.to_vec(),
                            stiffness: vec![stiffness; 3],
                            damping: vec![0.0; 3],
                        },
                    ),
                ],
            )],
            w,
        );
        let r = run(
            &p,
            &RunOptions {
                trace: true,
                ..Default::default()
            },
        )
        .unwrap();
        let trace = r.trace.unwrap();
        let columns: Vec<usize> = (1..=3)
            .map(|i| trace.column_index(&format!("q{i}")).unwrap())
            .collect();
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..trace.len() {
            let row = trace.row(i);
            let u: f64 = columns
                .iter()
                .zip(&rest)
                .map(|(&c, r)| 0.5 * stiffness * (row[c] - r).powi(2))
                .sum();
            low = low.min(u);
            high = high.max(u);
        }
        let phase = &r.summary.phases[0];
        eprintln!(
            "dt {dt} s: posture potential swings {:.4} J; energy rise {:.3e} J (estimate {:.3e} J)",
            high - low,
            phase.energy_rise,
            phase.energy_tolerance
        );
        assert!(high - low > 0.3, "the null space hardly moved");
        assert_eq!(
            phase.energy_never_rose,
            Some(false),
            "the hold's gain is a rise"
        );
        rises.push(phase.energy_rise);
    }
    let ratio = rises[1] / rises[0];
    assert!(
        ratio < 0.3,
        "the rise fell only by {ratio} with a step four times shorter"
    );
}

/// `examples/panda_place.imp` (written out here: the runtime does not compile
/// `.imp`) was reported as violating passivity: its null space's kinetic energy was
/// left out of the total, the controller cancelled the null space's Coriolis torque,
/// its joint damping acted on the whole joint velocity, and the work the task's
/// priority does on the posture valley was counted as created. Both phases pass the
/// verdict now.
#[test]
fn the_panda_carrying_a_part_is_passive() {
    let q0 = [
        0.0,
        deg(-30.0),
        0.0,
        deg(-120.0),
        0.0,
        deg(100.0),
        deg(45.0),
    ];
    let ready = [0.0, deg(-45.0), 0.0, deg(-135.0), 0.0, deg(90.0), deg(45.0)];
    // Tolerance 5 N at 2 mm: k = 2500 N/m, b = √(2 k m) with m = 3 kg (eqs. 32–33).
    let k = 5.0 / 0.002;
    let b = (2.0f64 * k * 3.0).sqrt();
    let bounded = |name: &str, at: [f64; 3], bound: f64| {
        prim(
            name,
            Field::Valley {
                target: Target::Fixed(at.to_vec()),
                stiffness: diag(&[k; 3]),
                damping: Some(diag(&[b; 3])),
                bound: Some(bound),
            },
        )
    };
    let shared = || {
        vec![
            prim(
                "fixture",
                Field::Hill {
                    shape: imp_runtime::program::Shape::Box {
                        center: vec![0.45, 0.0, 0.15],
                        size: vec![0.1, 0.1, 0.3],
                    },
                    radius: 0.05,
                    height: 0.3,
                },
            ),
            sphere_hill(
                "post",
                imp_runtime::program::Anchor::Fixed(vec![0.35, 0.25, 0.45]),
                0.0,
                0.06,
                0.5,
            ),
            prim(
                "table",
                Field::Hill {
                    shape: imp_runtime::program::Shape::HalfSpace {
                        normal: vec![0.0, 0.0, 1.0],
                        through: vec![0.0, 0.0, 0.05],
                    },
                    radius: 0.04,
                    height: 2.0,
                },
            ),
            damper("air", 3, 60.0),
            prim(
                "ready",
                Field::Posture {
                    q: ready.to_vec(),
                    stiffness: vec![5.0; 7],
                    damping: vec![1.0; 7],
                },
            ),
        ]
    };
    let mut lift = shared();
    lift.push(bounded("above", [0.45, 0.20, 0.40], 25.0));
    let mut down = shared();
    down.push(bounded("set", [0.45, 0.20, 0.15], 20.0));
    let mut lift_phase = phase("lift_over", lift);
    lift_phase.duration = Some(2.5);
    let mut down_phase = phase("down", down);
    down_phase.duration = Some(3.0);
    let p = program(
        panda_robot(),
        3,
        3.0,
        vec![lift_phase, down_phase],
        world(&q0, 5.5),
    );
    let r = run(&p, &RunOptions::default()).unwrap();
    for phase in &r.summary.phases {
        eprintln!(
            "{}: energy rise {:.3e} J (tolerance {:.3e} J), final error {:.3e} m",
            phase.name, phase.energy_rise, phase.energy_tolerance, phase.valleys[0].final_error
        );
        assert!(phase.active_sources.is_empty());
        assert_eq!(phase.energy_never_rose, Some(true), "{}", phase.name);
    }
}
