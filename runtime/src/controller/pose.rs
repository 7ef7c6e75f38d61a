//! Eq. (12) with orientation: the end-point as a rigid body of apparent inertia
//! M = diag(m, m, m, I, I, I) (eq. 4), driven through the 6 × n Jacobian; with a
//! per-axis inertia M = diag(m₁, m₂, m₃, I₁, I₂, I₃), each I about a world axis.
//!
//! A program with an orientation field turns this on
//! ([`Controller::with_orientation`]). The task then has `d = space + r` coordinates:
//! the position's `space` (2 or 3) and `r` rotational ones — the end angle φ about z
//! for a planar arm (r = 1, so the 1:2:3 arm has the square task (x, y, φ)), the three
//! components of the angular velocity otherwise (r = 3, d = 6). The task velocity is
//! `(v, ω) = J_d q̇`, with `J_d` the rows of the spatial Jacobian the task uses, and its
//! drift `J̇_d q̇` the same rows of J̇q̇. The commanded end-point acceleration is
//! `a = M⁻¹ (F_d + F_int) − J̇_d q̇` with `F_d = (F, τ)`: the summed field force and
//! the summed field torque (world axes), and `F_int = (f_int, τ_int)` the sensed
//! interface wrench when force sensing is on: the interface torque is, in `imp run`,
//! the world's noise torque (walls and workpieces exert none) and, in `imp serve`
//! protocol version 2, the client's `tau_int`, given each tick by
//! [`Controller::sense_interface_torque`], and `− J_ωᵀ τ_int` joins `− Jᵀ f_int`, so
//! the closed loop is `I ω̇ = τ + τ_int` (the rotational Appendix III).
//!
//! * **Square arms** (`n = d`): eq. (12) as written, `τ = I J_d⁻¹ a + C + V + S − Jᵀ
//!   F_int`, with `J_d⁻¹ a` an LU solve; the joint fields act as the wrench
//!   `J_d⁻ᵀ τ_joint`, as in the position task.
//! * **Redundant arms** (`n > d`): `I J_d⁻¹` becomes `J_dᵀ W⁻¹` with the mobility
//!   `W = J_d I⁻¹ J_dᵀ`, and the joint fields act through the null-space projector
//!   with the same three energy choices as the position task (see
//!   `Controller::stage_impedance`).
//!
//! W mixes units (1/kg for the position block, 1/(kg·m²) for the rotation block), so
//! the task is formed in the mass-scaled coordinates `Ĵ = M^½ J_d`, with the
//! dimensionless `Ŵ = M^½ W M^½`, and near a singular configuration (r of
//! [`singular::Layout::conditioning`] below its threshold) the pose task runs the
//! passive closed loops of [`singular`] (its "The pose task" derives them from eq. 12
//! with M = diag(m, m, m, I, I, I)): (R) for a square arm, (R') for a redundant one
//! with `Λ_μ = M^½ (Ŵ + μ²)⁻¹ M^½`; the same code as the position task's over the
//! task dimension, with the held rates, the prediction of the held period
//! ([`prediction`]) and the passivity observer. Elsewhere a square arm runs eq. (12)
//! as written; a redundant arm runs (R') at μ = ε = 0, `J_dᵀ W⁻¹ a + N (τ_j − c)`
//! with the workless κ of (R'). (The shift of [`DAMPING_THRESHOLD`] is kept for a
//! square arm's report of its joint fields' wrench only.)
//!
//! **Energy.** With an exact model the closed loop is `M (v̇, ω̇) = F_d + F_int`. The
//! rotational part `I ω̇ = τ` is commanded with a constant I in world axes (scalar, or
//! diagonal per axis), so it has no gyroscopic term, and
//! `d/dt (½ vᵀ M v + ½ ωᵀ I ω + U) = v · F_damping + ω · τ_damping + v · F_int`: the
//! storage including `½ ωᵀ I ω` and the rotational potential never rises without an
//! interface force, as for the position task. (A per-axis I is not a rigid body's: a
//! body's inertia turns with it. It is the commanded behaviour of eq. 4 with unequal
//! diagonal entries, as a per-axis mass is; W0420 says what is lost.)

