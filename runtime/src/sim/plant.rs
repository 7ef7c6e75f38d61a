//! The plant: the real arm (its own parameters, the workpiece at its tip), integrated
//! at a fixed step by semi-implicit (symplectic) Euler, sub-stepped for stiff walls.
//!
//! Why semi-implicit Euler: it is symplectic, so on conservative fields it has no
//! secular energy drift (the energy verdict then measures the controller and the task,
//! not the integrator); it needs one forward-dynamics evaluation per (sub)step, which
//! keeps a Panda step within its budget; and the torque is held over each control
//! period exactly as a digital controller's zero-order hold holds it. RK4 would be
//! more accurate per step but is not symplectic, costs four evaluations, and would
//! re-sample the environment at instants the controller never sees.

use nalgebra::Vector3;

use crate::robot::{self, Chain, Gyration, RobotError, Workspace};
use crate::world::Environment;

/// The largest ω·h a sub-step may take for the stiffest wall, ω = √(k · λ_max(W)).
pub const WALL_OMEGA_STEP: f64 = 0.1;

/// At most this many sub-steps per control step.
pub const MAX_SUBSTEPS: usize = 64;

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
    total_torque: Vec<f64>,
    substeps: usize,
}

impl Plant {
    /// The plant `chain` at state (`q`, `qd`).
    pub fn new(chain: Chain, base: Vector3<f64>, space: usize, q: &[f64], qd: &[f64]) -> Self {
        let n = chain.n_joints();
        Self {
            ws: Workspace::new(&chain),
            chain,
            base,
            space,
            q: q.to_vec(),
            qd: qd.to_vec(),
            total_torque: vec![0.0; n],
            substeps: 1,
        }
    }

    /// Chooses the number of sub-steps per control step of `dt` s so that the
    /// stiffest wall (N/m) is resolved: `ω h ≤ WALL_OMEGA_STEP` with
    /// `ω = √(k · 2 λ_max(W))` at the current configuration (the factor 2 is
    /// margin for configurations where the arm is lighter at the tip).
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
            if needed.is_finite() && needed > 1.0 {
                self.substeps = (needed as usize).min(MAX_SUBSTEPS);
            }
        }
        Ok(self.substeps)
    }

    /// Sub-steps per control step.
    pub fn substeps(&self) -> usize {
        self.substeps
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

    /// Advances the state by `dt` s under joint torques `torque` (held constant) and
    /// an external end-point force: the walls of `env` (re-evaluated every sub-step)
    /// plus `extra` (held constant, e.g. the noise force). Semi-implicit Euler:
    /// `q̇ ← q̇ + h q̈(q, q̇)`, then `q ← q + h q̇`.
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
        let n = self.q.len();
        for _ in 0..self.substeps {
            let external = if env.walls.is_empty() {
                extra
            } else {
                let (x, v) = self.end_point()?;
                env.wall_force(&x, &v) + extra
            };
            // τ + Jᵀ F_ext: the environment's force acts on the arm through Jᵀ (Appendix I).
            let j = robot::jacobian(&self.chain, &mut self.ws, &self.q)?;
            for c in 0..n {
                let mut t = torque[c];
                for r in 0..self.space {
                    t += j[(r, c)] * external[r];
                }
                self.total_torque[c] = t;
            }
            let qdd = robot::forward_dynamics(
                &self.chain,
                &mut self.ws,
                &self.q,
                &self.qd,
                &self.total_torque,
            )?;
            for c in 0..n {
                self.qd[c] += h * qdd[c];
            }
            for c in 0..n {
                self.q[c] += h * self.qd[c];
            }
        }
        Ok(())
    }
}
