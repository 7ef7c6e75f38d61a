//! The supervisor with outcomes (issue 13 §6), against the run's own trace read
//! independently: each phase must end at the first sample at which its condition,
//! computed here from the traced state, holds (a dwell: has held without a break
//! for its time), go where its outcome says, and the task must end as the outcome
//! says.

use imp_compiler::{NoFiles, compile};
use imp_runtime::program::{Next, Program, Step};
use imp_runtime::sim::{PhaseEnd, RunOptions, RunResult, TaskResult, Trace, run};

const ARM: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}

endpoint {
    mass 2 kg
}
";

const WORLD: &str = "
world {
    start q (6.14 deg, 76.26 deg)
    wall table normal (0, 1) through (0 m, 0.30 m) stiffness 20 kN/m damping 50 N*s/m
    sensing force on
    duration 4 s
}
";

fn program(task: &str) -> Program {
    let source = format!("{ARM}{task}{WORLD}");
    let compiled = compile(&source, "supervisor.imp", &NoFiles);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    compiled.programs[0].clone()
}

fn traced(program: &Program) -> (RunResult, Trace) {
    let mut result = run(
        program,
        &RunOptions {
            trace: true,
            ..RunOptions::default()
        },
    )
    .expect("the run");
    let trace = result.trace.take().expect("a trace");
    (result, trace)
}

/// The traced values of `column`, with their times.
fn series(trace: &Trace, column: &str) -> Vec<(f64, f64)> {
    let t: Vec<f64> = trace.column("t").expect("t").collect();
    t.into_iter()
        .zip(trace.column(column).expect(column))
        .collect()
}

/// The first traced time at or after `from` at which `holds` is true of the row's
/// position (x, y) and interface force (fx, fy).
fn first(trace: &Trace, from: f64, holds: impl Fn([f64; 4]) -> bool) -> Option<f64> {
    let cols = ["x", "y", "fx", "fy"].map(|c| series(trace, c));
    (0..cols[0].len())
        .filter(|i| cols[0][*i].0 >= from - 1e-12)
        .find(|i| holds([cols[0][*i].1, cols[1][*i].1, cols[2][*i].1, cols[3][*i].1]))
        .map(|i| cols[0][i].0)
}

#[test]
fn a_timeout_ends_its_phase_on_time_and_fail_ends_the_task_as_failed() {
    // No wall is within reach of `hover`: the force never rises, the timeout acts.
    let p = program(
        "task probe {
    damper air 30 N*s/m
    phase hover until force > 100 N after 0.5 s then fail {
        valley here at (0.55 m, 0.45 m) stiffness 300 N/m
    }
    phase later for 1 s {
        valley there at (0.55 m, 0.40 m) stiffness 300 N/m
    }
}",
    );
    assert_eq!(p.phases[0].on_duration, Some(Next::Fail));
    assert!(p.phases[0].timeout);
    let (result, trace) = traced(&p);
    let s = &result.summary;
    assert_eq!(s.result, TaskResult::Failed);
    // The trace ends with the state the timeout ended the task in.
    assert_eq!(series(&trace, "t").last().map(|r| r.0), Some(0.5));
    let hover = &s.phases[0];
    assert_eq!(hover.ended_by, PhaseEnd::Timeout);
    assert!((hover.end - 0.5).abs() < 1e-9, "{}", hover.end);
    assert_eq!(hover.next.as_deref(), Some("fail"));
    // The run stops where the task ended; the phase after is listed, never entered.
    assert!((s.duration - 0.5).abs() < 1e-9, "{}", s.duration);
    assert_eq!(s.phases[1].ended_by, PhaseEnd::NotEntered);
    assert_eq!(s.phases[1].next, None);
}

