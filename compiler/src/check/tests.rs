//! Unit tests of the checker: the checked tree it builds and the text of the
//! diagnostics it reports, without starting a process per case.

use super::check_tree;
use crate::report::SourceFile;
use crate::tree::{CheckedFile, DamperGain, Each, PrimKind, RobotKind};
use imp_runtime::program::{Anchor, Condition, Shape, Target};

/// The tests' shared arm and end-point (`compiler/tests/common/preamble.rs`).
const ROBOT: &str = crate::preamble::PLANAR_ARM;

/// Checks `ROBOT` followed by `rest`: the tree and the diagnostics as
/// `CODE message` lines.
fn check(rest: &str) -> (CheckedFile, Vec<String>) {
    let source = format!("{ROBOT}{rest}");
    let ast = imp_grammar::parse(&source).expect("the test source parses");
    let (tree, diags) = check_tree(&ast, &SourceFile::new("t.imp", &source));
    let text = diags
        .iter()
        .map(|d| {
            let code = miette::Diagnostic::code(d).map_or_else(String::new, |c| c.to_string());
            format!("{code} {d}")
        })
        .collect();
    (tree, text)
}

/// The one task's primitives, for a source that must check cleanly.
fn primitives(rest: &str) -> Vec<crate::tree::PrimNode> {
    let (tree, diags) = check(rest);
    assert!(diags.is_empty(), "{diags:?}");
    tree.tasks[0].primitives.clone()
}

#[test]
fn a_valley_resolves_to_si_values() {
    let p = primitives(
        "let goal = (500 mm, 0.3 m)\ntask t { valley v at goal stiffness (100 N/m, 2 kN/m) bound 3 N }",
    );
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].name, "v");
    let PrimKind::Valley {
        target,
        stiffness,
        damping,
        tolerance,
        bound,
        free,
    } = &p[0].kind
    else {
        panic!("not a valley: {:?}", p[0].kind);
    };
    assert_eq!(*target, Target::Fixed(vec![0.5, 0.3]));
    assert_eq!(
        stiffness.as_deref(),
        Some(&[vec![100.0, 0.0], vec![0.0, 2000.0]][..])
    );
    assert_eq!((damping, tolerance, *bound), (&None, &None, Some(3.0)));
    assert_eq!(*free, None);
    // The span table names the values by property.
    assert!(p[0].props.contains_key("stiffness") && p[0].props.contains_key("at"));
}

#[test]
fn a_tolerance_is_per_axis() {
    let p = primitives(
        "task t { valley v at (0.5 m, 0.3 m) tolerance (force 10 N, position (1 mm, 2 mm)) }",
    );
    let PrimKind::Valley { tolerance, .. } = &p[0].kind else {
        panic!()
    };
    assert_eq!(*tolerance, Some((vec![10.0, 10.0], vec![0.001, 0.002])));
}

#[test]
fn hills_take_their_shape() {
    let p = primitives(
        "task t {
            valley v at (0.5 m, 0.3 m) stiffness 100 N/m
            hill s sphere follows ball core 20 mm radius 40 mm height 1 J
            hill h halfspace normal (0, 2) through (0 m, 0.05 m) radius 30 mm height 2 J
        }
        world { invader ball path circle((0.4 m, 0.3 m), 0.1 m) period 4 s }",
    );
    let PrimKind::Hill {
        shape,
        radius,
        height,
    } = &p[1].kind
    else {
        panic!()
    };
    assert_eq!(
        *shape,
        Shape::Sphere {
            center: Anchor::Invader("ball".to_string()),
            core: 0.02
        }
    );
    assert_eq!((*radius, *height), (0.04, 1.0));
    // A direction is scaled to length 1.
    let PrimKind::Hill { shape, .. } = &p[2].kind else {
        panic!()
    };
    assert_eq!(
        *shape,
        Shape::HalfSpace {
            normal: vec![0.0, 1.0],
            through: vec![0.0, 0.05]
        }
    );
}

