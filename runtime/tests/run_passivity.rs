//! Passivity: "in the absence of external active sources the total energy of the
//! system, kinetic plus potential, may never increase" — over random passive tasks
//! (valleys, hills, linear and nonlinear dampers, user potentials), the total energy
//! ½ vᵀ M v + Σ U never rises beyond the integration tolerance.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Anchor, Expr, Field, Func, Program, Shape, Var};
use imp_runtime::sim::{RunOptions, RuntimeError, run};
use proptest::prelude::*;

fn b(e: Expr) -> Box<Expr> {
    Box::new(e)
}

/// U = a ((x − cx)⁴ + (y − cy)⁴) and its force −∇U.
fn quartic(a: f64, c: [f64; 2]) -> Field {
    let d = |v: Var, c: f64| Expr::Sub(b(Expr::Var(v)), b(Expr::Const(c)));
    let potential = Expr::Mul(
        b(Expr::Const(a)),
        b(Expr::Add(
            b(Expr::Pow(b(d(Var::X, c[0])), 4.0)),
            b(Expr::Pow(b(d(Var::Y, c[1])), 4.0)),
        )),
    );
    let force = |v: Var, c: f64| Expr::Mul(b(Expr::Const(-4.0 * a)), b(Expr::Pow(b(d(v, c)), 3.0)));
    Field::Potential {
        potential,
        force: vec![force(Var::X, c[0]), force(Var::Y, c[1])],
    }
}

/// F = −c v |v| per axis: v · F ≤ 0.
fn quadratic_drag(c: f64) -> Field {
    let axis = |v: Var| {
        Expr::Mul(
            b(Expr::Const(-c)),
            b(Expr::Mul(
                b(Expr::Var(v)),
                b(Expr::Call(Func::Abs, vec![Expr::Var(v)])),
            )),
        )
    };
    Field::NonlinearDamper {
        force: vec![axis(Var::Vx), axis(Var::Vy)],
    }
}

/// One random passive task on the 2-link arm (gravity compensated): an anisotropic,
/// possibly force-bounded valley, a sphere or box hill, a linear damper, a quadratic
/// drag and a quartic bowl, from a random start and joint velocity.
#[derive(Clone, Debug)]
struct Task {
    q: [f64; 2],
    qd: [f64; 2],
    k: [f64; 3],
    target: [f64; 2],
    hill: [f64; 4],
    box_hill: bool,
    damping: f64,
    drag: f64,
    quartic_gain: f64,
    bound: Option<f64>,
}

impl Task {
    fn program(&self) -> Program {
        // Targets inside the reachable annulus (0.1 m to 0.9 m); the motion may pass
        // through the singular configurations on its way.
        let (tx, ty) = (
            self.target[0] * self.target[1].cos(),
            self.target[0] * self.target[1].sin(),
        );
        let [kx, ky, kxy] = self.k;
        let coupling = kxy * kx.min(ky);
        let mut w = world(&self.q, 2.0);
        w.start_qd = self.qd.to_vec();
        let [hx, hy, height, radius] = self.hill;
        let hill_shape = if self.box_hill {
            Shape::Box {
                center: vec![hx, hy],
                size: vec![0.05, 0.08],
            }
        } else {
            Shape::Sphere {
                center: Anchor::Fixed(vec![hx, hy]),
                core: 0.01,
            }
        };
        let primitives = vec![
            prim(
                "valley",
                Field::Valley {
                    target: imp_runtime::program::Target::Fixed(vec![tx, ty]),
                    stiffness: vec![vec![kx, coupling], vec![coupling, ky]],
                    damping: None,
                    bound: self.bound,
                },
            ),
            prim(
                "hill",
                Field::Hill {
                    shape: hill_shape,
                    radius,
                    height,
                },
            ),
            damper("air", 2, self.damping),
            prim("drag", quadratic_drag(self.drag)),
            prim("bowl", quartic(self.quartic_gain, [tx, ty])),
        ];
        program(
            two_link([0.0, -9.81, 0.0]),
            2,
            2.0,
            vec![phase("free", primitives)],
            w,
        )
    }

    /// Runs the task: `Ok(None)` when the preflight refuses its start (inside the
    /// hill: such a task never runs, so it claims nothing), `Ok(Some(checked))` when the
    /// energy never rose beyond the run's estimate (or, where a fast passage near a
    /// singular configuration exceeds it, the rise falls at least threefold with a
    /// step four times shorter: the discretisation, not the controller; see
    /// `run_singular.rs`), `Err` otherwise.
    fn check(&self) -> Result<Option<Checked>, String> {
        let p = self.program();
        let options = RunOptions {
            trace: true,
            ..RunOptions::default()
        };
        let r = match run(&p, &options) {
            Err(RuntimeError::StartInsideHill { .. }) => return Ok(None),
            Err(e) => return Err(format!("{e}")),
            Ok(r) => r,
        };
        let phase = &r.summary.phases[0];
        if !phase.active_sources.is_empty() || !phase.energy_tolerance.is_finite() {
            return Err(format!("{phase:?}"));
        }
        if !r.trace.unwrap().data().iter().all(|v| v.is_finite()) {
            return Err("a number is not finite".into());
        }
        let mut fine_rise = None;
        if phase.energy_rise > phase.energy_tolerance {
            let mut finer = p.clone();
            finer.world.dt /= 4.0;
            let fine = run(&finer, &RunOptions::default()).map_err(|e| format!("{e}"))?;
            let rise = fine.summary.phases[0].energy_rise;
            if rise > phase.energy_rise / 3.0 {
                return Err(format!(
                    "energy rose {} J of a peak {} J (tolerance {} J), and {rise} J at dt/4",
                    phase.energy_rise, phase.energy_peak, phase.energy_tolerance
                ));
            }
            fine_rise = Some(rise);
        }
        Ok(Some(Checked {
            rise: phase.energy_rise,
            tolerance: phase.energy_tolerance,
            peak: phase.energy_peak,
            fine_rise,
            singular_ticks: phase.damped_ticks,
        }))
    }
}

