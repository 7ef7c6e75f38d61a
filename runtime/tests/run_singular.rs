//! Passive through singular configurations: a dense sweep of every built-in arm's
//! configurations, every singular one among them (the 2-link arm stretched and
//! folded, the redundant 3-link arm with its three links on one line, the spherical
//! arm's boom vertical), started at rest and moving at end-point speeds up to 5 m/s,
//! under a passive task (an undamped valley at the start and a light damper). No run
//! may fail and no number may be NaN. `controller::singular` derives why the
//! continuous closed loop injects no energy, for square arms (R) and redundant ones
//! (R'); what a run at the 1 ms control period may add is discretisation (the
//! plant's integration and the controller's sample-and-hold), which the held rates
//! of the regularisation, the prediction of the held period
//! (`controller::prediction`) and the passivity controller (`controller::passivity`)
//! treat at the period itself. Every arm must stay within the run's own tolerance in
//! every run, of the default grid and of the whole grid (ignored).
//!
//! The default suite sweeps part of the grid (half of it for the square arms, a
//! quarter for the 3-link arm; about two minutes in a debug build on a loaded
//! machine); the whole grid runs with
//! `cargo test --release -p imp-runtime --test run_singular -- --ignored --nocapture`
//! (8 s in release; in a debug build minutes).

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

/// The programs of the sweep, each with its label: `spec` started from every
/// configuration of `configurations`, moving along every joint direction of
/// `directions` at each speed of [`SPEEDS`], held by a valley at the starting
/// end-point (400 N/m, undamped) and a light damper (3 N·s/m): the end-point swings
/// about its start at up to the starting speed. Along a singular direction (the tip
/// does not move) the joints turn at `speed` rad/s.
fn sweep_programs(
    spec: &RobotSpec,
    space: usize,
    mass: f64,
    configurations: &[Vec<f64>],
    directions: &[Vec<f64>],
) -> Vec<(String, imp_runtime::program::Program)> {
    let arm = build_arm(spec, Scaling::default(), 0.0, None).unwrap();
    let mut ws = Workspace::new(&arm.chain);
    let mut programs = vec![];
    for q0 in configurations {
        let jacobian = robot::jacobian(&arm.chain, &mut ws, q0).unwrap().clone();
        let tip = ws.tip_position() + arm.base;
        let target: Vec<f64> = tip.iter().take(space).copied().collect();
        for direction in directions {
            // The tip speed of a unit joint rate along `direction`.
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
                programs.push((format!("q0 {q0:?}, q̇0 {:?}", p.world.start_qd), p));
            }
        }
    }
    programs
}

/// Runs every program of [`sweep_programs`]; every run's rise must be within the
/// run's own tolerance. Returns the largest energy rise, its largest ratio to the
/// run's tolerance and the number of runs.
fn sweep(
    spec: &RobotSpec,
    space: usize,
    mass: f64,
    configurations: &[Vec<f64>],
    directions: &[Vec<f64>],
) -> (f64, f64, usize) {
    let (mut worst_rise, mut worst_ratio, mut runs) = (0.0f64, 0.0f64, 0);
    for (label, p) in sweep_programs(spec, space, mass, configurations, directions) {
        let outcome = run_passive(&p, &label);
        let ratio = outcome.assert_within_tolerance(&label);
        worst_rise = worst_rise.max(outcome.rise);
        worst_ratio = worst_ratio.max(ratio);
        runs += 1;
    }
    (worst_rise, worst_ratio, runs)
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
    let (rise, ratio, runs) = sweep(
        &two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        &configurations,
        &directions,
    );
    eprintln!(
        "2-link: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its tolerance"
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
    let (rise, ratio, runs) = sweep(&spherical(), 3, 4.0, &configurations, &directions);
    eprintln!(
        "spherical: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its tolerance"
    );
}

/// The 3-link arm's grid (every configuration when `dense`, a quarter of them
/// otherwise) and its joint directions.
fn three_link_grid(dense: bool) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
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
    (configurations, directions)
}

