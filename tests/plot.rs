//! `imp plot`: every kind renders for every example, and the SVGs hold what the
//! figures promise — well-formed XML, one arm per snapshot, contour levels with their
//! values, the names of valleys and hills, the stacked time panels.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Every example with the valley and hill names its potential map must label.
const EXAMPLES: &[(&str, &[&str])] = &[
    (
        "bearing_insertion",
        &["above", "bottom", "left_lip", "right_lip"],
    ),
    ("moving_invader", &["home", "ball_keepout"]),
    ("obstacle_avoidance", &["obstacle"]),
    ("panda_down", &["grasp"]),
    ("panda_place", &["above", "post", "set", "fixture"]),
    ("panda_reach", &["grasp", "fixture"]),
    ("panda_insert", &["peg"]),
    (
        "peg_in_hole",
        &[
            "above",
            "down",
            "guide",
            "home",
            "keep",
            "left",
            "right",
            "bottom",
            "bevel_left",
            "bevel_right",
        ],
    ),
    ("pick_and_place", &["over_part", "at_part", "below", "post"]),
    ("planar_end_angle", &["hold"]),
    ("redundant_arm", &["target"]),
    ("spherical_arm", &["drop", "post"]),
    ("target_acquisition", &["target"]),
    ("target_and_obstacle", &["goal", "rock"]),
    ("tolerance_gains", &["hold"]),
    ("ur5_carry", &["tool"]),
    ("wiping", &["top", "down", "hold"]),
];

/// The stroke colour of the arm's links (`canvas::ARM`) and of ellipses (`canvas::ELLIPSE`).
const ARM: &str = "#1F3A93";
const ELLIPSE: &str = "#008296";
/// The end-point path and the end-point's dot (`canvas::PATH`).
const PATH: &str = "#C81E2D";

/// Simulated time for the kinds that run the task, s: short, to keep the tests quick.
const DURATION: &str = "0.5";

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(format!("{name}.imp"))
}

fn out(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("plot-{name}"))
}

fn imp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .output()
        .expect("imp runs")
}

/// Plots `kind` of example `name` to an SVG and returns its text.
fn plot(name: &str, kind: &str, extra: &[&str]) -> String {
    // Tests run in parallel: every render gets a file of its own.
    static RENDERS: AtomicUsize = AtomicUsize::new(0);
    let n = RENDERS.fetch_add(1, Ordering::Relaxed);
    let output = out(&format!("{name}-{kind}-{n}.svg"));
    let file = example(name);
    let mut args = vec![
        "plot",
        file.to_str().expect("utf-8 path"),
        "--kind",
        kind,
        "-o",
        output.to_str().expect("utf-8 path"),
    ];
    args.extend_from_slice(extra);
    let result = imp(&args);
    assert!(
        result.status.success(),
        "imp plot {name} --kind {kind} failed:\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
    std::fs::read_to_string(&output).expect("the SVG was written")
}

/// The SVG's elements, after checking it parses as XML with an `svg` root.
fn parse(svg: &str) -> roxmltree::Document<'_> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc
}

fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

/// The arm snapshots drawn: one end-point dot (a circle filled in `canvas::PATH`'s
/// red) each. A view framed on the task may cut an arm's links into pieces, but the
/// end-point, on the framed path, is always inside.
fn arms(doc: &roxmltree::Document) -> usize {
    doc.descendants()
        .filter(|n| n.has_tag_name("circle") && n.attribute("fill") == Some(PATH))
        .count()
}

fn count(doc: &roxmltree::Document, tag: &str, stroke: &str) -> usize {
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute("stroke") == Some(stroke))
        .count()
}

#[test]
fn potential_maps_have_levels_and_named_targets_and_hills() {
    for (name, labels) in EXAMPLES {
        let svg = plot(name, "potential", &["--arrows"]);
        let doc = parse(&svg);
        let texts = texts(&doc);
        // Thirteen level values on each colour bar (twelve filled levels).
        let levels = texts
            .iter()
            .filter(|t| t.ends_with('J') && !t.starts_with("U ("))
            .count();
        let phases = texts.iter().filter(|t| t.starts_with("phase `")).count();
        assert!(phases >= 1, "{name}: no panel caption");
        assert_eq!(levels, 13 * phases, "{name}: level labels {texts:?}");
        let polygons = doc
            .descendants()
            .filter(|n| n.has_tag_name("polygon"))
            .count();
        assert!(polygons >= 12, "{name}: only {polygons} filled levels");
        let lines = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#000000"))
            .count();
        assert!(lines >= 11, "{name}: only {lines} contour lines");
        for label in *labels {
            assert!(
                texts.iter().any(|t| t == label),
                "{name}: `{label}` is not labelled; texts: {texts:?}"
            );
        }
    }
}

#[test]
fn the_reach_is_noted_as_dashed_only_where_it_is_drawn() {
    // The redundant arm reaches 1.2 m (links 0.2, 0.4 and 0.6 m); its map is framed
    // on the target at (0.6 m, 0.5 m), and no corner of it is 1 m from the base.
    let redundant = texts(&parse(&plot("redundant_arm", "potential", &[])));
    assert!(
        redundant
            .iter()
            .any(|t| t == "all of this view is within the arm's reach (1.2 m)"),
        "{redundant:?}"
    );
    assert!(
        !redundant.iter().any(|t| t.starts_with("dashed:")),
        "{redundant:?}"
    );
    // The pick and place's map reaches past 0.9 m at its top right corner.
    let pick = texts(&parse(&plot("pick_and_place", "potential", &[])));
    assert!(
        pick.iter().any(|t| t == "dashed: the arm's reach (0.9 m)"),
        "{pick:?}"
    );
}

#[test]
fn trajectories_draw_one_arm_per_snapshot() {
    for (name, _) in EXAMPLES {
        // A 0.5 s run records t = 0 … 0.5 s (the trace ends with the final
        // state): snapshots at 0, 0.1, … 0.5.
        let svg = plot(name, "trajectory", &["--duration", DURATION]);
        let doc = parse(&svg);
        assert_eq!(arms(&doc), 6, "{name}: arm snapshots");
        let texts = texts(&doc);
        assert!(texts.iter().any(|t| t == "end-point path"), "{name}");
        assert!(texts.iter().any(|t| t == "t = 0 s"), "{name}: {texts:?}");
    }
    // The default interval is Fig. 4's 100 ms; another interval changes the count.
    let svg = plot(
        "moving_invader",
        "trajectory",
        &["--duration", "1", "--interval", "0.25"],
    );
    let doc = parse(&svg);
    // 0, 0.25, 0.5, 0.75 and the final state at 1 s.
    assert_eq!(arms(&doc), 5);
    assert!(
        texts(&doc).iter().any(|t| t == "ball"),
        "the invader is named"
    );
}

#[test]
fn gyration_draws_ellipses_and_the_self_motion_of_the_redundant_arm() {
    for (name, _) in EXAMPLES {
        let svg = plot(
            name,
            "gyration",
            &["--duration", DURATION, "--interval", "0.1"],
        );
        let doc = parse(&svg);
        let ellipses = count(&doc, "polyline", ELLIPSE);
        let texts = texts(&doc);
        if matches!(*name, "redundant_arm" | "planar_end_angle") {
            // The 1:2:3 arms: six along the motion (0 … 0.5 s) and Fig. 5 b–d:
            // three configurations, one end-point.
            assert_eq!(ellipses, 6 + 3, "{name}");
            for panel in ["(b) q = (", "(c) q = (", "(d) q = ("] {
                assert!(texts.iter().any(|t| t.starts_with(panel)), "{texts:?}");
            }
            assert_eq!(arms(&doc), 6 + 3);
        } else {
            assert_eq!(ellipses, 6, "{name}");
        }
        assert!(
            texts.iter().any(|t| t.contains("semi-axes ∝ 1/√λ")),
            "{name}: the convention is stated"
        );
    }
}

