//! Lowering: a checked file becomes one `Program` per task — SI values, every
//! gain derived (by `analysis::gains`, the one place), every phase with its
//! full list of primitives — and a span table for the analyses, which then
//! read the finished program and change nothing.
//!
//! Lowering runs only on files the checker accepted, so a value it cannot
//! evaluate is a bug in the checker, reported as an internal error rather than
//! a panic.

use std::collections::HashMap;

use imp_grammar::ast::{self, DefBody, ItemKind, Span, Stmt, Value};
use imp_runtime::program::*;

use crate::analysis::gains::{self, diagonal};
use crate::diag::Diag;
use crate::eval::{Context, Env, Evaluator, PathVal, Val};
use crate::lines::LineIndex;
use crate::symbolic;
pub(crate) use crate::task::RobotInfo;
use crate::task::{LoweredTask, PrimSpans};

/// Reads the files a task names (URDFs). The command line implements it over
/// the file system; tests hand files from memory. Paths are as the compiler
/// resolved them: relative to the `.imp` file's directory.
pub trait Files {
    fn read(&self, path: &str) -> Result<String, String>;
}

/// No files at all (for sources that name none).
pub struct NoFiles;

impl Files for NoFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        Err(format!("no file `{path}` is available"))
    }
}

/// Lowers a file the checker accepted: one task per `task` item, and the
/// diagnostics lowering itself finds (robot models, joint counts).
pub(crate) fn lower(
    ast: &ast::File,
    source: &str,
    file: &str,
    files: &dyn Files,
) -> (Vec<(LoweredTask, RobotInfo)>, Vec<Diag>) {
    let mut lowerer = Lowerer {
        source,
        file,
        lines: LineIndex::new(source),
        diags: Vec::new(),
        lets: HashMap::new(),
        space: 2,
        endpoint_mass: Vec::new(),
        derivations: Vec::new(),
        workpiece: 0.0,
        n_joints: 0,
        items: HashMap::new(),
        phase_spans: Vec::new(),
    };
    let tasks = lowerer.file(ast, files);
    (tasks, lowerer.diags)
}

pub(crate) struct Lowerer<'a> {
    pub source: &'a str,
    pub file: &'a str,
    lines: LineIndex,
    pub diags: Vec<Diag>,
    pub lets: HashMap<String, Val>,
    pub space: usize,
    /// The mass the derived damping assumes per axis: end-point plus
    /// workpiece, kg (eq. 33).
    endpoint_mass: Vec<f64>,
    /// The task's derivations so far (eqs. 26, 30, 32–33).
    derivations: Vec<Derivation>,
    /// The workpiece's mass, kg (zero without one).
    workpiece: f64,
    n_joints: usize,
    /// Item spans for the validator's places (see `LoweredTask::items`).
    items: HashMap<String, Span>,
    /// The current task's phase-name spans.
    phase_spans: Vec<Span>,
}

/// A primitive with the spans it came from, for analysis diagnostics.
#[derive(Clone)]
pub(crate) struct Lowered {
    pub primitive: Primitive,
    pub spans: PrimSpans,
}

