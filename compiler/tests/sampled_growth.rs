//! The speed bound of a phase whose sampled spring has no damping (issue 11 §7),
//! against imp-runtime's simulation of the same task and the closed form of the
//! held-force recursion.
//!
//! The controller holds each force for one period, and along a stiff direction
//! with no damping the held spring gains energy: the determinant of the
//! recursion is D = 1 + k·dt²/2m per period (`analysis::sampled`). The hostile
//! tests (`tests/hostile/plant.rs`) found the continuous bound √(2 U(x0)/m)
//! printed as proved while the run passed it by 28 %. The bound now multiplies
//! the energy by κ·D^N over the N = ⌈T/dt⌉ + 1 periods a phase of duration T can
//! last (κ = (1 + ω·dt/4)/(1 − ω·dt/4)), and a phase with no duration has none.
//! The truth here is independent of the compiler: the start's energy from the
//! run's own initial error, the closed form D^n of the recursion, and the run's
//! peak speed on the whole two-link arm (RK4, torque held over each period).

use imp_runtime::program::Program;
use imp_runtime::sim::{PhaseSummary, RunOptions, run};

mod common;

use common::compiled;

/// The commanded end-point mass of `common::PLANAR_ARM`, kg.
const MASS: f64 = 2.0;

/// A valley 2 mm beside where the arm starts (q = (0.5, 1.2) rad puts the
/// end-point at (0.38733, 0.63639) m), of stiffness `k` N/m and damping
/// `damping` (written after the stiffness; empty for none), in a phase `timing`
/// (`for 5 s`, or empty for a phase with no duration), at period `dt` s.
fn task(k: f64, damping: &str, timing: &str, dt: f64, duration: f64) -> String {
    format!(
        "{arm}
task hold {{
    phase still {timing} {{
        valley spot at (0.38933 m, 0.63639 m) stiffness {k} N/m{damping}
    }}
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

/// The one phase of `program`, run at its own period and duration.
fn simulate(program: &Program) -> PhaseSummary {
    let result = run(program, &RunOptions::default()).expect("runs");
    result.summary.phases[0].clone()
}

/// The proved speed bound of the first phase, m/s.
fn bound(program: &Program) -> Option<f64> {
    program.certificates.speed_bounds[0].speed
}

#[test]
fn an_undamped_phase_is_bounded_by_the_held_springs_closed_form_growth() {
    for (k, dt, duration) in [(400.0, 1e-3, 5.0), (1000.0, 2e-3, 3.0)] {
        let source = task(k, "", &format!("for {duration} s"), dt, duration);
        let (codes, program) = compiled(&source);
        assert!(codes.contains(&"W0501".to_string()), "{codes:?}");
        assert!(!codes.contains(&"W0541".to_string()), "{codes:?}");
        let program = program.expect("accepted with a warning");
        let proved = bound(&program).expect("a timed phase has a bound");
        let s = simulate(&program);

        // The closed form: the start's energy ½ k e² at rest, so the continuous
        // bound is v0 = √(k/m) e; the recursion's growth D^n, its spread κ.
        let omega = (k / MASS).sqrt();
        let v0 = omega * s.valleys[0].initial_error;
        let (theta, d) = (omega * dt, 1.0 + k * dt * dt / (2.0 * MASS));
        let kappa = (1.0 + theta / 4.0) / (1.0 - theta / 4.0);
        let steps = (duration / dt).round();
        let periods = (duration / dt).ceil() + 1.0;
        let want = v0 * (kappa * d.powf(periods)).sqrt();
        eprintln!(
            "k = {k} N/m, dt = {dt} s: bound {proved:.6} m/s (closed form {want:.6}), peak {:.6} m/s, continuous bound {v0:.6} m/s, bound/peak {:.5}",
            s.peak_speed,
            proved / s.peak_speed
        );
        assert!(
            (proved / want - 1.0).abs() < 1e-6,
            "{proved} against {want}"
        );

        // The run passes the continuous bound by the growth (so the old
        // certificate was false), and stays within the new one.
        assert!(s.peak_speed > 1.2 * v0, "{s:?}");
        assert!(s.peak_speed <= proved, "{} > {proved}", s.peak_speed);
        assert!(!s.speed_bound_exceeded, "{s:?}");
        // The whole arm follows the point mass's growth √(Dⁿ) over the run's n
        // steps to within 5 % (measured: 0.4 % at k = 400 N/m, dt = 1 ms; 3.9 %
        // below it at 1 kN/m, 2 ms, where ω·dt = 0.045 and the held joint
        // torque is not a held end-point force to that order), so the bound is
        // within the recursion's spread √κ, one spare period √D and that 5 %.
        let model = v0 * d.powf(steps).sqrt();
        assert!(
            (s.peak_speed / model - 1.0).abs() < 0.05,
            "peak {} against the closed form's {model}",
            s.peak_speed
        );
        let ceiling = (kappa * d * d).sqrt() / 0.95;
        assert!(
            proved / s.peak_speed < ceiling,
            "bound/peak {} above {ceiling}",
            proved / s.peak_speed
        );
    }
}

#[test]
fn a_damped_phase_keeps_the_continuous_bound() {
    // D = 1 − b·dt/m + k·dt²/2m < 1: nothing grows, and the bound is the
    // start's energy, √(k/m) e, whatever the phase's duration.
    for timing in ["for 5 s", ""] {
        let source = task(400.0, " damping 2 N*s/m", timing, 1e-3, 5.0);
        let (codes, program) = compiled(&source);
        assert!(!codes.iter().any(|c| c.starts_with('W')), "{codes:?}");
        let program = program.expect("accepted");
        let proved = bound(&program).expect("a bound");
        let rule = &program.certificates.speed_bounds[0].rule;
        assert!(!rule.contains("times G"), "{rule}");
        let s = simulate(&program);
        let v0 = (400.0 / MASS).sqrt() * s.valleys[0].initial_error;
        assert!((proved / v0 - 1.0).abs() < 1e-6, "{proved} against {v0}");
        assert!(s.peak_speed <= proved, "{s:?}");
    }
}

#[test]
fn an_undamped_phase_with_no_duration_has_no_bound() {
    let source = task(400.0, "", "", 1e-3, 5.0);
    let (codes, program) = compiled(&source);
    assert!(codes.contains(&"W0501".to_string()), "{codes:?}");
    assert!(codes.contains(&"W0541".to_string()), "{codes:?}");
    let program = program.expect("accepted with warnings");
    assert_eq!(bound(&program), None);
    let rule = &program.certificates.speed_bounds[0].rule;
    assert!(rule.contains("no duration"), "{rule}");
    // The run reports no bound, so none exceeded.
    let s = simulate(&program);
    assert_eq!(s.speed_bound, None);
    assert!(!s.speed_bound_exceeded);

    // With a limit the same finding is E0506, and it says why.
    let limited = source.replace("    phase still", "    limit speed 1 m/s\n    phase still");
    let (codes, _) = compiled(&limited);
    assert!(codes.contains(&"E0506".to_string()), "{codes:?}");
    assert!(!codes.contains(&"W0541".to_string()), "{codes:?}");
}
