//! Physical properties: energy conservation of a free swing, a symmetric positive definite
//! inertia everywhere, and agreement between the algorithms that share eq. (11).

use approx::assert_relative_eq;
use imp_runtime::robot::{
    Chain, PlanarLink, RobotError, Workspace, forward_dynamics, gyration, inverse_dynamics,
    jacobian, kinetic_energy, mass_matrix, mobility, potential_energy, solve_mass_matrix,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;

fn panda() -> Chain {
    Chain::from_urdf_str(
        include_str!("../../examples/robots/panda.urdf"),
        "panda_hand_tcp",
        None,
    )
    .unwrap()
}

fn two_link() -> Chain {
    Chain::planar(
        &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)],
        Vector3::new(0.0, -9.81, 0.0),
    )
    .unwrap()
}

fn three_link() -> Chain {
    Chain::from_urdf_str(
        include_str!("../../examples/robots/planar3.urdf"),
        "tip",
        None,
    )
    .unwrap()
    .with_gravity(Vector3::new(0.0, -9.81, 0.0))
    .unwrap()
}

/// One classical Runge–Kutta step of q̈ = I⁻¹(−C q̇ − S) (zero torque, no friction).
fn rk4_step(chain: &Chain, ws: &mut Workspace, q: &mut [f64], qd: &mut [f64], dt: f64) {
    let n = q.len();
    let zero = vec![0.0; n];
    let mut derivative = |q: &[f64], qd: &[f64]| -> Vec<f64> {
        forward_dynamics(chain, ws, q, qd, &zero)
            .unwrap()
            .as_slice()
            .to_vec()
    };
    let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + s * y).collect()
    };
    let k1v = qd.to_vec();
    let k1a = derivative(q, qd);
    let k2v = add(qd, &k1a, dt / 2.0);
    let k2a = derivative(&add(q, &k1v, dt / 2.0), &k2v);
    let k3v = add(qd, &k2a, dt / 2.0);
    let k3a = derivative(&add(q, &k2v, dt / 2.0), &k3v);
    let k4v = add(qd, &k3a, dt);
    let k4a = derivative(&add(q, &k3v, dt), &k4v);
    for i in 0..n {
        q[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        qd[i] += dt / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
    }
}