impl<'a> Lowerer<'a> {
    fn file(&mut self, ast: &ast::File, files: &dyn Files) -> Vec<(LoweredTask, RobotInfo)> {
        let mut robot = None;
        let mut endpoint = None;
        let mut world_body = None;
        let mut defs = HashMap::new();
        // Lets first, in order, as the checker evaluated them.
        for item in &ast.items {
            match &item.kind {
                ItemKind::Let { name, value } => {
                    let v = self.eval(value, Context::Constant);
                    self.lets.insert(name.name.clone(), v);
                }
                ItemKind::Robot { name, robot: r } => {
                    robot = Some((name, r, item.span));
                }
                ItemKind::Endpoint { body } => endpoint = Some(body),
                ItemKind::World { body } => world_body = Some(body),
                ItemKind::Def { name, params, body } => {
                    defs.insert(name.name.clone(), (params, body));
                }
                ItemKind::Task { .. } => {}
            }
        }
        let Some((robot_name, robot, robot_span)) = robot else {
            return Vec::new();
        };
        self.items.insert("robot".to_string(), robot_span);
        let Some(info) = self.robot(&robot_name.name, robot, files) else {
            return Vec::new();
        };
        self.space = match info.spec {
            RobotSpec::Planar { .. } => 2,
            _ => 3,
        };
        let endpoint = self.endpoint(endpoint);
        let mut world = self.world(world_body, &info);
        if world.start_qd.len() != world.start_q.len() {
            world.start_qd = vec![0.0; world.start_q.len()];
        }
        self.workpiece = world.workpiece.as_ref().map_or(0.0, |w| w.mass);
        self.endpoint_mass = endpoint.mass.iter().map(|m| m + self.workpiece).collect();
        self.n_joints = info.prismatic.len();
        let mut tasks = Vec::new();
        for item in &ast.items {
            if let ItemKind::Task { name, body } = &item.kind {
                self.derivations.clear();
                self.phase_spans.clear();
                let lowered = self.task(&name.name, body, &defs);
                let (limits, speed_span) = self.limits(body);
                let mut phases = Vec::new();
                let mut spans = Vec::new();
                for (phase, prims) in lowered {
                    spans.push(prims.into_iter().map(|l| l.spans).collect());
                    phases.push(phase);
                }
                let program = Program {
                    version: VERSION,
                    source: self.file.to_string(),
                    task: name.name.clone(),
                    space: self.space,
                    robot: info.spec.clone(),
                    endpoint: endpoint.clone(),
                    phases,
                    limits,
                    world: world.clone(),
                    certificates: Certificates::default(),
                    derivations: std::mem::take(&mut self.derivations),
                };
                let mut items = self.items.clone();
                items.insert("task".to_string(), body.span);
                if let Some(s) = speed_span {
                    items.insert("limit.speed".to_string(), s);
                }
                let task = LoweredTask {
                    program,
                    spans,
                    speed_span,
                    body: body.span,
                    phases: std::mem::take(&mut self.phase_spans),
                    items,
                };
                tasks.push((task, info.clone()));
            }
        }
        tasks
    }

    /// The task's `limit` and `workspace` statements, and the span of the
    /// speed limit.
    fn limits(&mut self, body: &ast::Block) -> (Limits, Option<Span>) {
        let mut limits = Limits::default();
        let mut span = None;
        for s in statements(body) {
            match s.head.name.as_str() {
                "limit" => {
                    if let Some(v) = clause(s, "speed")
                        && let Some(x) = scalar(&self.value(Some(v)))
                        && limits.speed.is_none_or(|old| x < old)
                    {
                        limits.speed = Some(x);
                        span = Some(v.span());
                    }
                    if let Some(v) = clause(s, "force")
                        && let Some(x) = scalar(&self.value(Some(v)))
                    {
                        self.items.insert("limit.force".to_string(), v.span());
                        limits.force = Some(limits.force.map_or(x, |old: f64| old.min(x)));
                    }
                }
                "workspace" => {
                    let from = clause(s, "from").map(|v| vector(&self.value(Some(v))));
                    let to = clause(s, "to").map(|v| vector(&self.value(Some(v))));
                    if let (Some(a), Some(b)) = (from, to) {
                        self.items
                            .insert("limit.workspace".to_string(), s.head.span);
                        limits.workspace = Some((a, b));
                    }
                }
                _ => {}
            }
        }
        (limits, span)
    }

    pub fn location(&self, span: Span) -> Location {
        let (line, column) = self.lines.line_column(self.source, span.start);
        Location {
            file: self.file.to_string(),
            line,
            column,
        }
    }

    pub fn eval(&mut self, e: &ast::Expr, context: Context) -> Val {
        let env = Env {
            names: &self.lets,
            context,
            space: self.space,
        };
        let mut sink = Vec::new();
        let mut used = std::collections::HashSet::new();
        let mut ev = Evaluator {
            source: self.source,
            diags: &mut sink,
            used: &mut used,
        };
        ev.eval(e, &env)
    }

    fn value(&mut self, v: Option<&Value>) -> Val {
        match v {
            Some(Value::Expr(e)) => self.eval(e, Context::Constant),
            _ => Val::Error,
        }
    }

