//! The sampled-data criterion `k·dt/2 < b < 2·m/dt` (issue 13 §4), and the spin's
//! `k_r·dt/2 < b_r < 2·I/dt`, tested by simulation on both sides of each bound:
//! the compiler accepts a task just inside and refuses it just outside (E0570,
//! E0571), and imp-runtime's simulation of the same task (the real arm, RK4 with
//! the torque held over each period) decays inside and grows outside. The runs are the
//! independent truth: the criterion is derived for a mass under a held force,
//! the simulator integrates the whole two-link arm.

use imp_runtime::program::Program;
use imp_runtime::sim::{PhaseSummary, RunOptions, run};

mod common;

use common::compiled;

/// A valley 2 mm beside where the arm starts (q = (0.5, 1.2) rad puts the
/// end-point at (0.38733, 0.63639) m), with stiffness `k` and damping `b`,
/// at control period `dt` (s).
fn task(k: &str, b: &str, dt: f64, duration: f64) -> String {
    format!(
        "{arm}
task hold {{
    valley spot at (0.38933 m, 0.63639 m) stiffness {k} damping {b}
}}

world {{
    start q (0.5 rad, 1.2 rad)
    dt {ms} ms
    duration {duration} s
}}
",
        arm = common::PLANAR_ARM,
        ms = dt * 1e3
    )
}

/// The one phase of `program` run at period `dt` s (the program's own when the
/// compiler accepted it, overridden with `--dt` otherwise).
fn simulate(program: &Program, dt: f64) -> Result<PhaseSummary, String> {
    let options = RunOptions {
        dt: Some(dt),
        ..RunOptions::default()
    };
    let result = run(program, &options).map_err(|e| e.to_string())?;
    Ok(result.summary.phases[0].clone())
}

#[test]
fn the_spring_bound_by_simulation_on_both_sides() {
    // k = 10 kN/m, b = 50 N·s/m: stable for dt < 2b/k = 10 ms.
    let (inside, outside) = (9e-3, 11e-3);
    let (codes, program) = compiled(&task("10 kN/m", "50 N*s/m", inside, 2.0));
    assert!(!codes.contains(&"E0570".to_string()), "{codes:?}");
    let program = program.expect("accepted just inside the bound");
    let (codes, refused) = compiled(&task("10 kN/m", "50 N*s/m", outside, 2.0));
    assert!(codes.contains(&"E0570".to_string()), "{codes:?}");
    assert!(refused.is_none());

    // Inside: the error decays to a tenth in 2 s (the effective damping
    // b − k·dt/2 = 5 N·s/m takes the energy down by e^(−5/2 · 2 s)). So close
    // to the bound the hold still exchanges energy within each swing (ω·dt =
    // 0.64), which the runtime's energy verdict, tolerating only integration
    // error, reports as a rise (`runtime/tests/run_sampled.rs` judges the
    // verdict on both sides, farther from the bound).
    let s = simulate(&program, inside).expect("runs");
    let start_energy = 0.5 * 1e4 * s.valleys[0].initial_error.powi(2);
    assert!((s.valleys[0].initial_error - 0.002).abs() < 1e-4, "{s:?}");
    assert!(
        s.valleys[0].final_error < 0.1 * s.valleys[0].initial_error,
        "{s:?}"
    );
    // The closed form of the held-force recursion: the energy's envelope
    // shrinks by det = 1 − b·dt/m + k·dt²/2m per period, so the error's by
    // √det; the whole arm follows it to within a factor of 2.
    let envelope = |dt: f64| (1.0 - 50.0 * dt / 2.0 + 1e4 * dt * dt / 4.0).powf(2.0 / dt);
    assert!(
        s.valleys[0].final_error < 2.0 * envelope(inside).sqrt() * s.valleys[0].initial_error,
        "{s:?}"
    );

    // Outside, the same task swings wider and wider: the energy rises far
    // above its start (det = 1.0275 per period, ≈ 140× in 2 s).
    let s = simulate(&program, outside).expect("runs");
    assert!(
        s.valleys[0].final_error > 3.0 * s.valleys[0].initial_error,
        "{s:?}"
    );
    assert!(s.energy_rise > 10.0 * start_energy, "{s:?}");
    let growth = s.energy_peak / start_energy;
    let predicted = envelope(outside);
    assert!(
        (0.5 * predicted..2.0 * predicted).contains(&growth),
        "energy grew {growth}×, the held-force recursion says {predicted}×"
    );
    // The runtime's energy verdict flags it (it once tolerated step by step
    // what the hold injects, and called this run passive with a 3.3 J rise
    // against 33 J of tolerance).
    assert_eq!(s.energy_never_rose, Some(false), "{s:?}");
}

