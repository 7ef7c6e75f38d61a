//! Shared builders for the run tests: programs written in Rust, SI throughout.
#![allow(dead_code)]

use imp_runtime::program::*;
use imp_runtime::robot::{self, Workspace};
use imp_runtime::world::{Scaling, build_arm};

/// A planar arm of uniform rods (length m, mass kg), effort unlimited.
pub fn planar_robot(links: &[(f64, f64)], gravity: [f64; 3]) -> RobotSpec {
    RobotSpec::Planar {
        name: "arm".into(),
        links: links
            .iter()
            .enumerate()
            .map(|(i, &(length, mass))| PlanarLinkSpec {
                name: format!("l{}", i + 1),
                length,
                mass,
                com: None,
                inertia: None,
                friction: 0.0,
                effort: f64::INFINITY,
                range: None,
            })
            .collect(),
        gravity,
        base: [0.0; 3],
    }
}

/// The paper's two-link arm as in the examples: 0.5 m / 2 kg and 0.4 m / 1.5 kg.
pub fn two_link(gravity: [f64; 3]) -> RobotSpec {
    planar_robot(&[(0.5, 2.0), (0.4, 1.5)], gravity)
}

/// The redundant three-link arm with links 1:2:3.
pub fn three_link() -> RobotSpec {
    planar_robot(&[(0.2, 1.0), (0.4, 2.0), (0.6, 3.0)], [0.0; 3])
}

/// The spherical-coordinate arm of the paper (base yaw, shoulder pitch, prismatic
/// reach of 0.3 m to 1 m) on a 0.5 m column.
pub fn spherical() -> RobotSpec {
    spherical_similar(1.0)
}

/// [`spherical`] geometrically similar at `size` times its size: lengths and the reach's
/// travel × size, masses × size, the column's inertia (kg·m²) × size³. (A model
/// error's `Scaling` scales the column's declared inertia with the mass only, and not
/// the travel, so it does not give the similar arm.)
pub fn spherical_similar(size: f64) -> RobotSpec {
    RobotSpec::Spherical {
        name: "boom".into(),
        height: 0.5 * size,
        travel: (0.3 * size, 1.0 * size),
        column_mass: 8.0 * size,
        column_inertia: 0.2 * size.powi(3),
        boom_mass: 4.0 * size,
        boom_length: 1.0 * size,
        boom_inertia: None,
        friction: [0.1, 0.1, 1.0],
        effort: [f64::INFINITY; 3],
        gravity: [0.0, 0.0, -9.81],
        base: [0.0; 3],
    }
}

pub fn world(start_q: &[f64], duration: f64) -> World {
    World {
        start_q: start_q.to_vec(),
        start_qd: vec![0.0; start_q.len()],
        walls: vec![],
        surfaces: vec![],
        workpiece: None,
        noise: None,
        invaders: vec![],
        model_error: ModelError::default(),
        force_sensing: false,
        duration,
        dt: 0.001,
    }
}

pub fn prim(name: &str, field: Field) -> Primitive {
    Primitive {
        name: name.into(),
        field,
        location: Location::default(),
    }
}

pub fn diag(values: &[f64]) -> Matrix {
    (0..values.len())
        .map(|i| {
            (0..values.len())
                .map(|j| if i == j { values[i] } else { 0.0 })
                .collect()
        })
        .collect()
}

/// A linear valley with isotropic stiffness k (N/m) and damping b (N·s/m).
pub fn valley(name: &str, at: &[f64], k: f64, b: f64) -> Primitive {
    let n = at.len();
    prim(
        name,
        Field::Valley {
            target: Target::Fixed(at.to_vec()),
            stiffness: diag(&vec![k; n]),
            damping: (b > 0.0).then(|| diag(&vec![b; n])),
            bound: None,
        },
    )
}

pub fn damper(name: &str, n: usize, b: f64) -> Primitive {
    prim(
        name,
        Field::Damper {
            damping: diag(&vec![b; n]),
            reference: vec![0.0; n],
        },
    )
}

pub fn sphere_hill(name: &str, center: Anchor, core: f64, radius: f64, height: f64) -> Primitive {
    prim(
        name,
        Field::Hill {
            shape: Shape::Sphere { center, core },
            radius,
            height,
        },
    )
}

