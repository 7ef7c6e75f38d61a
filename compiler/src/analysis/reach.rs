//! Reachability: every target and path point lies within the arm's reach,
//! not within a margin of its boundary (where a planar arm is singular), and
//! with its joints inside their ranges (a two-link planar arm in closed form
//! here, every other arm by the branch and bound of `ranges.rs`).

use imp_grammar::ast::Span;
use imp_runtime::program::*;
use nalgebra::Vector3;

use super::Sink;
use super::common::{apart, distance, vector};
use super::ranges::Ranges;
use crate::diag::Diag;
use crate::task::RobotInfo;

pub(crate) fn target_points(t: &Target) -> Vec<Vec<f64>> {
    match t {
        Target::Fixed(x) => vec![x.clone()],
        Target::Moving(m) => path_points(&m.path),
    }
}

/// The points whose joint ranges are checked: [`target_points`], except that a
/// spline's are 32 points of its curve per knot interval. A joint range is no convex
/// condition on the place, so a hull's control points (off the curve) would not
/// enclose it either: along a spline the joint ranges are still sampled.
fn range_points(t: &Target) -> Vec<Vec<f64>> {
    match t {
        Target::Moving(Motion {
            path: Path::Spline { points },
            ..
        }) => imp_runtime::field::spline_curve(points, 32),
        _ => target_points(t),
    }
}

/// Points that bound a path: its vertices, or a circle's extreme points.
fn path_points(p: &Path) -> Vec<Vec<f64>> {
    match p {
        Path::Line { from, to } => vec![from.clone(), to.clone()],
        Path::Polyline { points } | Path::MinimumJerk { points } => points.clone(),
        // A spline may bulge beyond its points: the control points of its Bézier
        // pieces, whose convex hulls enclose the curve (every convex function of
        // the place, such as a distance or a quadratic energy, is at most its
        // largest value at them).
        Path::Spline { points } => spline_hull(points),
        Path::Circle { center, radius } => {
            let mut pts = Vec::new();
            for (dx, dy) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let mut q = center.clone();
                q[0] += dx * radius;
                if q.len() > 1 {
                    q[1] += dy * radius;
                }
                pts.push(q);
            }
            pts
        }
    }
}

/// Depth of [`spline_hull`]'s subdivision: each knot interval in 16 pieces, whose
/// control points lie within (1/16)² of the bulge of the curve.
const HULL_DEPTH: usize = 4;

/// The control points of the Bézier pieces of `spline(points)`, each knot interval
/// split [`HULL_DEPTH`] times (m): the union of the pieces' convex hulls encloses the
/// curve, so a convex function's largest value over the curve is at most its largest
/// value at these points.
fn spline_hull(points: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = points.iter().map(Vec::len).max().unwrap_or(0).min(3);
    let mut pieces = imp_runtime::field::spline_beziers(points);
    for _ in 0..HULL_DEPTH {
        pieces = pieces
            .iter()
            .flat_map(|b| {
                let (l, r) = imp_runtime::field::split_bezier(b);
                [l, r]
            })
            .collect();
    }
    pieces
        .iter()
        .flat_map(|b| b.iter().map(|q| q.as_slice()[..n].to_vec()))
        .collect()
}

/// Pieces [`spline_max`] examines per curve before it settles for its bound.
const SPLINE_BUDGET: usize = 20_000;

/// The largest value of `f` over the whole curve of `spline(points)` (m, world
/// frame), enclosed, not sampled: `bound` gives an upper bound of `f` over a Bézier
/// piece (over the convex hull of its control points), and pieces are split (de
/// Casteljau) while their bound exceeds the largest value found at a point of the
/// curve (a piece's ends and middle) by more than 1e-12 m, or until
/// [`SPLINE_BUDGET`] pieces were examined. Returns an upper bound of the maximum and
/// a point of the curve: where `f` is largest among the points examined, or, where
/// the bound is not settled within the budget, the first point of the piece that
/// holds the bound.
pub(crate) fn spline_max(
    points: &[Vec<f64>],
    f: &dyn Fn(&Vector3<f64>) -> f64,
    bound: &dyn Fn(&[Vector3<f64>; 4]) -> f64,
) -> (f64, Vector3<f64>) {
    let mut pending = imp_runtime::field::spline_beziers(points);
    let Some(first) = pending.first() else {
        let last = points.last().map_or_else(Vector3::zeros, |p| {
            Vector3::from_fn(|i, _| p.get(i).copied().unwrap_or(0.0))
        });
        return (f(&last), last);
    };
    let mut best = (f(&first[0]), first[0]);
    let consider = |q: Vector3<f64>, best: &mut (f64, Vector3<f64>)| {
        let v = f(&q);
        if v > best.0 {
            *best = (v, q);
        }
    };
    for b in &pending {
        consider(b[3], &mut best);
    }
    let mut unsettled: Option<(f64, Vector3<f64>)> = None;
    let mut examined = 0;
    while let Some(piece) = pending.pop() {
        let upper = bound(&piece);
        if upper <= best.0 + 1e-12 {
            continue;
        }
        examined += 1;
        if examined > SPLINE_BUDGET || !upper.is_finite() {
            if unsettled.is_none_or(|u| upper > u.0) {
                unsettled = Some((upper, piece[0]));
            }
            continue;
        }
        let (l, r) = imp_runtime::field::split_bezier(&piece);
        consider(l[3], &mut best);
        pending.push(l);
        pending.push(r);
    }
    // Every piece left was within 1e-12 m of the best value found.
    let settled = (best.0 + 1e-12, best.1);
    match unsettled {
        Some(u) if u.0 > settled.0 => u,
        _ => settled,
    }
}