#[test]
fn the_damper_bound_by_simulation_on_both_sides() {
    // b = 400 N·s/m on m = 2 kg: stable for dt < 2m/b = 10 ms, whatever the
    // (here small) stiffness.
    let (inside, outside) = (9e-3, 11e-3);
    let (codes, program) = compiled(&task("100 N/m", "400 N*s/m", inside, 0.5));
    assert!(!codes.contains(&"E0571".to_string()), "{codes:?}");
    let program = program.expect("accepted just inside the bound");
    let (codes, refused) = compiled(&task("100 N/m", "400 N*s/m", outside, 0.5));
    assert!(codes.contains(&"E0571".to_string()), "{codes:?}");
    assert!(refused.is_none());

    // Inside, the end-point creeps to the target, slowly (overdamped).
    let s = simulate(&program, inside).expect("runs");
    assert!(
        s.valleys[0].final_error < s.valleys[0].initial_error,
        "{s:?}"
    );
    assert_eq!(s.energy_never_rose, Some(true), "{s:?}");
    let calm = s.peak_speed;

    // Outside, the velocity flips sign and grows by b·dt/m − 1 = 1.2 times each
    // period: the run either ends with the controller refusing the state or
    // reaches speeds orders of magnitude above the inside run's.
    match simulate(&program, outside) {
        Ok(s) => {
            assert!(s.peak_speed > 100.0 * calm, "{s:?} against {calm}");
            assert!(s.energy_rise > 1e-2, "{s:?}");
        }
        Err(e) => assert!(e.contains("E10"), "{e}"),
    }
}

/// The 1:2:3 arm square in (x, y, φ), its end-point held where q = (20°, 30°, 60°)
/// puts it, (0.23983, 0.93857) m at φ = 110°, by a stiff, well damped position
/// valley, and turned 5° by an orientation valley of rotational stiffness `k` and
/// damping `b` on I = 0.05 kg·m², at control period `dt` (s).
fn spin_task(k: &str, b: &str, dt: f64, duration: f64) -> String {
    format!(
        "{robot}
endpoint {{
    mass 2 kg
    inertia 0.05 kg*m^2
}}

task hold {{
    valley spot at (0.23983 m, 0.93857 m) stiffness 200 N/m damping 40 N*s/m orientation 105 deg rotational stiffness {k} rotational damping {b}
}}

world {{
    start q (20 deg, 30 deg, 60 deg)
    dt {ms} ms
    duration {duration} s
}}
",
        robot = common::TRIPLE_ROBOT,
        ms = dt * 1e3
    )
}

