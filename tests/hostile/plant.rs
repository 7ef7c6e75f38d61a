//! The plant's and the energy verdict's reproductions of issue 11, through the built
//! `imp`: the paper's step against an independent RK4 reference (shared with
//! `runtime/tests/run_plant.rs`), a joint `range` the plant enforces and whose stop
//! the verdict names with its work (W0560, whose example is tested here), a trace that
//! ends with the final state, a verdict that does not depend on where a potential's
//! zero lies nor reads a lightly damped valley's sample-and-hold as a violation, and
//! the violent passage through the base.

#[path = "../../runtime/tests/common/two_link_rk4.rs"]
mod two_link_rk4;

use crate::{Outcome, assert_sound, assert_sound_summary, imp, temp};
use two_link_rk4::{TwoLink, largest_deviation, overshoot, reference};

/// The examples' two-link arm (no gravity unless `gravity` says), end-point mass
/// 2 kg, a task body and a world.
fn source(gravity: &str, fore: &str, body: &str, world: &str) -> String {
    format!(
        "robot arm = planar {{\n    link upper length 0.5 m, mass 2 kg\n    link fore length 0.4 m, mass 1.5 kg{fore}\n{gravity}}}\nendpoint {{\n    mass 2 kg\n}}\ntask t {{\n{body}\n}}\nworld {{\n{world}\n}}\n"
    )
}

/// Writes `text` to a fresh temporary `name`, runs `imp` on it with `args` (the
/// file second, after the command), removes it, and requires the hostile rules
/// (for `--json`, on the summary as [`assert_sound_summary`] reads it).
fn run_file(name: &str, text: &str, args: &[&str]) -> Outcome {
    let path = temp(name);
    std::fs::write(&path, text).expect("write the case");
    let file = path.to_str().expect("utf-8").to_string();
    let mut all = vec![args[0], file.as_str()];
    all.extend_from_slice(&args[1..]);
    let outcome = imp(&all);
    let _ = std::fs::remove_file(&path);
    if args.contains(&"--json") && outcome.code() == Some(0) {
        assert_sound_summary(&outcome);
    } else {
        assert_sound(&outcome, &[]);
    }
    outcome
}

/// A trace written by `imp run --trace`: its header and rows, every number finite.
struct Trace {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Trace {
    fn read(path: &std::path::Path) -> Self {
        let text = std::fs::read_to_string(path).expect("the trace is written");
        assert!(
            crate::non_finite_words(&text).is_empty(),
            "a non-finite number in the trace {}",
            path.display()
        );
        let mut lines = text.lines();
        let columns = lines
            .next()
            .expect("a header")
            .split(',')
            .map(str::to_string)
            .collect::<Vec<_>>();
        let rows = lines
            .map(|line| {
                let row = line
                    .split(',')
                    .map(|v| v.parse::<f64>().expect("a number"))
                    .collect::<Vec<_>>();
                assert_eq!(row.len(), columns.len(), "a full row: {line}");
                assert!(row.iter().all(|v| v.is_finite()), "{line}");
                row
            })
            .collect();
        Self { columns, rows }
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns));
        self.rows.iter().map(|r| r[i]).collect()
    }

    fn path(&self) -> Vec<[f64; 2]> {
        self.column("x")
            .into_iter()
            .zip(self.column("y"))
            .map(|(x, y)| [x, y])
            .collect()
    }
}

/// Runs `imp run FILE --json --trace T` on `text` and returns the exit code, the
/// JSON summary and the trace.
fn traced(name: &str, text: &str, extra: &[&str]) -> (Option<i32>, serde_json::Value, Trace) {
    let trace = temp(&format!("{name}.csv"));
    let trace_file = trace.to_str().expect("utf-8");
    let mut args = vec!["run", "--json", "--trace", trace_file];
    args.extend_from_slice(extra);
    let outcome = run_file(&format!("{name}.imp"), text, &args);
    let summary: serde_json::Value = serde_json::from_str(&outcome.stdout)
        .unwrap_or_else(|e| panic!("{name}: the summary is JSON ({e}): {}", outcome.stdout));
    let read = Trace::read(&trace);
    let _ = std::fs::remove_file(&trace);
    (outcome.code(), summary, read)
}