    fn robot(&mut self, name: &str, robot: &ast::Robot, files: &dyn Files) -> Option<RobotInfo> {
        match robot {
            ast::Robot::Planar { body, .. } => {
                let mut links = Vec::new();
                let mut gravity = [0.0; 3];
                let mut base = [0.0; 3];
                for s in statements(body) {
                    match s.head.name.as_str() {
                        "link" => {
                            let c = |n: &str| clause(s, n);
                            links.push(PlanarLinkSpec {
                                name: s.name.as_ref().map_or_else(String::new, |n| n.name.clone()),
                                length: scalar(&self.value(c("length"))).unwrap_or(0.0),
                                mass: scalar(&self.value(c("mass"))).unwrap_or(0.0),
                                com: c("com").and_then(|v| scalar(&self.value(Some(v)))),
                                inertia: c("inertia").and_then(|v| scalar(&self.value(Some(v)))),
                                friction: c("friction")
                                    .and_then(|v| scalar(&self.value(Some(v))))
                                    .unwrap_or(0.0),
                                effort: c("effort")
                                    .and_then(|v| scalar(&self.value(Some(v))))
                                    .unwrap_or(f64::INFINITY),
                                range: c("range").and_then(|v| pair(&self.value(Some(v)))),
                            });
                        }
                        "gravity" => {
                            copy_into(&mut gravity, &vector(&self.value(s.value.as_ref())))
                        }
                        "base" => copy_into(&mut base, &vector(&self.value(s.value.as_ref()))),
                        _ => {}
                    }
                }
                let total: f64 = links.iter().map(|l| l.length).sum();
                let longest = links.iter().map(|l| l.length).fold(0.0, f64::max);
                let inner = (2.0 * longest - total).max(0.0);
                Some(RobotInfo {
                    prismatic: vec![false; links.len()],
                    ranges: links.iter().map(|l| l.range).collect(),
                    center: base[..2].to_vec(),
                    reach: (inner, total),
                    spec: RobotSpec::Planar {
                        name: name.to_string(),
                        links,
                        gravity,
                        base,
                    },
                })
            }
            ast::Robot::Spherical { body, .. } => {
                let mut height = 0.0;
                let mut travel = (0.0, 1.0);
                let (mut column_mass, mut column_inertia) = (0.0, 0.0);
                let (mut boom_mass, mut boom_length, mut boom_inertia) = (0.0, 0.0, None);
                let mut friction = [0.0; 3];
                let mut effort = [f64::INFINITY; 3];
                let mut gravity = [0.0; 3];
                let mut base = [0.0; 3];
                for s in statements(body) {
                    let value = self.value(s.value.as_ref());
                    match s.head.name.as_str() {
                        "height" => height = scalar(&value).unwrap_or(0.0),
                        "travel" => travel = pair(&value).unwrap_or(travel),
                        "column" => {
                            column_mass = scalar(&self.value(clause(s, "mass"))).unwrap_or(0.0);
                            column_inertia = clause(s, "inertia")
                                .and_then(|v| scalar(&self.value(Some(v))))
                                .unwrap_or(0.0);
                        }
                        "boom" => {
                            boom_mass = scalar(&self.value(clause(s, "mass"))).unwrap_or(0.0);
                            boom_length = scalar(&self.value(clause(s, "length"))).unwrap_or(0.0);
                            boom_inertia =
                                clause(s, "inertia").and_then(|v| scalar(&self.value(Some(v))));
                        }
                        "friction" => per_joint(&mut friction, &value),
                        "effort" => per_joint(&mut effort, &value),
                        "gravity" => copy_into(&mut gravity, &vector(&value)),
                        "base" => copy_into(&mut base, &vector(&value)),
                        _ => {}
                    }
                }
                Some(RobotInfo {
                    prismatic: vec![false, false, true],
                    ranges: vec![None, None, Some(travel)],
                    center: vec![base[0], base[1], base[2] + height],
                    reach: travel,
                    spec: RobotSpec::Spherical {
                        name: name.to_string(),
                        height,
                        travel,
                        column_mass,
                        column_inertia,
                        boom_mass,
                        boom_length,
                        boom_inertia,
                        friction,
                        effort,
                        gravity,
                        base,
                    },
                })
            }
            ast::Robot::Urdf {
                path,
                clauses,
                body,
                ..
            } => {
                let string = |n: &str| {
                    clauses
                        .iter()
                        .find(|c| c.name.name == n)
                        .and_then(|c| match &c.value {
                            Some(Value::Str(s)) => Some(s.value.clone()),
                            _ => None,
                        })
                };
                let tip = string("tip").unwrap_or_default();
                let base_link = string("base");
                let mut gravity = [0.0, 0.0, -9.81];
                if let Some(body) = body {
                    for s in statements(body) {
                        if s.head.name == "gravity" {
                            copy_into(&mut gravity, &vector(&self.value(s.value.as_ref())));
                        }
                    }
                }
                let resolved = resolve_path(self.file, &path.value);
                let text = match files.read(&resolved) {
                    Ok(t) => t,
                    Err(reason) => {
                        self.diags.push(Diag::RobotFile {
                            path: resolved,
                            reason,
                            span: path.span,
                        });
                        return None;
                    }
                };
                let chain = match imp_runtime::robot::Chain::from_urdf_str(
                    &text,
                    &tip,
                    base_link.as_deref(),
                ) {
                    Ok(c) => c,
                    Err(e) => {
                        self.diags.push(Diag::RobotModel {
                            path: resolved,
                            reason: e.to_string(),
                            span: path.span,
                        });
                        return None;
                    }
                };
                let joints = chain.joints();
                // A URDF task has three coordinates: a chain of fewer joints
                // cannot place the end-point in all of them.
                if joints.len() < 3 {
                    self.diags.push(Diag::RobotModel {
                        path: resolved,
                        reason: format!(
                            "the chain from the base to `{tip}` has {} movable joint{}, but a task in 3-D space needs at least 3",
                            joints.len(),
                            if joints.len() == 1 { "" } else { "s" }
                        ),
                        span: path.span,
                    });
                    return None;
                }
                let reach: f64 = joints
                    .iter()
                    .skip(1)
                    .map(|j| j.placement.translation.vector.norm())
                    .sum::<f64>()
                    + chain.tip().translation.vector.norm();
                let center = joints.first().map_or(vec![0.0; 3], |j| {
                    j.placement.translation.vector.iter().copied().collect()
                });
                Some(RobotInfo {
                    prismatic: joints
                        .iter()
                        .map(|j| j.kind == imp_runtime::robot::JointKind::Prismatic)
                        .collect(),
                    ranges: joints
                        .iter()
                        .map(|j| {
                            (j.limits.lower.is_finite() && j.limits.upper.is_finite())
                                .then_some((j.limits.lower, j.limits.upper))
                        })
                        .collect(),
                    center,
                    reach: (0.0, reach),
                    spec: RobotSpec::Urdf {
                        name: name.to_string(),
                        path: resolved,
                        tip,
                        base: base_link,
                        gravity,
                    },
                })
            }
        }
    }

