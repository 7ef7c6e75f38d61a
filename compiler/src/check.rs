//! The checker: resolves names, checks every slot's dimension and every
//! statement's structure, and reports every error it finds in one run.

use std::collections::{HashMap, HashSet};
use std::ops::{Div, Mul};

use imp_grammar::ast::{self, Condition, DefBody, Expr, ExprKind, ItemKind, Span, Stmt, Value};

use crate::diag::{Diag, did_you_mean, plural};
use crate::eval::{Context, Env, Evaluator, PathVal, Ty, Val, uniform};
use crate::lines::line_of;
use crate::schema::{self, Block, FieldResult, Head, Kind, Prop};
use crate::units::{Dim, looks_like_unit, suggest_unit};

/// Checks source text and returns every diagnostic, errors and warnings,
/// in source order.
pub fn check(source: &str) -> Vec<Diag> {
    let file = match imp_grammar::parse(source) {
        Ok(file) => file,
        Err(e) => return vec![Diag::Syntax(e)],
    };
    check_file(&file, source)
}

/// Checks a parsed file.
pub fn check_file(file: &ast::File, source: &str) -> Vec<Diag> {
    let mut checker = Checker {
        source,
        diags: Vec::new(),
        used: HashSet::new(),
        lets: HashMap::new(),
        let_order: Vec::new(),
        defs: HashMap::new(),
        space: 3,
        joints: None,
        invaders: HashSet::new(),
        params: HashMap::new(),
        expanding: Vec::new(),
    };
    checker.file(file);
    let mut diags = checker.diags;
    // One mistake reached twice (a `def` used twice) is reported once.
    let mut seen = HashSet::new();
    diags.retain(|d| seen.insert((d.to_string(), d.span())));
    diags.sort_by_key(|d| (d.span().start, d.span().end));
    diags
}

/// The joints of the declared robot, when the compiler knows them.
#[derive(Clone, Copy, Debug, PartialEq)]
enum JointKind {
    Revolute,
    Prismatic,
}

struct Checker<'a> {
    source: &'a str,
    diags: Vec<Diag>,
    used: HashSet<String>,
    lets: HashMap<String, Val>,
    /// Lets in source order, with their spans, for "defined later" and unused checks.
    let_order: Vec<(String, Span)>,
    defs: HashMap<String, &'a ast::Item>,
    /// Task-space coordinates: 2 for planar arms, 3 otherwise.
    space: usize,
    joints: Option<Vec<JointKind>>,
    invaders: HashSet<String>,
    /// While checking a `def` body at a `use`: each parameter's argument span.
    params: HashMap<String, Span>,
    /// The definitions being expanded, outermost first (to refuse recursion).
    expanding: Vec<String>,
}

/// The properties given on one statement, by name.
/// The properties given on one statement, by name: a handful, so a vector
/// searched in order beats a hash map (one allocation per statement, not two).
#[derive(Default)]
struct Given(Vec<(&'static str, (Span, Option<Val>))>);

impl Given {
    fn new() -> Given {
        Given(Vec::new())
    }

    fn get(&self, name: &str) -> Option<&(Span, Option<Val>)> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    fn contains_key(&self, name: &str) -> bool {
        self.0.iter().any(|(n, _)| *n == name)
    }

    fn insert(&mut self, name: &'static str, value: (Span, Option<Val>)) {
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = value,
            None => self.0.push((name, value)),
        }
    }

    fn extend(&mut self, other: Given) {
        for (name, value) in other.0 {
            self.insert(name, value);
        }
    }
}

impl<'a> IntoIterator for &'a Given {
    type Item = &'a (&'static str, (Span, Option<Val>));
    type IntoIter = std::slice::Iter<'a, (&'static str, (Span, Option<Val>))>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl std::ops::Index<&str> for Given {
    type Output = (Span, Option<Val>);

    fn index(&self, name: &str) -> &Self::Output {
        self.get(name)
            .expect("a property looked up by index is present")
    }
}

impl<'a> Checker<'a> {
    fn file(&mut self, file: &'a ast::File) {
        self.items_and_names(file);
        for item in &file.items {
            match &item.kind {
                ItemKind::Let { name, value } => {
                    let v = self.eval(value, Context::Constant);
                    if v == Val::Error {
                        // Its error is reported; "unused" would be noise.
                        self.used.insert(name.name.clone());
                    }
                    self.lets.insert(name.name.clone(), v);
                }
                ItemKind::Robot { robot, .. } => self.robot(robot),
                ItemKind::Endpoint { body } => self.block(body, Block::Endpoint, None),
                ItemKind::World { body } => self.block(body, Block::World, None),
                ItemKind::Def { .. } => {}
                ItemKind::Task { name, body } => self.task(&name.name, body),
            }
        }
        self.unused(file);
    }

