//! An independent reference for the paper's planar two-link step: the closed-form
//! equations of motion of two uniform rods in a horizontal plane, eq. (12) for a
//! linear valley computed once per control period and held (zero-order hold), and
//! the plant integrated by classical RK4 between ticks. Written from the textbook
//! model, not from the runtime's robot algorithms, and shared by the runtime's
//! `run_plant.rs` and the hostile suite's `plant.rs` (which runs the built `imp`),
//! so both compare against one reference. Only `std`: either crate can include it.
#![allow(dead_code)]

/// Two uniform rods in a horizontal plane: lengths (m) and masses (kg), as in the
/// examples' arm.
pub const L1: f64 = 0.5;
pub const L2: f64 = 0.4;
pub const M1: f64 = 2.0;
pub const M2: f64 = 1.5;

/// The closed-form two-link model: inertia, Coriolis and centrifugal torque,
/// end-point, Jacobian and drift J̇ q̇.
pub struct TwoLink;

impl TwoLink {
    /// The joint-space inertia I(q), kg·m².
    pub fn inertia(q: [f64; 2]) -> [[f64; 2]; 2] {
        let (c1, c2) = (L1 / 2.0, L2 / 2.0);
        let (i1, i2) = (M1 * L1 * L1 / 12.0, M2 * L2 * L2 / 12.0);
        let a = i1 + M1 * c1 * c1 + i2 + M2 * (L1 * L1 + c2 * c2 + 2.0 * L1 * c2 * q[1].cos());
        let b = i2 + M2 * (c2 * c2 + L1 * c2 * q[1].cos());
        let d = i2 + M2 * c2 * c2;
        [[a, b], [b, d]]
    }

    /// c(q, q̇) with h = m₂ l₁ c₂ sin q₂: (−h q̇₂ (2 q̇₁ + q̇₂), h q̇₁²), N·m.
    pub fn coriolis(q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let h = M2 * L1 * (L2 / 2.0) * q[1].sin();
        [-h * qd[1] * (2.0 * qd[0] + qd[1]), h * qd[0] * qd[0]]
    }

    /// The end-point, m.
    pub fn tip(q: [f64; 2]) -> [f64; 2] {
        [
            L1 * q[0].cos() + L2 * (q[0] + q[1]).cos(),
            L1 * q[0].sin() + L2 * (q[0] + q[1]).sin(),
        ]
    }

    /// The Jacobian J(q) of [`TwoLink::tip`].
    pub fn jacobian(q: [f64; 2]) -> [[f64; 2]; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        [
            [-L1 * s1 - L2 * s12, -L2 * s12],
            [L1 * c1 + L2 * c12, L2 * c12],
        ]
    }

    /// The drift J̇ q̇, m/s².
    pub fn drift(q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let w12 = (qd[0] + qd[1]).powi(2);
        [
            -L1 * c1 * qd[0] * qd[0] - L2 * c12 * w12,
            -L1 * s1 * qd[0] * qd[0] - L2 * s12 * w12,
        ]
    }
}

/// a⁻¹ b by Cramer's rule.
pub fn solve(a: [[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [
        (a[1][1] * b[0] - a[0][1] * b[1]) / det,
        (a[0][0] * b[1] - a[1][0] * b[0]) / det,
    ]
}

/// a b.
pub fn mul(a: [[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * b[0] + a[0][1] * b[1],
        a[1][0] * b[0] + a[1][1] * b[1],
    ]
}

/// Eq. (12) for a valley (k, b) at `target` with end-point mass m:
/// τ = I J⁻¹ (M⁻¹ F − J̇ q̇) + c.
pub fn control(q: [f64; 2], qd: [f64; 2], target: [f64; 2], k: f64, b: f64, m: f64) -> [f64; 2] {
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
pub fn accel(q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
    let c = TwoLink::coriolis(q, qd);
    solve(TwoLink::inertia(q), [tau[0] - c[0], tau[1] - c[1]])
}

/// The reference: from rest at `q0`, the torque computed every `dt` and held, the
/// plant integrated by RK4 with `sub` steps per period. Returns the end-point at
/// every tick, the start and the final state included (`ticks + 1` points).
pub fn reference(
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

/// The overshoot of a step path from `x0` by `step`, as a fraction of the step: the
/// farthest the path goes along the step, less the step.
pub fn overshoot(path: &[[f64; 2]], x0: [f64; 2], step: [f64; 2]) -> f64 {
    let length = (step[0] * step[0] + step[1] * step[1]).sqrt();
    let along = |p: &[f64; 2]| ((p[0] - x0[0]) * step[0] + (p[1] - x0[1]) * step[1]) / length;
    path.iter().map(along).fold(0.0, f64::max) / length - 1.0
}

/// The largest distance between two paths of equal length, m.
pub fn largest_deviation(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}
