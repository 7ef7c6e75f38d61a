//! The checked tree: what the checker hands lowering. Every statement of a
//! file the checker accepted, resolved: its schema head, its values evaluated
//! to SI numbers of the dimension its slot needs (checked, so the numbers
//! carry no units any more), and the spans they came from.
//!
//! A value the schema requires is a plain field here; an optional one is an
//! `Option` (lowering gives it the documented default). The checker builds
//! each node by taking every property it was given out of the statement, so a
//! property no node holds is caught there (`check::resolve`), and lowering
//! destructures every node without `..`, so a field it ignored would be an
//! unused variable.

use imp_grammar::ast::Span;
use imp_runtime::program::{
    Condition, Expr, Invader, Matrix, ModelError, Noise, Shape, Target, Wall, Workpiece,
};

/// A checked file.
#[derive(Clone, Debug, Default)]
pub(crate) struct CheckedFile {
    pub robot: Option<RobotNode>,
    pub endpoint: Option<EndpointNode>,
    pub world: Option<WorldNode>,
    pub tasks: Vec<TaskNode>,
}

/// A scalar for every axis or joint, or one value each.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Each {
    All(f64),
    Each(Vec<f64>),
}

impl Each {
    /// The values for `n` axes or joints.
    pub fn expand(&self, n: usize) -> Vec<f64> {
        match self {
            Each::All(x) => vec![*x; n],
            Each::Each(v) => v.clone(),
        }
    }
}

/// The robot item.
#[derive(Clone, Debug)]
pub(crate) struct RobotNode {
    pub name: String,
    /// The whole item.
    pub span: Span,
    pub kind: RobotKind,
}

#[derive(Clone, Debug)]
pub(crate) enum RobotKind {
    Planar {
        links: Vec<LinkNode>,
        /// m/s² in world axes.
        gravity: Option<Vec<f64>>,
        /// m, where the first joint is.
        base: Option<Vec<f64>>,
    },
    Spherical {
        /// m, the shoulder above the base.
        height: Option<f64>,
        /// m, the prismatic reach `(min, max)`.
        travel: (f64, f64),
        /// kg and kg·m².
        column_mass: f64,
        column_inertia: f64,
        /// kg, m and kg·m².
        boom_mass: f64,
        boom_length: f64,
        boom_inertia: Option<f64>,
        /// N·m·s/rad (N·s/m for the prismatic joint) and N·m (N).
        friction: Option<Each>,
        effort: Option<Each>,
        gravity: Option<Vec<f64>>,
        base: Option<Vec<f64>>,
    },
    Urdf {
        /// As written, relative to the `.imp` file.
        path: String,
        path_span: Span,
        tip: String,
        base: Option<String>,
        gravity: Option<Vec<f64>>,
    },
}

/// A planar link, SI.
#[derive(Clone, Debug)]
pub(crate) struct LinkNode {
    pub name: String,
    pub length: f64,
    pub mass: f64,
    pub com: Option<f64>,
    pub inertia: Option<f64>,
    pub friction: Option<f64>,
    pub effort: Option<f64>,
    pub range: Option<(f64, f64)>,
}

/// `endpoint { mass … }`.
#[derive(Clone, Debug)]
pub(crate) struct EndpointNode {
    pub span: Span,
    /// kg per task-space axis.
    pub mass: Each,
    /// The span of the mass's value.
    pub mass_span: Span,
    /// The rotational inertia I of eq. (4), kg·m² (one, or one per world axis), and the
    /// span of its value.
    pub inertia: Option<(Each, Span)>,
}