    /// Item-level structure: duplicate names, repeated single items, the
    /// robot's shape, invader names, and what a task needs to exist.
    fn items_and_names(&mut self, file: &'a ast::File) {
        let mut names: HashMap<&str, Span> = HashMap::new();
        let mut singles: HashMap<&'static str, Span> = HashMap::new();
        let mut first_task = None;
        for item in &file.items {
            let named = match &item.kind {
                ItemKind::Robot { name, .. }
                | ItemKind::Let { name, .. }
                | ItemKind::Def { name, .. }
                | ItemKind::Task { name, .. } => Some(name),
                _ => None,
            };
            if let Some(name) = named {
                if let Some(first) = names.get(name.name.as_str()) {
                    self.diags.push(Diag::Duplicate {
                        name: name.name.clone(),
                        what: "robots, tasks, lets and defs",
                        span: name.span,
                        first: *first,
                    });
                } else {
                    names.insert(&name.name, name.span);
                }
            }
            let keyword = item.kind.keyword();
            if matches!(keyword, "robot" | "endpoint" | "world") {
                let span = Span::new(item.span.start, item.span.start + keyword.len());
                if let Some(first) = singles.get(keyword) {
                    self.diags.push(Diag::RepeatedItem {
                        item: keyword,
                        span,
                        first: *first,
                    });
                } else {
                    singles.insert(keyword, span);
                    if let ItemKind::Robot { robot, .. } = &item.kind {
                        self.robot_shape(robot);
                    }
                }
            }
            match &item.kind {
                ItemKind::Let { name, .. } => self.let_order.push((name.name.clone(), name.span)),
                ItemKind::Def { name, .. } => {
                    self.defs.entry(name.name.clone()).or_insert(item);
                }
                ItemKind::Task { name, .. } => {
                    first_task.get_or_insert(name.span);
                }
                ItemKind::World { body } => {
                    for stmt in &body.stmts {
                        if let Stmt::Statement(s) = stmt
                            && s.head.name == "invader"
                            && let Some(n) = &s.name
                        {
                            self.invaders.insert(n.name.clone());
                        }
                    }
                }
                _ => {}
            }
        }
        if let Some(task) = first_task {
            if !singles.contains_key("robot") {
                self.diags.push(Diag::MissingItem {
                    what: "a task needs a robot, but the file declares none".to_string(),
                    help: "declare one, e.g. `robot arm = planar { link upper length 0.5 m, mass 2 kg … }`".to_string(),
                    span: task,
                    label: "this task has no robot to run on".to_string(),
                });
            }
            if !singles.contains_key("endpoint") {
                self.diags.push(Diag::MissingItem {
                    what: "a task needs the commanded end-point inertia, but the file has no `endpoint`".to_string(),
                    help: "add `endpoint { mass 2 kg }`: the end-point mass M of eq. (4) sets the dynamics of every field and the damping derived from tolerances (eq. 33)".to_string(),
                    span: task,
                    label: "no end-point mass for this task".to_string(),
                });
            }
        }
    }

    /// Records the task-space size and the joints the robot has.
    fn robot_shape(&mut self, robot: &ast::Robot) {
        match robot {
            ast::Robot::Planar { body, .. } => {
                self.space = 2;
                let links = body
                    .stmts
                    .iter()
                    .filter(|s| matches!(s, Stmt::Statement(s) if s.head.name == "link"))
                    .count();
                self.joints = Some(vec![JointKind::Revolute; links]);
            }
            ast::Robot::Spherical { .. } => {
                self.space = 3;
                self.joints = Some(vec![
                    JointKind::Revolute,
                    JointKind::Revolute,
                    JointKind::Prismatic,
                ]);
            }
            ast::Robot::Urdf { .. } => {
                self.space = 3;
                self.joints = None;
            }
        }
    }

    fn robot(&mut self, robot: &ast::Robot) {
        match robot {
            ast::Robot::Planar { body, keyword } => {
                self.block(body, Block::Planar, None);
                let links = body
                    .stmts
                    .iter()
                    .filter(|s| matches!(s, Stmt::Statement(s) if s.head.name == "link"))
                    .count();
                if links == 0 {
                    self.diags.push(Diag::MissingProperty {
                        head: "planar".to_string(),
                        missing: "at least one `link`".to_string(),
                        help:
                            "add links from the base outwards: `link upper length 0.5 m, mass 2 kg`"
                                .to_string(),
                        span: *keyword,
                    });
                }
            }
            ast::Robot::Spherical { body, .. } => self.block(body, Block::Spherical, None),
            ast::Robot::Urdf {
                path,
                clauses,
                body,
                keyword,
            } => {
                if path.value.trim().is_empty() {
                    self.diags.push(Diag::WrongKind {
                        slot: "urdf".to_string(),
                        expected: "the path of a URDF file".to_string(),
                        found: "an empty string".to_string(),
                        help: "write the path relative to this file, e.g. `urdf \"robots/panda.urdf\"`".to_string(),
                        span: path.span,
                    });
                }
                let pseudo = Head {
                    name: "urdf",
                    named: false,
                    value: None,
                    value_required: false,
                    props: schema::URDF_CLAUSES,
                    doc: "a serial chain read from a URDF file",
                };
                self.clauses("urdf", &pseudo, clauses, *keyword, None);
                if let Some(body) = body {
                    self.block(body, Block::Urdf, None);
                }
            }
        }
    }

    fn task(&mut self, task: &str, body: &'a ast::Block) {
        // Names of primitives, uses and phases are unique within a task.
        let mut names: HashMap<String, Span> = HashMap::new();
        let mut check_name = |this: &mut Self, name: &ast::Ident| {
            if let Some(first) = names.get(&name.name) {
                this.diags.push(Diag::Duplicate {
                    name: name.name.clone(),
                    what: "primitives and phases in a task",
                    span: name.span,
                    first: *first,
                });
            } else {
                names.insert(name.name.clone(), name.span);
            }
        };
        let task_valleys = valleys_of(&body.stmts);
        let phases: Vec<&ast::Phase> = body
            .stmts
            .iter()
            .filter_map(|s| match s {
                Stmt::Phase(p) => Some(p),
                _ => None,
            })
            .collect();
        for stmt in &body.stmts {
            match stmt {
                Stmt::Statement(s) => {
                    if let Some(n) = &s.name {
                        check_name(self, n);
                    }
                    self.statement(s, Block::Task, None);
                }
                Stmt::Use(u) => {
                    check_name(self, &u.name);
                    self.use_def(u, Block::Task);
                }
                Stmt::Phase(p) => {
                    check_name(self, &p.name);
                    for inner in &p.body.stmts {
                        match inner {
                            Stmt::Statement(s) => {
                                if let Some(n) = &s.name {
                                    check_name(self, n);
                                }
                            }
                            Stmt::Use(u) => check_name(self, &u.name),
                            Stmt::Phase(_) => {}
                        }
                    }
                }
            }
        }
        for (i, phase) in phases.iter().enumerate() {
            self.phase(task, phase, &task_valleys, phases.get(i + 1).copied());
        }
    }

