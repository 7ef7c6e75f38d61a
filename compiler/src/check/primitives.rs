//! Resolving a task's statements: each primitive becomes a `PrimNode` of the
//! checked tree, `limit` and `workspace` the task's limits. Each node takes
//! every property its statement was given.

use imp_runtime::program::{Anchor, Shape, Target, Var};

use super::*;
use crate::tree::{Admittance, DamperGain, PrimKind};

impl<'a> Checker<'a> {
    /// A checked statement of a task or phase (or of a `def` body used
    /// there); `use_name` is the name a `def` statement takes from its `use`.
    pub(super) fn task_statement(&mut self, mut c: Checked<'_>, use_name: Option<&str>) {
        match c.head.name {
            "limit" => {
                let speed = c.given.take_num_at("speed");
                let force = c.given.take_num_at("force");
                let angular = c.given.take_num_at("rotational speed");
                if let Some(task) = &mut self.task {
                    task.speed.extend(speed);
                    task.force.extend(force);
                    task.angular_speed.extend(angular);
                }
            }
            "workspace" => {
                let from = c.given.take_vector("from");
                let to = c.given.take_vector("to");
                let from = self.need(&c, "from", from);
                let to = self.need(&c, "to", to);
                if let (Some(task), Some(from), Some(to)) = (&mut self.task, from, to) {
                    task.workspace = Some((from, to, c.s.head.span));
                }
            }
            "guard" => {
                use crate::tree::LinkRef;
                let link = c.given.take("link").and_then(|e| match e.got {
                    Got::Str(name) => Some((LinkRef::Name(name), e.value_span)),
                    Got::Val(Val::Num(k)) => Some((LinkRef::Index(k.value as usize), e.value_span)),
                    _ => None,
                });
                let along = c.given.take_num_at("along");
                let offset = c.given.take_vector_at("offset");
                let radius = c.given.take_num("radius");
                let link = self.need(&c, "link", link);
                if let (Some(task), Some(link), Some(name)) = (&mut self.task, link, &c.s.name) {
                    task.guards.push(crate::tree::GuardNode {
                        name: name.name.clone(),
                        span: c.s.head.span.to(name.span),
                        link,
                        along,
                        offset,
                        radius,
                    });
                }
            }
            "grasp" | "release" => {
                // Issue 13 §5: the payload changes as the phase begins.
                let grasp = c.head.name == "grasp";
                if let Some(e) = c.given.take("")
                    && let Got::Name(name) = e.got
                {
                    if self.workpieces.contains(&name) {
                        self.payload
                            .push((grasp, name, c.s.head.span.to(e.value_span)));
                    } else {
                        let help = did_you_mean(
                            &name,
                            self.workpieces.iter().map(String::as_str),
                            || {
                                "declare it in the world: `workpiece part mass 0.5 kg at (0.6 m, 0.2 m)`"
                                    .to_string()
                            },
                        );
                        self.diags.push(Diag::UnknownReference {
                            name,
                            what: "workpiece",
                            help,
                            span: e.value_span,
                        });
                    }
                }
            }
            _ => {
                let nodes = self.primitive(&mut c, use_name);
                self.prims.extend(nodes);
            }
        }
        self.drained(&c);
    }

