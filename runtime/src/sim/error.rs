//! Errors of a simulated run (codes E1001–E1099). Codes are never renumbered or reused.
//!
//! Every number in these messages is written by the one number style
//! ([`crate::number`]), as the compiler's and the CLI's are: never `NaN`, `inf`, `-0` or
//! a hundred digits; run times by [`number::seconds`].

use crate::number::{self, Scale, seconds};
use miette::Diagnostic;
use thiserror::Error;

/// Everything that can stop a run before or while it runs. The simulator never panics.
#[derive(Clone, Debug, PartialEq, Error, Diagnostic)]
pub enum RuntimeError {
    /// The robot of the program cannot be turned into a model.
    #[error("the robot `{robot}` cannot be built: {message}")]
    #[diagnostic(
        code(E1001),
        help(
            "check the robot's parameters (and, for a URDF robot, that the file and tip link exist)"
        )
    )]
    Robot { robot: String, message: String },

    /// The program does not fit its robot or task space.
    #[error("the program does not fit its robot: {message}")]
    #[diagnostic(
        code(E1002),
        help("recompile the .imp file; give `start q` one value per joint of the robot")
    )]
    Mismatch { message: String },

    /// A primitive that cannot be turned into a field.
    #[error("primitive `{primitive}` of phase `{phase}` cannot be run: {message}")]
    #[diagnostic(
        code(E1003),
        help(
            "hills that follow an invader need an `invader` of that name in the world; joint indices must exist"
        )
    )]
    Primitive {
        phase: String,
        primitive: String,
        message: String,
        /// Where the primitive was written: `file:line:column`.
        location: String,
    },

    /// An `until reached` condition names a valley its phase does not have.
    #[error("phase `{phase}` waits to reach valley `{valley}`, which is not active in it")]
    #[diagnostic(
        code(E1004),
        help("name a valley of the same phase, or leave the name out to wait for all of them")
    )]
    UnknownValley { phase: String, valley: String },

    /// A run option out of range.
    #[error("invalid run option: {message}")]
    #[diagnostic(
        code(E1005),
        help(
            "`--dt` must be positive and finite (1 ms is typical), `--duration` positive, and the run at most 10⁸ steps unless `--max-steps` raises the cap"
        )
    )]
    Options { message: String },

    /// The state became non-finite: the integration went unstable.
    #[error("the simulation diverged at t = {}: {message}", seconds(*.t))]
    #[diagnostic(
        code(E1006),
        help(
            "a smaller `--dt` resolves stiff walls and stiff valleys; check that every elastic field has damping"
        )
    )]
    Diverged { t: f64, message: String },

    /// A robot algorithm failed during the run.
    #[error("the robot model failed at t = {}: {message}", seconds(*.t))]
    #[diagnostic(
        code(E1007),
        help(
            "every joint must move some mass; a URDF with massless end links cannot be simulated"
        )
    )]
    Model { t: f64, message: String },

    /// The trace could not be written.
    #[error("cannot write the trace: {message}")]
    #[diagnostic(code(E1008), help("check that the output path is writable"))]
    Io { message: String },

    /// A primitive's field produced a force (or joint torque) that is not finite or
    /// absurdly large; the controller commanded its safe torque instead.
    #[error("primitive `{primitive}` of phase `{phase}` produced {what} at t = {}", seconds(*.t))]
    #[diagnostic(
        code(E1009),
        help(
            "the controller held {} instead; {}",
            SafeTorque::GravityAndDamping.words(),
            UNSAFE_FIELD_REMEDY
        )
    )]
    UnsafeField {
        t: f64,
        phase: String,
        primitive: String,
        /// What it produced: `a force that is not a number`, `a force of 1e12 N`, …
        what: String,
        /// Where the primitive was written: `file:line:column`.
        location: String,
    },

    /// The torque of eq. (12) was not finite or absurdly large although every field
    /// was fine; the controller commanded its safe torque instead.
    #[error("the commanded torque of joint {joint} was {what} at t = {}", seconds(*.t))]
    #[diagnostic(
        code(E1010),
        help(
            "the controller held {} instead; {}",
            SafeTorque::GravityAndDamping.words(),
            UNSAFE_TORQUE_REMEDY
        )
    )]
    UnsafeTorque {
        t: f64,
        /// 1-based, as in the trace's `tau1…` columns.
        joint: usize,
        what: String,
    },

    /// A state the controller was given is not finite or absurdly large (beyond
    /// `controller::STATE_LIMIT` or `controller::FORCE_LIMIT`).
    #[error("the state at t = {} is unusable: `{slot}[{index}]` is {what}", seconds(*.t))]
    #[diagnostic(
        code(E1011),
        help(
            "the controller held {}; {}",
            SafeTorque::LastGoodGravity.words(),
            UNSAFE_STATE_REMEDY
        )
    )]
    UnsafeState {
        t: f64,
        /// `q`, `qd` or `f_int`.
        slot: &'static str,
        /// 0-based index within the vector.
        index: usize,
        what: String,
    },

    /// The start state puts the end-point inside a wall, a patch or a box: the first
    /// step would meet a contact force the task never asked for (the world preflight,
    /// `world::preflight`). `kind` is the world statement that declared it.
    #[error(
        "the end-point starts {} inside {kind} `{wall}`",
        number::quantity(*.depth_mm / 1e3, "m")
    )]
    #[diagnostic(
        code(E1013),
        help(
            "choose a `start q` whose end-point is on the free side of the {kind} (where its surface's normal points, into free space), or move the {kind}"
        )
    )]
    StartInsideWall {
        kind: &'static str,
        wall: String,
        depth_mm: f64,
    },

    /// The start state puts the end-point inside the shape of a hill of the first
    /// phase, where its force is at its peak and its potential undefined in meaning.
    #[error("the end-point starts inside hill `{hill}` of phase `{phase}`")]
    #[diagnostic(
        code(E1014),
        help("choose a `start q` whose end-point is outside the hill's shape, or move the hill")
    )]
    StartInsideHill { phase: String, hill: String },

    /// A model error that makes the controller's arm impossible.
    #[error("model error {what} {} % is outside (−100 %, +∞)", number::number(*.percent))]
    #[diagnostic(
        code(E1015),
        help(
            "a model error scales a parameter by 1 + error: it must be finite and above −100 % (a mass or length of zero or less does not exist)"
        )
    )]
    ModelErrorRange { what: &'static str, percent: f64 },

    /// A wall, patch or box (`kind`) too stiff to integrate faithfully at the control
    /// step and the most sub-steps the plant takes.
    #[error(
        "{kind} `{wall}` of {} cannot be integrated at dt = {}: it needs {} sub-steps, more than {max}",
        number::quantity(*.stiffness, "N/m"),
        number::quantity(*.dt, "s"),
        number::number(*.needed)
    )]
    #[diagnostic(
        code(E1016),
        help(
            "the plant resolves a contact of stiffness k when ω·h ≤ 0.1 with ω = √(2 k λ_max(W)) and h = dt / sub-steps; use a smaller `--dt` or a softer {kind}"
        )
    )]
    WallTooStiff {
        kind: &'static str,
        wall: String,
        stiffness: f64,
        dt: f64,
        needed: f64,
        max: usize,
    },

    /// An invader moves farther in one control step than a tenth of the radius of a
    /// hill that follows it (`world::preflight::INVADER_STEP_FRACTION`): the
    /// controller, which sees it once per tick, would let the hill jump over the
    /// end-point between ticks.
    #[error(
        "invader `{invader}` moves {} per control step (dt = {}), more than a tenth of the {} radius of hill `{hill}` of phase `{phase}`",
        lengths_mm(*.step_mm, *.radius_mm).0,
        number::quantity(*.dt, "s"),
        lengths_mm(*.step_mm, *.radius_mm).1
    )]
    #[diagnostic(
        code(E1023),
        help(
            "the controller samples the invader once per step: speed · dt must be at most r / 10 for the hill to be felt as it passes; slow the invader (a longer `over` or `period`), widen the hill's `radius`, or use a smaller `--dt`"
        )
    )]
    InvaderTooFast {
        invader: String,
        hill: String,
        phase: String,
        step_mm: f64,
        radius_mm: f64,
        dt: f64,
    },

    /// A phase's `until` condition is decided before the run by the ranges of its
    /// metrics alone (`world::preflight::decide`): `time > -1 s` holds at once,
    /// `speed < 0 m/s` never does.
    #[error(
        "the `until` condition of phase `{phase}` is {} ({location})",
        if *always { "true from the start: the phase would end at its first tick" } else { "never true: it can never end the phase" }
    )]
    #[diagnostic(
        code(E1024),
        help(
            "force, speed, time and distance are never negative, and a phase's time never exceeds its `for` duration: compare with a value inside that range, or remove the condition"
        )
    )]
    DecidedCondition {
        phase: String,
        /// True from the start (else never true).
        always: bool,
        /// Where the phase was written: `file:line:column`.
        location: String,
    },
    /// A phase grasps the workpiece while the end-point is not at it (issue 13 §5): the
    /// hand closes on nothing, and the run ends there.
    #[error(
        "phase `{phase}` grasps workpiece `{workpiece}` at t = {t} s, but the end-point is {distance_mm:.3} mm from it, farther than the {reach_mm} mm a grasp reaches ({location})"
    )]
    #[diagnostic(
        code(E1050),
        help(
            "end the phase before the grasp only once the end-point is at the workpiece: `until reached within 1 mm` on a valley at the workpiece's `at` (or where it was released)"
        )
    )]
    GraspMissed {
        phase: String,
        workpiece: String,
        t: f64,
        distance_mm: f64,
        reach_mm: f64,
        /// Where the phase was written: `file:line:column`.
        location: String,
    },
}