/// A number of the first phase's summary.
fn number(summary: &serde_json::Value, key: &str) -> f64 {
    summary["phases"][0][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {summary}"))
}

/// The paper's step (planar 2-link, m = 2 kg, b = √(2km), from q = (0.6, 1.2) rad, a
/// 0.1 m step along x) written as a `.imp` and run by the built `imp`: its trace
/// follows the shared RK4 reference of the same closed loop (zero-order-hold torque
/// at 1 ms) within 0.01 mm, at k = 400 N/m and at the tolerance gains (10 N over
/// 1 mm: k = 10 kN/m, b = 200 N·s/m, eqs. 32–33), whose overshoot is the reference's
/// and near the continuous exp(−π) = 4.32 %.
#[test]
fn the_papers_step_follows_the_rk4_reference_through_the_binary() {
    let q0 = [0.6, 1.2];
    let x0 = TwoLink::tip(q0);
    let step = [0.1, 0.0];
    let target = [x0[0] + step[0], x0[1] + step[1]];
    // Written to the last digit, so the `.imp`'s target is the reference's.
    let at = format!("({:?} m, {:?} m)", target[0], target[1]);
    for (name, valley, k) in [
        (
            "papers_step",
            format!("    valley goal at {at} stiffness 400 N/m damping 40 N*s/m"),
            400.0,
        ),
        (
            "tolerance_step",
            format!("    valley goal at {at} tolerance (force 10 N, position 1 mm)"),
            10_000.0,
        ),
    ] {
        let m = 2.0;
        let b = (2.0f64 * k * m).sqrt();
        let world = "    start q (0.6 rad, 1.2 rad)\n    duration 2 s";
        let (code, summary, trace) = traced(name, &source("", "", &valley, world), &[]);
        assert_eq!(code, Some(0), "{name}: {summary}");
        let path = trace.path();
        let truth = reference(q0, target, (k, b, m), 1e-3, 2000, 20);
        assert_eq!(
            path.len(),
            truth.len(),
            "{name}: a row per tick and the end"
        );
        let worst = largest_deviation(&path, &truth);
        let (got, want) = (overshoot(&path, x0, step), overshoot(&truth, x0, step));
        let continuous = (-std::f64::consts::PI).exp();
        eprintln!(
            "{name}: largest deviation from RK4 {worst:.3e} m; overshoot {:.3} % (reference {:.3} %, exp(−π) {:.3} %)",
            100.0 * got,
            100.0 * want,
            100.0 * continuous
        );
        assert!(worst < 1e-5, "{name}: {worst} m from the RK4 reference");
        assert!(
            (got - want).abs() < 1e-4,
            "{name}: overshoot {got} against {want}"
        );
        assert!(
            (got - continuous).abs() < 2e-3,
            "{name}: overshoot {got}, not near exp(−π) = {continuous}"
        );
    }
}

/// A joint `range` is a stop the plant enforces (docs/language.md, "the plant"): an
/// elbow limited to ±30° on a valley across the workspace, whose start and target
/// both hold the elbow at 20° but whose straight path needs it near 83° (without the
/// range it reaches 80°), stays within its range plus the stop's documented
/// penetration, "a fraction of a degree" (1° here), in every row of the trace. A
/// target that needs the elbow at 100° is refused before anything moves (E0507,
/// naming the joint).
///
/// The verdict names the stop with its work (W0560): the stop is a plant force the
/// controller does not sense, and eq. (12) shapes the arm's inertia to M for the
/// fields' forces only, so the stop feeds the loop's storage through a port that is
/// not passive. The trace's energy (that storage, from the state) rises beyond the
/// tolerance; the verdict, which counts the stop's measured work as supplied, is
/// passive, and the text never says "no active source".
#[test]
fn a_joint_range_is_enforced_by_the_plant_through_the_binary() {
    let tip = |q: [f64; 2]| TwoLink::tip([q[0].to_radians(), q[1].to_radians()]);
    let target = tip([40.0, 20.0]);
    let valley = format!(
        "    valley goal at ({:?} m, {:?} m) stiffness 400 N/m damping 40 N*s/m",
        target[0], target[1]
    );
    let world = "    start q (-40 deg, 20 deg)\n    duration 2 s";
    let range = ", range (-30 deg, 30 deg)";
    let elbow = |fore: &str| {
        let (code, summary, trace) = traced("range", &source("", fore, &valley, world), &[]);
        assert_eq!(code, Some(0), "{summary}");
        let q2 = trace.column("q2");
        assert_eq!(q2.len(), 2001, "a row per tick and the end");
        let peak = q2.iter().fold(0.0f64, |a, q| a.max(q.abs())).to_degrees();
        let (mut low, mut storage_rise) = (f64::INFINITY, 0.0f64);
        for e in trace.column("energy") {
            low = low.min(e);
            storage_rise = storage_rise.max(e - low);
        }
        eprintln!(
            "elbow range {fore:?}: |q2| peak {peak:.3}°, storage rise {storage_rise:.3} J, verdict {}",
            summary["phases"][0]
        );
        (peak, summary, storage_rise)
    };
    let (free, summary, _) = elbow("");
    assert!(
        free > 60.0,
        "without the range the path needs the elbow: {free}°"
    );
    assert_eq!(summary["phases"][0].get("stops"), None, "{summary}");
    let (held, summary, storage_rise) = elbow(range);
    assert!(
        held <= 31.0,
        "the elbow reached {held}° against its stop at 30°"
    );
    let phase = &summary["phases"][0];
    let stops = phase["stops"].as_array().expect("the stop is named");
    assert_eq!(stops.len(), 1, "{phase}");
    assert_eq!(stops[0]["joint"], serde_json::json!("fore"), "{phase}");
    let work = stops[0]["work"].as_f64().expect("its work");
    let tolerance = number(&summary, "energy_tolerance");
    assert!(
        storage_rise > tolerance,
        "the storage rose by {storage_rise} J only (tolerance {tolerance} J)"
    );
    assert!(
        work > storage_rise - tolerance,
        "the stop's work {work} J does not account for the storage's rise {storage_rise} J"
    );
    assert_eq!(
        phase["energy_never_rose"],
        serde_json::json!(true),
        "{phase}"
    );
    let text = run_file(
        "range_text.imp",
        &source("", range, &valley, world),
        &["run"],
    );
    assert_eq!(text.code(), Some(0), "{}", text.stderr);
    assert!(
        text.stdout.contains("energy: passive")
            && text.stdout.contains("the stop of `fore` did ")
            && text.stdout.contains("(W0560)")
            && !text.stdout.contains("no active source"),
        "{}",
        text.stdout
    );

    let far = tip([0.0, 100.0]);
    let needs = format!(
        "    valley goal at ({:?} m, {:?} m) stiffness 400 N/m damping 40 N*s/m",
        far[0], far[1]
    );
    let outcome = run_file(
        "range_100.imp",
        &source("", range, &needs, world),
        &["check"],
    );
    assert_eq!(outcome.code(), Some(1), "{}", outcome.stderr);
    assert!(
        outcome.stderr.contains("E0507") && outcome.stderr.contains("`fore` at ±100°"),
        "{}",
        outcome.stderr
    );
}

/// W0560's explanation (docs/diagnostics/W0560.md) shows a task file and `imp run` on
/// it exactly as the binary prints it.
#[test]
fn w0560s_example_is_what_imp_run_prints() {
    let text = std::fs::read_to_string("docs/diagnostics/W0560.md").expect("W0560.md");
    let block = text
        .split("```text\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a text example");
    let (file, shown) = block
        .strip_prefix("$ cat range.imp\n")
        .and_then(|b| b.split_once("$ imp run range.imp\n"))
        .expect("`$ cat range.imp`, the file, `$ imp run range.imp`");
    let dir = temp("w0560");
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    std::fs::write(dir.join("range.imp"), file).expect("write the example");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(["run", "range.imp"])
        .current_dir(&dir)
        .env_remove("COLUMNS")
        .env("NO_COLOR", "1")
        .output()
        .expect("imp runs");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(0));
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(
        printed == shown,
        "W0560.md shows\n{shown}\nbut `imp run` prints\n{printed}"
    );
}

