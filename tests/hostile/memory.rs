//! Bounded memory and time: a trace is streamed, a run too long is refused at once.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::{assert_sound, imp, temp};

const TASK: &str = "examples/target_acquisition.imp";

/// Runs `imp args` and returns its peak resident set size in kB (the kernel's
/// `VmHWM`, a high-water mark, read until the process exits).
fn peak_rss_kb(args: &[&str]) -> u64 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the imp binary runs");
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    let started = Instant::now();
    loop {
        if let Ok(text) = std::fs::read_to_string(&status_file)
            && let Some(line) = text.lines().find(|l| l.starts_with("VmHWM:"))
        {
            let kb: u64 = line
                .split_whitespace()
                .nth(1)
                .and_then(|v| v.parse().ok())
                .unwrap_or(0);
            peak = peak.max(kb);
        }
        if let Some(status) = child.try_wait().expect("wait") {
            assert!(status.success(), "imp {args:?}: {status:?}");
            return peak;
        }
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "imp {args:?} runs too long"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Memory of `imp run --trace` does not grow with the duration: a 20 times longer
/// run peaks within 4 MB of the short one (a trace kept in memory would add 24 MB:
/// 190 000 more rows of 16 values). Slow in a debug build (about a minute on a
/// loaded machine): `cargo test --test hostile -- --ignored trace_memory`.
#[test]
#[ignore = "about a minute: run with `cargo test --test hostile -- --ignored trace_memory`"]
fn trace_memory_is_flat_in_duration() {
    let trace = temp("long.csv");
    let path = trace.to_str().expect("utf-8");
    let short = peak_rss_kb(&["run", TASK, "--duration", "10", "--trace", path]);
    let long = peak_rss_kb(&["run", TASK, "--duration", "200", "--trace", path]);
    let rows = std::fs::read_to_string(&trace).map_or(0, |t| t.lines().count());
    let _ = std::fs::remove_file(&trace);
    println!("peak RSS: 10 s run {short} kB, 200 s run {long} kB ({rows} trace lines)");
    assert_eq!(
        rows, 200_002,
        "a header, one row per step and the final state"
    );
    assert!(
        long <= short + 4096,
        "peak RSS grew from {short} kB to {long} kB"
    );
}

#[test]
fn runs_too_long_are_refused_at_once_with_the_step_count() {
    for args in [
        vec!["run", TASK, "--dt", "1e-300"],
        vec!["run", TASK, "--duration", "1e12"],
        vec![
            "run",
            TASK,
            "--duration",
            "1e6",
            "--trace",
            "never-written.svg",
        ],
        vec!["run", TASK, "--duration", "1e300", "--dt", "1e-300"],
        vec!["run", TASK, "--duration", "1", "--max-steps", "10"],
        vec![
            "plot",
            TASK,
            "--kind",
            "timeseries",
            "--duration",
            "1e6",
            "-o",
            "never-written.svg",
        ],
    ] {
        let outcome = imp(&args);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(2), "{args:?}: {}", outcome.stderr);
        assert!(
            outcome.stderr.contains("E1005"),
            "{args:?}: {}",
            outcome.stderr
        );
        assert!(
            outcome.stderr.contains("steps"),
            "{args:?}: {}",
            outcome.stderr
        );
        assert!(
            outcome.elapsed < Duration::from_secs(20),
            "{args:?} took {:?}",
            outcome.elapsed
        );
    }
    // Raising the cap is the user's explicit choice.
    let outcome = imp(&["run", TASK, "--duration", "0.02", "--max-steps", "20"]);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(0), "{}", outcome.stderr);
}

#[test]
fn the_trajectory_snapshot_count_is_refused_before_it_is_built() {
    let outcome = imp(&[
        "plot",
        TASK,
        "--kind",
        "trajectory",
        "--interval",
        "1e-9",
        "-o",
        "never-written.svg",
    ]);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(2), "{}", outcome.stderr);
    assert!(outcome.stderr.contains("snapshots"), "{}", outcome.stderr);
    let outcome = imp(&[
        "plot",
        TASK,
        "--kind",
        "gyration",
        "--interval",
        "1e-9",
        "-o",
        "never-written.svg",
    ]);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(2), "{}", outcome.stderr);
}