    fn endpoint(&mut self, body: Option<&ast::Block>) -> Endpoint {
        let mut mass = vec![1.0; self.space];
        let mut inertia = None;
        if let Some(body) = body {
            self.items.insert("endpoint".to_string(), body.span);
            for s in statements(body) {
                self.items.insert(
                    format!("endpoint.{}", s.head.name),
                    s.value.as_ref().map_or(s.head.span, Value::span),
                );
                let v = self.value(s.value.as_ref());
                match s.head.name.as_str() {
                    "mass" => match &v {
                        Val::Num(q) => mass = vec![q.value; self.space],
                        Val::Vector(c) => mass = c.iter().map(|q| q.value).collect(),
                        _ => {}
                    },
                    "inertia" => {
                        // Accepted by the schema for the orientation tasks to
                        // come; refused until something reads it.
                        self.diags.push(Diag::NoOrientation {
                            what: "the end-point `inertia`".to_string(),
                            span: s.value.as_ref().map_or(s.head.span, Value::span),
                        });
                        inertia = scalar(&v);
                    }
                    _ => {}
                }
            }
        }
        Endpoint { mass, inertia }
    }

    fn world(&mut self, body: Option<&ast::Block>, info: &RobotInfo) -> World {
        let n = info.prismatic.len();
        let mut world = World {
            start_q: vec![0.0; n],
            start_qd: vec![0.0; n],
            walls: Vec::new(),
            workpiece: None,
            noise: None,
            invaders: Vec::new(),
            model_error: ModelError::default(),
            force_sensing: false,
            duration: 5.0,
            dt: 1e-3,
        };
        let Some(body) = body else { return world };
        self.items.insert("world".to_string(), body.span);
        for s in statements(body) {
            let head = format!("world.{}", s.head.name);
            let span = s.value.as_ref().map_or(s.head.span, Value::span);
            self.items.entry(head).or_insert(span);
            let name = s.name.as_ref().map_or_else(String::new, |n| n.name.clone());
            match s.head.name.as_str() {
                "start" => {
                    world.start_q = vector(&self.value(clause(s, "q")));
                    // The checker knows the joints of built-in arms; a URDF
                    // arm's are known only now.
                    if world.start_q.len() != n
                        && let Some(v) = clause(s, "q")
                    {
                        self.diags.push(Diag::JointCount {
                            slot: "start q".to_string(),
                            expected: n,
                            found: world.start_q.len(),
                            span: v.span(),
                        });
                    }
                    if let Some(qd) = clause(s, "qd") {
                        world.start_qd = vector(&self.value(Some(qd)));
                    }
                }
                "wall" => {
                    let normal = unit(&vector(&self.value(clause(s, "normal"))));
                    world.walls.push(Wall {
                        name,
                        normal,
                        through: vector(&self.value(clause(s, "through"))),
                        stiffness: scalar(&self.value(clause(s, "stiffness"))).unwrap_or(0.0),
                        damping: clause(s, "damping")
                            .and_then(|v| scalar(&self.value(Some(v))))
                            .unwrap_or(0.0),
                    });
                }
                "workpiece" => {
                    if let Some(c) = s.clauses.iter().find(|c| c.name.name == "inertia") {
                        self.diags.push(Diag::NoOrientation {
                            what: "a workpiece's `inertia`".to_string(),
                            span: c.value.as_ref().map_or(c.name.span, Value::span),
                        });
                    }
                    world.workpiece = Some(Workpiece {
                        name,
                        mass: scalar(&self.value(clause(s, "mass"))).unwrap_or(0.0),
                    });
                }
                "noise" => {
                    world.noise = Some(Noise {
                        strength: scalar(&self.value(clause(s, "strength"))).unwrap_or(0.0),
                        seed: clause(s, "seed")
                            .and_then(|v| scalar(&self.value(Some(v))))
                            .map_or(0, |x| x as u64),
                    });
                }
                "invader" => {
                    if let Some(motion) = self.motion(s) {
                        world.invaders.push(Invader {
                            name,
                            motion,
                            radius: clause(s, "radius")
                                .and_then(|v| scalar(&self.value(Some(v))))
                                .unwrap_or(0.0),
                        });
                    }
                }
                "model" => {
                    let ratio = |this: &mut Self, n: &str| {
                        clause(s, n)
                            .and_then(|v| scalar(&this.value(Some(v))))
                            .unwrap_or(0.0)
                    };
                    world.model_error = ModelError {
                        mass: ratio(self, "mass"),
                        length: ratio(self, "length"),
                        friction: ratio(self, "friction"),
                    };
                }
                "sensing" => {
                    world.force_sensing = matches!(clause(s, "force"), Some(Value::Bool(true, _)));
                }
                "duration" => {
                    world.duration = scalar(&self.value(s.value.as_ref())).unwrap_or(world.duration)
                }
                "dt" => world.dt = scalar(&self.value(s.value.as_ref())).unwrap_or(world.dt),
                _ => {}
            }
        }
        world
    }

