//! A controller session: a program's controller (eq. 12), fields and supervisor,
//! ticked with states measured on a plant that imp did not write.
//!
//! [`Simulation`](crate::sim::Simulation) owns a plant and a world; a [`Session`]
//! owns neither. Each [`Session::tick`] takes the measured joint state (and,
//! optionally, the measured interface force; with orientation commanded and force
//! sensing on, [`Session::tick_with_interface_torque`] also the measured interface
//! torque) at the client's time `t` and returns the joint torques to apply until the
//! next tick, with what the controller saw: the end-point's position, orientation and
//! commanded wrench, and each orientation valley's angle error.
//! The session knows nothing of any wire format: `imp serve` speaks JSON lines on
//! top of it.
//!
//! One tick, at client time t, follows [`Simulation::step`](crate::sim::Simulation::step)
//! without the plant:
//!
//! 1. the measured state is checked (lengths, finiteness, time order); a state
//!    that fails changes nothing and the last good torque stays valid;
//! 2. the invaders move to their positions at `t − t₀` (t₀: the first tick's time);
//! 3. the controller's kinematics stage gives the end-point position and velocity
//!    on the controller's model (the received state is all there is to observe);
//! 4. the supervisor ends the phase if its duration elapsed or its condition holds,
//!    by the very rule the simulator uses (`sim::PhaseRule`);
//! 5. the remaining stages of the controller (fields, eq. 12, the passivity observer
//!    and controller of `controller::passivity`, saturation) give the torque.
//!
//! The controller is the simulator's, built and driven the same way: each phase's
//! passivity observation begins with the phase, at the session's `dt` (which also gives
//! the singular regularisation its held rates), and the phases observed are exactly
//! those `imp run` observes, by the one rule `passivity::active_sources`: no active
//! field, and no active source in the world the program describes (noise, a model
//! error, a held workpiece's weight). A served world is the client's; a program that
//! names such a source says its world has one, and the verdict of `imp run` would not
//! judge the phase either.
//!
//! **The observer's allowance.** The observer of `controller::passivity` tolerates
//! `E_k − E_min ≤ A_k`, `A_k` = the largest hold exchange of the phase + the
//! measurement's error allowance + the floor (1 nJ). Of these the session computes the
//! first and the last on its model. The second is the error with which the storage `E`
//! is known: `E_k` is evaluated at the measured state `(q_k, q̇_k)`, and a plant whose
//! integrator (or whose sensors) put that state off the true trajectory by
//! `(δq, δq̇)` shifts `E_k` by `∂E/∂x · δx + ∂E/∂v · δv` to first order, with
//! `∂E/∂x = −F` (the commanded force, `−∂U/∂x`) and `∂E/∂v = M v` (the momentum). Over a
//! phase these add up, because `E_min` may be taken before them and `E_k` after:
//! `A_k = Σ_{j ≤ k} |F_{j−1} · δx_j| + |M v_j · δv_j|`, the sum over the phase's
//! periods, the current one included. The simulator computes exactly this sum from its
//! plant's error estimate (`sim::Plant::error_estimate`) and hands it to the observer.
//! A session cannot: only the client knows its plant's integration error. So the client
//! may declare it, one period at a time: a state's `energy_error` (docs/protocol.md,
//! [`Measured::energy_error`]) is the error of the period that ended at that state, J,
//! and the session sums the declarations of the phase, from the phase's first tick
//! (where the sum starts at that tick's declaration, as the simulator's does) and
//! hands `A_k` to the observer before the controller's passivity stage. A client
//! that declares nothing gets `A_k` = hold exchange + floor, the strictest
//! allowance: the observer may act sooner than `imp run`'s would on the same plant.
//! A client running imp's own plant (`tests/serve.rs`'s reference client) declares
//! what the simulator computes, and the served torques equal `imp run`'s to the bit,
//! where the passivity controller acts too. A declaration is refused (the line
//! changes nothing) when it is not finite (E1103) or negative (E1106): an error
//! allowance is a magnitude.
//!
//! What the session does not do is read noise in the measured state as generation
//! and subtract it: a disturbance the client's sensor reports in `f_int` does work
//! through the port, which the observer subtracts when force sensing is on (the
//! port's `vᵀ F_int`); unsensed, it is indistinguishable from the loop's own
//! generation, which is why a program that names noise is not observed at all.
//! Where the controller acts, [`TickOutput::passivity_damping`] says so.
//!
//! What a session takes from the program: the robot (the controller's model, with
//! no model error: the client's plant is the real arm), the end-point mass, force
//! sensing, the control step, the phases and the invaders' prescribed motions.
//! What it leaves: the start state, walls, noise, workpiece, model error and
//! duration, which describe imp's own simulated plant and world (noise, a model
//! error and a held workpiece's weight only say which phases are observed).
//!
//! After the last phase ends, its fields stay commanded (an arm must not go limp
//! because a task finished); the client decides when to stop. A tick allocates
//! nothing.

