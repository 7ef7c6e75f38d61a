//! The world preflight: starts inside a wall or a hill, impossible model errors and
//! walls too stiff for the plant's sub-steps are refused before anything moves.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Anchor, ContactGains, Program, Wall};
use imp_runtime::sim::{RunOptions, RuntimeError, run};
use miette::Diagnostic;

fn base() -> (Program, [f64; 2]) {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let p = program(
        two_link([0.0; 3]),
        2,
        2.0,
        vec![phase("hold", vec![valley("goal", &x0, 400.0, 40.0)])],
        world(&q0, 0.1),
    );
    (p, x0)
}

fn code(p: &Program) -> String {
    match run(p, &RunOptions::default()) {
        Ok(_) => "ok".to_string(),
        Err(e) => e.code().map(|c| c.to_string()).unwrap_or_default(),
    }
}

fn wall(through: [f64; 2], stiffness: f64) -> Wall {
    Wall {
        name: "floor".into(),
        normal: vec![0.0, 1.0],
        through: through.to_vec(),
        gains: ContactGains {
            stiffness,
            damping: 0.0,
            friction: 0.0,
            viscous: 0.0,
        },
    }
}

#[test]
fn a_start_inside_a_wall_is_e1013_and_outside_it_runs() {
    let (mut p, x0) = base();
    // The floor's surface 150 mm above the end-point: it starts 150 mm deep.
    p.world.walls = vec![wall([0.0, x0[1] + 0.15], 5e4)];
    assert_eq!(code(&p), "E1013");
    let err = run(&p, &RunOptions::default()).unwrap_err();
    assert!(
        matches!(err, RuntimeError::StartInsideWall { depth_mm, .. } if (depth_mm - 150.0).abs() < 1e-9)
    );
    p.world.walls = vec![wall([0.0, x0[1] - 0.15], 5e4)];
    assert_eq!(code(&p), "ok");
}

#[test]
fn a_start_inside_a_hill_is_e1014() {
    let (mut p, x0) = base();
    p.phases[0].primitives.push(sphere_hill(
        "rock",
        Anchor::Fixed(x0.to_vec()),
        0.02,
        0.1,
        0.5,
    ));
    assert_eq!(code(&p), "E1014");
}

#[test]
fn model_errors_outside_minus_100_percent_to_infinity_are_e1015() {
    for (mass, length) in [
        (-1.0, 0.0),
        (-1.5, 0.0),
        (f64::NAN, 0.0),
        (0.0, f64::INFINITY),
    ] {
        let (mut p, _) = base();
        p.world.model_error.mass = mass;
        p.world.model_error.length = length;
        assert_eq!(code(&p), "E1015", "mass {mass}, length {length}");
    }
    let (mut p, _) = base();
    p.world.model_error.mass = -0.99;
    assert_eq!(code(&p), "ok");
}

#[test]
fn a_wall_too_stiff_for_the_substeps_is_e1016() {
    let (mut p, x0) = base();
    // 1 GN/m against a ~1 kg apparent end-point: ω ≈ 4.5e4 rad/s, ω dt = 45, far
    // beyond 64 sub-steps of ω h ≤ 0.1.
    p.world.walls = vec![wall([0.0, x0[1] - 0.1], 1e9)];
    assert_eq!(code(&p), "E1016");
    p.world.walls = vec![wall([0.0, x0[1] - 0.1], 5e4)];
    assert_eq!(code(&p), "ok");
}
