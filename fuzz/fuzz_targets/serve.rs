//! Fuzz target: the `imp serve` protocol (docs/protocol.md), with the binary's own
//! code (`src/serve/protocol.rs` and `exchange.rs`, included by path). Arbitrary
//! input lines go to a session of a fixed task; the server must answer with the
//! hello and then exactly one line per input line, every one a JSON object with
//! no `null` anywhere and a finite torque (a reply, or an error line with a code).
//! After any input the session is not poisoned: a good state at the next control
//! period is answered with a reply, not an error.

#![no_main]

#[allow(dead_code)]
#[path = "../../src/serve/protocol.rs"]
mod protocol;

#[allow(dead_code)]
#[path = "../../src/serve/exchange.rs"]
mod exchange;

use std::sync::OnceLock;

use imp_runtime::program::Program;
use imp_runtime::session::{Session, TIME_LIMIT};
use libfuzzer_sys::fuzz_target;
use serde_json::Value;

/// The served program: tests/run/phases.imp (phases, a wall, force sensing).
fn program() -> &'static Program {
    static PROGRAM: OnceLock<Program> = OnceLock::new();
    PROGRAM.get_or_init(|| {
        let source = include_str!("../../tests/run/phases.imp");
        let compiled = imp_compiler::compile(source, "phases.imp", &imp_compiler::NoFiles);
        compiled
            .programs
            .into_iter()
            .next()
            .expect("phases.imp compiles")
    })
}

/// Whether `value` holds a JSON `null` anywhere (serde_json writes NaN as null).
fn has_null(value: &Value) -> bool {
    match value {
        Value::Null => true,
        Value::Array(items) => items.iter().any(has_null),
        Value::Object(map) => map.values().any(has_null),
        _ => false,
    }
}

/// Serves `input` and checks the answer; returns the answer's lines after the hello.
fn serve(session: &mut Session, input: &[u8]) -> Vec<Value> {
    let mut output = Vec::new();
    let mut log = Vec::new();
    let stats = exchange::serve(session, input, &mut output, &mut log)
        .expect("in-memory reads and writes do not fail");
    let text = std::str::from_utf8(&output).expect("imp writes UTF-8");
    let lines: Vec<Value> = text
        .lines()
        .map(|line| serde_json::from_str(line).expect("every answer is a JSON line"))
        .collect();
    assert_eq!(
        lines.len() as u64,
        stats.lines + 1,
        "the hello and one answer per line"
    );
    assert_eq!(lines[0]["protocol"], "imp-serve", "{}", lines[0]);
    for line in &lines {
        assert!(line.is_object(), "{line}");
        assert!(!has_null(line), "a null: {line}");
    }
    for line in &lines[1..] {
        if let Some(code) = line.get("error") {
            assert!(code.as_str().is_some_and(|c| c.starts_with("E1")), "{line}");
            assert!(
                line["message"].as_str().is_some_and(|m| !m.is_empty()),
                "{line}"
            );
        }
        let tau = line["tau"].as_array().expect("a torque in every answer");
        assert_eq!(tau.len(), session.n_joints(), "{line}");
        assert!(
            tau.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
            "{line}"
        );
        for field in ["x", "f"] {
            if let Some(values) = line.get(field) {
                let values = values.as_array().expect("an array");
                assert!(
                    values
                        .iter()
                        .all(|x| x.as_f64().is_some_and(f64::is_finite)),
                    "{line}"
                );
            }
        }
    }
    lines.into_iter().skip(1).collect()
}

fuzz_target!(|data: &[u8]| {
    let Ok(mut session) = Session::new(program(), None, None) else {
        return;
    };
    serve(&mut session, data);
    // A good state one control period after the last accepted time (the start
    // pose of phases.imp, at rest) is answered with a reply.
    let t = session.last_time().map_or(0.0, |t| t + session.dt());
    if t.abs() <= TIME_LIMIT {
        let good = format!(
            "{{\"t\": {t:?}, \"q\": [0.10716, 1.33099], \"qd\": [0, 0], \"f_int\": [0, 0]}}\n"
        );
        let answer = serve(&mut session, good.as_bytes());
        assert!(
            answer[0].get("error").is_none(),
            "poisoned: {good} → {}",
            answer[0]
        );
    }
});