#[test]
fn time_series_stack_four_panels_with_the_speed_bound() {
    for (name, _) in EXAMPLES {
        let svg = plot(name, "timeseries", &["--duration", DURATION]);
        let doc = parse(&svg);
        let texts = texts(&doc);
        // Each panel's unit is the one number style's choice for its values: a prefix
        // of the panel's SI unit (`mm`, `mJ`, …), one per panel.
        for (quantity, units) in [
            ("position error", &["m", "mm", "µm"][..]),
            ("interface force", &["N", "mN", "kN"][..]),
            ("speed |v|", &["m/s", "mm/s"][..]),
            ("total energy", &["J", "mJ", "µJ", "nJ", "kJ"][..]),
        ] {
            let title = texts
                .iter()
                .find(|t| t.starts_with(quantity))
                .unwrap_or_else(|| panic!("{name}: no `{quantity}` panel in {texts:?}"));
            assert!(
                units.iter().any(|u| *title == format!("{quantity} ({u})")),
                "{name}: `{title}`"
            );
        }
        assert!(texts.iter().any(|t| t.starts_with("phase `")), "{name}");
    }
    let bounded = texts(&parse(&plot(
        "target_acquisition",
        "timeseries",
        &["--duration", DURATION],
    )));
    assert!(
        bounded.iter().any(|t| t.starts_with("compiler's bound")),
        "{bounded:?}"
    );
    assert!(bounded.iter().any(|t| t.starts_with("declared limit")));
}

#[test]
fn phases_get_a_panel_each_and_one_can_be_chosen() {
    let all = texts(&parse(&plot("bearing_insertion", "potential", &[])));
    let captions: Vec<&String> = all.iter().filter(|t| t.starts_with("phase `")).collect();
    assert_eq!(captions.len(), 2, "{captions:?}");
    let one = texts(&parse(&plot(
        "bearing_insertion",
        "potential",
        &["--phase", "seat"],
    )));
    assert!(one.iter().any(|t| t.starts_with("phase `seat`")));
    assert!(!one.iter().any(|t| t.starts_with("phase `approach`")));
}

#[test]
fn output_is_deterministic() {
    let first = plot("target_and_obstacle", "trajectory", &["--duration", "0.3"]);
    let second = plot("target_and_obstacle", "trajectory", &["--duration", "0.3"]);
    assert!(first == second, "two renders differ");
}

