//! Benchmarks of the runtime: one controller tick (eq. 12 with a 10-primitive task),
//! one full simulated step (world, sensor, supervisor, controller, plant), and a 10 s
//! planar run at 1 kHz.
//!
//! Run with `cargo bench -p imp-runtime --bench sim`. Each controller tick perturbs q
//! so that no robot-model cache can be reused between iterations.

#[path = "../tests/run_helpers.rs"]
mod helpers;

use divan::{Bencher, black_box};
use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
use imp_runtime::program::Program;
use imp_runtime::sim::{RunOptions, Simulation, run};
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::Vector3;

fn main() {
    divan::main();
}

fn urdf_text(program: &Program) -> Option<String> {
    match &program.robot {
        imp_runtime::program::RobotSpec::Urdf { path, .. } => {
            Some(std::fs::read_to_string(path).expect("the Panda URDF"))
        }
        _ => None,
    }
}

fn controller_setup(program: &Program) -> (Controller, FieldSet, Vec<f64>) {
    let text = urdf_text(program);
    let arm = build_arm(&program.robot, Scaling::default(), 0.0, text.as_deref()).unwrap();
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
    (controller, fields, program.world.start_q.clone())
}

fn bench_tick(bencher: Bencher, program: Program) {
    let (mut controller, fields, q0) = controller_setup(&program);
    let n = q0.len();
    let qd: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64 + 1.0)).collect();
    let mut q = q0.clone();
    let mut k = 0u64;
    bencher.bench_local(|| {
        k += 1;
        q[0] = q0[0] + 1e-6 * (k % 1000) as f64;
        let input = ControlInput {
            q: &q,
            qd: &qd,
            interface_force: Vector3::new(0.5, -0.2, 0.1),
            phase_time: 0.1,
            invaders: &[],
        };
        black_box(controller.tick(&fields, &input).unwrap());
    });
}

fn bench_step(bencher: Bencher, mut program: Program) {
    program.world.duration = 1.0e6;
    let options = RunOptions {
        urdf: urdf_text(&program),
        ..Default::default()
    };
    let mut sim = Simulation::new(&program, &options).unwrap();
    bencher.bench_local(|| black_box(sim.step().unwrap()));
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

/// 10 s at 1 kHz (10 000 steps) of the planar 2-link arm with ten primitives,
/// setup included, no trace.
#[divan::bench(sample_count = 20)]
fn run_planar2_10s(bencher: Bencher) {
    let program = helpers::planar_ten_program();
    bencher.bench_local(|| black_box(run(&program, &RunOptions::default()).unwrap()));
}
