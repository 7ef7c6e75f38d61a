//! Instruction counts of the runtime's hot calls, for callgrind: each measurement runs
//! its call [`ITERATIONS`] times inside one `measure_*` function, so that
//! `valgrind --tool=callgrind --toggle-collect='*measure_*'` counts those calls and
//! nothing of the setup. `benches/count.sh` runs every measurement and divides.
//!
//! Usage: `target/release/deps/count-* NAME` (built by `cargo bench -p imp-runtime
//! --bench count --no-run`); `list` prints the names. The states are those of `sim.rs`
//! (`common/states.rs`). Counts do not depend on the machine's load, unlike times.

#[path = "../tests/run_helpers.rs"]
mod helpers;
#[path = "common/states.rs"]
mod states;

use std::hint::black_box;

use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
use imp_runtime::program::{Phase, Program};
use imp_runtime::robot::{self, Chain, Workspace};
use imp_runtime::sim::Simulation;
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::{DMatrix, DVector, Vector3};

/// Calls per measurement: ten passes over the 64 tick states.
const ITERATIONS: usize = 640;

fn controller(program: &Program) -> (Controller, Vec<(f64, f64)>) {
    let options = states::options(program);
    let arm = build_arm(
        &program.robot,
        Scaling::default(),
        0.0,
        options.urdf.as_deref(),
    )
    .unwrap();
    let controller = Controller::new(
        arm.chain,
        program.space,
        arm.base,
        arm.effort,
        &program.endpoint.mass,
        true,
    )
    .unwrap();
    (controller, arm.limits)
}

#[inline(never)]
fn measure_add_chain() -> f64 {
    let mut sum = black_box(0.0f64);
    let step = black_box(1.0e-3);
    for _ in 0..ITERATIONS * 1000 {
        sum += step;
    }
    sum / 1000.0
}

#[inline(never)]
fn measure_matvec(a: &DMatrix<f64>, x: &DVector<f64>, y: &mut DVector<f64>) {
    for _ in 0..ITERATIONS {
        y.gemv(1.0, black_box(a), black_box(x), 0.0);
        black_box(&y);
    }
}

#[inline(never)]
fn measure_bundle(chain: &Chain, ws: &mut Workspace, tick_states: &[states::JointState]) {
    for k in 0..ITERATIONS {
        let (q, qd) = &tick_states[k % states::TICK_STATES];
        robot::tick(chain, ws, black_box(q), black_box(qd)).unwrap();
        robot::friction_torque(chain, ws, qd).unwrap();
    }
}

#[inline(never)]
fn measure_tick(
    controller: &mut Controller,
    fields: &FieldSet,
    tick_states: &[states::JointState],
) {
    for k in 0..ITERATIONS {
        let (q, qd) = &tick_states[k % states::TICK_STATES];
        let input = ControlInput {
            q: black_box(q),
            qd: black_box(qd),
            interface_force: Vector3::new(0.5, -0.2, 0.1),
            phase_time: 0.1,
            invaders: &[],
        };
        black_box(controller.tick(fields, &input).unwrap());
    }
}

/// One whole run (setup included): its count is divided by [`ITERATIONS`] like the
/// others, so `count.sh` prints it per 1/640 of a run; multiply back.
#[inline(never)]
fn measure_run(program: &Program) {
    black_box(imp_runtime::sim::run(program, &Default::default()).unwrap());
}

#[inline(never)]
fn measure_step(sims: &mut [Simulation]) {
    for sim in sims {
        black_box(sim.step().unwrap());
    }
}

fn program(robot: &str) -> Program {
    match robot {
        "planar2" => helpers::planar_ten_program(),
        "panda" => helpers::panda_program(),
        other => panic!("no robot `{other}`"),
    }
}

/// The first phase of `program` with only the primitives `keep` selects.
fn phase_with(program: &Program, keep: impl Fn(usize) -> bool) -> Phase {
    let mut phase = program.phases[0].clone();
    phase.primitives = phase
        .primitives
        .into_iter()
        .enumerate()
        .filter(|(i, _)| keep(*i))
        .map(|(_, p)| p)
        .collect();
    phase
}

fn names() -> Vec<String> {
    let mut names: Vec<String> = ["add_chain_1000", "matvec_7"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    names.push("run_planar2_10s".to_string());
    for robot in ["planar2", "panda"] {
        names.push(format!("bundle_{robot}"));
        names.push(format!("tick_{robot}"));
        names.push(format!("tick_{robot}_observed"));
        names.push(format!("tick_{robot}_no_fields"));
        for p in &program(robot).phases[0].primitives {
            names.push(format!("tick_{robot}_only_{}", p.name));
        }
        names.push(format!("step_{robot}"));
    }
    // The Panda's step with a 6-D task (issue 12).
    names.push("step_panda_pose".to_string());
    names
}

fn main() {
    let name = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .unwrap_or_else(|| "list".to_string());
    if name == "list" {
        for n in names() {
            println!("{n}");
        }
        return;
    }
    match name.as_str() {
        "add_chain_1000" => {
            black_box(measure_add_chain());
        }
        "run_planar2_10s" => measure_run(&helpers::planar_ten_program()),
        "matvec_7" => {
            let a = DMatrix::from_fn(7, 7, |i, j| 1.0 / (1.0 + i as f64 + 2.0 * j as f64));
            let x = DVector::from_fn(7, |i, _| 0.1 * i as f64);
            let mut y = DVector::zeros(7);
            measure_matvec(&a, &x, &mut y);
        }
        _ => {
            let (kind, rest) = name.split_once('_').expect("a measurement name");
            let (robot, variant) = rest.split_once('_').unwrap_or((rest, ""));
            let program = program(robot);
            let tick_states = states::tick_states(&program.world.start_q);
            match kind {
                "bundle" => {
                    let (controller, _) = controller(&program);
                    let chain = controller.chain().clone();
                    let mut ws = Workspace::new(&chain);
                    measure_bundle(&chain, &mut ws, &tick_states);
                }
                "tick" => {
                    let (mut controller, limits) = controller(&program);
                    if variant == "observed" {
                        // The tick as the simulator runs it in an observed phase:
                        // stage 4's passivity observer on, at the program's period,
                        // with the held-period prediction near a singular
                        // configuration (`controller::prediction`).
                        controller.begin_passivity_phase(true, program.world.dt);
                    }
                    let phase = match variant {
                        "" | "observed" => program.phases[0].clone(),
                        "no_fields" => phase_with(&program, |_| false),
                        only => {
                            let wanted = only.strip_prefix("only_").expect("only_NAME");
                            let index = program.phases[0]
                                .primitives
                                .iter()
                                .position(|p| p.name == wanted)
                                .expect("a primitive of the task");
                            phase_with(&program, |i| i == index)
                        }
                    };
                    let fields = FieldSet::new(&phase, &[], &limits).unwrap();
                    measure_tick(&mut controller, &fields, &tick_states);
                }
                "step" => {
                    let program = match variant {
                        "" => program,
                        "pose" => helpers::panda_pose_program(),
                        other => panic!("no step variant `{other}`"),
                    };
                    let templates = states::step_templates(&program);
                    let mut sims: Vec<Simulation> = (0..ITERATIONS)
                        .map(|k| templates[k % states::STEP_TEMPLATES].clone())
                        .collect();
                    measure_step(&mut sims);
                }
                other => panic!("no measurement kind `{other}`"),
            }
        }
    }
}
