//! Fields that read `t`, the time in the phase (issue 13 §7): compiled by the
//! compiler, run by imp-runtime, and the run's energy held against closed forms.
//!
//! A field that changes with time is conservative at each fixed t, and its
//! variation puts the power ∂U/∂t into the end-point's energy E = ½ m|v|² + U(x, t):
//! dE/dt = ∂U/∂t − b|v|² with a damper b. Two runs check that the runtime feeds the
//! phase's time to the expression and that the energy the run reports rises by
//! exactly that work: a potential that grows at a constant rate while the end-point
//! rests where it exerts no force (ΔE = rate × T), and a force F(t) = (F₀ sin ωt, 0)
//! driving a damped point mass, whose motion has a closed form. The compiler's speed
//! bound is held against the driven run's peak speed, and its active source against
//! the power the closed form reaches.

mod common;

use common::ratios::{Disk, run_program};
use imp_compiler::compile;
use imp_runtime::program::Program;

/// The arm, the end-point mass m = 2 kg and no gravity: with the exact model the
/// controller of eq. (12) makes the end-point a point mass, M dV/dt = F.
const ARM: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}

endpoint {
    mass 2 kg
}
";

/// The world: the end-point starts at rest at (0.5 m, 0.4 m) (q = (0, 90°)).
const WORLD: &str = "world {
    start q (0 deg, 90 deg)
    duration 2 s
}
";

/// A potential that rises at 0.5 W everywhere, on a bowl whose bottom is the start:
/// the end-point feels no force and stays where it is, so U(x₀, t) = 0.5 W · t.
const RAMP: &str = "task ramp {
    damper air 20 N*s/m
    phase rise for 2 s {
        spring bowl potential 0.5 W * t + 0.5 * 100 N/m * ((x - 0.5 m)^2 + (y - 0.4 m)^2)
    }
    workspace from (0.3 m, 0.2 m) to (0.7 m, 0.6 m)
}
";

/// F(t) = (F₀ sin ωt, 0), F₀ = 2 N, ω = 3 rad/s, on a damper of b = 10 N·s/m.
const DRIVEN: &str = "task driven {
    damper air 10 N*s/m
    phase shake for 2 s {
        field push force (2 N * sin(t * 3 rad/s), 0 N)
    }
    workspace from (0.3 m, 0.2 m) to (0.7 m, 0.6 m)
}
";

const M: f64 = 2.0;
const B: f64 = 10.0;
const F0: f64 = 2.0;
const OMEGA: f64 = 3.0;
const X0: f64 = 0.5;

fn program(task: &str) -> Program {
    let source = format!("{ARM}\n{task}\n{WORLD}");
    let compiled = compile(&source, "time.imp", &Disk);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    compiled.programs.into_iter().next().expect("one task")
}

/// m v' + b v = F₀ sin ωt from rest: v(t) and x(t) in closed form.
fn driven(t: f64) -> (f64, f64) {
    let d = B * B + M * M * OMEGA * OMEGA;
    let decay = (-B * t / M).exp();
    let (s, c) = (OMEGA * t).sin_cos();
    let v = F0 * (B * s - M * OMEGA * c + M * OMEGA * decay) / d;
    // x = x₀ + ∫₀ᵗ v: the integrals of sin, cos and the decay.
    let x = X0 + F0 / d * (B * (1.0 - c) / OMEGA - M * s + M * M * OMEGA / B * (1.0 - decay));
    (v, x)
}

/// The energy column of a run at its first and last samples, and the peak |v|.
fn energies(program: &Program) -> (f64, f64, Vec<(f64, f64, f64)>) {
    let result = run_program(&program.task, program, true);
    let trace = result.trace.expect("a trace");
    let col = |c: &str| trace.column_index(c).expect(c);
    let (t, e, x, vx) = (col("t"), col("energy"), col("x"), col("vx"));
    let rows: Vec<(f64, f64, f64)> = (0..trace.len())
        .map(|i| {
            let r = trace.row(i);
            (r[t], r[x], r[vx])
        })
        .collect();
    (trace.row(0)[e], trace.row(trace.len() - 1)[e], rows)
}

