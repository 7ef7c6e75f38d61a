//! Plane geometry for the figures: view boxes, clipping to them, and the outlines of
//! circles, capsules, rounded boxes and ellipses as point lists (m, plot plane).

/// A point of the plot plane, m.
pub type Point = (f64, f64);

/// An axis-aligned box of the plot plane, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Bounds {
    /// The smallest box holding every point; `None` for no (finite) points.
    pub fn around(points: impl IntoIterator<Item = Point>) -> Option<Bounds> {
        let mut bounds: Option<Bounds> = None;
        for (x, y) in points {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            bounds = Some(match bounds {
                None => Bounds {
                    x0: x,
                    x1: x,
                    y0: y,
                    y1: y,
                },
                Some(b) => Bounds {
                    x0: b.x0.min(x),
                    x1: b.x1.max(x),
                    y0: b.y0.min(y),
                    y1: b.y1.max(y),
                },
            });
        }
        bounds
    }

    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// The box grown by `fraction` of its larger side on every edge, and to at least
    /// `minimum` m on each side (so a single point gets a visible box).
    pub fn padded(&self, fraction: f64, minimum: f64) -> Bounds {
        let pad = fraction * self.width().max(self.height());
        let grow = |lo: f64, hi: f64| {
            let (lo, hi) = (lo - pad, hi + pad);
            let short = (minimum - (hi - lo)).max(0.0) / 2.0;
            (lo - short, hi + short)
        };
        let (x0, x1) = grow(self.x0, self.x1);
        let (y0, y1) = grow(self.y0, self.y1);
        Bounds { x0, x1, y0, y1 }
    }

    /// The box grown about its centre so that its aspect matches a plotting area of
    /// `width` × `height` pixels: one metre is as long across as it is up.
    pub fn with_aspect(&self, width: f64, height: f64) -> Bounds {
        let (cx, cy) = ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0);
        let scale = (self.width() / width).max(self.height() / height);
        let (hw, hh) = (scale * width / 2.0, scale * height / 2.0);
        Bounds {
            x0: cx - hw,
            x1: cx + hw,
            y0: cy - hh,
            y1: cy + hh,
        }
    }

    pub fn contains(&self, (x, y): Point) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    /// The corners, counter-clockwise from the lower left.
    pub fn corners(&self) -> Vec<Point> {
        vec![
            (self.x0, self.y0),
            (self.x1, self.y0),
            (self.x1, self.y1),
            (self.x0, self.y1),
        ]
    }
}

/// The part of a polygon where `a·x + b·y ≤ c` (Sutherland–Hodgman, one edge).
pub fn clip_half_plane(polygon: &[Point], (a, b): (f64, f64), c: f64) -> Vec<Point> {
    let inside = |p: &Point| a * p.0 + b * p.1 <= c;
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for (i, p) in polygon.iter().enumerate() {
        let q = &polygon[(i + 1) % polygon.len()];
        if inside(p) {
            out.push(*p);
        }
        if inside(p) != inside(q) {
            let (fp, fq) = (a * p.0 + b * p.1 - c, a * q.0 + b * q.1 - c);
            let s = fp / (fp - fq);
            out.push((p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1)));
        }
    }
    out
}

