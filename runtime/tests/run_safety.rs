//! No silent NaN: a field, torque or state that is not finite (or absurdly large)
//! makes the controller command its passive safe torque and report a coded fault;
//! a run ends with the code, a session carries on.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::controller::{ControlInput, Controller, Fault, SAFE_DAMPING_RATE};
use imp_runtime::field::FieldSet;
use imp_runtime::program::{Expr, Field, Func, Program, Var};
use imp_runtime::session::{Session, SessionError};
use imp_runtime::sim::{Plant, RunOptions, RuntimeError, Simulation, run};
use imp_runtime::world::{Environment, Scaling, build_arm};
use miette::Diagnostic;
use nalgebra::Vector3;

/// `F = (sqrt(x − 10), 0)`: NaN everywhere the arm can reach.
fn nan_field() -> imp_runtime::program::Primitive {
    let sqrt = Expr::Call(
        Func::Sqrt,
        vec![Expr::Sub(
            Box::new(Expr::Var(Var::X)),
            Box::new(Expr::Const(10.0)),
        )],
    );
    prim(
        "broken",
        Field::ForceField {
            force: vec![sqrt, Expr::Const(0.0)],
        },
    )
}

/// `F = (1 / (x − x), 0)`: infinite everywhere.
fn infinite_field() -> imp_runtime::program::Primitive {
    let inf = Expr::Div(
        Box::new(Expr::Const(1.0)),
        Box::new(Expr::Sub(
            Box::new(Expr::Var(Var::X)),
            Box::new(Expr::Var(Var::X)),
        )),
    );
    prim(
        "pole",
        Field::ForceField {
            force: vec![inf, Expr::Const(0.0)],
        },
    )
}

fn task(primitives: Vec<imp_runtime::program::Primitive>, gravity: [f64; 3]) -> Program {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let mut all = vec![valley("goal", &x0, 400.0, 40.0)];
    all.extend(primitives);
    program(
        two_link(gravity),
        2,
        2.0,
        vec![phase("p", all)],
        world(&q0, 1.0),
    )
}

fn code(e: &dyn Diagnostic) -> String {
    e.code().map(|c| c.to_string()).unwrap_or_default()
}

#[test]
fn a_nan_or_infinite_field_ends_the_run_with_e1009_naming_the_primitive() {
    for (field, name) in [(nan_field(), "broken"), (infinite_field(), "pole")] {
        let p = task(vec![field], [0.0, -9.81, 0.0]);
        let err = run(&p, &RunOptions::default()).unwrap_err();
        assert_eq!(code(&err), "E1009", "{err}");
        match &err {
            RuntimeError::UnsafeField { t, primitive, .. } => {
                assert_eq!(primitive, name);
                assert_eq!(*t, 0.0);
            }
            other => panic!("{other:?}"),
        }
        // The summary and trace up to the fault have no NaN in them; the last
        // torque is the safe command, gravity compensation at rest.
        let mut sim = Simulation::new(
            &p,
            &RunOptions {
                trace: true,
                ..RunOptions::default()
            },
        )
        .unwrap();
        assert!(sim.step().is_err());
        let tau = sim.controller().torque().to_vec();
        let result = sim.finish();
        let trace = result.trace.unwrap();
        assert!(trace.data().iter().all(|v| v.is_finite()));
        // Gravity torque of two uniform rods (0.5 m, 2 kg; 0.4 m, 1.5 kg) at rest,
        // in closed form: S₁ = g (m₁ c₁ + m₂ l₁) cos q₁ + g m₂ c₂ cos(q₁ + q₂).
        let (q1, q2) = (deg(40.0), deg(60.0));
        let g = 9.81;
        let s2 = g * 1.5 * 0.2 * (q1 + q2).cos();
        let s1 = g * (2.0 * 0.25 + 1.5 * 0.5) * q1.cos() + s2;
        assert!(
            (tau[0] - s1).abs() < 1e-9 && (tau[1] - s2).abs() < 1e-9,
            "{tau:?}"
        );
    }
}

#[test]
fn an_absurd_field_force_is_refused_too() {
    let p = task(
        vec![prim(
            "shove",
            Field::ForceField {
                force: vec![Expr::Const(1e12), Expr::Const(0.0)],
            },
        )],
        [0.0; 3],
    );
    let err = run(&p, &RunOptions::default()).unwrap_err();
    assert_eq!(code(&err), "E1009");
    assert!(err.to_string().contains("1e12 N"), "{err}");
}

#[test]
fn an_absurd_torque_from_finite_fields_is_e1010() {
    // A 1 mg end-point pushed by 1 MN: a = 1e12 m/s², far beyond any torque. On the
    // redundant 3-link arm, where eq. (12) becomes Jᵀ W⁻¹ (a − G): on a square arm a
    // commanded mass this far below the arm's apparent mass engages the singular
    // regularisation (`controller::singular`), whose torque stays finite (the arm
    // then reaches an absurd speed, E1011).
    let q0 = [deg(20.0), deg(50.0), deg(40.0)];
    let mut p = program(
        three_link(),
        2,
        1e-6,
        vec![phase(
            "p",
            vec![prim(
                "shove",
                Field::ForceField {
                    force: vec![Expr::Const(1e6), Expr::Const(0.0)],
                },
            )],
        )],
        world(&q0, 1.0),
    );
    p.endpoint.mass = vec![1e-6; 2];
    let err = run(&p, &RunOptions::default()).unwrap_err();
    assert_eq!(code(&err), "E1010", "{err}");
}

