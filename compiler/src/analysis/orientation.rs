//! What the compiler proves of orientation valleys (issue 12): their gains from a
//! `torque`/`angle` tolerance (eqs. 32–33 applied to rotation), a rotational stiffness
//! symmetric positive definite (E0501, E0560) and a rotational damping symmetric
//! positive semidefinite (E0501, E0561), every rotational direction of a phase damped
//! (W0501), and the energy an orientation valley can release, for the energy and
//! speed bounds.
//!
//! The orientation valley's potential is `U = 2 εᵀ K ε` with ε the vector part of the
//! error quaternion, `|ε| = sin(θ/2) ≤ 1` (`imp_runtime::field::OrientationValley`): for
//! small angles it is the linear rotational spring `½ k_r θ²`, so k_r = τ_tol / θ_tol
//! and b_r = √(2 k_r I) give the same ζ = 1/√2 as the position's eqs. (32–33), and it
//! never exceeds `2 λmax(K)` wherever the end-point is: the most it can release.

use imp_runtime::program::*;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion};

use super::common::{number, vector};
use super::definiteness::{check_symmetric, eigen, largest_eigenvalue, symmetric_part};
use super::{Lowered, Sink};
use crate::diag::{Diag, Motion, SpeedAboveLimit};
use crate::number::quantity;

/// Rotational coordinates of a task: the end angle φ of a planar arm (space 2), three
/// otherwise.
pub(crate) fn rotation_size(space: usize) -> usize {
    if space == 2 { 1 } else { 3 }
}

/// An orientation valley's gains from its tolerance `(τ_tol, θ_tol)` (N·m, rad): the
/// stiffness k_r = τ_tol / θ_tol about every axis (eq. 32 for rotation) unless written,
/// the damping b_r = √(2 k_r I) per axis with `inertia` the end-point's I, kg·m² (eq. 33
/// for rotation) unless written; both recorded as derivations. Without an inertia no
/// damping is derived (the lowering reports E0431).
///
/// The stiffness and damping are in the target's axes (`target`, w, x, y, z: world ←
/// target), a per-axis inertia in the world's. With one I the pairs are the target's
/// axes, b_r,i = √(2 k_r,i I). With one I per world axis the damping is derived about
/// each world axis from the stiffness seen there, b_i = √(2 (R₀ K R₀ᵀ)_ii I_i), and
/// turned into the target's axes, D = R₀ᵀ diag(b) R₀: near the target the closed loop
/// `I θ̈ + R₀ D R₀ᵀ θ̇ + R₀ K R₀ᵀ θ = 0` is then ζ = 1/√2 about every world axis whenever
/// R₀ K R₀ᵀ is diagonal (a scalar stiffness, or axes that agree up to order and sign).
#[allow(clippy::too_many_arguments)]
pub(crate) fn rotational_tolerance_gains(
    name: &str,
    (torque, angle): (f64, f64),
    stiffness: &mut Option<Matrix>,
    damping: &mut Option<Matrix>,
    inertia: Option<Inertia>,
    target: &[f64],
    r: usize,
    derivations: &mut Vec<Derivation>,
) {
    let derived_k = torque / angle;
    let k_used: Vec<f64> = match stiffness {
        Some(k) => (0..r).map(|i| k[i][i]).collect(),
        None => vec![derived_k; r],
    };
    super::gains::record(
        derivations,
        Derivation {
            quantity: format!("{name}.rotational stiffness"),
            rule: "τ_tol / θ_tol".to_string(),
            inputs: vec![
                ("τ_tol".to_string(), torque, "N*m".to_string()),
                ("θ_tol".to_string(), angle, "rad".to_string()),
            ],
            value: vec![derived_k; r],
            unit: "N*m/rad".to_string(),
            equation: "eq. 32".to_string(),
            overridden_by: stiffness.as_ref().map(|k| k[0][0]),
        },
    );
    if let Some(inertia) = inertia {
        // The pairs (k_r, I) of eq. 33: the world's axes with one I per world axis
        // (the damping then turned into the target's axes), else the target's.
        let (k_axes, i_axes, turn, rule, inertia_inputs) = match inertia {
            Inertia::Axes(axes) if r == 3 => {
                let turn = target_rotation(target);
                let k = stiffness
                    .as_ref()
                    .map_or_else(|| Matrix3::from_diagonal_element(derived_k), to_matrix3);
                let world_k = turn * k * turn.transpose();
                let inputs: Vec<(String, f64, String)> = ["I_x", "I_y", "I_z"]
                    .iter()
                    .zip(axes)
                    .map(|(name, i)| (name.to_string(), i, "kg*m^2".to_string()))
                    .collect();
                (
                    (0..3).map(|i| world_k[(i, i)]).collect::<Vec<f64>>(),
                    axes.to_vec(),
                    Some(turn),
                    "sqrt(2 k_r I) about each world axis (R0^T diag(b) R0 in the target's axes)",
                    inputs,
                )
            }
            _ => {
                let i = inertia.max(if r == 1 { 2 } else { 3 });
                (
                    k_used.clone(),
                    vec![i; r],
                    None,
                    "sqrt(2 k_r I)",
                    vec![("I".to_string(), i, "kg*m^2".to_string())],
                )
            }
        };
        let derived_b = super::gains::eq33_damping(&k_axes, &i_axes);
        let uniform = k_axes.windows(2).all(|w| w[0] == w[1]);
        let k_inputs = if uniform { &k_axes[..1] } else { &k_axes[..] };
        super::gains::record(
            derivations,
            Derivation {
                quantity: format!("{name}.rotational damping"),
                rule: rule.to_string(),
                inputs: k_inputs
                    .iter()
                    .map(|k| ("k_r".to_string(), *k, "N*m/rad".to_string()))
                    .chain(inertia_inputs)
                    .collect(),
                value: derived_b.clone(),
                unit: "N*m*s/rad".to_string(),
                equation: "eq. 33".to_string(),
                overridden_by: damping.as_ref().map(|d| d[0][0]),
            },
        );
        if damping.is_none() {
            *damping = Some(match turn {
                Some(turn) => {
                    let world_d =
                        Matrix3::from_diagonal(&nalgebra::Vector3::from_column_slice(&derived_b));
                    let d = turn.transpose() * world_d * turn;
                    (0..3)
                        .map(|i| (0..3).map(|j| d[(i, j)]).collect())
                        .collect()
                }
                None => super::gains::diagonal(&derived_b),
            });
        }
    }
    if stiffness.is_none() {
        *stiffness = Some(super::gains::diagonal(&vec![derived_k; r]));
    }
}