    /// One primitive statement (a valley, a hill, …): one node, or for a valley with
    /// both a position target and an `orientation` two, the position valley `NAME` and
    /// its orientation `NAME.orientation` (an orientation-only valley is `NAME`).
    fn primitive(&mut self, c: &mut Checked<'_>, use_name: Option<&str>) -> Vec<PrimNode> {
        let own = use_name.or(c.s.name.as_ref().map(|n| n.name.as_str()));
        let mut name = self.prefix.join(".");
        if let Some(own) = own {
            if !name.is_empty() {
                name.push('.');
            }
            name.push_str(own);
        }
        let props: crate::tree::Props = (&c.given)
            .into_iter()
            .map(|(n, e)| (*n, e.value_span))
            .collect();
        let mut orientation = None;
        let kind = match c.head.name {
            "valley" => {
                let (position, rotation) = self.valley(c);
                orientation = rotation;
                position
            }
            "press" => self.press(c),
            "hill" => self.hill(c),
            "damper" => self.damper(c),
            "spring" => self.spring(c, &name),
            "field" => {
                let force = c.given.take_field("force");
                self.need(c, "force", force)
                    .map(|force| PrimKind::ForceField {
                        force: force.into_iter().map(crate::symbolic::simplify).collect(),
                    })
            }
            "force" => {
                let force = c.given.take_vector("");
                self.need(c, "", force)
                    .map(|force| PrimKind::Bias { force })
            }
            "torque" => {
                // A scalar about z for a planar arm, a 3-vector otherwise.
                let torque = if self.space == 2 {
                    c.given.take_num("").map(|t| vec![t])
                } else {
                    c.given.take_vector("")
                };
                self.need(c, "", torque)
                    .map(|torque| PrimKind::BiasTorque { torque })
            }
            "posture" => {
                let q = c.given.take_vector("q");
                let stiffness = c.given.take_each("stiffness");
                let damping = c.given.take_each("damping");
                let q = self.need(c, "q", q);
                let stiffness = self.need(c, "stiffness", stiffness);
                q.zip(stiffness).map(|(q, stiffness)| PrimKind::Posture {
                    q,
                    stiffness,
                    damping,
                })
            }
            "barrier" => {
                c.given.take_flag("joints");
                let joint = c
                    .given
                    .take_num_at("joint")
                    .map(|(j, span)| ((j as usize).saturating_sub(1), span));
                let range = c.given.take_pair("range");
                let margin = c.given.take_num("margin");
                let height = c.given.take_num("height");
                let margin = self.need(c, "margin", margin);
                let height = self.need(c, "height", height);
                margin
                    .zip(height)
                    .map(|(margin, height)| PrimKind::Barrier {
                        joint,
                        range,
                        margin,
                        height,
                    })
            }
            _ => None,
        };
        // A statement with no name has its error (E0406) reported.
        if own.is_none() {
            return Vec::new();
        }
        let at = c.s.name.as_ref().map_or(c.s.head.span, |n| n.span);
        let node = |name: String, kind: PrimKind| PrimNode {
            name,
            at,
            head_span: c.s.head.span,
            props: props.clone(),
            kind,
        };
        match (kind, orientation) {
            (Some(kind), Some(rotation)) => {
                let rotation_name = format!("{name}.orientation");
                vec![node(name, kind), node(rotation_name, rotation)]
            }
            (Some(kind), None) | (None, Some(kind)) => vec![node(name, kind)],
            (None, None) => Vec::new(),
        }
    }

    /// A valley's position part (with `at` or `path`) and its orientation part (with
    /// `orientation`); the checker requires at least one.
    fn valley(&mut self, c: &mut Checked<'_>) -> (Option<PrimKind>, Option<PrimKind>) {
        let has_target = c.given.contains_key("at") || c.given.contains_key("path");
        let mut rotational_tolerance = None;
        let mut tolerance = c.given.take("tolerance");
        if let Some(Entry {
            got: Got::Group(g), ..
        }) = &mut tolerance
        {
            let torque = g.take_num("torque");
            let angle = g.take_num("angle");
            rotational_tolerance = torque.zip(angle);
        }
        let orientation = self.valley_orientation(c, rotational_tolerance);
        if let Some(tolerance) = tolerance {
            c.given.insert("tolerance", tolerance);
        }
        if !has_target {
            // An orientation-only valley: the structure rules refuse position
            // properties without a target.
            for name in ["stiffness", "damping", "tolerance", "bound", "free", "over"] {
                c.given.take(name);
            }
            return (None, orientation);
        }
        (self.valley_position(c), orientation)
    }

    fn valley_position(&mut self, c: &mut Checked<'_>) -> Option<PrimKind> {
        let n = self.space;
        let at = c.given.take_vector("at");
        let motion = self.motion(c, at.is_none());
        // The checker allows one of `at` and `path` (E0408).
        let target = at.map(Target::Fixed).or(motion.map(Target::Moving));
        let stiffness = c.given.take_gain("stiffness", n);
        let damping = c.given.take_gain("damping", n);
        let bound = c.given.take_num("bound");
        let free = c
            .given
            .take_vector("free")
            .map(|v| super::resolve::unit(&v));
        let tolerance = match c.given.take_group("tolerance") {
            Some(mut g) => {
                let per_axis = |e: Option<crate::tree::Each>| e.map(|e| e.expand(n));
                let written = g.contains_key("force") || g.contains_key("position");
                let force = per_axis(g.take_each("force"));
                let position = per_axis(g.take_each("position"));
                debug_assert!(g.is_empty(), "tolerance {:?} unresolved", g.names());
                let tolerance = force.zip(position);
                if written {
                    Some(self.need(c, "tolerance", tolerance)?)
                } else {
                    // A tolerance of the orientation alone: the position's
                    // stiffness is written (the structure rules require one).
                    None
                }
            }
            None => None,
        };
        Some(PrimKind::Valley {
            target: target?,
            stiffness,
            damping,
            tolerance,
            bound,
            free,
        })
    }

    fn press(&mut self, c: &mut Checked<'_>) -> Option<PrimKind> {
        let contact = c.given.take_vector("at");
        let normal = c
            .given
            .take_vector("normal")
            .map(|v| super::resolve::unit(&v));
        let force = c.given.take_num("force");
        let stiffness = c.given.take_num("stiffness");
        let damping = c.given.take_num("damping");
        let bound = c.given.take_num("bound");
        let approach = c.given.take_num("speed");
        let tolerance = match c.given.take_group("tolerance") {
            Some(mut g) => {
                let force = g.take_num("force");
                let position = g.take_num("position");
                debug_assert!(g.is_empty(), "tolerance {:?} unresolved", g.names());
                Some(self.need(c, "tolerance", force.zip(position))?)
            }
            None => None,
        };
        let contact = self.need(c, "at", contact);
        let normal = self.need(c, "normal", normal);
        let force = self.need(c, "force", force);
        Some(PrimKind::Press {
            contact: contact?,
            normal: normal?,
            force: force?,
            stiffness,
            tolerance,
            damping,
            bound,
            approach,
        })
    }

