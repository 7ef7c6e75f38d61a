//! Guards on the arm's links (issue 12 §4), against independent truth: the point
//! Jacobian of a link frame plus offset against finite differences of its forward
//! kinematics on every shipped URDF; the guards' joint torque against finite
//! differences of the summed hill potential over q; and energy that never rises
//! when hills push on guards, on square and redundant arms.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;

use imp_runtime::field::{FieldSet, FieldState, GuardPoint, guard_torque};
use imp_runtime::program::{Anchor, Field, Guard, Location, Shape};
use imp_runtime::robot::{Chain, PlanarLink, Workspace, body_point, body_point_jacobian};
use imp_runtime::sim::{RunOptions, run};
use nalgebra::{Matrix3xX, Point3, Vector3};

/// The shipped URDFs, each with a tip that makes a chain of it.
fn urdf_arms() -> Vec<(&'static str, &'static str, &'static str)> {
    let fixture = |name| -> &'static str {
        match name {
            "romeo" => include_str!("fixtures/urdf/romeo_laas_small.urdf"),
            "ur5" => include_str!("fixtures/urdf/ur5_robot.urdf"),
            "human" => include_str!("fixtures/urdf/human.urdf"),
            _ => include_str!("fixtures/urdf/double_pendulum.urdf"),
        }
    };
    vec![
        (
            "panda",
            include_str!("../../examples/robots/panda.urdf"),
            "panda_hand_tcp",
        ),
        (
            "panda_ros",
            include_str!("../../examples/robots/panda_ros.urdf"),
            "panda_hand_tcp",
        ),
        (
            "spherical",
            include_str!("../../examples/robots/spherical.urdf"),
            "tip",
        ),
        ("romeo", fixture("romeo"), "l_wrist"),
        ("ur5", fixture("ur5"), "tool0"),
        ("human", fixture("human"), "left_hand"),
        ("double_pendulum", fixture("double_pendulum"), "link2"),
    ]
}

