//! Impedance fields: each primitive of a phase as a force field on the end-point
//! (or, for joint-space primitives, a torque on the joints), one file per primitive.
//!
//! Every field gives a force `F(x, v, t)` (N, world frame) and, when elastic, a
//! potential `U(x, t)` (J). The task force is the plain sum over the phase's
//! primitives: superposition, independent of order and of the linearity of the
//! parts (Fig. 3c and the section "Virtual interaction"). Fields are built once
//! when a program is loaded; evaluating them allocates nothing.
//!
//! Cartesian vectors are `Vector3` in every task space: a planar task (space 2)
//! leaves the z components zero. Rotational fields ([`RotationField`]: orientation
//! valleys, rotational dampers, bias torques) give a torque on the end-point's
//! orientation from a [`RotationState`].

mod barrier;
mod bias;
mod bias_torque;
mod damper;
mod force_field;
mod guard;
mod hill;
mod motion;
mod nonlinear_damper;
mod orientation;
mod posture;
mod potential;
mod rotational_damper;
mod valley;

pub use barrier::Barrier;
pub use bias::Bias;
pub use bias_torque::BiasTorque;
pub use damper::Damper;
pub use force_field::ForceField;
pub(crate) use guard::add_guard_torque;
pub use guard::{GuardPoint, check_guards, guard_torque};
pub use hill::{Hill, HillShape, peak_force as hill_peak_force};
pub use motion::{MINIMUM_JERK_PEAK, MovingPoint, spline_beziers, spline_curve, split_bezier};
pub use nonlinear_damper::NonlinearDamper;
pub use orientation::{OrientationValley, RotationState};
pub use posture::Posture;
pub use potential::PotentialField;
pub use rotational_damper::RotationalDamper;
pub use valley::{Valley, ValleyTarget, bounded_energy, unbounded_energy};

use nalgebra::{Matrix3, Vector3};

use crate::expr::{CompiledExpr, ExprError, ExprState};
use crate::program::{Field, Phase};

/// What a field reads: the end-point state and the world's moving objects.
#[derive(Clone, Copy, Debug)]
pub struct FieldState<'a> {
    /// Time since the phase began, s (moving targets are timed from here).
    pub phase_time: f64,
    /// End-point position X, m, world frame.
    pub x: Vector3<f64>,
    /// End-point velocity V, m/s, world frame.
    pub v: Vector3<f64>,
    /// Current position of each invader of the world, m, in the program's order.
    pub invaders: &'a [Vector3<f64>],
}

impl FieldState<'_> {
    /// The variables of an expression: `[x, y, z, vx, vy, vz, t]`, `t` the time
    /// since the phase began (issue 13 §7).
    pub fn expr_state(&self) -> ExprState {
        [
            self.x[0],
            self.x[1],
            self.x[2],
            self.v[0],
            self.v[1],
            self.v[2],
            self.phase_time,
        ]
    }
}

/// Why a phase's fields could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldError {
    /// A hill anchored to an invader the world does not have.
    UnknownInvader { name: String },
    /// An expression that cannot be compiled.
    Expr(ExprError),
    /// A joint index beyond the robot's joints.
    NoSuchJoint { joint: usize, n_joints: usize },
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FieldError::UnknownInvader { name } => write!(f, "no invader named `{name}`"),
            FieldError::Expr(e) => e.fmt(f),
            FieldError::NoSuchJoint { joint, n_joints } => write!(
                f,
                "joint index {joint} is out of range for a robot of {n_joints} joints"
            ),
        }
    }
}

/// A program vector (2 or 3 components) as a `Vector3`, zero-padded.
pub(crate) fn vector(v: &[f64]) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v.get(i).copied().unwrap_or(0.0))
}

/// A program matrix (2×2 or 3×3, by rows) as a `Matrix3`, zero-padded.
pub(crate) fn matrix(m: &[Vec<f64>]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0))
}

pub(crate) fn compile_components(
    exprs: &[crate::program::Expr],
) -> Result<Vec<CompiledExpr>, FieldError> {
    exprs
        .iter()
        .map(|e| CompiledExpr::compile(e).map_err(FieldError::Expr))
        .collect()
}