/// The trace ends with the final state: a 2 s run's last row is at t = 2 s (2001
/// rows: the start and one per tick), and at a dt that does not divide the duration
/// the last row is at the duration the summary reports (the whole steps it ran).
#[test]
fn the_trace_ends_with_the_final_state_through_the_binary() {
    let x0 = TwoLink::tip([0.5, 1.2]);
    let valley = format!(
        "    valley spot at ({:?} m, {:?} m) stiffness 400 N/m damping 40 N*s/m",
        x0[0] + 0.002,
        x0[1]
    );
    let world = "    start q (0.5 rad, 1.2 rad)\n    duration 2 s";
    let text = source("", "", &valley, world);
    for (dt, rows) in [("0.001", 2001), ("0.0007", 2858)] {
        let (code, summary, trace) = traced("trace_end", &text, &["--dt", dt]);
        assert_eq!(code, Some(0), "{summary}");
        let t = trace.column("t");
        let duration = summary["duration"].as_f64().expect("a duration");
        let steps = summary["steps"].as_f64().expect("a step count");
        let dt: f64 = dt.parse().expect("a number");
        assert_eq!(t.len(), rows, "dt {dt}: the start and one row per step");
        let last = *t.last().expect("rows");
        assert!(
            (last - duration).abs() <= 1e-9 && (duration - steps * dt).abs() <= 1e-9,
            "dt {dt}: the last row at t = {last} s, the run {duration} s of {steps} steps"
        );
        if rows == 2001 {
            assert!((last - 2.0).abs() <= 1e-12, "a 2 s run ends at {last} s");
        }
    }
}