use miette::Diagnostic;
use nalgebra::Vector3;
use thiserror::Error;

use crate::controller::{ControlInput, Controller, Fault};
use crate::field::MovingPoint;
use crate::number;
use crate::program::{Program, RobotSpec, Step};
use crate::robot::RobotError;
use crate::sim::{Observation, PhaseEnd, PhaseRule, RuntimeError};
use crate::world::{Scaling, build_arm};

/// Why a received state was refused (codes E1102–E1199; E1101 belongs to the wire
/// format of `imp serve`). Codes are never renumbered or reused.
#[derive(Clone, Debug, PartialEq, Error, Diagnostic)]
pub enum SessionError {
    /// A vector with the wrong number of values.
    #[error("expected {expected} {} in `{what}`, got {got}", if *.expected == 1 { "value" } else { "values" })]
    #[diagnostic(
        code(E1102),
        help(
            "send `q` and `qd` with one value per joint, in the hello's order, `f_int` with one value per task coordinate and `tau_int` with one per rotational coordinate"
        )
    )]
    WrongLength {
        /// Which vector: `q`, `qd`, `f_int` or `tau_int`.
        what: &'static str,
        expected: usize,
        got: usize,
    },

    /// A value that is NaN or infinite.
    #[error("{} is not a finite number", Slot(.what, *.index))]
    #[diagnostic(
        code(E1103),
        help("send finite numbers only; a sensor that has no reading should not be ticked")
    )]
    NotFinite {
        /// Which value: `t`, `q`, `qd` or `f_int` (or words, when the wire format
        /// cannot tell which value it was).
        what: &'static str,
        /// The index within the vector (none for `t`).
        index: Option<usize>,
    },

    /// A time earlier than the last accepted one.
    #[error(
        "time ran backwards: t = {} s after t = {} s",
        crate::number::apart(*.t, *.last).0,
        crate::number::apart(*.t, *.last).1
    )]
    #[diagnostic(
        code(E1104),
        help("send the plant's time, never decreasing; phases are timed with it")
    )]
    TimeBackwards { t: f64, last: f64 },

    /// A time that is out of range, or that jumps ahead by more than
    /// [`MAX_TIME_GAP`]: refused without changing anything, so one bad line never
    /// makes later good ones errors.
    #[error("`t` is out of range: {reason}")]
    #[diagnostic(
        code(E1012),
        help(
            "send the plant's clock in seconds (|t| ≤ 1e10 s), advancing by about one control step per tick; after a pause longer than a second start a new session"
        )
    )]
    TimeOutOfRange { t: f64, reason: String },

    /// The controller refused a number (a state beyond its limits, a field or torque
    /// that is not finite or absurdly large: E1009–E1011) and commanded its safe
    /// torque, which [`Session::output`] now holds. The session carries on.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Unsafe(RuntimeError),

    /// A measured interface torque that nothing would read: the task commands no
    /// orientation, or force sensing is off (eq. 12 reads `τ_int` only with both).
    /// Refused rather than ignored, like every input that would do nothing.
    #[error("`tau_int` is not read: {reason}")]
    #[diagnostic(
        code(E1040),
        help(
            "send `tau_int` only when the hello's `rotational` is positive and `force_sensing` is true (`sensing force on` in the world); otherwise leave it out"
        )
    )]
    InterfaceTorqueUnread {
        /// Why: the task commands no orientation, or force sensing is off.
        reason: &'static str,
    },

    /// A declared energy error that is negative: an error allowance is a magnitude.
    #[error("`energy_error` is negative: {}", crate::number::quantity(*.joules, "J"))]
    #[diagnostic(
        code(E1106),
        help(
            "send the size of your plant's energy error over the period since the last state, in joules (zero or more), or leave `energy_error` out"
        )
    )]
    NegativeEnergyError { joules: f64 },

    /// The controller's robot model failed on the received state.
    #[error("the controller's robot model failed: {error}")]
    #[diagnostic(
        code(E1105),
        help(
            "every joint must move some mass; a URDF with massless end links cannot be controlled"
        )
    )]
    Model { error: RobotError },
}

