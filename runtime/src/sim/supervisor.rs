//! The supervisor of Fig. 1: one impedance command per phase, phases ended by a
//! duration or an until-condition evaluated on the simulated state.

use nalgebra::Vector3;

use crate::field::FieldSet;
use crate::program::{Comparison, Condition, Metric};

use super::RuntimeError;

/// An until-condition with valley names resolved to indices into the phase's valleys.
#[derive(Clone, Debug, PartialEq)]
pub enum Until {
    /// Within `within` m of valley `valley`, or of every valley when `None`.
    Reached {
        valley: Option<usize>,
        within: f64,
    },
    Compare {
        metric: Metric,
        op: Comparison,
        value: f64,
    },
    And(Box<Until>, Box<Until>),
    Or(Box<Until>, Box<Until>),
}

/// What a condition reads, SI, world frame.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// Time since the phase began, s.
    pub phase_time: f64,
    /// The real end-point position, m, and velocity, m/s.
    pub x: Vector3<f64>,
    pub v: Vector3<f64>,
    /// The interface force on the end-point, N.
    pub interface_force: Vector3<f64>,
}

impl Until {
    /// Resolves `condition` against the valleys of `fields`.
    ///
    /// # Errors
    ///
    /// [`RuntimeError::UnknownValley`] for a valley name the phase lacks.
    pub fn new(
        condition: &Condition,
        fields: &FieldSet,
        phase: &str,
    ) -> Result<Self, RuntimeError> {
        Ok(match condition {
            Condition::Reached { valley, within } => Until::Reached {
                valley: match valley {
                    None => None,
                    Some(name) => Some(fields.valleys().position(|(n, _)| n == name).ok_or_else(
                        || RuntimeError::UnknownValley {
                            phase: phase.to_string(),
                            valley: name.clone(),
                        },
                    )?),
                },
                within: *within,
            },
            Condition::Compare { metric, op, value } => Until::Compare {
                metric: *metric,
                op: *op,
                value: *value,
            },
            Condition::And(a, b) => Until::And(
                Box::new(Until::new(a, fields, phase)?),
                Box::new(Until::new(b, fields, phase)?),
            ),
            Condition::Or(a, b) => Until::Or(
                Box::new(Until::new(a, fields, phase)?),
                Box::new(Until::new(b, fields, phase)?),
            ),
        })
    }

    /// Whether the condition holds for `obs`, with `fields` the phase's fields.
    pub fn holds(&self, obs: &Observation, fields: &FieldSet) -> bool {
        let distance = |index: usize| {
            fields.valleys().nth(index).map_or(f64::INFINITY, |(_, v)| {
                (obs.x - v.target_at(obs.phase_time).0).norm()
            })
        };
        match self {
            Until::Reached { valley, within } => match valley {
                Some(i) => distance(*i) <= *within,
                None => {
                    let mut any = false;
                    let all = fields.valleys().all(|(_, v)| {
                        any = true;
                        (obs.x - v.target_at(obs.phase_time).0).norm() <= *within
                    });
                    any && all
                }
            },
            Until::Compare { metric, op, value } => {
                let measured = match metric {
                    Metric::Force => obs.interface_force.norm(),
                    Metric::Speed => obs.v.norm(),
                    Metric::Time => obs.phase_time,
                    Metric::Distance => fields
                        .valleys()
                        .map(|(_, v)| (obs.x - v.target_at(obs.phase_time).0).norm())
                        .fold(f64::INFINITY, f64::min),
                };
                match op {
                    Comparison::Gt => measured > *value,
                    Comparison::Ge => measured >= *value,
                    Comparison::Lt => measured < *value,
                    Comparison::Le => measured <= *value,
                }
            }
            Until::And(a, b) => a.holds(obs, fields) && b.holds(obs, fields),
            Until::Or(a, b) => a.holds(obs, fields) || b.holds(obs, fields),
        }
    }
}
