//! The held period predicted on the model: what the sample-and-hold of one control
//! period will generate, before the tick commits its torque.
//!
//! **What is predicted.** Write the closed loop's storage as `E = K + U`: the kinetic
//! part `K = ½ vᵀ M v + ½ q̇ᵀ P_μ q̇ + ½ ε q̇ᵀ I q̇` of (R)/(R') ([`super::singular`];
//! `P_μ = 0` for a square arm) and the fields' potentials U. In continuous time the
//! loop realises `M ẍ = F + F_int` (eq. 12), and the derivation of (R)/(R') gives
//!
//! ```text
//! dK/dt = vᵀ (F + F_int) + q̇_nᵀ τ_j − ½ (ε̇⁺ − ε̇) q̇ᵀ I q̇ ≤ vᵀ (F + F_int) + q̇_nᵀ τ_j,
//! ```
//!
//! with F the commanded end-point force, τ_j the joint fields' torque and `q̇_n` the
//! velocity it acts on (all of q̇ for a square arm, the null-space velocity
//! `q̇ − J̄_μ v` for a redundant one): the kinetic storage changes only by the work of
//! the fields and the port, and by the regulariser's dissipation. The controller,
//! however, holds F, τ_j, F_int and the whole torque over the period `dt`, so over one
//! period the storage changes by
//!
//! ```text
//! E⁺ − E = [K⁺ − K − F·Δx − τ_j·Δq_n − F_int·Δx] + [U⁺ − U + F·Δx + τ_j·Δq_n].
//! ```
//!
//! The second bracket is the fields' hold exchange, about `½ Δxᵀ K_s Δx` for a
//! stiffness `K_s`: what the verdict tolerates (its largest single period), taken back
//! in the next periods inside the sampled-data limits (E0570, E0571). The first
//! bracket, `G`, is zero in continuous time: it is what the held *inertial* command
//! does wrong while the configuration moves under it, the sample-and-hold's own
//! generation. Away from singular configurations it is small (of order `dt²`, with
//! either sign, like the hold exchange); where the configuration changes fast within
//! a period near a singular one (joints at 30 rad/s, a regularisation switching on,
//! `J⁻¹` large just above the threshold), it is what makes the sampled loop gain
//! energy period after period, several-fold from one period to the next
//! (`run_singular.rs`).
//!
//! **How.** On the controller's model, with the torque the tick is about to hold
//! (saturated at the effort limits by stage 5's own [`super::saturate::Saturation`], at
//! the loop's velocity `w` the stage takes the power with, as the plant will get it;
//! the passivity damper this prediction decides is not in it) and the sensed interface
//! force held: one classical RK4 step of the model's forward dynamics (eq. 11),
//! `q̈ = I⁻¹ (τ + Jᵀ F_int − c − S − V)` under the held force, the plant's own
//! integrator with one sub-step, to the end of the period (q⁺, q̇⁺). There `K⁺` is
//! formed as the tick forms it (`v⁺ = J(q⁺) q̇⁺`, ε by the tick's own rule
//! `super::singular::held_epsilon` at (q⁺, q̇⁺), looking ahead from there, and for a redundant arm
//! μ²(q⁺) and `P_μ(q⁺)`), and `Δx = L(q⁺) − L(q)`, `Δq_n = Δq − J̄_μ Δx` (J̄_μ at the
//! tick). G is a small difference of large numbers (K⁺ − K against the work), so the
//! step's own error, times the momentum, must stay below it: a midpoint step (error
//! of order `dt³` per period, as an earlier version took) mispredicted G by up to 45 %
//! with the joints at 25 rad/s (11 mJ against 20 mJ, the folded 3-link arm of
//! `run_singular.rs`), enough to carry a run 1 % beyond its tolerance; RK4's `dt⁵`
//! does not (`the_predicted_generation_is_the_held_periods_against_an_rk4_reference`).
//!
//! The passivity controller ([`super::passivity`]) takes `G` as the coming period's
//! generation, and damps it in the same tick, instead of waiting for the period to
//! have generated it. The prediction allocates nothing.

