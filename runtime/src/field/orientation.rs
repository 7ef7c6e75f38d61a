//! The orientation valley: an attractive elastic field on the end-point's orientation,
//! a potential on SO(3) with its torque the exact gradient.
//!
//! # The potential
//!
//! With `Q` the end-point's orientation and `Q₀` the target's (unit quaternions,
//! world ← frame), the error quaternion `Q_e = Q₀* ⊗ Q = (w, ε)` is the rotation from
//! the target frame to the end-point frame; ε, its vector part, is `sin(θ/2) a` for a
//! turn by θ about the unit axis a (the same components in the target frame and in the
//! end-point frame, since a turn leaves its axis alone). The potential is
//!
//! ```text
//! U = 2 εᵀ K ε
//! ```
//!
//! with K the rotational stiffness (N·m/rad, symmetric positive definite, in the
//! **target frame's axes**: a tool that is soft about its own axis and stiff in tilt
//! says so in the tool's terms). For a scalar stiffness `K = k 1` this is
//! `U = 2 k sin²(θ/2) = k (1 − cos θ)`, which is `½ k θ²` to fourth order: near the
//! target the valley is the linear rotational spring of stiffness k, as a position
//! valley is `½ k e²`.
//!
//! Why this form and not the geodesic `½ k θ²`: U depends on ε only through `εᵀ K ε`,
//! which is the same for Q_e and −Q_e, so it is a smooth function on SO(3) itself —
//! no sign of the quaternion to choose, no seam, and no "unwinding" (a field on the
//! double cover that drives −Q_e the long way round). The geodesic form is not
//! differentiable at θ = π, where the shortest way back jumps. The price is that the
//! restoring torque `k sin θ` peaks at 90° and falls to zero at a half turn (where U
//! has its maximum 2 λmax(K)), so a bounded potential, like a force-bounded valley:
//! `U ≤ 2 λmax(K)` everywhere, and its one minimum is U = 0 at Q = ±Q₀.
//!
//! # The torque
//!
//! The error's rate is `Q̇_e = ½ Q_e ⊗ (0, ω_b)` with `ω_b = Rᵀ ω` the angular velocity
//! in the end-point frame (R the end-point's rotation matrix), so
//! `ε̇ = ½ (w ω_b + ε × ω_b)` and
//! `U̇ = 4 εᵀ K ε̇ = 2 (w K ε + (K ε) × ε) · ω_b`. The elastic torque, with power
//! `τ · ω = −U̇`, is therefore
//!
//! ```text
//! τ = −2 R (w K ε + (K ε) × ε)        (N·m, world axes)
//! ```
//!
//! exactly the gradient: no approximation of small angles. For `K = k 1` the cross
//! term vanishes and `τ = −2 k w ε_world = −k sin θ a_world`. The damping torque is
//! `−D_w (ω − ω₀)` with `D_w = R₀ D R₀ᵀ` the damping (N·m·s/rad, target axes, positive
//! semidefinite) in world axes: it only dissipates. Eq. (8) of the paper for rotation:
//! the elastic part is minus the gradient of a potential, so it cannot generate
//! energy.
//!
//! # A moving target
//!
//! With a schedule (`orientation A to B over T`) the target turns from Q_A to Q_B
//! along the shorter great arc of the quaternion sphere (slerp) and then rests at Q_B:
//! with `Q_A* ⊗ Q_B = (cos(θ/2), sin(θ/2) a)`, θ ∈ [0, π],
//!
//! ```text
//! Q₀(t) = Q_A ⊗ (cos(θ s/2), sin(θ s/2) a),   s = min(t/T, 1)
//! ```
//!
//! a turn at the constant angular speed θ/T about the fixed axis `R_A a` (world axes),
//! so `ω₀ = R_A a θ/T` while it turns and zero after. The potential is then
//! time-varying, like a moving position target's, and the damping acts on the
//! angular velocity relative to the target's, `−D_w (ω − ω₀)` with `D_w = R₀(t) D
//! R₀(t)ᵀ`: the valley is an active source (`ω₀ ≠ 0` does work through both parts).
//!
//! A planar arm's orientation is its end angle φ about z: its valley has a target
//! turned about z and `K = diag(0, 0, k)`, and then `U = k (1 − cos(φ − φ₀))` and
//! `τ_z = −k sin(φ − φ₀)`, well defined on the circle.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// What a rotational field reads: the end-point's orientation and angular velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationState {
    /// Time since the phase began, s.
    pub phase_time: f64,
    /// The end-point's orientation, world ← end-point.
    pub orientation: UnitQuaternion<f64>,
    /// The end-point's angular velocity ω, rad/s, world axes.
    pub omega: Vector3<f64>,
}