#[test]
fn png_is_written_when_the_output_says_so() {
    let output = out("png-potential.png");
    let file = example("target_and_obstacle");
    let result = imp(&[
        "plot",
        file.to_str().expect("utf-8"),
        "--kind",
        "potential",
        "-o",
        output.to_str().expect("utf-8"),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let bytes = std::fs::read(&output).expect("written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bad_requests_are_usage_errors() {
    let file = example("target_acquisition");
    let file = file.to_str().expect("utf-8");
    let svg = out("bad.svg");
    let svg = svg.to_str().expect("utf-8");
    let cases: &[(&[&str], &str)] = &[
        (
            &["plot", file, "--kind", "potential", "-o", "out.pdf"],
            "cannot tell the format",
        ),
        (
            &[
                "plot",
                file,
                "--kind",
                "potential",
                "--phase",
                "nope",
                "-o",
                svg,
            ],
            "has no phase `nope`",
        ),
        (
            &[
                "plot",
                file,
                "--kind",
                "trajectory",
                "--interval",
                "0",
                "-o",
                svg,
            ],
            "E1005",
        ),
        (
            &[
                "plot",
                file,
                "--kind",
                "trajectory",
                "--plane",
                "xz",
                "-o",
                svg,
            ],
            "is planar",
        ),
        (
            &["plot", "no/such/file.imp", "--kind", "potential", "-o", svg],
            "cannot read",
        ),
        (
            &[
                "plot",
                file,
                "--kind",
                "potential",
                "-o",
                "no/such/dir/out.svg",
            ],
            "cannot write",
        ),
    ];
    for (args, message) in cases {
        let result = imp(args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
}

#[test]
fn three_dimensional_tasks_can_be_drawn_in_other_planes() {
    let svg = plot(
        "spherical_arm",
        "trajectory",
        &["--duration", "0.2", "--plane", "xz"],
    );
    let side = texts(&parse(&svg));
    assert!(side.iter().any(|t| t == "z (m)"), "{side:?}");
    // Shapes in space are projected onto the page: the legend says along which axis
    // (the Panda's part is set down beside its fixture, not in it).
    assert!(
        side.iter()
            .any(|t| t == "hills: shaded to their radius, seen along y"),
        "{side:?}"
    );
    let flat = texts(&parse(&plot(
        "target_and_obstacle",
        "trajectory",
        &["--duration", "0.2"],
    )));
    assert!(
        flat.iter().any(|t| t == "hills: shaded to their radius"),
        "{flat:?}"
    );
    let svg = plot("panda_reach", "potential", &["--slice-z", "0.05"]);
    let low = texts(&parse(&svg));
    assert!(low.iter().any(|t| t.contains("z = 50 mm")), "{low:?}");
}

#[test]
fn a_compiled_program_plots_like_its_source() {
    let ron = out("program.ron");
    let file = example("target_and_obstacle");
    let compiled = imp(&[
        "compile",
        file.to_str().expect("utf-8"),
        "-o",
        ron.to_str().expect("utf-8"),
    ]);
    assert!(compiled.status.success());
    let from_ron = out("from-ron.svg");
    let result = imp(&[
        "plot",
        ron.to_str().expect("utf-8"),
        "--kind",
        "potential",
        "-o",
        from_ron.to_str().expect("utf-8"),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let from_source = plot("target_and_obstacle", "potential", &[]);
    let from_ron = std::fs::read_to_string(&from_ron).expect("written");
    assert!(
        from_ron == from_source,
        "the .ron and the .imp draw differently"
    );
}

/// The box of every horizontal text of an SVG, px: left, top, right, bottom. The width
/// is estimated as the placer does (0.62 of the font size per character, which errs
/// wide for DejaVu Sans), the height as 1.2 font sizes; `dy` says where `y` sits.
fn text_boxes(doc: &roxmltree::Document) -> Vec<(String, [f64; 4])> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("transform").is_none())
        .filter_map(|n| {
            let text = n.text()?.trim().to_string();
            let number = |name: &str| n.attribute(name)?.parse::<f64>().ok();
            let (x, y, size) = (number("x")?, number("y")?, number("font-size")?);
            let width = 0.62 * size * text.chars().count() as f64;
            let height = 1.2 * size;
            let left = match n.attribute("text-anchor") {
                Some("middle") => x - width / 2.0,
                Some("end") => x - width,
                _ => x,
            };
            let top = match n.attribute("dy") {
                Some("0.76em") => y,
                Some("0.5ex") => y - height / 2.0,
                _ => y - height,
            };
            Some((text, [left, top, left + width, top + height]))
        })
        .collect()
}

/// The first two texts whose boxes intersect (by more than a pixel each way).
fn overlapping(doc: &roxmltree::Document) -> Option<(String, String)> {
    let boxes = text_boxes(doc);
    for (i, (a, p)) in boxes.iter().enumerate() {
        for (b, q) in &boxes[i + 1..] {
            if p[0] + 1.0 < q[2] && q[0] + 1.0 < p[2] && p[1] + 1.0 < q[3] && q[1] + 1.0 < p[3] {
                return Some((a.clone(), b.clone()));
            }
        }
    }
    None
}

#[test]
fn no_two_labels_of_a_map_or_a_trajectory_overlap() {
    for (name, _) in EXAMPLES {
        for (kind, extra) in [
            ("potential", &[][..]),
            ("trajectory", &["--duration", "2"][..]),
            ("timeseries", &["--duration", "1"][..]),
        ] {
            let svg = plot(name, kind, extra);
            let doc = parse(&svg);
            assert_eq!(overlapping(&doc), None, "{name} {kind}");
        }
    }
}

#[test]
fn many_phases_make_a_grid_not_a_strip() {
    let mut source = String::from(
        "robot arm = planar {\n    link upper length 0.5 m, mass 2 kg\n    link fore length 0.4 m, mass 1.5 kg\n}\nendpoint {\n    mass 2 kg\n}\ntask many {\n    damper air 30 N*s/m\n",
    );
    for i in 0..7 {
        source.push_str(&format!(
            "    phase p{i} for 0.1 s {{\n        valley v{i} at ({} m, 0.4 m) stiffness 300 N/m\n    }}\n",
            0.3 + 0.04 * f64::from(i)
        ));
    }
    source.push_str("}\nworld {\n    start q (6.14 deg, 76.26 deg)\n}\n");
    let file = out("many_phases.imp");
    std::fs::write(&file, source).expect("written");
    let svg = out("many_phases.svg");
    let result = imp(&[
        "plot",
        file.to_str().expect("utf-8"),
        "--kind",
        "potential",
        "-o",
        svg.to_str().expect("utf-8"),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let text = std::fs::read_to_string(&svg).expect("written");
    let doc = parse(&text);
    let size = |name: &str| -> f64 {
        doc.root_element()
            .attribute(name)
            .and_then(|v| v.parse().ok())
            .expect("a size")
    };
    let aspect = size("width") / size("height");
    assert!((0.5..=2.6).contains(&aspect), "7 panels at {aspect}:1");
    assert_eq!(
        texts(&doc)
            .iter()
            .filter(|t| t.starts_with("phase `"))
            .count(),
        7
    );
    assert_eq!(overlapping(&doc), None);
    // Seven phases of 0.1 s: their names share three rows above the panels, and
    // still no two texts overlap.
    let series = out("many_phases-timeseries.svg");
    let result = imp(&[
        "plot",
        file.to_str().expect("utf-8"),
        "--kind",
        "timeseries",
        "-o",
        series.to_str().expect("utf-8"),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let text = std::fs::read_to_string(&series).expect("written");
    let doc = parse(&text);
    assert_eq!(overlapping(&doc), None);
    assert_eq!(text_over_data(&doc), None, "seven phases timeseries");
    let named = texts(&doc)
        .iter()
        .filter(|t| (0..7).any(|i| t.contains(&format!("`p{i}`")) || **t == format!("{}", i + 1)))
        .count();
    assert!(
        named >= 7,
        "every phase is named or numbered: {:?}",
        texts(&doc)
    );
    // The seven valleys' errors in seven colours.
    let right = plotting_right(&doc);
    let mut colours: Vec<String> = time_legend(&doc, right)
        .into_iter()
        .filter(|(t, ..)| (0..7).any(|i| *t == format!("v{i} (p{i})")))
        .filter_map(|(.., mark)| mark)
        .collect();
    assert_eq!(colours.len(), 7, "{colours:?}");
    colours.sort();
    colours.dedup();
    assert_eq!(colours.len(), 7, "seven valleys in {colours:?}");
}

#[test]
fn time_series_show_force_components_and_hill_distances_with_radii() {
    let obstacle = texts(&parse(&plot(
        "target_and_obstacle",
        "timeseries",
        &["--duration", DURATION],
    )));
    for wanted in ["|F_int|", "F_x", "F_y", "rock", "hill surface (core): 0 m"] {
        assert!(
            obstacle.iter().any(|t| t == wanted),
            "no `{wanted}` in {obstacle:?}"
        );
    }
    assert!(
        obstacle
            .iter()
            .any(|t| t.starts_with("distance to hills (")),
        "{obstacle:?}"
    );
    assert!(
        obstacle
            .iter()
            .any(|t| t.starts_with("radius of `rock`: 0.12 m")
                || t.starts_with("radius of `rock`: 120 mm")),
        "{obstacle:?}"
    );
    // An invader's hill moves with it: its distance is drawn too, with its radius.
    let invader = texts(&parse(&plot(
        "moving_invader",
        "timeseries",
        &["--duration", DURATION],
    )));
    for wanted in ["ball_keepout", "hill surface (core): 0 m"] {
        assert!(
            invader.iter().any(|t| t == wanted),
            "no `{wanted}` in {invader:?}"
        );
    }
    assert!(
        invader
            .iter()
            .any(|t| t.starts_with("radius of `ball_keepout`: 80 mm")
                || t.starts_with("radius of `ball_keepout`: 0.08 m")),
        "{invader:?}"
    );
}

#[test]
fn each_hill_radius_is_dashed_in_the_colour_of_its_distance() {
    // Three hills of radii 40, 50 and 60 mm: drawn in one hill colour, their radius
    // lines made one orange band (the Panda's gallery figure) that named none of them.
    let body = "    valley goal at (0.6 m, 0.3 m) stiffness 300 N/m\n    hill a at (0.45 m, 0.45 m) radius 40 mm height 0.2 J\n    hill b at (0.3 m, 0.2 m) radius 50 mm height 0.2 J\n    hill c at (0.7 m, 0.5 m) radius 60 mm height 0.2 J\n";
    let source = planar_task(body, "    duration 0.5 s\n");
    let svg = plot_source("three_radii", &source, "timeseries", &[]);
    let doc = parse(&svg);
    let right = plotting_right(&doc);
    let legend = time_legend(&doc, right);
    let stroke = |text: &str| -> String {
        legend
            .iter()
            .find(|(t, ..)| t == text || t.starts_with(&format!("{text}: ")))
            .and_then(|(.., mark)| mark.clone())
            .unwrap_or_else(|| panic!("no marked legend entry `{text}` in {legend:?}"))
    };
    let mut radii: Vec<String> = Vec::new();
    for hill in ["a", "b", "c"] {
        let radius = stroke(&format!("radius of `{hill}`"));
        assert_eq!(
            radius,
            stroke(hill),
            "`{hill}`: its radius and its distance"
        );
        // Dashed: several short pieces of that colour, not one line.
        let pieces = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(&radius))
            .filter(|n| polyline_points(n).len() == 2)
            .count();
        assert!(pieces > 10, "`{hill}`: {pieces} pieces");
        radii.push(radius);
    }
    radii.sort();
    radii.dedup();
    assert_eq!(radii.len(), 3, "three radii in three colours: {radii:?}");
    assert_layout(&doc, "three radii");
}

#[test]
fn a_guard_clearance_is_drawn_beside_the_hill_distances() {
    // The arm held at its start: the end-point (0.55 m, 0.45 m) at the valley, no
    // gravity, the hill out of reach of the end-point and of the guard. The elbow is at
    // 0.5 m · (cos 6.14°, sin 6.14°) = (0.49713, 0.05348) m, so the guard sphere of
    // 30 mm there clears the point hill at (0.6 m, 0 m) by |elbow − hill| − 30 mm =
    // 0.11594 − 0.03 = 85.94 mm, all along.
    let body = "    valley goal at (0.55 m, 0.45 m) stiffness 300 N/m\n    hill rock at (0.6 m, 0 m) radius 80 mm height 0.2 J\n    guard elbow link 1 radius 30 mm\n";
    let source = planar_task(body, "    duration 0.3 s\n");
    let svg = plot_source("guarded", &source, "timeseries", &[]);
    let doc = parse(&svg);
    let panels = time_panels(&doc);
    let (top, bottom, title) = panels
        .iter()
        .find(|(_, _, title)| title.starts_with("distance to hills ("))
        .cloned()
        .unwrap_or_else(|| panic!("no distance panel in {panels:?}"));
    let unit = match title.as_str() {
        "distance to hills (m)" => 1.0,
        "distance to hills (mm)" => 1e-3,
        other => panic!("the distance panel in `{other}`"),
    };
    // The y axis: tick values against their heights, px.
    let ticks: Vec<(f64, f64)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("text-anchor") == Some("end"))
        .filter_map(|n| {
            let y: f64 = n.attribute("y")?.parse().ok()?;
            let value: f64 = n.text()?.trim().parse().ok()?;
            (y > top - 2.0 && y < bottom + 2.0).then_some((value, y))
        })
        .collect();
    assert!(ticks.len() >= 2, "{ticks:?}");
    let (a, b) = (ticks[0], ticks[ticks.len() - 1]);
    let value_at = |py: f64| unit * (a.0 + (py - a.1) * (b.0 - a.0) / (b.1 - a.1));
    let right = plotting_right(&doc);
    let legend = time_legend(&doc, right);
    let stroke = legend
        .iter()
        .find(|(t, ..)| t == "guard `elbow`")
        .and_then(|(.., mark)| mark.clone())
        .unwrap_or_else(|| panic!("no guard in the legend {legend:?}"));
    let heights: Vec<f64> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(&stroke))
        .map(|n| polyline_points(&n))
        .filter(|p| {
            p.len() > 2
                && p.iter()
                    .all(|(x, y)| *x <= right && *y > top && *y < bottom)
        })
        .flatten()
        .map(|(_, y)| y)
        .collect();
    assert!(!heights.is_empty(), "no guard curve in {stroke}");
    for y in heights {
        let clearance = value_at(y);
        assert!(
            (clearance - 0.08594).abs() < 0.001,
            "the guard clears the hill by {clearance} m"
        );
    }
}

#[test]
fn a_view_can_be_asked_for_and_a_bad_one_is_refused() {
    let svg = plot(
        "target_and_obstacle",
        "potential",
        &["--view", "-0.1,0.1,0.6,0.6"],
    );
    let ticks: Vec<f64> = texts(&parse(&svg))
        .iter()
        .filter_map(|t| t.parse().ok())
        .collect();
    // The view is widened to the map's aspect about its centre, never beyond it by much.
    assert!(ticks.len() >= 8, "{ticks:?}");
    assert!(
        ticks.iter().all(|t| (-0.25..=0.75).contains(t)),
        "{ticks:?}"
    );
    assert!(svg != plot("target_and_obstacle", "potential", &[]));
    let file = example("target_and_obstacle");
    for bad in ["1,2,3", "0,0,0,1", "a,b,c,d", "0,0,1,inf"] {
        let result = imp(&[
            "plot",
            file.to_str().expect("utf-8"),
            "--kind",
            "potential",
            "--view",
            bad,
            "-o",
            out("bad-view.svg").to_str().expect("utf-8"),
        ]);
        assert_eq!(result.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&result.stderr).contains("is not a region"));
    }
}

#[test]
fn a_long_run_gets_a_readable_number_of_snapshots() {
    let svg = plot("moving_invader", "trajectory", &["--duration", "8"]);
    let arms = arms(&parse(&svg));
    assert!((5..=17).contains(&arms), "{arms} arms for 8 s");
}

/// The kind of a horizontal text, from how the figures set it: names placed by the
/// label placer (13 px, top-left anchored), legend lines (12 px, top-left anchored,
/// below the chart), or anything else (ticks, captions, axis names, colour bars).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    Label,
    Legend,
    Other,
}

fn role(node: &roxmltree::Node) -> Role {
    let size: f64 = node
        .attribute("font-size")
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let top_left =
        node.attribute("text-anchor") == Some("start") && node.attribute("dy") == Some("0.76em");
    let text = node.text().unwrap_or("").trim();
    if !top_left || text.starts_with("U (") {
        Role::Other
    } else if (size - 13.0 / 1.24).abs() < 1e-6 {
        Role::Label
    } else if (size - 12.0 / 1.24).abs() < 1e-6 {
        Role::Legend
    } else {
        Role::Other
    }
}

/// The boxes of the texts of one role, px.
fn boxes_of(doc: &roxmltree::Document, wanted: Role) -> Vec<(String, [f64; 4])> {
    let roles: Vec<Role> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("transform").is_none())
        .filter(|n| n.text().is_some())
        .filter(|n| {
            let number = |name: &str| n.attribute(name).and_then(|v| v.parse::<f64>().ok());
            number("x").is_some() && number("y").is_some() && number("font-size").is_some()
        })
        .map(|n| role(&n))
        .collect();
    text_boxes(doc)
        .into_iter()
        .zip(roles)
        .filter(|(_, r)| *r == wanted)
        .map(|(b, _)| b)
        .collect()
}

/// The stroke colours of drawn data: arm, path (and the compiler's bounds), hills,
/// invaders, walls (and declared limits), targets, ellipses, and the time series'
/// eight curve colours.
const DATA_STROKES: &[&str] = &[
    "#1F3A93", "#C81E2D", "#D66018", "#7828A0", "#464646", "#006E3C", "#008296", "#1F77B4",
    "#2CA02C", "#9467BD", "#FF7F0E", "#8C564B", "#17BECF", "#E377C2", "#BCBD22",
];

/// Every segment of a drawn data line, px: the strokes above, and the contour lines
/// (black at 0.55 opacity; the axes are black at full opacity).
fn data_segments(doc: &roxmltree::Document) -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("polyline")) {
        let stroke = n.attribute("stroke").unwrap_or("");
        let contour = stroke == "#000000" && n.attribute("opacity") == Some("0.55");
        if !(contour || DATA_STROKES.contains(&stroke)) {
            continue;
        }
        let points: Vec<(f64, f64)> = n
            .attribute("points")
            .unwrap_or("")
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect();
        for w in points.windows(2) {
            out.push([w[0].0, w[0].1, w[1].0, w[1].1]);
        }
    }
    out
}

/// Whether a segment passes through the inside of a box shrunk by a pixel each way
/// (sampled finely: an independent check of the placer's clipping).
fn segment_in_box(s: &[f64; 4], b: &[f64; 4]) -> bool {
    let inner = [b[0] + 1.0, b[1] + 1.0, b[2] - 1.0, b[3] - 1.0];
    let length = (s[2] - s[0]).hypot(s[3] - s[1]);
    let steps = (length * 2.0).ceil().max(1.0) as usize;
    (0..=steps).any(|i| {
        let t = i as f64 / steps as f64;
        let (x, y) = (s[0] + t * (s[2] - s[0]), s[1] + t * (s[3] - s[1]));
        x > inner[0] && x < inner[2] && y > inner[1] && y < inner[3]
    })
}

/// The first text drawn over data, if any: placed names, legend lines, phase names,
/// ticks, captions — every horizontal text of the figure.
fn text_over_data(doc: &roxmltree::Document) -> Option<String> {
    let segments = data_segments(doc);
    for (text, b) in text_boxes(doc) {
        if let Some(s) = segments.iter().find(|s| segment_in_box(s, &b)) {
            return Some(format!("`{text}` at {b:?} crosses {s:?}"));
        }
    }
    None
}

/// The bounding boxes of filled polygons (shaded levels, hills, walls), px.
fn fills(doc: &roxmltree::Document) -> Vec<[f64; 4]> {
    doc.descendants()
        .filter(|n| n.has_tag_name("polygon"))
        .filter_map(|n| {
            let points: Vec<(f64, f64)> = n
                .attribute("points")?
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            let fold = |f: fn(f64, f64) -> f64, start: f64, pick: fn(&(f64, f64)) -> f64| {
                points.iter().map(pick).fold(start, f)
            };
            Some([
                fold(f64::min, f64::INFINITY, |p| p.0),
                fold(f64::min, f64::INFINITY, |p| p.1),
                fold(f64::max, f64::NEG_INFINITY, |p| p.0),
                fold(f64::max, f64::NEG_INFINITY, |p| p.1),
            ])
        })
        .collect()
}

fn aspect(doc: &roxmltree::Document) -> f64 {
    let size = |name: &str| -> f64 {
        doc.root_element()
            .attribute(name)
            .and_then(|v| v.parse().ok())
            .expect("a size")
    };
    size("width") / size("height")
}

/// The layout rules of issue 15 §1 on one figure: a bounded aspect ratio, no two
/// texts overlapping, no label or legend line over a data line, legends outside
/// every shaded area.
fn assert_layout(doc: &roxmltree::Document, what: &str) {
    let ratio = aspect(doc);
    assert!((1.0 / 3.0..=3.0).contains(&ratio), "{what}: aspect {ratio}");
    assert_eq!(overlapping(doc), None, "{what}: overlapping texts");
    assert_eq!(text_over_data(doc), None, "{what}");
    let shaded = fills(doc);
    for (text, b) in boxes_of(doc, Role::Legend) {
        let (cx, cy) = ((b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0);
        assert!(
            !shaded
                .iter()
                .any(|f| cx > f[0] && cx < f[2] && cy > f[1] && cy < f[3]),
            "{what}: the legend line `{text}` sits on shaded data"
        );
    }
}

#[test]
fn every_example_keeps_labels_off_the_data_and_legends_outside_it() {
    for (name, _) in EXAMPLES {
        for (kind, extra) in [
            ("potential", &[][..]),
            ("trajectory", &["--duration", "2"][..]),
            ("gyration", &["--duration", "1"][..]),
        ] {
            let svg = plot(name, kind, extra);
            let doc = parse(&svg);
            assert_layout(&doc, &format!("{name} {kind}"));
            let legends = boxes_of(&doc, Role::Legend);
            assert!(!legends.is_empty(), "{name} {kind}: no legend");
        }
        // Time series: the aspect, no overlap, and no text on a curve or a reference
        // line (their names sit in strips and columns of their own).
        let svg = plot(name, "timeseries", &["--duration", "1"]);
        let doc = parse(&svg);
        let ratio = aspect(&doc);
        assert!((1.0 / 3.0..=3.0).contains(&ratio), "{name}: aspect {ratio}");
        assert_eq!(overlapping(&doc), None, "{name} timeseries");
        assert_eq!(text_over_data(&doc), None, "{name} timeseries");
    }
}

#[test]
fn the_committed_gallery_keeps_the_layout_rules() {
    // The README's figures, as committed (`scripts/regenerate.sh` draws them from
    // full-length runs, which the tests above cut short): every rule of the time
    // series, and of the other figures `assert_layout`.
    let mut figures: Vec<PathBuf> = std::fs::read_dir("docs/img")
        .expect("docs/img")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    figures.sort();
    assert_eq!(figures.len(), 20, "{figures:?}");
    for figure in figures {
        let what = figure.display().to_string();
        let svg = std::fs::read_to_string(&figure).expect("a figure");
        let doc = parse(&svg);
        if what.ends_with("-timeseries.svg") {
            let ratio = aspect(&doc);
            assert!((1.0 / 3.0..=3.0).contains(&ratio), "{what}: aspect {ratio}");
            assert_eq!(overlapping(&doc), None, "{what}");
            assert_eq!(text_over_data(&doc), None, "{what}");
        } else {
            assert_layout(&doc, &what);
        }
    }
}

/// Writes a generated task and plots `kind` of it with `extra` flags.
fn plot_source(name: &str, source: &str, kind: &str, extra: &[&str]) -> String {
    let file = out(&format!("{name}.imp"));
    std::fs::write(&file, source).expect("written");
    let svg = out(&format!("{name}-{kind}.svg"));
    let mut args = vec![
        "plot",
        file.to_str().expect("utf-8"),
        "--kind",
        kind,
        "-o",
        svg.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    let result = imp(&args);
    assert!(
        result.status.success(),
        "{name} {kind}: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    std::fs::read_to_string(&svg).expect("written")
}

/// A planar arm's task: a header, then `body` inside the task, then the world.
fn planar_task(body: &str, world: &str) -> String {
    format!(
        "robot arm = planar {{\n    link upper length 0.5 m, mass 2 kg\n    link fore length 0.4 m, mass 1.5 kg\n}}\nendpoint {{\n    mass 2 kg\n}}\ntask generated {{\n    damper air 30 N*s/m\n{body}}}\nworld {{\n    start q (6.14 deg, 76.26 deg)\n{world}}}\n"
    )
}

#[test]
fn a_generated_task_of_nine_phases_keeps_the_layout_rules() {
    let mut body = String::new();
    for i in 0..9 {
        body.push_str(&format!(
            "    phase step_{i} for 0.3 s {{\n        valley v{i} at ({} m, {} m) stiffness 400 N/m\n    }}\n",
            0.35 + 0.03 * f64::from(i),
            0.35 + 0.02 * f64::from(i % 3)
        ));
    }
    body.push_str("    hill rock at (0.45 m, 0.5 m) radius 50 mm height 0.5 J\n");
    let source = planar_task(&body, "");
    for kind in ["potential", "trajectory", "gyration"] {
        let svg = plot_source("nine_phases", &source, kind, &[]);
        let doc = parse(&svg);
        assert_layout(&doc, &format!("nine phases {kind}"));
    }
    let svg = plot_source("nine_phases", &source, "timeseries", &[]);
    let doc = parse(&svg);
    assert_eq!(overlapping(&doc), None);
    assert_eq!(text_over_data(&doc), None, "nine phases timeseries");
    let ratio = aspect(&doc);
    assert!(
        (1.0 / 3.0..=3.0).contains(&ratio),
        "timeseries aspect {ratio}"
    );
}

#[test]
fn a_generated_run_of_thirty_seconds_draws_a_bounded_number_of_snapshots() {
    let body = "    phase out for 10 s {\n        valley far at (0.3 m, 0.5 m) stiffness 200 N/m\n    }\n    phase back for 20 s {\n        valley near at (0.6 m, 0.3 m) stiffness 200 N/m\n    }\n";
    let source = planar_task(body, "    duration 30 s\n");
    let svg = plot_source("long_run", &source, "trajectory", &[]);
    let doc = parse(&svg);
    let drawn = arms(&doc);
    assert!((6..=17).contains(&drawn), "{drawn} arms for 30 s");
    assert_layout(&doc, "30 s trajectory");
    let svg = plot_source("long_run", &source, "gyration", &[]);
    let doc = parse(&svg);
    let ellipses = count(&doc, "polyline", ELLIPSE);
    assert!((2..=17).contains(&ellipses), "{ellipses} ellipses for 30 s");
    // 30 s / 8 is 3.75 s, written as the round step above it.
    assert!(
        texts(&doc)
            .iter()
            .any(|t| t.ends_with("along the motion, every 5 s")),
        "{:?}",
        texts(&doc)
    );
    assert_layout(&doc, "30 s gyration");
    // An explicit interval still wins: every second, 0 … 30 s.
    let svg = plot_source("long_run", &source, "trajectory", &["--interval", "1"]);
    assert_eq!(arms(&parse(&svg)), 31, "one arm a second for 30 s");
}

/// The horizontal extent (left and right, px) of every element `wanted` picks out, by
/// its `points`, from left to right.
fn x_extents(
    doc: &roxmltree::Document,
    wanted: impl Fn(&roxmltree::Node) -> bool,
) -> Vec<(f64, f64)> {
    let mut extents: Vec<(f64, f64)> = doc
        .descendants()
        .filter(|n| wanted(n))
        .filter_map(|n| {
            let xs = n
                .attribute("points")?
                .split_whitespace()
                .filter_map(|p| p.split_once(',')?.0.parse::<f64>().ok());
            Some(xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            }))
        })
        .collect();
    extents.sort_by(|a, b| a.0.total_cmp(&b.0));
    extents
}

#[test]
fn a_ten_millimetre_hole_is_framed_so_that_it_can_be_seen() {
    // A peg's target at the bottom of a 10 mm gap between two box-shaped lips.
    let body = "    valley bottom at (0.5 m, 0.3 m) stiffness 500 N/m\n    hill left_lip box at (0.49 m, 0.31 m) size (10 mm, 20 mm) radius 2 mm height 0.2 J\n    hill right_lip box at (0.51 m, 0.31 m) size (10 mm, 20 mm) radius 2 mm height 0.2 J\n";
    let source = planar_task(body, "");
    let svg = plot_source("tiny_hole", &source, "potential", &[]);
    let doc = parse(&svg);
    assert_layout(&doc, "10 mm hole potential");
    // The lips' bodies (thick hill strokes): the gap between them is wide on the page.
    let bodies = x_extents(&doc, |n| {
        n.has_tag_name("polyline")
            && n.attribute("stroke") == Some("#D66018")
            && n.attribute("stroke-width") == Some("3")
    });
    assert_eq!(bodies.len(), 2, "two lips outlined: {bodies:?}");
    let gap = bodies[1].0 - bodies[0].1;
    // Framed on the features (a fifth of the reach across at least), the hole is
    // about 27 px wide, where the arm's whole reach would make it 6 px.
    assert!(gap >= 20.0, "the 10 mm hole is {gap} px wide");

    // The trajectory is framed on the features and the end-point's path, not on the
    // arm (whose base, 0.5 m away, would shrink the hole to 9 px): the lips' bodies
    // (polygons shaded at 0.45) leave a gap of at least 20 px.
    let svg = plot_source("tiny_hole", &source, "trajectory", &[]);
    let doc = parse(&svg);
    assert_layout(&doc, "10 mm hole trajectory");
    let bodies = x_extents(&doc, |n| {
        n.has_tag_name("polygon")
            && n.attribute("fill") == Some("#D66018")
            && n.attribute("opacity") == Some("0.45")
    });
    assert_eq!(bodies.len(), 2, "two lips shaded: {bodies:?}");
    let gap = bodies[1].0 - bodies[0].1;
    assert!(
        gap >= 20.0,
        "the 10 mm hole is {gap} px wide in the trajectory"
    );
    // A `--view` still wins: the whole reach makes the hole a few pixels.
    let svg = plot_source(
        "tiny_hole",
        &source,
        "trajectory",
        &["--view", "-0.9,-0.9,0.9,0.9"],
    );
    let doc = parse(&svg);
    let widths: Vec<f64> = x_extents(&doc, |n| {
        n.has_tag_name("polygon") && n.attribute("opacity") == Some("0.45")
    })
    .iter()
    .map(|(lo, hi)| hi - lo)
    .collect();
    assert!(
        !widths.is_empty() && widths.iter().all(|w| *w < 10.0),
        "a 10 mm lip in a 1.8 m view: {widths:?} px"
    );
}

#[test]
fn a_body_is_outlined_for_every_hill_with_an_inside_and_no_other() {
    // Shapes with an inside (language reference, "hill"): a sphere with a core, a box.
    // A point and a segment have none, so the map draws no body for them.
    let body = "    valley goal at (0.5 m, 0.1 m) stiffness 300 N/m\n    hill p at (0.3 m, 0.3 m) radius 40 mm height 0.2 J\n    hill s sphere at (0.5 m, 0.3 m) core 20 mm radius 40 mm height 0.2 J\n    hill r segment from (0.25 m, 0.5 m) to (0.35 m, 0.5 m) radius 30 mm height 0.2 J\n    hill c box at (0.5 m, 0.5 m) size (60 mm, 40 mm) radius 20 mm height 0.2 J\n";
    let source = planar_task(body, "");
    let svg = plot_source("bodies", &source, "potential", &[]);
    let doc = parse(&svg);
    let bodies = x_extents(&doc, |n| {
        n.has_tag_name("polyline")
            && n.attribute("stroke") == Some("#D66018")
            && n.attribute("stroke-width") == Some("3")
    });
    // Both bodies are centred at x = 0.5 m: the sphere 40 mm across, the box 60 mm.
    assert_eq!(
        bodies.len(),
        2,
        "the sphere's and the box's bodies: {bodies:?}"
    );
    let widths: Vec<f64> = bodies.iter().map(|(lo, hi)| hi - lo).collect();
    let middles: Vec<f64> = bodies.iter().map(|(lo, hi)| (lo + hi) / 2.0).collect();
    assert!((middles[0] - middles[1]).abs() < 2.0, "{bodies:?}");
    let ratio = widths[0].max(widths[1]) / widths[0].min(widths[1]);
    assert!((ratio - 1.5).abs() < 0.1, "60 mm against 40 mm: {widths:?}");
    assert_layout(&doc, "hill bodies");
}

#[test]
fn a_hill_at_another_height_than_the_goal_gets_a_slice_of_its_own() {
    // The goal at z = 0.6 m; a post whose field spans z 0.89 … 1.01 m, and a box
    // hill cut by the goal's slice.
    let source = "robot boom = spherical {\n    height 0.5 m\n    travel (0.3 m, 1.0 m)\n    column mass 8 kg, inertia 0.2 kg*m^2\n    boom mass 4 kg, length 1.0 m\n}\nendpoint {\n    mass 4 kg\n}\ntask t {\n    valley goal at (0.5 m, 0.3 m, 0.6 m) stiffness 400 N/m\n    hill post at (0.3 m, 0.4 m, 0.95 m) radius 60 mm height 0.5 J\n    hill crate box at (0.6 m, 0 m, 0.6 m) size (0.1 m, 0.1 m, 0.1 m) radius 30 mm height 0.5 J\n    damper air 80 N*s/m\n}\nworld {\n    start q (0 deg, 20 deg, 0.5 m)\n}\n";
    let svg = plot_source("high_post", source, "potential", &[]);
    let doc = parse(&svg);
    let texts = texts(&doc);
    let captions: Vec<&String> = texts.iter().filter(|t| t.starts_with("phase `")).collect();
    assert_eq!(captions.len(), 2, "{captions:?}");
    assert!(captions[0].ends_with("z = 0.6 m"), "{captions:?}");
    assert!(captions[1].ends_with("z = 0.95 m"), "{captions:?}");
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("not cut by this slice: `post` (z 0.89 to 1.01 m)")),
        "{texts:?}"
    );
    assert!(
        texts
            .iter()
            .any(|t| t == "a slice through `post`, which the goal's slice misses"),
        "{texts:?}"
    );
    assert!(texts.iter().any(|t| t == "post") && texts.iter().any(|t| t == "crate"));
    assert_layout(&doc, "high post");
}

