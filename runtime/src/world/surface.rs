//! Finite contact surfaces (issue 13 §5): rectangular patches and boxes, as
//! the signed distance from a rounded solid, so that a contact's penetration
//! and push direction come from the nearest point of its surface.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::field::vector;
use crate::program::SurfaceShape;

/// A solid in its own axes: the points within `radius` of the core
/// `lower ≤ local ≤ upper` (componentwise, a bound infinite where the solid
/// extends without end), `local = axesᵀ (x − center)`. A box is a core box
/// rounded by its radius; a patch is the face `local.z = 0` of a solid that
/// extends without end along −z (in the plane: −y) behind it.
///
/// The signed distance `s(x)` is the distance from the core minus the radius
/// outside the core, and minus the radius minus the distance to the core's
/// nearest face inside it. Its gradient is the unit vector from the nearest
/// point of the core to x outside (continuous: the distance from a convex
/// set is C¹ off the set), and the nearest face's normal inside, where it
/// turns only across the planes where two faces are equally near (the
/// core's medial set, a radius or more below the surface).
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// m, world frame.
    pub center: Vector3<f64>,
    /// Columns: the solid's axes in world coordinates (a rotation).
    pub axes: Matrix3<f64>,
    /// The core's bounds in the solid's axes, m (±∞ where unbounded).
    pub lower: Vector3<f64>,
    pub upper: Vector3<f64>,
    /// Rounding, m.
    pub radius: f64,
}

impl Solid {
    /// The solid of the program's shape in a task of `space` coordinates. A
    /// planar task's shapes are prisms along z (z is always zero there).
    pub fn new(shape: &SurfaceShape, space: usize) -> Self {
        match shape {
            SurfaceShape::Patch {
                center,
                normal,
                along,
                size,
                radius,
            } => {
                let n = vector(normal).try_normalize(0.0).unwrap_or_else(Vector3::y);
                let a = vector(along).try_normalize(0.0).unwrap_or_else(Vector3::x);
                let half = |i: usize| size.get(i).map_or(f64::INFINITY, |e| e / 2.0);
                // The patch's axes: along, then (in space) normal × along, then
                // the normal last; in the plane along, the normal, and z.
                let (axes, lower, upper) = if space == 2 {
                    (
                        Matrix3::from_columns(&[a, n, Vector3::z()]),
                        Vector3::new(-half(0) + radius, f64::NEG_INFINITY, f64::NEG_INFINITY),
                        Vector3::new(half(0) - radius, -radius, f64::INFINITY),
                    )
                } else {
                    (
                        Matrix3::from_columns(&[a, n.cross(&a), n]),
                        Vector3::new(-half(0) + radius, -half(1) + radius, f64::NEG_INFINITY),
                        Vector3::new(half(0) - radius, half(1) - radius, -radius),
                    )
                };
                Self {
                    center: vector(center),
                    axes,
                    lower,
                    upper,
                    radius: *radius,
                }
            }
            SurfaceShape::Box {
                center,
                size,
                orientation: [w, x, y, z],
                radius,
            } => {
                let rotation = UnitQuaternion::from_quaternion(Quaternion::new(*w, *x, *y, *z));
                let half = Vector3::from_fn(|i, _| {
                    size.get(i).map_or(f64::INFINITY, |e| e / 2.0 - radius)
                });
                Self {
                    center: vector(center),
                    axes: *rotation.to_rotation_matrix().matrix(),
                    lower: -half,
                    upper: half,
                    radius: *radius,
                }
            }
        }
    }