#[test]
fn a_state_of_1e300_is_e1011_in_a_run() {
    let mut p = task(vec![], [0.0; 3]);
    p.world.start_qd = vec![1e300, 0.0];
    let err = run(&p, &RunOptions::default()).unwrap_err();
    assert_eq!(code(&err), "E1011", "{err}");
    assert!(err.to_string().contains("`qd[0]`"), "{err}");
}

/// The safe command is passive: with an exact model the kinetic energy decays as
/// `e^(−2λt)` (module documentation of `controller::safety`), checked on the plant
/// against the closed-form kinetic energy of the two-link arm.
#[test]
fn the_safe_command_lets_the_arm_coast_to_rest_without_falling() {
    let p = task(vec![nan_field()], [0.0, -9.81, 0.0]);
    let arm = build_arm(&p.robot, Scaling::default(), 0.0, None).unwrap();
    let mut controller = Controller::new(
        arm.chain.clone(),
        2,
        arm.base,
        arm.effort.clone(),
        &[2.0, 2.0],
        false,
    )
    .unwrap();
    let fields = FieldSet::new(&p.phases[0], &[], &arm.limits).unwrap();
    let (q0, qd0) = ([0.3, 1.1], [2.0, -3.0]);
    let mut plant = Plant::new(arm.chain, arm.base, 2, &q0, &qd0);
    let dt = 1e-3;
    let env = Environment::new(&p.world, dt, 2, Vector3::new(0.0, -9.81, 0.0), None);
    // Closed-form kinetic energy of two uniform rods.
    let kinetic = |q: &[f64], qd: &[f64]| {
        let (m1, l1, m2, l2) = (2.0, 0.5, 1.5, 0.4);
        let (c1, c2) = (l1 / 2.0, l2 / 2.0);
        let (i1, i2) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
        let m11 = i1 + m1 * c1 * c1 + i2 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * q[1].cos());
        let m12 = i2 + m2 * (c2 * c2 + l1 * c2 * q[1].cos());
        let m22 = i2 + m2 * c2 * c2;
        0.5 * (m11 * qd[0] * qd[0] + 2.0 * m12 * qd[0] * qd[1] + m22 * qd[1] * qd[1])
    };
    let t0 = kinetic(&q0, &qd0);
    let mut last = t0;
    for step in 1..=300 {
        let input = ControlInput {
            q: &plant.q.clone(),
            qd: &plant.qd.clone(),
            interface_force: Vector3::zeros(),
            phase_time: 0.0,
            invaders: &[],
        };
        let report = *controller.tick(&fields, &input).unwrap();
        assert!(matches!(
            report.fault,
            Some(Fault::TaskField { index: 1, .. })
        ));
        assert_eq!(report.field_force, Vector3::zeros());
        let torque = controller.torque().to_vec();
        plant.step(dt, &torque, &env, Vector3::zeros()).unwrap();
        let now = kinetic(&plant.q, &plant.qd);
        assert!(
            now <= last * (1.0 + 1e-9),
            "kinetic energy rose at step {step}"
        );
        last = now;
        let t = step as f64 * dt;
        let expected = t0 * (-2.0 * SAFE_DAMPING_RATE * t).exp();
        assert!(
            (now / expected - 1.0).abs() < 0.1,
            "t = {t}: {now} J against {expected} J"
        );
    }
}

fn session(p: &Program) -> Session {
    Session::new(p, None, None).unwrap()
}

#[test]
fn a_session_answers_a_nan_field_with_the_safe_torque_and_carries_on() {
    let p = task(vec![nan_field()], [0.0; 3]);
    let mut s = session(&p);
    let q = [deg(40.0), deg(60.0)];
    for i in 0..3 {
        let err = s.tick(i as f64 * 1e-3, &q, &[0.0, 0.0], None).unwrap_err();
        assert_eq!(code(&err), "E1009");
        // No gravity and at rest: the safe torque is zero, and finite.
        assert_eq!(s.output().tau(), &[0.0, 0.0]);
    }
}

#[test]
fn a_session_refuses_absurd_states_and_times_without_being_poisoned() {
    let p = task(vec![], [0.0, -9.81, 0.0]);
    let mut s = session(&p);
    let q = [deg(40.0), deg(60.0)];
    let good = s.tick(0.0, &q, &[0.0, 0.0], None).unwrap().tau().to_vec();
    // A finite but absurd velocity: E1011, the held gravity torque of the last good
    // state (at rest in the valley's bottom, the torque was the gravity torque).
    let err = s.tick(0.001, &q, &[1e300, 0.0], None).unwrap_err();
    assert_eq!(code(&err), "E1011", "{err}");
    for (held, good) in s.output().tau().iter().zip(&good) {
        assert!((held - good).abs() < 1e-9, "{held} against {good}");
    }
    let err = s.tick(0.002, &[1e300, 0.0], &[0.0, 0.0], None).unwrap_err();
    assert_eq!(code(&err), "E1011");
    // A time of 1e308 s, then a jump of an hour: refused, and nothing changes.
    for t in [1e308, 3600.0] {
        let err = s.tick(t, &q, &[0.0, 0.0], None).unwrap_err();
        assert!(matches!(err, SessionError::TimeOutOfRange { .. }), "{err}");
        assert_eq!(code(&err), "E1012");
    }
    // Real times are accepted again.
    for i in 3..10 {
        let out = s.tick(i as f64 * 1e-3, &q, &[0.0, 0.0], None).unwrap();
        assert!(out.tau().iter().all(|t| t.is_finite()));
    }
}