/// `world { … }`, each statement resolved to the runtime's own type where
/// one exists.
#[derive(Clone, Debug, Default)]
pub(crate) struct WorldNode {
    pub span: Span,
    /// Joint positions and velocities, with the spans of their values.
    pub start_q: Option<(Vec<f64>, Span)>,
    pub start_qd: Option<(Vec<f64>, Span)>,
    pub walls: Vec<Wall>,
    /// Finite contact surfaces: patches and boxes (issue 13 §5).
    pub surfaces: Vec<imp_runtime::program::Surface>,
    /// Where each surface is declared (its head and name), by its name.
    pub surface_spans: Vec<(String, Span)>,
    pub workpiece: Option<Workpiece>,
    pub noise: Option<Noise>,
    pub invaders: Vec<Invader>,
    pub model_error: Option<ModelError>,
    pub force_sensing: Option<bool>,
    /// s.
    pub duration: Option<f64>,
    pub dt: Option<f64>,
    /// The span of each statement by head, first occurrence (its value, or
    /// its head when it has none).
    pub spans: Vec<(&'static str, Span)>,
}

/// A task: its own primitives, its phases, its limits.
#[derive(Clone, Debug)]
pub(crate) struct TaskNode {
    pub name: String,
    pub body: Span,
    pub primitives: Vec<PrimNode>,
    pub phases: Vec<PhaseNode>,
    /// m/s and N, with the spans of their values (the smallest of each counts).
    pub speed: Vec<(f64, Span)>,
    pub force: Vec<(f64, Span)>,
    /// `limit rotational speed`, rad/s, with the spans of their values (issue 12).
    pub angular_speed: Vec<(f64, Span)>,
    /// `workspace from A to B` (m), the last one written, and its head's span.
    pub workspace: Option<(Vec<f64>, Vec<f64>, Span)>,
    /// `guard NAME link …`, in the order written.
    pub guards: Vec<GuardNode>,
}

/// `guard elbow link "panda_link4" offset (0 m, 0 m, 0.05 m) radius 60 mm`, SI.
#[derive(Clone, Debug)]
pub(crate) struct GuardNode {
    pub name: String,
    /// The statement (its head to its name), where diagnostics about the whole
    /// guard point.
    pub span: Span,
    pub link: (LinkRef, Span),
    /// The fraction of a built-in arm's link, from its joint to the next one.
    pub along: Option<(f64, Span)>,
    /// m, in the link's frame.
    pub offset: Option<(Vec<f64>, Span)>,
    /// m.
    pub radius: Option<f64>,
}

/// How a guard names its link.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum LinkRef {
    /// `link 2`: a built-in arm's link, from 1 at the base.
    Index(usize),
    /// `link "panda_link4"`: a URDF link, or a planar link by its name.
    Name(String),
}

#[derive(Clone, Debug)]
pub(crate) struct PhaseNode {
    pub name: String,
    pub name_span: Span,
    /// s.
    pub duration: Option<f64>,
    pub until: Option<Condition>,
    /// What follows each ending, and whether the duration is a timeout (issue 13 §6).
    pub outcomes: Outcomes,
    pub primitives: Vec<PrimNode>,
    /// `grasp NAME` (true) or `release NAME` (false) as the phase begins, with the
    /// statement's span (issue 13 §5).
    pub payload: Option<(bool, String, Span)>,
}

/// The spans of a statement's property values by name (`""` for the head's value), in
/// the order written. A statement has a handful, so a scan of a short vector of the
/// schema's own `&'static str` names beats a hash map of owned copies, which the
/// checker built for every primitive (17 % of `check` in the issue 10 profile).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Props(Vec<(&'static str, Span)>);

impl Props {
    /// The span of property `name`'s value; the last if it was written twice (as a map
    /// built from the same entries would keep).
    pub fn get(&self, name: impl AsRef<str>) -> Option<&Span> {
        let name = name.as_ref();
        self.0
            .iter()
            .rev()
            .find(|(n, _)| *n == name)
            .map(|(_, s)| s)
    }

    pub fn contains_key(&self, name: impl AsRef<str>) -> bool {
        self.get(name).is_some()
    }
}

impl FromIterator<(&'static str, Span)> for Props {
    fn from_iter<I: IntoIterator<Item = (&'static str, Span)>>(entries: I) -> Self {
        Props(entries.into_iter().collect())
    }
}

/// One primitive: a named force field.
#[derive(Clone, Debug)]
pub(crate) struct PrimNode {
    /// The name it has in the program (`use` names are `use.inner`).
    pub name: String,
    /// Where its location points: the name, or the head for a `def` body.
    pub at: Span,
    pub head_span: Span,
    /// The spans of its properties' values by name (`""` for the head's value).
    pub props: Props,
    pub kind: PrimKind,
}

