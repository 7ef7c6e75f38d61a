//! The world preflight: what the simulator cannot simulate faithfully is refused
//! before anything moves, with a code, so a `.imp` file and a `.ron` program meet the
//! same rules (`Simulation::new` applies them).
//!
//! Checked: model errors in (−100 %, +∞) (E1015); a start with the end-point inside a
//! wall (E1013) or inside the shape of a hill of the first phase (E1014); a wall too
//! stiff for the plant's sub-steps at the chosen dt (E1016, in `Simulation::new`,
//! which knows the plant); an invader too fast for the control step to sample the
//! hill it carries (E1023); a phase condition whose value is decided before the run
//! (E1024). The last two concern the controller alone, so `Session::new` (`imp
//! serve`) applies them too.

use nalgebra::Vector3;

use crate::field::{FieldSet, FieldState};
use crate::program::{
    Anchor, Comparison, Condition, Field, Invader, Metric, ModelError, Motion, Path, Phase,
    Program, Shape,
};
use crate::sim::RuntimeError;

use super::Environment;

/// Refuses a model error that makes a parameter zero, negative or not finite.
///
/// # Errors
///
/// [`RuntimeError::ModelErrorRange`].
pub fn check_model_error(e: &ModelError) -> Result<(), RuntimeError> {
    for (what, value) in [
        ("mass", e.mass),
        ("length", e.length),
        ("friction", e.friction),
    ] {
        if !(value.is_finite() && value > -1.0) {
            return Err(RuntimeError::ModelErrorRange {
                what,
                percent: 100.0 * value,
            });
        }
    }
    Ok(())
}

/// Refuses a start whose end-point `x` (m, world frame) is inside a wall of `env`
/// or inside the shape of a hill of `first` (the first phase's fields, called
/// `phase`), with the invaders at their start positions `invaders`.
///
/// # Errors
///
/// [`RuntimeError::StartInsideWall`], [`RuntimeError::StartInsideHill`].
pub fn check_start(
    env: &Environment,
    x: Vector3<f64>,
    phase: &str,
    first: &FieldSet,
    invaders: &[Vector3<f64>],
) -> Result<(), RuntimeError> {
    for wall in &env.walls {
        let depth = wall.penetration(&x);
        if depth > 0.0 {
            return Err(RuntimeError::StartInsideWall {
                kind: wall.kind,
                wall: wall.name.clone(),
                depth_mm: 1000.0 * depth,
            });
        }
    }
    let state = FieldState {
        phase_time: 0.0,
        x,
        v: Vector3::zeros(),
        invaders,
    };
    for (name, hill) in first.hills() {
        if hill.distance(&state).0 <= 0.0 {
            return Err(RuntimeError::StartInsideHill {
                phase: phase.to_string(),
                hill: name.to_string(),
            });
        }
    }
    Ok(())
}

/// The checks of what the controller alone cannot do faithfully at the control step
/// `dt` s: [`check_invaders`] and [`check_conditions`]. Applied by `Simulation::new`
/// and `Session::new` alike.
///
/// # Errors
///
/// [`RuntimeError::InvaderTooFast`], [`RuntimeError::DecidedCondition`].
pub fn check_controller(program: &Program, dt: f64) -> Result<(), RuntimeError> {
    check_invaders(&program.phases, &program.world.invaders, dt)?;
    check_conditions(&program.phases)
}

/// The farthest an invader may move in one control step, as a fraction of the radius
/// of a hill that follows it: `speed · dt ≤ r / 10`.
///
/// The controller sees an invader once per tick, so a hill carried by it jumps by
/// `speed · dt` between ticks. With at most a tenth of its radius per step, a hill
/// passing over the end-point is sampled at least twenty times across its diameter
/// and at least four times on the ramp of its force from zero (at `s = 1`) to its
/// peak (at `s = 1/√3`, 0.42 r further in). Faster, the hill jumps over the end-point
/// between ticks (at 1,000 m/s and dt = 1 ms it moves 1 m per tick), or, on a circle
/// whose period is the control step, is seen at the same point at every tick.
pub const INVADER_STEP_FRACTION: f64 = 0.1;