    /// `path P over T` or `path P period T` on a statement.
    fn motion(&mut self, s: &ast::Statement) -> Option<Motion> {
        let path = match self.value(clause(s, "path")) {
            Val::Path(p) => p,
            _ => return None,
        };
        let time = clause(s, "over")
            .or_else(|| clause(s, "period"))
            .and_then(|v| scalar(&self.value(Some(v))))?;
        let path = match path {
            PathVal::Line(from, to) => Path::Line { from, to },
            PathVal::Polyline(points) => Path::Polyline { points },
            PathVal::Circle { center, radius } => Path::Circle { center, radius },
        };
        Some(Motion { path, time })
    }

    /// The task's primitives and its phases, each phase with the task's
    /// primitives first.
    fn task(
        &mut self,
        task: &str,
        body: &ast::Block,
        defs: &HashMap<String, (&Vec<ast::Param>, &DefBody)>,
    ) -> Vec<(Phase, Vec<Lowered>)> {
        let mut common = Vec::new();
        for stmt in &body.stmts {
            match stmt {
                Stmt::Statement(s) => common.extend(self.primitive(s, None)),
                Stmt::Use(u) => common.extend(self.use_def(u, defs)),
                Stmt::Phase(_) => {}
            }
        }
        let mut phases = Vec::new();
        for stmt in &body.stmts {
            if let Stmt::Phase(p) = stmt {
                self.phase_spans.push(p.name.span);
                let mut own = Vec::new();
                for inner in &p.body.stmts {
                    match inner {
                        Stmt::Statement(s) => own.extend(self.primitive(s, None)),
                        Stmt::Use(u) => own.extend(self.use_def(u, defs)),
                        Stmt::Phase(_) => {}
                    }
                }
                let duration = p
                    .duration
                    .as_ref()
                    .and_then(|d| scalar(&self.eval(d, Context::Constant)));
                let until = p.until.as_ref().and_then(|c| self.condition(c));
                let mut all: Vec<Lowered> = common.to_vec();
                all.extend(own);
                phases.push((
                    Phase {
                        name: p.name.name.clone(),
                        primitives: all.iter().map(|l| l.primitive.clone()).collect(),
                        duration,
                        until,
                        location: self.location(p.name.span),
                    },
                    all,
                ));
            }
        }
        if phases.is_empty() {
            let location = self.location(body.span);
            phases.push((
                Phase {
                    name: task.to_string(),
                    primitives: common.iter().map(|l| l.primitive.clone()).collect(),
                    duration: None,
                    until: None,
                    location,
                },
                common,
            ));
        }
        phases
    }

