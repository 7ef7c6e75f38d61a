//! Torque saturation keeps a passive command passive (issue 11, blocker 2;
//! `controller::saturate`): the runs of a passive task whose torque the effort limits
//! clip, judged by the energy balance the simulator's plant integrates.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Field, Inertia, Program, RobotSpec};
use imp_runtime::robot::{self, Workspace};
use imp_runtime::sim::{RunOptions, run};
use imp_runtime::world::{Scaling, build_arm};

/// The UR5 of `examples/robots/ur5.urdf`, tip `tool0`, gravity on.
fn ur5() -> RobotSpec {
    RobotSpec::Urdf {
        name: "ur5".into(),
        path: concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/robots/ur5.urdf").into(),
        tip: "tool0".into(),
        base: None,
        gravity: [0.0, 0.0, -9.81],
    }
}

/// The commanded inertia of `run_singular_pose.rs`'s sweep: m = 3 kg, I = 0.05 kg·m².
const MASS: f64 = 3.0;
const INERTIA: f64 = 0.05;

/// `run_singular_pose.rs`'s passive pose task for a URDF arm in 3-D, held at the
/// end-point's position at `q0` and at its orientation turned by `turn` (rad, a
/// scaled axis, world frame): a position valley `k` N/m and an orientation valley
/// `k_r` N·m/rad, both undamped, a damper `b` N·s/m and a rotational damper
/// `b_r` N·m·s/rad, started at `qd0`, for `duration` s.
fn pose_program(
    spec: &RobotSpec,
    q0: &[f64],
    qd0: &[f64],
    turn: [f64; 3],
    (k, k_r, b, b_r): (f64, f64, f64, f64),
    duration: f64,
) -> Program {
    let RobotSpec::Urdf { path, .. } = spec else {
        panic!("a URDF arm")
    };
    let text = std::fs::read_to_string(path).unwrap();
    let arm = build_arm(spec, Scaling::default(), 0.0, Some(&text)).unwrap();
    let mut ws = Workspace::new(&arm.chain);
    robot::jacobian(&arm.chain, &mut ws, q0).unwrap();
    let tip = ws.tip_position() + arm.base;
    let goal = nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::from(turn))
        * ws.tip_orientation().quaternion;
    let mut w = world(q0, duration);
    w.start_qd = qd0.to_vec();
    let mut p = program(
        spec.clone(),
        3,
        MASS,
        vec![phase(
            "sweep",
            vec![
                valley("goal", &[tip[0], tip[1], tip[2]], k, 0.0),
                damper("air", 3, b),
                prim(
                    "hand",
                    Field::Orientation {
                        target: vec![goal.w, goal.i, goal.j, goal.k],
                        stiffness: diag(&[k_r; 3]),
                        damping: None,
                        schedule: None,
                    },
                ),
                prim(
                    "spin",
                    Field::RotationalDamper {
                        damping: diag(&[b_r; 3]),
                    },
                ),
            ],
        )],
        w,
    );
    p.endpoint.inertia = Some(Inertia::Isotropic(INERTIA));
    p
}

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
/// Eq. (12) demands more torque than the arm has: the fix is a bound on the commanded
/// angular acceleration against the effort limits, or a saturation that keeps the
/// damping's sign (not made here).
#[test]
#[ignore = "open: the UR5 saturates through its elbow singularity (see the doc comment)"]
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
        &q0,
        &[0.0; 6],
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