    fn phase(
        &mut self,
        _task: &str,
        phase: &'a ast::Phase,
        task_valleys: &[String],
        next: Option<&ast::Phase>,
    ) {
        if let Some(d) = &phase.duration {
            let v = self.eval(d, Context::Constant);
            self.expect_kind(&v, Kind::Quantity(Dim::TIME), "for", d);
            self.positive(&v, "for", d.span, "a phase lasts a positive time");
        }
        let mut valleys = task_valleys.to_vec();
        valleys.extend(valleys_of(&phase.body.stmts));
        if let Some(c) = &phase.until {
            self.condition(c, &phase.name.name, &valleys);
        }
        if phase.duration.is_none()
            && phase.until.is_none()
            && let Some(next) = next
        {
            self.diags.push(Diag::EndlessPhase {
                name: phase.name.name.clone(),
                next: next.name.name.clone(),
                span: phase.name.span,
            });
        }
        for stmt in &phase.body.stmts {
            match stmt {
                Stmt::Statement(s) => self.statement(s, Block::Phase, None),
                Stmt::Use(u) => self.use_def(u, Block::Phase),
                Stmt::Phase(p) => self.diags.push(Diag::UnknownStatement {
                    head: "phase".to_string(),
                    context: "a phase".to_string(),
                    help: "phases do not nest; write them one after another in the task"
                        .to_string(),
                    span: p.name.span,
                }),
            }
        }
    }

    fn condition(&mut self, c: &Condition, phase: &str, valleys: &[String]) {
        match c {
            Condition::Reached { target, within, .. } => {
                let v = self.eval(within, Context::Constant);
                self.expect_kind(&v, Kind::Quantity(Dim::LENGTH), "within", within);
                match target {
                    Some(t) if !valleys.contains(&t.name) => {
                        let help =
                            did_you_mean(&t.name, valleys.iter().map(String::as_str), || {
                                "name a valley of this phase or of its task".to_string()
                            });
                        self.diags.push(Diag::UnknownReference {
                            name: t.name.clone(),
                            what: "valley",
                            help,
                            span: t.span,
                        });
                    }
                    None if valleys.is_empty() => self.diags.push(Diag::NothingToReach {
                        phase: phase.to_string(),
                        span: c.span(),
                    }),
                    _ => {}
                }
            }
            Condition::Compare { metric, value, .. } => {
                let dim = match metric.name.as_str() {
                    "force" => Dim::FORCE,
                    "speed" => Dim::VELOCITY,
                    "time" => Dim::TIME,
                    _ => Dim::LENGTH,
                };
                let v = self.eval(value, Context::Constant);
                self.expect_kind(&v, Kind::Quantity(dim), &metric.name, value);
            }
            Condition::And(a, b) | Condition::Or(a, b) => {
                self.condition(a, phase, valleys);
                self.condition(b, phase, valleys);
            }
            Condition::Paren(inner, _) => self.condition(inner, phase, valleys),
        }
    }

    /// `use NAME = DEF(ARGS)`: checks the arguments against the parameters,
    /// then the definition's body with the parameters bound.
    fn use_def(&mut self, u: &ast::Use, block: Block) {
        // A definition that uses itself, directly or through others, would
        // expand for ever.
        if self.expanding.contains(&u.def.name) {
            let mut cycle = self.expanding.clone();
            cycle.push(u.def.name.clone());
            let start = cycle.iter().position(|d| *d == u.def.name).unwrap_or(0);
            self.diags.push(Diag::RecursiveDef {
                name: u.def.name.clone(),
                cycle: cycle[start..].join(" → "),
                span: u.def.span,
            });
            return;
        }
        let Some(item) = self.defs.get(&u.def.name).copied() else {
            let help = did_you_mean(&u.def.name, self.defs.keys().map(String::as_str), || {
                if self.defs.is_empty() {
                    "define it with `def NAME(PARAMS) = hill …`".to_string()
                } else {
                    let mut names: Vec<&str> = self.defs.keys().map(String::as_str).collect();
                    names.sort();
                    format!("the definitions are: {}", names.join(", "))
                }
            });
            self.diags.push(Diag::UnknownDef {
                name: u.def.name.clone(),
                help,
                span: u.def.span,
            });
            for a in &u.args {
                self.eval(a, Context::Constant);
            }
            return;
        };
        self.used.insert(u.def.name.clone());
        let ItemKind::Def { params, body, .. } = &item.kind else {
            return;
        };
        if params.len() != u.args.len() {
            let sig: Vec<String> = params
                .iter()
                .map(|p| match &p.unit {
                    Some(unit) => format!("{}: {unit}", p.name.name),
                    None => p.name.name.clone(),
                })
                .collect();
            let span = match (u.args.first(), u.args.last()) {
                (Some(a), Some(b)) => a.span.to(b.span),
                _ => u.def.span,
            };
            self.diags.push(Diag::Arity {
                name: u.def.name.clone(),
                expected: params.len(),
                plural: plural(params.len()),
                found: u.args.len(),
                were: if u.args.len() == 1 { "was" } else { "were" },
                signature: format!("{}({})", u.def.name, sig.join(", ")),
                span,
                found_plural: plural(u.args.len()),
            });
            return;
        }
        let mut bound = self.lets.clone();
        let mut spans = HashMap::new();
        for (param, arg) in params.iter().zip(&u.args) {
            let mut v = self.eval(arg, Context::Constant);
            if let (Some(unit), Some(ty)) = (&param.unit, v.ty()) {
                let (_, want) = crate::units::resolve_unit(unit);
                let dims = match &ty {
                    Ty::Scalar(d) => vec![*d],
                    Ty::Vector(ds) | Ty::Matrix(_, _, ds) => ds.clone(),
                    Ty::Path => vec![Dim::LENGTH],
                };
                if let Some(found) = dims.iter().find(|d| **d != want) {
                    let slot = format!("{}({})", u.def.name, param.name.name);
                    self.dim_error(&slot, want, *found, arg);
                    // Reported here; the body would only repeat it.
                    v = Val::Error;
                }
            }
            bound.insert(param.name.name.clone(), v);
            spans.insert(param.name.name.clone(), arg.span);
        }
        let saved_lets = std::mem::replace(&mut self.lets, bound);
        let saved_params = std::mem::replace(&mut self.params, spans);
        self.expanding.push(u.def.name.clone());
        match body {
            DefBody::Statement(s) => self.statement(s, block, Some(&u.name)),
            DefBody::Block(b) => self.block(b, block, None),
        }
        self.expanding.pop();
        self.lets = saved_lets;
        self.params = saved_params;
    }

