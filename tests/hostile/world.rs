//! The world's reproductions of issue 11: what cannot be simulated faithfully is
//! refused before anything moves, each with its code, through the built `imp`.

use crate::{Outcome, assert_sound, imp, temp};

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

/// Runs `imp` with `args` and requires a sound refusal: exit 1, `code` and every
/// one of `words` on stderr.
fn refusal(name: &str, args: &[&str], code: &str, words: &[&str]) -> Outcome {
    let outcome = imp(args);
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
    outcome
}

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
        let outcome = refusal(name, &args, code, words);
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
        &["0.15 m inside", "`floor`"],
    );
    let clear = "    wall floor normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m";
    runs("clear_of_wall", &task(HOLD, &format!("{START}\n{clear}")));
}

/// A wall normal whose length is zero or infinite in floating point — its squares
/// underflow (1e-200) or overflow (1e200) — is still a direction, and the checker
/// scales it to the unit vector it names (closed form: (0, 1) and (1, 1)/√2, to an
/// ulp), not
/// to the zero vector (a wall that never pushes, which the compiler's normalisation
/// made of (1e200, 0) before) nor left unscaled (refused late, by the validator);
/// the wall then runs. The same wall written straight into a `.ron` with normal
/// (0, 0) is the loader's E0905.
#[test]
fn a_wall_normal_of_unrepresentable_length_is_the_direction_it_names() {
    let half = std::f64::consts::FRAC_1_SQRT_2;
    for (i, (normal, unit)) in [
        ("(0, 1e-200)", [0.0, 1.0]),
        ("(0, 1e200)", [0.0, 1.0]),
        ("(1e200, 1e200)", [half, half]),
        ("(0, 1e100)", [0.0, 1.0]),
    ]
    .into_iter()
    .enumerate()
    {
        let wall = format!("    wall floor normal {normal} through (0 m, 0.1 m) stiffness 50 kN/m");
        let source = temp(&format!("long_normal_{i}.imp"));
        let program = temp(&format!("long_normal_{i}.ron"));
        std::fs::write(&source, task(HOLD, &format!("{START}\n{wall}"))).expect("write");
        let (src, ron) = (
            source.to_str().expect("utf-8"),
            program.to_str().expect("utf-8"),
        );
        let outcome = imp(&["compile", src, "-o", ron]);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(0), "{normal}: {}", outcome.stderr);
        let text = std::fs::read_to_string(&program).expect("the program");
        let loaded = imp_runtime::program::Program::from_ron(&text).expect("loads");
        let got = &loaded.world.walls[0].normal;
        // Within an ulp of the closed form (1/√2 is not a double).
        assert!(
            got.len() == 2 && got.iter().zip(unit).all(|(g, u)| (g - u).abs() <= 2e-16),
            "{normal}: {got:?}, not {unit:?}"
        );
        runs(
            &format!("long_normal_{i}"),
            &task(HOLD, &format!("{START}\n{wall}")),
        );
        let _ = std::fs::remove_file(&source);
        let _ = std::fs::remove_file(&program);
    }

    let source = temp("zero_normal_source.imp");
    let program = temp("zero_normal.ron");
    let clear = "    wall floor normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m";
    std::fs::write(&source, task(HOLD, &format!("{START}\n{clear}"))).expect("write");
    let (src, ron) = (
        source.to_str().expect("utf-8"),
        program.to_str().expect("utf-8"),
    );
    let outcome = imp(&["compile", src, "-o", ron]);
    assert_eq!(outcome.code(), Some(0), "{}", outcome.stderr);
    let text = std::fs::read_to_string(&program).expect("the program");
    let edited = text.replacen("normal: [0.0, 1.0]", "normal: [0.0, 0.0]", 1);
    assert_ne!(edited, text, "the wall's normal is in the program: {text}");
    std::fs::write(&program, edited).expect("write");
    refusal(
        "zero_normal_ron",
        &["run", ron],
        "E0905",
        &["the length of the normal of wall `floor`"],
    );
    let _ = std::fs::remove_file(&source);
    let _ = std::fs::remove_file(&program);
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
        &["moves 1 m per control step", "0.08 m", "`keep`"],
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