/// The points of every polyline of one stroke colour, px.
fn stroke_points(doc: &roxmltree::Document, stroke: &str) -> Vec<(f64, f64)> {
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(stroke))
        .flat_map(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn every_trajectory_draws_the_arm_inside_the_chart_only() {
    // The panda_reach trajectory ran off the right edge of the image. The view is
    // framed on the task, so it may cut the arm, but only at the chart's edge: the
    // plotting area runs from the y labels (10 + 58 px) to the right margin (10 px).
    for (name, _) in EXAMPLES {
        let svg = plot(name, "trajectory", &["--duration", "2"]);
        let doc = parse(&svg);
        let width: f64 = doc
            .root_element()
            .attribute("width")
            .and_then(|w| w.parse().ok())
            .expect("a width");
        let arm = stroke_points(&doc, ARM);
        assert!(!arm.is_empty(), "{name}: no arm");
        for (x, _) in arm {
            assert!(
                (67.0..=width - 9.0).contains(&x),
                "{name}: an arm point at x = {x} px leaves the chart"
            );
        }
    }
}

#[test]
fn time_series_legends_sit_beside_the_data_and_a_far_bound_is_named_off_scale() {
    // moving_invader's speed bound (about 0.97 m/s) would flatten a curve that stays
    // far below it: the axis follows the data and the legend says so.
    let svg = plot("moving_invader", "timeseries", &["--duration", "1"]);
    let doc = parse(&svg);
    let texts = texts(&doc);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("compiler's bound") && t.ends_with("off scale")),
        "{texts:?}"
    );
    // Every data curve ends left of every legend entry.
    let right = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("opacity") != Some("0.05"))
        .flat_map(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| p.split_once(',')?.0.parse::<f64>().ok())
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    for entry in ["|v|", "energy", "|F_int|"] {
        let x = doc
            .descendants()
            .find(|n| n.has_tag_name("text") && n.text().map(str::trim) == Some(entry))
            .and_then(|n| n.attribute("x")?.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no legend entry `{entry}`"));
        assert!(
            x > right,
            "`{entry}` at {x} px is over data reaching {right} px"
        );
    }
}

