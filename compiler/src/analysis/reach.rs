//! Reachability: every target and path point lies within the arm's reach.

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::Sink;
use super::common::{apart, distance, show};
use crate::diag::Diag;
use crate::task::RobotInfo;

pub(crate) fn target_points(t: &Target) -> Vec<Vec<f64>> {
    match t {
        Target::Fixed(x) => vec![x.clone()],
        Target::Moving(m) => path_points(&m.path),
    }
}

/// Points that bound a path: its vertices, or a circle's extreme points.
fn path_points(p: &Path) -> Vec<Vec<f64>> {
    match p {
        Path::Line { from, to } => vec![from.clone(), to.clone()],
        Path::Polyline { points } => points.clone(),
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
            Path::Polyline { points } => {
                for w in points.windows(2) {
                    consider(w[0].clone());
                    consider(w[1].clone());
                    consider(segment_nearest(&w[0], &w[1]));
                }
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

pub(crate) fn check_reachable(lw: &mut Sink, info: &RobotInfo, name: &str, t: &Target, span: Span) {
    let ((near, near_point), (far, far_point)) = distance_range(t, &info.center);
    let (inner, outer) = info.reach;
    let tol = 1e-9 * outer.max(1.0);
    let (what, limit, r, p) = if far > outer + tol {
        ("beyond the arm's reach", outer, far, far_point)
    } else if near < inner - tol {
        ("inside the arm's inner limit", inner, near, near_point)
    } else {
        return;
    };
    let (distance, limit) = apart(r, limit);
    lw.diags.push(Diag::Unreachable {
        name: name.to_string(),
        point: show(&p, "m"),
        distance,
        what,
        limit,
        center: show(&info.center, "m"),
        span,
    });
}
