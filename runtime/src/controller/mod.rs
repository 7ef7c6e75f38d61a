//! The cartesian impedance controller of eq. (12), as a chain of named stages.
//!
//! Each tick runs, in order (DESIGN.md §4):
//!
//! 1. [`Controller::stage_kinematics`]: forward kinematics `X = L(q)`, the Jacobian
//!    `J(q)`, the drift `G = J̇ q̇`, the inertia `I(q)`, `C(q, q̇)`, `S(q)` and `V(q̇)` of
//!    eq. (11), all on the controller's own *model* of the arm;
//! 2. [`Controller::stage_fields`]: the summed task force `F = Σ Fᵢ(x, v, t)` and the
//!    summed joint-space torque of posture valleys and barriers;
//! 3. [`Controller::stage_impedance`]: the torque that makes the end-point behave as
//!    `M dV/dt = F + F_int` (eq. 8 with the paper's sign of `F_int` in eq. 12);
//! 4. [`Controller::stage_passivity`]: in a passive phase, the time-domain passivity
//!    observer and controller of [`passivity`] (Hannaford and Ryu 2002), which adds a
//!    variable joint damper only when the sampled loop's storage has risen near a
//!    singular configuration, or is predicted on the model to rise over the period
//!    about to be held ([`prediction`]), beyond what a passive sampled loop exchanges
//!    (never on the examples' tasks); before it, what the last period's hold exchanged with
//!    the fields ([`hold`]), which the verdict's tolerance reads too;
//! 5. [`Controller::stage_saturate`]: the effort limits, without making a passive
//!    command active ([`saturate`]), recorded.
//!
//! Between the stages the tick checks every number it is about to use (the measured
//! state, the field force, the torque): a value that is not finite or absurdly large
//! makes the tick command the passive safe torque of [`safety`] instead and report a
//! [`Fault`] with where the value came from.
//!
//! No inverse kinematics is ever solved. Sign convention: `F_int` is the force the
//! environment applies to the end-point (N, world frame), the quantity that enters
//! eq. (12) as `+ I J⁻¹ M⁻¹ F_int − Jᵀ F_int`; with force sensing off it is taken as
//! zero. The tick allocates nothing.

mod damped;
pub mod hold;
pub mod passivity;
pub mod pose;
pub mod prediction;
pub mod safety;
pub mod saturate;
pub mod singular;

pub use damped::{DAMPING_THRESHOLD, damping_shift, eigenvalue_range};
pub use safety::{FORCE_LIMIT, Fault, SAFE_DAMPING_RATE, STATE_LIMIT, StateSlot, TORQUE_LIMIT};

use nalgebra::{Dyn, Matrix3, OMatrix, U3, Vector3};

use crate::field::{FieldSet, FieldState, GuardPoint, RotationState};
use crate::robot::{self, Chain, RobotError, Workspace};
use damped::{exact_or_nan, pad_unused, shifted_solve};

/// Why a controller cannot be built for an arm and a task space.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerError {
    /// Fewer joints than task coordinates: eq. (12) has no solution.
    TooFewJoints { n_joints: usize, space: usize },
    /// Sizes that do not match the arm.
    Mismatch { what: &'static str },
}

impl std::fmt::Display for ControllerError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControllerError::TooFewJoints { n_joints, space } => write!(
                f,
                "an arm of {n_joints} joints cannot place the end-point in {space} coordinates"
            ),
            ControllerError::Mismatch { what } => write!(f, "{what} does not match the arm"),
        }
    }
}

/// What the controller reads each tick.
#[derive(Clone, Copy, Debug)]
pub struct ControlInput<'a> {
    /// Measured joint positions, rad or m.
    pub q: &'a [f64],
    /// Measured joint velocities, rad/s or m/s.
    pub qd: &'a [f64],
    /// Measured interface force `F_int` on the end-point, N, world frame (ignored
    /// when force sensing is off).
    pub interface_force: Vector3<f64>,
    /// Time since the phase began, s.
    pub phase_time: f64,
    /// Current invader positions, m, world frame.
    pub invaders: &'a [Vector3<f64>],
}

/// What one tick computed (besides the torque, see [`Controller::torque`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickReport {
    /// End-point position `L(q)` on the model, m, world frame.
    pub x: Vector3<f64>,
    /// End-point velocity `J q̇` on the model, m/s, world frame.
    pub v: Vector3<f64>,
    /// The commanded end-point force: Σ of the task fields, plus for a
    /// non-redundant arm the joint-space fields mapped as `J⁻ᵀ τ`, N, world frame;
    /// zero in a tick that commanded the safe torque.
    pub field_force: Vector3<f64>,
    /// Potential energy of the active fields (cartesian and joint-space), J.
    pub field_potential: f64,
    /// Near a singular configuration of a redundant arm, the diagonal shift μ² used
    /// to invert W (1/kg); zero where W is well conditioned, and for a square arm.
    pub damping_shift: f64,
    /// Near a singular configuration, the fraction ε of the arm's inertia the passive
    /// regularisation of [`singular`] added to the closed loop (dimensionless); zero
    /// away from singular configurations.
    pub added_inertia: f64,
    /// Kinetic energy the closed loop stores in joint motion besides the commanded
    /// end-point's ½ vᵀ M v, J: the regulariser's ½ ε q̇ᵀ I q̇ of [`singular`] for a
    /// square arm, the null-space motion's ½ q̇ᵀ I q̇ − ½ vᵀ (W + μ²)⁻¹ v (plus the
    /// regulariser's share near a singular configuration) for a redundant arm (model
    /// values). Part of the total energy the passivity verdict judges.
    pub joint_kinetic_energy: f64,
    /// For a redundant arm, the power the end-point's motion delivers to the elastic
    /// joint fields, W: `−τ_elasticᵀ J̄ v`. The task has priority over the null space,
    /// so this work is done by the actuators, not by any field: the energy an active
    /// source supplies (see `stage_impedance`). Zero for a square arm.
    pub priority_power: f64,
    /// With orientation commanded ([`Controller::with_orientation`]): the summed
    /// torque of the rotational fields, plus for a square arm the joint-space
    /// fields' share of `J⁻ᵀ τ`, N·m, world axes; otherwise zero.
    pub field_torque: Vector3<f64>,
    /// With orientation commanded: the end-point's angular velocity on the model,
    /// rad/s, world axes (only z for a planar arm); otherwise zero.
    pub omega: Vector3<f64>,
    /// With orientation commanded: the end-point's orientation on the model as a
    /// unit quaternion `[w, x, y, z]` (w ≥ 0), world ← end-point; otherwise zeros.
    pub orientation: [f64; 4],
    /// With orientation commanded: the end-point's rotational kinetic energy
    /// `½ I |ω|²` (model values), J; part of the total energy.
    pub rotational_kinetic_energy: f64,
    /// The damping β of the passivity controller ([`passivity`]) this tick added as
    /// `−β I(q) q̇`, 1/s; zero when it did not act (always, outside observed phases).
    pub passivity_damping: f64,
    /// The energy the held command of the last period exchanged with the fields, J
    /// ([`hold`]): `−½ ΔF · Δx`, and for a redundant arm's joint fields `−½ Δτ · Δq`,
    /// and with orientation the rotational fields' `−½ Δτ_r · Δθ`, each where positive;
    /// zero at a phase's first tick and in a tick that commanded the safe torque.
    pub hold_exchange: f64,
    /// The energy the passivity controller set out to take out over the next period,
    /// J (the storage's excess over the observer's allowance plus the last period's
    /// generation); zero when it did not act.
    pub passivity_excess: f64,
    /// The generation of the coming held period predicted on the model
    /// ([`prediction`]), J, before the passivity controller's damping, where the tick
    /// formed one (near a singular configuration, in an observed phase); `None`
    /// elsewhere.
    pub predicted_generation: Option<f64>,
    /// Whether the effort limits changed any joint torque this tick (clamped at its
    /// limit, or moved to keep the command passive: [`saturate`]).
    pub saturated: bool,
    /// The number this tick refused, if any: the torque is then the safe command of
    /// [`safety`], not eq. (12).
    pub fault: Option<Fault>,
}