pub fn phase(name: &str, primitives: Vec<Primitive>) -> Phase {
    Phase::new(name, primitives)
}

/// A program with one phase per entry, end-point mass `mass` kg on every axis.
pub fn program(
    robot: RobotSpec,
    space: usize,
    mass: f64,
    phases: Vec<Phase>,
    world: World,
) -> Program {
    Program {
        version: VERSION,
        source: "test.imp".into(),
        task: "test".into(),
        space,
        robot,
        endpoint: Endpoint {
            mass: vec![mass; space],
            inertia: None,
        },
        phases,
        guards: Vec::new(),
        limits: Limits::default(),
        world,
        certificates: Certificates::default(),
        derivations: vec![],
        presses: vec![],
    }
}

/// End-point of a planar arm of `lengths` at joint angles `q` (rad), m.
pub fn planar_tip(lengths: &[f64], q: &[f64]) -> [f64; 2] {
    let (mut x, mut y, mut angle) = (0.0, 0.0, 0.0);
    for (l, qi) in lengths.iter().zip(q) {
        angle += qi;
        x += l * angle.cos();
        y += l * angle.sin();
    }
    [x, y]
}

pub fn deg(d: f64) -> f64 {
    d.to_radians()
}

/// The Franka Panda of `examples/robots/panda.urdf`, tip `panda_hand_tcp`.
pub fn panda_robot() -> RobotSpec {
    RobotSpec::Urdf {
        name: "panda".into(),
        path: concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/robots/panda.urdf").into(),
        tip: "panda_hand_tcp".into(),
        base: None,
        gravity: [0.0, 0.0, -9.81],
    }
}

fn bx(e: Expr) -> Box<Expr> {
    Box::new(e)
}

/// Ten primitives of every kind for a task in `space` coordinates around `center`:
/// valley, four hills (sphere, segment, box, half-space), damper, nonlinear damper,
/// user potential and, for an arm of `n_joints`, posture valley and joint barrier.
pub fn ten_primitives(center: &[f64], n_joints: usize, q_rest: &[f64]) -> Vec<Primitive> {
    let space = center.len();
    let offset = |d: &[f64]| -> Vec<f64> { center.iter().zip(d).map(|(c, d)| c + d).collect() };
    let vars = [Var::X, Var::Y, Var::Z];
    let vels = [Var::Vx, Var::Vy, Var::Vz];
    let target = offset(&[0.05, 0.03, -0.02]);
    // U = 20 Σ (xᵢ − tᵢ)⁴, F = −80 (xᵢ − tᵢ)³.
    let d = |i: usize| Expr::Sub(bx(Expr::Var(vars[i])), bx(Expr::Const(target[i])));
    let mut potential = Expr::Const(0.0);
    for i in 0..space {
        potential = Expr::Add(
            bx(potential),
            bx(Expr::Mul(
                bx(Expr::Const(20.0)),
                bx(Expr::Pow(bx(d(i)), 4.0)),
            )),
        );
    }
    let force = (0..space)
        .map(|i| Expr::Mul(bx(Expr::Const(-80.0)), bx(Expr::Pow(bx(d(i)), 3.0))))
        .collect();
    let drag = (0..space)
        .map(|i| {
            Expr::Mul(
                bx(Expr::Const(-2.0)),
                bx(Expr::Mul(
                    bx(Expr::Var(vels[i])),
                    bx(Expr::Call(Func::Abs, vec![Expr::Var(vels[i])])),
                )),
            )
        })
        .collect();
    let mut normal = vec![0.0; space];
    normal[space - 1] = 1.0;
    vec![
        valley("goal", &target, 400.0, 2.0 * (400.0f64 * 3.0).sqrt()),
        sphere_hill(
            "ball",
            Anchor::Fixed(offset(&[-0.1, 0.1, 0.05])),
            0.02,
            0.08,
            0.5,
        ),
        prim(
            "post",
            Field::Hill {
                shape: Shape::Segment {
                    from: offset(&[0.15, -0.1, -0.2]),
                    to: offset(&[0.15, -0.1, 0.2]),
                },
                radius: 0.06,
                height: 0.4,
            },
        ),
        prim(
            "crate",
            Field::Hill {
                shape: Shape::Box {
                    center: offset(&[-0.2, -0.15, -0.1]),
                    size: vec![0.1; space],
                },
                radius: 0.05,
                height: 0.3,
            },
        ),
        prim(
            "floor",
            Field::Hill {
                shape: Shape::HalfSpace {
                    normal,
                    through: offset(&[0.0, -0.25, -0.25]),
                },
                radius: 0.04,
                height: 0.5,
            },
        ),
        damper("air", space, 10.0),
        prim("drag", Field::NonlinearDamper { force: drag }),
        prim("bowl", Field::Potential { potential, force }),
        prim(
            "rest",
            Field::Posture {
                q: q_rest.to_vec(),
                stiffness: vec![2.0; n_joints],
                damping: vec![0.5; n_joints],
            },
        ),
        prim(
            "limits",
            Field::Barrier {
                joints: (0..n_joints).collect(),
                range: None,
                margin: 0.1,
                height: 0.2,
            },
        ),
    ]
}

