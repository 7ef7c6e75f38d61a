//! `limit force F`: the summed elastic field force of each phase is proved to
//! stay within F at every point of the workspace, or the task is refused.

use std::cell::RefCell;
use std::collections::HashMap;
use std::hash::{DefaultHasher, Hash, Hasher};

use imp_grammar::ast::Span;
use imp_runtime::program::{Expr as E, *};

use super::Lowered;
use super::common::{Region, apart, distance, hill_peak_force, norm, number};
use super::definiteness::largest_eigenvalue;
use super::reach::target_points;
use crate::diag::Diag;
use crate::prove::{self, Budget, Objective, PolyObjective};

/// Boxes the branch and bound may enclose per user field.
const FORCE_BUDGET: Budget = Budget { boxes: 4_000 };

/// The rigorous bounds of |F| of the user fields of one analysis, by their
/// expressions and region: each field's branch and bound runs once per
/// compile, whichever bound (energy, dissipation, start, `limit force`) and
/// whichever phase asks first.
#[derive(Default)]
pub(crate) struct ForceBounds {
    known: RefCell<HashMap<u64, Vec<Known>>>,
}

/// One settled bound: the field's components, the region, the bound (N).
struct Known {
    force: Vec<E>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    bound: f64,
}

impl ForceBounds {
    /// A rigorous upper bound of |F(x)| over the region for a force given
    /// per component, N (+∞ where it cannot be bounded).
    pub(crate) fn max_force(&self, force: &[E], region: &Region) -> f64 {
        let key = key(force, region);
        if let Some(k) = self.known.borrow().get(&key).and_then(|all| {
            all.iter()
                .find(|k| k.force == force && k.lo == region.lo && k.hi == region.hi)
        }) {
            return k.bound;
        }
        let bound = max_force(force, region);
        self.known.borrow_mut().entry(key).or_default().push(Known {
            force: force.to_vec(),
            lo: region.lo.clone(),
            hi: region.hi.clone(),
            bound,
        });
        bound
    }
}

/// A hash of a field's expressions and region, walked with an explicit
/// stack (expression depth is the user's).
fn key(force: &[E], region: &Region) -> u64 {
    let mut h = DefaultHasher::new();
    for x in region.lo.iter().chain(&region.hi) {
        x.to_bits().hash(&mut h);
    }
    region.time.to_bits().hash(&mut h);
    let mut stack: Vec<&E> = force.iter().rev().collect();
    while let Some(e) = stack.pop() {
        std::mem::discriminant(e).hash(&mut h);
        match e {
            E::Const(c) => c.to_bits().hash(&mut h),
            E::Var(v) => std::mem::discriminant(v).hash(&mut h),
            E::Neg(a) => stack.push(a),
            E::Pow(a, p) => {
                p.to_bits().hash(&mut h);
                stack.push(a);
            }
            E::Add(a, b) | E::Sub(a, b) | E::Mul(a, b) | E::Div(a, b) => {
                stack.push(b);
                stack.push(a);
            }
            E::Call(f, args) => {
                std::mem::discriminant(f).hash(&mut h);
                args.len().hash(&mut h);
                stack.extend(args.iter().rev());
            }
        }
    }
    h.finish()
}