/// The path length `motion` covers in one control step of `dt` s, m: its peak speed times
/// `dt`, but at most the whole path for a line or polyline (which then rests at its
/// end). On a circle it is the arc, not the chord, so that a period equal to `dt`
/// (every tick at the same point) counts as the whole circle.
pub fn step_length(motion: &Motion, dt: f64) -> f64 {
    if motion.time.is_nan() || motion.time <= 0.0 {
        return 0.0;
    }
    // The path's own peak speed (constant, minimum-jerk or spline timing).
    let point = crate::field::MovingPoint::new(motion);
    let step = point.peak_speed() * dt;
    match motion.path {
        Path::Circle { .. } => step,
        _ => step.min(point.length()),
    }
}

/// Refuses an invader that moves farther than [`INVADER_STEP_FRACTION`] of the
/// radius of a hill that follows it in one control step of `dt` s.
///
/// # Errors
///
/// [`RuntimeError::InvaderTooFast`], for the first such hill in phase order.
pub fn check_invaders(phases: &[Phase], invaders: &[Invader], dt: f64) -> Result<(), RuntimeError> {
    for phase in phases {
        for primitive in &phase.primitives {
            let Field::Hill { shape, radius, .. } = &primitive.field else {
                continue;
            };
            let (Shape::Point {
                center: Anchor::Invader(name),
            }
            | Shape::Sphere {
                center: Anchor::Invader(name),
                ..
            }) = shape
            else {
                continue;
            };
            let Some(invader) = invaders.iter().find(|i| &i.name == name) else {
                continue;
            };
            let step = step_length(&invader.motion, dt);
            let limit = INVADER_STEP_FRACTION * radius;
            if step.is_nan() || limit.is_nan() || step > limit {
                return Err(RuntimeError::InvaderTooFast {
                    invader: name.clone(),
                    hill: primitive.name.clone(),
                    phase: phase.name.clone(),
                    step_mm: 1000.0 * step,
                    radius_mm: 1000.0 * radius,
                    dt,
                });
            }
        }
    }
    Ok(())
}

/// What is known of a condition before the run: every metric it compares (force,
/// speed, time and distance) is at least zero, and the phase's time at most its
/// duration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decided {
    /// True at every state: the phase ends at its first tick.
    Always,
    /// False at every state: the condition never ends the phase.
    Never,
    /// Depends on the run.
    Open,
}

/// Decides `condition` of a phase lasting at most `duration` s where it can be
/// decided before the run, from the ranges of its metrics alone: `time > -1 s` and
/// `force >= 0 N` always hold, `speed < 0 m/s` and, in a phase of 2 s, `time > 5 s`
/// never do.
pub fn decide(condition: &Condition, duration: Option<f64>) -> Decided {
    match condition {
        // A distance is never negative (validation keeps `within` positive).
        Condition::Reached { within, .. } => {
            if *within < 0.0 {
                Decided::Never
            } else {
                Decided::Open
            }
        }
        // A signed force component and a coordinate can be anything.
        Condition::Force { .. } | Condition::Position { .. } => Decided::Open,
        Condition::Compare { .. } | Condition::DistanceTo { .. } => {
            let (op, value) = match condition {
                Condition::Compare { op, value, .. } | Condition::DistanceTo { op, value, .. } => {
                    (op, value)
                }
                _ => return Decided::Open,
            };
            // The metric's range before the run: [0, max].
            let max = match (condition, duration) {
                (
                    Condition::Compare {
                        metric: Metric::Time,
                        ..
                    },
                    Some(d),
                ) => d,
                _ => f64::INFINITY,
            };
            let value = *value;
            let (always, never) = match op {
                Comparison::Gt => (value < 0.0, value >= max),
                Comparison::Ge => (value <= 0.0, value > max),
                Comparison::Lt => (value > max, value <= 0.0),
                Comparison::Le => (value >= max, value < 0.0),
            };
            if always {
                Decided::Always
            } else if never {
                Decided::Never
            } else {
                Decided::Open
            }
        }
        Condition::And(a, b) => match (decide(a, duration), decide(b, duration)) {
            (Decided::Never, _) | (_, Decided::Never) => Decided::Never,
            (Decided::Always, Decided::Always) => Decided::Always,
            _ => Decided::Open,
        },
        Condition::Or(a, b) => match (decide(a, duration), decide(b, duration)) {
            (Decided::Always, _) | (_, Decided::Always) => Decided::Always,
            (Decided::Never, Decided::Never) => Decided::Never,
            _ => Decided::Open,
        },
    }
}

