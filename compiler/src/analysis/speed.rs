//! The energy and speed bound of each phase: ½ m v² cannot exceed the
//! energy the fields release plus the kinetic energy at the start, bounded
//! rigorously (closed forms for valleys, hills and joint fields; interval
//! branch and bound for user potentials and force fields), never from
//! samples. A bound holds either for any start at rest in the workspace, or,
//! for the first phase of a world that declares its start, for that start.

use imp_runtime::field::{FieldSet, FieldState, Hill, TaskField, bounded_energy, unbounded_energy};
use imp_runtime::program::{Expr as E, *};
use nalgebra::{UnitQuaternion, Vector3};

use super::Lowered;
use super::common::{Region, distance, motion_speed, norm};
use super::definiteness::{largest_eigenvalue, matrix};
use super::force::ForceBounds;
use super::reach::target_points;
use crate::diag::Motion;
use crate::number::{quantity, vector};
use crate::prove::{self, Budget, PolyObjective};
use crate::task::RobotInfo;

/// The state a world declares the run to start from, as the controller's
/// model of the arm sees it.
pub(crate) struct Start {
    /// End-point position X₀, m, and velocity V₀ = J q̇₀, m/s, world frame.
    x: Vector3<f64>,
    v: Vector3<f64>,
    /// The end-point's orientation (world ← end-point) and angular velocity
    /// ω₀ = J_ω q̇₀, rad/s, world axes (issue 12).
    orientation: UnitQuaternion<f64>,
    omega: Vector3<f64>,
    /// Joint positions (rad or m) and the arm's joint limits.
    q: Vec<f64>,
    joint_limits: Vec<(f64, f64)>,
    /// The world's invaders, by name, at their positions at t = 0, m.
    invader_names: Vec<String>,
    invaders: Vec<Vector3<f64>>,
}

/// The declared start of `world` (`None` when the world declares none, or
/// when a model error in lengths puts the real end-point elsewhere than the
/// controller's model says).
pub(crate) fn start_state(info: &RobotInfo, world: &World, declared: bool) -> Option<Start> {
    if !declared || world.model_error.length != 0.0 {
        return None;
    }
    let nominal = imp_runtime::world::Scaling {
        mass: 0.0,
        length: 0.0,
        friction: 0.0,
    };
    let arm = imp_runtime::world::build_arm(&info.spec, nominal, 0.0, info.urdf.as_deref()).ok()?;
    let mut ws = imp_runtime::robot::Workspace::new(&arm.chain);
    let tip = imp_runtime::robot::forward_kinematics(&arm.chain, &mut ws, &world.start_q).ok()?;
    let x = arm.base + tip.translation.vector;
    let j = imp_runtime::robot::jacobian(&arm.chain, &mut ws, &world.start_q).ok()?;
    let qd = nalgebra::DVector::from_column_slice(&world.start_qd);
    if qd.len() != j.ncols() {
        return None;
    }
    let v: Vector3<f64> = j.fixed_rows::<3>(0) * &qd;
    let omega: Vector3<f64> = j.fixed_rows::<3>(3) * &qd;
    let orientation = ws.tip_orientation().quaternion;
    (x.iter()
        .chain(v.iter())
        .chain(omega.iter())
        .all(|c| c.is_finite()))
    .then(|| Start {
        x,
        v,
        orientation,
        omega,
        q: world.start_q.clone(),
        joint_limits: arm.limits.clone(),
        invader_names: world.invaders.iter().map(|i| i.name.clone()).collect(),
        invaders: world
            .invaders
            .iter()
            .map(|i| imp_runtime::field::MovingPoint::new(&i.motion).at(0.0).0)
            .collect(),
    })
}

/// How a phase begins, as far as its bound can know.
pub(crate) enum Entry<'a> {
    /// At rest anywhere in the workspace: a first phase whose world declares
    /// no start the bound can use.
    Rest,
    /// The world's declared start (the first phase).
    Declared(&'a Start),
    /// The state in which a phase that leads to this one ended (every later
    /// phase; the join of the ways in where several lead to it): the supervisor
    /// switches the command, the state carries on.
    After(&'a Exit),
}

/// A ball the end-point lies in: centre (m, world frame) and radius (m).
#[derive(Clone, Debug)]
struct Ball {
    center: Vec<f64>,
    radius: f64,
}

/// Where a phase can end: in one of these balls, said in words.
type EndRegion = (Vec<Ball>, String);

/// What a phase's bound tells the phase it leads to about its start, which is
/// the state in which this phase ends by one of its endings (or the join of
/// several: [`Exit::join`]).
#[derive(Clone)]
pub(crate) struct Exit {
    /// The phases it ends, by name (one, or those a join covers).
    phases: Vec<String>,
    /// The primitives active in each of them.
    primitives: Vec<Primitive>,
    /// The most |v| can be when the phase ends, m/s (`None`: not bounded).
    speed: Option<f64>,
    /// An upper bound of ½ vᵀMv + Σ Ũ over the whole phase, J, with Ũ each
    /// field's potential less its least value (`None`: not bounded).
    energy: Option<f64>,
    /// Where the end-point is when the phase ends (`None`: anywhere in the
    /// workspace).
    region: Option<EndRegion>,
    /// The active source that left the phase unbounded, if one did, and
    /// the phase it acts in.
    blame: Option<Blame>,
    /// The primitive that contributes most to the phase's bound.
    dominant: Option<String>,
    /// The same of the end-point's spin, in a task with orientation.
    angular: Option<AngularExit>,
}

/// What a phase's angular bound tells the next phase about its start.
#[derive(Clone, Debug)]
struct AngularExit {
    /// The most |ω| can be when the phase ends, rad/s (`None`: not bounded).
    speed: Option<f64>,
    /// An upper bound of the rotational storage ½ I |ω|² + Σ Ũ_r over the whole
    /// phase, J (`None`: not bounded); the whole storage where the phase couples the
    /// two (see [`Coupling`]).
    energy: Option<f64>,
    /// Where the orientation is when the phase ends: within each angle (rad) of each
    /// orientation `[w, x, y, z]` (every one holds), the targets of the phase's
    /// orientation valleys as far as its energy lets the orientation go.
    region: Vec<(Vec<f64>, f64)>,
    /// The valley whose sampled spring left this phase's spin without a bound
    /// (W0541 about the spin), if one did.
    blame: Option<Blame>,
}

/// An active source that leaves a phase without a speed bound, or a valley
/// whose sampled spring does (`sampled`).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Blame {
    /// The primitive.
    pub source: String,
    /// The phase it injects energy in (this one or one before).
    pub phase: String,
    /// Why, where the primitive is not an active source but a valley that the
    /// controller's sampling makes one ([`Sampling::Unbounded`]).
    pub sampled: Option<String>,
}

impl Exit {
    /// The active source that left the phase without a speed bound, if one
    /// did (`None` also when it has a bound).
    pub(crate) fn blame(&self) -> Option<&Blame> {
        self.blame.as_ref()
    }

    /// The valley whose sampled spring left this phase's angular speed without a
    /// bound, if one did (a phase that couples the spin to the linear motion says
    /// so in [`Exit::blame`]).
    pub(crate) fn angular_blame(&self) -> Option<&Blame> {
        self.angular.as_ref().and_then(|a| a.blame.as_ref())
    }

    /// The phases it ends, as the rules name them: "`a`" or "`a` or `b`".
    fn named(&self) -> String {
        self.phases
            .iter()
            .map(|p| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(" or ")
    }

    /// The state a phase entered by any of `exits` begins in: the worst of them,
    /// a sound over-approximation of each (issue 13 §6). Speeds and energies are
    /// the largest (unbounded if any is), the region the union of theirs
    /// (anywhere if any is), the primitives those active in every one (so the
    /// entered phase counts as added every field one of them lacks), and the
    /// orientation region the angles about the orientations every one bounds,
    /// each the largest. `None` for no exits.
    pub(crate) fn join(exits: &[&Exit]) -> Option<Exit> {
        let (first, rest) = exits.split_first()?;
        if rest.is_empty() {
            return Some((*first).clone());
        }
        let most = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a.max(b));
        let mut joined = (*first).clone();
        for e in rest {
            for p in &e.phases {
                if !joined.phases.contains(p) {
                    joined.phases.push(p.clone());
                }
            }
            joined.primitives.retain(|p| e.primitives.contains(p));
            // What contributes most is the one of the fastest way in.
            if e.speed.is_none_or(|v| joined.speed.is_some_and(|w| v > w)) {
                joined.dominant.clone_from(&e.dominant);
            }
            joined.speed = most(joined.speed, e.speed);
            joined.energy = most(joined.energy, e.energy);
            joined.region = match (joined.region.take(), &e.region) {
                (Some((mut balls, words)), Some((more, more_words))) => {
                    balls.extend(more.iter().cloned());
                    let words = if &words == more_words {
                        words
                    } else {
                        format!("{words}, or {more_words}")
                    };
                    Some((balls, words))
                }
                _ => None,
            };
            joined.blame = joined.blame.take().or_else(|| e.blame.clone());
            joined.angular = match (joined.angular.take(), &e.angular) {
                (Some(a), Some(b)) => Some(AngularExit {
                    speed: most(a.speed, b.speed),
                    energy: most(a.energy, b.energy),
                    region: a
                        .region
                        .into_iter()
                        .filter_map(|(q, angle)| {
                            b.region
                                .iter()
                                .find(|(r, _)| *r == q)
                                .map(|(_, other)| (q, angle.max(*other)))
                        })
                        .collect(),
                    blame: a.blame.or_else(|| b.blame.clone()),
                }),
                _ => None,
            };
        }
        Some(joined)
    }
}

/// A phase's exits by its two endings: the state it ends in when its condition
/// holds, which can use what the condition implies, and when its duration (or
/// timeout) elapses, which may be anywhere its energy lets it go.
pub(crate) struct Exits {
    pub(crate) by_condition: Exit,
    pub(crate) by_duration: Exit,
}

impl Exits {
    /// The exit of the ending `by_condition` (true) or by the duration.
    pub(crate) fn by(&self, by_condition: bool) -> &Exit {
        if by_condition {
            &self.by_condition
        } else {
            &self.by_duration
        }
    }
}

/// What the condition that ends a phase says about the state it ends in.
#[derive(Default)]
struct Known {
    region: Option<EndRegion>,
    /// m/s.
    speed: Option<f64>,
}

/// Conditions nested deeper than this are not read (nothing is known of the
/// state they end in), so no user-sized tree decides the recursion's depth.
const MAX_CONDITION_DEPTH: usize = 32;

/// What is known of the state a phase ends in when it ends by its condition
/// (its duration ends it anywhere at any speed; the supervisor takes the
/// duration's ending when both are met at one tick, so the condition's ending
/// is taken only where the condition holds): its `until` holds there, read by
/// [`Until::holds`]'s rules: within `within` of the named valley's target, or
/// of every valley's; a distance below a value from the nearest target; a
/// speed below a value.
///
/// [`Until::holds`]: imp_runtime::sim::supervisor
fn known_by_condition(phase: &Phase) -> Known {
    phase
        .until
        .as_ref()
        .map_or_else(Known::default, |c| known(c, phase, 0))
}