#[test]
fn a_damper_keeps_where_its_damping_comes_from() {
    let p = primitives(
        "task t {
            damper a 4 N*s/m
            damper b admittance 0.01 m/N/s manipulation weight 2 N^2*s^2/m^2
            damper c admittance 0.01 m/N/s power damping 5 N*s/m
        }",
    );
    let gains: Vec<&DamperGain> = p
        .iter()
        .map(|p| match &p.kind {
            PrimKind::Damper { damping, .. } => damping,
            other => panic!("not a damper: {other:?}"),
        })
        .collect();
    assert!(matches!(gains[0], DamperGain::Written(m) if m[0][0] == 4.0 && m[0][1] == 0.0));
    assert!(
        matches!(gains[1], DamperGain::Admittance(a, None) if a.y == 0.01 && a.weight == Some(2.0))
    );
    assert!(
        matches!(gains[2], DamperGain::Admittance(a, Some(m)) if a.weight.is_none() && m[1][1] == 5.0)
    );
}

#[test]
fn uses_of_definitions_are_named_after_the_use() {
    let p = primitives(
        "def bump(c: m) = hill at c radius 30 mm height 0.2 J
        def pair(c: m) = {
            use left = bump(c - (0.1 m, 0 m))
            hill right at c + (0.1 m, 0 m) radius 30 mm height 0.2 J
        }
        task t {
            valley v at (0.5 m, 0.3 m) stiffness 100 N/m
            use one = bump((0.3 m, 0.3 m))
            use two = pair((0.4 m, 0.5 m))
        }",
    );
    let names: Vec<&str> = p.iter().map(|p| p.name.as_str()).collect();
    // A `use` inside a definition's block is expanded too (lowering once
    // dropped it silently).
    assert_eq!(names, ["v", "one", "two.left", "two.right"]);
    let PrimKind::Hill {
        shape: Shape::Point { center },
        ..
    } = &p[2].kind
    else {
        panic!()
    };
    assert_eq!(*center, Anchor::Fixed(vec![0.30000000000000004, 0.5]));
}

#[test]
fn phases_resolve_their_durations_and_conditions() {
    let (tree, diags) = check(
        "task t {
            damper air 10 N*s/m
            phase a for 2 s until reached v within 1 mm or force > 5 N {
                valley v at (0.5 m, 0.3 m) stiffness 100 N/m
            }
            phase b { valley w at (0.4 m, 0.3 m) stiffness 100 N/m }
            limit speed 2 m/s
            limit speed 1500 mm/s
        }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let task = &tree.tasks[0];
    assert_eq!(task.primitives.len(), 1);
    assert_eq!(task.phases[0].duration, Some(2.0));
    let Some(Condition::Or(a, _)) = &task.phases[0].until else {
        panic!("{:?}", task.phases[0].until)
    };
    assert_eq!(
        **a,
        Condition::Reached {
            valley: Some("v".to_string()),
            within: 0.001,
            dwell: 0.0,
        }
    );
    assert_eq!(task.phases[1].primitives[0].name, "w");
    let speeds: Vec<f64> = task.speed.iter().map(|(v, _)| *v).collect();
    assert_eq!(speeds, [2.0, 1.5]);
}

#[test]
fn the_robot_and_world_resolve() {
    let (tree, diags) = check(
        "world {
            start q (40 deg, 60 deg)
            wall floor normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m
            model error mass +20 %
            dt 2 ms
        }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let Some(RobotKind::Planar { links, gravity, .. }) = tree.robot.map(|r| r.kind) else {
        panic!()
    };
    assert_eq!((links[1].length, links[1].mass, gravity), (0.4, 1.5, None));
    assert_eq!(tree.endpoint.map(|e| e.mass), Some(Each::All(2.0)));
    let world = tree.world.expect("a world");
    let q = world.start_q.expect("a start").0;
    assert!((q[0] - 40f64.to_radians()).abs() < 1e-15 && (q[1] - 60f64.to_radians()).abs() < 1e-15);
    assert_eq!(world.walls[0].gains.stiffness, 50_000.0);
    assert_eq!(world.model_error.map(|m| m.mass), Some(0.2));
    assert_eq!((world.dt, world.duration), (Some(0.002), None));
}

