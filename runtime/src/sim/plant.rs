//! The plant: the real arm (its own parameters, the workpiece at its tip), a continuous
//! system sampled by the controller, integrated by the classical fourth-order
//! Runge–Kutta method with the controller's torque held over each control period
//! (zero-order hold), sub-stepped for stiff walls; joint ranges are stiff, damped
//! stops that the plant enforces.
//!
//! Why RK4 with a held torque: a digital controller computes its torque once per
//! period `dt` and holds it; between ticks the arm moves as the continuous system
//! `I(q) q̈ + c(q, q̇) + S(q) + V(q̇) = τ_k + Jᵀ F_ext + τ_stops` (eq. 11 with the
//! environment through Jᵀ, Appendix I). Integrating that system accurately, rather
//! than at the control period by a first-order method, keeps the simulator from
//! moving the paper's results: its local error is O(h⁵), so on the paper's step the
//! path agrees with an independent RK4 reference to far below a micrometre
//! (`runtime/tests/run_plant.rs`). Walls and joint stops are re-evaluated at every
//! stage; the noise force is held over the period like the torque.
//!
//! **Joint stops.** A joint with a finite range `[lower, upper]` meets a one-sided
//! spring–damper beyond it: with penetration `δ = q − upper > 0` (or `lower − q`) the
//! stop applies `τ = −(k δ + c q̇)⁺` towards the range (it pushes, never pulls), with
//! stored energy `½ k δ²`. Its stiffness is chosen from the sub-step `h` and the
//! joint's inertia `I_jj` (the mass-matrix diagonal at the start): `k = I_jj (Ω/h)²`
//! with `Ω = STOP_OMEGA_STEP`, critically damped, `c = 2 √(k I_jj)`, so that the stop
//! is as stiff as RK4 integrates faithfully at that step (RK4 is stable to ωh ≈ 2.8).
//!
//! **The stop's unsensed work.** The controller does not sense a stop's torque τ_s.
//! Eq. (12) shapes the arm to the commanded inertia for the forces it senses only
//! (the fields' F, the interface force F_int); a torque it does not sense reaches the
//! arm through the arm's own inertia, `q̈ = … + I⁻¹ τ_s`. The loop's storage is
//! `E = ½ q̇ᵀ B q̇ + U` with the loop's inertia B (`controller::singular`: `Jᵀ M J + ε I`
//! for a square arm, (R); `Jᵀ Λ̂ J`'s complement `Jᵀ M J + P_μ + ε I` with
//! `P_μ = I − Jᵀ Λ_μ J` for a redundant arm, (R')), so the stop changes it at the rate
//! `q̇ᵀ B I⁻¹ τ_s`, and its own elastic energy `½ k δ²` at `−q̇ᵀ τ_s` less its
//! dissipation `c q̇²`. What is left,
//!
//! ```text
//! P_s = q̇ᵀ (B I⁻¹ − 1) τ_s
//!     = vᵀ M (J a_s) − vᵀ Λ_μ (J a_s) + ε q̇ᵀ τ_s,     a_s = I⁻¹ τ_s,
//! ```
//!
//! is the power the stop exchanges with the loop through a port that is not passive
//! (for a square arm `vᵀ Λ J a_s = q̇ᵀ τ_s` exactly, and `P_s = vᵀ M J a_s + (ε − 1)
//! q̇ᵀ τ_s`): it is zero only where the loop's inertia is the arm's (`B = I`). The plant
//! integrates `P_s` per joint over every sub-step by the RK4 weights of its stages
//! ([`Plant::stop_work`]), from its own I and J and the loop's M, ε and μ² of the
//! last tick ([`Plant::with_loop`], [`Plant::set_loop`]); the energy verdict counts
//! that work as supplied by the stop and names it (W0560). With the orientation
//! commanded the task rows are the pose's and M its `diag(m, I)`, with Λ_μ formed in
//! the mass-scaled coordinates of `controller::singular`. Assumed: the controller's
//! model is the plant's arm (a model error is an active source anyway); a held
//! workpiece's mass joins the kinetic term but not the controller's Λ_μ.
//!
//! **Error estimate.** Each sub-step also forms the second-order midpoint solution
//! `y + h k₂` from the same stages; the difference to the RK4 result, mapped to the
//! end-point by J (`δx = J δq`, `δv = J δq̇`), is an upper estimate of the step's
//! error (it is O(h³), RK4's is O(h⁵)), which the energy verdict turns into joules.

