//! Each reproduction of issue 11 that belongs to the command line, as found.

use crate::{Stdout, TIMEOUT, assert_sound, imp, imp_with, temp};

const TASK: &str = "examples/target_acquisition.imp";
const URDF: &str = "examples/robots/planar2.urdf";

/// `imp …` with stdout on `/dev/full`.
fn full(args: &[&str]) -> crate::Outcome {
    imp_with(args, b"", Stdout::Full, TIMEOUT)
}

/// `imp …` with a reader that has gone.
fn closed(args: &[&str]) -> crate::Outcome {
    imp_with(args, b"", Stdout::Closed, TIMEOUT)
}

#[test]
fn a_full_stdout_is_e1204_naming_it_in_every_command() {
    let inspect = ["inspect", "--urdf", URDF, "--tip", "tip", "--q", "0.1,0.2"];
    let mut inspect_json = inspect.to_vec();
    inspect_json.push("--json");
    let cases: Vec<Vec<&str>> = vec![
        vec!["run", TASK, "--duration", "0.05"],
        vec!["run", TASK, "--duration", "0.05", "--json"],
        vec![
            "check",
            "--message-format",
            "json",
            "tests/ui/units/add_incompatible.imp",
        ],
        vec!["explain", "E0301"],
        vec!["explain"],
        inspect.to_vec(),
        inspect_json,
        vec!["completions", "bash"],
        vec!["completions", "zsh"],
        vec!["compile", TASK, "--explain", "-o", "/dev/null"],
        vec!["--help"],
    ];
    for args in cases {
        let outcome = full(&args);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(2), "{args:?}: {}", outcome.stderr);
        assert!(
            outcome.stderr.contains("E1204"),
            "{args:?}: {}",
            outcome.stderr
        );
        assert!(
            outcome.stderr.contains("standard output") && outcome.stderr.contains("no space"),
            "{args:?}: {}",
            outcome.stderr
        );
    }
}

#[test]
fn a_closed_pipe_ends_imp_quietly_with_status_141() {
    for args in [
        vec!["completions", "zsh"],
        vec!["explain"],
        vec!["run", TASK, "--duration", "0.05"],
        vec![
            "inspect", "--urdf", URDF, "--tip", "tip", "--q", "0.1,0.2", "--json",
        ],
    ] {
        let outcome = closed(&args);
        assert_sound(&outcome, &[]);
        // The reader closes its end as soon as imp starts; an output that
        // fits in the pipe's buffer may be written in full before that and
        // end with 0. Either way the end is quiet: never a panic or a message.
        assert!(
            matches!(outcome.code(), Some(141) | Some(0)),
            "{args:?}: {:?} {}",
            outcome.code(),
            outcome.stderr
        );
        assert!(outcome.stderr.is_empty(), "{args:?}: {}", outcome.stderr);
    }
}

#[test]
fn an_unwritable_output_file_is_e1204_naming_the_path() {
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "plot",
                TASK,
                "--kind",
                "timeseries",
                "--duration",
                "0.05",
                "-o",
                "/proc/x.png",
            ],
            "/proc/x.png",
        ),
        (
            vec![
                "plot",
                TASK,
                "--kind",
                "timeseries",
                "--duration",
                "0.05",
                "-o",
                "/dev/full",
            ],
            "",
        ),
        (vec!["compile", TASK, "-o", "/proc/x.ron"], "/proc/x.ron"),
        (vec!["compile", TASK, "-o", "/dev/full"], "/dev/full"),
    ];
    for (args, path) in cases {
        let outcome = imp(&args);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(2), "{args:?}: {}", outcome.stderr);
        // No Rust debug value reaches the user.
        assert!(
            !outcome.stderr.contains("Os {"),
            "{args:?}: {}",
            outcome.stderr
        );
        assert!(
            !outcome.stderr.contains("Error("),
            "{args:?}: {}",
            outcome.stderr
        );
        if !path.is_empty() {
            assert!(
                outcome.stderr.contains("E1204"),
                "{args:?}: {}",
                outcome.stderr
            );
            assert!(
                outcome.stderr.contains(path),
                "{args:?}: {}",
                outcome.stderr
            );
        }
    }
}

