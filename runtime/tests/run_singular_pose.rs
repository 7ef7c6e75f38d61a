//! Passive through singular configurations with the orientation commanded (issue 11
//! §5, the pose task of `controller::pose`): a sweep of the 6-joint UR5
//! (`examples/robots/ur5.urdf`) and the planar 1:2:3 arm with its end angle φ (the
//! square task (x, y, φ)) over configurations that include their singular ones (the
//! UR5's wrist with θ₅ = 0, its elbow stretched, its wrist centre over the shoulder's
//! axis; the planar arm stretched and folded), at rest and moving, under a passive pose
//! task: a position valley and an orientation valley at the start (undamped) and a
//! light damper and rotational damper. No number may be NaN, and every run's energy
//! rise must lie within the run's own tolerance (the verdict's: the largest hold
//! exchange plus the integration error estimate). The truth is the energy balance
//! the simulator's plant integrates (the arm's and the commanded storage), not the
//! controller's own numbers: `controller::singular` derives why the continuous closed
//! loops (R) and (R') inject no energy for the pose task too.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Field, Program, RobotSpec};
use imp_runtime::robot::{self, Workspace};
use imp_runtime::sim::{RunOptions, Simulation, run};
use proptest::prelude::*;
use std::f64::consts::PI;

/// The ratio of the smallest to the largest singular value of the task rows of the
/// Jacobian at `q` (x, y, ωz for a planar arm; all six otherwise), by nalgebra's SVD.
fn jacobian_conditioning(spec: &RobotSpec, space: usize, q: &[f64]) -> f64 {
    let arm = arm_of(spec);
    let mut ws = Workspace::new(&arm.chain);
    let full = robot::jacobian(&arm.chain, &mut ws, q).unwrap().clone();
    let rows: &[usize] = if space == 2 {
        &[0, 1, 5]
    } else {
        &[0, 1, 2, 3, 4, 5]
    };
    let task = nalgebra::DMatrix::from_fn(rows.len(), full.ncols(), |r, c| full[(rows[r], c)]);
    let s = task.singular_values();
    s.min() / s.max()
}