/// The controller: an immutable model of the arm, the commanded apparent inertia M
/// (eq. 4) and every buffer the tick writes.
#[derive(Clone, Debug)]
pub struct Controller {
    chain: Chain,
    ws: Workspace,
    space: usize,
    base: Vector3<f64>,
    /// Effort limits per joint, N·m or N (infinite when none).
    effort: Vec<f64>,
    /// Diagonal of M, kg (unused axes hold 1).
    mass: Vector3<f64>,
    force_sensing: bool,
    // Per-tick buffers.
    jacobian: OMatrix<f64, U3, Dyn>,
    /// Scratch for the rates of the singular regularisation and the prediction: a
    /// second workspace, the probed joint state and a column.
    probe: singular::Probe,
    /// A redundant arm's joint velocity split: `J̄ v` and `q̇ − J̄ v`, rad/s; the joint
    /// fields' elastic torque (at q̇ = 0) and a zero velocity to evaluate it at.
    consistent_qd: Vec<f64>,
    null_qd: Vec<f64>,
    /// A redundant arm's task mobility W and its damping shift μ², formed once per
    /// tick by the velocity split and used again by the torque stage.
    mobility: Matrix3<f64>,
    mobility_shift: f64,
    /// The buffers of a redundant arm's closed loop ([`singular::RedundantLoop`]).
    redundant: singular::RedundantLoop,
    elastic_torque: Vec<f64>,
    zero_qd: Vec<f64>,
    joint_field_torque: Vec<f64>,
    scratch: Vec<f64>,
    torque: Vec<f64>,
    /// The gravity torque S(q) of the last state that passed the checks, N·m or N:
    /// the command held when a measured state is refused.
    hold: Vec<f64>,
    saturation_count: Vec<u64>,
    /// The buffers of stage 5 ([`saturate`]).
    saturation: saturate::Buffers,
    report: TickReport,
    /// The task with orientation, when commanded ([`Controller::with_orientation`]).
    pose: Option<pose::Pose>,
    /// Guards on the arm's links ([`Controller::with_guards`]), their centres this
    /// tick (m, world frame) and the joint torque the hills put on them, N·m or N.
    guards: Vec<GuardPoint>,
    guard_centres: Vec<Vector3<f64>>,
    guard_torque: Vec<f64>,
    /// A redundant arm's joint fields' torque plus the guards', N·m or N.
    joint_and_guard_torque: Vec<f64>,
    /// The time-domain passivity observer and controller ([`passivity`]).
    passivity: passivity::PassivityObserver,
    /// The control period, s, when the caller has said it
    /// ([`Controller::begin_passivity_phase`]); zero otherwise. The singular
    /// regularisation pays for ε's growth over the held period with it.
    period: f64,
    /// Whether this tick's torque came from a regularised loop (R), (R') or the damped
    /// pose form, not eq. (12) as written: near a singular configuration.
    regularised: bool,
    /// The tick's inverse condition number r of the singular regularisation
    /// (dimensionless; for the pose task per block, see
    /// [`singular::Layout::conditioning`]).
    conditioning: f64,
    /// The threshold ρ of the tick's task layout ([`singular::Layout::threshold`]).
    threshold: f64,
    /// The end-point force whose power the closed loop takes as `vᵀ F` (N): the task
    /// fields' for a square arm (its joint fields act as τ_j), the field force with the
    /// guards' share for a redundant arm.
    loop_force: Vector3<f64>,
    /// The prediction of the held period ([`prediction`]).
    predictor: prediction::Predictor,
    /// The last tick's held fields, for the hold exchange ([`hold`]).
    hold_exchange: hold::HoldExchange,
}

