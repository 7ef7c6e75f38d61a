//! Determinism: the same program, seed and dt give a bit-identical trace; another seed
//! gives another one. Also the phases of the supervisor (Fig. 1) and the CSV header.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{
    Anchor, Comparison, Condition, ContactGains, Invader, Metric, Motion, Noise, Path, Wall,
    Workpiece,
};
use imp_runtime::sim::{PhaseEnd, RunOptions, run};

fn busy_program() -> imp_runtime::program::Program {
    let q0 = [deg(30.0), deg(80.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let mut w = world(&q0, 3.0);
    w.noise = Some(Noise {
        strength: 1e-4,
        seed: 7,
        torque: None,
    });
    w.force_sensing = true;
    w.workpiece = Some(Workpiece {
        name: "part".into(),
        mass: 0.3,
        at: None,
    });
    w.walls.push(Wall {
        name: "floor".into(),
        normal: vec![0.0, 1.0],
        through: vec![0.0, x0[1] - 0.05],
        gains: ContactGains {
            stiffness: 2.0e4,
            damping: 20.0,
            friction: 0.3,
            viscous: 2.0,
        },
    });
    w.invaders.push(Invader {
        name: "ball".into(),
        motion: Motion {
            path: Path::Circle {
                center: vec![x0[0], x0[1]],
                radius: 0.15,
            },
            time: 2.0,
        },
        radius: 0.02,
    });
    let mut approach = phase(
        "approach",
        vec![
            valley("above", &[x0[0] + 0.05, x0[1]], 300.0, 35.0),
            sphere_hill("keepout", Anchor::Invader("ball".into()), 0.02, 0.06, 0.3),
        ],
    );
    approach.until = Some(Condition::Reached {
        valley: Some("above".into()),
        within: 0.015,
        dwell: 0.0,
    });
    let mut press = phase(
        "press",
        vec![valley("below", &[x0[0] + 0.05, x0[1] - 0.08], 300.0, 35.0)],
    );
    press.until = Some(Condition::Compare {
        metric: Metric::Force,
        op: Comparison::Gt,
        value: 5.0,
    });
    let mut hold = phase("hold", vec![valley("rest", &[x0[0], x0[1]], 300.0, 35.0)]);
    hold.duration = Some(0.5);
    program(
        two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        vec![approach, press, hold],
        w,
    )
}

#[test]
fn same_seed_same_trace_bit_for_bit() {
    let p = busy_program();
    let options = RunOptions {
        trace: true,
        ..Default::default()
    };
    let a = run(&p, &options).unwrap().trace.unwrap();
    let b = run(&p, &options).unwrap().trace.unwrap();
    assert_eq!(a.len(), b.len());
    assert!(
        a.data()
            .iter()
            .zip(b.data())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    let mut csv_a = Vec::new();
    let mut csv_b = Vec::new();
    a.write_csv(&mut csv_a).unwrap();
    b.write_csv(&mut csv_b).unwrap();
    assert_eq!(csv_a, csv_b);
    let other = run(
        &p,
        &RunOptions {
            seed: Some(8),
            ..options.clone()
        },
    )
    .unwrap()
    .trace
    .unwrap();
    assert!(
        a.data()
            .iter()
            .zip(other.data())
            .any(|(x, y)| x.to_bits() != y.to_bits())
    );
}

#[test]
fn phases_follow_their_conditions_and_the_csv_has_its_header() {
    let p = busy_program();
    let r = run(
        &p,
        &RunOptions {
            trace: true,
            ..Default::default()
        },
    )
    .unwrap();
    let phases = &r.summary.phases;
    let names: Vec<&str> = phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["approach", "press", "hold"], "{:#?}", r.summary);
    assert_eq!(phases[0].ended_by, PhaseEnd::Condition);
    assert!(phases[0].valleys[0].final_error <= 0.0151);
    assert_eq!(phases[1].ended_by, PhaseEnd::Condition);
    assert!(phases[1].end > phases[1].start);
    assert!(phases[2].peak_interface_force > 5.0);
    assert_eq!(phases[2].ended_by, PhaseEnd::Duration);
    assert!((phases[2].end - phases[2].start - 0.5).abs() < 1e-9);
    assert!((phases[1].start - phases[0].end).abs() < 1e-12);
    // Noise, the workpiece's weight and the invader are active sources.
    assert!(phases[0].active_sources.iter().any(|s| s == "keepout"));
    assert!(phases[0].energy_never_rose.is_none());
    let mut csv = Vec::new();
    r.trace.unwrap().write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "t,x,y,vx,vy,fx,fy,field_x,field_y,energy,q1,q2,qd1,qd2,tau1,tau2"
    );
    // The header, a row per step and the state the task ended in (issue 11 §7),
    // as for a run that lasts its duration.
    assert_eq!(text.lines().count(), r.summary.steps as usize + 2);
}
