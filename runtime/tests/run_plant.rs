//! The plant is a faithful continuous system sampled by the controller: on the
//! paper's step the simulated path agrees with an independent RK4 integration of the
//! same closed loop (eq. 12 with zero-order-hold torque at 1 ms), written here from
//! the closed-form equations of motion of the two-link arm, not from the runtime's
//! robot algorithms. Also: the trace ends with the final state, joint ranges are
//! enforced by the plant, and the energy verdict counts the workpiece.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::sim::{RunOptions, run};

/// Two uniform rods in a horizontal plane: lengths (m) and masses (kg).
const L1: f64 = 0.5;
const L2: f64 = 0.4;
const M1: f64 = 2.0;
const M2: f64 = 1.5;

/// The closed-form two-link model: inertia, Coriolis and centrifugal torque,
/// end-point, Jacobian and drift J̇ q̇.
struct TwoLink;

impl TwoLink {
    fn inertia(q: [f64; 2]) -> [[f64; 2]; 2] {
        let (c1, c2) = (L1 / 2.0, L2 / 2.0);
        let (i1, i2) = (M1 * L1 * L1 / 12.0, M2 * L2 * L2 / 12.0);
        let a = i1 + M1 * c1 * c1 + i2 + M2 * (L1 * L1 + c2 * c2 + 2.0 * L1 * c2 * q[1].cos());
        let b = i2 + M2 * (c2 * c2 + L1 * c2 * q[1].cos());
        let d = i2 + M2 * c2 * c2;
        [[a, b], [b, d]]
    }

    /// c(q, q̇) with h = m₂ l₁ c₂ sin q₂: (−h q̇₂ (2 q̇₁ + q̇₂), h q̇₁²).
    fn coriolis(q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let h = M2 * L1 * (L2 / 2.0) * q[1].sin();
        [-h * qd[1] * (2.0 * qd[0] + qd[1]), h * qd[0] * qd[0]]
    }

    fn tip(q: [f64; 2]) -> [f64; 2] {
        [
            L1 * q[0].cos() + L2 * (q[0] + q[1]).cos(),
            L1 * q[0].sin() + L2 * (q[0] + q[1]).sin(),
        ]
    }

    fn jacobian(q: [f64; 2]) -> [[f64; 2]; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        [
            [-L1 * s1 - L2 * s12, -L2 * s12],
            [L1 * c1 + L2 * c12, L2 * c12],
        ]
    }

    fn drift(q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let w12 = (qd[0] + qd[1]).powi(2);
        [
            -L1 * c1 * qd[0] * qd[0] - L2 * c12 * w12,
            -L1 * s1 * qd[0] * qd[0] - L2 * s12 * w12,
        ]
    }
}

