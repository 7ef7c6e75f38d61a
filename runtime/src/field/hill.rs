//! The hill: a bounded repulsive field, zero beyond its radius (Fig. 3b).

use nalgebra::Vector3;

use super::{FieldError, FieldState, vector};
use crate::program::{Anchor, Shape};

/// The shape a hill repels from, resolved: invaders by index.
#[derive(Clone, Debug, PartialEq)]
pub enum HillShape {
    /// d = |x − c| − core; `invader` carries the centre when set. m, world frame.
    Sphere {
        center: Vector3<f64>,
        invader: Option<usize>,
        core: f64,
    },
    /// d = distance to the segment from `from` to `to`, m.
    Segment {
        from: Vector3<f64>,
        to: Vector3<f64>,
    },
    /// d = distance to the axis-aligned box (zero inside), m.
    Box {
        center: Vector3<f64>,
        half_size: Vector3<f64>,
    },
    /// d = n · (x − p), zero behind the plane; n a unit vector.
    HalfSpace {
        normal: Vector3<f64>,
        through: Vector3<f64>,
    },
}

/// `U = h (1 − s²)²` for `s = d / r < 1`, zero beyond, with d the distance from
/// the shape: C¹, zero force beyond the radius, peak force `8 h / (3√3 r)` at
/// `s = 1/√3`. The force is `−∇U = 4 h s (1 − s²) / r · ∇d`.
#[derive(Clone, Debug, PartialEq)]
pub struct Hill {
    pub shape: HillShape,
    /// r, m.
    pub radius: f64,
    /// h, J.
    pub height: f64,
}

impl Hill {
    /// Builds the hill, resolving an invader anchor to its index in `invaders`.
    ///
    /// # Errors
    ///
    /// [`FieldError::UnknownInvader`] for an anchor naming no invader.
    pub fn new(
        shape: &Shape,
        radius: f64,
        height: f64,
        invaders: &[String],
    ) -> Result<Self, FieldError> {
        let anchor = |a: &Anchor| -> Result<(Vector3<f64>, Option<usize>), FieldError> {
            match a {
                Anchor::Fixed(c) => Ok((vector(c), None)),
                Anchor::Invader(name) => invaders
                    .iter()
                    .position(|n| n == name)
                    .map(|i| (Vector3::zeros(), Some(i)))
                    .ok_or_else(|| FieldError::UnknownInvader { name: name.clone() }),
            }
        };
        let shape = match shape {
            Shape::Point { center } => {
                let (center, invader) = anchor(center)?;
                HillShape::Sphere {
                    center,
                    invader,
                    core: 0.0,
                }
            }
            Shape::Sphere { center, core } => {
                let (center, invader) = anchor(center)?;
                HillShape::Sphere {
                    center,
                    invader,
                    core: *core,
                }
            }
            Shape::Segment { from, to } => HillShape::Segment {
                from: vector(from),
                to: vector(to),
            },
            Shape::Box { center, size } => HillShape::Box {
                center: vector(center),
                half_size: vector(size) / 2.0,
            },
            Shape::HalfSpace { normal, through } => HillShape::HalfSpace {
                normal: vector(normal)
                    .try_normalize(0.0)
                    .unwrap_or_else(Vector3::zeros),
                through: vector(through),
            },
        };
        Ok(Self {
            shape,
            radius,
            height,
        })
    }

    /// Whether the hill moves with an invader (an active source).
    pub fn is_moving(&self) -> bool {
        matches!(
            self.shape,
            HillShape::Sphere {
                invader: Some(_),
                ..
            }
        )
    }

    /// The distance d from the shape (m, zero inside it) and its gradient ∇d
    /// (unit where defined, zero inside the shape or where d is not differentiable).
    pub fn distance(&self, s: &FieldState) -> (f64, Vector3<f64>) {
        let x = s.x;
        match &self.shape {
            HillShape::Sphere {
                center,
                invader,
                core,
            } => {
                let c = match invader {
                    Some(i) => s.invaders.get(*i).copied().unwrap_or(*center),
                    None => *center,
                };
                let r = x - c;
                let n = r.norm();
                let gradient = if n > 0.0 { r / n } else { Vector3::zeros() };
                if n > *core {
                    (n - core, gradient)
                } else {
                    (0.0, Vector3::zeros())
                }
            }
            HillShape::Segment { from, to } => {
                let axis = to - from;
                let length2 = axis.norm_squared();
                let along = if length2 > 0.0 {
                    ((x - from).dot(&axis) / length2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let r = x - (from + axis * along);
                let n = r.norm();
                (n, if n > 0.0 { r / n } else { Vector3::zeros() })
            }
            HillShape::Box { center, half_size } => {
                let local = x - center;
                let nearest = Vector3::from_fn(|i, _| local[i].clamp(-half_size[i], half_size[i]));
                let r = local - nearest;
                let n = r.norm();
                (n, if n > 0.0 { r / n } else { Vector3::zeros() })
            }
            HillShape::HalfSpace { normal, through } => {
                let d = normal.dot(&(x - through));
                if d > 0.0 {
                    (d, *normal)
                } else {
                    (0.0, Vector3::zeros())
                }
            }
        }
    }

    /// Force on the end-point, N, world frame.
    pub fn force(&self, s: &FieldState) -> Vector3<f64> {
        self.force_and_potential(s).0
    }

    /// Potential, J.
    pub fn potential(&self, s: &FieldState) -> f64 {
        self.force_and_potential(s).1
    }

    /// Force (N, world frame) and potential (J) from one distance computation.
    pub fn force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        let (d, gradient) = self.distance(s);
        let sigma = d / self.radius;
        if sigma.is_nan() || sigma >= 1.0 {
            return (Vector3::zeros(), 0.0);
        }
        let w = 1.0 - sigma * sigma;
        (
            gradient * (4.0 * self.height * sigma * w / self.radius),
            self.height * w * w,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_minus_gradient_and_peaks_at_the_closed_form() {
        let shapes = [
            Shape::Sphere {
                center: Anchor::Fixed(vec![0.0, 0.0, 0.0]),
                core: 0.02,
            },
            Shape::Segment {
                from: vec![0.0, 0.0, 0.0],
                to: vec![0.1, 0.05, 0.0],
            },
            Shape::Box {
                center: vec![0.0, 0.0, 0.0],
                size: vec![0.1, 0.05, 0.02],
            },
            Shape::HalfSpace {
                normal: vec![0.0, 0.0, 2.0],
                through: vec![0.0, 0.0, 0.0],
            },
        ];
        for shape in shapes {
            let hill = Hill::new(&shape, 0.08, 0.5, &[]).unwrap();
            let mut peak: f64 = 0.0;
            for i in 0..400 {
                let a = i as f64 * 0.37;
                let x = Vector3::new(0.09 * a.cos(), 0.07 * a.sin(), 0.001 * i as f64 * 0.2);
                let st = |x| FieldState {
                    phase_time: 0.0,
                    x,
                    v: Vector3::zeros(),
                    invaders: &[],
                };
                let f = hill.force(&st(x));
                peak = peak.max(f.norm());
                let h = 1e-7;
                for axis in 0..3 {
                    let mut dx = Vector3::zeros();
                    dx[axis] = h;
                    let g = (hill.potential(&st(x + dx)) - hill.potential(&st(x - dx))) / (2.0 * h);
                    assert!((f[axis] + g).abs() < 1e-5, "{shape:?} at {x:?}");
                }
            }
            let closed_form = 8.0 * 0.5 / (3.0 * 3f64.sqrt() * 0.08);
            assert!(peak <= closed_form * (1.0 + 1e-9), "{shape:?}");
        }
    }
}