impl Controller {
    /// A controller for `chain` (the controller's model of the arm, which may differ
    /// from the real arm), in a task space of `space` coordinates (2: x–y, 3: x–y–z),
    /// with the end-point at `base + L(q)`, effort limits `effort` (N·m or N per
    /// joint), commanded end-point masses `mass` (kg per task axis) and force sensing
    /// on or off.
    ///
    /// # Errors
    ///
    /// [`ControllerError::TooFewJoints`] when the arm has fewer joints than task
    /// coordinates; [`ControllerError::Mismatch`] for sizes that do not fit.
    pub fn new(
        chain: Chain,
        space: usize,
        base: Vector3<f64>,
        effort: Vec<f64>,
        mass: &[f64],
        force_sensing: bool,
    ) -> Result<Self, ControllerError> {
        let n = chain.n_joints();
        if n < space {
            return Err(ControllerError::TooFewJoints { n_joints: n, space });
        }
        if effort.len() != n {
            return Err(ControllerError::Mismatch {
                what: "the effort limits",
            });
        }
        if mass.len() != space || !(2..=3).contains(&space) {
            return Err(ControllerError::Mismatch {
                what: "the end-point mass",
            });
        }
        let ws = Workspace::new(&chain);
        Ok(Self {
            ws,
            space,
            base,
            effort,
            mass: Vector3::from_fn(|i, _| mass.get(i).copied().unwrap_or(1.0)),
            force_sensing,
            jacobian: OMatrix::<f64, U3, Dyn>::zeros(n),
            probe: singular::Probe::new(&chain),
            consistent_qd: vec![0.0; n],
            null_qd: vec![0.0; n],
            mobility: Matrix3::identity(),
            mobility_shift: 0.0,
            redundant: singular::RedundantLoop::new(n),
            elastic_torque: vec![0.0; n],
            zero_qd: vec![0.0; n],
            joint_field_torque: vec![0.0; n],
            scratch: vec![0.0; n],
            torque: vec![0.0; n],
            hold: vec![0.0; n],
            saturation_count: vec![0; n],
            saturation: saturate::Buffers::new(n),
            report: TickReport::default(),
            pose: None,
            guards: Vec::new(),
            guard_centres: Vec::new(),
            guard_torque: vec![0.0; n],
            joint_and_guard_torque: vec![0.0; n],
            passivity: passivity::PassivityObserver::new(),
            period: 0.0,
            regularised: false,
            conditioning: 1.0,
            threshold: singular::SINGULAR_THRESHOLD,
            loop_force: Vector3::zeros(),
            predictor: prediction::Predictor::new(n),
            hold_exchange: hold::HoldExchange::new(n),
            chain,
        })
    }

    /// The controller's model of the arm.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The same controller with guards on the arm's links: every hill of a phase then
    /// also pushes on each guard, through the guard point's own Jacobian transpose
    /// (see [`crate::field::guard_torque`] and [`Controller::stage_impedance`]).
    ///
    /// # Errors
    ///
    /// [`ControllerError::Mismatch`] for a guard on a body the arm does not have.
    pub fn with_guards(mut self, guards: Vec<GuardPoint>) -> Result<Self, ControllerError> {
        if crate::field::check_guards(&guards, &self.chain).is_err() {
            return Err(ControllerError::Mismatch {
                what: "a guard's link",
            });
        }
        self.guard_centres = vec![Vector3::zeros(); guards.len()];
        self.guards = guards;
        Ok(self)
    }

    /// The guards, and their centres at the last tick (m, world frame).
    pub fn guards(&self) -> (&[GuardPoint], &[Vector3<f64>]) {
        (&self.guards, &self.guard_centres)
    }

    /// The model's workspace: the robot results of the last tick, at its state.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Takes over the results `source` holds when it belongs to the same chain (see
    /// [`Workspace::copy_results_from`]); returns whether it did.
    pub fn copy_results_from(&mut self, source: &Workspace) -> bool {
        self.ws.copy_results_from(source)
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.chain.n_joints()
    }

    /// Task-space coordinates, 2 or 3.
    pub fn space(&self) -> usize {
        self.space
    }

    /// Whether the measured interface force enters eq. (12).
    pub fn force_sensing(&self) -> bool {
        self.force_sensing
    }

    /// The joint torques of the last tick, after saturation, N·m or N.
    pub fn torque(&self) -> &[f64] {
        &self.torque
    }

    /// The joint-space fields' torque of the last tick, N·m or N (for a redundant
    /// arm evaluated at the null-space velocity, before the projection).
    pub fn joint_field_torque(&self) -> &[f64] {
        &self.joint_field_torque
    }

    /// Per joint, the number of ticks in which the effort limits changed its torque
    /// ([`Controller::stage_saturate`]).
    pub fn saturation_count(&self) -> &[u64] {
        &self.saturation_count
    }

    /// What the last tick computed.
    pub fn report(&self) -> &TickReport {
        &self.report
    }

    /// One control tick: all five stages with their checks. Returns the report;
    /// read the torque from [`Controller::torque`]. A refused number is not an error:
    /// the tick commands the safe torque and reports the [`Fault`].
    ///
    /// # Errors
    ///
    /// [`RobotError`] for joint values of the wrong length, or a model whose inertia
    /// is not positive definite.
    pub fn tick(
        &mut self,
        fields: &FieldSet,
        input: &ControlInput,
    ) -> Result<&TickReport, RobotError> {
        if self.begin_tick(input)? {
            self.finish_tick(fields, input)?;
        }
        Ok(&self.report)
    }

    /// The first half of a tick: checks the measured state and runs stage 1. Returns
    /// whether the state was accepted; when it was not, the report carries the
    /// [`Fault`], the torque is the held gravity torque (see [`safety`]) and the tick
    /// is over.
    ///
    /// # Errors
    ///
    /// As [`Controller::stage_kinematics`].
    pub fn begin_tick(&mut self, input: &ControlInput) -> Result<bool, RobotError> {
        self.report.fault = None;
        self.report.passivity_damping = 0.0;
        self.report.passivity_excess = 0.0;
        self.report.predicted_generation = None;
        self.report.hold_exchange = 0.0;
        let n = self.n_joints();
        for (what, values) in [("q", input.q), ("q̇", input.qd)] {
            if values.len() != n {
                return Err(RobotError::WrongJointCount {
                    what,
                    expected: n,
                    got: values.len(),
                });
            }
        }
        // The interface force is read only with force sensing on.
        let sensed =
            &input.interface_force.as_slice()[..if self.force_sensing { self.space } else { 0 }];
        let fault =
            [
                (StateSlot::Q, input.q),
                (StateSlot::Qd, input.qd),
                (StateSlot::InterfaceForce, sensed),
                (StateSlot::InterfaceTorque, self.sensed_interface_torque()),
            ]
            .into_iter()
            .find_map(|(slot, values)| {
                safety::first_inadmissible(values, slot.limit())
                    .map(|(index, value)| Fault::State { slot, index, value })
            });
        if let Some(fault) = fault {
            self.torque.copy_from_slice(&self.hold);
            self.hold_exchange.reset();
            self.report.fault = Some(fault);
            // The refused state's velocity is not used: the held torque is clamped.
            self.stage_saturate(None);
            return Ok(false);
        }
        self.stage_kinematics(input.q, input.qd)?;
        self.hold.copy_from_slice(self.ws.gravity().as_slice());
        Ok(true)
    }