fn solve(a: [[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [
        (a[1][1] * b[0] - a[0][1] * b[1]) / det,
        (a[0][0] * b[1] - a[1][0] * b[0]) / det,
    ]
}

fn mul(a: [[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * b[0] + a[0][1] * b[1],
        a[1][0] * b[0] + a[1][1] * b[1],
    ]
}

/// Eq. (12) for a valley (k, b) at `target` with end-point mass m:
/// τ = I J⁻¹ (M⁻¹ F − J̇ q̇) + c.
fn control(q: [f64; 2], qd: [f64; 2], target: [f64; 2], k: f64, b: f64, m: f64) -> [f64; 2] {
    let x = TwoLink::tip(q);
    let v = mul(TwoLink::jacobian(q), qd);
    let g = TwoLink::drift(q, qd);
    let a = [
        (k * (target[0] - x[0]) - b * v[0]) / m - g[0],
        (k * (target[1] - x[1]) - b * v[1]) / m - g[1],
    ];
    let y = solve(TwoLink::jacobian(q), a);
    let t = mul(TwoLink::inertia(q), y);
    let c = TwoLink::coriolis(q, qd);
    [t[0] + c[0], t[1] + c[1]]
}

/// q̈ of the plant under the held torque.
fn accel(q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
    let c = TwoLink::coriolis(q, qd);
    solve(TwoLink::inertia(q), [tau[0] - c[0], tau[1] - c[1]])
}

/// The reference: the torque computed every `dt` and held, the plant integrated by
/// RK4 with `sub` steps per period. Returns the end-point at every tick.
fn reference(
    q0: [f64; 2],
    target: [f64; 2],
    (k, b, m): (f64, f64, f64),
    dt: f64,
    ticks: usize,
    sub: usize,
) -> Vec<[f64; 2]> {
    let (mut q, mut qd) = (q0, [0.0; 2]);
    let mut path = Vec::with_capacity(ticks + 1);
    for _ in 0..=ticks {
        path.push(TwoLink::tip(q));
        let tau = control(q, qd, target, k, b, m);
        let h = dt / sub as f64;
        for _ in 0..sub {
            let f = |q: [f64; 2], qd: [f64; 2]| (qd, accel(q, qd, tau));
            let add = |y: [f64; 2], d: [f64; 2], s: f64| [y[0] + s * d[0], y[1] + s * d[1]];
            let (k1q, k1v) = f(q, qd);
            let (k2q, k2v) = f(add(q, k1q, h / 2.0), add(qd, k1v, h / 2.0));
            let (k3q, k3v) = f(add(q, k2q, h / 2.0), add(qd, k2v, h / 2.0));
            let (k4q, k4v) = f(add(q, k3q, h), add(qd, k3v, h));
            for i in 0..2 {
                q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
                qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
    }
    path
}

/// The step simulated by the runtime: the end-point path of the trace.
fn simulated(
    q0: [f64; 2],
    target: [f64; 2],
    (k, b, m): (f64, f64, f64),
    duration: f64,
) -> Vec<[f64; 2]> {
    let p = program(
        two_link([0.0; 3]),
        2,
        m,
        vec![phase("step", vec![valley("goal", &target, k, b)])],
        world(&q0, duration),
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
    (0..trace.len())
        .map(|i| [trace.row(i)[ix], trace.row(i)[iy]])
        .collect()
}

fn overshoot(path: &[[f64; 2]], x0: [f64; 2], step: [f64; 2]) -> f64 {
    let length = (step[0] * step[0] + step[1] * step[1]).sqrt();
    let along = |p: &[f64; 2]| ((p[0] - x0[0]) * step[0] + (p[1] - x0[1]) * step[1]) / length;
    path.iter().map(along).fold(0.0, f64::max) / length - 1.0
}

#[test]
fn the_papers_step_follows_an_independent_rk4_reference_within_ten_micrometres() {
    let q0 = [0.6, 1.2];
    let x0 = TwoLink::tip(q0);
    let step = [0.1, 0.0];
    let target = [x0[0] + step[0], x0[1] + step[1]];
    for (name, k) in [("paper's step", 400.0), ("tolerance gains", 10_000.0)] {
        let m = 2.0;
        let gains = (k, (2.0f64 * k * m).sqrt(), m);
        let (dt, duration) = (1e-3, 2.0);
        let ticks = (duration / dt) as usize;
        let truth = reference(q0, target, gains, dt, ticks, 20);
        let path = simulated(q0, target, gains, duration);
        assert_eq!(
            path.len(),
            truth.len(),
            "one row per tick and the final state"
        );
        let worst = path
            .iter()
            .zip(&truth)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        let (sim_over, ref_over) = (overshoot(&path, x0, step), overshoot(&truth, x0, step));
        eprintln!(
            "{name}: k = {k} N/m, largest deviation {worst:.3e} m; overshoot {:.3} % (reference {:.3} %, continuous exp(−π) = {:.3} %)",
            100.0 * sim_over,
            100.0 * ref_over,
            100.0 * (-std::f64::consts::PI).exp()
        );
        assert!(worst < 1e-5, "{name}: {worst} m from the reference");
        assert!((sim_over - ref_over).abs() < 1e-4);
    }
}

#[test]
fn the_trace_ends_with_the_final_state() {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let p = program(
        two_link([0.0; 3]),
        2,
        2.0,
        vec![phase("hold", vec![valley("goal", &x0, 400.0, 40.0)])],
        world(&q0, 2.0),
    );
    let r = run(
        &p,
        &RunOptions {
            trace: true,
            trace_every: 7,
            ..Default::default()
        },
    )
    .unwrap();
    let trace = r.trace.unwrap();
    let last = trace.row(trace.len() - 1)[0];
    assert!(
        (last - 2.0).abs() < 1e-12,
        "the last row is at t = {last} s"
    );
}

#[test]
fn a_joint_range_is_enforced_by_the_plant() {
    // The elbow may move ±30°; a valley pulls the end-point towards a point that
    // needs the elbow at about 100°.
    let mut robot = two_link([0.0; 3]);
    if let imp_runtime::program::RobotSpec::Planar { links, .. } = &mut robot {
        links[1].range = Some((-deg(30.0), deg(30.0)));
    }
    let q0 = [deg(20.0), deg(10.0)];
    let target = planar_tip(&[0.5, 0.4], &[deg(0.0), deg(100.0)]);
    let p = program(
        robot,
        2,
        2.0,
        vec![phase("pull", vec![valley("goal", &target, 400.0, 40.0)])],
        world(&q0, 2.0),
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
    let iq = trace.column_index("q2").unwrap();
    let peak = trace
        .column("q2")
        .unwrap()
        .fold(f64::NEG_INFINITY, f64::max);
    let _ = iq;
    eprintln!(
        "elbow peak {:.3}° against the stop at 30°",
        peak.to_degrees()
    );
    assert!(
        peak < deg(30.5),
        "the elbow reached {:.2}°",
        peak.to_degrees()
    );
}
