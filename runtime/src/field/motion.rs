//! Points moving along a [`program::Path`]: moving valley targets and invaders.

use nalgebra::Vector3;

use crate::program::{Motion, Path};

use super::vector;

/// A path with its timing, ready to be sampled without allocation.
///
/// Lines and polylines are travelled once at constant speed in `time` seconds and
/// the point then rests at the end; a circle is travelled counter-clockwise in the
/// x–y plane once every `time` seconds, starting at `center + (radius, 0, 0)`.
#[derive(Clone, Debug, PartialEq)]
pub struct MovingPoint {
    kind: Kind,
    /// s.
    time: f64,
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    /// Vertices (m, world frame) and the arc length at each, m.
    Polyline {
        points: Vec<Vector3<f64>>,
        arc: Vec<f64>,
    },
    Circle {
        center: Vector3<f64>,
        radius: f64,
    },
}

impl MovingPoint {
    /// Builds the sampler for `motion`.
    pub fn new(motion: &Motion) -> Self {
        let kind = match &motion.path {
            Path::Line { from, to } => polyline(&[vector(from), vector(to)]),
            Path::Polyline { points } => {
                let points: Vec<Vector3<f64>> = points.iter().map(|p| vector(p)).collect();
                polyline(&points)
            }
            Path::Circle { center, radius } => Kind::Circle {
                center: vector(center),
                radius: *radius,
            },
        };
        Self {
            kind,
            time: motion.time,
        }
    }

    /// Position (m) and velocity (m/s) at time `t` s after the motion began, world frame.
    pub fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let t = t.max(0.0);
        match &self.kind {
            Kind::Polyline { points, arc } => {
                let total = *arc.last().unwrap_or(&0.0);
                if points.len() < 2
                    || total <= 0.0
                    || self.time.is_nan()
                    || self.time <= 0.0
                    || t >= self.time
                {
                    let end = points.last().copied().unwrap_or_else(Vector3::zeros);
                    return (end, Vector3::zeros());
                }
                let speed = total / self.time;
                let s = speed * t;
                // The segment holding arc length s (few vertices: a linear scan).
                let mut i = 0;
                while i + 2 < points.len() && arc[i + 1] < s {
                    i += 1;
                }
                let length = arc[i + 1] - arc[i];
                let direction = if length > 0.0 {
                    (points[i + 1] - points[i]) / length
                } else {
                    Vector3::zeros()
                };
                (points[i] + direction * (s - arc[i]), direction * speed)
            }
            Kind::Circle { center, radius } => {
                if self.time.is_nan() || self.time <= 0.0 {
                    return (center + Vector3::new(*radius, 0.0, 0.0), Vector3::zeros());
                }
                let omega = std::f64::consts::TAU / self.time;
                let (sin, cos) = (omega * t).sin_cos();
                (
                    center + Vector3::new(radius * cos, radius * sin, 0.0),
                    Vector3::new(-radius * omega * sin, radius * omega * cos, 0.0),
                )
            }
        }
    }
}

fn polyline(points: &[Vector3<f64>]) -> Kind {
    let mut arc = Vec::with_capacity(points.len());
    let mut length = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            length += (p - points[i - 1]).norm();
        }
        arc.push(length);
    }
    Kind::Polyline {
        points: points.to_vec(),
        arc,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_is_travelled_at_constant_speed_then_rests() {
        let m = MovingPoint::new(&Motion {
            path: Path::Polyline {
                points: vec![vec![0.0, 0.0], vec![3.0, 0.0], vec![3.0, 4.0]],
            },
            time: 7.0,
        });
        let (p, v) = m.at(5.0);
        assert!((p - Vector3::new(3.0, 2.0, 0.0)).norm() < 1e-12);
        assert!((v - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        let (p, v) = m.at(9.0);
        assert_eq!(p, Vector3::new(3.0, 4.0, 0.0));
        assert_eq!(v, Vector3::zeros());
    }

    #[test]
    fn circle_velocity_is_the_derivative_of_position() {
        let m = MovingPoint::new(&Motion {
            path: Path::Circle {
                center: vec![0.4, 0.3],
                radius: 0.1,
            },
            time: 4.0,
        });
        let h = 1e-6;
        let (p, v) = m.at(1.3);
        let fd = (m.at(1.3 + h).0 - m.at(1.3 - h).0) / (2.0 * h);
        assert!((v - fd).norm() < 1e-8);
        assert!(((p - Vector3::new(0.4, 0.3, 0.0)).norm() - 0.1).abs() < 1e-12);
    }
}
