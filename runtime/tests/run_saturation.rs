//! Torque saturation keeps a passive command passive (issue 11, blocker 2;
//! `controller::saturate`): the runs of a passive task whose torque the effort limits
//! clip, judged by the energy balance the simulator's plant integrates.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::controller::saturate::Saturation;
use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
use imp_runtime::program::{Program, RobotSpec};
use imp_runtime::robot::{self, Workspace};
use imp_runtime::sim::{RunOptions, run};
use imp_runtime::world::{Scaling, build_arm};

/// Open (PROPTEST_RNG_SEED=1, shrunk): the UR5 from rest at q0 (1.624, −2.415,
/// −0.355, 2.873, −0.781, 0) rad, a turn of −0.451 rad about y, k 100 N/m,
/// k_r 9.94 N·m/rad, b 1 N·s/m, b_r 0.02 N·m·s/rad, rises 5.41 J (tolerance
/// 9.3e-5 J). Why: the orientation valley's 4.5 N·m on I = 0.05 kg·m² commands
/// 90 rad/s², which spins the joints to 13 rad/s in 45 ms towards the elbow
/// stretched (θ₃ from −0.355 to 0 at t = 0.068 s); the regularisation switches on
/// (ε from 0 to 0.72 in 13 ms) and its storage ½ ε q̇ᵀ I q̇ reaches 5.5 J; the
/// damping that should pay for it (½ ε̇⁺ I q̇, and the passivity controller's
/// −β I q̇ at its cap β = 1000/s) is clipped at the UR5's effort limits: every tick
/// from t = 0.040 s to 0.080 s saturates, and the storage rises from 0.99 J to
/// 6.40 J within those ticks. With the effort limits raised to 1e6 N·m the same run
/// saturates nowhere and rises 7.9e-9 J (`seed_one_rises_only_where_the_ur5_saturates`).
/// Eq. (12) demands more torque than the arm has. Clamped joint by joint that made the
/// held command active (5.41 J); saturated by `controller::saturate`, which keeps the
/// loop's power no higher than the command's wherever the box allows it, the run rises
/// 0.425 J (tolerance 1.8e-4 J; 0.429 J while the prediction still clamped joint by
/// joint): in 25 ticks no torque within the UR5's limits is as
/// passive as the command (its damping asks up to 5 kN·m of joints rated 150 N·m), and
/// the stage brakes with all the arm has (`saturate`, "When the box cannot hold it").
/// Still open: the fix is upstream of the saturation, a commanded acceleration the
/// effort limits can carry or a regulariser that grows no faster than they can pay
/// for (`controller::singular`).
#[test]
#[ignore = "open: the UR5's limits cannot pay for the damping its elbow singularity asks (see the doc comment)"]
fn seed_one_ur5_from_rest_is_passive() {
    let o = run_passive(&seed_one_program(&ur5()), "seed 1");
    assert!(
        o.rise <= o.tolerance,
        "rose {} J, tolerance {} J",
        o.rise,
        o.tolerance
    );
}

/// Seed 1's task (`seed_one_ur5_from_rest_is_passive`) on `spec`.
fn seed_one_program(spec: &RobotSpec) -> Program {
    let q0 = [1.6237, -2.4146, -0.3553, 2.8727, -0.7810, 0.0];
    pose_program(
        spec,
        3,
        &q0,
        &[0.0; 6],
        &[0.0; 3],
        [0.0, -0.4512, 0.0],
        (100.0, 9.9447, 1.0, 0.02),
        0.4,
    )
}