/// The remedy of E1009's help, after what the controller held meanwhile.
const UNSAFE_FIELD_REMEDY: &str = "look in the primitive's expression for a division by zero, a root or logarithm of a negative value, or an overflow at the state it was evaluated in";

/// The remedy of E1010's help, after what the controller held meanwhile.
const UNSAFE_TORQUE_REMEDY: &str = "the robot model or the state is out of the range eq. (12) can be computed in (a mass or inertia near zero, a speed near the limit of `f64`)";

/// The remedy of E1011's help, after what the controller held meanwhile.
const UNSAFE_STATE_REMEDY: &str =
    "joint values must stay within 1e6 (rad, m, rad/s, m/s) and forces within 1e9 N";

/// The safe torque the controller commands in place of one it refuses, before
/// the run stops (E1009–E1011).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafeTorque {
    /// Gravity compensation and joint damping at the current state (E1009, E1010).
    GravityAndDamping,
    /// The gravity torque of the last state that was usable (E1011).
    LastGoodGravity,
}

impl SafeTorque {
    /// What the controller held, in words: `gravity compensation and joint damping`.
    pub fn words(self) -> &'static str {
        match self {
            SafeTorque::GravityAndDamping => "gravity compensation and joint damping",
            SafeTorque::LastGoodGravity => "the gravity torque of the last good state",
        }
    }
}

