//! The proved speed bound against the simulated peak speed (issue 10 §8):
//! every shipped example and a peg-in-hole task with tolerance gains is
//! compiled, run by imp-runtime, and each phase's ratio bound / peak is
//! checked. A ratio below 1 would be a false certificate; the goal is at
//! most 3. Where a phase cannot get within 3× without weakening the proof,
//! its ceiling and the reason are written beside it.
//!
//! Ratios measured when this test was written (bound / peak): bearing
//! insertion 2.23 and 1.08, moving invader 3.59, obstacle avoidance 1.25,
//! Panda place 15.1 and 102, Panda reach 19.1, pick and place 2.9–5.0,
//! redundant arm 2.71, spherical arm 2.59, target acquisition 1.00, target
//! and obstacle 3.37, tolerance gains 469 (2.09 if its noise were not
//! counted as unbounded), peg in hole 2.18 and 1.04
//! (before the start state was counted: 1.0–441×).
//!
//! The bound of a first phase holds for the world's declared start; a later
//! phase's holds for any start at rest in the workspace, while the run enters
//! it moving: a peak above such a bound would say the entry speed mattered.

use imp_compiler::{Files, compile};
use imp_runtime::sim::{RunOptions, run};

/// Files from disk, relative to the crate's directory (where tests run).
struct Disk;

impl Files for Disk {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// A peg held by tolerance-derived gains (eqs. 32–33), brought above a hole
/// whose lips are hills, then pushed in with its force capped at 5 N. (With
/// no cap the insert phase, which starts wherever the approach ended and so
/// is bounded for any start at rest in the workspace, had 8.35 m/s against a
/// peak of 0.85 m/s: 9.9×.)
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
    phase above until reached hover within 2 mm {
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

/// Why a phase may stay above 3×, by `file:phase`, with the largest ratio
/// allowed there.
const EXCEPTIONS: &[(&str, f64, &str)] = &[
    (
        "tolerance_gains:regulate",
        500.0,
        "white noise injects energy without bound, so no bound for the declared start is claimed; the bound for any start at rest in the workspace lets the 10 kN/m valley release its energy from the workspace's far corner",
    ),
    (
        "moving_invader:dodge",
        4.0,
        "an invader is an active source: no energy bound exists, and the dissipation bound counts the hill's peak force at every point, while the run meets it only in passing",
    ),
    (
        "panda_place:lift_over",
        20.0,
        "a posture valley exerts joint torques the dissipation bound cannot see, so only the energy bound applies; the 20 N valley releases 6 J from the start, which the 182 N*s/m of damping dissipates long before it becomes speed",
    ),
    (
        "panda_place:down",
        120.0,
        "a later phase starts where the one before ended, not at a declared state, so its bound holds for any start at rest in the workspace: the posture valley alone can release 188 J there",
    ),
    (
        "panda_reach:reach",
        25.0,
        "as panda_place:lift_over: the posture valley leaves only the energy bound",
    ),
    (
        "pick_and_place:grasp",
        6.0,
        "the dissipation bound adds every hill's peak force, although the end-point passes the post at a distance",
    ),
    ("pick_and_place:lower", 6.0, "as pick_and_place:grasp"),
    ("pick_and_place:lift", 6.0, "as pick_and_place:grasp"),
    ("pick_and_place:carry", 6.0, "as pick_and_place:grasp"),
    ("pick_and_place:retreat", 6.0, "as pick_and_place:grasp"),
    ("pick_and_place:descend", 6.0, "as pick_and_place:grasp"),
    (
        "target_and_obstacle:reach_around",
        3.6,
        "from the start the bounded valley releases 0.46 J and the rock 0.10 J; 10 N*s/m of damping keeps the run at a third of the speed that energy allows",
    ),
];

/// (name, phase, bound, peak) of every phase of a source.
fn ratios(name: &str, source: &str, path: &str) -> Vec<(String, f64, f64)> {
    let compiled = compile(source, path, &Disk);
    assert!(!compiled.has_errors(), "{name}: {:?}", compiled.diags);
    let mut out = Vec::new();
    for program in &compiled.programs {
        let result =
            run(program, &RunOptions::default()).unwrap_or_else(|e| panic!("{name} runs: {e}"));
        for phase in &result.summary.phases {
            // A phase the run never reached has no peak to compare.
            if phase.samples == 0 {
                continue;
            }
            let bound = phase
                .speed_bound
                .unwrap_or_else(|| panic!("{name}:{} has a proved bound", phase.name));
            out.push((format!("{name}:{}", phase.name), bound, phase.peak_speed));
        }
    }
    out
}

#[test]
fn proved_speed_bounds_are_within_three_times_the_simulated_peak() {
    let mut all = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir("../examples")
        .expect("examples/")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "imp"))
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let source = std::fs::read_to_string(&path).unwrap();
        all.extend(ratios(&name, &source, &path.to_string_lossy()));
    }
    all.extend(ratios("peg_in_hole", PEG_IN_HOLE, "peg_in_hole.imp"));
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
        if peak > bound * (1.0 + 1e-6) {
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