/// A field that produces NaN part-way through a run (a square root of a quantity
/// that turns negative as the valley pulls the end-point past x = 0.5 m): the run
/// ends with E1009 naming the primitive, a non-zero exit, and no NaN in the summary
/// (text or JSON) or in the trace, whose last row holds the safe torque. One that is
/// NaN from the first tick never starts: the compiler runs the first tick (E0550)
/// and refuses it at the primitive, so no trace is written.
#[test]
fn a_field_that_produces_nan_ends_the_run_with_e1009_and_no_nan_anywhere() {
    for (name, root, words) in [
        (
            "nan_mid_run",
            "(0.5 m - x) / 1 m",
            &["`pull`", "not a number"][..],
        ),
        (
            "nan_at_start",
            "(0.3 m - x) / 1 m",
            &["`pull`", "t = 0 s"][..],
        ),
    ] {
        let body = format!(
            "    valley far at (0.6 m, 0.65 m) stiffness 200 N/m\n    damper air 40 N*s/m\n    field pull force (1 N * sqrt({root}), 0 N)"
        );
        let path = temp(&format!("{name}.imp"));
        std::fs::write(
            &path,
            task(&body, "    start q (30 deg, 60 deg)\n    duration 2 s"),
        )
        .expect("write the case");
        let file = path.to_str().expect("utf-8");
        let trace = temp(&format!("{name}.csv"));
        let trace_file = trace.to_str().expect("utf-8");
        for args in [
            vec!["run", file],
            vec!["run", file, "--json"],
            vec!["run", file, "--trace", trace_file],
        ] {
            refusal(name, &args, "E1009", words);
        }
        if name == "nan_at_start" {
            let outcome = imp(&["check", file]);
            assert_sound(&outcome, &[]);
            assert!(
                outcome.stderr.contains("E0550") && outcome.stderr.contains(".imp:11:5]"),
                "{name}: refused at compile time, at the primitive: {}",
                outcome.stderr
            );
            assert!(!trace.exists(), "{name}: nothing ran, no trace");
            let _ = std::fs::remove_file(&path);
            continue;
        }
        let csv = std::fs::read_to_string(&trace).expect("the trace is written");
        let rows = csv.lines().count();
        assert!(
            rows >= 2,
            "{name}: a header and at least the faulted sample"
        );
        assert!(
            crate::non_finite_words(&csv).is_empty(),
            "{name}: a non-finite number in the trace"
        );
        if name == "nan_mid_run" {
            assert!(
                rows > 10,
                "{name}: the field should be fine for a while: {rows} rows"
            );
        }
        let _ = std::fs::remove_file(&path);
        let _ = std::fs::remove_file(&trace);
    }
}

/// Links of 1e308 m each: finite lengths whose sum, the reach, is not (and 1e200 m,
/// whose inertia is not). `check`, `compile` and `run` refuse them with E0512 at the
/// robot, before anything is built.
#[test]
fn links_whose_reach_overflows_are_e0512() {
    for length in ["1e308", "1e200"] {
        let source = format!(
            "robot arm = planar {{\n    link upper length {length} m, mass 2 kg\n    link fore length {length} m, mass 1.5 kg\n}}\nendpoint {{\n    mass 2 kg\n}}\ntask t {{\n{HOLD}\n}}\nworld {{\n{START}\n}}\n"
        );
        let path = temp(&format!("reach-{length}.imp"));
        std::fs::write(&path, source).expect("write the case");
        let file = path.to_str().expect("utf-8");
        let ron = temp(&format!("reach-{length}.ron"));
        let out = ron.to_str().expect("utf-8");
        for args in [
            vec!["check", file],
            vec!["compile", file, "-o", out],
            vec!["run", file],
        ] {
            let outcome = imp(&args);
            assert_sound(&outcome, &["infinity"]);
            assert_eq!(outcome.code(), Some(1), "{args:?}: {}", outcome.stderr);
            assert!(
                outcome.stderr.contains("E0512"),
                "{args:?}: {}",
                outcome.stderr
            );
        }
        let _ = std::fs::remove_file(&path);
    }
}

/// A grasped workpiece's kinetic energy is part of the total the verdict judges: a
/// 0.1 m valley step carrying a 0.5 kg or 2 kg workpiece, with the interface force
/// sensed (eq. 10: the commanded end-point then behaves as `M + m_w`), is passive —
/// the energy never rises beyond its tolerance — where leaving `½ m_w v²` out read a
/// rise of up to `½ m_w v_peak²` (0.22 J here) as a violation. (Unsensed, the
/// workpiece is a mass the controller does not know: eq. (12) then scales the fields'
/// power by the arm's task inertia over M, and a rise is a true report.)
#[test]
fn a_workpiece_carried_with_force_sensing_is_passive() {
    let body = "    valley step at (0.533 m, 0.6 m) stiffness 400 N/m\n    damper air 40 N*s/m";
    for mass in ["0.5 kg", "2 kg"] {
        let world = format!(
            "    start q (30 deg, 60 deg)\n    duration 2 s\n    workpiece part mass {mass}\n    sensing force on"
        );
        let path = temp(&format!("workpiece-{mass}.imp").replace(' ', "_"));
        std::fs::write(&path, task(body, &world)).expect("write the case");
        let outcome = imp(&["run", path.to_str().expect("utf-8"), "--json"]);
        let _ = std::fs::remove_file(&path);
        assert_sound(&outcome, &[]);
        assert_eq!(outcome.code(), Some(0), "{mass}: {}", outcome.stderr);
        let summary: serde_json::Value =
            serde_json::from_str(&outcome.stdout).expect("the summary is JSON");
        let phase = &summary["phases"][0];
        let rise = phase["energy_rise"].as_f64().expect("a rise");
        let tolerance = phase["energy_tolerance"].as_f64().expect("a tolerance");
        assert_eq!(phase["active_sources"], serde_json::json!([]), "{mass}");
        assert!(
            rise <= tolerance,
            "{mass}: the energy rose {rise} J, beyond the tolerance {tolerance} J"
        );
        assert!(
            phase["energy_peak"].as_f64().expect("a peak") > 2.0,
            "{mass}: the step stores ½ k d² = 2.5 J"
        );
    }
}
