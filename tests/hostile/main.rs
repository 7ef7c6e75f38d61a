//! The hostile suite (issue 11): the built `imp` on each reproduction of the issue
//! and on generated inputs, each under a timeout. Every case requires: no panic
//! (exit 101), no abort (134), no death by a signal, no hang, no `NaN`, `inf` or
//! `null` in any output, and a coded diagnostic for every refusal.
//!
//! Cases that wait for another part of the work are `#[ignore]`d with a note
//! naming what they wait for; `cargo test --test hostile -- --ignored` runs them.

mod cases;
mod generated;
mod memory;
mod plant;
mod world;

use std::io::{Read, Write};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Where a case's standard output goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stdout {
    /// A pipe that is read to its end.
    Captured,
    /// `/dev/full`: every write fails with "no space left on device".
    Full,
    /// A pipe whose reader is gone before imp writes.
    Closed,
}

/// What a run of `imp` did.
#[derive(Debug)]
pub struct Outcome {
    pub args: Vec<String>,
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
}

impl Outcome {
    /// The exit code (`None` when a signal ended the process).
    pub fn code(&self) -> Option<i32> {
        self.status.code()
    }
}

/// The default timeout of a case: generous for a loaded 2-core machine and a
/// debug build, far below "hangs".
pub const TIMEOUT: Duration = Duration::from_secs(60);

/// Runs `imp args`, with `stdin` as its input, under `timeout`.
///
/// # Panics
///
/// When `imp` cannot be started or outlives `timeout` (it is killed first).
pub fn imp_with(args: &[&str], stdin: &[u8], stdout: Stdout, timeout: Duration) -> Outcome {
    let mut command = Command::new(env!("CARGO_BIN_EXE_imp"));
    command
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stderr(Stdio::piped());
    match stdout {
        Stdout::Captured | Stdout::Closed => command.stdout(Stdio::piped()),
        Stdout::Full => command.stdout(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .expect("/dev/full exists"),
        ),
    };
    let started = Instant::now();
    let mut child = command.spawn().expect("the imp binary runs");
    let mut input = child.stdin.take().expect("stdin");
    let stdin = stdin.to_vec();
    let writer = std::thread::spawn(move || {
        // imp may stop reading early (a refusal): a broken pipe here is fine.
        let _ = input.write_all(&stdin);
    });
    let out_pipe = child.stdout.take();
    let reader = std::thread::spawn(move || {
        let mut text = Vec::new();
        if let Some(mut pipe) = out_pipe {
            if stdout == Stdout::Closed {
                drop(pipe);
            } else {
                let _ = pipe.read_to_end(&mut text);
            }
        }
        text
    });
    let mut err_pipe = child.stderr.take().expect("stderr");
    let err_reader = std::thread::spawn(move || {
        let mut text = Vec::new();
        let _ = err_pipe.read_to_end(&mut text);
        text
    });
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for imp") {
            break status;
        }
        if started.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            panic!("imp {args:?} did not finish within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = started.elapsed();
    let _ = writer.join();
    let stdout = String::from_utf8_lossy(&reader.join().unwrap_or_default()).into_owned();
    let stderr = String::from_utf8_lossy(&err_reader.join().unwrap_or_default()).into_owned();
    Outcome {
        args: args.iter().map(|a| a.to_string()).collect(),
        status,
        stdout,
        stderr,
        elapsed,
    }
}

/// Runs `imp args` with empty input, stdout captured, under [`TIMEOUT`].
pub fn imp(args: &[&str]) -> Outcome {
    imp_with(args, b"", Stdout::Captured, TIMEOUT)
}

/// Whether `text` holds a diagnostic code such as `E1204` or `W0402`.
pub fn has_code(text: &str) -> bool {
    text.as_bytes()
        .windows(5)
        .any(|w| (w[0] == b'E' || w[0] == b'W') && w[1..].iter().all(u8::is_ascii_digit))
}

/// The words of `text` that spell a non-finite number or a JSON null.
pub fn non_finite_words(text: &str) -> Vec<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| {
            let lower = w.to_ascii_lowercase();
            matches!(lower.as_str(), "nan" | "inf" | "infinity" | "null")
        })
        .map(str::to_string)
        .collect()
}

/// The rules every case keeps, whatever it was asked: no panic, abort or signal;
/// no non-finite number or null in its output; a code on every failure.
///
/// `allowed_words` are words the case's own input put in the output (an echoed
/// `NaN` in an error message) and are not held against it.
pub fn assert_sound(outcome: &Outcome, allowed_words: &[&str]) {
    let what = format!(
        "imp {:?}\nstatus {:?}\nstdout:\n{}\nstderr:\n{}",
        outcome.args, outcome.status, outcome.stdout, outcome.stderr
    );
    let code = outcome.code();
    assert!(code.is_some(), "ended by a signal: {what}");
    assert_ne!(code, Some(101), "panicked: {what}");
    assert_ne!(code, Some(134), "aborted: {what}");
    assert!(!outcome.stderr.contains("panicked"), "panicked: {what}");
    for text in [&outcome.stdout, &outcome.stderr] {
        let bad: Vec<String> = non_finite_words(text)
            .into_iter()
            .filter(|w| !allowed_words.iter().any(|a| a.eq_ignore_ascii_case(w)))
            .collect();
        assert!(bad.is_empty(), "{bad:?} in the output: {what}");
    }
    // Every refusal is coded (141 is the quiet end on a closed pipe).
    if code != Some(0) && code != Some(141) {
        assert!(
            has_code(&outcome.stderr) || has_code(&outcome.stdout),
            "uncoded refusal: {what}"
        );
    }
}

/// The keys of `imp run --json` whose value is `null` by design ("none": a valley
/// that did not settle, a phase with active sources has no energy verdict, a phase
/// with no proved speed bound). A NaN in any other number would show as `null` too.
pub const OPTIONAL_KEYS: [&str; 3] = ["settling_time", "energy_never_rose", "speed_bound"];

/// The `null`s of `value` at keys other than [`OPTIONAL_KEYS`], as paths.
pub fn stray_nulls(value: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Null => out.push(path.to_string()),
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                stray_nulls(item, &format!("{path}[{i}]"), out);
            }
        }
        serde_json::Value::Object(map) => {
            for (key, item) in map {
                if !(item.is_null() && OPTIONAL_KEYS.contains(&key.as_str())) {
                    stray_nulls(item, &format!("{path}.{key}"), out);
                }
            }
        }
        _ => {}
    }
}

/// The rules of [`assert_sound`] for a run whose standard output is its `--json`
/// summary: the summary parses and its only `null`s are the "none"s of
/// [`OPTIONAL_KEYS`]; the rest of the output keeps every rule. Returns the summary.
pub fn assert_sound_summary(outcome: &Outcome) -> serde_json::Value {
    let summary: serde_json::Value = serde_json::from_str(&outcome.stdout).unwrap_or_else(|e| {
        panic!(
            "imp {:?}: the summary is not JSON ({e}): {}\n{}",
            outcome.args, outcome.stdout, outcome.stderr
        )
    });
    let mut nulls = Vec::new();
    stray_nulls(&summary, "", &mut nulls);
    assert!(
        nulls.is_empty(),
        "imp {:?}: null at {nulls:?}",
        outcome.args
    );
    let rest = Outcome {
        args: outcome.args.clone(),
        status: outcome.status,
        stdout: String::new(),
        stderr: outcome.stderr.clone(),
        elapsed: outcome.elapsed,
    };
    assert_sound(&rest, &[]);
    summary
}

/// A fresh path in the temporary directory for this test process.
pub fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("imp-hostile-{}-{name}", std::process::id()))
}
