//! Resolving the items that are not tasks: the robot, `endpoint` and
//! `world` statements become nodes of the checked tree (`tree.rs`). Each node
//! takes every property its statement was given; a value the schema requires
//! is there unless its error is already reported.

use imp_runtime::program::{ContactGains, Invader, ModelError, Motion, Noise, Wall, Workpiece};

use super::*;
use crate::tree::{EndpointNode, LinkNode, RobotKind, WorldNode};

impl<'a> Checker<'a> {
    /// A value the schema requires: present, or its error reported. A value
    /// written but unusable has its error reported where it arose (a `def`
    /// argument of the wrong dimension becomes `Val::Error`); one not
    /// written in a statement that checked clean cannot happen, and if it
    /// does the statement is refused as missing it rather than given a
    /// default.
    pub(super) fn need<T>(&mut self, c: &Checked<'_>, name: &str, v: Option<T>) -> Option<T> {
        if v.is_none() && c.clean && !c.written.contains(&name) {
            self.diags.push(Diag::MissingProperty {
                head: c.head.name.to_string(),
                missing: if name.is_empty() {
                    "a value".to_string()
                } else {
                    format!("`{name}`")
                },
                help: format!("write `{}` as {}", c.head.name, property_help(c.head)),
                span: c.s.head.span,
            });
        }
        v
    }

    /// Every property must have been taken by the node built from it.
    pub(super) fn drained(&self, c: &Checked<'_>) {
        debug_assert!(
            !c.clean || c.given.is_empty(),
            "the properties {:?} of `{}` were checked but no node holds them",
            c.given.names(),
            c.head.name
        );
    }