/// The Panda holding a point over its base with the ten primitives, force sensing on.
pub fn panda_program() -> Program {
    let q0 = [0.0, -0.5, 0.0, -2.1, 0.0, 1.7, 0.785];
    let p = program(
        panda_robot(),
        3,
        3.0,
        vec![phase("reach", ten_primitives(&[0.45, 0.1, 0.4], 7, &q0))],
        world(&q0, 2.0),
    );
    Program {
        world: World {
            force_sensing: true,
            ..p.world.clone()
        },
        ..p
    }
}

/// [`panda_program`] with a 6-D task (issue 12): an orientation valley holding the hand
/// pointing down (30 N·m/rad, 2 N·m·s/rad about each axis) and the end-point inertia
/// I = 0.05 kg·m², so that eq. (12) runs with the 6 × 7 Jacobian and
/// M = diag(m, m, m, I, I, I).
pub fn panda_pose_program() -> Program {
    let mut p = panda_program();
    p.phases[0].primitives.push(prim(
        "hand",
        Field::Orientation {
            target: vec![0.0, 1.0, 0.0, 0.0],
            stiffness: diag(&[30.0; 3]),
            damping: Some(diag(&[2.0; 3])),
            schedule: None,
        },
    ));
    p.endpoint.inertia = Some(0.05.into());
    p
}

/// The 2-link arm with the ten primitives.
pub fn planar_ten_program() -> Program {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let mut primitives = ten_primitives(&x0, 2, &q0);
    // A planar arm has no joint limits: give the barrier its own range.
    if let Field::Barrier { range, .. } = &mut primitives[9].field {
        *range = Some((-3.0, 3.0));
    }
    program(
        two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        vec![phase("hold", primitives)],
        world(&q0, 10.0),
    )
}

/// What [`run_passive`] saw of a passive run: its energy rise and the verdict's
/// tolerance (J), and the ticks the passivity controller acted in.
#[derive(Clone, Copy, Debug)]
pub struct PassiveOutcome {
    pub rise: f64,
    pub tolerance: f64,
    pub passivity_ticks: u64,
}

/// `rise … J, tolerance … J, ratio …, N passivity ticks`, as the sweeps print it.
impl std::fmt::Display for PassiveOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "rise {:.3e} J, tolerance {:.3e} J, ratio {:.3}, {} passivity ticks",
            self.rise,
            self.tolerance,
            self.ratio(),
            self.passivity_ticks
        )
    }
}

impl PassiveOutcome {
    /// The rise over the tolerance (1 at the tolerance).
    pub fn ratio(&self) -> f64 {
        self.rise / self.tolerance.max(1e-300)
    }

    /// Asserts (by `label`) that the rise is within the run's tolerance; the ratio.
    pub fn assert_within_tolerance(&self, label: &str) -> f64 {
        let ratio = self.ratio();
        assert!(
            ratio <= 1.0,
            "{label}: energy rose {} J, {ratio:.2} times the tolerance {} J ({} ticks of the passivity controller)",
            self.rise,
            self.tolerance,
            self.passivity_ticks
        );
        ratio
    }
}

