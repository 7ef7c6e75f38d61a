//! Structure: the rules between the properties of one statement (E04xx): one
//! of `at` and `path`, a hill's shape and what it needs, a damper's forms and
//! admittance rule, what a `limit` needs.

use super::*;

impl<'a> Checker<'a> {
    /// Rules between the properties of one statement.
    pub(super) fn validate(
        &mut self,
        head: &Head,
        given: &Given,
        s: &ast::Statement,
        block: Block,
    ) {
        let has = |n: &str| given.contains_key(n);
        let span_of = |n: &str| given.get(n).map(|e| e.span).unwrap_or(s.head.span);
        let head_span = s.head.span;
        // Sizes, masses and times are positive.
        for (name, entry) in given {
            let (span, val) = (&entry.span, entry.val());
            let positive = matches!(
                *name,
                "length"
                    | "mass"
                    | "radius"
                    | "height"
                    | "margin"
                    | "over"
                    | "period"
                    | "core"
                    | "size"
                    | "bound"
                    | "strength"
            ) || (matches!(*name, "")
                && matches!(head.name, "duration" | "dt" | "height" | "inertia"))
                || (head.name == "press" && matches!(*name, "force" | "stiffness" | "speed"));
            if positive
                && head.name != "model"
                && let Some(v) = val
            {
                let value_span = value_span(s, name).unwrap_or(*span);
                self.positive(
                    v,
                    if name.is_empty() { head.name } else { name },
                    value_span,
                    "sizes, masses, energies and times are positive",
                );
            }
        }
        match head.name {
            "valley" => {
                if has("orientation") && !has("at") && !has("path") {
                    // An orientation-only valley (issue 12).
                    self.orientation_only(given, &span_of);
                } else {
                    self.one_of(
                        &["at", "path"],
                        given,
                        head_span,
                        "valley",
                        "a target",
                        "give `at POSITION`, or `path PATH` for a moving target; or an `orientation` for a valley of the orientation alone",
                    );
                }
                self.valley_rotation(given, head_span, &span_of);
                if has("path") && !has("over") && !has("period") {
                    self.missing("valley", "`over` or `period`", "say how fast the target moves along the path: `over 2 s` (line, polyline) or `period 4 s` (circle)", span_of("path"));
                }
                for t in ["over", "period"] {
                    // `over` is also a turning orientation's (`to`).
                    if has(t) && !has("path") && !(t == "over" && has("to")) {
                        self.missing("valley", "`path`", &format!("`{t}` is how long the target takes along a path; give the path with `path line(a, b)`"), span_of(t));
                    }
                }
                if has("smooth") && !has("path") {
                    self.missing("valley", "`path`", "`smooth` times the target along a path by minimum jerk; give the path with `path line(a, b)`", span_of("smooth"));
                }
                self.timing(given);
                let position_tolerance =
                    tolerance_has(given, "force") || tolerance_has(given, "position");
                if (has("at") || has("path")) && !has("stiffness") && !position_tolerance {
                    self.missing("valley", "a stiffness", "give `stiffness 200 N/m`, or let the compiler derive it from `tolerance (force 10 N, position 1 mm)` (eq. 32)", head_span);
                }
            }
            "press" => {
                self.one_of(
                    &["stiffness", "tolerance"],
                    given,
                    head_span,
                    "press",
                    "a stiffness",
                    "give `stiffness 2 kN/m`, or let the compiler derive it from `tolerance (force 10 N, position 5 mm)` (eq. 32)",
                );
                // `speed` (the approach speed) derives the damping along
                // the normal.
                if has("speed") && has("damping") {
                    self.diags.push(Diag::Conflict {
                        a: "speed".to_string(),
                        b: "damping".to_string(),
                        help: "a press's `speed` sets the damping along its normal to its force over that approach speed; give only one of `speed` and `damping`".to_string(),
                        span: span_of("damping"),
                        first: span_of("speed"),
                    });
                }
            }
            "hill" => {
                let shapes = ["point", "sphere", "segment", "box", "halfspace"];
                let chosen: Vec<&str> = shapes.iter().copied().filter(|n| has(n)).collect();
                if chosen.len() > 1 {
                    self.diags.push(Diag::Conflict {
                        a: chosen[0].to_string(),
                        b: chosen[1].to_string(),
                        help: "a hill has one shape".to_string(),
                        span: span_of(chosen[1]),
                        first: span_of(chosen[0]),
                    });
                }
                let shape = chosen.first().copied().unwrap_or("point");
                let (needs, allowed): (&[&str], &[&str]) = match shape {
                    "point" => (&[], &["at", "follows"]),
                    "sphere" => (&["core"], &["at", "follows", "core"]),
                    "segment" => (&["from", "to"], &["from", "to"]),
                    "box" => (&["at", "size"], &["at", "size"]),
                    _ => (&["normal", "through"], &["normal", "through"]),
                };
                if matches!(shape, "point" | "sphere") {
                    self.one_of(&["at", "follows"], given, head_span, "hill", "a centre", "give `at POSITION`, or `follows INVADER` for a hill that moves with an invader");
                }
                for need in needs {
                    if !has(need) {
                        self.missing(
                            "hill",
                            &format!("`{need}`"),
                            &format!("a {shape} hill is given by {}", allowed.join(", ")),
                            head_span,
                        );
                    }
                }
                for geometric in [
                    "at", "follows", "core", "from", "to", "size", "normal", "through",
                ] {
                    if has(geometric) && !allowed.contains(&geometric) {
                        let clause_span = span_of(geometric);
                        self.diags.push(Diag::UnknownProperty {
                            name: geometric.to_string(),
                            head: format!("hill ({shape})"),
                            help: format!("a {shape} hill is given by {}; choose the shape with one of `point`, `sphere`, `segment`, `box`, `halfspace`", allowed.join(", ")),
                            span: clause_span,
                        });
                    }
                }
                if has("follows") {
                    self.follows(s);
                }
            }
            "damper" => {
                // A damping written out overrides one derived from an admittance.
                let forms: Vec<&str> = ["", "damping", "force", "rotational"]
                    .into_iter()
                    .filter(|n| has(n))
                    .collect();
                // A rotational damper (issue 12) is −D ω alone: no reference
                // velocity, no environment to derive it from.
                if has("rotational") {
                    for linear in ["reference", "admittance"] {
                        if has(linear) {
                            self.diags.push(Diag::Conflict {
                                a: "rotational".to_string(),
                                b: linear.to_string(),
                                help: format!("a rotational damper is τ = −D ω on the end-point's spin; `{linear}` belongs to a linear damper D(v₀ − v): write it as a damper of its own"),
                                span: span_of(linear),
                                first: span_of("rotational"),
                            });
                        }
                    }
                }
                if has("admittance") {
                    self.admittance_rule(given, head_span, &span_of);
                } else {
                    for flag in ["power", "manipulation", "weight"] {
                        if has(flag) {
                            self.missing("damper", "`admittance`", &format!("`{flag}` chooses how the damping follows from the environment's admittance: write `admittance 0.01 m/N/s {flag}`"), span_of(flag));
                        }
                    }
                }
                if forms.is_empty() && !has("admittance") {
                    self.missing("damper", "a damping", "write `damper NAME 4 N*s/m`, `damping [[…]] N*s/m`, a nonlinear `force EXPR` of the velocity `v`, an environment `admittance` with a rule (`power` or `manipulation`), or `rotational 0.5 N*m*s/rad` on the spin", head_span);
                } else if forms.len() > 1 {
                    let name = |n: &str| {
                        if n.is_empty() {
                            "value".to_string()
                        } else {
                            n.to_string()
                        }
                    };
                    self.diags.push(Diag::Conflict {
                        a: name(forms[0]),
                        b: name(forms[1]),
                        help: "a damper is either linear (a damping value), nonlinear (`force`) or rotational (`rotational`, on the spin)"
                            .to_string(),
                        span: span_of(forms[1]),
                        first: span_of(forms[0]),
                    });
                }
            }
            "barrier" => self.one_of(
                &["joints", "joint"],
                given,
                head_span,
                "barrier",
                "its joints",
                "write `joints` for every joint, or `joint 2` for one",
            ),
            "limit" if !has("speed") && !has("force") && !has("rotational speed") => {
                self.missing(
                    "limit",
                    "`speed`, `force` or `rotational speed`",
                    "write `limit speed 0.5 m/s` or `limit force 20 N`",
                    head_span,
                );
            }
            "invader" => {
                if has("path") && !has("over") && !has("period") {
                    self.missing("invader", "`over` or `period`", "say how fast it moves: `over 2 s` along a line or polyline, `period 4 s` around a circle", span_of("path"));
                }
                self.timing(given);
            }
            "mass" if block == Block::Endpoint => {
                if let Some(Val::Vector(c)) = given.get("").and_then(Entry::val)
                    && c.windows(2).any(|w| {
                        (w[0].value - w[1].value).abs() > 1e-12 * w[0].value.abs().max(1.0)
                    })
                {
                    self.diags.push(Diag::AnisotropicMass {
                        span: s.value.as_ref().map_or(head_span, Value::span),
                    });
                }
            }
            _ => {}
        }
    }

