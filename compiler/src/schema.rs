//! The schema of the language: which statements each block allows, which
//! properties each statement takes, and the kind and dimension of every slot.
//!
//! The grammar accepts any `head [name] [value] {property [value]}` line; this
//! table is what gives it meaning, and `docs/language.md` documents it.

use crate::eval::Context;
use crate::units::Dim;

/// The kind of value a slot needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A scalar quantity of this dimension.
    Quantity(Dim),
    /// A position: a task-space vector in metres.
    Position,
    /// A direction: a task-space vector of plain numbers (normalised later).
    Direction,
    /// A task-space vector of this dimension (force, velocity, acceleration).
    SpaceVector(Dim),
    /// A gain: a scalar, a per-axis task-space vector or a task-space matrix.
    Gain(Dim),
    /// A scalar or a per-axis task-space vector.
    ScalarOrVector(Dim),
    /// One value per joint: angles for revolute joints, lengths for prismatic ones.
    JointPositions,
    /// One value per joint: rad/s for revolute joints, m/s for prismatic ones.
    JointVelocities,
    /// A scalar or one value per joint, of this dimension for revolute joints.
    JointGain(Dim),
    /// `(min, max)` of this dimension.
    Range(Dim),
    /// A whole number from 1 (a joint index).
    Index,
    /// A link of the arm: a whole number from 1 (a built-in arm's link, base out) or a
    /// string (a link of a URDF, or a planar link's name).
    Link,
    /// A string literal.
    Str,
    /// `on` or `off`.
    Bool,
    /// A property with no value.
    Flag,
    /// `line(a, b)`, `polyline(a, b, …)`, `spline(a, b, …)` or `circle(center, radius)`.
    Path,
    /// `(name value, …)` with these sub-properties.
    Group(&'static [Prop]),
    /// An expression over the end-point's state.
    Field(Context, FieldResult),
    /// A relative change such as `+20 %`.
    Ratio,
    /// The name of something declared elsewhere (an invader).
    Reference,
    /// The name of the world's `workpiece` (`grasp part`, issue 13 §5).
    WorkpieceName,
    /// A target orientation: `rpy(…)`, `quat(…)` or `axis(…)` with an `angle`; for a
    /// planar arm the end angle φ (an angle, or a turn about z).
    Orientation,
    /// A rotational gain: a scalar, or for a spatial task a per-axis 3-vector or a
    /// 3×3 matrix (in the target's axes).
    RotationalGain(Dim),
    /// A rotational vector: for a planar arm a scalar (about z), else a 3-vector (world
    /// axes).
    RotationalVector(Dim),
    /// A rotational quantity per axis: a scalar, or for a spatial task one per world
    /// axis (a 3-vector): the end-point's `inertia`.
    RotationalAxes(Dim),
    /// A patch's edge lengths (issue 13 §5): in the plane one length, in space a
    /// 2-vector of lengths (along `along`, then along normal × along).
    PatchSize,
}

/// What a field expression must evaluate to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldResult {
    /// A potential energy U(x), in J.
    Potential,
    /// A force vector, in N.
    Force,
}

