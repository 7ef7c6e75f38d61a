//! Dynamic stability: every phase with an elastic field damps every direction.

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use super::common::{show, velocity_state};
use super::definiteness::{eigen, symmetric_part};
use super::{Lowered, Sink};
use crate::diag::Diag;
use crate::symbolic;

/// Warns when an elastic field has no dissipation along some direction: the
/// end-point can oscillate without end (Hogan: "the complete impedance must
/// be planned, not just the elastic behavior").
pub(crate) fn stability(lw: &mut Sink, phase: &Phase, lowered: &[Lowered<'_>], space: usize) {
    let mut d = vec![vec![0.0; space]; space];
    let mut elastic: Option<Span> = None;
    for l in lowered {
        let add = |d: &mut Matrix, m: &Matrix| {
            for i in 0..space {
                for j in 0..space {
                    d[i][j] += m[i][j];
                }
            }
        };
        match &l.primitive.field {
            Field::Valley { damping, .. } => {
                elastic.get_or_insert(l.head);
                if let Some(m) = damping {
                    add(&mut d, m);
                }
            }
            Field::Hill { .. } | Field::Potential { .. } | Field::ForceField { .. } => {
                elastic.get_or_insert(l.head);
            }
            Field::Damper { damping, .. } => add(&mut d, damping),
            Field::NonlinearDamper { force } => {
                // The damping it gives at small speeds, by columns: −F(ε eᵢ)/ε.
                let eps = 1e-3;
                for i in 0..space {
                    let mut v = vec![0.0; space];
                    v[i] = eps;
                    let s = velocity_state(&v);
                    for (j, f) in force.iter().enumerate() {
                        d[j][i] -= symbolic::evaluate(f, &s) / eps;
                    }
                }
            }
            _ => {}
        }
    }
    let Some(span) = elastic else { return };
    let pairs = eigen(&symmetric_part(&d));
    let scale = pairs.last().map_or(0.0, |p| p.0.abs());
    if let Some((l, dir)) = pairs.first()
        && *l <= 1e-9 * scale.max(1e-12)
    {
        lw.diags.push(Diag::Undamped {
            phase: phase.name.clone(),
            direction: show(dir, ""),
            span,
        });
    }
}
