//! Static equilibrium and traps (Hogan, Fig. 3c): where the summed field
//! holds the end-point at rest near each valley's target, and whether the
//! workspace holds another local minimum where it could be trapped.
//!
//! The fields are the runtime's own (`imp_runtime::field::FieldSet`), so the
//! compiler and the simulator agree on the physics by construction. The
//! search follows the static force (the negative gradient of the summed
//! potential, plus any constant forces) from each start until it stops.

use imp_runtime::field::{FieldSet, FieldState, HillShape, TaskField};
use imp_runtime::program::{Anchor, Field, Phase, Shape, Target, World};
use nalgebra::Vector3;

/// A rest point found by the search.
#[derive(Clone, Debug, PartialEq)]
pub struct RestPoint {
    pub x: Vec<f64>,
}

/// The result for one phase.
#[derive(Clone, Debug, Default)]
pub struct Equilibria {
    /// For each fixed valley target: (valley, target, rest point found from it).
    pub near_targets: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// Rest points farther than `separation` from every target's rest point.
    pub traps: Vec<Vec<f64>>,
}

/// Budget of field evaluations (one primitive's force at one point) for the
/// trap search (every start's descent and the nudged descents of its
/// minimality test together), and another for the searches from the targets
/// together, so that compiling a task with thousands of primitives stays fast.
const EVALUATION_BUDGET: usize = 4_000_000;

/// The fewest steps a descent from a target is given; a phase so large that
/// the budget cannot give every target this many searches from fewer targets.
const MIN_STEPS_NEAR: usize = 50;

/// The fewest steps a descent of the trap search is given; a phase so large
/// that the budget cannot give every start this many searches from a coarser
/// grid of starts (down to one, the middle of the box, and then none).
const MIN_STEPS_TRAP: usize = 20;

/// At most this many distinct valley targets are searched from, per phase.
const MAX_TARGETS: usize = 32;

