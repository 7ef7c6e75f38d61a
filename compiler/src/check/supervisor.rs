//! The supervisor's side of a phase (issue 13 §6): its condition (the metrics,
//! their directions, axes and names, dwells), its timeout (`after`) and where each
//! of its endings leads (`then NAME`, `then done`, `then fail`).

use super::*;
use crate::tree::Outcomes;
use ast::{Outcome, Qualifier};

/// The names of the hills among `stmts`.
pub(super) fn hills_of(stmts: &[Stmt]) -> impl Iterator<Item = &str> {
    stmts.iter().filter_map(|s| match s {
        Stmt::Statement(s) if s.head.name == "hill" => s.name.as_ref().map(|n| n.name.as_str()),
        _ => None,
    })
}

/// The words `then` may name besides a phase.
const ENDS: [&str; 2] = ["done", "fail"];

impl<'a> Checker<'a> {
    /// Checks a phase's `after` and its outcomes against the task's phases
    /// `all`, and resolves them; a timeout becomes the phase's `duration`.
    pub(super) fn outcomes(
        &mut self,
        phase: &ast::Phase,
        all: &[&ast::Phase],
        duration: &mut Option<f64>,
    ) -> Outcomes {
        let mut out = Outcomes::default();
        if ENDS.contains(&phase.name.name.as_str()) {
            self.diags.push(Diag::ReservedPhaseName {
                name: phase.name.name.clone(),
                span: phase.name.span,
            });
        }
        if let Some(d) = &phase.timeout {
            let v = self.eval(d, Context::Constant);
            self.expect_kind(&v, Kind::Quantity(Dim::TIME), "after", d);
            self.positive(&v, "after", d.span, "a timeout is a positive time");
            match (&phase.duration, v) {
                (Some(planned), _) => self.diags.push(Diag::TwoDurations {
                    phase: phase.name.name.clone(),
                    span: d.span,
                    first: planned.span,
                }),
                (None, Val::Num(q)) => {
                    *duration = Some(q.value);
                    out.timeout = Some(d.span);
                }
                _ => {}
            }
        }
        let resolve = |this: &mut Self, then: &Option<Outcome>| {
            let then = then.as_ref()?;
            let next = match then {
                Outcome::Done(_) => program::Next::Done,
                Outcome::Fail(_) => program::Next::Fail,
                Outcome::Phase(name) => {
                    if !all.iter().any(|p| p.name.name == name.name) {
                        let help = did_you_mean(
                            &name.name,
                            all.iter().map(|p| p.name.name.as_str()).chain(ENDS),
                            || "name a phase of this task, `done` or `fail`".to_string(),
                        );
                        this.diags.push(Diag::UnknownReference {
                            name: name.name.clone(),
                            what: "phase",
                            help,
                            span: name.span,
                        });
                        return None;
                    }
                    program::Next::Phase(name.name.clone())
                }
            };
            Some((next, then.span()))
        };
        out.on_condition = resolve(self, &phase.until_then);
        out.on_duration = if phase.timeout.is_some() && phase.duration.is_none() {
            resolve(self, &phase.timeout_then)
        } else {
            resolve(self, &phase.duration_then)
        };
        out
    }