    /// The second half of a tick, after [`Controller::begin_tick`] accepted the
    /// state: stages 2–5, with the field force and the torque checked. On a fault
    /// the torque is the safe command `S(q) − λ I(q) q̇` (see [`safety`]).
    ///
    /// # Errors
    ///
    /// As [`Controller::stage_impedance`].
    pub fn finish_tick(
        &mut self,
        fields: &FieldSet,
        input: &ControlInput,
    ) -> Result<(), RobotError> {
        // A redundant arm's velocity split (stage 1) is finite for every finite model
        // and state; were it not, the NaN would reach the joint fields and be blamed on
        // a primitive. It is the torque of eq. (12) that cannot be formed: refused as such.
        if let Some((joint, value)) = safety::first_inadmissible(&self.null_qd, f64::MAX) {
            self.command_safe(input.qd, Fault::Torque { joint, value });
            return Ok(());
        }
        self.stage_fields(fields, input);
        if let Some(fault) = self.check_fields(fields, input) {
            self.command_safe(input.qd, fault);
            return Ok(());
        }
        self.stage_impedance(input.q, input.qd, input.interface_force)?;
        self.stage_hold_exchange(input);
        self.stage_passivity(input);
        if let Some((joint, value)) = safety::first_inadmissible(&self.torque, TORQUE_LIMIT) {
            self.command_safe(input.qd, Fault::Torque { joint, value });
            return Ok(());
        }
        self.stage_saturate(Some(input.qd));
        Ok(())
    }

    /// The fault in the fields stage's output, if any, traced to the primitive that
    /// produced it (only evaluated when the sums fail the check).
    fn check_fields(&mut self, fields: &FieldSet, input: &ControlInput) -> Option<Fault> {
        let force_ok = self
            .report
            .field_force
            .iter()
            .all(|f| safety::admissible(*f, FORCE_LIMIT));
        let torque_ok =
            safety::first_inadmissible(&self.joint_field_torque, TORQUE_LIMIT).is_none();
        let rotation_ok = self
            .report
            .field_torque
            .iter()
            .all(|t| safety::admissible(*t, TORQUE_LIMIT));
        if force_ok && torque_ok && rotation_ok {
            return None;
        }
        if !rotation_ok {
            let state = self.rotation_state(input);
            for (index, (_, field)) in fields.rotation.iter().enumerate() {
                let value =
                    safety::worst_component(field.torque_and_potential(&state).0.iter().copied());
                if !safety::admissible(value, TORQUE_LIMIT) {
                    return Some(Fault::RotationField { index, value });
                }
            }
        }
        let state = FieldState {
            phase_time: input.phase_time,
            x: self.report.x,
            v: self.report.v,
            invaders: input.invaders,
        };
        let space = self.space;
        let mut worst = None;
        for (index, (_, field)) in fields.task.iter().enumerate() {
            let value = safety::worst_component(field.force(&state).iter().take(space).copied());
            if !safety::admissible(value, FORCE_LIMIT) {
                return Some(Fault::TaskField { index, value });
            }
            if worst.is_none_or(|(_, w): (usize, f64)| value.abs() > w.abs()) {
                worst = Some((index, value));
            }
        }
        for (index, (_, field)) in fields.joint.iter().enumerate() {
            self.scratch.iter_mut().for_each(|t| *t = 0.0);
            field.add_torque(input.q, input.qd, &mut self.scratch);
            let value = safety::worst_component(self.scratch.iter().copied());
            if !safety::admissible(value, TORQUE_LIMIT) {
                return Some(Fault::JointField { index, value });
            }
        }
        // Each field is admissible but their sum is not (overflow in the sum):
        // blame the largest.
        let (index, _) = worst.unwrap_or((0, 0.0));
        let value = safety::worst_component(self.report.field_force.iter().copied());
        Some(Fault::TaskField { index, value })
    }

    /// Replaces the torque by the safe command and records `fault`.
    /// The report's field force and potential become zero: the safe command commands
    /// no end-point force, and a refused number never reaches an output.
    fn command_safe(&mut self, qd: &[f64], fault: Fault) {
        safety::safe_torque(&self.ws, qd, &mut self.torque);
        self.report.field_force = Vector3::zeros();
        self.report.field_torque = Vector3::zeros();
        self.report.field_potential = 0.0;
        self.report.joint_kinetic_energy = 0.0;
        self.report.priority_power = 0.0;
        self.report.hold_exchange = 0.0;
        self.hold_exchange.reset();
        self.report.fault = Some(fault);
        self.stage_saturate(Some(qd));
    }

    /// Stage 1: X = L(q), V = J q̇, J, G = J̇ q̇, I, C q̇, S and V(q̇) on the model.
    ///
    /// # Errors
    ///
    /// As [`robot::tick`].
    pub fn stage_kinematics(&mut self, q: &[f64], qd: &[f64]) -> Result<(), RobotError> {
        robot::tick(&self.chain, &mut self.ws, q, qd)?;
        robot::friction_torque(&self.chain, &mut self.ws, qd)?;
        let n = self.chain.n_joints();
        let full = self.ws.jacobian();
        for j in 0..n {
            for i in 0..3 {
                // Axes beyond the task space (z of a planar task) are not controlled.
                self.jacobian[(i, j)] = if i < self.space { full[(i, j)] } else { 0.0 };
            }
        }
        let mut v = Vector3::zeros();
        for (j, rate) in qd.iter().enumerate().take(n) {
            for i in 0..self.space {
                v[i] += self.jacobian[(i, j)] * rate;
            }
        }
        let mut x = self.ws.tip_position() + self.base;
        for i in self.space..3 {
            x[i] = 0.0;
        }
        self.report.x = x;
        self.report.v = v;
        if self.pose.is_some() {
            self.pose_kinematics(q, qd)?;
        } else if n > self.space {
            self.split_joint_velocity(q, qd, v)?;
        }
        Ok(())
    }

