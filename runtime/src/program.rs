//! The program: the compiler's output and the runtime's input, a versioned RON
//! document that is fully resolved — SI units only, every gain derived, every
//! phase with its own list of primitives.
//!
//! This type is the contract between `imp-compiler` and the runtime (as
//! MuJoCo's `mjModel` is between its compiler and its engine). It carries the
//! certificates the compiler proved and the derivation of every derived number,
//! and a source location for every primitive so a runtime event can point at
//! the line it came from. Frames: world axes; vectors have as many components
//! as the task space has coordinates (`Program::space`, 2 or 3).

use serde::{Deserialize, Serialize};

/// The program version this runtime writes.
///
/// Version 2 adds the orientation valley ([`Field::Orientation`], issue 12), the
/// rotational damper and the bias torque ([`Field::RotationalDamper`],
/// [`Field::BiasTorque`]), guards ([`Guard`], issue 12 §4) and a per-axis end-point
/// inertia ([`Inertia::Axes`]); the presses ([`Program::presses`]), the impact certificates
/// ([`Certificates::impacts`]), wall friction ([`Wall::friction`], [`Wall::viscous`])
/// and finite surfaces ([`World::surfaces`]) of issue 13, all absent when unused; and gives hills around shapes with an inside (a
/// sphere with a `core`, a box, a half-space) the signed-distance profile of
/// [`crate::field::Hill`]: the push is strongest at the surface and points outward
/// from inside, where version 1 had no force at or inside the surface. The runtime
/// also reads [`OLDEST_VERSION`]: a version-1 program is a version-2 program without
/// any of these, so it reads version 1 when it has none of them (refusing the new
/// fields, which no version-1 writer could have written, as inconsistent, and such a
/// hill, whose meaning changed, with E0925).
pub const VERSION: u32 = 2;

/// The oldest program version this runtime reads (see [`VERSION`]).
pub const OLDEST_VERSION: u32 = 1;

/// A compiled task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Program {
    /// [`VERSION`] when written by this imp; [`OLDEST_VERSION`] up to it when read.
    pub version: u32,
    /// The `.imp` file this was compiled from, as the compiler was given it.
    pub source: String,
    /// The task's name.
    pub task: String,
    /// Task-space coordinates: 2 for planar arms, 3 otherwise.
    pub space: usize,
    pub robot: RobotSpec,
    pub endpoint: Endpoint,
    /// The phases in order; a task without phases has one, named after the task.
    pub phases: Vec<Phase>,
    /// Points on the arm's links that every hill acts on besides the end-point
    /// (version 2; none in a version-1 program, and none written when empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub guards: Vec<Guard>,
    pub limits: Limits,
    pub world: World,
    pub certificates: Certificates,
    pub derivations: Vec<Derivation>,
    /// The contact-force setpoints of the task's `press` primitives (issue 13
    /// §2), one per primitive, for the run summary; the controller sees only
    /// their valleys. Absent in programs without presses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub presses: Vec<Press>,
}

/// A press: the contact force a primitive asks for along a direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Press {
    /// The valley the press was lowered to.
    pub primitive: String,
    /// The direction the end-point pushes in (unit, world frame).
    pub direction: Vec<f64>,
    /// The force asked for, N.
    pub force: f64,
}

/// The arm, as parameters the runtime builds its model from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum RobotSpec {
    /// Revolute joints about z, links in the x–y plane, from the base out.
    Planar {
        name: String,
        links: Vec<PlanarLinkSpec>,
        /// m/s², world frame, three components (z is zero for a vertical plane).
        gravity: [f64; 3],
        /// Position of the first joint, m.
        base: [f64; 3],
    },
    /// Base yaw, shoulder pitch and prismatic reach.
    Spherical {
        name: String,
        /// Shoulder above the base, m.
        height: f64,
        /// Range of the prismatic reach (min, max), m.
        travel: (f64, f64),
        /// The column turned by the yaw joint: mass kg, inertia about z kg·m².
        column_mass: f64,
        column_inertia: f64,
        /// The sliding boom: mass kg, length m, inertia about its centre kg·m²
        /// (`None`: a uniform rod).
        boom_mass: f64,
        boom_length: f64,
        boom_inertia: Option<f64>,
        /// Viscous friction per joint: N·m·s/rad, N·m·s/rad, N·s/m.
        friction: [f64; 3],
        /// Effort limits per joint: N·m, N·m, N (infinite when not given).
        effort: [f64; 3],
        gravity: [f64; 3],
        base: [f64; 3],
    },
    /// A serial chain read from a URDF file.
    Urdf {
        name: String,
        /// The file, resolved relative to the `.imp` file's directory.
        path: String,
        tip: String,
        base: Option<String>,
        gravity: [f64; 3],
    },
}

/// One link of a planar arm, SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanarLinkSpec {
    pub name: String,
    /// m.
    pub length: f64,
    /// kg.
    pub mass: f64,
    /// Centre of mass from the joint, m (`None`: `length / 2`).
    pub com: Option<f64>,
    /// About the centre of mass, kg·m² (`None`: a uniform rod).
    pub inertia: Option<f64>,
    /// Viscous joint friction, N·m·s/rad.
    pub friction: f64,
    /// Torque limit, N·m (infinite when not given).
    pub effort: f64,
    /// Joint limits (min, max), rad.
    pub range: Option<(f64, f64)>,
}

/// The commanded apparent inertia of the end-point (M of eq. 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Endpoint {
    /// Mass per task-space axis, kg (all equal unless the file asked otherwise).
    pub mass: Vec<f64>,
    /// Rotational inertia, kg·m², for tasks with orientation: the I of
    /// M = diag(m, m, m, I₁, I₂, I₃) (eq. 4).
    pub inertia: Option<Inertia>,
}

/// The end-point's rotational inertia: one I about every axis, or one per world axis
/// (version 2: written as a number or as a list of three; a version-1 program has
/// none or a number).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Inertia {
    /// The same inertia about every axis, kg·m².
    Isotropic(f64),
    /// The inertia about the world's x, y and z axes, kg·m² (a spatial task only).
    Axes([f64; 3]),
}

impl Inertia {
    /// The inertia about the world's x, y and z axes, kg·m².
    pub fn axes(&self) -> [f64; 3] {
        match *self {
            Inertia::Isotropic(i) => [i; 3],
            Inertia::Axes(a) => a,
        }
    }

    /// The smallest inertia about any axis of a task with `space` coordinates (about z
    /// alone for a planar task), kg·m².
    pub fn min(&self, space: usize) -> f64 {
        self.used(space)
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest, as [`Inertia::min`].
    pub fn max(&self, space: usize) -> f64 {
        self.used(space)
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The inertias a task with `space` coordinates turns: about z for a planar task,
    /// all three otherwise.
    fn used(&self, space: usize) -> Vec<f64> {
        let a = self.axes();
        if space == 2 { vec![a[2]] } else { a.to_vec() }
    }
}

impl From<f64> for Inertia {
    fn from(i: f64) -> Self {
        Inertia::Isotropic(i)
    }
}

/// One impedance command of the supervisor (Fig. 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    pub name: String,
    /// Every primitive active in the phase: the task's own, then the phase's.
    pub primitives: Vec<Primitive>,
    /// The phase ends after this long, s.
    pub duration: Option<f64>,
    /// The phase ends when this holds (whichever comes first with `duration`).
    pub until: Option<Condition>,
    pub location: Location,
    /// The workpiece the hand grasps as the phase begins (issue 13 §5): from then on
    /// its mass rides at the end-point (eqs. 9–10). Absent when the phase grasps
    /// nothing (version 2; never in a version-1 program).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<String>,
    /// The workpiece the hand lets go of as the phase begins: it stays where the
    /// end-point leaves it. Absent when the phase releases nothing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub release: Option<String>,
    /// Where the supervisor goes when `until` holds (issue 13 §6). Absent: the
    /// next phase in order, or the end of the task after the last (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_condition: Option<Next>,
    /// Where it goes when `duration` elapses; absent as for `on_condition`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_duration: Option<Next>,
    /// Whether `duration` is a timeout (`after 5 s`) rather than the phase's
    /// planned length (`for 5 s`): the same clock, reported as a timeout.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub timeout: bool,
}

/// Where the supervisor goes when a phase ends (issue 13 §6).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Next {
    /// The phase of this name.
    Phase(String),
    /// The task ends as it should.
    Done,
    /// The task ends as failed (`imp run` exits with status 3).
    Fail,
}

impl Next {
    /// As the language writes it after `then`.
    pub fn as_str(&self) -> &str {
        match self {
            Next::Phase(name) => name,
            Next::Done => "done",
            Next::Fail => "fail",
        }
    }
}

/// Where the supervisor goes from one phase, by phase index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    Phase(usize),
    Done,
    Fail,
}

impl Phase {
    /// A phase named `name` of `primitives` and nothing else: no duration or
    /// condition (it lasts until the run ends), no grasp, release or outcome, no
    /// location. For programs built in code; set other fields with `..Phase::new(…)`.
    pub fn new(name: impl Into<String>, primitives: Vec<Primitive>) -> Self {
        Self {
            name: name.into(),
            primitives,
            duration: None,
            until: None,
            location: Location::default(),
            grasp: None,
            release: None,
            on_condition: None,
            on_duration: None,
            timeout: false,
        }
    }

    /// Whether the phase has any outcome or condition of issue 13 §6, new in
    /// version 2.
    fn has_outcomes(&self) -> bool {
        self.on_condition.is_some()
            || self.on_duration.is_some()
            || self.timeout
            || self
                .until
                .as_ref()
                .is_some_and(Condition::is_new_in_version_2)
    }
}

impl Program {
    /// Where phase `index` goes when it ends by its condition (`condition`
    /// true) or its duration: its outcome, else the next phase in order, else
    /// done. `None` for an outcome that names no phase (the validator refuses it).
    pub fn step_after(&self, index: usize, condition: bool) -> Option<Step> {
        let phase = self.phases.get(index)?;
        let next = if condition {
            &phase.on_condition
        } else {
            &phase.on_duration
        };
        Some(match next {
            None if index + 1 < self.phases.len() => Step::Phase(index + 1),
            None | Some(Next::Done) => Step::Done,
            Some(Next::Fail) => Step::Fail,
            Some(Next::Phase(name)) => {
                Step::Phase(self.phases.iter().position(|p| &p.name == name)?)
            }
        })
    }

    /// The phases phase `index` can go to: by its condition if it has one, by its
    /// duration if it has one (with neither it runs to the end of the run).
    pub fn successors(&self, index: usize) -> Vec<Step> {
        self.outcomes(index).into_iter().map(|(_, s)| s).collect()
    }

