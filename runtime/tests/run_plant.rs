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

/// A run of `robot` (its link `limited` given the range ±`range` rad) from `q0` on a
/// valley at `target`: the elbow's peak |q| (rad), the phase's summary and the
/// largest rise of the trace's energy, the loop's storage (J).
fn ranged_run(
    mut robot: imp_runtime::program::RobotSpec,
    limited: usize,
    range: f64,
    q0: &[f64],
    target: &[f64; 2],
) -> (f64, imp_runtime::sim::PhaseSummary, f64) {
    if let imp_runtime::program::RobotSpec::Planar { links, .. } = &mut robot {
        links[limited].range = Some((-range, range));
    }
    let p = program(
        robot,
        2,
        2.0,
        vec![phase("pull", vec![valley("goal", target, 400.0, 40.0)])],
        world(q0, 2.0),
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
        .column(&format!("q{}", limited + 1))
        .unwrap()
        .fold(0.0f64, |a, q| a.max(q.abs()));
    let (mut low, mut rise) = (f64::INFINITY, 0.0f64);
    for e in trace.column("energy").unwrap() {
        low = low.min(e);
        rise = rise.max(e - low);
    }
    (peak, r.summary.phases[0].clone(), rise)
}

/// A joint range is a stop the plant enforces, and the energy verdict names the stop
/// with the work it did on the loop through the port the controller does not sense
/// (`sim::plant`, "the stop's unsensed work"; W0560). The balance is checked against
/// the loop's own storage, which the trace's energy column computes from the state
/// alone: less the measured work, its largest rise (the verdict's) is under 5 % of the
/// storage's own, for the square two-link arm of eq. (12) (elbow at ±30°, a target
/// that needs it at 100°) and the redundant three-link arm of (R') (last joint at
/// ±20°). On the square arm the storage's rise is far beyond the verdict's tolerance:
/// without the stop's work counted it would read as a violation with no active source.
/// (The redundant arm's rise, 1.1 J, is inside its tolerance of 4 J: the plant's error
/// estimate grows at a stop sized from `I_jj`, larger than the joint's effective
/// inertia.)
#[test]
fn a_joint_range_is_enforced_by_the_plant_and_its_stop_named_with_its_work() {
    let two = planar_tip(&[0.5, 0.4], &[deg(0.0), deg(100.0)]);
    let three = planar_tip(&[0.2, 0.4, 0.6], &[deg(-20.0), deg(30.0), deg(60.0)]);
    for (name, robot, limited, range, q0, target, beyond) in [
        (
            "two-link elbow",
            two_link([0.0; 3]),
            1,
            deg(30.0),
            vec![deg(20.0), deg(10.0)],
            two,
            true,
        ),
        (
            "three-link wrist",
            three_link(),
            2,
            deg(20.0),
            vec![deg(60.0), deg(-30.0), deg(10.0)],
            three,
            false,
        ),
    ] {
        let (peak, summary, storage_rise) = ranged_run(robot, limited, range, &q0, &target);
        let stop = summary
            .stops
            .iter()
            .find(|s| s.joint == format!("l{}", limited + 1))
            .unwrap_or_else(|| panic!("{name}: the stop is not named: {:?}", summary.stops));
        eprintln!(
            "{name}: peak {:.3}° against the stop at {:.0}°; stop work {:.4} J, storage rise {:.4} J, judged rise {:.3e} J (tolerance {:.3e} J)",
            peak.to_degrees(),
            range.to_degrees(),
            stop.work,
            storage_rise,
            summary.energy_rise,
            summary.energy_tolerance
        );
        assert!(
            peak < range + deg(0.5),
            "{name}: the joint reached {:.2}°",
            peak.to_degrees()
        );
        assert_eq!(summary.stops.len(), 1, "{name}: {:?}", summary.stops);
        assert_eq!(summary.energy_never_rose, Some(true), "{name}: {summary:?}");
        assert!(
            storage_rise > 0.1 && summary.energy_rise < 0.05 * storage_rise,
            "{name}: less the stop's work {} J the storage still rose by {} J of its {storage_rise} J",
            stop.work,
            summary.energy_rise
        );
        if beyond {
            assert!(
                storage_rise > summary.energy_tolerance,
                "{name}: the unsensed stop did not show in the storage ({storage_rise} J)"
            );
        }
    }
}