/// The end-point's rotational inertia as the angular speed bound reads it (issue 12),
/// kg·m²: as the linear bound takes m_min and m_max, ½ ωᵀ I ω lies between
/// ½ I_min |ω|² and ½ I_max |ω|², so an energy E allows |ω| ≤ √(2E / I_min) and a speed
/// |ω| holds at most ½ I_max |ω|².
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SpinInertia {
    /// The smallest inertia about an axis the task turns.
    pub min: f64,
    /// The largest.
    pub max: f64,
    /// The inertias about the world's x, y and z axes.
    axes: [f64; 3],
    /// Whether they are one (or the task turns about z alone).
    isotropic: bool,
}

impl SpinInertia {
    /// The spin's inertia of a task with `space` coordinates.
    pub(crate) fn of(inertia: Inertia, space: usize) -> Self {
        let (min, max) = (inertia.min(space), inertia.max(space));
        Self {
            min,
            max,
            axes: inertia.axes(),
            isotropic: min == max,
        }
    }

    /// The inertia about each axis a task with `space` coordinates turns, in the
    /// order of [`world_damping`]'s rows: about z for a planar task, x, y, z
    /// otherwise.
    pub(crate) fn per_axis(&self, space: usize) -> Vec<f64> {
        if rotation_size(space) == 1 {
            vec![self.axes[2]]
        } else {
            self.axes.to_vec()
        }
    }

    /// `0.05 kg*m^2`, or `diag(0.04, 0.05, 0.06) kg*m^2` per world axis.
    pub(crate) fn text(&self) -> String {
        if self.isotropic {
            quantity(self.min, "kg*m^2")
        } else {
            let [x, y, z] = self.axes.map(number);
            format!("diag({x}, {y}, {z}) kg*m^2")
        }
    }
}

