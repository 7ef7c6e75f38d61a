//! Fig. 4: an invader crossing the end-point's target is avoided — the end-point never
//! enters the hill's core — and the end-point returns to its target once it has passed.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Anchor, Invader, Motion, Path};
use imp_runtime::sim::{RunOptions, run};

#[test]
fn an_invader_crossing_the_target_is_avoided_and_the_end_point_returns() {
    let q0 = [deg(25.0), deg(70.0)];
    let home = planar_tip(&[0.5, 0.4], &q0);
    let core = 0.03;
    let mut w = world(&q0, 8.0);
    // The ball passes straight over the target (2 mm off its line), once, at 0.15 m/s.
    w.invaders.push(Invader {
        name: "ball".into(),
        motion: Motion {
            path: Path::Line {
                from: vec![home[0] + 0.002, home[1] - 0.3],
                to: vec![home[0] + 0.002, home[1] + 0.3],
            },
            time: 4.0,
        },
        radius: core,
    });
    let m: f64 = 2.0;
    let k: f64 = 100.0;
    let p = program(
        two_link([0.0, -9.81, 0.0]),
        2,
        m,
        vec![phase(
            "dodge",
            vec![
                valley("home", &home, k, 0.0),
                sphere_hill("keepout", Anchor::Invader("ball".into()), core, 0.08, 0.8),
                damper("air", 2, (2.0 * k * m).sqrt()),
            ],
        )],
        w,
    );
    let r = run(
        &p,
        &RunOptions {
            trace: true,
            ..Default::default()
        },
    )
    .unwrap();
    let phase = &r.summary.phases[0];
    let hill = &phase.hills[0];
    let valley = &phase.valleys[0];
    // The clearance (distance from the core's surface) never reached zero.
    assert!(
        hill.min_clearance > 0.0,
        "clearance {} m",
        hill.min_clearance
    );
    // The end-point really was pushed away (the hill acted) …
    let trace = r.trace.unwrap();
    let (ix, iy) = (
        trace.column_index("x").unwrap(),
        trace.column_index("y").unwrap(),
    );
    let farthest = (0..trace.len())
        .map(|i| {
            let row = trace.row(i);
            ((row[ix] - home[0]).powi(2) + (row[iy] - home[1]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    assert!(farthest > 0.03, "the end-point moved only {farthest} m");
    // … and is back on its target after the ball left (it rests at the path's end,
    // 0.3 m away, beyond the hill's reach).
    assert!(
        valley.final_error < 1e-3,
        "final error {} m",
        valley.final_error
    );
    eprintln!(
        "min clearance {:.4} m, farthest excursion {:.4} m, final error {:.2e} m",
        hill.min_clearance, farthest, valley.final_error
    );
}