    /// Each ending phase `index` can have and where it leads: `(true, step)` by
    /// its condition if it has one, `(false, step)` by its duration if it has one.
    pub fn outcomes(&self, index: usize) -> Vec<(bool, Step)> {
        let Some(phase) = self.phases.get(index) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (has, condition) in [
            (phase.until.is_some(), true),
            (phase.duration.is_some(), false),
        ] {
            if has && let Some(step) = self.step_after(index, condition) {
                out.push((condition, step));
            }
        }
        out
    }

    /// The phase flow (issue 13 §6): which phases the first can reach, and the
    /// first cycle found (phase indices, the first repeated at the end), if any.
    /// One definition for the compiler's checks and the loader's.
    pub fn phase_flow(&self) -> PhaseFlow {
        let n = self.phases.len();
        let mut reachable = vec![false; n];
        // Depth-first with an explicit stack (phase counts are user-sized):
        // colour 0 unseen, 1 on the path, 2 finished.
        let mut colour = vec![0u8; n];
        let mut cycle = None;
        if n > 0 {
            let mut stack: Vec<(usize, Vec<Step>, usize)> = vec![(0, self.successors(0), 0)];
            colour[0] = 1;
            reachable[0] = true;
            while let Some((node, next, i)) = stack.last_mut() {
                let node = *node;
                if *i >= next.len() {
                    colour[node] = 2;
                    stack.pop();
                    continue;
                }
                let step = next[*i];
                *i += 1;
                let Step::Phase(to) = step else { continue };
                match colour[to] {
                    0 => {
                        colour[to] = 1;
                        reachable[to] = true;
                        stack.push((to, self.successors(to), 0));
                    }
                    1 if cycle.is_none() => {
                        let from = stack.iter().position(|(p, _, _)| *p == to).unwrap_or(0);
                        let mut c: Vec<usize> = stack[from..].iter().map(|(p, _, _)| *p).collect();
                        c.push(to);
                        cycle = Some(c);
                    }
                    _ => {}
                }
            }
        }
        PhaseFlow { reachable, cycle }
    }
}

/// What [`Program::phase_flow`] found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PhaseFlow {
    /// Per phase, whether the supervisor can enter it.
    pub reachable: Vec<bool>,
    /// A cycle of phases, the first repeated at the end.
    pub cycle: Option<Vec<usize>>,
}

/// Where something was written.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Location {
    pub file: String,
    /// 1-based.
    pub line: usize,
    /// 1-based, in characters.
    pub column: usize,
}

/// A guard: a sphere fixed in one of the arm's bodies that the task's hills push on,
/// through the point's own Jacobian transpose, as they push on the end-point
/// (issue 12 §4, "the end-effector has extent and shape").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Guard {
    pub name: String,
    /// The link as the task named it (a URDF link, or `link 2` of a built-in arm).
    pub link: String,
    /// The chain body the point is fixed in: the one joint `body` (from 0) moves.
    pub body: usize,
    /// The sphere's centre in that body's frame, m (three components).
    pub offset: [f64; 3],
    /// The sphere's radius, m: a hill acts on the guard at the distance of its
    /// surface, the centre's distance less the radius.
    pub radius: f64,
    pub location: Location,
}

/// A named force field on the end-point (or, for joint-space primitives, on the joints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Primitive {
    pub name: String,
    pub field: Field,
    pub location: Location,
}

/// A square matrix by rows, SI.
pub type Matrix = Vec<Vec<f64>>;

/// The fields. Each gives a force F(x, v, t) on the end-point; the task's
/// force is the plain sum (superposition, Fig. 3c).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Field {
    /// Attraction to a target x₀(t): F = −K e − D ė with e = x − x₀. With a
    /// `bound` b the elastic part is force-bounded: F = −K e while |K e| ≤ b,
    /// and b in the direction of −K e beyond (potential quadratic near the
    /// bottom, linear far away).
    Valley {
        target: Target,
        /// N/m, symmetric positive semidefinite: along a zero eigenvalue (a
        /// free direction, issue 13 §1) the valley exerts no force.
        stiffness: Matrix,
        /// N·s/m, symmetric positive semidefinite; `None` when the valley has no
        /// damping of its own.
        damping: Option<Matrix>,
        /// N.
        bound: Option<f64>,
    },
    /// A bounded repulsive field: a potential of the signed distance from the
    /// shape, between 0 (a radius or more outside) and `height`, with the
    /// profiles of [`crate::field::Hill`] (strongest at the surface of a shape
    /// with an inside, Fig. 3b's around a point or a segment).
    Hill {
        shape: Shape,
        /// m.
        radius: f64,
        /// J.
        height: f64,
    },
    /// Linear dissipation F = D (v₀ − v), D symmetric positive semidefinite.
    Damper {
        /// N·s/m.
        damping: Matrix,
        /// v₀, m/s.
        reference: Vec<f64>,
    },
    /// Nonlinear dissipation: F = f(v), one expression per axis over `vx`, `vy`, `vz`.
    NonlinearDamper { force: Vec<Expr> },
    /// A user potential U(x); `force` is −∇U, differentiated by the compiler.
    Potential { potential: Expr, force: Vec<Expr> },
    /// A user force field F(x) over `x`, `y`, `z`, proved curl-free.
    ForceField { force: Vec<Expr> },
    /// A constant force, N (an active source).
    Bias { force: Vec<f64> },
    /// A joint-space valley: τ = K (q₀ − q) − D q̇, acting in the null space of
    /// the end-point task for redundant arms.
    Posture {
        /// rad or m per joint.
        q: Vec<f64>,
        /// Per joint: N·m/rad (or N/m).
        stiffness: Vec<f64>,
        /// Per joint: N·m·s/rad (or N·s/m).
        damping: Vec<f64>,
    },
    /// Joint-limit hills: for each listed joint, U = height · (1 − s²)² with
    /// s = (distance to the nearer limit) / margin, zero beyond the margin.
    Barrier {
        /// 0-based joint indices.
        joints: Vec<usize>,
        /// The limits (min, max) if given, else the robot's own.
        range: Option<(f64, f64)>,
        /// rad (or m).
        margin: f64,
        /// J.
        height: f64,
    },
    /// Attraction to a target orientation (an orientation valley, issue 12):
    /// `U = 2 εᵀ K ε` with ε the vector part of the error quaternion `Q₀* ⊗ Q`,
    /// torque `τ = −2 R (w K ε + (K ε) × ε) − R₀ D R₀ᵀ ω`, its exact gradient and
    /// damping (see `field::OrientationValley`). A program with one needs the
    /// end-point `inertia` (the I of M = diag(m, m, m, I, I, I), eq. 4), and the
    /// controller then runs the six-coordinate task (x, y, φ for a planar arm).
    Orientation {
        /// Q₀ as `[w, x, y, z]`, a unit quaternion, world ← target; for a planar task
        /// a turn about z (x = y = 0).
        target: Vec<f64>,
        /// N·m/rad in the target frame's axes, symmetric positive definite: 3 × 3,
        /// or 1 × 1 (about z) for a planar task.
        stiffness: Matrix,
        /// N·m·s/rad in the target frame's axes, symmetric positive semidefinite, the
        /// size of the stiffness; `None` when the valley has no damping of its own.
        damping: Option<Matrix>,
        /// A moving target (`orientation A to B over T`): the target turns from
        /// `target` to the schedule's end along the shorter great arc (slerp) and
        /// rests there; absent for a fixed target (version 2, absent in older programs).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        schedule: Option<OrientationSchedule>,
    },
    /// Dissipation on the end-point's spin (a rotational damper, issue 12):
    /// `τ = −D ω`, ω the angular velocity and τ the torque in **world axes** (see
    /// `field::RotationalDamper`). Like an orientation valley it needs the end-point
    /// `inertia` and runs the task with orientation.
    RotationalDamper {
        /// D, N·m·s/rad in world axes, symmetric positive semidefinite: 3 × 3, or
        /// 1 × 1 (about z) for a planar task.
        damping: Matrix,
    },
    /// A constant torque on the end-point (a bias torque, issue 12), N·m in world
    /// axes: an active source with no potential (see `field::BiasTorque`). Like an
    /// orientation valley it needs the end-point `inertia` and runs the task with
    /// orientation.
    BiasTorque {
        /// Three components, or one (about z) for a planar task.
        torque: Vec<f64>,
    },
}

impl Field {
    /// Whether the field acts on the end-point's orientation: an orientation valley, a
    /// rotational damper or a bias torque.
    pub fn is_rotational(&self) -> bool {
        matches!(
            self,
            Field::Orientation { .. } | Field::RotationalDamper { .. } | Field::BiasTorque { .. }
        )
    }
}

impl Program {
    /// Whether any phase has a rotational field ([`Field::is_rotational`]): the
    /// controller then runs the task with orientation (eq. 12 with the 6 × n
    /// Jacobian).
    pub fn has_orientation(&self) -> bool {
        self.has_field(Field::is_rotational)
    }

    /// Whether any primitive of any phase has a field for which `test` holds.
    fn has_field(&self, test: impl Fn(&Field) -> bool) -> bool {
        self.phases
            .iter()
            .any(|phase| phase.primitives.iter().any(|p| test(&p.field)))
    }

    /// The first of the things version 2 added that this program has, named for a
    /// refusal of a version-1 program that has it; `None` when it has none.
    pub fn new_in_version_2(&self) -> Option<&'static str> {
        if self.has_field(|f| matches!(f, Field::Orientation { .. })) {
            Some("orientation fields")
        } else if self.has_field(|f| matches!(f, Field::RotationalDamper { .. })) {
            Some("rotational dampers")
        } else if self.has_field(|f| matches!(f, Field::BiasTorque { .. })) {
            Some("bias torques")
        } else if matches!(self.endpoint.inertia, Some(Inertia::Axes(_))) {
            Some("a per-axis end-point inertia")
        } else if !self.guards.is_empty() {
            Some("guards")
        } else if !self.presses.is_empty() {
            Some("presses")
        } else if !self.certificates.impacts.is_empty() {
            Some("impact certificates")
        } else if self
            .world
            .walls
            .iter()
            .any(|w| w.gains.friction != 0.0 || w.gains.viscous != 0.0)
        {
            Some("wall friction")
        } else if !self.world.surfaces.is_empty() {
            Some("surfaces")
        } else if self.has_payload_changes()
            || self
                .world
                .workpiece
                .as_ref()
                .is_some_and(|w| w.at.is_some())
        {
            Some("grasp and release")
        } else if self.phases.iter().any(Phase::has_outcomes) {
            Some("phase outcomes and conditions")
        } else {
            None
        }
    }

    /// Whether a phase grasps or releases a workpiece (issue 13 §5).
    pub fn has_payload_changes(&self) -> bool {
        self.phases
            .iter()
            .any(|p| p.grasp.is_some() || p.release.is_some())
    }

    /// Whether the workpiece is held before the first phase begins: there is one,
    /// and no phase grasps it before a phase releases it.
    pub fn held_at_start(&self) -> bool {
        self.world.workpiece.is_some() && held_at_start(&self.payload_events())
    }

    /// The payload each phase holds, kg, in phase order (see [`payloads`]).
    pub fn payloads(&self) -> Vec<f64> {
        match &self.world.workpiece {
            Some(w) => payloads(&self.payload_events(), w.mass),
            None => vec![0.0; self.phases.len()],
        }
    }

    /// Per phase: `Some(true)` when it grasps, `Some(false)` when it releases (a
    /// phase that does both, which the validator refuses, counts as a grasp).
    pub fn payload_events(&self) -> Vec<Option<bool>> {
        self.phases
            .iter()
            .map(|p| match (&p.grasp, &p.release) {
                (Some(_), _) => Some(true),
                (None, Some(_)) => Some(false),
                (None, None) => None,
            })
            .collect()
    }
}