use nalgebra::{Cholesky, Dyn, Matrix6, OMatrix, U6, UnitQuaternion, Vector3, Vector6};

use super::singular::{self, Layout, TaskJacobian, TaskMatrix, TaskVector};
use super::{Controller, ControllerError, DAMPING_THRESHOLD, prediction};
use crate::program::{Inertia, Program};
use crate::robot::{self, Chain, RobotError, Workspace};

/// The task with orientation: its layout, M and every buffer its stages write.
#[derive(Clone, Debug)]
pub(super) struct Pose {
    /// Task coordinates d: 3 (planar x, y, φ) or 6.
    pub(super) dim: usize,
    /// The row of the spatial Jacobian (0–2 linear, 3–5 angular) behind each task
    /// coordinate, in task order; entries from `dim` on are unused.
    rows: [usize; 6],
    /// The diagonal of M in task order (kg, then kg·m²); 1 on unused coordinates.
    mass: Vector6<f64>,
    /// `√M`, the scaling of Ŵ.
    scale: Vector6<f64>,
    /// The rotational inertia about the world's x, y and z axes, kg·m².
    pub(super) inertia: Vector3<f64>,
    /// `J_d`: the task rows of the Jacobian (d × n in 6 × n storage, zero beyond d).
    jacobian: OMatrix<f64, U6, Dyn>,
    /// `I⁻¹ J_dᵀ`, n × d in n × 6 storage.
    mobility_columns: OMatrix<f64, Dyn, U6>,
    /// One column of `J_dᵀ`, solved in place.
    column: Vec<f64>,
    /// The Cholesky factor of `Ŵ + μ²`, padded to 6 × 6.
    factor: Option<Cholesky<f64, U6>>,
    /// The diagonal shift μ² of Ŵ (dimensionless); zero away from singularities: for a
    /// redundant arm (R')'s `μ² = ρ λ_max(Ŵ) (1 − r/ρ)²` of
    /// [`singular::null_space_shift`], for a square arm the damping of
    /// [`DAMPING_THRESHOLD`] (used only to report the joint fields' wrench).
    pub(super) shift: f64,
    /// `Ŵ = M^½ W M^½`, padded to 6 × 6 (dimensionless).
    scaled: Matrix6<f64>,
    /// The task Jacobian in the mass-scaled coordinates, `Ĵ = M^½ J_d`, for the planar
    /// task (x, y, φ) and the pose in space (the one of the task's dimension is used).
    scaled_jacobian3: TaskJacobian<3>,
    scaled_jacobian6: TaskJacobian<6>,
    /// The task fields' wrench of the tick (F, τ) in task order, N and N·m, whose power
    /// on the loop is `V_dᵀ F` (the prediction's held force).
    loop_wrench: Vector6<f64>,
    /// The interface torque on the end-point for this tick, N·m, world axes (the
    /// world's noise torque, or a served client's `tau_int`; see
    /// [`Controller::sense_interface_torque`]).
    sensed_torque: Vector3<f64>,
    /// The task velocity `J_d q̇` in task order.
    velocity: Vector6<f64>,
    /// The end-point's orientation on the model, world ← end-point.
    pub(super) orientation: UnitQuaternion<f64>,
    /// The end-point's angular velocity on the model, rad/s, world axes (only z for a
    /// planar arm).
    pub(super) omega: Vector3<f64>,
}