/// Seed 1's rise is the effort limits': the same task on the UR5 with every joint's
/// effort limit raised from 150 and 28 N·m to 1e6 N·m (the URDF otherwise
/// unchanged) saturates nowhere and stays within its tolerance, while on the real
/// UR5 it saturates and rises beyond it.
#[test]
fn seed_one_rises_only_where_the_ur5_saturates() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/robots/ur5.urdf"
    ))
    .unwrap();
    let unlimited = text
        .replace("effort=\"150.0\"", "effort=\"1e6\"")
        .replace("effort=\"28.0\"", "effort=\"1e6\"");
    assert_ne!(unlimited, text);
    let path = std::env::temp_dir().join(format!("imp-ur5-unlimited-{}.urdf", std::process::id()));
    std::fs::write(&path, unlimited).unwrap();
    let RobotSpec::Urdf {
        name,
        tip,
        base,
        gravity,
        ..
    } = ur5()
    else {
        unreachable!()
    };
    let spec = RobotSpec::Urdf {
        name,
        path: path.to_string_lossy().into_owned(),
        tip,
        base,
        gravity,
    };
    let limited = run(&seed_one_program(&ur5()), &RunOptions::default()).unwrap();
    let free = run(&seed_one_program(&spec), &RunOptions::default());
    std::fs::remove_file(&path).ok();
    let free = free.unwrap();
    let (l, f) = (&limited.summary.phases[0], &free.summary.phases[0]);
    eprintln!(
        "limited: rise {:.3e} J, tolerance {:.3e} J, {} saturated ticks; unlimited: rise {:.3e} J, tolerance {:.3e} J, {} saturated ticks",
        l.energy_rise,
        l.energy_tolerance,
        l.saturated_ticks,
        f.energy_rise,
        f.energy_tolerance,
        f.saturated_ticks
    );
    assert!(l.saturated_ticks > 0 && l.energy_rise > l.energy_tolerance);
    assert!(f.saturated_ticks == 0 && f.energy_rise <= f.energy_tolerance);
}

