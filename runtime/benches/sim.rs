//! Benchmarks of the runtime: the rigid-body bundle, one controller tick (eq. 12 with a
//! 10-primitive task), one full simulated step (world, sensor, supervisor, controller,
//! plant; for the Panda also with a 6-D task) and a 10 s planar run at 1 kHz, each
//! beside two baselines measured in the same run (a dependent `f64` add chain and a
//! 7 × 7 matrix-vector product) so that a reader on another machine compares ratios.
//!
//! Run with `cargo bench -p imp-runtime --bench sim`. The states each benchmark starts
//! from are described in `common/states.rs`: ticks cycle through 64 seeded joint states,
//! steps run on fresh clones of 16 simulations in their transient, so no figure measures
//! the q-keyed workspace cache. Instruction counts of the same calls come from
//! `benches/count.sh` (callgrind over `count.rs`).

#[path = "../tests/run_helpers.rs"]
mod helpers;
#[path = "common/states.rs"]
mod states;

use divan::{Bencher, black_box};
use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
use imp_runtime::program::Program;
use imp_runtime::robot::{self, Workspace};
use imp_runtime::sim::{RunOptions, run};
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::{DMatrix, DVector, Vector3};

fn main() {
    divan::main();
}

/// The controller of `program`'s first phase, its fields, and the tick states.
fn controller_setup(program: &Program) -> (Controller, FieldSet, Vec<states::JointState>) {
    let options = states::options(program);
    let arm = build_arm(
        &program.robot,
        Scaling::default(),
        0.0,
        options.urdf.as_deref(),
    )
    .unwrap();
    let fields = FieldSet::new(&program.phases[0], &[], &arm.limits).unwrap();
    let controller = Controller::new(
        arm.chain,
        program.space,
        arm.base,
        arm.effort,
        &program.endpoint.mass,
        true,
    )
    .unwrap();
    let tick_states = states::tick_states(&program.world.start_q);
    states::assert_states_differ(&tick_states);
    (controller, fields, tick_states)
}

/// 1000 dependent `f64` additions: 1000 × the add latency (4 cycles on the Xeons this
/// was written on), so its time gives the effective clock during the run.
#[divan::bench]
fn baseline_add_chain_1000(bencher: Bencher) {
    bencher.bench_local(|| {
        let mut sum = black_box(0.0f64);
        let step = black_box(1.0e-3);
        for _ in 0..1000 {
            sum += step;
        }
        black_box(sum)
    });
}

/// y = A x for a dense 7 × 7 `DMatrix` (the Panda's joint count), into a kept buffer.
#[divan::bench]
fn baseline_matvec_7(bencher: Bencher) {
    let a = DMatrix::from_fn(7, 7, |i, j| 1.0 / (1.0 + i as f64 + 2.0 * j as f64));
    let x = DVector::from_fn(7, |i, _| 0.1 * i as f64);
    let mut y = DVector::zeros(7);
    bencher.bench_local(|| {
        y.gemv(1.0, black_box(&a), black_box(&x), 0.0);
        black_box(&y);
    });
}

fn bench_bundle(bencher: Bencher, program: Program) {
    let (controller, _, tick_states) = controller_setup(&program);
    let chain = controller.chain().clone();
    let mut ws = Workspace::new(&chain);
    let mut k = 0usize;
    bencher.bench_local(|| {
        let (q, qd) = &tick_states[k % states::TICK_STATES];
        k += 1;
        robot::tick(&chain, &mut ws, black_box(q), black_box(qd)).unwrap();
        robot::friction_torque(&chain, &mut ws, qd).unwrap();
    });
}

fn bench_tick(bencher: Bencher, program: Program) {
    let (mut controller, fields, tick_states) = controller_setup(&program);
    let mut k = 0usize;
    bencher.bench_local(|| {
        let (q, qd) = &tick_states[k % states::TICK_STATES];
        k += 1;
        let input = ControlInput {
            q: black_box(q),
            qd: black_box(qd),
            interface_force: Vector3::new(0.5, -0.2, 0.1),
            phase_time: 0.1,
            invaders: &[],
        };
        black_box(controller.tick(&fields, &input).unwrap());
    });
}

fn bench_step(bencher: Bencher, program: Program) {
    let templates = states::step_templates(&program);
    states::assert_steps_move(&templates);
    let mut k = 0usize;
    bencher
        .with_inputs(|| {
            k += 1;
            templates[k % states::STEP_TEMPLATES].clone()
        })
        .bench_local_refs(|sim| black_box(sim.step().unwrap()));
}

/// Bundle: FK, J, J̇q̇, I, C q̇, S and V(q̇) as the controller's stage 1 runs them.
#[divan::bench]
fn bundle_planar2(bencher: Bencher) {
    bench_bundle(bencher, helpers::planar_ten_program());
}

#[divan::bench]
fn bundle_panda(bencher: Bencher) {
    bench_bundle(bencher, helpers::panda_program());
}

#[divan::bench]
fn controller_tick_planar2(bencher: Bencher) {
    bench_tick(bencher, helpers::planar_ten_program());
}

#[divan::bench]
fn controller_tick_panda(bencher: Bencher) {
    bench_tick(bencher, helpers::panda_program());
}

#[divan::bench]
fn full_step_planar2(bencher: Bencher) {
    bench_step(bencher, helpers::planar_ten_program());
}

#[divan::bench]
fn full_step_panda(bencher: Bencher) {
    bench_step(bencher, helpers::panda_program());
}

/// The Panda's full step with a 6-D task (issue 12): `full_step_panda` plus an
/// orientation valley and the end-point inertia, so the controller runs eq. (12) with
/// the 6 × 7 Jacobian and M = diag(m, m, m, I, I, I) and the plant reports the
/// orientation; BENCHMARKS.md compares it with `full_step_panda` of the same run.
#[divan::bench]
fn full_step_panda_pose(bencher: Bencher) {
    bench_step(bencher, helpers::panda_pose_program());
}

/// 10 s at 1 kHz (10 000 steps) of the planar 2-link arm with ten primitives from its
/// start state (the run's own transient: it settles, as real runs do), setup included,
/// no trace.
#[divan::bench(sample_count = 20)]
fn run_planar2_10s(bencher: Bencher) {
    let program = helpers::planar_ten_program();
    bencher.bench_local(|| black_box(run(&program, &RunOptions::default()).unwrap()));
}

/// The same run with a trace of every step, then its CSV written to `io::sink` (the
/// formatting, not the disk): the cost of `imp run --trace` beside the untraced run.
#[divan::bench(sample_count = 20)]
fn run_planar2_10s_traced_csv(bencher: Bencher) {
    let program = helpers::planar_ten_program();
    let options = RunOptions {
        trace: true,
        ..Default::default()
    };
    bencher.bench_local(|| {
        let result = run(&program, &options).unwrap();
        let trace = result.trace.as_ref().expect("a trace");
        trace.write_csv(std::io::sink()).unwrap();
        black_box(result)
    });
}
