//! `imp compile --explain`: every derived value with its rule, inputs, result
//! and the paper's equation, then the certificates, as text.

use std::fmt::Write as _;

use imp_runtime::program::{Derivation, Program};

use crate::number::{quantity, vector};

/// A derived value, per axis when the axes differ.
fn values(d: &Derivation) -> String {
    let all_equal = d
        .value
        .windows(2)
        .all(|w| (w[0] - w[1]).abs() <= 1e-12 * w[0].abs().max(1.0));
    match d.value.first() {
        Some(v) if all_equal => quantity(*v, &d.unit),
        _ => {
            let parts: Vec<String> = d.value.iter().map(|v| quantity(*v, &d.unit)).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// `seat.stiffness = F_tol / X_tol = 10 N / 1 mm = 10 kN/m (eq. 32)`.
pub fn derivation_line(d: &Derivation) -> String {
    // Inputs in order of first appearance; a name given per axis is a vector.
    let mut names: Vec<&str> = Vec::new();
    for (n, _, _) in &d.inputs {
        if !names.contains(&n.as_str()) {
            names.push(n);
        }
    }
    let input = |i: usize| {
        let Some(name) = names.get(i) else {
            return String::new();
        };
        let parts: Vec<String> = d
            .inputs
            .iter()
            .filter(|(n, _, _)| n == name)
            .map(|(_, v, u)| quantity(*v, u))
            .collect();
        if parts.len() == 1 {
            parts[0].clone()
        } else {
            format!("({})", parts.join(", "))
        }
    };
    let substituted = if d.rule.starts_with("F_tol / X_tol") || d.rule == "τ_tol / θ_tol" {
        format!("{} / {}", input(0), input(1))
    } else if d.rule.starts_with("sqrt(2 k m)") || d.rule == "sqrt(2 k_r I)" {
        format!("sqrt(2 · {} · {})", input(0), input(1))
    } else if d.rule == "F / k" || d.rule == "bound / v_approach" {
        format!("{} / {}", input(0), input(1))
    } else if d.rule.starts_with("x_c + depth · n") {
        format!("{} + {} · n", input(0), input(1))
    } else if d.rule == "1 / Y" {
        format!("1 / {}", input(0))
    } else if d.rule == "p² Y" {
        format!("{} · {}", input(0), input(1))
    } else {
        let parts: Vec<String> = d
            .inputs
            .iter()
            .map(|(n, v, u)| format!("{n} = {}", quantity(*v, u)))
            .collect();
        parts.join(", ")
    };
    let mut line = format!(
        "{} = {} = {} = {} ({})",
        d.quantity,
        d.rule,
        substituted,
        values(d),
        d.equation
    );
    if let Some(written) = d.overridden_by {
        let _ = write!(
            line,
            "; overridden by the written value {}",
            quantity(written, &d.unit)
        );
    }
    line
}

/// The whole explanation of a program.
pub fn explain(p: &Program) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "task `{}` ({})", p.task, p.source);
    let _ = writeln!(out);
    let _ = writeln!(out, "derived values");
    if p.derivations.is_empty() {
        let _ = writeln!(out, "  none: every gain is written explicitly");
    }
    for d in &p.derivations {
        let _ = writeln!(out, "  {}", derivation_line(d));
    }
    let _ = writeln!(out);
    let c = &p.certificates;
    let _ = writeln!(out, "certificates");
    let _ = writeln!(out, "  passive: {}", if c.passive { "yes" } else { "no" });
    for r in &c.reasons {
        let _ = writeln!(out, "    - {r}");
    }
    for b in &c.speed_bounds {
        match b.speed {
            Some(v) => {
                let _ = writeln!(
                    out,
                    "  speed bound in phase `{}`: {}{}",
                    b.phase,
                    quantity(v, "m/s"),
                    b.dominant
                        .as_ref()
                        .map_or_else(String::new, |d| format!(" (most from `{d}`)"))
                );
                if !b.rule.is_empty() {
                    let _ = writeln!(out, "    - {}", b.rule);
                }
            }
            None => {
                let why = if b.rule.is_empty() {
                    // Programs written before the rule said why.
                    b.dominant.as_ref().map_or_else(String::new, |d| {
                        format!("`{d}` is an active source that keeps injecting energy")
                    })
                } else {
                    b.rule.clone()
                };
                let why = if why.is_empty() {
                    why
                } else {
                    format!(" ({why})")
                };
                let _ = writeln!(out, "  speed bound in phase `{}`: none{why}", b.phase);
            }
        }
        // The spin's bound, in a task with orientation (issue 12).
        if let Some(a) = &b.angular {
            match a.speed {
                Some(w) => {
                    let _ = writeln!(
                        out,
                        "  angular speed bound in phase `{}`: {}{}",
                        b.phase,
                        quantity(w, "rad/s"),
                        a.dominant
                            .as_ref()
                            .map_or_else(String::new, |d| format!(" (most from `{d}`)"))
                    );
                    let _ = writeln!(out, "    - {}", a.rule);
                }
                None => {
                    let _ = writeln!(
                        out,
                        "  angular speed bound in phase `{}`: none ({})",
                        b.phase, a.rule
                    );
                }
            }
        }
    }
    for i in &c.impacts {
        // A finite surface is named by the statement that declared it (`box`,
        // `patch`), an infinite plane as a `wall`.
        let kind = p
            .world
            .surfaces
            .iter()
            .find(|s| s.name == i.wall)
            .map_or("wall", |s| imp_runtime::program::surface_head(&s.shape));
        let _ = writeln!(
            out,
            "  impact on {kind} `{}` in phase `{}`: at most {}, {}",
            i.wall,
            i.phase,
            quantity(i.speed, "m/s"),
            quantity(i.force, "N")
        );
        let _ = writeln!(out, "    - {}", i.rule);
    }
    if let Some(limit) = p.limits.speed {
        let _ = writeln!(
            out,
            "  speed limit: {}, respected in every phase",
            quantity(limit, "m/s")
        );
    }
    if let Some(limit) = p.limits.angular_speed {
        let _ = writeln!(
            out,
            "  angular speed limit: {}, respected in every phase",
            quantity(limit, "rad/s")
        );
    }
    for a in &c.active_sources {
        let mut bounds = Vec::new();
        if let Some(e) = a.energy {
            bounds.push(format!("at most {}", quantity(e, "J")));
        }
        if let Some(w) = a.power {
            bounds.push(format!("at most {}", quantity(w, "W")));
        }
        let _ = writeln!(
            out,
            "  active source `{}` ({}): {}",
            a.primitive,
            a.kind,
            if bounds.is_empty() {
                "unbounded".to_string()
            } else {
                bounds.join(", ")
            }
        );
    }
    for (name, peak) in &c.hill_peaks {
        let _ = writeln!(out, "  hill `{name}`: peak force {}", quantity(*peak, "N"));
    }
    if !p.guards.is_empty() {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "guards (every hill of every phase pushes on each, through its own Jacobian transpose)"
        );
    }
    for g in &p.guards {
        let _ = writeln!(
            out,
            "  guard `{}`: {}, radius {}, centre {} in the frame of joint {}'s body",
            g.name,
            g.link,
            quantity(g.radius, "m"),
            vector(&g.offset, "m"),
            g.body + 1
        );
    }
    out
}
