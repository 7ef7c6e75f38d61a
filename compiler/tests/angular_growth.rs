//! The angular speed bound of a phase whose sampled orientation spring has no
//! rotational damping, against imp-runtime's simulation of the same task and the
//! closed form of the held-torque recursion (the spin's twin of
//! `sampled_growth.rs`).
//!
//! The controller holds each torque for one period, as it holds each force: about
//! a stiff axis with no rotational damping the closed loop `I ω̇ = τ` gains energy
//! by D = 1 + k·dt²/2I per period (`analysis::sampled`). Before the angular bound
//! counted it, an undamped orientation valley 2° off at the start (k = 10 N·m/rad,
//! I = 0.05 kg·m², 2 s at 1 ms) printed a proved 0.4936 rad/s that the run passed
//! with 0.5422 rad/s. The bound now multiplies the spin's energy by κ·D^N as the
//! linear bound does, and a phase with no duration has none (W0541 about the
//! spin; E0563 with a `limit rotational speed`). The truth here is independent of
//! the compiler: the start's energy from the run's own initial angle and the
//! runtime valley's potential 2k sin²(θ/2), the closed form D^n of the recursion,
//! and the run's peak |ω| on the whole three-link arm (RK4, torque held over each
//! period).

mod common;

use common::compiled;
use common::ratios::{peak_in_phase, run_program};
use imp_runtime::program::Program;

/// The commanded inertia, kg·m².
const INERTIA: f64 = 0.05;

/// The 1:2:3 arm of the planar end-angle example at q = (0°, 90°, 90°), well away
/// from a singular configuration (so the controller runs eq. 12 as written, not the
/// damped loops near one), with a damped valley at the start's position and an
/// orientation valley `offset` degrees from the start's angle of 180°, of
/// rotational stiffness `k` N·m/rad and `damping` (written after the stiffness;
/// empty for none), in a phase `timing` (`for 2 s`, or empty).
fn task(k: f64, damping: &str, timing: &str, duration: f64, offset: f64) -> String {
    let q = [0.0f64, 90.0, 90.0];
    let lengths = [0.2, 0.4, 0.6];
    let (mut angle, mut x, mut y) = (0.0f64, 0.0, 0.0);
    for (q, l) in q.iter().zip(lengths) {
        angle += q.to_radians();
        x += l * angle.cos();
        y += l * angle.sin();
    }
    let target = q.iter().sum::<f64>() + offset;
    format!(
        "{robot}
endpoint {{
    mass 3 kg
    inertia {INERTIA} kg*m^2
}}

task turn {{
    valley hold at ({x} m, {y} m) stiffness 1 kN/m damping 100 N*s/m
    phase spin {timing} {{
        valley turn orientation {target} deg rotational stiffness {k} N*m/rad{damping}
    }}
}}

world {{
    start q (0 deg, 90 deg, 90 deg)
    duration {duration} s
}}
",
        robot = common::TRIPLE_ROBOT
    )
}

/// The proved angular speed bound of the first phase, rad/s.
fn bound(program: &Program) -> Option<f64> {
    program.certificates.speed_bounds[0]
        .angular
        .as_ref()
        .expect("an angular bound")
        .speed
}

/// The run's peak |ω| over the first phase, rad/s, its initial angle from the
/// valley's target, rad, and the steps it ran.
fn simulate(program: &Program) -> (f64, f64, f64) {
    let result = run_program("turn", program, true);
    let phase = &result.summary.phases[0];
    assert_eq!(phase.damped_ticks, 0, "eq. 12 as written: {phase:?}");
    let trace = result.trace.expect("a trace");
    let peak = peak_in_phase(&trace, phase, &["wz"]);
    (
        peak,
        phase.orientation_valleys[0].initial_error,
        result.summary.steps as f64,
    )
}