impl Pose {
    fn new(space: usize, n: usize, mass: &Vector3<f64>, inertia: Vector3<f64>) -> Self {
        let (dim, rows) = if space == 2 {
            (3, [0, 1, 5, 0, 0, 0])
        } else {
            (6, [0, 1, 2, 3, 4, 5])
        };
        let task_mass = Vector6::from_fn(|k, _| {
            if k >= dim {
                1.0
            } else if rows[k] < 3 {
                mass[rows[k]]
            } else {
                inertia[rows[k] - 3]
            }
        });
        Self {
            dim,
            rows,
            mass: task_mass,
            scale: task_mass.map(f64::sqrt),
            inertia,
            jacobian: OMatrix::<f64, U6, Dyn>::zeros(n),
            mobility_columns: OMatrix::<f64, Dyn, U6>::zeros(n),
            column: vec![0.0; n],
            factor: None,
            shift: 0.0,
            scaled: Matrix6::identity(),
            scaled_jacobian3: TaskJacobian::<3>::zeros(n),
            scaled_jacobian6: TaskJacobian::<6>::zeros(n),
            loop_wrench: Vector6::zeros(),
            sensed_torque: Vector3::zeros(),
            velocity: Vector6::zeros(),
            orientation: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
        }
    }

    /// A force and a torque (world axes) as a task vector.
    fn task_vector(&self, linear: &Vector3<f64>, angular: &Vector3<f64>) -> Vector6<f64> {
        Vector6::from_fn(|k, _| {
            if k >= self.dim {
                0.0
            } else if self.rows[k] < 3 {
                linear[self.rows[k]]
            } else {
                angular[self.rows[k] - 3]
            }
        })
    }

    /// A task vector as its force (or linear) and torque (or angular) parts, world axes.
    fn split(&self, task: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut linear = Vector3::zeros();
        let mut angular = Vector3::zeros();
        for k in 0..self.dim {
            let row = self.rows[k];
            if row < 3 {
                linear[row] = task[k];
            } else {
                angular[row - 3] = task[k];
            }
        }
        (linear, angular)
    }

    /// `W⁻¹ b ≈ M^½ (Ŵ + μ²)⁻¹ M^½ b` (zero on unused coordinates). NaN, never a
    /// silent zero, if the factorisation failed (`Ŵ + μ²` is positive definite for
    /// finite numbers: μ² > 0 wherever Ŵ is singular) or the result is not finite: the
    /// tick's torque check then commands the safe torque with a coded fault (E1010).
    fn mobility_solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let Some(factor) = &self.factor else {
            return Vector6::repeat(f64::NAN);
        };
        let mut scaled = b.component_mul(&self.scale);
        for k in self.dim..6 {
            scaled[k] = 0.0;
        }
        let mut x = factor.solve(&scaled).component_mul(&self.scale);
        for k in self.dim..6 {
            x[k] = 0.0;
        }
        if x.iter().all(|v| v.is_finite()) {
            x
        } else {
            Vector6::repeat(f64::NAN)
        }
    }

    /// The task rows of the Jacobian, the task velocity, the orientation, and
    /// `I⁻¹ J_dᵀ`, `Ŵ` and its damped factor, at the state of `ws`.
    fn kinematics(
        &mut self,
        chain: &Chain,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
    ) -> Result<(), RobotError> {
        let n = chain.n_joints();
        let full = ws.jacobian();
        for k in 0..self.dim {
            for j in 0..n {
                self.jacobian[(k, j)] = full[(self.rows[k], j)];
            }
        }
        self.velocity = Vector6::zeros();
        for (j, rate) in qd.iter().enumerate() {
            for k in 0..self.dim {
                self.velocity[k] += self.jacobian[(k, j)] * rate;
            }
        }
        self.orientation = ws.tip_orientation().quaternion;
        self.omega = self.split(&self.velocity).1;

        // I⁻¹ J_dᵀ column by column, then W = J_d I⁻¹ J_dᵀ scaled by √M.
        for k in 0..self.dim {
            for j in 0..n {
                self.column[j] = self.jacobian[(k, j)];
            }
            robot::solve_mass_matrix(chain, ws, q, &mut self.column)?;
            for j in 0..n {
                self.mobility_columns[(j, k)] = self.column[j];
            }
        }
        let mut scaled = Matrix6::zeros();
        for a in 0..self.dim {
            for b in a..self.dim {
                let mut w = 0.0;
                for j in 0..n {
                    w += self.jacobian[(a, j)] * self.mobility_columns[(j, b)];
                }
                let value = self.scale[a] * w * self.scale[b];
                scaled[(a, b)] = value;
                scaled[(b, a)] = value;
            }
        }
        // Unused coordinates get the mean used diagonal, inside the used spectrum.
        let mean = (0..self.dim).map(|k| scaled[(k, k)]).sum::<f64>() / self.dim as f64;
        for k in self.dim..6 {
            scaled[(k, k)] = mean;
        }
        self.scaled = scaled;
        self.shift = if n > self.dim {
            // (R')'s damped task inertia, over the task's own dimension.
            match self.dim {
                3 => self
                    .layout::<3>()
                    .null_space_shift(&self.scaled_mobility::<3>(), &TaskVector::<3>::repeat(1.0)),
                _ => self
                    .layout::<6>()
                    .null_space_shift(&self.scaled_mobility::<6>(), &TaskVector::<6>::repeat(1.0)),
            }
        } else {
            scaled_shift(&scaled)
        };
        self.factor = Cholesky::new(scaled + Matrix6::identity() * self.shift);
        Ok(())
    }

    /// The task layout in the mass-scaled coordinates ([`singular::Layout::pose`]):
    /// the task rows, each scaled by √M.
    fn layout<const D: usize>(&self) -> Layout<D> {
        Layout::pose(
            std::array::from_fn(|k| self.rows[k]),
            TaskVector::<D>::from_fn(|k, _| self.scale[k]),
            self.dim.min(D),
        )
    }

    /// Ŵ as a `D × D` task matrix (`D` the task's dimension).
    fn scaled_mobility<const D: usize>(&self) -> TaskMatrix<D> {
        TaskMatrix::<D>::from_fn(|a, b| self.scaled[(a, b)])
    }
}