/// What [`Task::check`] saw of a run that passed: its energy rise, the verdict's
/// tolerance and the peak energy (J), the rise at dt/4 when it was needed, and the
/// ticks near a singular configuration.
#[derive(Clone, Copy, Debug)]
struct Checked {
    rise: f64,
    tolerance: f64,
    peak: f64,
    fine_rise: Option<f64>,
    singular_ticks: u64,
}

/// The case a random seed drew in stop 21's CI, which broke the widened property
/// before the passivity controller existed: from q = (0, 0.431) rad at
/// q̇ = (1.88, −1.55) rad/s a stiff, coupled valley at 0.564 m (282 J at the
/// start) pulls the end-point across the base, lightly damped (5 N·s/m). The
/// sampled loop then gained 2.02 J against a 0.63 J tolerance (0.73 J at dt/4).
#[test]
fn the_fast_passage_a_random_seed_found_stays_within_the_verdict() {
    let task = Task {
        q: [0.0, 0.431385699952333],
        qd: [1.8757843816042197, -1.5494581946440025],
        k: [564.7005529438657, 322.54637822102455, 0.4265191777428842],
        target: [0.5640791723055141, 1.9119252643697935],
        hill: [0.2, 0.0, 0.0, 0.05],
        box_hill: false,
        damping: 5.0,
        drag: 0.0,
        quartic_gain: 0.0,
        bound: None,
    };
    let checked = task
        .check()
        .expect("the run passes")
        .expect("it starts clear");
    eprintln!("{checked:?}");
    assert!(
        checked.rise <= checked.tolerance,
        "rise {} J beyond the tolerance {} J",
        checked.rise,
        checked.tolerance
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Starts anywhere, the elbow's singular configurations (0 and π) included, and
    /// targets out to 0.05 m from the reach's singular boundaries (0.1 m, 0.9 m): no
    /// configuration is excluded (issue 11 §5).
    #[test]
    fn total_energy_never_rises_without_active_sources(
        q1 in -3.1f64..3.1,
        q2 in prop_oneof![Just(0.0), Just(std::f64::consts::PI), -3.1f64..3.1],
        w1 in -2.0f64..2.0, w2 in -2.0f64..2.0,
        kx in 50.0f64..600.0, ky in 50.0f64..600.0, kxy in -0.5f64..0.5,
        target_radius in 0.15f64..0.85, target_angle in -3.1f64..3.1,
        hx in 0.2f64..0.7, hy in -0.3f64..0.5, height in 0.0f64..0.6, radius in 0.05f64..0.2,
        box_hill in any::<bool>(),
        damping in 5.0f64..40.0, drag in 0.0f64..5.0, quartic_gain in 0.0f64..500.0,
        bound in prop::option::of(2.0f64..30.0),
    ) {
        let task = Task {
            q: [q1, q2],
            qd: [w1, w2],
            k: [kx, ky, kxy],
            target: [target_radius, target_angle],
            hill: [hx, hy, height, radius],
            box_hill,
            damping,
            drag,
            quartic_gain,
            bound,
        };
        let outcome = task.check();
        prop_assert!(outcome.is_ok(), "{:?}", outcome);
    }
}

/// 1,000 random passive tasks drawn from a fixed seed, over wider ranges than the
/// property test (any start, elbow included at 0 and π, joint speeds up to 3 rad/s):
/// `cargo test --release -p imp-runtime --test run_passivity -- --ignored --nocapture`
/// (87 s in the release profile on a loaded 2-core machine, stop 22: largest rise
/// 1.836 J within its 17.0 J tolerance, none beyond; stop 26, with the held period
/// predicted at every tick: 0.516 J within its 29.9 J tolerance (task 275), none
/// beyond, about 2 minutes; a debug build does not finish there in half an hour).
/// Prints the largest energy rise.
#[test]
#[ignore = "a thousand 2 s runs; run with --ignored"]
fn a_thousand_random_passive_tasks_never_gain_energy() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut ran, mut refused, mut beyond) = (0, 0, 0);
    let mut passed: Vec<(usize, Checked, String)> = vec![];
    let mut failures = vec![];
    for i in 0..1000 {
        let task = Task {
            q: [rng.random_range(-3.1..3.1), rng.random_range(-3.1..3.1)],
            qd: [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)],
            k: [
                rng.random_range(20.0..800.0),
                rng.random_range(20.0..800.0),
                rng.random_range(-0.5..0.5),
            ],
            target: [rng.random_range(0.15..0.85), rng.random_range(-3.1..3.1)],
            hill: [
                rng.random_range(-0.7..0.7),
                rng.random_range(-0.7..0.7),
                rng.random_range(0.0..1.0),
                rng.random_range(0.05..0.25),
            ],
            box_hill: rng.random_bool(0.5),
            damping: rng.random_range(1.0..40.0),
            drag: rng.random_range(0.0..5.0),
            quartic_gain: if rng.random_bool(0.5) {
                rng.random_range(0.0..500.0)
            } else {
                0.0
            },
            bound: rng.random_bool(0.5).then(|| rng.random_range(2.0..30.0)),
        };
        match task.check() {
            Ok(Some(checked)) => {
                ran += 1;
                beyond += usize::from(checked.fine_rise.is_some());
                passed.push((i, checked, format!("{task:?}")));
            }
            Ok(None) => refused += 1,
            Err(e) => failures.push(format!("task {i} {task:?}: {e}")),
        }
    }
    passed.sort_by(|a, b| b.1.rise.total_cmp(&a.1.rise));
    let largest = passed.first().map_or(0.0, |p| p.1.rise);
    eprintln!(
        "{ran} tasks ran ({refused} refused at the start), largest energy rise {largest:.3e} J, {beyond} beyond their estimate, {} failed",
        failures.len()
    );
    for (i, checked, task) in passed.iter().take(5) {
        eprintln!(
            "task {i}: rise {:.3e} J (tolerance {:.3e} J, peak {:.3e} J, at dt/4 {:?} J, {} ticks near a singular configuration)\n  {task}",
            checked.rise,
            checked.tolerance,
            checked.peak,
            checked.fine_rise,
            checked.singular_ticks
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A case the property test once drew: valley and quartic bowl pull the
/// end-point from (0.07, 0.81) m to (0.25, −0.25) m straight through the base,
/// where the arm folds (θ₂ → π) at over 15 m/s. Eq. (12) with a damped inverse
/// diverged here (E1006); the singular regularisation passes through it, passive
/// up to the discretisation.
#[test]
fn a_violent_passage_through_the_base_stays_passive() {
    let (tx, ty) = (
        0.35 * (-0.775177178523786f64).cos(),
        0.35 * (-0.775177178523786f64).sin(),
    );
    let mut w = world(&[1.082774956070829, 0.9], 2.0);
    w.start_qd = vec![0.10577590909013387, 0.7625268019114889];
    let coupling = -0.38321676568663404 * 50.0;
    let primitives = vec![
        prim(
            "valley",
            Field::Valley {
                target: imp_runtime::program::Target::Fixed(vec![tx, ty]),
                stiffness: vec![vec![50.0, coupling], vec![coupling, 371.0742890132875]],
                damping: None,
                bound: None,
            },
        ),
        damper("air", 2, 5.0),
        prim("bowl", quartic(118.28028744067166, [tx, ty])),
    ];
    let p = program(
        two_link([0.0, -9.81, 0.0]),
        2,
        2.0,
        vec![phase("free", primitives)],
        w,
    );
    let options = RunOptions {
        trace: true,
        ..RunOptions::default()
    };
    let r = run(&p, &options).expect("the run passes the singular configuration");
    let trace = r.trace.as_ref().unwrap();
    assert!(trace.data().iter().all(|v| v.is_finite()));
    // It did pass close to the folded configuration, fast.
    let folded = trace
        .column("q2")
        .unwrap()
        .map(|q| q.sin().abs())
        .fold(f64::INFINITY, f64::min);
    let phase = &r.summary.phases[0];
    eprintln!(
        "closest |sin θ₂| {folded:.2e}, peak speed {:.2} m/s, {} regularised ticks, energy rise {:.3e} J (tolerance {:.3e} J, peak {:.3} J)",
        phase.peak_speed,
        phase.damped_ticks,
        phase.energy_rise,
        phase.energy_tolerance,
        phase.energy_peak
    );
    assert!(phase.damped_ticks > 0, "the regularisation never engaged");
    // At 17 m/s the 1 ms sample-and-hold adds more than the run's estimate; the
    // continuous closed loop adds nothing, so a step four times shorter must cut the
    // rise at least threefold (the rule `run_singular.rs`'s whole grid was judged by
    // before stop 26; it is strict now).
    if phase.energy_rise > phase.energy_tolerance {
        let mut finer = p.clone();
        finer.world.dt /= 4.0;
        let fine = run(&finer, &RunOptions::default()).expect("the finer run passes too");
        let fine_rise = fine.summary.phases[0].energy_rise;
        eprintln!("at dt/4 the energy rose {fine_rise:.3e} J");
        assert!(
            fine_rise <= phase.energy_rise / 3.0,
            "the rise of {} J fell only to {fine_rise} J at dt/4",
            phase.energy_rise
        );
    }
}