fn three_link_sweep(dense: bool) {
    let (configurations, directions) = three_link_grid(dense);
    let (rise, ratio, runs) = sweep(&three_link(), 2, 3.0, &configurations, &directions);
    eprintln!(
        "3-link: {runs} runs, largest rise {rise:.3e} J, at most {ratio:.3} times its tolerance"
    );
}

/// Within the run's own tolerance at the 1 ms period, every run (stop 22: largest
/// rise 1.4 µJ, at most 0.005 times its tolerance; before the held rate of ε and the
/// passivity controller, 0.60 J and 58 times).
#[test]
fn the_two_link_arm_is_passive_through_its_singular_configurations() {
    two_link_sweep(false);
}

/// Within the run's own tolerance at the 1 ms period, every run (stop 22: at most 0.15
/// times its tolerance; before, 102 times).
#[test]
fn the_spherical_arm_is_passive_through_its_singular_configurations() {
    spherical_sweep(false);
}

/// Within the run's own tolerance at the 1 ms period, every run (stop 24: largest rise
/// 0.136 J, at most 0.94 times its tolerance; stop 26, the held period predicted at
/// every tick by an RK4 step: 0.136 J, 0.936 times). Before the prediction of the held
/// period (`controller::prediction`), 20 of these 64 runs were beyond their tolerance,
/// up to 5.3 times it (0.70 J): where the redundant loop's regularisation switches on
/// at 30 rad/s, the sampled loop's generation grows several-fold from one period to
/// the next (+0.035, +0.21, +0.42 J from q0 (−0.7, 0.02, −0.02) at 5 m/s), faster than
/// an observer that takes the coming period to generate what the last one did can
/// follow; and just outside the regularised region (r just above ρ, entering or
/// leaving it) eq. (12) as written gained 0.1–0.5 J over a few periods where the
/// observer did not look. The prediction sees each period's generation before it is
/// held (to within a few per cent on these runs) and the controller damps it in the
/// same tick. (Stop 22: 9.0 times, 0.84 J; stop 21: 70.5 times, 6.99 J.)
#[test]
fn the_redundant_arm_is_passive_through_its_singular_configurations() {
    three_link_sweep(false);
}