impl RuntimeError {
    /// For an error the controller met by holding a safe torque (E1009–E1011):
    /// that torque and the remedy, the two parts of its help, so that a caller
    /// in another situation (the compiler's preflight, where nothing has moved
    /// yet) words its own help from them. `None` for every other error, whose
    /// help is all remedy.
    pub fn safe_torque(&self) -> Option<(SafeTorque, &'static str)> {
        match self {
            RuntimeError::UnsafeField { .. } => {
                Some((SafeTorque::GravityAndDamping, UNSAFE_FIELD_REMEDY))
            }
            RuntimeError::UnsafeTorque { .. } => {
                Some((SafeTorque::GravityAndDamping, UNSAFE_TORQUE_REMEDY))
            }
            RuntimeError::UnsafeState { .. } => {
                Some((SafeTorque::LastGoodGravity, UNSAFE_STATE_REMEDY))
            }
            _ => None,
        }
    }
}

/// Two lengths given in mm, written in one scale (`(1 m, 0.08 m)`): E1023's step and
/// radius.
fn lengths_mm(a: f64, b: f64) -> (String, String) {
    let (a, b) = (a / 1e3, b / 1e3);
    let scale = Scale::for_values("m", &[a, b]);
    (scale.quantity(a), scale.quantity(b))
}

