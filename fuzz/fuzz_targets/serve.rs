//! Fuzz target: the `imp serve` protocol (docs/protocol.md), versions 1 and 2, with
//! the binary's own code (`src/serve/protocol.rs` and `exchange.rs`, included by
//! path). Arbitrary input lines go to a session of each of two fixed tasks, its
//! version negotiable (a first line `{"protocol": "imp-serve", "version": 2}` turns
//! version 2 on); the server must answer with the hello and then exactly one line
//! per input line, every one a JSON object with no `null` anywhere and finite
//! numbers (a reply, a hello, or an error line with a code). After any input the
//! session is not poisoned: a good state at the next control period is answered
//! with a reply, not an error.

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

/// A planar 1:2:3 arm holding its end angle, with force sensing on: a session that
/// reads `tau_int` (protocol version 2, one value about z).
const END_ANGLE: &str = "
robot triple = planar {
    link a length 0.2 m, mass 1 kg
    link b length 0.4 m, mass 2 kg
    link c length 0.6 m, mass 3 kg
}

endpoint {
    mass 2 kg
    inertia 0.05 kg*m^2
}

task hold {
    valley v at (0.6 m, 0.5 m) stiffness 200 N/m damping 40 N*s/m orientation 60 deg rotational stiffness 5 N*m/rad rotational damping 1 N*m*s/rad
}

world {
    start q (20 deg, 30 deg, 60 deg)
    sensing force on
}
";

/// The served programs: tests/run/phases.imp (phases, a wall, force sensing) and
/// [`END_ANGLE`] (orientation, force sensing).
fn programs() -> &'static [Program] {
    static PROGRAMS: OnceLock<Vec<Program>> = OnceLock::new();
    PROGRAMS.get_or_init(|| {
        [
            (include_str!("../../tests/run/phases.imp"), "phases.imp"),
            (END_ANGLE, "end_angle.imp"),
        ]
        .into_iter()
        .map(|(source, name)| {
            imp_compiler::compile(source, name, &imp_compiler::NoFiles)
                .programs
                .into_iter()
                .next()
                .expect("the served task compiles")
        })
        .collect()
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
    let stats = exchange::serve(session, None, input, &mut output, &mut log)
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
    for (i, line) in lines.iter().enumerate().skip(1) {
        // A client's first line may ask for version 2; its answer is the version-2
        // hello, which carries no torque. Only the first line's answer may be one.
        if line.get("protocol").is_some() {
            assert_eq!(i, 1, "a hello answers only the first line: {line}");
            assert_eq!(line["protocol"], "imp-serve", "{line}");
            continue;
        }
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
        for field in ["x", "f", "torque", "orientation"] {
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
        if let Some(errors) = line.get("orientation_errors") {
            let errors = errors.as_array().expect("an array");
            assert!(
                errors.iter().all(|e| e["angle"]
                    .as_f64()
                    .is_some_and(|a| (0.0..=std::f64::consts::PI).contains(&a))),
                "{line}"
            );
        }
    }
    lines.into_iter().skip(1).collect()
}

fuzz_target!(|data: &[u8]| {
    for program in programs() {
        let Ok(mut session) = Session::new(program, None, None) else {
            continue;
        };
        serve(&mut session, data);
        // A good state one control period after the last accepted time (the start
        // pose, at rest) is answered with a reply.
        let t = session.last_time().map_or(0.0, |t| t + session.dt());
        if t.abs() <= TIME_LIMIT {
            let good = serde_json::json!({
                "t": t,
                "q": program.world.start_q,
                "qd": vec![0.0; session.n_joints()],
                "f_int": vec![0.0; session.space()],
            });
            let good = format!("{good}\n");
            let answer = serve(&mut session, good.as_bytes());
            assert!(
                answer[0].get("error").is_none(),
                "poisoned: {good} → {}",
                answer[0]
            );
        }
    }
});
