//! Robustness: with ±20 % mass errors in the controller's model the end-point still
//! converges to the valley (the paper: "stable in the face of substantial errors in the
//! parameters ... although there is some degradation in performance").

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::sim::{RunOptions, run};

fn reach(mass_error: f64, gravity: [f64; 3]) -> (f64, f64, f64) {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let target = [x0[0] + 0.08, x0[1] - 0.05];
    let (k, m) = (2000.0, 2.0);
    let mut w = world(&q0, 4.0);
    w.model_error.mass = mass_error;
    let p = program(
        two_link(gravity),
        2,
        m,
        vec![phase(
            "reach",
            vec![valley("goal", &target, k, (2.0f64 * k * m).sqrt())],
        )],
        w,
    );
    let r = run(&p, &RunOptions::default()).unwrap();
    let phase = &r.summary.phases[0];
    let valley = &phase.valleys[0];
    (valley.final_error, phase.peak_speed, valley.initial_error)
}

#[test]
fn mass_errors_of_twenty_percent_still_converge() {
    // A horizontal arm: no gravity to mis-compensate, so the valley's bottom is reached exactly.
    let (exact, _, _) = reach(0.0, [0.0; 3]);
    assert!(exact < 1e-6);
    for error in [-0.2, 0.2] {
        let (final_error, peak_speed, initial) = reach(error, [0.0; 3]);
        eprintln!(
            "horizontal, mass error {error:+}: final error {final_error:.2e} m, peak speed {peak_speed:.3} m/s"
        );
        assert!(final_error < 1e-4 * initial, "final error {final_error} m");
    }
    // In a vertical plane the gravity model is off by 20 % too: the end-point settles
    // where the valley balances the uncompensated weight, within |ΔS| / k of the target.
    let (exact, _, _) = reach(0.0, [0.0, -9.81, 0.0]);
    assert!(exact < 1e-6);
    for error in [-0.2, 0.2] {
        let (final_error, _, _) = reach(error, [0.0, -9.81, 0.0]);
        // The weight of the arm is 3.5 kg · 9.81 m/s²; 20 % of it over k = 2000 N/m.
        let bound = 0.2 * 3.5 * 9.81 / 2000.0;
        eprintln!(
            "vertical, mass error {error:+}: final error {final_error:.2e} m (bound {bound:.2e} m)"
        );
        assert!(final_error < bound, "final error {final_error} m");
    }
}
