//! The proved angular speed bound against the simulated peak angular speed (issue 12
//! §2): every shipped example with orientation and a few spatial tasks that exercise
//! each rule (a bias torque against a rotational damper, a declared start that spins,
//! a second phase, a damper the sampled loop overshoots) are compiled, run by
//! imp-runtime with a trace of every step, and each phase's ratio bound / peak |ω| is
//! checked: below 1 would be a false certificate; the goal is at most 3, as for the
//! linear bound (`speed_ratio.rs`).
//!
//! Ratios measured now (bound / peak): Panda down 1.54, Panda insert 1.46, planar end
//! angle 1.55, UR5 carry 1.48, spin up 1.05, spinning start 1.00, turn twice 1.55 and
//! 3.85 (see `EXCEPTIONS`), stiff spin
//! 2.50 (its run peaks at dt τ/I = 0.16 rad/s in the first period, above the continuous
//! bound τ/λ = 0.1 rad/s, which the sampled loop's bound holds); the table is printed
//! with `--nocapture`. When the angular bound counted every orientation valley's whole
//! 2 λmax(K) in a second phase, turn twice's second phase was 11.9.

mod common;

use common::ratios::{Disk, examples, peak_in_phase, run_program};
use imp_compiler::compile;

/// The 1:2:3 arm of the planar end-angle example, square in (x, y, φ).
const ARM: &str = "robot triple = planar {
    link l1 length 0.2 m, mass 1 kg
    link l2 length 0.4 m, mass 2 kg
    link l3 length 0.6 m, mass 3 kg
}

endpoint {
    mass 3 kg
    inertia 0.05 kg*m^2
}
";

/// A bias torque against a rotational damper alone: the spin rises towards τ/λ =
/// 0.2 rad/s, the dissipation bound max(|ω₀|, T/λ) (95 % of it in the 0.15 s run,
/// three time constants I/λ; turning longer takes the arm to a singular
/// configuration, where the commanded dynamics no longer hold).
const SPIN_UP: &str = "task spin {
    valley hold at (0.24 m, 0.94 m) stiffness 500 N/m damping 80 N*s/m
    torque twist 0.2 N*m
    damper spin rotational 1 N*m*s/rad
}

world {
    start q (20 deg, 30 deg, 60 deg)
    duration 0.15 s
}
";

/// A declared start that spins the end-point (the joints' q̇ give ω₀ = 3 rad/s about
/// z) into an orientation valley: the bound adds ½ I ω₀² to the energy and starts the
/// dissipation bound at |ω₀|.
const SPINNING_START: &str = "task catch {
    valley hold at (0.24 m, 0.94 m) tolerance (force 10 N, position 2 mm, torque 1 N*m, angle 2 deg) bound 20 N orientation 110 deg
    damper air 60 N*s/m
}

world {
    start q (20 deg, 30 deg, 60 deg) qd (0 rad/s, 0 rad/s, 3 rad/s)
    duration 1 s
}
";

/// Two phases: the second begins where the first ends, at its angular speed bound and
/// with its spin energy.
const TURN_TWICE: &str = "task twice {
    valley hold at (0.24 m, 0.94 m) stiffness 1 kN/m damping 100 N*s/m
    phase first for 1 s {
        valley turn orientation 90 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad
    }
    phase second for 1 s {
        valley back orientation 105 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad
    }
}

world {
    start q (20 deg, 30 deg, 60 deg)
}
";

/// A rotational damper so stiff that the sampled loop overshoots: 80 N·m·s/rad on
/// I = 0.05 kg·m² at 1 ms is dt λ / I = 1.6, so the bound is the sampled loop's
/// (ρ = 0.6), here against a bias torque: the spin settles at τ/λ.
const STIFF_SPIN: &str = "task stiff {
    valley hold at (0.24 m, 0.94 m) stiffness 500 N/m damping 80 N*s/m
    torque twist 8 N*m
    damper spin rotational 80 N*m*s/rad
}

world {
    start q (20 deg, 30 deg, 60 deg)
    duration 0.5 s
}
";