    fn block(&mut self, block: &ast::Block, kind: Block, _name: Option<&ast::Ident>) {
        for stmt in &block.stmts {
            match stmt {
                Stmt::Statement(s) => self.statement(s, kind, None),
                Stmt::Use(u) => {
                    if matches!(kind, Block::Task | Block::Phase) {
                        self.use_def(u, kind);
                    } else {
                        self.misplaced("use", u.span, kind);
                    }
                }
                Stmt::Phase(p) => {
                    let span = Span::new(p.span.start, p.span.start + "phase".len());
                    self.misplaced("phase", span, kind);
                }
            }
        }
    }

    fn misplaced(&mut self, head: &str, span: Span, kind: Block) {
        let help = match head {
            "phase" | "use" => format!("`{head}` belongs in a task"),
            _ => format!("`{head}` cannot be written in {}", kind.describe()),
        };
        self.diags.push(Diag::UnknownStatement {
            head: head.to_string(),
            context: kind.describe().to_string(),
            help,
            span,
        });
    }

    /// Checks one `head [name] [value] {property [value]}` line.
    /// `use_name` is the name a `def` body takes from its `use`.
    fn statement(&mut self, s: &ast::Statement, block: Block, use_name: Option<&ast::Ident>) {
        let Some(head) = block.find(&s.head.name) else {
            let elsewhere = schema::blocks_allowing(&s.head.name);
            let help = if let Some(b) = elsewhere.first() {
                format!("`{}` belongs in {}", s.head.name, b.describe())
            } else {
                let names = block.heads().iter().map(|h| h.name);
                did_you_mean(&s.head.name, names, || {
                    let names: Vec<String> = block
                        .heads()
                        .iter()
                        .map(|h| format!("`{}`", h.name))
                        .collect();
                    format!("{} may contain {}", block.describe(), names.join(", "))
                })
            };
            self.diags.push(Diag::UnknownStatement {
                head: s.head.name.clone(),
                context: block.describe().to_string(),
                help,
                span: s.head.span,
            });
            return;
        };
        // `hill wall …`: a reserved word where the name goes parses as a property.
        let reserved_name = (head.named && s.name.is_none() && s.value.is_none())
            .then(|| s.clauses.first())
            .flatten()
            .filter(|c| {
                imp_grammar::ast::is_keyword(&c.name.name)
                    && head.props.iter().all(|p| p.name != c.name.name)
            });
        if let Some(c) = reserved_name {
            self.diags
                .push(Diag::Syntax(imp_grammar::SyntaxError::ReservedWord {
                    word: c.name.name.clone(),
                    span: c.name.span,
                }));
        } else if head.named && s.name.is_none() && use_name.is_none() {
            self.diags.push(Diag::MissingName {
                head: head.name.to_string(),
                example: example_name(head.name),
                span: s.head.span,
            });
        }
        let mut given = Given::new();
        match (&s.value, head.value) {
            (Some(v), Some(kind)) => {
                let val = self.value(v, kind, head.name);
                given.insert("", (v.span(), val));
            }
            (Some(v), None) => self.diags.push(Diag::ValueArity {
                what: format!("`{}` takes no value of its own", head.name),
                help: property_help(head),
                span: v.span(),
                label: "unexpected value".to_string(),
            }),
            (None, Some(kind)) if head.value_required && !allows_value_as_property(head) => {
                self.diags.push(Diag::MissingProperty {
                    head: head.name.to_string(),
                    missing: "a value".to_string(),
                    help: format!("write {} after `{}`", kind.phrase(self.space), head.name),
                    span: s.head.span,
                });
            }
            _ => {}
        }
        let clauses = if reserved_name.is_some() {
            &s.clauses[1..]
        } else {
            &s.clauses[..]
        };
        let more = self.clauses(head.name, head, clauses, s.head.span, s.value.as_ref());
        given.extend(more);
        self.validate(head, &given, s, block);
    }

