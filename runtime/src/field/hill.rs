//! The hill: a bounded repulsive field, zero beyond its radius (Fig. 3b).

use nalgebra::Vector3;

use super::{FieldError, FieldState, vector};
use crate::program::{Anchor, Shape, SurfaceShape};
use crate::world::Solid;

/// The shape a hill repels from, resolved: invaders by index.
#[derive(Clone, Debug, PartialEq)]
pub enum HillShape {
    /// δ = |x − c| − core (a point when core = 0); `invader` carries the centre when
    /// set. m, world frame.
    Sphere {
        center: Vector3<f64>,
        invader: Option<usize>,
        core: f64,
    },
    /// δ = distance to the segment from `from` to `to`, m (no inside).
    Segment {
        from: Vector3<f64>,
        to: Vector3<f64>,
    },
    /// δ = signed distance to the axis-aligned box: the distance outside, minus the
    /// distance to the nearest face inside, m; computed by the box's [`Solid`].
    Box {
        center: Vector3<f64>,
        half_size: Vector3<f64>,
    },
    /// δ = n · (x − p), negative behind the plane; n a unit vector.
    HalfSpace {
        normal: Vector3<f64>,
        through: Vector3<f64>,
    },
}

/// The hill's potential as a function of the signed distance δ from its shape, with
/// r the radius and h the height. Its force is `−∇U = −U′(δ) ∇δ`: conservative by
/// construction, a potential of the position alone, and zero a radius or more outside.
///
/// - A shape with an inside ([`Shape::has_inside`]: a sphere with a `core`, a box, a
///   half-space), with t = δ / r clamped to [−1, 1]:
///   `U = h (1/2 − (15 t − 10 t³ + 3 t⁵) / 16)`, so `−U′(δ) = 15 h / (16 r) · (1 − t²)²`.
///   The push points outward inside and out, is strongest, `15 h / (16 r)`, at the
///   surface, and fades to zero a radius away on either side; U runs from 0 outside
///   to h a radius or more inside. U is C² in δ (the push and its slope are continuous
///   across the surface and at both ends), so the force is continuous wherever ∇δ is:
///   everywhere outside, and inside away from the shape's medial set (the centre of a
///   sphere whose core is under a radius, the planes inside a box where two faces are
///   equally near), where only the push's direction changes.
/// - A point or a segment (nothing inside; δ ≥ 0): `U = h (1 − s²)²`, s = δ / r < 1,
///   the profile of Fig. 3b. A C¹ potential of the distance from a shape with no
///   inside must be flat on the shape, so its top is an unstable equilibrium, and the
///   force `4 h s (1 − s²) / r ∇δ` peaks at `8 h / (3√3 r)` at s = 1/√3.
///
/// Either way 0 ≤ U ≤ h and the force is at most [`peak_force`], the bounds the
/// compiler's energy and force certificates use. (Program version 1 had the point
/// profile for every shape, with δ clamped to zero inside: no force at or inside an
/// obstacle's surface.)
#[derive(Clone, Debug, PartialEq)]
pub struct Hill {
    pub shape: HillShape,
    /// r, m.
    pub radius: f64,
    /// h, J.
    pub height: f64,
    /// Whether the shape has an inside ([`Shape::has_inside`]): which profile.
    pub inside: bool,
    /// A box's solid (`world/surface.rs`): the one signed distance from a box in the
    /// runtime, which contact surfaces use too. `None` for the other shapes.
    solid: Option<Solid>,
}

/// The largest force a hill of `height` h (J) and `radius` r (m) around `shape`
/// exerts, N: `15 h / (16 r)` at the surface of a shape with an inside,
/// `8 h / (3√3 r)` at s = 1/√3 around a point or a segment. The one formula of the
/// profiles' peaks, which the compiler's force and power certificates use.
pub fn peak_force(shape: &Shape, height: f64, radius: f64) -> f64 {
    profile_peak(shape.has_inside(), height, radius)
}

/// The peak of the profile with or without an inside, N.
fn profile_peak(inside: bool, height: f64, radius: f64) -> f64 {
    if inside {
        15.0 / 16.0 * height / radius
    } else {
        8.0 / (3.0 * 3f64.sqrt()) * height / radius
    }
}