/// A cartesian field: a force on the end-point.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskField {
    Valley(Valley),
    Hill(Hill),
    Damper(Damper),
    NonlinearDamper(NonlinearDamper),
    Potential(PotentialField),
    ForceField(ForceField),
    Bias(Bias),
}

impl TaskField {
    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        match self {
            TaskField::Valley(f) => f.force(s),
            TaskField::Hill(f) => f.force(s),
            TaskField::Damper(f) => f.force(s),
            TaskField::NonlinearDamper(f) => f.force(s),
            TaskField::Potential(f) => f.force(s),
            TaskField::ForceField(f) => f.force(s),
            TaskField::Bias(f) => f.force(s),
        }
    }

    /// Stored elastic energy, J (zero for dissipative fields).
    pub fn potential(&self, s: &FieldState) -> f64 {
        match self {
            TaskField::Valley(f) => f.potential(s),
            TaskField::Hill(f) => f.potential(s),
            TaskField::Potential(f) => f.potential(s),
            TaskField::ForceField(f) => f.potential(s),
            TaskField::Bias(f) => f.potential(s),
            TaskField::Damper(_) | TaskField::NonlinearDamper(_) => 0.0,
        }
    }

    /// Force (N, world frame) and stored energy (J) together, sharing the work the
    /// two have in common (a hill's distance, a valley's error).
    pub fn force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        match self {
            TaskField::Valley(f) => f.force_and_potential(s),
            TaskField::Hill(f) => f.force_and_potential(s),
            TaskField::Damper(f) => (f.force(s), 0.0),
            TaskField::NonlinearDamper(f) => (f.force(s), 0.0),
            TaskField::Potential(f) => f.force_and_potential(s),
            TaskField::ForceField(f) => (f.force(s), f.potential(s)),
            TaskField::Bias(f) => (f.force(s), f.potential(s)),
        }
    }

    /// Whether the field can inject energy: a bias, a moving target, a hill
    /// carried by an invader, a damper towards a non-zero reference velocity, a
    /// user potential or force field that reads the time `t` (its ∂U/∂t is power
    /// the field puts in; issue 13 §7).
    pub fn is_active(&self) -> bool {
        match self {
            TaskField::Valley(f) => f.is_moving(),
            TaskField::Hill(f) => f.is_moving(),
            TaskField::Damper(f) => f.is_active(),
            TaskField::Bias(_) => true,
            TaskField::Potential(f) => f.reads_time(),
            TaskField::ForceField(f) => f.reads_time(),
            _ => false,
        }
    }
}

/// A joint-space field: a torque on the joints.
#[derive(Clone, Debug, PartialEq)]
pub enum JointField {
    Posture(Posture),
    Barrier(Barrier),
}

impl JointField {
    /// Adds the joint torque at (`q`, `qd`) into `torque`, N·m or N.
    pub fn add_torque(&self, q: &[f64], qd: &[f64], torque: &mut [f64]) {
        match self {
            JointField::Posture(f) => f.add_torque(q, qd, torque),
            JointField::Barrier(f) => f.add_torque(q, torque),
        }
    }

    /// Adds the joint torque at (`q`, `qd`) into `torque` (N·m or N) and returns the
    /// stored energy at `q` (J).
    pub fn add_torque_and_potential(&self, q: &[f64], qd: &[f64], torque: &mut [f64]) -> f64 {
        match self {
            JointField::Posture(f) => {
                f.add_torque(q, qd, torque);
                f.potential(q)
            }
            JointField::Barrier(f) => f.add_torque_and_potential(q, torque),
        }
    }

    /// Stored energy at `q`, J.
    pub fn potential(&self, q: &[f64]) -> f64 {
        match self {
            JointField::Posture(f) => f.potential(q),
            JointField::Barrier(f) => f.potential(q),
        }
    }
}

/// A rotational field: a torque on the end-point's orientation.
#[derive(Clone, Debug, PartialEq)]
#[expect(
    clippy::large_enum_variant,
    reason = "built once per phase and read every tick: a box would cost an indirection per tick to save bytes in a short Vec"
)]
pub enum RotationField {
    Valley(OrientationValley),
    Damper(RotationalDamper),
    Bias(BiasTorque),
}