/// An orientation valley: `U = 2 εᵀ K ε` and `τ = −2 R (w K ε + (K ε) × ε) − D_w ω`
/// (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct OrientationValley {
    /// The target orientation Q₀, world ← target.
    pub target: UnitQuaternion<f64>,
    /// K, N·m/rad, target axes, symmetric positive definite.
    pub stiffness: Matrix3<f64>,
    /// D, N·m·s/rad, target axes, symmetric positive semidefinite.
    pub damping: Matrix3<f64>,
    /// Q₀* (the conjugate of the target), formed once.
    target_inverse: UnitQuaternion<f64>,
    /// D in world axes, `R₀ D R₀ᵀ`, formed once.
    damping_world: Matrix3<f64>,
    /// The slerp to a final orientation, when the target moves.
    schedule: Option<Slerp>,
}

/// A moving target's orientation Q₀(t) and angular velocity ω₀(t) (rad/s, world axes).
type Frame = (UnitQuaternion<f64>, Vector3<f64>);

/// A target turning from Q_A to Q_B at constant angular speed (see the module
/// documentation).
#[derive(Clone, Debug, PartialEq)]
struct Slerp {
    /// θ a, the turn `Q_A* ⊗ Q_B` as a rotation vector in Q_A's axes (θ ≤ π).
    turn: Vector3<f64>,
    /// The final target Q_B.
    end: UnitQuaternion<f64>,
    /// T, s (positive: a non-positive or non-finite time jumps to the end).
    time: f64,
    /// ω₀ = R_A θ a / T, rad/s, world axes.
    omega: Vector3<f64>,
}

impl OrientationValley {
    /// An orientation valley at `target` with stiffness `stiffness` (N·m/rad) and
    /// damping `damping` (N·m·s/rad), both in the target frame's axes.
    pub fn new(
        target: UnitQuaternion<f64>,
        stiffness: Matrix3<f64>,
        damping: Matrix3<f64>,
    ) -> Self {
        let r0 = target.to_rotation_matrix();
        Self {
            target,
            stiffness,
            damping,
            target_inverse: target.inverse(),
            damping_world: r0.matrix() * damping * r0.matrix().transpose(),
            schedule: None,
        }
    }

    /// The same valley with its target turning from its `target` to `end` in `time`
    /// s along the shorter arc, then resting at `end`.
    pub fn turning_to(mut self, end: UnitQuaternion<f64>, time: f64) -> Self {
        let mut relative = (self.target_inverse * end).into_inner();
        // q and −q are one orientation: the shorter arc has w ≥ 0.
        if relative.w < 0.0 {
            relative = -relative;
        }
        let turn = UnitQuaternion::new_unchecked(relative).scaled_axis();
        let moving = time.is_finite() && time > 0.0;
        let omega = if moving {
            self.target * turn / time
        } else {
            Vector3::zeros()
        };
        self.schedule = Some(Slerp {
            turn,
            end,
            time: if moving { time } else { 0.0 },
            omega,
        });
        self
    }

    /// Whether the target moves (an active source: a moving potential can do work).
    pub fn is_moving(&self) -> bool {
        self.schedule
            .as_ref()
            .is_some_and(|s| s.time > 0.0 && s.turn.norm() > 0.0)
    }

    /// The target Q₀(t) and its angular velocity ω₀(t) (rad/s, world axes) at `t` s
    /// after the phase began.
    pub fn target_at(&self, t: f64) -> (UnitQuaternion<f64>, Vector3<f64>) {
        match &self.schedule {
            None => (self.target, Vector3::zeros()),
            Some(s) if s.time > 0.0 && t < s.time => {
                let fraction = t.max(0.0) / s.time;
                (
                    self.target * UnitQuaternion::from_scaled_axis(s.turn * fraction),
                    s.omega,
                )
            }
            Some(s) => (s.end, Vector3::zeros()),
        }
    }

