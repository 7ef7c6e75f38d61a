//! The loader refuses, each with its code, every program that is not
//! runnable: `Program::validate` is the single definition (the compiler runs
//! the same function before it writes a program).

use imp_runtime::program::*;

/// A program the compiler wrote (tests/compile/phases_and_sources.imp): a
/// planar arm, dampers, hills and valleys.
fn compiled() -> Program {
    Program::from_ron(include_str!("../../tests/compile/phases_and_sources.ron"))
        .expect("the compiled golden loads")
}

/// The code the loader gives the program, written as RON and read back.
fn refusal(p: &Program) -> String {
    let err = Program::from_ron(&p.to_ron()).expect_err("the loader must refuse it");
    miette::Diagnostic::code(&err).unwrap().to_string()
}

/// The first primitive of the program matching `pick`, mutably.
fn first(p: &mut Program, pick: impl Fn(&Field) -> bool) -> &mut Field {
    p.phases
        .iter_mut()
        .flat_map(|ph| ph.primitives.iter_mut())
        .map(|prim| &mut prim.field)
        .find(|f| pick(f))
        .expect("the program has such a primitive")
}

fn valley_stiffness(p: &mut Program) -> &mut Matrix {
    match first(p, |f| matches!(f, Field::Valley { .. })) {
        Field::Valley { stiffness, .. } => stiffness,
        _ => unreachable!(),
    }
}

fn hill(p: &mut Program) -> (&mut f64, &mut f64) {
    match first(p, |f| matches!(f, Field::Hill { .. })) {
        Field::Hill { radius, height, .. } => (radius, height),
        _ => unreachable!(),
    }
}

#[test]
fn the_golden_itself_is_valid() {
    assert_eq!(compiled().violations(), Vec::new());
}

#[test]
fn nan_and_infinite_stiffness_are_refused() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut p = compiled();
        valley_stiffness(&mut p)[0][0] = bad;
        assert_eq!(refusal(&p), "E0904", "stiffness {bad}");
    }
}

#[test]
fn a_nan_hill_height_is_refused() {
    let mut p = compiled();
    *hill(&mut p).1 = f64::NAN;
    assert_eq!(refusal(&p), "E0904");
}

#[test]
fn a_negative_hill_radius_is_refused() {
    let mut p = compiled();
    *hill(&mut p).0 = -0.05;
    assert_eq!(refusal(&p), "E0905");
}

#[test]
fn asymmetric_stiffness_is_refused() {
    let mut p = compiled();
    let k = valley_stiffness(&mut p);
    k[0][1] = 50.0;
    k[1][0] = -50.0;
    assert_eq!(refusal(&p), "E0906");
}

#[test]
fn negative_stiffness_is_refused() {
    let mut p = compiled();
    let k = valley_stiffness(&mut p);
    k[1][1] = -k[1][1];
    assert_eq!(refusal(&p), "E0906");
}

#[test]
fn negative_damping_is_refused() {
    let mut p = compiled();
    match first(&mut p, |f| matches!(f, Field::Damper { .. })) {
        Field::Damper { damping, .. } => damping[0][0] = -10.0,
        _ => unreachable!(),
    }
    assert_eq!(refusal(&p), "E0906");
}

#[test]
fn negative_or_nan_effort_is_refused_and_infinite_effort_is_not() {
    for (effort, code) in [
        (-3.0, Some("E0905")),
        (f64::NAN, Some("E0905")),
        (f64::INFINITY, None),
    ] {
        let mut p = compiled();
        let RobotSpec::Planar { links, .. } = &mut p.robot else {
            panic!("a planar arm")
        };
        links[0].effort = effort;
        match code {
            Some(code) => assert_eq!(refusal(&p), code, "effort {effort}"),
            None => assert!(Program::from_ron(&p.to_ron()).is_ok(), "effort {effort}"),
        }
    }
}

#[test]
fn zero_mass_and_time_step_are_refused() {
    let mut p = compiled();
    p.endpoint.mass[0] = 0.0;
    assert_eq!(refusal(&p), "E0905");
    let mut p = compiled();
    p.world.dt = 0.0;
    assert_eq!(refusal(&p), "E0905");
}

#[test]
fn a_short_posture_vector_is_refused() {
    let mut p = compiled();
    p.phases[0].primitives.push(Primitive {
        name: "rest".to_string(),
        field: Field::Posture {
            q: vec![0.1],
            stiffness: vec![1.0],
            damping: vec![0.1],
        },
        location: Location::default(),
    });
    assert_eq!(refusal(&p), "E0903");
}

/// A hostile expression deeper than the limit is refused by the validator
/// without recursion (checked on the value: RON's own reader stops deeper
/// trees first, with E0901).
#[test]
fn a_deep_expression_is_refused_without_overflowing() {
    let mut e = Expr::Var(Var::X);
    for _ in 0..100_000 {
        e = Expr::Neg(Box::new(e));
    }
    let mut p = compiled();
    p.phases[0].primitives.push(Primitive {
        name: "deep".to_string(),
        field: Field::ForceField {
            force: vec![e, Expr::Const(0.0)],
        },
        location: Location::default(),
    });
    let v = p.violations();
    assert!(
        v.iter().any(|v| matches!(v.problem, Problem::TooDeep(_))),
        "{v:?}"
    );
    let code = miette::Diagnostic::code(&p.validate().unwrap_err())
        .unwrap()
        .to_string();
    assert_eq!(code, "E0907");
    // Dropping a 100 000-deep Box chain recurses too; unwind it by hand.
    if let Some(Primitive {
        field: Field::ForceField { force },
        ..
    }) = p.phases[0].primitives.pop()
    {
        for mut e in force {
            while let Expr::Neg(inner) = e {
                e = *inner;
            }
        }
    }
}

