//! The energy verdict on both sides of the sampled-data limit `k·dt/2 < b < 2·m/dt`
//! (`compiler/src/analysis/sampled.rs`, E0570 and E0571): the controller holds its
//! force over each period, and a held spring injects ½ k |Δx|² per step (the negative
//! damping k·dt/2 of a half-step delay) while a held damper with b·dt/m > 2 reverses
//! the velocity by more than it had. That energy is the sampled controller at work,
//! not an error of the simulation: outside the limit the loop gains energy swing after
//! swing and the verdict must say so; inside it says passive. (The exchange does not
//! vanish inside the limit: from rest the first held period adds (ω·dt)⁴/4 of the
//! energy, ω = √(k/m), before the held damping b·v_k, still zero, can answer; the
//! verdict tolerates the largest single period's exchange, not their sum.)
//!
//! The independent truth is the energy balance of the sampled loop itself: the
//! held-force recursion of a mass (x_{k+1} = x_k + dt v_k + dt²/2 u_k,
//! v_{k+1} = v_k + dt u_k) whose energy envelope changes by the determinant
//! D = 1 − b·dt/m + k·dt²/2m per period, growing for D > 1 (b < k·dt/2) and, with
//! b·dt/m > 2, by |1 − b·dt/m| per period in velocity.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Expr, Field, Program};
use imp_runtime::sim::{PhaseSummary, RunOptions, run};

/// q = (0.5, 1.2) rad, the end-point at rest at (0.38733, 0.63639) m.
const START: [f64; 2] = [0.5, 1.2];

/// A valley `offset` m beside the start along x, with stiffness `k` (N/m) and
/// damping `b` (N·s/m), on the two-link arm without gravity, end-point mass 2 kg,
/// run at period `dt` for `duration` s.
fn task(k: f64, b: f64, dt: f64, duration: f64) -> Program {
    let x0 = planar_tip(&[0.5, 0.4], &START);
    let target = [x0[0] + 0.002, x0[1]];
    let mut w = world(&START, duration);
    w.dt = dt;
    program(
        two_link([0.0; 3]),
        2,
        2.0,
        vec![phase("hold", vec![valley("spot", &target, k, b)])],
        w,
    )
}

fn verdict(p: &Program) -> PhaseSummary {
    let r = run(p, &RunOptions::default()).expect("the run ends normally");
    let s = r.summary.phases[0].clone();
    eprintln!(
        "dt {} s: rise {:.3e} J, tolerance {:.3e} J, peak {:.3e} J, never rose {:?}",
        p.world.dt, s.energy_rise, s.energy_tolerance, s.energy_peak, s.energy_never_rose
    );
    s
}

/// The held-force recursion of the module documentation: the determinant of the
/// period's transition, the factor of the energy envelope per period.
fn determinant(k: f64, b: f64, m: f64, dt: f64) -> f64 {
    1.0 - b * dt / m + k * dt * dt / (2.0 * m)
}

#[test]
fn a_held_spring_below_its_damping_limit_is_a_rise_and_above_it_passive() {
    // k = 400 N/m, b = 2 N·s/m: the spring limit k·dt/2 = b at dt = 10 ms.
    let (k, b) = (400.0, 2.0);
    // Unstable: dt = 11 ms, D = 1 − 0.011 + 0.0121 > 1: the envelope grows every
    // period.
    assert!(determinant(k, b, 2.0, 11e-3) > 1.0);
    let s = verdict(&task(k, b, 11e-3, 5.0));
    let start = 0.5 * k * s.valleys[0].initial_error.powi(2);
    assert!(s.energy_rise > 0.1 * start, "{s:?}");
    assert_eq!(s.energy_never_rose, Some(false), "{s:?}");
    // The same loop at 1 ms (b = 10 k·dt/2): the energy decays every swing; the
    // hold's exchange within a swing, at most (ω·dt)⁴/4 of the energy at a turning
    // point (2·10⁻⁸ of 0.8 mJ here), stays within the tolerance.
    assert!(determinant(k, b, 2.0, 1e-3) < 1.0);
    let s = verdict(&task(k, b, 1e-3, 5.0));
    assert!(
        s.valleys[0].final_error < 0.2 * s.valleys[0].initial_error,
        "{s:?}"
    );
    assert_eq!(s.energy_never_rose, Some(true), "{s:?}");
    // And at 1 ms a damping of 0.15 N·s/m, below k·dt/2 = 0.2 N·s/m, gains energy
    // every swing (D = 1 + 2.5·10⁻⁵ per period: 13 % in 5 s).
    assert!(determinant(k, 0.15, 2.0, 1e-3) > 1.0);
    let s = verdict(&task(k, 0.15, 1e-3, 5.0));
    assert!(s.energy_rise > 0.05 * start, "{s:?}");
    assert_eq!(s.energy_never_rose, Some(false), "{s:?}");
}