use nalgebra::{UnitQuaternion, Vector3};

use super::damped::shifted_solve_of;
use super::saturate::Saturation;
use super::singular::{Layout, Probe, TaskMatrix, TaskVector, held_epsilon};
use crate::robot::{self, Chain, RobotError, Workspace};

/// The held command of one tick, as the prediction needs it (controller model values),
/// for the task `layout` ([`super::singular::Layout`]: the position task, or the pose
/// task in its mass-scaled coordinates).
#[derive(Clone, Copy, Debug)]
pub struct HeldCommand<'a, const D: usize> {
    /// The task coordinates.
    pub layout: Layout<D>,
    /// The state at the tick.
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// The torque the tick is about to hold, N·m or N (before the effort limits).
    pub torque: &'a [f64],
    /// The effort limits, N·m or N.
    pub effort: &'a [f64],
    /// The joint velocity stage 5 takes the saturation's power with, rad/s or m/s
    /// (the loop's `w = I⁻¹ B q̇` of [`super::saturate`], or `q̇`).
    pub rate: &'a [f64],
    /// The sensed interface force (and torque), N (N·m), on the task coordinates in
    /// their own units, not scaled (zero with force sensing off).
    pub sensed: TaskVector<D>,
    /// The commanded task force (and torque) whose power on the loop is `V_dᵀ F`, N
    /// (N·m), not scaled.
    pub force: TaskVector<D>,
    /// The joint fields' torque the loop takes whole (square arm) or in its null space
    /// (redundant arm), N·m or N.
    pub joint_torque: &'a [f64],
    /// The end-point at the tick, m (model, base included), its orientation, and the
    /// loop's kinetic storage K there, J.
    pub x: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub kinetic: f64,
    /// For a redundant arm, the task mobility and its damping shift at the tick (for
    /// `J̄_μ`); `None` for a square arm.
    pub mobility: Option<(&'a TaskMatrix<D>, f64)>,
    /// The commanded masses of the layout's coordinates (kg; 1 for the pose layout)
    /// and the end-point's base offset, m.
    pub mass: &'a TaskVector<D>,
    pub base: Vector3<f64>,
    /// The control period, s.
    pub period: f64,
}

/// Buffers of the prediction for an arm of n joints, allocated once.
#[derive(Clone, Debug)]
pub struct Predictor {
    tau: Vec<f64>,
    q_mid: Vec<f64>,
    qd_mid: Vec<f64>,
    q_next: Vec<f64>,
    qd_next: Vec<f64>,
    null_step: Vec<f64>,
}

impl Predictor {
    /// Buffers for `n_joints` joints.
    pub fn new(n_joints: usize) -> Self {
        Self {
            tau: vec![0.0; n_joints],
            q_mid: vec![0.0; n_joints],
            qd_mid: vec![0.0; n_joints],
            q_next: vec![0.0; n_joints],
            qd_next: vec![0.0; n_joints],
            null_step: vec![0.0; n_joints],
        }
    }

