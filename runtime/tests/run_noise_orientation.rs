//! Appendix III for rotation (issue 12): the 1:2:3 planar arm holds its end-point in a
//! valley and its end angle φ in an orientation valley with tolerance-derived k_r and
//! b_r = √(2 k_r I) (eqs. 32–33 applied to rotation), under a white-noise torque of
//! strength S_r about z with force sensing on. The closed loop in φ is then
//! `I θ̈ + b_r θ̇ + k_r sin θ = τ_noise` (the potential 2 k_r |ε|² = k_r (1 − cos θ)
//! about one axis), and for the small angles here (σ_θ ≈ 0.6°, where sin θ is θ to
//! 2e-5) the stationary variances are the paper's Var(θ) = S_r / (2 b_r k_r) and
//! Var(ω) = S_r / (2 b_r I).
//!
//! The angle and rate are the plant's own, θ = Σ q − φ₀ and ω = Σ q̇ (the planar
//! end angle is the sum of the joint angles), not the controller's estimate.
//!
//! The default suite simulates 150 s of one seed with a tolerance of 15 % (a little
//! over three standard errors, as in `run_noise.rs`). The full comparison, 2000 s for
//! each of five seeds (tolerance 5 %), is ignored by default:
//! `cargo test --release -p imp-runtime --test run_noise_orientation -- --ignored --nocapture`
//! (measured: Var(θ) −2.49 % to +1.90 %, Var(ω) −0.37 % to +1.54 % over seeds 1–5;
//! 208 s in a release build on a shared machine, the companion 209 s in a debug build).
//!
//! Per axis on a spatial arm: the UR5 holds its tool's pose, the noise torque acts about
//! each world axis, and Var(θᵢ), Var(ωᵢ) of the rotation vector of the error and of the
//! angular velocity are compared axis by axis (`spatial_measured_over_predicted`).
//! The same ignored command runs its 2000 s × 5 seeds (measured: Var(θᵢ) −3.97 % to
//! +3.74 %, Var(ωᵢ) −1.56 % to +2.53 % over seeds 1–5 and the three axes; 1460 s in a
//! release build at load average 8 on 2 cores).

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Field, Noise};
use imp_runtime::robot::{self, Chain, Workspace};
use imp_runtime::sim::{self, RunOptions, Simulation};
use nalgebra::{DVector, Rotation3};

/// Simulates `duration` s (after 10 s of build-up) for each seed and returns, per
/// seed, the measured Var(θ) and Var(ω) over the paper's S/(2 b k), S/(2 b I).
fn measured_over_predicted(duration: f64, seeds: &[u64]) -> Vec<(u64, f64, f64)> {
    // τ_tol = 0.5 N·m, θ_tol = 0.25 rad: k_r = 2 N·m/rad (eq. 32 for rotation);
    // b_r = √(2 k_r I) ≈ 0.447 N·m·s/rad (eq. 33).
    let (k_r, inertia) = (0.5 / 0.25, 0.05);
    let b_r = (2.0f64 * k_r * inertia).sqrt();
    let strength = 2e-4; // N²·m²·s
    // The end-point's own valley: F_tol = 20 N, X_tol = 5 cm.
    let (k, m) = (20.0 / 0.05, 2.0);
    let b = (2.0f64 * k * m).sqrt();
    let q0 = [0.4, 0.9, 0.8];
    let lengths = [0.2, 0.4, 0.6];
    let target = planar_tip(&lengths, &q0);
    let phi0: f64 = q0.iter().sum();
    let var_theta = strength / (2.0 * b_r * k_r);
    let var_omega = strength / (2.0 * b_r * inertia);
    let mut ratios = vec![];
    for &seed in seeds {
        let mut w = world(&q0, duration + 10.0);
        w.force_sensing = true;
        // No noise force: the torque alone (a force would only move x, y).
        w.noise = Some(Noise {
            strength: 0.0,
            seed,
            torque: Some(strength),
        });
        let angle = prim(
            "aligned",
            Field::Orientation {
                target: vec![(phi0 / 2.0).cos(), 0.0, 0.0, (phi0 / 2.0).sin()],
                stiffness: vec![vec![k_r]],
                damping: Some(vec![vec![b_r]]),
                schedule: None,
            },
        );
        let mut p = program(
            three_link(),
            2,
            m,
            vec![phase("hold", vec![valley("seat", &target, k, b), angle])],
            w,
        );
        p.endpoint.inertia = Some(inertia.into());
        p.validate().expect("the program is valid");
        let mut sim = Simulation::new(&p, &RunOptions::default()).unwrap();
        let (mut sum_theta, mut sum_omega, mut count) = (0.0f64, 0.0f64, 0u64);
        while sim.step().unwrap() {
            // Skip the first 10 s, while the variance builds up from zero.
            if sim.time() <= 10.0 {
                continue;
            }
            let plant = sim.plant();
            // The mean is the target (the process is zero-mean about it).
            let theta = plant.q.iter().sum::<f64>() - phi0;
            let omega = plant.qd.iter().sum::<f64>();
            sum_theta += theta * theta;
            sum_omega += omega * omega;
            count += 1;
        }
        let measured_theta = sum_theta / count as f64;
        let measured_omega = sum_omega / count as f64;
        eprintln!(
            "seed {seed}: Var(θ) {measured_theta:.4e} against {var_theta:.4e} ({:+.2} %), Var(ω) {measured_omega:.4e} against {var_omega:.4e} ({:+.2} %)",
            100.0 * (measured_theta / var_theta - 1.0),
            100.0 * (measured_omega / var_omega - 1.0)
        );
        ratios.push((seed, measured_theta / var_theta, measured_omega / var_omega));
    }
    ratios
}

