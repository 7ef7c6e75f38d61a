//! The peg-in-hole of issue 13 §8 (examples/peg_in_hole.imp) against its
//! closed form. The peg's tip comes down 8 mm off the hole's axis onto a 45°
//! chamfer, pressed with F = 5 N (a press bounded at its force). At rest on
//! the chamfer, whose normal is (−1, 1)/√2, the chamfer's push N balances the
//! press, N/√2 = F, and its lateral part N/√2 = F must be held by the lateral
//! axis: a linear valley of stiffness k_x holds it at a lateral travel of
//! F / k_x, with the tip N / k_s = √2 F / k_s inside the chamfer (friction,
//! regularised, is zero at rest). Stiff (4 kN/m, 1.25 mm) the peg stays on the
//! chamfer, short of the hole, and the phase times out; compliant (the
//! example's 50 N/m, bounded at 2 N, less than the chamfer's 5 N) nothing holds
//! it there and it slides in and down to the bottom.

mod common;

use common::{program, traced};
use imp_runtime::sim::RunResult;

const EXAMPLE: &str = include_str!("../../examples/peg_in_hole.imp");
/// The press, N; the surfaces' stiffness, N/m; where the task aims, m.
const FORCE: f64 = 5.0;
const SURFACE: f64 = 2e4;
const AIM: f64 = 0.508;
const FLOOR: f64 = -0.25;

/// The last trace row's values of `columns`.
fn last(result: &RunResult, columns: &[&str]) -> Vec<f64> {
    let trace = result.trace.as_ref().expect("a trace");
    let row = trace.row(trace.len() - 1);
    columns
        .iter()
        .map(|c| row[trace.column_index(c).expect(c)])
        .collect()
}

#[test]
fn a_compliant_peg_slides_down_the_chamfer_to_the_bottom_under_the_force_limit() {
    let program = program(EXAMPLE);
    let limit = program.limits.force.expect("limit force");
    // Every impact on the slot, the chamfer and the floor is proved under it.
    assert!(!program.certificates.impacts.is_empty());
    for impact in &program.certificates.impacts {
        assert!(impact.force <= limit, "{impact:?}");
    }
    let result = traced(&program);
    let phases = &result.summary.phases;
    let names: Vec<&str> = phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["approach", "slide", "seat"]);
    // The slide ends by its condition (at the bottom), not by its timeout.
    assert!(
        phases[1].end < phases[1].start + 4.0 - 0.1,
        "{:?}",
        phases[1]
    );
    for phase in phases {
        assert!(
            phase.peak_interface_force <= limit,
            "{}: {} N",
            phase.name,
            phase.peak_interface_force
        );
    }
    // At the bottom: the tip on the floor, where the press (a valley of
    // 1 kN/m whose target lies F/k = 5 mm below the floor) and the floor's
    // 20 kN/m balance in series, f = F k_s / (k + k_s) (`press.rs`), f / k_s
    // deep; and against the hole's right wall (x = 0.505 m), where the
    // lateral valley's pull toward x = 0.508 m leaves it.
    let steady = FORCE * SURFACE / (1000.0 + SURFACE);
    let end = last(&result, &["x", "y", "fy"]);
    let (x, y, fy) = (end[0], end[1], end[2]);
    assert!(
        (fy - steady).abs() < 0.02,
        "floor force {fy} N against {steady} N"
    );
    assert!((y - (FLOOR - steady / SURFACE)).abs() < 2e-5, "y = {y}");
    assert!((x - 0.505).abs() < 1e-4, "x = {x}");
}

#[test]
fn a_stiff_peg_stays_on_the_chamfer_at_its_closed_form_rest() {
    // The lateral valley at 4 kN/m, bounded at 10 N (above the chamfer's 5 N).
    let stiff = EXAMPLE.replace(
        "valley guide at (aim, floor) stiffness 50 N/m free (0, 1) damping (60, 0) N*s/m bound 2 N",
        "valley guide at (aim, floor) stiffness 4 kN/m free (0, 1) damping (60, 0) N*s/m bound 10 N",
    );
    assert_ne!(stiff, EXAMPLE);
    let result = traced(&program(&stiff));
    let slide = &result.summary.phases[1];
    assert_eq!(slide.name, "slide");
    // It waits on the chamfer until the timeout ends the task as failed.
    assert!((slide.end - slide.start - 4.0).abs() < 2e-3, "{slide:?}");
    assert_eq!(result.summary.phases[2].samples, 0);
    let end = last(&result, &["x", "y", "fx", "fy"]);
    let (x, y, fx, fy) = (end[0], end[1], end[2], end[3]);
    // Lateral travel F / k_x from the aim.
    let expected_x = AIM - FORCE / 4000.0;
    assert!(
        (x - expected_x).abs() < 2e-5,
        "x = {x} against {expected_x}"
    );
    // The chamfer's push: F up and F to the left (N = √2 F along its normal).
    assert!(
        (fy - FORCE).abs() < 0.02 && (fx + FORCE).abs() < 0.02,
        "({fx}, {fy}) N"
    );
    // On the right chamfer's face, y = −0.21 + (x − 0.505), the tip N / k_s
    // inside along the normal (−1, 1)/√2.
    let depth = 2f64.sqrt() * FORCE / SURFACE;
    let inside = ((x - 0.505) - (y + 0.21)) / 2f64.sqrt();
    assert!(
        (inside - depth).abs() < 2e-5,
        "{inside} m inside against {depth}"
    );
}