/// Whether a workpiece is held before the first phase, given each phase's event
/// (`Some(true)` a grasp, `Some(false)` a release): unless a grasp comes first.
pub fn held_at_start(events: &[Option<bool>]) -> bool {
    events.iter().flatten().next().is_none_or(|grasp| !grasp)
}

/// The payload each phase holds, kg, given each phase's event and the workpiece's
/// `mass`: the mass from the phase that grasps it (or from the start,
/// [`held_at_start`]) up to the phase that releases it, zero otherwise. The one
/// rule the compiler's gains and bounds and the simulator's plant follow.
pub fn payloads(events: &[Option<bool>], mass: f64) -> Vec<f64> {
    let mut held = held_at_start(events);
    events
        .iter()
        .map(|event| {
            if let Some(grasp) = event {
                held = *grasp;
            }
            if held { mass } else { 0.0 }
        })
        .collect()
}

/// Where a valley's bottom is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Target {
    Fixed(Vec<f64>),
    /// Successive targets along a path: a time-varying potential.
    Moving(Motion),
}

/// Motion along a path. A `line` or `polyline` is travelled once at constant
/// speed in `time` seconds, a `MinimumJerk` polyline and a `Spline` once in `time`
/// seconds starting and ending at rest, then the point stays at the end; a `circle` is
/// travelled counter-clockwise (in the x–y plane) once every `time` seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    pub path: Path,
    /// s: `over` for lines and polylines, `period` for circles.
    pub time: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Path {
    Line {
        from: Vec<f64>,
        to: Vec<f64>,
    },
    Polyline {
        points: Vec<Vec<f64>>,
    },
    Circle {
        center: Vec<f64>,
        radius: f64,
    },
    /// A polyline (a line is one of two points) travelled once in `time` s by minimum
    /// jerk: arc length L (10τ³ − 15τ⁴ + 6τ⁵), τ = t/time, at rest at both ends, peak
    /// speed 1.875 L/time (issue 13 §7; `smooth` in the language).
    MinimumJerk {
        points: Vec<Vec<f64>>,
    },
    /// The clamped cubic spline through the points, travelled once in `time` s: knot
    /// times proportional to the chord lengths, C² at the interior knots, at rest at
    /// both ends (issue 13 §7; `spline(a, b, …)` in the language).
    Spline {
        points: Vec<Vec<f64>>,
    },
}

/// An orientation valley's schedule: slerp from its `target` to `to` in `time` s, at
/// the constant angular speed θ/T about the fixed axis of the turn between them, then
/// rest at `to` (see `field::OrientationValley`). An active source, like a moving
/// position target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientationSchedule {
    /// The final orientation `[w, x, y, z]`, a unit quaternion, world ← target.
    pub to: Vec<f64>,
    /// s, positive.
    pub time: f64,
}

/// The shape a hill repels from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// d = |x − c|.
    Point { center: Anchor },
    /// δ = |x − c| − core, negative inside.
    Sphere { center: Anchor, core: f64 },
    /// d = distance to the segment.
    Segment { from: Vec<f64>, to: Vec<f64> },
    /// δ = signed distance to the axis-aligned box, negative inside.
    Box { center: Vec<f64>, size: Vec<f64> },
    /// δ = n · (x − p) with unit normal n, negative behind the plane.
    HalfSpace { normal: Vec<f64>, through: Vec<f64> },
}

impl Shape {
    /// Whether the shape has an inside: a sphere with a positive `core`, a box with
    /// every edge (of the program's space) positive, a half-space. Its hill has the
    /// signed-distance profile of [`crate::field::Hill`]; a point, a segment and a
    /// box with a zero edge (a plate) have nothing inside and keep Fig. 3b's.
    pub fn has_inside(&self) -> bool {
        match self {
            Shape::Point { .. } | Shape::Segment { .. } => false,
            Shape::Sphere { core, .. } => *core > 0.0,
            Shape::Box { size, .. } => !size.is_empty() && size.iter().all(|edge| *edge > 0.0),
            Shape::HalfSpace { .. } => true,
        }
    }
}

/// A hill's centre: fixed, or carried by an invader of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Anchor {
    Fixed(Vec<f64>),
    Invader(String),
}

/// A scalar expression over the end-point's state, SI, compiled from the user's
/// text. Vector expressions are stored one component per `Expr`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Expr {
    Const(f64),
    Var(Var),
    Neg(Box<Expr>),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    Div(Box<Expr>, Box<Expr>),
    /// A constant real exponent.
    Pow(Box<Expr>, f64),
    Call(Func, Vec<Expr>),
}

/// The state variables an expression may read: the end-point's position (m) and
/// velocity (m/s), world frame, and the time since the phase began (s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Var {
    X,
    Y,
    Z,
    Vx,
    Vy,
    Vz,
    /// The time since the phase began, s (issue 13 §7; version 2, never in a
    /// version-1 program).
    T,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Func {
    Sqrt,
    Abs,
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Min,
    Max,
    Atan2,
}

/// What ends a phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Condition {
    /// Within `within` m of the target of the named valley, or of every valley
    /// of the phase when `valley` is `None`, without a break for `dwell` s
    /// (version 2; absent, zero: at once).
    Reached {
        valley: Option<String>,
        within: f64,
        #[serde(default, skip_serializing_if = "is_zero")]
        dwell: f64,
    },
    Compare {
        metric: Metric,
        op: Comparison,
        /// SI.
        value: f64,
    },
    /// The interface force on the end-point along `direction` (unit, world
    /// frame), N: `force.y > 5 N`, `force along (0, 1) > 5 N` (version 2).
    Force {
        direction: Vec<f64>,
        op: Comparison,
        value: f64,
    },
    /// The end-point's coordinate `axis` (0 = x), m: `x < 0.2 m` (version 2).
    Position {
        axis: usize,
        op: Comparison,
        value: f64,
    },
    /// The distance from the end-point to the target of valley `name`, or to
    /// the shape of hill `name`, of the phase, m: `distance to seat < 1 mm`
    /// (version 2).
    DistanceTo {
        name: String,
        op: Comparison,
        value: f64,
    },
    And(Box<Condition>, Box<Condition>),
    Or(Box<Condition>, Box<Condition>),
}

impl Condition {
    /// Whether any part of the condition is new in version 2.
    pub fn is_new_in_version_2(&self) -> bool {
        // Walked with an explicit stack: conditions are user-sized.
        let mut stack = vec![self];
        while let Some(c) = stack.pop() {
            match c {
                Condition::Reached { dwell, .. } if *dwell != 0.0 => return true,
                Condition::Force { .. }
                | Condition::Position { .. }
                | Condition::DistanceTo { .. } => return true,
                Condition::And(a, b) | Condition::Or(a, b) => {
                    stack.push(a);
                    stack.push(b);
                }
                _ => {}
            }
        }
        false
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Metric {
    /// |F_int|, N.
    Force,
    /// |v|, m/s.
    Speed,
    /// Time since the phase began, s.
    Time,
    /// Distance to the nearest valley target of the phase, m.
    Distance,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Comparison {
    Gt,
    Ge,
    Lt,
    Le,
}

/// Limits the task declared.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// m/s.
    pub speed: Option<f64>,
    /// N.
    pub force: Option<f64>,
    /// The declared workspace box (from, to), m.
    pub workspace: Option<(Vec<f64>, Vec<f64>)>,
    /// rad/s: a bound on the end-point's angular speed |ω| the compiler proves
    /// (`limit rotational speed`, issue 12); absent when not declared (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angular_speed: Option<f64>,
}

/// The simulated environment (`imp run` only; the controller never reads it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct World {
    /// Joint positions, rad or m.
    pub start_q: Vec<f64>,
    /// Joint velocities.
    pub start_qd: Vec<f64>,
    pub walls: Vec<Wall>,
    /// Finite contact surfaces, patches and boxes (issue 13 §5); absent when
    /// none (version 2).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub surfaces: Vec<Surface>,
    pub workpiece: Option<Workpiece>,
    pub noise: Option<Noise>,
    pub invaders: Vec<Invader>,
    pub model_error: ModelError,
    /// Whether the controller measures the interface force F_int.
    pub force_sensing: bool,
    /// Simulated time, s.
    pub duration: f64,
    /// Control and integration step, s.
    pub dt: f64,
}

/// The gains of a contact, a [`Wall`] or a [`Surface`]: a spring–damper along
/// the push direction and friction along the surface while in contact. One
/// definition and one validation for both; in the RON they are written inline,
/// after the contact's own fields (see [`contact_layout`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactGains {
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
    /// Coulomb friction coefficient μ along the surface (issue 13 §5);
    /// zero (absent) for a frictionless contact.
    pub friction: f64,
    /// Viscous friction along the surface while in contact, N·s/m; zero
    /// (absent) for none.
    pub viscous: f64,
}

/// A stiff spring–damper surface acting on the end-point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "contact_layout::Wall", into = "contact_layout::Wall")]
pub struct Wall {
    pub name: String,
    /// Unit normal, pointing out of the wall into free space.
    pub normal: Vec<f64>,
    pub through: Vec<f64>,
    pub gains: ContactGains,
}

/// A finite contact surface (issue 13 §5): a spring–damper contact like a
/// [`Wall`], whose penetration and push direction come from the nearest point
/// of a finite solid (`world/surface.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "contact_layout::Surface", into = "contact_layout::Surface")]
pub struct Surface {
    pub name: String,
    pub shape: SurfaceShape,
    pub gains: ContactGains,
}