use nalgebra::{SMatrix, SVector, Vector3};

use crate::robot::{self, Chain, Gyration, RobotError, Workspace};
use crate::world::Environment;

/// The largest ω·h a sub-step may take for the stiffest wall, ω = √(k · λ_max(W)).
pub const WALL_OMEGA_STEP: f64 = 0.1;

/// At most this many sub-steps per control step.
pub const MAX_SUBSTEPS: usize = 64;

/// The ω·h of a joint stop at the sub-step h (see the module documentation).
pub const STOP_OMEGA_STEP: f64 = 0.3;

/// The real arm and its state.
#[derive(Clone, Debug)]
pub struct Plant {
    chain: Chain,
    ws: Workspace,
    base: Vector3<f64>,
    space: usize,
    /// Joint positions and velocities, rad (m) and rad/s (m/s).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// Joint ranges (lower, upper), rad or m; infinite when none.
    limits: Vec<(f64, f64)>,
    /// Per joint, the stop stiffness (N·m/rad or N/m) and damping (N·m·s/rad or N·s/m).
    stops: Vec<(f64, f64)>,
    total_torque: Vec<f64>,
    /// The generalized momentum I(q) q̇ across a payload change.
    momentum: Vec<f64>,
    // RK4 stages: rates of q and q̇ at each stage, and the stage state.
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    stage_q: Vec<f64>,
    stage_qd: Vec<f64>,
    /// RK4 minus midpoint over the last control step, summed over sub-steps.
    error_q: Vec<f64>,
    error_qd: Vec<f64>,
    substeps: usize,
    /// The sub-steps the stiffest wall asked for before the [`MAX_SUBSTEPS`] cap.
    substeps_needed: f64,
    /// An external torque on the end-point held over the next step (the world's
    /// noise torque), N·m, world frame; it reaches the joints as `J_ωᵀ τ_ext`.
    pub external_torque: Vector3<f64>,
    /// The loop the stop's unsensed work is measured against (module documentation).
    shape: LoopShape,
    /// Per joint: the stop's torque at the current stage, N·m or N; the stop's
    /// unsensed work over the last step, J; a column of I⁻¹ (scratch).
    stop_torque: Vec<f64>,
    stop_work: Vec<f64>,
    column: Vec<f64>,
    /// The sub-step of the step being taken, s.
    h: f64,
}

/// The closed loop as the stop's port reads it (see the module documentation).
#[derive(Clone, Debug, Default)]
struct LoopShape {
    /// Per task coordinate: its row of the plant's 6 × n Jacobian (0–2 position,
    /// 3–5 angular velocity), the commanded mass (kg) or inertia (kg·m²), and the
    /// scale of the coordinates the damping shift μ² is in (1 for the position task,
    /// whose μ² is in 1/kg; √M for the pose task, whose μ² is dimensionless).
    rows: Vec<(usize, f64, f64)>,
    /// The regulariser's ε and the damping shift μ² of the last tick, and the mass of
    /// a held workpiece, kg (it joins the position rows' kinetic term).
    epsilon: f64,
    shift: f64,
    workpiece: f64,
}

/// The most task coordinates (the pose in space).
const TASK_ROWS: usize = 6;

impl Plant {
    /// The plant `chain` at state (`q`, `qd`), without joint stops (see
    /// [`Plant::with_limits`]).
    pub fn new(chain: Chain, base: Vector3<f64>, space: usize, q: &[f64], qd: &[f64]) -> Self {
        let n = chain.n_joints();
        let zeros = || vec![0.0; n];
        Self {
            ws: Workspace::new(&chain),
            chain,
            base,
            space,
            q: q.to_vec(),
            qd: qd.to_vec(),
            limits: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
            stops: vec![(0.0, 0.0); n],
            total_torque: zeros(),
            momentum: zeros(),
            kq: [zeros(), zeros(), zeros(), zeros()],
            kv: [zeros(), zeros(), zeros(), zeros()],
            stage_q: zeros(),
            stage_qd: zeros(),
            error_q: zeros(),
            error_qd: zeros(),
            substeps: 1,
            substeps_needed: 1.0,
            external_torque: Vector3::zeros(),
            shape: LoopShape::default(),
            stop_torque: zeros(),
            stop_work: zeros(),
            column: zeros(),
            h: 0.0,
        }
    }

