//! `press` (issue 13 §2) against closed forms. Compiled the impedance way, a
//! press of force F and stiffness k is a valley along its normal n only
//! (K = k n nᵀ) whose target lies F/k behind the contact point. Against a
//! wall of stiffness k_w through that point the end-point comes to rest where
//! the two springs balance, k_w p = k (F/k − p), so the steady contact force
//! is k times the depth of the target behind the end-point, k_w p =
//! F · k_w / (k + k_w): the setpoint F against a rigid wall, less against a
//! compliant one. That balance needs the measured interface force: without
//! it, eq. (12) and the plant give F_wall = −Λ M⁻¹ F at rest (Λ = W⁻¹ the
//! arm's own inertia at the end-point, eq. 14), checked here with Λ from the
//! closed-form inertia of the two uniform rods (W0430).

mod common;

use common::{program, traced};
use imp_runtime::program::{Field, Target};
use imp_runtime::sim::RunResult;
use nalgebra::{Matrix2, Vector2};

/// The press asked for, N, and its stiffness, N/m.
const FORCE: f64 = 10.0;
const STIFFNESS: f64 = 2000.0;

/// A press of 10 N at 2 kN/m down onto a table at y = 0.3 m of stiffness
/// `wall` (N/m); a valley holds x, the press is free across its normal.
fn task(wall: f64, sensing: &str) -> String {
    format!(
        "robot arm = planar {{
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}}

endpoint {{
    mass 2 kg
}}

task wipe {{
    valley hold at (0.5 m, 0.3 m) stiffness (300 N/m, 0 N/m) damping 40 N*s/m
    press down at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m damping 60 N*s/m
}}

world {{
    start q (20 deg, 90 deg)
    wall table normal (0, 1) through (0 m, 0.3 m) stiffness {wall} N/m damping 50 N*s/m
    sensing force {sensing}
    duration 3 s
}}
"
    )
}

/// The last trace row's value of `column`.
fn last(result: &RunResult, column: &str) -> f64 {
    let trace = result.trace.as_ref().expect("a trace");
    trace.row(trace.len() - 1)[trace.column_index(column).expect(column)]
}

#[test]
fn a_press_is_a_valley_along_its_normal_with_its_target_f_over_k_behind_the_contact() {
    let program = program(&task(5e4, "on"));
    let down = program.phases[0]
        .primitives
        .iter()
        .find(|p| p.name == "down")
        .expect("the press's valley");
    let Field::Valley {
        target: Target::Fixed(target),
        stiffness,
        damping,
        bound,
    } = &down.field
    else {
        panic!("a press lowers to a fixed valley: {:?}", down.field)
    };
    // x_c + (F/k) n with x_c = (0.5, 0.3) m and n = (0, −1): 5 mm below.
    let depth = FORCE / STIFFNESS;
    assert!((target[0] - 0.5).abs() < 1e-15 && (target[1] - (0.3 - depth)).abs() < 1e-15);
    // K = k n nᵀ: stiff along y only, free along x; the damping likewise.
    assert_eq!(stiffness, &vec![vec![0.0, 0.0], vec![0.0, STIFFNESS]]);
    assert_eq!(damping, &Some(vec![vec![0.0, 0.0], vec![0.0, 60.0]]));
    assert_eq!(bound, &None);
    assert_eq!(program.presses.len(), 1);
    assert_eq!(program.presses[0].primitive, "down");
    assert_eq!(program.presses[0].direction, vec![0.0, -1.0]);
    assert_eq!(program.presses[0].force, FORCE);
}

#[test]
fn a_press_tolerance_derives_k_and_the_damping_along_the_normal() {
    let source = task(5e4, "on").replace(
        "stiffness 2 kN/m damping 60 N*s/m",
        "tolerance (force 10 N, position 4 mm)",
    );
    let program = program(&source);
    let down = &program.phases[0].primitives[1];
    let Field::Valley {
        target: Target::Fixed(target),
        stiffness,
        damping: Some(damping),
        ..
    } = &down.field
    else {
        panic!("{:?}", down.field)
    };
    // k = F_tol / X_tol = 2.5 kN/m (eq. 32), b = √(2 k m) with m = 2 kg (eq. 33),
    // and the target F/k = 4 mm behind the contact.
    let k = 10.0 / 0.004;
    assert!((stiffness[1][1] - k).abs() < 1e-9 && stiffness[0][0] == 0.0);
    assert!((damping[1][1] - (2.0 * k * 2.0_f64).sqrt()).abs() < 1e-9);
    assert!((target[1] - (0.3 - 0.004)).abs() < 1e-15);
}