/// The verdict's tolerance is built from energy differences: a constant potential
/// of 1 kJ added to a valley's task (`spring zero potential 1 kJ`, no force) leaves
/// the tolerance, the rise and the verdict as they were, and lifts the peak by
/// exactly 1 kJ (where a tolerance of 1 % of the peak once became 10 J).
#[test]
fn the_tolerance_does_not_depend_on_the_potentials_zero_through_the_binary() {
    let x0 = TwoLink::tip([0.5, 1.2]);
    let valley = format!(
        "    valley spot at ({:?} m, {:?} m) stiffness 400 N/m damping 40 N*s/m",
        x0[0] + 0.002,
        x0[1]
    );
    let world = "    start q (0.5 rad, 1.2 rad)\n    duration 0.5 s";
    let verdict = |body: &str| {
        let outcome = run_file("zero.imp", &source("", "", body, world), &["run", "--json"]);
        assert_eq!(outcome.code(), Some(0), "{}", outcome.stderr);
        let summary: serde_json::Value =
            serde_json::from_str(&outcome.stdout).expect("the summary is JSON");
        summary["phases"][0].clone()
    };
    let plain = verdict(&valley);
    let shifted = verdict(&format!("{valley}\n    spring zero potential 1 kJ"));
    let close = |key: &str| {
        let (a, b) = (
            plain[key].as_f64().expect(key),
            shifted[key].as_f64().expect(key),
        );
        // Equal to rounding: the kilojoule is carried through every sample.
        assert!(
            (a - b).abs() <= 1e-5 * a.abs().max(b.abs()) + 1e-12,
            "{key}: {a} without the constant, {b} with it"
        );
    };
    close("energy_tolerance");
    close("energy_rise");
    assert_eq!(
        plain["energy_never_rose"],
        serde_json::json!(true),
        "{plain}"
    );
    assert_eq!(shifted["energy_never_rose"], plain["energy_never_rose"]);
    let lift = shifted["energy_peak"].as_f64().expect("a peak")
        - plain["energy_peak"].as_f64().expect("a peak");
    assert!((lift - 1e3).abs() < 1e-9, "the peak rose by {lift} J");
}

/// A valley's energy under the controller's sample-and-hold, against the held-force
/// recursion's closed form (`runtime/tests/run_sampled.rs`): the energy envelope
/// changes by the determinant D = 1 − b·dt/m + k·dt²/2m per period. With the plant
/// integrated faithfully no integrator drift is left. Lightly damped (k = 400 N/m,
/// b = 2 N·s/m, ten times k·dt/2), D < 1: the verdict is passive and after 5 s the
/// energy is D⁵⁰⁰⁰ of the start. Undamped, D = 1 + 10⁻⁴ > 1: the held spring injects
/// energy every period (W0501 warns at the valley), and the rise the verdict reports
/// is that closed form, D⁵⁰⁰⁰ − 1 = 65 % of the start: the controller's hold, not the
/// integrator.
#[test]
fn a_valleys_sampled_energy_is_the_closed_form_not_integrator_drift() {
    let x0 = TwoLink::tip([0.5, 1.2]);
    let (k, m, dt, ticks): (f64, f64, f64, i32) = (400.0, 2.0, 1e-3, 5000);
    let determinant = |b: f64| 1.0 - b * dt / m + k * dt * dt / (2.0 * m);
    let world = "    start q (0.5 rad, 1.2 rad)\n    duration 5 s";
    let valley = |damping: &str| {
        format!(
            "    valley spot at ({:?} m, {:?} m) stiffness 400 N/m{damping}",
            x0[0] + 0.002,
            x0[1]
        )
    };

    let (code, summary, trace) = traced(
        "light",
        &source("", "", &valley(" damping 2 N*s/m"), world),
        &[],
    );
    assert_eq!(code, Some(0), "{summary}");
    assert_eq!(
        summary["phases"][0]["energy_never_rose"],
        serde_json::json!(true),
        "{summary}"
    );
    let energy = trace.column("energy");
    let (first, last) = (energy[0], *energy.last().expect("rows"));
    let want = determinant(2.0).powi(ticks);
    eprintln!(
        "damped: energy {first:.4e} J → {last:.4e} J, ratio {:.5} (D^n {want:.5})",
        last / first
    );
    // Within a swing the energy falls in steps (b/(2mω) = 3.5 % of it per half swing).
    assert!(
        (last / first / want - 1.0).abs() < 0.1,
        "ratio {} against {want}",
        last / first
    );

    let text = source("", "", &valley(""), world);
    let outcome = run_file("undamped.imp", &text, &["check"]);
    assert_eq!(outcome.code(), Some(0), "{}", outcome.stderr);
    assert!(outcome.stderr.contains("W0501"), "{}", outcome.stderr);
    let (code, summary, _) = traced("undamped", &text, &[]);
    assert_eq!(code, Some(0), "{summary}");
    let error = summary["phases"][0]["valleys"][0]["initial_error"]
        .as_f64()
        .expect("the valley's initial error");
    let start = 0.5 * k * error * error;
    let rise = number(&summary, "energy_rise");
    let want = determinant(0.0).powi(ticks) - 1.0;
    eprintln!(
        "undamped: rise {rise:.4e} J of {start:.4e} J, {:.4} (D^n − 1 = {want:.4})",
        rise / start
    );
    assert_eq!(
        summary["phases"][0]["energy_never_rose"],
        serde_json::json!(false),
        "{summary}"
    );
    assert!(
        (rise / start / want - 1.0).abs() < 0.02,
        "rise {} of the start against {want}",
        rise / start
    );
}

