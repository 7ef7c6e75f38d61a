//! The world preflight: what the simulator cannot simulate faithfully is refused
//! before anything moves, with a code, so a `.imp` file and a `.ron` program meet the
//! same rules (`Simulation::new` applies them).
//!
//! Checked: model errors in (−100 %, +∞) (E1015); a start with the end-point inside a
//! wall (E1013) or inside the shape of a hill of the first phase (E1014); a wall too
//! stiff for the plant's sub-steps at the chosen dt (E1016, in `Simulation::new`,
//! which knows the plant).

use nalgebra::Vector3;

use crate::field::{FieldSet, FieldState};
use crate::program::ModelError;
use crate::sim::RuntimeError;

use super::Environment;

/// Refuses a model error that makes a parameter zero, negative or not finite.
///
/// # Errors
///
/// [`RuntimeError::ModelErrorRange`].
pub fn check_model_error(e: &ModelError) -> Result<(), RuntimeError> {
    for (what, value) in [
        ("mass", e.mass),
        ("length", e.length),
        ("friction", e.friction),
    ] {
        if !(value.is_finite() && value > -1.0) {
            return Err(RuntimeError::ModelErrorRange {
                what,
                percent: 100.0 * value,
            });
        }
    }
    Ok(())
}

/// Refuses a start whose end-point `x` (m, world frame) is inside a wall of `env`
/// or inside the shape of a hill of `first` (the first phase's fields, called
/// `phase`), with the invaders at their start positions `invaders`.
///
/// # Errors
///
/// [`RuntimeError::StartInsideWall`], [`RuntimeError::StartInsideHill`].
pub fn check_start(
    env: &Environment,
    x: Vector3<f64>,
    phase: &str,
    first: &FieldSet,
    invaders: &[Vector3<f64>],
) -> Result<(), RuntimeError> {
    for wall in &env.walls {
        let depth = wall.penetration(&x);
        if depth > 0.0 {
            return Err(RuntimeError::StartInsideWall {
                wall: wall.name.clone(),
                depth_mm: 1000.0 * depth,
            });
        }
    }
    let state = FieldState {
        phase_time: 0.0,
        x,
        v: Vector3::zeros(),
        invaders,
    };
    for (name, hill) in first.hills() {
        if hill.distance(&state).0 <= 0.0 {
            return Err(RuntimeError::StartInsideHill {
                phase: phase.to_string(),
                hill: name.to_string(),
            });
        }
    }
    Ok(())
}
