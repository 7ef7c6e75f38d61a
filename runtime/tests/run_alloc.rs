//! The tick allocates nothing: a counting global allocator, armed only on this test's
//! thread, sees no allocation over many simulated steps of programs that use every
//! field, walls, noise, a workpiece, invaders, phase changes and every kind of robot.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::*;
use imp_runtime::sim::{RunOptions, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn busy_planar() -> Program {
    let q0 = [deg(30.0), deg(80.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let mut w = world(&q0, 3.0);
    w.noise = Some(Noise {
        strength: 1e-3,
        seed: 3,
        torque: None,
    });
    w.force_sensing = true;
    w.workpiece = Some(Workpiece {
        name: "part".into(),
        mass: 0.3,
        at: None,
    });
    w.model_error = ModelError {
        mass: 0.1,
        length: 0.02,
        friction: 0.1,
    };
    w.walls.push(Wall {
        name: "floor".into(),
        normal: vec![0.0, 1.0],
        through: vec![0.0, x0[1] - 0.05],
        gains: ContactGains {
            stiffness: 2.0e4,
            damping: 20.0,
            friction: 0.3,
            viscous: 2.0,
        },
    });
    w.invaders.push(Invader {
        name: "ball".into(),
        motion: Motion {
            path: Path::Circle {
                center: vec![x0[0], x0[1]],
                radius: 0.15,
            },
            time: 2.0,
        },
        radius: 0.02,
    });
    let mut first = phase(
        "first",
        vec![
            prim(
                "moving",
                Field::Valley {
                    target: Target::Moving(Motion {
                        path: Path::Polyline {
                            points: vec![
                                x0.to_vec(),
                                vec![x0[0] + 0.05, x0[1]],
                                vec![x0[0] + 0.05, x0[1] - 0.1],
                            ],
                        },
                        time: 0.5,
                    }),
                    stiffness: diag(&[300.0, 300.0]),
                    damping: Some(diag(&[35.0, 35.0])),
                    bound: Some(8.0),
                },
            ),
            sphere_hill("keepout", Anchor::Invader("ball".into()), 0.02, 0.06, 0.3),
            prim(
                "push",
                Field::Bias {
                    force: vec![0.5, 0.0],
                },
            ),
            prim(
                "field",
                Field::ForceField {
                    force: vec![
                        Expr::Mul(Box::new(Expr::Const(-5.0)), Box::new(Expr::Var(Var::X))),
                        Expr::Const(0.0),
                    ],
                },
            ),
        ],
    );
    first.duration = Some(0.2);
    let mut second = phase(
        "second",
        vec![valley("press", &[x0[0], x0[1] - 0.1], 300.0, 35.0)],
    );
    second.until = Some(Condition::Or(
        Box::new(Condition::Compare {
            metric: Metric::Force,
            op: Comparison::Gt,
            value: 5.0,
        }),
        Box::new(Condition::And(
            Box::new(Condition::Reached {
                valley: None,
                within: 0.001,
                dwell: 0.0,
            }),
            Box::new(Condition::Compare {
                metric: Metric::Speed,
                op: Comparison::Lt,
                value: 0.01,
            }),
        )),
    ));
    let mut third = phase("third", vec![valley("back", &x0, 300.0, 35.0)]);
    third.duration = Some(0.3);
    let mut fourth = phase("fourth", planar_ten_program().phases[0].primitives.clone());
    fourth.duration = Some(1.0);
    program(
        two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        vec![first, second, third, fourth],
        w,
    )
}

/// A planar arm that grasps a workpiece where it starts and releases it later
/// (issue 13 §5): the payload changes allocate nothing either.
fn grasping() -> Program {
    let q0 = [deg(30.0), deg(80.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let mut w = world(&q0, 3.0);
    w.force_sensing = true;
    w.workpiece = Some(Workpiece {
        name: "part".into(),
        mass: 0.3,
        at: Some(x0.to_vec()),
    });
    let mut hold = phase("hold", vec![valley("here", &x0, 300.0, 35.0)]);
    hold.duration = Some(0.5);
    let mut take = phase(
        "take",
        vec![valley("up", &[x0[0], x0[1] + 0.05], 300.0, 35.0)],
    );
    take.duration = Some(1.0);
    take.grasp = Some("part".into());
    let mut put = phase("put", vec![valley("back", &x0, 300.0, 35.0)]);
    put.duration = Some(1.0);
    put.release = Some("part".into());
    program(
        two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        vec![hold, take, put],
        w,
    )
}

fn spherical() -> Program {
    let robot = RobotSpec::Spherical {
        name: "boom".into(),
        height: 0.5,
        travel: (0.3, 1.0),
        column_mass: 8.0,
        column_inertia: 0.2,
        boom_mass: 4.0,
        boom_length: 1.0,
        boom_inertia: None,
        friction: [0.1, 0.1, 1.0],
        effort: [50.0, 80.0, 200.0],
        gravity: [0.0, 0.0, -9.81],
        base: [0.0; 3],
    };
    let q0 = [0.0, deg(20.0), 0.5];
    program(
        robot,
        3,
        4.0,
        vec![phase(
            "place",
            vec![valley("drop", &[0.5, 0.3, 0.6], 400.0, 80.0)],
        )],
        world(&q0, 3.0),
    )
}

fn redundant() -> Program {
    let q0 = [deg(20.0), deg(30.0), deg(60.0)];
    let mut p = ten_primitives(&[0.6, 0.5], 3, &[deg(30.0), deg(40.0), deg(50.0)]);
    if let Field::Barrier { range, .. } = &mut p[9].field {
        *range = Some((-2.5, 2.5));
    }
    program(
        three_link(),
        2,
        3.0,
        vec![phase("reach", p)],
        world(&q0, 3.0),
    )
}

#[test]
fn the_tick_allocates_nothing() {
    // The counter works: an allocation while armed is seen.
    ARMED.with(|a| a.set(true));
    let probe: Vec<u8> = Vec::with_capacity(16);
    ARMED.with(|a| a.set(false));
    drop(probe);
    assert!(ALLOCATIONS.load(Ordering::Relaxed) >= 1);
    for (name, program) in [
        ("planar, every feature", busy_planar()),
        ("planar, ten primitives", planar_ten_program()),
        ("planar, grasp and release", grasping()),
        ("redundant", redundant()),
        ("spherical", spherical()),
        ("panda", panda_program()),
    ] {
        let mut sim = Simulation::new(
            &program,
            &RunOptions {
                trace: true,
                ..Default::default()
            },
        )
        .unwrap();
        ALLOCATIONS.store(0, Ordering::Relaxed);
        ARMED.with(|a| a.set(true));
        let mut steps = 0;
        let mut result = Ok(true);
        while steps < 2500 {
            result = sim.step();
            if !matches!(result, Ok(true)) {
                break;
            }
            steps += 1;
        }
        ARMED.with(|a| a.set(false));
        result.unwrap();
        let count = ALLOCATIONS.load(Ordering::Relaxed);
        let summary = sim.finish().summary;
        assert_eq!(count, 0, "{name}: {count} allocations in {steps} steps");
        assert!(steps > 1000, "{name}: only {steps} steps");
        if name == "planar, every feature" {
            assert_eq!(summary.phases.len(), 4, "{summary:#?}");
        }
        if name == "planar, grasp and release" {
            let kinds: Vec<_> = summary
                .phases
                .iter()
                .map(|p| {
                    p.payload
                        .as_ref()
                        .and_then(|p| p.change.as_ref())
                        .map(|c| c.kind.as_str())
                })
                .collect();
            assert_eq!(
                kinds,
                [None, Some("grasp"), Some("release")],
                "{summary:#?}"
            );
        }
    }
}