#[test]
fn a_dwell_ends_the_phase_once_the_condition_has_held_unbroken_for_its_time() {
    let dwell = 0.2;
    let within = 0.002;
    let p = program(&format!(
        "task probe {{
    damper air 30 N*s/m
    phase approach until reached above within {} mm for {} ms {{
        valley above at (0.55 m, 0.35 m) stiffness 300 N/m
    }}
    phase hold for 0.2 s {{
        valley rest at (0.55 m, 0.35 m) stiffness 300 N/m
    }}
}}",
        within * 1e3,
        dwell * 1e3
    ));
    let (result, trace) = traced(&p);
    let s = &result.summary;
    let end = s.phases[0].end;
    assert_eq!(s.phases[0].ended_by, PhaseEnd::Condition);
    assert_eq!(s.result, TaskResult::Done);
    // From the trace: the last unbroken run of samples within the band before
    // the end began at `entered`; the phase ends `dwell` later, and not before.
    let x = series(&trace, "x");
    let y = series(&trace, "y");
    let inside: Vec<(f64, bool)> = x
        .iter()
        .zip(&y)
        .map(|((t, x), (_, y))| {
            (
                *t,
                ((x - 0.55).powi(2) + (y - 0.35).powi(2)).sqrt() <= within,
            )
        })
        .collect();
    let before_end: Vec<&(f64, bool)> = inside.iter().filter(|(t, _)| *t <= end + 1e-12).collect();
    assert!(
        before_end.last().is_some_and(|(_, i)| *i),
        "inside at the end"
    );
    let entered = before_end
        .iter()
        .rev()
        .take_while(|(_, i)| *i)
        .last()
        .map(|(t, _)| *t)
        .expect("a run inside");
    assert!(
        (end - entered - dwell).abs() < 1e-9,
        "entered the band at {entered} s, ended at {end} s"
    );
    // Without the dwell the same phase ends at its first sample in the band.
    let q = program(
        "task probe {
    damper air 30 N*s/m
    phase approach until reached above within 2 mm {
        valley above at (0.55 m, 0.35 m) stiffness 300 N/m
    }
    phase hold for 0.2 s {
        valley rest at (0.55 m, 0.35 m) stiffness 300 N/m
    }
}",
    );
    let (quick, _) = traced(&q);
    let first_inside = inside.iter().find(|(_, i)| *i).map(|(t, _)| *t);
    assert_eq!(Some(quick.summary.phases[0].end), first_inside);
}

#[test]
fn force_components_and_directions_read_the_interface_force_on_the_end_point() {
    // The valley lies 10 mm behind the table: the table pushes up (+y) on the
    // end-point. Along (0, 1) and along (1, 1)/√2 the phases end at the first
    // sample at which the traced interface force, projected here, exceeds the value.
    for (condition, projected) in [
        ("force.y > 3 N", [0.0, 1.0]),
        (
            "force along (1, 1) > 2 N",
            [
                std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
            ],
        ),
    ] {
        let p = program(&format!(
            "task probe {{
    damper air 30 N*s/m
    phase push until {condition} then hold after 3 s then aside {{
        valley behind at (0.55 m, 0.29 m) stiffness 500 N/m bound 5 N
    }}
    phase aside for 0.1 s then fail {{
        valley away at (0.55 m, 0.45 m) stiffness 300 N/m
    }}
    phase hold for 0.2 s {{
        valley rest at (0.55 m, 0.35 m) stiffness 300 N/m
    }}
}}"
        ));
        let value = if condition.contains("3 N") { 3.0 } else { 2.0 };
        let (result, trace) = traced(&p);
        let s = &result.summary;
        let push = &s.phases[0];
        assert_eq!(push.ended_by, PhaseEnd::Condition, "{condition}");
        // `then hold` jumps over `aside`, which is listed as never entered.
        assert_eq!(push.next.as_deref(), Some("hold"));
        assert_eq!(s.phases[1].ended_by, PhaseEnd::NotEntered);
        assert_eq!(s.phases[2].ended_by, PhaseEnd::Duration);
        assert!((s.phases[2].start - push.end).abs() < 1e-12);
        assert_eq!(s.result, TaskResult::Done);
        let crossed = first(&trace, 0.0, |[_, _, fx, fy]| {
            fx * projected[0] + fy * projected[1] > value
        });
        assert_eq!(crossed, Some(push.end), "{condition}");
    }
}

