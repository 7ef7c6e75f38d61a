//! Generated hostile inputs: state lines with NaN, infinities and absurd numbers,
//! huge and tiny numbers in every numeric slot of a task, deep and long
//! expressions.

use crate::{Stdout, TIMEOUT, assert_sound, imp, imp_with, stray_nulls, temp};

/// The state of `tests/run/phases.imp` at rest at its start, with `t` and the
/// given `q`, `qd` and `f_int` texts.
fn state(t: &str, q: &str, qd: &str, f_int: &str) -> String {
    format!("{{\"t\": {t}, \"q\": [{q}], \"qd\": [{qd}], \"f_int\": [{f_int}]}}\n")
}

#[test]
fn serve_answers_every_hostile_state_line_with_finite_numbers_and_carries_on() {
    let good_q = "0.10716, 1.33099";
    let mut lines = vec![state("0", good_q, "0, 0", "0, 0")];
    let hostile = [
        "NaN",
        "Infinity",
        "-Infinity",
        "1e308",
        "-1e308",
        "1e300",
        "1e999",
        "1e-320",
        "\"1\"",
        "null",
    ];
    for (k, value) in hostile.iter().enumerate() {
        let t = format!("0.{:03}", k + 1);
        lines.push(state(&t, &format!("{value}, 1.33099"), "0, 0", "0, 0"));
        lines.push(state(&t, good_q, &format!("0, {value}"), "0, 0"));
        lines.push(state(&t, good_q, "0, 0", &format!("{value}, 0")));
        lines.push(state(value, good_q, "0, 0", "0, 0"));
    }
    // A time far in the future must not poison the session, nor one in the past.
    lines.push(state("1e308", good_q, "0, 0", "0, 0"));
    lines.push(state("-5", good_q, "0, 0", "0, 0"));
    lines.push(state("0.5", good_q, "0, 0", "0, 0"));
    lines.push("{\"t\": 0.501, \"q\": [0.1], \"qd\": [0, 0]}\n".to_string());
    lines.push("\n".to_string());
    lines.push("{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{\n".to_string());
    lines.push(format!("[{}]\n", "[".repeat(10_000)));
    lines.push(state("0.502", good_q, "0, 0", "0, 0"));
    let input = lines.concat();
    let outcome = imp_with(
        &["serve", "tests/run/phases.imp"],
        input.as_bytes(),
        Stdout::Captured,
        TIMEOUT,
    );
    // The input's own words come back in error messages (`NaN` in the echoed
    // field name is not the server's): only the JSON numbers are held to it.
    assert_eq!(outcome.code(), Some(0), "{}", outcome.stderr);
    let replies: Vec<&str> = outcome.stdout.lines().collect();
    assert_eq!(
        replies.len(),
        lines.len() + 1,
        "the hello and one answer per line"
    );
    for (line, reply) in lines.iter().zip(&replies[1..]) {
        let value: serde_json::Value = serde_json::from_str(reply).expect("JSON");
        let tau = value["tau"].as_array().expect("a torque in every answer");
        assert!(
            tau.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
            "{line} → {reply}"
        );
        for field in ["x", "f"] {
            if let Some(values) = value.get(field) {
                assert!(
                    values
                        .as_array()
                        .is_some_and(|v| v.iter().all(|x| x.as_f64().is_some_and(f64::is_finite))),
                    "{line} → {reply}"
                );
            }
        }
        if let Some(code) = value.get("error") {
            assert!(
                code.as_str().is_some_and(|c| c.starts_with("E1")),
                "{reply}"
            );
        }
    }
    // After all that, a good state is answered with a reply, not an error.
    let last: serde_json::Value =
        serde_json::from_str(replies.last().expect("a last reply")).expect("JSON");
    assert!(last.get("error").is_none(), "{last}");
}