/// The RON layout of [`Wall`] and [`Surface`] (program version 2): the fields
/// of the contact, then its [`ContactGains`] inline (`stiffness`, `damping`,
/// and `friction` and `viscous` absent when zero), as they were written before
/// the gains had a struct of their own. serde's `flatten` would write a RON map
/// instead of a struct, so each contact converts through a struct of this
/// layout, declared by one macro that lists the gains once.
mod contact_layout {
    use super::{ContactGains, SurfaceShape, is_zero};
    use serde::{Deserialize, Serialize};

    macro_rules! contact {
        ($name:ident { $($field:ident: $ty:ty),* $(,)? }) => {
            #[derive(Clone, Serialize, Deserialize)]
            pub struct $name {
                $($field: $ty,)*
                stiffness: f64,
                damping: f64,
                #[serde(default, skip_serializing_if = "is_zero")]
                friction: f64,
                #[serde(default, skip_serializing_if = "is_zero")]
                viscous: f64,
            }

            impl From<super::$name> for $name {
                fn from(contact: super::$name) -> Self {
                    let ContactGains { stiffness, damping, friction, viscous } = contact.gains;
                    Self { $($field: contact.$field,)* stiffness, damping, friction, viscous }
                }
            }

            impl From<$name> for super::$name {
                fn from(layout: $name) -> Self {
                    let gains = ContactGains {
                        stiffness: layout.stiffness,
                        damping: layout.damping,
                        friction: layout.friction,
                        viscous: layout.viscous,
                    };
                    Self { $($field: layout.$field,)* gains }
                }
            }
        };
    }

    contact!(Wall {
        name: String,
        normal: Vec<f64>,
        through: Vec<f64>,
    });
    contact!(Surface {
        name: String,
        shape: SurfaceShape,
    });
}

/// The solid of a [`Surface`], m, task-space coordinates (world frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SurfaceShape {
    /// A rectangle (a segment in the plane) with centre `center` and unit
    /// `normal` out of it, extending `size[i] / 2` either way along its
    /// in-plane axes: `along` (unit, perpendicular to the normal) and, in 3-D,
    /// normal × along. It is the face of a solid that extends without end
    /// behind it, so an end-point pushed past its rim is pushed out sideways.
    Patch {
        center: Vec<f64>,
        normal: Vec<f64>,
        along: Vec<f64>,
        /// Edge lengths: one in the plane, two in space, m.
        size: Vec<f64>,
        /// Rounding of the rim, m (zero, absent, for a sharp rim).
        #[serde(default, skip_serializing_if = "is_zero")]
        radius: f64,
    },
    /// A box with centre `center` and edge lengths `size` along the axes of
    /// `orientation` (a unit quaternion `[w, x, y, z]`, world ← box; a turn
    /// about z in the plane), its edges and corners rounded by `radius`.
    Box {
        center: Vec<f64>,
        size: Vec<f64>,
        orientation: [f64; 4],
        /// m (zero, absent, for sharp edges).
        #[serde(default, skip_serializing_if = "is_zero")]
        radius: f64,
    },
}

/// The world statement that declares a surface of this shape.
pub fn surface_head(shape: &SurfaceShape) -> &'static str {
    match shape {
        SurfaceShape::Patch { .. } => "patch",
        SurfaceShape::Box { .. } => "box",
    }
}

/// Whether a value is zero, for fields written only when set.
/// "s" when `n` is not one: the plural of a counted noun in a message
/// ("1 value", "2 values").
pub fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A workpiece (eqs. 9–10): while the hand holds it, its mass adds to the end-point's.
///
/// It is held from the start unless a phase grasps it before any phase releases
/// it; a workpiece that is not held sits still where it is (at `at` until its
/// first grasp, where the end-point let go of it after a release), supported,
/// exerting no force and in nothing's way (see [`Program::payloads`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workpiece {
    pub name: String,
    /// kg.
    pub mass: f64,
    /// Where it waits to be grasped, m (task-space coordinates); present exactly
    /// when the first phase that names it grasps it (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<Vec<f64>>,
}

/// Zero-mean white-noise force of strength S: variance S/dt per step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// N²·s.
    pub strength: f64,
    pub seed: u64,
    /// The strength S_r of a white-noise torque on the end-point, N²·m²·s (variance
    /// S_r/dt per step and rotational axis); absent for no torque (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<f64>,
}

/// An object moving through the workspace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Invader {
    pub name: String,
    pub motion: Motion,
    /// m (zero for a point).
    pub radius: f64,
}

/// Relative errors of the controller's model against the plant, e.g. 0.2 for +20 %.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelError {
    pub mass: f64,
    pub length: f64,
    pub friction: f64,
}

/// What the compiler proved before anything moves.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Certificates {
    /// Whether the task is passive: total energy can never increase.
    pub passive: bool,
    /// Why (or why not), one sentence each.
    pub reasons: Vec<String>,
    /// From rest, the highest speed the fields can produce, m/s, per phase.
    pub speed_bounds: Vec<SpeedBound>,
    /// Sources that can inject energy, with what they can inject.
    pub active_sources: Vec<ActiveSource>,
    /// The peak force of every hill, N.
    pub hill_peaks: Vec<(String, f64)>,
    /// Per phase and wall, the fastest the end-point can move into the wall
    /// and the impact force that gives (issue 13 §3); absent without walls.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub impacts: Vec<Impact>,
}

/// How hard the end-point can hit a wall in one phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Impact {
    pub phase: String,
    pub wall: String,
    /// The most speed into the wall, m/s.
    pub speed: f64,
    /// The impact force that speed gives against the wall, v (√(k_w m) + c_w), N.
    pub force: f64,
    /// How the speed was bounded, in words.
    pub rule: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedBound {
    pub phase: String,
    /// m/s; `None` when no bound exists (an active source can inject unbounded energy).
    pub speed: Option<f64>,
    /// The energy the fields can release, J.
    pub energy: Option<f64>,
    /// The primitive that contributes most.
    pub dominant: Option<String>,
    /// Which bound held and why, in words (empty when there is none).
    #[serde(default)]
    pub rule: String,
    /// The bound on the end-point's angular speed in the phase, for a task with
    /// orientation (issue 12); absent for a task without (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angular: Option<AngularBound>,
}

/// The bound on the end-point's angular speed |ω| in one phase of a task with
/// orientation: ½ I |ω|² within the rotational energy, or the rotational dissipation
/// bound (see the compiler's `analysis::speed`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngularBound {
    /// rad/s; `None` when no bound exists (a bias torque injects unbounded energy).
    pub speed: Option<f64>,
    /// The energy bound it rests on, J (`None`: not bounded).
    pub energy: Option<f64>,
    /// The primitive that contributes most.
    pub dominant: Option<String>,
    /// Which bound held and why, in words.
    pub rule: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActiveSource {
    pub primitive: String,
    /// "bias force", "moving target", "moving invader".
    pub kind: String,
    /// The most energy it can inject, J, where bounded.
    pub energy: Option<f64>,
    /// The most power it can inject, W, where bounded.
    pub power: Option<f64>,
    /// How the bound depends on the motion, in words.
    pub note: String,
}

/// One derived number: `seat.stiffness = F_tol / X_tol = 10 N / 1 mm = 10 kN/m (eq. 32)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Derivation {
    /// `primitive.quantity`.
    pub quantity: String,
    /// The rule, e.g. `F_tol / X_tol`.
    pub rule: String,
    /// Each input: name, SI value, unit.
    pub inputs: Vec<(String, f64, String)>,
    /// The result per component, SI.
    pub value: Vec<f64>,
    pub unit: String,
    /// The paper's equation, e.g. `eq. 32`.
    pub equation: String,
    /// Set when an explicitly written value overrides this one.
    pub overridden_by: Option<f64>,
}

/// Why a program could not be loaded.
#[derive(Clone, Debug, PartialEq, thiserror::Error, miette::Diagnostic)]
pub enum ProgramError {
    #[error("the program is not valid RON at line {line}, column {column}: {message}")]
    #[diagnostic(
        code(E0901),
        help(
            "programs are written by `imp compile`; recompile the .imp file rather than editing the program"
        )
    )]
    Malformed {
        message: String,
        line: usize,
        column: usize,
    },
    #[error(
        "program version {found} is not supported (this imp reads versions {OLDEST_VERSION} to {VERSION})"
    )]
    #[diagnostic(code(E0902), help("recompile the .imp file with this version of imp"))]
    UnknownVersion { found: u32 },
    #[error(
        "version-1 program: hill `{hill}` of phase `{phase}` surrounds a shape with an inside, whose hills have another profile since version 2"
    )]
    #[diagnostic(
        code(E0925),
        help(
            "recompile the .imp file with this version of imp: the hill now pushes hardest at the shape's surface and outward from inside it, where version 1 had no force"
        )
    )]
    OldHillProfile { phase: String, hill: String },
    #[error("the program is inconsistent: {message}")]
    #[diagnostic(
        code(E0903),
        help("recompile the .imp file; programs are not meant to be edited by hand")
    )]
    Inconsistent { message: String },
    #[error("the program holds a number that is not finite: {message}")]
    #[diagnostic(
        code(E0904),
        help(
            "recompile the .imp file; the compiler refuses values that overflow or are not numbers"
        )
    )]
    NotFinite { message: String },
    #[error("the program holds a value out of its range: {message}")]
    #[diagnostic(
        code(E0905),
        help(
            "recompile the .imp file; masses, lengths, radii, heights and time steps are positive"
        )
    )]
    OutOfRange { message: String },
    #[error("the program holds a gain matrix the language does not allow: {message}")]
    #[diagnostic(
        code(E0906),
        help(
            "recompile the .imp file; stiffness and damping must be symmetric positive semidefinite"
        )
    )]
    NotDefinite { message: String },
    #[error("the program holds an expression too deep to evaluate: {message}")]
    #[diagnostic(
        code(E0907),
        help("recompile the .imp file; programs are not meant to be edited by hand")
    )]
    TooDeep { message: String },
}