#[test]
fn the_spins_spring_bound_by_simulation_on_both_sides() {
    // k_r = 50 N·m/rad, b_r = 0.25 N·m·s/rad: stable for dt < 2 b_r/k_r = 10 ms.
    let (inside, outside) = (9e-3, 11e-3);
    let source = |dt| spin_task("50 N*m/rad", "0.25 N*m*s/rad", dt, 3.0);
    let (codes, program) = compiled(&source(inside));
    assert!(!codes.contains(&"E0570".to_string()), "{codes:?}");
    let program = program.expect("accepted just inside the bound");
    let (codes, refused) = compiled(&source(outside));
    assert!(codes.contains(&"E0570".to_string()), "{codes:?}");
    assert!(refused.is_none());

    // The held-torque recursion's closed form: the spin's energy envelope changes
    // by det = 1 − b_r·dt/I + k_r·dt²/2I per period (0.9955 inside, 1.0055
    // outside), so its angle's by √det.
    let envelope = |dt: f64| (1.0 - 0.25 * dt / 0.05 + 50.0 * dt * dt / 0.1).powf(3.0 / dt);
    let start = 5f64.to_radians();
    let start_energy = 0.5 * 50.0 * start * start;

    // Inside, the turn settles: the angle falls by the envelope (0.37× in 3 s).
    let s = simulate(&program, inside).expect("runs");
    let turn = &s.orientation_valleys[0];
    assert!((turn.initial_error - start).abs() < 1e-3, "{s:?}");
    assert!(turn.final_error < 0.7 * turn.initial_error, "{s:?}");
    assert!(
        turn.final_error < 2.0 * envelope(inside).sqrt() * turn.initial_error,
        "{s:?}"
    );

    // Outside, the same task swings wider: the energy rises, though by less than
    // the envelope (the recursion says 4.5× in 3 s; the run's peak was 1.8× in stop
    // 27 before the look-ahead start of (R), 1.33× after: on this arm the runtime's
    // regularisation (R) is on, r ≈ 0.01 < 0.1, and lets the damped position take a
    // share of the spin's motion), and the last second's swing is wider than the
    // start's 5°.
    let options = RunOptions {
        dt: Some(outside),
        trace: true,
        ..RunOptions::default()
    };
    let result = run(&program, &options).expect("runs");
    let s = &result.summary.phases[0];
    let predicted = envelope(outside);
    let growth = s.energy_peak / start_energy;
    assert!(
        growth > 1.2 && growth < predicted,
        "energy grew {growth}×, the held-torque recursion says {predicted}×"
    );
    let trace = result.trace.expect("a trace");
    let (t, phi) = (
        trace.column_index("t").expect("t"),
        trace.column_index("phi").expect("phi"),
    );
    let late_swing = (0..trace.len())
        .map(|i| trace.row(i))
        .filter(|row| row[t] > 2.0)
        .map(|row| (row[phi] - 105f64.to_radians()).abs())
        .fold(0.0, f64::max);
    assert!(late_swing > start, "{late_swing} rad against {start} rad");
}

#[test]
fn the_spins_damper_bound_by_simulation_on_both_sides() {
    // b_r = 10 N·m·s/rad on I = 0.05 kg·m²: stable for dt < 2 I/b_r = 10 ms,
    // whatever the (here small) rotational stiffness.
    let (inside, outside) = (9e-3, 11e-3);
    let source = |dt| spin_task("5 N*m/rad", "10 N*m*s/rad", dt, 0.5);
    let (codes, program) = compiled(&source(inside));
    assert!(!codes.contains(&"E0571".to_string()), "{codes:?}");
    let program = program.expect("accepted just inside the bound");
    let (codes, refused) = compiled(&source(outside));
    assert!(codes.contains(&"E0571".to_string()), "{codes:?}");
    assert!(refused.is_none());

    // Inside, the end-point creeps towards the target angle (overdamped).
    let s = simulate(&program, inside).expect("runs");
    let turn = &s.orientation_valleys[0];
    assert!(turn.final_error < turn.initial_error, "{s:?}");
    let calm = s.energy_peak;

    // Outside, the angular velocity flips sign and grows by b_r·dt/I − 1 = 1.2
    // times each period: the run either ends with the controller refusing the
    // state (measured: E1011 at t = 0.33 s, q₁ at −2.8e19 rad) or its energy ends
    // far above the inside run's peak.
    let options = RunOptions {
        dt: Some(outside),
        ..RunOptions::default()
    };
    match run(&program, &options) {
        Ok(r) => assert!(
            r.summary.phases[0].energy_peak > 100.0 * calm,
            "{:?} against {calm}",
            r.summary
        ),
        Err(e) => {
            let code = miette::Diagnostic::code(&e).map(|c| c.to_string());
            assert!(code.as_deref().is_some_and(|c| c.starts_with("E10")), "{e}");
        }
    }
}