    /// An orientation valley from a target `[w, x, y, z]` (normalised here) and
    /// stiffness and damping matrices by rows (3 × 3 in the target axes; 1 × 1 for a
    /// planar arm: the value about z).
    pub fn from_program(
        target: &[f64],
        stiffness: &[Vec<f64>],
        damping: Option<&[Vec<f64>]>,
    ) -> Self {
        Self::new(
            quaternion(target),
            rotational_matrix(stiffness),
            damping
                .map(rotational_matrix)
                .unwrap_or_else(Matrix3::zeros),
        )
    }

    /// The error quaternion at time `t` s: its scalar part w and vector part ε, and the
    /// target's rotation matrix and angular velocity (for the damping).
    fn error_at(
        &self,
        orientation: &UnitQuaternion<f64>,
        t: f64,
    ) -> (f64, Vector3<f64>, Option<Frame>) {
        if self.schedule.is_none() {
            let (w, epsilon) = self.error(orientation);
            return (w, epsilon, None);
        }
        let (target, omega) = self.target_at(t);
        let e = (target.inverse() * orientation).into_inner();
        (e.w, e.imag(), Some((target, omega)))
    }

    /// The angle θ ∈ [0, π] between the end-point's orientation and the target at `t`
    /// s after the phase began, rad.
    pub fn angle_at(&self, orientation: &UnitQuaternion<f64>, t: f64) -> f64 {
        let (w, epsilon, _) = self.error_at(orientation, t);
        2.0 * epsilon.norm().atan2(w.abs())
    }

    /// The error quaternion `Q_e = Q₀* ⊗ Q`: its scalar part w and vector part ε.
    pub fn error(&self, orientation: &UnitQuaternion<f64>) -> (f64, Vector3<f64>) {
        let e = (self.target_inverse * orientation).into_inner();
        (e.w, e.imag())
    }

    /// The angle θ ∈ [0, π] between the end-point's orientation and the target, rad.
    pub fn angle(&self, orientation: &UnitQuaternion<f64>) -> f64 {
        let (w, epsilon) = self.error(orientation);
        2.0 * epsilon.norm().atan2(w.abs())
    }

    /// Potential `U = 2 εᵀ K ε`, J (about the target at the state's phase time).
    pub fn potential(&self, s: &RotationState) -> f64 {
        let (_, epsilon, _) = self.error_at(&s.orientation, s.phase_time);
        2.0 * epsilon.dot(&(self.stiffness * epsilon))
    }

    /// The elastic torque `−2 R (w K ε + (K ε) × ε)` (N·m, world axes) and the
    /// potential (J), sharing the error, about the fixed (or starting) target.
    pub fn elastic(&self, orientation: &UnitQuaternion<f64>) -> (Vector3<f64>, f64) {
        let (w, epsilon) = self.error(orientation);
        self.elastic_of(orientation, w, epsilon)
    }

    fn elastic_of(
        &self,
        orientation: &UnitQuaternion<f64>,
        w: f64,
        epsilon: Vector3<f64>,
    ) -> (Vector3<f64>, f64) {
        let k_epsilon = self.stiffness * epsilon;
        let body = -2.0 * (k_epsilon * w + k_epsilon.cross(&epsilon));
        (orientation * body, 2.0 * epsilon.dot(&k_epsilon))
    }

    /// Torque on the end-point (N·m, world axes) and potential (J).
    pub fn torque_and_potential(&self, s: &RotationState) -> (Vector3<f64>, f64) {
        let (w, epsilon, moving) = self.error_at(&s.orientation, s.phase_time);
        let (elastic, potential) = self.elastic_of(&s.orientation, w, epsilon);
        let damping = match moving {
            None => self.damping_world * s.omega,
            Some((target, omega)) => {
                let r0 = target.to_rotation_matrix();
                r0.matrix() * (self.damping * (r0.matrix().transpose() * (s.omega - omega)))
            }
        };
        (elastic - damping, potential)
    }

    /// Torque on the end-point, N·m, world axes.
    pub fn torque(&self, s: &RotationState) -> Vector3<f64> {
        self.torque_and_potential(s).0
    }
}

/// A program's orientation `[w, x, y, z]` as a unit quaternion (normalised here).
pub(super) fn quaternion(q: &[f64]) -> UnitQuaternion<f64> {
    let component = |i: usize| q.get(i).copied().unwrap_or(0.0);
    UnitQuaternion::new_normalize(Quaternion::new(
        component(0),
        component(1),
        component(2),
        component(3),
    ))
}