impl Program {
    /// Reads a program, checking its version first so that a program from
    /// another version of imp gets a clear error rather than a parse error.
    pub fn from_ron(text: &str) -> Result<Program, ProgramError> {
        // Named like the real type: pretty RON writes `Program(…)`.
        #[derive(Deserialize)]
        #[serde(rename = "Program")]
        struct VersionOnly {
            version: u32,
        }
        let options = ron::Options::default().with_recursion_limit(RON_NESTING_LIMIT);
        let malformed = |e: ron::error::SpannedError| ProgramError::Malformed {
            message: e.code.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
        };
        // A struct with only `version` accepts any program that has one.
        let version: VersionOnly = options.from_str(text).map_err(malformed)?;
        if !(OLDEST_VERSION..=VERSION).contains(&version.version) {
            return Err(ProgramError::UnknownVersion {
                found: version.version,
            });
        }
        let program: Program = options.from_str(text).map_err(malformed)?;
        if program.version < 2
            && let Some(what) = program.new_in_version_2()
        {
            return Err(ProgramError::Inconsistent {
                message: format!(
                    "a version-{} program has no {what} (they are new in version 2)",
                    program.version
                ),
            });
        }
        // Version 1 differs otherwise only in the profile of hills around shapes with
        // an inside: without them the program means what it meant.
        if program.version < 2
            && let Some((phase, hill)) = program.hill_with_an_inside()
        {
            return Err(ProgramError::OldHillProfile { phase, hill });
        }
        program.validate()?;
        Ok(program)
    }

    /// The first hill (phase and primitive names) around a shape with an inside
    /// ([`Shape::has_inside`]).
    pub fn hill_with_an_inside(&self) -> Option<(String, String)> {
        self.phases.iter().find_map(|phase| {
            phase.primitives.iter().find_map(|primitive| {
                let Field::Hill { shape, .. } = &primitive.field else {
                    return None;
                };
                shape
                    .has_inside()
                    .then(|| (phase.name.clone(), primitive.name.clone()))
            })
        })
    }

    /// Writes the program as pretty RON.
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::new()
            .struct_names(true)
            .compact_arrays(true)
            .indentor("  ".to_string());
        // A validated program nests at most MAX_EXPR_DEPTH + a few levels, far
        // below the writer's limit.
        ron::Options::default()
            .with_recursion_limit(RON_NESTING_LIMIT)
            .to_string_pretty(self, config)
            .expect("a program always serialises")
    }

    /// The single definition of a runnable program, applied to every loaded
    /// program (and by the compiler to every program it writes): the first
    /// violation as an error with its code.
    pub fn validate(&self) -> Result<(), ProgramError> {
        match self.violations().into_iter().next() {
            None => Ok(()),
            Some(v) => Err(v.into_error()),
        }
    }

    /// Every way this program is not runnable, in program order: sizes agree
    /// with the task space and the joint count; every number is finite
    /// (effort limits may be infinite); masses, lengths, inertias, radii,
    /// heights, margins, dt and phase durations are positive; a valley's
    /// stiffness and every damping matrix are symmetric positive
    /// semidefinite; joint-space gains, wall gains,
    /// friction and noise are not negative; expression trees are at most
    /// [`MAX_EXPR_DEPTH`] deep; an orientation valley has a unit quaternion
    /// target (a turn about z for a planar task), a definite rotational stiffness
    /// and a semidefinite damping of the rotation's size, a rotational damper a
    /// semidefinite damping and a bias torque a vector of the rotation's size (3, or
    /// 1 for a planar task), and a program with any of them an end-point inertia.
    pub fn violations(&self) -> Vec<Violation> {
        let mut v = Validator {
            n: self.space,
            out: Vec::new(),
        };
        if !(self.space == 2 || self.space == 3) {
            v.push(
                Place::Program,
                "the task space",
                Problem::Size(format!("{} coordinate{}", self.space, plural(self.space))),
            );
            return v.out;
        }
        if self.phases.is_empty() {
            v.push(
                Place::Program,
                "the program",
                Problem::Size("no phases".to_string()),
            );
        }
        let endpoint = |slot: &str| Place::Item {
            section: "endpoint",
            slot: slot.to_string(),
        };
        v.vector(endpoint("mass"), "the end-point mass", &self.endpoint.mass);
        for m in &self.endpoint.mass {
            v.positive(endpoint("mass"), "the end-point mass", *m);
        }
        if let Some(inertia) = self.endpoint.inertia {
            if matches!(inertia, Inertia::Axes(_)) && self.space == 2 {
                v.push(
                    endpoint("inertia"),
                    "the end-point inertia",
                    Problem::Size("per axis: a planar task turns about z alone".to_string()),
                );
            }
            for i in inertia.axes() {
                v.positive(endpoint("inertia"), "the end-point inertia", i);
            }
        } else if self.has_orientation() {
            v.push(
                endpoint("inertia"),
                "the end-point inertia",
                Problem::Size("missing: a task with orientation needs it (eq. 4)".to_string()),
            );
        }
        let joints = v.robot(&self.robot);
        v.guards(&self.guards, joints);
        v.world(&self.world, joints);
        v.limits(&self.limits);
        // A press reports on one of the phases' valleys, along a direction.
        for p in &self.presses {
            let what = format!("the press `{}`", p.primitive);
            v.vector(Place::Program, &what, &p.direction);
            let length = p.direction.iter().map(|x| x * x).sum::<f64>().sqrt();
            v.positive(
                Place::Program,
                &format!("{what}: the direction's length"),
                length,
            );
            v.positive(Place::Program, &what, p.force);
            let valley = self
                .phases
                .iter()
                .flat_map(|ph| &ph.primitives)
                .any(|q| q.name == p.primitive && matches!(q.field, Field::Valley { .. }));
            if !valley {
                v.push(
                    Place::Program,
                    &what,
                    Problem::Size("names no valley of any phase".to_string()),
                );
            }
        }
        v.payload(self);
        v.flow(self);
        for (pi, phase) in self.phases.iter().enumerate() {
            let place = |slot: &'static str| Place::Phase { phase: pi, slot };
            if let Some(d) = phase.duration {
                v.positive(place("for"), "the phase duration", d);
            }
            if let Some(c) = &phase.until {
                v.condition(place("until"), c);
            }
            for (index, p) in phase.primitives.iter().enumerate() {
                v.primitive(pi, index, p, joints);
            }
        }
        v.out
    }
}

/// The deepest expression tree a program may hold. The front end allows 100
/// levels in a source expression (`imp_grammar::MAX_EXPR_DEPTH`), and lowering
/// and differentiation (−∇U, the product rule) can make a derived tree deeper
/// than its source, so the program allows a generous multiple; RON reads and
/// writes programs with a nesting limit above it (`RON_NESTING_LIMIT`), and
/// the validator walks trees without recursion.
pub const MAX_EXPR_DEPTH: usize = 384;

/// The nesting limit of the RON reader and writer: RON counts two levels per
/// expression node (the enum and its variant's contents), so twice
/// `MAX_EXPR_DEPTH` plus a program's structs and lists (about ten levels),
/// with room to spare. A deeper document is malformed (E0903), never a stack overflow.
pub const RON_NESTING_LIMIT: usize = 1024;

/// Where in a program a violation is, for the compiler to find its source.
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    /// The program as a whole.
    Program,
    /// A statement of the end-point, world, robot or limits:
    /// `section` is `endpoint`, `world`, `robot` or `limit`, `slot` the
    /// statement's head or property (`mass`, `dt`, `wall`, `link`, `speed`).
    Item { section: &'static str, slot: String },
    /// A phase's own slot (`for`, `until`).
    Phase { phase: usize, slot: &'static str },
    /// A property of a primitive of a phase, by its name in the language
    /// (`stiffness`, `damping`, `at`, `radius`).
    Primitive {
        phase: usize,
        index: usize,
        slot: &'static str,
    },
}

/// What is wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// A size or a count does not match.
    Size(String),
    /// Infinite or NaN.
    NotFinite(f64),
    /// Zero or negative where only positive values mean something.
    NotPositive(f64),
    /// Negative where zero is allowed.
    Negative(f64),
    /// A matrix differs from its transpose: row, column (1-based), both values.
    NotSymmetric(usize, usize, f64, f64),
    /// A matrix's smallest eigenvalue is not positive (definite) or is
    /// negative (semidefinite).
    NotDefinite(f64),
    NotSemidefinite(f64),
    /// An expression tree deeper than [`MAX_EXPR_DEPTH`].
    TooDeep(usize),
}

/// One way a program is not runnable.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    pub place: Place,
    /// What it concerns, for messages: "`hold`: stiffness", "the end-point mass".
    pub what: String,
    pub problem: Problem,
}

impl Violation {
    /// A sentence: "`hold`: stiffness is not finite (inf)".
    pub fn message(&self) -> String {
        let w = &self.what;
        match &self.problem {
            Problem::Size(m) => format!("{w}: {m}"),
            Problem::NotFinite(x) => format!("{w} is not finite ({x})"),
            Problem::NotPositive(x) => format!("{w} must be positive, not {x}"),
            Problem::Negative(x) => format!("{w} must not be negative, not {x}"),
            Problem::NotSymmetric(i, j, a, b) => {
                format!("{w} is not symmetric: [{i}][{j}] = {a} but [{j}][{i}] = {b}")
            }
            Problem::NotDefinite(l) => {
                format!("{w} is not positive definite (smallest eigenvalue {l})")
            }
            Problem::NotSemidefinite(l) => {
                format!("{w} is not positive semidefinite (smallest eigenvalue {l})")
            }
            Problem::TooDeep(d) => {
                format!("{w} is an expression {d} levels deep (at most {MAX_EXPR_DEPTH})")
            }
        }
    }

    /// The loader's error for this violation, with its code.
    pub fn into_error(self) -> ProgramError {
        let message = self.message();
        match self.problem {
            Problem::Size(_) => ProgramError::Inconsistent { message },
            Problem::NotFinite(_) => ProgramError::NotFinite { message },
            Problem::NotPositive(_) | Problem::Negative(_) => ProgramError::OutOfRange { message },
            Problem::NotSymmetric(..) | Problem::NotDefinite(_) | Problem::NotSemidefinite(_) => {
                ProgramError::NotDefinite { message }
            }
            Problem::TooDeep(_) => ProgramError::TooDeep { message },
        }
    }
}

struct Validator {
    n: usize,
    out: Vec<Violation>,
}