    /// A statement that may be written once per block.
    fn once(&mut self, seen: &mut Vec<(&'static str, Span)>, c: &Checked<'_>) -> bool {
        if let Some((_, first)) = seen.iter().find(|(h, _)| *h == c.head.name) {
            self.diags.push(Diag::RepeatedProperty {
                name: c.head.name.to_string(),
                span: c.s.head.span,
                first: *first,
            });
            return false;
        }
        seen.push((c.head.name, c.s.head.span));
        true
    }

    pub(super) fn planar(&mut self, stmts: Vec<Checked<'_>>) -> Option<RobotKind> {
        let mut links = Vec::new();
        let (mut gravity, mut base) = (None, None);
        let mut seen = Vec::new();
        let mut complete = true;
        for mut c in stmts {
            if c.head.name != "link" && !self.once(&mut seen, &c) {
                continue;
            }
            match c.head.name {
                "link" => {
                    let length = c.given.take_num("length");
                    let mass = c.given.take_num("mass");
                    let link = LinkNode {
                        name: c
                            .s
                            .name
                            .as_ref()
                            .map_or_else(String::new, |n| n.name.clone()),
                        length: self.need(&c, "length", length).unwrap_or_default(),
                        mass: self.need(&c, "mass", mass).unwrap_or_default(),
                        com: c.given.take_num("com"),
                        inertia: c.given.take_num("inertia"),
                        friction: c.given.take_num("friction"),
                        effort: c.given.take_num("effort"),
                        range: c.given.take_pair("range"),
                    };
                    complete &= length.is_some() && mass.is_some();
                    links.push(link);
                }
                "gravity" => gravity = c.given.take_vector(""),
                "base" => base = c.given.take_vector(""),
                _ => {}
            }
            self.drained(&c);
        }
        complete.then_some(RobotKind::Planar {
            links,
            gravity,
            base,
        })
    }

    pub(super) fn spherical(
        &mut self,
        stmts: Vec<Checked<'_>>,
        keyword: Span,
    ) -> Option<RobotKind> {
        let mut height = None;
        let mut travel = None;
        let mut column = None;
        let mut boom = None;
        let (mut friction, mut effort, mut gravity, mut base) = (None, None, None, None);
        let mut seen = Vec::new();
        for mut c in stmts {
            if !self.once(&mut seen, &c) {
                continue;
            }
            match c.head.name {
                "height" => height = c.given.take_num(""),
                "travel" => travel = c.given.take_pair(""),
                "column" => {
                    let mass = c.given.take_num("mass");
                    let inertia = c.given.take_num("inertia");
                    column = self.need(&c, "mass", mass).zip(inertia);
                    if inertia.is_none() && c.clean {
                        // A column turning about the vertical has no size to
                        // derive its inertia from.
                        self.diags.push(Diag::MissingProperty {
                            head: "column".to_string(),
                            missing: "`inertia`".to_string(),
                            help: "the column turns about the vertical and has no size to derive it from: write `column mass 8 kg, inertia 0.2 kg*m^2`".to_string(),
                            span: c.s.head.span,
                        });
                    }
                }
                "boom" => {
                    let mass = c.given.take_num("mass");
                    let length = c.given.take_num("length");
                    let mass = self.need(&c, "mass", mass);
                    let length = self.need(&c, "length", length);
                    let inertia = c.given.take_num("inertia");
                    boom = mass.zip(length).map(|(m, l)| (m, l, inertia));
                }
                "friction" => friction = c.given.take_each(""),
                "effort" => effort = c.given.take_each(""),
                "gravity" => gravity = c.given.take_vector(""),
                "base" => base = c.given.take_vector(""),
                _ => {}
            }
            self.drained(&c);
        }
        let written = |h: &str| seen.iter().any(|(x, _)| *x == h);
        for (head, example) in [
            ("travel", "travel (0.3 m, 1.0 m)"),
            ("column", "column mass 8 kg, inertia 0.2 kg*m^2"),
            ("boom", "boom mass 4 kg, length 1.0 m"),
        ] {
            if !written(head) {
                self.diags.push(Diag::MissingProperty {
                    head: "spherical".to_string(),
                    missing: format!("`{head}`"),
                    help: format!(
                        "a spherical arm is given by its `travel`, `column` and `boom`: add `{example}`"
                    ),
                    span: keyword,
                });
            }
        }
        let ((column_mass, column_inertia), (boom_mass, boom_length, boom_inertia)) =
            (column?, boom?);
        Some(RobotKind::Spherical {
            height,
            travel: travel?,
            column_mass,
            column_inertia,
            boom_mass,
            boom_length,
            boom_inertia,
            friction,
            effort,
            gravity,
            base,
        })
    }

    pub(super) fn urdf(
        &mut self,
        path: &ast::StringLit,
        mut given: Given,
        clean: bool,
        keyword: Span,
        stmts: Vec<Checked<'_>>,
    ) -> Option<RobotKind> {
        let tip = given.take_str("tip");
        let base = given.take_str("base");
        debug_assert!(
            given.is_empty(),
            "URDF clauses {:?} unresolved",
            given.names()
        );
        let mut gravity = None;
        let mut seen = Vec::new();
        for mut c in stmts {
            if self.once(&mut seen, &c) && c.head.name == "gravity" {
                gravity = c.given.take_vector("");
            }
            self.drained(&c);
        }
        if tip.is_none() && clean {
            self.missing(
                "urdf",
                "`tip`",
                "name the link the end-point is on: `tip \"panda_hand_tcp\"`",
                keyword,
            );
        }
        Some(RobotKind::Urdf {
            path: path.value.clone(),
            path_span: path.span,
            tip: tip?,
            base,
            gravity,
        })
    }

    pub(super) fn endpoint(
        &mut self,
        body: &ast::Block,
        stmts: Vec<Checked<'_>>,
    ) -> Option<EndpointNode> {
        let mut mass = None;
        let mut inertia = None;
        let mut seen = Vec::new();
        for mut c in stmts {
            if !self.once(&mut seen, &c) {
                continue;
            }
            match c.head.name {
                "mass" => {
                    let span = c.given.get("").map(|e| e.value_span);
                    mass = c.given.take_each("").zip(span);
                }
                "inertia" => {
                    // The I of eq. (4), used by the tasks with orientation (lowering
                    // refuses it when no task has any, E0415).
                    let span = c.given.get("").map(|e| e.value_span);
                    inertia = c.given.take_each("").zip(span);
                }
                _ => {}
            }
            self.drained(&c);
        }
        if mass.is_none() && !seen.iter().any(|(h, _)| *h == "mass") {
            self.diags.push(Diag::MissingProperty {
                head: "endpoint".to_string(),
                missing: "`mass`".to_string(),
                help: "add `mass 2 kg`: the end-point mass M of eq. (4) sets the dynamics of every field and the damping derived from tolerances (eq. 33)".to_string(),
                span: Span::new(body.span.start, body.span.start),
            });
        }
        let (mass, mass_span) = mass?;
        Some(EndpointNode {
            span: body.span,
            mass,
            mass_span,
            inertia,
        })
    }

    pub(super) fn world(&mut self, body: &ast::Block, stmts: Vec<Checked<'_>>) -> WorldNode {
        let mut world = WorldNode {
            span: body.span,
            ..WorldNode::default()
        };
        let mut seen = Vec::new();
        for mut c in stmts {
            let named = matches!(c.head.name, "wall" | "invader" | "patch" | "box");
            if !named && !self.once(&mut seen, &c) {
                continue;
            }
            let span = c.s.value.as_ref().map_or(c.s.head.span, Value::span);
            if !world.spans.iter().any(|(h, _)| *h == c.head.name) {
                world.spans.push((c.head.name, span));
            }
            let name =
                c.s.name
                    .as_ref()
                    .map_or_else(String::new, |n| n.name.clone());
            match c.head.name {
                "start" => {
                    let q = c.given.take_vector_at("q");
                    world.start_q = self.need(&c, "q", q);
                    world.start_qd = c.given.take_vector_at("qd");
                }
                "wall" => {
                    let normal = c.given.take_vector("normal").map(|n| unit(&n));
                    let through = c.given.take_vector("through");
                    let stiffness = c.given.take_num("stiffness");
                    let damping = c.given.take_num("damping");
                    let coulomb = self.friction(&mut c, "friction");
                    let viscous = self.friction(&mut c, "viscous");
                    let normal = self.need(&c, "normal", normal);
                    let through = self.need(&c, "through", through);
                    let stiffness = self.need(&c, "stiffness", stiffness);
                    if let (Some(normal), Some(through), Some(stiffness)) =
                        (normal, through, stiffness)
                    {
                        world.walls.push(Wall {
                            name,
                            normal,
                            through,
                            gains: ContactGains {
                                stiffness,
                                // No damping written: a purely elastic surface.
                                damping: damping.unwrap_or(0.0),
                                friction: coulomb,
                                viscous,
                            },
                        });
                    }
                }
                "patch" | "box" => {
                    if let Some(surface) = self.surface(&mut c, name) {
                        // Its head and name, `box block`: where it is declared.
                        let declared =
                            c.s.name
                                .as_ref()
                                .map_or(c.s.head.span, |n| c.s.head.span.to(n.span));
                        world.surface_spans.push((surface.name.clone(), declared));
                        world.surfaces.push(surface);
                    }
                }
                "workpiece" => {
                    if let Some(e) = c.given.take("inertia") {
                        self.diags.push(Diag::NoOrientation {
                            what: "a workpiece's `inertia`".to_string(),
                            why: "the commanded rotational inertia is the end-point's `inertia` alone (a grasped workpiece adds its mass, eqs. 9–10, not yet its inertia)".to_string(),
                            span: e.value_span,
                        });
                    }
                    let mass = c.given.take_num("mass");
                    let at = c.given.take_vector("at");
                    world.workpiece =
                        self.need(&c, "mass", mass)
                            .map(|mass| Workpiece { name, mass, at });
                }
                "noise" => {
                    let strength = c.given.take_num("strength");
                    let seed = c.given.take_num("seed");
                    // No `torque`: a force alone; no `strength`: a torque alone
                    // (issue 12), its force strength zero. Neither is E0403.
                    let torque = c.given.take_num("torque");
                    let strength = match (strength, torque) {
                        (None, Some(_)) => Some(0.0),
                        (None, None)
                            if c.clean
                                && !c.written.contains(&"strength")
                                && !c.written.contains(&"torque") =>
                        {
                            self.diags.push(Diag::MissingProperty {
                                head: "noise".to_string(),
                                missing: "`strength` or `torque`".to_string(),
                                help: "write `noise strength 0.01 N^2*s` for a white-noise force, `noise torque 0.0001 N^2*m^2*s` for a white-noise torque, or both".to_string(),
                                span: c.s.head.span,
                            });
                            None
                        }
                        (strength, _) => strength,
                    };
                    world.noise = strength.map(|strength| Noise {
                        strength,
                        torque,
                        // The checker refuses a seed that is not a whole
                        // number from 1; none written is stream 0.
                        seed: seed.map_or(0, |s| s as u64),
                    });
                }
                "invader" => {
                    let motion = self.motion(&mut c, true);
                    let radius = c.given.take_num("radius");
                    if let Some(motion) = motion {
                        world.invaders.push(Invader {
                            name,
                            motion,
                            // No radius: a point that moves.
                            radius: radius.unwrap_or(0.0),
                        });
                    }
                }
                "model" => {
                    c.given.take_flag("error");
                    // A ratio not written is no error in that parameter.
                    world.model_error = Some(ModelError {
                        mass: c.given.take_num("mass").unwrap_or(0.0),
                        length: c.given.take_num("length").unwrap_or(0.0),
                        friction: c.given.take_num("friction").unwrap_or(0.0),
                    });
                }
                "sensing" => {
                    let force = c.given.take_bool("force");
                    world.force_sensing = self.need(&c, "force", force);
                }
                "duration" => world.duration = c.given.take_num(""),
                "dt" => world.dt = c.given.take_num(""),
                _ => {}
            }
            self.drained(&c);
        }
        world
    }

    /// `path P over T` or `path P period T` on a statement (`needed` when
    /// nothing else gives the statement its place), and `smooth`: a line or polyline
    /// timed by minimum jerk (the checker refuses it on other paths, E0418).
    pub(super) fn motion(&mut self, c: &mut Checked<'_>, needed: bool) -> Option<Motion> {
        let path = c.given.take_path("path");
        let over = c.given.take_num("over");
        let period = c.given.take_num("period");
        let smooth = c.given.take_flag("smooth");
        if !needed {
            return None;
        }
        let path = self.need(c, "path", path)?;
        // The checker requires one of them with a path.
        let time = over.or(period);
        let time = if c.written.contains(&"period") {
            self.need(c, "period", time)?
        } else {
            self.need(c, "over", time)?
        };
        let path = match path {
            program::Path::Line { from, to } if smooth => program::Path::MinimumJerk {
                points: vec![from, to],
            },
            program::Path::Polyline { points } if smooth => program::Path::MinimumJerk { points },
            path => path,
        };
        Some(Motion { path, time })
    }
}

/// A direction scaled to length 1 (the checker refuses the zero vector, E0414).
///
/// A direction whose squares overflow or underflow, `(1e200, 1e200)` or
/// `(1e-200, 0)`, is still a direction: it is divided by its largest component
/// first (exact for a power of two, within an ulp otherwise), then by the length of
/// that, which lies in [1, √n]. Before, `√Σx²` of such a normal was ∞ or 0, and the
/// wall, half-space hill or press got the zero vector (a wall that never pushes)
/// or the unscaled vector, which only the program validator caught later (E0904,
/// E0905). A representable length takes the plain division, so every normal that
/// compiled before compiles to the same bits. Non-finite components (which the
/// evaluator refuses first) are returned as they are, for the validator.
pub(super) fn unit(v: &[f64]) -> Vec<f64> {
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 && norm.is_finite() {
        return v.iter().map(|x| x / norm).collect();
    }
    let largest = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(largest > 0.0 && largest.is_finite()) {
        return v.to_vec();
    }
    let scaled: Vec<f64> = v.iter().map(|x| x / largest).collect();
    let norm = scaled.iter().map(|x| x * x).sum::<f64>().sqrt();
    scaled.iter().map(|x| x / norm).collect()
}