impl Kind {
    /// What the slot needs, in words, for messages.
    pub fn phrase(self, space: usize) -> String {
        match self {
            Kind::Quantity(d) => d.phrase(),
            Kind::Position => format!("a position (a {space}-vector in m)"),
            Kind::Direction => format!("a direction (a {space}-vector of plain numbers)"),
            Kind::SpaceVector(d) => format!("a {space}-vector in {}", d.unit_name()),
            Kind::Gain(d) => format!(
                "{} (a scalar, a {space}-vector or a {space}×{space} matrix)",
                d.phrase()
            ),
            Kind::ScalarOrVector(d) => format!("{} (a scalar or a {space}-vector)", d.phrase()),
            Kind::JointPositions => "joint positions (one angle or length per joint)".to_string(),
            Kind::JointVelocities => "joint velocities (one per joint)".to_string(),
            Kind::JointGain(d) => format!("{} (a scalar or one per joint)", d.phrase()),
            Kind::Range(d) => format!("a range `(min, max)` in {}", d.unit_name()),
            Kind::Index => "a joint number (1, 2, …)".to_string(),
            Kind::Link => "a link: its number (1, 2, …) or its name in quotes".to_string(),
            Kind::Str => "a string".to_string(),
            Kind::Bool => "`on` or `off`".to_string(),
            Kind::Flag => "no value".to_string(),
            Kind::Path => {
                "a path (`line(a, b)`, `polyline(a, b, …)`, `spline(a, b, …)` or `circle(center, radius)`)".to_string()
            }
            Kind::Group(_) => "a group `(name value, …)`".to_string(),
            Kind::Field(_, FieldResult::Potential) => "a potential energy (J)".to_string(),
            Kind::Field(_, FieldResult::Force) => format!("a force (a {space}-vector in N)"),
            Kind::Ratio => "a relative change such as `+20 %`".to_string(),
            Kind::Reference => "the name of an invader".to_string(),
            Kind::WorkpieceName => "the name of the world's `workpiece`".to_string(),
            Kind::Orientation if space == 2 => {
                "the end angle φ (an angle, such as `30 deg`)".to_string()
            }
            Kind::Orientation => {
                "an orientation (`rpy(roll, pitch, yaw)`, `quat(w, x, y, z)` or `axis(x, y, z)` with an `angle`)".to_string()
            }
            Kind::RotationalGain(d) if space == 2 => format!("{} (a scalar)", d.phrase()),
            Kind::RotationalGain(d) => format!(
                "{} (a scalar, a 3-vector or a 3×3 matrix)",
                d.phrase()
            ),
            // A torque's dimension is an energy's: say N·m, not J.
            Kind::RotationalVector(Dim::TORQUE) if space == 2 => {
                "a torque (N*m) about z (a scalar)".to_string()
            }
            Kind::RotationalVector(Dim::TORQUE) => "a 3-vector in N*m".to_string(),
            Kind::RotationalVector(d) if space == 2 => {
                format!("{} about z (a scalar)", d.phrase())
            }
            Kind::RotationalVector(d) => format!("a 3-vector in {}", d.unit_name()),
            Kind::RotationalAxes(d) if space == 2 => format!("{} (a scalar)", d.phrase()),
            Kind::RotationalAxes(d) => format!("{} (a scalar or a 3-vector)", d.phrase()),
            Kind::PatchSize if space == 2 => "a length (the patch's edge)".to_string(),
            Kind::PatchSize => "two lengths `(a, b)`, the patch's edges".to_string(),
        }
    }
}

/// A property of a statement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prop {
    pub name: &'static str,
    pub kind: Kind,
    pub required: bool,
}

const fn req(name: &'static str, kind: Kind) -> Prop {
    Prop {
        name,
        kind,
        required: true,
    }
}

const fn opt(name: &'static str, kind: Kind) -> Prop {
    Prop {
        name,
        kind,
        required: false,
    }
}

/// A statement head and its shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Head {
    pub name: &'static str,
    /// Whether the statement names a thing (`valley seat …`).
    pub named: bool,
    /// The value written right after the head (or name), if any.
    pub value: Option<Kind>,
    pub value_required: bool,
    pub props: &'static [Prop],
    /// One line of what the statement means, for help texts.
    pub doc: &'static str,
}

const fn head(
    name: &'static str,
    named: bool,
    value: Option<Kind>,
    props: &'static [Prop],
    doc: &'static str,
) -> Head {
    Head {
        name,
        named,
        value,
        value_required: value.is_some(),
        props,
        doc,
    }
}

/// Where a statement is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Block {
    Planar,
    Spherical,
    Urdf,
    Endpoint,
    Task,
    Phase,
    World,
}