    /// Checks the properties of a statement; returns what was given.
    fn clauses(
        &mut self,
        head_name: &str,
        head: &Head,
        clauses: &[ast::Clause],
        head_span: Span,
        value_before: Option<&Value>,
    ) -> Given {
        let mut given = Given::new();
        let mut previous_value: Option<&Value> = value_before;
        for c in clauses {
            let prev = previous_value;
            previous_value = c.value.as_ref();
            let Some(prop) = head.props.iter().find(|p| p.name == c.name.name) else {
                self.unknown_property(head_name, head, c, prev);
                continue;
            };
            if let Some((first, _)) = given.get(prop.name) {
                self.diags.push(Diag::RepeatedProperty {
                    name: prop.name.to_string(),
                    span: c.name.span,
                    first: *first,
                });
                continue;
            }
            let val = match (&c.value, prop.kind) {
                (Some(v), Kind::Flag) => {
                    self.diags.push(Diag::ValueArity {
                        what: format!("`{}` takes no value", prop.name),
                        help: format!("write `{}` alone", prop.name),
                        span: v.span(),
                        label: "unexpected value".to_string(),
                    });
                    None
                }
                (None, Kind::Flag) => None,
                (None, kind) => {
                    self.diags.push(Diag::ValueArity {
                        what: format!("`{}` needs a value", prop.name),
                        help: format!("write {} after `{}`", kind.phrase(self.space), prop.name),
                        span: c.name.span,
                        label: "no value".to_string(),
                    });
                    None
                }
                (Some(v), kind) => self.value(v, kind, prop.name),
            };
            given.insert(prop.name, (c.name.span, val));
        }
        for prop in head.props.iter().filter(|p| p.required) {
            if !given.contains_key(prop.name) {
                self.diags.push(Diag::MissingProperty {
                    head: head_name.to_string(),
                    missing: format!("`{}`", prop.name),
                    help: format!("add `{} …`: {}", prop.name, prop.kind.phrase(self.space)),
                    span: head_span,
                });
            }
        }
        given
    }

    fn unknown_property(
        &mut self,
        head_name: &str,
        head: &Head,
        c: &ast::Clause,
        prev: Option<&Value>,
    ) {
        // A unit written wrongly after a number (`100 Nm`) parses as a property.
        let after_number = prev.is_some_and(|v| {
            let end = v.span().end;
            matches!(
                v,
                Value::Expr(Expr {
                    kind: ExprKind::Number { unit: None, .. } | ExprKind::Vector { unit: None, .. },
                    ..
                })
            ) && self.source[end..c.name.span.start]
                .chars()
                .all(|ch| ch == ' ' || ch == '\t')
        });
        if after_number
            && (looks_like_unit(&c.name.name) || head.props.iter().all(|p| p.name != c.name.name))
            && c.value.is_none()
            && looks_like_unit(&c.name.name)
        {
            let help = match suggest_unit(&c.name.name) {
                Some(s) => format!("did you mean `{s}`? Units are joined with `*` and `/`, as in `N*m`"),
                None => "the units are m, g, s, N, J, W, Hz, Pa, rad, deg and % with SI prefixes (k, m, u, …), joined with `*`, `/` and `^`".to_string(),
            };
            self.diags.push(Diag::UnknownUnit {
                word: c.name.name.clone(),
                help,
                span: c.name.span,
            });
            return;
        }
        let names = head.props.iter().map(|p| p.name);
        let help = did_you_mean(&c.name.name, names, || {
            if head.props.is_empty() {
                format!("`{head_name}` has no properties")
            } else {
                property_help(head)
            }
        });
        self.diags.push(Diag::UnknownProperty {
            name: c.name.name.clone(),
            head: head_name.to_string(),
            help,
            span: c.name.span,
        });
    }

    /// Checks a value against the kind its slot needs.
    fn value(&mut self, v: &Value, kind: Kind, slot: &str) -> Option<Val> {
        match (kind, v) {
            (Kind::Str, Value::Str(_)) | (Kind::Bool, Value::Bool(..)) => None,
            (
                Kind::Reference,
                Value::Expr(Expr {
                    kind: ExprKind::Name(_),
                    ..
                }),
            ) => None,
            (Kind::Group(props), Value::Group(entries, span)) => {
                let pseudo = Head {
                    name: "",
                    named: false,
                    value: None,
                    value_required: false,
                    props,
                    doc: "",
                };
                self.clauses(slot, &pseudo, entries, *span, None);
                None
            }
            (Kind::Field(ctx, result), Value::Expr(e)) => {
                let val = self.eval(e, ctx);
                let want = match result {
                    FieldResult::Potential => Kind::Quantity(Dim::ENERGY),
                    FieldResult::Force => Kind::SpaceVector(Dim::FORCE),
                };
                self.expect_kind(&val, want, slot, e);
                Some(val)
            }
            (Kind::Str | Kind::Bool | Kind::Group(_) | Kind::Reference, _)
            | (_, Value::Str(_) | Value::Bool(..) | Value::Group(..)) => {
                let found = match v {
                    Value::Str(_) => "a string".to_string(),
                    Value::Bool(..) => "`on`/`off`".to_string(),
                    Value::Group(..) => "a group".to_string(),
                    Value::Expr(_) => "a number or expression".to_string(),
                };
                let help = match kind {
                    Kind::Str => format!("write it in quotes: `{slot} \"…\"`"),
                    Kind::Bool => format!("write `{slot} on` or `{slot} off`"),
                    Kind::Reference => format!("write the name alone: `{slot} ball`"),
                    Kind::Group(props) => {
                        let names: Vec<String> =
                            props.iter().map(|p| format!("{} …", p.name)).collect();
                        format!("write `{slot} ({})`", names.join(", "))
                    }
                    other => format!("write {}", other.phrase(self.space)),
                };
                self.diags.push(Diag::WrongKind {
                    slot: slot.to_string(),
                    expected: kind.phrase(self.space),
                    found,
                    help,
                    span: v.span(),
                });
                None
            }
            (kind, Value::Expr(e)) => {
                let val = self.eval(e, Context::Constant);
                self.expect_kind(&val, kind, slot, e);
                Some(val)
            }
        }
    }