/// Refuses a phase whose `until` condition is decided before the run (see
/// [`decide`]): true from the start, the phase would end at its first tick; false
/// throughout, the condition would never end it. Either is a mistake that a run
/// would otherwise carry out without a word.
///
/// # Errors
///
/// [`RuntimeError::DecidedCondition`], for the first such phase.
pub fn check_conditions(phases: &[Phase]) -> Result<(), RuntimeError> {
    for phase in phases {
        let Some(condition) = &phase.until else {
            continue;
        };
        let always = match decide(condition, phase.duration) {
            Decided::Open => continue,
            Decided::Always => true,
            Decided::Never => false,
        };
        return Err(RuntimeError::DecidedCondition {
            phase: phase.name.clone(),
            always,
            location: format!(
                "{}:{}:{}",
                phase.location.file, phase.location.line, phase.location.column
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::{Location, Primitive};
    use miette::Diagnostic;

    fn compare(metric: Metric, op: Comparison, value: f64) -> Condition {
        Condition::Compare { metric, op, value }
    }

    #[test]
    fn conditions_are_decided_from_the_ranges_of_their_metrics() {
        use Comparison::*;
        use Metric::*;
        let cases = [
            (compare(Time, Gt, -1.0), None, Decided::Always),
            (compare(Time, Gt, 0.0), None, Decided::Open),
            (compare(Force, Ge, 0.0), None, Decided::Always),
            (compare(Force, Ge, 1e-9), None, Decided::Open),
            (compare(Speed, Lt, 0.0), None, Decided::Never),
            (compare(Speed, Le, 0.0), None, Decided::Open),
            (compare(Distance, Le, -1e-3), None, Decided::Never),
            (compare(Time, Gt, 5.0), Some(2.0), Decided::Never),
            (compare(Time, Gt, 2.0), Some(2.0), Decided::Never),
            (compare(Time, Ge, 2.0), Some(2.0), Decided::Open),
            (compare(Time, Lt, 3.0), Some(2.0), Decided::Always),
            (compare(Time, Gt, 5.0), None, Decided::Open),
            (compare(Force, Gt, 5.0), Some(2.0), Decided::Open),
        ];
        for (condition, duration, expected) in cases {
            assert_eq!(decide(&condition, duration), expected, "{condition:?}");
        }
        let open = compare(Force, Gt, 5.0);
        let always = compare(Time, Gt, -1.0);
        let never = compare(Speed, Lt, -1.0);
        let and =
            |a: &Condition, b: &Condition| Condition::And(Box::new(a.clone()), Box::new(b.clone()));
        let or =
            |a: &Condition, b: &Condition| Condition::Or(Box::new(a.clone()), Box::new(b.clone()));
        assert_eq!(decide(&and(&open, &never), None), Decided::Never);
        assert_eq!(decide(&and(&open, &always), None), Decided::Open);
        assert_eq!(decide(&and(&always, &always), None), Decided::Always);
        assert_eq!(decide(&or(&open, &always), None), Decided::Always);
        assert_eq!(decide(&or(&open, &never), None), Decided::Open);
        assert_eq!(decide(&or(&never, &never), None), Decided::Never);
        let reached = Condition::Reached {
            valley: None,
            within: 1e-3,
            dwell: 0.0,
        };
        assert_eq!(decide(&reached, None), Decided::Open);
    }

    fn phase(until: Option<Condition>, primitives: Vec<Primitive>) -> Phase {
        Phase {
            name: "go".into(),
            primitives,
            duration: Some(1.0),
            until,
            location: Location {
                file: "t.imp".into(),
                line: 3,
                column: 5,
            },
            grasp: None,
            release: None,
            on_condition: None,
            on_duration: None,
            timeout: false,
        }
    }

    #[test]
    fn a_decided_condition_is_e1024_naming_the_phase_and_its_place() {
        let err = check_conditions(&[phase(
            Some(compare(Metric::Time, Comparison::Gt, -1.0)),
            vec![],
        )])
        .unwrap_err();
        assert_eq!(err.code().map(|c| c.to_string()).as_deref(), Some("E1024"));
        let text = err.to_string();
        assert!(
            text.contains("`go`") && text.contains("true from the start"),
            "{text}"
        );
        assert!(
            matches!(err, RuntimeError::DecidedCondition { ref location, .. } if location == "t.imp:3:5")
        );
        let never = check_conditions(&[phase(
            Some(compare(Metric::Speed, Comparison::Lt, -1.0)),
            vec![],
        )])
        .unwrap_err();
        assert!(never.to_string().contains("never true"), "{never}");
        assert!(
            check_conditions(&[phase(
                Some(compare(Metric::Force, Comparison::Gt, 4.0)),
                vec![]
            )])
            .is_ok()
        );
    }

    fn hill_following(invader: &str, radius: f64) -> Primitive {
        Primitive {
            name: "keep".into(),
            field: Field::Hill {
                shape: Shape::Sphere {
                    center: Anchor::Invader(invader.into()),
                    core: 0.03,
                },
                radius,
                height: 0.8,
            },
            location: Location::default(),
        }
    }

    fn invader(path: Path, time: f64) -> Invader {
        Invader {
            name: "ball".into(),
            motion: Motion { path, time },
            radius: 0.03,
        }
    }

    #[test]
    fn the_step_length_is_speed_times_dt_along_the_path() {
        let line = Motion {
            path: Path::Line {
                from: vec![0.0, 0.0],
                to: vec![3.0, 4.0],
            },
            time: 10.0,
        };
        // 5 m in 10 s: 0.5 m/s, 0.5 mm per millisecond.
        assert!((step_length(&line, 1e-3) - 5e-4).abs() < 1e-15);
        // Over in less than a step: the whole path at once, no more.
        let quick = Motion {
            time: 1e-6,
            ..line.clone()
        };
        assert_eq!(step_length(&quick, 1e-3), 5.0);
        // A circle of 0.15 m once per 4 s: 2π·0.15/4 m/s.
        let circle = Motion {
            path: Path::Circle {
                center: vec![0.4, 0.45],
                radius: 0.15,
            },
            time: 4.0,
        };
        let expected = std::f64::consts::TAU * 0.15 / 4.0 * 1e-3;
        assert!((step_length(&circle, 1e-3) - expected).abs() < 1e-15);
        // A period equal to dt: the whole circumference per step (the chord is zero).
        let aliased = Motion {
            time: 1e-3,
            ..circle
        };
        assert!((step_length(&aliased, 1e-3) - std::f64::consts::TAU * 0.15).abs() < 1e-15);
    }

    #[test]
    fn an_invader_faster_than_a_tenth_of_its_hill_radius_per_step_is_e1023() {
        let phases = [phase(None, vec![hill_following("ball", 0.08)])];
        // The example's ball: 0.236 m/s, 0.24 mm per 1 ms step against 8 mm: fine.
        let ball = |time| {
            invader(
                Path::Circle {
                    center: vec![0.4, 0.45],
                    radius: 0.15,
                },
                time,
            )
        };
        assert!(check_invaders(&phases, &[ball(4.0)], 1e-3).is_ok());
        // A period equal to dt is refused.
        let err = check_invaders(&phases, &[ball(1e-3)], 1e-3).unwrap_err();
        assert_eq!(err.code().map(|c| c.to_string()).as_deref(), Some("E1023"));
        // 1,000 m/s: 1 m per step.
        let fast = [invader(
            Path::Line {
                from: vec![0.0, 0.45],
                to: vec![1000.0, 0.45],
            },
            1.0,
        )];
        let err = check_invaders(&phases, &fast, 1e-3).unwrap_err();
        assert!(
            matches!(err, RuntimeError::InvaderTooFast { step_mm, radius_mm, .. }
                if (step_mm - 1000.0).abs() < 1e-9 && (radius_mm - 80.0).abs() < 1e-12),
            "{err:?}"
        );
        // Just inside the criterion of 8 mm per step passes; just outside does not.
        assert!(check_invaders(&phases, &fast, 7.9e-6).is_ok());
        assert!(check_invaders(&phases, &fast, 8.1e-6).is_err());
        // An invader no hill follows is not the controller's concern.
        let unfollowed = [phase(None, vec![])];
        assert!(check_invaders(&unfollowed, &[ball(1e-3)], 1e-3).is_ok());
    }
}