    /// Gives the plant the loop its stops' unsensed work is measured against (module
    /// documentation): per task coordinate, its row of the 6 × n Jacobian, the
    /// commanded mass or inertia and the scale of the damping shift's coordinates. At
    /// most six rows are kept; without any the work is not measured (zero).
    pub fn with_loop(mut self, rows: &[(usize, f64, f64)]) -> Self {
        self.shape.rows = rows
            .iter()
            .copied()
            .filter(|(row, _, _)| *row < TASK_ROWS)
            .take(TASK_ROWS)
            .collect();
        self
    }

    /// The loop's regulariser ε, damping shift μ² (`TickReport::added_inertia`,
    /// `TickReport::damping_shift`) and held workpiece mass (kg) for the next step.
    pub fn set_loop(&mut self, epsilon: f64, shift: f64, workpiece: f64) {
        self.shape.epsilon = epsilon;
        self.shape.shift = shift;
        self.shape.workpiece = workpiece;
    }

    /// Per joint, the work its stop did on the loop over the last [`Plant::step`]
    /// through the port the controller does not sense, J (module documentation);
    /// zero for a joint whose stop did not touch.
    pub fn stop_work(&self) -> &[f64] {
        &self.stop_work
    }

    /// The real arm.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The joint ranges (lower, upper), rad or m; infinite where a joint has none.
    pub fn limits(&self) -> &[(f64, f64)] {
        &self.limits
    }

    /// Gives the joints their ranges (lower, upper), rad or m, enforced as stops once
    /// [`Plant::choose_substeps`] has sized them.
    pub fn with_limits(mut self, limits: &[(f64, f64)]) -> Self {
        for (slot, limit) in self.limits.iter_mut().zip(limits) {
            *slot = *limit;
        }
        self
    }

    /// Chooses the number of sub-steps per control step of `dt` s so that the
    /// stiffest wall (N/m) is resolved: `ω h ≤ WALL_OMEGA_STEP` with
    /// `ω = √(k · 2 λ_max(W))` at the current configuration (the factor 2 is
    /// margin for configurations where the arm is lighter at the tip); then sizes
    /// the joint stops for that sub-step.
    ///
    /// # Errors
    ///
    /// As [`robot::gyration`].
    pub fn choose_substeps(&mut self, dt: f64, wall_stiffness: f64) -> Result<usize, RobotError> {
        self.substeps = 1;
        if wall_stiffness > 0.0 {
            let g: &Gyration = robot::gyration(&self.chain, &mut self.ws, &self.q)?;
            let mobility = g.eigenvalues.max().max(0.0);
            let omega = (wall_stiffness * 2.0 * mobility).sqrt();
            let needed = (omega * dt / WALL_OMEGA_STEP).ceil();
            self.substeps_needed = needed;
            if needed.is_finite() && needed > 1.0 {
                self.substeps = (needed as usize).min(MAX_SUBSTEPS);
            }
        }
        let h = dt / self.substeps as f64;
        let inertia = robot::mass_matrix(&self.chain, &mut self.ws, &self.q)?;
        for (j, stop) in self.stops.iter_mut().enumerate() {
            let (lower, upper) = self.limits[j];
            *stop = if lower.is_finite() || upper.is_finite() {
                let i = inertia[(j, j)].max(f64::MIN_POSITIVE);
                let k = i * (STOP_OMEGA_STEP / h).powi(2);
                (k, 2.0 * (k * i).sqrt())
            } else {
                (0.0, 0.0)
            };
        }
        Ok(self.substeps)
    }

    /// Sub-steps per control step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The sub-steps per control step the stiffest wall needs by the criterion of
    /// [`Plant::choose_substeps`], before the cap of [`MAX_SUBSTEPS`].
    pub fn substeps_needed(&self) -> f64 {
        self.substeps_needed
    }

    /// The real arm's workspace: the robot results of the last evaluation.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Takes over the results `source` holds when it belongs to the same chain (see
    /// [`Workspace::copy_results_from`]); returns whether it did.
    pub fn copy_results_from(&mut self, source: &Workspace) -> bool {
        self.ws.copy_results_from(source)
    }

    /// The stop stiffness and damping of each joint (zero for a joint without range).
    pub fn stops(&self) -> &[(f64, f64)] {
        &self.stops
    }