/// A program's rotational matrix (3 × 3 by rows, or 1 × 1 for the z axis of a planar
/// arm) as a `Matrix3` in the target axes.
pub(super) fn rotational_matrix(m: &[Vec<f64>]) -> Matrix3<f64> {
    if m.len() == 1 {
        let value = m[0].first().copied().unwrap_or(0.0);
        Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, value))
    } else {
        super::matrix(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    /// Deterministic pseudo-random numbers in (−1, 1).
    fn numbers(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn random_rotation(next: &mut impl FnMut() -> f64) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(Quaternion::new(next(), next(), next(), next()))
    }

    /// A symmetric positive definite matrix with eigenvalues in (5, 50), turned.
    fn random_stiffness(next: &mut impl FnMut() -> f64) -> Matrix3<f64> {
        let turn = random_rotation(next).to_rotation_matrix();
        let diagonal = Vector3::new(
            27.5 + 22.5 * next(),
            27.5 + 22.5 * next(),
            27.5 + 22.5 * next(),
        );
        turn.matrix() * Matrix3::from_diagonal(&diagonal) * turn.matrix().transpose()
    }

    fn at_rest(orientation: UnitQuaternion<f64>) -> RotationState {
        RotationState {
            phase_time: 0.0,
            orientation,
            omega: Vector3::zeros(),
        }
    }

    /// Orientations spread over SO(3), half of them within 1e-3 rad of a half turn
    /// from the target (where the torque's direction is hardest to get right).
    fn orientations(
        valley: &OrientationValley,
        next: &mut impl FnMut() -> f64,
    ) -> Vec<UnitQuaternion<f64>> {
        (0..200)
            .map(|i| {
                if i % 2 == 0 {
                    random_rotation(next)
                } else {
                    let axis = Unit::new_normalize(Vector3::new(next(), next(), next()));
                    let angle = std::f64::consts::PI - 1e-3 * (next() + 1.0) / 2.0;
                    valley.target * UnitQuaternion::from_axis_angle(&axis, angle)
                }
            })
            .collect()
    }

    /// The torque is minus the gradient of U on SO(3): along each world axis e_k,
    /// `d/dt U(exp([e_k] t) R)` at t = 0 equals `−τ · e_k`, by central differences.
    #[test]
    fn torque_is_minus_the_gradient_on_so3() {
        let mut next = numbers(0x5eed_0f50_3abc_0001);
        let h = 1e-6;
        for _ in 0..10 {
            let valley = OrientationValley::new(
                random_rotation(&mut next),
                random_stiffness(&mut next),
                Matrix3::zeros(),
            );
            for q in orientations(&valley, &mut next) {
                let tau = valley.torque(&at_rest(q));
                for k in 0..3 {
                    let axis = Unit::new_unchecked(Vector3::ith(k, 1.0));
                    let turned = |t: f64| UnitQuaternion::from_axis_angle(&axis, t) * q;
                    let slope = (valley.potential(&at_rest(turned(h)))
                        - valley.potential(&at_rest(turned(-h))))
                        / (2.0 * h);
                    assert!(
                        (tau[k] + slope).abs() < 1e-7 * (1.0 + slope.abs()),
                        "axis {k} at {q:?}: torque {} vs −dU {}",
                        tau[k],
                        -slope
                    );
                }
            }
        }
    }

    /// U ≥ 0, zero exactly at the target (either sign of its quaternion), positive
    /// elsewhere, at most 2 λmax(K), and `½ k θ²` near the target.
    #[test]
    fn potential_is_non_negative_with_its_one_minimum_at_the_target() {
        let mut next = numbers(0x0bad_cafe_1234_5678);
        for _ in 0..10 {
            let stiffness = random_stiffness(&mut next);
            let largest = stiffness.symmetric_eigenvalues().max();
            let smallest = stiffness.symmetric_eigenvalues().min();
            let valley =
                OrientationValley::new(random_rotation(&mut next), stiffness, Matrix3::zeros());
            assert!(valley.potential(&at_rest(valley.target)) < 1e-24);
            let flipped = UnitQuaternion::new_unchecked(-valley.target.into_inner());
            assert!(valley.potential(&at_rest(flipped)) < 1e-24);
            for q in orientations(&valley, &mut next) {
                let u = valley.potential(&at_rest(q));
                let theta = valley.angle(&q);
                // 2 λmin sin²(θ/2) ≤ U ≤ 2 λmax sin²(θ/2): zero only where θ = 0.
                let s2 = (theta / 2.0).sin().powi(2);
                assert!(
                    u >= 2.0 * smallest * s2 * (1.0 - 1e-12),
                    "U = {u} at θ = {theta}"
                );
                assert!(u <= 2.0 * largest * s2 * (1.0 + 1e-12));
                assert!(u > 0.0);
            }
            // Small turns: U = ½ θ² aᵀ K a to within O(θ⁴).
            let axis = Unit::new_normalize(Vector3::new(next(), next(), next()));
            let theta = 1e-3;
            let q = valley.target * UnitQuaternion::from_axis_angle(&axis, theta);
            let quadratic = 0.5 * theta * theta * axis.dot(&(stiffness * axis.into_inner()));
            assert!((valley.potential(&at_rest(q)) - quadratic).abs() < 1e-6 * quadratic);
        }
    }

    /// An elastic field does no net work around a closed loop of orientations: the
    /// loop `R(s) = R₀ exp([a] α(s)) exp([b] β(s))` with α, β periodic, by the midpoint
    /// rule on 20 000 segments (ω from the segment's relative rotation).
    #[test]
    fn no_work_around_closed_loops_in_so3() {
        let mut next = numbers(0xfeed_beef_0000_0042);
        for _ in 0..5 {
            let valley = OrientationValley::new(
                random_rotation(&mut next),
                random_stiffness(&mut next),
                Matrix3::zeros(),
            );
            let a = Unit::new_normalize(Vector3::new(next(), next(), next()));
            let b = Unit::new_normalize(Vector3::new(next(), next(), next()));
            let start = random_rotation(&mut next);
            let point = |s: f64| {
                let tau = std::f64::consts::TAU;
                start
                    * UnitQuaternion::from_axis_angle(&a, 2.5 * (tau * s).sin())
                    * UnitQuaternion::from_axis_angle(&b, 1.5 * (1.0 - (2.0 * tau * s).cos()))
            };
            let segments = 20_000;
            let (mut work, mut magnitude) = (0.0, 0.0);
            for i in 0..segments {
                let (s0, s1) = (i as f64 / segments as f64, (i + 1) as f64 / segments as f64);
                let (q0, q1) = (point(s0), point(s1));
                // The world-axis rotation vector from q0 to q1.
                let step = (q1 * q0.inverse()).scaled_axis();
                let mid = q0.slerp(&q1, 0.5);
                let tau = valley.torque(&at_rest(mid));
                work += tau.dot(&step);
                magnitude += tau.norm() * step.norm();
            }
            assert!(magnitude > 1.0, "the loop crosses the field: {magnitude} J");
            assert!(
                work.abs() < 1e-6 * magnitude,
                "work around the loop {work} J of {magnitude}"
            );
        }
    }

    /// A scalar stiffness: `τ = −k sin θ a` (the closed form), and the damping torque
    /// `−R₀ D R₀ᵀ ω`, whose power `τ_d · ω` is never positive.
    #[test]
    fn scalar_valley_has_the_closed_form_and_damping_only_dissipates() {
        let mut next = numbers(0x1111_2222_3333_4444);
        let k = 30.0;
        let target = random_rotation(&mut next);
        let damping = random_stiffness(&mut next) * 0.01;
        let valley = OrientationValley::new(target, Matrix3::identity() * k, damping);
        for _ in 0..50 {
            let axis = Unit::new_normalize(Vector3::new(next(), next(), next()));
            let theta = std::f64::consts::PI * (next() + 1.0) / 2.0 * 0.999;
            let q = target * UnitQuaternion::from_axis_angle(&axis, theta);
            let (elastic, _) = valley.elastic(&q);
            let axis_world = target * axis.into_inner();
            assert!((elastic + axis_world * k * theta.sin()).norm() < 1e-12);
            let omega = Vector3::new(next(), next(), next());
            let s = RotationState {
                phase_time: 0.0,
                orientation: q,
                omega,
            };
            let damping_torque = valley.torque(&s) - elastic;
            assert!(damping_torque.dot(&omega) <= 0.0);
        }
    }

    /// The schedule is the closed-form slerp: at time t the target is exactly
    /// `Q_A ⊗ (cos(θ t/2T), sin(θ t/2T) a)`, its angular velocity the constant
    /// `R_A a θ/T` (and the central difference of the target), and after T it rests at
    /// Q_B; the longer way written (−Q_B) takes the shorter arc.
    #[test]
    fn schedule_is_the_closed_form_slerp() {
        let mut next = numbers(0x51e7_0000_0000_0001);
        for _ in 0..50 {
            let start = random_rotation(&mut next);
            let axis = Unit::new_normalize(Vector3::new(next(), next(), next()));
            let theta = std::f64::consts::PI * (next() + 1.0) / 2.0 * 0.999;
            let time = 2.0 + next();
            let end = start * UnitQuaternion::from_axis_angle(&axis, theta);
            let written = if next() > 0.0 {
                end
            } else {
                UnitQuaternion::new_unchecked(-end.into_inner())
            };
            let valley = OrientationValley::new(start, Matrix3::identity(), Matrix3::zeros())
                .turning_to(written, time);
            assert!(valley.is_moving());
            let omega = start * axis.into_inner() * (theta / time);
            for i in 0..=20 {
                let t = time * f64::from(i) / 20.0 * 0.999;
                let (q, w) = valley.target_at(t);
                let half = theta * t / time / 2.0;
                let a = axis.into_inner() * half.sin();
                let closed = start.into_inner() * Quaternion::new(half.cos(), a.x, a.y, a.z);
                let q = q.into_inner();
                assert!((q - closed).norm() < 1e-12, "t = {t}: {q:?} vs {closed:?}");
                assert!((w - omega).norm() < 1e-12 * (1.0 + omega.norm()));
                // ω₀ is the target's rate: the world-axis turn over ±h.
                let h = 1e-6;
                let (qa, qb) = (
                    valley.target_at(t + 0.5 * h).0,
                    valley.target_at(t - 0.5 * h).0,
                );
                if t > h && t + h < time {
                    let rate = (qa * qb.inverse()).scaled_axis() / h;
                    assert!((rate - omega).norm() < 1e-6 * (1.0 + omega.norm()));
                }
                // The angle to the moving target, measured at the target, is zero.
                assert!(valley.angle_at(&UnitQuaternion::new_unchecked(q), t) < 1e-7);
            }
            let (q, w) = valley.target_at(time + 0.1);
            assert!(q.angle_to(&end) < 1e-12 && w == Vector3::zeros());
            assert!(valley.angle_at(&end, 5.0 * time) < 1e-7);
        }
    }

    /// A moving target's damping acts on the angular velocity relative to the
    /// target's: an end-point that turns with the target on it feels no torque.
    #[test]
    fn scheduled_valley_damps_relative_to_the_target() {
        let mut next = numbers(0x51e7_0000_0000_0002);
        let start = random_rotation(&mut next);
        let end = random_rotation(&mut next);
        let valley = OrientationValley::new(
            start,
            random_stiffness(&mut next),
            random_stiffness(&mut next) * 0.05,
        )
        .turning_to(end, 3.0);
        let (q, omega) = valley.target_at(1.2);
        let s = RotationState {
            phase_time: 1.2,
            orientation: q,
            omega,
        };
        let (tau, u) = valley.torque_and_potential(&s);
        assert!(tau.norm() < 1e-9 && u < 1e-18, "{tau:?}, {u}");
        let still = RotationState {
            omega: Vector3::zeros(),
            ..s
        };
        assert!(valley.torque(&still).dot(&omega) > 0.0);
    }

    /// A planar valley (1 × 1 about z) is `τ_z = −k sin(φ − φ₀)` and
    /// `U = k (1 − cos(φ − φ₀))`.
    #[test]
    fn planar_valley_is_the_circle_potential() {
        let k = 12.0;
        let phi0 = 0.7_f64;
        let target = [(phi0 / 2.0).cos(), 0.0, 0.0, (phi0 / 2.0).sin()];
        let valley = OrientationValley::from_program(&target, &[vec![k]], Some(&[vec![0.5]]));
        for i in 0..64 {
            let phi = -6.0 + 0.2 * f64::from(i);
            let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi);
            let s = RotationState {
                phase_time: 0.0,
                orientation: q,
                omega: Vector3::new(0.0, 0.0, 2.0),
            };
            let (tau, u) = valley.torque_and_potential(&s);
            assert!((u - k * (1.0 - (phi - phi0).cos())).abs() < 1e-12);
            assert!((tau.z - (-k * (phi - phi0).sin() - 0.5 * 2.0)).abs() < 1e-12);
            assert!(tau.x.abs() < 1e-12 && tau.y.abs() < 1e-12);
        }
    }
}
