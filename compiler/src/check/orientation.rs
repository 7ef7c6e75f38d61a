//! Orientation on valleys (issue 12): `orientation rpy(…)`, `quat(…)` or `axis(…)`
//! with an `angle` (the end angle φ for a planar arm), `rotational stiffness` and
//! `rotational damping`, the `torque`/`angle` pair of a tolerance, and a moving target's
//! `to` (the slerp's end, over the valley's `over`). The valley's
//! orientation becomes a node of its own ([`PrimKind::Orientation`]), which lowering
//! turns into the program's orientation valley.

use std::borrow::Cow;

use crate::eval::RotVal;
use crate::tree::PrimKind;

use super::*;

/// The two-word properties: `rotational` followed by one of these (`rotational speed`
/// is a `limit`'s, on the angular speed).
const ROTATIONAL: &[&str] = &["stiffness", "damping", "speed"];

/// The clauses of a statement with `rotational stiffness …` and `rotational damping …`
/// read as one property each: a `rotational` with no value of its own right before
/// `stiffness` or `damping` names the rotational gain (the property's span covers
/// both words). Any other clause is as written.
pub(super) fn rotational_clauses(clauses: &[ast::Clause]) -> Cow<'_, [ast::Clause]> {
    let joins = |i: usize| {
        clauses[i].name.name == "rotational"
            && clauses[i].value.is_none()
            && clauses
                .get(i + 1)
                .is_some_and(|next| ROTATIONAL.contains(&next.name.name.as_str()) && !next.comma)
    };
    if !(0..clauses.len()).any(joins) {
        return Cow::Borrowed(clauses);
    }
    let mut out = Vec::with_capacity(clauses.len());
    let mut i = 0;
    while i < clauses.len() {
        if joins(i) {
            let (first, next) = (&clauses[i], &clauses[i + 1]);
            out.push(ast::Clause {
                name: ast::Ident {
                    name: format!("rotational {}", next.name.name),
                    span: first.name.span.to(next.name.span),
                },
                value: next.value.clone(),
                comma: first.comma,
                span: first.span.to(next.span),
            });
            i += 2;
        } else {
            out.push(clauses[i].clone());
            i += 1;
        }
    }
    Cow::Owned(out)
}

impl<'a> Checker<'a> {
    /// The orientation part of a valley, when it has an `orientation`: its target as a
    /// unit quaternion `[w, x, y, z]` (w ≥ 0), its gains (N·m/rad and N·m·s/rad, in the
    /// target's axes, 1 × 1 about z for a planar arm) and its `torque`/`angle`
    /// tolerance. Takes every orientation property out of the statement; the rules
    /// between them are `check::structure`'s.
    pub(super) fn valley_orientation(
        &mut self,
        c: &mut Checked<'_>,
        tolerance: Option<(f64, f64)>,
    ) -> Option<PrimKind> {
        let r = crate::analysis::rotation_size(self.space);
        let span = c.given.get("orientation").map(|e| e.value_span);
        let written = c.given.take("orientation");
        let angle = c.given.take_num("angle");
        let stiffness = c.given.take_gain("rotational stiffness", r);
        let damping = c.given.take_gain("rotational damping", r);
        let to_span = c.given.get("to").map(|e| e.value_span);
        let to = c.given.take("to");
        // A schedule's time is the valley's `over`, shared with a position path's
        // (which takes it there).
        let over = match c.given.get("over").and_then(Entry::val) {
            Some(Val::Num(q)) => Some(q.value),
            _ => None,
        };
        let written = written?;
        let span = span.unwrap_or(c.s.head.span);
        let target = self.orientation_value(written.got, angle, span)?;
        let schedule = match to {
            Some(to) => {
                let end = self.orientation_value(to.got, None, to_span.unwrap_or(span))?;
                // The structure rules require `over` with a `to`.
                Some((end, over?))
            }
            None => None,
        };
        Some(PrimKind::Orientation {
            target,
            stiffness,
            damping,
            tolerance,
            schedule,
        })
    }

    /// An orientation's value as a unit quaternion `[w, x, y, z]` (w ≥ 0): a planar end
    /// angle, a `rpy(…)` or `quat(…)`, or an `axis(…)` with its `angle` (`None` for an
    /// axis without one, which the structure rules refuse); E0432 for a turn out of
    /// the plane of a planar arm.
    pub(super) fn orientation_value(
        &mut self,
        got: Got,
        angle: Option<f64>,
        span: Span,
    ) -> Option<[f64; 4]> {
        let target = match got {
            // The planar end angle φ: a turn about z.
            Got::Val(Val::Num(q)) => turn_about_z(q.value),
            Got::Val(Val::Rotation(RotVal::Quaternion(q))) => q,
            Got::Val(Val::Rotation(RotVal::Axis(axis))) => {
                // The structure rules require the `angle` of an `axis`.
                let angle = angle?;
                let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::from(axis));
                let q = nalgebra::UnitQuaternion::from_axis_angle(&axis, angle);
                let c = q.quaternion().coords;
                let sign = if c.w < 0.0 { -1.0 } else { 1.0 };
                [sign * c.w, sign * c.x, sign * c.y, sign * c.z]
            }
            // An error already reported.
            _ => return None,
        };
        if self.space == 2 && (target[1].abs() > 1e-12 || target[2].abs() > 1e-12) {
            self.diags.push(Diag::PlanarOrientation { span });
            return None;
        }
        Some(if self.space == 2 {
            // Exactly a turn about z.
            let norm = target[0].hypot(target[3]);
            [target[0] / norm, 0.0, 0.0, target[3] / norm]
        } else {
            target
        })
    }
}

/// `[w, x, y, z]` of a turn by `phi` about z, with w ≥ 0.
fn turn_about_z(phi: f64) -> [f64; 4] {
    let (w, z) = ((phi / 2.0).cos(), (phi / 2.0).sin());
    if w < 0.0 {
        [-w, 0.0, 0.0, -z]
    } else {
        [w, 0.0, 0.0, z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A turn by φ about z: (cos φ/2, 0, 0, sin φ/2), sign chosen so w ≥ 0 (φ = 270° is
    /// the same orientation as −90°).
    #[test]
    fn a_turn_about_z_is_its_half_angle_quaternion() {
        let q = turn_about_z(std::f64::consts::FRAC_PI_2);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[0] - h).abs() < 1e-15 && (q[3] - h).abs() < 1e-15);
        let q = turn_about_z(1.5 * std::f64::consts::PI);
        assert!((q[0] - h).abs() < 1e-15 && (q[3] + h).abs() < 1e-15);
    }
}