impl Hill {
    /// Builds the hill, resolving an invader anchor to its index in `invaders`.
    ///
    /// # Errors
    ///
    /// [`FieldError::UnknownInvader`] for an anchor naming no invader.
    pub fn new(
        program_shape: &Shape,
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
        let shape = match program_shape {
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
        // A box is a solid with sharp edges and its own axes along the world's. A
        // planar program's box has two edges: a prism along z, which the end-point
        // (at z = 0) meets only through its rectangle, as a planar surface box does.
        let solid = match program_shape {
            Shape::Box { center, size } => Some(Solid::new(
                &SurfaceShape::Box {
                    center: center.clone(),
                    size: size.clone(),
                    orientation: [1.0, 0.0, 0.0, 0.0],
                    radius: 0.0,
                },
                size.len(),
            )),
            _ => None,
        };
        Ok(Self {
            shape,
            radius,
            height,
            inside: program_shape.has_inside(),
            solid,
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

    /// Whether the shape has an inside: its hill has the signed-distance profile.
    pub fn has_inside(&self) -> bool {
        self.inside
    }

    /// The largest force this hill exerts, N ([`peak_force`]).
    pub fn peak_force(&self) -> f64 {
        profile_peak(self.inside, self.height, self.radius)
    }

    /// The distance d from the shape (m, zero inside it) and its gradient ∇d
    /// (unit where defined, zero inside the shape or where d is not differentiable).
    pub fn distance(&self, s: &FieldState) -> (f64, Vector3<f64>) {
        let (d, gradient) = self.signed_distance(s);
        if d > 0.0 {
            (d, gradient)
        } else {
            (0.0, Vector3::zeros())
        }
    }

    /// The signed distance δ from the shape (m: positive outside, negative inside) and
    /// its gradient ∇δ, a unit vector pointing away from the shape (zero where δ is not
    /// differentiable and no side is nearer: the centre of a sphere, a point on a
    /// segment). Inside a box, ∇δ is the normal of the nearest face (on the box's inner
    /// medial planes, where two faces are equally near, the first of them in x, y, z
    /// order); δ is continuous there, so the potential is, and only the push's
    /// direction switches.
    pub fn signed_distance(&self, s: &FieldState) -> (f64, Vector3<f64>) {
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
                (n - core, gradient)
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
            // The solid's signed distance: outside, the distance from the box and the
            // unit vector from its nearest point; inside, minus the distance to the
            // nearest face and that face's normal (the first of x, y, z on a tie).
            HillShape::Box { .. } => match &self.solid {
                Some(solid) => solid.distance(&x),
                None => (0.0, Vector3::zeros()),
            },
            HillShape::HalfSpace { normal, through } => (normal.dot(&(x - through)), *normal),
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

    /// Force (N, world frame) and potential (J) from one distance computation: the
    /// profiles of [`Hill`].
    pub fn force_and_potential(&self, s: &FieldState) -> (Vector3<f64>, f64) {
        let (d, gradient) = self.signed_distance(s);
        self.profile(d, gradient, self.inside)
    }

    /// Force (N, world frame) and potential (J) on a sphere of `radius` m centred at
    /// `s.x` (a guard): the hill's shape grown by the radius, seen from the centre.
    /// The signed distance is the centre's δ less the radius, and the push acts on the
    /// centre along ∇δ. A grown point or segment has an inside (a sphere, a capsule),
    /// so a guard of positive radius feels the signed-distance profile from every
    /// shape, and is pushed out even when it engulfs a point hill.
    pub fn force_and_potential_on_sphere(
        &self,
        s: &FieldState,
        radius: f64,
    ) -> (Vector3<f64>, f64) {
        let (d, gradient) = self.signed_distance(s);
        self.profile(d - radius, gradient, self.inside || radius > 0.0)
    }

    /// The profile of [`Hill`] at signed distance `d` (m) with the gradient ∇δ, for
    /// a shape with or without an inside.
    fn profile(&self, d: f64, gradient: Vector3<f64>, inside: bool) -> (Vector3<f64>, f64) {
        let (h, r) = (self.height, self.radius);
        let t = d / r;
        if t.is_nan() || t >= 1.0 {
            return (Vector3::zeros(), 0.0);
        }
        if inside {
            // U = h (1/2 − (15 t − 10 t³ + 3 t⁵) / 16) on t ∈ [−1, 1], h deeper.
            let t = t.max(-1.0);
            let w = 1.0 - t * t;
            let push = 15.0 / 16.0 * h / r * w * w;
            let potential = h * (0.5 - t * (15.0 - t * t * (10.0 - 3.0 * t * t)) / 16.0);
            return (gradient * push, potential.clamp(0.0, h));
        }
        // A point or a segment: δ ≥ 0 already.
        let sigma = t.max(0.0);
        let w = 1.0 - sigma * sigma;
        (gradient * (4.0 * h * sigma * w / r), h * w * w)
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

    fn at(x: Vector3<f64>) -> FieldState<'static> {
        FieldState {
            phase_time: 0.0,
            x,
            v: Vector3::zeros(),
            invaders: &[],
        }
    }

    /// The shapes with an inside, each with a point on its surface and the outward
    /// normal there; each a radius deep is still inside, short of its medial set.
    fn extended() -> Vec<(Hill, Vector3<f64>, Vector3<f64>)> {
        let hill = |shape: Shape| Hill::new(&shape, 0.05, 0.8, &[]).unwrap();
        vec![
            (
                hill(Shape::Sphere {
                    center: Anchor::Fixed(vec![0.05, 0.0, 0.0]),
                    core: 0.08,
                }),
                Vector3::new(0.13, 0.0, 0.0),
                Vector3::x(),
            ),
            (
                hill(Shape::Box {
                    center: vec![0.0, 0.0, 0.0],
                    size: vec![0.3, 0.2, 0.3],
                }),
                Vector3::new(0.02, 0.1, 0.01),
                Vector3::y(),
            ),
            (
                // A planar program's box: two edges, its inside the rectangle.
                hill(Shape::Box {
                    center: vec![0.0, 0.0],
                    size: vec![0.3, 0.2],
                }),
                Vector3::new(-0.15, 0.02, 0.0),
                -Vector3::x(),
            ),
            (
                hill(Shape::HalfSpace {
                    normal: vec![0.0, 0.0, 3.0],
                    through: vec![0.0, 0.0, 0.1],
                }),
                Vector3::new(0.3, -0.2, 0.1),
                Vector3::z(),
            ),
        ]
    }

    /// A fixed sequence of points in [-0.2, 0.2]³ (z = 0 for `planar`), for
    /// reproducible sampling.
    fn points(count: usize, planar: bool) -> Vec<Vector3<f64>> {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut unit = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..count)
            .map(|_| {
                let z = 0.4 * unit() - 0.2;
                Vector3::new(
                    0.4 * unit() - 0.2,
                    0.4 * unit() - 0.2,
                    if planar { 0.0 } else { z },
                )
            })
            .collect()
    }

    #[test]
    fn a_box_hill_is_the_closed_form_signed_distance_of_its_box() {
        // The signed distance of a box of half sizes h about c, written out: with
        // q = |x − c| − h componentwise, |max(q, 0)| outside and max_i q_i inside;
        // the gradient is the unit vector from the nearest point outside and the
        // nearest face's outward normal inside. A planar box (two edges) is the
        // rectangle in the plane z = 0.
        let cases = [
            (vec![0.02, -0.01, 0.03], vec![0.3, 0.2, 0.1]),
            (vec![0.02, -0.01], vec![0.3, 0.2]),
        ];
        for (center, size) in cases {
            let planar = size.len() == 2;
            let hill = Hill::new(
                &Shape::Box {
                    center: center.clone(),
                    size: size.clone(),
                },
                0.05,
                0.8,
                &[],
            )
            .unwrap();
            let c = vector(&center);
            let h = vector(&size) / 2.0;
            let axes = if planar { 2 } else { 3 };
            let mut inside = 0;
            for x in points(4000, planar) {
                let q = Vector3::from_fn(|i, _| {
                    if i < axes {
                        (x[i] - c[i]).abs() - h[i]
                    } else {
                        0.0
                    }
                });
                let outside = q.map(|v| v.max(0.0));
                let (d, gradient) = hill.signed_distance(&at(x));
                if outside.norm() > 0.0 {
                    assert!((d - outside.norm()).abs() < 1e-15, "{x:?}: {d}");
                    let away = Vector3::from_fn(|i, _| outside[i] * (x[i] - c[i]).signum());
                    assert!((gradient - away / away.norm()).norm() < 1e-12, "{x:?}");
                } else {
                    inside += 1;
                    let (axis, deepest) = (0..axes)
                        .map(|i| (i, q[i]))
                        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
                    assert!((d - deepest).abs() < 1e-15, "{x:?}: {d} vs {deepest}");
                    let mut normal = Vector3::zeros();
                    normal[axis] = (x[axis] - c[axis]).signum();
                    assert_eq!(gradient, normal, "{x:?}");
                }
            }
            assert!(inside > 200, "{inside} samples inside");
        }
    }

    /// The push along the outward normal at `depth` radii outside the surface
    /// (negative: inside), N.
    fn push(hill: &Hill, surface: Vector3<f64>, normal: Vector3<f64>, depth: f64) -> f64 {
        hill.force(&at(surface + normal * depth * hill.radius))
            .dot(&normal)
    }

    #[test]
    fn extended_shapes_push_hardest_at_their_surface_and_outward_from_inside() {
        for (hill, surface, normal) in extended() {
            let (h, r) = (hill.height, hill.radius);
            assert!(hill.has_inside(), "{hill:?}");
            // At the surface: the peak along the outward normal, half the height.
            let f = hill.force(&at(surface));
            assert!(
                (f - normal * hill.peak_force()).norm() < 1e-12,
                "{hill:?}: {f:?}"
            );
            assert!((hill.peak_force() - 15.0 / 16.0 * h / r).abs() < 1e-12);
            assert!((hill.potential(&at(surface)) - h / 2.0).abs() < 1e-12);
            // On either side the push points outward, is weaker the farther from
            // the surface, and is gone a radius away, where U is 0 outside and h
            // inside.
            let mut last = hill.peak_force();
            for k in 1..=20 {
                let depth = k as f64 / 20.0;
                for side in [1.0, -1.0] {
                    let f = hill.force(&at(surface + normal * side * depth * r));
                    let along = f.dot(&normal);
                    assert!((f - normal * along).norm() < 1e-12, "{hill:?}: {f:?}");
                    assert!(along >= 0.0 && along < last, "{hill:?} at {depth}");
                }
                last = push(&hill, surface, normal, depth);
            }
            assert!(push(&hill, surface, normal, 1.0).abs() < 1e-12);
            assert!(push(&hill, surface, normal, -1.0).abs() < 1e-12);
            assert_eq!(push(&hill, surface, normal, 1.1), 0.0);
            assert_eq!(push(&hill, surface, normal, -1.1), 0.0);
            assert!(hill.potential(&at(surface + normal * r)).abs() < 1e-12);
            assert!((hill.potential(&at(surface - normal * r)) - h).abs() < 1e-12);
            assert_eq!(hill.potential(&at(surface + normal * 1.1 * r)), 0.0);
            assert_eq!(hill.potential(&at(surface - normal * 1.1 * r)), h);
        }
    }

    #[test]
    fn the_push_and_its_slope_are_continuous_across_the_surface_and_the_ends() {
        // One-sided differences of the push along the normal, on both sides of the
        // surface (t = 0) and of the ends of the profile (t = ±1): the push and its
        // slope agree from the two sides, so the stiffness has no jump.
        for (hill, surface, normal) in extended() {
            let scale = hill.peak_force();
            let e = 1e-6;
            for t in [-1.0, 0.0, 1.0] {
                let left = push(&hill, surface, normal, t - e);
                let right = push(&hill, surface, normal, t + e);
                assert!((left - right).abs() < 1e-5 * scale, "{hill:?} at {t}");
                let slope_left = (push(&hill, surface, normal, t - e)
                    - push(&hill, surface, normal, t - 2.0 * e))
                    / e;
                let slope_right = (push(&hill, surface, normal, t + 2.0 * e)
                    - push(&hill, surface, normal, t + e))
                    / e;
                // The slope at all three points is zero (a maximum at the surface,
                // the push's fading ends): per radius, against the peak.
                for slope in [slope_left, slope_right] {
                    assert!(slope.abs() < 1e-4 * scale, "{hill:?} at {t}: {slope}");
                }
            }
            // Between them the slope is of order the peak per radius: the
            // differences above would see a jump.
            let slope =
                (push(&hill, surface, normal, 0.5 + e) - push(&hill, surface, normal, 0.5)) / e;
            assert!(slope.abs() > 0.5 * scale, "{hill:?}: {slope}");
        }
    }

    #[test]
    fn the_height_is_the_work_of_the_push_through_the_profile() {
        // Energy balance: the work the push does along the normal from a radius
        // inside to a radius outside is U(inside) − U(outside) = h. Simpson's rule
        // on the force alone, not on the potential's formula.
        for (hill, surface, normal) in extended() {
            let n = 2000;
            let step = 2.0 / n as f64;
            let mut work = 0.0;
            for k in 0..=n {
                let depth = -1.0 + k as f64 * step;
                let weight = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                work += weight * push(&hill, surface, normal, depth);
            }
            work *= step * hill.radius / 3.0;
            assert!((work - hill.height).abs() < 1e-9, "{hill:?}: {work}");
        }
    }

    #[test]
    fn the_force_is_the_exact_gradient_inside_and_out_and_stays_bounded() {
        let bound = 8.0 * 0.8 / (3.0 * 3f64.sqrt() * 0.05);
        for (hill, _, _) in extended() {
            let planar =
                matches!(hill.shape, HillShape::Box { half_size, .. } if half_size.z == 0.0);
            let mut inside = 0;
            for x in points(3000, planar) {
                let f = hill.force(&at(x));
                let u = hill.potential(&at(x));
                assert!(
                    (0.0..=hill.height).contains(&u),
                    "{hill:?} at {x:?}: U = {u}"
                );
                assert!(
                    f.norm() <= hill.peak_force() * (1.0 + 1e-12) && hill.peak_force() <= bound,
                    "{hill:?} at {x:?}: {f:?}"
                );
                if hill.signed_distance(&at(x)).0 < 0.0 {
                    inside += 1;
                }
                // Central differences of the potential, away from where δ itself
                // has a kink (a box's inner medial planes, where the nearest face
                // changes); a planar box is only sampled in its plane.
                let h = 1e-7;
                let mut gradient = Vector3::zeros();
                let mut kink = false;
                for axis in 0..if planar { 2 } else { 3 } {
                    let mut dx = Vector3::zeros();
                    dx[axis] = h;
                    let (plus, minus) = (at(x + dx), at(x - dx));
                    kink |= hill.signed_distance(&plus).1 != hill.signed_distance(&minus).1
                        && hill.signed_distance(&at(x)).0 < 0.0;
                    gradient[axis] = (hill.potential(&plus) - hill.potential(&minus)) / (2.0 * h);
                }
                if !kink {
                    assert!(
                        (f + gradient).norm() < 1e-5,
                        "{hill:?} at {x:?}: {f:?} {gradient:?}"
                    );
                }
            }
            assert!(inside > 50, "{hill:?}: only {inside} samples inside");
        }
    }

    #[test]
    fn no_work_is_done_around_a_closed_loop_through_the_inside() {
        // Circles through the obstacle and out, integrated with the midpoint rule: the
        // work of a potential's gradient around a loop is zero. (Where a loop crosses a
        // box's inner medial plane the push turns from one face's normal to another's,
        // which costs the midpoint rule about 3e-5 of the loop's |F| |dx|; a field with
        // a curl would leave a fraction of order one.)
        for (hill, surface, normal) in extended() {
            // In the plane of a planar box, across it otherwise.
            let planar =
                matches!(hill.shape, HillShape::Box { half_size, .. } if half_size.z == 0.0);
            let other = if planar {
                normal.cross(&Vector3::z())
            } else {
                normal.cross(&Vector3::new(0.3, 0.5, 0.7)).normalize()
            };
            for radius in [0.02, 0.04, 0.07] {
                let steps = 30_000;
                let point = |k: usize| {
                    let a = std::f64::consts::TAU * k as f64 / steps as f64;
                    surface + (normal * a.cos() + other * a.sin()) * radius
                };
                let (mut work, mut scale) = (0.0, 0.0);
                for k in 0..steps {
                    let (a, b) = (point(k), point(k + 1));
                    let f = hill.force(&at((a + b) / 2.0));
                    work += f.dot(&(b - a));
                    scale += f.norm() * (b - a).norm();
                }
                assert!(scale > 0.0);
                assert!(
                    work.abs() < 1.5e-4 * scale,
                    "{hill:?} r {radius}: {work} of {scale}"
                );
            }
        }
    }

    #[test]
    fn a_point_a_segment_and_a_plate_keep_the_profile_of_figure_3b() {
        let hill = |shape: Shape| Hill::new(&shape, 0.1, 1.0, &[]).unwrap();
        let shapes = [
            Shape::Point {
                center: Anchor::Fixed(vec![0.0, 0.0, 0.0]),
            },
            Shape::Sphere {
                center: Anchor::Fixed(vec![0.0, 0.0, 0.0]),
                core: 0.0,
            },
            Shape::Segment {
                from: vec![0.0, 0.0, 0.0],
                to: vec![0.0, 0.0, 1.0],
            },
            Shape::Box {
                center: vec![0.0, 0.0, 0.0],
                size: vec![0.0, 0.2, 0.2],
            },
        ];
        for shape in shapes {
            let hill = hill(shape);
            assert!(!hill.has_inside(), "{hill:?}");
            assert_eq!(hill.potential(&at(Vector3::zeros())), 1.0);
            assert_eq!(hill.force(&at(Vector3::zeros())), Vector3::zeros());
            let s = 1.0 / 3f64.sqrt();
            let f = hill.force(&at(Vector3::new(0.1 * s, 0.0, 0.0)));
            assert!((f.x - hill.peak_force()).abs() < 1e-9, "{f:?}");
            assert!((hill.peak_force() - 8.0 / (3.0 * 3f64.sqrt() * 0.1)).abs() < 1e-12);
        }
    }
}