    /// G, J: the generation of the held period `cmd` describes (see the module
    /// documentation), with `ws` the model's workspace at the tick's state and `probe`
    /// scratch. Not finite when a number on the way is not. For the pose task the
    /// displacement of the rotational coordinates is the rotation vector from the
    /// tick's orientation to the period's end (world axes), the held rotational
    /// fields' work `τ · Δθ`, and K⁺ includes `½ ω⁺ᵀ I ω⁺`.
    ///
    /// # Errors
    ///
    /// As [`robot::forward_dynamics`] at the predicted states.
    pub fn held_generation<const D: usize>(
        &mut self,
        chain: &Chain,
        ws: &mut Workspace,
        probe: &mut Probe,
        cmd: &HeldCommand<D>,
    ) -> Result<f64, RobotError> {
        let n = cmd.q.len();
        let dt = cmd.period;
        let layout = &cmd.layout;
        let dim = layout.dim();
        // The held joint force: the torque saturated as stage 5 saturates it, plus
        // Jᵀ F_int at the tick (the torque holds −Jᵀ F_int; the plant adds the
        // interface force back).
        let saturation = if cmd.rate.len() == n {
            Saturation::new(cmd.torque, cmd.effort, cmd.rate)
        } else {
            Saturation::clamped()
        };
        let jacobian = ws.jacobian();
        for i in 0..n {
            let mut jt_f = 0.0;
            for k in 0..dim {
                jt_f += jacobian[(layout.row(k).0, i)] * cmd.sensed[k];
            }
            let rate = cmd.rate.get(i).copied().unwrap_or(0.0);
            self.tau[i] = saturation.torque(cmd.torque[i], cmd.effort[i], rate) + jt_f;
        }
        // The classical RK4 step of eq. (11) under the held force (the plant's own
        // integrator, one sub-step), stage k at `(q + a_k dt q̇_{k−1}, q̇ + a_k dt q̈_{k−1})`
        // with a = (½, ½, 1), weighted (1, 2, 2, 1)/6.
        let first = robot::forward_dynamics(chain, &mut probe.ws, cmd.q, cmd.qd, &self.tau)?;
        for i in 0..n {
            self.q_next[i] = cmd.q[i] + dt / 6.0 * cmd.qd[i];
            self.qd_next[i] = cmd.qd[i] + dt / 6.0 * first[i];
            self.q_mid[i] = cmd.q[i] + 0.5 * dt * cmd.qd[i];
            self.qd_mid[i] = cmd.qd[i] + 0.5 * dt * first[i];
        }
        for (a, weight) in [(0.5, 2.0), (1.0, 2.0), (0.0, 1.0)] {
            let rate = robot::forward_dynamics(
                chain,
                &mut probe.ws,
                &self.q_mid,
                &self.qd_mid,
                &self.tau,
            )?;
            for i in 0..n {
                let (dq, dv) = (self.qd_mid[i], rate[i]);
                self.q_next[i] += weight * dt / 6.0 * dq;
                self.qd_next[i] += weight * dt / 6.0 * dv;
                // The next stage's state (unused after the last).
                self.q_mid[i] = cmd.q[i] + a * dt * dq;
                self.qd_mid[i] = cmd.qd[i] + a * dt * dv;
            }
        }
        // K⁺ at the end of the period, formed as the tick forms K.
        let w = layout.mobility(chain, &mut probe.ws, &self.q_next, &mut probe.column)?;
        let null_shift = cmd.mobility.map(|_| layout.null_space_shift(&w, cmd.mass));
        // ε by the tick's own rule at (q⁺, q̇⁺): the next tick's storage, looking
        // ahead over its own period (this probes other configurations with
        // `probe.ws`, so it comes before the kinematics at q⁺ below).
        let at_next = layout.epsilon(layout.conditioning(&w, cmd.mass));
        let epsilon = held_epsilon(
            layout,
            chain,
            probe,
            &self.q_next,
            &self.qd_next,
            cmd.mass,
            dt,
            at_next,
        )?;
        let full = robot::jacobian(chain, &mut probe.ws, &self.q_next)?;
        let v = layout.velocity(full, &self.qd_next);
        // The task displacement over the period, in the coordinates' own units.
        let x_next = probe.ws.tip_position() + cmd.base;
        let turn = if (0..dim).any(|k| layout.row(k).0 >= 3) {
            (probe.ws.tip_orientation().quaternion * cmd.orientation.inverse()).scaled_axis()
        } else {
            Vector3::zeros()
        };
        let mut dx = TaskVector::<D>::zeros();
        for k in 0..dim {
            let row = layout.row(k).0;
            dx[k] = if row < 3 {
                x_next[row] - cmd.x[row]
            } else {
                turn[row - 3]
            };
        }
        let twice_joint = quadratic(
            robot::mass_matrix(chain, &mut probe.ws, &self.q_next)?,
            &self.qd_next,
        );
        let mut kinetic = 0.5 * v.dot(&v.component_mul(cmd.mass)) + 0.5 * epsilon * twice_joint;
        if let Some(shift) = null_shift {
            let lambda_v = shifted_solve_of(&w, shift, &v);
            kinetic += 0.5 * (twice_joint - v.dot(&lambda_v)).max(0.0);
        }
        // The held fields' and port's work: F·Δx + F_int·Δx + τ_j·Δq_n.
        let mut work = (cmd.force + cmd.sensed).dot(&dx);
        for i in 0..n {
            self.null_step[i] = 0.0;
        }
        if let Some((mobility, shift)) = cmd.mobility {
            // J̄_μ Δx = I⁻¹ Ĵᵀ (W + μ²)⁻¹ Δx̂ at the tick (Δx̂ the layout's scaled Δx).
            let scaled = TaskVector::<D>::from_fn(|k, _| layout.row(k).1 * dx[k]);
            let momentum = shifted_solve_of(mobility, shift, &scaled);
            let jacobian = ws.jacobian();
            for i in 0..n {
                let mut t = 0.0;
                for k in 0..dim {
                    let (row, scale) = layout.row(k);
                    t += scale * jacobian[(row, i)] * momentum[k];
                }
                self.null_step[i] = t;
            }
            robot::solve_mass_matrix(chain, ws, cmd.q, &mut self.null_step)?;
        }
        for i in 0..n {
            work += cmd.joint_torque[i] * (self.q_next[i] - cmd.q[i] - self.null_step[i]);
        }
        Ok(kinetic - cmd.kinetic - work)
    }
}