/// Finds the equilibria of a phase over the box `lo`–`hi`. `None` when the
/// phase has no fixed valley or its fields cannot be built.
pub fn equilibria(
    phase: &Phase,
    world: &World,
    space: usize,
    lo: &[f64],
    hi: &[f64],
    separation: f64,
) -> Option<Equilibria> {
    let invaders: Vec<String> = world.invaders.iter().map(|i| i.name.clone()).collect();
    // The static picture: cartesian fields only, without hills carried by
    // invaders (they pass through) and without moving targets.
    let mut static_phase = phase.clone();
    static_phase.primitives.retain(|p| match &p.field {
        Field::Posture { .. } | Field::Barrier { .. } => false,
        Field::Valley { target, .. } => matches!(target, Target::Fixed(_)),
        Field::Hill { shape, .. } => !matches!(
            shape,
            Shape::Point {
                center: Anchor::Invader(_)
            } | Shape::Sphere {
                center: Anchor::Invader(_),
                ..
            }
        ),
        // At rest a damper with no reference velocity exerts D (0 − 0), exactly
        // zero: leaving it out changes no sum by a bit and saves its evaluation.
        Field::Damper { reference, .. } => reference.iter().any(|r| *r != 0.0),
        _ => true,
    });
    let fields = FieldSet::new(&static_phase, &invaders, &[]).ok()?;
    // Invaders at their starting points; the static picture is at t = 0.
    let invader_positions: Vec<Vector3<f64>> = world
        .invaders
        .iter()
        .map(|i| imp_runtime::field::MovingPoint::new(&i.motion).at(0.0).0)
        .collect();
    let targets: Vec<(String, Vec<f64>)> = phase
        .primitives
        .iter()
        .filter_map(|p| match &p.field {
            Field::Valley {
                target: Target::Fixed(x),
                ..
            } => Some((p.name.clone(), x.clone())),
            _ => None,
        })
        .collect();
    if targets.is_empty() {
        return None;
    }
    // The stiffest valley sets the step: x += F / k is a Newton step for it.
    let k = phase
        .primitives
        .iter()
        .filter_map(|p| match &p.field {
            Field::Valley { stiffness, .. } => Some(
                (0..stiffness.len())
                    .map(|i| stiffness[i][i])
                    .fold(0.0, f64::max),
            ),
            _ => None,
        })
        .fold(0.0, f64::max)
        .max(1e-9);
    let size = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| (b - a).abs())
        .fold(0.0, f64::max)
        .max(1e-3);
    let reach = Reach::new(&fields, space, lo, hi);
    let force = |x: &[f64]| -> Vector3<f64> {
        let mut p = Vector3::zeros();
        for (d, v) in p.iter_mut().zip(x) {
            *d = *v;
        }
        let s = FieldState {
            phase_time: 0.0,
            x: p,
            v: Vector3::zeros(),
            invaders: &invader_positions,
        };
        reach.task_force(&fields, &s)
    };
    // The budget counts every primitive of the phase, though the static
    // picture evaluates fewer: a bound on the work, with the same steps as
    // when every primitive was evaluated.
    let n_fields = phase.primitives.len().max(1);
    // Steepest descent with an adaptive step: the step grows while the force
    // keeps its direction and halves when it reverses (an overshoot), so a
    // stiff hill next to a soft valley neither stalls nor oscillates.
    let descend = |start: &[f64], steps: usize| -> Option<Vec<f64>> {
        let mut x = start.to_vec();
        let mut alpha = 1.0 / k;
        let mut previous: Option<Vector3<f64>> = None;
        let cap = size / 20.0;
        for _ in 0..steps {
            let f = force(&x);
            if let Some(p) = previous {
                if p.dot(&f) < 0.0 {
                    alpha *= 0.5;
                } else {
                    alpha = (alpha * 1.2).min(1e3 / k);
                }
            }
            previous = Some(f);
            let mut step: Vec<f64> = (0..space).map(|i| alpha * f[i]).collect();
            let length = step.iter().map(|s| s * s).sum::<f64>().sqrt();
            if length > cap {
                step.iter_mut().for_each(|s| *s *= cap / length);
            }
            for (xi, si) in x.iter_mut().zip(&step) {
                *xi += si;
            }
            if !x.iter().all(|v| v.is_finite()) {
                return None;
            }
            if length < 1e-10 * size {
                return Some(x);
            }
        }
        // Not settled: no rest point found from here.
        None
    };
    let mut result = Equilibria::default();
    // Valleys sharing a target share its rest point; the search from each
    // distinct target shares the evaluation budget.
    let mut distinct: Vec<(String, Vec<f64>)> = Vec::new();
    for (name, target) in &targets {
        if !distinct.iter().any(|(_, t)| t == target) {
            distinct.push((name.clone(), target.clone()));
        }
    }
    // A phase too large for every target to get `MIN_STEPS_NEAR` steps within
    // the budget is searched from fewer targets (at least one), so that the
    // cost stays linear in the number of primitives.
    let affordable = (EVALUATION_BUDGET / (MIN_STEPS_NEAR * n_fields)).max(1);
    distinct.truncate(MAX_TARGETS.min(affordable));
    let steps_near =
        (EVALUATION_BUDGET / (distinct.len().max(1) * n_fields)).clamp(MIN_STEPS_NEAR, 2_000);
    for (name, target) in &distinct {
        if let Some(rest) = descend(target, steps_near) {
            result
                .near_targets
                .push((name.clone(), target.clone(), rest));
        }
    }
    // Trap search from a grid of starts, within the evaluation budget: each
    // start costs up to 1 + 2·space descents (its own and, when it settles, one
    // from each nudge of the minimality test below). A phase too large for
    // every start to get `MIN_STEPS_TRAP` steps a descent is searched from a
    // coarser grid of starts, and a phase too large for even one start not at all.
    let descents = 1 + 2 * space;
    let mut per_axis: usize = if space == 2 { 9 } else { 5 };
    let affordable = EVALUATION_BUDGET / (MIN_STEPS_TRAP * descents * n_fields);
    while per_axis > 0 && per_axis.pow(space as u32) > affordable {
        per_axis -= 1;
    }
    let starts = per_axis.pow(space as u32);
    let steps =
        (EVALUATION_BUDGET / (starts.max(1) * descents * n_fields)).clamp(MIN_STEPS_TRAP, 2_000);
    let known: Vec<Vec<f64>> = result.near_targets.iter().map(|t| t.2.clone()).collect();
    for i in 0..starts {
        let mut k_index = i;
        let start: Vec<f64> = (0..space)
            .map(|axis| {
                let step = k_index % per_axis;
                k_index /= per_axis;
                lo[axis] + (hi[axis] - lo[axis]) * (step as f64 + 0.5) / per_axis as f64
            })
            .collect();
        let Some(rest) = descend(&start, steps) else {
            continue;
        };
        // A saddle attracts only starts exactly on its stable line: nudged
        // off it, the search runs away. A minimum pulls every nudge back.
        let nudge = 1e-3 * size;
        let is_minimum = (0..2 * space).all(|d| {
            let mut p = rest.clone();
            p[d / 2] += if d % 2 == 0 { nudge } else { -nudge };
            descend(&p, steps).is_some_and(|back| distance(&back, &rest) <= separation)
        });
        if !is_minimum {
            continue;
        }
        let inside = rest
            .iter()
            .zip(lo.iter().zip(hi))
            .all(|(x, (a, b))| *x >= a.min(*b) - 1e-9 && *x <= a.max(*b) + 1e-9);
        let far = |p: &Vec<f64>| distance(p, &rest) > separation;
        if inside && known.iter().all(far) && result.traps.iter().all(far) {
            result.traps.push(rest);
        }
    }
    Some(result)
}