#[test]
fn an_undamped_spin_is_bounded_by_the_held_springs_closed_form_growth() {
    let dt = 1e-3;
    for (k, duration) in [(10.0, 2.0), (40.0, 2.0)] {
        let source = task(k, "", &format!("for {duration} s"), duration, 2.0);
        let (codes, program) = compiled(&source);
        assert!(codes.contains(&"W0501".to_string()), "{codes:?}");
        assert!(!codes.contains(&"W0541".to_string()), "{codes:?}");
        let program = program.expect("accepted with a warning");
        let proved = bound(&program).expect("a timed phase has a bound");
        // Only the whole pose's energy bounds the spin (`Coupling`): the linear
        // bound's, which carries the larger sampled growth G.
        let rule = &program.certificates.speed_bounds[0].rule;
        assert!(rule.contains("times G"), "{rule}");
        let (peak, angle, steps) = simulate(&program);

        // The closed form: the start's energy 2k sin²(θ0/2) at rest (the runtime
        // valley's potential), so the continuous bound is w0 = √(2U/I); the
        // recursion's growth D^n, its spread κ.
        let energy = 2.0 * k * (angle / 2.0).sin().powi(2);
        let w0 = (2.0 * energy / INERTIA).sqrt();
        let omega = (k / INERTIA).sqrt();
        let (theta, d) = (omega * dt, 1.0 + k * dt * dt / (2.0 * INERTIA));
        let kappa = (1.0 + theta / 4.0) / (1.0 - theta / 4.0);
        let periods = (duration / dt).ceil() + 1.0;
        let want = w0 * (kappa * d.powf(periods)).sqrt();
        eprintln!(
            "k = {k} N*m/rad: bound {proved:.6} rad/s (closed form {want:.6}), peak {peak:.6} rad/s, continuous bound {w0:.6} rad/s, bound/peak {:.5}",
            proved / peak
        );
        // The whole energy holds the spin's closed form and the linear storage's.
        assert!(proved >= want * (1.0 - 1e-9), "{proved} against {want}");

        // The run passes the continuous bound by the growth (so the old
        // certificate was false), and stays within the new one.
        assert!(peak > 1.05 * w0, "peak {peak} against {w0}");
        assert!(peak <= proved, "{peak} > {proved}");
        // The whole arm follows the point model's growth √(Dⁿ) over the run's n
        // steps to within 5 % (measured: 0.6 % below it at 10 N·m/rad, 1.4 % below
        // at 40 N·m/rad), so the bound is within the recursion's spread √κ, one
        // spare period √D and that 5 %.
        let model = w0 * d.powf(steps).sqrt();
        assert!(
            (peak / model - 1.0).abs() < 0.05,
            "peak {peak} against the closed form's {model}"
        );
        let ceiling = (kappa * d * d).sqrt() / 0.95;
        assert!(
            proved / peak < ceiling,
            "bound/peak {} above {ceiling}",
            proved / peak
        );
    }
}

#[test]
fn a_damped_spin_keeps_the_continuous_bound() {
    for timing in ["for 2 s", ""] {
        let source = task(10.0, " rotational damping 0.5 N*m*s/rad", timing, 2.0, 2.0);
        let (codes, program) = compiled(&source);
        assert!(!codes.iter().any(|c| c.starts_with('W')), "{codes:?}");
        let program = program.expect("accepted");
        let proved = bound(&program).expect("a bound");
        let rule = &program.certificates.speed_bounds[0]
            .angular
            .as_ref()
            .unwrap()
            .rule;
        assert!(!rule.contains("times G"), "{rule}");
        let (peak, _, _) = simulate(&program);
        assert!(peak <= proved, "{peak} > {proved}");
    }
}

#[test]
fn an_undamped_spin_with_no_duration_has_no_bound() {
    let source = task(10.0, "", "", 2.0, 2.0);
    let (codes, program) = compiled(&source);
    assert!(codes.contains(&"W0501".to_string()), "{codes:?}");
    assert!(codes.contains(&"W0541".to_string()), "{codes:?}");
    let program = program.expect("accepted with warnings");
    assert_eq!(bound(&program), None);
    // The linear motion is damped, but only the whole pose's energy bounds it
    // (`Coupling`), and that has no bound: the linear bound goes too.
    assert!(program.certificates.speed_bounds[0].speed.is_none());
    let rule = &program.certificates.speed_bounds[0]
        .angular
        .as_ref()
        .unwrap()
        .rule;
    assert!(rule.contains("no duration"), "{rule}");

    // With a limit the same finding is E0563, and it says why.
    let limited = source.replace(
        "    phase spin",
        "    limit rotational speed 5 rad/s\n    phase spin",
    );
    let (codes, _) = compiled(&limited);
    assert!(codes.contains(&"E0563".to_string()), "{codes:?}");
    assert!(!codes.contains(&"W0541".to_string()), "{codes:?}");
}