/// `xᵀ A x`.
fn quadratic(a: &nalgebra::DMatrix<f64>, x: &[f64]) -> f64 {
    let mut e = 0.0;
    for i in 0..x.len() {
        for j in 0..x.len() {
            e += x[i] * a[(i, j)] * x[j];
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::PlanarLink;
    use nalgebra::Vector3;

    fn arm() -> Chain {
        Chain::planar(
            &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)],
            Vector3::zeros(),
        )
        .unwrap()
    }

    /// The held torque's period integrated independently: RK4 of eq. (11) with `steps`
    /// sub-steps (the model is the plant here).
    fn reference(
        chain: &Chain,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        dt: f64,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut ws = Workspace::new(chain);
        let steps = 400;
        let h = dt / steps as f64;
        let (mut q, mut qd) = (q.to_vec(), qd.to_vec());
        let mut accel = |q: &[f64], qd: &[f64]| -> Vec<f64> {
            robot::forward_dynamics(chain, &mut ws, q, qd, tau)
                .unwrap()
                .as_slice()
                .to_vec()
        };
        let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + s * b).collect()
        };
        for _ in 0..steps {
            let (k1q, k1v) = (qd.clone(), accel(&q, &qd));
            let (q2, v2) = (add(&q, &k1q, h / 2.0), add(&qd, &k1v, h / 2.0));
            let (k2q, k2v) = (v2.clone(), accel(&q2, &v2));
            let (q3, v3) = (add(&q, &k2q, h / 2.0), add(&qd, &k2v, h / 2.0));
            let (k3q, k3v) = (v3.clone(), accel(&q3, &v3));
            let (q4, v4) = (add(&q, &k3q, h), add(&qd, &k3v, h));
            let (k4q, k4v) = (v4.clone(), accel(&q4, &v4));
            for i in 0..q.len() {
                q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
                qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        (q, qd)
    }

    /// The end-point (m) and ½ m |v|² (J) at a state, with ε asserted zero there: the
    /// storage of eq. (12) as written, away from the regularisation.
    fn end_point(chain: &Chain, q: &[f64], qd: &[f64], m: f64) -> (Vector3<f64>, f64) {
        let mut ws = Workspace::new(chain);
        let w = crate::controller::singular::task_mobility(chain, &mut ws, q, 2).unwrap();
        let r = crate::controller::singular::conditioning(&w, &Vector3::repeat(m), 2);
        assert_eq!(
            crate::controller::singular::epsilon_of(r),
            0.0,
            "r = {r}: regularised at {q:?}"
        );
        let j = robot::jacobian(chain, &mut ws, q).unwrap();
        let v = Vector3::new(
            j[(0, 0)] * qd[0] + j[(0, 1)] * qd[1],
            j[(1, 0)] * qd[0] + j[(1, 1)] * qd[1],
            0.0,
        );
        let mut x = ws.tip_position();
        x.z = 0.0;
        (x, 0.5 * m * v.norm_squared())
    }

    /// G of the held period against an independent RK4 integration of it: for
    /// eq. (12)'s torque `τ = I J⁻¹ (F/m − J̇ q̇) + c`, formed here from the robot
    /// functions, the loop in continuous time has `dK/dt = vᵀ F` exactly, so
    /// `G = K⁺ − K − F·Δx` is the hold's own generation: second order in dt (halving
    /// the period quarters it, so it vanishes in continuous time against the period's
    /// work), and the prediction matches the reference to 1e-5 of G at the 1 ms and the
    /// 0.5 ms period, at a fast state near (not in) the regularised region (stop 26:
    /// 3.6e-8 and 4.5e-9 with the RK4 step; the midpoint step before it, a few per
    /// cent).
    #[test]
    fn the_predicted_generation_is_the_held_periods_against_an_rk4_reference() {
        let chain = arm();
        let m = 2.0;
        let (q, qd) = ([0.3, 0.9], [6.0, -9.0]);
        let force = Vector3::new(40.0, -25.0, 0.0);
        let mut ws = Workspace::new(&chain);
        robot::tick(&chain, &mut ws, &q, &qd).unwrap();
        let j = ws.jacobian().fixed_view::<2, 2>(0, 0).into_owned();
        let drift = ws.jdot_qd().fixed_rows::<2>(0).into_owned();
        let a = nalgebra::Vector2::new(force.x, force.y) / m - drift;
        let y = j.lu().solve(&a).unwrap();
        let inertia = ws.mass_matrix().clone();
        let c = ws.coriolis().clone();
        let tau: Vec<f64> = (0..2)
            .map(|i| inertia[(i, 0)] * y[0] + inertia[(i, 1)] * y[1] + c[i])
            .collect();
        let (x, kinetic) = end_point(&chain, &q, &qd, m);
        let truth = |dt: f64| {
            let (q1, qd1) = reference(&chain, &q, &qd, &tau, dt);
            let (x1, k1) = end_point(&chain, &q1, &qd1, m);
            k1 - kinetic - force.dot(&(x1 - x))
        };
        let (g, g_half) = (truth(1e-3), truth(5e-4));
        assert!(g.abs() > 1e-4, "a generation to predict: {g}");
        assert!(
            (3.5..4.5).contains(&(g / g_half)),
            "second order: {g} at 1 ms, {g_half} at 0.5 ms"
        );
        let mass = Vector3::new(m, m, 1.0);
        let effort = [f64::INFINITY; 2];
        let predict = |dt: f64| {
            let mut ws = Workspace::new(&chain);
            robot::tick(&chain, &mut ws, &q, &qd).unwrap();
            let mut probe = Probe::new(&chain);
            Predictor::new(2)
                .held_generation(
                    &chain,
                    &mut ws,
                    &mut probe,
                    &HeldCommand {
                        layout: Layout::position(2),
                        q: &q,
                        qd: &qd,
                        torque: &tau,
                        effort: &effort,
                        rate: &qd,
                        sensed: Vector3::zeros(),
                        force,
                        joint_torque: &[0.0, 0.0],
                        x,
                        orientation: UnitQuaternion::identity(),
                        kinetic,
                        mobility: None,
                        mass: &mass,
                        base: Vector3::zeros(),
                        period: dt,
                    },
                )
                .unwrap()
        };
        for (dt, truth) in [(1e-3, g), (5e-4, g_half)] {
            let predicted = predict(dt);
            assert!(
                (predicted - truth).abs() <= 1e-5 * truth.abs(),
                "dt {dt}: predicted {predicted} J, the reference {truth} J"
            );
        }
    }
}
