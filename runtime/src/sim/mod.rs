//! The simulator: a program's phases run by the controller of eq. (12) on a
//! simulated arm in a simulated world, with a per-phase summary and an optional trace.
//!
//! One control step of `dt` s, at run time t:
//!
//! 1. the world moves its invaders to their positions at t and draws the noise force;
//! 2. the force sensor reads the true interface force on the end-point (below);
//! 3. the supervisor ends the phase if its duration elapsed or its condition holds;
//! 4. the controller ticks (on its own model of the arm) and produces torques;
//! 5. the sample is recorded (summary, trace);
//! 6. the plant advances by `dt` under those torques, held (RK4, [`plant`]).
//!
//! After the last step one more sample records the final state (t = duration)
//! without moving it; a task that ends earlier (`done` or `fail`, by a condition
//! or a duration) likewise records the state it ended in as the trace's last row,
//! a sample of no phase's summary. The energy of a sample is the commanded end-point's and the
//! workpiece's kinetic energy, the kinetic energy the controller's closed loop keeps in
//! joint motion (`TickReport::joint_kinetic_energy`), and the potentials of the fields,
//! walls and joint stops. For a redundant arm the verdict judges that energy less the
//! work the task's priority has done on the joint fields (`TickReport::priority_power`):
//! the end-point's motion drags the null space, and what that stores in a posture
//! valley the actuators supply, not a field. Each phase's verdict tolerance sums, per
//! step, the plant's integration error estimate in joules, built from energy
//! differences only (so independent of where a potential's zero lies), and adds the
//! largest energy the sample-and-hold exchanged with the fields in any one period
//! (`TickReport::hold_exchange`, computed by `controller::hold` for the position,
//! rotational and a redundant arm's joint fields, the computation the passivity
//! observer's allowance reads too): a loop inside `k·dt/2 < b < 2·m/dt` takes that
//! back in the periods after, one outside gains energy swing after swing and shows it
//! as a rise.
//!
//! **The force sensor** sits at the wrist, between the arm and whatever it holds.
//! It reads `F_int = F_walls + F_noise − m_w (a − g)`: the wall contacts and noise
//! that act on the end-point, and the reaction of a grasped workpiece of mass `m_w`
//! accelerating at `a` under gravity `g` (eq. 9: `M_e dV/dt = F_ext + F_int` seen
//! from the other side). The workpiece's `a` is the end-point acceleration over the
//! previous step, a one-step delay that breaks the algebraic loop between the torque
//! and the acceleration it causes. With force sensing on, the commanded end-point then
//! behaves as `(M + m_w) dV/dt = F + F_ext + m_w g` (eq. 10).

mod error;
pub mod plant;
mod summary;
mod supervisor;
mod trace;

pub use error::{RunWarning, RuntimeError, SafeTorque};
pub use plant::Plant;
pub use summary::{
    ContactSummary, ENERGY_FLOOR, GuardSummary, HillSummary, PayloadChange, PayloadSummary,
    PhaseEnd, PhaseSummary, RunSummary, SETTLING_FLOOR, SETTLING_FRACTION, SETTLING_HOLD,
    SPEED_BOUND_SLACK, StopSummary, TaskResult, ValleySummary,
};
pub use supervisor::DistanceFrom;
pub use supervisor::{Observation, Until};
pub use trace::{MAX_TRACE_ROWS, Trace, write_csv_header, write_csv_row};

use nalgebra::Vector3;

use crate::controller::{ControlInput, Controller, FORCE_LIMIT, Fault, StateSlot, TORQUE_LIMIT};
use crate::field::{FieldSet, FieldState, GuardPoint};
use crate::number;
use crate::program::{Program, RobotSpec, Step};
use crate::robot::RobotError;
use crate::world::{Environment, Scaling, build_arm};
use summary::PhaseAccumulator;

/// How to run a program.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Simulated time, s; the program's `world.duration` when `None`.
    pub duration: Option<f64>,
    /// Control step, s; the program's `world.dt` when `None`.
    pub dt: Option<f64>,
    /// Replaces the noise seed of the program.
    pub seed: Option<u64>,
    /// Record a trace.
    pub trace: bool,
    /// Record every `trace_every`-th step (0 and 1: every step).
    pub trace_every: usize,
    /// The URDF text for a URDF robot; read from the program's path when `None`.
    pub urdf: Option<String>,
    /// The most control steps the run may take; [`MAX_STEPS`] when `None`.
    pub max_steps: Option<u64>,
}

/// The most control steps a run takes unless [`RunOptions::max_steps`] raises it
/// (`imp run --max-steps`): 10⁸ steps, 28 hours of simulated time at 1 ms, minutes
/// of computing. A run that needs more (`--dt 1e-300`, `--duration 1e12`) is
/// refused before anything is built (E1005), with the step count it would take.
pub const MAX_STEPS: u64 = 100_000_000;

/// What a run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    pub summary: RunSummary,
    pub trace: Option<Trace>,
}

/// Where a run is, for a progress bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated time so far, s.
    pub t: f64,
    /// Simulated time of the whole run, s.
    pub duration: f64,
    /// Index of the active phase.
    pub phase: usize,
}

/// Runs `program` to the end and returns the summary (and the trace if asked).
///
/// # Errors
///
/// [`RuntimeError`] when the program cannot be set up or the run diverges.
pub fn run(program: &Program, options: &RunOptions) -> Result<RunResult, RuntimeError> {
    run_with_progress(program, options, &mut |_| {})
}