/// The buffer of the scaled task Jacobian `Ĵ` for the task dimension `D`.
trait ScaledJacobian<const D: usize> {
    fn take(pose: &mut Pose) -> TaskJacobian<D>;
    fn put(pose: &mut Pose, jacobian: TaskJacobian<D>);
}

impl ScaledJacobian<3> for Pose {
    fn take(pose: &mut Pose) -> TaskJacobian<3> {
        std::mem::replace(&mut pose.scaled_jacobian3, TaskJacobian::<3>::zeros(0))
    }
    fn put(pose: &mut Pose, jacobian: TaskJacobian<3>) {
        pose.scaled_jacobian3 = jacobian;
    }
}

impl ScaledJacobian<6> for Pose {
    fn take(pose: &mut Pose) -> TaskJacobian<6> {
        std::mem::replace(&mut pose.scaled_jacobian6, TaskJacobian::<6>::zeros(0))
    }
    fn put(pose: &mut Pose, jacobian: TaskJacobian<6>) {
        pose.scaled_jacobian6 = jacobian;
    }
}

/// The diagonal shift μ² ≥ 0 of a dimensionless symmetric positive semidefinite Ŵ:
/// zero while its smallest eigenvalue is at least [`DAMPING_THRESHOLD`] times its
/// largest, else what lifts the smallest to that floor (as `damping_shift` does for
/// the position task's 3 × 3 matrices).
fn scaled_shift(scaled: &Matrix6<f64>) -> f64 {
    let eigenvalues = scaled.symmetric_eigenvalues();
    let (smallest, largest) = (eigenvalues.min(), eigenvalues.max());
    if !largest.is_finite() || largest <= 0.0 || smallest.is_nan() {
        return 1.0;
    }
    let floor = DAMPING_THRESHOLD * largest;
    if smallest >= floor {
        0.0
    } else {
        floor - smallest.max(0.0)
    }
}

