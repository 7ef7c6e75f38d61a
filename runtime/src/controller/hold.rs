//! The energy one held control period exchanges with the fields: the one computation
//! the energy verdict's tolerance (`sim`, `energy_tolerance`) and the passivity
//! observer's allowance ([`super::passivity`]) both read.
//!
//! The controller holds its command over each period `dt`. Holding a field's force
//! `F_k` while the end-point moves by `Δx` does the work `F_k · Δx`, where the
//! continuous field would do `½ (F_k + F_k+1) · Δx` (the trapezoid of its path
//! integral, exact for a linear field); so the hold injects
//!
//! ```text
//! −½ (F_k+1 − F_k) · Δx
//! ```
//!
//! when that is positive: for a spring of stiffness k, `½ k |Δx|²`, the negative
//! damping `k·dt/2` of a half-period delay. Inside the sampled-data limit `k·dt/2 < b`
//! (E0570, E0571) the held damping takes it back over the next periods; from rest it
//! cannot in the first (the held damping force `b·v_k` is zero there). The verdict
//! therefore tolerates the largest single period's exchange, not their sum, which
//! grows with the very instability E0570 names (outside the limit the energy grows
//! swing after swing and shows as a rise).
//!
//! Every field the controller holds is in it, each by its own port:
//!
//! - the position fields by `−½ ΔF · Δx`; a square arm's joint fields (posture,
//!   barrier) and guards reach the end-point as `J⁻ᵀ τ` and are part of F;
//! - a redundant arm's joint fields, which act in its null space outside F, by
//!   `−½ Δτ · Δq`;
//! - with the orientation commanded, the rotational fields by `−½ Δτ_r · Δθ`, Δθ the
//!   rotation vector from the last orientation to this one (world axes).
//!
//! Each term counts where it is positive (an exchange the hold takes back is not a
//! rise the verdict must tolerate). Walls and joint stops need none: the controller
//! does not hold them; they act in the plant at every sub-step, and what that
//! integration does wrong is the simulator's error estimate.
//!
//! The positions are the controller's model values (its end-point, orientation and
//! the measured joints), as are the energies the verdict judges. The first tick after
//! [`HoldExchange::reset`] (a phase's first: its fields changed, which is no hold)
//! exchanges nothing. The computation allocates nothing.

use nalgebra::{UnitQuaternion, Vector3};

/// What one tick holds, for the exchange with the next (controller model values).
#[derive(Clone, Copy, Debug)]
pub struct HeldFields<'a> {
    /// The commanded end-point force, N, and the end-point, m (world frame).
    pub force: Vector3<f64>,
    pub x: Vector3<f64>,
    /// The rotational fields' torque, N·m, and the end-point's orientation (zero and
    /// the identity without orientation).
    pub torque: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    /// A redundant arm's joint fields' torque (N·m or N) and joint positions; empty
    /// for a square arm.
    pub joint_torque: &'a [f64],
    pub q: &'a [f64],
}

/// The last tick's held fields, for the exchange of the period since.
#[derive(Clone, Debug)]
pub struct HoldExchange {
    /// Whether a tick has been held since the last reset.
    held: bool,
    force: Vector3<f64>,
    x: Vector3<f64>,
    torque: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
    joint_torque: Vec<f64>,
    q: Vec<f64>,
}

impl HoldExchange {
    /// Nothing held yet, for an arm of `n_joints` joints.
    pub fn new(n_joints: usize) -> Self {
        Self {
            held: false,
            force: Vector3::zeros(),
            x: Vector3::zeros(),
            torque: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            joint_torque: vec![0.0; n_joints],
            q: vec![0.0; n_joints],
        }
    }

    /// Forgets the last tick: the next exchange is zero.
    pub fn reset(&mut self) {
        self.held = false;
    }