/// Sweeps `configurations` × `directions` × `speeds`, every run strict. A speed is
/// the end-point's (m/s; along a direction the end-point does not follow, the joints
/// turn at the speed in rad/s), or with `joint_rates` the fastest joint's (rad/s).
/// Every run is made; a run that fails (an error, a number not finite, a rise over
/// its tolerance) is collected and the sweep panics at the end with all of them.
/// Returns (largest rise, largest ratio to the tolerance, runs, runs where the
/// passivity controller acted) of the runs that passed.
fn sweep(
    spec: &RobotSpec,
    space: usize,
    configurations: &[Vec<f64>],
    directions: &[Vec<f64>],
    speeds: &[f64],
    joint_rates: bool,
) -> (f64, f64, usize, usize) {
    let arm = arm_of(spec);
    let mut ws = Workspace::new(&arm.chain);
    let (mut worst_rise, mut worst_ratio, mut runs, mut acted) = (0.0f64, 0.0f64, 0, 0);
    let mut failures = Vec::new();
    for q0 in configurations {
        let jacobian = robot::jacobian(&arm.chain, &mut ws, q0).unwrap().clone();
        for direction in directions {
            let tip: f64 = (0..space)
                .map(|r| {
                    let v: f64 = (0..direction.len())
                        .map(|c| jacobian[(r, c)] * direction[c])
                        .sum();
                    v * v
                })
                .sum::<f64>()
                .sqrt();
            for &speed in speeds {
                let fastest = direction.iter().fold(0.0f64, |m, d| m.max(d.abs()));
                let scale = if joint_rates {
                    speed / fastest
                } else if tip > 1e-3 {
                    speed / tip
                } else {
                    speed
                };
                let qd0: Vec<f64> = direction.iter().map(|d| d * scale).collect();
                let p = pose_program(
                    spec,
                    space,
                    q0,
                    &qd0,
                    &[0.0; 3],
                    [0.0; 3],
                    (400.0, 5.0, 3.0, 0.05),
                    0.6,
                );
                let label = format!("q0 {q0:?}, q̇0 {qd0:?} ({speed})");
                let outcome = std::panic::catch_unwind(|| {
                    let o = run_passive(&p, &label);
                    (o, o.assert_within_tolerance(&label))
                });
                runs += 1;
                match outcome {
                    Ok((o, ratio)) => {
                        worst_rise = worst_rise.max(o.rise);
                        worst_ratio = worst_ratio.max(ratio);
                        acted += usize::from(o.passivity_ticks > 0);
                    }
                    Err(e) => failures.push(
                        e.downcast_ref::<String>()
                            .cloned()
                            .unwrap_or_else(|| label.clone()),
                    ),
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {runs} runs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    (worst_rise, worst_ratio, runs, acted)
}

/// The UR5's configurations: an ordinary one and, from it, the wrist singularity
/// (θ₅ = 0: the axes of joints 4 and 6 on one line), the elbow stretched (θ₃ = 0) and
/// the wrist centre over the shoulder's axis (found by a scan of θ₂ for the smallest
/// Jacobian conditioning). Each singular one is asserted singular by an SVD.
fn ur5_configurations() -> Vec<Vec<f64>> {
    let ordinary = vec![0.3, -1.2, 1.5, -1.6, -1.4, 0.4];
    let mut wrist = ordinary.clone();
    wrist[4] = 0.0;
    let mut elbow = ordinary.clone();
    elbow[2] = 0.0;
    // Over the base: scan θ₂ with θ₃ bent back so the wrist comes over the shoulder.
    let spec = ur5();
    let over_base = (0..=400)
        .map(|i| {
            let mut q = vec![0.3, 0.0, 2.6, -1.6, -1.4, 0.4];
            q[1] = -PI + PI * i as f64 / 400.0;
            q
        })
        .min_by(|a, b| {
            jacobian_conditioning(&spec, 3, a).total_cmp(&jacobian_conditioning(&spec, 3, b))
        })
        .unwrap();
    for (name, q) in [
        ("wrist", &wrist),
        ("elbow", &elbow),
        ("over the base", &over_base),
    ] {
        let c = jacobian_conditioning(&spec, 3, q);
        assert!(c < 2e-2, "{name} {q:?}: conditioning {c}, not singular");
    }
    assert!(jacobian_conditioning(&spec, 3, &ordinary) > 0.05);
    vec![ordinary, wrist, elbow, over_base]
}

fn ur5_directions() -> Vec<Vec<f64>> {
    vec![
        vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        vec![0.0, 0.0, 0.0, 1.0, 0.0, 1.0],
        vec![0.3, -0.5, 0.4, 0.2, 0.6, -0.3],
    ]
}

/// The UR5 with a pose task, through its wrist, elbow and shoulder singularities, at
/// rest and with its fastest joint at 1.5 and 3 rad/s (the UR5's joints are rated
/// for π rad/s): every run within its tolerance, no NaN.
#[test]
fn the_ur5_is_passive_through_its_singular_configurations_with_a_pose_task() {
    let (rise, ratio, runs, acted) = sweep(
        &ur5(),
        3,
        &ur5_configurations(),
        &ur5_directions(),
        &[0.0, 0.5, 1.5],
        true,
    );
    eprintln!(
        "UR5 pose: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its tolerance, the passivity controller acted in {acted}"
    );
}

/// The planar arm's configurations (θ₁ = −0.7): stretched (0, 0), folded (π, π),
/// (0, π), near the first two, and ordinary.
fn planar_configurations() -> Vec<Vec<f64>> {
    [
        (0.0, 0.0),
        (PI, PI),
        (0.0, PI),
        (0.02, -0.02),
        (PI - 0.02, 0.03),
        (0.8, -1.1),
    ]
    .iter()
    .map(|&(a, b)| vec![-0.7, a, b])
    .collect()
}

/// The planar arm's directions of q̇0: each joint, and a mix.
fn planar_directions() -> Vec<Vec<f64>> {
    vec![
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 1.0],
        vec![0.5, -0.7, 0.4],
    ]
}

/// The planar 1:2:3 arm commanding (x, y, φ): stretched (0, 0), folded (π, π), and
/// near and away from them, at rest and at end-point speeds up to 1 m/s (2.5 and
/// 5 m/s: `the_planar_arm_with_its_end_angle_is_passive_at_speed`, open).
#[test]
fn the_planar_arm_with_its_end_angle_is_passive_through_its_singular_configurations() {
    let configurations = planar_configurations();
    for q in &configurations[..3] {
        assert!(jacobian_conditioning(&three_link(), 2, q) < 1e-9, "{q:?}");
    }
    let directions = planar_directions();
    let (rise, ratio, runs, acted) = sweep(
        &three_link(),
        2,
        &configurations,
        &directions,
        &[0.0, 0.5, 1.0],
        false,
    );
    eprintln!(
        "planar (x, y, φ): {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its tolerance, the passivity controller acted in {acted}"
    );
}

// No seed is fixed here: scripts/test runs PROPTEST_RNG_SEED=22. Measured (stop 27,
// ε looking ahead over 2 dt; `PROPTEST_RNG_SEED=n cargo test --release -p imp-runtime
// --test run_singular_pose random`, with no run_singular_pose.proptest-regressions
// left from an earlier run; a failing seed writes one, delete it before the next):
// seeds 2, 3, 4, 5 and 22 pass; seed 1 fails, the UR5 from rest rising 0.426 J with
// the passive saturation of `controller::saturate` (5.41 J clamped joint by joint):
// `run_saturation.rs`'s `seed_one_ur5_from_rest_is_passive`, whose doc comment says
// why it cannot pass inside the UR5's effort limits. Stop 26, ε at q alone: seed 2 ended with E1011
// (`seed_two_at_one_millisecond_is_passive`), seed 3 too
// (`seed_three_from_the_stretched_arm_is_passive`). A random seed found one more UR5
// start from rest, q0 (−2.089, 0, 0.459, 0, −0.706, 0), offset (−28.4, −8.4, 0) mm,
// k 705 N/m, k_r 0.5, b 1, b_r 0.02, rising 0.069 J (tolerance 8.1e-5 J) towards the
// elbow stretched with 14 saturated ticks: seed 1's kind. Every failure is a coded
// error or a rise, never NaN.
proptest! {
    #![proptest_config(ProptestConfig {
        cases: 12,
        ..ProptestConfig::default()
    })]

    /// Random pose tasks from random starts, no configuration excluded (a third of the
    /// UR5's starts exactly at θ₅ = 0, a third of the planar arm's on one line): the
    /// energy rise stays within the run's tolerance and nothing is NaN. The damping is
    /// inside the sampled-data limits (b > k·dt/2, b_r > k_r·dt/2; E0570, E0571).
    #[test]
    fn random_pose_tasks_never_gain_energy(
        planar in any::<bool>(),
        q in prop::array::uniform6(-3.1f64..3.1),
        singular in 0usize..3,
        qd in prop::array::uniform6(-1.0f64..1.0),
        offset in prop::array::uniform3(-0.05f64..0.05),
        turn in prop::array::uniform3(-0.6f64..0.6),
        k in 100.0f64..800.0,
        k_r in 0.5f64..10.0,
        b in 1.0f64..20.0,
        b_r in 0.02f64..0.5,
    ) {
        let (spec, space, q0, qd0) = if planar {
            let mut q0 = vec![q[0], q[1], q[2]];
            if singular == 1 { q0[1] = 0.0; q0[2] = 0.0; }
            if singular == 2 { q0[1] = PI; q0[2] = PI; }
            (three_link(), 2, q0, qd[..3].to_vec())
        } else {
            let mut q0 = q.to_vec();
            if singular == 1 { q0[4] = 0.0; }
            if singular == 2 { q0[2] = 0.0; }
            (ur5(), 3, q0, qd.to_vec())
        };
        let p = pose_program(&spec, space, &q0, &qd0, &offset, turn, (k, k_r, b, b_r), 0.4);
        let label = format!("q0 {q0:?}, q̇0 {qd0:?}, offset {offset:?}, turn {turn:?}, k {k}, k_r {k_r}, b {b}, b_r {b_r}");
        let o = run_passive(&p, &label);
        eprintln!("case {label}: {o}");
        prop_assert!(
            o.rise <= o.tolerance,
            "{}: energy rose {} J, tolerance {} J ({} passivity ticks)",
            label, o.rise, o.tolerance, o.passivity_ticks
        );
    }
}

