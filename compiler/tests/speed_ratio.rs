//! The proved speed bound against the simulated peak speed (issue 10 §8):
//! every shipped example and a peg-in-hole task with tolerance gains is
//! compiled, run by imp-runtime, and each phase's ratio bound / peak is
//! checked. A ratio below 1 would be a false certificate; the goal is at
//! most 3. Where a phase cannot get within 3× without weakening the proof,
//! its ceiling and the reason are written beside it.
//!
//! Ratios measured now (bound / peak; the ones above 3 are in `EXCEPTIONS`, the
//! phases with no bound in `UNCERTIFIED`):
//! bearing insertion 6.91 and 6.54, moving invader 3.63, obstacle avoidance
//! 1.25, Panda down 3.70, Panda place 1.74 and 3.62, Panda
//! reach 4.28, pick and place 1.26–2.41 and 9.29 in its grasp (15.33 and 3.09 in its lift when
//! phases were chained in program order with one exit over both endings),
//! planar end angle 56.05,
//! redundant arm 1.35, spherical arm 2.59, target acquisition 1.00, target
//! and obstacle 2.62, tolerance gains 1.51 (against its run without the
//! noise), wiping 15.64 and 8.40, peg in hole 1.57 and 2.23, a stiff damper
//! 1.46 and, where the sampled loop overshoots 2.03, a timeout that jumps past
//! a phase 1.54 and 7.26, a mass driven by a force that changes with time
//! 1.15 (0.2 m/s against 0.1742 m/s, the closed form's peak). When the test was
//! written: 1.0–469×.
//!
//! The bound of a first phase holds for the world's declared start; a later
//! phase's for the state in which a phase that leads to it ended, by the ending
//! that leads there (its speed bound, and where its condition or its energy
//! bound leaves the end-point), the worst of them where several lead to it.
//! A bound excludes the world's white noise (a random force has no bound), so
//! a task with noise is compared with its run without the noise.

mod common;

use common::ratios::{Disk, examples, proved_or_listed, run_program};
use imp_compiler::compile;

/// A peg held by tolerance-derived gains (eqs. 32–33), brought above a hole
/// whose lips are hills, then, once it has settled there, pushed in with its
/// force capped at 5 N. The insert phase begins in the state the approach
/// ends in; without `and speed < 20 mm/s` its bound must allow the whole
/// speed the approach can have (1.02 m/s against a peak of 0.17 m/s: 6×).
const PEG_IN_HOLE: &str = "robot scara = planar {
    link upper length 0.5 m, mass 2.0 kg
    link fore length 0.4 m, mass 1.5 kg
}

endpoint {
    mass 2 kg
}

task peg {
    hill left_lip segment from (0.47 m, 0.3 m) to (0.54 m, 0.3 m) radius 10 mm height 0.02 J
    hill right_lip segment from (0.56 m, 0.3 m) to (0.63 m, 0.3 m) radius 10 mm height 0.02 J
    phase above until reached hover within 2 mm and speed < 20 mm/s {
        valley hover at (0.55 m, 0.35 m) tolerance (force 4 N, position 10 mm)
    }
    phase insert {
        valley down at (0.55 m, 0.27 m) tolerance (force 5 N, position 5 mm) bound 5 N
    }
    workspace from (0.3 m, 0.2 m) to (0.8 m, 0.7 m)
}

world {
    start q (6.14 deg, 76.26 deg)
    sensing force on
    duration 3 s
}
";

/// A damper so stiff that the sampled loop overshoots: 3 kN*s/m on 2 kg at 1 ms
/// is λ dt / m = 1.5, so each period takes the velocity past F/λ (the continuous
/// bound max(|v0|, F/λ) = 5.1 mm/s was proved while the run reached 7.5 mm/s). The
/// bound of the sampled loop (ρ = 0.5) holds it.
const STIFF_DAMPER: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}
endpoint {
    mass 2 kg
}
task t {
    phase reach until reached near within 1 mm and speed < 1 mm/s {
        valley near at (0.55 m, 0.4 m) stiffness 300 N/m damping 40 N*s/m
    }
    phase take for 1 s {
        valley hold at (0.50 m, 0.4 m) stiffness 300 N/m
        damper thick 3000 N*s/m
    }
}
world {
    start q (6.14 deg, 76.26 deg)
    sensing force on
}
";