/// As [`run`], calling `progress` about a hundred times along the way and once at the end.
///
/// # Errors
///
/// As [`run`].
pub fn run_with_progress(
    program: &Program,
    options: &RunOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunResult, RuntimeError> {
    run_streaming(program, options, progress, None)
}

/// Where [`run_streaming`] hands each sample: an error stops the run.
pub type RowSink<'a> = dyn FnMut(&[f64]) -> Result<(), RuntimeError> + 'a;

/// As [`run_with_progress`], handing every `trace_every`-th sample to `rows` as it
/// is taken (the columns of [`Trace::columns_for`]), so that a trace of any length
/// is written in constant memory. The result's trace is kept only if `options.trace`.
///
/// # Errors
///
/// As [`run`], and the first error `rows` returns (the run stops there).
pub fn run_streaming(
    program: &Program,
    options: &RunOptions,
    progress: &mut dyn FnMut(Progress),
    mut rows: Option<&mut RowSink<'_>>,
) -> Result<RunResult, RuntimeError> {
    let mut sim = Simulation::new(program, options)?;
    if rows.is_some() {
        sim.take_samples();
    }
    let every = (sim.total_steps / 100).max(1);
    loop {
        // A step that ends the run with an error (a refused number) still took
        // its sample, with the safe torque: it is handed on first.
        let more = sim.step();
        if let (Some(rows), Some(row)) = (rows.as_mut(), sim.last_sample()) {
            rows(row)?;
        }
        if !more? {
            break;
        }
        if sim.step_index % every == 0 {
            progress(sim.progress());
        }
    }
    progress(sim.progress());
    Ok(sim.finish())
}

/// One phase, compiled: its fields and the rule that ends it. The simulator
/// and `imp serve`'s session both step phases by this one rule.
#[derive(Clone, Debug)]
pub(crate) struct PhaseRule {
    pub(crate) name: String,
    pub(crate) fields: FieldSet,
    /// Per primitive name, where it was written: `file:line:column`.
    pub(crate) locations: Vec<(String, String)>,
    pub(crate) duration: Option<f64>,
    pub(crate) until: Option<Until>,
    /// Whether the duration is a timeout (`after`), and where each ending leads
    /// (issue 13 §6), resolved by [`PhaseRule::with_steps`].
    pub(crate) timeout: bool,
    pub(crate) on_condition: Step,
    pub(crate) on_duration: Step,
}

impl PhaseRule {
    /// Builds `phase`'s fields and resolves its condition; a primitive that
    /// cannot be run is an error that names it and where it was written.
    pub(crate) fn new(
        phase: &crate::program::Phase,
        invaders: &[String],
        limits: &[(f64, f64)],
    ) -> Result<Self, RuntimeError> {
        let fields = FieldSet::new(phase, invaders, limits).map_err(|(primitive, e)| {
            let location = phase
                .primitives
                .iter()
                .find(|p| p.name == primitive)
                .map(|p| p.location.clone())
                .unwrap_or_default();
            RuntimeError::Primitive {
                phase: phase.name.clone(),
                primitive,
                message: e.to_string(),
                location: format!("{}:{}:{}", location.file, location.line, location.column),
            }
        })?;
        let until = phase
            .until
            .as_ref()
            .map(|c| Until::new(c, &fields, &phase.name))
            .transpose()?;
        let locations = phase
            .primitives
            .iter()
            .map(|p| {
                let l = &p.location;
                (
                    p.name.clone(),
                    format!("{}:{}:{}", l.file, l.line, l.column),
                )
            })
            .collect();
        Ok(Self {
            name: phase.name.clone(),
            fields,
            locations,
            duration: phase.duration,
            until,
            timeout: phase.timeout,
            on_condition: Step::Done,
            on_duration: Step::Done,
        })
    }

    /// Resolves where phase `index` of `program` goes on each ending (the loader's
    /// validation has checked that every `then` names a phase).
    pub(crate) fn with_steps(mut self, program: &Program, index: usize) -> Self {
        self.on_condition = program.step_after(index, true).unwrap_or(Step::Done);
        self.on_duration = program.step_after(index, false).unwrap_or(Step::Done);
        self
    }

    /// Where the supervisor goes after the phase ended by `end`.
    pub(crate) fn step_after(&self, end: PhaseEnd) -> Step {
        match end {
            PhaseEnd::Condition => self.on_condition,
            _ => self.on_duration,
        }
    }

    /// Readies the phase's condition as the phase begins (dwells start over).
    pub(crate) fn begin(&mut self) {
        if let Some(until) = &mut self.until {
            until.reset();
        }
    }

    /// The run error that reports a controller [`Fault`] found at run (or client)
    /// time `t` s while this phase was active. Allocates (it is the error path).
    pub(crate) fn fault_error(&self, fault: Fault, t: f64) -> RuntimeError {
        let location_of = |name: &str| {
            self.locations
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, l)| l.clone())
                .unwrap_or_default()
        };
        let field = |name: &str, what: String| RuntimeError::UnsafeField {
            t,
            phase: self.name.clone(),
            primitive: name.to_string(),
            what,
            location: location_of(name),
        };
        let quantity = |value: f64, limit: f64, noun: &str, unit: &str| {
            if value.is_finite() {
                format!("a {noun} of {}", error::describe(value, limit, unit))
            } else {
                format!("a {noun} that is {}", error::describe(value, limit, unit))
            }
        };
        match fault {
            Fault::TaskField { index, value } => {
                let name = self.fields.task.get(index).map_or("", |(n, _)| n.as_str());
                field(name, quantity(value, FORCE_LIMIT, "force", "N"))
            }
            Fault::JointField { index, value } => {
                let name = self.fields.joint.get(index).map_or("", |(n, _)| n.as_str());
                field(name, quantity(value, TORQUE_LIMIT, "joint torque", "N·m"))
            }
            Fault::RotationField { index, value } => {
                let name = self
                    .fields
                    .rotation
                    .get(index)
                    .map_or("", |(n, _)| n.as_str());
                field(name, quantity(value, TORQUE_LIMIT, "torque", "N·m"))
            }
            Fault::Torque { joint, value } => RuntimeError::UnsafeTorque {
                t,
                joint: joint + 1,
                what: error::describe(value, TORQUE_LIMIT, "N·m"),
            },
            Fault::State { slot, index, value } => RuntimeError::UnsafeState {
                t,
                slot: slot.name(),
                index,
                what: error::describe(
                    value,
                    slot.limit(),
                    match slot {
                        StateSlot::Q => "rad (or m)",
                        StateSlot::Qd => "rad/s (or m/s)",
                        StateSlot::InterfaceForce => "N",
                        StateSlot::InterfaceTorque => "N·m",
                    },
                ),
            },
        }
    }

    /// Whether the phase ends at a tick observing `obs`. The duration is met half a
    /// step early, so a whole number of steps ends on its step despite rounding; the
    /// condition is read only once the phase has commanded its fields (`entered`).
    pub(crate) fn ends(
        &mut self,
        obs: &Observation<'_>,
        entered: bool,
        dt: f64,
    ) -> Option<PhaseEnd> {
        if self
            .duration
            .is_some_and(|d| obs.phase_time + 0.5 * dt >= d)
        {
            Some(if self.timeout {
                PhaseEnd::Timeout
            } else {
                PhaseEnd::Duration
            })
        } else if entered
            && let Some(until) = &mut self.until
            && until.holds(obs, &self.fields, dt)
        {
            Some(PhaseEnd::Condition)
        } else {
            None
        }
    }
}