/// Points of a polyline, px.
fn polyline_points(n: &roxmltree::Node) -> Vec<(f64, f64)> {
    n.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// The stacked panels of a time series, top to bottom: the top and bottom of each
/// plotting area (where the phases are shaded, px) and the panel's axis title.
fn time_panels(doc: &roxmltree::Document) -> Vec<(f64, f64, String)> {
    // The phase shades of `timeseries::draw_panel`, alternating blue and sand.
    const SHADES: [&str; 2] = ["#788CC8", "#C8A05A"];
    let mut bands: Vec<(f64, f64)> = Vec::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("rect")) {
        if !SHADES.contains(&n.attribute("fill").unwrap_or("")) {
            continue;
        }
        let number = |name: &str| n.attribute(name).and_then(|v| v.parse::<f64>().ok());
        if let (Some(y), Some(h)) = (number("y"), number("height"))
            && !bands.iter().any(|b| (b.0 - y).abs() < 0.5)
        {
            bands.push((y, y + h));
        }
    }
    bands.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Axis titles are the rotated texts; each sits beside its panel's middle.
    let titles: Vec<(f64, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("transform").is_some())
        .filter_map(|n| {
            let y = n.attribute("y")?.parse().ok()?;
            Some((y, n.text()?.trim().to_string()))
        })
        .collect();
    bands
        .into_iter()
        .map(|(top, bottom)| {
            let title = titles
                .iter()
                .find(|(y, _)| *y > top && *y < bottom)
                .map(|(_, t)| t.clone())
                .unwrap_or_default();
            (top, bottom, title)
        })
        .collect()
}

