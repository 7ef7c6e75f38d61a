//! The simulated world around the arm: walls and finite surfaces, a grasped workpiece, random external
//! force, moving invaders and the force sensor. The controller never reads it.

mod arm;
mod noise;
pub mod preflight;
mod surface;
mod wall;

pub use arm::{Arm, Scaling, build_arm, with_tip_mass};
pub use noise::WhiteNoise;
pub use surface::Solid;
pub use wall::{Geometry, Wall};

use nalgebra::Vector3;

use crate::field::MovingPoint;
use crate::program::World as WorldSpec;

/// An invader moving along its path, timed from the start of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Invader {
    pub name: String,
    pub path: MovingPoint,
    /// m.
    pub radius: f64,
}

/// The environment of one run.
#[derive(Clone, Debug)]
pub struct Environment {
    pub walls: Vec<Wall>,
    pub invaders: Vec<Invader>,
    pub noise: Option<WhiteNoise>,
    /// Grasped workpiece mass, kg (zero when none).
    pub workpiece_mass: f64,
    /// Gravity, m/s², world frame (for the workpiece's weight in the sensor).
    pub gravity: Vector3<f64>,
    pub force_sensing: bool,
}

impl Environment {
    /// Builds the environment of `world` for steps of `dt` s in `space` coordinates;
    /// `seed` overrides the noise seed when given.
    pub fn new(
        world: &WorldSpec,
        dt: f64,
        space: usize,
        gravity: Vector3<f64>,
        seed: Option<u64>,
    ) -> Self {
        Self {
            walls: world
                .walls
                .iter()
                .map(Wall::new)
                .chain(world.surfaces.iter().map(|s| Wall::from_surface(s, space)))
                .collect(),
            invaders: world
                .invaders
                .iter()
                .map(|i| Invader {
                    name: i.name.clone(),
                    path: MovingPoint::new(&i.motion),
                    radius: i.radius,
                })
                .collect(),
            noise: world.noise.as_ref().map(|n| {
                let noise = WhiteNoise::new(n.strength, seed.unwrap_or(n.seed), dt, space);
                match n.torque {
                    Some(torque) => noise.with_torque(torque, dt),
                    None => noise,
                }
            }),
            workpiece_mass: world.workpiece.as_ref().map_or(0.0, |w| w.mass),
            gravity,
            force_sensing: world.force_sensing,
        }
    }

    /// Writes the invader positions at run time `t` s into `out` (m, world frame).
    pub fn invader_positions(&self, t: f64, out: &mut [Vector3<f64>]) {
        for (slot, invader) in out.iter_mut().zip(&self.invaders) {
            *slot = invader.path.at(t).0;
        }
    }

    /// The summed wall contact force at end-point position `x` and velocity `v`, N.
    pub fn wall_force(&self, x: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        self.walls
            .iter()
            .fold(Vector3::zeros(), |sum, w| sum + w.force(x, v))
    }

    /// The summed elastic energy stored in wall contacts, J.
    pub fn wall_potential(&self, x: &Vector3<f64>) -> f64 {
        self.walls.iter().map(|w| w.potential(x)).sum()
    }

    /// The stiffest wall, N/m (zero without walls).
    pub fn max_wall_stiffness(&self) -> f64 {
        self.walls.iter().map(|w| w.stiffness).fold(0.0, f64::max)
    }
}
