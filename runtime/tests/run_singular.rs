//! Passive through singular configurations: a dense sweep of every built-in arm's
//! configurations, every singular one among them (the 2-link arm stretched and
//! folded, the redundant 3-link arm with its three links on one line, the spherical
//! arm's boom vertical), started at rest and moving at end-point speeds up to 5 m/s,
//! under a passive task (an undamped valley at the start and a light damper). No run
//! may fail and no number may be NaN. `controller::singular` derives why the
//! continuous closed loop injects no energy, for square arms (R) and redundant ones
//! (R'); what a run at the 1 ms control period may add is discretisation (the
//! plant's integration and the controller's sample-and-hold, both vanishing with
//! dt), so the energy must either stay within the run's own integration error
//! estimate, or, where it exceeds it (fast passages near a singular configuration,
//! where the joints turn fastest), fall at least threefold when the same run is
//! repeated with a step four times shorter: an injection by the continuous control
//! law would not.
//!
//! The default suite sweeps part of the grid (half of it for the square arms, a
//! quarter for the 3-link arm; about two minutes in a debug build on a loaded
//! machine); the whole grid runs with
//! `cargo test -p imp-runtime --test run_singular -- --ignored --nocapture`.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::controller::{ControlInput, Controller};
use imp_runtime::field::FieldSet;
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

fn three_link_sweep(dense: bool) {
    use std::f64::consts::PI;
    // Every singular configuration of the planar 3-link arm has all three links on
    // one line: elbows (q2, q3) in {0, π}²; beside them, near-singular and ordinary
    // ones.
    let elbows = [
        (0.0, 0.0),
        (0.0, PI),
        (PI, 0.0),
        (PI, PI),
        (0.02, -0.02),
        (PI - 0.02, 0.03),
        (0.8, -1.1),
        (1.5, 0.4),
    ];
    let configurations: Vec<Vec<f64>> = [-0.7, 1.1]
        .iter()
        .flat_map(|&q1| elbows.iter().map(move |&(q2, q3)| vec![q1, q2, q3]))
        .enumerate()
        .filter(|(i, _)| dense || i % 4 == 0)
        .map(|(_, q)| q)
        .collect();
    let directions = vec![
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 1.0],
        vec![0.5, -0.7, 0.4],
    ];
    let (rise, ratio, runs, beyond) = sweep(&three_link(), 2, 3.0, &configurations, &directions);
    eprintln!(
        "3-link: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its estimate, {beyond} beyond it"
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

#[test]
fn the_redundant_arm_is_passive_through_its_singular_configurations() {
    three_link_sweep(false);
}

/// The whole grid: `cargo test -p imp-runtime --test run_singular -- --ignored`.
#[test]
#[ignore = "minutes in a debug build; the default suite runs part of the grid"]
fn the_whole_grid_of_every_arm_is_passive() {
    two_link_sweep(true);
    spherical_sweep(true);
    three_link_sweep(true);
}

/// The added inertia each configuration of `grid` gets at rest, from the controller's
/// own tick, on `spec` built with `scaling`.
fn added_inertia(spec: &RobotSpec, scaling: Scaling, space: usize, grid: &[Vec<f64>]) -> Vec<f64> {
    let arm = build_arm(spec, scaling, 0.0, None).unwrap();
    let fields = FieldSet::new(
        &phase("p", vec![damper("air", space, 3.0)]),
        &[],
        &arm.limits,
    )
    .unwrap();
    let mut controller = Controller::new(
        arm.chain,
        space,
        arm.base,
        arm.effort,
        &vec![2.0; space],
        false,
    )
    .unwrap();
    grid.iter()
        .map(|q| {
            let qd = vec![0.0; q.len()];
            let input = ControlInput {
                q,
                qd: &qd,
                interface_force: nalgebra::Vector3::zeros(),
                phase_time: 0.0,
                invaders: &[],
            };
            controller.tick(&fields, &input).unwrap().added_inertia
        })
        .collect()
}

/// The switch-on rule is scale-free: every built-in arm with its lengths and masses
/// ten times larger (the commanded mass unchanged) adds the same inertia at the same
/// configurations, and the grid crosses the threshold both ways.
#[test]
fn the_singular_switch_does_not_depend_on_the_arm_size() {
    let tenfold = Scaling {
        mass: 9.0,
        length: 9.0,
        friction: 0.0,
    };
    let angles: Vec<f64> = (0..=40).map(|i| -0.1 + 0.08 * i as f64).collect();
    let planar2: Vec<Vec<f64>> = angles.iter().map(|&e| vec![0.3, e]).collect();
    let planar3: Vec<Vec<f64>> = angles.iter().map(|&e| vec![0.3, e, -0.5 * e]).collect();
    let boom: Vec<Vec<f64>> = angles.iter().map(|&p| vec![0.3, p - 1.6, 0.6]).collect();
    let boom_scaled: Vec<Vec<f64>> = boom.iter().map(|q| vec![q[0], q[1], 10.0 * q[2]]).collect();
    for (name, spec, space, grid, scaled_grid) in [
        ("2-link", two_link([0.0, -9.81, 0.0]), 2, &planar2, &planar2),
        ("3-link", three_link(), 2, &planar3, &planar3),
        ("spherical", spherical(), 3, &boom, &boom_scaled),
    ] {
        let base = added_inertia(&spec, Scaling::default(), space, grid);
        let large = match &spec {
            // Scaling keeps the column's declared inertia (kg·m²) in proportion to
            // the mass only: the geometrically similar arm has it 1000 times larger.
            RobotSpec::Spherical {
                name,
                height,
                travel,
                column_mass,
                column_inertia,
                boom_mass,
                boom_length,
                boom_inertia,
                friction,
                effort,
                gravity,
                base,
            } => {
                let similar = RobotSpec::Spherical {
                    name: name.clone(),
                    height: 10.0 * height,
                    travel: (10.0 * travel.0, 10.0 * travel.1),
                    column_mass: 10.0 * column_mass,
                    column_inertia: 1000.0 * column_inertia,
                    boom_mass: 10.0 * boom_mass,
                    boom_length: 10.0 * boom_length,
                    boom_inertia: boom_inertia.map(|i| 1000.0 * i),
                    friction: *friction,
                    effort: *effort,
                    gravity: *gravity,
                    base: *base,
                };
                added_inertia(&similar, Scaling::default(), space, scaled_grid)
            }
            _ => added_inertia(&spec, tenfold, space, scaled_grid),
        };
        assert!(
            base.iter().any(|e| *e > 0.1),
            "{name}: never switched on: {base:?}"
        );
        assert!(base.contains(&0.0), "{name}: never off: {base:?}");
        for ((q, a), b) in grid.iter().zip(&base).zip(&large) {
            assert!(
                (a - b).abs() <= 1e-9,
                "{name} at {q:?}: ε {a} at size 1, {b} at size 10"
            );
        }
    }
}