#[test]
fn rotational_stationary_variances_match_appendix_three() {
    for (seed, theta, omega) in measured_over_predicted(150.0, &[1]) {
        assert!((theta - 1.0).abs() < 0.15, "seed {seed}: Var(θ) {theta}");
        assert!((omega - 1.0).abs() < 0.15, "seed {seed}: Var(ω) {omega}");
    }
}

/// 2000 s × 5 seeds:
/// `cargo test --release -p imp-runtime --test run_noise_orientation -- --ignored --nocapture`.
#[test]
#[ignore = "10⁷ steps: minutes in a release build; run with --ignored"]
fn rotational_stationary_variances_match_appendix_three_over_2000_seconds() {
    let ratios = measured_over_predicted(2000.0, &[1, 2, 3, 4, 5]);
    let n = ratios.len() as f64;
    let mean_theta = ratios.iter().map(|r| r.1).sum::<f64>() / n;
    let mean_omega = ratios.iter().map(|r| r.2).sum::<f64>() / n;
    eprintln!(
        "mean over seeds: Var(θ) {:+.2} %, Var(ω) {:+.2} % of the paper's S/(2 b_r k_r), S/(2 b_r I)",
        100.0 * (mean_theta - 1.0),
        100.0 * (mean_omega - 1.0)
    );
    for (seed, theta, omega) in ratios {
        assert!((theta - 1.0).abs() < 0.05, "seed {seed}: Var(θ) {theta}");
        assert!((omega - 1.0).abs() < 0.05, "seed {seed}: Var(ω) {omega}");
    }
}