/// The whole grid, every run within its own tolerance: `cargo test --release -p
/// imp-runtime --test run_singular -- --ignored --nocapture the_whole_grid` (stop 26:
/// 8.0 s in release on a loaded 2-core machine; 2-link 288 runs, at most 0.011 times
/// the tolerance; spherical 144, at most 0.148; 3-link 256, at most 0.962).
///
/// Stop 24 judged it by a discretisation rule only (a run beyond its tolerance must
/// fall threefold at dt/4): 10 of the 256 3-link runs were beyond, the same five
/// starts at q1 = −0.7 and 1.1. What rose, each period split into the held command's
/// change on the exact plant (the period integrated finely under the held torque)
/// and the plant's integration error, over the window of the largest rise
/// ([`the_formerly_failing_runs_are_the_held_commands_and_within_their_tolerance`]):
///
/// | start (q2, q3), q̇0 | rise / tolerance | window | held command | integration error (estimate) | G predicted in |
/// |---|---|---|---|---|---|
/// | (π, π), (0, 25, 0) | 1.427 / 0.543 J | 26 periods | 1.427 J | −0.27 mJ (85 mJ) | 11 of 26 |
/// | (π, π), (4.2, −5.8, 3.3) | 57.4 / 3.78 mJ | 56 | 57.4 mJ | −0.1 µJ (1.4 mJ) | 25 of 56 |
/// | (π, π), (8.3, −11.7, 6.7) | 0.196 / 0.173 J | 24 | 0.196 J | −6 µJ (7.0 mJ) | 21 of 24 |
/// | (0.8, −1.1), (2.4, 0, 0) | 4.90 / 4.46 mJ | 34 | 4.90 mJ | 25 nJ (0.69 mJ) | 1 of 34 |
/// | (1.5, 0.4), (19, −27, 15) | 0.222 / 0.140 J | 71 | 0.222 J | −0.5 µJ (1.2 mJ) | 0 of 71 |
///
/// ε and μ² were zero in every period of every window: not the regulariser's growth,
/// and not integration error the estimate misses (it is below a thousandth of the
/// rise, and the estimate covers it). It was the held torque of eq. (12) as written,
/// the redundant arm's `Jᵀ W⁻¹`, with the joints at 2–30 rad/s beyond twice the
/// threshold (`r ≥ 2ρ`), where no prediction was formed: from (π, π) at
/// (4.2, −5.8, 3.3) the prediction matched the fine generation G to 1 % and the
/// passivity controller held the storage flat while r < 2ρ; from period 391 on, past
/// 2ρ, 6.1 mJ a period, falling, went unpredicted and accumulated the whole rise in
/// 30 periods. Stop 26 predicts at every observed tick of the position task: 8 of the
/// 10 then stayed within; the other two (the elbow at 25 rad/s, 0.549 J against
/// 0.542 J) were the midpoint step's own error (G mispredicted by up to 45 %, 11 mJ
/// against 20 mJ), which the RK4 step removes (now 1 mJ of 4.96 J over the window).
#[test]
#[ignore = "the whole grid; 8 s in release, minutes in a debug build"]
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
    // The planar arms are scaled by the runtime's own `Scaling`; the spherical arm is
    // built similar (its column inertia and travel scale too, see `spherical_similar`).
    for (name, spec, similar, scaling, space, grid, scaled_grid) in [
        (
            "2-link",
            two_link([0.0, -9.81, 0.0]),
            two_link([0.0, -9.81, 0.0]),
            tenfold,
            2,
            &planar2,
            &planar2,
        ),
        (
            "3-link",
            three_link(),
            three_link(),
            tenfold,
            2,
            &planar3,
            &planar3,
        ),
        (
            "spherical",
            spherical(),
            spherical_similar(10.0),
            Scaling::default(),
            3,
            &boom,
            &boom_scaled,
        ),
    ] {
        let base = added_inertia(&spec, Scaling::default(), space, grid);
        let large = added_inertia(&similar, scaling, space, scaled_grid);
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

/// One case of [`exactly_singular_configurations_are_regularised_never_a_zero_command`]:
/// an arm, its task space, an exactly singular configuration and a joint velocity.
struct SingularCase {
    name: &'static str,
    spec: RobotSpec,
    space: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Commanded with the end angle φ too (the 3-link arm's square task (x, y, φ)).
    pose: bool,
}

/// `a⁻¹ b` by a dense LU of nalgebra's, not the controller's solves.
fn dense_solve(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DVector<f64>) -> nalgebra::DVector<f64> {
    a.clone()
        .lu()
        .solve(b)
        .expect("positive definite by construction")
}

/// At an exactly singular configuration of each built-in arm (the 2-link arm stretched
/// and folded, the spherical arm's boom vertical, the redundant 3-link arm's links on
/// one line, and the same arm commanding its end angle), eq. (12)'s `J⁻¹` does not
/// exist, and a solve that failed into a zero would command no acceleration at all.
/// The controller instead takes the damped, passive treatment (issue 11 §5) there:
/// at rest its torque is that treatment's, computed here from the definitions with
/// dense matrices — (R) `I (Jᵀ M J + ε I)⁻¹ Jᵀ F + S` for a square arm with ε = ε_max,
/// (R') with `B = Jᵀ (M − Λ_μ) J + (1 + ε) I` for the redundant one, and (R) with
/// `J → J_d`, `M = diag(m, m, I)` for the square pose task (x, y, φ) — which is not the gravity torque
/// alone, and moving through the configuration it stays finite and regularised, with
/// no fault.
#[test]
fn exactly_singular_configurations_are_regularised_never_a_zero_command() {
    use imp_runtime::controller::singular::{SINGULAR_INERTIA, SINGULAR_THRESHOLD};
    use imp_runtime::program::Field;
    use nalgebra::{DMatrix, DVector};
    use std::f64::consts::{FRAC_PI_2, PI};
    let g = [0.0, -9.81, 0.0];
    let cases = [
        ("2-link stretched", two_link(g), 2, vec![0.4, 0.0], false),
        ("2-link folded", two_link(g), 2, vec![-1.0, PI], false),
        (
            "spherical, boom up",
            spherical(),
            3,
            vec![0.4, FRAC_PI_2, 0.6],
            false,
        ),
        (
            "spherical, boom down",
            spherical(),
            3,
            vec![-0.3, -FRAC_PI_2, 0.8],
            false,
        ),
        (
            "3-link on one line",
            three_link(),
            2,
            vec![0.3, 0.0, 0.0],
            false,
        ),
        ("3-link folded", three_link(), 2, vec![0.3, PI, 0.0], false),
        (
            "3-link (x, y, φ) stretched",
            three_link(),
            2,
            vec![0.3, 0.0, 0.7],
            true,
        ),
        (
            "3-link (x, y, φ) folded",
            three_link(),
            2,
            vec![0.3, PI, -0.5],
            true,
        ),
    ]
    .map(|(name, spec, space, q, pose)| SingularCase {
        name,
        qd: (0..q.len()).map(|i| [1.5, -2.0, 0.8][i]).collect(),
        spec,
        space,
        q,
        pose,
    });
    let (mass, inertia, k) = (2.0, 0.05, 400.0);
    for case in &cases {
        let name = case.name;
        let arm = build_arm(&case.spec, Scaling::default(), 0.0, None).unwrap();
        let chain = arm.chain.clone();
        let n = chain.n_joints();
        let space = case.space;
        let mut ws = Workspace::new(&chain);
        let full = robot::jacobian(&chain, &mut ws, &case.q).unwrap().clone();
        let tip = ws.tip_position() + arm.base;
        // A valley off the end-point (a force with a part Jᵀ does not annihilate), a
        // light damper, and for the pose task an orientation valley 0.3 rad away.
        let offset = [0.05, -0.03, 0.02];
        let target: Vec<f64> = (0..space).map(|i| tip[i] + offset[i]).collect();
        let mut primitives = vec![valley("goal", &target, k, 0.0), damper("air", space, 3.0)];
        let phi: f64 = case.q.iter().sum();
        if case.pose {
            let turn =
                nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), phi + 0.3);
            let c = turn.quaternion();
            primitives.push(prim(
                "turn",
                Field::Orientation {
                    target: vec![c.w, c.i, c.j, c.k],
                    stiffness: diag(&[2.0]),
                    damping: Some(diag(&[0.3])),
                    schedule: None,
                },
            ));
        }
        let fields = FieldSet::new(&phase("p", primitives), &[], &arm.limits).unwrap();
        let mut controller = Controller::new(
            arm.chain,
            space,
            arm.base,
            arm.effort,
            &vec![mass; space],
            false,
        )
        .unwrap();
        if case.pose {
            controller = controller.with_orientation(inertia).unwrap();
        }
        let rest = vec![0.0; n];
        let tick = |controller: &mut Controller, qd: &[f64]| {
            let report = *controller
                .tick(
                    &fields,
                    &ControlInput {
                        q: &case.q,
                        qd,
                        interface_force: nalgebra::Vector3::zeros(),
                        phase_time: 0.0,
                        invaders: &[],
                    },
                )
                .unwrap();
            assert!(report.fault.is_none(), "{name}: {:?}", report.fault);
            let torque = controller.torque().to_vec();
            assert!(torque.iter().all(|t| t.is_finite()), "{name}: {torque:?}");
            (report, DVector::from_vec(torque))
        };

        // At rest: the damped treatment's torque, from the definitions.
        let (report, torque) = tick(&mut controller, &rest);
        let force: Vec<f64> = (0..space).map(|i| k * offset[i]).collect();
        for (i, f) in force.iter().enumerate() {
            assert!(
                (report.field_force[i] - f).abs() < 1e-9,
                "{name}: field force {:?}",
                report.field_force
            );
        }
        let i_q = robot::mass_matrix(&chain, &mut ws, &case.q)
            .unwrap()
            .clone();
        let gravity = robot::gravity_torque(&chain, &mut ws, &case.q)
            .unwrap()
            .clone();
        let rows: Vec<usize> = if case.pose {
            vec![0, 1, 5]
        } else {
            (0..space).collect()
        };
        let d = rows.len();
        let j = DMatrix::from_fn(d, n, |r, c| full[(rows[r], c)]);
        let mut wrench: Vec<f64> = force.clone();
        if case.pose {
            wrench.push(report.field_torque.z);
        }
        let masses: Vec<f64> = (0..d)
            .map(|r| if rows[r] < 3 { mass } else { inertia })
            .collect();
        let m = DMatrix::from_diagonal(&DVector::from_vec(masses.clone()));
        let f = DVector::from_vec(wrench);
        let jt_f = j.transpose() * &f;
        assert!(
            jt_f.norm() > 1.0,
            "{name}: the test force must move the joints"
        );
        let accel = {
            let epsilon = report.added_inertia;
            assert!(
                epsilon > 0.99 * SINGULAR_INERTIA,
                "{name}: ε = {epsilon}: not regularised"
            );
            // The pose task's (R) in the scaled coordinates Ĵ = M^½ J_d is this with
            // Ĵᵀ Ĵ = J_dᵀ M J_d and Ĵᵀ F̂ = J_dᵀ F_d (`controller::singular`).
            let task = j.transpose() * &m * &j;
            let b = if n == d {
                task + &i_q * epsilon
            } else {
                // W = J I⁻¹ Jᵀ, Λ_μ = (W + μ²)⁻¹, μ² = ρ λ_max(W) (1 − r/ρ)², r ≈ 0.
                let i_inv_jt = DMatrix::from_columns(
                    &(0..d)
                        .map(|r| dense_solve(&i_q, &j.row(r).transpose()))
                        .collect::<Vec<_>>(),
                );
                let w = &j * &i_inv_jt;
                let largest = w.clone().symmetric_eigen().eigenvalues.max();
                let mu2 = report.damping_shift;
                assert!(
                    (mu2 - SINGULAR_THRESHOLD * largest).abs() <= 1e-9 * largest,
                    "{name}: μ² {mu2} against ρ λ_max(W) = {}",
                    SINGULAR_THRESHOLD * largest
                );
                let lambda = (w + DMatrix::identity(d, d) * mu2).try_inverse().unwrap();
                j.transpose() * (&m - lambda) * &j + &i_q * (1.0 + epsilon)
            };
            dense_solve(&b, &jt_f)
        };
        let expected = &i_q * accel + &gravity;
        let scale = 1.0 + expected.amax();
        assert!(
            (&torque - &expected).amax() <= 1e-9 * scale,
            "{name}: torque {torque:?}, the damped treatment's {expected:?}"
        );
        assert!(
            (&torque - &gravity).amax() > 1e-3 * jt_f.amax(),
            "{name}: the torque is the gravity torque alone: {torque:?}"
        );

        // Moving through it: finite, regularised, no fault, not the safe command.
        let (report, torque) = tick(&mut controller, &case.qd);
        assert!(
            report.added_inertia > 0.99 * SINGULAR_INERTIA,
            "{name}: moving, ε = {}",
            report.added_inertia
        );
        assert!(
            (&torque - &gravity).amax() > 1e-3,
            "{name}: moving, {torque:?}"
        );
    }
}