impl Validator {
    /// The phase flow (issue 13 §6): every `then` names a phase of the task; no
    /// cycle (each phase is entered at most once, so it has one summary, and
    /// the run's phases are a path); and a jump to a phase other than the next
    /// arrives with the payload that phase expects, the one the phase before it
    /// in order leaves with (the gains of every phase were derived for the
    /// payload that order gives it).
    fn flow(&mut self, program: &Program) {
        let phases = &program.phases;
        for (pi, phase) in phases.iter().enumerate() {
            for (slot, next) in [
                ("until then", &phase.on_condition),
                ("for then", &phase.on_duration),
            ] {
                if let Some(Next::Phase(name)) = next
                    && !phases.iter().any(|p| &p.name == name)
                {
                    self.push(
                        Place::Phase { phase: pi, slot },
                        &format!("`then {name}` of phase `{}`", phase.name),
                        Problem::Size("names no phase of the task".to_string()),
                    );
                }
            }
        }
        // Which ending of phase `from` leads to phase `to`: the slot of its `then`.
        let slot_of = |from: usize, to: usize| {
            if phases[from].until.is_some()
                && program.step_after(from, true) == Some(Step::Phase(to))
            {
                "until then"
            } else {
                "for then"
            }
        };
        if let Some(cycle) = program.phase_flow().cycle {
            let names: Vec<&str> = cycle
                .iter()
                .filter_map(|i| phases.get(*i).map(|p| p.name.as_str()))
                .collect();
            let from = cycle[cycle.len().saturating_sub(2)];
            self.push(
                Place::Phase {
                    phase: from,
                    slot: slot_of(from, cycle[0]),
                },
                &format!("phase `{}`", names[0]),
                Problem::Size(format!("the phases form a cycle: {}", names.join(" → "))),
            );
        }
        let Some(workpiece) = &program.world.workpiece else {
            return;
        };
        let held = program.payloads();
        let start = program.held_at_start();
        for pi in 0..phases.len() {
            for to in program.successors(pi) {
                let Step::Phase(to) = to else { continue };
                let expected = if to == 0 { start } else { held[to - 1] > 0.0 };
                if to != pi + 1 && (held[pi] > 0.0) != expected {
                    self.push(
                        Place::Phase {
                            phase: pi,
                            slot: slot_of(pi, to),
                        },
                        &format!("phase `{}`", phases[pi].name),
                        Problem::Size(format!(
                            "goes to phase `{}` {} `{}`, which that phase expects {}",
                            phases[to].name,
                            if held[pi] > 0.0 { "holding" } else { "without" },
                            workpiece.name,
                            if expected { "held" } else { "not held" },
                        )),
                    );
                }
            }
        }
    }

    /// Grasps and releases (issue 13 §5): each names the world's workpiece, a
    /// phase does at most one of them, they alternate (a grasp of a held
    /// workpiece, or a release of one that is not, is refused), and the
    /// workpiece says where it waits exactly when it is not held from the start.
    fn payload(&mut self, program: &Program) {
        let workpiece = program.world.workpiece.as_ref();
        let mut held = program.held_at_start();
        for (pi, phase) in program.phases.iter().enumerate() {
            let place = |slot: &'static str| Place::Phase { phase: pi, slot };
            for (slot, name) in [("grasp", &phase.grasp), ("release", &phase.release)] {
                if let Some(name) = name
                    && workpiece.is_none_or(|w| &w.name != name)
                {
                    self.push(
                        place(slot),
                        &format!("`{slot} {name}`"),
                        Problem::Size("names no workpiece of the world".to_string()),
                    );
                }
            }
            let problem = match (&phase.grasp, &phase.release) {
                (Some(_), Some(_)) => Some("a phase grasps or releases, not both"),
                (Some(_), None) if held => Some("the workpiece is already held"),
                (None, Some(_)) if !held => Some("the workpiece is not held"),
                _ => None,
            };
            if let Some(problem) = problem {
                self.push(
                    place("grasp"),
                    &format!("phase `{}`", phase.name),
                    Problem::Size(problem.to_string()),
                );
            }
            if phase.grasp.is_some() {
                held = true;
            } else if phase.release.is_some() {
                held = false;
            }
        }
        if let Some(w) = workpiece {
            let place = || Place::Item {
                section: "world",
                slot: "workpiece".to_string(),
            };
            let what = format!("where workpiece `{}` waits", w.name);
            match (&w.at, program.held_at_start()) {
                (Some(at), false) => self.vector(place(), &what, at),
                (None, false) => self.push(
                    place(),
                    &what,
                    Problem::Size(
                        "no `at`, but a phase grasps it before any phase releases it".to_string(),
                    ),
                ),
                (Some(_), true) => self.push(
                    place(),
                    &what,
                    Problem::Size("an `at`, but the hand holds it from the start".to_string()),
                ),
                (None, true) => {}
            }
        }
    }

    /// Guards: finite offsets, a radius of at least zero, a body of the arm (when
    /// its joints are known here), names unique.
    fn guards(&mut self, guards: &[Guard], joints: Option<usize>) {
        for (index, guard) in guards.iter().enumerate() {
            let place = || Place::Item {
                section: "guard",
                slot: guard.name.clone(),
            };
            let what = format!("guard `{}`", guard.name);
            self.numbers(place(), &format!("the offset of {what}"), &guard.offset);
            self.not_negative(place(), &format!("the radius of {what}"), guard.radius);
            if let Some(n) = joints
                && guard.body >= n
            {
                self.push(
                    place(),
                    &what,
                    Problem::Size(format!(
                        "body {} of an arm of {n} {} (numbered from 0)",
                        guard.body,
                        if n == 1 { "body" } else { "bodies" }
                    )),
                );
            }
            if guards[..index].iter().any(|g| g.name == guard.name) {
                self.push(place(), &what, Problem::Size("named twice".to_string()));
            }
        }
    }

    /// A finite surface: its vectors, a positive size, a unit orientation, a
    /// rim rounding at most half the smallest edge, gains not negative (the
    /// rules `world/surface.rs` relies on).
    fn surface(&mut self, place: Place, surface: &Surface) {
        let what = format!("{} `{}`", surface_head(&surface.shape), surface.name);
        let (center, size, radius) = match &surface.shape {
            SurfaceShape::Patch {
                center,
                normal,
                along,
                size,
                radius,
            } => {
                self.direction(place.clone(), &format!("the normal of {what}"), normal);
                self.direction(place.clone(), &format!("the `along` of {what}"), along);
                if normal.len() == along.len() {
                    let dot: f64 = normal.iter().zip(along).map(|(a, b)| a * b).sum();
                    let scale = normal.iter().map(|x| x * x).sum::<f64>().sqrt()
                        * along.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if dot.abs() > 1e-9 * scale {
                        self.push(
                            place.clone(),
                            &format!("the `along` of {what}"),
                            Problem::Size("not perpendicular to the normal".to_string()),
                        );
                    }
                }
                if size.len() + 1 != self.n {
                    self.push(
                        place.clone(),
                        &format!("the size of {what}"),
                        Problem::Size(format!(
                            "{} edges in a {}-coordinate task",
                            size.len(),
                            self.n
                        )),
                    );
                }
                (center, size, *radius)
            }
            SurfaceShape::Box {
                center,
                size,
                orientation,
                radius,
            } => {
                self.vector(place.clone(), &format!("the size of {what}"), size);
                let length = orientation.iter().map(|x| x * x).sum::<f64>().sqrt();
                if length.is_nan() || (length - 1.0).abs() > 1e-6 {
                    self.push(
                        place.clone(),
                        &format!("the orientation of {what}"),
                        Problem::Size("not a unit quaternion".to_string()),
                    );
                }
                (center, size, *radius)
            }
        };
        self.vector(place.clone(), &what, center);
        for edge in size {
            self.positive(place.clone(), &format!("an edge of {what}"), *edge);
        }
        self.not_negative(place.clone(), &format!("the rounding of {what}"), radius);
        let smallest = size.iter().copied().fold(f64::INFINITY, f64::min);
        if radius.is_finite() && smallest.is_finite() && radius > smallest / 2.0 {
            self.push(
                place.clone(),
                &format!("the rounding of {what}"),
                Problem::Size("more than half its smallest edge".to_string()),
            );
        }
        self.contact_gains(place, &what, &surface.gains);
    }

    /// The gains of a wall or a surface: none negative.
    fn contact_gains(&mut self, place: Place, what: &str, gains: &ContactGains) {
        for (name, x) in [
            ("stiffness", gains.stiffness),
            ("damping", gains.damping),
            ("friction coefficient", gains.friction),
            ("viscous friction", gains.viscous),
        ] {
            self.not_negative(place.clone(), &format!("the {name} of {what}"), x);
        }
    }

    fn push(&mut self, place: Place, what: &str, problem: Problem) {
        self.out.push(Violation {
            place,
            what: what.to_string(),
            problem,
        });
    }

    /// A finite number; false (and a violation) otherwise.
    fn finite(&mut self, place: Place, what: &str, x: f64) -> bool {
        if x.is_finite() {
            true
        } else {
            self.push(place, what, Problem::NotFinite(x));
            false
        }
    }

    fn positive(&mut self, place: Place, what: &str, x: f64) {
        if self.finite(place.clone(), what, x) && x <= 0.0 {
            self.push(place, what, Problem::NotPositive(x));
        }
    }

    fn not_negative(&mut self, place: Place, what: &str, x: f64) {
        if self.finite(place.clone(), what, x) && x < 0.0 {
            self.push(place, what, Problem::Negative(x));
        }
    }