#[test]
fn a_coordinate_and_a_distance_end_their_phases_where_the_trace_crosses_them() {
    let p = program(
        "task probe {
    damper air 30 N*s/m
    phase down until y < 0.40 m after 3 s then fail {
        valley low at (0.55 m, 0.35 m) stiffness 300 N/m
    }
    // The last phase: the trace's last row is the state that ends the task.
    phase near until distance to high < 5 mm after 3 s then fail {
        valley high at (0.50 m, 0.45 m) stiffness 300 N/m
    }
}",
    );
    let (result, trace) = traced(&p);
    let s = &result.summary;
    assert_eq!(s.phases[0].ended_by, PhaseEnd::Condition);
    assert_eq!(
        first(&trace, 0.0, |[_, y, _, _]| y < 0.40),
        Some(s.phases[0].end)
    );
    assert_eq!(s.phases[1].ended_by, PhaseEnd::Condition);
    let start = s.phases[1].start;
    assert_eq!(
        first(&trace, start, |[x, y, _, _]| ((x - 0.50).powi(2)
            + (y - 0.45).powi(2))
        .sqrt()
            < 0.005),
        Some(s.phases[1].end)
    );
    assert_eq!(s.result, TaskResult::Done);
}

/// The trace ends with the final state (issue 11 §7): a task that ends by a
/// condition samples the state the condition held in, at the time the summary
/// gives the phase's end and the run's duration, with the sample before it
/// still outside the condition.
#[test]
fn a_task_that_ends_by_a_condition_samples_the_state_it_ended_in() {
    let p = program(
        "task probe {
    damper air 30 N*s/m
    phase down until y < 0.40 m after 3 s then done {
        valley low at (0.55 m, 0.35 m) stiffness 300 N/m
    }
}",
    );
    let (result, trace) = traced(&p);
    let s = &result.summary;
    assert_eq!(s.phases[0].ended_by, PhaseEnd::Condition);
    assert_eq!(s.result, TaskResult::Done);
    let y = series(&trace, "y");
    let (t_last, y_last) = *y.last().expect("a sample");
    assert!((t_last - s.phases[0].end).abs() < 1e-12, "{t_last}");
    assert!((t_last - s.duration).abs() < 1e-12, "{t_last}");
    assert!(y_last < 0.40, "{y_last}");
    let (_, y_before) = y[y.len() - 2];
    assert!(y_before >= 0.40, "{y_before}");
}

#[test]
fn the_phase_flow_is_checked_by_the_loader_too() {
    let mut p = program(
        "task probe {
    damper air 30 N*s/m
    phase a until reached va within 2 mm after 1 s then c {
        valley va at (0.55 m, 0.40 m) stiffness 300 N/m
    }
    phase b for 1 s then fail {
        valley vb at (0.55 m, 0.45 m) stiffness 300 N/m
    }
    phase c for 1 s {
        valley vc at (0.55 m, 0.40 m) stiffness 300 N/m
    }
}",
    );
    assert_eq!(p.successors(0), vec![Step::Phase(1), Step::Phase(2)]);
    assert_eq!(p.successors(1), vec![Step::Fail]);
    assert_eq!(p.successors(2), vec![Step::Done]);
    let flow = p.phase_flow();
    assert_eq!(flow.reachable, vec![true, true, true]);
    assert_eq!(flow.cycle, None);
    // The written program reads back with its outcomes.
    let back = Program::from_ron(&p.to_ron()).expect("reads back");
    assert_eq!(back, p);
    // A hand-made cycle, and a `then` that names no phase, are refused on load.
    p.phases[2].on_duration = Some(Next::Phase("a".to_string()));
    assert_eq!(p.phase_flow().cycle, Some(vec![0, 2, 0]));
    let e = Program::from_ron(&p.to_ron()).expect_err("a cycle");
    assert!(e.to_string().contains("a → c → a"), "{e}");
    p.phases[2].on_duration = Some(Next::Phase("nowhere".to_string()));
    let e = Program::from_ron(&p.to_ron()).expect_err("no such phase");
    assert!(e.to_string().contains("names no phase"), "{e}");
}