/// The passivity controller at work (`controller::passivity`): the redundant 3-link
/// arm stretched on one line, its base turning at 4.17 rad/s, swings back through
/// the singular configuration at 4 m/s. The onset of its regularisation there made
/// the sampled loop gain 5.35 J at 1 ms (stop 22, before the held rate of ε and the
/// controller; 2.79 J with the held rate alone, 0.60 J with the observer acting on
/// the last period's generation). With the held period predicted, the controller
/// acts in those periods, the summary says so, and the rise stays within the run's
/// tolerance (stop 24: 0.136 J against 0.161 J).
#[test]
fn the_passivity_controller_acts_in_a_fast_passage_and_says_so() {
    let q0 = vec![-0.7, 0.0, 0.0];
    let arm = build_arm(&three_link(), Scaling::default(), 0.0, None).unwrap();
    let mut ws = Workspace::new(&arm.chain);
    robot::jacobian(&arm.chain, &mut ws, &q0).unwrap();
    let tip = ws.tip_position() + arm.base;
    let mut w = world(&q0, 0.6);
    w.start_qd = vec![4.166666666666666, 0.0, 0.0];
    let p = program(
        three_link(),
        2,
        3.0,
        vec![phase(
            "sweep",
            vec![
                valley("goal", &[tip.x, tip.y], 400.0, 0.0),
                damper("air", 2, 3.0),
            ],
        )],
        w,
    );
    let r = run(&p, &RunOptions::default()).expect("the run passes");
    let phase = &r.summary.phases[0];
    eprintln!(
        "rise {:.4} J (tolerance {:.4} J), {} ticks of the passivity controller, up to {:.3} J a period",
        phase.energy_rise, phase.energy_tolerance, phase.passivity_ticks, phase.passivity_excess
    );
    assert!(phase.damped_ticks > 0, "it passed a singular configuration");
    assert!(phase.passivity_ticks > 0, "the controller never acted");
    assert!(phase.passivity_excess > 0.0);
    assert!(
        phase.energy_rise <= phase.energy_tolerance,
        "rise {} J, tolerance {} J",
        phase.energy_rise,
        phase.energy_tolerance
    );
}

