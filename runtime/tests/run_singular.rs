//! Passive through singular configurations: a dense sweep of the square built-in
//! arms' configurations, every singular one among them (the 2-link arm stretched and
//! folded, the spherical arm's boom vertical), started at rest and moving at
//! end-point speeds up to 5 m/s, under a passive task (an undamped valley at the
//! start and a light damper). No run may fail and no number may be NaN.
//! `controller::singular` derives why the continuous closed loop injects no energy;
//! what a run at the 1 ms control period may add is discretisation, so the energy
//! must either stay within the run's own integration and sample-and-hold estimate,
//! or, where that estimate is exceeded (fast passages near a singular configuration,
//! where the joints turn fastest), fall at least threefold when the same run is
//! repeated with a step four times shorter: an injection by the controller would not.
//!
//! The default suite sweeps every other configuration of the grid; the whole grid
//! (432 runs, about three minutes in a debug build) runs with
//! `cargo test -p imp-runtime --test run_singular -- --ignored`.
//!
//! The redundant 3-link arm is not swept: its damped inversion of W at a singular
//! configuration is not passive yet (see the issue notes).

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::RobotSpec;
use imp_runtime::robot::{self, Workspace};
use imp_runtime::sim::{RunOptions, run};
use imp_runtime::world::{Scaling, build_arm};

/// The end-point speeds of the sweep, m/s.
const SPEEDS: [f64; 4] = [0.0, 1.0, 2.5, 5.0];

/// Runs `spec` from every configuration of `configurations`, moving along every
/// joint direction of `directions` at each speed of [`SPEEDS`], held by a valley at
/// the starting end-point (400 N/m, undamped) and a light damper: the end-point
/// swings about its start at up to the starting speed. Returns the largest energy
/// rise, its largest ratio to the run's tolerance, the number of runs and the
/// number of runs beyond the tolerance.
fn sweep(
    spec: &RobotSpec,
    space: usize,
    mass: f64,
    configurations: &[Vec<f64>],
    directions: &[Vec<f64>],
) -> (f64, f64, usize, usize) {
    let arm = build_arm(spec, Scaling::default(), 0.0, None).unwrap();
    let mut ws = Workspace::new(&arm.chain);
    let (mut worst_rise, mut worst_ratio, mut runs, mut beyond) = (0.0f64, 0.0f64, 0, 0);
    for q0 in configurations {
        let jacobian = robot::jacobian(&arm.chain, &mut ws, q0).unwrap().clone();
        let tip = ws.tip_position() + arm.base;
        let target: Vec<f64> = tip.iter().take(space).copied().collect();
        for direction in directions {
            // The tip speed of a unit joint rate along `direction`; along a singular
            // direction (the tip does not move) the joints turn at 5 rad/s.
            let mut tip = 0.0;
            for r in 0..space {
                let v: f64 = (0..direction.len())
                    .map(|c| jacobian[(r, c)] * direction[c])
                    .sum();
                tip += v * v;
            }
            let tip = tip.sqrt();
            for speed in SPEEDS {
                let scale = if tip > 1e-3 { speed / tip } else { speed };
                let mut w = world(q0, 0.6);
                w.start_qd = direction.iter().map(|d| d * scale).collect();
                let p = program(
                    spec.clone(),
                    space,
                    mass,
                    vec![phase(
                        "sweep",
                        vec![
                            valley("goal", &target, 400.0, 0.0),
                            damper("air", space, 3.0),
                        ],
                    )],
                    w,
                );
                let label = format!("q0 {q0:?}, q̇0 {:?}", p.world.start_qd);
                let r = run(
                    &p,
                    &RunOptions {
                        trace: true,
                        ..Default::default()
                    },
                )
                .unwrap_or_else(|e| panic!("{label}: {e}"));
                let trace = r.trace.unwrap();
                assert!(
                    trace.data().iter().all(|v| v.is_finite()),
                    "{label}: a number is not finite"
                );
                let phase = &r.summary.phases[0];
                assert!(phase.active_sources.is_empty());
                let ratio = phase.energy_rise / phase.energy_tolerance.max(1e-300);
                if ratio > 1.0 {
                    // Beyond the estimate: the same run with a step four times shorter.
                    let mut finer = p.clone();
                    finer.world.dt /= 4.0;
                    let fine = run(&finer, &RunOptions::default())
                        .unwrap_or_else(|e| panic!("{label} at dt/4: {e}"));
                    let fine_rise = fine.summary.phases[0].energy_rise;
                    eprintln!(
                        "{label}: energy rose {:.3e} J, {ratio:.2} times the estimate; at dt/4 {fine_rise:.3e} J",
                        phase.energy_rise
                    );
                    assert!(
                        fine_rise <= phase.energy_rise / 3.0,
                        "{label}: the rise of {} J fell only to {fine_rise} J at dt/4",
                        phase.energy_rise
                    );
                    beyond += 1;
                }
                worst_rise = worst_rise.max(phase.energy_rise);
                worst_ratio = worst_ratio.max(ratio);
                runs += 1;
            }
        }
    }
    (worst_rise, worst_ratio, runs, beyond)
}

fn two_link_sweep(dense: bool) {
    use std::f64::consts::PI;
    let elbows = [0.0, 0.02, -0.1, 0.3, 1.2, PI - 0.3, PI - 0.02, PI];
    let configurations: Vec<Vec<f64>> = [-1.0, 0.4, 2.0]
        .iter()
        .flat_map(|&q1| elbows.iter().map(move |&q2| vec![q1, q2]))
        .enumerate()
        .filter(|(i, _)| dense || i % 2 == 0)
        .map(|(_, q)| q)
        .collect();
    let directions = vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![0.6, -0.8]];
    let (rise, ratio, runs, beyond) = sweep(
        &two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        &configurations,
        &directions,
    );
    eprintln!(
        "2-link: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its estimate, {beyond} beyond it"
    );
}

fn spherical_sweep(dense: bool) {
    use std::f64::consts::FRAC_PI_2;
    let mut configurations = vec![];
    for pitch in [
        -FRAC_PI_2,
        -FRAC_PI_2 + 0.03,
        -0.5,
        0.3,
        FRAC_PI_2 - 0.03,
        FRAC_PI_2,
    ] {
        for reach in [0.35, 0.8] {
            configurations.push(vec![0.4, pitch, reach]);
        }
    }
    let configurations: Vec<Vec<f64>> = configurations
        .into_iter()
        .enumerate()
        .filter(|(i, _)| dense || i % 2 == 0)
        .map(|(_, q)| q)
        .collect();
    let directions = vec![
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.5, -0.5, 0.3],
    ];
    let (rise, ratio, runs, beyond) = sweep(&spherical(), 3, 4.0, &configurations, &directions);
    eprintln!(
        "spherical: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its estimate, {beyond} beyond it"
    );
}

#[test]
fn the_two_link_arm_is_passive_through_its_singular_configurations() {
    two_link_sweep(false);
}

#[test]
fn the_spherical_arm_is_passive_through_its_singular_configurations() {
    spherical_sweep(false);
}

/// The whole grid: `cargo test -p imp-runtime --test run_singular -- --ignored`.
#[test]
#[ignore = "three minutes in a debug build; the default suite runs half the grid"]
fn the_whole_grid_of_both_arms_is_passive() {
    two_link_sweep(true);
    spherical_sweep(true);
}