fn distance_range(t: &Target, c: &[f64]) -> ((f64, Vec<f64>), (f64, Vec<f64>)) {
    let segment_nearest = |a: &[f64], b: &[f64]| -> Vec<f64> {
        let ab: Vec<f64> = b.iter().zip(a).map(|(x, y)| x - y).collect();
        let len2: f64 = ab.iter().map(|x| x * x).sum();
        let t = if len2 > 0.0 {
            (c.iter()
                .zip(a)
                .zip(&ab)
                .map(|((ci, ai), d)| (ci - ai) * d)
                .sum::<f64>()
                / len2)
                .clamp(0.0, 1.0)
        } else {
            0.0
        };
        a.iter().zip(&ab).map(|(ai, d)| ai + t * d).collect()
    };
    let mut near = (f64::INFINITY, Vec::new());
    let mut far = (f64::NEG_INFINITY, Vec::new());
    let mut consider = |p: Vec<f64>| {
        let d = distance(&p, c);
        if d < near.0 {
            near = (d, p.clone());
        }
        if d > far.0 {
            far = (d, p);
        }
    };
    match t {
        Target::Fixed(x) => consider(x.clone()),
        Target::Moving(m) => match &m.path {
            Path::Line { from, to } => {
                consider(from.clone());
                consider(to.clone());
                consider(segment_nearest(from, to));
            }
            Path::Polyline { points } | Path::MinimumJerk { points } => {
                for w in points.windows(2) {
                    consider(w[0].clone());
                    consider(w[1].clone());
                    consider(segment_nearest(&w[0], &w[1]));
                }
            }
            Path::Spline { points } => {
                // The farthest and the nearest the curve comes, enclosed: a
                // piece is at most as far as its farthest control point, and at
                // least as near as its first point less the radius of the ball
                // around it that holds its hull.
                let n = c.len();
                let dist = |q: &Vector3<f64>| distance(&q.as_slice()[..n], c);
                let (far_d, far_p) =
                    spline_max(points, &dist, &|b| b.iter().map(dist).fold(0.0, f64::max));
                let (near_d, near_p) = spline_max(points, &|q| -dist(q), &|b| {
                    let radius = b.iter().map(|q| (q - b[0]).norm()).fold(0.0, f64::max);
                    radius - dist(&b[0])
                });
                let point = |q: Vector3<f64>| q.as_slice()[..n].to_vec();
                near = (-near_d, point(near_p));
                far = (far_d, point(far_p));
            }
            Path::Circle { center, radius } => {
                // The circle lies in the horizontal plane through its centre:
                // its nearest and farthest points lie along the horizontal
                // direction from `c` to the centre.
                let (dx, dy) = (
                    center[0] - c[0],
                    center.get(1).copied().unwrap_or(0.0) - c.get(1).copied().unwrap_or(0.0),
                );
                let h = (dx * dx + dy * dy).sqrt();
                let (ux, uy) = if h > 0.0 {
                    (dx / h, dy / h)
                } else {
                    (1.0, 0.0)
                };
                for sign in [-1.0, 1.0] {
                    let mut p = center.clone();
                    p[0] += sign * radius * ux;
                    if p.len() > 1 {
                        p[1] += sign * radius * uy;
                    }
                    consider(p);
                }
            }
        },
    }
    (near, far)
}