/// A timeout that jumps past a phase (issue 13 §6): `go` times out at 0.25 s
/// while still moving fast toward its far target and jumps to `settle`, past
/// `careful`, which ends only slowly near the same point. `settle` is entered
/// by `go`'s timeout or by `careful`'s condition, so its bound must hold for
/// the worse of the two. Chaining phases in program order gave `settle` the
/// slow, near start `careful` ends in: a bound of 0.0067 m/s against the
/// 0.2753 m/s the run enters `settle` with (now 1.9997 m/s, `go`'s bound).
const JUMP_PAST: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}
endpoint {
    mass 2 kg
}
task jump {
    phase go until reached far within 1 mm and speed < 1 mm/s after 0.25 s then settle {
        valley far at (0.55 m, 0.25 m) stiffness 400 N/m damping 40 N*s/m
    }
    phase careful until reached near within 1 mm and speed < 1 mm/s {
        valley near at (0.55 m, 0.3 m) stiffness 400 N/m damping 60 N*s/m
    }
    phase settle for 1 s {
        valley rest at (0.55 m, 0.3 m) stiffness 400 N/m damping 60 N*s/m
    }
}
world {
    start q (6.14 deg, 76.26 deg)
    sensing force on
}
";

/// A field that changes with the time in the phase (issue 13 §7): a force
/// F(t) = (2 N sin(3 rad/s t), 0) on a 10 N*s/m damper, a time-varying active
/// source. Its force is bounded over the workspace and every time of the phase by
/// 2 N, so the dissipation bound is F/λ = 0.2 m/s against the driven mass's steady
/// speed amplitude F₀/√(b² + m²ω²) = 0.1715 m/s (compiler/tests/time_fields.rs holds
/// its energy against the closed form).
const TIME_DRIVEN: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}
endpoint {
    mass 2 kg
}
task driven {
    damper air 10 N*s/m
    phase shake for 2 s {
        field push force (2 N * sin(t * 3 rad/s), 0 N)
    }
    workspace from (0.3 m, 0.2 m) to (0.7 m, 0.6 m)
}
world {
    start q (0 deg, 90 deg)
    duration 2 s
}
";

/// Why a phase may stay above 3×, by `file:phase`, with the largest ratio
/// allowed there.
const EXCEPTIONS: &[(&str, f64, &str)] = &[
    (
        "bearing_insertion:approach",
        7.0,
        "the held bearing's weight is a bias force whose work across the workspace (2.94 N over 0.6 m) enters the energy budget, so the energy bound lets the end-point reach the housing's lips and the dissipation bound counts their peak forces (20.53 N each) beside the valley's 4 N and the weight: F = 48 N against 160.6 N*s/m; the run descends the bore's axis 15 mm clear of the lips at the damped speed (4 N + 2.94 N) / 160.6 N*s/m = 43 mm/s",
    ),
    (
        "bearing_insertion:seat",
        7.0,
        "as bearing_insertion:approach, and the phase may begin at the approach's bound (0.2988 m/s), which its own dissipation bound (F = 52 N against 239.5 N*s/m, 0.217 m/s) does not lower; the run moves at (8 N + 2.94 N) / 239.5 N*s/m = 46 mm/s",
    ),
    (
        "moving_invader:dodge",
        4.0,
        "an invader is an active source: no energy bound exists, so nothing keeps the end-point from the moving hill, whose peak force (15.4 N against the valley's 4 N) the dissipation bound must count; the run meets it only in passing",
    ),
    (
        "panda_down:reach",
        4.0,
        "a task with orientation: only the whole pose's energy bounds the speed (the runtime's regularisation near a singular pose and the torque held over each period move and turn the end-point at once), so the spin's storage counts beside the position's and the dissipation bound (0.46 m/s, which assumed the spin's wrench zero) is not used",
    ),
    (
        "planar_end_angle:turn",
        60.0,
        "as panda_down:reach: the whole pose's energy (the valley's and the orientation valley's, for any start at rest in the workspace) bounds the speed at 1.075 m/s; the split dissipation bound of 29 mm/s assumed the spin's wrench zero, which the runtime's regularisation and sampling break",
    ),
    (
        "panda_place:down",
        6.0,
        "the energy the phase can begin with (the 20 N valley 0.25 m from where the phase before ends: 5 J) lets the end-point reach the table's hill, so the dissipation bound counts its peak force of 77 N beside the valley's 20 N; the run moves straight down, 60 mm above the hill's reach",
    ),
    (
        "panda_reach:reach",
        7.0,
        "as panda_place:down: the 6.6 J the valley releases from the start lets the end-point reach the table's and the fixture's hills (77 N and 31 N at their peaks), which the 182 N*s/m of damping keeps it far from",
    ),
    (
        "pick_and_place:grasp",
        10.0,
        "the phase holds still (it begins within 2 mm of its target at 5 mm/s at most, where descend's condition ends it), but the held part's weight is counted as a bias force whose work across the workspace (4.9 N over it) enters the energy budget, so the energy no longer keeps the end-point near the target and the dissipation bound counts every force over the workspace (37.6 N: the 25 N valley bound, the weight, the post's hill) against 159.1 N*s/m; a weight beside a valley is a shifted valley, which the bound does not yet use",
    ),
    (
        "jump_past:settle",
        7.5,
        "the phase is entered by `go`'s timeout, which may end `go` at any speed its bound allows (2.0 m/s, near the 1.30 m/s it peaks at 80 ms); the run's timeout at 0.25 s finds it slowed to 0.275 m/s",
    ),
    (
        "wiping:touch",
        16.0,
        "the bound is on the whole speed, the damping is not isotropic: the press damps its normal with 200 N*s/m beside the valleys' 40 N*s/m, which the energy bound (the bounded press released over 45 mm, 0.43 J) does not count and the dissipation bound counts only as its smallest eigenvalue; along the normal the approach is proved at P / d = 41.67 mm/s (the impact certificate, `analysis::contact`), and the run approaches at that speed",
    ),
    (
        "wiping:drag",
        9.0,
        "the moving valley is an active source, so only the dissipation bound holds: 34 N (the valley's 20 N bound, the press's 10 N, the reference damping's 4 N) against the smallest damping, 40 N*s/m along the table; the run slides at the path's 0.1 m/s against friction",
    ),
];

