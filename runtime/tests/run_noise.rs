//! Appendix III: a valley with tolerance-derived k and b under white-noise force of
//! strength S, force sensing on, has the stationary variances Var(X) = S / (2 b k)
//! and Var(V) = S / (2 b m).
//!
//! The full check simulates 2000 s per seed (sampling error about 1 %, tolerance 5 %)
//! and runs in optimised builds (`cargo test --release`); a debug build simulates
//! 150 s of one seed with a tolerance of 15 %, a little over three standard errors.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::Noise;
use imp_runtime::sim::{RunOptions, Simulation};

#[test]
fn stationary_variances_match_appendix_three() {
    let (duration, seeds, tolerance): (f64, &[u64], f64) = if cfg!(debug_assertions) {
        (150.0, &[1], 0.15)
    } else {
        (2000.0, &[1, 2, 3], 0.05)
    };
    // F_tol = 5 N, X_tol = 5 cm: k = 100 N/m (eq. 32); b = √(2 k m) = 20 N·s/m (eq. 33).
    let (k, m) = (5.0 / 0.05, 2.0);
    let b = (2.0f64 * k * m).sqrt();
    let strength = 0.1; // N²·s
    let q0 = [deg(40.0), deg(80.0)];
    let target = planar_tip(&[0.5, 0.4], &q0);
    let var_x = strength / (2.0 * b * k);
    let var_v = strength / (2.0 * b * m);
    for &seed in seeds {
        let mut w = world(&q0, duration + 10.0);
        w.force_sensing = true;
        w.noise = Some(Noise { strength, seed });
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
            assert!((measured_x / var_x - 1.0).abs() < tolerance);
            assert!((measured_v / var_v - 1.0).abs() < tolerance);
        }
    }
}