/// The convex hull of points, counter-clockwise (Andrew's monotone chain).
pub fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross =
        |o: Point, a: Point, b: Point| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut hull: Vec<Point> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let points: Vec<Point> = if pass == 0 {
            p.clone()
        } else {
            p.iter().rev().copied().collect()
        };
        for q in points {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// A polygon clipped to a box (exact for any polygon against the convex box).
pub fn clip_polygon(polygon: &[Point], bounds: &Bounds) -> Vec<Point> {
    let mut out = polygon.to_vec();
    for (normal, c) in [
        ((-1.0, 0.0), -bounds.x0),
        ((1.0, 0.0), bounds.x1),
        ((0.0, -1.0), -bounds.y0),
        ((0.0, 1.0), bounds.y1),
    ] {
        if out.is_empty() {
            break;
        }
        out = clip_half_plane(&out, normal, c);
    }
    out
}

/// A polyline cut to the pieces inside a box, with the crossing points added.
pub fn clip_polyline(line: &[Point], bounds: &Bounds) -> Vec<Vec<Point>> {
    let mut pieces = Vec::new();
    let mut current: Vec<Point> = Vec::new();
    for window in line.windows(2) {
        let (p, q) = (window[0], window[1]);
        match clip_segment(p, q, bounds) {
            Some((a, b)) => {
                if current.last() != Some(&a) {
                    if current.len() > 1 {
                        pieces.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(a);
                }
                current.push(b);
            }
            None => {
                if current.len() > 1 {
                    pieces.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    if line.len() == 1 && bounds.contains(line[0]) {
        pieces.push(line.to_vec());
    }
    pieces
}

/// The part of the segment `p`–`q` inside the box (Liang–Barsky).
fn clip_segment(p: Point, q: Point, bounds: &Bounds) -> Option<(Point, Point)> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (denominator, numerator) in [
        (-dx, p.0 - bounds.x0),
        (dx, bounds.x1 - p.0),
        (-dy, p.1 - bounds.y0),
        (dy, bounds.y1 - p.1),
    ] {
        if denominator == 0.0 {
            if numerator < 0.0 {
                return None;
            }
        } else {
            let t = numerator / denominator;
            if denominator < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    // Ends that are not cut stay bit for bit, so consecutive pieces join exactly.
    let at = |t: f64| match t {
        0.0 => p,
        1.0 => q,
        _ => (p.0 + t * dx, p.1 + t * dy),
    };
    (t0 <= t1).then(|| (at(t0), at(t1)))
}

/// `n` points on a circle, counter-clockwise, closed (the first point repeated).
pub fn circle(center: Point, radius: f64, n: usize) -> Vec<Point> {
    arc(center, radius, 0.0, std::f64::consts::TAU, n)
}

/// Points on an arc from angle `from` to `to` (rad), both ends included.
fn arc(center: Point, radius: f64, from: f64, to: f64, n: usize) -> Vec<Point> {
    let n = n.max(2);
    (0..=n)
        .map(|i| {
            let a = from + (to - from) * i as f64 / n as f64;
            (center.0 + radius * a.cos(), center.1 + radius * a.sin())
        })
        .collect()
}

/// The outline of the points within `radius` of the segment `a`–`b`: a capsule
/// (a circle when the segment is a point).
pub fn capsule(a: Point, b: Point, radius: f64) -> Vec<Point> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    if dx.hypot(dy) < 1e-12 {
        return circle(a, radius, 64);
    }
    let heading = dy.atan2(dx);
    let half = std::f64::consts::FRAC_PI_2;
    let mut outline = arc(b, radius, heading - half, heading + half, 24);
    outline.extend(arc(a, radius, heading + half, heading + 3.0 * half, 24));
    outline
}

/// The outline of the points within `radius` of the box with centre `c` and
/// half-sizes `h`: a rectangle with rounded corners.
pub fn rounded_box(c: Point, h: Point, radius: f64) -> Vec<Point> {
    let half = std::f64::consts::FRAC_PI_2;
    let corners = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    let mut outline = Vec::new();
    for (k, (sx, sy)) in corners.iter().enumerate() {
        let corner = (c.0 + sx * h.0, c.1 + sy * h.1);
        let start = k as f64 * half;
        if radius > 0.0 {
            outline.extend(arc(corner, radius, start, start + half, 8));
        } else {
            outline.push(corner);
        }
    }
    outline
}

/// An ellipse with semi-axes `a` along the unit direction `u` and `b` across it.
pub fn ellipse(center: Point, u: Point, a: f64, b: f64, n: usize) -> Vec<Point> {
    let v = (-u.1, u.0);
    (0..=n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let (ca, sb) = (a * t.cos(), b * t.sin());
            (
                center.0 + ca * u.0 + sb * v.0,
                center.1 + ca * u.1 + sb * v.1,
            )
        })
        .collect()
}

/// Eigen-decomposition of the symmetric 2 × 2 matrix `[[a, b], [b, d]]`: eigenvalues
/// (larger first) and the unit eigenvector of the larger.
pub fn symmetric_eigen(a: f64, b: f64, d: f64) -> ((f64, f64), Point) {
    let mean = (a + d) / 2.0;
    let radius = (((a - d) / 2.0).powi(2) + b * b).sqrt();
    let (large, small) = (mean + radius, mean - radius);
    let angle = 0.5 * (2.0 * b).atan2(a - d);
    ((large, small), (angle.cos(), angle.sin()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_square_to_a_box_keeps_the_overlap() {
        let square = vec![(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        let bounds = Bounds {
            x0: 0.0,
            x1: 2.0,
            y0: 0.0,
            y1: 2.0,
        };
        let clipped = clip_polygon(&square, &bounds);
        let area: f64 = (0..clipped.len())
            .map(|i| {
                let (p, q) = (clipped[i], clipped[(i + 1) % clipped.len()]);
                p.0 * q.1 - q.0 * p.1
            })
            .sum::<f64>()
            / 2.0;
        assert!((area - 1.0).abs() < 1e-12, "area {area}");
    }

    #[test]
    fn a_polyline_leaving_and_entering_splits_in_two() {
        let bounds = Bounds {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        };
        let line = vec![(0.5, 0.5), (0.5, 2.0), (0.8, 2.0), (0.8, 0.5)];
        let pieces = clip_polyline(&line, &bounds);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(0.5, 0.5), (0.5, 1.0)]);
    }

    #[test]
    fn a_closed_outline_inside_the_box_stays_one_piece() {
        let bounds = Bounds {
            x0: -1.0,
            x1: 1.0,
            y0: -1.0,
            y1: 1.0,
        };
        let outline = ellipse((0.1, 0.2), (0.6, 0.8), 0.3, 0.1, 72);
        assert_eq!(clip_polyline(&outline, &bounds).len(), 1);
    }

    #[test]
    fn eigenvectors_of_a_rotated_diagonal_matrix() {
        let ((l1, l2), u) = symmetric_eigen(2.0, 1.0, 2.0);
        assert!((l1 - 3.0).abs() < 1e-12 && (l2 - 1.0).abs() < 1e-12);
        assert!((u.0 - u.1).abs() < 1e-12);
    }

    #[test]
    fn aspect_matches_the_pixels() {
        let b = Bounds {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        }
        .with_aspect(200.0, 100.0);
        assert!((b.width() / b.height() - 2.0).abs() < 1e-12);
        assert!(b.x0 < 0.0 && b.y0 == 0.0);
    }
}