/// The right edge of a time series' plotting areas (where the phases are shaded), px:
/// its legends lie beyond it.
fn plotting_right(doc: &roxmltree::Document) -> f64 {
    doc.descendants()
        .filter(|n| n.has_tag_name("rect"))
        .filter(|n| matches!(n.attribute("fill"), Some("#788CC8" | "#C8A05A")))
        .filter_map(|n| {
            let x: f64 = n.attribute("x")?.parse().ok()?;
            let w: f64 = n.attribute("width")?.parse().ok()?;
            Some(x + w)
        })
        .fold(0.0, f64::max)
}

/// The legend entries of a time series: text, its left x and its middle y (px), and
/// the stroke of the mark drawn before it (none for a note).
fn time_legend(doc: &roxmltree::Document, right: f64) -> Vec<(String, f64, f64, Option<String>)> {
    let marks: Vec<(Vec<(f64, f64)>, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| {
            (
                polyline_points(&n),
                n.attribute("stroke").unwrap_or("").to_string(),
            )
        })
        .filter(|(p, _)| p.len() == 2)
        .collect();
    doc.descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("transform").is_none())
        .filter(|n| {
            n.attribute("dy") == Some("0.5ex") && n.attribute("text-anchor") == Some("start")
        })
        .filter_map(|n| {
            let (x, y): (f64, f64) = (
                n.attribute("x")?.parse().ok()?,
                n.attribute("y")?.parse().ok()?,
            );
            if x <= right {
                return None;
            }
            // A line from 24 px before the text to 6 px before it, or two dashes of
            // it (the first ending 18 px before the text), or a tick 15 px before it.
            let mark = marks.iter().find(|(p, _)| {
                let level = (p[0].1 - y).abs() < 1.0 && (p[1].1 - y).abs() < 1.0;
                let from = (p[0].0 - (x - 24.0)).abs() < 1.0;
                let line = from && (p[1].0 - (x - 6.0)).abs() < 1.0 && level;
                let dash = from && (p[1].0 - (x - 18.0)).abs() < 1.0 && level;
                let tick = (p[0].0 - (x - 15.0)).abs() < 1.0
                    && (p[1].0 - (x - 15.0)).abs() < 1.0
                    && ((p[0].1 + p[1].1) / 2.0 - y).abs() < 1.0;
                line || dash || tick
            });
            Some((
                n.text()?.trim().to_string(),
                x,
                y,
                mark.map(|(_, s)| s.clone()),
            ))
        })
        .collect()
}