    fn hill(&mut self, c: &mut Checked<'_>) -> Option<PrimKind> {
        let radius = c.given.take_num("radius");
        let height = c.given.take_num("height");
        let radius = self.need(c, "radius", radius);
        let height = self.need(c, "height", height);
        let [point, sphere, segment, boxed, halfspace] =
            ["point", "sphere", "segment", "box", "halfspace"].map(|f| c.given.take_flag(f));
        let at = c.given.take_vector("at");
        let follows = c.given.take_name("follows");
        let core = c.given.take_num("core");
        let from = c.given.take_vector("from");
        let to = c.given.take_vector("to");
        let size = c.given.take_vector("size");
        let normal = c.given.take_vector("normal");
        let through = c.given.take_vector("through");
        let anchor = match follows {
            Some(invader) => Some(Anchor::Invader(invader)),
            None => at.clone().map(Anchor::Fixed),
        };
        // The checker allows one shape and what it needs; a point is the
        // shape when none is written.
        let _ = point;
        let shape = if sphere {
            let center = self.need(c, "at", anchor);
            let core = self.need(c, "core", core);
            Shape::Sphere {
                center: center?,
                core: core?,
            }
        } else if segment {
            let (from, to) = (self.need(c, "from", from), self.need(c, "to", to));
            Shape::Segment {
                from: from?,
                to: to?,
            }
        } else if boxed {
            let (at, size) = (self.need(c, "at", at), self.need(c, "size", size));
            Shape::Box {
                center: at?,
                size: size?,
            }
        } else if halfspace {
            let normal = self.need(c, "normal", normal);
            let through = self.need(c, "through", through);
            Shape::HalfSpace {
                normal: super::resolve::unit(&normal?),
                through: through?,
            }
        } else {
            Shape::Point {
                center: self.need(c, "at", anchor)?,
            }
        };
        Some(PrimKind::Hill {
            shape,
            radius: radius?,
            height: height?,
        })
    }

    fn damper(&mut self, c: &mut Checked<'_>) -> Option<PrimKind> {
        let n = self.space;
        // A rotational damper (issue 12); the structure rules refuse it beside a
        // linear or nonlinear form.
        let r = crate::analysis::rotation_size(n);
        if let Some(damping) = c.given.take_gain("rotational", r) {
            return Some(PrimKind::RotationalDamper { damping });
        }
        let force = c.given.take_field("force");
        let value = c.given.take_gain("", n);
        let damping = c.given.take_gain("damping", n);
        let reference = c.given.take_vector("reference");
        let y = c.given.take_num("admittance");
        let power = c.given.take_flag("power");
        let manipulation = c.given.take_flag("manipulation");
        let weight = c.given.take_num("weight");
        if let Some(force) = force {
            return Some(PrimKind::NonlinearDamper {
                force: force.into_iter().map(crate::symbolic::simplify).collect(),
            });
        }
        // The checker allows one rule: `power`, or `manipulation` with a weight.
        let _ = power;
        let admittance = y.map(|y| Admittance {
            y,
            weight: if manipulation { weight } else { None },
        });
        if manipulation && weight.is_none() {
            return self.need(c, "weight", None);
        }
        let written = value.or(damping);
        let damping = match (admittance, written) {
            (Some(a), written) => DamperGain::Admittance(a, written),
            (None, Some(d)) => DamperGain::Written(d),
            (None, None) => return self.need(c, "damping", None),
        };
        Some(PrimKind::Damper { damping, reference })
    }

    fn spring(&mut self, c: &mut Checked<'_>, name: &str) -> Option<PrimKind> {
        let span = c.given.get("potential").map(|e| e.value_span);
        let potential = c.given.take_field("potential");
        let potential = self.need(c, "potential", potential)?.into_iter().next()?;
        let vars = [Var::X, Var::Y, Var::Z];
        let force = vars[..self.space]
            .iter()
            .map(|v| {
                crate::symbolic::derivative(&potential, *v).map(|d| {
                    crate::symbolic::simplify(imp_runtime::program::Expr::Neg(Box::new(d)))
                })
            })
            .collect::<Option<Vec<_>>>();
        let Some(force) = force else {
            let span = span.unwrap_or(c.s.head.span);
            self.diags.push(Diag::NotDifferentiable {
                name: name.to_string(),
                span,
            });
            return None;
        };
        Some(PrimKind::Spring {
            potential: crate::symbolic::simplify(potential),
            force,
        })
    }
}
