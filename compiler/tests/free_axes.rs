//! Free directions of a valley (issue 13 §1) against closed forms: a
//! semidefinite stiffness exerts no force along its free direction, so there
//! the end-point is a mass under its damping alone and, started with
//! velocity v₀ along it, comes to rest v₀·m/b further on (the integral of
//! v₀ e^(−b t / m)); across it the valley holds it at the target.

use imp_compiler::{NoFiles, compile};
use imp_runtime::sim::{RunOptions, run};

mod common;

/// A valley at (0.45 m, 0.55 m) free along x, written either way.
fn task(valley: &str) -> String {
    format!(
        "{arm}
task glide {{
    {valley}
}}

world {{
    start q (30 deg, 60 deg) qd (0.3 rad/s, 0 rad/s)
    duration 2 s
}}
",
        arm = common::PLANAR_ARM
    )
}

/// Runs `source` and returns the end-point's start and end (x, y, vx, vy).
fn run_task(source: &str) -> ([f64; 4], [f64; 4]) {
    let compiled = compile(source, "glide.imp", &NoFiles);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    let program = &compiled.programs[0];
    let options = RunOptions {
        trace: true,
        ..RunOptions::default()
    };
    let result = run(program, &options).expect("runs");
    let trace = result.trace.expect("a trace");
    let at = |row: usize| {
        let r = trace.row(row);
        let c = |name: &str| r[trace.column_index(name).expect("column")];
        [c("x"), c("y"), c("vx"), c("vy")]
    };
    (at(0), at(trace.len() - 1))
}

#[test]
fn along_a_free_direction_only_the_damping_acts() {
    let m = 2.0;
    let b = 40.0;
    let target = [0.45, 0.55];
    for valley in [
        "valley level at (0.45 m, 0.55 m) stiffness (0 N/m, 500 N/m) damping 40 N*s/m",
        "valley level at (0.45 m, 0.55 m) stiffness 500 N/m free (1, 0) damping 40 N*s/m",
    ] {
        let (start, end) = run_task(&task(valley));
        // Along x: no restoring force, the velocity decays e^(−b t / m), the
        // end-point coasts v₀ m / b (e^(−40) of it is left after 2 s). Held
        // over each period dt the damping force takes b·dt/m of the velocity
        // per period, v_k = v₀ (1 − b dt/m)^k, and the coast is
        // Σ (v_k dt + a_k dt²/2) = v₀ m / b · (1 − b dt / 2m): 1 % shorter at
        // 1 ms. The whole arm (x and y move together) agrees to 0.5 %.
        let dt = 1e-3;
        let coast = start[2] * m / b * (1.0 - b * dt / (2.0 * m));
        assert!(
            (end[0] - start[0] - coast).abs() < 5e-3 * coast.abs(),
            "{valley}: moved {} m along x, the closed form says {coast} m",
            end[0] - start[0]
        );
        assert!(
            end[2].abs() < 1e-6,
            "{valley}: still moving at {} m/s",
            end[2]
        );
        // It came to rest where it coasted to, not at the target's x.
        assert!((end[0] - target[0]).abs() > 0.01, "{valley}: {end:?}");
        // Along y the valley holds it at the target.
        assert!((end[1] - target[1]).abs() < 1e-4, "{valley}: {end:?}");
    }
}

#[test]
fn a_free_direction_is_listed_with_its_damping_and_an_undamped_one_warned() {
    let compiled = compile(
        &task("valley level at (0.45 m, 0.55 m) stiffness 500 N/m free (1, 0) damping 40 N*s/m"),
        "glide.imp",
        &NoFiles,
    );
    assert!(compiled.diags.is_empty(), "{:?}", compiled.diags);
    let reasons = &compiled.programs[0].certificates.reasons;
    assert!(
        reasons.iter().any(
            |r| r.contains("no valley exerts a restoring force along (1, 0)")
                && r.contains("damped there by 40 N*s/m")
        ),
        "{reasons:#?}"
    );
    // Free along x with no damping there: W0501, and nothing else.
    let compiled = compile(
        &task(
            "valley level at (0.45 m, 0.55 m) stiffness (0 N/m, 500 N/m) damping (0 N*s/m, 40 N*s/m)",
        ),
        "glide.imp",
        &NoFiles,
    );
    let codes: Vec<String> = compiled
        .diags
        .iter()
        .filter_map(|d| miette::Diagnostic::code(d).map(|c| c.to_string()))
        .collect();
    assert_eq!(codes, ["W0501"]);
}
