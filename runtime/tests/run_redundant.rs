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
    assert!(fastest < 5.0, "joint speed {fastest} rad/s");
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
