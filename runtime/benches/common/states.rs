//! The states the runtime benchmarks start from: fixed, seeded distributions that no
//! q-keyed cache can serve, shared by `sim.rs`, `count.rs` and the test
//! `runtime/tests/bench_states.rs` that checks the benchmarked step moves the arm.
//!
//! * Controller tick and bundle: [`TICK_STATES`] joint states drawn uniformly around the
//!   program's start, `q = q₀ + 0.2 u` rad and `q̇ = 0.5 u` rad/s with `u ∈ [−1, 1)` per
//!   joint; the benchmarks cycle through them, so consecutive calls never see the same q.
//! * Full step: [`STEP_TEMPLATES`] simulations started from
//!   `q = q₀ + 0.1 u`, `q̇ = 0.3 u` and advanced `7 k mod 50` steps (k the template's
//!   index), so each is in its transient; each benchmarked step runs on a fresh clone of
//!   one template (the clone is made outside the timing), never on a simulation that has
//!   settled into the bit-for-bit constant state the cache serves.
#![allow(dead_code)]

use imp_runtime::program::{Program, RobotSpec};
use imp_runtime::sim::{RunOptions, Simulation};

/// Joint states the tick benchmarks cycle through.
pub const TICK_STATES: usize = 64;

/// Simulations the step benchmarks clone from.
pub const STEP_TEMPLATES: usize = 16;

/// A 64-bit linear congruential generator (Knuth's MMIX constants): deterministic, no
/// dependency, good enough to spread benchmark states.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [−1, 1).
    pub fn next_signed(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// One joint state (q rad, q̇ rad/s).
pub type JointState = (Vec<f64>, Vec<f64>);

/// [`TICK_STATES`] states around `q0` (see the module documentation).
pub fn tick_states(q0: &[f64]) -> Vec<JointState> {
    let mut rng = Lcg(0x5eed_0001);
    (0..TICK_STATES)
        .map(|_| {
            let q = q0.iter().map(|q| q + 0.2 * rng.next_signed()).collect();
            let qd = q0.iter().map(|_| 0.5 * rng.next_signed()).collect();
            (q, qd)
        })
        .collect()
}

/// The run options a benchmark uses for `program` (the URDF text for the Panda).
pub fn options(program: &Program) -> RunOptions {
    let urdf = match &program.robot {
        RobotSpec::Urdf { path, .. } => Some(std::fs::read_to_string(path).expect("the URDF")),
        _ => None,
    };
    RunOptions {
        urdf,
        ..Default::default()
    }
}

/// [`STEP_TEMPLATES`] simulations of `program` in their transient (see the module
/// documentation). The run is made long enough that no template ends.
pub fn step_templates(program: &Program) -> Vec<Simulation> {
    let options = options(program);
    let mut rng = Lcg(0x5eed_0002);
    (0..STEP_TEMPLATES)
        .map(|k| {
            let mut p = program.clone();
            // Long enough that no template ends, within the step cap (10⁸ steps).
            p.world.duration = 1.0e4;
            for q in &mut p.world.start_q {
                *q += 0.1 * rng.next_signed();
            }
            for qd in &mut p.world.start_qd {
                *qd = 0.3 * rng.next_signed();
            }
            let mut sim = Simulation::new(&p, &options).expect("a benchmark simulation");
            for _ in 0..(7 * k) % 50 {
                assert!(sim.step().expect("a benchmark step"));
            }
            sim
        })
        .collect()
}

/// Panics unless one step of every template changes its q: the benchmarked step is
/// never one the workspace caches could serve.
pub fn assert_steps_move(templates: &[Simulation]) {
    for (k, template) in templates.iter().enumerate() {
        let mut sim = template.clone();
        let before = sim.plant().q.clone();
        assert!(sim.step().expect("a benchmark step"));
        assert_ne!(
            before,
            sim.plant().q,
            "template {k}: the step left q unchanged"
        );
    }
}

/// Panics unless consecutive tick states differ in q.
pub fn assert_states_differ(states: &[JointState]) {
    for (k, pair) in states.windows(2).enumerate() {
        assert_ne!(
            pair[0].0,
            pair[1].0,
            "tick states {k} and {} share q",
            k + 1
        );
    }
    assert_ne!(states[0].0, states[states.len() - 1].0);
}
