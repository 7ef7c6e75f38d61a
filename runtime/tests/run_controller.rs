//! Eq. (12) against the arm's own dynamics: at random states, the torque the controller
//! commands, applied with the interface force to the (identical) arm, produces the
//! end-point acceleration `M⁻¹ (F + F_int)` of eq. (8) — for a square Jacobian (the
//! 2-link arm, the spherical arm) and for the redundant 3-link arm, whose joint-space
//! fields act in the null space and change no end-point acceleration.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
use imp_runtime::program::{Anchor, Field, RobotSpec};
use imp_runtime::robot::{self, Workspace};
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::Vector3;
use proptest::prelude::*;

/// The end-point acceleration J q̈ + J̇ q̇ (m/s²) when the arm is driven by τ and the
/// environment pushes the end-point with `fint`.
fn acceleration(
    spec: &RobotSpec,
    space: usize,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fint: Vector3<f64>,
) -> Vector3<f64> {
    let arm = build_arm(spec, Scaling::default(), 0.0, None).unwrap();
    let mut ws = Workspace::new(&arm.chain);
    let j = robot::jacobian(&arm.chain, &mut ws, q).unwrap().clone();
    let total: Vec<f64> = (0..q.len())
        .map(|c| tau[c] + (0..space).map(|r| j[(r, c)] * fint[r]).sum::<f64>())
        .collect();
    let qdd = robot::forward_dynamics(&arm.chain, &mut ws, q, qd, &total)
        .unwrap()
        .clone();
    let drift = *robot::jdot_qd(&arm.chain, &mut ws, q, qd).unwrap();
    Vector3::from_fn(|r, _| {
        if r < space {
            (0..q.len()).map(|c| j[(r, c)] * qdd[c]).sum::<f64>() + drift[r]
        } else {
            0.0
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn commanded_torque_realises_the_commanded_end_point_acceleration(
        kind in 0usize..3,
        a in -1.0f64..1.0, bq in 0.4f64..2.4, c in -1.0f64..1.0,
        w in prop::array::uniform3(-1.0f64..1.0),
        f in prop::array::uniform3(-5.0f64..5.0),
        with_joint_fields in any::<bool>(),
    ) {
        let (spec, space, q, mass) = match kind {
            0 => (two_link([0.0, -9.81, 0.0]), 2, vec![a, bq], 2.0),
            1 => (three_link(), 2, vec![a, bq, c], 3.0),
            _ => (spherical(), 3, vec![a, 0.3 * c, 0.4 + 0.2 * bq], 4.0),
        };
        let n = q.len();
        let qd: Vec<f64> = w[..n].to_vec();
        let fint = Vector3::from_fn(|i, _| if i < space { f[i] } else { 0.0 });
        let center: Vec<f64> = vec![0.3; space];
        let mut primitives = vec![
            valley("v", &center, 250.0, 15.0),
            sphere_hill("h", Anchor::Fixed(vec![0.35; space]), 0.01, 0.4, 0.8),
            damper("d", space, 5.0),
        ];
        if with_joint_fields {
            primitives.push(prim("rest", Field::Posture { q: vec![0.2; n], stiffness: vec![3.0; n], damping: vec![0.4; n] }));
        }
        let arm = build_arm(&spec, Scaling::default(), 0.0, None).unwrap();
        let fields = FieldSet::new(&phase("p", primitives), &[], &arm.limits).unwrap();
        let mut controller = Controller::new(arm.chain, space, arm.base, arm.effort, &vec![mass; space], true).unwrap();
        let report = *controller
            .tick(&fields, &ControlInput { q: &q, qd: &qd, interface_force: fint, phase_time: 0.0, invaders: &[] })
            .unwrap();
        prop_assume!(report.damping_shift == 0.0 && report.added_inertia == 0.0);
        let tau = controller.torque().to_vec();
        let achieved = acceleration(&spec, space, &q, &qd, &tau, fint);
        // For the square arms F includes the joint fields' image J⁻ᵀ τ_joint; for the
        // redundant arm the joint fields are in the null space and F is the task force.
        let commanded = (report.field_force + fint) / mass;
        prop_assert!(
            (achieved - commanded).norm() <= 1e-8 * (1.0 + commanded.norm()),
            "achieved {achieved:?}, commanded {commanded:?}"
        );
    }
}