/// The rotation world ← target of an orientation target (w, x, y, z; normalised).
fn target_rotation(target: &[f64]) -> Matrix3<f64> {
    let c = |i: usize| target.get(i).copied().unwrap_or(0.0);
    UnitQuaternion::from_quaternion(Quaternion::new(c(0), c(1), c(2), c(3)))
        .to_rotation_matrix()
        .into_inner()
}

/// A 3 × 3 program matrix (zero where it is smaller).
fn to_matrix3(m: &Matrix) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m.get(i).and_then(|row| row.get(j)).copied().unwrap_or(0.0))
}

/// A turning orientation target's angular speed θ/T, rad/s (zero for a fixed one):
/// θ the angle of the shorter turn from its `target` to the schedule's end.
pub(crate) fn schedule_speed(target: &[f64], schedule: Option<&OrientationSchedule>) -> f64 {
    let Some(s) = schedule else { return 0.0 };
    let q = |c: &[f64]| {
        let c = |i: usize| c.get(i).copied().unwrap_or(0.0);
        UnitQuaternion::from_quaternion(Quaternion::new(c(0), c(1), c(2), c(3)))
    };
    q(target).angle_to(&q(&s.to)) / s.time
}

/// The rotational stiffness symmetric (E0501) and positive definite (E0560), the
/// rotational damping of an orientation valley or a rotational damper symmetric
/// (E0501) and positive semidefinite (E0561).
pub(crate) fn check_gains(lw: &mut Sink, l: &Lowered<'_>) {
    let name = &l.primitive.name;
    let span = |p: &str| l.props.get(p).copied().unwrap_or(l.head);
    let (stiffness, damping) = match &l.primitive.field {
        Field::Orientation {
            stiffness, damping, ..
        } => (stiffness, damping),
        Field::RotationalDamper { damping } => {
            check_damping(lw, name, damping, span("rotational"));
            return;
        }
        _ => return,
    };
    let k_span = if l.props.contains_key("rotational stiffness") {
        span("rotational stiffness")
    } else {
        span("tolerance")
    };
    let before = lw.diags.len();
    check_symmetric(
        lw,
        name,
        "rotational stiffness",
        "N*m/rad",
        stiffness,
        k_span,
    );
    if lw.diags.len() == before {
        let pairs = eigen(&symmetric_part(stiffness));
        let largest = pairs.last().map_or(0.0, |p| p.0);
        if let Some((smallest, direction)) = pairs.first()
            && (*smallest <= 1e-12 * largest.abs() || largest <= 0.0)
        {
            lw.diags.push(Diag::RotationalNotDefinite {
                name: name.clone(),
                eigenvalue: format!("{} N*m/rad", number(*smallest)),
                direction: axis_phrase(direction),
                span: k_span,
            });
        }
    }
    if let Some(d) = damping {
        let d_span = if l.props.contains_key("rotational damping") {
            span("rotational damping")
        } else {
            span("tolerance")
        };
        check_damping(lw, name, d, d_span);
    }
}

/// A rotational damping symmetric (E0501) and positive semidefinite (E0561, with the
/// negative eigenvalue and its axis): the power `−ωᵀ D ω` of its torque is then never
/// positive.
fn check_damping(lw: &mut Sink, name: &str, d: &Matrix, span: imp_grammar::ast::Span) {
    let before = lw.diags.len();
    check_symmetric(lw, name, "rotational damping", "N*m*s/rad", d, span);
    if lw.diags.len() == before {
        let scale = d.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        if let Some((smallest, direction)) = eigen(&symmetric_part(d)).into_iter().next()
            && smallest < -1e-12 * scale.max(1.0)
        {
            lw.diags.push(Diag::RotationalNotSemidefinite {
                name: name.to_string(),
                eigenvalue: format!("{} N*m*s/rad", number(smallest)),
                direction: axis_phrase(&direction),
                span,
            });
        }
    }
}

/// An axis in the target's axes, for messages: `z` for a planar 1 × 1 gain.
fn axis_phrase(direction: &[f64]) -> String {
    if direction.len() == 1 {
        "z".to_string()
    } else {
        vector(direction, "")
    }
}

