//! Lowering the primitives: each node of the checked tree becomes the
//! runtime's `Field`, with the gains a tolerance or an admittance derives
//! (eqs. 26, 30, 32–33) computed by `analysis::gains`, the one place.

use imp_runtime::program::{Derivation, Field, Matrix, Press};

use super::Lowerer;
use crate::analysis::gains::{self, diagonal};
use crate::diag::Diag;
use crate::tree::{Admittance, DamperGain, PrimKind};

/// A valley's tolerance as given: force (N) and position (m) per axis.
type Tolerance = Option<(Vec<f64>, Vec<f64>)>;

impl Lowerer<'_> {
    /// The field of one primitive, and the tolerance it was derived from.
    pub(super) fn field(&mut self, name: &str, kind: &PrimKind) -> (Field, Tolerance) {
        let field = match kind {
            PrimKind::Valley {
                target,
                stiffness,
                damping,
                tolerance,
                bound,
                free,
            } => {
                let mut field = self.valley(name, target, stiffness, damping, tolerance, *bound);
                // A free direction n (unit): no restoring force along it,
                // written or derived, K ← P K P with P = I − n nᵀ (symmetric
                // positive semidefinite, n its null direction); the damping is
                // kept, since it is what brings the end-point to rest along n.
                if let (Some(n), Field::Valley { stiffness, .. }) = (free, &mut field) {
                    *stiffness = project_off(stiffness, n);
                }
                return (field, tolerance.clone());
            }
            PrimKind::Press { .. } => return (self.press(name, kind), None),
            PrimKind::Hill {
                shape,
                radius,
                height,
            } => Field::Hill {
                shape: shape.clone(),
                radius: *radius,
                height: *height,
            },
            PrimKind::Damper { damping, reference } => self.damper(name, damping, reference),
            PrimKind::NonlinearDamper { force } => Field::NonlinearDamper {
                force: force.clone(),
            },
            PrimKind::Spring { potential, force } => Field::Potential {
                potential: potential.clone(),
                force: force.clone(),
            },
            PrimKind::ForceField { force } => Field::ForceField {
                force: force.clone(),
            },
            PrimKind::Bias { force } => Field::Bias {
                force: force.clone(),
            },
            PrimKind::Posture {
                q,
                stiffness,
                damping,
            } => Field::Posture {
                q: q.clone(),
                stiffness: stiffness.expand(q.len()),
                // No damping written: the posture valley is purely elastic.
                damping: damping
                    .as_ref()
                    .map_or_else(|| vec![0.0; q.len()], |d| d.expand(q.len())),
            },
            PrimKind::Barrier {
                joint,
                range,
                margin,
                height,
            } => Field::Barrier {
                // `joints` (no index) is every joint.
                joints: match joint {
                    Some((j, _)) => vec![*j],
                    None => (0..self.n_joints).collect(),
                },
                range: *range,
                margin: *margin,
                height: *height,
            },
            PrimKind::Orientation {
                target,
                stiffness,
                damping,
                tolerance,
                schedule,
            } => {
                let mut field = self.orientation(name, target, stiffness, damping, *tolerance);
                if let (Field::Orientation { schedule: s, .. }, Some((to, time))) =
                    (&mut field, schedule)
                {
                    *s = Some(imp_runtime::program::OrientationSchedule {
                        to: to.to_vec(),
                        time: *time,
                    });
                }
                field
            }
            PrimKind::RotationalDamper { damping } => Field::RotationalDamper {
                damping: damping.clone(),
            },
            PrimKind::BiasTorque { torque } => Field::BiasTorque {
                torque: torque.clone(),
            },
        };
        (field, None)
    }

    fn valley(
        &mut self,
        name: &str,
        target: &imp_runtime::program::Target,
        stiffness: &Option<Matrix>,
        damping: &Option<Matrix>,
        tolerance: &Tolerance,
        bound: Option<f64>,
    ) -> Field {
        let n = self.space;
        let written_k = stiffness.is_some();
        // The checker requires a stiffness or a tolerance (E0403); with only
        // a tolerance, the stiffness is derived into this zero (eq. 32).
        let mut stiffness = stiffness.clone().unwrap_or_else(|| diagonal(&vec![0.0; n]));
        let mut damping = damping.clone();
        if let Some(tolerance) = tolerance {
            gains::tolerance_gains(
                name,
                tolerance,
                written_k,
                &mut stiffness,
                &mut damping,
                &self.endpoint_mass,
                self.workpiece > 0.0,
                &mut self.derivations,
            );
        }
        Field::Valley {
            target: target.clone(),
            stiffness,
            damping,
            bound,
        }
    }

    /// An orientation valley (issue 12): its target and gains, the gains a `torque`
    /// and `angle` tolerance derives (k_r = τ_tol / θ_tol, b_r = √(2 k_r I), eqs. 32–33
    /// applied to rotation).
    fn orientation(
        &mut self,
        name: &str,
        target: &[f64; 4],
        stiffness: &Option<Matrix>,
        damping: &Option<Matrix>,
        tolerance: Option<(f64, f64)>,
    ) -> Field {
        let r = crate::analysis::rotation_size(self.space);
        let inertia = self.inertia.map(|(i, _)| i);
        let mut stiffness_used = stiffness.clone();
        let mut damping_used = damping.clone();
        if let Some(tolerance) = tolerance {
            crate::analysis::rotational_tolerance_gains(
                name,
                tolerance,
                &mut stiffness_used,
                &mut damping_used,
                inertia,
                target,
                r,
                &mut self.derivations,
            );
        }
        Field::Orientation {
            target: target.to_vec(),
            // The checker requires a rotational stiffness or a tolerance.
            stiffness: stiffness_used.unwrap_or_else(|| diagonal(&vec![0.0; r])),
            damping: damping_used,
            schedule: None,
        }
    }

    /// E0430 when the arm has fewer joints than the task with orientation has
    /// coordinates (the spherical arm named as such); `span` is the orientation's. (A
    /// missing end-point inertia is the validator's, E0431.)
    pub(super) fn orientation_controllable(&mut self, span: imp_grammar::ast::Span, what: &str) {
        let r = crate::analysis::rotation_size(self.space);
        let coordinates = self.space + r;
        if self.n_joints < coordinates {
            let why = if self.spherical {
                "the spherical arm's three joints (base yaw, shoulder pitch, prismatic reach) all go to the position, so its orientation follows from where the end-point is".to_string()
            } else {
                format!(
                    "it has {} joint{} for a pose of {coordinates} coordinates",
                    self.n_joints,
                    if self.n_joints == 1 { "" } else { "s" }
                )
            };
            self.diags.push(Diag::OrientationUncontrollable {
                robot: self.robot_name.clone(),
                why,
                what: what.to_string(),
                coordinates,
                position: self.space,
                rotation: r,
                span,
            });
        }
    }

    /// A press (issue 13 §2), the impedance way: a valley along the normal n
    /// only (K = k n nᵀ, free across it) whose target lies `depth = F / k`
    /// behind the contact point x_c, so that against a rigid surface through
    /// x_c its force is k · depth = F along n; the tangential behaviour is the
    /// other primitives'. k is written or derived from the tolerance (eq. 32),
    /// the damping along n written or derived as √(2 k m) with m the mass
    /// along n (eq. 33). With an approach `speed` v_a (issue 13 §3) the valley
    /// is bounded at F (unless a bound is written, which E0450 keeps at or
    /// above F) and damped along n with b = bound / v_a: far from the surface
    /// the press then pushes with at most its bound against that damping, and
    /// so drives the end-point toward the surface at no more than v_a
    /// (`analysis::contact` proves the approach of the whole phase). The
    /// setpoint is kept in `Program::presses` for the run summary.
    fn press(&mut self, name: &str, kind: &PrimKind) -> Field {
        let PrimKind::Press {
            contact,
            normal,
            force,
            stiffness,
            tolerance,
            damping,
            bound,
            approach,
        } = kind
        else {
            unreachable!("press lowers only presses")
        };
        let along =
            |m: &[f64]| -> f64 { normal.iter().zip(m).map(|(n, v)| n * n * v).sum::<f64>() };
        // The checker requires a stiffness or a tolerance (E0403); with only
        // a tolerance, the stiffness is derived into this zero (eq. 32).
        let mut k = vec![vec![stiffness.unwrap_or(0.0)]];
        let mut b = damping.map(|d| vec![vec![d]]);
        // A gentle approach: bounded at F, damped with bound / v_a (the
        // checker refuses `speed` with `damping`, E0408).
        let bound = bound.or(approach.map(|_| *force));
        if let (Some(v), Some(cap)) = (approach, bound) {
            let gain = cap / v;
            b = Some(vec![vec![gain]]);
            gains::record(
                &mut self.derivations,
                Derivation {
                    quantity: format!("{name}.damping"),
                    rule: "bound / v_approach".to_string(),
                    inputs: vec![
                        ("bound".to_string(), cap, "N".to_string()),
                        ("v_approach".to_string(), *v, "m/s".to_string()),
                    ],
                    value: vec![gain],
                    unit: "N*s/m".to_string(),
                    equation: "along the normal; the valley, bounded at its force, pushes against this damping at no more than the approach speed".to_string(),
                    overridden_by: None,
                },
            );
        }
        if let Some((f_tol, x_tol)) = tolerance {
            gains::tolerance_gains(
                name,
                &(vec![*f_tol], vec![*x_tol]),
                stiffness.is_some(),
                &mut k,
                &mut b,
                &[along(&self.endpoint_mass)],
                self.workpiece > 0.0,
                &mut self.derivations,
            );
        }
        let k = k[0][0];
        let depth = force / k;
        let target: Vec<f64> = contact
            .iter()
            .zip(normal)
            .map(|(c, n)| c + depth * n)
            .collect();
        gains::record(
            &mut self.derivations,
            Derivation {
                quantity: format!("{name}.depth"),
                rule: "F / k".to_string(),
                inputs: vec![
                    ("F".to_string(), *force, "N".to_string()),
                    ("k".to_string(), k, "N/m".to_string()),
                ],
                value: vec![depth],
                unit: "m".to_string(),
                equation: "the target lies this far behind the contact along the normal, so that F = k · depth against a rigid surface".to_string(),
                overridden_by: None,
            },
        );
        gains::record(
            &mut self.derivations,
            Derivation {
                quantity: format!("{name}.target"),
                rule: format!(
                    "x_c + depth · n, n = ({})",
                    normal
                        .iter()
                        .map(|x| crate::number::number(*x))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                inputs: contact
                    .iter()
                    .map(|c| ("x_c".to_string(), *c, "m".to_string()))
                    .chain(std::iter::once((
                        "depth".to_string(),
                        depth,
                        "m".to_string(),
                    )))
                    .collect(),
                value: target.clone(),
                unit: "m".to_string(),
                equation: "a valley along n only, free across it".to_string(),
                overridden_by: None,
            },
        );
        self.presses.push(Press {
            primitive: name.to_string(),
            direction: normal.clone(),
            force: *force,
        });
        // g n nᵀ, with a negative zero (from a negative normal component)
        // written as zero.
        let outer = |g: f64| -> Matrix {
            normal
                .iter()
                .map(|a| normal.iter().map(|c| g * a * c + 0.0).collect())
                .collect()
        };
        Field::Valley {
            target: imp_runtime::program::Target::Fixed(target),
            stiffness: outer(k),
            damping: b.map(|b| outer(b[0][0])),
            bound,
        }
    }

    fn damper(&mut self, name: &str, damping: &DamperGain, reference: &Option<Vec<f64>>) -> Field {
        let n = self.space;
        let damping = match damping {
            DamperGain::Written(d) => d.clone(),
            // A damping written out overrides one derived from an
            // admittance (eqs. 26, 30); the derivation is recorded either way.
            DamperGain::Admittance(Admittance { y, weight }, written) => {
                let derivation = gains::admittance_derivation(
                    name,
                    *y,
                    *weight,
                    written.as_ref().map(|m| m[0][0]),
                    n,
                );
                let derived = diagonal(&derivation.value);
                gains::record(&mut self.derivations, derivation);
                written.clone().unwrap_or(derived)
            }
        };
        Field::Damper {
            damping,
            // No reference written: the damper resists all motion (v₀ = 0).
            reference: reference.clone().unwrap_or_else(|| vec![0.0; n]),
        }
    }
}

/// `P K P` with `P = I − n nᵀ` for a unit direction `n`: the stiffness with
/// every force along `n` and every coupling into it removed.
fn project_off(k: &Matrix, n: &[f64]) -> Matrix {
    let dim = k.len();
    let p: Matrix = (0..dim)
        .map(|i| {
            (0..dim)
                .map(|j| {
                    f64::from(u8::from(i == j))
                        - n.get(i).unwrap_or(&0.0) * n.get(j).unwrap_or(&0.0)
                })
                .collect()
        })
        .collect();
    let mul = |a: &Matrix, b: &Matrix| -> Matrix {
        (0..dim)
            .map(|i| {
                (0..dim)
                    .map(|j| (0..dim).map(|l| a[i][l] * b[l][j]).sum())
                    .collect()
            })
            .collect()
    };
    let pkp = mul(&mul(&p, k), &p);
    // Exactly symmetric, whatever the rounding of the products.
    (0..dim)
        .map(|i| (0..dim).map(|j| 0.5 * (pkp[i][j] + pkp[j][i])).collect())
        .collect()
}