    fn condition(&mut self, c: &ast::Condition) -> Option<Condition> {
        Some(match c {
            ast::Condition::Reached { target, within, .. } => Condition::Reached {
                valley: target.as_ref().map(|t| t.name.clone()),
                within: scalar(&self.eval(within, Context::Constant))?,
            },
            ast::Condition::Compare {
                metric, op, value, ..
            } => Condition::Compare {
                metric: match metric.name.as_str() {
                    "force" => Metric::Force,
                    "speed" => Metric::Speed,
                    "time" => Metric::Time,
                    _ => Metric::Distance,
                },
                op: match op {
                    ast::CmpOp::Gt => Comparison::Gt,
                    ast::CmpOp::Ge => Comparison::Ge,
                    ast::CmpOp::Lt => Comparison::Lt,
                    ast::CmpOp::Le => Comparison::Le,
                },
                value: scalar(&self.eval(value, Context::Constant))?,
            },
            ast::Condition::And(a, b) => {
                Condition::And(Box::new(self.condition(a)?), Box::new(self.condition(b)?))
            }
            ast::Condition::Or(a, b) => {
                Condition::Or(Box::new(self.condition(a)?), Box::new(self.condition(b)?))
            }
            ast::Condition::Paren(inner, _) => self.condition(inner)?,
        })
    }

    fn use_def(
        &mut self,
        u: &ast::Use,
        defs: &HashMap<String, (&Vec<ast::Param>, &DefBody)>,
    ) -> Vec<Lowered> {
        let Some((params, body)) = defs.get(&u.def.name) else {
            return Vec::new();
        };
        let args: Vec<Val> = u
            .args
            .iter()
            .map(|a| self.eval(a, Context::Constant))
            .collect();
        let saved = self.lets.clone();
        for (p, v) in params.iter().zip(args) {
            self.lets.insert(p.name.name.clone(), v);
        }
        let out = match body {
            DefBody::Statement(s) => self.primitive(s, Some(&u.name.name)).into_iter().collect(),
            DefBody::Block(b) => statements(b)
                .flat_map(|s| {
                    let inner = s.name.as_ref().map_or("", |n| n.name.as_str());
                    let name = format!("{}.{inner}", u.name.name);
                    self.primitive(s, Some(&name))
                })
                .collect(),
        };
        self.lets = saved;
        out
    }