    /// Finite components, any length.
    fn numbers(&mut self, place: Place, what: &str, v: &[f64]) {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            self.push(place, what, Problem::NotFinite(*x));
        }
    }

    /// A finite task-space vector.
    fn vector(&mut self, place: Place, what: &str, v: &[f64]) {
        if v.len() != self.n {
            self.push(
                place,
                what,
                Problem::Size(format!(
                    "{} component{} in a {}-coordinate task",
                    v.len(),
                    plural(v.len()),
                    self.n
                )),
            );
        } else {
            self.numbers(place, what, v);
        }
    }

    /// A finite task-space direction that the runtime can make a unit
    /// vector: its length, computed as `try_normalize` computes it (the
    /// square root of the sum of squares), is positive and finite. A zero
    /// normal, or one whose squares underflow to zero or overflow to ∞,
    /// would otherwise become the zero vector (`world/wall.rs`,
    /// `field/hill.rs`): a wall or a half-space hill that never pushes.
    fn direction(&mut self, place: Place, what: &str, v: &[f64]) {
        let before = self.out.len();
        self.vector(place.clone(), what, v);
        if self.out.len() > before {
            return;
        }
        let length = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let what = format!("the length of {what}");
        if !length.is_finite() {
            self.push(place, &what, Problem::NotFinite(length));
        } else if length == 0.0 {
            self.push(place, &what, Problem::NotPositive(length));
        }
    }

    /// A finite n×n matrix, symmetric, and definite (`strict`) or
    /// semidefinite.
    fn matrix(&mut self, place: Place, what: &str, m: &Matrix, strict: bool) {
        let n = self.n;
        if m.len() != n || m.iter().any(|r| r.len() != n) {
            self.push(place, what, Problem::Size(format!("not {n}×{n}")));
            return;
        }
        if let Some(x) = m.iter().flatten().find(|x| !x.is_finite()) {
            self.push(place, what, Problem::NotFinite(*x));
            return;
        }
        let scale = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        // Index loops: both m[i][j] and m[j][i] are read.
        #[allow(clippy::needless_range_loop)]
        for i in 0..n {
            for j in i + 1..n {
                if (m[i][j] - m[j][i]).abs() > 1e-9 * scale {
                    self.push(
                        place,
                        what,
                        Problem::NotSymmetric(i + 1, j + 1, m[i][j], m[j][i]),
                    );
                    return;
                }
            }
        }
        let smallest = nalgebra::DMatrix::from_fn(n, n, |i, j| 0.5 * (m[i][j] + m[j][i]))
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if strict && smallest <= 0.0 {
            self.push(place, what, Problem::NotDefinite(smallest));
        } else if !strict && smallest < -1e-12 * scale.max(1.0) {
            self.push(place, what, Problem::NotSemidefinite(smallest));
        }
    }

    /// An expression: finite constants and at most [`MAX_EXPR_DEPTH`] deep,
    /// walked with an explicit stack (a hostile tree cannot overflow it).
    fn expr(&mut self, place: Place, what: &str, e: &Expr) {
        let mut stack = vec![(e, 1usize)];
        while let Some((e, depth)) = stack.pop() {
            if depth > MAX_EXPR_DEPTH {
                self.push(place, what, Problem::TooDeep(depth));
                return;
            }
            match e {
                Expr::Const(c) | Expr::Pow(_, c) if !c.is_finite() => {
                    self.push(place, what, Problem::NotFinite(*c));
                    return;
                }
                _ => {}
            }
            match e {
                Expr::Const(_) | Expr::Var(_) => {}
                Expr::Neg(a) | Expr::Pow(a, _) => stack.push((a, depth + 1)),
                Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                    stack.push((a, depth + 1));
                    stack.push((b, depth + 1));
                }
                Expr::Call(_, args) => stack.extend(args.iter().map(|a| (a, depth + 1))),
            }
        }
    }

    fn exprs(&mut self, place: Place, what: &str, force: &[Expr]) {
        if force.len() != self.n {
            self.push(
                place,
                what,
                Problem::Size(format!(
                    "{} component{} in a {}-coordinate task",
                    force.len(),
                    plural(force.len()),
                    self.n
                )),
            );
            return;
        }
        for e in force {
            self.expr(place.clone(), what, e);
        }
    }

    fn motion(&mut self, place: Place, what: &str, m: &Motion) {
        match &m.path {
            Path::Line { from, to } => {
                self.vector(place.clone(), what, from);
                self.vector(place.clone(), what, to);
            }
            Path::Polyline { points } | Path::MinimumJerk { points } | Path::Spline { points } => {
                if points.is_empty() {
                    self.push(place.clone(), what, Problem::Size("no points".to_string()));
                }
                for p in points {
                    self.vector(place.clone(), what, p);
                }
            }
            Path::Circle { center, radius } => {
                self.vector(place.clone(), what, center);
                self.positive(place.clone(), what, *radius);
            }
        }
        self.positive(place, what, m.time);
    }

    /// Finite links whose sums are not: the reach (the sum of the lengths, m) and
    /// the inertia bound the dynamics is computed within (the total mass times the
    /// reach squared, kg·m²) must be finite numbers too, or the kinematics and the
    /// joint-space inertia overflow.
    fn planar_size(&mut self, name: &str, links: &[PlanarLinkSpec]) {
        if !links
            .iter()
            .all(|l| l.length.is_finite() && l.mass.is_finite())
        {
            return;
        }
        let place = Place::Item {
            section: "robot",
            slot: "link".to_string(),
        };
        let reach: f64 = links.iter().map(|l| l.length.abs()).sum();
        let mass: f64 = links.iter().map(|l| l.mass.abs()).sum();
        if !reach.is_finite() {
            let what = format!("the reach of `{name}` (the sum of its link lengths)");
            self.push(place, &what, Problem::NotFinite(reach));
        } else if !(mass * reach * reach).is_finite() {
            let what = format!("the inertia of `{name}` (its mass times its reach squared)");
            self.push(place, &what, Problem::NotFinite(mass * reach * reach));
        }
    }

    /// Checks the robot's parameters; returns its joint count where known.
    fn robot(&mut self, robot: &RobotSpec) -> Option<usize> {
        let place = |slot: &str| Place::Item {
            section: "robot",
            slot: slot.to_string(),
        };
        match robot {
            RobotSpec::Planar {
                name,
                links,
                gravity,
                base,
            } => {
                if links.is_empty() {
                    self.push(
                        place("link"),
                        "the robot",
                        Problem::Size("no links".to_string()),
                    );
                }
                for l in links {
                    let what = format!("link `{}`", l.name);
                    self.positive(place("link"), &format!("the length of {what}"), l.length);
                    self.positive(place("link"), &format!("the mass of {what}"), l.mass);
                    if let Some(c) = l.com {
                        self.finite(place("link"), &format!("the centre of mass of {what}"), c);
                    }
                    if let Some(i) = l.inertia {
                        self.positive(place("link"), &format!("the inertia of {what}"), i);
                    }
                    self.not_negative(
                        place("link"),
                        &format!("the friction of {what}"),
                        l.friction,
                    );
                    if l.effort.is_nan() || l.effort <= 0.0 {
                        self.push(
                            place("link"),
                            &format!("the effort limit of {what}"),
                            Problem::NotPositive(l.effort),
                        );
                    }
                    if let Some((lo, hi)) = l.range {
                        self.range(place("link"), &format!("the range of {what}"), lo, hi);
                    }
                }
                self.planar_size(name, links);
                self.numbers(place("gravity"), "the gravity", gravity);
                self.numbers(place("base"), "the base", base);
                Some(links.len())
            }
            RobotSpec::Spherical {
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
                ..
            } => {
                self.finite(place("height"), "the shoulder height", *height);
                self.range(place("travel"), "the travel", travel.0, travel.1);
                self.positive(place("column"), "the column mass", *column_mass);
                self.positive(place("column"), "the column inertia", *column_inertia);
                self.positive(place("boom"), "the boom mass", *boom_mass);
                self.positive(place("boom"), "the boom length", *boom_length);
                if let Some(i) = boom_inertia {
                    self.positive(place("boom"), "the boom inertia", *i);
                }
                for f in friction {
                    self.not_negative(place("friction"), "the joint friction", *f);
                }
                for e in effort {
                    if e.is_nan() || *e <= 0.0 {
                        self.push(
                            place("effort"),
                            "the effort limit",
                            Problem::NotPositive(*e),
                        );
                    }
                }
                self.numbers(place("gravity"), "the gravity", gravity);
                self.numbers(place("base"), "the base", base);
                Some(3)
            }
            RobotSpec::Urdf { gravity, .. } => {
                self.numbers(place("gravity"), "the gravity", gravity);
                None
            }
        }
    }

    fn range(&mut self, place: Place, what: &str, lo: f64, hi: f64) {
        if self.finite(place.clone(), what, lo) && self.finite(place.clone(), what, hi) && lo >= hi
        {
            self.push(place, what, Problem::Size(format!("({lo}, {hi}) is empty")));
        }
    }

    fn world(&mut self, w: &World, joints: Option<usize>) {
        let place = |slot: &str| Place::Item {
            section: "world",
            slot: slot.to_string(),
        };
        self.positive(place("dt"), "the time step `dt`", w.dt);
        self.not_negative(place("duration"), "the duration", w.duration);
        if w.start_q.len() != w.start_qd.len() {
            self.push(
                place("start"),
                "the start state",
                Problem::Size("q and qd differ in length".to_string()),
            );
        }
        if let Some(n) = joints
            && w.start_q.len() != n
        {
            self.push(
                place("start"),
                "the start state",
                Problem::Size(format!(
                    "{} joint position{} for {n} joint{}",
                    w.start_q.len(),
                    plural(w.start_q.len()),
                    plural(n)
                )),
            );
        }
        self.numbers(place("start"), "the start state", &w.start_q);
        self.numbers(place("start"), "the start state", &w.start_qd);
        for wall in &w.walls {
            let what = format!("wall `{}`", wall.name);
            self.direction(
                place("wall"),
                &format!("the normal of {what}"),
                &wall.normal,
            );
            self.vector(place("wall"), &what, &wall.through);
            self.contact_gains(place("wall"), &what, &wall.gains);
        }
        for surface in &w.surfaces {
            self.surface(place(surface_head(&surface.shape)), surface);
        }
        if let Some(p) = &w.workpiece {
            self.positive(
                place("workpiece"),
                &format!("the mass of workpiece `{}`", p.name),
                p.mass,
            );
        }
        if let Some(noise) = &w.noise {
            self.not_negative(place("noise"), "the noise strength", noise.strength);
            if let Some(torque) = noise.torque {
                self.not_negative(place("noise"), "the noise torque strength", torque);
            }
        }
        for i in &w.invaders {
            let what = format!("invader `{}`", i.name);
            self.motion(place("invader"), &what, &i.motion);
            self.not_negative(place("invader"), &format!("the radius of {what}"), i.radius);
        }
        let e = &w.model_error;
        self.numbers(
            place("model"),
            "the model error",
            &[e.mass, e.length, e.friction],
        );
    }

    fn limits(&mut self, l: &Limits) {
        let place = |slot: &str| Place::Item {
            section: "limit",
            slot: slot.to_string(),
        };
        if let Some(s) = l.speed {
            self.positive(place("speed"), "the speed limit", s);
        }
        if let Some(f) = l.force {
            self.positive(place("force"), "the force limit", f);
        }
        if let Some(w) = l.angular_speed {
            self.positive(place("rotational speed"), "the angular speed limit", w);
        }
        if let Some((a, b)) = &l.workspace {
            self.vector(place("workspace"), "the workspace", a);
            self.vector(place("workspace"), "the workspace", b);
        }
    }

    fn condition(&mut self, place: Place, c: &Condition) {
        match c {
            Condition::Reached { within, dwell, .. } => {
                self.positive(place.clone(), "the `reached within` distance", *within);
                if *dwell != 0.0 {
                    self.positive(place, "the `reached … for` time", *dwell);
                }
            }
            Condition::Compare { value, .. }
            | Condition::DistanceTo { value, .. }
            | Condition::Position { value, .. } => {
                if let Condition::Position { axis, .. } = c
                    && *axis >= self.n
                {
                    self.push(
                        place.clone(),
                        "the compared coordinate",
                        Problem::Size(format!("axis {axis} of a {}-coordinate task", self.n)),
                    );
                }
                self.finite(place, "the compared value", *value);
            }
            Condition::Force {
                direction, value, ..
            } => {
                self.vector(place.clone(), "the force direction", direction);
                let length = direction.iter().map(|x| x * x).sum::<f64>().sqrt();
                self.positive(place.clone(), "the force direction's length", length);
                self.finite(place, "the compared value", *value);
            }
            Condition::And(a, b) | Condition::Or(a, b) => {
                self.condition(place.clone(), a);
                self.condition(place, b);
            }
        }
    }

    fn primitive(&mut self, phase: usize, index: usize, p: &Primitive, joints: Option<usize>) {
        let at = |slot: &'static str| Place::Primitive { phase, index, slot };
        let name = &p.name;
        let what = |slot: &str| format!("the {slot} of `{name}`");
        match &p.field {
            Field::Valley {
                target,
                stiffness,
                damping,
                bound,
            } => {
                // Semidefinite: a zero eigenvalue is a free direction.
                self.matrix(at("stiffness"), &what("stiffness"), stiffness, false);
                if let Some(d) = damping {
                    self.matrix(at("damping"), &what("damping"), d, false);
                }
                if let Some(b) = bound {
                    self.positive(at("bound"), &what("bound"), *b);
                }
                match target {
                    Target::Fixed(x) => self.vector(at("at"), &what("target"), x),
                    Target::Moving(m) => self.motion(at("path"), &what("path"), m),
                }
            }
            Field::Hill {
                shape,
                radius,
                height,
            } => {
                self.positive(at("radius"), &what("radius"), *radius);
                self.positive(at("height"), &what("height"), *height);
                match shape {
                    Shape::Point { center } | Shape::Sphere { center, .. } => {
                        if let Anchor::Fixed(c) = center {
                            self.vector(at("at"), &what("centre"), c);
                        }
                        if let Shape::Sphere { core, .. } = shape {
                            self.not_negative(at("core"), &what("core"), *core);
                        }
                    }
                    Shape::Segment { from, to } => {
                        self.vector(at("from"), &what("segment"), from);
                        self.vector(at("to"), &what("segment"), to);
                    }
                    Shape::Box { center, size } => {
                        self.vector(at("at"), &what("box"), center);
                        self.vector(at("size"), &what("box size"), size);
                        for s in size {
                            self.not_negative(at("size"), &what("box size"), *s);
                        }
                    }
                    Shape::HalfSpace { normal, through } => {
                        self.direction(at("normal"), &what("normal"), normal);
                        self.vector(at("through"), &what("plane"), through);
                    }
                }
            }
            Field::Damper { damping, reference } => {
                self.matrix(at("damping"), &what("damping"), damping, false);
                self.vector(at("reference"), &what("reference"), reference);
            }
            Field::NonlinearDamper { force } | Field::ForceField { force } => {
                self.exprs(at("force"), &what("force"), force);
            }
            Field::Potential { potential, force } => {
                self.expr(at("potential"), &what("potential"), potential);
                self.exprs(at("potential"), &what("gradient"), force);
            }
            Field::Bias { force } => self.vector(at(""), &what("force"), force),
            Field::Posture {
                q,
                stiffness,
                damping,
            } => {
                let n = joints.unwrap_or(q.len());
                for (slot, v) in [("q", q), ("stiffness", stiffness), ("damping", damping)] {
                    if v.len() != n {
                        self.push(
                            at(slot),
                            &what(slot),
                            Problem::Size(format!(
                                "{} value{} for {n} joint{}",
                                v.len(),
                                plural(v.len()),
                                plural(n)
                            )),
                        );
                    }
                }
                self.numbers(at("q"), &what("posture"), q);
                for k in stiffness {
                    self.not_negative(at("stiffness"), &what("stiffness"), *k);
                }
                for d in damping {
                    self.not_negative(at("damping"), &what("damping"), *d);
                }
            }
            Field::Barrier {
                joints: listed,
                range,
                margin,
                height,
            } => {
                if let Some(n) = joints
                    && let Some(j) = listed.iter().find(|j| **j >= n)
                {
                    self.push(
                        at("joint"),
                        &what("joint"),
                        Problem::Size(format!("joint {} of {n}", j + 1)),
                    );
                }
                if let Some((lo, hi)) = range {
                    self.range(at("range"), &what("range"), *lo, *hi);
                }
                self.positive(at("margin"), &what("margin"), *margin);
                self.positive(at("height"), &what("height"), *height);
            }
            Field::Orientation {
                target,
                stiffness,
                damping,
                schedule,
            } => {
                self.quaternion(at("orientation"), &what("orientation"), target);
                if let Some(schedule) = schedule {
                    self.quaternion(at("to"), &what("to"), &schedule.to);
                    self.positive(at("over"), &what("over"), schedule.time);
                }
                self.rotational(at("stiffness"), &what("stiffness"), stiffness, true);
                if let Some(d) = damping {
                    self.rotational(at("damping"), &what("damping"), d, false);
                }
            }
            Field::RotationalDamper { damping } => {
                self.rotational(at("rotational"), &what("damping"), damping, false);
            }
            Field::BiasTorque { torque } => {
                let space = self.n;
                self.n = if space == 2 { 1 } else { 3 };
                self.vector(at(""), &what("torque"), torque);
                self.n = space;
            }
        }
    }

    /// A target orientation: four finite components of unit norm (to 1e-6), and for a
    /// planar task a turn about z.
    fn quaternion(&mut self, place: Place, what: &str, q: &[f64]) {
        if q.len() != 4 {
            let found = format!(
                "{} component{}, not the 4 of a quaternion",
                q.len(),
                plural(q.len())
            );
            self.push(place, what, Problem::Size(found));
            return;
        }
        if let Some(x) = q.iter().find(|x| !x.is_finite()) {
            self.push(place, what, Problem::NotFinite(*x));
            return;
        }
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            let found = format!("a quaternion of norm {norm}, not a unit quaternion");
            self.push(place, what, Problem::Size(found));
        } else if self.n == 2 && (q[1] != 0.0 || q[2] != 0.0) {
            let found = "not a turn about z, the only rotation of a planar arm".to_string();
            self.push(place, what, Problem::Size(found));
        }
    }

    /// A rotational gain matrix: 3 × 3 (1 × 1 about z for a planar task), symmetric,
    /// definite (`strict`) or semidefinite.
    fn rotational(&mut self, place: Place, what: &str, m: &Matrix, strict: bool) {
        let space = self.n;
        self.n = if space == 2 { 1 } else { 3 };
        self.matrix(place, what, m, strict);
        self.n = space;
    }
}