/// The task rows of the loop eq. (12) shapes, for the plant's measure of a stop's
/// unsensed work ([`Plant::with_loop`]): per task coordinate, its row of the 6 × n
/// Jacobian, the commanded mass or inertia, and the scale of the coordinates the
/// controller's damping shift is in (1 for the position task, √M for the pose task,
/// `controller::singular`).
fn loop_rows(program: &Program, space: usize, orientation: bool) -> Vec<(usize, f64, f64)> {
    let mass = |i: usize| program.endpoint.mass.get(i).copied().unwrap_or(1.0);
    if !orientation {
        return (0..space).map(|i| (i, mass(i), 1.0)).collect();
    }
    let inertia = program.endpoint.inertia.map_or([f64::NAN; 3], |i| i.axes());
    let angular: &[usize] = if space == 2 { &[2] } else { &[0, 1, 2] };
    (0..space)
        .map(|i| (i, mass(i), mass(i).sqrt()))
        .chain(
            angular
                .iter()
                .map(|a| (3 + a, inertia[*a], inertia[*a].sqrt())),
        )
        .collect()
}

/// A run in progress: step it with [`Simulation::step`], end it with [`Simulation::finish`].
#[derive(Clone, Debug)]
pub struct Simulation {
    space: usize,
    dt: f64,
    duration: f64,
    total_steps: u64,
    step_index: u64,
    controller: Controller,
    plant: Plant,
    env: Environment,
    endpoint_mass: Vector3<f64>,
    phases: Vec<PhaseRule>,
    /// One per phase; phases `0..=phase` have been entered.
    accumulators: Vec<PhaseAccumulator>,
    /// Per phase, per valley of its fields: whether it is a press's (left
    /// out of the valley summaries).
    press_valleys: Vec<Vec<bool>>,
    phase: usize,
    phase_start: f64,
    invaders: Vec<Vector3<f64>>,
    /// The real end-point state at the current step.
    x: Vector3<f64>,
    v: Vector3<f64>,
    /// The real end-point's orientation (world ← end-point) and angular velocity
    /// (rad/s, world axes) at the current step; read when the program has
    /// orientation (`rotation`).
    orientation: nalgebra::UnitQuaternion<f64>,
    omega: Vector3<f64>,
    rotation: bool,
    /// End-point acceleration over the previous step, m/s².
    acceleration: Vector3<f64>,
    interface_force: Vector3<f64>,
    /// The commanded field force of the last sample, and the plant's integration
    /// error estimate of the step since, J.
    last_force: Vector3<f64>,
    pending_error: f64,
    /// The work the task's priority did on the joint fields so far, J, and its power
    /// at the last sample, W.
    priority_work: f64,
    last_priority_power: f64,
    /// The joints with a range (indices), the unsensed work their stops did over the
    /// last plant step (per joint, J, pending for the next sample's phase) and so far.
    ranged: Vec<usize>,
    pending_stop_work: Vec<f64>,
    stop_work: f64,
    trace: Option<Trace>,
    trace_every: u64,
    /// Whether samples are taken (for the trace or a stream), into `sample`.
    sampling: bool,
    sample: Vec<f64>,
    /// Whether the last step took a sample.
    sampled: bool,
    task: String,
    done: bool,
    /// How the task has ended so far (issue 13 §6).
    result: TaskResult,
    payload: PayloadState,
}

/// How far from the workpiece the end-point may be when a phase grasps it, m.
pub const GRASP_REACH: f64 = 5e-3;

/// The workpiece of a program that grasps or releases it (issue 13 §5).
#[derive(Clone, Debug)]
struct PayloadState {
    /// The plant's chain with the other payload (with the workpiece while the
    /// plant is bare, bare while it holds it); `None` without grasps or releases.
    spare_chain: Option<crate::robot::Chain>,
    workpiece: String,
    /// kg.
    mass: f64,
    /// Where it sits while not held, m.
    at: Vector3<f64>,
    /// Per phase: `Some(true)` a grasp as it begins, `Some(false)` a release.
    events: Vec<Option<bool>>,
    /// Per phase, where it was written: `file:line:column`.
    locations: Vec<String>,
    /// Per phase, the summary record of its change, taken when it is made.
    changes: Vec<Option<PayloadChange>>,
    /// Whether the phase just entered still has its change to make.
    pending: bool,
    /// Whether the trace has a `payload` column.
    column: bool,
}