#[test]
fn the_steady_press_force_is_k_times_the_target_depth_in_series_with_the_wall() {
    for wall in [5e4, 2e5] {
        let program = program(&task(wall, "on"));
        let result = traced(&program);
        // The wall pushes the end-point up; the end-point presses down on it.
        let fy = last(&result, "fy");
        let fx = last(&result, "fx");
        let expected = FORCE * wall / (STIFFNESS + wall);
        assert!(
            (fy - expected).abs() < 1e-3 * expected,
            "wall {wall} N/m: steady force {fy} N, series springs {expected} N"
        );
        // k times the depth of the target (y = 0.295 m) behind where the
        // end-point rests.
        let depth = last(&result, "y") - (0.3 - FORCE / STIFFNESS);
        assert!(
            (fy - STIFFNESS * depth).abs() < 1e-3 * expected,
            "{fy} N against k · depth = {} N",
            STIFFNESS * depth
        );
        assert!(fx.abs() < 1e-9, "no friction, no tangential force: {fx}");
    }
}

#[test]
fn the_summary_reports_the_mean_and_peak_to_peak_contact_force_of_the_trace() {
    let program = program(&task(5e4, "on"));
    let result = traced(&program);
    let contact = &result.summary.phases[0].contacts[0];
    assert_eq!(contact.name, "down");
    assert_eq!(contact.setpoint, FORCE);
    // From the trace: the samples in which the wall pushes, and the force the
    // end-point exerts on it along the press's normal (0, −1), −F_wall · n = fy.
    let trace = result.trace.as_ref().expect("a trace");
    let (fx, fy) = (
        trace.column_index("fx").expect("fx"),
        trace.column_index("fy").expect("fy"),
    );
    let forces: Vec<f64> = (0..trace.len())
        .map(|i| trace.row(i))
        .filter(|r| r[fx] != 0.0 || r[fy] != 0.0)
        .map(|r| r[fy])
        .collect();
    assert_eq!(contact.samples_in_contact, forces.len() as u64);
    assert!(
        forces.len() > 2000,
        "in contact for most of 3 s: {}",
        forces.len()
    );
    let mean = forces.iter().sum::<f64>() / forces.len() as f64;
    let high = forces.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let low = forces.iter().copied().fold(f64::INFINITY, f64::min);
    let reported = contact.mean_force.expect("in contact");
    assert!(
        (reported - mean).abs() < 1e-9 * mean,
        "{reported} against {mean}"
    );
    let range = contact.peak_to_peak.expect("in contact");
    assert!(
        (range - (high - low)).abs() < 1e-9 * high,
        "{range} against {}",
        high - low
    );
    // The approach hits the table: the range holds the impact, above the steady force.
    assert!(high > FORCE, "{contact:?}");
}

