//! Orientation on valleys (issue 12): `orientation rpy(…)`, `quat(…)` or `axis(…)`
//! with an `angle` (the end angle φ for a planar arm), `rotational stiffness` and
//! `rotational damping`, and the `torque`/`angle` pair of a tolerance. The valley's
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
        let written = written?;
        let span = span.unwrap_or(c.s.head.span);
        let target = match written.got {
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
        let target = if self.space == 2 {
            // Exactly a turn about z.
            let norm = target[0].hypot(target[3]);
            [target[0] / norm, 0.0, 0.0, target[3] / norm]
        } else {
            target
        };
        Some(PrimKind::Orientation {
            target,
            stiffness,
            damping,
            tolerance,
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
