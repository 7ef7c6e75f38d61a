//! The world's reproductions of issue 11: what cannot be simulated faithfully is
//! refused before anything moves, each with its code, through the built `imp`.

use crate::{assert_sound, imp, temp};

/// The two-link arm of the examples, its end-point mass and a task body.
fn task(body: &str, world: &str) -> String {
    format!(
        "robot arm = planar {{\n    link upper length 0.5 m, mass 2 kg\n    link fore length 0.4 m, mass 1.5 kg\n}}\nendpoint {{\n    mass 2 kg\n}}\ntask t {{\n{body}\n}}\nworld {{\n{world}\n}}\n"
    )
}

/// A valley and a damper at the end-point of `start q (30 deg, 60 deg)`, which is
/// at (0.433 m, 0.65 m).
const HOLD: &str =
    "    valley hold at (0.433 m, 0.65 m) stiffness 200 N/m\n    damper air 40 N*s/m";
const START: &str = "    start q (30 deg, 60 deg)\n    duration 0.2 s";

/// Runs `imp run` (and `imp run --json`) on `source` and requires a refusal with
/// `code` in both, that mentions `words`.
fn refused(name: &str, source: &str, code: &str, words: &[&str]) {
    let path = temp(&format!("{name}.imp"));
    std::fs::write(&path, source).expect("write the case");
    let file = path.to_str().expect("utf-8");
    for json in [false, true] {
        let mut args = vec!["run", file];
        if json {
            args.push("--json");
        }
        let outcome = imp(&args);
        assert_sound(&outcome, &[]);
        assert_eq!(
            outcome.code(),
            Some(1),
            "{name} {args:?}: {}",
            outcome.stderr
        );
        assert!(
            outcome.stderr.contains(code),
            "{name}: expected {code}: {}",
            outcome.stderr
        );
        for word in words {
            assert!(
                outcome.stderr.contains(word),
                "{name}: {word}: {}",
                outcome.stderr
            );
        }
        // A refusal before anything moves prints no verdict.
        assert!(
            !outcome.stdout.contains("passive"),
            "{name}: {}",
            outcome.stdout
        );
    }
    let _ = std::fs::remove_file(&path);
}

/// Runs `imp run` on `source` and requires a clean run.
fn runs(name: &str, source: &str) {
    let path = temp(&format!("{name}.imp"));
    std::fs::write(&path, source).expect("write the case");
    let outcome = imp(&["run", path.to_str().expect("utf-8")]);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(0), "{name}: {}", outcome.stderr);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_start_150_mm_inside_a_wall_is_e1013() {
    let wall = "    wall floor normal (0, 1) through (0 m, 0.8 m) stiffness 50 kN/m";
    refused(
        "inside_wall",
        &task(HOLD, &format!("{START}\n{wall}")),
        "E1013",
        &["150.000 mm", "`floor`"],
    );
    let clear = "    wall floor normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m";
    runs("clear_of_wall", &task(HOLD, &format!("{START}\n{clear}")));
}

#[test]
fn a_start_inside_a_hill_core_is_e1014() {
    let body = format!(
        "{HOLD}\n    hill rock sphere at (0.433 m, 0.66 m) core 20 mm radius 50 mm height 0.5 J"
    );
    refused("inside_hill", &task(&body, START), "E1014", &["`rock`"]);
}

#[test]
fn a_wall_of_1_gn_per_m_is_e1016_with_the_sub_steps_it_needs() {
    let wall = "    wall floor normal (0, 1) through (0 m, 0.1 m) stiffness 1 GN/m";
    refused(
        "stiff_wall",
        &task(HOLD, &format!("{START}\n{wall}")),
        "E1016",
        &["`floor`", "sub-steps"],
    );
    // The same wall at a dt it can be integrated at runs.
    let path = temp("stiff_wall_small_dt.imp");
    std::fs::write(&path, task(HOLD, &format!("{START}\n{wall}"))).expect("write");
    let outcome = imp(&[
        "run",
        path.to_str().expect("utf-8"),
        "--dt",
        "1e-5",
        "--duration",
        "0.02",
    ]);
    let _ = std::fs::remove_file(&path);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(0), "{}", outcome.stderr);
}

#[test]
fn model_error_mass_minus_100_percent_is_e1015() {
    for error in ["-100 %", "-150 %"] {
        refused(
            "model_error",
            &task(HOLD, &format!("{START}\n    model error mass {error}")),
            "E1015",
            &["mass"],
        );
    }
    runs(
        "model_error_ok",
        &task(HOLD, &format!("{START}\n    model error mass -50 %")),
    );
}

/// An invader moving more than a tenth of its hill's radius per step is refused
/// (speed · dt ≤ r / 10): at 1,000 m/s, and on a circle whose period is dt.
#[test]
fn an_invader_too_fast_for_dt_is_e1023() {
    let body =
        format!("{HOLD}\n    hill keep sphere follows ball core 30 mm radius 80 mm height 0.8 J");
    let fast = "    invader ball path line((0 m, 1.2 m), (1000 m, 1.2 m)) over 1 s radius 30 mm";
    refused(
        "invader_1000",
        &task(&body, &format!("{START}\n{fast}")),
        "E1023",
        &["1000.000 mm", "80.000 mm", "`keep`"],
    );
    let aliased = "    invader ball path circle((0.4 m, 0.3 m), 0.1 m) period 1 ms radius 30 mm";
    refused(
        "invader_period_dt",
        &task(&body, &format!("{START}\n{aliased}")),
        "E1023",
        &["`ball`"],
    );
    // The same circle once per 4 s: 0.16 mm per step against 8 mm.
    let slow = "    invader ball path circle((0.4 m, 0.3 m), 0.1 m) period 4 s radius 30 mm";
    runs("invader_slow", &task(&body, &format!("{START}\n{slow}")));
    // In `imp serve` too: the controller alone samples the invader.
    let path = temp("invader_serve.imp");
    std::fs::write(&path, task(&body, &format!("{START}\n{fast}"))).expect("write");
    let outcome = imp(&["serve", path.to_str().expect("utf-8")]);
    let _ = std::fs::remove_file(&path);
    assert_sound(&outcome, &[]);
    assert_eq!(outcome.code(), Some(1), "{}", outcome.stderr);
    assert!(outcome.stderr.contains("E1023"), "{}", outcome.stderr);
}

/// A condition true or false from the start is refused: the ranges of force, speed,
/// distance and time (and a phase's `for`) decide it.
#[test]
fn conditions_decided_before_the_run_are_e1024() {
    let phases = |condition: &str| {
        format!(
            "    damper air 40 N*s/m\n    phase one {condition} {{\n        valley hold at (0.433 m, 0.65 m) stiffness 200 N/m\n    }}\n    phase two for 0.1 s {{\n        valley rest at (0.433 m, 0.6 m) stiffness 200 N/m\n    }}"
        )
    };
    for (condition, words) in [
        ("until time > -1 s", "true from the start"),
        ("until force >= 0 N", "true from the start"),
        ("until speed < 0 m/s", "never true"),
        ("until distance < -1 mm", "never true"),
        ("for 0.1 s until time > 5 s", "never true"),
        ("until force > 5 N or time > -1 s", "true from the start"),
        ("until force > 5 N and speed < 0 m/s", "never true"),
    ] {
        refused(
            "condition",
            &task(&phases(condition), START),
            "E1024",
            &["`one`", words],
        );
    }
    runs("condition_ok", &task(&phases("until time > 0.05 s"), START));
}