fn total_energy(chain: &Chain, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> f64 {
    kinetic_energy(chain, ws, q, qd).unwrap() + potential_energy(chain, ws, q).unwrap()
}

/// The largest energy drift over `steps` RK4 steps of `dt` from (`q`, `qd`).
fn energy_drift(chain: &Chain, q: &[f64], qd: &[f64], dt: f64, steps: usize) -> (f64, f64) {
    let mut ws = Workspace::new(chain);
    let (mut q, mut qd) = (q.to_vec(), qd.to_vec());
    let start = total_energy(chain, &mut ws, &q, &qd);
    let mut drift: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for _ in 0..steps {
        rk4_step(chain, &mut ws, &mut q, &mut qd, dt);
        drift = drift.max((total_energy(chain, &mut ws, &q, &qd) - start).abs());
        moved = moved.max(kinetic_energy(chain, &mut ws, &q, &qd).unwrap());
    }
    (drift, moved)
}

#[test]
fn free_swing_conserves_energy_to_integrator_accuracy() {
    for (name, chain, q, qd) in [
        ("two-link", two_link(), vec![0.3, -0.7], vec![0.5, 1.1]),
        (
            "three-link",
            three_link(),
            vec![0.2, 0.5, -0.4],
            vec![0.0, 1.0, -1.0],
        ),
        (
            "panda",
            panda(),
            vec![0.1, -0.5, 0.3, -2.0, 0.2, 1.5, 0.4],
            vec![0.3, 0.2, -0.4, 0.1, 0.5, -0.3, 0.8],
        ),
    ] {
        // Two seconds of swinging; RK4's energy error scales as dt⁴.
        let (coarse, moved) = energy_drift(&chain, &q, &qd, 2e-3, 1000);
        let (fine, _) = energy_drift(&chain, &q, &qd, 1e-3, 2000);
        assert!(moved > 0.5, "{name}: the arm barely moved ({moved} J)");
        assert!(fine < 1e-5 * moved, "{name}: energy drifted by {fine} J");
        // Halving the step shrinks the drift about sixteen-fold: it is truncation error,
        // not a modelling error (which would not shrink).
        assert!(fine < coarse / 8.0, "{name}: drift {coarse} J → {fine} J");
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let chain = panda().with_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let mut ws = Workspace::new(&chain);
    let q = [0.4, -0.2, 0.1, -1.7, 0.3, 1.2, -0.5];
    let qd = [0.6, -0.3, 0.2, 0.4, -0.8, 0.5, 1.0];
    let qdd = [1.0, -2.0, 0.5, 3.0, -1.0, 0.2, 2.5];
    let tau = inverse_dynamics(&chain, &mut ws, &q, &qd, &qdd)
        .unwrap()
        .clone();
    // Frictionless panda.urdf: V = 0, so τ = I q̈ + C q̇ + S round-trips.
    let back = forward_dynamics(&chain, &mut ws, &q, &qd, tau.as_slice()).unwrap();
    assert_relative_eq!(back, &DVector::from_column_slice(&qdd), epsilon = 1e-10);

    // Columns of I are the inverse dynamics of unit accelerations minus the bias.
    let bias = inverse_dynamics(&chain, &mut ws, &q, &qd, &[0.0; 7])
        .unwrap()
        .clone();
    let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
    for i in 0..7 {
        let mut e = [0.0; 7];
        e[i] = 1.0;
        let column = inverse_dynamics(&chain, &mut ws, &q, &qd, &e).unwrap() - &bias;
        assert_relative_eq!(column, m.column(i).into_owned(), epsilon = 1e-12);
    }
}

#[test]
fn friction_enters_forward_dynamics() {
    let chain = Chain::from_urdf_str(
        include_str!("../../examples/robots/spherical.urdf"),
        "tip",
        None,
    )
    .unwrap();
    let mut ws = Workspace::new(&chain);
    let q = [0.2, 0.3, 0.05];
    let qd = [0.5, -0.2, 0.1];
    let qdd = forward_dynamics(&chain, &mut ws, &q, &qd, &[0.0; 3])
        .unwrap()
        .clone();
    // I q̈ + C q̇ + S = −V(q̇) with V = damping q̇ + friction sign(q̇), from the file.
    let tau = inverse_dynamics(&chain, &mut ws, &q, &qd, qdd.as_slice())
        .unwrap()
        .clone();
    let v = [0.5 * 0.5 + 0.1, 0.5 * -0.2 - 0.1, 5.0 * 0.1 + 1.0];
    for i in 0..3 {
        assert_relative_eq!(tau[i], -v[i], epsilon = 1e-12);
    }
}

#[test]
fn mobility_matches_the_dense_formula_for_the_redundant_arm() {
    let chain = three_link();
    let mut ws = Workspace::new(&chain);
    for q in [[0.3, 0.8, -0.5], [1.0, -1.2, 2.0], [0.0, 0.0, 0.0]] {
        let j = jacobian(&chain, &mut ws, &q)
            .unwrap()
            .rows(0, 3)
            .into_owned();
        let y = mass_matrix(&chain, &mut ws, &q)
            .unwrap()
            .clone()
            .try_inverse()
            .unwrap();
        let expected: DMatrix<f64> = &j * y * j.transpose();
        let w = *mobility(&chain, &mut ws, &q).unwrap();
        let w_dense = DMatrix::from_iterator(3, 3, w.iter().copied());
        assert_relative_eq!(w_dense, expected, epsilon = 1e-12);
        let g = *gyration(&chain, &mut ws, &q).unwrap();
        let rebuilt: Matrix3<f64> =
            g.axes * Matrix3::from_diagonal(&g.eigenvalues) * g.axes.transpose();
        assert_relative_eq!(rebuilt, w, epsilon = 1e-12);
    }
}

#[test]
fn solve_mass_matrix_applies_the_inverse_inertia() {
    let chain = panda();
    let mut ws = Workspace::new(&chain);
    let q = [0.1, 0.2, 0.3, -1.4, 0.5, 0.6, 0.7];
    let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
    let force = DVector::from_column_slice(&[1.0, -2.0, 3.0, 0.5, -0.5, 0.25, 1.0]);
    let mut values = force.as_slice().to_vec();
    solve_mass_matrix(&chain, &mut ws, &q, &mut values).unwrap();
    assert_relative_eq!(&m * DVector::from_vec(values), force, epsilon = 1e-10);
    let mut wrong = vec![0.0; 3];
    assert_eq!(
        solve_mass_matrix(&chain, &mut ws, &q, &mut wrong),
        Err(RobotError::WrongJointCount {
            what: "force",
            expected: 7,
            got: 3
        })
    );
}

#[test]
fn massless_tip_link_is_a_singular_inertia_not_a_panic() {
    let chain = Chain::planar(
        &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 0.0)],
        Vector3::zeros(),
    )
    .unwrap();
    let mut ws = Workspace::new(&chain);
    // The second joint moves nothing, and the refusal names it.
    let names: Vec<String> = chain.joint_names().map(str::to_string).collect();
    let singular = RobotError::SingularInertia {
        joints: format!("joint `{}` moves no mass or inertia", names[1]),
    };
    assert_eq!(
        forward_dynamics(&chain, &mut ws, &[0.1, 0.2], &[0.0, 0.0], &[0.0, 0.0]),
        Err(singular.clone())
    );
    assert_eq!(
        mobility(&chain, &mut ws, &[0.1, 0.2]).map(|_| ()),
        Err(singular)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn panda_inertia_is_symmetric_positive_definite(q in proptest::collection::vec(-3.0f64..3.0, 7)) {
        let chain = panda();
        let mut ws = Workspace::new(&chain);
        let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
        prop_assert!((&m - m.transpose()).amax() <= 1e-15 * m.amax());
        let eigenvalues = m.symmetric_eigenvalues();
        prop_assert!(eigenvalues.min() > 0.0, "eigenvalues {}", eigenvalues);
    }

    #[test]
    fn planar_inertia_is_symmetric_positive_definite(
        q in proptest::collection::vec(-10.0f64..10.0, 3),
        lengths in proptest::collection::vec(0.05f64..2.0, 3),
        masses in proptest::collection::vec(0.05f64..20.0, 3),
    ) {
        let links: Vec<PlanarLink> = lengths
            .iter()
            .zip(&masses)
            .map(|(&length, &mass)| PlanarLink::uniform(length, mass))
            .collect();
        let chain = Chain::planar(&links, Vector3::new(0.0, -9.81, 0.0)).unwrap();
        let mut ws = Workspace::new(&chain);
        let m = mass_matrix(&chain, &mut ws, &q).unwrap().clone();
        prop_assert!((&m - m.transpose()).amax() <= 1e-15 * m.amax());
        prop_assert!(m.symmetric_eigenvalues().min() > 0.0);
        // The kinetic co-energy is positive for any motion.
        let qd = DVector::from_column_slice(&masses);
        prop_assert!(qd.dot(&(&m * &qd)) > 0.0);
    }
}