    /// The signed distance from the surface, m (negative inside), and its
    /// gradient, the unit outward direction from the nearest point, world frame.
    pub fn distance(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let local = self.axes.transpose() * (x - self.center);
        let nearest = Vector3::from_fn(|i, _| local[i].clamp(self.lower[i], self.upper[i]));
        let outside = local - nearest;
        let d = outside.norm();
        if d > 0.0 {
            return (d - self.radius, self.axes * (outside / d));
        }
        // Inside the core: the nearest of its faces (a bound at infinity has
        // none).
        let mut depth = f64::INFINITY;
        let mut direction = Vector3::zeros();
        for i in 0..3 {
            for (to_face, sign) in [
                (self.upper[i] - local[i], 1.0),
                (local[i] - self.lower[i], -1.0),
            ] {
                if to_face < depth {
                    depth = to_face;
                    direction = self.axes.column(i) * sign;
                }
            }
        }
        if !depth.is_finite() {
            return (f64::NEG_INFINITY, Vector3::zeros());
        }
        (-depth - self.radius, direction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar_box(angle: f64, radius: f64) -> Solid {
        let (s, c) = (angle / 2.0).sin_cos();
        Solid::new(
            &SurfaceShape::Box {
                center: vec![0.5, 0.2],
                size: vec![0.2, 0.1],
                orientation: [c, 0.0, 0.0, s],
                radius,
            },
            2,
        )
    }

    #[test]
    fn a_box_face_edge_and_corner_are_their_nearest_points() {
        let b = planar_box(0.0, 0.01);
        // Above the top face (y = 0.25) by 3 mm: outward +y.
        let (s, g) = b.distance(&Vector3::new(0.5, 0.253, 0.0));
        assert!((s - 0.003).abs() < 1e-12 && (g - Vector3::y()).norm() < 1e-12);
        // 2 mm inside the right face (x = 0.6): −2 mm, outward +x.
        let (s, g) = b.distance(&Vector3::new(0.598, 0.2, 0.0));
        assert!((s + 0.002).abs() < 1e-12 && (g - Vector3::x()).norm() < 1e-12);
        // Diagonally off the rounded corner: the core's corner is (0.59, 0.24).
        let p = Vector3::new(0.59 + 0.006, 0.24 + 0.008, 0.0);
        let (s, g) = b.distance(&p);
        assert!((s - (0.01 - 0.01)).abs() < 1e-12, "{s}");
        assert!((g - Vector3::new(0.6, 0.8, 0.0)).norm() < 1e-12, "{g:?}");
    }

    #[test]
    fn a_turned_box_turns_its_faces() {
        let b = planar_box(std::f64::consts::FRAC_PI_2, 0.0);
        // Turned by 90°: the long edge (0.2) runs along y, so x = 0.55 is a face.
        let (s, g) = b.distance(&Vector3::new(0.56, 0.2, 0.0));
        assert!(
            (s - 0.01).abs() < 1e-12 && (g - Vector3::x()).norm() < 1e-12,
            "{s} {g:?}"
        );
    }

    #[test]
    fn a_patch_is_a_face_of_a_solid_behind_it() {
        let p = Solid::new(
            &SurfaceShape::Patch {
                center: vec![0.0, 0.0, 0.1],
                normal: vec![0.0, 0.0, 1.0],
                along: vec![1.0, 0.0, 0.0],
                size: vec![0.2, 0.1],
                radius: 0.0,
            },
            3,
        );
        // 20 mm behind the patch's middle: the face above.
        let (s, g) = p.distance(&Vector3::new(0.0, 0.01, 0.08));
        assert!((s + 0.02).abs() < 1e-12 && (g - Vector3::z()).norm() < 1e-12);
        // Deeper than the way out sideways (here 40 mm to the side at y = 0.05):
        // the nearest point, on the side.
        let (s, g) = p.distance(&Vector3::new(0.0, 0.01, 0.04));
        assert!((s + 0.04).abs() < 1e-12 && (g - Vector3::y()).norm() < 1e-12);
        // Beside it, below its plane: the side face at x = 0.1.
        let (s, g) = p.distance(&Vector3::new(0.13, 0.0, 0.0));
        assert!((s - 0.03).abs() < 1e-12 && (g - Vector3::x()).norm() < 1e-12);
    }
}