#[test]
fn without_force_sensing_the_contact_force_is_the_arms_inertia_over_the_commanded_mass() {
    let program = program(&task(5e4, "off"));
    let result = traced(&program);
    let wall = Vector2::new(last(&result, "fx"), last(&result, "fy"));
    let field = Vector2::new(last(&result, "field_x"), last(&result, "field_y"));
    let (q1, q2) = (last(&result, "q1"), last(&result, "q2"));
    // The two uniform rods (com at half length, m l²/12 about it).
    let (m1, l1, m2, l2) = (2.0, 0.5, 1.5, 0.4);
    let inertia = Matrix2::new(
        m1 * l1 * l1 / 3.0 + m2 * (l1 * l1 + l2 * l2 / 3.0 + l1 * l2 * q2.cos()),
        m2 * (l2 * l2 / 3.0 + l1 * l2 * q2.cos() / 2.0),
        m2 * (l2 * l2 / 3.0 + l1 * l2 * q2.cos() / 2.0),
        m2 * l2 * l2 / 3.0,
    );
    let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
    let jacobian = Matrix2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12);
    let mobility = jacobian * inertia.try_inverse().expect("I") * jacobian.transpose();
    let lambda = mobility.try_inverse().expect("W");
    // At rest: a = M⁻¹ F + W F_wall = 0.
    let expected = -lambda * field / 2.0;
    assert!(
        (wall - expected).norm() < 1e-3 * expected.norm(),
        "wall force {wall:?} against −Λ M⁻¹ F = {expected:?}"
    );
    // And that is not the setpoint's balance (W0430's reason).
    let with_sensing = FORCE * 5e4 / (STIFFNESS + 5e4);
    assert!(
        (wall.y - with_sensing).abs() > 0.3,
        "{} N, {with_sensing} N with sensing",
        wall.y
    );
}

/// The press of [`task`] with a gentle approach (issue 13 §3): bounded at its
/// 10 N and damped along its normal with 10 N / 50 mm/s = 200 N·s/m, the
/// hold valley adding 40 N·s/m; the end-point starts 0.25 m above the table.
fn gentle(wall: f64) -> String {
    task(wall, "on")
        .replace(
            "stiffness 2 kN/m damping 60 N*s/m",
            "stiffness 2 kN/m speed 50 mm/s",
        )
        .replace("duration 3 s", "duration 8 s")
}

#[test]
fn a_gentle_approach_reaches_the_table_at_the_bounded_speed_and_no_faster() {
    let wall = 5e4;
    let program = program(&gentle(wall));
    // The compiler's bound: P / d with P = 10 N (the press, bounded at its
    // force; `hold` is free along the normal) and d = 200 + 40 N·s/m.
    let bound = FORCE / 240.0;
    let impact = &program.certificates.impacts[0];
    assert_eq!(impact.wall, "table");
    assert!(
        (impact.speed - bound).abs() < 1e-12,
        "{} m/s against {bound} m/s: {}",
        impact.speed,
        impact.rule
    );
    let mass: f64 = 2.0;
    let per_speed = (wall * mass).sqrt() + 50.0;
    assert!((impact.force - bound * per_speed).abs() < 1e-9 * impact.force);

    let result = traced(&program);
    let trace = result.trace.as_ref().expect("a trace");
    let column = |name: &str| trace.column_index(name).expect(name);
    let (vy, fy) = (column("vy"), column("fy"));
    let touch = (0..trace.len())
        .find(|&i| trace.row(i)[fy] != 0.0)
        .expect("the end-point reaches the table");
    // Before the contact the speed into the table stays at the bound, and
    // the damped approach is at it (the press's bounded 10 N against
    // 240 N·s/m, a time constant of m / d = 8 ms, reached long before). The
    // bound is the continuous-time loop's; the arm under a torque held over
    // each 1 ms step, while `hold` swings it sideways, exceeds it by 0.17 %.
    let fastest = (0..touch)
        .map(|i| -trace.row(i)[vy])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(fastest <= bound * 1.005, "{fastest} m/s, bound {bound} m/s");
    assert!(
        fastest > 0.98 * bound,
        "{fastest} m/s, terminal {bound} m/s"
    );
    // The impact at the measured speed v: with the press pushing at most F
    // meanwhile, the energy ½ m v² + F p ≥ ½ k_w p² bounds the penetration,
    // k_w p ≤ F + √(F² + m k_w v²), and the speed of compression by
    // √(v² + F² / (m k_w)): the wall's force is at most their sum.
    let v = -trace.row(touch - 1)[vy];
    let spring = FORCE + (FORCE * FORCE + mass * wall * v * v).sqrt();
    let damper = 50.0 * (v * v + FORCE * FORCE / (mass * wall)).sqrt();
    let peak = (touch..trace.len())
        .map(|i| trace.row(i)[fy])
        .fold(0.0, f64::max);
    assert!(
        peak <= spring + damper,
        "{peak} N, at most {} N",
        spring + damper
    );
    // And the press settles at its force in series with the table.
    let settled = trace.row(trace.len() - 1)[fy];
    let expected = FORCE * wall / (STIFFNESS + wall);
    assert!((settled - expected).abs() < 1e-3 * expected, "{settled} N");
}

