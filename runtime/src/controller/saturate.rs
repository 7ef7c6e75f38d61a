//! Stage 5: the effort limits, without making a passive command active.
//!
//! **The problem.** The arm can apply `|τ_i| ≤ l_i` only (`l_i` the joint's effort
//! limit). Clamping each joint's torque on its own, `τ_i = clamp(τ_cmd,i, −l_i, l_i)`,
//! is the nearest torque in the box, but it can turn a dissipative command into one
//! that supplies energy: a damping command `−D q̇` with `D` not diagonal has the power
//! `−q̇ᵀ D q̇ ≤ 0`, yet clipping one component and not the other changes the sign of
//! the sum `Σ q̇_i τ_i` (two joints at (1, −0.5) rad/s under `D = [[2, 1.9], [1.9, 2]]`
//! command (−1.05, −0.9) N·m of power −0.6 W; clamped at 0.1 and 10 N·m it is
//! (−0.1, −0.9) N·m and +0.35 W). The UR5 of `run_saturation.rs` (seed 1) rose 5.41 J
//! that way, against a tolerance of 9.3e-5 J, with every tick from 0.040 s to
//! 0.080 s saturated; with the limits raised out of reach the same run rose 7.9e-9 J.
//!
//! **What the command's passivity rests on.** The plant is eq. (11),
//! `I(q) q̈ + C(q, q̇) + V(q̇) + S(q) = τ (+ Jᵀ F_int)`, and the torque of eq. (12) is
//! `τ_cmd = I y + C + V + S − Jᵀ F_int`: the commanded joint acceleration `y` (eq. 12's
//! `J⁻¹ (M⁻¹ (F + F_int) − G)`, or the regularised loops (R), (R') of
//! [`super::singular`]) plus the compensation `τ_keep = C + V + S` of the arm's own
//! Coriolis, friction and gravity torques, which must be kept for the closed loop to
//! be the commanded one. The passivity argument of [`super::singular`] and
//! [`super::passivity`] is about the storage `E = T + U`: the loop's kinetic storage
//! `T = ½ q̇ᵀ B q̇` (`B` the loop's inertia: `J_dᵀ M J_d + ε I` for (R),
//! `Jᵀ (M − Λ_μ) J + (1 + ε) I` for (R')) plus the fields' potentials U. With
//! `τ = τ_cmd` the plant's `q̈` is `y` and `dE/dt ≤` the port's power. A torque
//! `τ = τ_cmd + Δ` gives `q̈ = y + I⁻¹ Δ` and adds `∂E/∂q̇ · I⁻¹ Δ = wᵀ Δ` to
//! `dE/dt`, with the loop's velocity
//!
//! ```text
//! w = I⁻¹ B q̇      (= q̇ where B = I: the arm's own inertia commanded, no regulariser)
//! ```
//!
//! (the passivity controller's `Δ = −β I q̇` gives `wᵀ Δ = −2 β T`, the power
//! [`super::passivity`] derives). So the saturation must not let `wᵀ Δ` be positive.
//!
//! **The saturation.** The held torque must lie in the box and must not supply more
//! power to the loop than the command, whose passivity the loop accounted for:
//!
//! ```text
//! τ ∈ P = { τ : |τ_i| ≤ l_i } ∩ { τ : wᵀ τ ≤ wᵀ τ_cmd }.
//! ```
//!
//! Then the saturated loop's `dE/dt` is at most the unsaturated one's. Written with the
//! part to keep, `wᵀ (τ − τ_keep) ≤ wᵀ (τ_cmd − τ_keep)`, `τ_keep` drops out: the
//! constraint is on the whole torque, and the gravity, friction and Coriolis
//! compensation and the fields' conservative part are inside `τ_cmd`, kept wherever
//! the box allows them. (The weaker `q̇ᵀ (τ − τ_keep) ≤ max(0, q̇ᵀ (τ_cmd − τ_keep))`
//! bounds the arm's kinetic energy only: an arm coasting into a valley's spring at
//! constant kinetic energy raises `E` by `dU/dt`.) The torque taken is the nearest
//! point of P to `τ_cmd`, a projection onto a box cut by one half-space. Its
//! optimality conditions give, with one multiplier `λ ≥ 0`,
//!
//! ```text
//! τ(λ) = clamp(τ_cmd − λ w, −l, l),
//! ```
//!
//! with `λ = 0` where the clamped command already satisfies the half-space (then the
//! stage is the per-joint clamp, unchanged: every run of `tests/run/` and the
//! examples, none of which saturates), and otherwise the `λ > 0` at which
//! `g(λ) = wᵀ τ(λ) − wᵀ τ_cmd` is zero. `g` is continuous, non-increasing and
//! piecewise linear in λ, with its breaks where a joint reaches its limit,
//! `λ = (τ_cmd,i ∓ l_i)/w_i`: evaluating g at the (at most 2n) breaks brackets the
//! root between two neighbours, on whose segment g is linear, so λ follows in closed
//! form (O(n²) for n ≤ 7 joints, no allocation). Where the arm has no redundant pose
//! loop to take `B` from (a redundant arm's pose task), and for the safe command of a
//! refused number (no loop of eq. 12), the power is taken at `w = q̇`: the arm's
//! physical power, which the plant's energy balance judges.
//!
//! **When the box cannot hold it.** As `λ → ∞`, `τ_i → −sign(w_i) l_i` (the joints
//! with `w_i = 0` keep their clamped torque): the least power the box has,
//! `−Σ |w_i| l_i`. When even that exceeds `wᵀ τ_cmd` (the command brakes harder than
//! the arm can, or asks the limits to hold a weight and brake at once), no torque in
//! the box is as passive as the command; the stage applies that limit, the nearest
//! to passive the arm can be ([`Saturation::reachable`] false): it brakes the loop
//! with everything it has and gives up the compensation of its weight on the moving
//! joints, so a heavy arm may sag while it brakes, and the storage rises by what the
//! command's damping could not take out. That is seed 1's UR5 (`run_saturation.rs`):
//! the regulariser switching on at 13 rad/s through the elbow singularity demands
//! the damping `½ ε̇⁺ I q̇` and the passivity controller's `−β I q̇`, up to 5 kN·m on
//! a joint rated 150 N·m, and in 25 of its saturated ticks no torque in the box is
//! as passive as that; it rises 0.425 J (tolerance 1.8e-4 J), from 5.41 J clamped
//! joint by joint, and 1.47 J with the power taken at `q̇` instead of `w`. The cure
//! is upstream: a commanded acceleration the effort limits can carry, or a
//! regulariser that grows no faster than the limits can pay for.
//!
//! **Order and what is seen.** The stage comes after the passivity controller of
//! [`super::passivity`] (its damper `−β I q̇` is part of `τ_cmd`) and after the checks
//! of the torque (every number here is finite). The torque the controller reports
//! ([`super::Controller::torque`]), the plant applies and the simulator's energy
//! verdict judges is the saturated one; the observer measures the storage on the
//! measured state, so at the next tick it sees what the applied torque did. The
//! prediction of [`super::prediction`] holds the command saturated by the same
//! [`Saturation`], at the same `w`. A joint counts as
//! saturated in a tick when its applied torque differs from the commanded one:
//! clamped at its limit, or moved along `−w` because another joint was.