/// Label against data in the time series of `svg`: every legend entry sits beside the
/// panel `panel_of` names for it (by the start of its axis title), its mark's colour is
/// a curve or a reference line drawn inside that same panel, and every phase name in
/// the strip starts at its own phase's start line. `phases` are the run's phases that
/// lasted, in order.
fn assert_labels_at_their_data(
    svg: &str,
    what: &str,
    phases: &[String],
    panel_of: &dyn Fn(&str) -> Option<&'static str>,
) {
    let doc = parse(svg);
    let panels = time_panels(&doc);
    assert!(panels.len() >= 4, "{what}: panels {panels:?}");
    let right = plotting_right(&doc);
    let curves: Vec<(Vec<(f64, f64)>, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| {
            (
                polyline_points(&n),
                n.attribute("stroke").unwrap_or("").to_string(),
            )
        })
        .filter(|(p, _)| !p.is_empty() && p.iter().all(|(x, _)| *x <= right + 1.0))
        .collect();
    let legend = time_legend(&doc, right);
    assert!(legend.len() >= 5, "{what}: legend {legend:?}");
    for (text, _, y, mark) in &legend {
        if text.starts_with("and ") && text.ends_with(" more") {
            continue;
        }
        let Some(wanted) = panel_of(text) else {
            panic!("{what}: a legend entry `{text}` the test does not know");
        };
        let (top, bottom, title) = panels
            .iter()
            .find(|(top, bottom, _)| y > top && y < bottom)
            .unwrap_or_else(|| panic!("{what}: `{text}` at y = {y} is beside no panel {panels:?}"));
        assert!(
            title.starts_with(wanted),
            "{what}: `{text}` sits beside the panel `{title}`, not `{wanted} …`"
        );
        // A named curve or reference: a line of its colour inside this panel (the six
        // curve colours repeat from panel to panel, so the panel is what decides).
        if let Some(stroke) = mark
            && !text.ends_with("off scale")
        {
            let drawn = curves.iter().any(|(points, s)| {
                s == stroke
                    && points
                        .iter()
                        .all(|(_, py)| *py >= top - 1.0 && *py <= bottom + 1.0)
            });
            assert!(
                drawn,
                "{what}: no line in {stroke} inside the panel `{title}` for `{text}`"
            );
        }
    }
    // The phase strip: each name 2 px right of the start line of its own phase.
    let top = panels[0].0;
    let mut starts: Vec<f64> = curves
        .iter()
        .filter(|(p, s)| s == "#000000" && p.len() == 2 && (p[0].0 - p[1].0).abs() < 0.5)
        .filter(|(p, _)| p.iter().all(|(_, y)| *y < top))
        .map(|(p, _)| p[0].0)
        .collect();
    starts.sort_by(f64::total_cmp);
    assert_eq!(
        starts.len(),
        phases.len(),
        "{what}: phase start lines {starts:?}"
    );
    let mut named = 0;
    for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
        let (Some(text), Some(Ok(x)), Some(Ok(y))) = (
            n.text().map(str::trim),
            n.attribute("x").map(str::parse::<f64>),
            n.attribute("y").map(str::parse::<f64>),
        ) else {
            continue;
        };
        if y >= top || n.attribute("dy") != Some("0.76em") {
            continue;
        }
        let index = phases
            .iter()
            .position(|p| text == format!("phase `{p}`") || text == format!("`{p}`"))
            .or_else(|| text.parse::<usize>().ok().and_then(|i| i.checked_sub(1)));
        let Some(index) = index else {
            continue;
        };
        named += 1;
        assert!(
            (x - 2.0 - starts[index]).abs() < 1.0,
            "{what}: `{text}` at x = {x} px, its phase starts at {} px",
            starts[index]
        );
    }
    assert!(named >= 1, "{what}: no phase named in the strip");
}