/// Appendix III per axis on a spatial arm: the UR5 (square, eq. 12 with J⁻¹ and
/// M = diag(m, m, m, I, I, I)) holds its tool's position in a valley and its
/// orientation in an isotropic rotational valley with k_r and b_r = √(2 k_r I), under
/// a white-noise torque of strength S_r about each world axis, force sensing on. The
/// commanded rotational dynamics are `I ω̇ = τ_field + τ_noise` (an isotropic I has no
/// gyroscopic term), and for small angles the field is `−k_r θ − b_r ω` with θ the
/// rotation vector of the error, θ̇ = ω to first order in θ (σ_θ ≈ 0.6° here): three
/// independent copies of the planar loop, so per world axis Var(θᵢ) = S_r / (2 b_r k_r)
/// and Var(ωᵢ) = S_r / (2 b_r I). θ and ω are the plant's own: the rotation vector of
/// R(q) R₀ᵀ and J_ω(q) q̇, from the plant's joint state through a chain of the test's
/// own. Returns, per seed, the measured over the predicted variances of the three axes.
fn spatial_measured_over_predicted(duration: f64, seeds: &[u64]) -> Vec<(u64, [f64; 3], [f64; 3])> {
    // The gains of the planar case: k_r = 2 N·m/rad, I = 0.05 kg·m².
    let (k_r, inertia) = (2.0, 0.05);
    let b_r = (2.0f64 * k_r * inertia).sqrt();
    let strength = 2e-4; // N²·m²·s
    let (k, b, m) = (400.0, 40.0, 2.0);
    // The start of controller_orientation.rs's UR5 step, away from singularity.
    let q0 = [0.3, -1.2, 1.5, -1.6, -1.4, 0.4];
    let chain = Chain::from_urdf_str(
        include_str!("../../examples/robots/ur5.urdf"),
        "tool0",
        None,
    )
    .unwrap();
    let mut ws = Workspace::new(&chain);
    let start = robot::orientation(&chain, &mut ws, &q0).unwrap();
    let target = ws.tip_position();
    let r0 = start.matrix;
    let q = start.quaternion.quaternion();
    let var_theta = strength / (2.0 * b_r * k_r);
    let var_omega = strength / (2.0 * b_r * inertia);
    let mut ratios = vec![];
    for &seed in seeds {
        let mut w = world(&q0, duration + 10.0);
        w.force_sensing = true;
        w.noise = Some(Noise {
            strength: 0.0,
            seed,
            torque: Some(strength),
        });
        let angle = prim(
            "aligned",
            Field::Orientation {
                target: vec![q.w, q.i, q.j, q.k],
                stiffness: diag(&[k_r; 3]),
                damping: Some(diag(&[b_r; 3])),
                schedule: None,
            },
        );
        let mut p = program(
            ur5(),
            3,
            m,
            vec![phase(
                "hold",
                vec![valley("seat", target.as_slice(), k, b), angle],
            )],
            w,
        );
        p.endpoint.inertia = Some(inertia.into());
        p.validate().expect("the program is valid");
        let mut sim = Simulation::new(&p, &RunOptions::default()).unwrap();
        let (mut sum_theta, mut sum_omega, mut count) = ([0.0f64; 3], [0.0f64; 3], 0u64);
        while sim.step().unwrap() {
            // Skip the first 10 s, while the variance builds up from zero.
            if sim.time() <= 10.0 {
                continue;
            }
            let plant = sim.plant();
            let now = robot::orientation(&chain, &mut ws, &plant.q).unwrap();
            let theta = Rotation3::from_matrix_unchecked(now.matrix * r0.transpose()).scaled_axis();
            let j = robot::jacobian(&chain, &mut ws, &plant.q).unwrap();
            let omega = j.fixed_rows::<3>(3) * DVector::from_column_slice(&plant.qd);
            for i in 0..3 {
                sum_theta[i] += theta[i] * theta[i];
                sum_omega[i] += omega[i] * omega[i];
            }
            count += 1;
        }
        let measured_theta = sum_theta.map(|s| s / count as f64 / var_theta);
        let measured_omega = sum_omega.map(|s| s / count as f64 / var_omega);
        eprintln!(
            "seed {seed}: Var(θ) x, y, z {:+.2} %, {:+.2} %, {:+.2} % of {var_theta:.4e}; Var(ω) {:+.2} %, {:+.2} %, {:+.2} % of {var_omega:.4e}",
            100.0 * (measured_theta[0] - 1.0),
            100.0 * (measured_theta[1] - 1.0),
            100.0 * (measured_theta[2] - 1.0),
            100.0 * (measured_omega[0] - 1.0),
            100.0 * (measured_omega[1] - 1.0),
            100.0 * (measured_omega[2] - 1.0),
        );
        ratios.push((seed, measured_theta, measured_omega));
    }
    ratios
}

/// The default suite's companion: 40 s of one seed (150 s took 6.5 min of CPU in a
/// debug build), so the tolerance is 30 %, a little over three standard errors (about
/// 5 % at 150 s, as in the planar case, so 9.7 % at 40 s): a missing noise axis
/// (−100 %) or a torque the controller does not sense fails it.
#[test]
fn rotational_stationary_variances_match_appendix_three_per_axis_on_a_six_joint_arm() {
    assert_per_axis_within(40.0, &[1], 0.3);
}

/// 2000 s × 5 seeds on the UR5:
/// `cargo test --release -p imp-runtime --test run_noise_orientation -- --ignored --nocapture`.
#[test]
#[ignore = "2·10⁶ steps per seed: minutes in a release build; run with --ignored"]
fn rotational_stationary_variances_match_appendix_three_per_axis_over_2000_seconds() {
    assert_per_axis_within(2000.0, &[1, 2, 3, 4, 5], 0.05);
}