impl Block {
    pub fn describe(self) -> &'static str {
        match self {
            Block::Planar => "a planar robot",
            Block::Spherical => "a spherical robot",
            Block::Urdf => "a URDF robot",
            Block::Endpoint => "`endpoint`",
            Block::Task => "a task",
            Block::Phase => "a phase",
            Block::World => "`world`",
        }
    }

    pub fn heads(self) -> &'static [Head] {
        match self {
            Block::Planar => PLANAR,
            Block::Spherical => SPHERICAL,
            Block::Urdf => URDF_BLOCK,
            Block::Endpoint => ENDPOINT,
            Block::Task => TASK,
            Block::Phase => PHASE,
            Block::World => WORLD,
        }
    }

    pub fn find(self, name: &str) -> Option<&'static Head> {
        self.heads().iter().find(|h| h.name == name)
    }
}

/// All blocks, to say where a misplaced statement belongs.
pub const BLOCKS: &[Block] = &[
    Block::Planar,
    Block::Spherical,
    Block::Urdf,
    Block::Endpoint,
    Block::Task,
    Block::World,
];

const GRAVITY: Head = head(
    "gravity",
    false,
    Some(Kind::SpaceVector(Dim::ACCELERATION)),
    &[],
    "the gravitational acceleration in world axes",
);

const PLANAR: &[Head] = &[
    head(
        "link",
        true,
        None,
        &[
            req("length", Kind::Quantity(Dim::LENGTH)),
            req("mass", Kind::Quantity(Dim::MASS)),
            opt("com", Kind::Quantity(Dim::LENGTH)),
            opt("inertia", Kind::Quantity(Dim::MOMENT_OF_INERTIA)),
            opt("friction", Kind::Quantity(Dim::JOINT_DAMPING)),
            opt("effort", Kind::Quantity(Dim::TORQUE)),
            opt("range", Kind::Range(Dim::ANGLE)),
        ],
        "a link and the revolute joint that drives it, from the base outwards",
    ),
    GRAVITY,
    head(
        "base",
        false,
        Some(Kind::Position),
        &[],
        "where the first joint is, in world axes",
    ),
];

const SPHERICAL: &[Head] = &[
    head(
        "height",
        false,
        Some(Kind::Quantity(Dim::LENGTH)),
        &[],
        "the height of the shoulder above the base",
    ),
    head(
        "travel",
        false,
        Some(Kind::Range(Dim::LENGTH)),
        &[],
        "the range of the prismatic reach, `(min, max)`",
    ),
    head(
        "column",
        false,
        None,
        &[
            req("mass", Kind::Quantity(Dim::MASS)),
            opt("inertia", Kind::Quantity(Dim::MOMENT_OF_INERTIA)),
        ],
        "the base column that turns about the vertical (yaw)",
    ),
    head(
        "boom",
        false,
        None,
        &[
            req("mass", Kind::Quantity(Dim::MASS)),
            req("length", Kind::Quantity(Dim::LENGTH)),
            opt("inertia", Kind::Quantity(Dim::MOMENT_OF_INERTIA)),
        ],
        "the sliding boom (shoulder pitch and prismatic reach)",
    ),
    head(
        "friction",
        false,
        Some(Kind::JointGain(Dim::JOINT_DAMPING)),
        &[],
        "viscous joint friction",
    ),
    head(
        "effort",
        false,
        Some(Kind::JointGain(Dim::TORQUE)),
        &[],
        "joint torque (or force) limits",
    ),
    GRAVITY,
    head(
        "base",
        false,
        Some(Kind::Position),
        &[],
        "where the base is, in world axes",
    ),
];

/// Properties written after `urdf "FILE"`.
pub const URDF_CLAUSES: &[Prop] = &[req("tip", Kind::Str), opt("base", Kind::Str)];

const URDF_BLOCK: &[Head] = &[GRAVITY];

