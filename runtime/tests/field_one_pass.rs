//! The controller's one-pass field evaluation (`task_force_and_potential`,
//! `joint_torque_and_potential`) gives, to the bit, the sums of the separate
//! `task_force`, `task_potential`, `joint_torque` and `joint_potential`, for every kind
//! of primitive, over states inside and outside each hill's radius.

#[path = "run_helpers.rs"]
mod helpers;

use imp_runtime::field::{FieldSet, FieldState};
use imp_runtime::program::Phase;
use nalgebra::Vector3;

fn check(phase: &Phase, limits: &[(f64, f64)], center: Vector3<f64>, q0: &[f64]) {
    let fields = FieldSet::new(phase, &[], limits).unwrap();
    let n = q0.len();
    let mut seed = 11u64;
    let mut next = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..2000 {
        let x = center + Vector3::new(0.4 * next(), 0.4 * next(), 0.4 * next());
        let v = Vector3::new(next(), next(), next());
        let state = FieldState {
            phase_time: 0.1,
            x,
            v,
            invaders: &[],
        };
        let (force, potential) = fields.task_force_and_potential(&state);
        let separate = fields.task_force(&state);
        for i in 0..3 {
            assert_eq!(force[i].to_bits(), separate[i].to_bits(), "force at {x:?}");
        }
        assert_eq!(
            potential.to_bits(),
            fields.task_potential(&state).to_bits(),
            "potential at {x:?}"
        );
        let q: Vec<f64> = q0.iter().map(|q| q + 3.0 * next()).collect();
        let qd: Vec<f64> = q0.iter().map(|_| next()).collect();
        let (mut one, mut two) = (vec![1.0; n], vec![2.0; n]);
        let joint_potential = fields.joint_torque_and_potential(&q, &qd, &mut one);
        fields.joint_torque(&q, &qd, &mut two);
        assert_eq!(one, two);
        assert_eq!(
            joint_potential.to_bits(),
            fields.joint_potential(&q).to_bits()
        );
    }
}

#[test]
fn one_pass_equals_the_separate_sums() {
    let panda = helpers::panda_program();
    let limits: Vec<(f64, f64)> = (0..7).map(|_| (-2.8, 2.8)).collect();
    check(
        &panda.phases[0],
        &limits,
        Vector3::new(0.45, 0.1, 0.4),
        &panda.world.start_q,
    );
    // Each primitive alone, and none.
    for k in 0..=panda.phases[0].primitives.len() {
        let mut phase = panda.phases[0].clone();
        phase.primitives = phase.primitives.into_iter().skip(k).take(1).collect();
        check(
            &phase,
            &limits,
            Vector3::new(0.45, 0.1, 0.4),
            &panda.world.start_q,
        );
    }
}