/// The violent passage through the base (`runtime/tests/run_passivity.rs`,
/// `a_violent_passage_through_the_base_stays_passive`) written as a `.imp`: the arm
/// under gravity, a coupled valley 0.35 m from the base, a quartic bowl, light
/// damping and a start at speed, which swings through the folded configuration at
/// 16 m/s. Through the built `imp` it runs to its end with no NaN in the summary or
/// the trace, the regulariser engaged, and the verdict passive (or, beyond the
/// tolerance, a rise that falls at least threefold at dt/4, the sampled hold's).
#[test]
fn the_violent_passage_through_the_base_is_passive_through_the_binary() {
    let angle = -0.775177178523786f64;
    let (tx, ty) = (0.35 * angle.cos(), 0.35 * angle.sin());
    let coupling = -0.38321676568663404 * 50.0;
    let body = format!(
        "    valley pull at ({tx:?} m, {ty:?} m) stiffness [[50, {coupling:?}], [{coupling:?}, 371.0742890132875]] N/m\n    damper air 5 N*s/m\n    spring bowl potential 118.28028744067166 N/m^3 * ((x - {tx:?} m)^4 + (y - ({ty:?} m))^4)"
    );
    let world = "    start q (1.082774956070829 rad, 0.9 rad) qd (0.10577590909013387 rad/s, 0.7625268019114889 rad/s)\n    duration 2 s";
    let text = source("    gravity (0, -9.81) m/s^2\n", "", &body, world);
    let (code, summary, trace) = traced("violent", &text, &[]);
    assert_eq!(code, Some(0), "{summary}");
    let folded = trace
        .column("q2")
        .iter()
        .map(|q| q.sin().abs())
        .fold(f64::INFINITY, f64::min);
    let (rise, tolerance) = (
        number(&summary, "energy_rise"),
        number(&summary, "energy_tolerance"),
    );
    let (speed, damped) = (
        number(&summary, "peak_speed"),
        number(&summary, "damped_ticks"),
    );
    eprintln!(
        "violent passage: closest |sin q2| {folded:.2e}, peak speed {speed:.2} m/s, {damped} regularised ticks, rise {rise:.3e} J (tolerance {tolerance:.3e} J)"
    );
    assert!(folded < 0.05 && speed > 10.0, "it passes the fold, fast");
    assert!(damped > 0.0, "the regularisation never engaged");
    assert_eq!(
        summary["phases"][0]["active_sources"],
        serde_json::json!([])
    );
    if rise > tolerance {
        let (code, finer, _) = traced("violent_fine", &text, &["--dt", "0.00025"]);
        assert_eq!(code, Some(0), "{finer}");
        let fine = number(&finer, "energy_rise");
        assert!(
            fine <= rise / 3.0,
            "the rise of {rise} J fell only to {fine} J at dt/4"
        );
    } else {
        assert_eq!(
            summary["phases"][0]["energy_never_rose"],
            serde_json::json!(true)
        );
    }
}