const ENDPOINT: &[Head] = &[
    head(
        "mass",
        false,
        Some(Kind::ScalarOrVector(Dim::MASS)),
        &[],
        "the commanded apparent mass of the end-point (M of eq. 4)",
    ),
    head(
        "inertia",
        false,
        Some(Kind::RotationalAxes(Dim::MOMENT_OF_INERTIA)),
        &[],
        "the commanded rotational inertia (tasks with orientation): one, or one per world axis",
    ),
];

/// A valley's tolerances: `force` with `position` for its position (eq. 32), `torque`
/// with `angle` for its orientation (eq. 32 applied to rotation); which pairs a valley
/// needs is checked in `check::structure`.
const TOLERANCE: &[Prop] = &[
    opt("force", Kind::ScalarOrVector(Dim::FORCE)),
    opt("position", Kind::ScalarOrVector(Dim::LENGTH)),
    opt("torque", Kind::Quantity(Dim::TORQUE)),
    opt("angle", Kind::Quantity(Dim::ANGLE)),
];

/// A press's tolerance: along its normal only, so scalars.
const PRESS_TOLERANCE: &[Prop] = &[
    req("force", Kind::Quantity(Dim::FORCE)),
    req("position", Kind::Quantity(Dim::LENGTH)),
];

/// The primitives: each a force field on the end-point.
const PRIMITIVES: &[Head] = &[
    head(
        "valley",
        true,
        None,
        &[
            opt("at", Kind::Position),
            opt("path", Kind::Path),
            opt("over", Kind::Quantity(Dim::TIME)),
            opt("period", Kind::Quantity(Dim::TIME)),
            opt("smooth", Kind::Flag),
            opt("stiffness", Kind::Gain(Dim::STIFFNESS)),
            opt("damping", Kind::Gain(Dim::DAMPING)),
            opt("tolerance", Kind::Group(TOLERANCE)),
            opt("bound", Kind::Quantity(Dim::FORCE)),
            opt("free", Kind::Direction),
            opt("orientation", Kind::Orientation),
            opt("angle", Kind::Quantity(Dim::ANGLE)),
            opt("to", Kind::Orientation),
            opt(
                "rotational stiffness",
                Kind::RotationalGain(Dim::JOINT_STIFFNESS),
            ),
            opt(
                "rotational damping",
                Kind::RotationalGain(Dim::JOINT_DAMPING),
            ),
        ],
        "an attractive elastic field with its bottom at a target position, orientation or both",
    ),
    head(
        "hill",
        true,
        None,
        &[
            opt("point", Kind::Flag),
            opt("sphere", Kind::Flag),
            opt("segment", Kind::Flag),
            opt("box", Kind::Flag),
            opt("halfspace", Kind::Flag),
            opt("at", Kind::Position),
            opt("follows", Kind::Reference),
            opt("core", Kind::Quantity(Dim::LENGTH)),
            opt("from", Kind::Position),
            opt("to", Kind::Position),
            opt("size", Kind::SpaceVector(Dim::LENGTH)),
            opt("normal", Kind::Direction),
            opt("through", Kind::Position),
            req("radius", Kind::Quantity(Dim::LENGTH)),
            req("height", Kind::Quantity(Dim::ENERGY)),
        ],
        "a bounded repulsive field around an obstacle",
    ),
    head(
        "damper",
        true,
        Some(Kind::Gain(Dim::DAMPING)),
        &[
            opt("damping", Kind::Gain(Dim::DAMPING)),
            opt("force", Kind::Field(Context::Velocity, FieldResult::Force)),
            opt("reference", Kind::SpaceVector(Dim::VELOCITY)),
            opt("admittance", Kind::Quantity(Dim::ADMITTANCE)),
            opt("power", Kind::Flag),
            opt("manipulation", Kind::Flag),
            opt("weight", Kind::Quantity(Dim::new(2, 0, -2, 0))),
            opt("rotational", Kind::RotationalGain(Dim::JOINT_DAMPING)),
        ],
        "a dissipative field D(v0 - v), or on the spin -D ω with `rotational`",
    ),
    head(
        "spring",
        true,
        None,
        &[req(
            "potential",
            Kind::Field(Context::Position, FieldResult::Potential),
        )],
        "a user potential U(x), curl-free by construction",
    ),
    head(
        "field",
        true,
        None,
        &[req(
            "force",
            Kind::Field(Context::Position, FieldResult::Force),
        )],
        "a user force field F(x), which must be curl-free",
    ),
    head(
        "force",
        true,
        Some(Kind::SpaceVector(Dim::FORCE)),
        &[],
        "a constant bias force (an active source)",
    ),
    head(
        "torque",
        true,
        Some(Kind::RotationalVector(Dim::TORQUE)),
        &[],
        "a constant bias torque on the end-point's orientation (an active source)",
    ),
    head(
        "posture",
        true,
        None,
        &[
            req("q", Kind::JointPositions),
            req("stiffness", Kind::JointGain(Dim::JOINT_STIFFNESS)),
            opt("damping", Kind::JointGain(Dim::JOINT_DAMPING)),
        ],
        "a joint-space valley at a posture (acts in the null space of redundant arms)",
    ),
    head(
        "barrier",
        true,
        None,
        &[
            opt("joints", Kind::Flag),
            opt("joint", Kind::Index),
            opt("range", Kind::Range(Dim::ANGLE)),
            req("margin", Kind::Quantity(Dim::ANGLE)),
            req("height", Kind::Quantity(Dim::ENERGY)),
        ],
        "joint-limit hills: repulsion within `margin` of a joint's limits",
    ),
    head(
        "press",
        true,
        None,
        &[
            req("at", Kind::Position),
            req("normal", Kind::Direction),
            req("force", Kind::Quantity(Dim::FORCE)),
            opt("stiffness", Kind::Quantity(Dim::STIFFNESS)),
            opt("tolerance", Kind::Group(PRESS_TOLERANCE)),
            opt("damping", Kind::Quantity(Dim::DAMPING)),
            opt("bound", Kind::Quantity(Dim::FORCE)),
            opt("speed", Kind::Quantity(Dim::VELOCITY)),
        ],
        "a contact force along a direction: a valley along `normal` whose target lies force/stiffness behind the contact at `at`",
    ),
];