    /// A path's time fits its kind: a line, polyline or spline is travelled once in
    /// `over`, a circle again and again once every `period` (the runtime's
    /// `MovingPoint`); one time per path; `smooth` (minimum jerk) only on a line or
    /// polyline.
    fn timing(&mut self, given: &Given) {
        if let (Some(over), Some(period)) = (given.get("over"), given.get("period")) {
            self.diags.push(Diag::Conflict {
                a: "over".to_string(),
                b: "period".to_string(),
                help: "a path takes one time: `over` for a line or polyline, `period` for a circle"
                    .to_string(),
                span: period.span,
                first: over.span,
            });
            return;
        }
        let Some(Val::Path(path)) = given.get("path").and_then(Entry::val) else {
            return;
        };
        let (word, entry, kind, why, fix) = match (path, given.get("over"), given.get("period")) {
            (PathVal::Circle { .. }, Some(e), _) => (
                "over",
                e,
                "circle",
                "a circle is travelled again and again, once every period",
                "write `period T`: the time of one revolution",
            ),
            (PathVal::Line(..), _, Some(e)) => (
                "period",
                e,
                "line",
                "a line is travelled once and the point then rests at its end",
                "write `over T`: the time to travel it once",
            ),
            (PathVal::Polyline(_), _, Some(e)) => (
                "period",
                e,
                "polyline",
                "a polyline is travelled once and the point then rests at its end",
                "write `over T`: the time to travel it once",
            ),
            (PathVal::Spline(_), _, Some(e)) => (
                "period",
                e,
                "spline",
                "a spline is travelled once and the point then rests at its end",
                "write `over T`: the time to travel it once",
            ),
            (PathVal::Circle { .. }, _, _) if given.get("smooth").is_some() => (
                "smooth",
                &given["smooth"],
                "circle",
                "a circle is travelled at constant speed, again and again; `smooth` (minimum jerk) times a line or polyline, which starts and ends at rest",
                "remove `smooth`, or move along a `polyline` of points on the circle",
            ),
            (PathVal::Spline(_), _, _) if given.get("smooth").is_some() => (
                "smooth",
                &given["smooth"],
                "spline",
                "a spline has its own timing, already at rest at both ends and C² between; `smooth` (minimum jerk) times a line or polyline",
                "remove `smooth`",
            ),
            _ => return,
        };
        self.diags.push(Diag::PathTiming {
            word,
            path: kind,
            why,
            help: fix.to_string(),
            span: entry.span,
        });
    }