impl Controller {
    /// The same controller commanding the end-point's orientation too: eq. (12) with
    /// the 6 × n Jacobian and M = diag(m, m, m, I, I, I) (for a planar arm the task
    /// (x, y, φ) and M = diag(m, m, I)), `inertia` the rotational I in kg·m²: one
    /// value, or one per world axis (M = diag(m₁, m₂, m₃, I₁, I₂, I₃); a planar task
    /// uses I₃, about z). See [`pose`](self).
    ///
    /// # Errors
    ///
    /// [`ControllerError::TooFewJoints`] when the arm has fewer joints than the task's
    /// coordinates (the spherical arm's three cannot hold a pose);
    /// [`ControllerError::Mismatch`] for an inertia that is not finite and positive.
    pub fn with_orientation(
        mut self,
        inertia: impl Into<Inertia>,
    ) -> Result<Self, ControllerError> {
        let inertia = Vector3::from(inertia.into().axes());
        if !inertia.iter().all(|i| i.is_finite() && *i > 0.0) {
            return Err(ControllerError::Mismatch {
                what: "the end-point inertia",
            });
        }
        let n = self.chain.n_joints();
        let pose = Pose::new(self.space, n, &self.mass, inertia);
        if n < pose.dim {
            return Err(ControllerError::TooFewJoints {
                n_joints: n,
                space: pose.dim,
            });
        }
        self.pose = Some(pose);
        Ok(self)
    }

    /// [`Controller::with_orientation`] with the program's end-point inertia when the
    /// program has an orientation field; the controller unchanged otherwise, so a
    /// position-only program runs exactly as it did before orientation existed.
    ///
    /// # Errors
    ///
    /// As [`Controller::with_orientation`] (a validated program always has the inertia).
    pub fn for_program(self, program: &Program) -> Result<Self, ControllerError> {
        if program.has_orientation() {
            self.with_orientation(
                program
                    .endpoint
                    .inertia
                    .unwrap_or(Inertia::Isotropic(f64::NAN)),
            )
        } else {
            Ok(self)
        }
    }

    /// Whether the controller commands the orientation (see [`pose`](self)).
    pub fn controls_orientation(&self) -> bool {
        self.pose.is_some()
    }

    /// The task's coordinates: the position's, plus the orientation's when commanded.
    pub(super) fn task_dim(&self) -> usize {
        self.pose.as_ref().map_or(self.space, |p| p.dim)
    }

    /// Stage 1's orientation part: the task rows, the orientation and angular
    /// velocity, the mobility, and for a redundant arm the split of q̇ into `J̄ (v, ω)`
    /// and the null-space rest.
    pub(super) fn pose_kinematics(&mut self, q: &[f64], qd: &[f64]) -> Result<(), RobotError> {
        let Some(pose) = self.pose.as_mut() else {
            return Ok(());
        };
        pose.kinematics(&self.chain, &mut self.ws, q, qd)?;
        self.report.omega = pose.omega;
        let c = pose.orientation.quaternion();
        self.report.orientation = [c.w, c.i, c.j, c.k];
        self.report.rotational_kinetic_energy =
            0.5 * pose.omega.dot(&pose.inertia.component_mul(&pose.omega));
        let n = self.chain.n_joints();
        if n > pose.dim {
            let momentum = pose.mobility_solve(&pose.velocity);
            for (j, rate) in qd.iter().enumerate() {
                let mut t = 0.0;
                for k in 0..pose.dim {
                    t += pose.mobility_columns[(j, k)] * momentum[k];
                }
                self.consistent_qd[j] = t;
                self.null_qd[j] = rate - t;
            }
        }
        Ok(())
    }

