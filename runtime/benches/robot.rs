//! Benchmarks of the robot algorithms and of the per-tick bundle of eq. (12).
//!
//! Run with `cargo bench -p imp-runtime --bench robot`. Every measurement starts from a
//! cold workspace cache, so each includes the stages it depends on (forward kinematics,
//! and the velocity pass where q̇ enters).

use divan::{Bencher, black_box};
use imp_runtime::robot::{
    self, Chain, PlanarLink, Workspace, coriolis, forward_dynamics, forward_kinematics,
    gravity_torque, gyration, inverse_dynamics, jacobian, jdot_qd, mass_matrix, mobility,
};
use nalgebra::Vector3;

fn main() {
    divan::main();
}

struct Setup {
    chain: Chain,
    ws: Workspace,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
}

fn planar2() -> Setup {
    let chain = Chain::planar(
        &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)],
        Vector3::new(0.0, -9.81, 0.0),
    )
    .unwrap();
    let ws = Workspace::new(&chain);
    Setup {
        chain,
        ws,
        q: vec![0.3, -0.7],
        qd: vec![0.5, 1.1],
        tau: vec![1.0, -0.5],
    }
}

fn panda() -> Setup {
    let chain = Chain::from_urdf_str(
        include_str!("../../examples/robots/panda.urdf"),
        "panda_hand_tcp",
        None,
    )
    .unwrap();
    let ws = Workspace::new(&chain);
    Setup {
        chain,
        ws,
        q: vec![0.1, -0.5, 0.3, -2.0, 0.2, 1.5, 0.4],
        qd: vec![0.3, 0.2, -0.4, 0.1, 0.5, -0.3, 0.8],
        tau: vec![1.0, -2.0, 0.5, 3.0, -1.0, 0.2, 0.7],
    }
}

/// One benchmark module per robot, each with the same list of algorithms.
macro_rules! robot_benches {
    ($module:ident, $setup:ident) => {
        mod $module {
            use super::*;

            #[divan::bench]
            fn forward_kinematics_tip(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    forward_kinematics(&s.chain, &mut s.ws, black_box(&s.q)).unwrap();
                });
            }

            #[divan::bench]
            fn jacobian_6xn(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    jacobian(&s.chain, &mut s.ws, black_box(&s.q)).unwrap();
                });
            }

            #[divan::bench]
            fn jdot_qd_drift(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    jdot_qd(&s.chain, &mut s.ws, black_box(&s.q), black_box(&s.qd)).unwrap();
                });
            }

            #[divan::bench]
            fn mass_matrix_crba(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    mass_matrix(&s.chain, &mut s.ws, black_box(&s.q)).unwrap();
                });
            }

            #[divan::bench]
            fn coriolis_rnea(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    coriolis(&s.chain, &mut s.ws, black_box(&s.q), black_box(&s.qd)).unwrap();
                });
            }

            #[divan::bench]
            fn gravity_rnea(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    gravity_torque(&s.chain, &mut s.ws, black_box(&s.q)).unwrap();
                });
            }

            #[divan::bench]
            fn inverse_dynamics_rnea(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    inverse_dynamics(
                        &s.chain,
                        &mut s.ws,
                        black_box(&s.q),
                        black_box(&s.qd),
                        black_box(&s.tau),
                    )
                    .unwrap();
                });
            }

            #[divan::bench]
            fn forward_dynamics_cholesky(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    forward_dynamics(
                        &s.chain,
                        &mut s.ws,
                        black_box(&s.q),
                        black_box(&s.qd),
                        black_box(&s.tau),
                    )
                    .unwrap();
                });
            }

            #[divan::bench]
            fn mobility_w(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    mobility(&s.chain, &mut s.ws, black_box(&s.q)).unwrap();
                });
            }

            #[divan::bench]
            fn gyration_eigen(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    gyration(&s.chain, &mut s.ws, black_box(&s.q)).unwrap();
                });
            }

            /// FK, J, J̇q̇, I, C q̇ and S: everything eq. (12) needs per control tick.
            #[divan::bench]
            fn tick_bundle(bencher: Bencher) {
                let mut s = $setup();
                bencher.bench_local(|| {
                    s.ws.invalidate();
                    robot::tick(&s.chain, &mut s.ws, black_box(&s.q), black_box(&s.qd)).unwrap();
                });
            }
        }
    };
}

robot_benches!(planar2_arm, planar2);
robot_benches!(panda_arm, panda);
