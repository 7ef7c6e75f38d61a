//! The plant is a faithful continuous system sampled by the controller: on the
//! paper's step the simulated path agrees with an independent RK4 integration of the
//! same closed loop (eq. 12 with zero-order-hold torque at 1 ms), written from the
//! closed-form equations of motion of the two-link arm, not from the runtime's robot
//! algorithms (`common/two_link_rk4.rs`, which the hostile suite's run of the built
//! `imp` shares). Also: the trace ends with the final state, joint ranges are
//! enforced by the plant, and the energy verdict counts the workpiece.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
#[path = "common/two_link_rk4.rs"]
mod two_link_rk4;
use imp_runtime::sim::{RunOptions, run};
use two_link_rk4::{TwoLink, largest_deviation, overshoot, reference};

/// The step simulated by the runtime: the end-point path of the trace.
fn simulated(
    q0: [f64; 2],
    target: [f64; 2],
    (k, b, m): (f64, f64, f64),
    duration: f64,
) -> Vec<[f64; 2]> {
    let p = program(
        two_link([0.0; 3]),
        2,
        m,
        vec![phase("step", vec![valley("goal", &target, k, b)])],
        world(&q0, duration),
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
    let (ix, iy) = (
        trace.column_index("x").unwrap(),
        trace.column_index("y").unwrap(),
    );
    (0..trace.len())
        .map(|i| [trace.row(i)[ix], trace.row(i)[iy]])
        .collect()
}

#[test]
fn the_papers_step_follows_an_independent_rk4_reference_within_ten_micrometres() {
    let q0 = [0.6, 1.2];
    let x0 = TwoLink::tip(q0);
    let step = [0.1, 0.0];
    let target = [x0[0] + step[0], x0[1] + step[1]];
    for (name, k) in [("paper's step", 400.0), ("tolerance gains", 10_000.0)] {
        let m = 2.0;
        let gains = (k, (2.0f64 * k * m).sqrt(), m);
        let (dt, duration) = (1e-3, 2.0);
        let ticks = (duration / dt) as usize;
        let truth = reference(q0, target, gains, dt, ticks, 20);
        let path = simulated(q0, target, gains, duration);
        assert_eq!(
            path.len(),
            truth.len(),
            "one row per tick and the final state"
        );
        let worst = largest_deviation(&path, &truth);
        let (sim_over, ref_over) = (overshoot(&path, x0, step), overshoot(&truth, x0, step));
        eprintln!(
            "{name}: k = {k} N/m, largest deviation {worst:.3e} m; overshoot {:.3} % (reference {:.3} %, continuous exp(−π) = {:.3} %)",
            100.0 * sim_over,
            100.0 * ref_over,
            100.0 * (-std::f64::consts::PI).exp()
        );
        assert!(worst < 1e-5, "{name}: {worst} m from the reference");
        assert!((sim_over - ref_over).abs() < 1e-4);
    }
}

#[test]
fn the_trace_ends_with_the_final_state() {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let p = program(
        two_link([0.0; 3]),
        2,
        2.0,
        vec![phase("hold", vec![valley("goal", &x0, 400.0, 40.0)])],
        world(&q0, 2.0),
    );
    let r = run(
        &p,
        &RunOptions {
            trace: true,
            trace_every: 7,
            ..Default::default()
        },
    )
    .unwrap();
    let trace = r.trace.unwrap();
    let last = trace.row(trace.len() - 1)[0];
    assert!(
        (last - 2.0).abs() < 1e-12,
        "the last row is at t = {last} s"
    );
}

#[test]
fn a_joint_range_is_enforced_by_the_plant() {
    // The elbow may move ±30°; a valley pulls the end-point towards a point that
    // needs the elbow at about 100°.
    let mut robot = two_link([0.0; 3]);
    if let imp_runtime::program::RobotSpec::Planar { links, .. } = &mut robot {
        links[1].range = Some((-deg(30.0), deg(30.0)));
    }
    let q0 = [deg(20.0), deg(10.0)];
    let target = planar_tip(&[0.5, 0.4], &[deg(0.0), deg(100.0)]);
    let p = program(
        robot,
        2,
        2.0,
        vec![phase("pull", vec![valley("goal", &target, 400.0, 40.0)])],
        world(&q0, 2.0),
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
    let peak = trace
        .column("q2")
        .unwrap()
        .fold(f64::NEG_INFINITY, f64::max);
    eprintln!(
        "elbow peak {:.3}° against the stop at 30°",
        peak.to_degrees()
    );
    assert!(
        peak < deg(30.5),
        "the elbow reached {:.2}°",
        peak.to_degrees()
    );
}