/// The largest |t| a session accepts, s: enough for Unix time, and small enough
/// that `t − t₀` keeps a resolution of microseconds.
pub const TIME_LIMIT: f64 = 1e10;

/// The largest step of the client's time between accepted ticks, s. The controller
/// is a sampled-data system at period `dt`: after a silence a thousand periods long
/// the loop was not closed, and phases timed across the gap would be skipped.
pub const MAX_TIME_GAP: f64 = 1.0;

/// A value's name with its index, for messages: `` `q[2]` ``; words stay plain.
struct Slot<'a>(&'a str, Option<usize>);

impl std::fmt::Display for Slot<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.1 {
            Some(i) => write!(f, "`{}[{i}]`", self.0),
            None if self.0.contains(' ') => f.write_str(self.0),
            None => write!(f, "`{}`", self.0),
        }
    }
}

/// Something that happened at a tick, besides the torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// Phase `from` ended (`by` its duration or its condition) and phase `to`
    /// began, at client time `t` s.
    PhaseChange {
        from: usize,
        to: usize,
        by: PhaseEnd,
        t: f64,
    },
    /// The task ended as phase `phase` ended at client time `t` s: into `done`
    /// or past the last phase, or into `fail` (`failed`); its fields stay
    /// commanded.
    Done {
        phase: usize,
        by: PhaseEnd,
        t: f64,
        failed: bool,
    },
}

/// What one tick produced. Read it through its methods; it is overwritten by the
/// next tick that succeeds.
#[derive(Clone, Debug, PartialEq)]
pub struct TickOutput {
    space: usize,
    /// Joint torques, N·m or N; zero before the first tick.
    tau: Vec<f64>,
    phase: usize,
    x: Vector3<f64>,
    v: Vector3<f64>,
    f: Vector3<f64>,
    /// Rotational task coordinates: 0, 1 (φ about z) or 3.
    rotational: usize,
    /// The commanded end-point torque, N·m, world axes.
    torque: Vector3<f64>,
    /// The end-point's orientation on the model, `[w, x, y, z]`, world ← end-point.
    orientation: [f64; 4],
    /// The angle error of each orientation valley of the phase, rad (capacity: the
    /// most any phase has, so that a tick never allocates).
    angle_errors: Vec<f64>,
    saturated: bool,
    passivity_damping: f64,
    event: Option<Event>,
}

impl TickOutput {
    /// Joint torques to apply until the next tick, in chain order, N·m or N.
    pub fn tau(&self) -> &[f64] {
        &self.tau
    }

    /// Index of the phase the torque belongs to.
    pub fn phase(&self) -> usize {
        self.phase
    }

    /// End-point position on the controller's model, m, world frame, one value per
    /// task coordinate.
    pub fn x(&self) -> &[f64] {
        &self.x.as_slice()[..self.space]
    }

    /// End-point velocity on the controller's model, m/s, world frame.
    pub fn v(&self) -> &[f64] {
        &self.v.as_slice()[..self.space]
    }

    /// The commanded end-point force (the sum of the phase's fields), N, world frame.
    pub fn f(&self) -> &[f64] {
        &self.f.as_slice()[..self.space]
    }