/// A program with an expression just within `MAX_EXPR_DEPTH` is written and
/// read back; one level deeper is written but refused with E0907; and RON
/// nested beyond the reader's limit is a malformed program, never a stack
/// overflow. On a thread with the 8 MiB stack of a program's main thread.
#[test]
fn expressions_up_to_the_depth_limit_round_trip_through_ron() {
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(|| {
            let with_depth = |depth: usize| {
                let mut e = Expr::Const(1.0);
                for _ in 1..depth {
                    e = Expr::Neg(Box::new(e));
                }
                let mut p = compiled();
                p.phases[0].primitives.push(Primitive {
                    name: "deep".to_string(),
                    field: Field::ForceField {
                        force: vec![e, Expr::Const(0.0)],
                    },
                    location: Location::default(),
                });
                p
            };
            let at_limit = with_depth(imp_runtime::program::MAX_EXPR_DEPTH);
            assert!(
                at_limit
                    .violations()
                    .iter()
                    .all(|v| !matches!(v.problem, Problem::TooDeep(_)))
            );
            let text = at_limit.to_ron();
            let back = Program::from_ron(&text).map(|_| ());
            assert!(back.is_ok(), "{back:?}");
            let over = with_depth(imp_runtime::program::MAX_EXPR_DEPTH + 1);
            let err = Program::from_ron(&over.to_ron()).expect_err("one level too deep");
            assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0907");
            let nested = text.replacen("Const(", &"Neg(".repeat(5_000), 1);
            assert!(Program::from_ron(&nested).is_err());
        })
        .unwrap()
        .join()
        .unwrap();
}

/// Links whose lengths are finite but whose reach (their sum) or inertia bound (mass
/// times reach squared) overflows are refused like any infinite value; a long but
/// finite arm is not.
#[test]
fn links_whose_reach_or_inertia_overflows_are_refused() {
    for (length, refused) in [(1e308, true), (1e200, true), (1e3, false)] {
        let mut p = compiled();
        let RobotSpec::Planar { links, .. } = &mut p.robot else {
            panic!("a planar arm")
        };
        for link in links.iter_mut() {
            link.length = length;
            link.com = None;
            link.inertia = None;
        }
        let what: Vec<String> = p.violations().iter().map(|v| v.message()).collect();
        if refused {
            assert_eq!(refusal(&p), "E0904", "length {length}: {what:?}");
            assert!(
                what.iter()
                    .any(|m| m.contains("reach") || m.contains("inertia")),
                "{what:?}"
            );
        } else {
            assert!(what.is_empty(), "length {length}: {what:?}");
        }
    }
}

/// A wall's normal, and a half-space hill's, become unit vectors in the runtime
/// (`try_normalize`); a normal whose length is zero (or whose squares underflow
/// to zero) would become the zero vector, a wall that never pushes, and one
/// whose squares overflow would become zero too (n/∞). Each is refused with the
/// range code (E0905) or the overflow code (E0904); a normal of any other
/// length loads, the runtime scales it.
#[test]
fn a_wall_or_half_space_normal_of_zero_or_unrepresentable_length_is_refused() {
    let cases: [(&[f64], Option<&str>); 6] = [
        (&[0.0, 0.0], Some("E0905")),
        (&[-0.0, 0.0], Some("E0905")),
        (&[1e-200, 0.0], Some("E0905")),
        (&[1e200, 0.0], Some("E0904")),
        (&[0.0, 3.0], None),
        (&[1e-100, 1e-100], None),
    ];
    for (normal, code) in cases {
        let mut p = compiled();
        p.world.walls.push(Wall {
            name: "floor".to_string(),
            normal: normal.to_vec(),
            through: vec![0.0, -0.5],
            gains: ContactGains {
                stiffness: 1e4,
                damping: 10.0,
                friction: 0.0,
                viscous: 0.0,
            },
        });
        let what: Vec<String> = p.violations().iter().map(|v| v.message()).collect();
        match code {
            Some(code) => {
                assert_eq!(refusal(&p), code, "wall normal {normal:?}: {what:?}");
                assert!(
                    what.iter()
                        .any(|m| m.contains("the length of the normal of wall `floor`")),
                    "{what:?}"
                );
            }
            None => assert!(what.is_empty(), "wall normal {normal:?}: {what:?}"),
        }

        let mut p = compiled();
        let Field::Hill { shape, .. } = first(&mut p, |f| matches!(f, Field::Hill { .. })) else {
            unreachable!()
        };
        *shape = Shape::HalfSpace {
            normal: normal.to_vec(),
            through: vec![0.0, -0.5],
        };
        let what: Vec<String> = p.violations().iter().map(|v| v.message()).collect();
        match code {
            Some(code) => {
                assert_eq!(refusal(&p), code, "hill normal {normal:?}: {what:?}");
                assert!(
                    what.iter()
                        .any(|m| m.contains("the length of the normal of")),
                    "{what:?}"
                );
            }
            None => assert!(what.is_empty(), "hill normal {normal:?}: {what:?}"),
        }
    }
}