/// The wiping example (issue 13 §8): a press of 10 N on a table with
/// μ = 0.3 while a valley drags the end-point along it at 0.1 m/s.
#[test]
fn wiping_holds_the_press_within_half_a_newton_and_friction_is_mu_times_the_normal_force() {
    let source = include_str!("../../examples/wiping.imp");
    let program = program(source);
    // The impact is proved under the limit, by the damped approach: the table
    // is a wall the task can reach, so there is a bound for every phase.
    let limit = program.limits.force.expect("limit force");
    assert!(
        !program.certificates.impacts.is_empty(),
        "no impact bounded on the table"
    );
    for impact in &program.certificates.impacts {
        assert!(impact.force <= limit, "{impact:?}");
    }
    let result = traced(&program);
    let trace = result.trace.as_ref().expect("a trace");
    let column = |name: &str| trace.column_index(name).expect(name);
    let (t, vx, fx, fy) = (column("t"), column("vx"), column("fx"), column("fy"));
    // And the run's own contact force, impact included, stays under it.
    let measured = (0..trace.len())
        .map(|i| trace.row(i)[fx].hypot(trace.row(i)[fy]))
        .fold(0.0, f64::max);
    assert!(
        measured > 0.0 && measured <= limit,
        "peak contact force {measured} N against the limit {limit} N"
    );
    let first = (0..trace.len())
        .find(|&i| trace.row(i)[fy] != 0.0)
        .expect("the end-point reaches the table");
    let touched = trace.row(first)[t];
    let drag = &result.summary.phases[1];
    assert_eq!(drag.name, "drag");
    // The approach phase ends at the sample whose force exceeds 5 N, and that
    // sample is the phase's (as its peak interface force is): its contact
    // summary holds every contact sample of the trace up to its end.
    let touch = &result.summary.phases[0];
    let rows: Vec<&[f64]> = (first..trace.len())
        .map(|i| trace.row(i))
        .take_while(|row| row[t] <= touch.end + 1e-9)
        .collect();
    let forces: Vec<f64> = rows.iter().map(|row| row[fy]).collect();
    let contact = &touch.contacts[0];
    assert_eq!(contact.samples_in_contact, forces.len() as u64);
    let high = forces.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let low = forces.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        high > 5.0,
        "the phase ends at the force above 5 N: {high} N"
    );
    // Its peak interface force, |F_int| with the friction along the table,
    // is from the same samples.
    let peak = rows
        .iter()
        .map(|row| row[fx].hypot(row[fy]))
        .fold(0.0, f64::max);
    assert!((touch.peak_interface_force - peak).abs() < 1e-9 * peak);
    assert!((contact.peak_to_peak.expect("in contact") - (high - low)).abs() < 1e-9);
    let mut sliding = 0;
    for i in first..trace.len() {
        let row = trace.row(i);
        if row[t] < touched + 0.5 {
            continue;
        }
        // The press: within ±0.5 N of its 10 N after the first 0.5 s of contact.
        assert!(
            (row[fy] - FORCE).abs() <= 0.5,
            "at {} s the contact force is {} N",
            row[t],
            row[fy]
        );
        // Coulomb friction while sliding (well above the 5 mm/s that
        // regularises it): μ times the normal force, against the motion.
        if row[t] >= drag.start && row[vx].abs() > 0.05 {
            sliding += 1;
            let expected = -0.3 * row[fy] * row[vx].signum();
            assert!(
                (row[fx] - expected).abs() <= 1e-2 * expected.abs(),
                "at {} s friction {} N, μ N = {expected} N",
                row[t],
                row[fx]
            );
        }
    }
    // The drag moves the end-point along the table at the valley's 0.1 m/s
    // for most of its 2 s.
    assert!(sliding > 1000, "{sliding} samples sliding");
}