/// Runs the one-phase program `p` with its trace, asserting (by `label`) that it
/// runs, that every number of the trace is finite and that its phase is passive (no
/// active source): the run loop the singular sweeps share (`run_singular.rs`,
/// `run_singular_pose.rs`).
pub fn run_passive(p: &Program, label: &str) -> PassiveOutcome {
    use imp_runtime::sim::{RunOptions, run};
    let r = run(
        p,
        &RunOptions {
            trace: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{label}: {e}"));
    let trace = r.trace.unwrap();
    assert!(
        trace.data().iter().all(|v| v.is_finite()),
        "{label}: a number is not finite"
    );
    let phase = &r.summary.phases[0];
    assert!(phase.active_sources.is_empty(), "{label}: not passive");
    PassiveOutcome {
        rise: phase.energy_rise,
        tolerance: phase.energy_tolerance,
        passivity_ticks: phase.passivity_ticks,
    }
}

/// The UR5 of `examples/robots/ur5.urdf`, tip `tool0`, gravity on.
pub fn ur5() -> RobotSpec {
    RobotSpec::Urdf {
        name: "ur5".into(),
        path: concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/robots/ur5.urdf").into(),
        tip: "tool0".into(),
        base: None,
        gravity: [0.0, 0.0, -9.81],
    }
}

/// The URDF text of a spec, for `build_arm` (the simulator reads it itself).
pub fn urdf_text(spec: &RobotSpec) -> Option<String> {
    match spec {
        RobotSpec::Urdf { path, .. } => Some(std::fs::read_to_string(path).unwrap()),
        _ => None,
    }
}

/// The arm of `spec`.
pub fn arm_of(spec: &RobotSpec) -> imp_runtime::world::Arm {
    build_arm(spec, Scaling::default(), 0.0, urdf_text(spec).as_deref()).unwrap()
}

/// The commanded inertia of the pose tasks of `run_singular_pose.rs` and
/// `run_saturation.rs`: m = 3 kg, I = 0.05 kg·m² (as `ur5_carry.imp`).
pub const POSE_MASS: f64 = 3.0;
pub const POSE_INERTIA: f64 = 0.05;

/// A passive pose task (in `space` 2, the planar (x, y, φ), or 3) held at the end-point's pose at `q0` (position valley `k` N/m,
/// orientation valley `k_r` N·m/rad, both undamped; a damper `b` N·s/m and a
/// rotational damper `b_r` N·m·s/rad), the position target offset by `offset` m and
/// the orientation turned by `turn` (rad, a scaled axis, world frame; about z only in
/// the plane), started at `qd0`, for `duration` s.
#[allow(clippy::too_many_arguments)]
pub fn pose_program(
    spec: &RobotSpec,
    space: usize,
    q0: &[f64],
    qd0: &[f64],
    offset: &[f64],
    turn: [f64; 3],
    (k, k_r, b, b_r): (f64, f64, f64, f64),
    duration: f64,
) -> Program {
    let arm = arm_of(spec);
    let mut ws = Workspace::new(&arm.chain);
    robot::jacobian(&arm.chain, &mut ws, q0).unwrap();
    let tip = ws.tip_position() + arm.base;
    let start = ws.tip_orientation().quaternion;
    let target: Vec<f64> = (0..space).map(|i| tip[i] + offset[i]).collect();
    let turn = if space == 2 {
        nalgebra::Vector3::new(0.0, 0.0, turn[2])
    } else {
        nalgebra::Vector3::from(turn)
    };
    let goal = nalgebra::UnitQuaternion::from_scaled_axis(turn) * start;
    let goal = if space == 2 {
        // A planar target is a turn about z.
        let phi = 2.0 * goal.k.atan2(goal.w);
        vec![(phi / 2.0).cos(), 0.0, 0.0, (phi / 2.0).sin()]
    } else {
        vec![goal.w, goal.i, goal.j, goal.k]
    };
    let r = if space == 2 { 1 } else { 3 };
    let mut w = world(q0, duration);
    w.start_qd = qd0.to_vec();
    let mut p = program(
        spec.clone(),
        space,
        POSE_MASS,
        vec![phase(
            "sweep",
            vec![
                valley("goal", &target, k, 0.0),
                damper("air", space, b),
                prim(
                    "hand",
                    Field::Orientation {
                        target: goal,
                        stiffness: diag(&vec![k_r; r]),
                        damping: None,
                        schedule: None,
                    },
                ),
                prim(
                    "spin",
                    Field::RotationalDamper {
                        damping: diag(&vec![b_r; r]),
                    },
                ),
            ],
        )],
        w,
    );
    p.endpoint.inertia = Some(Inertia::Isotropic(POSE_INERTIA));
    p
}
