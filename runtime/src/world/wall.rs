//! Walls: stiff spring–damper contacts on the end-point, active only when
//! penetrating, with Coulomb and viscous friction along the surface; an
//! infinite plane, or a finite surface (a patch or a box, `surface.rs`).

use nalgebra::Vector3;

use super::surface::Solid;
use crate::field::vector;
use crate::program::{Surface, Wall as WallSpec, surface_head};

/// The speed that regularises Coulomb friction, m/s: the friction force is
/// `μ N v_t / √(|v_t|² + ε²)`, which is μ N within 0.2 % once the end-point
/// slides at 0.1 m/s, and a viscous `μ N / ε` below ε (a smooth function of
/// the velocity for the integrator, never an exact stick).
pub const FRICTION_SPEED: f64 = 5e-3;

/// A contact surface. With penetration δ > 0 along the unit normal n at the
/// end-point (out of the surface, into free space) the wall pushes with
/// `N = (k δ − c n·v)⁺` along n: a spring–damper that can push but never pull
/// (the force is clipped at zero, so the contact releases cleanly). Its stored
/// energy is `½ k δ²`, whose negative gradient is the elastic push `k δ n`.
/// Along the surface it resists the sliding velocity `v_t = v − (n·v) n` with
/// Coulomb friction `μ N` (regularised, [`FRICTION_SPEED`]) and viscous
/// friction `c_t v_t` while penetrating: both only dissipate (`v_t · F_t ≤ 0`).
///
/// For a plane with unit normal n through p, `δ = −n · (x − p)`; for a finite
/// surface δ is minus its signed distance and n the direction from its nearest
/// point ([`Solid::distance`]), so at a face δ is the depth below the face and
/// n the face's normal, and at a rounded edge or corner n turns with the
/// nearest point, continuously, and `k δ n` is still `−∇(½ k δ²)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    pub name: String,
    /// The world statement that declared it, `wall`, `patch` or `box`: how messages
    /// name it.
    pub kind: &'static str,
    pub geometry: Geometry,
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Viscous friction along the surface, N·s/m.
    pub viscous: f64,
}

/// The shape of a [`Wall`].
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// An infinite plane: unit normal (world frame) and a point of it, m.
    Plane {
        normal: Vector3<f64>,
        through: Vector3<f64>,
    },
    /// A patch or a box.
    Solid(Solid),
}

impl Wall {
    /// Builds the wall from the program's description, normalising the normal.
    pub fn new(spec: &WallSpec) -> Self {
        Self {
            name: spec.name.clone(),
            kind: "wall",
            geometry: Geometry::Plane {
                normal: vector(&spec.normal)
                    .try_normalize(0.0)
                    .unwrap_or_else(Vector3::zeros),
                through: vector(&spec.through),
            },
            stiffness: spec.gains.stiffness,
            damping: spec.gains.damping,
            friction: spec.gains.friction,
            viscous: spec.gains.viscous,
        }
    }

    /// Builds a finite surface's contact in a task of `space` coordinates.
    pub fn from_surface(spec: &Surface, space: usize) -> Self {
        Self {
            name: spec.name.clone(),
            kind: surface_head(&spec.shape),
            geometry: Geometry::Solid(Solid::new(&spec.shape, space)),
            stiffness: spec.gains.stiffness,
            damping: spec.gains.damping,
            friction: spec.gains.friction,
            viscous: spec.gains.viscous,
        }
    }

    /// Penetration depth δ, m (negative when clear of the wall), and the unit
    /// normal n the wall pushes along there.
    pub fn contact(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match &self.geometry {
            Geometry::Plane { normal, through } => (-normal.dot(&(x - through)), *normal),
            Geometry::Solid(solid) => {
                let (distance, normal) = solid.distance(x);
                (-distance, normal)
            }
        }
    }

    /// Penetration depth δ, m (negative when clear of the wall).
    pub fn penetration(&self, x: &Vector3<f64>) -> f64 {
        self.contact(x).0
    }