use nalgebra::Vector3;

use super::Controller;
use super::damped::shifted_solve;
use crate::robot;

/// The saturation of one tick: the multiplier λ of the projection (module
/// documentation), `+∞` where the box cannot hold the command's power.
///
/// The velocity it is given (`rate`) is the one the power is taken with: the loop's
/// `w = I⁻¹ B q̇` (the stage computes it from the loop), or the joint velocity `q̇` for the
/// physical power.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation {
    lambda: f64,
}

impl Saturation {
    /// The saturation of the commanded torque `command` at the effort limits `effort`
    /// (N·m or N, positive; infinite for none), with the power taken at the joint
    /// velocity `qd` (rad/s or m/s; the loop's `w` or `q̇`): the nearest torque to
    /// `command` in the box whose power `qdᵀ τ` is at most `qdᵀ command`. All three
    /// the same length, every entry finite (the effort limits may be infinite); read
    /// the torque per joint with [`Saturation::torque`].
    pub fn new(command: &[f64], effort: &[f64], qd: &[f64]) -> Self {
        let bound: f64 = qd.iter().zip(command).map(|(v, t)| v * t).sum();
        let g = |lambda: f64| -> f64 {
            command
                .iter()
                .zip(effort)
                .zip(qd)
                .map(|((t, l), v)| v * clamp(t - lambda * v, *l))
                .sum::<f64>()
                - bound
        };
        let g0 = g(0.0);
        if g0 <= 0.0 || !g0.is_finite() {
            return Self { lambda: 0.0 };
        }
        // The largest break with g > 0 (or 0) and the smallest with g ≤ 0.
        let (mut lo, mut g_lo) = (0.0, g0);
        let (mut hi, mut g_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for ((t, l), v) in command.iter().zip(effort).zip(qd) {
            if *v == 0.0 || !l.is_finite() {
                continue;
            }
            for edge in [t - l, t + l] {
                let at = edge / v;
                if !(at > 0.0 && at.is_finite()) {
                    continue;
                }
                let g_at = g(at);
                if g_at > 0.0 {
                    if at > lo {
                        (lo, g_lo) = (at, g_at);
                    }
                } else if at < hi {
                    (hi, g_hi) = (at, g_at);
                }
            }
        }
        let lambda = if hi.is_finite() {
            // g is linear on [lo, hi].
            (lo + g_lo * (hi - lo) / (g_lo - g_hi)).clamp(lo, hi)
        } else {
            // Past every break only the joints without a limit still move with λ.
            let slope: f64 = effort
                .iter()
                .zip(qd)
                .filter(|(l, _)| !l.is_finite())
                .map(|(_, v)| v * v)
                .sum();
            if slope > 0.0 {
                lo + g_lo / slope
            } else {
                f64::INFINITY
            }
        };
        Self {
            lambda: if lambda.is_nan() { 0.0 } else { lambda },
        }
    }

    /// The plain per-joint clamp (λ = 0): for a torque held at a refused state,
    /// whose velocity is not known.
    pub fn clamped() -> Self {
        Self { lambda: 0.0 }
    }

    /// Whether a torque in the box supplies no more power than the command (false:
    /// the arm applies the least power it can, see the module documentation).
    pub fn reachable(&self) -> bool {
        self.lambda.is_finite()
    }

    /// The saturated torque of one joint from its commanded torque `command`, effort
    /// limit `effort` and velocity `qd` (those [`Saturation::new`] was given).
    pub fn torque(&self, command: f64, effort: f64, qd: f64) -> f64 {
        let t = if self.lambda == 0.0 || qd == 0.0 {
            clamp(command, effort)
        } else if self.lambda.is_infinite() {
            clamp(-qd.signum() * effort, effort)
        } else {
            clamp(command - self.lambda * qd, effort)
        };
        if t.is_finite() {
            t
        } else {
            clamp(command, effort)
        }
    }
}

/// `t` clamped to `[−limit, limit]`.
fn clamp(t: f64, limit: f64) -> f64 {
    t.clamp(-limit, limit)
}

/// The stage's buffers: the velocity the power is taken with, and the tick's q.
#[derive(Clone, Debug)]
pub(super) struct Buffers {
    pub(super) rate: Vec<f64>,
    q: Vec<f64>,
}

impl Buffers {
    pub(super) fn new(n: usize) -> Self {
        Self {
            rate: vec![0.0; n],
            q: vec![0.0; n],
        }
    }
}

impl Controller {
    /// The joint velocity the saturation takes the power with, rad/s or m/s: the
    /// loop's `w = I⁻¹ B q̇` (module documentation), so that `wᵀ Δ` is what a torque
    /// `Δ` added to the command does to the storage the verdict judges, with `B`
    /// the loop's inertia of [`super::singular`]: for a square arm (position or pose
    /// task, (R)) `B = J_dᵀ M J_d + ε I`, for a redundant arm's position task (R')
    /// `B = Jᵀ (M − Λ_μ) J + (1 + ε) I`, `Λ_μ = (W + μ²)⁻¹`. For a redundant arm's pose
    /// task, and for the safe command of a refused number (which is no closed loop of
    /// eq. 12), it is `q̇` itself: the arm's physical power. `q̇` too where the solve
    /// fails, which the torque check has already ruled out for a finite model.
    pub(super) fn saturation_rate(&mut self, qd: &[f64]) -> &[f64] {
        let n = self.n_joints();
        let task_dim = self.task_dim();
        let redundant = n > task_dim;
        let fallback = self.report.fault.is_some() || (redundant && self.pose.is_some());
        let buffers = &mut self.saturation;
        if fallback || qd.len() != n {
            buffers.rate.copy_from_slice(qd);
            return &buffers.rate;
        }
        // The end-point momentum M V_d, and for a redundant arm less Λ_μ v.
        let mut momentum = self.report.v.component_mul(&self.mass);
        if redundant {
            momentum -= shifted_solve(&self.mobility, self.mobility_shift, &self.report.v);
        }
        let angular = self.pose.as_ref().map_or_else(Vector3::zeros, |p| {
            p.inertia.component_mul(&self.report.omega)
        });
        let full = self.ws.jacobian();
        for (j, r) in buffers.rate.iter_mut().enumerate() {
            let mut t = 0.0;
            for i in 0..self.space {
                t += full[(i, j)] * momentum[i];
            }
            for k in 0..3 {
                t += full[(3 + k, j)] * angular[k];
            }
            *r = t;
        }
        buffers.q.copy_from_slice(self.ws.q.as_slice());
        let solved =
            robot::solve_mass_matrix(&self.chain, &mut self.ws, &buffers.q, &mut buffers.rate);
        let own = self.report.added_inertia + if redundant { 1.0 } else { 0.0 };
        for (r, v) in buffers.rate.iter_mut().zip(qd) {
            *r += own * v;
        }
        if solved.is_err() || buffers.rate.iter().any(|r| !r.is_finite()) {
            buffers.rate.copy_from_slice(qd);
        }
        &buffers.rate
    }