/// A refused value in words: `not a number`, `infinite (−∞ N)`, `2e9 N, beyond the
/// limit of 1e9 N` (value and limit in one scale, with the digits that tell them
/// apart). Never `NaN` or `inf`: a message spells out what a non-finite value is, so
/// that no output of imp holds a non-finite number.
pub(crate) fn describe(value: f64, limit: f64, unit: &str) -> String {
    if value.is_finite() {
        let scale = Scale::for_values(unit, &[value, limit]);
        let (shown, bound) = number::apart(value / scale.factor(), limit / scale.factor());
        let unit = scale.unit();
        format!("{shown} {unit}, beyond the limit of {bound} {unit}")
    } else if value.is_nan() {
        "not a number".to_string()
    } else {
        format!("infinite ({}∞ {unit})", if value > 0.0 { "+" } else { "−" })
    }
}

/// What a run's summary warns of beside a phase's energy verdict (codes W0560–W0569).
#[derive(Clone, Debug, PartialEq, Error, Diagnostic)]
pub enum RunWarning {
    /// A joint stop did work on the closed loop that the controller does not sense
    /// (`sim::plant`, "the stop's unsensed work"): the verdict counts it as supplied.
    #[error("the stop of `{joint}` did {work} of work the controller does not sense")]
    #[diagnostic(
        code(W0560),
        severity(Warning),
        help(
            "the verdict counts that work as supplied by the stop; keep the task's path inside the joint's `range` (a valley whose straight path needs the joint beyond it, or a `posture` that holds it off the stop), or widen the range"
        )
    )]
    UnsensedStop {
        joint: String,
        /// The work, written by the number style with its unit (J, mJ, …).
        work: String,
    },
}

