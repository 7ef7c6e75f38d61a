//! The supervisor of Fig. 1: one impedance command per phase, phases ended by a
//! duration or an until-condition evaluated on the simulated state, and the
//! phase each ending leads to (issue 13 §6: `then NAME`, `then done`, `then fail`;
//! without one, the next phase in order).

use nalgebra::Vector3;

use crate::field::{FieldSet, FieldState};
use crate::program::{Comparison, Condition, Metric};

use super::RuntimeError;

/// What a distance condition measures from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DistanceFrom {
    /// The target of the phase's valley of this index.
    Valley(usize),
    /// The shape of the phase's hill of this index.
    Hill(usize),
}

/// An until-condition with valley names resolved to indices into the phase's valleys.
#[derive(Clone, Debug, PartialEq)]
pub enum Until {
    /// Within `within` m of valley `valley`, or of every valley when `None`,
    /// without a break for `dwell` s; `since` is the phase time at which it last
    /// began to hold (the state of the dwell, reset as the phase begins).
    Reached {
        valley: Option<usize>,
        within: f64,
        dwell: f64,
        since: Option<f64>,
    },
    Compare {
        metric: Metric,
        op: Comparison,
        value: f64,
    },
    /// The interface force along a unit `direction`, N.
    Force {
        direction: Vector3<f64>,
        op: Comparison,
        value: f64,
    },
    /// The end-point's coordinate `axis`, m.
    Position {
        axis: usize,
        op: Comparison,
        value: f64,
    },
    /// The distance to a valley's target or a hill's shape, m.
    DistanceTo {
        from: DistanceFrom,
        op: Comparison,
        value: f64,
    },
    And(Box<Until>, Box<Until>),
    Or(Box<Until>, Box<Until>),
}

/// What a condition reads, SI, world frame.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Time since the phase began, s.
    pub phase_time: f64,
    /// The real end-point position, m, and velocity, m/s.
    pub x: Vector3<f64>,
    pub v: Vector3<f64>,
    /// The interface force on the end-point, N.
    pub interface_force: Vector3<f64>,
    /// Where the world's invaders are, m (hills that follow them).
    pub invaders: &'a [Vector3<f64>],
}

fn compare(measured: f64, op: Comparison, value: f64) -> bool {
    match op {
        Comparison::Gt => measured > value,
        Comparison::Ge => measured >= value,
        Comparison::Lt => measured < value,
        Comparison::Le => measured <= value,
    }
}

impl Until {
    /// Resolves `condition` against the valleys and hills of `fields`.
    ///
    /// # Errors
    ///
    /// [`RuntimeError::UnknownValley`] for a valley (or hill) name the phase lacks.
    pub fn new(
        condition: &Condition,
        fields: &FieldSet,
        phase: &str,
    ) -> Result<Self, RuntimeError> {
        let unknown = |name: &str| RuntimeError::UnknownValley {
            phase: phase.to_string(),
            valley: name.to_string(),
        };
        Ok(match condition {
            Condition::Reached {
                valley,
                within,
                dwell,
            } => Until::Reached {
                valley: match valley {
                    None => None,
                    Some(name) => Some(
                        fields
                            .valleys()
                            .position(|(n, _)| n == name)
                            .ok_or_else(|| unknown(name))?,
                    ),
                },
                within: *within,
                dwell: *dwell,
                since: None,
            },
            Condition::Compare { metric, op, value } => Until::Compare {
                metric: *metric,
                op: *op,
                value: *value,
            },
            Condition::Force {
                direction,
                op,
                value,
            } => {
                let d = Vector3::from_fn(|i, _| direction.get(i).copied().unwrap_or(0.0));
                let length = d.norm();
                Until::Force {
                    direction: if length > 0.0 { d / length } else { d },
                    op: *op,
                    value: *value,
                }
            }
            Condition::Position { axis, op, value } => Until::Position {
                axis: (*axis).min(2),
                op: *op,
                value: *value,
            },
            Condition::DistanceTo { name, op, value } => Until::DistanceTo {
                from: match fields.valleys().position(|(n, _)| n == name) {
                    Some(i) => DistanceFrom::Valley(i),
                    None => DistanceFrom::Hill(
                        fields
                            .hills()
                            .position(|(n, _)| n == name)
                            .ok_or_else(|| unknown(name))?,
                    ),
                },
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

    /// Forgets every dwell, as the phase begins.
    pub fn reset(&mut self) {
        match self {
            Until::Reached { since, .. } => *since = None,
            Until::And(a, b) | Until::Or(a, b) => {
                a.reset();
                b.reset();
            }
            _ => {}
        }
    }

    /// Whether the condition holds for `obs`, with `fields` the phase's fields,
    /// at a control step of `dt` s. Both sides of `and` and `or` are read at
    /// every step, so that each dwell keeps its own clock; a dwell is met half
    /// a step early, so a whole number of steps ends on its step.
    pub fn holds(&mut self, obs: &Observation<'_>, fields: &FieldSet, dt: f64) -> bool {
        let to_target = |v: &crate::field::Valley| (obs.x - v.target_at(obs.phase_time).0).norm();
        match self {
            Until::Reached {
                valley,
                within,
                dwell,
                since,
            } => {
                let inside = match valley {
                    Some(i) => fields
                        .valleys()
                        .nth(*i)
                        .is_some_and(|(_, v)| to_target(v) <= *within),
                    None => {
                        let mut any = false;
                        let all = fields.valleys().all(|(_, v)| {
                            any = true;
                            to_target(v) <= *within
                        });
                        any && all
                    }
                };
                if !inside {
                    *since = None;
                    return false;
                }
                let began = *since.get_or_insert(obs.phase_time);
                obs.phase_time - began + 0.5 * dt >= *dwell
            }
            Until::Compare { metric, op, value } => {
                let measured = match metric {
                    Metric::Force => obs.interface_force.norm(),
                    Metric::Speed => obs.v.norm(),
                    Metric::Time => obs.phase_time,
                    Metric::Distance => fields
                        .valleys()
                        .map(|(_, v)| to_target(v))
                        .fold(f64::INFINITY, f64::min),
                };
                compare(measured, *op, *value)
            }
            Until::Force {
                direction,
                op,
                value,
            } => compare(obs.interface_force.dot(direction), *op, *value),
            Until::Position { axis, op, value } => compare(obs.x[*axis], *op, *value),
            Until::DistanceTo { from, op, value } => {
                let measured = match from {
                    DistanceFrom::Valley(i) => fields
                        .valleys()
                        .nth(*i)
                        .map_or(f64::INFINITY, |(_, v)| to_target(v)),
                    DistanceFrom::Hill(i) => {
                        fields.hills().nth(*i).map_or(f64::INFINITY, |(_, h)| {
                            h.distance(&FieldState {
                                phase_time: obs.phase_time,
                                x: obs.x,
                                v: obs.v,
                                invaders: obs.invaders,
                            })
                            .0
                        })
                    }
                };
                compare(measured, *op, *value)
            }
            Until::And(a, b) => {
                let a = a.holds(obs, fields, dt);
                let b = b.holds(obs, fields, dt);
                a && b
            }
            Until::Or(a, b) => {
                let a = a.holds(obs, fields, dt);
                let b = b.holds(obs, fields, dt);
                a || b
            }
        }
    }
}