    /// Stage 5's body ([`Controller::stage_saturate`]).
    pub(super) fn saturate(&mut self, qd: Option<&[f64]>) {
        let n = self.n_joints();
        let saturation = match qd {
            Some(qd) if qd.len() == n => {
                self.saturation_rate(qd);
                Saturation::new(&self.torque, &self.effort, &self.saturation.rate)
            }
            _ => {
                self.saturation.rate.iter_mut().for_each(|r| *r = 0.0);
                Saturation::clamped()
            }
        };
        let mut saturated = false;
        for i in 0..n {
            let t = self.torque[i];
            let applied = saturation.torque(t, self.effort[i], self.saturation.rate[i]);
            if applied != t {
                saturated = true;
                self.saturation_count[i] += 1;
            }
            self.torque[i] = applied;
        }
        self.report.saturated = saturated;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(command: &[f64], effort: &[f64], qd: &[f64]) -> (Vec<f64>, Saturation) {
        let s = Saturation::new(command, effort, qd);
        let t = (0..command.len())
            .map(|i| s.torque(command[i], effort[i], qd[i]))
            .collect();
        (t, s)
    }

    fn power(qd: &[f64], t: &[f64]) -> f64 {
        qd.iter().zip(t).map(|(a, b)| a * b).sum()
    }

    #[test]
    fn the_module_example_is_clipped_active_and_projected_passive() {
        let (qd, command, effort) = ([1.0, -0.5], [-1.05, -0.9], [0.1, 10.0]);
        let clipped = [-0.1, -0.9];
        assert!(power(&qd, &clipped) > 0.3);
        let (t, s) = apply(&command, &effort, &qd);
        assert!(s.reachable());
        assert!(t[0].abs() <= 0.1 && t[1].abs() <= 10.0);
        // The half-space is active: the power is the command's, −0.6 W.
        assert!((power(&qd, &t) - power(&qd, &command)).abs() < 1e-12);
        // Joint 1 stays at its limit, joint 2 takes up the braking: τ₂ from
        // −0.1 − 0.5 τ₂ = −0.6, τ₂ = 1.0.
        assert_eq!(t[0], -0.1);
        assert!((t[1] - 1.0).abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn within_the_box_nothing_changes() {
        let (t, _) = apply(&[1.0, -2.0], &[5.0, 5.0], &[3.0, 1.0]);
        assert_eq!(t, vec![1.0, -2.0]);
    }

    #[test]
    fn beyond_what_the_box_can_brake_it_brakes_with_everything() {
        // −10 W of braking asked, 2·1 + 1·1 = 3 W is the most the arm has.
        let (t, s) = apply(&[-10.0, 0.0], &[2.0, 1.0], &[1.0, 1.0]);
        assert!(!s.reachable());
        assert_eq!(t, vec![-2.0, -1.0]);
    }

    #[test]
    fn a_joint_without_a_limit_takes_the_rest() {
        let (qd, command, effort) = ([1.0, -1.0], [-4.0, -1.0], [1.0, f64::INFINITY]);
        let (t, s) = apply(&command, &effort, &qd);
        assert!(s.reachable());
        assert_eq!(t[0], -1.0);
        assert!(
            (power(&qd, &t) - power(&qd, &command)).abs() < 1e-12,
            "{t:?}"
        );
    }
}