impl RotationField {
    /// Torque on the end-point (N·m, world axes) and stored energy (J; zero for a
    /// damper and for a bias torque, which has no potential).
    pub fn torque_and_potential(&self, s: &RotationState) -> (Vector3<f64>, f64) {
        match self {
            RotationField::Valley(f) => f.torque_and_potential(s),
            RotationField::Damper(f) => (f.torque(s), 0.0),
            RotationField::Bias(f) => (f.torque(s), 0.0),
        }
    }

    /// Whether the field can inject energy: a bias torque, an orientation valley whose
    /// target turns.
    pub fn is_active(&self) -> bool {
        match self {
            RotationField::Valley(v) => v.is_moving(),
            RotationField::Damper(_) => false,
            RotationField::Bias(_) => true,
        }
    }
}

/// The compiled primitives of one phase: the impedance command of the supervisor.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldSet {
    /// Cartesian fields with their primitive names, in program order.
    pub task: Vec<(String, TaskField)>,
    /// Joint-space fields with their primitive names.
    pub joint: Vec<(String, JointField)>,
    /// Rotational fields (orientation valleys, rotational dampers, bias torques) with
    /// their primitive names, in program order.
    pub rotation: Vec<(String, RotationField)>,
}

impl FieldSet {
    /// Compiles the primitives of `phase`. `invaders` are the world's invader
    /// names; `joint_limits` the robot's (lower, upper) per joint, for barriers
    /// that do not give their own range.
    ///
    /// # Errors
    ///
    /// [`FieldError`] with the name of the primitive at fault.
    pub fn new(
        phase: &Phase,
        invaders: &[String],
        joint_limits: &[(f64, f64)],
    ) -> Result<Self, (String, FieldError)> {
        let mut task = Vec::new();
        let mut joint = Vec::new();
        let mut rotation = Vec::new();
        let n_joints = joint_limits.len();
        for p in &phase.primitives {
            let at = |e: FieldError| (p.name.clone(), e);
            let compiled = match &p.field {
                Field::Valley {
                    target,
                    stiffness,
                    damping,
                    bound,
                } => TaskField::Valley(Valley::new(target, stiffness, damping.as_deref(), *bound)),
                Field::Hill {
                    shape,
                    radius,
                    height,
                } => TaskField::Hill(Hill::new(shape, *radius, *height, invaders).map_err(at)?),
                Field::Damper { damping, reference } => {
                    TaskField::Damper(Damper::new(damping, reference))
                }
                Field::NonlinearDamper { force } => {
                    TaskField::NonlinearDamper(NonlinearDamper::new(force).map_err(at)?)
                }
                Field::Potential { potential, force } => {
                    TaskField::Potential(PotentialField::new(potential, force).map_err(at)?)
                }
                Field::ForceField { force } => {
                    TaskField::ForceField(ForceField::new(force).map_err(at)?)
                }
                Field::Bias { force } => TaskField::Bias(Bias::new(force)),
                Field::Posture {
                    q,
                    stiffness,
                    damping,
                } => {
                    joint.push((
                        p.name.clone(),
                        JointField::Posture(Posture {
                            q: q.clone(),
                            stiffness: stiffness.clone(),
                            damping: damping.clone(),
                        }),
                    ));
                    continue;
                }
                Field::Barrier {
                    joints,
                    range,
                    margin,
                    height,
                } => {
                    let mut resolved = Vec::with_capacity(joints.len());
                    for &j in joints {
                        let Some(&(lower, upper)) = joint_limits.get(j) else {
                            return Err(at(FieldError::NoSuchJoint { joint: j, n_joints }));
                        };
                        let (lower, upper) = range.unwrap_or((lower, upper));
                        resolved.push((j, lower, upper));
                    }
                    joint.push((
                        p.name.clone(),
                        JointField::Barrier(Barrier {
                            joints: resolved,
                            margin: *margin,
                            height: *height,
                        }),
                    ));
                    continue;
                }
                Field::Orientation {
                    target,
                    stiffness,
                    damping,
                    schedule,
                } => {
                    let mut valley =
                        OrientationValley::from_program(target, stiffness, damping.as_deref());
                    if let Some(schedule) = schedule {
                        valley =
                            valley.turning_to(orientation::quaternion(&schedule.to), schedule.time);
                    }
                    rotation.push((p.name.clone(), RotationField::Valley(valley)));
                    continue;
                }
                Field::RotationalDamper { damping } => {
                    let damper = RotationalDamper::new(damping);
                    rotation.push((p.name.clone(), RotationField::Damper(damper)));
                    continue;
                }
                Field::BiasTorque { torque } => {
                    let bias = BiasTorque::new(torque);
                    rotation.push((p.name.clone(), RotationField::Bias(bias)));
                    continue;
                }
            };
            task.push((p.name.clone(), compiled));
        }
        Ok(Self {
            task,
            joint,
            rotation,
        })
    }