#[cfg(test)]
thread_local! {
    /// Branch and bounds of |F| run on this thread, for the test that each
    /// field's runs once.
    pub(crate) static MAX_FORCE_RUNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// A rigorous upper bound of |F(x)| over the region for a force given per
/// component, N (+∞ where it cannot be bounded). Callers ask through
/// [`ForceBounds`], which runs it once per field.
fn max_force(force: &[E], region: &Region) -> f64 {
    #[cfg(test)]
    MAX_FORCE_RUNS.with(|n| n.set(n.get() + 1));
    let squares = force
        .iter()
        .map(|f| E::Pow(Box::new(f.clone()), 2.0))
        .reduce(|a, b| E::Add(Box::new(a), Box::new(b)));
    let Some(squares) = squares else { return 0.0 };
    let norm = E::Call(Func::Sqrt, vec![squares]);
    let b = prove::restrict(region.states(&[], &[]), &[&norm]);
    let Ok(f) = PolyObjective::new(&norm) else {
        return f64::INFINITY;
    };
    let centre = f.at(&b.map(|i| i.mid())).abs();
    let scale = if centre.is_finite() && centre > 0.0 {
        centre
    } else {
        1.0
    };
    let m = prove::maximize(&f, &b, 1e-3 * scale, FORCE_BUDGET);
    let upper = m.upper.max(m.lower);
    if upper.is_nan() { f64::INFINITY } else { upper }
}

/// The largest elastic force each primitive of a phase can exert anywhere in
/// the region, N: a valley its `bound`, or its largest stiffness eigenvalue
/// times the farthest distance from its target; a hill its peak force; a
/// potential or force field the interval bound of |F|; a bias force its size.
/// Dampers (velocity-dependent) and joint-space fields (torques) are not
/// end-point field forces and contribute nothing.
pub(crate) fn force_parts(
    lowered: &[Lowered<'_>],
    region: &Region,
    forces: &ForceBounds,
) -> Vec<(String, f64)> {
    let corners = region.corners();
    lowered
        .iter()
        .map(|l| {
            (
                l.primitive.name.clone(),
                primitive_force(&l.primitive.field, region, &corners, forces),
            )
        })
        .filter(|p| p.1 > 0.0)
        .collect()
}

/// The largest elastic force one field can exert anywhere in the region, N
/// (see [`force_parts`]); `corners` are the region's.
pub(crate) fn primitive_force(
    field: &Field,
    region: &Region,
    corners: &[Vec<f64>],
    forces: &ForceBounds,
) -> f64 {
    match field {
        Field::Valley {
            target,
            stiffness,
            bound,
            ..
        } => {
            let d = corners
                .iter()
                .map(|c| farthest(target, c))
                .fold(0.0, f64::max);
            let linear = largest_eigenvalue(stiffness) * d;
            bound.map_or(linear, |b| b.min(linear))
        }
        Field::Hill {
            shape,
            height,
            radius,
        } => hill_peak_force(shape, *height, *radius),
        Field::Potential { force, .. } | Field::ForceField { force } => {
            forces.max_force(force, region)
        }
        Field::Bias { force } => norm(force),
        _ => 0.0,
    }
}

/// The farthest a valley's target gets from a point, m: a fixed target's
/// distance, a line's or polyline's farthest vertex (distance to a point is
/// convex along a segment), a circle's centre distance plus its radius.
pub(crate) fn farthest(target: &Target, c: &[f64]) -> f64 {
    match target {
        Target::Moving(m) => match &m.path {
            Path::Circle { center, radius } => distance(c, center) + radius,
            _ => target_points(target)
                .iter()
                .map(|t| distance(c, t))
                .fold(0.0, f64::max),
        },
        Target::Fixed(t) => distance(c, t),
    }
}

/// E0530 when the summed bound of a phase's field forces exceeds the limit:
/// |Σ Fᵢ| ≤ Σ max |Fᵢ|, so a sum within the limit is a proof.
pub(crate) fn check_force_limit(
    diags: &mut Vec<Diag>,
    phase: &Phase,
    lowered: &[Lowered<'_>],
    region: &Region,
    limit: f64,
    limit_span: Span,
    forces: &ForceBounds,
) {
    let parts = force_parts(lowered, region, forces);
    let total: f64 = parts.iter().map(|p| p.1).sum();
    if total <= limit * (1.0 + 1e-9) {
        return;
    }
    let Some((name, most)) = parts.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return;
    };
    let span = lowered
        .iter()
        .find(|l| &l.primitive.name == name)
        .map_or(limit_span, |l| l.head);
    let (bound, limit) = apart(total, limit);
    diags.push(Diag::ForceLimit {
        phase: phase.name.clone(),
        bound,
        limit,
        dominant: name.clone(),
        contribution: number(*most),
        span,
        limit_span,
    });
}

#[cfg(test)]
mod tests {
    use super::MAX_FORCE_RUNS;

    /// A force field in a task of two phases, with damping (the dissipation
    /// bound), a declared start (the start's energy) and `limit force`: every
    /// bound reads |F| of the one field, and its branch and bound runs once.
    #[test]
    fn a_fields_force_bound_is_computed_once_per_compile() {
        let task = "task t {
    field pull force -(50 N/m) * (p - (0.5 m, 0.3 m))
    damper d 40 N*s/m
    phase first for 1 s {
        valley a at (0.5 m, 0.3 m) stiffness 100 N/m
    }
    phase second {
        valley b at (0.45 m, 0.3 m) stiffness 100 N/m
    }
    limit force 500 N
}

world {
    start q (30 deg, 60 deg)
}
";
        let source = &format!("{}\n{task}", crate::preamble::PLANAR_ARM);
        let before = MAX_FORCE_RUNS.with(std::cell::Cell::get);
        let compiled = crate::compile(source, "t.imp", &crate::NoFiles);
        assert!(!compiled.has_errors(), "{:?}", compiled.diags);
        let runs = MAX_FORCE_RUNS.with(std::cell::Cell::get) - before;
        assert_eq!(runs, 1, "the one field's |F| was bounded {runs} times");
    }
}