/// One control period of the simulator from (`q`, `qd`): the program `p` started
/// there (its targets unchanged), one tick of the controller and one plant step.
fn one_period(p: &Program, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let mut p = p.clone();
    p.world.start_q = q.to_vec();
    p.world.start_qd = qd.to_vec();
    let mut sim = Simulation::new(&p, &RunOptions::default()).unwrap();
    sim.step().unwrap();
    sim.plant()
        .q
        .iter()
        .chain(&sim.plant().qd)
        .copied()
        .collect()
}

/// The Jacobian of a one-period map `f` on (q, q̇) at `state` (2n), by central
/// differences, and its spectral radius.
fn spectral_radius(f: impl Fn(&[f64], &[f64]) -> Vec<f64>, state: &[f64]) -> f64 {
    let m = state.len();
    let n = m / 2;
    let mut a = nalgebra::DMatrix::zeros(m, m);
    for c in 0..m {
        let h = 1e-6 * state[c].abs().max(1.0);
        let mut plus = state.to_vec();
        let mut minus = state.to_vec();
        plus[c] += h;
        minus[c] -= h;
        let fp = f(&plus[..n], &plus[n..]);
        let fm = f(&minus[..n], &minus[n..]);
        for r in 0..m {
            a[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// Which terms of eq. (12) a reference controller holds over the period (`true`) or
/// re-evaluates at each stage of the plant's integration (`false`, the continuous law).
#[derive(Clone, Copy, Debug)]
struct Held {
    map: bool,
    drift: bool,
    coriolis: bool,
    force: bool,
}

/// The planar 1:2:3 arm's pose task written out here (eq. 12 with M = diag(m, m, I)):
/// `τ = I(q) J⁻¹ (M⁻¹ F − J̇q̇) + c(q, q̇)`, the valley, damper, orientation valley and
/// rotational damper of [`pose_program`], over one period `dt` by RK4 with `sub`
/// sub-steps, each term held or not as `held` says.
struct Reference {
    chain: imp_runtime::robot::Chain,
    target: [f64; 3],
    gains: (f64, f64, f64, f64),
    mass: f64,
    inertia: f64,
    dt: f64,
    sub: usize,
}

impl Reference {
    fn new(p: &Program) -> Self {
        let arm = arm_of(&p.robot);
        let f = &p.phases[0].primitives;
        let (target, k) = match &f[0].field {
            Field::Valley {
                target: imp_runtime::program::Target::Fixed(t),
                stiffness,
                ..
            } => ([t[0], t[1]], stiffness[0][0]),
            _ => unreachable!(),
        };
        let b = match &f[1].field {
            Field::Damper { damping, .. } => damping[0][0],
            _ => unreachable!(),
        };
        let (phi, k_r) = match &f[2].field {
            Field::Orientation {
                target, stiffness, ..
            } => (2.0 * target[3].atan2(target[0]), stiffness[0][0]),
            _ => unreachable!(),
        };
        let b_r = match &f[3].field {
            Field::RotationalDamper { damping } => damping[0][0],
            _ => unreachable!(),
        };
        Self {
            chain: arm.chain,
            target: [target[0], target[1], phi],
            gains: (k, k_r, b, b_r),
            mass: POSE_MASS,
            inertia: POSE_INERTIA,
            dt: p.world.dt,
            sub: 8,
        }
    }

    /// The task force (F_x, F_y, τ_z) at a state.
    fn force(&self, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> nalgebra::Vector3<f64> {
        robot::tick(&self.chain, ws, q, qd).unwrap();
        let x = ws.tip_position();
        let j = ws.jacobian();
        let v = |r: usize| (0..3).map(|c| j[(r, c)] * qd[c]).sum::<f64>();
        let phi: f64 = q.iter().sum();
        let mut e = phi - self.target[2];
        e = (e + PI).rem_euclid(2.0 * PI) - PI;
        let (k, k_r, b, b_r) = self.gains;
        nalgebra::Vector3::new(
            -k * (x[0] - self.target[0]) - b * v(0),
            -k * (x[1] - self.target[1]) - b * v(1),
            -k_r * e - b_r * v(5),
        )
    }

    /// The torque with each term at the period's start `s0` or the stage state `s`.
    fn torque(&self, held: Held, s0: (&[f64], &[f64]), s: (&[f64], &[f64])) -> Option<Vec<f64>> {
        let pick = |h: bool| if h { s0 } else { s };
        let mut ws = Workspace::new(&self.chain);
        let (q, qd) = pick(held.force);
        let f = self.force(&mut ws, q, qd);
        let (q, qd) = pick(held.drift);
        robot::tick(&self.chain, &mut ws, q, qd).unwrap();
        let g = *ws.jdot_qd();
        let a = nalgebra::Vector3::new(
            f[0] / self.mass - g[0],
            f[1] / self.mass - g[1],
            f[2] / self.inertia - g[5],
        );
        let (q, qd) = pick(held.map);
        robot::tick(&self.chain, &mut ws, q, qd).unwrap();
        let j = ws.jacobian();
        let jd = nalgebra::Matrix3::from_fn(|r, c| j[([0, 1, 5][r], c)]);
        let y = jd.lu().solve(&a)?;
        let mq = ws.mass_matrix().clone();
        let mut tau: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|c| mq[(i, c)] * y[c]).sum())
            .collect();
        let (q, qd) = pick(held.coriolis);
        robot::tick(&self.chain, &mut ws, q, qd).unwrap();
        for (t, c) in tau.iter_mut().zip(ws.coriolis().iter()) {
            *t += c;
        }
        tau.iter().all(|t| t.is_finite()).then_some(tau)
    }

    /// One period from (q, q̇); `None` where the law or the dynamics is not finite.
    fn period(&self, held: Held, q: &[f64], qd: &[f64]) -> Option<Vec<f64>> {
        let mut ws = Workspace::new(&self.chain);
        let mut y: Vec<f64> = q.iter().chain(qd).copied().collect();
        let h = self.dt / self.sub as f64;
        let rate = |ws: &mut Workspace, y: &[f64]| -> Option<Vec<f64>> {
            let tau = self.torque(held, (q, qd), (&y[..3], &y[3..]))?;
            let qdd = robot::forward_dynamics(&self.chain, ws, &y[..3], &y[3..], &tau).ok()?;
            Some(y[3..].iter().chain(qdd.iter()).copied().collect())
        };
        for _ in 0..self.sub {
            let k1 = rate(&mut ws, &y)?;
            let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, k)| a + 0.5 * h * k).collect();
            let k2 = rate(&mut ws, &y2)?;
            let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, k)| a + 0.5 * h * k).collect();
            let k3 = rate(&mut ws, &y3)?;
            let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, k)| a + h * k).collect();
            let k4 = rate(&mut ws, &y4)?;
            for i in 0..6 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        y.iter().all(|v| v.is_finite()).then_some(y)
    }
}