    /// For a redundant arm, splits q̇ into its end-point-consistent part `J̄ v`
    /// (`J̄ = I⁻¹ Jᵀ W⁻¹`, W inverted damped near singular configurations) and the
    /// null-space rest `q̇_n = q̇ − J̄ v`, into `consistent_qd` and `null_qd`.
    fn split_joint_velocity(
        &mut self,
        q: &[f64],
        qd: &[f64],
        v: Vector3<f64>,
    ) -> Result<(), RobotError> {
        let n = self.chain.n_joints();
        let space = self.space;
        let w = singular::task_mobility(&self.chain, &mut self.ws, q, space)?;
        self.mobility = w;
        self.mobility_shift = singular::null_space_shift(&w, &self.mass, space);
        let momentum = shifted_solve(&w, self.mobility_shift, &v);
        for i in 0..n {
            let mut t = 0.0;
            for r in 0..space {
                t += self.jacobian[(r, i)] * momentum[r];
            }
            self.consistent_qd[i] = t;
        }
        robot::solve_mass_matrix(&self.chain, &mut self.ws, q, &mut self.consistent_qd)?;
        for ((null, rate), consistent) in self.null_qd.iter_mut().zip(qd).zip(&self.consistent_qd) {
            *null = rate - consistent;
        }
        Ok(())
    }

    /// Stage 2: superposition of every active field at the model's end-point state.
    /// For a redundant arm the joint fields see the null-space velocity `q̇_n` (see
    /// [`Controller::stage_impedance`]) and the elastic part of their torque gives
    /// [`TickReport::priority_power`].
    pub fn stage_fields(&mut self, fields: &FieldSet, input: &ControlInput) {
        let state = FieldState {
            phase_time: input.phase_time,
            x: self.report.x,
            v: self.report.v,
            invaders: input.invaders,
        };
        let (mut force, task_potential) = fields.task_force_and_potential(&state);
        for i in self.space..3 {
            force[i] = 0.0;
        }
        self.report.field_force = force;
        self.report.priority_power = 0.0;
        // The rotational fields, when the orientation is commanded.
        let mut rotation_potential = 0.0;
        if self.pose.is_some() {
            let (mut torque, potential) =
                fields.rotation_torque_and_potential(&self.rotation_state(input));
            if self.space == 2 {
                // A planar arm turns about z only.
                torque.x = 0.0;
                torque.y = 0.0;
            }
            self.report.field_torque = torque;
            rotation_potential = potential;
        }
        let joint_potential = if self.n_joints() > self.task_dim() && !fields.joint.is_empty() {
            // A redundant arm: the joint fields damp the null-space velocity q̇_n (their
            // damping then only dissipates), and the end-point's motion does the work
            // −τ_elasticᵀ J̄ v on their elastic part (see `stage_impedance`).
            let potential = fields.joint_torque_and_potential(
                input.q,
                &self.null_qd,
                &mut self.joint_field_torque,
            );
            fields.joint_torque_and_potential(input.q, &self.zero_qd, &mut self.elastic_torque);
            self.report.priority_power = -self
                .elastic_torque
                .iter()
                .zip(&self.consistent_qd)
                .map(|(t, v)| t * v)
                .sum::<f64>();
            potential
        } else {
            fields.joint_torque_and_potential(input.q, input.qd, &mut self.joint_field_torque)
        };
        // The hills on the guards: a conservative joint-space field of q alone,
        // `J_gᵀ F_h(x_g)` per guard and hill. A square arm adds it to the joint fields'
        // torque (it then reaches the end-point as `J⁻ᵀ τ`, like a posture's); a
        // redundant arm gives it its own path in `stage_impedance`.
        self.guard_torque.iter_mut().for_each(|t| *t = 0.0);
        let guard_potential = if self.guards.is_empty() {
            0.0
        } else {
            crate::field::add_guard_torque(
                &self.guards,
                fields,
                &self.chain,
                &self.ws,
                &self.base,
                &state,
                &mut self.guard_centres,
                &mut self.guard_torque,
            )
        };
        // With an orientation task the guards' torque joins the joint fields' (TODO,
        // issue 12 §4: on a redundant arm it then acts in the null space only, and its
        // elastic work is not yet counted in `priority_power`).
        if self.n_joints() == self.space || self.pose.is_some() {
            for (t, g) in self.joint_field_torque.iter_mut().zip(&self.guard_torque) {
                *t += g;
            }
        }
        self.report.field_potential = task_potential + joint_potential + guard_potential;
        if self.pose.is_some() {
            self.report.field_potential += rotation_potential;
        }
    }

    /// The end-point's orientation state on the model, for the rotational fields.
    fn rotation_state(&self, input: &ControlInput) -> RotationState {
        RotationState {
            phase_time: input.phase_time,
            orientation: self
                .pose
                .as_ref()
                .map_or_else(nalgebra::UnitQuaternion::identity, |p| p.orientation),
            omega: self.report.omega,
        }
    }