    /// `admittance Y` needs its rule: `power` (Z = 1/Y, eq. 26) or
    /// `manipulation` with a `weight` p² (Z = p² Y, eq. 30).
    pub(super) fn admittance_rule(
        &mut self,
        given: &Given,
        head_span: Span,
        span_of: &dyn Fn(&str) -> Span,
    ) {
        let has = |n: &str| given.contains_key(n);
        match (has("power"), has("manipulation")) {
            (false, false) => self.missing(
                "damper",
                "a rule for its admittance",
                "add `power` to match the environment for the most power transfer (Z = 1/Y, eq. 26), or `manipulation weight P2` for precise motion with small forces (Z = p² Y, eq. 30)",
                span_of("admittance"),
            ),
            (true, true) => self.diags.push(Diag::Conflict {
                a: "power".to_string(),
                b: "manipulation".to_string(),
                help: "the two rules are the paper's conflicting objectives (eqs. 23 and 27); choose one per phase".to_string(),
                span: span_of("manipulation"),
                first: span_of("power"),
            }),
            (false, true) if !has("weight") => self.missing(
                "damper",
                "`weight`",
                "the manipulation rule Z = p² Y (eq. 30) needs the weight p² of motion error against force, in N^2*s^2/m^2",
                span_of("manipulation"),
            ),
            (true, false) if has("weight") => self.diags.push(Diag::Conflict {
                a: "power".to_string(),
                b: "weight".to_string(),
                help: "the power rule Z = 1/Y (eq. 26) has no weight; the weight belongs to `manipulation`".to_string(),
                span: span_of("weight"),
                first: span_of("power"),
            }),
            _ => {}
        }
        let _ = head_span;
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn one_of(
        &mut self,
        names: &[&str],
        given: &Given,
        head_span: Span,
        head: &str,
        what: &str,
        help: &str,
    ) {
        let present: Vec<&&str> = names.iter().filter(|n| given.contains_key(n)).collect();
        match present.as_slice() {
            [] => self.missing(head, what, help, head_span),
            [_] => {}
            [a, b, ..] => self.diags.push(Diag::Conflict {
                a: a.to_string(),
                b: b.to_string(),
                help: format!(
                    "give only one of {}",
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(" and ")
                ),
                span: given[**b].span,
                first: given[**a].span,
            }),
        }
    }

    /// An orientation-only valley: no position property without a position target.
    fn orientation_only(&mut self, given: &Given, span_of: &dyn Fn(&str) -> Span) {
        for name in ["stiffness", "damping", "bound", "free"] {
            if given.contains_key(name) {
                self.missing(
                    "valley",
                    &format!("a position target for its `{name}`"),
                    &format!("`{name}` acts on the position: give the target `at POSITION`, or write `rotational {name}` for the orientation"),
                    span_of(name),
                );
            }
        }
        for name in ["force", "position"] {
            if tolerance_has(given, name) {
                self.missing(
                    "valley",
                    &format!("a position target for its tolerance's `{name}`"),
                    "`force` and `position` set the position's gains (eq. 32): give the target `at POSITION`, or keep `torque` and `angle` for the orientation",
                    span_of("tolerance"),
                );
            }
        }
    }

    /// The orientation rules of a valley (issue 12): `angle` goes with `axis(…)`, the
    /// rotational properties and a tolerance's `torque` and `angle` need an
    /// `orientation`, an orientation needs a rotational stiffness or a `torque` and
    /// `angle` tolerance, and each tolerance pair is written whole.
    fn valley_rotation(&mut self, given: &Given, head_span: Span, span_of: &dyn Fn(&str) -> Span) {
        let has = |n: &str| given.contains_key(n);
        let axis = matches!(
            given.get("orientation").and_then(Entry::val),
            Some(Val::Rotation(crate::eval::RotVal::Axis(_)))
        );
        if axis && !has("angle") {
            self.missing("valley", "the `angle` of its `axis`", "say how far the target is turned about the axis: `orientation axis(0, 0, 1) angle 90 deg`", span_of("orientation"));
        }
        if has("angle") && !axis {
            self.missing("valley", "an `orientation axis(…)` for its `angle`", "`angle` is the turn about an axis: `orientation axis(0, 0, 1) angle 90 deg` (`rpy(…)` and `quat(…)` need none)", span_of("angle"));
        }
        if has("to") {
            if !has("orientation") {
                self.missing("valley", "an `orientation`", "`to` is where a turning target ends: give where it starts, `orientation rpy(…) to rpy(…) over 2 s`", span_of("to"));
            }
            if !has("over") {
                self.missing("valley", "`over`", "say how long the target takes to turn: `orientation rpy(…) to rpy(…) over 2 s`", span_of("to"));
            }
            if matches!(
                given.get("to").and_then(Entry::val),
                Some(Val::Rotation(crate::eval::RotVal::Axis(_)))
            ) {
                self.missing("valley", "the angle of the `axis` in `to`", "the end of a turn is a whole orientation: write `to rpy(…)` or `to quat(…)` (an `angle` belongs to the `orientation`'s axis)", span_of("to"));
            }
        }
        if !has("orientation") {
            for name in ["rotational stiffness", "rotational damping"] {
                if has(name) {
                    self.missing("valley", "an `orientation`", &format!("`{name}` acts on the orientation: give the target `orientation rpy(…)`, or remove it"), span_of(name));
                }
            }
            for name in ["torque", "angle"] {
                if tolerance_has(given, name) {
                    self.missing("valley", "an `orientation`", "a tolerance's `torque` and `angle` set the orientation's gains: give the target `orientation rpy(…)`, or remove them", span_of("tolerance"));
                    break;
                }
            }
        } else {
            let derived = tolerance_has(given, "torque") && tolerance_has(given, "angle");
            if !has("rotational stiffness") && !derived {
                self.missing("valley", "a rotational stiffness", "give `rotational stiffness 30 N*m/rad`, or let the compiler derive it from `tolerance (torque 1 N*m, angle 1 deg)` (eq. 32 for rotation)", head_span);
            }
        }
        for (a, b) in [
            ("force", "position"),
            ("position", "force"),
            ("torque", "angle"),
            ("angle", "torque"),
        ] {
            if tolerance_has(given, a) && !tolerance_has(given, b) {
                self.missing("tolerance", &format!("`{b}`"), &format!("a tolerance gives `{a}` with `{b}`: `tolerance (force 10 N, position 1 mm)` for the position, `tolerance (torque 1 N*m, angle 1 deg)` for the orientation"), span_of("tolerance"));
            }
        }
    }

    pub(super) fn missing(&mut self, head: &str, missing: &str, help: &str, span: Span) {
        self.diags.push(Diag::MissingProperty {
            head: head.to_string(),
            missing: missing.to_string(),
            help: help.to_string(),
            span,
        });
    }
}

/// The span of a property's value (or the statement's own value for `""`).
pub(super) fn value_span(s: &ast::Statement, name: &str) -> Option<Span> {
    if name.is_empty() {
        return s.value.as_ref().map(Value::span);
    }
    s.clauses
        .iter()
        .find(|c| c.name.name == name)
        .and_then(|c| c.value.as_ref())
        .map(Value::span)
}

/// Whether a statement's `tolerance` group has `name`.
fn tolerance_has(given: &Given, name: &str) -> bool {
    matches!(given.get("tolerance"), Some(Entry { got: Got::Group(g), .. }) if g.contains_key(name))
}
