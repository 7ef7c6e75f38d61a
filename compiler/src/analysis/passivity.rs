//! Passivity of nonlinear dampers: v · F(v) ≤ 0 for every velocity.

use imp_grammar::ast::Span;
use imp_runtime::program::Expr as E;

use super::common::{round, show, velocity_state};
use crate::diag::Diag;
use crate::lower::Lowerer;
use crate::symbolic;

/// A nonlinear damper is passive when v · F(v) ≤ 0 for every velocity; this
/// is checked over a sample of directions and speeds up to the speed limit
/// (or 2 m/s).
pub(crate) fn check_nonlinear_damper(
    lw: &mut Lowerer<'_>,
    name: &str,
    force: &[E],
    limit: Option<f64>,
    span: Span,
) {
    let n = force.len();
    let top = limit.unwrap_or(2.0).max(1e-3);
    let directions: Vec<Vec<f64>> = if n == 2 {
        (0..72)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 72.0;
                vec![a.cos(), a.sin()]
            })
            .collect()
    } else {
        let mut d = Vec::new();
        for i in 0..12 {
            let polar = (i as f64 + 0.5) * std::f64::consts::PI / 12.0;
            for j in 0..24 {
                let az = j as f64 * std::f64::consts::TAU / 24.0;
                d.push(vec![
                    polar.sin() * az.cos(),
                    polar.sin() * az.sin(),
                    polar.cos(),
                ]);
            }
        }
        d
    };
    for dir in &directions {
        for step in 1..=20 {
            let speed = top * step as f64 / 20.0;
            let v: Vec<f64> = dir.iter().map(|d| d * speed).collect();
            let s = velocity_state(&v);
            let power: f64 = force
                .iter()
                .zip(&v)
                .map(|(f, vi)| symbolic::evaluate(f, &s) * vi)
                .sum();
            if power > 1e-9 * (1.0 + speed) {
                lw.diags.push(Diag::ActiveDamper {
                    name: name.to_string(),
                    velocity: show(&v, "m/s"),
                    power: format!("{} W", round(power)),
                    span,
                });
                return;
            }
        }
    }
}
