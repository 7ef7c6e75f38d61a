//! The proved angular speed bound against the simulated peak angular speed (issue 12
//! §2): every shipped example with orientation and a few spatial tasks that exercise
//! each rule (a bias torque against a rotational damper, a declared start that spins,
//! a second phase, a damper the sampled loop overshoots) are compiled, run by
//! imp-runtime with a trace of every step, and each phase's ratio bound / peak |ω| is
//! checked: below 1 would be a false certificate; the goal is at most 3, as for the
//! linear bound (`speed_ratio.rs`).
//!
//! Ratios measured now (bound / peak), where only the whole pose's energy bounds the
//! spin (`Coupling` in `analysis::speed`): Panda down 9.03, planar end angle 2.19,
//! spinning start 4.76, turn twice 2.20 and 6.51 (the ones above 3 in `EXCEPTIONS`);
//! Panda insert, UR5 carry, spin up and stiff spin have no bound (`UNCERTIFIED`: a
//! moving target or a bias torque keeps injecting energy, and the rotational
//! dissipation bounds they had, 1.46–2.50, assumed the position's wrench zero). The
//! table is printed with `--nocapture`.

mod common;

use common::ratios::{Disk, examples, peak_in_phase, proved_or_listed, run_program};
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
const EXCEPTIONS: &[(&str, f64, &str)] = &[
    (
        "turn_twice:second",
        7.0,
        "the first phase ends by its duration, so only its energy says where the orientation is then, and only the whole pose's energy (the position's and the spin's, `Coupling`) bounds the spin: up to 35 deg from `back`, which can hold 1.81 J there, beside the position valley's; the run settles to 0.001 deg before the switch and turns 15 deg",
    ),
    (
        "panda_down:reach",
        10.0,
        "only the whole pose's energy bounds the spin (`Coupling`): the position valley's energy counts beside the orientation valley's on the small inertia, and the rotational dissipation bound (which assumed the position's wrench zero) is not used",
    ),
    (
        "spinning_start:catch",
        5.0,
        "as panda_down:reach: the valley's energy from the declared start counts beside ½ I ω₀², and the run never turns faster than its start's 3 rad/s",
    ),
];

/// Phases with no angular bound, by `task:phase`, and why. Only the whole pose's
/// energy bounds the spin (`Coupling` in `analysis::speed`), so a source that keeps
/// injecting energy leaves both speeds unbounded, and the rotational dissipation
/// bound, which assumed the position's wrench zero, is not used.
const UNCERTIFIED: &[(&str, &str)] = &[
    (
        "panda_insert:insert",
        "the moving peg target keeps injecting energy: the old 5.512 rad/s was rotational dissipation",
    ),
    (
        "ur5_carry:carry",
        "its tool path moves the target: as panda_insert:insert",
    ),
    (
        "spin_up:spin",
        "a bias torque keeps injecting energy: the old τ/λ = 0.2 rad/s was rotational dissipation",
    ),
    ("stiff_spin:stiff", "a bias torque: as spin_up:spin"),
];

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
            let at = format!("{name}:{}", phase.name);
            let Some(proved) = proved_or_listed(&at, angular.speed, UNCERTIFIED) else {
                continue;
            };
            let peak = peak_in_phase(&trace, phase, &["wx", "wy", "wz"]);
            out.push((at, proved, peak));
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
    for biased in [STIFF_SPIN, SPIN_UP] {
        assert!(
            rule(biased, 0).contains(
                "keeps injecting energy into the spin, and only the whole pose's energy bounds it"
            ),
            "{}",
            rule(biased, 0)
        );
    }
    assert!(rule(SPINNING_START, 0).starts_with("energy of the whole pose"));
    assert!(rule(SPINNING_START, 0).contains("|omega0| = 3 rad/s"));
    assert!(rule(TURN_TWICE, 1).contains("where phase `first` ends"));
}