#[derive(Clone, Debug)]
pub(crate) enum PrimKind {
    Valley {
        target: Target,
        /// N/m and N·s/m as full matrices.
        stiffness: Option<Matrix>,
        damping: Option<Matrix>,
        /// Force (N) and position (m) per axis (eq. 32).
        tolerance: Option<(Vec<f64>, Vec<f64>)>,
        /// N.
        bound: Option<f64>,
        /// A direction with no restoring force (unit, world frame): the
        /// stiffness is projected off it, `K ← P K P` with `P = I − n nᵀ`.
        free: Option<Vec<f64>>,
    },
    /// A contact force along a direction (issue 13 §2), lowered to a valley
    /// along `normal` whose target lies `force / k` behind `contact`.
    Press {
        /// A point of the surface pressed on, m.
        contact: Vec<f64>,
        /// The direction the end-point pushes in (unit, world frame).
        normal: Vec<f64>,
        /// The contact force asked for, N.
        force: f64,
        /// N/m along `normal`, written.
        stiffness: Option<f64>,
        /// Force (N) and position (m) along `normal` (eq. 32).
        tolerance: Option<(f64, f64)>,
        /// N·s/m along `normal`, written.
        damping: Option<f64>,
        /// N.
        bound: Option<f64>,
        /// `speed`, the speed of a gentle approach along `normal`, m/s: bounds the
        /// valley at `force` (unless `bound` is written) and damps along the
        /// normal with bound / approach (issue 13 §3).
        approach: Option<f64>,
    },
    Hill {
        shape: Shape,
        /// m and J.
        radius: f64,
        height: f64,
    },
    Damper {
        damping: DamperGain,
        /// m/s.
        reference: Option<Vec<f64>>,
    },
    NonlinearDamper {
        /// N per task-space axis, over the velocity.
        force: Vec<Expr>,
    },
    Spring {
        /// J over the position, and its negative gradient (N).
        potential: Expr,
        force: Vec<Expr>,
    },
    ForceField {
        force: Vec<Expr>,
    },
    Bias {
        /// N.
        force: Vec<f64>,
    },
    Posture {
        /// rad (m for prismatic joints), N·m/rad, N·m·s/rad per joint.
        q: Vec<f64>,
        stiffness: Each,
        damping: Option<Each>,
    },
    Barrier {
        /// A joint index from 0 and the span it was written at; `None` is
        /// every joint.
        joint: Option<(usize, Span)>,
        /// rad.
        range: Option<(f64, f64)>,
        margin: f64,
        /// J.
        height: f64,
    },
    /// A valley's orientation (issue 12): the program's orientation valley.
    Orientation {
        /// The target as a unit quaternion `[w, x, y, z]` (w ≥ 0), world ← target; a
        /// turn about z for a planar arm.
        target: [f64; 4],
        /// N·m/rad and N·m·s/rad in the target's axes: 3 × 3, or 1 × 1 (about z)
        /// for a planar arm.
        stiffness: Option<Matrix>,
        damping: Option<Matrix>,
        /// Torque (N·m) and angle (rad): k_r = τ_tol / θ_tol (eq. 32 for rotation).
        tolerance: Option<(f64, f64)>,
        /// A moving target (`to B over T`): the final orientation `[w, x, y, z]` and
        /// the time, s, of the slerp to it.
        schedule: Option<([f64; 4], f64)>,
    },
    /// A rotational damper (issue 12): τ = −D ω, D in N·m·s/rad, world axes: 3 × 3, or
    /// 1 × 1 (about z) for a planar arm.
    RotationalDamper {
        damping: Matrix,
    },
    /// A bias torque (issue 12), N·m, world axes: three components, or one (about z)
    /// for a planar arm.
    BiasTorque {
        torque: Vec<f64>,
    },
}

/// Where a linear damper's damping comes from.
#[derive(Clone, Debug)]
pub(crate) enum DamperGain {
    /// N·s/m, written out.
    Written(Matrix),
    /// From the environment's admittance (eqs. 26, 30), unless a damping is
    /// written too (it overrides the derived one).
    Admittance(Admittance, Option<Matrix>),
}

/// `admittance Y` and its rule, m/(N·s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Admittance {
    pub y: f64,
    /// `manipulation weight p²` (eq. 30); `None` is the `power` rule (eq. 26).
    pub weight: Option<f64>,
}

/// A phase's outcomes (issue 13 §6): where each ending leads (`None`: the next
/// phase in order), with the spans of what follows `then`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Outcomes {
    pub on_condition: Option<(imp_runtime::program::Next, Span)>,
    pub on_duration: Option<(imp_runtime::program::Next, Span)>,
    /// The duration was written `after` (a timeout), with its span.
    pub timeout: Option<Span>,
}