/// A reproducible sequence of numbers in [-1, 1).
fn numbers(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[test]
fn the_point_jacobian_of_every_moving_link_is_the_derivative_of_its_position() {
    let mut checked = 0;
    for (robot, text, tip) in urdf_arms() {
        let (chain, links) = Chain::from_urdf_str_with_links(text, tip, None).unwrap();
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        let mut jacobian = Matrix3xX::zeros(n);
        let mut next = numbers(n as u64);
        for link in links.iter().filter(|l| l.body.is_some()) {
            let body = link.body.unwrap();
            for _ in 0..3 {
                let q: Vec<f64> = (0..n).map(|_| next()).collect();
                // A point of the link's frame, moved into the body's frame.
                let local = Vector3::new(next(), next(), next()) * 0.1;
                let offset = (link.pose * Point3::from(local)).coords;
                let x =
                    body_point_jacobian(&chain, &mut ws, &q, body, &offset, &mut jacobian).unwrap();
                let h = 1e-6;
                for i in 0..n {
                    let mut plus = q.clone();
                    let mut minus = q.clone();
                    plus[i] += h;
                    minus[i] -= h;
                    let derivative = (body_point(&chain, &mut ws, &plus, body, &offset).unwrap()
                        - body_point(&chain, &mut ws, &minus, body, &offset).unwrap())
                        / (2.0 * h);
                    let column = jacobian.column(i).into_owned();
                    assert!(
                        (column - derivative).norm() < 1e-7,
                        "{robot} link `{}` joint {i}: {column:?} vs {derivative:?}",
                        link.name
                    );
                    if i > body {
                        assert_eq!(column, Vector3::zeros(), "{robot} `{}`", link.name);
                    }
                }
                // The link frame of the tip itself is the tip pose of the chain.
                if link.name == tip {
                    let tip_pose =
                        imp_runtime::robot::forward_kinematics(&chain, &mut ws, &q).unwrap();
                    let expected = tip_pose * Point3::from(local);
                    assert!((x - expected.coords).norm() < 1e-12, "{robot}");
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "only {checked} points checked");
}

#[test]
fn a_link_of_the_urdf_sits_where_the_chain_puts_it() {
    // The Panda's link 4 is moved by joint 4; panda_link0 is the world; the hand is
    // welded to link 7 (the last body) by fixed joints.
    let text = include_str!("../../examples/robots/panda.urdf");
    let (chain, links) = Chain::from_urdf_str_with_links(text, "panda_hand_tcp", None).unwrap();
    let body = |name: &str| links.iter().find(|l| l.name == name).map(|l| l.body);
    assert_eq!(body("panda_link0"), Some(None));
    assert_eq!(body("panda_link4"), Some(Some(3)));
    assert_eq!(body("panda_hand"), Some(Some(chain.n_joints() - 1)));
    assert_eq!(body("panda_nowhere"), None);
    let tcp = links.iter().find(|l| l.name == "panda_hand_tcp").unwrap();
    assert!((tcp.pose.translation.vector - chain.tip().translation.vector).norm() < 1e-15);
}

/// A guard of a program.
fn guard(name: &str, body: usize, offset: [f64; 3], radius: f64) -> Guard {
    Guard {
        name: name.into(),
        link: format!("link {}", body + 1),
        body,
        offset,
        radius,
        location: Location::default(),
    }
}

/// Hills of every shape around `center` in `space` coordinates.
fn hills(center: &[f64]) -> Vec<imp_runtime::program::Primitive> {
    let at = |d: &[f64]| -> Vec<f64> { center.iter().zip(d).map(|(c, d)| c + d).collect() };
    let hill = |name: &str, shape: Shape, radius: f64, height: f64| {
        prim(
            name,
            Field::Hill {
                shape,
                radius,
                height,
            },
        )
    };
    vec![
        hill(
            "ball",
            Shape::Sphere {
                center: Anchor::Fixed(at(&[0.05, -0.05, 0.0])),
                core: 0.04,
            },
            0.1,
            0.6,
        ),
        hill(
            "dot",
            Shape::Point {
                center: Anchor::Fixed(at(&[-0.1, 0.05, 0.02])),
            },
            0.12,
            0.4,
        ),
        hill(
            "crate",
            Shape::Box {
                center: at(&[0.0, 0.12, 0.0]),
                size: center.iter().map(|_| 0.08).collect(),
            },
            0.06,
            0.5,
        ),
        hill(
            "rail",
            Shape::Segment {
                from: at(&[-0.2, -0.1, 0.0]),
                to: at(&[0.2, -0.08, 0.0]),
            },
            0.05,
            0.3,
        ),
    ]
}

#[test]
fn the_guards_torque_is_minus_the_gradient_of_their_potential_over_q() {
    let panda = Chain::from_urdf_str(
        include_str!("../../examples/robots/panda.urdf"),
        "panda_hand_tcp",
        None,
    )
    .unwrap();
    let planar = Chain::planar(
        &[
            PlanarLink::uniform(0.2, 1.0),
            PlanarLink::uniform(0.4, 2.0),
            PlanarLink::uniform(0.6, 3.0),
        ],
        Vector3::zeros(),
    )
    .unwrap();
    let cases = [
        (
            "planar3",
            planar,
            vec![0.3, 0.35, 0.0],
            vec![
                guard("shoulder", 0, [0.2, 0.0, 0.0], 0.03),
                guard("elbow", 1, [0.4, 0.0, 0.0], 0.05),
                guard("mid", 2, [0.3, 0.02, 0.0], 0.0),
            ],
        ),
        (
            "panda",
            panda,
            vec![0.2, 0.1, 0.55],
            vec![
                guard("elbow", 3, [0.0, 0.0, 0.05], 0.06),
                guard("wrist", 5, [0.05, 0.0, 0.0], 0.05),
                guard("forearm", 4, [0.0, 0.05, -0.1], 0.0),
            ],
        ),
    ];
    for (robot, chain, center, guards) in cases {
        let space = if robot == "panda" { 3 } else { 2 };
        let fields = FieldSet::new(&phase("p", hills(&center[..space])), &[], &[]).unwrap();
        let guards: Vec<GuardPoint> = guards.iter().map(GuardPoint::new).collect();
        let n = chain.n_joints();
        let mut ws = Workspace::new(&chain);
        let base = Vector3::new(0.01, -0.02, 0.0);
        let state = FieldState {
            phase_time: 0.0,
            x: Vector3::zeros(),
            v: Vector3::zeros(),
            invaders: &[],
        };
        let mut centres = vec![Vector3::zeros(); guards.len()];
        let mut potential = |q: &[f64], torque: &mut [f64], centres: &mut [Vector3<f64>]| {
            guard_torque(
                &guards, &fields, &chain, &mut ws, q, &base, &state, centres, torque,
            )
            .unwrap()
        };
        let mut next = numbers(7);
        let mut pushed = 0;
        let mut scratch = vec![0.0; n];
        for _ in 0..400 {
            let q: Vec<f64> = (0..n).map(|_| 1.5 * next()).collect();
            let mut torque = vec![0.0; n];
            let u = potential(&q, &mut torque, &mut centres);
            if torque.iter().any(|t| *t != 0.0) {
                pushed += 1;
            }
            let h = 1e-6;
            for i in 0..n {
                let mut plus = q.clone();
                let mut minus = q.clone();
                plus[i] += h;
                minus[i] -= h;
                let up = potential(&plus, &mut scratch, &mut centres);
                let down = potential(&minus, &mut scratch, &mut centres);
                let derivative = (up - down) / (2.0 * h);
                // A guard whose centre crosses a box's inner medial plane or a
                // sphere's centre within ±h sees a kink of δ there: skip those.
                let kink =
                    (torque[i] + derivative).abs() > 1e-4 && (up + down - 2.0 * u).abs() > 1e-9;
                if !kink {
                    assert!(
                        (torque[i] + derivative).abs() < 1e-5 * (1.0 + torque[i].abs()),
                        "{robot} q {q:?} joint {i}: torque {} vs −∂U/∂q {}",
                        torque[i],
                        -derivative
                    );
                }
            }
        }
        assert!(
            pushed > 40,
            "{robot}: the hills pushed on a guard in only {pushed} states"
        );
    }
}

/// The two-link arm's post: in the elbow's way from the start to the target, far
/// from the end-point's path (centre, m; core and radius, m).
const POST: [f64; 2] = [0.50, 0.09];
const POST_CORE: f64 = 0.03;

/// A passive task with a sphere hill (a post) on a guard's way: for the two-link arm
/// the elbow swings through [`POST`] as the end-point moves to its target; for the
/// others the post starts overlapping the first guard's sphere, beside it.
fn guarded_program(robot: &str) -> imp_runtime::program::Program {
    let (spec, space, start, target, guards) = match robot {
        "two_link" => (
            two_link([0.0; 3]),
            2,
            vec![deg(20.0), deg(60.0)],
            vec![0.481, 0.423],
            vec![guard("elbow", 0, [0.5, 0.0, 0.0], 0.04)],
        ),
        "three_link" => (
            three_link(),
            2,
            vec![deg(20.0), deg(60.0), deg(40.0)],
            vec![0.3, 0.7],
            vec![
                guard("elbow", 1, [0.4, 0.0, 0.0], 0.05),
                guard("knee", 0, [0.2, 0.0, 0.0], 0.03),
            ],
        ),
        _ => (
            panda_robot(),
            3,
            vec![0.0, -0.5, 0.0, -2.1, 0.0, 1.7, 0.785],
            vec![0.45, 0.15, 0.35],
            vec![
                guard("elbow", 3, [0.0, 0.0, 0.05], 0.08),
                guard("wrist", 5, [0.0, 0.0, 0.0], 0.06),
            ],
        ),
    };
    let post: Vec<f64> = if robot == "two_link" {
        POST.to_vec()
    } else {
        // Beside the first guard at the start, overlapping its sphere by 1 cm.
        let text = if robot == "panda" {
            Some(include_str!("../../examples/robots/panda.urdf"))
        } else {
            None
        };
        let arm =
            imp_runtime::world::build_arm(&spec, imp_runtime::world::Scaling::default(), 0.0, text)
                .unwrap();
        let mut ws = Workspace::new(&arm.chain);
        let g = &guards[0];
        let centre = arm.base
            + body_point(
                &arm.chain,
                &mut ws,
                &start,
                g.body,
                &Vector3::from(g.offset),
            )
            .unwrap();
        let apart = POST_CORE + g.radius - 0.01;
        let side = if space == 2 {
            Vector3::new(apart, 0.0, 0.0)
        } else {
            Vector3::new(0.0, 0.0, apart)
        };
        (centre + side).iter().take(space).copied().collect()
    };
    let b = if space == 2 { 30.0 } else { 60.0 };
    // The valley's pull is bounded (5 N) below the post's push on a guard (28 N at its
    // surface), so a guard can hold the arm off the post.
    let primitives = vec![
        prim(
            "goal",
            Field::Valley {
                target: imp_runtime::program::Target::Fixed(target),
                stiffness: diag(&vec![150.0; space]),
                damping: None,
                bound: Some(5.0),
            },
        ),
        damper("air", space, b),
        sphere_hill("post", Anchor::Fixed(post), POST_CORE, 0.1, 3.0),
    ];
    let mut p = program(
        spec,
        space,
        2.0,
        vec![phase("p", primitives)],
        world(&start, 3.0),
    );
    p.guards = guards;
    p
}

#[test]
fn energy_never_rises_when_hills_push_on_guards() {
    // The square two-link arm, and the redundant three-link arm and Panda, whose
    // guards' torque acts whole (end-point share and null space).
    for robot in ["two_link", "three_link", "panda"] {
        let program = guarded_program(robot);
        let with = run(&program, &RunOptions::default()).unwrap().summary;
        let mut without = program.clone();
        without.guards.clear();
        let free = run(&without, &RunOptions::default()).unwrap().summary;
        let phase = &with.phases[0];
        assert_eq!(phase.energy_never_rose, Some(true), "{robot}: {phase:?}");
        // The guards were pushed on (they came within a hill's reach), and each is
        // reported.
        assert_eq!(phase.guards.len(), program.guards.len(), "{robot}");
        let closest = phase
            .guards
            .iter()
            .map(|g| g.min_clearance)
            .fold(f64::INFINITY, f64::min);
        assert!(closest < 0.05, "{robot}: closest guard {closest}");
        // The guards changed the motion: without them the arm ends elsewhere.
        assert!(
            free.phases[0].energy_peak != phase.energy_peak
                || free.phases[0].valleys[0].final_error != phase.valleys[0].final_error,
            "{robot}: the guards changed nothing"
        );
        assert!(free.phases[0].guards.is_empty());
    }
}

#[test]
fn a_guard_keeps_the_elbow_off_a_hill_the_end_point_never_meets() {
    // The two-link arm swings its elbow through the post; the end-point's path stays
    // clear of it. With the guard the post holds the elbow's sphere off its core
    // (the bounded valley cannot push it through); without, the elbow sweeps through.
    let program = guarded_program("two_link");
    let mut without = program.clone();
    without.guards.clear();
    let trace = |p: &imp_runtime::program::Program| {
        let options = RunOptions {
            trace: true,
            ..RunOptions::default()
        };
        run(p, &options).unwrap()
    };
    let elbow_clearance = |result: &imp_runtime::sim::RunResult| {
        let trace = result.trace.as_ref().unwrap();
        let q1: Vec<f64> = trace.column("q1").unwrap().collect();
        q1.iter()
            .map(|a| {
                let elbow = Vector3::new(0.5 * a.cos(), 0.5 * a.sin(), 0.0);
                (elbow - Vector3::new(POST[0], POST[1], 0.0)).norm() - POST_CORE - 0.04
            })
            .fold(f64::INFINITY, f64::min)
    };
    let guarded = trace(&program);
    let free = trace(&without);
    let with = elbow_clearance(&guarded);
    let bare = elbow_clearance(&free);
    assert!(
        bare < 0.0,
        "the unguarded elbow should hit the post: {bare}"
    );
    assert!(with > 0.0, "guarded {with}, unguarded {bare}");
    let reported = guarded.summary.phases[0].guards[0].min_clearance;
    assert!(
        (reported - with).abs() < 2e-3,
        "reported {reported}, traced {with}"
    );
}
