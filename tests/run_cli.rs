//! `imp run` end to end: the trace, JSON, programs from `imp compile`, bad input.

use std::process::{Command, Output};

fn imp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the imp binary runs")
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("imp-run-cli-{}-{name}", std::process::id()))
}

#[test]
fn the_trace_has_the_documented_header_and_one_row_per_step() {
    let trace = temp("trace.csv");
    let out = imp(&[
        "run",
        "examples/target_acquisition.imp",
        "--duration",
        "0.25",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&trace).unwrap();
    let _ = std::fs::remove_file(&trace);
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t,x,y,vx,vy,fx,fy,"), "{header}");
    for column in ["energy", "q1", "q2", "qd1", "qd2", "tau1", "tau2"] {
        assert!(
            header.split(',').any(|c| c == column),
            "no `{column}` in {header}"
        );
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 251, "0.25 s at 1 ms, and the final state");
    let width = header.split(',').count();
    assert!(rows.iter().all(|r| r.split(',').count() == width));
}

#[test]
fn json_is_one_object_and_a_compiled_program_runs_the_same() {
    let a = imp(&[
        "run",
        "examples/tolerance_gains.imp",
        "--duration",
        "0.2",
        "--json",
    ]);
    assert!(a.status.success());
    let text = String::from_utf8(a.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1);
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["task"], "regulate");

    let ron = temp("program.ron");
    let c = imp(&[
        "compile",
        "examples/tolerance_gains.imp",
        "-o",
        ron.to_str().unwrap(),
    ]);
    assert!(c.status.success());
    let b = imp(&["run", ron.to_str().unwrap(), "--duration", "0.2", "--json"]);
    let _ = std::fs::remove_file(&ron);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    assert_eq!(
        String::from_utf8(b.stdout).unwrap(),
        text,
        "the .ron runs exactly as the .imp"
    );
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let run = |seed: &str| {
        let out = imp(&[
            "run",
            "examples/tolerance_gains.imp",
            "--duration",
            "0.3",
            "--seed",
            seed,
            "--json",
        ]);
        assert!(out.status.success());
        out.stdout
    };
    assert_eq!(run("5"), run("5"));
    assert_ne!(run("5"), run("6"));
}

#[test]
fn bad_input_gets_a_clear_error_and_no_panic() {
    let bad = temp("bad.ron");
    std::fs::write(&bad, "Program(version: 1, source: 3)").unwrap();
    let out = imp(&["run", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("E0901"), "{err}");

    std::fs::write(&bad, "Program(version: 99)").unwrap();
    let out = imp(&["run", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let _ = std::fs::remove_file(&bad);
    assert!(err.contains("E0902"), "{err}");

    let out = imp(&["run", "examples/target_acquisition.imp", "--dt", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    let out = imp(&["run", "no/such/file.imp"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}

#[test]
fn a_task_with_errors_is_not_run() {
    let out = imp(&["run", "tests/ui/units/stiffness_in_newtons.imp"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E0301"));
    assert!(out.stdout.is_empty());
}

#[test]
fn a_duration_that_is_no_whole_number_of_steps_prints_the_one_run_and_why() {
    // 0.2 s at 0.7 ms is 285.7 steps: the simulator runs the nearest whole number,
    // 286 steps, 0.2002 s, and the report says so rather than "0.2 s".
    let out = imp(&[
        "run",
        "examples/target_acquisition.imp",
        "--duration",
        "0.2",
        "--dt",
        "0.0007",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let first = text.lines().next().unwrap();
    let steps = (0.2f64 / 0.0007).round();
    assert_eq!(steps, 286.0);
    let ran = steps * 0.0007;
    assert!(
        first.contains(&format!(
            "{ran:.4} s simulated ({steps} steps of dt = 700e-6 s, the whole number nearest the 0.2 s asked;"
        )),
        "{first}"
    );

    // A duration that is a whole number of steps prints as before.
    let out = imp(&[
        "run",
        "examples/target_acquisition.imp",
        "--duration",
        "0.21",
        "--dt",
        "0.0007",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    let first = text.lines().next().unwrap();
    assert!(
        first.contains(": 0.21 s simulated at dt = 700e-6 s (300 steps,"),
        "{first}"
    );
}