#[test]
fn a_held_damper_beyond_two_m_over_dt_is_a_rise_and_within_it_passive() {
    // b = 400 N·s/m on m = 2 kg: the damper limit 2m/dt = b at dt = 10 ms; a soft
    // valley (10 N/m) so that the first period's exchange, (ω·dt)⁴/4 of the energy,
    // is negligible.
    let (k, b) = (10.0, 400.0);
    // Unstable: dt = 11 ms, the velocity flips and grows by b·dt/m − 1 = 1.2 times
    // per period.
    let s = verdict(&task(k, b, 11e-3, 0.2));
    assert!(s.peak_speed > 1e-3, "{s:?}");
    assert_eq!(s.energy_never_rose, Some(false), "{s:?}");
    // Within: dt = 9 ms, the velocity flips but shrinks by 0.8 per period.
    let s = verdict(&task(k, b, 9e-3, 0.2));
    assert!(
        s.valleys[0].final_error < s.valleys[0].initial_error,
        "{s:?}"
    );
    assert_eq!(s.energy_never_rose, Some(true), "{s:?}");
}

/// The paper's tolerance gains (k = 10 kN/m, b = √(2km) = 200 N·s/m on 2 kg) at
/// 1 ms, far inside the limit (k·dt/2 = 5 N·s/m): released from rest 2 mm from the
/// target, the first held period adds k F² dt⁴ / 8m² (F = k·2 mm: 125 nJ, (ω·dt)⁴/4
/// of the 20 mJ stored) before the held damping force, b·v₀ = 0, can answer; after
/// that the energy only falls. The verdict says passive, and the rise it measured is
/// that closed form.
#[test]
fn a_stiff_valley_released_from_rest_is_passive_despite_its_first_held_period() {
    let (k, m, dt): (f64, f64, f64) = (1e4, 2.0, 1e-3);
    let b = (2.0 * k * m).sqrt();
    assert!(determinant(k, b, m, dt) < 1.0);
    let s = verdict(&task(k, b, dt, 0.5));
    let force = k * s.valleys[0].initial_error;
    let first_period = k * force * force * dt.powi(4) / (8.0 * m * m);
    assert!(
        (s.energy_rise / first_period - 1.0).abs() < 0.3,
        "rise {:.3e} J against the first period's {first_period:.3e} J",
        s.energy_rise
    );
    assert_eq!(s.energy_never_rose, Some(true), "{s:?}");
}

/// The tolerance is built from energy differences: a constant added to the
/// potential (a user potential U = 1 kJ, force zero) leaves the tolerance and the verdict as they
/// were.
#[test]
fn the_tolerance_does_not_depend_on_the_potentials_zero() {
    let p = task(400.0, 40.0, 1e-3, 0.5);
    let mut shifted = p.clone();
    shifted.phases[0].primitives.push(prim(
        "zero",
        Field::Potential {
            potential: Expr::Const(1e3),
            force: vec![Expr::Const(0.0), Expr::Const(0.0)],
        },
    ));
    let (a, b) = (verdict(&p), verdict(&shifted));
    // Equal to rounding: the kilojoule is carried through every sample.
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-5 * x.abs().max(y.abs()) + 1e-12;
    assert!(close(a.energy_tolerance, b.energy_tolerance), "{a:?} {b:?}");
    assert!(close(a.energy_rise, b.energy_rise), "{a:?} {b:?}");
    assert_eq!(a.energy_never_rose, b.energy_never_rose);
    assert!(
        (b.energy_peak - a.energy_peak - 1e3).abs() < 1e-9,
        "{a:?} {b:?}"
    );
}