/// `first` then `then`, as one array: how PHASE and TASK take every primitive from
/// PRIMITIVES, so that a primitive added there cannot be missing from either (`press`
/// and `torque` once were, when they listed `PRIMITIVES[0..9]` by hand).
const fn concat<const N: usize>(first: &[Head], then: &[Head]) -> [Head; N] {
    assert!(
        N == first.len() + then.len(),
        "concat: N is not the two lengths' sum"
    );
    let mut out = [first[0]; N];
    let mut i = 0;
    while i < first.len() {
        out[i] = first[i];
        i += 1;
    }
    let mut j = 0;
    while j < then.len() {
        out[first.len() + j] = then[j];
        j += 1;
    }
    out
}

/// A phase's statements: the primitives, and the grasp and release that change
/// what the end-point carries as the phase begins (issue 13 §5).
const PHASE: &[Head] = &concat::<{ PRIMITIVES.len() + PHASE_ONLY.len() }>(PRIMITIVES, PHASE_ONLY);

/// The statements a phase has besides the primitives.
const PHASE_ONLY: &[Head] = &[
    head(
        "grasp",
        false,
        Some(Kind::WorkpieceName),
        &[],
        "the hand takes the workpiece as the phase begins: its mass rides at the end-point from then on (eqs. 9–10)",
    ),
    head(
        "release",
        false,
        Some(Kind::WorkpieceName),
        &[],
        "the hand lets go of the workpiece as the phase begins: it stays where the end-point leaves it",
    ),
];

