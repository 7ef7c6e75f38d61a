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

/// The only program version this runtime reads.
pub const VERSION: u32 = 1;

/// A compiled task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Program {
    /// Always [`VERSION`].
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
    pub limits: Limits,
    pub world: World,
    pub certificates: Certificates,
    pub derivations: Vec<Derivation>,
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
    /// Rotational inertia, kg·m², for tasks with orientation.
    pub inertia: Option<f64>,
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
        /// N/m, symmetric positive definite.
        stiffness: Matrix,
        /// N·s/m, symmetric positive semidefinite; `None` when the valley has no
        /// damping of its own.
        damping: Option<Matrix>,
        /// N.
        bound: Option<f64>,
    },
    /// A bounded repulsive field. With d the distance from the shape (zero
    /// inside it) and s = d / radius, the potential is U = height · (1 − s²)²
    /// for s < 1 and zero beyond: C¹, zero force beyond the radius, peak force
    /// 8 / (3√3) · height / radius at s = 1/√3.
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
}

/// Where a valley's bottom is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Target {
    Fixed(Vec<f64>),
    /// Successive targets along a path: a time-varying potential.
    Moving(Motion),
}

/// Motion along a path. A `line` or `polyline` is travelled once at constant
/// speed in `time` seconds, then the point stays at the end; a `circle` is
/// travelled counter-clockwise (in the x–y plane) once every `time` seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    pub path: Path,
    /// s: `over` for lines and polylines, `period` for circles.
    pub time: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Path {
    Line { from: Vec<f64>, to: Vec<f64> },
    Polyline { points: Vec<Vec<f64>> },
    Circle { center: Vec<f64>, radius: f64 },
}

/// The shape a hill repels from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// d = |x − c|.
    Point { center: Anchor },
    /// d = |x − c| − core.
    Sphere { center: Anchor, core: f64 },
    /// d = distance to the segment.
    Segment { from: Vec<f64>, to: Vec<f64> },
    /// d = distance to the axis-aligned box (zero inside).
    Box { center: Vec<f64>, size: Vec<f64> },
    /// d = n · (x − p) with unit normal n, zero behind the plane.
    HalfSpace { normal: Vec<f64>, through: Vec<f64> },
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

/// The state variables an expression may read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Var {
    X,
    Y,
    Z,
    Vx,
    Vy,
    Vz,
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
    /// of the phase when `valley` is `None`.
    Reached {
        valley: Option<String>,
        within: f64,
    },
    Compare {
        metric: Metric,
        op: Comparison,
        /// SI.
        value: f64,
    },
    And(Box<Condition>, Box<Condition>),
    Or(Box<Condition>, Box<Condition>),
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
}

/// The simulated environment (`imp run` only; the controller never reads it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct World {
    /// Joint positions, rad or m.
    pub start_q: Vec<f64>,
    /// Joint velocities.
    pub start_qd: Vec<f64>,
    pub walls: Vec<Wall>,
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

/// A stiff spring–damper surface acting on the end-point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub name: String,
    /// Unit normal, pointing out of the wall into free space.
    pub normal: Vec<f64>,
    pub through: Vec<f64>,
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
}

/// A grasped workpiece (eqs. 9–10): its mass adds to the end-point's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workpiece {
    pub name: String,
    /// kg.
    pub mass: f64,
}

/// Zero-mean white-noise force of strength S: variance S/dt per step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// N²·s.
    pub strength: f64,
    pub seed: u64,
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
    #[error("program version {found} is not supported (this imp reads version {VERSION})")]
    #[diagnostic(code(E0902), help("recompile the .imp file with this version of imp"))]
    UnknownVersion { found: u32 },
    #[error("the program is inconsistent: {message}")]
    #[diagnostic(
        code(E0903),
        help("recompile the .imp file; programs are not meant to be edited by hand")
    )]
    Inconsistent { message: String },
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
        let options = ron::Options::default();
        let malformed = |e: ron::error::SpannedError| ProgramError::Malformed {
            message: e.code.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
        };
        // A struct with only `version` accepts any program that has one.
        let version: VersionOnly = options.from_str(text).map_err(malformed)?;
        if version.version != VERSION {
            return Err(ProgramError::UnknownVersion {
                found: version.version,
            });
        }
        let program: Program = options.from_str(text).map_err(malformed)?;
        program.validate()?;
        Ok(program)
    }

    /// Writes the program as pretty RON.
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::new()
            .struct_names(true)
            .compact_arrays(true)
            .indentor("  ".to_string());
        ron::ser::to_string_pretty(self, config).expect("a program always serialises")
    }

    /// Checks what the type cannot: sizes agree with the task space and the
    /// joint count, numbers are finite.
    pub fn validate(&self) -> Result<(), ProgramError> {
        let bad = |message: String| Err(ProgramError::Inconsistent { message });
        if !(self.space == 2 || self.space == 3) {
            return bad(format!("task space of {} coordinates", self.space));
        }
        if self.phases.is_empty() {
            return bad("no phases".to_string());
        }
        if self.endpoint.mass.len() != self.space
            || self
                .endpoint
                .mass
                .iter()
                .any(|m| !m.is_finite() || *m <= 0.0)
        {
            return bad("the end-point mass must be positive on every axis".to_string());
        }
        if !self.world.dt.is_finite() || self.world.dt <= 0.0 {
            return bad(format!("time step {}", self.world.dt));
        }
        if !self.world.duration.is_finite() || self.world.duration < 0.0 {
            return bad(format!("duration {}", self.world.duration));
        }
        if self.world.start_q.len() != self.world.start_qd.len() {
            return bad("start q and qd differ in length".to_string());
        }
        let n = self.space;
        for phase in &self.phases {
            for p in &phase.primitives {
                let vectors: Vec<&Vec<f64>> = match &p.field {
                    Field::Valley {
                        target, stiffness, ..
                    } => {
                        if stiffness.len() != n || stiffness.iter().any(|r| r.len() != n) {
                            return bad(format!("`{}`: stiffness is not {n}×{n}", p.name));
                        }
                        match target {
                            Target::Fixed(x) => vec![x],
                            Target::Moving(_) => vec![],
                        }
                    }
                    Field::Damper {
                        damping, reference, ..
                    } => {
                        if damping.len() != n || damping.iter().any(|r| r.len() != n) {
                            return bad(format!("`{}`: damping is not {n}×{n}", p.name));
                        }
                        vec![reference]
                    }
                    Field::Bias { force } => vec![force],
                    Field::NonlinearDamper { force } | Field::ForceField { force } => {
                        if force.len() != n {
                            return bad(format!(
                                "`{}`: force has {} components",
                                p.name,
                                force.len()
                            ));
                        }
                        vec![]
                    }
                    Field::Potential { force, .. } => {
                        if force.len() != n {
                            return bad(format!(
                                "`{}`: gradient has {} components",
                                p.name,
                                force.len()
                            ));
                        }
                        vec![]
                    }
                    _ => vec![],
                };
                if vectors
                    .iter()
                    .any(|v| v.len() != n || v.iter().any(|x| !x.is_finite()))
                {
                    return bad(format!("`{}`: a vector is not a finite {n}-vector", p.name));
                }
            }
        }
        Ok(())
    }
}
