//! `imp study` end to end: the report, JSON the same on one and two threads,
//! shards merged into the unsharded study, a worst case that `imp run` reruns to
//! its numbers, and refusals with their codes.

use std::process::{Command, Output};

fn imp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the imp binary runs")
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("imp-study-cli-{}-{name}", std::process::id()))
}

/// A short study of the tolerance-tuned regulator (short runs keep debug tests fast).
const STUDY: [&str; 9] = [
    "study",
    "examples/tolerance_gains.imp",
    "--vary",
    "model error mass",
    "-30%..30%",
    "--runs",
    "6",
    "--duration",
    "0.4",
];

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn the_report_has_the_success_rate_and_the_worst_case() {
    let out = imp(&STUDY);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("study of task `regulate`: 6 runs"), "{text}");
    assert!(text.contains("phase `regulate`: "), "{text}");
    assert!(text.contains("succeeded ("), "{text}");
    assert!(text.contains("final error (mm)"), "{text}");
    assert!(text.contains("worst case: run "), "{text}");
    assert!(text.contains("model error mass = "), "{text}");
    assert!(
        text.contains("--worst-program worst.ron && imp run worst.ron"),
        "{text}"
    );
}

#[test]
fn the_json_is_the_same_on_one_and_two_threads() {
    let one = json(&imp(&[&STUDY[..], &["--json", "--threads", "1"]].concat()));
    let two = json(&imp(&[&STUDY[..], &["--json", "--threads", "2"]].concat()));
    assert_eq!(one, two);
    assert_eq!(one["spec"]["runs"], 6);
    assert_eq!(one["phases"][0]["reached"], 6);
}

#[test]
fn merged_shards_equal_the_unsharded_study() {
    let whole = json(&imp(&[&STUDY[..], &["--json"]].concat()));
    let parts: Vec<std::path::PathBuf> = (1..=2).map(|k| temp(&format!("part{k}.json"))).collect();
    for (k, path) in parts.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        let out = imp(&[
            &STUDY[..],
            &["--shard", &shard, "--partial", path.to_str().unwrap()],
        ]
        .concat());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let merged = json(&imp(&[
        "study",
        "merge",
        parts[1].to_str().unwrap(),
        parts[0].to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(merged, whole);
    // One shard alone is not the study.
    let out = imp(&["study", "merge", parts[0].to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E1307"));
    for p in &parts {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn the_worst_case_reruns_to_the_same_numbers() {
    let ron = temp("worst.ron");
    let partial = temp("worst-partial.json");
    let report = json(&imp(&[
        &STUDY[..],
        &[
            "--json",
            "--worst-program",
            ron.to_str().unwrap(),
            "--partial",
            partial.to_str().unwrap(),
        ],
    ]
    .concat()));
    let rerun = json(&imp(&["run", ron.to_str().unwrap(), "--json"]));
    let _ = std::fs::remove_file(&ron);
    let worst = &report["worst"]["phases"][0];
    let phase = &rerun["phases"][0];
    assert_eq!(worst["final_error"], phase["valleys"][0]["final_error"]);
    assert_eq!(worst["peak_speed"], phase["peak_speed"]);
    assert_eq!(worst["energy_rise"], phase["energy_rise"]);
    // The worst case is the run that failed the most phases, then the one with
    // the largest final error among those (counted here from every run).
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&partial).expect("written")).expect("JSON");
    let _ = std::fs::remove_file(&partial);
    let key = |r: &serde_json::Value| {
        let failed = r["phases"]
            .as_array()
            .expect("phases")
            .iter()
            .filter(|p| p["success"] != true)
            .count();
        (
            failed,
            r["phases"][0]["final_error"].as_f64().expect("an error"),
        )
    };
    let expected = runs["records"]
        .as_array()
        .expect("records")
        .iter()
        .max_by(|a, b| {
            let (fa, ea) = key(a);
            let (fb, eb) = key(b);
            fa.cmp(&fb).then(ea.total_cmp(&eb))
        })
        .expect("six runs");
    assert_eq!(report["worst"]["run"], expected["run"]);
}

#[test]
fn refusals_have_codes_and_exit_2() {
    let cases: [(&[&str], &str); 4] = [
        (&["--vary", "model error mas", "0..1%"], "E1301"),
        (&["--vary", "model error mass", "30%"], "E1302"),
        (&["--vary", "model error mass", "30%..-30%"], "E1303"),
        (&["--shard", "3/2"], "E1305"),
    ];
    for (extra, code) in cases {
        let out = imp(&[&STUDY[..2], extra].concat());
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(code), "{extra:?}: {stderr}");
    }
    let out = imp(&[&STUDY[..2], &["--runs", "0"]].concat());
    assert!(String::from_utf8_lossy(&out.stderr).contains("E1304"));
    let file = temp("vary.txt");
    std::fs::write(
        &file,
        "# a comment\nmodel error mass -10%..10%\ninvader ghost time -5%..5%\n",
    )
    .unwrap();
    let out = imp(&[&STUDY[..2], &["--vary-file", file.to_str().unwrap()]].concat());
    let _ = std::fs::remove_file(&file);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("E1309"), "{stderr}");
}

/// `imp plot --kind study` of a partial result: one row of five histograms per
/// phase, each with the report's three quantile lines, and a success panel per
/// varied parameter; the bars count each run once in every histogram.
#[test]
fn the_study_plot_has_a_histogram_per_quantity_and_the_success_over_the_parameter() {
    let partial = temp("plot.json");
    let svg = temp("plot.svg");
    let out = imp(&[&STUDY[..], &["--partial", partial.to_str().unwrap()]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = imp(&[
        "plot",
        partial.to_str().unwrap(),
        "--kind",
        "study",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).expect("the SVG was written");
    let _ = std::fs::remove_file(&svg);
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect();
    let has = |prefix: &str| texts.iter().filter(|t| t.starts_with(prefix)).count();
    assert_eq!(
        has("task `regulate`: robustness study, 6 runs"),
        1,
        "{texts:?}"
    );
    assert_eq!(has("phase `regulate`: "), 1, "{texts:?}");
    for quantity in ["final error", "peak force", "peak speed", "energy rise"] {
        assert_eq!(
            has(&format!("{quantity}: median ")),
            1,
            "{quantity}: {texts:?}"
        );
    }
    assert_eq!(has("model error mass (%)"), 1, "{texts:?}");
    assert_eq!(has("success rate"), 2, "{texts:?}");
    // Bars: filled rectangles of the bar colour, at most six runs in each of the
    // histograms that have values; quantile lines: three per such histogram.
    let report = json(&imp(&[&STUDY[..], &["--json"]].concat()));
    let with_values = [
        "final_error",
        "peak_force",
        "peak_speed",
        "settling_time",
        "energy_rise",
    ]
    .iter()
    .filter(|q| !report["phases"][0][**q].is_null())
    .count();
    let bars = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("fill") == Some("#1F77B4"))
        .count();
    assert!(
        bars >= with_values && bars <= 6 * with_values,
        "{bars} bars"
    );
    let quantile_lines = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#C81E2D"))
        .count();
    assert_eq!(quantile_lines, 3 * with_values);
    // A file that is not a partial study is refused with its code.
    let out = imp(&[
        "plot",
        "examples/tolerance_gains.imp",
        "--kind",
        "study",
        "-o",
        svg.to_str().unwrap(),
    ]);
    let _ = std::fs::remove_file(&partial);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E1308"));
}