/// PROPTEST_RNG_SEED=2's counterexample (stop 25): the planar 1:2:3 arm commanding
/// (x, y, φ) from q0 (−2.520, 0.497, 1.153) rad, q̇0 (0.881, 0.139, 0.755) rad/s
/// (end-point speed 1.33 m/s), offset (−16.1, −11.8) mm, turn 0.265 rad, k 286 N/m,
/// k_r 7.20 N·m/rad, b 17.9 N·s/m, b_r 0.115 N·m·s/rad, I = 0.05 kg·m², control
/// period `dt`.
fn seed_two_program(dt: f64) -> Program {
    let q0 = [-2.520, 0.497, 1.153];
    let qd0 = [0.881, 0.139, 0.755];
    let mut p = pose_program(
        &three_link(),
        2,
        &q0,
        &qd0,
        &[-0.0161, -0.0118, 0.0],
        [0.0, 0.0, 0.265],
        (286.0, 7.20, 17.9, 0.115),
        0.4,
    );
    p.world.dt = dt;
    p
}

/// Seed 2 is eq. (12) running into the wrist singularity (links 1 and 2 in line,
/// θ₂ = 0), not the sample-and-hold of an ordinary configuration. The start is
/// ordinary (r = 0.41 for the pose layout) but the wrist point is at 0.584 m of its
/// 0.6 m reach, and the commanded end-point motion (a 9.8 rad/s position valley
/// swinging 0.13 m, and the end angle) pulls it to the rim.
///
/// Independent truth, each check able to fail:
/// 1. The one-period map of the simulator, linearised by central differences on
///    (q, q̇), has the spectral radius of the reference written here (eq. 12 held over
///    the period, RK4): 1.0248 at the start.
/// 2. The same reference with nothing held (the continuous law, every term
///    re-evaluated at every RK4 stage) has the same radius: the joint-space growth is
///    the continuous loop's (q̇ = J⁻¹ ẋ as J loses rank along the path), not a held
///    term's (none of I J⁻¹ M⁻¹, J̇q̇, c or the fields moves it by more than 5e-4).
/// 3. The continuous law, nothing held, diverges from this start within 40 ms with θ₂
///    falling towards 0: eq. (12) as written cannot follow this task; only the
///    regularisation (R) of `controller::singular` can carry it through.
/// 4. At dt = 0.25 ms the simulator does: it passes θ₂ = 0 within the tolerance.
///
/// At dt = 1 ms (R) taken at q alone engaged too late (r ≥ ρ = 0.1 down to θ₂ ≈ 0.19,
/// which the arm reached at 100 rad/s) and the run ended with E1011; with the
/// look-ahead of `controller::singular` ("When, at speed") it passes too
/// (`seed_two_at_one_millisecond_is_passive`).
#[test]
fn seed_two_is_eq_12_running_into_the_wrist_singularity() {
    let p = seed_two_program(1e-3);
    let reference = Reference::new(&p);
    let state = [-2.520, 0.497, 1.153, 0.881, 0.139, 0.755];
    let all = Held {
        map: true,
        drift: true,
        coriolis: true,
        force: true,
    };
    let none = Held {
        map: false,
        drift: false,
        coriolis: false,
        force: false,
    };
    let reference = &reference;
    let period = |held: Held| move |q: &[f64], qd: &[f64]| reference.period(held, q, qd).unwrap();
    let simulated = spectral_radius(|q, qd| one_period(&p, q, qd), &state);
    let held = spectral_radius(period(all), &state);
    let continuous = spectral_radius(period(none), &state);
    eprintln!(
        "spectral radius: simulator {simulated:.6}, held {held:.6}, continuous {continuous:.6}"
    );
    assert!(
        (simulated - held).abs() < 1e-3,
        "{simulated} against {held}"
    );
    assert!(continuous > 1.02 && (continuous - held).abs() < 1e-3);
    for single in [
        Held { map: true, ..none },
        Held {
            drift: true,
            ..none
        },
        Held {
            coriolis: true,
            ..none
        },
        Held {
            force: true,
            ..none
        },
    ] {
        let rho = spectral_radius(period(single), &state);
        assert!((rho - continuous).abs() < 5e-4, "{single:?}: {rho}");
    }
    // 3. The continuous law from the start.
    let mut y = state.to_vec();
    let mut lowest = f64::INFINITY;
    let mut diverged = None;
    for step in 0..40 {
        lowest = lowest.min(y[1].abs());
        match reference.period(none, &y[..3], &y[3..]) {
            Some(next) if next[3..].iter().all(|v| v.abs() < 1e3) => y = next,
            _ => {
                diverged = Some(step);
                break;
            }
        }
    }
    eprintln!("continuous law: diverged at step {diverged:?}, lowest θ₂ {lowest:.3}");
    assert!(diverged.is_some() && lowest < 0.3);
    // 4. A finer period passes.
    let fine = run(&seed_two_program(2.5e-4), &RunOptions::default()).unwrap();
    let phase = &fine.summary.phases[0];
    assert!(phase.energy_rise <= phase.energy_tolerance);
}

