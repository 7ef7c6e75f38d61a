//! Passivity: "in the absence of external active sources the total energy of the
//! system, kinetic plus potential, may never increase" — over random passive tasks
//! (valleys, hills, linear and nonlinear dampers, user potentials), the total energy
//! ½ vᵀ M v + Σ U never rises beyond the integration tolerance.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Anchor, Expr, Field, Func, Shape, Var};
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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn total_energy_never_rises_without_active_sources(
        q1 in -1.5f64..1.5, q2 in 0.9f64..2.2,
        w1 in -1.0f64..1.0, w2 in -1.0f64..1.0,
        kx in 50.0f64..600.0, ky in 50.0f64..600.0, kxy in -0.5f64..0.5,
        target_radius in 0.35f64..0.7, target_angle in -0.8f64..1.2,
        hx in 0.2f64..0.7, hy in -0.3f64..0.5, height in 0.0f64..0.6, radius in 0.05f64..0.2,
        box_hill in any::<bool>(),
        damping in 5.0f64..40.0, drag in 0.0f64..5.0, quartic_gain in 0.0f64..500.0,
        bound in prop::option::of(2.0f64..30.0),
    ) {
        // Tasks inside the reachable annulus (0.1 m to 0.9 m), so the arm stays away
        // from its singular configurations where eq. (12) can only be approximated.
        let (tx, ty) = (target_radius * target_angle.cos(), target_radius * target_angle.sin());
        let q0 = [q1, q2];
        let coupling = kxy * kx.min(ky);
        let mut w = world(&q0, 2.0);
        w.start_qd = vec![w1, w2];
        let hill_shape = if box_hill {
            Shape::Box { center: vec![hx, hy], size: vec![0.05, 0.08] }
        } else {
            Shape::Sphere { center: Anchor::Fixed(vec![hx, hy]), core: 0.01 }
        };
        let primitives = vec![
            prim("valley", Field::Valley {
                target: imp_runtime::program::Target::Fixed(vec![tx, ty]),
                stiffness: vec![vec![kx, coupling], vec![coupling, ky]],
                damping: None,
                bound,
            }),
            prim("hill", Field::Hill { shape: hill_shape, radius, height }),
            damper("air", 2, damping),
            prim("drag", quadratic_drag(drag)),
            prim("bowl", quartic(quartic_gain, [tx, ty])),
        ];
        let p = program(
            two_link([0.0, -9.81, 0.0]),
            2,
            2.0,
            vec![phase("free", primitives)],
            w,
        );
        // Strong fields can fling the end-point through the folded configuration
        // at the base at many metres per second; there eq. (12)'s J⁻¹ G term
        // is ill-conditioned and the run may stop with a coded divergence
        // (see `a_violent_passage_through_the_base_diverges_cleanly`). Passivity
        // is claimed away from singular configurations only.
        let options = RunOptions { trace: true, ..RunOptions::default() };
        let result = run(&p, &options);
        // A start inside a hill's shape is refused up front by the world's
        // preflight (E1014): such a task never runs, so it claims nothing.
        prop_assume!(!matches!(
            result,
            Err(RuntimeError::Diverged { .. }
                | RuntimeError::UnsafeTorque { .. }
                | RuntimeError::UnsafeState { .. }
                | RuntimeError::StartInsideHill { .. })
        ));
        let r = result.unwrap();
        // Away from the singular configurations means: the elbow never comes
        // near stretched or folded (|sin θ₂| ≥ 0.25 throughout), where the
        // joint rates eq. (12) commands grow without bound and a fixed step
        // cannot follow them.
        let trace = r.trace.as_ref().unwrap();
        let min_sin = trace.column("q2").unwrap().map(|q| q.sin().abs()).fold(f64::INFINITY, f64::min);
        prop_assume!(min_sin >= 0.25);
        let phase = &r.summary.phases[0];
        prop_assert!(phase.active_sources.is_empty());
        prop_assume!(phase.damped_ticks == 0);
        // The rise stays within the run's own error estimate (integration and
        // sample-and-hold), in joules, not a fraction of the peak.
        prop_assert!(
            phase.energy_rise <= phase.energy_tolerance,
            "energy rose {} J of a peak {} J (tolerance {} J)",
            phase.energy_rise, phase.energy_peak, phase.energy_tolerance
        );
        prop_assert!(phase.energy_tolerance.is_finite());
        prop_assert_eq!(phase.energy_never_rose, Some(true));
    }
}

/// A case the property test once drew: valley and quartic bowl pull the
/// end-point from (0.07, 0.81) m to (0.25, −0.25) m straight through the base,
/// where the arm folds (θ₂ → π) at over 15 m/s. The runtime must stop with a
/// coded error (divergence, or the controller's refusal of a number, E1009–E1011),
/// not panic and not return NaN.
#[test]
fn a_violent_passage_through_the_base_diverges_cleanly() {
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
    match run(&p, &RunOptions::default()) {
        Err(RuntimeError::Diverged { t, .. })
        | Err(RuntimeError::UnsafeState { t, .. })
        | Err(RuntimeError::UnsafeTorque { t, .. })
        | Err(RuntimeError::UnsafeField { t, .. }) => assert!(t > 0.0 && t.is_finite()),
        Err(other) => panic!("unexpected error {other:?}"),
        // Should the controller learn to pass the singularity, the run must be sane.
        Ok(r) => assert!(r.summary.phases[0].energy_peak.is_finite()),
    }
}