/// The saturated torque of every joint (`Saturation` of `controller::saturate`), with
/// the power taken at `rate`.
fn saturated(command: &[f64], effort: &[f64], rate: &[f64]) -> (Vec<f64>, bool) {
    let s = Saturation::new(command, effort, rate);
    let torque = (0..command.len())
        .map(|i| s.torque(command[i], effort[i], rate[i]))
        .collect();
    (torque, s.reachable())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// One joint under a damper `τ = −b q̇` beyond its limit `l`: the closed form is the
/// clamp, `τ = −sign(q̇) min(b |q̇|, l)`, whose power `−min(b q̇², l |q̇|)` is never
/// positive (one joint has no other to trade power with); beyond the limit no torque
/// in the box is as passive as the command (`reachable` false), and the clamp is the
/// box's least power.
#[test]
fn a_single_joint_damper_beyond_its_limit_never_supplies_power() {
    for b in [0.5, 5.0, 50.0] {
        for l in [0.1, 1.0, 10.0] {
            for k in -20..=20 {
                let qd = 0.37 * f64::from(k);
                let (t, reachable) = saturated(&[-b * qd], &[l], &[qd]);
                assert_eq!(reachable, b * qd.abs() <= l, "b {b}, l {l}, q̇ {qd}");
                let power = qd * t[0];
                let closed = -(b * qd * qd).min(l * qd.abs());
                assert!(power <= 0.0, "b {b}, l {l}, q̇ {qd}: {power} W");
                assert!((power - closed).abs() <= 1e-12 * closed.abs().max(1.0));
                assert!(t[0].abs() <= l);
            }
        }
    }
}

/// The 2-link arm of the paper (`two_link`, no gravity) under the held joint damper
/// `τ = −D q̇` with `D = [[2, 1.9], [1.9, 2]]` N·m·s/rad (positive definite, not
/// diagonal), its effort limited to 0.1 and 10 N·m, started at q̇ = (1, −0.5) rad/s,
/// judged by the plant's own energy balance: its kinetic energy ½ q̇ᵀ I q̇ (the robot
/// crate's `kinetic_energy`; no gravity, no friction), integrated by RK4 under the
/// held torque at 0.1 ms. Its rate at a sample is the torque's power `q̇ᵀ τ`; over a
/// held period it changes by the torque's work `τᵀ Δq`, which differs from
/// `dt q̇ᵀ τ` by the hold's own exchange (what the velocity changes within the
/// period), summed where positive. Clamped joint by joint the command supplies
/// energy (+0.35 W at the start) and the arm's energy rises well beyond the hold's
/// exchange; saturated by `controller::saturate` (the power taken at q̇, the physical
/// power of this command, which has nothing to compensate) the power at every sample
/// is negative and the energy rises by no more than the hold's exchange.
#[test]
fn a_two_link_arm_under_a_coupled_damper_gains_energy_clipped_and_none_saturated() {
    let spec = two_link([0.0; 3]);
    let arm = build_arm(&spec, Scaling::default(), 0.0, None).unwrap();
    let chain = &arm.chain;
    let mut ws = Workspace::new(chain);
    let d = [[2.0, 1.9], [1.9, 2.0]];
    let effort = [0.1, 10.0];
    let dt = 1e-4;
    // (largest rise of the kinetic energy, largest power at a sample, the hold's
    // summed exchange), J, W, J.
    let run = |passive: bool, ws: &mut Workspace| -> (f64, f64, f64) {
        let (mut q, mut qd) = (vec![0.3, 0.8], vec![1.0, -0.5]);
        let mut lowest = robot::kinetic_energy(chain, ws, &q, &qd).unwrap();
        let (mut rise, mut peak_power, mut hold) = (0.0f64, f64::NEG_INFINITY, 0.0);
        for _ in 0..2000 {
            let command = [
                -(d[0][0] * qd[0] + d[0][1] * qd[1]),
                -(d[1][0] * qd[0] + d[1][1] * qd[1]),
            ];
            let tau: Vec<f64> = if passive {
                saturated(&command, &effort, &qd).0
            } else {
                (0..2)
                    .map(|i| command[i].clamp(-effort[i], effort[i]))
                    .collect()
            };
            for i in 0..2 {
                assert!(tau[i].abs() <= effort[i]);
            }
            peak_power = peak_power.max(dot(&qd, &tau));
            // RK4 of (q, q̇) under the held τ.
            let f = |ws: &mut Workspace, q: &[f64], qd: &[f64]| -> Vec<f64> {
                robot::forward_dynamics(chain, ws, q, qd, &tau)
                    .unwrap()
                    .as_slice()
                    .to_vec()
            };
            let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
                x.iter().zip(k).map(|(a, b)| a + h * b).collect()
            };
            let a1 = f(ws, &q, &qd);
            let (q2, v2) = (add(&q, &qd, dt / 2.0), add(&qd, &a1, dt / 2.0));
            let a2 = f(ws, &q2, &v2);
            let (q3, v3) = (add(&q, &v2, dt / 2.0), add(&qd, &a2, dt / 2.0));
            let a3 = f(ws, &q3, &v3);
            let (q4, v4) = (add(&q, &v3, dt), add(&qd, &a3, dt));
            let a4 = f(ws, &q4, &v4);
            let mut step = [0.0; 2];
            for i in 0..2 {
                step[i] = dt / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                q[i] += step[i];
            }
            hold += (dot(&tau, &step) - dt * dot(&qd, &tau)).max(0.0);
            for i in 0..2 {
                qd[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
            }
            let e = robot::kinetic_energy(chain, ws, &q, &qd).unwrap();
            lowest = lowest.min(e);
            rise = rise.max(e - lowest);
        }
        (rise, peak_power, hold)
    };
    let clipped = run(false, &mut ws);
    let passive = run(true, &mut ws);
    eprintln!("(rise J, peak power W, hold J): clipped {clipped:?}; saturated {passive:?}");
    assert!(clipped.1 > 0.3, "the clamp supplies power");
    assert!(
        clipped.0 > 10.0 * clipped.2 + 1e-4,
        "the clamp's energy rises"
    );
    assert!(passive.1 < 0.0, "a sample supplied {} W", passive.1);
    assert!(passive.0 <= passive.2 + 1e-12, "rose {} J", passive.0);
    // Measured: clamped 7.5e-3 J, saturated 4.1e-6 J (the hold's exchange is larger
    // there, 2.5e-2 J: the projection brakes joint 2 at up to its 10 N·m, and the held
    // brake overshoots within periods where q̇₂ is small).
    assert!(passive.0 < 1e-2 * clipped.0);
}

/// The loop's storage, not only the arm's: on the square 2-link arm and the redundant
/// 3-link arm (no gravity), a valley and a damper with a commanded mass of 2 kg (not
/// the arm's own inertia, so the loop's B is not I), at states near and away from
/// their singular configurations (the regulariser or the damping shift on at two),
/// the controller's saturated torque changes the rate of the loop's kinetic storage T
/// (the report's `½ vᵀ M v` plus `joint_kinetic_energy`, quadratic in q̇ at fixed q)
/// by `∂T/∂q̇ · I⁻¹ Δ ≤ 0`, `Δ = τ_sat − τ_cmd`, measured by central differences of
/// T along `I⁻¹ Δ` (the robot crate's `solve_mass_matrix`), with τ_cmd from the same
/// controller without effort limits. Clamped joint by joint, two of the same states
/// raise it (by 24 and 114 W; measured, where the saturated torque's is −1e-13 W).
#[test]
fn the_saturated_torque_never_raises_the_loops_storage_faster_than_the_command() {
    let (mut clipped_raised, mut judged, mut regularised_states) = (0, 0, 0);
    for (spec, states) in [
        (
            two_link([0.0; 3]),
            vec![
                (vec![0.3, 0.8], vec![1.0, -0.5]),
                (vec![0.3, 0.05], vec![-0.7, 2.0]),
                (vec![-0.4, 1.9], vec![2.5, 1.0]),
            ],
        ),
        (
            three_link(),
            vec![
                (vec![0.3, 0.8, -0.6], vec![1.0, -0.5, 0.8]),
                (vec![0.3, 0.02, 0.03], vec![-0.7, 2.0, -1.5]),
                (vec![-0.4, 1.9, -2.2], vec![2.5, 1.0, -2.0]),
            ],
        ),
    ] {
        let arm = build_arm(&spec, Scaling::default(), 0.0, None).unwrap();
        let n = arm.chain.n_joints();
        let primitives = vec![
            valley("goal", &[0.2, 0.7], 400.0, 0.0),
            damper("air", 2, 30.0),
        ];
        let fields = FieldSet::new(&phase("p", primitives), &[], &arm.limits).unwrap();
        let make = |effort: Vec<f64>| {
            Controller::new(arm.chain.clone(), 2, arm.base, effort, &[2.0, 2.0], false).unwrap()
        };
        let mut free = make(vec![f64::INFINITY; n]);
        let tick = |c: &mut Controller, q: &[f64], qd: &[f64]| -> (Vec<f64>, f64, f64) {
            let input = ControlInput {
                q,
                qd,
                interface_force: nalgebra::Vector3::zeros(),
                phase_time: 0.0,
                invaders: &[],
            };
            let r = *c.tick(&fields, &input).unwrap();
            assert!(r.fault.is_none());
            let t = 0.5 * 2.0 * r.v.norm_squared() + r.joint_kinetic_energy;
            let saturated = if r.saturated { 1.0 } else { 0.0 };
            (
                c.torque().to_vec(),
                t,
                r.added_inertia.max(r.damping_shift) + saturated,
            )
        };
        for (q, qd) in &states {
            let (command, _, regularised) = tick(&mut free, q, qd);
            regularised_states += usize::from(regularised > 0.0);
            // Limits a third of some joints' commanded torque, above the others'.
            let effort: Vec<f64> = command
                .iter()
                .enumerate()
                .map(|(i, t)| t.abs() * if i % 2 == 0 { 0.3 } else { 1.5 } + 1e-3)
                .collect();
            let mut limited = make(effort.clone());
            let (applied, _, saturated) = tick(&mut limited, q, qd);
            assert!(saturated >= 1.0);
            let clamp: Vec<f64> = (0..n)
                .map(|i| command[i].clamp(-effort[i], effort[i]))
                .collect();
            let mut ws = Workspace::new(&arm.chain);
            // The rate of T along the plant's q̈ change I⁻¹ Δ, by central differences.
            let mut rate = |torque: &[f64]| -> f64 {
                let mut u: Vec<f64> = (0..n).map(|i| torque[i] - command[i]).collect();
                robot::solve_mass_matrix(&arm.chain, &mut ws, q, &mut u).unwrap();
                let h = 1e-4;
                let at =
                    |sign: f64| -> Vec<f64> { (0..n).map(|i| qd[i] + sign * h * u[i]).collect() };
                (tick(&mut free, q, &at(1.0)).1 - tick(&mut free, q, &at(-1.0)).1) / (2.0 * h)
            };
            let (ours, theirs) = (rate(&applied), rate(&clamp));
            let inside = (0..n).any(|i| applied[i].abs() < effort[i] * (1.0 - 1e-9));
            eprintln!(
                "{q:?} {qd:?}: saturated {ours:.3e} W, clamped {theirs:.3e} W, a joint inside: {inside}"
            );
            if inside {
                // Reachable (module documentation of `controller::saturate`).
                judged += 1;
                assert!(
                    ours <= 1e-6 * (1.0 + theirs.abs()),
                    "{ours} W at {q:?}, {qd:?}"
                );
            }
            if theirs > 1e-6 {
                clipped_raised += 1;
            }
        }
    }
    eprintln!("the regulariser or the damping shift on at {regularised_states} states");
    assert!(regularised_states >= 1);
    assert!(
        judged >= 3 && clipped_raised >= 1,
        "judged {judged}, clamped raised {clipped_raised}"
    );
}

/// Random commands, joint velocities and limits (some joints without one): the
/// saturated torque lies in the box; its power is at most the command's, or, where no
/// torque in the box is as passive (`reachable` false), it is the box's least power
/// `−Σ |w_i| l_i`; and where the clamp is already as passive as the command, the
/// torque is the clamp (the stage changes nothing there).
mod random {
    use super::*;
    use proptest::prelude::*;

    fn limit() -> impl Strategy<Value = f64> {
        prop_oneof![9 => 0.01..500.0f64, 1 => Just(f64::INFINITY)]
    }

    proptest! {
        #[test]
        fn the_saturated_torque_is_in_the_box_and_no_more_active_than_the_command(
            rows in proptest::collection::vec((-1e3..1e3f64, -50.0..50.0f64, limit()), 1..=7)
        ) {
            let command: Vec<f64> = rows.iter().map(|r| r.0).collect();
            let rate: Vec<f64> = rows.iter().map(|r| r.1).collect();
            let effort: Vec<f64> = rows.iter().map(|r| r.2).collect();
            let (t, reachable) = saturated(&command, &effort, &rate);
            let scale: f64 = rate.iter().zip(&command).map(|(a, b)| (a * b).abs()).sum::<f64>()
                + rate.iter().zip(&effort).filter(|(_, l)| l.is_finite()).map(|(a, l)| (a * l).abs()).sum::<f64>()
                + 1.0;
            for i in 0..t.len() {
                prop_assert!(t[i].is_finite() && t[i].abs() <= effort[i], "joint {i}: {}", t[i]);
            }
            let bound = dot(&rate, &command);
            let power = dot(&rate, &t);
            if reachable {
                prop_assert!(power <= bound + 1e-12 * scale, "{power} W over {bound} W");
            } else {
                let least: f64 = rate.iter().zip(&effort).map(|(a, l)| -(a.abs()) * l).sum();
                prop_assert!(least > bound);
                prop_assert!((power - least).abs() <= 1e-12 * scale);
            }
            let clamp: Vec<f64> = (0..t.len()).map(|i| command[i].clamp(-effort[i], effort[i])).collect();
            if dot(&rate, &clamp) <= bound {
                prop_assert_eq!(t, clamp);
            }
        }
    }
}
