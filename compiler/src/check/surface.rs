//! The world's contact surfaces (issue 13 §5): the friction of walls, and
//! finite surfaces, `patch` and `box`, resolved to the program's
//! [`Surface`] with their shapes checked (E0459).

use imp_runtime::program::{ContactGains, Surface, SurfaceShape};

use super::resolve::unit;
use super::*;
use crate::eval::RotVal;

impl Checker<'_> {
    /// A friction property of a contact (`friction`, `viscous`): zero when not
    /// written; a negative one is refused (E0414), for it would push a sliding
    /// end-point along.
    pub(super) fn friction(&mut self, c: &mut Checked<'_>, slot: &str) -> f64 {
        let Some((value, span)) = c.given.take_num_at(slot) else {
            return 0.0;
        };
        if value < 0.0 {
            self.diags.push(Diag::OutOfRange {
                what: format!("`{slot}` is negative"),
                help: "friction only resists sliding: give zero or more".to_string(),
                span,
                label: "negative".to_string(),
            });
            return 0.0;
        }
        value
    }

    /// A `patch NAME …` or `box NAME …` of the world: `None` when a property
    /// it needs is missing or wrong (each reported once).
    pub(super) fn surface(&mut self, c: &mut Checked<'_>, name: String) -> Option<Surface> {
        let span_of =
            |c: &Checked<'_>, slot: &str| c.given.get(slot).map_or(c.s.head.span, |e| e.value_span);
        let head = c.head.name;
        let what = format!("{head} `{name}`");
        let center = c.given.take_vector("at");
        let radius_span = span_of(c, "radius");
        let radius = c.given.take_num("radius").unwrap_or(0.0);
        let stiffness_span = span_of(c, "stiffness");
        let stiffness = c.given.take_num("stiffness");
        let damping_span = span_of(c, "damping");
        let damping = c.given.take_num("damping").unwrap_or(0.0);
        let friction = self.friction(c, "friction");
        let viscous = self.friction(c, "viscous");
        let mut ok = true;
        let shape = if head == "patch" {
            let normal = c.given.take_vector("normal").map(|n| unit(&n));
            let along_span = span_of(c, "along");
            let along = c.given.take_vector("along");
            let size = if self.space == 2 {
                c.given.take_num("size").map(|s| vec![s])
            } else {
                c.given.take_vector("size")
            };
            let normal = self.need(c, "normal", normal);
            let size = self.need(c, "size", size);
            let (normal, size) = (normal?, size?);
            // The first in-plane axis: `along` with its part along the
            // normal taken out; in the plane, the normal turned by −90°
            // when not written.
            let along = match along {
                Some(a) => a,
                None if self.space == 2 => vec![normal[1], -normal[0]],
                None => {
                    self.diags.push(Diag::SurfaceShape {
                        what: format!("{what} has no `along`"),
                        help: "in space a patch's edges need a direction: write the first in-plane axis, `along (1, 0, 0)`; its `size` is `(edge along it, edge along normal × along)`".to_string(),
                        span: c.s.head.span,
                        label: "which way do its edges run?".to_string(),
                    });
                    return None;
                }
            };
            let dot: f64 = along.iter().zip(&normal).map(|(a, n)| a * n).sum();
            let in_plane: Vec<f64> = along
                .iter()
                .zip(&normal)
                .map(|(a, n)| a - dot * n)
                .collect();
            let length = in_plane.iter().map(|x| x * x).sum::<f64>().sqrt();
            let scale = along.iter().map(|x| x * x).sum::<f64>().sqrt();
            if length.is_nan() || length <= 1e-9 * scale {
                self.diags.push(Diag::SurfaceShape {
                    what: format!("the `along` of {what} is parallel to its normal"),
                    help: "`along` is a direction in the patch's plane, the first of its edges: give one perpendicular to the normal".to_string(),
                    span: along_span,
                    label: "along the normal".to_string(),
                });
                return None;
            }
            SurfaceShape::Patch {
                center: center.clone().unwrap_or_default(),
                normal,
                along: unit(&in_plane),
                size,
                radius,
            }
        } else {
            let size = c.given.take_vector("size");
            let orientation_span = span_of(c, "orientation");
            let written = c.given.take("orientation");
            let angle_span = span_of(c, "angle");
            let angle = c.given.take_num("angle");
            let is_axis = matches!(
                written.as_ref().map(|e| &e.got),
                Some(Got::Val(Val::Rotation(RotVal::Axis(_))))
            );
            if angle.is_some() && !is_axis {
                self.diags.push(Diag::SurfaceShape {
                    what: format!("the `angle` of {what} turns nothing"),
                    help: "`angle` is the angle of an `orientation axis(x, y, z)`; turn a box in the plane with `orientation 30 deg`".to_string(),
                    span: angle_span,
                    label: "no `axis(…)` to turn about".to_string(),
                });
                ok = false;
            }
            if is_axis && angle.is_none() {
                self.diags.push(Diag::SurfaceShape {
                    what: format!("the `axis` of {what} has no `angle`"),
                    help: "say how far the box is turned about the axis: `orientation axis(0, 0, 1) angle 30 deg`".to_string(),
                    span: orientation_span,
                    label: "turned by how much?".to_string(),
                });
                ok = false;
            }
            let orientation = match written {
                Some(e) if ok => self.orientation_value(e.got, angle, orientation_span),
                Some(_) => None,
                // Not written: the box's edges along the world axes.
                None => Some([1.0, 0.0, 0.0, 0.0]),
            };
            let size = self.need(c, "size", size)?;
            SurfaceShape::Box {
                center: center.clone().unwrap_or_default(),
                size,
                orientation: orientation?,
                radius,
            }
        };
        let center = self.need(c, "at", center);
        let stiffness = self.need(c, "stiffness", stiffness);
        let (size, radius) = match &shape {
            SurfaceShape::Patch { size, radius, .. } | SurfaceShape::Box { size, radius, .. } => {
                (size.clone(), *radius)
            }
        };
        // Edges and the rounding are positive (the structure rules, E0414).
        if size.iter().any(|e| e.is_nan() || *e <= 0.0) || radius < 0.0 {
            ok = false;
        }
        for (slot, bad, wrong, span, help) in [
            (
                "stiffness",
                stiffness.is_some_and(|k| k <= 0.0),
                "not positive",
                stiffness_span,
                "a contact pushes the end-point out: give a positive stiffness",
            ),
            (
                "damping",
                damping < 0.0,
                "negative",
                damping_span,
                "a contact's damping only dissipates: give zero or more",
            ),
        ] {
            if bad {
                self.diags.push(Diag::OutOfRange {
                    what: format!("the `{slot}` of {what} is {wrong}"),
                    help: help.to_string(),
                    span,
                    label: wrong.to_string(),
                });
                ok = false;
            }
        }
        // The rounding is taken from the declared edges: at most half the
        // smallest, where the rounded edges meet.
        let smallest = size.iter().copied().fold(f64::INFINITY, f64::min);
        if ok && radius > smallest / 2.0 {
            self.diags.push(Diag::SurfaceShape {
                what: format!(
                    "the `radius` of {what} is more than half its smallest edge"
                ),
                help: format!(
                    "the rounding is cut out of the declared size, so it can be at most half the smallest edge ({}): lower it, or make the {head} larger",
                    crate::number::quantity(smallest / 2.0, "m")
                ),
                span: radius_span,
                label: "too round".to_string(),
            });
            ok = false;
        }
        let (center, stiffness) = (center?, stiffness?);
        let shape = match shape {
            SurfaceShape::Patch {
                normal,
                along,
                size,
                radius,
                ..
            } => SurfaceShape::Patch {
                center,
                normal,
                along,
                size,
                radius,
            },
            SurfaceShape::Box {
                size,
                orientation,
                radius,
                ..
            } => SurfaceShape::Box {
                center,
                size,
                orientation,
                radius,
            },
        };
        ok.then_some(Surface {
            name,
            shape,
            gains: ContactGains {
                stiffness,
                damping,
                friction,
                viscous,
            },
        })
    }
}