/// Cells per axis of [`Reach`]'s grid over the search box.
const CELLS_2D: usize = 32;
const CELLS_3D: usize = 16;

/// Which of a phase's cartesian fields can push at a point of the search box:
/// a grid of cells over the box, each listing the hills whose force is not
/// zero somewhere in it. A hill pushes only within its radius of its shape
/// (δ < r, [`imp_runtime::field::Hill`]); beyond, its force is exactly
/// `+0.0` in every component, and adding `+0.0` to a sum that starts at
/// `+0.0` changes no bit of it (no sum of such terms is ever `−0.0`). So
/// [`Reach::task_force`] is [`FieldSet::task_force`] to the bit: the same
/// fields in the same order, less hills whose terms are exact zeros.
struct Reach {
    /// The grid's lower corner and cell widths, m, world frame (z of a planar
    /// task: one cell of zero width at 0).
    lo: Vector3<f64>,
    width: Vector3<f64>,
    /// Cells along x, y, z.
    cells: [usize; 3],
    /// The fields evaluated at every point, in program order: all but the
    /// fixed hills.
    always: Vec<usize>,
    /// For each cell, the fixed hills that may push in it, in program order.
    hills: Vec<Vec<usize>>,
}

impl Reach {
    fn new(fields: &FieldSet, space: usize, lo: &[f64], hi: &[f64]) -> Self {
        let per_axis = if space == 2 { CELLS_2D } else { CELLS_3D };
        let cells: [usize; 3] = std::array::from_fn(|i| if i < space { per_axis } else { 1 });
        let corner = |i: usize, pick: fn(f64, f64) -> f64| match (lo.get(i), hi.get(i)) {
            (Some(a), Some(b)) if i < space => pick(*a, *b),
            _ => 0.0,
        };
        let low = Vector3::from_fn(|i, _| corner(i, f64::min));
        let high = Vector3::from_fn(|i, _| corner(i, f64::max));
        let width = Vector3::from_fn(|i, _| (high[i] - low[i]) / cells[i] as f64);
        // Rounding in a hill's distance and in placing a point in its cell is
        // a few units in the last place of the coordinates; a hill is left
        // out of a cell only when it stays this much farther than its radius.
        let scale = low.amax().max(high.amax());
        let mut always = Vec::new();
        let mut hills = vec![Vec::new(); cells.iter().product()];
        for (index, (_, field)) in fields.task.iter().enumerate() {
            let TaskField::Hill(hill) = field else {
                always.push(index);
                continue;
            };
            let fixed = !matches!(
                hill.shape,
                HillShape::Sphere {
                    invader: Some(_),
                    ..
                }
            );
            let finite = low.iter().chain(high.iter()).all(|v| v.is_finite());
            let sized = hill.radius > 0.0 && (hill.radius + shape_scale(&hill.shape)).is_finite();
            if !fixed || !finite || !sized {
                always.push(index);
                continue;
            }
            // The cells of the shape's bounding box grown by its reach (every
            // cell for a half-space), each then tested on its own.
            let margin = 1e-9 * (1.0 + hill.radius + scale + shape_scale(&hill.shape));
            let reach = hill.radius + 2.0 * margin;
            // A hill that cannot push anywhere in the grid (a half-space
            // beyond it, most often) is in no cell.
            if nearest(&hill.shape, &low, &high) >= hill.radius + margin {
                continue;
            }
            let range: [(usize, usize); 3] = std::array::from_fn(|i| {
                let Some((lower, upper)) = bounds(&hill.shape, i) else {
                    return (0, cells[i] - 1);
                };
                let index = |v: f64| {
                    if width[i] > 0.0 {
                        ((v - low[i]) / width[i])
                            .floor()
                            .clamp(0.0, (cells[i] - 1) as f64) as usize
                    } else {
                        0
                    }
                };
                (index(lower - reach), index(upper + reach))
            });
            for kz in range[2].0..=range[2].1 {
                for ky in range[1].0..=range[1].1 {
                    for kx in range[0].0..=range[0].1 {
                        let k = Vector3::new(kx as f64, ky as f64, kz as f64);
                        let a = low + width.component_mul(&k);
                        let b = low + width.component_mul(&k.add_scalar(1.0));
                        // `NaN` compares false: such a hill is kept.
                        let beyond = nearest(&hill.shape, &a, &b) >= hill.radius + margin;
                        if !beyond {
                            hills[(kz * cells[1] + ky) * cells[0] + kx].push(index);
                        }
                    }
                }
            }
        }
        Self {
            lo: low,
            width,
            cells,
            always,
            hills,
        }
    }