    /// Stage 3: eq. (12).
    ///
    /// The commanded end-point acceleration is `a = M⁻¹ (F + F_int)` and the joint
    /// acceleration must give `J q̈ = a − G` (Appendix II). Then
    ///
    /// * **Square J** (as many joints as task coordinates): eq. (12) as written,
    ///   `τ = I J⁻¹ (a − G) + C + V + S − Jᵀ F_int`, with `J⁻¹ (a − G)` a solve
    ///   (LU of J), not a formed inverse. Joint-space fields (posture, barrier) have
    ///   no null space to act in; they act on the end-point as the force
    ///   `J⁻ᵀ τ_joint`, the cartesian image of their potential, and join F. Near a
    ///   singular configuration the passive regularisation of [`singular`] replaces
    ///   the solve.
    /// * **Redundant arms** (more joints than coordinates): J⁻¹ does not exist, but
    ///   the mobility does. From eqs. (13)–(17), `q̇ = Y h` with `Y = I⁻¹`,
    ///   `h = Jᵀ p`, and the end-point mobility `W = J Y Jᵀ` gives `V = W p`; at rest
    ///   an end-point force f produces the acceleration `W f` (Appendix I). The
    ///   end-point force that produces `a − G` is therefore `f = W⁻¹ (a − G)`, whose
    ///   joint torque is `Jᵀ f` (`T = Jᵀ F`, Appendix I): `I J⁻¹` becomes `Jᵀ W⁻¹`,
    ///   and indeed `J I⁻¹ Jᵀ W⁻¹ = 1`. For square J, `Jᵀ W⁻¹ = I J⁻¹` exactly.
    ///   The joint-space fields act through the dynamically consistent null-space
    ///   projector `N = 1 − Jᵀ J̄ᵀ` with `J̄ = I⁻¹ Jᵀ W⁻¹`: since `J I⁻¹ N = 0`, the
    ///   torque `N τ_joint` changes no end-point acceleration (the task has priority).
    ///
    ///   **Energy of the null space.** Three choices keep the null-space motion from
    ///   creating energy (`examples/panda_reach.imp` was reported as violating
    ///   passivity by 21 mJ before them):
    ///   1. its kinetic energy `½ q̇ᵀ I q̇ − ½ vᵀ W⁻¹ v` (the arm's kinetic energy less
    ///      the least that carries the end-point velocity v) is part of the total
    ///      energy ([`TickReport::joint_kinetic_energy`]);
    ///   2. only the end-point's share `Jᵀ J̄ᵀ c` of the Coriolis torque c is
    ///      cancelled: the torque is `Jᵀ W⁻¹ (a − G) + N (τ_j − c) + c + V + S`, so
    ///      the null space keeps the arm's own `N c`, and a motion in the null space
    ///      alone conserves `½ q̇ᵀ I q̇` plus the joint potentials as a free arm does
    ///      (cancelling all of c adds the power `½ q̇ᵀ İ q̇` there), with the workless
    ///      correction κ of [`singular`] that makes the power of the null space's
    ///      inertia exact when the null space and the end-point move together;
    ///   3. the joint fields' damping acts on the null-space velocity
    ///      `q̇_n = q̇ − J̄ v` (see [`Controller::stage_fields`]), so its power
    ///      `−q̇_nᵀ D q̇_n` only dissipates (damping all of q̇ under the projection
    ///      has the cross power `−q̇_nᵀ D J̄ v` of either sign).
    ///
    ///   What remains is real: the end-point's motion moves the joints by `J̄ v` and
    ///   so changes the joint fields' potential at the rate `−τ_elasticᵀ J̄ v`, with
    ///   no force to pay for it, since the projection keeps the joint fields from
    ///   pushing back on the end-point. The actuators supply that energy; the tick
    ///   reports the power as [`TickReport::priority_power`] and the verdict counts
    ///   it as supplied. (Letting the joint fields push back, `J̄ᵀ τ_j` in F, would
    ///   be passive without it, but moves the end-point off its valley: by 78 mm
    ///   for `examples/panda_reach.imp`, whose valley is bounded at 20 N.)
    ///
    /// Near singular configurations W is inverted damped and the arm's inertia is
    /// added to the closed loop, consistently in every term (the closed loop (R') of
    /// [`singular`], passive at every configuration), so no NaN can arise.
    ///
    /// # Errors
    ///
    /// [`RobotError::SingularInertia`] when the model's inertia is not positive definite.
    pub fn stage_impedance(
        &mut self,
        q: &[f64],
        qd: &[f64],
        interface_force: Vector3<f64>,
    ) -> Result<(), RobotError> {
        let n = self.chain.n_joints();
        let space = self.space;
        let sensed = if self.force_sensing {
            let mut f = interface_force;
            for i in space..3 {
                f[i] = 0.0;
            }
            f
        } else {
            Vector3::zeros()
        };
        let mut drift = self.ws.jdot_qd().fixed_rows::<3>(0).into_owned();
        for i in space..3 {
            drift[i] = 0.0;
        }
        self.report.joint_kinetic_energy = 0.0;
        self.conditioning = 1.0;
        self.threshold = match &self.pose {
            Some(pose) if pose.dim == 6 => singular::POSE_THRESHOLD,
            _ => singular::SINGULAR_THRESHOLD,
        };
        if self.pose.is_some() {
            self.pose_torque(q, qd, sensed)?;
        } else if n == space {
            self.square_torque(q, qd, sensed, drift)?;
        } else {
            self.redundant_torque(q, qd, sensed, drift)?;
        }
        // + C + V + S − Jᵀ F_int.
        let coriolis = self.ws.coriolis();
        let gravity = self.ws.gravity();
        let friction = self.ws.friction();
        for i in 0..n {
            let mut jt_f = 0.0;
            for r in 0..space {
                jt_f += self.jacobian[(r, i)] * sensed[r];
            }
            self.torque[i] += coriolis[i] + gravity[i] + friction[i] - jt_f;
        }
        Ok(())
    }

    /// Stage 3 for a square Jacobian: `τ = I q̈` (before `+ C + V + S − Jᵀ F_int`)
    /// with `q̈ = J⁻¹ (a − G)` away from singular configurations and the passive
    /// regularisation of [`singular`] near them.
    fn square_torque(
        &mut self,
        q: &[f64],
        qd: &[f64],
        sensed: Vector3<f64>,
        drift: Vector3<f64>,
    ) -> Result<(), RobotError> {
        let n = self.chain.n_joints();
        let space = self.space;
        // J padded on unused axes.
        let mut jp = Matrix3::<f64>::zeros();
        for i in 0..space {
            for j in 0..n {
                jp[(i, j)] = self.jacobian[(i, j)];
            }
        }
        for i in space..3 {
            jp[(i, i)] = 1.0;
        }
        let tau_joint = Vector3::from_fn(|i, _| {
            if i < n {
                self.joint_field_torque[i]
            } else {
                0.0
            }
        });
        let task_force = self.report.field_force;
        self.loop_force = task_force;
        let regularisation = singular::regularisation(
            &singular::Layout::position(space),
            &self.chain,
            &mut self.ws,
            &mut self.probe,
            q,
            qd,
            &self.mass,
            self.period,
        )?;
        // The joint-space fields as an end-point force f_j = J⁻ᵀ τ_joint: the commanded
        // force of eq. (12), and what the report shows. Near a singular configuration
        // J⁻ᵀ is formed damped (J Jᵀ + μ²)⁻¹ J for the report only: the torque there
        // takes τ_joint itself (see [`singular`]).
        if self.joint_field_torque.iter().any(|t| *t != 0.0) {
            let mut a = jp * jp.transpose();
            pad_unused(&mut a, space);
            let shift = damping_shift(&a);
            let mut f_joint = if shift == 0.0 {
                exact_or_nan(jp.transpose().lu().solve(&tau_joint))
            } else {
                shifted_solve(&a, shift, &(jp * tau_joint))
            };
            for i in space..3 {
                f_joint[i] = 0.0;
            }
            self.report.field_force += f_joint;
        }
        self.regularised = regularisation.epsilon > 0.0 || regularisation.rate > 0.0;
        self.conditioning = regularisation.conditioning;
        let y = if !self.regularised {
            // Eq. (12) as written: q̈ = J⁻¹ (M⁻¹ (F + J⁻ᵀ τ_j + F_int) − G). Here r ≥ ρ,
            // so J is invertible; at a singular configuration r = 0 and ε = ε_max, and
            // (R) below is taken (`singular_configurations.rs`).
            let accel = (self.report.field_force + sensed).component_div(&self.mass) - drift;
            exact_or_nan(jp.lu().solve(&accel))
        } else {
            singular::regularised_acceleration(
                &jp,
                self.ws.mass_matrix(),
                self.ws.coriolis(),
                qd,
                &self.mass,
                task_force + sensed,
                tau_joint,
                drift,
                &regularisation,
                space,
            )
        };
        // τ = I y.
        let inertia = self.ws.mass_matrix();
        inertia_times(inertia, &y, &mut self.torque);
        self.report.damping_shift = 0.0;
        self.report.added_inertia = regularisation.epsilon;
        self.report.joint_kinetic_energy = regularisation.kinetic_energy(inertia, qd);
        Ok(())
    }

