//! Superposition (Fig. 3c): the controller's commanded force for valley + hill is the
//! sum of the forces for each alone, at random states, and the torque of eq. (12) is
//! affine in that force.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
use imp_runtime::program::{Anchor, Phase};
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::Vector3;
use proptest::prelude::*;

fn controller(robot: &imp_runtime::program::RobotSpec) -> Controller {
    let arm = build_arm(robot, Scaling::default(), 0.0, None).unwrap();
    Controller::new(arm.chain, 2, arm.base, arm.effort, &[2.0, 2.0], true).unwrap()
}

fn fields(p: &Phase) -> FieldSet {
    FieldSet::new(p, &[], &[(-3.0, 3.0); 3]).unwrap()
}

fn command(
    c: &mut Controller,
    f: &FieldSet,
    q: &[f64],
    qd: &[f64],
    fint: Vector3<f64>,
) -> (Vector3<f64>, Vec<f64>) {
    let input = ControlInput {
        q,
        qd,
        interface_force: fint,
        phase_time: 0.3,
        invaders: &[],
    };
    let report = *c.tick(f, &input).unwrap();
    (report.field_force, c.torque().to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn valley_plus_hill_is_the_sum_of_valley_and_hill(
        q1 in -3.0f64..3.0, q2 in 0.2f64..2.8, w1 in -2.0f64..2.0, w2 in -2.0f64..2.0,
        tx in 0.2f64..0.7, ty in -0.4f64..0.4, hx in 0.2f64..0.7, hy in -0.4f64..0.4,
        fx in -5.0f64..5.0, fy in -5.0f64..5.0, three in any::<bool>(),
    ) {
        let robot = if three { three_link() } else { two_link([0.0, -9.81, 0.0]) };
        let n = if three { 3 } else { 2 };
        let q: Vec<f64> = [q1, q2, 0.4][..n].to_vec();
        let qd: Vec<f64> = [w1, w2, -0.3][..n].to_vec();
        let mut c = controller(&robot);
        let v = valley("v", &[tx, ty], 300.0, 20.0);
        let h = sphere_hill("h", Anchor::Fixed(vec![hx, hy]), 0.02, 0.3, 1.0);
        let both = fields(&phase("both", vec![v.clone(), h.clone()]));
        let reversed = fields(&phase("reversed", vec![h.clone(), v.clone()]));
        let only_v = fields(&phase("v", vec![v]));
        let only_h = fields(&phase("h", vec![h]));
        let none = fields(&phase("none", vec![]));
        let fint = Vector3::new(fx, fy, 0.0);
        let (f_both, t_both) = command(&mut c, &both, &q, &qd, fint);
        let (f_rev, t_rev) = command(&mut c, &reversed, &q, &qd, fint);
        let (f_v, t_v) = command(&mut c, &only_v, &q, &qd, fint);
        let (f_h, t_h) = command(&mut c, &only_h, &q, &qd, fint);
        let (f_0, t_0) = command(&mut c, &none, &q, &qd, fint);
        // The commanded force is the plain sum, in any order.
        prop_assert!((f_both - (f_v + f_h)).norm() <= 1e-12 * (1.0 + f_both.norm()));
        prop_assert!((f_both - f_rev).norm() <= 1e-12 * (1.0 + f_both.norm()));
        prop_assert_eq!(f_0, Vector3::zeros());
        // The torques superpose on top of the force-independent part of eq. (12).
        for i in 0..n {
            let sum = (t_v[i] - t_0[i]) + (t_h[i] - t_0[i]);
            let scale = 1.0 + t_both[i].abs() + t_v[i].abs() + t_h[i].abs();
            prop_assert!(((t_both[i] - t_0[i]) - sum).abs() <= 1e-9 * scale, "joint {}", i);
            prop_assert!((t_both[i] - t_rev[i]).abs() <= 1e-9 * scale);
        }
    }
}