    /// The energy the period from the last tick to `now` exchanged by the hold, J
    /// (zero after a reset), and `now` kept for the next period.
    pub fn exchange(&mut self, now: &HeldFields) -> f64 {
        let exchanged = if self.held {
            let position = -0.5 * (now.force - self.force).dot(&(now.x - self.x));
            let mut joint = 0.0;
            for ((tau, q), (last_tau, last_q)) in now
                .joint_torque
                .iter()
                .zip(now.q)
                .zip(self.joint_torque.iter().zip(&self.q))
            {
                joint -= 0.5 * (tau - last_tau) * (q - last_q);
            }
            let turn = (now.orientation * self.orientation.inverse()).scaled_axis();
            let rotation = -0.5 * (now.torque - self.torque).dot(&turn);
            position.max(0.0) + joint.max(0.0) + rotation.max(0.0)
        } else {
            0.0
        };
        self.held = true;
        self.force = now.force;
        self.x = now.x;
        self.torque = now.torque;
        self.orientation = now.orientation;
        for (last, value) in self.joint_torque.iter_mut().zip(now.joint_torque) {
            *last = *value;
        }
        for (last, value) in self.q.iter_mut().zip(now.q) {
            *last = *value;
        }
        exchanged
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn held<'a>(force: Vector3<f64>, x: Vector3<f64>) -> HeldFields<'a> {
        HeldFields {
            force,
            x,
            torque: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            joint_torque: &[],
            q: &[],
        }
    }

    /// A spring of 100 N/m held while the end-point moves 10 mm exchanges
    /// ½ k Δx² = 5 mJ; moving back towards the spring's rest the exchange is negative
    /// and counts as none; after a reset the first period exchanges nothing.
    #[test]
    fn a_held_spring_exchanges_half_k_dx_squared() {
        let k = 100.0;
        let mut hold = HoldExchange::new(2);
        assert_eq!(
            hold.exchange(&held(Vector3::zeros(), Vector3::zeros())),
            0.0
        );
        let x = Vector3::new(0.01, 0.0, 0.0);
        let e = hold.exchange(&held(-k * x, x));
        assert!((e - 0.5 * k * 0.01 * 0.01).abs() < 1e-15, "{e}");
        // A force that falls while the end-point moves on (a damper letting go):
        // −½ ΔF·Δx < 0.
        let further = Vector3::new(0.02, 0.0, 0.0);
        assert_eq!(hold.exchange(&held(Vector3::zeros(), further)), 0.0);
        hold.reset();
        let far = Vector3::new(0.5, 0.0, 0.0);
        assert_eq!(
            hold.exchange(&held(-k * far, far)),
            0.0,
            "a phase's first tick"
        );
    }

    /// A rotational spring of 100 N·m/rad turned 0.1 rad in one period exchanges
    /// ½ k Δθ² = 0.5 J, about any axis.
    #[test]
    fn a_held_rotational_spring_exchanges_half_k_dtheta_squared() {
        let k = 100.0;
        for axis in [Vector3::z_axis(), Vector3::x_axis()] {
            let mut hold = HoldExchange::new(3);
            hold.exchange(&held(Vector3::zeros(), Vector3::zeros()));
            let turn = 0.1;
            let e = hold.exchange(&HeldFields {
                torque: -k * turn * axis.into_inner(),
                orientation: UnitQuaternion::from_axis_angle(&axis, turn),
                ..held(Vector3::zeros(), Vector3::zeros())
            });
            assert!((e - 0.5 * k * turn * turn).abs() < 1e-12, "{e}");
        }
    }

    /// A redundant arm's joint field of 20 N·m/rad on one joint, turned 0.05 rad,
    /// exchanges ½ k Δq² = 25 mJ; the terms of the three ports add.
    #[test]
    fn the_joint_fields_and_the_position_fields_exchanges_add() {
        let (k, kj) = (100.0, 20.0);
        let mut hold = HoldExchange::new(3);
        let rest = [0.0; 3];
        hold.exchange(&HeldFields {
            joint_torque: &rest,
            q: &rest,
            ..held(Vector3::zeros(), Vector3::zeros())
        });
        let q = [0.0, 0.05, 0.0];
        let tau = [0.0, -kj * 0.05, 0.0];
        let x = Vector3::new(0.0, 0.01, 0.0);
        let e = hold.exchange(&HeldFields {
            joint_torque: &tau,
            q: &q,
            ..held(-k * x, x)
        });
        let expected = 0.5 * kj * 0.05 * 0.05 + 0.5 * k * 0.01 * 0.01;
        assert!((e - expected).abs() < 1e-15, "{e} against {expected}");
    }
}