    /// Contact force on the end-point at position `x` (m) and velocity `v` (m/s), N:
    /// the normal push and the friction along the surface.
    pub fn force(&self, x: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let (depth, normal) = self.contact(x);
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        let along = normal.dot(v);
        let push = (self.stiffness * depth - self.damping * along).max(0.0);
        let mut force = normal * push;
        if self.friction > 0.0 || self.viscous > 0.0 {
            let sliding = v - normal * along;
            let coulomb = self.friction * push
                / (sliding.norm_squared() + FRICTION_SPEED * FRICTION_SPEED).sqrt();
            force -= sliding * (coulomb + self.viscous);
        }
        force
    }

    /// Stored elastic energy, J.
    pub fn potential(&self, x: &Vector3<f64>) -> f64 {
        let depth = self.penetration(x);
        if depth <= 0.0 {
            0.0
        } else {
            0.5 * self.stiffness * depth * depth
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::ContactGains;

    fn table(friction: f64, viscous: f64) -> Wall {
        Wall::new(&WallSpec {
            name: "table".to_string(),
            normal: vec![0.0, 1.0],
            through: vec![0.0, 0.3],
            gains: ContactGains {
                stiffness: 5e4,
                damping: 50.0,
                friction,
                viscous,
            },
        })
    }

    #[test]
    fn a_contact_is_named_by_the_statement_that_declared_it() {
        // Messages (E1013, E1016) say `box `left``, not `wall `left``.
        assert_eq!(table(0.0, 0.0).kind, "wall");
        let surface = |shape| Surface {
            name: "s".to_string(),
            shape,
            gains: ContactGains {
                stiffness: 1e4,
                ..ContactGains::default()
            },
        };
        let boxed = surface(crate::program::SurfaceShape::Box {
            center: vec![0.0, 0.0],
            size: vec![0.1, 0.1],
            orientation: [1.0, 0.0, 0.0, 0.0],
            radius: 0.0,
        });
        assert_eq!(Wall::from_surface(&boxed, 2).kind, "box");
        let patch = surface(crate::program::SurfaceShape::Patch {
            center: vec![0.0, 0.0],
            normal: vec![0.0, 1.0],
            along: vec![1.0, 0.0],
            size: vec![0.1],
            radius: 0.0,
        });
        assert_eq!(Wall::from_surface(&patch, 2).kind, "patch");
    }

    #[test]
    fn sliding_friction_is_mu_times_the_normal_force_against_the_sliding() {
        let wall = table(0.3, 0.0);
        // 0.2 mm into the table, at rest along the normal: N = k δ = 10 N.
        let x = Vector3::new(0.5, 0.3 - 2e-4, 0.0);
        for speed in [0.1, -0.1, 1.0] {
            let f = wall.force(&x, &Vector3::new(speed, 0.0, 0.0));
            let normal = 5e4 * 2e-4;
            assert!((f.y - normal).abs() < 1e-9, "{f:?}");
            // μ N v / √(v² + ε²): the Coulomb force to within 0.2 % at 0.1 m/s.
            let expected = -0.3 * normal * speed / (speed * speed + FRICTION_SPEED.powi(2)).sqrt();
            assert!((f.x - expected).abs() < 1e-12, "{} against {expected}", f.x);
            assert!((f.x.abs() - 0.3 * normal).abs() < 2e-3 * 0.3 * normal);
        }
    }

    #[test]
    fn viscous_friction_adds_its_damping_and_neither_acts_off_the_wall() {
        let wall = table(0.0, 20.0);
        let inside = Vector3::new(0.5, 0.3 - 1e-4, 0.0);
        let f = wall.force(&inside, &Vector3::new(0.1, 0.0, 0.0));
        assert!((f.x + 2.0).abs() < 1e-12, "{f:?}");
        let outside = Vector3::new(0.5, 0.3 + 1e-4, 0.0);
        assert_eq!(
            table(0.3, 20.0).force(&outside, &Vector3::new(0.1, -0.1, 0.0)),
            Vector3::zeros()
        );
    }

    #[test]
    fn friction_only_dissipates() {
        let wall = table(0.5, 3.0);
        for (vx, vy) in [(0.2, -0.1), (-0.3, 0.05), (1e-4, 0.0), (0.0, 0.0)] {
            let v = Vector3::new(vx, vy, 0.0);
            let f = wall.force(&Vector3::new(0.5, 0.299, 0.0), &v);
            let tangential = Vector3::new(f.x, 0.0, 0.0);
            assert!(tangential.dot(&v) <= 0.0, "{f:?} at {v:?}");
        }
    }
}