/// Each seed's Var θᵢ and Var ωᵢ over `duration` s within `tolerance` (relative)
/// of Appendix III's prediction, about every world axis.
fn assert_per_axis_within(duration: f64, seeds: &[u64], tolerance: f64) {
    for (seed, theta, omega) in spatial_measured_over_predicted(duration, seeds) {
        for i in 0..3 {
            assert!(
                (theta[i] - 1.0).abs() < tolerance,
                "seed {seed} axis {i}: Var(θ) {theta:?}"
            );
            assert!(
                (omega[i] - 1.0).abs() < tolerance,
                "seed {seed} axis {i}: Var(ω) {omega:?}"
            );
        }
    }
}

/// The trace's interface torque columns are the world's noise torque (issue 12 §3): a
/// zero-mean white noise of variance S_r/dt per rotational axis — about z alone on the
/// planar 1:2:3 arm (`tz`), about each world axis on the Panda (`tx, ty, tz`), the last
/// columns of the trace. Tolerances: five standard errors of the sample variance,
/// √(2/N), and of the mean, σ/√N.
#[test]
fn the_trace_records_the_interface_torque() {
    let strength = 2e-4; // N²·m²·s
    let dt = 1e-3;
    let planar_q = [0.4, 0.9, 0.8];
    let panda_q = [0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8];
    let planar_phi: f64 = planar_q.iter().sum();
    for (robot, space, q0, duration) in [
        (three_link(), 2, &planar_q[..], 4.0),
        (panda_robot(), 3, &panda_q[..], 1.0),
    ] {
        let mut w = world(q0, duration);
        w.dt = dt;
        w.force_sensing = true;
        w.noise = Some(Noise {
            strength: 0.0,
            seed: 7,
            torque: Some(strength),
        });
        let (target, quaternion) = if space == 2 {
            (
                planar_tip(&[0.2, 0.4, 0.6], &planar_q).to_vec(),
                vec![(planar_phi / 2.0).cos(), 0.0, 0.0, (planar_phi / 2.0).sin()],
            )
        } else {
            // Hand down, near where the Panda starts.
            (vec![0.45, 0.0, 0.45], vec![0.0, 1.0, 0.0, 0.0])
        };
        let r = if space == 2 { 1 } else { 3 };
        let angle = prim(
            "aligned",
            Field::Orientation {
                target: quaternion,
                stiffness: diag(&vec![2.0; r]),
                damping: Some(diag(&vec![0.45; r])),
                schedule: None,
            },
        );
        let mut phases = vec![phase(
            "hold",
            vec![valley("seat", &target, 400.0, 40.0), angle],
        )];
        if space == 3 {
            phases[0].primitives.push(prim(
                "posture",
                Field::Posture {
                    q: q0.to_vec(),
                    stiffness: vec![5.0; 7],
                    damping: vec![2.0; 7],
                },
            ));
        }
        let mut p = program(robot, space, 2.0, phases, w);
        p.endpoint.inertia = Some(0.05.into());
        p.validate().expect("the program is valid");
        let result = sim::run(
            &p,
            &RunOptions {
                trace: true,
                trace_every: 1,
                ..RunOptions::default()
            },
        )
        .unwrap();
        let trace = result.trace.expect("a trace");
        let columns: Vec<&str> = if space == 2 {
            vec!["tz"]
        } else {
            vec!["tx", "ty", "tz"]
        };
        let expected: Vec<&str> = if space == 2 {
            vec!["field_tz", "tz"]
        } else {
            vec!["field_tz", "tx", "ty", "tz"]
        };
        let tail: Vec<&str> = trace.columns()[trace.width() - expected.len()..]
            .iter()
            .map(String::as_str)
            .collect();
        assert_eq!(tail, expected);
        let variance = strength / dt;
        for name in columns {
            let values: Vec<f64> = trace.column(name).unwrap().collect();
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let measured = values.iter().map(|v| v * v).sum::<f64>() / n;
            assert!(
                mean.abs() < 5.0 * (variance / n).sqrt(),
                "{name}: mean {mean} N·m"
            );
            assert!(
                (measured / variance - 1.0).abs() < 5.0 * (2.0 / n).sqrt(),
                "{name}: variance {measured} against S_r/dt = {variance}"
            );
        }
    }
}