impl RunWarning {
    /// The warning for the stop of `joint` having done `work` J of unsensed work.
    pub fn unsensed_stop(joint: &str, work: f64) -> Self {
        RunWarning::UnsensedStop {
            joint: joint.to_string(),
            work: Scale::for_values("J", &[work]).quantity(work),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::describe;

    /// E1016 of a wall of 1e300 N/m at the smallest step: short numbers, not the
    /// 151 digits of the sub-steps it needs (`{}` of an `f64` never uses an
    /// exponent).
    #[test]
    fn a_wall_too_stiff_is_described_in_short_numbers() {
        let message = super::RuntimeError::WallTooStiff {
            kind: "wall",
            wall: "floor".to_string(),
            stiffness: 1e300,
            dt: 1e-300,
            needed: 1.2e150,
            max: 64,
        }
        .to_string();
        assert_eq!(
            message,
            "wall `floor` of 1e300 N/m cannot be integrated at dt = 1e-300 s: it needs 1.2e150 sub-steps, more than 64"
        );
        let usual = super::RuntimeError::WallTooStiff {
            kind: "wall",
            wall: "floor".to_string(),
            stiffness: 1e9,
            dt: 0.001,
            needed: 451.0,
            max: 64,
        }
        .to_string();
        assert_eq!(
            usual,
            "wall `floor` of 1 GN/m cannot be integrated at dt = 1 ms: it needs 451 sub-steps, more than 64"
        ); // A finite surface is named by the statement that declared it.
        let boxed = super::RuntimeError::WallTooStiff {
            kind: "box",
            wall: "left".to_string(),
            stiffness: 1e9,
            dt: 0.001,
            needed: 451.0,
            max: 64,
        }
        .to_string();
        assert_eq!(
            boxed,
            "box `left` of 1 GN/m cannot be integrated at dt = 1 ms: it needs 451 sub-steps, more than 64"
        );
    }

    /// E1013 and E1023 wrote `{:.3} mm` (`150.000 mm`, `1000.000 mm`, and 303 digits
    /// for a step of 1e300 m); they are written in the one number style, every length
    /// of the line in one unit.
    #[test]
    fn lengths_in_run_messages_are_written_in_the_one_number_style() {
        let inside = |depth_mm: f64| {
            super::RuntimeError::StartInsideWall {
                kind: "wall",
                wall: "floor".to_string(),
                depth_mm,
            }
            .to_string()
        };
        assert_eq!(
            inside(150.0),
            "the end-point starts 0.15 m inside wall `floor`"
        );
        assert_eq!(
            inside(0.004),
            "the end-point starts 4 µm inside wall `floor`"
        );
        assert_eq!(
            inside(1e303),
            "the end-point starts 1e300 m inside wall `floor`"
        );
        let fast = |step_mm: f64, radius_mm: f64| {
            super::RuntimeError::InvaderTooFast {
                invader: "ball".to_string(),
                hill: "keep".to_string(),
                phase: "dodge".to_string(),
                step_mm,
                radius_mm,
                dt: 0.001,
            }
            .to_string()
        };
        assert_eq!(
            fast(1000.0, 80.0),
            "invader `ball` moves 1 m per control step (dt = 1 ms), more than a tenth of the 0.08 m radius of hill `keep` of phase `dodge`"
        );
        assert!(
            fast(9.0, 80.0).contains(
                "moves 9 mm per control step (dt = 1 ms), more than a tenth of the 80 mm radius"
            ),
            "{}",
            fast(9.0, 80.0)
        );
        let percent = super::RuntimeError::ModelErrorRange {
            what: "mass",
            percent: -100.0,
        };
        assert_eq!(
            percent.to_string(),
            "model error mass -100 % is outside (−100 %, +∞)"
        );
    }

    #[test]
    fn a_run_time_is_written_in_seconds() {
        let diverged = super::RuntimeError::Diverged {
            t: 1.25,
            message: "q1 is not finite".to_string(),
        };
        assert_eq!(
            diverged.to_string(),
            "the simulation diverged at t = 1.25 s: q1 is not finite"
        );
    }

    /// The parts `safe_torque` gives are the parts the help is made of: the
    /// help reads as docs/diagnostics/E1009.md and E1011.md show it, and it
    /// holds the safe torque's words and then the remedy.
    #[test]
    fn the_safe_torque_and_remedy_are_the_parts_of_the_help() {
        use super::{RuntimeError, SafeTorque};
        use miette::Diagnostic;
        let field = RuntimeError::UnsafeField {
            t: 0.0,
            phase: "hold".to_string(),
            primitive: "push".to_string(),
            what: "a force that is not a number".to_string(),
            location: "a.imp:1:1".to_string(),
        };
        let help = field.help().map(|h| h.to_string());
        assert_eq!(
            help.as_deref(),
            Some(
                "the controller held gravity compensation and joint damping instead; look in the primitive's expression for a division by zero, a root or logarithm of a negative value, or an overflow at the state it was evaluated in"
            )
        );
        let (torque, remedy) = field.safe_torque().expect("E1009 holds a safe torque");
        assert_eq!(torque, SafeTorque::GravityAndDamping);
        assert!(help.as_deref().is_some_and(|h| h.ends_with(remedy)));
        let state = RuntimeError::UnsafeState {
            t: 0.0,
            slot: "q",
            index: 0,
            what: "not a number".to_string(),
        };
        assert_eq!(
            state.help().map(|h| h.to_string()).as_deref(),
            Some(
                "the controller held the gravity torque of the last good state; joint values must stay within 1e6 (rad, m, rad/s, m/s) and forces within 1e9 N"
            )
        );
        assert_eq!(
            state.safe_torque().map(|(t, _)| t),
            Some(SafeTorque::LastGoodGravity)
        );
        let io = RuntimeError::Io {
            message: "disk full".to_string(),
        };
        assert_eq!(io.safe_torque(), None);
    }

    #[test]
    fn a_refused_value_is_described_without_nan_or_inf() {
        assert_eq!(describe(f64::NAN, 1e9, "N"), "not a number");
        assert_eq!(describe(f64::NEG_INFINITY, 1e9, "N"), "infinite (−∞ N)");
        assert_eq!(describe(f64::INFINITY, 1e6, "rad"), "infinite (+∞ rad)");
        assert_eq!(describe(2e9, 1e9, "N"), "2e9 N, beyond the limit of 1e9 N");
        // Just past the limit: the digits that tell the two apart, not "1e9 N beyond 1e9 N".
        assert_eq!(
            describe(1.000_000_1e9, 1e9, "N"),
            "1.0000001e9 N, beyond the limit of 1e9 N"
        );
        assert_eq!(
            describe(-3e12, 1e9, "N"),
            "-3e12 N, beyond the limit of 1e9 N"
        );
    }
}