/// W0501 for a phase with orientation valleys whose summed rotational damping
/// `Σ R₀ D R₀ᵀ` (world axes, each valley's damping turned from its target's axes,
/// plus the world-axis D of every rotational damper) leaves a rotational direction
/// undamped: the orientation can then oscillate without
/// end. A phase without orientation valleys has nothing to warn about.
pub(crate) fn rotational_stability(
    lw: &mut Sink,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    space: usize,
) {
    let Some(span) = lowered
        .iter()
        .find_map(|l| matches!(l.primitive.field, Field::Orientation { .. }).then_some(l.head))
    else {
        return;
    };
    let world = world_damping(lowered, space);
    let pairs = eigen(&symmetric_part(&world));
    let largest = pairs.last().map_or(0.0, |p| p.0.abs());
    if let Some((smallest, direction)) = pairs.first()
        && *smallest <= 1e-9 * largest
    {
        lw.diags.push(Diag::Undamped {
            phase: phase.name.clone(),
            direction: format!("the rotation about {}", axis_phrase(direction)),
            span,
        });
    }
}

/// The summed rotational damping of a phase in world axes, `Σ R₀ D R₀ᵀ` over its
/// orientation valleys (each valley's damping turned from its target's axes) plus the
/// world-axis D of every rotational damper: 3 × 3, or 1 × 1 (about z) for a planar
/// task. What W0501 and the angular speed bound read.
pub(super) fn world_damping(lowered: &[Lowered<'_>], space: usize) -> Matrix {
    world_sum(lowered, space, Gain::Damping)
}

/// The summed rotational stiffness of a phase in world axes, `Σ R₀ K R₀ᵀ` over its
/// orientation valleys: the linear part of their potential `2 εᵀ K ε ≈ ½ θᵀ K θ`
/// about each target, which the sampled loop's energy growth reads
/// (`sampled::energy_growth`). A turning target's is taken at its start: its
/// phase has no energy bound for the spin anyway (`sources::turning_target`).
pub(super) fn world_stiffness(lowered: &[Lowered<'_>], space: usize) -> Matrix {
    world_sum(lowered, space, Gain::Stiffness)
}

/// One orientation valley's stiffness in world axes, `R₀ K R₀ᵀ`, as
/// [`world_stiffness`] sums it (`None` for another primitive).
pub(super) fn valley_world_stiffness(l: &Lowered<'_>, space: usize) -> Option<Matrix> {
    matches!(l.primitive.field, Field::Orientation { .. })
        .then(|| world_sum(std::slice::from_ref(l), space, Gain::Stiffness))
}

/// Which gain [`world_sum`] sums.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Gain {
    Stiffness,
    Damping,
}

/// The sum [`world_damping`] and [`world_stiffness`] share: each gain turned from
/// its target's axes into the world's.
fn world_sum(lowered: &[Lowered<'_>], space: usize, gain: Gain) -> Matrix {
    let r = rotation_size(space);
    let mut sum = Matrix3::<f64>::zeros();
    for l in lowered {
        // A rotational damper's D is in world axes already (the identity turn).
        let (target, matrix, turning) = match (&l.primitive.field, gain) {
            (
                Field::Orientation {
                    target,
                    damping,
                    schedule,
                    ..
                },
                Gain::Damping,
            ) => (target.as_slice(), damping.as_ref(), schedule.is_some()),
            (
                Field::Orientation {
                    target, stiffness, ..
                },
                Gain::Stiffness,
            ) => (target.as_slice(), Some(stiffness), false),
            (Field::RotationalDamper { damping }, Gain::Damping) => {
                (&[1.0, 0.0, 0.0, 0.0][..], Some(damping), false)
            }
            _ => continue,
        };
        let Some(d) = matrix else { continue };
        if r == 1 {
            sum[(2, 2)] += d[0][0];
            continue;
        }
        if turning {
            // A turning target turns its damping with it: R₀(t) D R₀(t)ᵀ ⪰ λmin(D) 1 at
            // every t, the bound that holds over the whole schedule.
            let smallest = eigen(&symmetric_part(d)).first().map_or(0.0, |p| p.0);
            sum += Matrix3::identity() * smallest.max(0.0);
            continue;
        }
        let q = UnitQuaternion::from_quaternion(Quaternion::new(
            target[0], target[1], target[2], target[3],
        ));
        let turn = q.to_rotation_matrix().into_inner();
        let local = Matrix3::from_fn(|i, j| d[i][j]);
        sum += turn * local * turn.transpose();
    }
    if r == 1 {
        vec![vec![sum[(2, 2)]]]
    } else {
        (0..3)
            .map(|i| (0..3).map(|j| sum[(i, j)]).collect())
            .collect()
    }
}

/// A declared `limit rotational speed` against a phase's angular speed bound: above
/// the bound is E0562, labelled at the primitive that contributes most; no bound
/// (a bias torque on an undamped axis, a phase before without one, or, `sampled`,
/// this phase's sampled spring with no rotational damping) is E0563.
pub(super) fn check_angular_limit(
    lw: &mut Sink,
    phase: &str,
    bound: &SpeedBound,
    limit: f64,
    limit_span: imp_grammar::ast::Span,
    head_of: &dyn Fn(&str) -> Option<imp_grammar::ast::Span>,
    sampled: bool,
) {
    let Some(angular) = &bound.angular else {
        return;
    };
    match angular.speed {
        Some(w) if w > limit * (1.0 + 1e-9) => {
            let dominant = angular.dominant.clone().unwrap_or_default();
            let (bound_shown, limit_shown) = super::common::apart(w, limit);
            lw.diags.push(Diag::SpeedLimit(SpeedAboveLimit {
                motion: Motion::Angular,
                phase: phase.to_string(),
                bound: bound_shown,
                limit: limit_shown,
                how: format!(
                    "the bound is by {}",
                    angular.rule.split(':').next().unwrap_or_default()
                ),
                span: head_of(&dominant).unwrap_or(limit_span),
                dominant,
                limit_span,
            }));
        }
        Some(_) => {}
        None => lw.diags.push(Diag::AngularSpeedUnprovable {
            place: format!(" in phase `{phase}`"),
            limit: number(limit),
            why: angular.rule.clone(),
            help: if sampled {
                "the controller holds each torque for one period, and about an axis with no rotational damping the held spring gains energy every period (W0501): damp that axis (`damper spin rotational 0.5 N*m*s/rad`, or a valley's `rotational damping`), or give the phase a duration (`for`, `after`) so its growth is bounded".to_string()
            } else {
                "a bias torque's or a turning target's work grows with the angle turned, and only the whole pose's energy bounds the spin (the runtime's regularisation and its sampling move and turn the end-point at once): hold the orientation still, or remove the limit".to_string()
            },
            span: limit_span,
        }),
    }
}

/// The largest elastic torque an orientation valley of stiffness `stiffness`
/// (N·m/rad, by rows) can exert where its potential is at most `energy` J (anywhere
/// with `None`), N·m: `|τ| = 2 |w K ε + (K ε) × ε| ≤ 2 |K ε| ≤ 2 λmax |ε|`, since
/// the two terms are orthogonal (`K ε · ((K ε) × ε) = 0`), `|(K ε) × ε| ≤ |K ε| |ε|`
/// and `w² + |ε|² = 1`; and `|ε| ≤ min(1, √(U / 2 λmin))` from `U = 2 εᵀ K ε ≥
/// 2 λmin |ε|²`. For a scalar k that is `2 k sin(θ/2)`, above the exact `k sin θ`.
pub(super) fn largest_torque(stiffness: &Matrix, energy: Option<f64>) -> f64 {
    let pairs = eigen(&symmetric_part(stiffness));
    let largest = pairs.last().map_or(0.0, |p| p.0).max(0.0);
    let smallest = pairs.first().map_or(0.0, |p| p.0);
    let epsilon = match energy {
        Some(u) if smallest > 0.0 => (u.max(0.0) / (2.0 * smallest)).sqrt().min(1.0),
        _ => 1.0,
    };
    2.0 * largest * epsilon
}

/// The geodesic angle between two orientations `[w, x, y, z]`, rad, in [0, π]: the
/// turn `Q_a* ⊗ Q_b` takes, 2 atan2(|ε|, |w|) (the sign of a quaternion is no turn).
pub(super) fn angle_between(a: &[f64], b: &[f64]) -> f64 {
    let q = |c: &[f64]| {
        UnitQuaternion::from_quaternion(Quaternion::new(
            c.first().copied().unwrap_or(1.0),
            c.get(1).copied().unwrap_or(0.0),
            c.get(2).copied().unwrap_or(0.0),
            c.get(3).copied().unwrap_or(0.0),
        ))
    };
    let e = (q(a).inverse() * q(b)).into_inner();
    2.0 * e.imag().norm().atan2(e.w.abs())
}

/// The farthest (rad) an orientation can be from the target of a valley of stiffness
/// `stiffness` whose potential is at most `energy` J: `2 λmin |ε|² ≤ U` gives
/// `θ ≤ 2 asin(√(U / 2 λmin))`, π where that exceeds 1 (or K is not definite).
pub(super) fn reach(stiffness: &Matrix, energy: f64) -> f64 {
    let smallest = eigen(&symmetric_part(stiffness))
        .first()
        .map_or(0.0, |p| p.0);
    if smallest <= 0.0 || !energy.is_finite() {
        return std::f64::consts::PI;
    }
    let s = (energy.max(0.0) / (2.0 * smallest)).sqrt();
    if s >= 1.0 {
        std::f64::consts::PI
    } else {
        2.0 * s.asin()
    }
}

/// The most an orientation valley at `target` of stiffness `stiffness` can hold at an
/// orientation within `angle` of each `(centre, angle)` of `near` (all of them hold),
/// J: its potential `2 εᵀ K ε ≤ 2 λmax sin²(θ/2)` with θ at most the angle to a centre
/// plus the centre's angle to the target (the geodesic distance obeys the triangle
/// inequality), and never above `2 λmax`.
pub(super) fn held_near(target: &[f64], stiffness: &Matrix, near: &[(Vec<f64>, f64)]) -> f64 {
    let largest = largest_eigenvalue(stiffness).max(0.0);
    near.iter()
        .map(|(centre, angle)| {
            let theta = (angle_between(centre, target) + angle).min(std::f64::consts::PI);
            2.0 * largest * (theta / 2.0).sin().powi(2)
        })
        .fold(energy_range(stiffness), f64::min)
}

/// The largest potential an orientation valley of stiffness `stiffness` (N·m/rad, by
/// rows) can hold, J: `2 λmax(K)`.
pub(super) fn energy_range(stiffness: &Matrix) -> f64 {
    2.0 * largest_eigenvalue(stiffness).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A turned anisotropic stiffness diag(3, 5, 11) N·m/rad (by rows).
    fn anisotropic() -> Matrix {
        let turn = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1).to_rotation_matrix();
        let k = turn.matrix()
            * Matrix3::from_diagonal(&nalgebra::Vector3::new(3.0, 5.0, 11.0))
            * turn.matrix().transpose();
        (0..3)
            .map(|i| (0..3).map(|j| k[(i, j)]).collect())
            .collect()
    }

    /// Orientations spread over SO(3) (a fixed Halton-like sequence of axis–angle
    /// pairs, angles up to π and a tenth of them within 1e-3 rad of a half turn).
    fn orientations(n: usize) -> Vec<UnitQuaternion<f64>> {
        (0..n)
            .map(|i| {
                let f = |k: f64| ((i as f64 + 1.0) * k).fract();
                let axis = nalgebra::Vector3::new(
                    2.0 * f(0.618_034) - 1.0,
                    2.0 * f(0.414_214) - 1.0,
                    2.0 * f(0.732_051) - 1.0,
                );
                let angle = if i % 10 == 0 {
                    std::f64::consts::PI - 1e-3 * f(0.236_068)
                } else {
                    std::f64::consts::PI * f(0.302_776)
                };
                UnitQuaternion::from_scaled_axis(
                    nalgebra::Unit::new_normalize(axis).into_inner() * angle,
                )
            })
            .collect()
    }

    /// The torque bound holds against the runtime valley's torque everywhere, and
    /// within an energy bound wherever the runtime valley's potential is within it; for
    /// a scalar stiffness it is 2 k sin(θ/2) against the exact k sin θ.
    #[test]
    fn the_torque_bound_holds_against_the_runtime_valleys_torque() {
        let target = UnitQuaternion::from_euler_angles(0.4, 0.2, -1.0);
        let c = target.quaternion().coords;
        let target_wxyz = [c.w, c.x, c.y, c.z];
        for stiffness in [anisotropic(), super::super::gains::diagonal(&[7.0; 3])] {
            let valley =
                imp_runtime::field::OrientationValley::from_program(&target_wxyz, &stiffness, None);
            let anywhere = largest_torque(&stiffness, None);
            let mut seen: f64 = 0.0;
            for q in orientations(2000) {
                let orientation = target * q;
                let (torque, potential) = valley.elastic(&orientation);
                seen = seen.max(torque.norm());
                assert!(torque.norm() <= anywhere * (1.0 + 1e-12));
                for energy in [0.05, 0.5, 2.0, 30.0] {
                    if potential <= energy {
                        assert!(
                            torque.norm()
                                <= largest_torque(&stiffness, Some(energy)) * (1.0 + 1e-12) + 1e-15
                        );
                    }
                }
            }
            // Not loose by more than 2 (a scalar's peak k against the bound 2 k).
            assert!(anywhere <= 2.0 * seen * 1.01, "{anywhere} vs {seen}");
        }
    }

    /// Where the runtime valley's potential is within an energy, the orientation is
    /// within `reach` of the target; and a valley's potential at an orientation within
    /// an angle of a centre is at most `held_near`.
    #[test]
    fn reach_and_held_near_bound_the_runtime_valleys_potential() {
        let stiffness = anisotropic();
        let target = UnitQuaternion::from_euler_angles(-0.2, 0.5, 0.9);
        let c = target.quaternion().coords;
        let target_wxyz = vec![c.w, c.x, c.y, c.z];
        let valley =
            imp_runtime::field::OrientationValley::from_program(&target_wxyz, &stiffness, None);
        let centre = UnitQuaternion::from_euler_angles(0.3, 0.1, 0.2);
        let cc = centre.quaternion().coords;
        let centre_wxyz = vec![cc.w, cc.x, cc.y, cc.z];
        for q in orientations(2000) {
            let orientation = centre * q;
            let (_, potential) = valley.elastic(&orientation);
            let from_target = valley.angle(&orientation);
            assert!(from_target <= reach(&stiffness, potential) + 1e-9);
            let from_centre = 2.0 * q.imag().norm().atan2(q.w.abs());
            let near = [(centre_wxyz.clone(), from_centre)];
            assert!(
                potential <= held_near(&target_wxyz, &stiffness, &near) * (1.0 + 1e-12) + 1e-15
            );
        }
        // At the centre itself, the valley holds at most its potential there.
        let at_centre = valley.elastic(&centre).1;
        let held = held_near(&target_wxyz, &stiffness, &[(centre_wxyz, 0.0)]);
        assert!(held >= at_centre && held <= energy_range(&stiffness));
        assert!((angle_between(&target_wxyz, &target_wxyz)).abs() < 1e-12);
    }

    /// `2 λmax` of a turned diag(3, 5, 11) is 22 J; of a planar 1 × 1 gain k, 2 k.
    #[test]
    fn energy_range_is_twice_the_largest_stiffness() {
        let (c, s) = (0.6f64, 0.8f64);
        // R diag(3, 11) Rᵀ in the x–y block, 5 about z.
        let k = vec![
            vec![3.0 * c * c + 11.0 * s * s, (3.0 - 11.0) * c * s, 0.0],
            vec![(3.0 - 11.0) * c * s, 3.0 * s * s + 11.0 * c * c, 0.0],
            vec![0.0, 0.0, 5.0],
        ];
        assert!((energy_range(&k) - 22.0).abs() < 1e-12);
        assert_eq!(energy_range(&vec![vec![4.0]]), 8.0);
    }

    /// 1 N·m at 1 deg: k_r = 57.3 N·m/rad; with I = 0.05 kg·m², b_r = √(2 · 57.3 · 0.05)
    /// = 2.394 N·m·s/rad (ζ = b_r / (2 √(k_r I)) = 1/√2); a written damping is kept and
    /// the derivation records that it overrides.
    #[test]
    fn tolerance_gives_the_rotational_gains_of_eqs_32_33() {
        let angle = 1f64.to_radians();
        let mut derivations = Vec::new();
        let (mut k, mut d) = (None, None);
        rotational_tolerance_gains(
            "grip",
            (1.0, angle),
            &mut k,
            &mut d,
            Some(Inertia::Isotropic(0.05)),
            &[1.0, 0.0, 0.0, 0.0],
            3,
            &mut derivations,
        );
        let k_r = 1.0 / angle;
        let b_r = (2.0 * k_r * 0.05f64).sqrt();
        let k = k.unwrap();
        let d = d.unwrap();
        for i in 0..3 {
            assert!((k[i][i] - k_r).abs() < 1e-12);
            assert!((d[i][i] - b_r).abs() < 1e-12);
        }
        assert!(
            (b_r / (2.0 * (k_r * 0.05f64).sqrt()) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15
        );
        assert_eq!(derivations.len(), 2);
        assert_eq!(derivations[1].overridden_by, None);

        let mut derivations = Vec::new();
        let (mut k, mut d) = (None, Some(vec![vec![0.3]]));
        rotational_tolerance_gains(
            "turn",
            (2.0, 0.5),
            &mut k,
            &mut d,
            Some(Inertia::Isotropic(0.05)),
            &[1.0, 0.0, 0.0, 0.0],
            1,
            &mut derivations,
        );
        assert_eq!(k, Some(vec![vec![4.0]]));
        assert_eq!(d, Some(vec![vec![0.3]]));
        assert_eq!(derivations[1].overridden_by, Some(0.3));
    }

    /// One inertia per world axis, I = (0.03, 0.05, 0.08) kg·m², and a target turned
    /// by 40° about (1, 2, 3): the damping in the target's axes D, seen in the world's
    /// (R₀ D R₀ᵀ), is diag(√(2 k_r I_i)) with k_r = 2 N·m/rad, the per-axis eq. (33); and
    /// a turned per-axis stiffness is read about each world axis, (R₀ K R₀ᵀ)_ii.
    #[test]
    fn per_axis_inertia_derives_the_damping_about_each_world_axis() {
        let axes = [0.03, 0.05, 0.08];
        let turn = UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(nalgebra::Vector3::new(1.0, 2.0, 3.0)),
            40f64.to_radians(),
        );
        let q = turn.quaternion();
        let target = [q.w, q.i, q.j, q.k];
        let r0 = turn.to_rotation_matrix().into_inner();
        let world = |d: &Matrix| r0 * to_matrix3(d) * r0.transpose();

        let (mut k, mut d) = (None, None);
        let mut derivations = Vec::new();
        rotational_tolerance_gains(
            "grip",
            (1.0, 0.5),
            &mut k,
            &mut d,
            Some(Inertia::Axes(axes)),
            &target,
            3,
            &mut derivations,
        );
        let seen = world(&d.unwrap());
        for i in 0..3 {
            for j in 0..3 {
                let expected = if i == j {
                    (2.0 * 2.0 * axes[i]).sqrt()
                } else {
                    0.0
                };
                assert!((seen[(i, j)] - expected).abs() < 1e-12, "{seen}");
            }
        }
        assert_eq!(derivations[1].value.len(), 3);

        let written = vec![
            vec![2.0, 0.0, 0.0],
            vec![0.0, 3.0, 0.0],
            vec![0.0, 0.0, 4.0],
        ];
        let (mut k, mut d) = (Some(written.clone()), None);
        rotational_tolerance_gains(
            "grip",
            (1.0, 0.5),
            &mut k,
            &mut d,
            Some(Inertia::Axes(axes)),
            &target,
            3,
            &mut Vec::new(),
        );
        let k_world = world(&written);
        let seen = world(&d.unwrap());
        for i in 0..3 {
            let expected = (2.0 * k_world[(i, i)] * axes[i]).sqrt();
            assert!((seen[(i, i)] - expected).abs() < 1e-12, "{seen}");
        }
    }
}