    /// The summed torque on the end-point's orientation (N·m, world axes) and the
    /// summed rotational potential (J), in one pass.
    pub fn rotation_torque_and_potential(&self, s: &RotationState) -> (Vector3<f64>, f64) {
        let mut torque = Vector3::zeros();
        let mut potential = -0.0;
        for (_, f) in &self.rotation {
            let (ti, ui) = f.torque_and_potential(s);
            torque += ti;
            potential += ui;
        }
        (torque, potential)
    }

    /// The orientation valleys, with their names.
    pub fn orientation_valleys(&self) -> impl Iterator<Item = (&str, &OrientationValley)> {
        self.rotation.iter().filter_map(|(n, f)| match f {
            RotationField::Valley(v) => Some((n.as_str(), v)),
            RotationField::Damper(_) | RotationField::Bias(_) => None,
        })
    }

    /// The summed task force Σ Fᵢ, N, world frame.
    pub fn task_force(&self, s: &FieldState) -> Vector3<f64> {
        self.task
            .iter()
            .fold(Vector3::zeros(), |sum, (_, f)| sum + f.force(s))
    }

    /// The summed cartesian potential, J.
    pub fn task_potential(&self, s: &FieldState) -> f64 {
        self.task.iter().map(|(_, f)| f.potential(s)).sum()
    }

    /// [`FieldSet::task_force`] and [`FieldSet::task_potential`] in one pass over the
    /// fields, each field's shared work done once; the same sums, to the bit.
    pub fn task_force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        // `Sum for f64` starts from −0.0; so does this, so that the sums agree.
        let mut force = Vector3::zeros();
        let mut potential = -0.0;
        for (_, f) in &self.task {
            let (fi, ui) = f.force_and_potential(s);
            force += fi;
            potential += ui;
        }
        (force, potential)
    }

    /// Writes the summed joint-space torque at (`q`, `qd`) into `torque` (zeroed first).
    pub fn joint_torque(&self, q: &[f64], qd: &[f64], torque: &mut [f64]) {
        torque.iter_mut().for_each(|t| *t = 0.0);
        for (_, f) in &self.joint {
            f.add_torque(q, qd, torque);
        }
    }

    /// [`FieldSet::joint_torque`] into `torque` and, returned,
    /// [`FieldSet::joint_potential`], in one pass; the same sums, to the bit.
    pub fn joint_torque_and_potential(&self, q: &[f64], qd: &[f64], torque: &mut [f64]) -> f64 {
        torque.iter_mut().for_each(|t| *t = 0.0);
        let mut potential = -0.0;
        for (_, f) in &self.joint {
            potential += f.add_torque_and_potential(q, qd, torque);
        }
        potential
    }

    /// The summed joint-space potential, J.
    pub fn joint_potential(&self, q: &[f64]) -> f64 {
        self.joint.iter().map(|(_, f)| f.potential(q)).sum()
    }

    /// Whether any field can inject energy.
    pub fn has_active_source(&self) -> bool {
        self.task.iter().any(|(_, f)| f.is_active())
    }

    /// The valleys, with their names.
    pub fn valleys(&self) -> impl Iterator<Item = (&str, &Valley)> {
        self.task.iter().filter_map(|(n, f)| match f {
            TaskField::Valley(v) => Some((n.as_str(), v)),
            _ => None,
        })
    }

    /// The hills, with their names.
    pub fn hills(&self) -> impl Iterator<Item = (&str, &Hill)> {
        self.task.iter().filter_map(|(n, f)| match f {
            TaskField::Hill(h) => Some((n.as_str(), h)),
            _ => None,
        })
    }
}
