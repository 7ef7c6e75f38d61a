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
//! 4. [`Controller::stage_saturate`]: clamping at the effort limits, recorded.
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
pub mod safety;

pub use damped::{DAMPING_THRESHOLD, damping_shift, eigenvalue_range};
pub use safety::{FORCE_LIMIT, Fault, SAFE_DAMPING_RATE, STATE_LIMIT, StateSlot, TORQUE_LIMIT};

use nalgebra::{Dyn, Matrix3, OMatrix, U3, Vector3};

use crate::field::{FieldSet, FieldState};
use crate::robot::{self, Chain, RobotError, Workspace};
use damped::{pad_unused, shifted_solve};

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
    /// The diagonal shift μ² used to invert J Jᵀ (square arms, m²) or W
    /// (redundant arms, 1/kg); zero away from singular configurations.
    pub damping_shift: f64,
    /// Whether any joint torque was clamped at its effort limit this tick.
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
    joint_field_torque: Vec<f64>,
    scratch: Vec<f64>,
    torque: Vec<f64>,
    /// The gravity torque S(q) of the last state that passed the checks, N·m or N:
    /// the command held when a measured state is refused.
    hold: Vec<f64>,
    saturation_count: Vec<u64>,
    report: TickReport,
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
            joint_field_torque: vec![0.0; n],
            scratch: vec![0.0; n],
            torque: vec![0.0; n],
            hold: vec![0.0; n],
            saturation_count: vec![0; n],
            report: TickReport::default(),
            chain,
        })
    }

    /// The controller's model of the arm.
    pub fn chain(&self) -> &Chain {
        &self.chain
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

    /// Per joint, the number of ticks in which its torque was clamped.
    pub fn saturation_count(&self) -> &[u64] {
        &self.saturation_count
    }

    /// What the last tick computed.
    pub fn report(&self) -> &TickReport {
        &self.report
    }

    /// One control tick: all four stages with their checks. Returns the report;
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
            ]
            .into_iter()
            .find_map(|(slot, values)| {
                safety::first_inadmissible(values, slot.limit())
                    .map(|(index, value)| Fault::State { slot, index, value })
            });
        if let Some(fault) = fault {
            self.torque.copy_from_slice(&self.hold);
            self.report.fault = Some(fault);
            self.stage_saturate();
            return Ok(false);
        }
        self.stage_kinematics(input.q, input.qd)?;
        self.hold.copy_from_slice(self.ws.gravity().as_slice());
        Ok(true)
    }

    /// The second half of a tick, after [`Controller::begin_tick`] accepted the
    /// state: stages 2–4, with the field force and the torque checked. On a fault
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
        self.stage_fields(fields, input);
        if let Some(fault) = self.check_fields(fields, input) {
            self.command_safe(input.qd, fault);
            return Ok(());
        }
        self.stage_impedance(input.q, input.interface_force)?;
        if let Some((joint, value)) = safety::first_inadmissible(&self.torque, TORQUE_LIMIT) {
            self.command_safe(input.qd, Fault::Torque { joint, value });
            return Ok(());
        }
        self.stage_saturate();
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
        if force_ok && torque_ok {
            return None;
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
        self.report.field_potential = 0.0;
        self.report.fault = Some(fault);
        self.stage_saturate();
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
        Ok(())
    }

    /// Stage 2: superposition of every active field at the model's end-point state.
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
        let joint_potential =
            fields.joint_torque_and_potential(input.q, input.qd, &mut self.joint_field_torque);
        self.report.field_potential = task_potential + joint_potential;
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
    ///   `J⁻ᵀ τ_joint`, the cartesian image of their potential, and join F.
    /// * **Redundant arms** (more joints than coordinates): J⁻¹ does not exist, but
    ///   the mobility does. From eqs. (13)–(17), `q̇ = Y h` with `Y = I⁻¹`,
    ///   `h = Jᵀ p`, and the end-point mobility `W = J Y Jᵀ` gives `V = W p`; at rest
    ///   an end-point force f produces the acceleration `W f` (Appendix I). The
    ///   end-point force that produces `a − G` is therefore `f = W⁻¹ (a − G)`, whose
    ///   joint torque is `Jᵀ f` (`T = Jᵀ F`, Appendix I): `I J⁻¹` becomes `Jᵀ W⁻¹`,
    ///   and indeed `J I⁻¹ Jᵀ W⁻¹ = 1`. For square J, `Jᵀ W⁻¹ = I J⁻¹` exactly.
    ///   The joint-space fields act through the dynamically consistent null-space
    ///   projector `N = 1 − Jᵀ J̄ᵀ` with `J̄ = I⁻¹ Jᵀ W⁻¹`: since `J I⁻¹ N = 0`, the
    ///   torque `N τ_joint` changes no end-point acceleration.
    ///
    /// Near singular configurations J Jᵀ (square) or W (redundant) is inverted with
    /// the damping of [`DAMPING_THRESHOLD`], so no NaN can arise.
    ///
    /// # Errors
    ///
    /// [`RobotError::SingularInertia`] when the model's inertia is not positive definite.
    pub fn stage_impedance(
        &mut self,
        q: &[f64],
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
        let has_joint_fields = self.joint_field_torque.iter().any(|t| *t != 0.0);

        let shift;
        if n == space {
            // A = J Jᵀ, padded on unused axes.
            let mut jp = Matrix3::<f64>::zeros();
            for i in 0..space {
                for j in 0..n {
                    jp[(i, j)] = self.jacobian[(i, j)];
                }
            }
            for i in space..3 {
                jp[(i, i)] = 1.0;
            }
            let mut a = jp * jp.transpose();
            pad_unused(&mut a, space);
            shift = damping_shift(&a);
            let lu = jp.lu();
            // The joint-space fields as an end-point force f_j = J⁻ᵀ τ_joint.
            if has_joint_fields {
                let tau = Vector3::from_fn(|i, _| {
                    if i < n {
                        self.joint_field_torque[i]
                    } else {
                        0.0
                    }
                });
                let f_joint = if shift == 0.0 {
                    jp.transpose()
                        .lu()
                        .solve(&tau)
                        .unwrap_or_else(Vector3::zeros)
                } else {
                    shifted_solve(&a, shift, &(jp * tau))
                };
                let mut f_joint = f_joint;
                for i in space..3 {
                    f_joint[i] = 0.0;
                }
                self.report.field_force += f_joint;
            }
            let accel = (self.report.field_force + sensed).component_div(&self.mass) - drift;
            let y = if shift == 0.0 {
                lu.solve(&accel).unwrap_or_else(Vector3::zeros)
            } else {
                jp.transpose() * shifted_solve(&a, shift, &accel)
            };
            for i in 0..n {
                self.scratch[i] = y[i];
            }
            // τ = I y.
            let inertia = self.ws.mass_matrix();
            for i in 0..n {
                let mut t = 0.0;
                for j in 0..n {
                    t += inertia[(i, j)] * self.scratch[j];
                }
                self.torque[i] = t;
            }
        } else {
            let mut w = *robot::mobility(&self.chain, &mut self.ws, q)?;
            for i in space..3 {
                for j in 0..3 {
                    w[(i, j)] = 0.0;
                    w[(j, i)] = 0.0;
                }
            }
            pad_unused(&mut w, space);
            shift = damping_shift(&w);
            let accel = (self.report.field_force + sensed).component_div(&self.mass) - drift;
            let f = shifted_solve(&w, shift, &accel);
            for i in 0..n {
                let mut t = 0.0;
                for r in 0..space {
                    t += self.jacobian[(r, i)] * f[r];
                }
                self.torque[i] = t;
            }
            if has_joint_fields {
                // N τ_j = τ_j − Jᵀ W⁻¹ J I⁻¹ τ_j.
                self.scratch.copy_from_slice(&self.joint_field_torque);
                robot::solve_mass_matrix(&self.chain, &mut self.ws, q, &mut self.scratch)?;
                let mut jz = Vector3::zeros();
                for r in 0..space {
                    for j in 0..n {
                        jz[r] += self.jacobian[(r, j)] * self.scratch[j];
                    }
                }
                let lambda_jz = shifted_solve(&w, shift, &jz);
                for i in 0..n {
                    let mut back = 0.0;
                    for r in 0..space {
                        back += self.jacobian[(r, i)] * lambda_jz[r];
                    }
                    self.torque[i] += self.joint_field_torque[i] - back;
                }
            }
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
        self.report.damping_shift = shift;
        Ok(())
    }

    /// Stage 4: clamps each torque to ±its effort limit and records the clamping.
    /// The checks of [`Controller::finish_tick`] run before it, so every torque it
    /// sees is finite.
    pub fn stage_saturate(&mut self) {
        let mut saturated = false;
        for i in 0..self.torque.len() {
            let limit = self.effort[i];
            let t = self.torque[i];
            let clamped = t.clamp(-limit, limit);
            if clamped != t {
                saturated = true;
                self.saturation_count[i] += 1;
            }
            self.torque[i] = clamped;
        }
        self.report.saturated = saturated;
    }

    /// Forgets saturation counts (at the start of a run).
    pub fn reset_counts(&mut self) {
        self.saturation_count.iter_mut().for_each(|c| *c = 0);
    }
}