    /// The real end-point position (m) and velocity (m/s) at the current state.
    ///
    /// # Errors
    ///
    /// As [`robot::jacobian`].
    pub fn end_point(&mut self) -> Result<(Vector3<f64>, Vector3<f64>), RobotError> {
        let j = robot::jacobian(&self.chain, &mut self.ws, &self.q)?;
        let mut v = Vector3::zeros();
        for (c, qd) in self.qd.iter().enumerate() {
            for r in 0..self.space {
                v[r] += j[(r, c)] * qd;
            }
        }
        let mut x = self.ws.tip_position() + self.base;
        for i in self.space..3 {
            x[i] = 0.0;
        }
        Ok((x, v))
    }

    /// The end-point's orientation (world ← end-point) and angular velocity (rad/s,
    /// world axes) at the state of the last [`Plant::end_point`] (issue 12).
    pub fn end_point_rotation(&self) -> (nalgebra::UnitQuaternion<f64>, Vector3<f64>) {
        let j = self.ws.angular_jacobian();
        let mut omega = Vector3::zeros();
        for (c, qd) in self.qd.iter().enumerate() {
            for r in 0..3 {
                omega[r] += j[(r, c)] * qd;
            }
        }
        (self.ws.tip_orientation().quaternion, omega)
    }

    /// The elastic energy stored in the joint stops at the current state, J.
    pub fn stop_potential(&self) -> f64 {
        self.q
            .iter()
            .zip(&self.limits)
            .zip(&self.stops)
            .map(|((q, (lower, upper)), (k, _))| {
                let depth = (q - upper).max(lower - q).max(0.0);
                0.5 * k * depth * depth
            })
            .sum()
    }

    /// The error estimate of the last [`Plant::step`] mapped to the end-point at the
    /// current state: (`δx` m, `δv` m/s), world frame (see the module documentation).
    ///
    /// # Errors
    ///
    /// As [`robot::jacobian`].
    pub fn error_estimate(&mut self) -> Result<(Vector3<f64>, Vector3<f64>), RobotError> {
        let j = robot::jacobian(&self.chain, &mut self.ws, &self.q)?;
        let (mut dx, mut dv) = (Vector3::zeros(), Vector3::zeros());
        for c in 0..self.q.len() {
            for r in 0..self.space {
                dx[r] += j[(r, c)] * self.error_q[c];
                dv[r] += j[(r, c)] * self.error_qd[c];
            }
        }
        Ok((dx, dv))
    }

    /// Changes the payload at the tip (issue 13 §5): the plant's chain becomes
    /// `chain` (the same arm with another tip mass) and `chain` the one it was.
    /// Returns the kinetic energy the change took out of the plant, J.
    ///
    /// A grasp (`capture`) of a workpiece at rest is an inelastic impact at the tip:
    /// the impulse P acts on the arm and the workpiece alone, so the generalized
    /// momentum is conserved, `I_new(q) q̇⁺ = I_old(q) q̇⁻` (with `I_new = I_old +
    /// m_w Jᵀ J`), and the energy lost is `½ q̇⁻ᵀ I_old q̇⁻ − ½ q̇⁺ᵀ I_new q̇⁺`, for a
    /// hand of effective mass m_h along its velocity v the closed form
    /// `½ m_h m_w / (m_h + m_w) v²`. A release takes no impulse: q̇ is kept and the
    /// workpiece leaves with its own kinetic energy `½ m_w v²`. Allocates nothing.
    ///
    /// # Errors
    ///
    /// As [`robot::mass_matrix`] and [`robot::solve_mass_matrix`].
    pub fn change_payload(&mut self, chain: &mut Chain, capture: bool) -> Result<f64, RobotError> {
        let before = self.kinetic_energy()?;
        let i = robot::mass_matrix(&self.chain, &mut self.ws, &self.q)?;
        for (r, p) in self.momentum.iter_mut().enumerate() {
            *p = self
                .qd
                .iter()
                .enumerate()
                .map(|(c, qd)| i[(r, c)] * qd)
                .sum();
        }
        std::mem::swap(&mut self.chain, chain);
        if capture {
            self.qd.copy_from_slice(&self.momentum);
            robot::solve_mass_matrix(&self.chain, &mut self.ws, &self.q, &mut self.qd)?;
        }
        Ok(before - self.kinetic_energy()?)
    }

    /// The plant's kinetic energy ½ q̇ᵀ I(q) q̇, J.
    ///
    /// # Errors
    ///
    /// As [`robot::mass_matrix`].
    pub fn kinetic_energy(&mut self) -> Result<f64, RobotError> {
        let i = robot::mass_matrix(&self.chain, &mut self.ws, &self.q)?;
        let mut energy = 0.0;
        for (r, qr) in self.qd.iter().enumerate() {
            for (c, qc) in self.qd.iter().enumerate() {
                energy += 0.5 * qr * i[(r, c)] * qc;
            }
        }
        Ok(energy)
    }

