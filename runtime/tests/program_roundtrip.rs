//! RON → Program → RON is exact, and the loader rejects what it must.

use imp_runtime::program::*;
use proptest::prelude::*;
use proptest::strategy::ValueTree;

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6..1e6f64,
        Just(0.1),
        Just(1.0 / 3.0),
        Just(1e-300),
        Just(-2.5e17),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
    ]
}

fn vector(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(num(), n)
}

fn matrix(n: usize) -> impl Strategy<Value = Matrix> {
    proptest::collection::vec(vector(n), n)
}

fn name() -> impl Strategy<Value = String> {
    "[a-z_][a-z0-9_]{0,8}"
}

fn expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        num().prop_map(Expr::Const),
        prop_oneof![Just(Var::X), Just(Var::Y), Just(Var::Z), Just(Var::Vx)].prop_map(Expr::Var),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|e| Expr::Neg(Box::new(e))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Mul(Box::new(a), Box::new(b))),
            (inner.clone(), num()).prop_map(|(a, p)| Expr::Pow(Box::new(a), p)),
            inner.prop_map(|a| Expr::Call(Func::Sqrt, vec![a])),
        ]
    })
}

fn motion(n: usize) -> impl Strategy<Value = Motion> {
    let path = prop_oneof![
        (vector(n), vector(n)).prop_map(|(from, to)| Path::Line { from, to }),
        proptest::collection::vec(vector(n), 2..5).prop_map(|points| Path::Polyline { points }),
        (vector(n), num()).prop_map(|(center, radius)| Path::Circle { center, radius }),
    ];
    (path, num()).prop_map(|(path, time)| Motion { path, time })
}

fn field(n: usize) -> impl Strategy<Value = Field> {
    prop_oneof![
        (
            prop_oneof![
                vector(n).prop_map(Target::Fixed),
                motion(n).prop_map(Target::Moving)
            ],
            matrix(n),
            proptest::option::of(matrix(n)),
            proptest::option::of(num())
        )
            .prop_map(|(target, stiffness, damping, bound)| Field::Valley {
                target,
                stiffness,
                damping,
                bound
            }),
        (
            prop_oneof![
                vector(n).prop_map(|c| Shape::Point {
                    center: Anchor::Fixed(c)
                }),
                (name(), num()).prop_map(|(i, core)| Shape::Sphere {
                    center: Anchor::Invader(i),
                    core
                }),
                (vector(n), vector(n)).prop_map(|(from, to)| Shape::Segment { from, to }),
                (vector(n), vector(n)).prop_map(|(center, size)| Shape::Box { center, size }),
                (vector(n), vector(n))
                    .prop_map(|(normal, through)| Shape::HalfSpace { normal, through }),
            ],
            num(),
            num()
        )
            .prop_map(|(shape, radius, height)| Field::Hill {
                shape,
                radius,
                height
            }),
        (matrix(n), vector(n))
            .prop_map(|(damping, reference)| Field::Damper { damping, reference }),
        proptest::collection::vec(expr(), n).prop_map(|force| Field::NonlinearDamper { force }),
        (expr(), proptest::collection::vec(expr(), n))
            .prop_map(|(potential, force)| Field::Potential { potential, force }),
        vector(n).prop_map(|force| Field::Bias { force }),
        (vector(3), vector(3), vector(3)).prop_map(|(q, stiffness, damping)| Field::Posture {
            q,
            stiffness,
            damping
        }),
        (
            proptest::collection::vec(0usize..7, 1..4),
            proptest::option::of((num(), num())),
            num(),
            num()
        )
            .prop_map(|(joints, range, margin, height)| Field::Barrier {
                joints,
                range,
                margin,
                height
            }),
    ]
}