fn known(condition: &Condition, phase: &Phase, depth: usize) -> Known {
    if depth > MAX_CONDITION_DEPTH {
        return Known::default();
    }
    let fixed = |p: &Primitive| match &p.field {
        Field::Valley {
            target: Target::Fixed(t),
            ..
        } => Some(t.clone()),
        _ => None,
    };
    let valleys: Vec<&Primitive> = phase
        .primitives
        .iter()
        .filter(|p| matches!(p.field, Field::Valley { .. }))
        .collect();
    let ball = |name: &str, t: Vec<f64>, radius: f64| {
        (
            vec![Ball { center: t, radius }],
            format!("within {} of `{name}`", quantity(radius, "m")),
        )
    };
    match condition {
        Condition::Reached {
            valley: Some(name),
            within,
            ..
        } => Known {
            region: valleys
                .iter()
                .find(|p| &p.name == name)
                .and_then(|p| fixed(p))
                .map(|t| ball(name, t, *within)),
            speed: None,
        },
        // Within reach of every valley's target, so of the first fixed one.
        Condition::Reached {
            valley: None,
            within,
            ..
        } => Known {
            region: valleys
                .iter()
                .find_map(|p| fixed(p).map(|t| ball(&p.name, t, *within))),
            speed: None,
        },
        Condition::Compare {
            metric: Metric::Distance,
            op: Comparison::Lt | Comparison::Le,
            value,
        } => {
            let targets: Option<Vec<Vec<f64>>> = valleys.iter().map(|p| fixed(p)).collect();
            Known {
                region: targets.filter(|t| !t.is_empty()).map(|t| {
                    (
                        t.into_iter()
                            .map(|center| Ball {
                                center,
                                radius: *value,
                            })
                            .collect(),
                        format!("within {} of a valley's target", quantity(*value, "m")),
                    )
                }),
                speed: None,
            }
        }
        Condition::Compare {
            metric: Metric::Speed,
            op: Comparison::Lt | Comparison::Le,
            value,
        } => Known {
            region: None,
            speed: Some(*value),
        },
        // A force, a coordinate or one target's distance: nothing used here.
        Condition::Compare { .. }
        | Condition::Force { .. }
        | Condition::Position { .. }
        | Condition::DistanceTo { .. } => Known::default(),
        Condition::And(a, b) => {
            let (a, b) = (known(a, phase, depth + 1), known(b, phase, depth + 1));
            let widest = |r: &EndRegion| r.0.iter().map(|b| b.radius).fold(0.0, f64::max);
            Known {
                // Both hold: either region is sound; keep the tighter.
                region: match (a.region, b.region) {
                    (Some(x), Some(y)) => Some(if widest(&x) <= widest(&y) { x } else { y }),
                    (x, y) => x.or(y),
                },
                speed: match (a.speed, b.speed) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    (x, y) => x.or(y),
                },
            }
        }
        Condition::Or(a, b) => {
            let (a, b) = (known(a, phase, depth + 1), known(b, phase, depth + 1));
            Known {
                // One of them holds: the union, known only where both are.
                region: match (a.region, b.region) {
                    (Some(mut x), Some(y)) => {
                        x.0.extend(y.0);
                        Some((x.0, format!("{} or {}", x.1, y.1)))
                    }
                    _ => None,
                },
                speed: match (a.speed, b.speed) {
                    (Some(x), Some(y)) => Some(x.max(y)),
                    _ => None,
                },
            }
        }
    }
}

/// What the energy bounds of a phase read besides its fields.
struct Context<'a> {
    region: &'a Region,
    corners: Vec<Vec<f64>>,
    info: &'a RobotInfo,
    /// Whether the arm is redundant: its joint-space fields then act through
    /// the dynamically consistent null-space projector and change no
    /// end-point acceleration (`Controller::stage_impedance`), so the
    /// end-point's energy ½ vᵀMv + U_task decreases by itself and the joint
    /// fields' energy is not part of it.
    redundant: bool,
    /// The bounds of |F| of the user fields, shared by every bound.
    forces: &'a ForceBounds,
    /// The control period, s: the dissipation bound holds for the sampled loop
    /// only where one period's velocity update contracts ([`dissipation_bound`]).
    dt: f64,
    /// The longest the phase lasts, s: a field that reads `t` puts in at most its
    /// power bound times this (issue 13 §7).
    time: f64,
}

impl Context<'_> {
    /// Whether a field is one the end-point's energy leaves out.
    fn outside(&self, field: &Field) -> bool {
        self.redundant && matches!(field, Field::Posture { .. } | Field::Barrier { .. })
    }

    /// The most energy a field that reads `t` puts in over the phase, J: its power
    /// bound (`sources::time_power`) times the phase's duration; zero for every
    /// other field.
    fn injected(&self, field: &Field) -> f64 {
        if !super::sources::reads_time(field) {
            return 0.0;
        }
        let power = super::sources::time_power(field, self.region);
        if power == 0.0 { 0.0 } else { power * self.time }
    }
}

/// The most a valley's potential can be at distance `d` (m) from its target,
/// J: ½ λmax d², through the knee of a bounded valley (the runtime's
/// `Valley`: h(U) = 2 √(U₀ U) − U₀ beyond U₀ = b²/2λmax, which is b d − b²/2k
/// for an isotropic one).
fn valley_energy(k_max: f64, bound: Option<f64>, d: f64) -> f64 {
    bounded(k_max, bound, 0.5 * k_max * d * d)
}

/// `u` (J) through a valley's bound: the runtime's h(U) with the knee
/// U₀ = b²/2λmax, or `u` itself for an unbounded valley.
fn bounded(k_max: f64, bound: Option<f64>, u: f64) -> f64 {
    match bound {
        Some(b) if k_max > 0.0 => bounded_energy(b * b / (2.0 * k_max), u),
        _ => u,
    }
}

/// The least a valley's potential can be at distance `d` (m) from its target,
/// J: h(½ λmin d²), since ½ eᵀKe ≥ ½ λmin |e|² and h increases.
fn valley_floor(k_min: f64, k_max: f64, bound: Option<f64>, d: f64) -> f64 {
    if k_min <= 0.0 {
        return 0.0;
    }
    bounded(k_max, bound, 0.5 * k_min * d * d)
}

/// The farthest from its target a valley's potential lets the end-point be
/// with at most `energy` J, m: the inverse of [`valley_floor`].
fn valley_reach(k_min: f64, k_max: f64, bound: Option<f64>, energy: f64) -> f64 {
    if k_min <= 0.0 {
        return f64::INFINITY;
    }
    let u = match bound {
        Some(b) if k_max > 0.0 => unbounded_energy(b * b / (2.0 * k_max), energy),
        _ => energy,
    };
    (2.0 * u / k_min).sqrt()
}

/// The end-point state at a point, at rest, for the runtime's fields.
fn state_at(point: &[f64]) -> FieldState<'static> {
    let mut x = Vector3::zeros();
    for (i, c) in point.iter().take(3).enumerate() {
        x[i] = *c;
    }
    FieldState {
        phase_time: 0.0,
        x,
        v: Vector3::zeros(),
        invaders: &[],
    }
}

/// The most a field's potential, less its least value over the workspace,
/// can be anywhere in the workspace, J: valleys over the workspace (or up to
/// their force bound), hills their height, user potentials their range over
/// the workspace, joint-space fields their range over the joints, bias forces
/// and force fields the work they can do across the workspace.
fn released_anywhere(field: &Field, ctx: &Context<'_>) -> f64 {
    let (region, info) = (ctx.region, ctx.info);
    match field {
        _ if ctx.outside(field) => 0.0,
        Field::Valley {
            target,
            stiffness,
            bound,
            ..
        } => {
            let targets = target_points(target);
            match bound {
                None => {
                    let k = matrix(stiffness);
                    let mut worst: f64 = 0.0;
                    for t in &targets {
                        for c in &ctx.corners {
                            let e = nalgebra::DVector::from_iterator(
                                c.len(),
                                c.iter().zip(t).map(|(a, b)| a - b),
                            );
                            worst = worst.max(0.5 * (e.transpose() * &k * &e)[(0, 0)]);
                        }
                    }
                    worst
                }
                Some(_) => {
                    let d = targets
                        .iter()
                        .flat_map(|t| ctx.corners.iter().map(move |c| distance(c, t)))
                        .fold(0.0, f64::max);
                    valley_energy(largest_eigenvalue(stiffness), *bound, d)
                }
            }
        }
        Field::Hill { height, .. } => *height,
        // Over every time of the phase, plus what the time variation puts in.
        Field::Potential { potential, .. } => {
            potential_range(potential, region) + ctx.injected(field)
        }
        Field::ForceField { force } => {
            field_energy_range(force, region, ctx.forces) + ctx.injected(field)
        }
        Field::Bias { force } => norm(force) * region.diagonal(),
        Field::Posture { q, stiffness, .. } => q
            .iter()
            .enumerate()
            .map(|(i, q0)| {
                let (lo, hi) = info.ranges.get(i).copied().flatten().unwrap_or(
                    if info.prismatic.get(i) == Some(&true) {
                        (0.0, info.reach.1)
                    } else {
                        (q0 - std::f64::consts::PI, q0 + std::f64::consts::PI)
                    },
                );
                let dq = (q0 - lo).abs().max((hi - q0).abs());
                0.5 * stiffness.get(i).copied().unwrap_or(0.0) * dq * dq
            })
            .sum(),
        Field::Barrier { joints, height, .. } => height * joints.len() as f64,
        // The spin's storage, not the linear motion's (see [`angular_bound`]).
        Field::Orientation { .. } => 0.0,
        // Dissipative; a bias torque acts on the spin only (see [`angular_bound`]).
        Field::Damper { .. }
        | Field::NonlinearDamper { .. }
        | Field::RotationalDamper { .. }
        | Field::BiasTorque { .. } => 0.0,
    }
}

/// The most a field's potential, less its least value over the workspace,
/// can be at a point of one of `balls`, J: a fixed valley's at the farthest
/// point of a ball from its target; a fixed hill's at the point nearest its
/// shape (the distance to a convex shape or a half-space changes no faster
/// than the point moves); a user potential's largest value over the box
/// around a ball (interval branch and bound); any other field's as anywhere.
fn released_in(field: &Field, ctx: &Context<'_>, balls: &[Ball]) -> f64 {
    let anywhere = released_anywhere(field, ctx);
    let most = match field {
        _ if ctx.outside(field) => 0.0,
        Field::Valley {
            target: Target::Fixed(t),
            stiffness,
            bound,
            ..
        } => {
            let k = largest_eigenvalue(stiffness);
            balls
                .iter()
                .map(|b| valley_energy(k, *bound, distance(&b.center, t) + b.radius))
                .fold(0.0, f64::max)
        }
        Field::Hill {
            shape,
            radius,
            height,
        } => match Hill::new(shape, *radius, *height, &[]) {
            Ok(hill) => balls
                .iter()
                .map(|b| {
                    let d = hill.distance(&state_at(&b.center)).0;
                    let s = (d - b.radius).max(0.0) / radius;
                    if s < 1.0 {
                        height * (1.0 - s * s).powi(2)
                    } else {
                        0.0
                    }
                })
                .fold(0.0, f64::max),
            Err(_) => anywhere,
        },
        Field::Potential { potential, .. } => {
            let below = potential_extremes(potential, ctx.region).1;
            balls
                .iter()
                .map(|b| {
                    let around = Region {
                        lo: b.center.iter().map(|c| c - b.radius).collect(),
                        hi: b.center.iter().map(|c| c + b.radius).collect(),
                        time: ctx.region.time,
                    };
                    potential_extremes(potential, &around).0 + below
                })
                .fold(0.0, f64::max)
                + ctx.injected(field)
        }
        _ => anywhere,
    };
    if most.is_nan() {
        anywhere
    } else {
        most.min(anywhere)
    }
}

impl Start {
    /// The start's end-point in task coordinates, m, world frame.
    pub(crate) fn end_point(&self, space: usize) -> Vec<f64> {
        self.x.as_slice()[..space].to_vec()
    }

    /// Whether the start's end-point lies in the region (to 1 nm).
    pub(crate) fn inside(&self, region: &Region) -> bool {
        (0..region.lo.len())
            .all(|k| self.x[k] >= region.lo[k] - 1e-9 && self.x[k] <= region.hi[k] + 1e-9)
    }
}

/// One candidate bound: its speed, the energy it rests on, the primitive
/// that contributes most, and its rule for `--explain`.
struct Candidate {
    speed: f64,
    energy: Option<f64>,
    dominant: Option<String>,
    rule: String,
}