    /// One primitive statement (a valley, a hill, …); `name` overrides the
    /// statement's own (for `def` bodies).
    fn primitive(&mut self, s: &ast::Statement, name: Option<&str>) -> Option<Lowered> {
        let name = name
            .map(str::to_string)
            .or_else(|| s.name.as_ref().map(|n| n.name.clone()))?;
        let n = self.space;
        let props: HashMap<String, Span> = s
            .clauses
            .iter()
            .map(|c| {
                (
                    c.name.name.clone(),
                    c.value.as_ref().map_or(c.name.span, Value::span),
                )
            })
            .chain(s.value.as_ref().map(|v| (String::new(), v.span())))
            .collect();
        let mut tolerance_given = None;
        let field = match s.head.name.as_str() {
            "valley" => {
                let target = if let Some(at) = clause(s, "at") {
                    Target::Fixed(vector(&self.value(Some(at))))
                } else {
                    Target::Moving(self.motion(s)?)
                };
                let stiffness = clause(s, "stiffness").map(|v| gain(&self.value(Some(v)), n));
                let damping = clause(s, "damping").map(|v| gain(&self.value(Some(v)), n));
                let bound = clause(s, "bound").and_then(|v| scalar(&self.value(Some(v))));
                let tolerance = match clause(s, "tolerance") {
                    Some(Value::Group(entries, _)) => {
                        let get = |this: &mut Self, n: &str| {
                            entries
                                .iter()
                                .find(|c| c.name.name == n)
                                .map(|c| this.value(c.value.as_ref()))
                        };
                        match (get(self, "force"), get(self, "position")) {
                            (Some(f), Some(x)) => Some((per_axis(&f, n), per_axis(&x, n))),
                            _ => None,
                        }
                    }
                    _ => None,
                };
                let written_k = stiffness.is_some();
                let mut stiffness = stiffness.unwrap_or_else(|| diagonal(&vec![0.0; n]));
                let mut damping = damping;
                if let Some(tolerance) = &tolerance {
                    gains::tolerance_gains(
                        &name,
                        tolerance,
                        written_k,
                        &mut stiffness,
                        &mut damping,
                        &self.endpoint_mass,
                        self.workpiece > 0.0,
                        &mut self.derivations,
                    );
                }
                tolerance_given.clone_from(&tolerance);
                Field::Valley {
                    target,
                    stiffness,
                    damping,
                    bound,
                }
            }
            "hill" => {
                let radius = scalar(&self.value(clause(s, "radius")))?;
                let height = scalar(&self.value(clause(s, "height")))?;
                let anchor = |this: &mut Self| -> Option<Anchor> {
                    if let Some(Value::Expr(ast::Expr {
                        kind: ast::ExprKind::Name(i),
                        ..
                    })) = clause(s, "follows")
                    {
                        return Some(Anchor::Invader(i.clone()));
                    }
                    Some(Anchor::Fixed(vector(&this.value(clause(s, "at")))))
                };
                let has = |n: &str| s.clauses.iter().any(|c| c.name.name == n);
                let shape = if has("sphere") {
                    Shape::Sphere {
                        center: anchor(self)?,
                        core: scalar(&self.value(clause(s, "core")))?,
                    }
                } else if has("segment") {
                    Shape::Segment {
                        from: vector(&self.value(clause(s, "from"))),
                        to: vector(&self.value(clause(s, "to"))),
                    }
                } else if has("box") {
                    Shape::Box {
                        center: vector(&self.value(clause(s, "at"))),
                        size: vector(&self.value(clause(s, "size"))),
                    }
                } else if has("halfspace") {
                    Shape::HalfSpace {
                        normal: unit(&vector(&self.value(clause(s, "normal")))),
                        through: vector(&self.value(clause(s, "through"))),
                    }
                } else {
                    Shape::Point {
                        center: anchor(self)?,
                    }
                };
                Field::Hill {
                    shape,
                    radius,
                    height,
                }
            }
            "damper" => {
                if let Some(Value::Expr(e)) = clause(s, "force") {
                    let force = symbolic::lower(e, &self.lets, n)?
                        .into_iter()
                        .map(symbolic::simplify)
                        .collect();
                    Field::NonlinearDamper { force }
                } else {
                    let d = s.value.as_ref().or_else(|| clause(s, "damping"));
                    // Z from the environment's admittance (eqs. 26, 30), unless written.
                    let written = d.map(|d| gain(&self.value(Some(d)), n));
                    let damping = if let Some(y) =
                        clause(s, "admittance").and_then(|v| scalar(&self.value(Some(v))))
                    {
                        let weight = clause(s, "weight").and_then(|v| scalar(&self.value(Some(v))));
                        let derivation = gains::admittance_derivation(
                            &name,
                            y,
                            weight,
                            written.as_ref().map(|m| m[0][0]),
                            n,
                        );
                        let derived = diagonal(&derivation.value);
                        gains::record(&mut self.derivations, derivation);
                        written.unwrap_or(derived)
                    } else {
                        written.unwrap_or_else(|| diagonal(&vec![0.0; n]))
                    };
                    let reference = clause(s, "reference")
                        .map_or_else(|| vec![0.0; n], |v| vector(&self.value(Some(v))));
                    Field::Damper { damping, reference }
                }
            }
            "spring" => {
                let Some(Value::Expr(e)) = clause(s, "potential") else {
                    return None;
                };
                let potential = symbolic::lower(e, &self.lets, n)?.into_iter().next()?;
                let vars = [Var::X, Var::Y, Var::Z];
                let force = vars[..n]
                    .iter()
                    .map(|v| {
                        symbolic::derivative(&potential, *v).map(|d| {
                            symbolic::simplify(imp_runtime::program::Expr::Neg(Box::new(d)))
                        })
                    })
                    .collect::<Option<Vec<_>>>()?;
                Field::Potential {
                    potential: symbolic::simplify(potential),
                    force,
                }
            }
            "field" => {
                let Some(Value::Expr(e)) = clause(s, "force") else {
                    return None;
                };
                Field::ForceField {
                    force: symbolic::lower(e, &self.lets, n)?
                        .into_iter()
                        .map(symbolic::simplify)
                        .collect(),
                }
            }
            "force" => Field::Bias {
                force: vector(&self.value(s.value.as_ref())),
            },
            "posture" => {
                let q = vector(&self.value(clause(s, "q")));
                let joints = q.len();
                let per_joint = |v: Val| match v {
                    Val::Num(x) => vec![x.value; joints],
                    other => vector(&other),
                };
                let stiffness = per_joint(self.value(clause(s, "stiffness")));
                let damping = clause(s, "damping")
                    .map_or_else(|| vec![0.0; joints], |v| per_joint(self.value(Some(v))));
                Field::Posture {
                    q,
                    stiffness,
                    damping,
                }
            }
            "barrier" => {
                let joints = match clause(s, "joint").map(|v| self.value(Some(v))) {
                    Some(Val::Num(q)) => vec![(q.value as usize).saturating_sub(1)],
                    _ => (0..self.n_joints).collect(),
                };
                Field::Barrier {
                    joints,
                    range: clause(s, "range").and_then(|v| pair(&self.value(Some(v)))),
                    margin: scalar(&self.value(clause(s, "margin")))?,
                    height: scalar(&self.value(clause(s, "height")))?,
                }
            }
            _ => return None,
        };
        let location = self.location(s.name.as_ref().map_or(s.head.span, |n| n.span));
        Some(Lowered {
            primitive: Primitive {
                name,
                field,
                location,
            },
            spans: PrimSpans {
                head: s.head.span,
                props,
                tolerance: tolerance_given,
            },
        })
    }
}