/// Phases with no speed bound, by `file:phase`, and why: no certificate is honest
/// where the only one was not sound.
const UNCERTIFIED: &[(&str, &str)] = &[
    (
        "panda_insert:insert",
        "the moving peg target is an active source, so only a dissipation bound held (0.1218 m/s); in a task with orientation the spin's wrench is not counted in its force, so it is not sound, and no energy bound holds",
    ),
    (
        "ur5_carry:carry",
        "as panda_insert:insert: its dissipation bound (0.2142 m/s) assumed the spin's wrench zero",
    ),
];

/// (name, phase, bound, peak) of every phase of a source.
fn ratios(name: &str, source: &str, path: &str) -> Vec<(String, f64, f64)> {
    let compiled = compile(source, path, &Disk);
    assert!(!compiled.has_errors(), "{name}: {:?}", compiled.diags);
    let mut out = Vec::new();
    for program in &compiled.programs {
        // The bound leaves the world's white noise out: compare it with the
        // run without the noise.
        let mut quiet = program.clone();
        quiet.world.noise = None;
        let result = run_program(name, &quiet, false);
        for phase in &result.summary.phases {
            // A phase the run never reached has no peak to compare.
            if phase.samples == 0 {
                continue;
            }
            let at = format!("{name}:{}", phase.name);
            let Some(bound) = proved_or_listed(&at, phase.speed_bound, UNCERTIFIED) else {
                continue;
            };
            out.push((at, bound, phase.peak_speed));
        }
    }
    out
}

#[test]
fn proved_speed_bounds_are_within_three_times_the_simulated_peak() {
    let mut all = Vec::new();
    for example in examples() {
        all.extend(ratios(&example.name, &example.source, &example.path));
    }
    all.extend(ratios("peg_in_hole", PEG_IN_HOLE, "peg_in_hole.imp"));
    all.extend(ratios("stiff_damper", STIFF_DAMPER, "stiff_damper.imp"));
    all.extend(ratios("jump_past", JUMP_PAST, "jump_past.imp"));
    all.extend(ratios("time_driven", TIME_DRIVEN, "time_driven.imp"));
    let mut problems = Vec::new();
    for (phase, bound, peak) in all.iter().map(|(p, b, k)| (p, *b, *k)) {
        let ratio = bound / peak;
        let (ceiling, why) = EXCEPTIONS
            .iter()
            .find(|e| e.0 == phase)
            .map_or((3.0, ""), |e| (e.1, e.2));
        eprintln!(
            "{phase}: bound {bound:.4} m/s, peak {peak:.4} m/s, ratio {ratio:.2} (at most {ceiling}) {why}"
        );
        // The bound is a proof: the run never exceeds it.
        if peak > bound * (1.0 + imp_runtime::sim::SPEED_BOUND_SLACK) {
            problems.push(format!(
                "{phase}: peak {peak} m/s above the proved {bound} m/s"
            ));
        }
        if ratio > ceiling {
            problems.push(format!("{phase}: ratio {ratio:.2} above {ceiling}"));
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

/// A phase entered by several endings begins in the worst of their states:
/// `settle`'s bound names both ways in and is no lower than `go`'s own bound,
/// the speed `go`'s timeout may leave it with.
#[test]
fn a_phase_entered_by_several_endings_is_bounded_for_the_worst_of_them() {
    let compiled = compile(JUMP_PAST, "jump_past.imp", &Disk);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    let bounds = &compiled.programs[0].certificates.speed_bounds;
    let (go, settle) = (&bounds[0], &bounds[2]);
    assert_eq!(settle.phase, "settle");
    assert!(
        settle.rule.contains("where phase `go` or `careful` ends"),
        "{}",
        settle.rule
    );
    assert!(
        settle.speed.expect("a bound") >= go.speed.expect("a bound"),
        "{settle:?} {go:?}"
    );
}