#[test]
fn an_endpoint_without_mass_is_refused() {
    let source = "robot arm = planar { link a length 0.5 m, mass 1 kg }\nendpoint { }\ntask t { valley v at (0.3 m, 0 m) stiffness 1 N/m }";
    let ast = imp_grammar::parse(source).unwrap();
    let (tree, diags) = check_tree(&ast, &SourceFile::new("t.imp", source));
    let text: Vec<String> = diags.iter().map(ToString::to_string).collect();
    assert_eq!(text, ["`endpoint` needs `mass`"]);
    assert!(tree.endpoint.is_none());
}

#[test]
fn a_spherical_column_needs_its_inertia() {
    let source = "robot arm = spherical { travel (0.3 m, 1 m)\n column mass 8 kg\n boom mass 4 kg, length 1 m }\nendpoint { mass 1 kg }";
    let ast = imp_grammar::parse(source).unwrap();
    let (_, diags) = check_tree(&ast, &SourceFile::new("t.imp", source));
    let text: Vec<String> = diags.iter().map(ToString::to_string).collect();
    assert_eq!(text, ["`column` needs `inertia`"]);
    let source =
        "robot arm = spherical { column mass 8 kg, inertia 1 kg*m^2 }\nendpoint { mass 1 kg }";
    let ast = imp_grammar::parse(source).unwrap();
    let (_, diags) = check_tree(&ast, &SourceFile::new("t.imp", source));
    let text: Vec<String> = diags.iter().map(ToString::to_string).collect();
    assert_eq!(
        text,
        ["`spherical` needs `travel`", "`spherical` needs `boom`"]
    );
}

#[test]
fn a_statement_written_twice_is_refused() {
    let (_, diags) = check("world { dt 1 ms\n dt 2 ms }");
    assert_eq!(diags, ["E0404 `dt` is given more than once"]);
}

#[test]
fn a_potential_with_a_kink_is_refused() {
    let (tree, diags) = check("task t { spring s potential 10 N * abs(x - 0.5 m) }");
    assert_eq!(
        diags,
        ["E0417 the potential of `s` cannot be differentiated: `abs`, `min` and `max` have kinks"]
    );
    assert!(tree.tasks[0].primitives.is_empty());
}

#[test]
fn a_smooth_potential_has_its_gradient() {
    let p = primitives("task t { spring s potential 0.5 * 10 N/m * (x^2 + y^2) }");
    let PrimKind::Spring { force, .. } = &p[0].kind else {
        panic!()
    };
    let state = crate::symbolic::State {
        x: [0.3, -0.2, 0.0],
        v: [0.0; 3],
        t: 0.0,
    };
    // F = −∇U = −10 N/m · x.
    let f: Vec<f64> = force
        .iter()
        .map(|e| crate::symbolic::evaluate(e, &state))
        .collect();
    assert!(
        (f[0] + 3.0).abs() < 1e-12 && (f[1] - 2.0).abs() < 1e-12,
        "{f:?}"
    );
}

#[test]
fn a_field_the_controller_cannot_evaluate_is_refused() {
    // Lowering once dropped such a field from the program without a word.
    for src in [
        "task t { field f force [[1, 0], [0, 1]] N/m * p }",
        "let k = [[1, 0], [0, 1]] N/m\ntask t { field f force -k * p }",
    ] {
        let (tree, diags) = check(src);
        assert_eq!(
            diags,
            ["E0416 `force` cannot be compiled into an expression the controller evaluates"],
            "{src}"
        );
        assert!(tree.tasks[0].primitives.is_empty());
    }
}

#[test]
fn a_path_takes_the_time_that_fits_it() {
    // The runtime travels a line once and a circle again and again: `period`
    // on a line, or `over` on a circle, once meant something else than it said.
    let (_, diags) = check(
        "task t { valley v path line((0.3 m, 0.2 m), (0.6 m, 0.3 m)) period 2 s stiffness 100 N/m }",
    );
    assert_eq!(
        diags,
        [
            "E0418 `period` does not fit a line path: a line is travelled once and the point then rests at its end"
        ]
    );
    let (_, diags) = check(
        "task t { valley v at (0.5 m, 0.3 m) stiffness 100 N/m }\nworld { invader ball path circle((0.4 m, 0.3 m), 0.1 m) over 4 s }",
    );
    assert_eq!(
        diags,
        [
            "E0418 `over` does not fit a circle path: a circle is travelled again and again, once every period"
        ]
    );
    let (_, diags) = check(
        "task t { valley v path circle((0.4 m, 0.3 m), 50 mm) over 4 s period 4 s stiffness 100 N/m }",
    );
    assert_eq!(diags, ["E0408 `over` and `period` cannot both be given"]);
}

