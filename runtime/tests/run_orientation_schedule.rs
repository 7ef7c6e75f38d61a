//! A turning orientation target (issue 12): the 1:2:3 planar arm holds its end-point
//! while its end angle tracks a target that turns at constant speed, against the closed
//! form of the linear second-order error.

use imp_runtime::program::*;
use imp_runtime::sim::{self, RunOptions};

fn link(name: &str, length: f64, mass: f64) -> PlanarLinkSpec {
    PlanarLinkSpec {
        name: name.to_string(),
        length,
        mass,
        com: None,
        inertia: None,
        friction: 0.0,
        effort: f64::INFINITY,
        range: None,
    }
}

fn turn_about_z(phi: f64) -> Vec<f64> {
    vec![(phi / 2.0).cos(), 0.0, 0.0, (phi / 2.0).sin()]
}

/// I, k_r, b_r (ζ = 1/√2), the turn (rad) and its time (s).
const INERTIA: f64 = 0.05;
const K_R: f64 = 2.0;
const TURN: f64 = -0.25;
const TIME: f64 = 1.0;
const Q0: [f64; 3] = [0.4, 0.9, 0.8];

fn b_r() -> f64 {
    (2.0 * K_R * INERTIA).sqrt()
}

/// The end-point held at its start, the end angle turning by [`TURN`] over [`TIME`].
fn program() -> Program {
    let mut p = Program::from_ron(include_str!("../../tests/compile/phases_and_sources.ron"))
        .expect("the compiled golden loads");
    p.robot = RobotSpec::Planar {
        name: "arm".to_string(),
        links: vec![
            link("a", 0.2, 1.0),
            link("b", 0.4, 2.0),
            link("c", 0.6, 3.0),
        ],
        gravity: [0.0, -9.81, 0.0],
        base: [0.0, 0.0, 0.0],
    };
    let q = Q0;
    let x0 = [
        0.2 * q[0].cos() + 0.4 * (q[0] + q[1]).cos() + 0.6 * (q[0] + q[1] + q[2]).cos(),
        0.2 * q[0].sin() + 0.4 * (q[0] + q[1]).sin() + 0.6 * (q[0] + q[1] + q[2]).sin(),
    ];
    let (mass, k) = (2.0f64, 400.0f64);
    p.endpoint = Endpoint {
        mass: vec![mass, mass],
        inertia: Some(INERTIA.into()),
    };
    let b = (2.0 * k * mass).sqrt();
    let hold = Primitive {
        name: "hold".to_string(),
        field: Field::Valley {
            target: Target::Fixed(x0.to_vec()),
            stiffness: vec![vec![k, 0.0], vec![0.0, k]],
            damping: Some(vec![vec![b, 0.0], vec![0.0, b]]),
            bound: None,
        },
        location: Location::default(),
    };
    let phi = q.iter().sum::<f64>();
    let turn = Primitive {
        name: "turn".to_string(),
        field: Field::Orientation {
            target: turn_about_z(phi),
            stiffness: vec![vec![K_R]],
            damping: Some(vec![vec![b_r()]]),
            schedule: Some(OrientationSchedule {
                to: turn_about_z(phi + TURN),
                time: TIME,
            }),
        },
        location: Location::default(),
    };
    p.phases.truncate(1);
    p.phases[0].primitives = vec![hold, turn];
    p.phases[0].duration = None;
    p.phases[0].until = None;
    p.world.start_q = q.to_vec();
    p.world.start_qd = vec![0.0; 3];
    p.world.noise = None;
    p.world.invaders = vec![];
    p.world.model_error = ModelError {
        mass: 0.0,
        length: 0.0,
        friction: 0.0,
    };
    p.world.force_sensing = false;
    p.world.duration = 4.0;
    p.world.dt = 0.001;
    p.certificates.passive = false;
    p
}

/// With e = φ − φ₀(t) and the damping relative to the target's rate,
/// `I ë + b ė + k e = −I φ̈₀`: the target's rate steps by ω₀ at 0 and back at T, so
/// e is the sum of two impulse responses, `−(ω₀/ω_d) e^{−ζ ω_n t} sin(ω_d t)` from 0
/// and its negative from T (the spring k (1 − cos e) is linear to 1e-4 at these
/// errors).
fn closed_form(t: f64) -> f64 {
    let omega0 = TURN / TIME;
    let wn = (K_R / INERTIA).sqrt();
    let zeta = b_r() / (2.0 * (K_R * INERTIA).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let response = |s: f64| {
        if s <= 0.0 {
            0.0
        } else {
            -(omega0 / wd) * (-zeta * wn * s).exp() * (wd * s).sin()
        }
    };
    response(t) - response(t - TIME)
}

#[test]
fn the_end_angle_tracks_a_turning_target_and_settles_after_it() {
    let p = program();
    p.validate().expect("the program is valid");
    let result = sim::run(
        &p,
        &RunOptions {
            duration: None,
            dt: None,
            seed: None,
            trace: true,
            trace_every: 1,
            urdf: None,
            max_steps: None,
        },
    )
    .unwrap();
    let trace = result.trace.expect("a trace");
    let columns = trace.columns();
    let at = |name: &str| columns.iter().position(|c| c == name).unwrap();
    let (t, q1) = (at("t"), at("q1"));
    let start: f64 = Q0.iter().sum();
    let peak = (0..trace.len())
        .map(|i| closed_form(trace.row(i)[t]).abs())
        .fold(0.0, f64::max);
    // The error's peak is near ω₀/ω_n · e^{−π/4}: tens of mrad, well clear of the
    // tolerance below.
    assert!(peak > 0.01, "peak {peak}");
    let mut worst = 0.0f64;
    for i in 0..trace.len() {
        let row = trace.row(i);
        let time = row[t];
        let phi = row[q1] + row[q1 + 1] + row[q1 + 2];
        let target = start + TURN * (time / TIME).min(1.0);
        let error = phi - target;
        worst = worst.max((error - closed_form(time)).abs());
    }
    // The sampled loop holds each command over dt = 1 ms: the deviation is first order
    // in dt (measured 6.2e-4 rad at 1 ms, 3.1e-4 rad at 0.5 ms, under 2 % of the peak at
    // 0.25 ms), 3.4 % of the peak here.
    assert!(
        worst < 0.05 * peak,
        "error off the closed form by {worst} rad (peak {peak} rad)"
    );
    // After the schedule the target rests at its end, and the angle settles there.
    let last = trace.row(trace.len() - 1);
    let phi = last[q1] + last[q1 + 1] + last[q1 + 2];
    assert!((phi - start - TURN).abs() < 1e-4, "final φ {phi}");
    // The summary measures the error to the target of the moment: at the end, the
    // distance to the schedule's end.
    let turned = &result.summary.phases[0].orientation_valleys;
    assert!((turned[0].final_error - (phi - start - TURN).abs()).abs() < 1e-9);
}