/// E0507 for a target beyond the arm's reach or inside its inner limit, or
/// one the joints' ranges rule out (the two-link planar arm in closed form,
/// every other arm by [`Ranges`]); E0531 near the boundary of a planar arm's
/// reach.
pub(crate) fn check_reachable(
    lw: &mut Sink,
    info: &RobotInfo,
    ranges: &mut Option<Ranges>,
    name: &str,
    t: &Target,
    span: Span,
) {
    let ((near, near_point), (far, far_point)) = distance_range(t, &info.center);
    let (inner, outer) = info.reach;
    let tol = 1e-9 * outer.max(1.0);
    let (what, limit, r, p) = if far > outer + tol {
        ("beyond the arm's reach", outer, far, far_point)
    } else if near < inner - tol {
        ("inside the arm's inner limit", inner, near, near_point)
    } else {
        if let RobotSpec::Planar { links, base, .. } = &info.spec {
            planar_margins(
                lw,
                name,
                links,
                (near, &near_point),
                (far, &far_point),
                info,
                span,
            );
            if links.len() == 2 {
                for p in range_points(t) {
                    two_link_ranges(lw, name, links, base, &p, span);
                }
                return;
            }
        }
        if let Some(ranges) = ranges {
            for p in range_points(t) {
                ranges.check(lw, name, &p, span);
            }
        }
        return;
    };
    let (distance, limit) = apart(r, limit);
    lw.diags.push(Diag::Unreachable {
        name: name.to_string(),
        point: vector(&p, "m"),
        distance,
        what,
        limit,
        center: vector(&info.center, "m"),
        span,
    });
}

/// How close to the boundary of a planar arm's reach a target may be, as a
/// fraction of the outer reach.
pub(crate) const REACH_MARGIN: f64 = 0.01;

/// E0531: a target within [`REACH_MARGIN`] of the outer reach (the arm
/// stretched straight) or of a nonzero inner reach (folded back on itself):
/// both are singular configurations of a planar chain, J loses rank.
fn planar_margins(
    lw: &mut Sink,
    name: &str,
    links: &[PlanarLinkSpec],
    (near, near_point): (f64, &[f64]),
    (far, far_point): (f64, &[f64]),
    info: &RobotInfo,
    span: Span,
) {
    let (inner, outer) = info.reach;
    let margin = REACH_MARGIN * outer;
    let (gap, boundary, pose, p) = if outer - far < margin {
        (
            outer - far,
            "outer boundary",
            "stretched straight",
            far_point,
        )
    } else if inner > 0.0 && near - inner < margin && links.len() > 1 {
        (
            near - inner,
            "inner boundary",
            "folded back on itself",
            near_point,
        )
    } else {
        return;
    };
    lw.diags.push(Diag::NearSingular {
        name: name.to_string(),
        point: vector(p, "m"),
        gap: crate::number::quantity(gap.max(0.0), "m"),
        boundary,
        pose,
        margin: crate::number::quantity(margin, "m"),
        span,
    });
}

/// E0507 for a two-link planar arm: the target needs the elbow at ±θ₂,
/// cos θ₂ = (r² − l₁² − l₂²) / (2 l₁ l₂), and the shoulder at
/// θ₁ = atan2(y, x) − atan2(l₂ sin θ₂, l₁ + l₂ cos θ₂) (up to whole turns);
/// when neither elbow solution has both joints inside their ranges, the joint
/// that rules them out is named.
fn two_link_ranges(
    lw: &mut Sink,
    name: &str,
    links: &[PlanarLinkSpec],
    base: &[f64; 3],
    p: &[f64],
    span: Span,
) {
    use std::f64::consts::{PI, TAU};
    let (l1, l2) = (links[0].length, links[1].length);
    let (x, y) = (p[0] - base[0], p.get(1).copied().unwrap_or(0.0) - base[1]);
    let c = ((x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let elbow = c.acos();
    let inside = |q: f64, range: Option<(f64, f64)>| {
        range.is_none_or(|(lo, hi)| {
            let tol = 1e-9;
            [-TAU, 0.0, TAU]
                .iter()
                .any(|k| q + k >= lo.min(hi) - tol && q + k <= lo.max(hi) + tol)
        })
    };
    let mut elbow_fits = false;
    let mut shoulder_needs = Vec::new();
    for q2 in [elbow, -elbow] {
        if !inside(q2, links[1].range) {
            continue;
        }
        elbow_fits = true;
        let q1 = y.atan2(x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
        // The shoulder angle in (−π, π].
        let q1 = q1 - TAU * ((q1 + PI) / TAU).ceil() + TAU;
        if inside(q1, links[0].range) {
            return;
        }
        shoulder_needs.push(q1);
    }
    let degrees = |q: f64| format!("{}°", crate::number::number(q.to_degrees()));
    let show_range = |r: Option<(f64, f64)>| {
        r.map_or_else(String::new, |(lo, hi)| {
            format!("({}, {})", degrees(lo), degrees(hi))
        })
    };
    let joint = |i: usize| {
        if links[i].name.is_empty() {
            format!("{}", i + 1)
        } else {
            links[i].name.clone()
        }
    };
    let (j, needed, range) = if elbow_fits {
        let needed: Vec<String> = shoulder_needs.iter().map(|q| degrees(*q)).collect();
        (joint(0), needed.join(" or "), show_range(links[0].range))
    } else {
        (
            joint(1),
            format!("±{}", degrees(elbow)),
            show_range(links[1].range),
        )
    };
    lw.diags.push(Diag::JointRange {
        name: name.to_string(),
        point: vector(p, "m"),
        joint: j,
        needed,
        range,
        span,
    });
}