/// A task's statements: the primitives, then its limits, workspace and guards.
const TASK: &[Head] = &concat::<{ PRIMITIVES.len() + TASK_ONLY.len() }>(PRIMITIVES, TASK_ONLY);

/// The statements a task has besides the primitives.
const TASK_ONLY: &[Head] = &[
    head(
        "limit",
        false,
        None,
        &[
            opt("speed", Kind::Quantity(Dim::VELOCITY)),
            opt("force", Kind::Quantity(Dim::FORCE)),
            // The end-point's angular speed |ω|, rad/s (issue 12).
            opt("rotational speed", Kind::Quantity(Dim::new(0, 0, -1, 1))),
        ],
        "limits the task must respect",
    ),
    head(
        "workspace",
        false,
        None,
        &[req("from", Kind::Position), req("to", Kind::Position)],
        "the box the task works in (bounds the energy valleys can release)",
    ),
    head(
        "guard",
        true,
        None,
        &[
            req("link", Kind::Link),
            opt("along", Kind::Quantity(Dim::NONE)),
            opt("offset", Kind::SpaceVector(Dim::LENGTH)),
            opt("radius", Kind::Quantity(Dim::LENGTH)),
        ],
        "a sphere on a link of the arm that every hill of the task pushes on",
    ),
];

const WORLD: &[Head] = &[
    head(
        "start",
        false,
        None,
        &[
            req("q", Kind::JointPositions),
            opt("qd", Kind::JointVelocities),
        ],
        "the initial joint state",
    ),
    head(
        "wall",
        true,
        None,
        &[
            req("normal", Kind::Direction),
            req("through", Kind::Position),
            req("stiffness", Kind::Quantity(Dim::STIFFNESS)),
            opt("damping", Kind::Quantity(Dim::DAMPING)),
            opt("friction", Kind::Quantity(Dim::NONE)),
            opt("viscous", Kind::Quantity(Dim::DAMPING)),
        ],
        "a stiff spring–damper surface that pushes the end-point along its normal, with Coulomb (`friction`, μ) and viscous friction along it",
    ),
    head(
        "patch",
        true,
        None,
        &[
            req("at", Kind::Position),
            req("normal", Kind::Direction),
            req("size", Kind::PatchSize),
            opt("along", Kind::Direction),
            opt("radius", Kind::Quantity(Dim::LENGTH)),
            req("stiffness", Kind::Quantity(Dim::STIFFNESS)),
            opt("damping", Kind::Quantity(Dim::DAMPING)),
            opt("friction", Kind::Quantity(Dim::NONE)),
            opt("viscous", Kind::Quantity(Dim::DAMPING)),
        ],
        "a finite wall: a rectangle (a segment in the plane) centred `at`, of edge lengths `size` along `along` (and normal × along), that pushes the end-point out along the direction from its nearest point",
    ),
    head(
        "box",
        true,
        None,
        &[
            req("at", Kind::Position),
            req("size", Kind::SpaceVector(Dim::LENGTH)),
            opt("orientation", Kind::Orientation),
            opt("angle", Kind::Quantity(Dim::ANGLE)),
            opt("radius", Kind::Quantity(Dim::LENGTH)),
            req("stiffness", Kind::Quantity(Dim::STIFFNESS)),
            opt("damping", Kind::Quantity(Dim::DAMPING)),
            opt("friction", Kind::Quantity(Dim::NONE)),
            opt("viscous", Kind::Quantity(Dim::DAMPING)),
        ],
        "a solid box centred `at` with edge lengths `size` (turned by `orientation`, its edges rounded by `radius`) that pushes the end-point out of it along the direction from its nearest surface point",
    ),
    head(
        "workpiece",
        true,
        None,
        &[
            req("mass", Kind::Quantity(Dim::MASS)),
            opt("inertia", Kind::Quantity(Dim::MOMENT_OF_INERTIA)),
            opt("at", Kind::Position),
        ],
        "a workpiece (eqs. 9–10): held from the start, or where it waits (`at`) for a phase to `grasp` it",
    ),
    head(
        "noise",
        false,
        None,
        &[
            // A force noise, a torque noise or both: `check::resolve` asks for one.
            opt("strength", Kind::Quantity(Dim::NOISE_STRENGTH)),
            opt("torque", Kind::Quantity(Dim::TORQUE_NOISE_STRENGTH)),
            opt("seed", Kind::Index),
        ],
        "zero-mean white-noise force (`strength`) and torque (`torque`) on the end-point",
    ),
    head(
        "invader",
        true,
        None,
        &[
            req("path", Kind::Path),
            opt("over", Kind::Quantity(Dim::TIME)),
            opt("period", Kind::Quantity(Dim::TIME)),
            opt("smooth", Kind::Flag),
            opt("radius", Kind::Quantity(Dim::LENGTH)),
        ],
        "an object that moves through the workspace along a path",
    ),
    head(
        "model",
        false,
        None,
        &[
            req("error", Kind::Flag),
            opt("mass", Kind::Ratio),
            opt("length", Kind::Ratio),
            opt("friction", Kind::Ratio),
        ],
        "errors of the controller's model against the simulated arm",
    ),
    head(
        "sensing",
        false,
        None,
        &[req("force", Kind::Bool)],
        "whether the controller measures the interface force",
    ),
    head(
        "duration",
        false,
        Some(Kind::Quantity(Dim::TIME)),
        &[],
        "how long `imp run` simulates",
    ),
    head(
        "dt",
        false,
        Some(Kind::Quantity(Dim::TIME)),
        &[],
        "the control and integration step",
    ),
];