/// Why a phase may stay above 3×, by `task:phase`, with the largest ratio allowed.
const EXCEPTIONS: &[(&str, f64, &str)] = &[(
    "turn_twice:second",
    4.0,
    "the first phase ends by its duration, so only its energy (0.60 J, what `turn` held at the start) says where the orientation is then: within 20 deg of 90 deg, so up to 35 deg from `back`, which can hold 1.81 J there; the run settles to 0.001 deg before the switch and turns 15 deg",
)];

/// (name, phase, bound rad/s, peak |ω| rad/s) of every phase of a source.
fn ratios(name: &str, source: &str, path: &str) -> Vec<(String, f64, f64)> {
    let compiled = compile(source, path, &Disk);
    assert!(!compiled.has_errors(), "{name}: {:?}", compiled.diags);
    let mut out = Vec::new();
    for program in &compiled.programs {
        let result = run_program(name, program, true);
        let trace = result.trace.expect("a trace");
        for (phase, bound) in result
            .summary
            .phases
            .iter()
            .zip(&program.certificates.speed_bounds)
        {
            assert_eq!(phase.name, bound.phase);
            if phase.samples == 0 {
                continue;
            }
            let angular = bound
                .angular
                .as_ref()
                .unwrap_or_else(|| panic!("{name}:{} has an angular bound", phase.name));
            let proved = angular
                .speed
                .unwrap_or_else(|| panic!("{name}:{} has a proved bound", phase.name));
            let peak = peak_in_phase(&trace, phase, &["wx", "wy", "wz"]);
            out.push((format!("{name}:{}", phase.name), proved, peak));
        }
    }
    out
}

#[test]
fn proved_angular_speed_bounds_are_within_three_times_the_simulated_peak() {
    let mut all = Vec::new();
    let mut with_orientation = 0;
    for example in examples() {
        let compiled = compile(&example.source, &example.path, &Disk);
        if compiled
            .programs
            .iter()
            .any(|p| p.endpoint.inertia.is_some())
        {
            with_orientation += 1;
            all.extend(ratios(&example.name, &example.source, &example.path));
        }
    }
    assert!(
        with_orientation >= 2,
        "the examples with orientation are found"
    );
    for (name, task) in [
        ("spin_up", SPIN_UP),
        ("spinning_start", SPINNING_START),
        ("turn_twice", TURN_TWICE),
        ("stiff_spin", STIFF_SPIN),
    ] {
        all.extend(ratios(name, &format!("{ARM}\n{task}"), "task.imp"));
    }
    let mut problems = Vec::new();
    for (phase, bound, peak) in &all {
        let ratio = bound / peak;
        let (ceiling, why) = EXCEPTIONS
            .iter()
            .find(|e| e.0 == phase)
            .map_or((3.0, ""), |e| (e.1, e.2));
        eprintln!(
            "{phase}: bound {bound:.4} rad/s, peak {peak:.4} rad/s, ratio {ratio:.2} (at most {ceiling}) {why}"
        );
        // The bound is a proof: the run never exceeds it.
        if *peak > bound * (1.0 + imp_runtime::sim::SPEED_BOUND_SLACK) {
            problems.push(format!(
                "{phase}: peak {peak} rad/s above the proved {bound} rad/s"
            ));
        }
        if ratio > ceiling {
            problems.push(format!("{phase}: ratio {ratio:.2} above {ceiling}"));
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

/// The rules the bounds above rest on, as `--explain` prints them: the stiff damper's
/// is the sampled loop's, the spinning start's counts its ½ I ω₀², and the second
/// phase's begins where the first ends.
#[test]
fn each_task_is_bounded_by_the_rule_it_exercises() {
    let rule = |task: &str, phase: usize| {
        let compiled = compile(&format!("{ARM}\n{task}"), "task.imp", &Disk);
        assert!(!compiled.has_errors(), "{:?}", compiled.diags);
        compiled.programs[0].certificates.speed_bounds[phase]
            .angular
            .clone()
            .expect("an angular bound")
            .rule
    };
    assert!(rule(STIFF_SPIN, 0).starts_with("rotational dissipation of the sampled loop"));
    assert!(rule(SPIN_UP, 0).starts_with("rotational dissipation, for the declared start"));
    assert!(rule(SPINNING_START, 0).contains("|omega0| = 3 rad/s"));
    assert!(rule(TURN_TWICE, 1).contains("where phase `first` ends"));
}