    fn eval(&mut self, e: &Expr, context: Context) -> Val {
        let env = Env {
            names: &self.lets,
            context,
            space: self.space,
        };
        // A name defined later in the file gets a help that says so.
        let before = self.diags.len();
        let mut ev = Evaluator {
            source: self.source,
            diags: &mut self.diags,
            used: &mut self.used,
        };
        let v = ev.eval(e, &env);
        for d in &mut self.diags[before..] {
            if let Diag::UnknownName { name, help, .. } = d
                && let Some((_, span)) = self.let_order.iter().find(|(n, _)| n == name)
            {
                *help = format!(
                    "`{name}` is defined later, at line {}; a `let` is visible only after it",
                    line_of(self.source, span.start)
                );
            }
        }
        v
    }

    /// The span to blame for a value: a `def` parameter's argument when the
    /// expression is just that parameter.
    fn blame(&self, e: &Expr) -> Span {
        match &e.kind {
            ExprKind::Name(n) => self.params.get(n).copied().unwrap_or(e.span),
            _ => e.span,
        }
    }

    /// Checks the shape and dimension of an evaluated value.
    fn expect_kind(&mut self, v: &Val, kind: Kind, slot: &str, e: &Expr) {
        let Some(ty) = v.ty() else { return };
        let space = self.space;
        let wrong = |this: &mut Self| {
            this.diags.push(Diag::WrongKind {
                slot: slot.to_string(),
                expected: kind.phrase(space),
                found: ty.phrase(),
                help: format!("write {}", kind.phrase(space)),
                span: this.blame(e),
            });
        };
        match kind {
            Kind::Quantity(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                _ => wrong(self),
            },
            Kind::Ratio => match &ty {
                Ty::Scalar(found) if found.is_none() => {}
                Ty::Scalar(found) => self.dim_error(slot, Dim::NONE, *found, e),
                _ => wrong(self),
            },
            Kind::Index => match v {
                Val::Num(q) if q.dim.is_none() && q.value.fract() == 0.0 && q.value >= 1.0 => {
                    if let Some(n) = self.joints.as_ref().map(Vec::len)
                        && slot == "joint"
                        && q.value as usize > n
                    {
                        self.diags.push(Diag::OutOfRange {
                            what: format!("joint {} does not exist", q.value),
                            help: format!("the robot has {n} joint{}, numbered from 1", plural(n)),
                            span: self.blame(e),
                            label: format!("the robot has {n} joint{}", plural(n)),
                        });
                    }
                }
                _ => wrong(self),
            },
            Kind::Position | Kind::Direction | Kind::SpaceVector(_) => {
                let d = match kind {
                    Kind::Position => Dim::LENGTH,
                    Kind::Direction => Dim::NONE,
                    Kind::SpaceVector(d) => d,
                    _ => unreachable!(),
                };
                match &ty {
                    Ty::Vector(dims) => self.vector_dims(slot, dims, space, d, e),
                    _ => wrong(self),
                }
                if kind == Kind::Direction
                    && let Val::Vector(c) = v
                    && c.iter().all(|q| q.value == 0.0)
                {
                    self.diags.push(Diag::OutOfRange {
                        what: format!("`{slot}` is the zero vector"),
                        help: "a direction needs at least one non-zero component".to_string(),
                        span: self.blame(e),
                        label: "no direction".to_string(),
                    });
                }
            }
            Kind::Gain(d) | Kind::ScalarOrVector(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                Ty::Vector(dims) => self.vector_dims(slot, dims, space, d, e),
                Ty::Matrix(r, c, dims) if matches!(kind, Kind::Gain(_)) => {
                    if *r != space || *c != space {
                        self.diags.push(Diag::ShapeMismatch {
                            what: format!("`{slot}` needs a {space}×{space} matrix, found {r}×{c}"),
                            help: format!("the task space has {space} coordinates"),
                            span: self.blame(e),
                            label: format!("{r}×{c}"),
                        });
                    } else if let Some(found) = dims.iter().find(|x| **x != d) {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                _ => wrong(self),
            },
            Kind::JointPositions | Kind::JointVelocities => {
                let Ty::Vector(dims) = &ty else {
                    wrong(self);
                    return;
                };
                let velocity = kind == Kind::JointVelocities;
                match self.joints.clone() {
                    Some(joints) => {
                        if dims.len() != joints.len() {
                            self.count_error(
                                slot,
                                joints.len(),
                                dims.len(),
                                e,
                                "the robot has this many joints",
                            );
                            return;
                        }
                        for (i, (found, joint)) in dims.iter().zip(&joints).enumerate() {
                            let want = joint_dim(*joint, velocity);
                            if *found != want {
                                self.component_error(slot, i, want, *found, e);
                            }
                        }
                    }
                    None => {
                        for (i, found) in dims.iter().enumerate() {
                            let ok = [JointKind::Revolute, JointKind::Prismatic]
                                .iter()
                                .any(|j| joint_dim(*j, velocity) == *found);
                            if !ok {
                                self.component_error(
                                    slot,
                                    i,
                                    joint_dim(JointKind::Revolute, velocity),
                                    *found,
                                    e,
                                );
                            }
                        }
                    }
                }
            }
            Kind::JointGain(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                Ty::Vector(dims) => {
                    if let Some(n) = self.joints.as_ref().map(Vec::len)
                        && dims.len() != n
                    {
                        self.count_error(slot, n, dims.len(), e, "one value per joint");
                        return;
                    }
                    // Prismatic joints take the linear counterpart (N/m for N*m/rad).
                    for (i, found) in dims.iter().enumerate() {
                        let prismatic = self
                            .joints
                            .as_ref()
                            .and_then(|j| j.get(i))
                            .is_some_and(|j| *j == JointKind::Prismatic);
                        let want = if prismatic {
                            prismatic_counterpart(d)
                        } else {
                            d
                        };
                        if *found != want {
                            self.component_error(slot, i, want, *found, e);
                        }
                    }
                }
                _ => wrong(self),
            },
            Kind::Range(d) => match (&ty, v) {
                (Ty::Vector(dims), _) if dims.len() != 2 => {
                    self.count_error(slot, 2, dims.len(), e, "a range is `(min, max)`");
                }
                (Ty::Vector(dims), Val::Vector(c)) => {
                    if let Some(found) = dims.iter().find(|x| **x != d) {
                        self.dim_error(slot, d, *found, e);
                    } else if c[0].value >= c[1].value {
                        self.diags.push(Diag::OutOfRange {
                            what: format!(
                                "`{slot}` is empty: its minimum is not below its maximum"
                            ),
                            help: "write the range as `(min, max)` with min < max".to_string(),
                            span: self.blame(e),
                            label: "min ≥ max".to_string(),
                        });
                    }
                }
                _ => wrong(self),
            },
            Kind::Path => {
                if let Val::Path(p) = v {
                    let dims = match p {
                        PathVal::Line(a, b) => vec![a.len(), b.len()],
                        PathVal::Polyline(ps) => ps.iter().map(Vec::len).collect(),
                        PathVal::Circle { center, .. } => vec![center.len()],
                    };
                    if let Some(n) = dims.iter().find(|n| **n != space) {
                        self.count_error(
                            slot,
                            space,
                            *n,
                            e,
                            "path points are task-space positions",
                        );
                    }
                } else {
                    wrong(self);
                }
            }
            Kind::Str
            | Kind::Bool
            | Kind::Flag
            | Kind::Group(_)
            | Kind::Field(..)
            | Kind::Reference => {}
        }
    }

    fn vector_dims(&mut self, slot: &str, dims: &[Dim], space: usize, d: Dim, e: &Expr) {
        if dims.len() != space {
            self.count_error(
                slot,
                space,
                dims.len(),
                e,
                "the task space has this many coordinates",
            );
            return;
        }
        for (i, found) in dims.iter().enumerate() {
            if *found != d {
                self.component_error(slot, i, d, *found, e);
                if uniform(dims).is_some() {
                    break;
                }
            }
        }
    }

    fn count_error(&mut self, slot: &str, expected: usize, found: usize, e: &Expr, why: &str) {
        self.diags.push(Diag::ComponentCount {
            slot: slot.to_string(),
            expected,
            plural: plural(expected),
            found,
            help: format!("write {expected} component{}: {why}", plural(expected)),
            span: self.blame(e),
            found_plural: plural(found),
        });
    }

    /// A dimension error on component `i` of a vector, labelled at the
    /// component when it is written out.
    fn component_error(&mut self, slot: &str, i: usize, want: Dim, found: Dim, e: &Expr) {
        let target = match &e.kind {
            ExprKind::Vector { elems, unit: None } if elems.len() > i => &elems[i],
            _ => e,
        };
        self.dim_error(slot, want, found, target);
    }

    /// E0302 for a bare number where a quantity is needed, E0301 otherwise.
    fn dim_error(&mut self, slot: &str, want: Dim, found: Dim, e: &Expr) {
        let span = self.blame(e);
        let text = &self.source[span.start..span.end];
        let bare = found.is_none() && is_bare_literal(e);
        if bare && !want.is_none() {
            self.diags.push(Diag::MissingUnit {
                slot: slot.to_string(),
                expected: want.phrase(),
                suggestion: format!("{text} {}", want.unit_name()),
                span,
            });
            return;
        }
        let example = match &e.kind {
            ExprKind::Number { text, .. } => format!("`{text} {}`", want.unit_name()),
            _ => format!("a value in {}", want.unit_name()),
        };
        let help = if want.is_none() {
            format!("`{slot}` is a plain number; remove the unit")
        } else {
            format!(
                "`{slot}` is measured in {}; write {example}",
                want.unit_name()
            )
        };
        self.diags.push(Diag::DimensionMismatch {
            slot: slot.to_string(),
            expected: want.phrase(),
            found: found.phrase(),
            help,
            span,
        });
    }

    fn positive(&mut self, v: &Val, slot: &str, span: Span, why: &str) {
        let bad = match v {
            Val::Num(q) => q.value <= 0.0 || !q.value.is_finite(),
            Val::Vector(c) => c.iter().any(|q| q.value <= 0.0 || !q.value.is_finite()),
            _ => false,
        };
        if bad {
            self.diags.push(Diag::OutOfRange {
                what: format!("`{slot}` must be positive"),
                help: why.to_string(),
                span,
                label: "not positive".to_string(),
            });
        }
    }

    /// Rules between the properties of one statement.
    fn validate(&mut self, head: &Head, given: &Given, s: &ast::Statement, block: Block) {
        let has = |n: &str| given.contains_key(n);
        let span_of = |n: &str| given.get(n).map(|(s, _)| *s).unwrap_or(s.head.span);
        let head_span = s.head.span;
        // Sizes, masses and times are positive.
        for (name, (span, val)) in given {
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
                && matches!(head.name, "duration" | "dt" | "height"));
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
                self.one_of(
                    &["at", "path"],
                    given,
                    head_span,
                    "valley",
                    "a target",
                    "give `at POSITION`, or `path PATH` for a moving target",
                );
                if has("path") && !has("over") && !has("period") {
                    self.missing("valley", "`over` or `period`", "say how fast the target moves along the path: `over 2 s` (line, polyline) or `period 4 s` (circle)", span_of("path"));
                }
                for t in ["over", "period"] {
                    if has(t) && !has("path") {
                        self.missing("valley", "`path`", &format!("`{t}` is how long the target takes along a path; give the path with `path line(a, b)`"), span_of(t));
                    }
                }
                if !has("stiffness") && !has("tolerance") {
                    self.missing("valley", "a stiffness", "give `stiffness 200 N/m`, or let the compiler derive it from `tolerance (force 10 N, position 1 mm)` (eq. 32)", head_span);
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
                let forms: Vec<&str> = ["", "damping", "force"]
                    .into_iter()
                    .filter(|n| has(n))
                    .collect();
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
                    self.missing("damper", "a damping", "write `damper NAME 4 N*s/m`, `damping [[…]] N*s/m`, a nonlinear `force EXPR` of the velocity `v`, or an environment `admittance` with a rule (`power` or `manipulation`)", head_span);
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
                        help: "a damper is either linear (a damping value) or nonlinear (`force`)"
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
            "limit" if !has("speed") && !has("force") => {
                self.missing(
                    "limit",
                    "`speed` or `force`",
                    "write `limit speed 0.5 m/s` or `limit force 20 N`",
                    head_span,
                );
            }
            "invader" if has("path") && !has("over") && !has("period") => {
                self.missing("invader", "`over` or `period`", "say how fast it moves: `over 2 s` along a line or polyline, `period 4 s` around a circle", span_of("path"));
            }
            "mass" if block == Block::Endpoint => {
                if let Some((_, Some(Val::Vector(c)))) = given.get("")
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

    /// `admittance Y` needs its rule: `power` (Z = 1/Y, eq. 26) or
    /// `manipulation` with a `weight` p² (Z = p² Y, eq. 30).
    fn admittance_rule(&mut self, given: &Given, head_span: Span, span_of: &dyn Fn(&str) -> Span) {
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

    fn follows(&mut self, s: &ast::Statement) {
        let Some(c) = s.clauses.iter().find(|c| c.name.name == "follows") else {
            return;
        };
        if let Some(Value::Expr(Expr {
            kind: ExprKind::Name(name),
            span,
        })) = &c.value
            && !self.invaders.contains(name)
        {
            let help = did_you_mean(name, self.invaders.iter().map(String::as_str), || {
                "declare it in the world: `invader ball path circle((0.4 m, 0.3 m), 0.1 m) period 4 s`".to_string()
            });
            self.diags.push(Diag::UnknownReference {
                name: name.clone(),
                what: "invader",
                help,
                span: *span,
            });
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn one_of(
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
                span: given[**b].0,
                first: given[**a].0,
            }),
        }
    }

    fn missing(&mut self, head: &str, missing: &str, help: &str, span: Span) {
        self.diags.push(Diag::MissingProperty {
            head: head.to_string(),
            missing: missing.to_string(),
            help: help.to_string(),
            span,
        });
    }

    fn unused(&mut self, file: &ast::File) {
        let used = &self.used;
        for item in &file.items {
            match &item.kind {
                ItemKind::Let { name, .. } | ItemKind::Def { name, .. }
                    if !used.contains(name.name.as_str()) && !name.name.starts_with('_') =>
                {
                    self.diags.push(Diag::Unused {
                        name: name.name.clone(),
                        span: name.span,
                    });
                }
                _ => {}
            }
        }
    }
}

/// The valleys named directly in these statements.
fn valleys_of(stmts: &[Stmt]) -> Vec<String> {
    stmts
        .iter()
        .filter_map(|s| match s {
            Stmt::Statement(s) if s.head.name == "valley" => {
                s.name.as_ref().map(|n| n.name.clone())
            }
            Stmt::Use(u) => Some(u.name.name.clone()),
            _ => None,
        })
        .collect()
}

/// The prismatic counterpart of a revolute joint quantity: "per radian"
/// becomes "per metre" and a moment becomes a force, so N*m/rad → N/m,
/// N*m*s/rad → N*s/m and N*m → N.
fn prismatic_counterpart(d: Dim) -> Dim {
    let a = i32::from(d.angle);
    d.mul(Dim::ANGLE.powi(-a)).mul(Dim::LENGTH.powi(-(1 - a)))
}

fn joint_dim(joint: JointKind, velocity: bool) -> Dim {
    let base = match joint {
        JointKind::Revolute => Dim::ANGLE,
        JointKind::Prismatic => Dim::LENGTH,
    };
    if velocity { base.div(Dim::TIME) } else { base }
}

/// Whether an expression is written without any unit: `100`, `(1, 2)`, `-3`.
fn is_bare_literal(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit, .. } => unit.is_none(),
        ExprKind::Vector { elems, unit } => unit.is_none() && elems.iter().all(is_bare_literal),
        ExprKind::Matrix { rows, unit } => {
            unit.is_none() && rows.iter().flatten().all(is_bare_literal)
        }
        ExprKind::Unary { operand, .. } => is_bare_literal(operand),
        _ => false,
    }
}

/// The span of a property's value (or the statement's own value for `""`).
fn value_span(s: &ast::Statement, name: &str) -> Option<Span> {
    if name.is_empty() {
        return s.value.as_ref().map(Value::span);
    }
    s.clauses
        .iter()
        .find(|c| c.name.name == name)
        .and_then(|c| c.value.as_ref())
        .map(Value::span)
}

fn allows_value_as_property(head: &Head) -> bool {
    // `damper air damping 4 N*s/m` and `damper drag force …` need no value.
    head.name == "damper"
}

fn property_help(head: &Head) -> String {
    if head.props.is_empty() {
        return format!("`{}` is written `{} VALUE`", head.name, head.name);
    }
    let names: Vec<String> = head
        .props
        .iter()
        .map(|p: &Prop| format!("`{}`", p.name))
        .collect();
    format!("the properties of `{}` are {}", head.name, names.join(", "))
}

fn example_name(head: &str) -> &'static str {
    match head {
        "link" => "upper",
        "valley" => "target",
        "hill" => "obstacle",
        "damper" => "air",
        "spring" => "bowl",
        "field" => "swirl",
        "force" => "push",
        "posture" => "rest",
        "barrier" => "limits",
        "wall" => "floor",
        "invader" => "ball",
        "workpiece" => "part",
        _ => "name",
    }
}