/// Pose tasks on the 1:2:3 arm from q = (20°, 30°, 60°) (stop 27): a valley that pulls
/// the end-point 0.17 m out, where the pose (0.3, 1.1) m at 110° puts the wrist 0.74 m
/// from the base, beyond l1 + l2 = 0.6 m, so the elbow straightens (q₂ crosses 0) and
/// the runtime regularises (R) about the singular pose; one that pulls it 0.71 m
/// across at 100°; and one that turns it 20° in place, away from any singular pose.
/// Each is (target, orientation and rotational gains).
const POSES: &[(&str, &str)] = &[
    (
        "0.3 m, 1.1 m",
        "110 deg rotational stiffness 5 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    (
        "0.8 m, 0.5 m",
        "100 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    (
        "0.24 m, 0.94 m",
        "90 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    (
        "0.24 m, 0.94 m",
        "105 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
    ),
];

/// The runtime does not command eq. (12) as written: near a singular pose (r < 0.1 of
/// the task inertia's blocks) its regularisation (R) adds a share ε of the arm's own
/// inertia, which moves and turns the end-point at once, so only the whole storage
/// ½ VᵀMV + ½ ε q̇ᵀIq̇ + Σ U falls (`runtime/src/controller/singular.rs`); and the
/// torque held over each period leaks spin into position at any pose. So the compiler
/// bounds both speeds by the whole pose's energy, and this test holds the printed
/// bounds themselves against the run's peaks. Measured (1 s at 1 ms), printed against
/// peak: the first task 11.03 rad/s against 0.44 rad/s and 1.425 m/s against
/// 0.237 m/s (before, the split spin storage printed 5.6e-16 rad/s: its orientation
/// starts at its target); the second 23.65 against 1.13 rad/s and 3.053 against
/// 0.250 m/s; the 20° turn 4.913 against 2.24 rad/s and 0.634 m/s against 6.6 mm/s;
/// the 5° turn 1.241 against 0.565 rad/s and 0.160 m/s against 6.4 mm/s (before, its
/// split linear bound was 0.34 mm/s).
#[test]
fn through_a_singular_pose_the_whole_pose_energy_bounds_both_speeds() {
    for (target, orientation) in POSES {
        let source = format!(
            "{ARM}\ntask pose {{\n    valley hold at ({target}) stiffness 500 N/m damping 80 N*s/m bound 20 N orientation {orientation}\n}}\n\nworld {{\n    start q (20 deg, 30 deg, 60 deg)\n    duration 1 s\n}}\n"
        );
        let compiled = compile(&source, "task.imp", &Disk);
        assert!(!compiled.has_errors(), "{target}: {:?}", compiled.diags);
        let program = &compiled.programs[0];
        let bound = &program.certificates.speed_bounds[0];
        let angular = bound.angular.as_ref().expect("an angular bound");
        let whole = bound.energy.expect("a linear energy") + angular.energy.expect("a spin energy");
        let result = run_program(target, program, true);
        let phase = &result.summary.phases[0];
        let trace = result.trace.expect("a trace");
        let spin = peak_in_phase(&trace, phase, &["wz"]);
        let speed = peak_in_phase(&trace, phase, &["vx", "vy"]);
        let slack = 1.0 + imp_runtime::sim::SPEED_BOUND_SLACK;
        let (omega_max, v_max) = ((2.0 * whole / 0.05).sqrt(), (2.0 * whole / 3.0).sqrt());
        eprintln!(
            "{target}: peak |omega| {spin:.4} rad/s against the printed {:?} rad/s and the whole pose's {omega_max:.4} rad/s; peak |v| {speed:.4} m/s against the printed {:?} m/s and the whole pose's {v_max:.4} m/s",
            angular.speed, bound.speed
        );
        assert!(spin <= omega_max * slack, "{target}: {spin} > {omega_max}");
        assert!(speed <= v_max * slack, "{target}: {speed} > {v_max}");
        // The printed bounds themselves hold, not only the whole energy.
        let printed_omega = angular.speed.expect("a printed angular bound");
        let printed_v = bound.speed.expect("a printed speed bound");
        assert!(
            spin <= printed_omega * slack,
            "{target} {orientation}: peak |omega| {spin} rad/s above the printed {printed_omega} rad/s"
        );
        assert!(
            speed <= printed_v * slack,
            "{target} {orientation}: peak |v| {speed} m/s above the printed {printed_v} m/s"
        );
    }
}