    /// The commanded end-point torque, N·m, world axes, one value per rotational
    /// coordinate ([`Session::rotational`]): the summed torque of the phase's
    /// rotational fields (orientation valleys, rotational dampers, bias torques), plus
    /// for a square arm the joint-space fields' share of `J_d⁻ᵀ τ` (see
    /// `controller::pose`); about z alone for a planar task, empty without
    /// orientation. With [`TickOutput::f`] it is the commanded wrench `F_d` of eq. (12).
    pub fn torque(&self) -> &[f64] {
        match self.rotational {
            1 => &self.torque.as_slice()[2..],
            3 => self.torque.as_slice(),
            _ => &[],
        }
    }

    /// The end-point's orientation on the controller's model at the received `q`, as a
    /// unit quaternion `[w, x, y, z]` with w ≥ 0 (world ← end-point, the tip frame of
    /// the forward kinematics: what `imp inspect` prints), also when the task commands
    /// no orientation. Zeros before the first tick.
    pub fn orientation(&self) -> [f64; 4] {
        self.orientation
    }

    /// The angle θ ∈ [0, π] between the end-point's orientation and each orientation
    /// valley's target (at the phase's time, for a turning target), rad, in the order
    /// of [`Session::orientation_valleys`] for the phase of [`TickOutput::phase`].
    pub fn angle_errors(&self) -> &[f64] {
        &self.angle_errors
    }

    /// The damping β (1/s) of `−β I(q) q̇` that the passivity controller added to
    /// this tick's torque (`controller::passivity`): zero unless, in an observed
    /// phase, the storage rose or is predicted to rise beyond the observer's
    /// allowance (what a passive sampled loop exchanges, and the declared energy
    /// errors of the phase: [`Measured::energy_error`]).
    pub fn passivity_damping(&self) -> f64 {
        self.passivity_damping
    }

    /// Whether any joint torque was clamped at its effort limit.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// What happened at this tick (at most one event).
    pub fn events(&self) -> &[Event] {
        self.event.as_slice()
    }
}

/// What a client measured at one tick ([`Session::tick_measured`]).
#[derive(Clone, Copy, Debug)]
pub struct Measured<'a> {
    /// The plant's time, s.
    pub t: f64,
    /// Joint positions (rad or m) and velocities (rad/s or m/s), in chain order.
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// The measured interface force on the end-point, N, world frame (zero when
    /// `None`).
    pub f_int: Option<&'a [f64]>,
    /// The measured interface torque, N·m, world axes (zero when `None`); read only
    /// with orientation commanded and force sensing on (E1040 otherwise).
    pub tau_int: Option<&'a [f64]>,
    /// The energy error of the client's plant over the period that ended at this
    /// state, J, ≥ 0: `|F · δx| + |M v · δv|` for its integration error `(δx, δv)` at
    /// the end-point (module documentation); zero when `None`.
    pub energy_error: Option<f64>,
}

/// A program's controller, waiting for measured states. Build it once with
/// [`Session::new`], then call [`Session::tick`] at every control period.
#[derive(Clone, Debug)]
pub struct Session {
    task: String,
    dt: f64,
    controller: Controller,
    joint_names: Vec<String>,
    phase_names: Vec<String>,
    phases: Vec<PhaseRule>,
    /// Per phase, whether its passivity is observed (no active source,
    /// `passivity::active_sources`).
    observed: Vec<bool>,
    /// The energy errors the client declared over the active phase's ticks so far, J
    /// (the observer's error allowance, see the module documentation).
    phase_error: f64,
    invaders: Vec<MovingPoint>,
    invader_positions: Vec<Vector3<f64>>,
    /// The active phase, when it began (client time, s) and whether it has ticked.
    phase: usize,
    phase_start: f64,
    entered: bool,
    /// The last phase has ended.
    done: bool,
    /// Rotational task coordinates: 0, 1 or 3 ([`Session::rotational`]).
    rotational: usize,
    /// Client time of the first accepted tick, and of the last one, s.
    start: Option<f64>,
    last_t: Option<f64>,
    output: TickOutput,
}

