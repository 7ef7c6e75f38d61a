//! Eq. (33): a valley with k = F_tol / X_tol and b = √(2 k m) is a second-order
//! Butterworth system; its step response on the 2-link arm (away from singularity)
//! overshoots exp(−π) = 4.32 % and follows the analytic response.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::sim::{RunOptions, run};

/// The analytic step response of m ë + b ė + k e = 0 from e(0) = e₀, ė(0) = 0,
/// for ζ = 1/√2: e(t) = e₀ e^(−ζωt) (cos ω_d t + ζ/√(1−ζ²) sin ω_d t).
fn analytic(e0: f64, k: f64, m: f64, b: f64, t: f64) -> f64 {
    let omega = (k / m).sqrt();
    let zeta = b / (2.0 * (k * m).sqrt());
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    e0 * (-zeta * omega * t).exp()
        * ((omega_d * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (omega_d * t).sin())
}

#[test]
fn tolerance_tuned_valley_overshoots_like_a_butterworth_filter() {
    // F_tol = 10 N, X_tol = 5 cm: k = 200 N/m (eq. 32); m = 2 kg: b = √(2 k m) = 28.28 N·s/m (eq. 33).
    let (f_tol, x_tol, m): (f64, f64, f64) = (10.0, 0.05, 2.0);
    let k = f_tol / x_tol;
    let b = (2.0 * k * m).sqrt();
    for gravity in [[0.0, 0.0, 0.0], [0.0, -9.81, 0.0]] {
        for (direction, q0) in [
            ([1.0f64, 0.0], [deg(40.0), deg(60.0)]),
            ([0.6, -0.8], [deg(10.0), deg(100.0)]),
        ] {
            let x0 = planar_tip(&[0.5, 0.4], &q0);
            let step = 0.08;
            let target = [x0[0] + step * direction[0], x0[1] + step * direction[1]];
            let p = program(
                two_link(gravity),
                2,
                m,
                vec![phase("step", vec![valley("goal", &target, k, b)])],
                world(&q0, 3.0),
            );
            let r = run(
                &p,
                &RunOptions {
                    trace: true,
                    ..Default::default()
                },
            )
            .unwrap();
            let trace = r.trace.unwrap();
            let (ix, iy) = (
                trace.column_index("x").unwrap(),
                trace.column_index("y").unwrap(),
            );
            let mut overshoot: f64 = 0.0;
            let mut worst: f64 = 0.0;
            for i in 0..trace.len() {
                let row = trace.row(i);
                // Progress along the step direction, and the error from the target.
                let along = (row[ix] - x0[0]) * direction[0] + (row[iy] - x0[1]) * direction[1];
                overshoot = overshoot.max(along - step);
                let error = along - step;
                let truth = -analytic(step, k, m, b, row[0]);
                worst = worst.max((error - truth).abs());
            }
            let ratio = overshoot / step;
            let expected = (-std::f64::consts::PI).exp();
            eprintln!(
                "overshoot {:.4} %, deviation {:.4} % of the step",
                100.0 * ratio,
                100.0 * worst / step
            );
            assert!(
                (ratio - expected).abs() < 0.003,
                "overshoot {:.4} % against {:.4} % (gravity {gravity:?}, q0 {q0:?})",
                100.0 * ratio,
                100.0 * expected
            );
            assert!(
                worst < 0.01 * step,
                "largest deviation from the analytic response {:.3} % of the step",
                100.0 * worst / step
            );
        }
    }
}