    /// The rates at the stage state (`stage_q`, `stage_qd`) into stage `k`: q̇ and
    /// q̈ under the held `torque` and `extra` force, the walls and the stops.
    fn rates(
        &mut self,
        k: usize,
        torque: &[f64],
        env: &Environment,
        extra: Vector3<f64>,
    ) -> Result<(), RobotError> {
        let n = self.q.len();
        robot::jacobian(&self.chain, &mut self.ws, &self.stage_q)?;
        let external = if env.walls.is_empty() {
            extra
        } else {
            let j = self.ws.jacobian();
            let mut x = self.ws.tip_position() + self.base;
            let mut v = Vector3::zeros();
            for c in 0..n {
                for r in 0..self.space {
                    v[r] += j[(r, c)] * self.stage_qd[c];
                }
            }
            for i in self.space..3 {
                x[i] = 0.0;
            }
            env.wall_force(&x, &v) + extra
        };
        // τ + Jᵀ F_ext + J_ωᵀ τ_ext (Appendix I) + the stops.
        let j = self.ws.jacobian();
        for c in 0..n {
            let mut t = torque[c];
            for r in 0..self.space {
                t += j[(r, c)] * external[r];
            }
            for r in 0..3 {
                t += j[(3 + r, c)] * self.external_torque[r];
            }
            let (lower, upper) = self.limits[c];
            let (stiffness, damping) = self.stops[c];
            let (q, qd) = (self.stage_q[c], self.stage_qd[c]);
            self.stop_torque[c] = if q > upper {
                -(stiffness * (q - upper) + damping * qd).max(0.0)
            } else if q < lower {
                (stiffness * (lower - q) - damping * qd).max(0.0)
            } else {
                0.0
            };
            self.total_torque[c] = t + self.stop_torque[c];
        }
        let qdd = robot::forward_dynamics(
            &self.chain,
            &mut self.ws,
            &self.stage_q,
            &self.stage_qd,
            &self.total_torque,
        )?;
        self.kq[k].copy_from_slice(&self.stage_qd);
        self.kv[k].copy_from_slice(qdd.as_slice());
        if self.stop_torque.iter().any(|t| *t != 0.0) && !self.shape.rows.is_empty() {
            // RK4's weights 1, 2, 2, 1 (over 6) of the stages' powers.
            let weight = [1.0, 2.0, 2.0, 1.0][k] * self.h / 6.0;
            self.add_stop_work(weight)?;
        }
        Ok(())
    }