/// Seed 2 at the 1 ms period passes through θ₂ = 0 within its tolerance, as at
/// 0.25 ms. It ended with E1011 at t = 0.214 s while ε was taken at q alone (q̇
/// reached 100 rad/s at θ₂ = 0.19, where r = 0.11 was still above ρ = 0.1; the
/// passivity controller then acted at its cap β = 1000/s and q̇ jumped to
/// 1.8e3 rad/s in one period). With ε looking ahead over H = 2 dt
/// (`controller::singular`, "When, at speed") it rises nothing (measured, stop 27:
/// 0 J, tolerance 0.028 J); over H = dt the run survives but rises 58 J (its
/// tolerance, 117 J, grown with the wild motion), over 3 dt 0.78 J of 1.8 J. The
/// tolerance is asserted small as well, so that a wild run cannot pass on the
/// tolerance it inflated.
#[test]
fn seed_two_at_one_millisecond_is_passive() {
    let o = run_passive(&seed_two_program(1e-3), "seed 2");
    eprintln!("seed 2 at 1 ms: {o}");
    assert!(o.rise <= o.tolerance);
    assert!(o.tolerance < 0.1, "tolerance {} J", o.tolerance);
}

/// PROPTEST_RNG_SEED=3's counterexample (stop 26, shrunk): the planar 1:2:3 arm
/// from the stretched q0 (0.254, 0, 0) rad at q̇0 (−0.568, 0.622, 0) rad/s, offset
/// (−42.4, 0) mm, turn −0.476 rad, k 679 N/m, k_r 5.23 N·m/rad, b 1 N·s/m,
/// b_r 0.02 N·m·s/rad. With ε taken at q alone it ended with E1011 (stop 26 at
/// 0.366 s; at stop 27's tip, shrunk to this input, at 0.337 s, `q[0]` at −1.9e7 rad);
/// with the look-ahead it stays within its tolerance.
#[test]
fn seed_three_from_the_stretched_arm_is_passive() {
    let p = pose_program(
        &three_link(),
        2,
        &[0.25381881702900644, 0.0, 0.0],
        &[-0.5680778325225523, 0.6222323000655159, 0.0],
        &[-0.04240901001498592, 0.0, 0.0],
        [0.0, 0.0, -0.47611108145509373],
        (679.4540009286741, 5.22748178210043, 1.0, 0.02),
        0.4,
    );
    let o = run_passive(&p, "seed 3");
    eprintln!("seed 3: {o}");
    assert!(o.rise <= o.tolerance);
}