    /// The cell holding `x`, if it lies in the grid.
    fn cell(&self, x: &Vector3<f64>) -> Option<usize> {
        let mut cell = 0;
        for i in (0..3).rev() {
            let n = self.cells[i];
            let k = if self.width[i] > 0.0 {
                let k = ((x[i] - self.lo[i]) / self.width[i]).floor();
                if !(k >= 0.0 && k < n as f64) {
                    return None;
                }
                k as usize
            } else if x[i] == self.lo[i] {
                0
            } else {
                return None;
            };
            cell = cell * n + k;
        }
        Some(cell)
    }

    /// [`FieldSet::task_force`] at `s`, bit for bit, without the hills that
    /// cannot push in the cell of `s.x` (every field outside the grid).
    fn task_force(&self, fields: &FieldSet, s: &FieldState) -> Vector3<f64> {
        let Some(cell) = self.cell(&s.x) else {
            return fields.task_force(s);
        };
        let (mut a, mut b) = (
            self.always.iter().peekable(),
            self.hills[cell].iter().peekable(),
        );
        let mut sum = Vector3::zeros();
        // The two lists merged back into program order: the order of the sum.
        loop {
            let next = match (a.peek(), b.peek()) {
                (Some(i), Some(j)) if i < j => a.next(),
                (Some(_), Some(_)) | (None, Some(_)) => b.next(),
                (Some(_), None) => a.next(),
                (None, None) => break,
            };
            if let Some(&index) = next {
                sum += fields.task[index].1.force(s);
            }
        }
        sum
    }
}

/// The extent of a hill's shape along axis `i` (lower, upper), m; `None` for a
/// half-space, which has none.
fn bounds(shape: &HillShape, i: usize) -> Option<(f64, f64)> {
    match shape {
        HillShape::Sphere { center, core, .. } => {
            Some((center[i] - core.abs(), center[i] + core.abs()))
        }
        HillShape::Segment { from, to } => Some((from[i].min(to[i]), from[i].max(to[i]))),
        HillShape::Box { center, half_size } => {
            Some((center[i] - half_size[i], center[i] + half_size[i]))
        }
        HillShape::HalfSpace { .. } => None,
    }
}

/// The largest coordinate magnitude of a hill's shape, m.
fn shape_scale(shape: &HillShape) -> f64 {
    match shape {
        HillShape::Sphere { center, core, .. } => center.amax() + core.abs(),
        HillShape::Segment { from, to } => from.amax().max(to.amax()),
        HillShape::Box { center, half_size } => center.amax() + half_size.amax(),
        HillShape::HalfSpace { through, .. } => through.amax(),
    }
}