/// `examples/tolerance_gains.imp` with its `index`-th number replaced by `value`.
fn with_number(source: &str, index: usize, value: &str) -> Option<String> {
    let bytes = source.as_bytes();
    let mut count = 0;
    let mut i = 0;
    let mut in_comment = false;
    while i < bytes.len() {
        let c = bytes[i];
        if in_comment {
            in_comment = c != b'\n';
            i += 1;
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            in_comment = true;
            continue;
        }
        let starts_number = c.is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric());
        if starts_number {
            let end = (i..bytes.len())
                .find(|&j| !(bytes[j].is_ascii_digit() || bytes[j] == b'.'))
                .unwrap_or(bytes.len());
            if count == index {
                return Some(format!("{}{value}{}", &source[..i], &source[end..]));
            }
            count += 1;
            i = end;
        } else {
            i += 1;
        }
    }
    None
}

/// Each number of a task replaced by huge and tiny values, compiled and run: a
/// coded refusal or a run with finite numbers, never a panic, hang or NaN.
fn every_slot(values: &[&str]) {
    let source = std::fs::read_to_string("examples/tolerance_gains.imp").expect("the example");
    let path = temp("slot.imp");
    let file = path.to_str().expect("utf-8").to_string();
    for index in 0.. {
        let Some(first) = with_number(&source, index, values[0]) else {
            break;
        };
        for (k, value) in values.iter().enumerate() {
            let text = if k == 0 {
                first.clone()
            } else {
                with_number(&source, index, value).expect("the same slot")
            };
            std::fs::write(&path, &text).expect("write the case");
            let outcome = imp(&["run", &file, "--json", "--max-steps", "2500"]);
            if outcome.code() == Some(0) {
                // A run: its summary is JSON whose only nulls are the "none"s.
                let summary: serde_json::Value =
                    serde_json::from_str(&outcome.stdout).expect("a JSON summary");
                let mut nulls = Vec::new();
                stray_nulls(&summary, "", &mut nulls);
                assert!(
                    nulls.is_empty(),
                    "slot {index} = {value}: null at {nulls:?}"
                );
                let mut rest = outcome;
                rest.stdout.clear();
                assert_sound(&rest, &[]);
            } else {
                // A refusal; "overflows to infinity" is E0512's label, in words.
                let allowed: &[&str] = if outcome.stderr.contains("overflows to infinity") {
                    &["infinity"]
                } else {
                    &[]
                };
                assert_sound(&outcome, allowed);
            }
        }
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn huge_and_tiny_numbers_in_every_slot_of_a_task() {
    every_slot(&["1e308", "1e-308"]);
}

#[test]
#[ignore = "a few minutes: more values per slot; `cargo test --test hostile -- --ignored every_slot`"]
fn every_slot_with_more_values() {
    every_slot(&["0", "1e30", "1e-30", "0.0000001", "99999999"]);
}

/// Deep and long expressions: a coded refusal or a clean check, never a stack
/// overflow. Waits for the parser's depth limits (issue 11 item 1, `parser`).
#[test]
fn deep_and_long_expressions_are_refused_with_a_code() {
    let cases = [
        ("sum", format!("let a = 1 m{}\n", "+1 m".repeat(10_000))),
        (
            "parens",
            format!("let a = {}1 m{}\n", "(".repeat(8_000), ")".repeat(8_000)),
        ),
        ("minus", format!("let a = {}1 m\n", "-".repeat(100_000))),
        ("powers", format!("let a = 2{}\n", "^2".repeat(100_000))),
    ];
    for (name, text) in cases {
        let path = temp(&format!("deep-{name}.imp"));
        std::fs::write(&path, text).expect("write the case");
        let file = path.to_str().expect("utf-8");
        for command in ["check", "compile", "fmt"] {
            let mut args = vec![command, file];
            if command == "fmt" {
                args.push("--check");
            }
            if command == "compile" {
                args.extend(["-o", "/tmp/imp-hostile-deep.ron"]);
            }
            let outcome = imp(&args);
            assert_sound(&outcome, &[]);
        }
        let _ = std::fs::remove_file(&path);
    }
}