#[test]
fn usage_errors_are_coded_in_both_formats() {
    let cases: Vec<(Vec<&str>, &str, i32)> = vec![
        (vec!["run"], "E1201", 2),
        (vec!["run", TASK, "--bogus"], "E1201", 2),
        (vec!["run", TASK, "--duration", "soon"], "E1201", 2),
        (vec!["nonsense"], "E1201", 2),
        (vec!["check", "no/such/file.imp"], "E1202", 2),
        (vec!["run", "no/such/file.imp"], "E1202", 2),
        (vec!["run", TASK, "--task", "nope"], "E1205", 2),
        (vec!["explain", "E9999"], "E1208", 2),
        (vec!["compile", TASK, "-o", TASK], "E1209", 2),
        (
            vec!["inspect", "--urdf", URDF, "--tip", "tip", "--q", "1,x"],
            "E1210",
            2,
        ),
        (
            vec!["inspect", "--urdf", URDF, "--tip", "tip", "--q", "30kg,0"],
            "E1210",
            2,
        ),
        (
            vec![
                "inspect",
                "--urdf",
                URDF,
                "--tip",
                "tip",
                "--q",
                "1,2",
                "--gravity",
                "1,2",
            ],
            "E1210",
            2,
        ),
    ];
    for (args, code, status) in cases {
        let outcome = imp(&args);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(status), "{args:?}: {}", outcome.stderr);
        assert!(
            outcome.stderr.contains(code),
            "{args:?}: {}",
            outcome.stderr
        );
        assert!(
            !outcome.stderr.starts_with("error:"),
            "{args:?}: {}",
            outcome.stderr
        );
    }
    // With --message-format json, IO errors are JSON diagnostics on stdout.
    for args in [
        vec!["check", "--message-format", "json", "no/such/file.imp"],
        vec!["compile", "--message-format", "json", TASK, "-o", TASK],
    ] {
        let outcome = imp(&args);
        assert_sound(&outcome, &[]);
        let line: serde_json::Value =
            serde_json::from_str(outcome.stdout.trim()).expect("one JSON diagnostic");
        assert!(
            line["code"].as_str().is_some_and(|c| c.starts_with("E12")),
            "{line}"
        );
        assert_eq!(line["severity"], "error");
    }
}

#[test]
fn compile_never_overwrites_its_input() {
    let source = temp("same.imp");
    std::fs::copy(TASK, &source).expect("copy the task");
    let before = std::fs::read(&source).expect("read");
    let path = source.to_str().expect("utf-8");
    let outcome = imp(&["compile", path, "-o", path]);
    // Another name for the same file is refused too.
    let dotted = format!(
        "{}/./{}",
        source.parent().unwrap().display(),
        source.file_name().unwrap().to_str().unwrap()
    );
    let again = imp(&["compile", path, "-o", &dotted]);
    let after = std::fs::read(&source).expect("read");
    let _ = std::fs::remove_file(&source);
    for o in [&outcome, &again] {
        assert_sound(o, &[]);
        assert_eq!(o.code(), Some(2), "{}", o.stderr);
        assert!(o.stderr.contains("E1209"), "{}", o.stderr);
    }
    assert_eq!(before, after, "the task file is untouched");
}

#[test]
fn run_options_out_of_range_are_e1005_with_the_value() {
    for (flag, value) in [
        ("--dt", "0"),
        ("--dt", "-0.001"),
        ("--dt", "NaN"),
        ("--dt", "inf"),
        ("--duration", "0"),
        ("--duration", "-1"),
        ("--duration", "NaN"),
    ] {
        let outcome = imp(&["run", TASK, flag, value]);
        assert_sound(&outcome, &["NaN", "inf"]);
        assert_eq!(
            outcome.code(),
            Some(2),
            "{flag} {value}: {}",
            outcome.stderr
        );
        assert!(
            outcome.stderr.contains("E1005"),
            "{flag} {value}: {}",
            outcome.stderr
        );
        assert!(
            outcome.stderr.contains(&format!("`{flag} ")),
            "{}",
            outcome.stderr
        );
    }
    let outcome = imp(&[
        "plot",
        TASK,
        "--kind",
        "trajectory",
        "--interval",
        "0",
        "-o",
        "x.svg",
    ]);
    assert_sound(&outcome, &[]);
    assert!(outcome.stderr.contains("E1005"), "{}", outcome.stderr);
    let outcome = imp(&["serve", TASK, "--dt", "0"]);
    assert_sound(&outcome, &[]);
    assert!(outcome.stderr.contains("E1005"), "{}", outcome.stderr);
}