/// Where statements of a head are allowed, for "belongs in" help.
pub fn blocks_allowing(name: &str) -> Vec<Block> {
    BLOCKS
        .iter()
        .copied()
        .filter(|b| b.find(name).is_some())
        .collect()
}

/// Every property name used anywhere, for checks against the keyword list.
pub fn all_property_names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = BLOCKS
        .iter()
        .flat_map(|b| b.heads())
        .flat_map(|h| h.props.iter())
        .map(|p| p.name)
        .chain(TOLERANCE.iter().map(|p| p.name))
        .chain(URDF_CLAUSES.iter().map(|p| p.name))
        .collect();
    names.sort();
    names.dedup();
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_phase_allows_every_primitive_and_the_payload_changes() {
        // PHASE and TASK are PRIMITIVES followed by their own statements (`concat`),
        // so every primitive is in both, in PRIMITIVES' order.
        for p in PRIMITIVES {
            assert!(
                Block::Phase.find(p.name).is_some(),
                "`{}` in a phase",
                p.name
            );
            assert!(Block::Task.find(p.name).is_some(), "`{}` in a task", p.name);
        }
        assert_eq!(PHASE.len(), PRIMITIVES.len() + 2);
        assert_eq!(&PHASE[..PRIMITIVES.len()], PRIMITIVES);
        assert_eq!(&TASK[..PRIMITIVES.len()], PRIMITIVES);
        assert_eq!(&TASK[PRIMITIVES.len()..], TASK_ONLY);
        assert!(Block::Phase.find("grasp").is_some() && Block::Phase.find("release").is_some());
    }

    #[test]
    fn every_property_is_a_reserved_word() {
        // A property that is not reserved could be read as the value of a flag
        // before it (`sphere core 2 mm` would read `core` as a name). A property of
        // two words (`rotational stiffness`) is two reserved words.
        for name in all_property_names() {
            for word in name.split(' ') {
                assert!(
                    imp_grammar::ast::is_keyword(word),
                    "property `{name}`: `{word}` must be in the keyword list"
                );
            }
        }
    }
}