fn condition() -> impl Strategy<Value = Condition> {
    let leaf = prop_oneof![
        (proptest::option::of(name()), num(), num()).prop_map(|(valley, within, dwell)| {
            Condition::Reached {
                valley,
                within,
                dwell,
            }
        }),
        // The conditions of issue 13 §6.
        (proptest::collection::vec(num(), 2..=3), num()).prop_map(|(direction, value)| {
            Condition::Force {
                direction,
                op: Comparison::Ge,
                value,
            }
        }),
        (0usize..3, num()).prop_map(|(axis, value)| Condition::Position {
            axis,
            op: Comparison::Lt,
            value,
        }),
        (name(), num()).prop_map(|(name, value)| Condition::DistanceTo {
            name,
            op: Comparison::Gt,
            value,
        }),
        (
            prop_oneof![
                Just(Metric::Force),
                Just(Metric::Speed),
                Just(Metric::Time),
                Just(Metric::Distance)
            ],
            prop_oneof![Just(Comparison::Gt), Just(Comparison::Le)],
            num()
        )
            .prop_map(|(metric, op, value)| Condition::Compare { metric, op, value }),
    ];
    leaf.prop_recursive(2, 6, 2, |inner| {
        (inner.clone(), inner).prop_map(|(a, b)| Condition::And(Box::new(a), Box::new(b)))
    })
}

/// Where a phase's ending leads (issue 13 §6), or nothing (the next in order).
fn next() -> impl Strategy<Value = Option<Next>> {
    proptest::option::of(prop_oneof![
        name().prop_map(Next::Phase),
        Just(Next::Done),
        Just(Next::Fail),
    ])
}

fn location() -> impl Strategy<Value = Location> {
    ("[a-z/]{1,10}\\.imp", 1usize..500, 1usize..80).prop_map(|(file, line, column)| Location {
        file,
        line,
        column,
    })
}