#[test]
fn inspect_refuses_non_finite_results_and_takes_units() {
    let base = ["inspect", "--urdf", URDF, "--tip", "tip", "--json"];
    let huge = [&base[..], &["--q", "0,0", "--qd", "1e308,1e308"]].concat();
    let outcome = imp(&huge);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(1), "{}", outcome.stderr);
    assert!(outcome.stderr.contains("E1211"), "{}", outcome.stderr);
    assert!(outcome.stdout.is_empty());

    // 30deg, 0.5236rad, --degrees 30: the same state.
    let json = |q: &[&str]| -> serde_json::Value {
        let args = [&base[..], q].concat();
        let outcome = imp(&args);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(0), "{q:?}: {}", outcome.stderr);
        serde_json::from_str(&outcome.stdout).expect("JSON")
    };
    let radians = json(&["--q", &format!("{},-0.5", 30f64.to_radians())]);
    let degrees = json(&["--q", "30deg,-0.5rad"]);
    let flag = json(&["--q", &format!("30,{}", -0.5f64.to_degrees()), "--degrees"]);
    for other in [&degrees, &flag] {
        for (a, b) in radians["position"]
            .as_array()
            .unwrap()
            .iter()
            .zip(other["position"].as_array().unwrap())
        {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }
}

/// miette's graphical renderer panics on a label past about column 65,535; a
/// diagnostic on such a line names its place instead of quoting the line.
#[test]
fn a_diagnostic_on_a_very_long_line_names_its_place() {
    let source = format!(
        "robot arm = planar {{\n    link upper length 0.5 m, mass 2 kg\n    link fore length 0.4 m, mass 1.5 kg\n}}\nendpoint {{\n    mass 2 kg\n}}\ntask t {{\n    valley a at (0.5 m, 0.3 m) stiffness 200 N/m{} bogus 3 m\n}}\n",
        " ".repeat(70_000)
    );
    let path = temp("long_line.imp");
    std::fs::write(&path, source).unwrap();
    let outcome = imp(&["check", path.to_str().unwrap()]);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(1), "{}", outcome.stderr);
    assert!(outcome.stderr.contains("E0402"), "{}", outcome.stderr);
    assert!(
        outcome
            .stderr
            .contains(":9:70050 (the line is too long to quote)"),
        "{}",
        outcome.stderr
    );
    let _ = std::fs::remove_file(&path);
}

/// `imp serve` ends on IO errors as every other command does: a full stdout is
/// E1204 naming it, a closed one a quiet 141 (or 0 when the hello fitted in the
/// pipe before the reader went), an unreadable stdin E1202 naming it.
#[test]
fn serve_io_errors_are_coded_like_every_command() {
    let serve = ["serve", "tests/run/phases.imp"];
    let state = b"{\"t\": 0, \"q\": [0.10716, 1.33099], \"qd\": [0, 0], \"f_int\": [0, 0]}\n";
    let outcome = imp_with(&serve, state, Stdout::Full, TIMEOUT);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(2), "{}", outcome.stderr);
    assert!(
        outcome.stderr.contains("E1204") && outcome.stderr.contains("standard output"),
        "{}",
        outcome.stderr
    );
    let outcome = imp_with(&serve, state, Stdout::Closed, TIMEOUT);
    assert_sound(&outcome, &[]);
    assert!(
        matches!(outcome.code(), Some(141) | Some(0)),
        "{:?} {}",
        outcome.code(),
        outcome.stderr
    );
    assert!(!outcome.stderr.contains("error"), "{}", outcome.stderr);
    // A directory as stdin: every read fails with "is a directory".
    let outcome = std::process::Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(serve)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .stdin(std::fs::File::open("/").expect("open the root directory"))
        .output()
        .expect("the imp binary runs");
    let stderr = String::from_utf8_lossy(&outcome.stderr);
    assert_eq!(outcome.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("E1202") && stderr.contains("standard input"),
        "{stderr}"
    );
    // The hello went out before the read failed.
    let hello = String::from_utf8_lossy(&outcome.stdout);
    assert!(hello.starts_with("{\"protocol\":\"imp-serve\""), "{hello}");
}