/// A lower bound of the signed distance δ of a hill's shape over the box
/// `a`–`b`, m: the distance between the box and the shape's own bounding box
/// (the shape itself for a sphere), or for a half-space the least of n·(x − p)
/// over the box. `NaN` or `−∞` where no bound is known.
fn nearest(shape: &HillShape, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let apart = |lower: Vector3<f64>, upper: Vector3<f64>| {
        Vector3::from_fn(|i, _| (a[i] - upper[i]).max(lower[i] - b[i]).max(0.0)).norm()
    };
    match shape {
        HillShape::Sphere { center, core, .. } => apart(*center, *center) - core,
        HillShape::Segment { from, to } => apart(from.inf(to), from.sup(to)),
        HillShape::Box { center, half_size } => apart(center - half_size, center + half_size),
        HillShape::HalfSpace { normal, through } => {
            let middle = (a + b) / 2.0;
            let half = (b - a) / 2.0;
            normal.dot(&(middle - through)) - normal.abs().dot(&half)
        }
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::program::{Location, Primitive};
    use proptest::prelude::*;

    fn phase(fields: Vec<Field>) -> Phase {
        Phase::new(
            "p",
            fields
                .into_iter()
                .enumerate()
                .map(|(i, field)| Primitive {
                    name: format!("f{i}"),
                    field,
                    location: Location::default(),
                })
                .collect(),
        )
    }

    /// Hills of every fixed shape around `(x, y, z)` (z dropped for a planar
    /// task), each small against the box, between valleys and a bias force
    /// whose terms the hills' zeros would otherwise fall between.
    fn hills(space: usize, at: &[(f64, f64, f64, f64)]) -> Phase {
        let v = |x: f64, y: f64, z: f64| {
            let mut p = vec![x, y, z];
            p.truncate(space);
            p
        };
        let mut fields = vec![];
        for (i, &(x, y, z, r)) in at.iter().enumerate() {
            let k = 100.0 + i as f64;
            fields.push(Field::Valley {
                target: Target::Fixed(v(x, y, z)),
                stiffness: (0..space)
                    .map(|a| (0..space).map(|b| if a == b { k } else { 0.0 }).collect())
                    .collect(),
                damping: None,
                bound: None,
            });
            let shape = match i % 5 {
                0 => Shape::Point {
                    center: Anchor::Fixed(v(x, y, z)),
                },
                1 => Shape::Sphere {
                    center: Anchor::Fixed(v(x, y, z)),
                    core: r / 3.0,
                },
                2 => Shape::Segment {
                    from: v(x, y, z),
                    to: v(x + r, y - r / 2.0, z),
                },
                3 => Shape::Box {
                    center: v(x, y, z),
                    size: v(r, 2.0 * r, r),
                },
                _ => Shape::HalfSpace {
                    normal: v(0.6, -0.8, 0.0),
                    through: v(x, y, z),
                },
            };
            fields.push(Field::Hill {
                shape,
                radius: r,
                height: 0.3,
            });
            fields.push(Field::Bias {
                force: v(1e-3 * i as f64, -0.7, 0.1),
            });
        }
        phase(fields)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// The grid leaves out only hills whose force is exactly zero where it
        /// is asked: its sum is the full sum of every field, to the bit, at
        /// points inside the box, on its cells' borders and outside it.
        #[test]
        fn the_grid_sum_is_the_full_sum_to_the_bit(
            space in 2usize..=3,
            at in prop::collection::vec((0.1..0.9f64, 0.0..0.6f64, -0.3..0.3f64, 0.002..0.08f64), 1..40),
            points in prop::collection::vec((-0.1..1.1f64, -0.1..0.7f64, -0.4..0.4f64, 0usize..3), 100),
        ) {
            let (lo, hi) = ([0.1, 0.0, -0.3], [0.9, 0.6, 0.3]);
            let fields = FieldSet::new(&hills(space, &at), &[], &[]).unwrap();
            let reach = Reach::new(&fields, space, &lo[..space], &hi[..space]);
            let cells = if space == 2 { CELLS_2D } else { CELLS_3D } as f64;
            for &(x, y, z, snap) in &points {
                let mut p = Vector3::new(x, y, if space == 3 { z } else { 0.0 });
                // Some points on a cell's border along x, where placing them
                // in a cell rounds.
                if snap > 0 {
                    let w = (hi[0] - lo[0]) / cells;
                    p[0] = lo[0] + w * ((p[0] - lo[0]) / w).round();
                }
                let s = FieldState { phase_time: 0.0, x: p, v: Vector3::zeros(), invaders: &[] };
                let (grid, full) = (reach.task_force(&fields, &s), fields.task_force(&s));
                for i in 0..3 {
                    prop_assert_eq!(grid[i].to_bits(), full[i].to_bits(), "at {:?}", p);
                }
            }
        }
    }

    /// The grid does leave hills out: without that, the test above could not
    /// fail for a grid that kept every hill everywhere.
    #[test]
    fn far_hills_are_left_out_of_a_cell() {
        let at = [(0.2, 0.1, 0.0, 0.01), (0.8, 0.5, 0.0, 0.01)];
        let fields = FieldSet::new(&hills(2, &at), &[], &[]).unwrap();
        let reach = Reach::new(&fields, 2, &[0.1, 0.0], &[0.9, 0.6]);
        let near_first = reach.cell(&Vector3::new(0.2, 0.1, 0.0)).unwrap();
        // Fields: valley 0, point hill 1, bias 2, valley 3, sphere hill 4, bias 5.
        assert_eq!(reach.always, vec![0, 2, 3, 5]);
        assert_eq!(reach.hills[near_first], vec![1]);
    }
}