/// The statements of a block (phases and uses excluded).
fn statements(block: &ast::Block) -> impl Iterator<Item = &ast::Statement> {
    block.stmts.iter().filter_map(|s| match s {
        Stmt::Statement(s) => Some(s),
        _ => None,
    })
}

/// The value of a property of a statement.
pub(crate) fn clause<'s>(s: &'s ast::Statement, name: &str) -> Option<&'s Value> {
    s.clauses
        .iter()
        .find(|c| c.name.name == name)
        .and_then(|c| c.value.as_ref())
}

pub(crate) fn scalar(v: &Val) -> Option<f64> {
    match v {
        Val::Num(q) => Some(q.value),
        _ => None,
    }
}

pub(crate) fn vector(v: &Val) -> Vec<f64> {
    match v {
        Val::Vector(c) => c.iter().map(|q| q.value).collect(),
        Val::Num(q) => vec![q.value],
        _ => Vec::new(),
    }
}

fn pair(v: &Val) -> Option<(f64, f64)> {
    match vector(v).as_slice() {
        [a, b] => Some((*a, *b)),
        _ => None,
    }
}

fn per_axis(v: &Val, n: usize) -> Vec<f64> {
    match v {
        Val::Num(q) => vec![q.value; n],
        other => vector(other),
    }
}

fn copy_into(dest: &mut [f64; 3], src: &[f64]) {
    for (d, s) in dest.iter_mut().zip(src) {
        *d = *s;
    }
}

fn per_joint(dest: &mut [f64; 3], v: &Val) {
    match v {
        Val::Num(q) => *dest = [q.value; 3],
        other => copy_into(dest, &vector(other)),
    }
}

/// A gain as a full matrix: a scalar is k·1, a vector the diagonal.
pub(crate) fn gain(v: &Val, n: usize) -> Matrix {
    match v {
        Val::Num(q) => diagonal(&vec![q.value; n]),
        Val::Vector(c) => diagonal(&c.iter().map(|q| q.value).collect::<Vec<_>>()),
        Val::Matrix(rows) => rows
            .iter()
            .map(|r| r.iter().map(|q| q.value).collect())
            .collect(),
        _ => diagonal(&vec![0.0; n]),
    }
}

fn unit(v: &[f64]) -> Vec<f64> {
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        v.iter().map(|x| x / norm).collect()
    } else {
        v.to_vec()
    }
}

/// A path named in a file, relative to the file's directory.
fn resolve_path(file: &str, path: &str) -> String {
    let p = std::path::Path::new(path);
    if p.is_absolute() {
        return path.to_string();
    }
    match std::path::Path::new(file).parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(p).to_string_lossy().into_owned(),
        _ => path.to_string(),
    }
}