/// The judged energy of a tick's report, J: the kinetic storage (½ vᵀ M v and the
/// loop's joint kinetic energy) and, with the fields' potential, the storage.
fn storage_of(report: &imp_runtime::controller::TickReport, mass: f64) -> (f64, f64) {
    let kinetic = 0.5 * mass * report.v.norm_squared() + report.joint_kinetic_energy;
    (kinetic, kinetic + report.field_potential)
}

/// The held period integrated finely: RK4 of eq. (11) with 200 sub-steps under the
/// held torque `tau` (no interface force, no gravity on the planar arm), from (q, q̇).
fn fine_period(
    chain: &imp_runtime::robot::Chain,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    dt: f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut ws = Workspace::new(chain);
    let steps = 200;
    let h = dt / steps as f64;
    let (mut q, mut qd) = (q.to_vec(), qd.to_vec());
    let mut accel = |q: &[f64], qd: &[f64]| -> Vec<f64> {
        robot::forward_dynamics(chain, &mut ws, q, qd, tau)
            .unwrap()
            .as_slice()
            .to_vec()
    };
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    for _ in 0..steps {
        let (k1q, k1v) = (qd.clone(), accel(&q, &qd));
        let (q2, v2) = (add(&q, &k1q, h / 2.0), add(&qd, &k1v, h / 2.0));
        let (k2q, k2v) = (v2.clone(), accel(&q2, &v2));
        let (q3, v3) = (add(&q, &k2q, h / 2.0), add(&qd, &k2v, h / 2.0));
        let (k3q, k3v) = (v3.clone(), accel(&q3, &v3));
        let (q4, v4) = (add(&q, &k3q, h), add(&qd, &k3v, h));
        let (k4q, k4v) = (v4.clone(), accel(&q4, &v4));
        for i in 0..q.len() {
            q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
    }
    (q, qd)
}

/// One period of a run, decomposed: the judged energy at the tick, at the end of the
/// held period integrated finely, the held command's generation G before the
/// passivity controller's damping (fine), its prediction, β, ε, μ² and the plant's
/// error estimate for the step (the simulator's formula).
struct Period {
    energy: f64,
    exact_end: f64,
    generation: f64,
    predicted: Option<f64>,
    beta: f64,
    epsilon: f64,
    shift: f64,
    estimate: f64,
}

/// Every period of the 3-link run `p`, stepped by the simulator itself, each held
/// period also integrated finely from the plant's state under the torque the
/// controller held, and under that torque less the passivity controller's damping.
fn decompose(p: &imp_runtime::program::Program) -> (Vec<Period>, imp_runtime::sim::RunResult) {
    use imp_runtime::sim::Simulation;
    let mass = 3.0;
    let arm = build_arm(&p.robot, Scaling::default(), 0.0, None).unwrap();
    let chain = arm.chain.clone();
    let fields = FieldSet::new(&p.phases[0], &[], &arm.limits).unwrap();
    let dt = p.world.dt;
    let mut sim = Simulation::new(p, &RunOptions::default()).unwrap();
    let mut periods = vec![];
    let (mut priority, mut last_power) = (0.0, f64::NAN);
    let mut ws = Workspace::new(&chain);
    loop {
        let (q, qd) = (sim.plant().q.clone(), sim.plant().qd.clone());
        let t = sim.time();
        if !sim.step().unwrap() {
            break;
        }
        let report = *sim.controller().report();
        let tau = sim.controller().torque().to_vec();
        let (kinetic, storage) = storage_of(&report, mass);
        if last_power.is_finite() {
            priority += 0.5 * (last_power + report.priority_power) * dt;
        }
        last_power = report.priority_power;
        // The judged storage at the end of a held period under `torque`, and its
        // kinetic storage and end-point, from a clone of the controller.
        let end = |torque: &[f64]| {
            let (q1, qd1) = fine_period(&chain, &q, &qd, torque, dt);
            let mut probe = sim.controller().clone();
            let input = ControlInput {
                q: &q1,
                qd: &qd1,
                interface_force: nalgebra::Vector3::zeros(),
                phase_time: t + dt,
                invaders: &[],
            };
            *probe.tick(&fields, &input).unwrap()
        };
        let held = end(&tau);
        let exact_end = storage_of(&held, mass).1
            - priority
            - 0.5 * (report.priority_power + held.priority_power) * dt;
        // Before β: the held torque without the passivity controller's −β I q̇.
        let beta = report.passivity_damping;
        let inertia = robot::mass_matrix(&chain, &mut ws, &q).unwrap().clone();
        let undamped: Vec<f64> = (0..q.len())
            .map(|i| tau[i] + beta * (0..q.len()).map(|j| inertia[(i, j)] * qd[j]).sum::<f64>())
            .collect();
        let free = end(&undamped);
        let generation =
            storage_of(&free, mass).0 - kinetic - report.field_force.dot(&(free.x - report.x));
        let mut plant = sim.plant().clone();
        let (dx, dv) = plant.error_estimate().unwrap();
        let (_, v) = sim.end_point();
        periods.push(Period {
            energy: storage - priority,
            exact_end,
            generation,
            predicted: report.predicted_generation,
            beta,
            epsilon: report.added_inertia,
            shift: report.damping_shift,
            estimate: report.field_force.dot(&dx).abs() + (v * mass).dot(&dv).abs(),
        });
    }
    (periods, sim.finish())
}

/// What made the five 3-link starts of the whole grid beyond their tolerance before
/// stop 26 rise (see [`the_whole_grid_of_every_arm_is_passive`]), and that they no
/// longer do: `cargo test --release -p imp-runtime --test run_singular -- --ignored
/// --nocapture the_formerly_failing` (about a minute in release). Each period's change
/// of the judged energy splits exactly into the held command's change on the exact
/// plant (the period integrated finely from the plant's state under the torque the
/// controller held) and the plant's integration error (the plant's end against the
/// fine one); over the window from the energy's minimum to its largest rise, the
/// integration error stays within the verdict's own estimate, the held command's
/// generation G (before β) is predicted to 1e-3 of it in every period, and the rise
/// is within the run's tolerance.
#[test]
#[ignore = "a fine integration of every period; run with --release"]
fn the_formerly_failing_runs_are_the_held_commands_and_within_their_tolerance() {
    use std::f64::consts::PI;
    let (configurations, directions) = three_link_grid(true);
    // (q0, the index of the direction, of the speed).
    let starts: [(&[f64], usize, usize); 5] = [
        (&[-0.7, PI, PI], 1, 3),
        (&[-0.7, PI, PI], 3, 2),
        (&[-0.7, PI, PI], 3, 3),
        (&[-0.7, 0.8, -1.1], 0, 2),
        (&[-0.7, 1.5, 0.4], 3, 2),
    ];
    let programs = sweep_programs(&three_link(), 2, 3.0, &configurations, &directions);
    for (q0, direction, speed) in starts {
        let index = configurations
            .iter()
            .position(|q| q.as_slice() == q0)
            .unwrap();
        let (label, p) = &programs[(index * directions.len() + direction) * SPEEDS.len() + speed];
        let (periods, result) = decompose(p);
        let phase = &result.summary.phases[0];
        // The window of the largest rise.
        let (mut low, mut from, mut to, mut rise) = ((f64::INFINITY, 0), 0, 0, 0.0);
        for (k, period) in periods.iter().enumerate() {
            if period.energy < low.0 {
                low = (period.energy, k);
            }
            if period.energy - low.0 > rise {
                (rise, from, to) = (period.energy - low.0, low.1, k);
            }
        }
        let window = &periods[from..to];
        let held: f64 = window.iter().map(|p| p.exact_end - p.energy).sum();
        let error: f64 = (from..to)
            .map(|k| periods[k + 1].energy - periods[k].exact_end)
            .sum();
        let estimate: f64 = window.iter().map(|p| p.estimate).sum();
        let generation: f64 = window.iter().map(|p| p.generation).sum();
        let mispredicted: f64 = window
            .iter()
            .map(|p| (p.predicted.unwrap_or(0.0) - p.generation).abs())
            .sum();
        let acted = window.iter().filter(|p| p.beta > 0.0).count();
        let epsilon = window.iter().fold(0.0f64, |m, p| m.max(p.epsilon));
        let shift = window.iter().fold(0.0f64, |m, p| m.max(p.shift));
        eprintln!(
            "{label}: rise {:.3e} J (tolerance {:.3e} J), periods {from}..{to}: held command {held:.3e} J, integration error {error:.3e} J (estimate {estimate:.3e} J); G {generation:.3e} J, mispredicted by {mispredicted:.3e} J; β in {acted} periods; ε ≤ {epsilon:.3}, μ² ≤ {shift:.3e}",
            phase.energy_rise, phase.energy_tolerance
        );
        assert!(
            (held + error - rise).abs() <= 1e-9 * (1.0 + rise),
            "{label}: the split"
        );
        assert!(
            error.abs() <= estimate,
            "{label}: integration error {error} J"
        );
        assert!(
            window.iter().all(|p| p.predicted.is_some()),
            "{label}: a period not predicted"
        );
        assert!(
            mispredicted <= 1e-3 * window.iter().map(|p| p.generation.abs()).sum::<f64>(),
            "{label}: mispredicted by {mispredicted} J of {generation} J"
        );
        assert!(
            phase.energy_rise <= phase.energy_tolerance,
            "{label}: rise {} J",
            phase.energy_rise
        );
    }
}