    /// Stage 3 for a redundant arm: `τ = I q̈` (before `+ C + V + S − Jᵀ F_int`) with
    /// q̈ of the passive closed loop (R') of [`singular`]: away from singular
    /// configurations `I q̈ = Jᵀ W⁻¹ (a − G) + N (τ_j − c − κ)`, so the Coriolis torque
    /// is cancelled only where the end-point needs it (`N c` is left to act on the
    /// null-space motion, with the workless correction κ).
    fn redundant_torque(
        &mut self,
        q: &[f64],
        qd: &[f64],
        sensed: Vector3<f64>,
        drift: Vector3<f64>,
    ) -> Result<(), RobotError> {
        let n = self.chain.n_joints();
        // The guards' torque τ_g acts whole: its end-point share `J̄ᵀ τ_g = W⁻¹ J I⁻¹ τ_g`
        // joins F, and all of it joins the joint fields' torque, of which the loop keeps
        // the null-space part. Their powers are `vᵀ J̄ᵀ τ_g` and `q̇_nᵀ τ_g`, summing to
        // `q̇ᵀ τ_g = −dU_g/dt`: the guards exchange energy with their potential and
        // supply none (unlike the joint fields, which do not push back on the
        // end-point: `priority_power`).
        if self.guard_torque.iter().any(|t| *t != 0.0) {
            self.scratch.copy_from_slice(&self.guard_torque);
            robot::solve_mass_matrix(&self.chain, &mut self.ws, q, &mut self.scratch)?;
            let mut j_y = Vector3::zeros();
            for r in 0..self.space {
                for j in 0..n {
                    j_y[r] += self.jacobian[(r, j)] * self.scratch[j];
                }
            }
            self.report.field_force += shifted_solve(&self.mobility, self.mobility_shift, &j_y);
        }
        self.loop_force = self.report.field_force;
        for ((t, j), g) in self
            .joint_and_guard_torque
            .iter_mut()
            .zip(&self.joint_field_torque)
            .zip(&self.guard_torque)
        {
            *t = j + g;
        }
        let tick = singular::RedundantTick {
            layout: singular::Layout::position(self.space),
            q,
            qd,
            jacobian: &self.jacobian,
            mobility: &self.mobility,
            shift: self.mobility_shift,
            null_qd: &self.null_qd,
            mass: &self.mass,
            force: self.report.field_force + sensed,
            tau_joint: &self.joint_and_guard_torque,
            drift,
            period: self.period,
        };
        let result = self.redundant.acceleration(
            &self.chain,
            &mut self.ws,
            &mut self.probe,
            &tick,
            &mut self.scratch,
        )?;
        let inertia = self.ws.mass_matrix();
        for i in 0..n {
            let mut t = 0.0;
            for j in 0..n {
                t += inertia[(i, j)] * self.scratch[j];
            }
            self.torque[i] = t;
        }
        self.report.joint_kinetic_energy = result.joint_kinetic_energy;
        self.report.damping_shift = self.mobility_shift;
        self.report.added_inertia = result.regularisation.epsilon;
        self.conditioning = result.regularisation.conditioning;
        self.regularised = self.mobility_shift > 0.0
            || result.regularisation.epsilon > 0.0
            || result.regularisation.rate > 0.0;
        Ok(())
    }

    /// Between stages 3 and 4: what the last period's held command exchanged with the
    /// fields ([`hold`]), from the commanded end-point force, the rotational fields'
    /// torque and a redundant arm's joint fields' torque at the model's end-point,
    /// orientation and joints. The energy verdict's tolerance and the passivity
    /// observer's allowance both read it ([`TickReport::hold_exchange`]).
    fn stage_hold_exchange(&mut self, input: &ControlInput) {
        let redundant = self.n_joints() > self.space;
        let empty: &[f64] = &[];
        self.report.hold_exchange = self.hold_exchange.exchange(&hold::HeldFields {
            force: self.report.field_force,
            x: self.report.x,
            torque: self.report.field_torque,
            orientation: self
                .pose
                .as_ref()
                .map_or_else(nalgebra::UnitQuaternion::identity, |p| p.orientation),
            joint_torque: if redundant {
                &self.joint_field_torque
            } else {
                empty
            },
            q: if redundant { input.q } else { empty },
        });
    }