    /// Checks a phase's condition and resolves it.
    pub(super) fn condition(
        &mut self,
        c: &Condition,
        phase: &str,
        valleys: &Valleys<'_>,
    ) -> Option<program::Condition> {
        let op_of = |op: &ast::CmpOp| match op {
            ast::CmpOp::Gt => program::Comparison::Gt,
            ast::CmpOp::Ge => program::Comparison::Ge,
            ast::CmpOp::Lt => program::Comparison::Lt,
            ast::CmpOp::Le => program::Comparison::Le,
        };
        match c {
            Condition::Reached {
                target,
                within,
                dwell,
                ..
            } => {
                let v = self.eval(within, Context::Constant);
                self.expect_kind(&v, Kind::Quantity(Dim::LENGTH), "within", within);
                match target {
                    Some(t) if !valleys.contains(&t.name) => {
                        let help = did_you_mean(&t.name, valleys.in_order(), || {
                            "name a valley of this phase or of its task".to_string()
                        });
                        self.diags.push(Diag::UnknownReference {
                            name: t.name.clone(),
                            what: "valley",
                            help,
                            span: t.span,
                        });
                    }
                    None if valleys.is_empty() => self.diags.push(Diag::NothingToReach {
                        phase: phase.to_string(),
                        span: c.span(),
                    }),
                    _ => {}
                }
                let dwell = match dwell {
                    Some(d) => {
                        let v = self.eval(d, Context::Constant);
                        self.expect_kind(&v, Kind::Quantity(Dim::TIME), "for", d);
                        self.positive(&v, "for", d.span, "a dwell is a positive time");
                        scalar(&v)?
                    }
                    None => 0.0,
                };
                Some(program::Condition::Reached {
                    valley: target.as_ref().map(|t| t.name.clone()),
                    within: scalar(&v)?,
                    dwell,
                })
            }
            Condition::Compare {
                metric,
                qualifier,
                op,
                value,
                ..
            } => {
                let (word, component) = match metric.name.split_once('.') {
                    Some((word, axis)) => (word, Some(axis)),
                    None => (metric.name.as_str(), None),
                };
                let axis_of = |a: &str| match a {
                    "x" => 0,
                    "y" => 1,
                    _ => 2,
                };
                let space = self.space;
                let misuse = |this: &mut Self, what: String, help: &str, span: Span| {
                    this.diags.push(Diag::ConditionMetric {
                        what,
                        help: help.to_string(),
                        span,
                    });
                };
                // What the metric compares, and the dimension of its value.
                let (dim, kind) = match (word, component, qualifier) {
                    ("force", None, None) => {
                        (Dim::FORCE, Some(Metric::Plain(program::Metric::Force)))
                    }
                    ("speed", None, None) => {
                        (Dim::VELOCITY, Some(Metric::Plain(program::Metric::Speed)))
                    }
                    ("time", None, None) => (Dim::TIME, Some(Metric::Plain(program::Metric::Time))),
                    ("distance", None, None) => {
                        (Dim::LENGTH, Some(Metric::Plain(program::Metric::Distance)))
                    }
                    ("force", Some(_), None) | ("x" | "y" | "z", None, None)
                        if axis_of(component.unwrap_or(word)) >= space =>
                    {
                        let axis = component.unwrap_or(word);
                        misuse(
                            self,
                            format!(
                                "`{}` names axis {axis} of a task with {space} coordinates",
                                metric.name
                            ),
                            "a planar task has the coordinates x and y only",
                            metric.span,
                        );
                        (
                            if word == "force" {
                                Dim::FORCE
                            } else {
                                Dim::LENGTH
                            },
                            None,
                        )
                    }
                    ("force", Some(axis), None) => {
                        let mut direction = vec![0.0; space];
                        direction[axis_of(axis)] = 1.0;
                        (Dim::FORCE, Some(Metric::Force(direction)))
                    }
                    ("x" | "y" | "z", None, None) => {
                        (Dim::LENGTH, Some(Metric::Position(axis_of(word))))
                    }
                    ("force", None, Some(Qualifier::Along(d))) => {
                        let v = self.eval(d, Context::Constant);
                        self.expect_kind(&v, Kind::Direction, "along", d);
                        // A zero or infinite direction was refused as the direction
                        // it is (E0414); the others are normalised here.
                        let direction = match &v {
                            Val::Vector(c) if c.len() == space => {
                                let c: Vec<f64> = c.iter().map(|q| q.value).collect();
                                let length = c.iter().map(|x| x * x).sum::<f64>().sqrt();
                                (length > 0.0 && length.is_finite())
                                    .then(|| c.iter().map(|x| x / length).collect())
                            }
                            _ => None,
                        };
                        (Dim::FORCE, direction.map(Metric::Force))
                    }
                    ("distance", None, Some(Qualifier::To(name))) => {
                        if valleys.contains(&name.name)
                            || valleys.hills.contains(&name.name.as_str())
                        {
                            (Dim::LENGTH, Some(Metric::DistanceTo(name.name.clone())))
                        } else {
                            let help = did_you_mean(
                                &name.name,
                                valleys.in_order().chain(valleys.hills.iter().copied()),
                                || {
                                    "name a valley or a hill of this phase or of its task"
                                        .to_string()
                                },
                            );
                            self.diags.push(Diag::UnknownReference {
                                name: name.name.clone(),
                                what: "valley or hill",
                                help,
                                span: name.span,
                            });
                            (Dim::LENGTH, None)
                        }
                    }
                    (_, _, q) => {
                        let written = match q {
                            Some(Qualifier::Along(_)) => format!("`{} along`", metric.name),
                            Some(Qualifier::To(_)) => format!("`{} to`", metric.name),
                            None => format!("`{}`", metric.name),
                        };
                        misuse(
                            self,
                            format!("{written} is not a condition's metric"),
                            "a component (`force.y`) and a direction (`force along (0, 1)`) go with `force`, a name (`distance to seat`) with `distance`; `x`, `y` and `z` are the end-point's coordinates",
                            metric.span,
                        );
                        (Dim::NONE, None)
                    }
                };
                let v = self.eval(value, Context::Constant);
                if dim != Dim::NONE {
                    self.expect_kind(&v, Kind::Quantity(dim), word, value);
                }
                let value = scalar(&v)?;
                let op = op_of(op);
                Some(match kind? {
                    Metric::Plain(metric) => program::Condition::Compare { metric, op, value },
                    Metric::Force(direction) => program::Condition::Force {
                        direction,
                        op,
                        value,
                    },
                    Metric::Position(axis) => program::Condition::Position { axis, op, value },
                    Metric::DistanceTo(name) => program::Condition::DistanceTo { name, op, value },
                })
            }
            Condition::And(a, b) => {
                let a = self.condition(a, phase, valleys);
                let b = self.condition(b, phase, valleys);
                Some(program::Condition::And(Box::new(a?), Box::new(b?)))
            }
            Condition::Or(a, b) => {
                let a = self.condition(a, phase, valleys);
                let b = self.condition(b, phase, valleys);
                Some(program::Condition::Or(Box::new(a?), Box::new(b?)))
            }
            Condition::Paren(inner, _) => self.condition(inner, phase, valleys),
        }
    }
}

/// What a comparison reads, resolved.
enum Metric {
    Plain(program::Metric),
    /// The interface force along a unit direction.
    Force(Vec<f64>),
    Position(usize),
    DistanceTo(String),
}