#[cfg(test)]
mod tests {
    use super::{ContactGains, Program, Surface, Wall};

    /// Every shipped program (the compiled goldens and the fuzzer's program
    /// seeds) loads, validates, and is written back byte for byte: the gains of
    /// walls and surfaces ([`ContactGains`]) keep the RON layout of version 2.
    #[test]
    fn every_shipped_program_loads_and_is_written_back_unchanged() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut contacts = 0;
        let mut files = 0;
        for dir in ["tests/compile", "fuzz/seeds_program"] {
            for entry in std::fs::read_dir(root.join(dir)).expect("a program folder") {
                let path = entry.expect("an entry").path();
                if path.extension().is_none_or(|e| e != "ron") {
                    continue;
                }
                let text = std::fs::read_to_string(&path).expect("a program");
                let program =
                    Program::from_ron(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                assert_eq!(
                    program.to_ron().trim_end(),
                    text.trim_end(),
                    "{} is not written back unchanged",
                    path.display()
                );
                contacts += program.world.walls.len() + program.world.surfaces.len();
                files += 1;
            }
        }
        // The goldens include walls (wiping, press) and surfaces (peg_in_hole).
        assert!(
            files > 10 && contacts >= 4,
            "{files} programs, {contacts} contacts"
        );
    }

    /// A contact's gains are read from the contact's own fields, friction and
    /// viscous friction absent when zero, and a negative one of a wall or a
    /// surface is refused by the one validation of [`ContactGains`] with the same
    /// message for both.
    #[test]
    fn a_contacts_gains_are_inline_and_checked_once_for_walls_and_surfaces() {
        let wall: Wall = ron::from_str(
            "Wall(name: \"top\", normal: [0.0, 1.0], through: [0.0, 0.3], stiffness: 1000.0, damping: 5.0)",
        )
        .expect("a wall");
        let gains = ContactGains {
            stiffness: 1000.0,
            damping: 5.0,
            friction: 0.0,
            viscous: 0.0,
        };
        assert_eq!(wall.gains, gains);
        let written = ron::to_string(&wall).expect("a wall serialises");
        assert_eq!(
            written,
            "(name:\"top\",normal:[0.0,1.0],through:[0.0,0.3],stiffness:1000.0,damping:5.0)"
        );
        let surface: Surface = ron::from_str(
            "Surface(name: \"ledge\", shape: Patch(center: [0.5, 0.2], normal: [0.0, 1.0], along: [1.0, 0.0], size: [0.1]), stiffness: 1000.0, damping: 5.0, viscous: 2.0)",
        )
        .expect("a surface");
        assert_eq!(
            surface.gains,
            ContactGains {
                viscous: 2.0,
                ..gains
            }
        );
        let golden =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/compile/wiping.ron");
        let program = Program::from_ron(&std::fs::read_to_string(golden).expect("wiping.ron"))
            .expect("wiping loads");
        let mut bad_wall = program.clone();
        bad_wall.world.walls[0].gains.damping = -1.0;
        let mut bad_surface = program;
        bad_surface.world.walls.clear();
        bad_surface.world.surfaces.push(Surface {
            gains: ContactGains {
                damping: -1.0,
                ..gains
            },
            ..surface
        });
        for (program, message) in [
            (&bad_wall, "the damping of wall `top` must not be negative"),
            (
                &bad_surface,
                "the damping of patch `ledge` must not be negative",
            ),
        ] {
            let messages: Vec<String> = program.violations().iter().map(|v| v.message()).collect();
            assert!(messages.iter().any(|m| m.contains(message)), "{messages:?}");
        }
    }

    /// A count of one takes the singular ("1 joint position", not "1 joint
    /// positions"); other counts the plural.
    #[test]
    fn counted_nouns_agree_with_their_count() {
        let golden =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/compile/wiping.ron");
        let mut program = Program::from_ron(&std::fs::read_to_string(golden).expect("wiping.ron"))
            .expect("wiping loads");
        program.world.start_q.truncate(1);
        let messages: Vec<String> = program.violations().iter().map(|v| v.message()).collect();
        assert!(
            messages
                .iter()
                .any(|m| m.contains("1 joint position for 2 joints")),
            "{messages:?}"
        );
        assert_eq!(super::plural(1), "");
        assert_eq!(super::plural(0), "s");
        assert_eq!(super::plural(2), "s");
    }
}