    /// Stage 3 with orientation (before `+ C + V + S − Jᵀ F_int`): `τ = I J_d⁻¹ a` for
    /// a square arm away from singular configurations, else
    /// `τ = J_dᵀ W⁻¹ a + N (τ_j − c)` (see [`pose`](self)).
    pub(super) fn pose_torque(
        &mut self,
        q: &[f64],
        qd: &[f64],
        sensed: Vector3<f64>,
    ) -> Result<(), RobotError> {
        match self.pose.as_ref().map_or(0, |p| p.dim) {
            3 => self.pose_loop::<3>(q, qd, sensed)?,
            6 => self.pose_loop::<6>(q, qd, sensed)?,
            _ => return Ok(()),
        }
        // − J_ωᵀ τ_int, the rotational half of eq. (12)'s − Jᵀ F_int.
        let Some(pose) = self.pose.as_ref() else {
            return Ok(());
        };
        if self.force_sensing() {
            let j = self.ws.jacobian();
            for (i, t) in self.torque.iter_mut().enumerate() {
                for r in 0..3 {
                    *t -= j[(3 + r, i)] * pose.sensed_torque[r];
                }
            }
        }
        Ok(())
    }

    /// Reads the interface torque on the end-point for the next tick, N·m, world axes
    /// (used only with force sensing on and a task with orientation; the plane's is
    /// about z alone).
    pub fn sense_interface_torque(&mut self, torque: Vector3<f64>) {
        if let Some(pose) = self.pose.as_mut() {
            pose.sensed_torque = torque;
        }
    }

    /// The interface torque the tick reads, N·m, world axes: none without force sensing
    /// or orientation, about z alone for a planar task. `begin_tick` holds it to
    /// [`TORQUE_LIMIT`](super::TORQUE_LIMIT) as it holds the interface force to its
    /// limit: a torque that is not finite, or absurd, is refused with a coded fault
    /// (E1011) and the safe torque, never reaching eq. (12).
    pub(super) fn sensed_interface_torque(&self) -> &[f64] {
        match &self.pose {
            Some(pose) if self.force_sensing() => {
                let all = pose.sensed_torque.as_slice();
                if pose.dim == 3 { &all[2..] } else { all }
            }
            _ => &[],
        }
    }

    /// [`Controller::pose_torque`] up to its `− J_ωᵀ τ_int`, over the task's dimension
    /// `D` (3: the plane's (x, y, φ); 6: the pose in space): eq. (12) as written where
    /// the task is well conditioned, else the passive closed loops (R) and (R') of
    /// [`singular`] in the mass-scaled task coordinates (see its "The pose task").
    fn pose_loop<const D: usize>(
        &mut self,
        q: &[f64],
        qd: &[f64],
        sensed: Vector3<f64>,
    ) -> Result<(), RobotError>
    where
        Pose: ScaledJacobian<D>,
    {
        let force_sensing = self.force_sensing();
        let Some(pose) = self.pose.as_mut() else {
            return Ok(());
        };
        let n = self.chain.n_joints();
        let dim = pose.dim;
        let layout = pose.layout::<D>();
        let ones = TaskVector::<D>::repeat(1.0);
        // Ĵ = M^½ J_d and Ĝ = M^½ J̇_d q̇, in the scaled coordinates.
        let mut scaled_jacobian = <Pose as ScaledJacobian<D>>::take(pose);
        for k in 0..dim {
            for j in 0..n {
                scaled_jacobian[(k, j)] = pose.scale[k] * pose.jacobian[(k, j)];
            }
        }
        let full_drift = *self.ws.jdot_qd();
        let drift = Vector6::from_fn(|k, _| {
            if k < dim {
                full_drift[pose.rows[k]]
            } else {
                0.0
            }
        });
        let scaled_drift = TaskVector::<D>::from_fn(|k, _| pose.scale[k] * drift[k]);
        let square = n == dim;
        // The task fields' wrench, before a square arm's joint fields join it.
        pose.loop_wrench = pose.task_vector(&self.report.field_force, &self.report.field_torque);
        let sensed_torque = if force_sensing {
            pose.sensed_torque
        } else {
            Vector3::zeros()
        };
        let sensed_wrench = pose.task_vector(&sensed, &sensed_torque);
        let mobility = pose.scaled_mobility::<D>();
        let result = if square {
            let regularisation = singular::regularisation_at(
                &mobility,
                &layout,
                &self.chain,
                &mut self.probe,
                q,
                qd,
                &ones,
                self.period,
            );
            match regularisation {
                Ok(regularisation) => {
                    self.square_pose_torque::<D>(
                        qd,
                        &scaled_jacobian,
                        &regularisation,
                        sensed_wrench,
                        drift,
                        scaled_drift,
                    );
                    Ok(())
                }
                Err(e) => Err(e),
            }
        } else {
            let pose = self.pose.as_ref().expect("the pose task");
            let force = TaskVector::<D>::from_fn(|k, _| {
                (pose.loop_wrench[k] + sensed_wrench[k]) / pose.scale[k]
            });
            let shift = pose.shift;
            let tick = singular::RedundantTick {
                layout,
                q,
                qd,
                jacobian: &scaled_jacobian,
                mobility: &mobility,
                shift,
                null_qd: &self.null_qd,
                mass: &ones,
                force,
                tau_joint: &self.joint_field_torque,
                drift: scaled_drift,
                period: self.period,
            };
            match self.redundant.acceleration(
                &self.chain,
                &mut self.ws,
                &mut self.probe,
                &tick,
                &mut self.scratch,
            ) {
                Ok(result) => {
                    super::inertia_times(self.ws.mass_matrix(), &self.scratch, &mut self.torque);
                    self.report.joint_kinetic_energy = result.joint_kinetic_energy;
                    self.report.damping_shift = shift;
                    self.report.added_inertia = result.regularisation.epsilon;
                    self.conditioning = result.regularisation.conditioning;
                    self.regularised = shift > 0.0 || result.regularisation.active();
                    Ok(())
                }
                Err(e) => Err(e),
            }
        };
        if let Some(pose) = self.pose.as_mut() {
            <Pose as ScaledJacobian<D>>::put(pose, scaled_jacobian);
        }
        result
    }

