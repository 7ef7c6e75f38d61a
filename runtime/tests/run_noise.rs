//! Appendix III: a valley with tolerance-derived k and b under white-noise force of
//! strength S, force sensing on, has the stationary variances Var(X) = S / (2 b k)
//! and Var(V) = S / (2 b m).
//!
//! The default suite simulates 150 s of one seed with a tolerance of 15 %, a little
//! over three standard errors. The full comparison, 2000 s for each of five seeds
//! (sampling error about 1 % per seed, tolerance 5 %), is ignored by default:
//! `cargo test --release -p imp-runtime --test run_noise -- --ignored --nocapture`
//! (about a minute in a release build, a quarter of an hour in a debug build).

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::Noise;
use imp_runtime::sim::{RunOptions, Simulation};

/// Simulates `duration` s (after 10 s of build-up) for each seed and returns, per
/// seed and axis, the measured Var(X) and Var(V) over the paper's S/(2bk), S/(2bm).
fn measured_over_predicted(duration: f64, seeds: &[u64]) -> Vec<(u64, usize, f64, f64)> {
    // F_tol = 5 N, X_tol = 5 cm: k = 100 N/m (eq. 32); b = √(2 k m) = 20 N·s/m (eq. 33).
    let (k, m) = (5.0 / 0.05, 2.0);
    let b = (2.0f64 * k * m).sqrt();
    let strength = 0.1; // N²·s
    let q0 = [deg(40.0), deg(80.0)];
    let target = planar_tip(&[0.5, 0.4], &q0);
    let var_x = strength / (2.0 * b * k);
    let var_v = strength / (2.0 * b * m);
    let mut ratios = vec![];
    for &seed in seeds {
        let mut w = world(&q0, duration + 10.0);
        w.force_sensing = true;
        w.noise = Some(Noise {
            strength,
            seed,
            torque: None,
        });
        let p = program(
            two_link([0.0; 3]),
            2,
            m,
            vec![phase("hold", vec![valley("seat", &target, k, b)])],
            w,
        );
        let mut sim = Simulation::new(&p, &RunOptions::default()).unwrap();
        let (mut sum_x, mut sum_v, mut count) = ([0.0f64; 2], [0.0f64; 2], 0u64);
        while sim.step().unwrap() {
            // Skip the first 10 s, while the variance builds up from zero.
            if sim.time() <= 10.0 {
                continue;
            }
            let (x, v) = sim.end_point();
            for axis in 0..2 {
                // The mean is the target (the process is zero-mean about it).
                sum_x[axis] += (x[axis] - target[axis]).powi(2);
                sum_v[axis] += v[axis].powi(2);
            }
            count += 1;
        }
        for axis in 0..2 {
            let measured_x = sum_x[axis] / count as f64;
            let measured_v = sum_v[axis] / count as f64;
            eprintln!(
                "seed {seed} axis {axis}: Var(X) {measured_x:.4e} against {var_x:.4e} ({:+.2} %), Var(V) {measured_v:.4e} against {var_v:.4e} ({:+.2} %)",
                100.0 * (measured_x / var_x - 1.0),
                100.0 * (measured_v / var_v - 1.0)
            );
            ratios.push((seed, axis, measured_x / var_x, measured_v / var_v));
        }
    }
    ratios
}

#[test]
fn stationary_variances_match_appendix_three() {
    for (seed, axis, x, v) in measured_over_predicted(150.0, &[1]) {
        assert!(
            (x - 1.0).abs() < 0.15,
            "seed {seed} axis {axis}: Var(X) {x}"
        );
        assert!(
            (v - 1.0).abs() < 0.15,
            "seed {seed} axis {axis}: Var(V) {v}"
        );
    }
}

/// 2000 s × 5 seeds: `cargo test --release -p imp-runtime --test run_noise -- --ignored --nocapture`.
#[test]
#[ignore = "10⁷ steps: a minute in a release build; run with --ignored"]
fn stationary_variances_match_appendix_three_over_2000_seconds() {
    let ratios = measured_over_predicted(2000.0, &[1, 2, 3, 4, 5]);
    let n = ratios.len() as f64;
    let mean_x = ratios.iter().map(|r| r.2).sum::<f64>() / n;
    let mean_v = ratios.iter().map(|r| r.3).sum::<f64>() / n;
    eprintln!(
        "mean over seeds and axes: Var(X) {:+.2} %, Var(V) {:+.2} % of the paper's S/(2bk), S/(2bm)",
        100.0 * (mean_x - 1.0),
        100.0 * (mean_v - 1.0)
    );
    for (seed, axis, x, v) in ratios {
        assert!(
            (x - 1.0).abs() < 0.05,
            "seed {seed} axis {axis}: Var(X) {x}"
        );
        assert!(
            (v - 1.0).abs() < 0.05,
            "seed {seed} axis {axis}: Var(V) {v}"
        );
    }
}