    /// Stage 4: the time-domain passivity observer and controller of [`passivity`].
    /// The observer sees the closed loop's storage on the model (the commanded
    /// end-point's kinetic energy `½ vᵀ M v`, the kinetic energy the loop keeps in
    /// joint motion and rotation, the fields' potentials), the power supplied
    /// through the port (`vᵀ F_int` when sensed, the priority power of a redundant
    /// arm), the hold exchange, and the generation of the period about to be held,
    /// predicted on the model with the torque of stage 3 ([`prediction`]): at every
    /// tick for the position task, near a singular configuration (regularised this
    /// tick or the last, or `r < 2ρ`) for the pose task; when the storage exceeds its smallest value of the phase by
    /// more than a passive sampled loop exchanges, or is predicted to, the tick adds
    /// `τ_pc = −β I(q) q̇`, whose power on the closed loop is `−2 β T` (see
    /// [`passivity`]). Outside observed phases it does nothing.
    pub fn stage_passivity(&mut self, input: &ControlInput) {
        self.report.passivity_damping = 0.0;
        self.report.passivity_excess = 0.0;
        self.report.predicted_generation = None;
        if !self.passivity.enabled() {
            return;
        }
        let v = self.report.v;
        let kinetic = 0.5 * v.dot(&v.component_mul(&self.mass))
            + self.report.joint_kinetic_energy
            + self.report.rotational_kinetic_energy;
        let mut port_power = self.report.priority_power;
        if self.force_sensing {
            for i in 0..self.space {
                port_power += v[i] * input.interface_force[i];
            }
        }
        let redundant = self.n_joints() > self.space;
        // The held period predicted on the model ([`prediction`]): for the position
        // task at every observed tick (eq. 12 as written generates too, wherever the
        // joints are fast: `run_singular.rs`, the folded 3-link arm); for the pose task
        // near a singular configuration, where the loop is regularised (this tick or
        // the last one) or within twice the threshold of it.
        let near = self.pose.is_none()
            || self.regularised
            || self.passivity.was_regularised()
            || self.conditioning < 2.0 * self.threshold;
        // A torque the check after this stage will refuse (E1010) is not predicted
        // from; nor is a period the model cannot integrate (a number that overflows
        // on the way): the prediction is then absent, the observer falls back on the
        // last period's generation, and the torque check still guards the command.
        let admissible = safety::first_inadmissible(&self.torque, TORQUE_LIMIT).is_none();
        let predicted = if near && admissible && self.period > 0.0 {
            // The velocity stage 5 will take the saturation's power with.
            self.saturation_rate(input.qd);
            if self.pose.is_some() {
                self.pose_prediction(input, kinetic)
            } else {
                let mut sensed = Vector3::zeros();
                if self.force_sensing {
                    for i in 0..self.space {
                        sensed[i] = input.interface_force[i];
                    }
                }
                let mobility = (self.mobility, self.mobility_shift);
                let command = prediction::HeldCommand {
                    layout: singular::Layout::position(self.space),
                    q: input.q,
                    qd: input.qd,
                    torque: &self.torque,
                    effort: &self.effort,
                    rate: &self.saturation.rate,
                    sensed,
                    force: self.loop_force,
                    joint_torque: if redundant {
                        &self.joint_and_guard_torque
                    } else {
                        &self.joint_field_torque
                    },
                    x: self.report.x,
                    orientation: nalgebra::UnitQuaternion::identity(),
                    kinetic,
                    mobility: redundant.then_some((&mobility.0, mobility.1)),
                    mass: &self.mass,
                    base: self.base,
                    period: self.period,
                };
                self.predictor
                    .held_generation(&self.chain, &mut self.ws, &mut self.probe, &command)
                    .ok()
                    .filter(|g| g.is_finite())
            }
        } else {
            None
        };
        self.report.predicted_generation = predicted;
        let seen = passivity::Observation {
            predicted,
            storage: kinetic + self.report.field_potential,
            kinetic,
            port_power,
            hold_exchange: self.report.hold_exchange,
            regularised: self.regularised,
        };
        let beta = self.passivity.observe(&seen);
        if beta > 0.0 {
            // τ_pc = −β I(q) q̇.
            let inertia = self.ws.mass_matrix();
            for (i, tau) in self.torque.iter_mut().enumerate() {
                let mut t = 0.0;
                for (j, rate) in input.qd.iter().enumerate() {
                    t += inertia[(i, j)] * rate;
                }
                *tau -= beta * t;
            }
            self.report.passivity_damping = beta;
            self.report.passivity_excess = self.passivity.excess();
        }
    }

    /// Stage 5: the effort limits ([`saturate`]): the nearest torque to the command
    /// within `|τ_i| ≤` the joint's effort limit whose power on the closed loop (at the
    /// loop's velocity `w = I⁻¹ B q̇`, from the measured joint velocity `qd`) is at
    /// most the command's, so saturation never makes a passive command active; with
    /// `qd` `None` (the measured state was refused) each torque is clamped on its own.
    /// Records the joints whose torque it changed. The checks of
    /// [`Controller::finish_tick`] run before it, so every torque it sees is finite.
    pub fn stage_saturate(&mut self, qd: Option<&[f64]>) {
        self.saturate(qd);
    }

    /// Starts observing a phase with the passivity observer of [`passivity`] when it
    /// is `passive` (no active source), at the control period `dt` (s); otherwise the
    /// observer is off for the phase. Off until called (`imp serve`, a bare tick).
    /// The hold exchange ([`hold`]) starts afresh: the phase's first tick changes the
    /// fields, which is no hold.
    /// It also tells the controller its period, with which the singular
    /// regularisation pays for ε's growth over each held period
    /// ([`singular::regularisation`]).
    pub fn begin_passivity_phase(&mut self, passive: bool, dt: f64) {
        self.passivity.begin_phase(passive, dt);
        self.hold_exchange.reset();
        self.period = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
    }

    /// The error allowance, J, of the energy the observer measures (the simulator's
    /// summed integration error estimate of the phase so far).
    pub fn allow_passivity_error(&mut self, allowance: f64) {
        self.passivity.allow(allowance);
    }

    /// Forgets saturation counts (at the start of a run).
    pub fn reset_counts(&mut self) {
        self.saturation_count.iter_mut().for_each(|c| *c = 0);
    }
}

/// τ = I(q) y, the last product of eq. (12), into `torque` (one per joint): the
/// joint accelerations `y` (the first n of a 3- or 6-vector) weighted by the
/// joint-space inertia, summed in joint order.
fn inertia_times(
    inertia: &nalgebra::DMatrix<f64>,
    y: &impl std::ops::Index<usize, Output = f64>,
    torque: &mut [f64],
) {
    for (i, tau) in torque.iter_mut().enumerate() {
        let mut t = 0.0;
        for j in 0..inertia.ncols() {
            t += inertia[(i, j)] * y[j];
        }
        *tau = t;
    }
}