    /// A square arm's pose torque `τ = I q̈` (before `+ C + V + S`): eq. (12) as written
    /// (`q̈ = J_d⁻¹ (M⁻¹ (F_d + J_d⁻ᵀ τ_j + F_int) − J̇_d q̇)`, an LU solve) where the
    /// regularisation is off, else (R) with `J → Ĵ`, M = 1 ([`singular`]); the joint
    /// fields' wrench `J_d⁻ᵀ τ_j` joins the reported field force and torque.
    fn square_pose_torque<const D: usize>(
        &mut self,
        qd: &[f64],
        scaled_jacobian: &TaskJacobian<D>,
        regularisation: &singular::Regularisation,
        sensed_wrench: Vector6<f64>,
        drift: Vector6<f64>,
        scaled_drift: TaskVector<D>,
    ) {
        let Some(pose) = self.pose.as_ref() else {
            return;
        };
        let n = self.chain.n_joints();
        let dim = pose.dim;
        // The joint fields of a square arm act as the wrench J_d⁻ᵀ τ_joint (= J̄ᵀ τ_joint,
        // which is what the damped form computes near a singular configuration).
        let mut padded = Matrix6::<f64>::identity();
        for k in 0..dim {
            for j in 0..n.min(6) {
                padded[(k, j)] = pose.jacobian[(k, j)];
            }
        }
        if self.joint_field_torque.iter().any(|t| *t != 0.0) {
            let tau = Vector6::from_fn(|j, _| {
                if j < n {
                    self.joint_field_torque[j]
                } else {
                    0.0
                }
            });
            let wrench = if pose.shift == 0.0 {
                super::exact_or_nan(padded.transpose().lu().solve(&tau))
            } else {
                let mut mapped = Vector6::zeros();
                for k in 0..dim {
                    for j in 0..n {
                        mapped[k] += pose.mobility_columns[(j, k)] * self.joint_field_torque[j];
                    }
                }
                pose.mobility_solve(&mapped)
            };
            let (force, torque) = pose.split(&wrench);
            self.report.field_force += force;
            self.report.field_torque += torque;
        }
        self.report.damping_shift = 0.0;
        self.report.added_inertia = regularisation.epsilon;
        self.conditioning = regularisation.conditioning;
        self.regularised = regularisation.active();
        if !self.regularised {
            // Eq. (12) as written: a = M⁻¹ (F_d + F_int) − J̇_d q̇, τ = I J_d⁻¹ a. Here
            // r ≥ ρ, so J_d is invertible; at a singular configuration r = 0 and ε =
            // ε_max, and (R) below is taken.
            let wrench = pose.task_vector(&self.report.field_force, &self.report.field_torque)
                + sensed_wrench;
            let accel = wrench.component_div(&pose.mass) - drift;
            let y = super::exact_or_nan(padded.lu().solve(&accel));
            super::inertia_times(self.ws.mass_matrix(), &y, &mut self.torque);
            self.report.joint_kinetic_energy = 0.0;
            return;
        }
        // (R) in the scaled coordinates: B = Ĵᵀ Ĵ + ε I, the task fields' F̂ and the
        // joint fields' τ_j whole.
        let jp = TaskMatrix::<D>::from_fn(|k, j| scaled_jacobian[(k, j)]);
        let force = TaskVector::<D>::from_fn(|k, _| {
            (pose.loop_wrench[k] + sensed_wrench[k]) / pose.scale[k]
        });
        let tau_joint = TaskVector::<D>::from_fn(|j, _| self.joint_field_torque[j]);
        let y = singular::regularised_acceleration(
            &jp,
            self.ws.mass_matrix(),
            self.ws.coriolis(),
            qd,
            &TaskVector::<D>::repeat(1.0),
            force,
            tau_joint,
            scaled_drift,
            regularisation,
            dim,
        );
        super::inertia_times(self.ws.mass_matrix(), &y, &mut self.torque);
        self.report.joint_kinetic_energy = regularisation.kinetic_energy(self.ws.mass_matrix(), qd);
    }

