//! Fuzz target: the program loader and the simulator. Arbitrary text given to
//! `imp run FILE.ron` must load or be rejected with a coded error — never panic —
//! a program that loads must write and load back to itself, and the simulator must
//! run it (a few control steps) or refuse it with a code, its summary finite.

#![no_main]

use imp_runtime::program::Program;
use imp_runtime::sim::{self, RunOptions};
use libfuzzer_sys::fuzz_target;
use miette::Diagnostic;

/// The robot files a URDF program may name, by file name, so that the target never
/// reads the disk (a program's `path` is fuzzed text); any other name gets the first.
const URDFS: [(&str, &str); 5] = [
    (
        "planar3.urdf",
        include_str!("../../examples/robots/planar3.urdf"),
    ),
    (
        "planar2.urdf",
        include_str!("../../examples/robots/planar2.urdf"),
    ),
    (
        "spherical.urdf",
        include_str!("../../examples/robots/spherical.urdf"),
    ),
    (
        "panda.urdf",
        include_str!("../../examples/robots/panda.urdf"),
    ),
    (
        "panda_ros.urdf",
        include_str!("../../examples/robots/panda_ros.urdf"),
    ),
];

/// The text for a URDF program's `path`.
fn urdf_for(program: &Program) -> &'static str {
    let path = match &program.robot {
        imp_runtime::program::RobotSpec::Urdf { path, .. } => path.as_str(),
        _ => "",
    };
    URDFS
        .iter()
        .find(|(name, _)| path.ends_with(name))
        .map_or(URDFS[0].1, |(_, text)| text)
}

fn coded(e: &dyn Diagnostic) -> bool {
    e.code().is_some_and(|c| c.to_string().starts_with('E'))
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let program = match Program::from_ron(text) {
        Ok(program) => program,
        Err(e) => {
            assert!(coded(&e), "uncoded refusal: {e}");
            return;
        }
    };
    let written = program.to_ron();
    let back = Program::from_ron(&written)
        .expect("a program the loader accepted loads back from its own RON");
    assert_eq!(back.to_ron(), written);
    // The runtime runs what it accepted (at most a few steps), or refuses it with a code.
    let options = RunOptions {
        duration: Some(0.01),
        max_steps: Some(40),
        urdf: Some(urdf_for(&back).to_string()),
        ..Default::default()
    };
    match sim::run(&back, &options) {
        Ok(result) => {
            let s = &result.summary;
            assert!(s.duration.is_finite() && s.dt.is_finite(), "{s:?}");
            for p in &s.phases {
                let numbers = [
                    p.start,
                    p.end,
                    p.peak_interface_force,
                    p.peak_speed,
                    p.energy_rise,
                ];
                assert!(numbers.iter().all(|x| x.is_finite()), "{p:?}");
                for v in p.valleys.iter().chain(&p.orientation_valleys) {
                    let numbers = [v.initial_error, v.final_error, v.settling_band];
                    assert!(numbers.iter().all(|x| x.is_finite()), "{v:?}");
                }
                for h in &p.hills {
                    assert!(!h.min_clearance.is_nan() && !h.radius.is_nan(), "{h:?}");
                }
            }
        }
        Err(e) => assert!(coded(&e), "uncoded refusal: {e}"),
    }
});