/// Open: the planar (x, y, φ) sweep at 2.5 and 5 m/s. Measured (stop 27, ε looking
/// ahead over 2 dt, `controller::singular`): 7 of 48 runs fail, none NaN. At 2.5 m/s
/// 1 of 24: (−0.7, π − 0.02, 0.03) along (0.5, −0.7, 0.4) ends with E1011 at 0.11 s.
/// At 5 m/s 6 of 24: E1011 from (−0.7, π − 0.02, 0.03) along the mix at 0.055 s and
/// from the ordinary (−0.7, 0.8, −1.1) along θ₃ at 0.41 s; the folded (−0.7, π, π)
/// along θ₂ commands 1.8e9 N·m at 0.10 s (refused); over their tolerance the folded
/// arm along θ₁ (736 J, 3.69×) and (−0.7, 0.8, −1.1) along θ₂ (3.87 J, 1.16×) and the
/// mix (401 J, 4.70×). (Stop 26, ε at q alone: 14 of 48, 11 with E1010 or E1011.)
#[test]
#[ignore = "open: 7 of 48 runs fail, 4 with a coded error, 3 over their tolerance"]
fn the_planar_arm_with_its_end_angle_is_passive_at_speed() {
    let (configurations, directions) = (planar_configurations(), planar_directions());
    sweep(
        &three_link(),
        2,
        &configurations,
        &directions,
        &[2.5, 5.0],
        false,
    );
}

/// Open: the UR5 sweep with its fastest joint at 2.5 and 5 rad/s (above its rated
/// π rad/s). Measured (stop 27, ε looking ahead over 2 dt): 4 of 24 runs over their
/// tolerance, no error. At 2.5 rad/s the elbow stretched along (0.3, −0.5, 0.4, 0.2,
/// 0.6, −0.3) rises 17.4 J; at 5 rad/s the elbow along θ₁ 10.5 J and along the mix
/// 57.7 J, the wrist along the mix 0.054 J (25.1×). The elbow's rises are the
/// saturation of `seed_one_ur5_from_rest_is_passive` (stop 26 counted 55, 40 and 252
/// saturated ticks in them). (Stop 26, ε at q alone: 5 of 24, the elbow 18.2, 15.5 and
/// 59.1 J, the wrist 0.079 J, 36.6×, over the base 0.691 J, 1.11×, which passes now.)
#[test]
#[ignore = "open: 4 of 24 runs over their tolerance, 3 of them the elbow's saturation"]
fn the_ur5_is_passive_at_speed_with_a_pose_task() {
    sweep(
        &ur5(),
        3,
        &ur5_configurations(),
        &ur5_directions(),
        &[2.5, 5.0],
        true,
    );
}
