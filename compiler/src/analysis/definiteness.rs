//! Symmetry and definiteness of stiffness and damping matrices: a valley's
//! stiffness must be symmetric positive semidefinite and not zero (a zero
//! eigenvalue is a free direction), every damping matrix symmetric positive
//! semidefinite.

use imp_grammar::ast::Span;
use imp_runtime::program::*;
use nalgebra::DMatrix;

use super::Sink;
use super::common::{apart, number, vector};
use crate::diag::Diag;

pub(crate) fn matrix(m: &Matrix) -> DMatrix<f64> {
    let n = m.len();
    DMatrix::from_fn(n, n, |i, j| m[i][j])
}

/// The eigenvalues and unit eigenvectors of a symmetric matrix, smallest first.
pub(crate) fn eigen(m: &Matrix) -> Vec<(f64, Vec<f64>)> {
    let e = matrix(m).symmetric_eigen();
    let mut pairs: Vec<(f64, Vec<f64>)> = e
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(i, l)| (*l, e.eigenvectors.column(i).iter().copied().collect()))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs
}

pub(crate) fn largest_eigenvalue(m: &Matrix) -> f64 {
    eigen(m).last().map_or(0.0, |p| p.0)
}

pub(crate) fn check_symmetric(
    lw: &mut Sink,
    name: &str,
    what: &str,
    unit: &str,
    m: &Matrix,
    span: Span,
) {
    let n = m.len();
    let scale = m
        .iter()
        .flatten()
        .fold(0.0f64, |a, x| a.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    // Index loops: both m[i][j] and m[j][i] are read.
    #[allow(clippy::needless_range_loop)]
    for i in 0..n {
        for j in i + 1..n {
            if (m[i][j] - m[j][i]).abs() > 1e-9 * scale {
                let (ij, ji) = apart(m[i][j], m[j][i]);
                lw.diags.push(Diag::NotSymmetric {
                    name: name.to_string(),
                    what: what.to_string(),
                    i: i + 1,
                    j: j + 1,
                    ij: format!("{ij} {unit}"),
                    ji: format!("{ji} {unit}"),
                    sym: if what.ends_with("damping") { "D" } else { "K" },
                    span,
                });
                return;
            }
        }
    }
}

pub(crate) fn symmetric_part(m: &Matrix) -> Matrix {
    let n = m.len();
    (0..n)
        .map(|i| (0..n).map(|j| 0.5 * (m[i][j] + m[j][i])).collect())
        .collect()
}

/// A valley's stiffness must be positive semidefinite and not zero: a
/// negative eigenvalue makes its bottom a saddle, and a stiffness with no
/// positive eigenvalue holds nothing (E0505). A zero eigenvalue, within
/// 1e-12 of the largest, is a free direction (issue 13 §1): no restoring
/// force along it. Returns the free directions (unit, world frame).
pub(crate) fn check_definite(lw: &mut Sink, name: &str, k: &Matrix, span: Span) -> Vec<Vec<f64>> {
    let pairs = eigen(&symmetric_part(k));
    let largest = pairs.last().map_or(0.0, |p| p.0);
    let zero = 1e-12 * largest.abs();
    if let Some((l, dir)) = pairs.first()
        && (*l < -zero || largest <= 0.0)
    {
        lw.diags.push(Diag::NotPositiveDefinite {
            name: name.to_string(),
            eigenvalue: format!("{} N/m", number(*l)),
            direction: vector(dir, ""),
            span,
        });
        return Vec::new();
    }
    pairs
        .into_iter()
        .filter(|(l, _)| *l <= zero)
        .map(|(_, d)| d)
        .collect()
}

pub(crate) fn check_semidefinite(lw: &mut Sink, name: &str, d: &Matrix, span: Span) {
    let scale = d.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if let Some((l, dir)) = eigen(&symmetric_part(d)).into_iter().next()
        && l < -1e-12 * scale.max(1.0)
    {
        lw.diags.push(Diag::NotSemidefinite {
            name: name.to_string(),
            eigenvalue: format!("{} N*s/m", number(l)),
            direction: vector(&dir, ""),
            span,
        });
    }
}
