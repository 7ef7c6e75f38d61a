//! The rest point the compiler finds next to a hill agrees with the force
//! balance solved independently, from the hill's closed-form profile.

use imp_compiler::equilibrium::equilibria;
use imp_runtime::program::*;

fn phase(primitives: Vec<Field>) -> Phase {
    Phase::new(
        "p",
        primitives
            .into_iter()
            .enumerate()
            .map(|(i, field)| Primitive {
                name: format!("f{i}"),
                field,
                location: Location::default(),
            })
            .collect(),
    )
}

fn world() -> World {
    World {
        start_q: vec![],
        start_qd: vec![],
        walls: vec![],
        surfaces: vec![],
        workpiece: None,
        noise: None,
        invaders: vec![],
        model_error: ModelError::default(),
        force_sensing: false,
        duration: 1.0,
        dt: 1e-3,
    }
}

#[test]
fn a_hill_beside_a_valley_shifts_its_rest_point_as_the_force_balance_says() {
    let (k, x0, c, r, h) = (10_000.0, 0.5, 0.52, 0.05, 1.0);
    let p = phase(vec![
        Field::Valley {
            target: Target::Fixed(vec![x0, 0.3]),
            stiffness: vec![vec![k, 0.0], vec![0.0, k]],
            damping: None,
            bound: None,
        },
        Field::Hill {
            shape: Shape::Point {
                center: Anchor::Fixed(vec![c, 0.3]),
            },
            radius: r,
            height: h,
        },
    ]);
    let found = equilibria(&p, &world(), 2, &[0.1, 0.0], &[0.9, 0.6], 0.005).unwrap();
    let rest = &found.near_targets[0].2;

    // Along the line y = 0.3, with s = (c − x)/r and U_hill = h (1 − s²)²:
    // F(x) = −k (x − x0) − (4h/r) s (1 − s²) = 0, solved by bisection.
    let f = |x: f64| {
        let s = (c - x) / r;
        -k * (x - x0) - 4.0 * h / r * s * (1.0 - s * s)
    };
    let (mut lo, mut hi) = (x0 - 0.01, x0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let expected = 0.5 * (lo + hi);
    assert!(
        (rest[0] - expected).abs() < 1e-7,
        "rest {} vs balance {expected}",
        rest[0]
    );
    assert!((rest[1] - 0.3).abs() < 1e-9);
    assert!(found.traps.is_empty());
}

#[test]
fn a_lone_valley_rests_at_its_target_and_has_no_trap() {
    let p = phase(vec![Field::Valley {
        target: Target::Fixed(vec![0.4, 0.2]),
        stiffness: vec![vec![300.0, 50.0], vec![50.0, 200.0]],
        damping: None,
        bound: Some(2.0),
    }]);
    let found = equilibria(&p, &world(), 2, &[0.0, 0.0], &[0.8, 0.8], 0.005).unwrap();
    let rest = &found.near_targets[0].2;
    assert!((rest[0] - 0.4).abs() < 1e-9 && (rest[1] - 0.2).abs() < 1e-9);
    assert!(found.traps.is_empty(), "{:?}", found.traps);
}