/// The primitive that contributes most.
fn dominant(parts: &[(String, f64)]) -> Option<String> {
    parts
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|p| p.0.clone())
}

/// Where an energy bound keeps the end-point, when the condition that ends a
/// phase says nothing of it: within each fixed valley's reach of its target
/// ([`FixedValley::reach`]), the nearest of them said.
fn reachable(lowered: &[Lowered<'_>], budget: f64) -> Option<EndRegion> {
    fixed_valleys(lowered)
        .into_iter()
        .map(|(name, v)| (name, v.reach(budget), v.target))
        .filter(|(_, r, _)| r.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(name, radius, center)| {
            (
                vec![Ball { center, radius }],
                format!(
                    "within {} of `{name}`, where its energy bound keeps it",
                    quantity(radius, "m")
                ),
            )
        })
}

/// The phase's valleys with a fixed target, by name.
fn fixed_valleys(lowered: &[Lowered<'_>]) -> Vec<(String, FixedValley)> {
    lowered
        .iter()
        .filter_map(|l| match &l.primitive.field {
            Field::Valley {
                target: Target::Fixed(t),
                stiffness,
                bound,
                ..
            } => {
                let e = super::definiteness::eigen(stiffness);
                Some((
                    l.primitive.name.clone(),
                    FixedValley {
                        target: t.clone(),
                        k_min: e.first().map_or(0.0, |p| p.0),
                        k_max: e.last().map_or(0.0, |p| p.0),
                        bound: *bound,
                    },
                ))
            }
            _ => None,
        })
        .collect()
}

/// The bound of one phase, and what it tells the next.
///
/// ½ m_min v² cannot exceed ½ vᵀMv, and in a phase with no active source
/// ½ vᵀMv + Σ Ũ never increases (Ũ each field's potential less its least
/// value, so every Ũ ≥ 0): the speed is bounded by the energy at the phase's
/// start. That energy is bounded by how the phase begins:
///
/// * at rest anywhere in the workspace: what every field can release there
///   ([`released_anywhere`]);
/// * from the world's declared start X₀: the start's kinetic energy plus
///   U(X₀) − min U, each valley, hill and joint field its potential at the
///   start (their minimum is zero), a user potential its value there less a
///   rigorous lower bound of its minimum, a force field or bias force its
///   largest force times the farthest the end-point can get from X₀;
/// * where the phase before ended, in the state it ended in: either that
///   phase's own energy bound B plus what the fields this phase adds can
///   release where it ended (the fields it drops only release energy, their
///   Ũ ≥ 0), or ½ m_max v₁² with v₁ its speed bound plus what every field of
///   this phase can release there ([`released_in`]; anywhere in the
///   workspace when the condition that ended it says nothing of where).
///
/// When every direction is damped, in a task with no orientation, also |v| ≤
/// √(m_max/m_min) max(|v₀|, F/λ) ([`dissipation_bound`], with F over the positions
/// the energy lets the end-point reach); a task with orientation couples the
/// linear motion and the spin ([`Coupling`]), whose wrench F does not count, so
/// only the whole energy bounds it. The smallest bound is the phase's, and its rule says
/// which held and for which start. With world noise every bound is for the
/// fields alone: white noise has no bound, and its force is not counted.
///
/// The controller samples: along a stiff direction with no damping the held
/// spring gains energy every period, so there every energy above is multiplied
/// by the growth [`sampling`] proves over the phase's duration, and a phase
/// with no duration has no bound (W0541); where the phase couples the linear
/// motion and the spin, by the larger of the two motions' growths.
#[allow(clippy::too_many_arguments)]
pub(crate) fn speed_bound(
    phase: &Phase,
    lowered: &[Lowered<'_>],
    region: &Region,
    info: &RobotInfo,
    endpoint: &Endpoint,
    entry: Entry<'_>,
    redundant: bool,
    noisy: bool,
    forces: &ForceBounds,
    dt: f64,
    guarded: bool,
) -> (SpeedBound, Exits) {
    let ctx = Context {
        region,
        corners: region.corners(),
        info,
        redundant,
        forces,
        dt,
        time: phase.duration.unwrap_or(region.time),
    };
    let n = region.lo.len();
    let coupling = Coupling::of(phase, endpoint, redundant, guarded);
    // The spin's storage at the phase's start, which a coupled phase adds to the
    // linear motion's.
    let inertia = endpoint
        .inertia
        .map(|i| super::orientation::SpinInertia::of(i, n));
    let spin = inertia.map(|inertia| spin_entry(lowered, inertia, &entry));
    let spin_energy = spin.as_ref().and_then(SpinEntry::least);
    // A moving target, a hill carried by an invader and a damper with a
    // moving reference keep injecting energy: the energy bound does not hold
    // for them.
    let unbounded = lowered.iter().find(|l| match &l.primitive.field {
        Field::Valley { target, .. } => matches!(target, Target::Moving(_)),
        Field::Hill { shape, .. } => matches!(
            shape,
            Shape::Point {
                center: Anchor::Invader(_)
            } | Shape::Sphere {
                center: Anchor::Invader(_),
                ..
            }
        ),
        Field::Damper { reference, .. } => norm(reference) > 0.0,
        // A bias torque's work τ_b · ∫ ω dt grows with the angle turned, which no
        // workspace bounds (see `sources::bias_torque`): it leaves the spin without an
        // energy bound, and the linear motion too where the phase couples the two.
        Field::BiasTorque { .. } => coupling.coupled(),
        // A turning orientation target likewise (see `sources::turning_target`).
        Field::Orientation {
            schedule: Some(_), ..
        } => coupling.coupled(),
        _ => false,
    });
    // The controller's sampling: a stiff direction with no damping gains energy
    // every period, which the continuous argument below does not count; the
    // spin's likewise, and where the phase couples the two the whole storage
    // grows by the larger.
    let spin_sampling = inertia.map(|i| sampling(phase, &SampledLoop::angular(lowered, i, n), dt));
    let linear_sampling = sampling(phase, &SampledLoop::linear(lowered, endpoint, n), dt);
    let sampling = match (&spin_sampling, coupling.coupled()) {
        (Some(spin), true) => linear_sampling.worse(spin.clone()),
        _ => linear_sampling,
    };
    let m_min = endpoint.mass.iter().copied().fold(f64::INFINITY, f64::min);
    let m_max = endpoint.mass.iter().copied().fold(0.0, f64::max);
    let anywhere: Vec<(String, f64)> = lowered
        .iter()
        .map(|l| {
            (
                l.primitive.name.clone(),
                released_anywhere(&l.primitive.field, &ctx),
            )
        })
        .filter(|p| p.1 > 0.0)
        .collect();
    let total: f64 = anywhere.iter().map(|p| p.1).sum();
    // Where the phase couples the linear motion and the spin, the energy of both
    // falls only as a whole: each linear candidate adds the spin's.
    let sampled_holds = !matches!(sampling, Sampling::Unbounded { .. });
    let (shared, energy_holds) = match (coupling.coupled(), spin_energy) {
        (false, _) => (0.0, unbounded.is_none() && m_min > 0.0 && sampled_holds),
        (true, Some(e)) => (e, unbounded.is_none() && m_min > 0.0 && sampled_holds),
        (true, None) => (0.0, false),
    };
    let speed_of = |e: f64| (2.0 * e / m_min).sqrt();
    let mut candidates: Vec<Candidate> = Vec::new();
    let push_energy =
        |candidates: &mut Vec<Candidate>, e: f64, parts: &[(String, f64)], rule: String| {
            let rule = if coupling.coupled() {
                format!(
                    "{rule}, with {} the spin can hold at the start ({})",
                    quantity(shared, "J"),
                    coupling.why()
                )
            } else {
                rule
            };
            // The sampled spring's growth multiplies the energy at the start.
            let (e, rule) = match &sampling {
                Sampling::Grows { factor, rule: why } => (
                    (e + shared) * factor,
                    format!(
                        "{rule}, times G = {} = {} at most: {why}",
                        crate::number::number(*factor),
                        quantity((e + shared) * factor, "J")
                    ),
                ),
                _ => (e + shared, rule),
            };
            if energy_holds && e.is_finite() {
                candidates.push(Candidate {
                    speed: speed_of(e),
                    energy: Some(e),
                    dominant: dominant(parts),
                    rule,
                });
            }
        };
    // The speed the phase begins with, at most (m/s), and for whom the bound holds.
    let (v0, whom): (Option<f64>, String) = match &entry {
        Entry::Rest => {
            push_energy(
                &mut candidates,
                total,
                &anywhere,
                format!(
                    "energy, for any start at rest in the workspace: 1/2 m v^2 <= {} released by the fields (m = {})",
                    quantity(total, "J"),
                    quantity(m_min, "kg")
                ),
            );
            (
                Some(0.0),
                "for any start at rest in the workspace".to_string(),
            )
        }
        Entry::Declared(s) => {
            // The start's kinetic energy, ½ V₀ᵀ M V₀ ≤ ½ m_max |V₀|², and |V₀|.
            let v0 = s.v.rows(0, n).norm();
            let kinetic = 0.5 * m_max * v0 * v0;
            let x0: Vec<f64> = s.x.as_slice()[..n]
                .iter()
                .map(|c| if c.abs() < 1e-12 { 0.0 } else { *c })
                .collect();
            let whom = format!(
                "for the declared start x0 = {}{}",
                vector(&x0, "m"),
                if v0 > 0.0 {
                    format!(" with |v0| = {}", quantity(v0, "m/s"))
                } else {
                    " at rest".to_string()
                }
            );
            if v0 > 0.0 {
                push_energy(
                    &mut candidates,
                    total + kinetic,
                    &anywhere,
                    format!(
                        "energy, for any start in the workspace at the declared start's speed |v0| = {}: 1/2 m v^2 <= {} released by the fields + {} at the start (m = {})",
                        quantity(v0, "m/s"),
                        quantity(total, "J"),
                        quantity(kinetic, "J"),
                        quantity(m_min, "kg")
                    ),
                );
            } else {
                push_energy(
                    &mut candidates,
                    total,
                    &anywhere,
                    format!(
                        "energy, for any start at rest in the workspace: 1/2 m v^2 <= {} released by the fields (m = {})",
                        quantity(total, "J"),
                        quantity(m_min, "kg")
                    ),
                );
            }
            if let Some(from_start) = start_energy(phase, region, s, &ctx) {
                let released: f64 = from_start.iter().map(|p| p.1).sum();
                let e = released + kinetic;
                push_energy(
                    &mut candidates,
                    e,
                    &from_start,
                    format!(
                        "energy, {whom}: 1/2 m v^2 <= U(x0) - min U{} = {} (m = {})",
                        if v0 > 0.0 { " + 1/2 m_max |v0|^2" } else { "" },
                        quantity(e, "J"),
                        quantity(m_min, "kg")
                    ),
                );
            }
            (Some(v0), whom)
        }
        Entry::After(exit) => {
            let balls = exit.region.as_ref().map(|r| r.0.as_slice());
            let released = |field: &Field| match balls {
                Some(b) => released_in(field, &ctx, b),
                None => released_anywhere(field, &ctx),
            };
            let whom = format!(
                "for a start where phase {} ends ({}, {})",
                exit.named(),
                exit.region
                    .as_ref()
                    .map_or("anywhere in the workspace", |r| r.1.as_str()),
                exit.speed.map_or_else(
                    || "at any speed".to_string(),
                    |v| format!("at most {}", quantity(v, "m/s"))
                )
            );
            let there: Vec<(String, f64)> = lowered
                .iter()
                .map(|l| (l.primitive.name.clone(), released(&l.primitive.field)))
                .filter(|p| p.1 > 0.0)
                .collect();
            // The energy the phase before can end with, plus what the fields
            // this phase adds can release where it ended.
            if let Some(before) = exit.energy {
                let added: Vec<(String, f64)> = lowered
                    .iter()
                    // A field that reads `t` starts over with the phase (t is the
                    // time in the phase): its potential may jump, so it counts as
                    // added.
                    .filter(|l| {
                        !exit.primitives.contains(l.primitive)
                            || super::sources::reads_time(&l.primitive.field)
                    })
                    .map(|l| (l.primitive.name.clone(), released(&l.primitive.field)))
                    .filter(|p| p.1 > 0.0)
                    .collect();
                let e = before + added.iter().map(|p| p.1).sum::<f64>();
                push_energy(
                    &mut candidates,
                    e,
                    if added.is_empty() { &there } else { &added },
                    format!(
                        "energy, {whom}: 1/2 m v^2 <= {} that phase {} can end with + {} released there by the fields this phase adds = {} (m = {})",
                        quantity(before, "J"),
                        exit.named(),
                        quantity(e - before, "J"),
                        quantity(e, "J"),
                        quantity(m_min, "kg")
                    ),
                );
            }
            // Its kinetic energy, plus what every field can release there.
            if let Some(v) = exit.speed {
                let kinetic = 0.5 * m_max * v * v;
                let e = kinetic + there.iter().map(|p| p.1).sum::<f64>();
                push_energy(
                    &mut candidates,
                    e,
                    &there,
                    format!(
                        "energy, {whom}: 1/2 m v^2 <= 1/2 m_max |v0|^2 + max U there = {} + {} = {} (m = {})",
                        quantity(kinetic, "J"),
                        quantity(e - kinetic, "J"),
                        quantity(e, "J"),
                        quantity(m_min, "kg")
                    ),
                );
            }
            (exit.speed, whom)
        }
    };
    // The phase's energy bound: the least of the energy candidates.
    let budget = candidates
        .iter()
        .filter_map(|c| c.energy)
        .fold(None, |a: Option<f64>, e| Some(a.map_or(e, |a| a.min(e))));
    // Where the phase couples the two, the spin's wrench is not counted in F: only
    // the whole energy bounds the speed.
    if !coupling.coupled()
        && let Some(v0) = v0
        && let Some(d) = dissipation_bound(lowered, &ctx, m_min, m_max, v0, budget)
    {
        let stored = if d.stores.is_empty() {
            String::new()
        } else {
            format!(
                " + H, H = {} the most the hills {} can store where the end-point can go (counted as energy, not force)",
                quantity(d.stored, "J"),
                d.stores
                    .iter()
                    .map(|h| format!("`{h}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        // Where the speed the phase begins with decides the bound, what
        // contributes most to it is what contributed most to the phase
        // before's.
        let most = match &entry {
            Entry::After(exit) if d.entry_decides => exit.dominant.clone(),
            _ => Some(d.dominant),
        };
        let where_ = if d.restricted {
            "where the energy bound lets the end-point go"
        } else {
            "over the workspace"
        };
        let rule = match d.sampled {
            Some(rho) => format!(
                "dissipation of the sampled loop, {whom}: dt lambda_max > m_min, so one period of dt = {} multiplies |v|_M by at most rho = {} and adds dt F/sqrt(m_min): |v| <= max(sqrt(m_max/m_min) |v0|, dt F/(m_min (1 - rho))) gives {} with F = {} the largest conservative, bias and reference-damping force {where_} and lambda = {} the smallest damping eigenvalue",
                quantity(ctx.dt, "s"),
                crate::number::number(rho),
                quantity(d.speed, "m/s"),
                quantity(d.force, "N"),
                quantity(d.lambda, "N*s/m")
            ),
            None => {
                format!(
                    "dissipation, {whom}: 1/2 m_min |v|^2 <= 1/2 m_max max(|v0|, F/lambda)^2{} gives {} with F = {} \
                 the largest conservative, bias and reference-damping force {} and lambda = {} \
                 the smallest damping eigenvalue (d/dt 1/2 m|v|^2 <= |v| F - lambda |v|^2)",
                    if d.stores.is_empty() { "" } else { " + H" },
                    quantity(d.speed, "m/s"),
                    quantity(d.force, "N"),
                    where_,
                    quantity(d.lambda, "N*s/m")
                ) + &stored
            }
        };
        candidates.push(Candidate {
            speed: d.speed,
            energy: budget,
            dominant: most,
            rule,
        });
    }
    let noise = if noisy {
        "; the world's white noise is not counted (it has no bound)"
    } else {
        ""
    };
    let known = known_by_condition(phase);
    let best = candidates
        .into_iter()
        .filter(|c| c.speed.is_finite())
        .min_by(|a, b| a.speed.total_cmp(&b.speed));
    let blame = unbounded
        .map(|u| Blame {
            source: u.primitive.name.clone(),
            phase: phase.name.clone(),
            sampled: None,
        })
        .or(match &sampling {
            Sampling::Unbounded { source, why } => Some(Blame {
                source: source.clone(),
                phase: phase.name.clone(),
                sampled: Some(why.clone()),
            }),
            _ => None,
        })
        .or(match &entry {
            Entry::After(exit) => exit.blame.clone(),
            _ => None,
        });
    let (angular, angular_exit) = match (inertia, spin) {
        (Some(inertia), Some(spin)) => {
            let spin_sampling = spin_sampling.unwrap_or(Sampling::Kept);
            let (a, e) = angular_bound(
                lowered,
                &ctx,
                inertia,
                &spin,
                &coupling,
                budget,
                noise,
                &spin_sampling,
                &phase.name,
            );
            (Some(a), Some(e))
        }
        _ => (None, None),
    };
    // The phase ends by its duration anywhere its energy lets the end-point go,
    // at its speed bound; by its condition also where and as slowly as the
    // condition says.
    let by_duration = Exit {
        phases: vec![phase.name.clone()],
        primitives: phase.primitives.clone(),
        angular: angular_exit,
        speed: best.as_ref().map(|c| c.speed),
        energy: budget,
        region: budget.and_then(|b| reachable(lowered, b)),
        blame: if best.is_some() { None } else { blame.clone() },
        dominant: best.as_ref().and_then(|c| c.dominant.clone()),
    };
    let by_condition = Exit {
        speed: match (by_duration.speed, known.speed) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        },
        region: known.region.or_else(|| by_duration.region.clone()),
        ..by_duration.clone()
    };
    let exit = Exits {
        by_condition,
        by_duration,
    };
    let bound = match best {
        Some(c) => SpeedBound {
            phase: phase.name.clone(),
            speed: Some(c.speed),
            energy: c.energy,
            dominant: c.dominant,
            rule: format!("{}{noise}", c.rule),
            angular,
        },
        None => SpeedBound {
            phase: phase.name.clone(),
            speed: None,
            energy: None,
            rule: match (&blame, unbounded) {
                (Some(b), Some(_)) => format!(
                    "`{}` is an active source that keeps injecting energy",
                    b.source
                ),
                (
                    Some(Blame {
                        phase: at,
                        sampled: Some(why),
                        ..
                    }),
                    None,
                ) if *at == phase.name => why.clone(),
                (
                    Some(Blame {
                        source,
                        phase: at,
                        sampled: Some(_),
                    }),
                    None,
                ) => format!(
                    "`{source}`, sampled with no damping in phase `{at}` before, leaves the speed this phase begins with unbounded",
                ),
                (Some(b), None) => format!(
                    "`{}`, an active source in phase `{}` before, leaves the speed this phase begins with unbounded",
                    b.source, b.phase
                ),
                (None, _) => "the energy the fields can release has no finite bound".to_string(),
            },
            dominant: blame.map(|b| b.source).or(dominant(&anywhere)),
            angular,
        },
    };
    (bound, exit)
}

/// What the controller's sampling does to a phase's energy bound.
#[derive(Clone)]
enum Sampling {
    /// Nothing the continuous argument misses: no stiff direction is without
    /// damping (where one is damped too little for the hold, E0570 refuses it).
    Kept,
    /// The energy at the phase's start grows by at most `factor` over the
    /// phase; `rule` says how, for `--explain`.
    Grows { factor: f64, rule: String },
    /// The energy has no bound: `source` is the valley that contributes most
    /// stiffness along the direction, `why` says why in words.
    Unbounded { source: String, why: String },
}

impl Sampling {
    /// The growth of a storage that holds both `self`'s energy and `other`'s (a
    /// phase that couples the linear motion and the spin, [`Coupling`]): their
    /// modes are each other's too (M, the summed stiffness and the summed damping
    /// are block diagonal in (v, ω)), so the larger growth, and no bound where
    /// either has none.
    fn worse(self, other: Sampling) -> Sampling {
        let factor = |s: &Sampling| match s {
            Sampling::Kept => 1.0,
            Sampling::Grows { factor, .. } => *factor,
            Sampling::Unbounded { .. } => f64::INFINITY,
        };
        if factor(&self) >= factor(&other) {
            self
        } else {
            other
        }
    }
}

/// The linear part of one motion's sampled loop in a phase, as [`sampling`]
/// reads it: the end-point's position (N/m, N·s/m, kg) or its spin (N·m/rad,
/// N·m·s/rad, kg·m², world axes).
struct SampledLoop {
    motion: Motion,
    /// The summed stiffness and damping.
    k: Matrix,
    d: Matrix,
    /// The commanded mass or inertia per axis.
    mass: Vec<f64>,
    /// Each valley's stiffness, by name: the one with the most along a direction
    /// is blamed for it.
    valleys: Vec<(String, Matrix)>,
    /// Whether the phase has a damping the sums do not count.
    nonlinear: bool,
}

impl SampledLoop {
    /// The position's loop: the valleys' linear stiffness and the linear damping
    /// (`sampled::linear_gains`) on the commanded mass M.
    fn linear(lowered: &[Lowered<'_>], endpoint: &Endpoint, n: usize) -> Self {
        let (k, d, nonlinear) = super::sampled::linear_gains(lowered, n);
        let valleys = lowered
            .iter()
            .filter_map(|l| match &l.primitive.field {
                Field::Valley { stiffness, .. } => {
                    Some((l.primitive.name.clone(), stiffness.clone()))
                }
                _ => None,
            })
            .collect();
        Self {
            motion: Motion::Linear,
            k,
            d,
            mass: endpoint.mass.clone(),
            valleys,
            nonlinear,
        }
    }

    /// The spin's loop: the orientation valleys' stiffness `Σ R₀ K R₀ᵀ` (their
    /// potential 2 εᵀ K ε is ½ θᵀ K θ to second order about each target) and the
    /// rotational damping `Σ R₀ D R₀ᵀ + D_dampers`, in world axes, on the
    /// commanded inertia I about each axis the task turns. The closed loop
    /// `I ω̇ = τ` (eq. 4 with M = diag(m, m, m, I, I, I)) holds each torque over a
    /// period as the position's holds each force, so the recursion of
    /// `sampled::energy_growth` is the same with I for m.
    fn angular(
        lowered: &[Lowered<'_>],
        inertia: super::orientation::SpinInertia,
        space: usize,
    ) -> Self {
        use super::orientation::{valley_world_stiffness, world_damping, world_stiffness};
        Self {
            motion: Motion::Angular,
            k: world_stiffness(lowered, space),
            d: world_damping(lowered, space),
            mass: inertia.per_axis(space),
            valleys: lowered
                .iter()
                .filter_map(|l| Some((l.primitive.name.clone(), valley_world_stiffness(l, space)?)))
                .collect(),
            nonlinear: false,
        }
    }

    /// The valley with the most stiffness along `direction`.
    fn along(&self, direction: &[f64]) -> String {
        let n = direction.len();
        self.valleys
            .iter()
            .map(|(name, stiffness)| {
                let s: f64 = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| {
                                direction[i]
                                    * stiffness
                                        .get(i)
                                        .and_then(|r| r.get(j))
                                        .copied()
                                        .unwrap_or(0.0)
                                    * direction[j]
                            })
                            .sum::<f64>()
                    })
                    .sum();
                (name, s)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|p| p.0.clone())
            .unwrap_or_default()
    }

    /// "along (1, 0)" for the position, "about z" or "about (0, 0, 1)" for the
    /// spin.
    fn direction(&self, direction: &[f64]) -> String {
        match self.motion {
            Motion::Linear => format!("along {}", vector(direction, "")),
            Motion::Angular if direction.len() == 1 => "about z".to_string(),
            Motion::Angular => format!("about {}", vector(direction, "")),
        }
    }
}

/// The sampled spring's gain of a phase (`sampled::energy_growth`), for its
/// position or its spin (`SampledLoop`: one argument for both).
///
/// Along a stiff direction with no damping the held spring gains energy every
/// period, and the energy ½ vᵀMv + Σ Ũ that the continuous argument of
/// [`speed_bound`] holds constant grows instead (½ I |ω|² + Σ Ũ_r of
/// [`angular_bound`] likewise): by at most κ·Dⁿ after n
/// periods along each such mode, the closed form derived at
/// `sampled::energy_growth`. Those modes move by themselves (their span is
/// invariant under the summed stiffness and damping), so the energy splits into
/// theirs and the rest's, and with G the largest κ·Dᴺ over them the whole
/// energy over the phase is at most max(G, 1) times its start. N is the periods
/// the phase can last: the supervisor ends a phase of duration T at the first
/// tick with t + dt/2 ≥ T (`imp_runtime::sim`), after at most ⌈T/dt⌉ periods;
/// N = ⌈T/dt⌉ + 1 leaves one to spare. A phase with no duration can last as
/// long as the run, which `imp run --duration` chooses: its energy has no bound.
/// Covered as `sampled`'s checks: the valleys' linear stiffness and the linear
/// damping; a phase with a nonlinear damper is left to the continuous argument
/// (its damping is not counted, and W0501 settles whether it damps).
fn sampling(phase: &Phase, sampled: &SampledLoop, dt: f64) -> Sampling {
    use super::sampled::{Growth, energy_growth};
    if sampled.nonlinear {
        return Sampling::Kept;
    }
    let (m, k_unit, m_unit, damping) = match sampled.motion {
        Motion::Linear => ("m", "N/m", "kg", "damping"),
        Motion::Angular => ("I", "N*m/rad", "kg*m^2", "rotational damping"),
    };
    let modes = match energy_growth(&sampled.k, &sampled.d, &sampled.mass, dt) {
        Growth::None => return Sampling::Kept,
        Growth::Coupled(direction) => {
            return Sampling::Unbounded {
                source: sampled.along(&direction),
                why: format!(
                    "no {damping} {}, which the stiffness couples to damped directions: the sampled loop's energy {} has no closed form here, so the {} is not bounded",
                    sampled.direction(&direction),
                    match sampled.motion {
                        Motion::Linear => "along it",
                        Motion::Angular => "about it",
                    },
                    speed_word(sampled.motion)
                ),
            };
        }
        Growth::Modes(modes) => modes,
    };
    // The mode that gains most per period names the phase's growth.
    let Some(worst) = modes
        .iter()
        .reduce(|a, b| if b.theta > a.theta { b } else { a })
    else {
        return Sampling::Kept;
    };
    let held = format!(
        "`{}` is sampled with no {damping} {}: the held spring gains energy every period, by D = 1 + k dt^2/2{m} = 1 + {} (k = {}, {m} = {}, dt = {})",
        sampled.along(&worst.direction),
        sampled.direction(&worst.direction),
        crate::number::number(worst.per_period() - 1.0),
        quantity(worst.stiffness, k_unit),
        quantity(worst.mass, m_unit),
        quantity(dt, "s")
    );
    let speed = speed_word(sampled.motion);
    let unbounded = |why: String| Sampling::Unbounded {
        source: sampled.along(&worst.direction),
        why,
    };
    let Some(duration) = phase.duration else {
        return unbounded(format!(
            "{held}, and the phase has no duration to end it, so its energy and {speed} have no bound"
        ));
    };
    let periods = (duration / dt).ceil() + 1.0;
    let factor = modes
        .iter()
        .map(|g| g.over(periods))
        .try_fold(1.0f64, |a, g| g.map(|g| a.max(g)));
    match factor {
        Some(factor) => Sampling::Grows {
            factor,
            rule: format!(
                "{held}, which compounds over the phase's N = {} periods to kappa D^N, kappa = (1 + w dt/4)/(1 - w dt/4) = {}",
                crate::number::number(periods),
                crate::number::number(worst.spread().unwrap_or(f64::INFINITY))
            ),
        },
        None if worst.spread().is_none() => unbounded(format!(
            "{held}, and with w dt = {} >= 4 the sampled loop has real eigenvalues: its growth has no closed form here, so the {speed} is not bounded",
            crate::number::number(worst.theta)
        )),
        None => unbounded(format!(
            "{held}, which over the phase's {} periods passes any finite number, so the {speed} is not bounded",
            crate::number::number(periods)
        )),
    }
}

/// "speed" or "angular speed".
fn speed_word(motion: Motion) -> &'static str {
    match motion {
        Motion::Linear => "speed",
        Motion::Angular => "angular speed",
    }
}

/// How a phase's linear motion and its spin share their energy (issue 12).
///
/// With an exact model the closed loop would be M V̇ = W with M = diag(m, m, m, I, I,
/// I) (eq. 4; `imp_runtime::controller::pose`), and where the task's linear fields
/// push only the position and its rotational fields only the orientation, each part's
/// storage would fall by itself. The runtime does not command eq. (12) as written, so
/// it does not: near a singular pose (r < 0.1 of the task inertia's blocks) its
/// regularisation (R) adds a share ε of the arm's own inertia, which moves and turns
/// the end-point at once, and its passivity argument (`imp_runtime::controller::
/// singular`) keeps only the whole ½ VᵀMV + ½ ε q̇ᵀIq̇ + Σ U from rising; and at any
/// pose the torque held over each period leaks spin into position (a 5° turn on the
/// 1:2:3 arm moved the end-point at 3.7 mm/s against a split bound of 0.34 mm/s, a leak
/// that halves with dt). ½ VᵀMV is at most that whole storage, so only the whole
/// energy (the linear storage's and the spin's, with the larger sampled growth of the
/// two) bounds either speed: every phase of a task with orientation is
/// [`Coupling::Shared`], and neither motion has a dissipation bound of its own (each
/// would assume the other's wrench is zero). Further reasons that only name the
/// coupling more precisely: the joint-space fields of a square arm (the wrench J_d⁻ᵀ
/// τ_joint) and guards (hills pushing on points of the links through their own
/// Jacobians). A task with no orientation ([`Coupling::Position`]) keeps its linear
/// bound, dissipation bound included; whether the regularisation's share of the arm's
/// inertia breaks that one too is not yet settled (docs/language.md).
pub(crate) enum Coupling {
    /// The task has no orientation: the spin is not controlled and has no bound.
    Position,
    /// Only the whole storage falls, for this reason.
    Shared(&'static str),
}

impl Coupling {
    /// The coupling of `phase` on an arm that is `redundant` or not, with guards on
    /// its links or not.
    fn of(phase: &Phase, endpoint: &Endpoint, redundant: bool, guarded: bool) -> Self {
        let has = |test: fn(&Field) -> bool| phase.primitives.iter().any(|p| test(&p.field));
        if endpoint.inertia.is_none() {
            Coupling::Position
        } else if guarded && has(|f| matches!(f, Field::Hill { .. })) {
            Coupling::Shared(
                "the hills push on the guards of the arm's links, which turns and moves the end-point at once",
            )
        } else if !redundant && has(|f| matches!(f, Field::Posture { .. } | Field::Barrier { .. }))
        {
            Coupling::Shared(
                "the joint-space fields of a square arm push on the pose with one wrench",
            )
        } else {
            Coupling::Shared(
                "the runtime's regularisation near a singular pose and the torque held over each period move and turn the end-point at once",
            )
        }
    }

    fn coupled(&self) -> bool {
        matches!(self, Coupling::Shared(_))
    }

    fn why(&self) -> &'static str {
        match self {
            Coupling::Shared(why) => why,
            _ => "",
        }
    }
}

/// One bound of the spin's energy as a phase begins: J, what each primitive gives, the
/// rule.
type SpinCandidate = (f64, Vec<(String, f64)>, String);

/// What the spin's storage ½ I |ω|² + Σ Ũ_r can be as a phase begins: candidates
/// (energy J, what each primitive gives, the rule), like the linear motion's.
struct SpinEntry {
    candidates: Vec<SpinCandidate>,
    /// The most |ω| can be as the phase begins, rad/s (`None`: not bounded).
    omega0: Option<f64>,
    /// For which start, in words.
    whom: String,
    /// A bias torque of the phase: it keeps injecting energy into the spin.
    unbounded: Option<String>,
    /// The phase before, when it left the spin without any bound.
    unbounded_before: Option<String>,
}

impl SpinEntry {
    /// The least energy the spin can begin with, J (`None`: not bounded).
    fn least(&self) -> Option<f64> {
        if self.unbounded.is_some() {
            return None;
        }
        self.candidates
            .iter()
            .map(|c| c.0)
            .filter(|e| e.is_finite())
            .reduce(f64::min)
    }
}

/// The spin's energy as a phase begins (see [`angular_bound`]): at rest anywhere,
/// every orientation valley's 2 λmax(K), the most it can hold; from the declared
/// start, ½ I |ω₀|² plus each valley's potential at the start's orientation (the
/// runtime's own valley); after a phase, that phase's spin energy plus what the
/// valleys this phase adds can hold, or ½ I ω₁² with ω₁ its angular speed bound plus
/// what every valley can hold.
fn spin_entry(
    lowered: &[Lowered<'_>],
    inertia: super::orientation::SpinInertia,
    entry: &Entry<'_>,
) -> SpinEntry {
    let capacity = |l: &Lowered<'_>| match &l.primitive.field {
        Field::Orientation { stiffness, .. } => Some((
            l.primitive.name.clone(),
            super::orientation::energy_range(stiffness),
        )),
        _ => None,
    };
    let anywhere: Vec<(String, f64)> = lowered.iter().filter_map(capacity).collect();
    let total: f64 = anywhere.iter().map(|p| p.1).sum();
    let unbounded = lowered
        .iter()
        .find(|l| {
            matches!(
                l.primitive.field,
                Field::BiasTorque { .. }
                    | Field::Orientation {
                        schedule: Some(_),
                        ..
                    }
            )
        })
        .map(|l| l.primitive.name.clone());
    let i = inertia.text();
    let held = |e: f64| {
        format!(
            "1/2 I |omega|^2 <= {} the orientation valleys can hold anywhere (2 lambda_max(K) each)",
            quantity(e, "J")
        )
    };
    let mut candidates = Vec::new();
    let mut unbounded_before = None;
    let (omega0, whom) = match entry {
        Entry::Rest => {
            let whom = "for any start at rest".to_string();
            candidates.push((
                total,
                anywhere.clone(),
                format!("energy, {whom}: {} (I = {i})", held(total)),
            ));
            (Some(0.0), whom)
        }
        Entry::Declared(s) => {
            let w0 = s.omega.norm();
            let kinetic = 0.5 * inertia.max * w0 * w0;
            let whom = if w0 > 0.0 {
                format!(
                    "for the declared start with |omega0| = {}",
                    quantity(w0, "rad/s")
                )
            } else {
                "for the declared start at rest".to_string()
            };
            let state = imp_runtime::field::RotationState {
                phase_time: 0.0,
                orientation: s.orientation,
                omega: s.omega,
            };
            let at_start: Vec<(String, f64)> = lowered
                .iter()
                .filter_map(|l| match &l.primitive.field {
                    Field::Orientation {
                        target,
                        stiffness,
                        damping,
                        ..
                    } => {
                        let valley = imp_runtime::field::OrientationValley::from_program(
                            target,
                            stiffness,
                            damping.as_deref(),
                        );
                        Some((l.primitive.name.clone(), valley.potential(&state)))
                    }
                    _ => None,
                })
                .collect();
            let there: f64 = at_start.iter().map(|p| p.1).sum();
            let plus = if w0 > 0.0 { " + 1/2 I |omega0|^2" } else { "" };
            candidates.push((
                total + kinetic,
                anywhere.clone(),
                format!("energy, {whom}: {}{plus} (I = {i})", held(total + kinetic)),
            ));
            candidates.push((
                there + kinetic,
                at_start,
                format!(
                    "energy, {whom}: 1/2 I |omega|^2 <= U_r(Q0){plus} = {} (I = {i})",
                    quantity(there + kinetic, "J")
                ),
            ));
            (Some(w0), whom)
        }
        Entry::After(exit) => {
            let before = exit.angular.as_ref();
            let speed = before.and_then(|a| a.speed);
            // What each valley can hold where the phase before left the orientation.
            let near: &[(Vec<f64>, f64)] = before.map_or(&[], |a| a.region.as_slice());
            let there = |l: &Lowered<'_>| match &l.primitive.field {
                Field::Orientation {
                    target, stiffness, ..
                } => Some((
                    l.primitive.name.clone(),
                    super::orientation::held_near(target, stiffness, near),
                )),
                _ => None,
            };
            let everywhere: Vec<(String, f64)> = lowered.iter().filter_map(there).collect();
            let all: f64 = everywhere.iter().map(|p| p.1).sum();
            let where_ = if near.is_empty() {
                "anywhere (2 lambda_max(K) each)".to_string()
            } else {
                format!(
                    "where the energy of phase {} left the orientation",
                    exit.named()
                )
            };
            let whom = format!(
                "for a start where phase {} ends ({})",
                exit.named(),
                speed.map_or_else(
                    || "at any angular speed".to_string(),
                    |w| format!("at most {}", quantity(w, "rad/s"))
                )
            );
            if let Some(e) = before.and_then(|a| a.energy) {
                let added: Vec<(String, f64)> = lowered
                    .iter()
                    // A field that reads `t` starts over with the phase (t is the
                    // time in the phase): its potential may jump, so it counts as
                    // added.
                    .filter(|l| {
                        !exit.primitives.contains(l.primitive)
                            || super::sources::reads_time(&l.primitive.field)
                    })
                    .filter_map(there)
                    .collect();
                let more: f64 = added.iter().map(|p| p.1).sum();
                candidates.push((
                    e + more,
                    if added.is_empty() {
                        everywhere.clone()
                    } else {
                        added
                    },
                    format!(
                        "energy, {whom}: 1/2 I |omega|^2 <= {} that phase {} can end with + {} the orientation valleys this phase adds can hold {where_} = {} (I = {i})",
                        quantity(e, "J"),
                        exit.named(),
                        quantity(more, "J"),
                        quantity(e + more, "J")
                    ),
                ));
            }
            if let Some(w1) = speed {
                let kinetic = 0.5 * inertia.max * w1 * w1;
                candidates.push((
                    kinetic + all,
                    everywhere,
                    format!(
                        "energy, {whom}: 1/2 I |omega|^2 <= 1/2 I |omega0|^2 + {} the orientation valleys can hold {where_} = {} (I = {i})",
                        quantity(all, "J"),
                        quantity(kinetic + all, "J")
                    ),
                ));
            }
            if candidates.is_empty() && speed.is_none() {
                unbounded_before = Some(exit.named());
            }
            (speed, whom)
        }
    };
    SpinEntry {
        candidates,
        omega0,
        whom,
        unbounded,
        unbounded_before,
    }
}

/// The bound of the end-point's angular speed |ω| in one phase of a task with
/// orientation (issue 12), by the linear bound's two arguments with the spin's
/// inertia I for M (a per-axis inertia's I_min where an energy bounds the speed and
/// I_max where a speed bounds the energy, as the linear bound takes m_min and m_max):
///
/// * energy: ½ I |ω|² never exceeds the whole storage, the linear bound's energy,
///   which holds the spin's ([`spin_entry`]): every phase of a task with orientation
///   couples the linear motion and the spin ([`Coupling`]); the spin's storage alone
///   would bound it only under eq. (12) as written, which the runtime does not
///   command;
/// * dissipation, when the phase's rotational damping `Σ R₀ D R₀ᵀ + D_dampers`
///   damps every axis with smallest eigenvalue λ_r: d/dt ½ I |ω|² ≤ |ω| T − λ_r |ω|²
///   with T the largest elastic and bias torque ([`super::orientation::largest_torque`]
///   of each valley within the energy bound, |τ_b| of each bias torque), so
///   |ω| ≤ max(|ω₀|, T/λ_r); or the sampled loop's where dt λmax > I ([`settle`], the
///   one argument of both), where the phase does not couple the two. A coupled
///   phase has no dissipation bound: the position's wrench on the spin is not
///   counted. (Every phase with orientation is coupled now; the split arguments
///   stay for a runtime that commands eq. (12) as written.)
///
/// The controller holds each torque over a period as it holds each force: about a
/// stiff axis with no rotational damping the spin's storage grows, and `sampling`
/// (the spin's [`sampling`], W0541) multiplies every energy above by its κ·Dᴺ, or
/// leaves the spin without an energy bound in a phase with no duration. A coupled
/// phase's energy is the linear bound's, which already counts the larger growth of
/// the two.
#[allow(clippy::too_many_arguments)]
fn angular_bound(
    lowered: &[Lowered<'_>],
    ctx: &Context<'_>,
    inertia: super::orientation::SpinInertia,
    spin: &SpinEntry,
    coupling: &Coupling,
    linear_budget: Option<f64>,
    noise: &str,
    sampling: &Sampling,
    phase: &str,
) -> (AngularBound, AngularExit) {
    let speed_of = |e: f64| (2.0 * e / inertia.min).sqrt();
    let whom = &spin.whom;
    let mut candidates: Vec<Candidate> = Vec::new();
    if coupling.coupled() {
        if let Some(e) = linear_budget {
            candidates.push(Candidate {
                speed: speed_of(e),
                energy: Some(e),
                dominant: spin
                    .candidates
                    .first()
                    .and_then(|c| dominant(&c.1)),
                rule: format!(
                    "energy of the whole pose, {whom}: 1/2 I |omega|^2 <= {}, the linear bound's energy with the spin's (I = {}; {})",
                    quantity(e, "J"),
                    inertia.text(),
                    coupling.why()
                ),
            });
        }
    } else if spin.unbounded.is_none() {
        for (e, parts, rule) in &spin.candidates {
            // The sampled spring's growth multiplies the energy at the start.
            let (e, rule) = match sampling {
                Sampling::Kept => (*e, rule.clone()),
                Sampling::Grows { factor, rule: why } => (
                    e * factor,
                    format!(
                        "{rule}, times G = {} = {} at most: {why}",
                        crate::number::number(*factor),
                        quantity(e * factor, "J")
                    ),
                ),
                Sampling::Unbounded { .. } => continue,
            };
            if e.is_finite() {
                candidates.push(Candidate {
                    speed: speed_of(e),
                    energy: Some(e),
                    dominant: dominant(parts),
                    rule,
                });
            }
        }
    }
    let budget = candidates.iter().filter_map(|c| c.energy).reduce(f64::min);
    if !coupling.coupled()
        && let Some(w0) = spin.omega0
    {
        let space = ctx.region.lo.len();
        let mut parts: Vec<(String, f64)> = Vec::new();
        for l in lowered {
            match &l.primitive.field {
                Field::Orientation {
                    target,
                    stiffness,
                    damping,
                    schedule,
                } => {
                    parts.push((
                        l.primitive.name.clone(),
                        super::orientation::largest_torque(stiffness, budget),
                    ));
                    // A turning target's damping drags towards ω₀: at most
                    // λmax(D) ω₀ more torque (as a moving position target's).
                    let speed = super::orientation::schedule_speed(target, schedule.as_ref());
                    if let Some(d) = damping
                        && speed > 0.0
                    {
                        parts.push((l.primitive.name.clone(), largest_eigenvalue(d) * speed));
                    }
                }
                Field::BiasTorque { torque } => {
                    parts.push((l.primitive.name.clone(), norm(torque)));
                }
                _ => {}
            }
        }
        let restricted = budget.is_some() && !parts.is_empty();
        let damping = matrix(&super::orientation::world_damping(lowered, space));
        if let Some(d) = settle(&Settle {
            parts,
            hills: Vec::new(),
            damping,
            m_min: inertia.min,
            m_max: inertia.max,
            dt: ctx.dt,
            v0: w0,
            restricted,
        }) {
            let where_ = if d.restricted {
                "where the energy bound lets the orientation go"
            } else {
                "anywhere"
            };
            let rule = match d.sampled {
                Some(rho) => format!(
                    "rotational dissipation of the sampled loop, {whom}: dt lambda_max > I, so one period of dt = {} multiplies |omega| by at most rho = {} and adds dt T/I: |omega| <= max(|omega0|, dt T/(I (1 - rho))) gives {} with T = {} the largest elastic and bias torque {where_} and lambda = {} the smallest rotational damping eigenvalue",
                    quantity(ctx.dt, "s"),
                    crate::number::number(rho),
                    quantity(d.speed, "rad/s"),
                    quantity(d.force, "N*m"),
                    quantity(d.lambda, "N*m*s/rad")
                ),
                None => format!(
                    "rotational dissipation, {whom}: |omega| <= max(|omega0|, T/lambda) gives {} with T = {} the largest elastic and bias torque {where_} (2 lambda_max(K) |epsilon| per valley) and lambda = {} the smallest rotational damping eigenvalue (d/dt 1/2 I |omega|^2 <= |omega| T - lambda |omega|^2)",
                    quantity(d.speed, "rad/s"),
                    quantity(d.force, "N*m"),
                    quantity(d.lambda, "N*m*s/rad")
                ),
            };
            candidates.push(Candidate {
                speed: d.speed,
                energy: budget,
                dominant: Some(d.dominant).filter(|n| !n.is_empty()),
                rule,
            });
        }
    }
    let best = candidates
        .into_iter()
        .filter(|c| c.speed.is_finite())
        .min_by(|a, b| a.speed.total_cmp(&b.speed));
    let region = budget.map_or_else(Vec::new, |e| {
        lowered
            .iter()
            .filter_map(|l| match &l.primitive.field {
                Field::Orientation {
                    target, stiffness, ..
                } => Some((target.clone(), super::orientation::reach(stiffness, e))),
                _ => None,
            })
            .collect()
    });
    // This phase's own sampled spring, where it leaves the spin without a bound
    // (W0541 names it about the spin, not the linear bound, which shares it).
    let blame = match sampling {
        Sampling::Unbounded { source, why } if best.is_none() => Some(Blame {
            source: source.clone(),
            phase: phase.to_string(),
            sampled: Some(why.clone()),
        }),
        _ => None,
    };
    let exit = AngularExit {
        speed: best.as_ref().map(|c| c.speed),
        energy: budget,
        region,
        blame: blame.clone(),
    };
    let bound = match best {
        Some(c) => AngularBound {
            speed: Some(c.speed),
            energy: c.energy,
            dominant: c.dominant,
            rule: format!("{}{noise}", c.rule),
        },
        None => AngularBound {
            speed: None,
            energy: None,
            dominant: spin
                .unbounded
                .clone()
                .or_else(|| blame.as_ref().map(|b| b.source.clone())),
            rule: match (&spin.unbounded, &spin.unbounded_before) {
                _ if let Some(Blame {
                    sampled: Some(why), ..
                }) = &blame =>
                {
                    why.clone()
                }
                (Some(source), _) if coupling.coupled() => format!(
                    "`{source}` keeps injecting energy into the spin, and only the whole pose's energy bounds it ({})",
                    coupling.why()
                ),
                (Some(source), _) => format!(
                    "`{source}` keeps injecting energy into the spin, and the rotational damping does not damp every axis"
                ),
                (None, Some(phase)) => format!(
                    "phase {phase} before leaves the angular speed this phase begins with unbounded"
                ),
                (None, None) if coupling.coupled() => {
                    format!("the whole pose's energy has no bound ({})", coupling.why())
                }
                (None, None) => "the spin's energy has no finite bound".to_string(),
            },
        },
    };
    (bound, exit)
}

/// What each primitive of a phase can release from the start X₀, J (see
/// [`speed_bound`]); `None` where the runtime's fields cannot be built.
fn start_energy(
    phase: &Phase,
    region: &Region,
    start: &Start,
    ctx: &Context<'_>,
) -> Option<Vec<(String, f64)>> {
    let fields = FieldSet::new(phase, &start.invader_names, &start.joint_limits).ok()?;
    let state = FieldState {
        phase_time: 0.0,
        x: start.x,
        v: start.v,
        invaders: &start.invaders,
    };
    let n = region.lo.len();
    let x0 = &start.x.as_slice()[..n];
    let farthest = region
        .corners()
        .iter()
        .map(|c| distance(c, x0))
        .fold(0.0, f64::max);
    let mut parts = Vec::new();
    for (name, field) in &fields.task {
        let primitive = phase.primitives.iter().find(|p| &p.name == name)?;
        let energy = match (&primitive.field, field) {
            (Field::Potential { potential, .. }, TaskField::Potential(f)) => {
                f.potential(&state)
                    + potential_extremes(potential, region).1
                    + ctx.injected(&primitive.field)
            }
            (Field::ForceField { force }, _) => {
                ctx.forces.max_force(force, region) * farthest + ctx.injected(&primitive.field)
            }
            (Field::Bias { force }, _) => norm(force) * farthest,
            (Field::Valley { .. } | Field::Hill { .. }, f) => f.potential(&state).max(0.0),
            _ => 0.0,
        };
        if energy > 0.0 {
            parts.push((name.clone(), energy));
        }
    }
    if !ctx.redundant {
        for (name, field) in &fields.joint {
            let energy = field.potential(&start.q);
            if energy > 0.0 {
                parts.push((name.clone(), energy));
            }
        }
    }
    parts.iter().all(|p| p.1.is_finite()).then_some(parts)
}

/// The dissipation bound of a phase, with what it was made of.
struct Dissipation {
    /// m/s.
    speed: f64,
    /// N.
    force: f64,
    /// N·s/m.
    lambda: f64,
    /// The most the hills counted as energy can store, J, and their names.
    stored: f64,
    stores: Vec<String>,
    /// The primitive that contributes most.
    dominant: String,
    /// Whether F was taken over where the energy lets the end-point go,
    /// rather than the whole workspace.
    restricted: bool,
    /// Whether the speed the phase begins with, not F/λ, decides the bound.
    entry_decides: bool,
    /// ρ, where dt λmax > m_min and the bound is the sampled loop's.
    sampled: Option<f64>,
}

/// Intervals of s = d / r a hill's force is bounded on.
const HILL_PIECES: usize = 512;

/// The largest force (N) and potential (J) a fixed hill can have where the
/// energy lets the end-point go. The end-point has Σ Ũ ≤ `budget`, so at a
/// point at distance s r from the hill's shape, whose distance from each
/// fixed valley's target t is at least d(t) − s r (d the distance to the
/// shape, which changes no faster than the point moves), the hill's
/// potential h (1 − s²)² plus each valley's least potential at that distance
/// is at most the budget. On each piece of s ∈ [0, 1] both fall with s, so
/// the piece is ruled out when their values at its far end exceed the
/// budget; on the others the potential is at most its value at the near end,
/// and the force 4 h s (1 − s²) / r, which rises to its peak at s = 1/√3 and
/// falls after, at most its value at an end or at the peak.
fn hill_within(hill: &Hill, valleys: &[FixedValley], budget: f64) -> (f64, f64) {
    let (h, r) = (hill.height, hill.radius);
    let gaps: Vec<f64> = valleys
        .iter()
        .map(|v| hill.distance(&state_at(&v.target)).0)
        .collect();
    let potential = |s: f64| h * (1.0 - s * s).powi(2);
    let force = |s: f64| 4.0 * h * s * (1.0 - s * s) / r;
    let peak_at = 1.0 / 3f64.sqrt();
    let allowed = budget * (1.0 + 1e-9) + 1e-12;
    let (mut most_force, mut most_energy): (f64, f64) = (0.0, 0.0);
    for i in 0..HILL_PIECES {
        let a = i as f64 / HILL_PIECES as f64;
        let b = (i + 1) as f64 / HILL_PIECES as f64;
        let floor: f64 = potential(b)
            + valleys
                .iter()
                .zip(&gaps)
                .map(|(v, gap)| v.floor((gap - b * r).max(0.0)))
                .sum::<f64>();
        if floor > allowed {
            continue;
        }
        let top = if a <= peak_at && peak_at <= b {
            force(peak_at)
        } else {
            force(a).max(force(b))
        };
        most_force = most_force.max(top);
        most_energy = most_energy.max(potential(a));
    }
    (most_force, most_energy.min(budget.max(0.0)))
}

/// A valley with a fixed target, as the reachable set sees it.
struct FixedValley {
    target: Vec<f64>,
    k_min: f64,
    k_max: f64,
    bound: Option<f64>,
}

impl FixedValley {
    /// Its least potential at distance `d` from the target, J.
    fn floor(&self, d: f64) -> f64 {
        valley_floor(self.k_min, self.k_max, self.bound, d)
    }

    /// The farthest from the target the end-point can be with `energy`, m.
    fn reach(&self, energy: f64) -> f64 {
        valley_reach(self.k_min, self.k_max, self.bound, energy)
    }
}

/// Hills counted either way, at most this many: every split of them is tried.
const MAX_SPLIT_HILLS: usize = 8;

/// A speed bound from dissipation: the commanded end-point obeys
/// M dv/dt = F (eq. 12 with no interface force), and when every direction is
/// damped with smallest eigenvalue λ of the summed linear damping and the
/// remaining force is bounded by F where the end-point can be,
/// d/dt ½ vᵀMv ≤ |v| F − λ |v|², which is negative whenever |v| > F/λ. The
/// kinetic energy therefore never exceeds ½ m_max max(|v₀|, F/λ)², so
/// |v| ≤ √(m_max/m_min) max(|v₀|, F/λ). Dampers with a moving reference v₀
/// and valleys whose target moves add |D v₀| to F (their damping acts on
/// v − v₀); invaders add their peak force. Nonlinear dampers are passive
/// (proved up to this bound, by induction on time) and only help. On a square
/// arm joint-space fields exert end-point forces the bound does not see:
/// phases with them get none; on a redundant arm they act in the null space
/// only and are left out.
///
/// A fixed hill may count by its force or by its energy: with W = ½ vᵀMv +
/// Σ U_h over a set H of fixed hills, dW/dt ≤ |v| F' − λ|v|² with F' the
/// force of everything else, so W never exceeds max(W₀, ½ m_max (F'/λ)² + H)
/// (above it |v| > F'/λ and W falls) with H the most the hills of the set
/// can store: ½ m_min |v|² ≤ ½ m_max max(|v₀|, F'/λ)² + H. Every split of the
/// hills is tried and the least bound kept.
///
/// With an energy bound `budget` (Σ Ũ ≤ budget at every instant of the
/// phase), the end-point stays where each fixed valley's potential is within
/// it: a fixed valley's force is taken at most at the farthest such point
/// ([`FixedValley::reach`]), and a fixed hill's force and potential over the
/// distances from its shape that the budget allows ([`hill_within`]).
fn dissipation_bound(
    lowered: &[Lowered<'_>],
    ctx: &Context<'_>,
    m_min: f64,
    m_max: f64,
    v0: f64,
    budget: Option<f64>,
) -> Option<Dissipation> {
    if !(m_min > 0.0 && m_max.is_finite()) {
        return None;
    }
    let region = ctx.region;
    let n = region.lo.len();
    let mut damping = nalgebra::DMatrix::<f64>::zeros(n, n);
    let valleys: Vec<FixedValley> = fixed_valleys(lowered).into_iter().map(|p| p.1).collect();
    // Every point the end-point can reach is within each valley's reach of
    // its target.
    let reaches: Vec<f64> =
        budget.map_or_else(Vec::new, |b| valleys.iter().map(|v| v.reach(b)).collect());
    let mut restricted = false;
    let mut parts: Vec<(String, f64)> = Vec::new();
    // Fixed hills: name, force bound (N), energy bound (J).
    let mut hills: Vec<(String, f64, f64)> = Vec::new();
    for l in lowered {
        let field = &l.primitive.field;
        let workspace = super::force::primitive_force(field, region, &ctx.corners, ctx.forces);
        let name = l.primitive.name.clone();
        match field {
            Field::Hill {
                shape,
                radius,
                height,
            } => {
                let Ok(hill) = Hill::new(shape, *radius, *height, &[]) else {
                    // An invader's hill moves: only its peak force counts.
                    parts.push((name, workspace));
                    continue;
                };
                let (f, e) = match budget {
                    Some(b) => hill_within(&hill, &valleys, b),
                    None => (workspace, *height),
                };
                let (f, e) = (f.min(workspace), e.min(*height));
                restricted |= f < workspace;
                if f > 0.0 {
                    hills.push((name, f, e));
                }
            }
            Field::Valley {
                target: Target::Fixed(t),
                stiffness,
                bound,
                ..
            } if budget.is_some() => {
                let far = valleys
                    .iter()
                    .zip(&reaches)
                    .map(|(v, r)| distance(t, &v.target) + r)
                    .fold(f64::INFINITY, f64::min);
                let linear = largest_eigenvalue(stiffness) * far;
                let within = bound.map_or(linear, |b| b.min(linear));
                let f = if within.is_nan() {
                    workspace
                } else {
                    within.min(workspace)
                };
                restricted |= f < workspace;
                if f > 0.0 {
                    parts.push((name, f));
                }
            }
            _ if workspace > 0.0 => parts.push((name, workspace)),
            _ => {}
        }
    }
    for l in lowered {
        match &l.primitive.field {
            Field::Posture { .. } | Field::Barrier { .. } if ctx.redundant => {}
            Field::Posture { .. } | Field::Barrier { .. } => return None,
            Field::Damper {
                damping: d,
                reference,
            } => {
                let d = matrix(d);
                if d.nrows() != n {
                    return None;
                }
                let v0 = nalgebra::DVector::from_column_slice(reference);
                if v0.len() == n {
                    parts.push((l.primitive.name.clone(), (&d * v0).norm()));
                }
                damping += d;
            }
            Field::Valley {
                damping: Some(matrix_rows),
                target,
                ..
            } => {
                let d = matrix(matrix_rows);
                if d.nrows() != n {
                    return None;
                }
                if let Target::Moving(m) = target {
                    let speed = motion_speed(m);
                    if !speed.is_finite() {
                        return None;
                    }
                    parts.push((
                        l.primitive.name.clone(),
                        largest_eigenvalue(matrix_rows) * speed,
                    ));
                }
                damping += d;
            }
            _ => {}
        }
    }
    settle(&Settle {
        parts,
        hills,
        damping,
        m_min,
        m_max,
        dt: ctx.dt,
        v0,
        restricted,
    })
}

/// What the one dissipation argument reads, for the end-point's linear motion (N,
/// N·s/m, kg, m/s) or for its spin (N·m, N·m·s/rad, kg·m², rad/s).
struct Settle {
    /// What always counts by its size: forces or torques, by primitive.
    parts: Vec<(String, f64)>,
    /// Fixed hills, which may count by their force or by their energy: name,
    /// force bound, energy bound (none for the spin).
    hills: Vec<(String, f64, f64)>,
    /// The summed linear damping.
    damping: nalgebra::DMatrix<f64>,
    /// The least and the largest of M's eigenvalues.
    m_min: f64,
    m_max: f64,
    /// The control period, s.
    dt: f64,
    /// The most the speed can be as the phase begins.
    v0: f64,
    /// Whether the forces were taken where the energy bound lets the end-point go.
    restricted: bool,
}

/// The dissipation bound of [`dissipation_bound`] from what it reads: the continuous
/// loop's ½ m_min |v|² ≤ ½ m_max max(|v₀|, F/λ)² + H over every split of the
/// hills, or where dt λmax > m_min the sampled loop's. The spin has M = I 1 and no
/// hills, so there it is |ω| ≤ max(|ω₀|, T/λ_r), or the sampled loop's with I.
fn settle(s: &Settle) -> Option<Dissipation> {
    let Settle {
        parts,
        hills,
        damping,
        m_min,
        m_max,
        dt,
        v0,
        restricted,
    } = s;
    let (m_min, m_max, v0, restricted, dt) = (*m_min, *m_max, *v0, *restricted, *dt);
    let eigenvalues = damping.clone().symmetric_eigen().eigenvalues;
    let lambda = eigenvalues.min();
    let rest: f64 = parts.iter().map(|p| p.1).sum();
    if !(lambda > 0.0 && rest.is_finite()) {
        return None;
    }
    // The controller holds its force over each period dt, so the loop's velocity
    // moves by v' = (I − dt M⁻¹ D) v + dt M⁻¹ F per period. Where dt λmax ≤ m_min
    // each step is a contraction towards F/λ (I − dt M⁻¹ D has no eigenvalue below
    // 0) and the continuous argument below holds for the samples too. Beyond it the
    // sampled loop overshoots F/λ (λ dt/m = 1.5 takes 1 mm/s to 7 mm/s towards
    // 5 mm/s in one period): in the norm ‖v‖_M = √(vᵀMv) one period multiplies v by
    // at most ρ = max(1 − dt λ/m_max, dt λmax/m_min − 1) and adds at most
    // dt F/√m_min, so while ρ < 1, ‖v‖_M ≤ max(‖v₀‖_M, dt F/(√m_min (1 − ρ))) and
    // |v| ≤ max(√(m_max/m_min) |v₀|, dt F/(m_min (1 − ρ))), every hill counted by
    // its force (the energy split of the hills is the continuous argument's).
    let lambda_max = eigenvalues.max();
    let sampled = (lambda_max * dt > m_min)
        .then(|| (1.0 - dt * lambda / m_max).max(dt * lambda_max / m_min - 1.0));
    if sampled.is_some_and(|rho| rho.is_nan() || rho >= 1.0) {
        return None;
    }
    // Each split of the hills: those in the mask count by their energy (the
    // continuous argument only; the sampled loop's counts every hill by its force).
    let splits: u32 = if sampled.is_none() && hills.len() <= MAX_SPLIT_HILLS {
        1 << hills.len()
    } else {
        1
    };
    let mut best: Option<Dissipation> = None;
    for mask in 0..splits {
        let stored_in = |i: usize| mask >> i & 1 == 1;
        let mut force = rest;
        let mut stored = 0.0;
        let mut all = parts.clone();
        let mut stores = Vec::new();
        for (i, (name, f, e)) in hills.iter().enumerate() {
            if stored_in(i) {
                stored += e;
                stores.push(name.clone());
            } else {
                force += f;
                all.push((name.clone(), *f));
            }
        }
        let (speed, entry_decides) = match sampled {
            Some(rho) => {
                let entry = (m_max / m_min).sqrt() * v0;
                let settled = dt * force / (m_min * (1.0 - rho));
                (entry.max(settled), entry > settled)
            }
            None => {
                let top = v0.max(force / lambda);
                (
                    ((m_max * top * top + 2.0 * stored) / m_min).sqrt(),
                    v0 > force / lambda,
                )
            }
        };
        if speed.is_finite() && best.as_ref().is_none_or(|b| speed < b.speed) {
            best = Some(Dissipation {
                speed,
                force,
                lambda,
                stored,
                stores,
                dominant: dominant(&all).unwrap_or_default(),
                restricted,
                entry_decides,
                sampled,
            });
        }
    }
    best
}

/// Boxes the branch and bound may enclose per bound.
const ENERGY_BUDGET: Budget = Budget { boxes: 4_000 };

/// A rigorous upper bound of max − min of a user potential over the region,
/// J (interval branch and bound; +∞ where it cannot be bounded).
fn potential_range(potential: &E, region: &Region) -> f64 {
    let (max, neg_min) = potential_extremes(potential, region);
    let range = max + neg_min;
    if range.is_nan() {
        f64::INFINITY
    } else {
        range.max(0.0)
    }
}

/// Rigorous upper bounds of max U and of −min U over the region, J (+∞ where
/// they cannot be bounded).
fn potential_extremes(potential: &E, region: &Region) -> (f64, f64) {
    let b = prove::restrict(region.states(&[], &[]), &[potential]);
    let upper = |e: &E| -> f64 {
        let Ok(f) = PolyObjective::new(e) else {
            return f64::INFINITY;
        };
        let m = prove::maximize(&f, &b, 1e-3 * region.diagonal().max(1e-3), ENERGY_BUDGET);
        m.upper.max(m.lower)
    };
    let nan_to_infinity = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    (
        nan_to_infinity(upper(potential)),
        nan_to_infinity(upper(&E::Neg(Box::new(potential.clone())))),
    )
}

/// A rigorous upper bound of the energy a curl-free force field can release
/// in the region, J: |U(p) − U(q)| = |∫ F · dl| ≤ max |F| · |p − q| along the
/// straight segment, so at most the largest |F| over the box times its diagonal.
fn field_energy_range(force: &[E], region: &Region, forces: &ForceBounds) -> f64 {
    forces.max_force(force, region) * region.diagonal()
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::field::Valley;

    fn valley(name: &str, at: [f64; 2]) -> Primitive {
        Primitive {
            name: name.to_string(),
            field: Field::Valley {
                target: Target::Fixed(at.to_vec()),
                stiffness: vec![vec![300.0, 0.0], vec![0.0, 300.0]],
                damping: None,
                bound: Some(4.0),
            },
            location: Location::default(),
        }
    }

    fn phase(duration: Option<f64>, until: Option<Condition>) -> Phase {
        Phase {
            duration,
            until,
            ..Phase::new("p", vec![valley("a", [0.5, 0.3]), valley("b", [0.2, 0.6])])
        }
    }

    fn reached(valley: Option<&str>, within: f64) -> Condition {
        Condition::Reached {
            valley: valley.map(str::to_string),
            within,
            dwell: 0.0,
        }
    }

    fn compare(metric: Metric, value: f64) -> Condition {
        Condition::Compare {
            metric,
            op: Comparison::Lt,
            value,
        }
    }

    /// What the runtime's supervisor ends a phase on is what the bound of
    /// the next phase reads of where and how fast it begins.
    #[test]
    fn the_end_of_a_phase_is_read_from_its_condition() {
        let known = known_by_condition(&phase(None, Some(reached(Some("b"), 0.002))));
        let (balls, text) = known.region.expect("a region");
        assert_eq!(balls.len(), 1);
        assert_eq!(balls[0].center, vec![0.2, 0.6]);
        assert_eq!(balls[0].radius, 0.002);
        assert_eq!(text, "within 2 mm of `b`");
        // A duration beside the condition does not change what the condition's
        // own ending knows (the duration's ending knows nothing: `speed_bound`).
        let known = known_by_condition(&phase(Some(1.0), Some(reached(Some("b"), 0.002))));
        assert_eq!(known.region.expect("a region").0[0].radius, 0.002);
        // A time or force condition says nothing of the position.
        assert!(
            known_by_condition(&phase(None, Some(compare(Metric::Time, 1.0))))
                .region
                .is_none()
        );
        // `and`: both hold, the tighter region and speed; `or`: the union.
        let both = Condition::And(
            Box::new(reached(None, 0.003)),
            Box::new(compare(Metric::Speed, 0.02)),
        );
        let known = known_by_condition(&phase(None, Some(both)));
        assert_eq!(known.speed, Some(0.02));
        assert_eq!(known.region.expect("a region").0[0].center, vec![0.5, 0.3]);
        let either = Condition::Or(
            Box::new(compare(Metric::Distance, 0.01)),
            Box::new(compare(Metric::Speed, 0.02)),
        );
        let known = known_by_condition(&phase(None, Some(either)));
        assert!(known.region.is_none() && known.speed.is_none());
        let near = known_by_condition(&phase(None, Some(compare(Metric::Distance, 0.01))));
        assert_eq!(near.region.expect("a region").0.len(), 2);
    }

    /// The reach of a valley's energy is the inverse of its least potential,
    /// which is the runtime valley's potential along its softest direction.
    #[test]
    fn a_valleys_reach_inverts_its_floor() {
        for bound in [None, Some(2.0)] {
            for energy in [1e-4, 0.01, 0.5, 20.0] {
                let d = valley_reach(100.0, 400.0, bound, energy);
                let back = valley_floor(100.0, 400.0, bound, d);
                assert!((back - energy).abs() <= 1e-9 * energy, "{bound:?} {energy}");
            }
        }
        let runtime = Valley::new(
            &Target::Fixed(vec![0.0, 0.0, 0.0]),
            &[
                vec![100.0, 0.0, 0.0],
                vec![0.0, 400.0, 0.0],
                vec![0.0, 0.0, 0.0],
            ],
            None,
            Some(2.0),
        );
        for d in [0.001, 0.01, 0.05, 0.3] {
            let along_soft = runtime.potential(&state_at(&[d, 0.0, 0.0]));
            let along_stiff = runtime.potential(&state_at(&[0.0, d, 0.0]));
            assert!((valley_floor(100.0, 400.0, Some(2.0), d) - along_soft).abs() < 1e-12);
            assert!((valley_energy(400.0, Some(2.0), d) - along_stiff).abs() < 1e-12);
        }
    }

    /// The hill's force and potential where the energy lets the end-point
    /// go, against a dense grid of the points whose summed potential (the
    /// runtime's fields) is within the budget.
    #[test]
    fn a_hill_counts_only_where_the_energy_can_take_the_end_point() {
        let hill = Hill::new(
            &Shape::Point {
                center: Anchor::Fixed(vec![0.4, 0.45, 0.0]),
            },
            0.12,
            1.0,
            &[],
        )
        .expect("a hill");
        let target = vec![0.2, 0.6, 0.0];
        let runtime = Valley::new(
            &Target::Fixed(target.clone()),
            &[
                vec![150.0, 0.0, 0.0],
                vec![0.0, 150.0, 0.0],
                vec![0.0, 0.0, 0.0],
            ],
            None,
            Some(1.5),
        );
        let valleys = [FixedValley {
            target,
            k_min: 150.0,
            k_max: 150.0,
            bound: Some(1.5),
        }];
        for budget in [0.2, 0.4, 0.56, 1.0, 3.0] {
            let (force, energy) = hill_within(&hill, &valleys, budget);
            let (mut seen_force, mut seen_energy): (f64, f64) = (0.0, 0.0);
            let steps = 400;
            for i in 0..=steps {
                for j in 0..=steps {
                    let x = 0.2 + 0.4 * f64::from(i) / f64::from(steps);
                    let y = 0.25 + 0.4 * f64::from(j) / f64::from(steps);
                    let s = state_at(&[x, y]);
                    let (f, u) = hill.force_and_potential(&s);
                    if u + runtime.potential(&s) <= budget {
                        seen_force = seen_force.max(f.norm());
                        seen_energy = seen_energy.max(u);
                    }
                }
            }
            assert!(force >= seen_force, "{budget}: {force} < {seen_force}");
            assert!(energy >= seen_energy, "{budget}: {energy} < {seen_energy}");
            // Tight along the line from the target through the hill.
            assert!(
                force <= seen_force * 1.05 + 0.05,
                "{budget}: {force} vs {seen_force}"
            );
            assert!(
                energy <= seen_energy * 1.05 + 0.01,
                "{budget}: {energy} vs {seen_energy}"
            );
        }
    }
}