/// The phases of a run that lasted, in order, from `imp run --json`.
fn lasting_phases(file: &str, duration: &str) -> Vec<String> {
    let run = imp(&["run", file, "--duration", duration, "--json"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    json["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .filter(|p| p["end"].as_f64() > p["start"].as_f64())
        .map(|p| p["name"].as_str().expect("a name").to_string())
        .collect()
}

#[test]
fn every_time_series_label_sits_beside_its_own_data() {
    // Which panel a legend entry belongs to, by what it names (independent of how the
    // figure orders or colours its panels).
    fn common(text: &str) -> Option<&'static str> {
        if text == "|F_int|" || text.starts_with("F_") {
            Some("interface force")
        } else if text == "|v|"
            || text.starts_with("compiler's bound")
            || text.starts_with("declared limit")
        {
            Some("speed")
        } else if text == "energy" {
            Some("total energy")
        } else if text.starts_with("radius of `") || text.starts_with("hill surface (core)") {
            Some("distance to hills")
        } else if text == "no valley in the phases shown" {
            Some("position error")
        } else {
            None
        }
    }
    let file = example("target_and_obstacle");
    let file = file.to_str().expect("utf-8");
    let svg = plot("target_and_obstacle", "timeseries", &["--duration", "1"]);
    let phases = lasting_phases(file, "1");
    assert_labels_at_their_data(&svg, "target_and_obstacle", &phases, &|t| {
        common(t).or(match t {
            "goal" => Some("position error"),
            "rock" => Some("distance to hills"),
            _ => None,
        })
    });
    // Seven phases: valley errors are named `valley (phase)`, hills by their names.
    let file = example("pick_and_place");
    let file = file.to_str().expect("utf-8");
    let svg = plot("pick_and_place", "timeseries", &["--duration", "6"]);
    let phases = lasting_phases(file, "6");
    assert!(phases.len() >= 3, "{phases:?}");
    assert_labels_at_their_data(&svg, "pick_and_place", &phases, &|t| {
        common(t).or_else(|| {
            if t.ends_with(')') && phases.iter().any(|p| t.ends_with(&format!(" ({p})"))) {
                Some("position error")
            } else if t == "post" {
                Some("distance to hills")
            } else {
                None
            }
        })
    });
}

/// A task with orientation gets an orientation-error panel (issue 12 §5) below the
/// position error: the angle from each orientation valley's target of the moment, in
/// degrees, labelled beside its own curve. The 1:2:3 arm turns its end angle from
/// φ = 110° to 90°: its curve starts 20° high and falls (it starts higher on the page
/// than it ends).
#[test]
fn time_series_of_a_task_with_orientation_show_the_angle_error() {
    let svg = plot("planar_end_angle", "timeseries", &["--duration", "1"]);
    let doc = parse(&svg);
    let panels = time_panels(&doc);
    let titles: Vec<&str> = panels.iter().map(|p| p.2.as_str()).collect();
    assert_eq!(
        titles.get(1),
        Some(&"orientation error (deg)"),
        "{titles:?}"
    );
    let file = example("planar_end_angle");
    let phases = lasting_phases(file.to_str().expect("utf-8"), "1");
    assert_labels_at_their_data(&svg, "planar_end_angle", &phases, &|t| match t {
        "hold" => Some("position error"),
        "hold.orientation" => Some("orientation error"),
        "|F_int|" | "F_x" | "F_y" => Some("interface force"),
        "|v|" => Some("speed"),
        "energy" => Some("total energy"),
        t if t.starts_with("compiler's bound") => Some("speed"),
        _ => None,
    });
    // The orientation curve: the polyline of many points inside the second panel.
    let (top, bottom, _) = panels[1];
    let curve = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| polyline_points(&n))
        .find(|p| p.len() > 100 && p.iter().all(|(_, y)| *y >= top - 1.0 && *y <= bottom + 1.0))
        .expect("an orientation error curve");
    let (first, last) = (curve[0].1, curve[curve.len() - 1].1);
    assert!(
        first < last - 0.5 * (bottom - top),
        "{first} → {last} in {top}…{bottom}"
    );
    // A position-only task has no such panel.
    let plain = texts(&parse(&plot(
        "target_acquisition",
        "timeseries",
        &["--duration", DURATION],
    )));
    assert!(!plain.iter().any(|t| t.starts_with("orientation error")));
}

/// A three-dimensional arm's trajectory draws its tool frame at every snapshot (issue
/// 12 §5): three segments from the end-point, x orange, y green, z blue, named in the
/// legend. The Panda of `panda_down.imp` ends with its hand pointing straight down,
/// so seen in the x–z plane its last z axis points down the page (SVG y grows
/// downwards) and hardly across; a planar arm has no tool frame.
#[test]
fn trajectories_of_spatial_arms_draw_the_tool_frame() {
    const X: &str = "#E67800";
    const Y: &str = "#1E963C";
    const Z: &str = "#285AD2";
    let svg = plot(
        "panda_down",
        "trajectory",
        &["--duration", "3", "--plane", "xz"],
    );
    let doc = parse(&svg);
    let snapshots = arms(&doc);
    assert!(snapshots > 1);
    // The hand's y axis lies along the depth (y) here: it shrinks to a dot, not drawn.
    for colour in [X, Z] {
        assert_eq!(count(&doc, "polyline", colour), snapshots, "{colour}");
    }
    assert!(count(&doc, "polyline", Y) < snapshots);
    let top = plot("panda_down", "trajectory", &["--duration", "1"]);
    assert_eq!(count(&parse(&top), "polyline", Y), arms(&parse(&top)));
    assert!(
        texts(&doc)
            .iter()
            .any(|t| t == "tool frame x, y, z: orange, green, blue")
    );
    let z_axes: Vec<Vec<(f64, f64)>> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(Z))
        .map(|n| polyline_points(&n))
        .collect();
    let last = z_axes.last().expect("a last z axis");
    let (from, to) = (last[0], last[last.len() - 1]);
    let (across, down) = (to.0 - from.0, to.1 - from.1);
    assert!(
        down > 10.0 && across.abs() < 0.05 * down,
        "{from:?} → {to:?}"
    );

    let flat = plot("redundant_arm", "trajectory", &["--duration", DURATION]);
    assert_eq!(count(&parse(&flat), "polyline", Z), 0);
}