    /// Adds `weight` (s) times each stop's unsensed power `P_s` at the stage state
    /// (module documentation) to [`Plant::stop_work`]. Allocates nothing: the task
    /// rows are padded to six, with the identity in the unused ones.
    fn add_stop_work(&mut self, weight: f64) -> Result<(), RobotError> {
        let n = self.q.len();
        let d = self.shape.rows.len();
        let (epsilon, shift) = (self.shape.epsilon, self.shape.shift);
        let mass_of = |row: usize, mass: f64, workpiece: f64| {
            if row < 3 { mass + workpiece } else { mass }
        };
        // The task velocity V = J_d q̇, and for a redundant arm the loop's damped task
        // inertia in the shift's coordinates, (Ŵ + μ²)⁻¹ with Ŵ = Ĵ I⁻¹ Ĵᵀ, Ĵ = S J_d.
        let mut velocity = SVector::<f64, TASK_ROWS>::zeros();
        for (k, (row, _, _)) in self.shape.rows.iter().enumerate() {
            let j = self.ws.jacobian();
            velocity[k] = (0..n).map(|c| j[(*row, c)] * self.stage_qd[c]).sum();
        }
        let redundant = n > d;
        let mut inertia = SMatrix::<f64, TASK_ROWS, TASK_ROWS>::identity();
        if redundant {
            let mut mobility = SMatrix::<f64, TASK_ROWS, TASK_ROWS>::identity();
            for a in 0..d {
                let (row_a, _, scale_a) = self.shape.rows[a];
                for c in 0..n {
                    self.column[c] = scale_a * self.ws.jacobian()[(row_a, c)];
                }
                robot::solve_mass_matrix(
                    &self.chain,
                    &mut self.ws,
                    &self.stage_q,
                    &mut self.column,
                )?;
                for b in 0..d {
                    let (row_b, _, scale_b) = self.shape.rows[b];
                    let j = self.ws.jacobian();
                    mobility[(b, a)] =
                        scale_b * (0..n).map(|c| j[(row_b, c)] * self.column[c]).sum::<f64>();
                }
            }
            for a in 0..d {
                mobility[(a, a)] += shift;
            }
            let mobility = 0.5 * (mobility + mobility.transpose());
            inertia = mobility
                .cholesky()
                .map_or_else(|| SMatrix::from_element(f64::NAN), |c| c.inverse());
        }
        for joint in 0..n {
            let torque = self.stop_torque[joint];
            if torque == 0.0 {
                continue;
            }
            // a_s = I⁻¹ e_joint τ_s and its task image J_d a_s.
            self.column.iter_mut().for_each(|a| *a = 0.0);
            self.column[joint] = torque;
            robot::solve_mass_matrix(&self.chain, &mut self.ws, &self.stage_q, &mut self.column)?;
            let mut image = SVector::<f64, TASK_ROWS>::zeros();
            let j = self.ws.jacobian();
            for (k, (row, _, _)) in self.shape.rows.iter().enumerate() {
                image[k] = (0..n).map(|c| j[(*row, c)] * self.column[c]).sum();
            }
            let kinetic: f64 = self
                .shape
                .rows
                .iter()
                .enumerate()
                .map(|(k, (row, mass, _))| {
                    mass_of(*row, *mass, self.shape.workpiece) * velocity[k] * image[k]
                })
                .sum();
            let own = torque * self.stage_qd[joint];
            let power = if redundant {
                let scale = SVector::<f64, TASK_ROWS>::from_fn(|k, _| {
                    self.shape.rows.get(k).map_or(0.0, |(_, _, s)| *s)
                });
                let scaled_v = velocity.component_mul(&scale);
                let scaled_image = image.component_mul(&scale);
                kinetic - scaled_v.dot(&(inertia * scaled_image)) + epsilon * own
            } else {
                kinetic + (epsilon - 1.0) * own
            };
            if power.is_finite() {
                self.stop_work[joint] += weight * power;
            }
        }
        Ok(())
    }

    /// Advances the state by `dt` s under joint torques `torque` (held constant) and
    /// an external end-point force: the walls of `env` (re-evaluated at every stage)
    /// plus `extra` (held constant, e.g. the noise force). Classical RK4 per sub-step.
    ///
    /// # Errors
    ///
    /// As [`robot::forward_dynamics`].
    pub fn step(
        &mut self,
        dt: f64,
        torque: &[f64],
        env: &Environment,
        extra: Vector3<f64>,
    ) -> Result<(), RobotError> {
        let h = dt / self.substeps as f64;
        self.h = h;
        let n = self.q.len();
        self.stop_work.iter_mut().for_each(|w| *w = 0.0);
        self.error_q.iter_mut().for_each(|e| *e = 0.0);
        self.error_qd.iter_mut().for_each(|e| *e = 0.0);
        for _ in 0..self.substeps {
            // Stage k's state is y + a_k h k_{k−1}, with a = (0, ½, ½, 1).
            for (k, a) in [0.0, 0.5, 0.5, 1.0].into_iter().enumerate() {
                for c in 0..n {
                    let (dq, dv) = if k == 0 {
                        (0.0, 0.0)
                    } else {
                        (self.kq[k - 1][c], self.kv[k - 1][c])
                    };
                    self.stage_q[c] = self.q[c] + a * h * dq;
                    self.stage_qd[c] = self.qd[c] + a * h * dv;
                }
                self.rates(k, torque, env, extra)?;
            }
            for c in 0..n {
                let dq =
                    (self.kq[0][c] + 2.0 * self.kq[1][c] + 2.0 * self.kq[2][c] + self.kq[3][c])
                        / 6.0;
                let dv =
                    (self.kv[0][c] + 2.0 * self.kv[1][c] + 2.0 * self.kv[2][c] + self.kv[3][c])
                        / 6.0;
                self.error_q[c] += h * (dq - self.kq[1][c]);
                self.error_qd[c] += h * (dv - self.kv[1][c]);
                self.q[c] += h * dq;
                self.qd[c] += h * dv;
            }
        }
        Ok(())
    }
}