/// A chain of `n` definitions, `level0` a hill and each next one using the
/// one before, used once from a task.
fn chain_of_defs(n: usize) -> String {
    let mut src = String::from("def level0(c: m) = hill at c radius 30 mm height 0.2 J\n");
    for k in 1..n {
        src.push_str(&format!(
            "def level{k}(c: m) = {{\n    use inner = level{}(c)\n}}\n",
            k - 1
        ));
    }
    src.push_str(&format!(
        "task t {{\n    damper d 40 N*s/m\n    use top = level{}((0.4 m, 0.2 m))\n}}\n",
        n - 1
    ));
    src
}

#[test]
fn uses_nest_up_to_the_limit() {
    use super::names::MAX_USE_NESTING;
    // At the limit: the hill arrives, named after every use on the way.
    let p = primitives(&chain_of_defs(MAX_USE_NESTING));
    let want = format!("top{}", ".inner".repeat(MAX_USE_NESTING - 1));
    assert_eq!(p.len(), 2);
    assert_eq!(p[1].name, want);
    // One more level is refused once, at the innermost `use`; no definition
    // is called unused for it.
    let (_, diags) = check(&chain_of_defs(MAX_USE_NESTING + 1));
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert!(
        diags[0].starts_with("E0120 `use` of `level0` nests definitions deeper than 16"),
        "{diags:?}"
    );
    // A long chain is refused the same way, at the same depth.
    let (_, diags) = check(&chain_of_defs(2_000));
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert!(
        diags[0].starts_with("E0120 `use` of `level1983`"),
        "{diags:?}"
    );
}

#[test]
fn uses_that_multiply_are_refused_once() {
    // Each level uses the one below three times: ten levels stand for
    // 3^10 = 59 049 hills and 147 621 statements written out in all.
    let mut src = String::from("def d0(c: m) = hill at c radius 30 mm height 0.2 J\n");
    for k in 1..=10 {
        let below = k - 1;
        src.push_str(&format!(
            "def d{k}(c: m) = {{\n use a = d{below}(c)\n use b = d{below}(c)\n use c = d{below}(c)\n}}\n"
        ));
    }
    src.push_str("task t {\n    damper d 40 N*s/m\n    use many = d10((0.4 m, 0.2 m))\n}\n");
    let (_, diags) = check(&src);
    assert_eq!(diags.len(), 1, "{diags:?}");
    // The file writes 36 statements itself (the robot's and end-point's
    // included).
    assert_eq!(
        diags[0],
        "E0121 the `use`s of this file write out more than 100000 statements beyond its own 36"
    );
}

#[test]
fn a_parameter_shadows_a_let_only_inside_its_definition() {
    let p = primitives(
        "let c = (0.3 m, 0.2 m)
        def bump(c: m) = hill at c radius 30 mm height 0.2 J
        task t {
            use one = bump((0.5 m, 0.1 m))
            valley v at c stiffness 100 N/m
            use two = bump(c + (0.1 m, 0 m))
        }",
    );
    let centers: Vec<&Anchor> = p
        .iter()
        .filter_map(|p| match &p.kind {
            PrimKind::Hill {
                shape: Shape::Point { center },
                ..
            } => Some(center),
            _ => None,
        })
        .collect();
    assert_eq!(
        centers,
        [
            &Anchor::Fixed(vec![0.5, 0.1]),
            &Anchor::Fixed(vec![0.4, 0.2])
        ]
    );
    let PrimKind::Valley { target, .. } = &p[1].kind else {
        panic!("not a valley: {:?}", p[1].kind)
    };
    assert_eq!(*target, Target::Fixed(vec![0.3, 0.2]));
}