impl Session {
    /// A session for `program`: the controller's model of its robot (`urdf` is the
    /// URDF text of a URDF robot), every phase's fields, and the control step `dt`
    /// s (the program's `world.dt` when `None`).
    ///
    /// # Errors
    ///
    /// [`RuntimeError`] E1001–E1005, as for a simulated run, and the controller's
    /// preflight E1023–E1024 (`world::preflight::check_controller`).
    pub fn new(
        program: &Program,
        urdf: Option<&str>,
        dt: Option<f64>,
    ) -> Result<Self, RuntimeError> {
        let world = &program.world;
        let dt = dt.unwrap_or(world.dt);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RuntimeError::Options {
                message: format!("time step {}", number::quantity(dt, "s")),
            });
        }
        let robot_name = match &program.robot {
            RobotSpec::Planar { name, .. }
            | RobotSpec::Spherical { name, .. }
            | RobotSpec::Urdf { name, .. } => name.clone(),
        };
        let arm = build_arm(&program.robot, Scaling::default(), 0.0, urdf).map_err(|e| {
            RuntimeError::Robot {
                robot: robot_name.clone(),
                message: e.to_string(),
            }
        })?;
        crate::world::preflight::check_controller(program, dt)?;
        if program.phases.is_empty() {
            return Err(RuntimeError::Mismatch {
                message: format!("task `{}` has no phase", program.task),
            });
        }
        let invader_names: Vec<String> = world.invaders.iter().map(|i| i.name.clone()).collect();
        let phases = program
            .phases
            .iter()
            .enumerate()
            .map(|(i, p)| {
                PhaseRule::new(p, &invader_names, &arm.limits).map(|r| r.with_steps(program, i))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let payloads = program.payloads();
        let observed: Vec<bool> = phases
            .iter()
            .zip(&payloads)
            .map(|(rule, payload)| {
                crate::controller::passivity::active_sources(program, &rule.fields, *payload)
                    .is_empty()
            })
            .collect();
        let joint_names = arm.chain.joint_names().map(str::to_string).collect();
        let n = arm.chain.n_joints();
        let controller = Controller::new(
            arm.chain,
            program.space,
            arm.base,
            arm.effort.clone(),
            &program.endpoint.mass,
            world.force_sensing,
        )
        .and_then(|c| c.for_program(program))
        .and_then(|c| {
            c.with_guards(
                program
                    .guards
                    .iter()
                    .map(crate::field::GuardPoint::new)
                    .collect(),
            )
        })
        .map_err(|e| RuntimeError::Mismatch {
            message: e.to_string(),
        })?;
        // The first phase's passivity observation, as the simulator begins it.
        let mut controller = controller;
        controller.begin_passivity_phase(observed[0], dt);
        let rotational = match (controller.controls_orientation(), program.space) {
            (false, _) => 0,
            (true, 2) => 1,
            (true, _) => 3,
        };
        let most_orientation_valleys = phases
            .iter()
            .map(|p| p.fields.orientation_valleys().count())
            .max()
            .unwrap_or(0);
        let invaders: Vec<MovingPoint> = world
            .invaders
            .iter()
            .map(|i| MovingPoint::new(&i.motion))
            .collect();
        Ok(Self {
            task: program.task.clone(),
            dt,
            joint_names,
            phase_names: program.phases.iter().map(|p| p.name.clone()).collect(),
            phases,
            observed,
            phase_error: 0.0,
            invader_positions: vec![Vector3::zeros(); invaders.len()],
            invaders,
            phase: 0,
            phase_start: 0.0,
            entered: false,
            done: false,
            rotational,
            start: None,
            last_t: None,
            output: TickOutput {
                space: program.space,
                tau: vec![0.0; n],
                phase: 0,
                x: Vector3::zeros(),
                v: Vector3::zeros(),
                f: Vector3::zeros(),
                rotational,
                torque: Vector3::zeros(),
                orientation: [0.0; 4],
                angle_errors: Vec::with_capacity(most_orientation_valleys),
                saturated: false,
                passivity_damping: 0.0,
                event: None,
            },
            controller,
        })
    }

    /// The task's name.
    pub fn task(&self) -> &str {
        &self.task
    }

    /// The control step the phases are timed with, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The client time of the last tick whose state passed the checks of
    /// [`Session::tick`] (lengths, finite, time in range and not backwards), s;
    /// `None` before the first. The next tick must come at or after it.
    pub fn last_time(&self) -> Option<f64> {
        self.last_t
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// Joint names in chain order (the order of `q`, `qd` and `tau`).
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Task-space coordinates, 2 (x–y) or 3 (x–y–z).
    pub fn space(&self) -> usize {
        self.controller.space()
    }

    /// Whether a measured interface force enters eq. (12).
    pub fn force_sensing(&self) -> bool {
        self.controller.force_sensing()
    }

    /// The task's rotational coordinates: 0 when it commands no orientation, 1 for a
    /// planar arm's end angle φ (about z), 3 for a spatial arm's orientation. The
    /// length of [`TickOutput::torque`] and of a measured interface torque.
    pub fn rotational(&self) -> usize {
        self.rotational
    }

    /// The names of phase `phase`'s orientation valleys, in the order of
    /// [`TickOutput::angle_errors`] (none for a phase that does not exist).
    pub fn orientation_valleys(&self, phase: usize) -> impl Iterator<Item = &str> {
        self.phases
            .get(phase)
            .into_iter()
            .flat_map(|p| p.fields.orientation_valleys().map(|(name, _)| name))
    }

    /// Phase names, in order.
    pub fn phase_names(&self) -> &[String] {
        &self.phase_names
    }

    /// Index of the active phase.
    pub fn phase(&self) -> usize {
        self.phase
    }

    /// Whether the last phase has ended (its fields stay commanded).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The controller (its model and saturation counts).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// What the last successful tick produced; its torque is the one to hold when a
    /// tick fails (zero before the first).
    pub fn output(&self) -> &TickOutput {
        &self.output
    }

    /// One control tick at client time `t` s with measured joint positions `q`
    /// (rad or m), velocities `qd` (rad/s or m/s) and, optionally, the measured
    /// interface force `f_int` on the end-point (N, world frame, one value per task
    /// coordinate; zero when `None`). Allocates nothing.
    ///
    /// # Errors
    ///
    /// [`SessionError`] for a state of the wrong size, not finite, earlier than the
    /// last one or out of time range (nothing changes), when the model fails (the
    /// phase may have advanced; the torque of [`Session::output`] is the last good
    /// one), or [`SessionError::Unsafe`] when the controller refused a number (the
    /// torque of [`Session::output`] is then the safe command).
    pub fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        f_int: Option<&[f64]>,
    ) -> Result<&TickOutput, SessionError> {
        self.tick_with_interface_torque(t, q, qd, f_int, None)
    }

    /// [`Session::tick`] with, optionally, the measured interface torque `tau_int` on
    /// the end-point (N·m, world axes, one value per rotational coordinate: about z
    /// for a planar task; zero when `None`). It enters eq. (12) as the rotational half
    /// of `F_int`: `a = M⁻¹ (F_d + F_int) − J̇_d q̇` and `− J_ωᵀ τ_int`, so that the
    /// end-point's rotation obeys `I ω̇ = τ + τ_int` (see `controller::pose`).
    /// Allocates nothing.
    ///
    /// # Errors
    ///
    /// As [`Session::tick`], and [`SessionError::InterfaceTorqueUnread`] (E1040) for a
    /// `tau_int` that nothing would read (no orientation commanded, or force sensing
    /// off); a `tau_int` of the wrong length is E1102, one that is not finite E1103,
    /// one beyond the controller's limit E1011 (the safe torque, as for `f_int`).
    pub fn tick_with_interface_torque(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        f_int: Option<&[f64]>,
        tau_int: Option<&[f64]>,
    ) -> Result<&TickOutput, SessionError> {
        self.tick_measured(&Measured {
            t,
            q,
            qd,
            f_int,
            tau_int,
            energy_error: None,
        })
    }

    /// One control tick with everything a client measured ([`Measured`]): the state of
    /// [`Session::tick_with_interface_torque`] and, optionally, the energy error of its
    /// plant over the period since the last tick, which the passivity observer's
    /// allowance sums over the phase (module documentation). Allocates nothing.
    ///
    /// # Errors
    ///
    /// As [`Session::tick_with_interface_torque`], and for `energy_error`:
    /// [`SessionError::NotFinite`] (E1103) when it is not finite,
    /// [`SessionError::NegativeEnergyError`] (E1106) when it is negative (nothing
    /// changes).
    pub fn tick_measured(&mut self, measured: &Measured) -> Result<&TickOutput, SessionError> {
        let Measured {
            t,
            q,
            qd,
            f_int,
            tau_int,
            energy_error,
        } = *measured;
        // 1. The state.
        let n = self.n_joints();
        let space = self.space();
        check_length("q", q, n)?;
        check_length("qd", qd, n)?;
        if let Some(f) = f_int {
            check_length("f_int", f, space)?;
        }
        if let Some(tau) = tau_int {
            if self.rotational == 0 {
                return Err(SessionError::InterfaceTorqueUnread {
                    reason: "the task commands no orientation",
                });
            }
            if !self.force_sensing() {
                return Err(SessionError::InterfaceTorqueUnread {
                    reason: "force sensing is off",
                });
            }
            check_length("tau_int", tau, self.rotational)?;
        }
        if !t.is_finite() {
            return Err(SessionError::NotFinite {
                what: "t",
                index: None,
            });
        }
        check_finite("q", q)?;
        check_finite("qd", qd)?;
        if let Some(f) = f_int {
            check_finite("f_int", f)?;
        }
        if let Some(tau) = tau_int {
            check_finite("tau_int", tau)?;
        }
        let energy_error = energy_error.unwrap_or(0.0);
        if !energy_error.is_finite() {
            return Err(SessionError::NotFinite {
                what: "energy_error",
                index: None,
            });
        }
        if energy_error < 0.0 {
            return Err(SessionError::NegativeEnergyError {
                joules: energy_error,
            });
        }
        if t.abs() > TIME_LIMIT {
            return Err(SessionError::TimeOutOfRange {
                t,
                reason: format!(
                    "{} is beyond ±{}",
                    number::seconds(t),
                    number::seconds(TIME_LIMIT)
                ),
            });
        }
        if let Some(last) = self.last_t {
            if t < last {
                return Err(SessionError::TimeBackwards { t, last });
            }
            if t - last > MAX_TIME_GAP {
                return Err(SessionError::TimeOutOfRange {
                    t,
                    reason: format!(
                        "{} is {} after the last tick, more than {}",
                        number::seconds(t),
                        number::seconds(t - last),
                        number::seconds(MAX_TIME_GAP)
                    ),
                });
            }
        }
        let start = *self.start.get_or_insert(t);
        if self.last_t.is_none() {
            self.phase_start = t;
        }
        self.last_t = Some(t);
        let mut interface_force = Vector3::zeros();
        if let Some(f) = f_int {
            for (i, value) in f.iter().enumerate() {
                interface_force[i] = *value;
            }
        }
        // The interface torque of this tick (zero when not sent: never the last one's).
        let mut interface_torque = Vector3::zeros();
        if let Some(tau) = tau_int {
            let first = 3 - tau.len();
            for (i, value) in tau.iter().enumerate() {
                interface_torque[first + i] = *value;
            }
        }
        self.controller.sense_interface_torque(interface_torque);
        let model = |error: RobotError| SessionError::Model { error };

        // 2. The invaders.
        for (slot, path) in self.invader_positions.iter_mut().zip(&self.invaders) {
            *slot = path.at(t - start).0;
        }

        // 3. The end-point on the controller's model (after the controller's checks
        // of the state).
        let input = ControlInput {
            q,
            qd,
            interface_force,
            phase_time: t - self.phase_start,
            invaders: &self.invader_positions,
        };
        if !self.controller.begin_tick(&input).map_err(model)?
            && let Some(fault) = self.controller.report().fault
        {
            return Err(self.refused(fault, t));
        }
        let report = *self.controller.report();

        // 4. The supervisor.
        let mut event = None;
        if !self.done {
            let observation = Observation {
                phase_time: t - self.phase_start,
                x: report.x,
                v: report.v,
                interface_force,
                invaders: &self.invader_positions,
            };
            let ended = self.phases[self.phase].ends(&observation, self.entered, self.dt);
            if let Some(by) = ended {
                // The phase's outcome for this ending (issue 13 §6), as in the simulator.
                match self.phases[self.phase].step_after(by) {
                    Step::Phase(to) => {
                        event = Some(Event::PhaseChange {
                            from: self.phase,
                            to,
                            by,
                            t,
                        });
                        self.phase = to;
                        self.phase_start = t;
                        self.phases[to].begin();
                        self.controller
                            .begin_passivity_phase(self.observed[to], self.dt);
                        self.phase_error = 0.0;
                        self.entered = false;
                    }
                    end => {
                        event = Some(Event::Done {
                            phase: self.phase,
                            by,
                            t,
                            failed: end == Step::Fail,
                        });
                        self.done = true;
                    }
                }
            }
        }

        // 5. Fields, eq. (12), the passivity observer (its error allowance: the
        // phase's declared energy errors, this period's included, as the simulator
        // hands over its own) and saturation (`Controller::finish_tick`).
        self.phase_error = (self.phase_error + energy_error).min(f64::MAX);
        self.controller.allow_passivity_error(self.phase_error);
        let fields = &self.phases[self.phase].fields;
        let input = ControlInput {
            phase_time: t - self.phase_start,
            ..input
        };
        self.controller.finish_tick(fields, &input).map_err(model)?;
        self.entered = true;
        if let Some(fault) = self.controller.report().fault {
            self.output.event = event;
            return Err(self.refused(fault, t));
        }

        let report = self.controller.report();
        let orientation = self.controller.workspace().tip_orientation();
        let out = &mut self.output;
        out.tau.copy_from_slice(self.controller.torque());
        out.phase = self.phase;
        out.x = report.x;
        out.v = report.v;
        out.f = report.field_force;
        out.torque = report.field_torque;
        out.orientation = orientation.wxyz();
        out.angle_errors.clear();
        out.angle_errors.extend(
            self.phases[self.phase]
                .fields
                .orientation_valleys()
                .map(|(_, v)| v.angle_at(&orientation.quaternion, input.phase_time)),
        );
        out.saturated = report.saturated;
        out.passivity_damping = report.passivity_damping;
        out.event = event;
        Ok(&self.output)
    }
}

impl Session {
    /// After a tick whose number the controller refused: the safe torque becomes the
    /// one to hold, and the error says what was refused.
    fn refused(&mut self, fault: Fault, t: f64) -> SessionError {
        self.output.tau.copy_from_slice(self.controller.torque());
        self.output.saturated = self.controller.report().saturated;
        self.output.passivity_damping = 0.0;
        SessionError::Unsafe(self.phases[self.phase].fault_error(fault, t))
    }
}

fn check_length(what: &'static str, values: &[f64], expected: usize) -> Result<(), SessionError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(SessionError::WrongLength {
            what,
            expected,
            got: values.len(),
        })
    }
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), SessionError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(SessionError::NotFinite {
            what,
            index: Some(index),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::SessionError;

    #[test]
    fn a_wrong_length_counts_its_values_in_the_singular_and_the_plural() {
        let text = |expected| {
            SessionError::WrongLength {
                what: "tau_int",
                expected,
                got: 3,
            }
            .to_string()
        };
        // A planar task has one rotational coordinate (its `tau_int`).
        assert_eq!(text(1), "expected 1 value in `tau_int`, got 3");
        assert_eq!(text(2), "expected 2 values in `tau_int`, got 3");
    }
}
