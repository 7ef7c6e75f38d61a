//! What the derivations assume: gains derived for the commanded end-point
//! mass (eq. 33, and the admittance rules of eqs. 26 and 30) hold only when
//! the controller measures the interface force.

use std::collections::HashMap;

use imp_grammar::ast::Span;
use imp_runtime::program::{Derivation, Phase, World};

use super::{Lowered, Sink};
use crate::diag::Diag;

/// Warns (W0521) for every damping derived by eq. 33, 26 or 30 and used as
/// derived, when the world exerts external forces (noise, walls, a
/// workpiece) and `sensing force` is off. Eq. (12) makes the end-point obey
/// M dV/dt = F − F_int only with F_int measured; without it the controller
/// commands M dV/dt = F and the interface force acts through the arm's own
/// mobility, so Appendix III's stationary variances Var(X) = S / (2 b k)
/// and Var(V) = S / (2 b m) do not hold.
pub(crate) fn check_sensing(
    lw: &mut Sink,
    derivations: &[Derivation],
    phases: &[(&Phase, Vec<Lowered<'_>>)],
    world: &World,
    items: &HashMap<String, Span>,
) {
    if world.force_sensing {
        return;
    }
    // The first declared source of external force is where it acts.
    let Some(force_span) = [
        "world.noise",
        "world.wall",
        "world.patch",
        "world.box",
        "world.workpiece",
    ]
    .iter()
    .find_map(|k| items.get(*k))
    .copied() else {
        return;
    };
    for d in derivations {
        let derived_for_mass = matches!(d.equation.as_str(), "eq. 33" | "eq. 26" | "eq. 30");
        if !derived_for_mass || d.overridden_by.is_some() {
            continue;
        }
        let Some(name) = d.quantity.strip_suffix(".damping") else {
            continue;
        };
        let Some(l) = phases
            .iter()
            .flat_map(|(_, l)| l)
            .find(|l| l.primitive.name == name)
        else {
            continue;
        };
        let span = ["tolerance", "admittance"]
            .iter()
            .find_map(|p| l.props.get(*p))
            .copied()
            .unwrap_or(l.head);
        lw.diags.push(Diag::SensingOff {
            name: name.to_string(),
            equation: d.equation.clone(),
            rule: format!("b = {}", d.rule),
            span,
            force_span,
        });
    }
}