fn program() -> impl Strategy<Value = Program> {
    (2usize..=3).prop_flat_map(|n| {
        let primitive =
            (name(), field(n), location()).prop_map(|(name, field, location)| Primitive {
                name,
                field,
                location,
            });
        let phase = (
            name(),
            proptest::collection::vec(primitive, 0..5),
            proptest::option::of(num()),
            proptest::option::of(condition()),
            location(),
            (next(), next(), any::<bool>()),
        )
            .prop_map(
                |(
                    name,
                    primitives,
                    duration,
                    until,
                    location,
                    (on_condition, on_duration, timeout),
                )| {
                    Phase {
                        name,
                        primitives,
                        duration,
                        until,
                        location,
                        grasp: None,
                        release: None,
                        on_condition,
                        on_duration,
                        timeout,
                    }
                },
            );
        (
            proptest::collection::vec(phase, 1..4),
            vector(n),
            proptest::collection::vec(motion(n), 0..2),
            any::<u64>(),
            num(),
        )
            .prop_map(move |(phases, mass, motions, seed, x)| Program {
                version: VERSION,
                source: "examples/x.imp".to_string(),
                task: "t".to_string(),
                space: n,
                robot: RobotSpec::Planar {
                    name: "arm".to_string(),
                    links: vec![PlanarLinkSpec {
                        name: "upper".to_string(),
                        length: x,
                        mass: 2.0,
                        com: Some(0.1),
                        inertia: None,
                        friction: 0.0,
                        effort: f64::INFINITY,
                        range: Some((-1.0, 1.0)),
                    }],
                    gravity: [0.0, -9.81, 0.0],
                    base: [0.0; 3],
                },
                endpoint: Endpoint {
                    mass,
                    inertia: None,
                },
                phases,
                guards: vec![Guard {
                    name: "elbow".to_string(),
                    link: "link 1".to_string(),
                    body: 0,
                    offset: [x, 0.0, -x],
                    radius: 0.04,
                    location: Location {
                        file: "examples/x.imp".to_string(),
                        line: 3,
                        column: 5,
                    },
                }],
                limits: Limits {
                    speed: Some(x),
                    force: None,
                    workspace: None,
                    angular_speed: Some(x),
                },
                world: World {
                    start_q: vec![0.1],
                    start_qd: vec![0.0],
                    walls: vec![Wall {
                        name: "floor".to_string(),
                        normal: vec![0.0, 1.0],
                        through: vec![0.0, x],
                        gains: ContactGains {
                            stiffness: 5e4,
                            damping: 100.0,
                            friction: 0.3,
                            viscous: x,
                        },
                    }],
                    surfaces: vec![
                        Surface {
                            name: "ledge".to_string(),
                            shape: SurfaceShape::Patch {
                                center: vec![0.5, x],
                                normal: vec![0.0, 1.0],
                                along: vec![1.0, 0.0],
                                size: vec![0.1],
                                radius: x,
                            },
                            gains: ContactGains {
                                stiffness: 5e4,
                                damping: 100.0,
                                friction: x,
                                viscous: 0.0,
                            },
                        },
                        Surface {
                            name: "jaw".to_string(),
                            shape: SurfaceShape::Box {
                                center: vec![x, 0.2],
                                size: vec![0.02, x],
                                orientation: [0.5f64.sqrt(), 0.0, 0.0, 0.5f64.sqrt()],
                                radius: 0.0,
                            },
                            gains: ContactGains {
                                stiffness: 2e4,
                                damping: x,
                                friction: 0.0,
                                viscous: x,
                            },
                        },
                    ],
                    workpiece: Some(Workpiece {
                        name: "part".to_string(),
                        mass: 0.3,
                        at: None,
                    }),
                    noise: Some(Noise {
                        strength: 0.01,
                        seed,
                        torque: None,
                    }),
                    invaders: motions
                        .into_iter()
                        .map(|motion| Invader {
                            name: "ball".to_string(),
                            motion,
                            radius: 0.03,
                        })
                        .collect(),
                    model_error: ModelError {
                        mass: 0.2,
                        length: 0.0,
                        friction: -0.1,
                    },
                    force_sensing: true,
                    duration: 2.0,
                    dt: 1e-3,
                },
                certificates: Certificates {
                    passive: false,
                    reasons: vec!["`push` is a bias force".to_string()],
                    speed_bounds: vec![SpeedBound {
                        phase: "t".to_string(),
                        speed: Some(x),
                        energy: None,
                        dominant: Some("seat".to_string()),
                        rule: "energy".to_string(),
                        angular: Some(AngularBound {
                            speed: Some(x),
                            energy: Some(0.5),
                            dominant: None,
                            rule: "rotational energy".to_string(),
                        }),
                    }],
                    active_sources: vec![ActiveSource {
                        primitive: "push".to_string(),
                        kind: "bias force".to_string(),
                        energy: None,
                        power: Some(x),
                        note: "F · travel".to_string(),
                    }],
                    hill_peaks: vec![("rock".to_string(), x)],
                    impacts: vec![Impact {
                        phase: "t".to_string(),
                        wall: "floor".to_string(),
                        speed: x,
                        force: 1e3,
                        rule: "approach".to_string(),
                    }],
                },
                derivations: vec![Derivation {
                    quantity: "seat.stiffness".to_string(),
                    rule: "F_tol / X_tol".to_string(),
                    inputs: vec![("F_tol".to_string(), 10.0, "N".to_string())],
                    value: vec![x, 1e4],
                    unit: "N/m".to_string(),
                    equation: "eq. 32".to_string(),
                    overridden_by: Some(x),
                }],
                presses: vec![Press {
                    primitive: "seat".to_string(),
                    direction: vec![0.0, -1.0],
                    force: x,
                }],
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ron_round_trip_is_exact(p in program()) {
        let text = p.to_ron();
        let options = ron::Options::default();
        let back: Program = options.from_str(&text).expect("parses back");
        prop_assert_eq!(&back, &p);
        prop_assert_eq!(back.to_ron(), text);
    }
}

#[test]
fn a_written_program_loads_back() {
    let p = program()
        .new_tree(&mut proptest::test_runner::TestRunner::deterministic())
        .unwrap()
        .current();
    // Only the loader's own reading is tested here, not validation.
    let text = p.to_ron();
    let version_checked = Program::from_ron(&text);
    assert!(
        !matches!(version_checked, Err(ProgramError::Malformed { .. })),
        "{version_checked:?}"
    );
}

#[test]
fn an_unknown_version_is_rejected_with_its_code() {
    let text = "(version: 7, anything: [1, 2])";
    let err = Program::from_ron(text).unwrap_err();
    assert_eq!(err, ProgramError::UnknownVersion { found: 7 });
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0902");
}

#[test]
fn malformed_programs_are_rejected_not_panicked_on() {
    for text in [
        "",
        "(",
        "(version: 1)",
        "(version: \"one\")",
        "garbage",
        "(version: 1, source: 3)",
    ] {
        let err = Program::from_ron(text).unwrap_err();
        assert_eq!(
            miette::Diagnostic::code(&err).unwrap().to_string(),
            "E0901",
            "{text}"
        );
    }
}

/// A compile golden of the language suite, as this imp writes it.
fn golden(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/../tests/compile/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// The same text claiming to be a version-1 program.
fn as_version_1(text: &str) -> String {
    let current = format!("version: {VERSION},");
    assert!(text.contains(&current));
    text.replacen(&current, "version: 1,", 1)
}

#[test]
fn a_version_1_program_without_hills_around_an_inside_means_the_same() {
    // No hills at all: version 1 and version 2 agree on every field.
    let text = golden("tolerance_gains");
    let current = Program::from_ron(&text).unwrap();
    let mut old = Program::from_ron(&as_version_1(&text)).unwrap();
    assert_eq!(old.version, 1);
    old.version = VERSION;
    assert_eq!(old, current);
    // A point hill keeps the profile of version 1.
    let with_point = text.replacen(
        "primitives: [",
        "primitives: [Primitive(name: \"p\", field: Hill(shape: Point(center: Fixed([0.4, 0.2])), radius: 0.05, height: 0.5), location: Location(file: \"t.imp\", line: 1, column: 1)),",
        1,
    );
    assert!(Program::from_ron(&as_version_1(&with_point)).is_ok());
}

#[test]
fn a_version_1_program_with_a_hill_around_an_inside_is_refused() {
    // Its spheres have a core: their profile changed in version 2.
    let text = golden("phases_and_sources");
    assert!(Program::from_ron(&text).is_ok());
    let err = Program::from_ron(&as_version_1(&text)).unwrap_err();
    assert!(matches!(err, ProgramError::OldHillProfile { .. }), "{err}");
    assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0925");
    let help = miette::Diagnostic::help(&err).unwrap().to_string();
    assert!(help.starts_with("recompile the .imp file"), "{help}");
}

/// A version-1 program lacks what version 2 added (with the orientation valley of
/// `program_orientation.rs`: presses, impact certificates, wall friction): without
/// them it reads as the same program, keeping its version; with any of them it cannot
/// come from a version-1 writer and is refused (E0903), naming what it has.
#[test]
fn version_1_reads_without_the_contact_fields_and_is_refused_with_them() {
    let plain = Program::from_ron(&golden("tolerance_gains")).expect("loads");
    assert!(plain.new_in_version_2().is_none());
    let old = Program::from_ron(&as_version_1(&plain.to_ron())).expect("a version-1 program loads");
    assert_eq!(old.version, 1);
    assert_eq!(Program { version: 2, ..old }, plain);

    let press = Program::from_ron(&golden("press")).expect("loads");
    assert!(!press.presses.is_empty() && !press.certificates.impacts.is_empty());
    let mut impacts = press.clone();
    impacts.presses.clear();
    let mut friction = impacts.clone();
    friction.certificates.impacts.clear();
    friction.world.walls[0].gains.friction = 0.3;
    let mut viscous = friction.clone();
    viscous.world.walls[0].gains.friction = 0.0;
    viscous.world.walls[0].gains.viscous = 20.0;
    for (program, what) in [
        (&press, "presses"),
        (&impacts, "impact certificates"),
        (&friction, "wall friction"),
        (&viscous, "wall friction"),
    ] {
        assert_eq!(program.new_in_version_2(), Some(what));
        Program::from_ron(&program.to_ron()).expect("loads as version 2");
        let err = Program::from_ron(&as_version_1(&program.to_ron())).unwrap_err();
        assert_eq!(miette::Diagnostic::code(&err).unwrap().to_string(), "E0903");
        assert!(err.to_string().contains(what), "{err}");
        assert!(err.to_string().contains("new in version 2"), "{err}");
    }
}