impl Simulation {
    /// Sets a run up: the plant, the controller's model (with the program's model
    /// error), the world, and every phase's fields.
    ///
    /// # Errors
    ///
    /// [`RuntimeError`] codes E1001–E1005.
    pub fn new(program: &Program, options: &RunOptions) -> Result<Self, RuntimeError> {
        let world = &program.world;
        let dt = options.dt.unwrap_or(world.dt);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RuntimeError::Options {
                message: format!("time step {}", number::quantity(dt, "s")),
            });
        }
        let mut duration = options.duration.unwrap_or(world.duration);
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(RuntimeError::Options {
                message: format!("duration {}", number::quantity(duration, "s")),
            });
        }
        if duration == 0.0 && options.duration.is_none() {
            // No world duration: the phases' own durations, else ten seconds.
            let total: Option<f64> = program.phases.iter().map(|p| p.duration).sum();
            duration = total.unwrap_or(10.0);
        }
        // The step count, before anything is built: a run too long to finish is
        // refused now rather than hanging (or allocating its trace).
        let steps = (duration / dt).round();
        let max_steps = options.max_steps.unwrap_or(MAX_STEPS);
        // NaN cannot occur (both are finite, dt > 0); infinity is over any cap.
        if steps.is_nan() || steps > max_steps as f64 {
            return Err(RuntimeError::Options {
                message: format!(
                    "{} at dt = {} is {} steps, more than the cap of {} steps (raise it with `--max-steps`)",
                    number::quantity(duration, "s"),
                    number::quantity(dt, "s"),
                    if steps.is_finite() {
                        number::number(steps)
                    } else {
                        "over 1e308".to_string()
                    },
                    number::number(max_steps as f64)
                ),
            });
        }
        let space = program.space;
        let (robot_name, gravity) = match &program.robot {
            RobotSpec::Planar { name, gravity, .. }
            | RobotSpec::Spherical { name, gravity, .. }
            | RobotSpec::Urdf { name, gravity, .. } => (name.clone(), Vector3::from(*gravity)),
        };
        let robot_error = |e: RobotError| RuntimeError::Robot {
            robot: robot_name.clone(),
            message: e.to_string(),
        };
        let urdf_text = match (&program.robot, &options.urdf) {
            (_, Some(text)) => Some(text.clone()),
            (RobotSpec::Urdf { path, .. }, None) => Some(std::fs::read_to_string(path).map_err(
                |e| RuntimeError::Robot {
                    robot: robot_name.clone(),
                    message: format!("cannot read `{path}`: {e}"),
                },
            )?),
            _ => None,
        };
        // The payload of each phase (issue 13 §5). A program that grasps or releases
        // builds the plant bare, sizes its sub-steps and stops for the lighter arm,
        // and keeps the other payload's chain to swap in; one that does not carries
        // its workpiece, if any, from start to end.
        let payloads = program.payloads();
        let changes = program.has_payload_changes();
        let workpiece = world.workpiece.as_ref().map_or(0.0, |w| w.mass);
        let held_at_start = program.held_at_start();
        let plant_arm = build_arm(
            &program.robot,
            Scaling::default(),
            if changes { 0.0 } else { workpiece },
            urdf_text.as_deref(),
        )
        .map_err(robot_error)?;
        let mut spare_chain = if changes {
            Some(crate::world::with_tip_mass(&plant_arm.chain, workpiece).map_err(robot_error)?)
        } else {
            None
        };
        crate::world::preflight::check_model_error(&world.model_error)?;
        crate::world::preflight::check_controller(program, dt)?;
        let model_arm = build_arm(
            &program.robot,
            Scaling::from(&world.model_error),
            0.0,
            urdf_text.as_deref(),
        )
        .map_err(robot_error)?;
        let n = plant_arm.chain.n_joints();
        if world.start_q.len() != n || world.start_qd.len() != n {
            return Err(RuntimeError::Mismatch {
                message: format!(
                    "the robot has {n} joints but the start state has {} positions and {} velocities",
                    world.start_q.len(),
                    world.start_qd.len()
                ),
            });
        }
        // When the model is the real arm, the controller runs on a clone of the plant's
        // chain, so that the two can share robot results at one state (each step's
        // plant dynamics at the state the controller just ticked at, each tick's
        // kinematics at the state the plant just reached): bit-identical, computed once.
        let model_chain = if model_arm.chain.same_model(&plant_arm.chain) {
            plant_arm.chain.clone()
        } else {
            model_arm.chain
        };
        let mut controller = Controller::new(
            model_chain,
            space,
            model_arm.base,
            model_arm.effort.clone(),
            &program.endpoint.mass,
            world.force_sensing,
        )
        .and_then(|c| c.for_program(program))
        .and_then(|c| c.with_guards(program.guards.iter().map(GuardPoint::new).collect()))
        .map_err(|e| RuntimeError::Mismatch {
            message: e.to_string(),
        })?;
        let mut plant = Plant::new(
            plant_arm.chain,
            plant_arm.base,
            space,
            &world.start_q,
            &world.start_qd,
        )
        .with_limits(&plant_arm.limits)
        .with_loop(&loop_rows(
            program,
            space,
            controller.controls_orientation(),
        ));
        let ranged: Vec<usize> = plant_arm
            .limits
            .iter()
            .enumerate()
            .filter(|(_, (lower, upper))| lower.is_finite() || upper.is_finite())
            .map(|(j, _)| j)
            .collect();
        // A planar arm's joints go by their links' names, as the compiler's
        // diagnostics name them; the others by the chain's joints.
        let joint_names: Vec<String> = match &program.robot {
            RobotSpec::Planar { links, .. } => links.iter().map(|l| l.name.clone()).collect(),
            _ => plant.chain().joint_names().map(str::to_string).collect(),
        };
        let mut env = Environment::new(world, dt, space, gravity, options.seed);
        env.workpiece_mass = if held_at_start { workpiece } else { 0.0 };
        plant
            .choose_substeps(dt, env.max_wall_stiffness())
            .map_err(robot_error)?;
        if held_at_start && let Some(loaded) = spare_chain.as_mut() {
            // Held from the start: the arm begins with it, no impact.
            plant.change_payload(loaded, false).map_err(robot_error)?;
        }
        if plant.substeps_needed() > plant::MAX_SUBSTEPS as f64 {
            let stiffest = env
                .walls
                .iter()
                .max_by(|a, b| a.stiffness.total_cmp(&b.stiffness));
            return Err(RuntimeError::WallTooStiff {
                kind: stiffest.map_or("wall", |w| w.kind),
                wall: stiffest.map_or_else(String::new, |w| w.name.clone()),
                stiffness: env.max_wall_stiffness(),
                dt,
                needed: plant.substeps_needed(),
                max: plant::MAX_SUBSTEPS,
            });
        }

        // Every phase's fields, conditions and summary slots, before anything moves.
        let invader_names: Vec<String> = world.invaders.iter().map(|i| i.name.clone()).collect();
        let mut phases = Vec::with_capacity(program.phases.len());
        let mut accumulators = Vec::with_capacity(program.phases.len());
        let mut press_valleys = Vec::with_capacity(program.phases.len());
        for (index, (phase, payload)) in program.phases.iter().zip(&payloads).enumerate() {
            let rule = PhaseRule::new(phase, &invader_names, &plant_arm.limits)?
                .with_steps(program, index);
            let fields = &rule.fields;
            // Its fields' and the world's (noise, model error, the workpiece's weight):
            // the one rule `imp serve` observes by too.
            let active_sources =
                crate::controller::passivity::active_sources(program, fields, *payload);
            let speed_bound = program
                .certificates
                .speed_bounds
                .iter()
                .find(|b| b.phase == phase.name)
                .and_then(|b| b.speed);
            // A press's valley never reaches its target, which lies behind
            // the surface by design: its contact force is summarised instead.
            let presses: Vec<bool> = fields
                .valleys()
                .map(|(name, _)| program.presses.iter().any(|p| p.primitive == name))
                .collect();
            let summary = PhaseSummary {
                name: phase.name.clone(),
                start: 0.0,
                end: 0.0,
                ended_by: PhaseEnd::RunEnd,
                next: None,
                samples: 0,
                valleys: fields
                    .valleys()
                    .zip(&presses)
                    .filter(|(_, press)| !**press)
                    .map(|((name, _), _)| ValleySummary {
                        name: name.to_string(),
                        initial_error: 0.0,
                        final_error: 0.0,
                        settling_band: 0.0,
                        settling_time: None,
                    })
                    .collect(),
                orientation_valleys: fields
                    .orientation_valleys()
                    .map(|(name, _)| ValleySummary {
                        name: name.to_string(),
                        initial_error: 0.0,
                        final_error: 0.0,
                        settling_band: 0.0,
                        settling_time: None,
                    })
                    .collect(),
                peak_interface_force: 0.0,
                peak_speed: 0.0,
                speed_bound,
                speed_bound_exceeded: false,
                hills: fields
                    .hills()
                    .map(|(name, h)| HillSummary {
                        name: name.to_string(),
                        min_clearance: f64::INFINITY,
                        radius: h.radius,
                    })
                    .collect(),
                guards: program
                    .guards
                    .iter()
                    .map(|g| GuardSummary {
                        name: g.name.clone(),
                        min_clearance: f64::INFINITY,
                    })
                    .collect(),
                energy_rise: 0.0,
                energy_peak: f64::NEG_INFINITY,
                energy_tolerance: 0.0,
                active_sources,
                energy_never_rose: None,
                saturated_ticks: 0,
                damped_ticks: 0,
                passivity_ticks: 0,
                passivity_excess: 0.0,
                // The presses active in the phase (issue 13 §2).
                stops: ranged
                    .iter()
                    .map(|j| StopSummary {
                        joint: joint_names.get(*j).cloned().unwrap_or_default(),
                        work: 0.0,
                        touched: false,
                    })
                    .collect(),
                contacts: program
                    .presses
                    .iter()
                    .filter(|p| phase.primitives.iter().any(|q| q.name == p.primitive))
                    .map(|p| {
                        let d = |i: usize| p.direction.get(i).copied().unwrap_or(0.0);
                        ContactSummary::new(&p.primitive, p.force, [d(0), d(1), d(2)])
                    })
                    .collect(),
                payload: changes.then_some(PayloadSummary {
                    held: *payload,
                    change: None,
                }),
            };
            // Where each ending leads, named before the run (the step allocates nothing).
            // The next phase in order (or the end after the last) is no news and
            // is not named.
            let last = index + 1 == program.phases.len();
            let name_of = |step: Step| match step {
                Step::Phase(i) if i == index + 1 => String::new(),
                Step::Phase(i) => program.phases[i].name.clone(),
                Step::Done if last => String::new(),
                Step::Done => "done".to_string(),
                Step::Fail => "fail".to_string(),
            };
            let mut accumulator = PhaseAccumulator::new(summary);
            accumulator.next_names = [name_of(rule.on_condition), name_of(rule.on_duration)];
            accumulator.visited = index == 0;
            accumulators.push(accumulator);
            press_valleys.push(presses);
            phases.push(rule);
        }

        let total_steps = steps as u64;
        // A trace kept in memory holds at most MAX_TRACE_ROWS rows: a longer run
        // keeps every k-th step (a stream takes every row in constant memory).
        let mut trace_every = options.trace_every.max(1) as u64;
        if options.trace {
            trace_every = trace_every.max(total_steps.div_ceil(MAX_TRACE_ROWS as u64));
        }
        let columns = Trace::columns_of(program);
        let sample = Vec::with_capacity(columns.len());
        let trace = options
            .trace
            .then(|| Trace::with_columns(columns, (total_steps / trace_every + 1) as usize));
        let (x, v) = plant.end_point().map_err(robot_error)?;
        let (orientation, omega) = plant.end_point_rotation();
        let mut invaders = vec![Vector3::zeros(); env.invaders.len()];
        env.invader_positions(0.0, &mut invaders);
        if let (Some(first), Some(spec)) = (phases.first(), program.phases.first()) {
            crate::world::preflight::check_start(&env, x, &spec.name, &first.fields, &invaders)?;
        }
        // The passivity observer watches the phases the verdict judges (no active source).
        if let Some(first) = accumulators.first() {
            controller.begin_passivity_phase(first.summary.active_sources.is_empty(), dt);
        }
        Ok(Self {
            space,
            dt,
            duration,
            total_steps,
            step_index: 0,
            controller,
            plant,
            env,
            endpoint_mass: Vector3::from_fn(|i, _| {
                program.endpoint.mass.get(i).copied().unwrap_or(0.0)
            }),
            phases,
            accumulators,
            press_valleys,
            phase: 0,
            phase_start: 0.0,
            invaders,
            x,
            v,
            orientation,
            omega,
            rotation: program.has_orientation(),
            acceleration: Vector3::zeros(),
            interface_force: Vector3::zeros(),
            last_force: Vector3::zeros(),
            pending_error: 0.0,
            priority_work: 0.0,
            last_priority_power: 0.0,
            pending_stop_work: vec![0.0; n],
            ranged,
            stop_work: 0.0,
            trace,
            trace_every,
            sampling: options.trace,
            sample,
            sampled: false,
            task: program.task.clone(),
            done: false,
            result: TaskResult::Unfinished,
            payload: PayloadState {
                spare_chain,
                workpiece: world
                    .workpiece
                    .as_ref()
                    .map_or_else(String::new, |w| w.name.clone()),
                mass: workpiece,
                at: world
                    .workpiece
                    .as_ref()
                    .and_then(|w| w.at.as_ref())
                    .map_or_else(Vector3::zeros, |at| {
                        Vector3::from_fn(|i, _| at.get(i).copied().unwrap_or(0.0))
                    }),
                events: program
                    .phases
                    .iter()
                    .map(|p| match (&p.grasp, &p.release) {
                        (Some(_), _) => Some(true),
                        (None, Some(_)) => Some(false),
                        (None, None) => None,
                    })
                    .collect(),
                locations: program
                    .phases
                    .iter()
                    .map(|p| {
                        let l = &p.location;
                        format!("{}:{}:{}", l.file, l.line, l.column)
                    })
                    .collect(),
                changes: program
                    .phases
                    .iter()
                    .map(|p| {
                        let (kind, name) = match (&p.grasp, &p.release) {
                            (Some(name), _) => ("grasp", name),
                            (None, Some(name)) => ("release", name),
                            (None, None) => return None,
                        };
                        Some(PayloadChange {
                            kind: kind.to_string(),
                            workpiece: name.clone(),
                            t: 0.0,
                            speed: 0.0,
                            energy_lost: 0.0,
                        })
                    })
                    .collect(),
                pending: changes,
                column: changes,
            },
        })
    }

    /// Applies the grasp or release of the phase just entered at run time `t`
    /// (issue 13 §5): checks that a grasp's end-point is at the workpiece
    /// ([`GRASP_REACH`], else E1050), changes the plant's payload (an inelastic
    /// capture, [`Plant::change_payload`]), the force sensor's and the energy's
    /// workpiece mass, and records the change in the phase's summary. Allocates
    /// only on the error path. Returns whether the payload changed.
    fn change_payload(&mut self, t: f64) -> Result<bool, RuntimeError> {
        let Some(grasp) = self.payload.events.get(self.phase).copied().flatten() else {
            return Ok(false);
        };
        let Some(chain) = self.payload.spare_chain.as_mut() else {
            return Ok(false);
        };
        let model_error = |e: RobotError| RuntimeError::Model {
            t,
            message: e.to_string(),
        };
        let speed = self.v.norm();
        if grasp {
            let distance = (self.x - self.payload.at).norm();
            if distance > GRASP_REACH {
                self.closing_summary(PhaseEnd::RunEnd);
                self.done = true;
                return Err(RuntimeError::GraspMissed {
                    phase: self.phases[self.phase].name.clone(),
                    workpiece: self.payload.workpiece.clone(),
                    t,
                    distance_mm: distance * 1e3,
                    reach_mm: GRASP_REACH * 1e3,
                    location: self.payload.locations[self.phase].clone(),
                });
            }
        }
        let lost = self
            .plant
            .change_payload(chain, grasp)
            .map_err(model_error)?;
        self.env.workpiece_mass = if grasp { self.payload.mass } else { 0.0 };
        if !grasp {
            // Released: it stays where the end-point leaves it.
            self.payload.at = self.x;
        }
        let (x, v) = self.plant.end_point().map_err(model_error)?;
        self.x = x;
        self.v = v;
        // The change's record was made before the run: filling it in allocates nothing.
        if let Some(summary) = &mut self.accumulators[self.phase].summary.payload {
            summary.change = self
                .payload
                .changes
                .get_mut(self.phase)
                .and_then(Option::take)
                .map(|change| PayloadChange {
                    t,
                    speed,
                    energy_lost: lost,
                    ..change
                });
        }
        Ok(true)
    }

    /// Run time now, s.
    pub fn time(&self) -> f64 {
        self.step_index as f64 * self.dt
    }

    /// The controller (its model, torques and saturation counts).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The plant (the real arm's state).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The real end-point position (m) and velocity (m/s) now.
    pub fn end_point(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.x, self.v)
    }

    /// The interface force the sensor read at the last step, N.
    pub fn interface_force(&self) -> Vector3<f64> {
        self.interface_force
    }

    /// The sample the last [`Simulation::step`] took for the trace (columns of
    /// [`Trace::columns_for`]), if it took one.
    pub fn last_sample(&self) -> Option<&[f64]> {
        self.sampled.then_some(self.sample.as_slice())
    }

    /// Takes a sample every `trace_every`-th step from now on, for
    /// [`Simulation::last_sample`], with or without a trace kept in memory.
    pub fn take_samples(&mut self) {
        self.sampling = true;
    }

    /// Where the run is.
    pub fn progress(&self) -> Progress {
        Progress {
            t: self.time(),
            duration: self.duration,
            phase: self.phase,
        }
    }

    fn closing_summary(&mut self, ended_by: PhaseEnd) {
        let t = self.time();
        self.accumulators[self.phase].close(t, ended_by, self.dt);
    }

    /// Advances the run by one control step. Returns `false` once the run is over
    /// (the duration elapsed or the last phase ended). Allocates nothing.
    ///
    /// # Errors
    ///
    /// [`RuntimeError::Model`] when a robot algorithm fails,
    /// [`RuntimeError::Diverged`] when the state stops being finite, and
    /// [`RuntimeError::UnsafeField`], [`RuntimeError::UnsafeTorque`] or
    /// [`RuntimeError::UnsafeState`] (E1009–E1011) when the controller refused a
    /// number and commanded its safe torque: the run ends there, and
    /// [`Simulation::finish`] still gives the summary and trace up to that step.
    pub fn step(&mut self) -> Result<bool, RuntimeError> {
        self.sampled = false;
        if self.done {
            return Ok(false);
        }
        let t = self.time();
        // The last call samples the final state (t = duration) without moving it.
        let last = self.step_index >= self.total_steps;
        let model_error = |e: RobotError| RuntimeError::Model {
            t,
            message: e.to_string(),
        };

        // 1. The world at t.
        self.env.invader_positions(t, &mut self.invaders);
        let (noise, noise_torque) = self.env.noise.as_mut().map_or_else(
            || (Vector3::zeros(), Vector3::zeros()),
            |n| n.sample_wrench(),
        );

        // 2. The force sensor.
        let mut walls = self.env.wall_force(&self.x, &self.v);
        let workpiece = -(self.acceleration - self.env.gravity) * self.env.workpiece_mass;
        let mut interface_force = walls + noise;
        if self.env.workpiece_mass > 0.0 {
            interface_force += workpiece;
        }
        for i in self.space..3 {
            interface_force[i] = 0.0;
        }
        self.interface_force = interface_force;

        // 3. The supervisor (not at the final sample, which closes the run).
        let phase_time = t - self.phase_start;
        let ended = if last {
            None
        } else {
            self.phases[self.phase].ends(
                &Observation {
                    phase_time,
                    x: self.x,
                    v: self.v,
                    interface_force,
                    invaders: &self.invaders,
                },
                self.accumulators[self.phase].entered,
                self.dt,
            )
        };
        // Whether the task ended at this tick (`done` or `fail`): the state it
        // ended in is still sampled, as the last row of the trace (issue 11 §7),
        // but belongs to no phase's summary any more and moves nothing.
        let mut finishing = false;
        if let Some(end) = ended {
            // The state that ends a phase belongs to it: a phase that ends
            // when `force > 5 N` saw that force.
            if end == PhaseEnd::Condition {
                let closing = &mut self.accumulators[self.phase].summary;
                closing.peak_interface_force =
                    closing.peak_interface_force.max(interface_force.norm());
                closing.peak_speed = closing.peak_speed.max(self.v.norm());
                for contact in &mut closing.contacts {
                    contact.record([walls[0], walls[1], walls[2]]);
                }
            }
            self.closing_summary(end);
            // Where the supervisor goes (issue 13 §6): the phase's outcome for
            // this ending, else the next phase in order, else the end.
            let next = self.phases[self.phase].step_after(end);
            self.accumulators[self.phase].record_next(end);
            if let Step::Phase(next) = next {
                self.phase = next;
                self.phase_start = t;
                self.phases[next].begin();
                self.accumulators[next].visited = true;
                self.controller.begin_passivity_phase(
                    self.accumulators[next].summary.active_sources.is_empty(),
                    self.dt,
                );
                self.accumulators[next].summary.start = t;
                self.payload.pending = true;
            } else {
                self.result = if next == Step::Fail {
                    TaskResult::Failed
                } else {
                    TaskResult::Done
                };
                finishing = true;
            }
        }
        // A grasp or release happens as its phase begins, before the controller
        // commands the phase's fields (the first phase's at the first step).
        if self.payload.pending && !last && !finishing {
            self.payload.pending = false;
            if self.change_payload(t)? {
                // The sensor reads the new payload at the new velocity.
                walls = self.env.wall_force(&self.x, &self.v);
                let mut force = walls + noise;
                if self.env.workpiece_mass > 0.0 {
                    force -= (self.acceleration - self.env.gravity) * self.env.workpiece_mass;
                }
                for i in self.space..3 {
                    force[i] = 0.0;
                }
                self.interface_force = force;
                interface_force = force;
            }
        }
        let phase_time = t - self.phase_start;
        let fields = &self.phases[self.phase].fields;

        // 4. The controller, whose passivity observer allows for the plant's
        // integration error estimate of the phase so far (the verdict's own).
        let pending = if self.step_index == 0 {
            0.0
        } else {
            self.pending_error
        };
        self.controller
            .allow_passivity_error(self.accumulators[self.phase].energy_error + pending);
        // The noise torque is the one interface torque (read with force sensing).
        self.controller.sense_interface_torque(noise_torque);
        let report = *self
            .controller
            .tick(
                fields,
                &ControlInput {
                    q: &self.plant.q,
                    qd: &self.plant.qd,
                    interface_force,
                    phase_time,
                    invaders: &self.invaders,
                },
            )
            .map_err(model_error)?;

        // 5. The sample: energy of the commanded impedance on the controller's
        // estimate of the end-point (with the kinetic energy its closed loop keeps in
        // joint motion: null space, singular regularisation), the workpiece's kinetic
        // energy, and the energy stored in wall contacts and joint stops.
        let kinetic = 0.5 * report.v.dot(&report.v.component_mul(&self.endpoint_mass))
            + report.joint_kinetic_energy
            + report.rotational_kinetic_energy
            + 0.5 * self.env.workpiece_mass * self.v.norm_squared();
        let energy = kinetic
            + report.field_potential
            + self.env.wall_potential(&self.x)
            + self.plant.stop_potential();
        // The energy error of the last step: the plant's integration estimate
        // (pending since the plant step).
        let step_error = if self.step_index == 0 {
            0.0
        } else {
            self.pending_error
        };
        // What the last held period exchanged with the fields (`controller::hold`: the
        // one computation the passivity observer's allowance reads too): the verdict
        // tolerates the largest single period's. At a phase switch the controller
        // began the new phase's hold afresh, so the switch, a change of fields and no
        // hold, exchanges nothing.
        let hold = report.hold_exchange;
        self.last_force = report.field_force;
        let state = FieldState {
            phase_time,
            x: self.x,
            v: self.v,
            invaders: &self.invaders,
        };
        // The verdict judges the energy less the work the task's priority did on a
        // redundant arm's joint fields (`TickReport::priority_power`, trapezoid rule):
        // energy the actuators supply, not a field.
        if self.step_index > 0 {
            self.priority_work +=
                0.5 * (self.last_priority_power + report.priority_power) * self.dt;
        }
        self.last_priority_power = report.priority_power;
        // And less the work the joint stops did on the loop through the port the
        // controller does not sense (`plant`, "the stop's unsensed work"): energy the
        // stops supply, named in the summary (W0560).
        let judged = energy - self.priority_work - self.stop_work;
        // The phase's summary takes the sample, unless the task ended at this
        // tick and closed it.
        if !finishing {
            let accumulator = &mut self.accumulators[self.phase];
            if step_error.is_finite() {
                accumulator.energy_error += step_error;
            }
            if hold.is_finite() {
                accumulator.hold_peak = accumulator.hold_peak.max(hold);
            }
            accumulator.record_stops(&self.ranged, &self.pending_stop_work);
            accumulator.record(
                t,
                fields
                    .valleys()
                    .zip(&self.press_valleys[self.phase])
                    .filter(|(_, press)| !**press)
                    .map(|((_, v), _)| (self.x - v.target_at(phase_time).0).norm())
                    .chain(
                        fields
                            .orientation_valleys()
                            .map(|(_, v)| v.angle_at(&self.orientation, phase_time)),
                    ),
                fields.hills().map(|(_, h)| h.distance(&state).0),
                interface_force.norm(),
                self.v.norm(),
                judged,
            );
            let (guards, centres) = self.controller.guards();
            accumulator.record_guards(guards.iter().zip(centres).map(|(guard, centre)| {
                let at = FieldState {
                    x: *centre,
                    ..state
                };
                fields
                    .hills()
                    .map(|(_, h)| guard.clearance(h, &at))
                    .fold(f64::INFINITY, f64::min)
            }));
            for contact in &mut accumulator.summary.contacts {
                contact.record([walls[0], walls[1], walls[2]]);
            }
            if report.saturated {
                accumulator.summary.saturated_ticks += 1;
            }
            if report.damping_shift > 0.0 || report.added_inertia > 0.0 {
                accumulator.summary.damped_ticks += 1;
            }
            if report.passivity_damping > 0.0 {
                accumulator.summary.passivity_ticks += 1;
                accumulator.summary.passivity_excess = accumulator
                    .summary
                    .passivity_excess
                    .max(report.passivity_excess);
            }
        }
        self.sampled = self.sampling
            && (last || finishing || self.step_index.is_multiple_of(self.trace_every));
        if self.sampled {
            let s = self.space;
            let torque = self.controller.torque();
            self.sample.clear();
            self.sample.extend(
                std::iter::once(t)
                    .chain(self.x.iter().take(s).copied())
                    .chain(self.v.iter().take(s).copied())
                    .chain(interface_force.iter().take(s).copied())
                    .chain(report.field_force.iter().take(s).copied())
                    .chain(std::iter::once(energy))
                    .chain(self.plant.q.iter().copied())
                    .chain(self.plant.qd.iter().copied())
                    .chain(torque.iter().copied()),
            );
            if self.rotation {
                let o = self.orientation.quaternion();
                let sign = if o.w < 0.0 { -1.0 } else { 1.0 };
                if s == 2 {
                    // The end angle φ about z, in [−π, π].
                    self.sample.push(2.0 * (sign * o.k).atan2(sign * o.w));
                    self.sample.push(self.omega.z);
                    self.sample.push(report.field_torque.z);
                    self.sample.push(noise_torque.z);
                } else {
                    self.sample
                        .extend([o.w, o.i, o.j, o.k].iter().map(|c| sign * c));
                    self.sample.extend(self.omega.iter().copied());
                    self.sample.extend(report.field_torque.iter().copied());
                    // The interface torque: the world's noise torque (trace.rs).
                    self.sample.extend(noise_torque.iter().copied());
                }
            }
            if self.payload.column {
                self.sample.push(self.env.workpiece_mass);
            }
            if let Some(trace) = &mut self.trace {
                trace.push(&self.sample);
            }
        }

        // A refused number ends the run, with the safe torque in the last sample.
        if let Some(fault) = report.fault {
            if !finishing {
                self.closing_summary(PhaseEnd::RunEnd);
            }
            self.done = true;
            return Err(self.phases[self.phase].fault_error(fault, t));
        }
        if last || finishing {
            if !finishing {
                self.closing_summary(PhaseEnd::RunEnd);
            }
            self.done = true;
            return Ok(false);
        }

        // 6. The plant, from the controller's results when it is the same arm.
        self.plant.copy_results_from(self.controller.workspace());
        let torque = self.controller.torque();
        self.plant.external_torque = noise_torque;
        self.plant.set_loop(
            report.added_inertia,
            report.damping_shift,
            self.env.workpiece_mass,
        );
        self.plant
            .step(self.dt, torque, &self.env, noise)
            .map_err(model_error)?;
        self.step_index += 1;
        self.pending_stop_work
            .copy_from_slice(self.plant.stop_work());
        self.stop_work += self
            .pending_stop_work
            .iter()
            .filter(|w| w.is_finite())
            .sum::<f64>();
        let t_next = self.time();
        if !self
            .plant
            .q
            .iter()
            .chain(self.plant.qd.iter())
            .all(|v| v.is_finite())
        {
            return Err(RuntimeError::Diverged {
                t: t_next,
                message: "the joint state is not finite".to_string(),
            });
        }
        let (x, v) = self.plant.end_point().map_err(|e| RuntimeError::Model {
            t: t_next,
            message: e.to_string(),
        })?;
        // The integration error estimate in joules, to first order: the sensitivity
        // of the energy to the end-point state, the commanded force F (−∂U/∂x) and
        // the momenta (∂T/∂v), times the estimated error of position and velocity.
        let (dx, dv) = self
            .plant
            .error_estimate()
            .map_err(|e| RuntimeError::Model {
                t: t_next,
                message: e.to_string(),
            })?;
        let momentum = v.component_mul(&self.endpoint_mass) + v * self.env.workpiece_mass;
        let walls = self.env.wall_force(&x, &v);
        self.pending_error = (self.last_force + walls).dot(&dx).abs() + momentum.dot(&dv).abs();
        self.controller.copy_results_from(self.plant.workspace());
        self.acceleration = (v - self.v) / self.dt;
        self.x = x;
        self.v = v;
        if self.rotation {
            (self.orientation, self.omega) = self.plant.end_point_rotation();
        }
        Ok(true)
    }

    /// Ends the run (closing the active phase if the run was cut short) and returns
    /// the summary and trace.
    pub fn finish(mut self) -> RunResult {
        if !self.done {
            self.closing_summary(PhaseEnd::RunEnd);
        }
        // The phases the run never reached are listed too, as not entered.
        let end = self.time();
        for later in self.accumulators.iter_mut().filter(|a| !a.visited) {
            later.never_entered(end, self.dt);
        }
        RunResult {
            summary: RunSummary {
                task: self.task,
                duration: self.step_index as f64 * self.dt,
                dt: self.dt,
                substeps: self.plant.substeps(),
                steps: self.step_index,
                result: self.result,
                saturated_ticks: self.controller.saturation_count().to_vec(),
                phases: self.accumulators.into_iter().map(|a| a.summary).collect(),
            },
            trace: self.trace,
        }
    }
}