#[test]
fn a_potential_rising_at_a_constant_rate_adds_that_rate_times_the_time() {
    let p = program(RAMP);
    let (e0, e1, rows) = energies(&p);
    let duration = rows.last().unwrap().0;
    assert!((duration - 2.0).abs() < 1e-9, "{duration}");
    // ∂U/∂t = 0.5 W everywhere and the end-point rests at the bowl's bottom.
    let rise = e1 - e0;
    assert!(
        (rise - 0.5 * duration).abs() < 1e-9,
        "the energy rose by {rise} J, against 0.5 W x {duration} s"
    );
    // The compiler lists the bowl as an active source of exactly that power.
    let source = p
        .certificates
        .active_sources
        .iter()
        .find(|s| s.primitive == "bowl")
        .expect("the bowl is an active source");
    let power = source.power.expect("a power bound");
    assert!((power - 0.5).abs() < 1e-9, "{power} W");
    assert!(!p.certificates.passive);
}

#[test]
fn a_driven_mass_gains_the_work_of_the_time_variation_less_what_the_damper_takes() {
    let p = program(DRIVEN);
    let (e0, e1, rows) = energies(&p);
    // The run follows the closed form (integration and sample-and-hold: O(dt)).
    for &(t, x, vx) in &rows {
        let (v, xc) = driven(t);
        assert!((vx - v).abs() < 2e-3, "v at {t} s: {vx} against {v}");
        assert!((x - xc).abs() < 1e-3, "x at {t} s: {x} against {xc}");
    }
    // The work of the time variation, ∫ ∂U/∂t dt with U = −F₀ sin(ωt) x (the force
    // field's potential, zero at the world origin), and the damper's dissipation
    // ∫ b v² dt, both from the closed form by Simpson's rule on 20 000 intervals.
    let duration = rows.last().unwrap().0;
    let n = 20_000;
    let h = duration / n as f64;
    let (mut work, mut lost) = (0.0, 0.0);
    for i in 0..=n {
        let t = i as f64 * h;
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let (v, x) = driven(t);
        work += w * -F0 * OMEGA * (OMEGA * t).cos() * x;
        lost += w * B * v * v;
    }
    work *= h / 3.0;
    lost *= h / 3.0;
    // The time variation does real work here, of either sign along the way.
    assert!(work.abs() > 0.05, "{work} J");
    let rise = e1 - e0;
    assert!(
        (rise - (work - lost)).abs() < 2e-3 * work.abs().max(1.0),
        "the energy rose by {rise} J, against {work} J of time variation less {lost} J dissipated"
    );
    // And the end state's energy is the closed form's: ½ m v² − F₀ sin(ωT) x.
    let (v, x) = driven(duration);
    let closed = 0.5 * M * v * v - F0 * (OMEGA * duration).sin() * x;
    assert!((e1 - closed).abs() < 2e-3, "{e1} J against {closed} J");
    // The compiler's power bound covers the power the closed form reaches.
    let power = p
        .certificates
        .active_sources
        .iter()
        .find(|s| s.primitive == "push")
        .and_then(|s| s.power)
        .expect("the push has a power bound");
    let peak_power = (0..=n)
        .map(|i| {
            let t = i as f64 * h;
            let (_, x) = driven(t);
            (F0 * OMEGA * (OMEGA * t).cos() * (x - 0.5)).abs()
        })
        .fold(0.0, f64::max);
    assert!(power >= peak_power, "{power} W against {peak_power} W");
}

#[test]
fn the_speed_bound_of_a_driven_mass_holds_against_its_run() {
    let p = program(DRIVEN);
    let result = run_program(&p.task, &p, false);
    let phase = &result.summary.phases[0];
    let bound = phase.speed_bound.expect("a proved bound");
    // |v| ≤ F/λ = 2 N / 10 N·s/m over the workspace and every time of the phase.
    assert!(phase.peak_speed <= bound, "{} > {bound}", phase.peak_speed);
    assert!((bound - 0.2).abs() < 1e-3 * 0.2 + 1e-6, "{bound}");
}