    /// The prediction of the held period ([`prediction`]) for the pose task, in its
    /// mass-scaled coordinates: the task fields' wrench and the sensed interface wrench
    /// held, the rotational coordinates' displacement the rotation vector.
    pub(super) fn pose_prediction(
        &mut self,
        input: &super::ControlInput,
        kinetic: f64,
    ) -> Option<f64> {
        match self.pose.as_ref()?.dim {
            3 => self.pose_prediction_of::<3>(input, kinetic),
            6 => self.pose_prediction_of::<6>(input, kinetic),
            _ => None,
        }
    }

    fn pose_prediction_of<const D: usize>(
        &mut self,
        input: &super::ControlInput,
        kinetic: f64,
    ) -> Option<f64> {
        let pose = self.pose.as_ref()?;
        let n = self.chain.n_joints();
        let dim = pose.dim;
        let layout = pose.layout::<D>();
        let sensed_torque = if self.force_sensing() {
            pose.sensed_torque
        } else {
            Vector3::zeros()
        };
        let sensed_force = if self.force_sensing() {
            input.interface_force
        } else {
            Vector3::zeros()
        };
        let sensed = pose.task_vector(&sensed_force, &sensed_torque);
        let mobility = pose.scaled_mobility::<D>();
        let command = prediction::HeldCommand {
            layout,
            q: input.q,
            qd: input.qd,
            torque: &self.torque,
            effort: &self.effort,
            rate: &self.saturation.rate,
            sensed: TaskVector::<D>::from_fn(|k, _| sensed[k]),
            force: TaskVector::<D>::from_fn(|k, _| pose.loop_wrench[k]),
            joint_torque: &self.joint_field_torque,
            x: self.report.x,
            orientation: pose.orientation,
            kinetic,
            mobility: (n > dim).then_some((&mobility, pose.shift)),
            mass: &TaskVector::<D>::repeat(1.0),
            base: self.base,
            period: self.period,
        };
        self.predictor
            .held_generation(&self.chain, &mut self.ws, &mut self.probe, &command)
            .ok()
            .filter(|g| g.is_finite())
    }
}
