//! Gains derived from tolerances (eqs. 32–33) and admittances (eqs. 26, 30):
//! the one place where they are computed.

use imp_runtime::program::*;

/// A valley's gains from its tolerance: stiffness F_tol / X_tol per axis
/// (eq. 32) unless written, damping sqrt(2 k m) per axis with `mass` the
/// end-point mass plus any workpiece, kg (eq. 33) unless written. Fills the
/// gains the valley does not write and records both derivations (once per
/// primitive name).
#[allow(clippy::too_many_arguments)]
pub(crate) fn tolerance_gains(
    name: &str,
    (f_tol, x_tol): &(Vec<f64>, Vec<f64>),
    written_k: bool,
    stiffness: &mut Matrix,
    damping: &mut Option<Matrix>,
    mass: &[f64],
    with_workpiece: bool,
    derivations: &mut Vec<Derivation>,
) {
    let space = f_tol.len();
    let derived_k: Vec<f64> = f_tol.iter().zip(x_tol).map(|(f, x)| f / x).collect();
    let k_used: Vec<f64> = if written_k {
        (0..space).map(|i| stiffness[i][i]).collect()
    } else {
        derived_k.clone()
    };
    let derived_b = eq33_damping(&k_used, mass);
    record(
        derivations,
        Derivation {
            quantity: format!("{name}.stiffness"),
            rule: "F_tol / X_tol".to_string(),
            inputs: per_axis_inputs("F_tol", f_tol, "N")
                .into_iter()
                .chain(per_axis_inputs("X_tol", x_tol, "m"))
                .collect(),
            value: derived_k.clone(),
            unit: "N/m".to_string(),
            equation: "eq. 32".to_string(),
            overridden_by: written_k.then(|| stiffness[0][0]),
        },
    );
    let inputs = per_axis_inputs("k", &k_used, "N/m")
        .into_iter()
        .chain(per_axis_inputs("m", mass, "kg"))
        .collect();
    record(
        derivations,
        Derivation {
            quantity: format!("{name}.damping"),
            rule: if with_workpiece {
                "sqrt(2 k m), m = end-point + workpiece".to_string()
            } else {
                "sqrt(2 k m)".to_string()
            },
            inputs,
            value: derived_b.clone(),
            unit: "N*s/m".to_string(),
            equation: "eq. 33".to_string(),
            overridden_by: damping.as_ref().map(|d| d[0][0]),
        },
    );
    if !written_k {
        *stiffness = diagonal(&derived_k);
    }
    if damping.is_none() {
        *damping = Some(diagonal(&derived_b));
    }
}

/// Eq. (33) per axis: the damping b = √(2 k m) that makes a stiffness k on an inertia
/// m a Butterworth pair (ζ = 1/√2), for each pair of `stiffness` and `inertia` — N·s/m
/// from N/m and kg, or N·m·s/rad from N·m/rad and kg·m² (the orientation valleys').
pub(crate) fn eq33_damping(stiffness: &[f64], inertia: &[f64]) -> Vec<f64> {
    stiffness
        .iter()
        .zip(inertia)
        .map(|(k, m)| (2.0 * k * m).sqrt())
        .collect()
}

/// Records a derivation; [`distinct`] keeps the first of each quantity when
/// the task's list is complete (a primitive lowered more than once is derived
/// once).
pub(crate) fn record(derivations: &mut Vec<Derivation>, d: Derivation) {
    derivations.push(d);
}

/// The derivations with only the first of each quantity and value kept, in order: one
/// pass with a set (a search of the list per record was quadratic in the
/// number of derived primitives).
pub(crate) fn distinct(mut derivations: Vec<Derivation>) -> Vec<Derivation> {
    let mut seen = std::collections::HashSet::new();
    // A task's valley held with two payloads (issue 13 §5) derives two dampings,
    // told apart by their mass: both are kept.
    derivations.retain(|d| {
        let values: Vec<u64> = d.value.iter().map(|v| v.to_bits()).collect();
        seen.insert((d.quantity.clone(), values))
    });
    derivations
}

/// A diagonal matrix.
pub(crate) fn diagonal(d: &[f64]) -> Matrix {
    let n = d.len();
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect())
        .collect()
}

/// A damper's damping from its admittance Y, m/(N·s): 1 / Y (eq. 26), or
/// p² Y with a weight p², N²·s²/m² (eq. 30).
pub(crate) fn admittance_derivation(
    name: &str,
    y: f64,
    weight: Option<f64>,
    written: Option<f64>,
    space: usize,
) -> Derivation {
    let (rule, equation, value, inputs) = match weight {
        None => (
            "1 / Y",
            "eq. 26",
            1.0 / y,
            vec![("Y".to_string(), y, "m/N/s".to_string())],
        ),
        Some(p2) => (
            "p² Y",
            "eq. 30",
            p2 * y,
            vec![
                ("p²".to_string(), p2, "N^2*s^2/m^2".to_string()),
                ("Y".to_string(), y, "m/N/s".to_string()),
            ],
        ),
    };
    Derivation {
        quantity: format!("{name}.damping"),
        rule: rule.to_string(),
        inputs,
        value: vec![value; space],
        unit: "N*s/m".to_string(),
        equation: equation.to_string(),
        overridden_by: written,
    }
}

/// A derivation's input: one entry when every axis has the same value, else
/// one entry per axis under the same name.
fn per_axis_inputs(name: &str, values: &[f64], unit: &str) -> Vec<(String, f64, String)> {
    let uniform = values.windows(2).all(|w| w[0] == w[1]);
    let values = if uniform {
        &values[..values.len().min(1)]
    } else {
        values
    };
    values
        .iter()
        .map(|v| (name.to_string(), *v, unit.to_string()))
        .collect()
}
