//! The checker: resolves names, checks every slot's dimension and every
//! statement's structure, and reports every error it finds in one run.

use std::collections::{HashMap, HashSet};
use std::ops::{Div, Mul};

use imp_grammar::ast::{self, Condition, DefBody, Expr, ExprKind, ItemKind, Span, Stmt, Value};
use imp_runtime::program;

use crate::diag::{Diag, did_you_mean, plural};
use crate::eval::{Context, Env, Evaluator, PathVal, Ty, Val, uniform};
use crate::report::SourceFile;
use crate::schema::{self, Block, FieldResult, Head, Kind, Prop};

mod given;
mod names;
mod orientation;
mod primitives;
mod resolve;
mod structure;
mod supervisor;
mod surface;
mod units;

use crate::tree::{CheckedFile, PhaseNode, PrimNode, TaskNode};
use crate::units::{Dim, looks_like_unit, suggest_unit};
use given::{Entry, Given, Got};
use names::{example_name, statements_written, valleys_of};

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
    check_tree(file, &SourceFile::new("", source)).1
}

/// Checks a parsed file and resolves it: the checked tree (complete when
/// there are no errors) and every diagnostic, in source order.
pub(crate) fn check_tree(file: &ast::File, source: &SourceFile) -> (CheckedFile, Vec<Diag>) {
    let mut checker = Checker {
        tree: CheckedFile::default(),
        prims: Vec::new(),
        task: None,
        prefix: Vec::new(),
        source: source.text(),
        lines: source,
        diags: Vec::new(),
        counted: std::cell::Cell::new((0, 0)),
        expanded: 0,
        written: statements_written(file),
        budget_refused: false,
        expansion_cut: false,
        used: HashSet::new(),
        lets: HashMap::new(),
        let_order: Vec::new(),
        defs: HashMap::new(),
        space: 3,
        joints: None,
        invaders: HashSet::new(),
        workpieces: HashSet::new(),
        payload: Vec::new(),
        params: HashMap::new(),
        expanding: Vec::new(),
    };
    checker.file(file);
    let mut diags = checker.diags;
    // One mistake reached twice (a `def` used twice) is reported once.
    let mut seen = HashSet::new();
    diags.retain(|d| seen.insert((d.to_string(), d.span())));
    diags.sort_by_key(|d| (d.span().start, d.span().end));
    (checker.tree, diags)
}

/// One statement as checked: its schema head and what it was given, and
/// whether checking it reported no error (else its node may be left out:
/// the error says why).
struct Checked<'s> {
    s: &'s ast::Statement,
    head: &'static Head,
    given: Given,
    /// The properties written (`""` for the head's value), before any is taken.
    written: Vec<&'static str>,
    clean: bool,
}

/// The valleys a phase's `reached` may name: its task's and its own. The
/// task's are a set, built once per task, so a task of many phases and many
/// valleys is not checked in time that grows with their product.
struct Valleys<'v> {
    task: &'v HashSet<&'v str>,
    /// The task's in source order, for a suggestion.
    task_order: &'v [&'v str],
    own: Vec<&'v str>,
    /// The hills of the task and the phase (`distance to NAME`).
    hills: Vec<&'v str>,
}

impl Valleys<'_> {
    fn contains(&self, name: &str) -> bool {
        self.task.contains(name) || self.own.contains(&name)
    }

    fn is_empty(&self) -> bool {
        self.task_order.is_empty() && self.own.is_empty()
    }

    fn in_order(&self) -> impl Iterator<Item = &str> {
        self.task_order.iter().chain(&self.own).copied()
    }
}

/// The joints of the declared robot, when the compiler knows them.
#[derive(Clone, Copy, Debug, PartialEq)]
enum JointKind {
    Revolute,
    Prismatic,
}

struct Checker<'a> {
    /// What the checker has resolved so far.
    tree: CheckedFile,
    /// The primitives of the task or phase being checked, in order.
    prims: Vec<PrimNode>,
    /// The task being checked (its limits and workspace).
    task: Option<TaskNode>,
    /// The names of the `use`s being expanded, outermost first: a primitive
    /// of a `def` block is named `use.inner`.
    prefix: Vec<String>,
    source: &'a str,
    /// The file's one line index (for the line a help names).
    lines: &'a SourceFile<'a>,
    diags: Vec<Diag>,
    /// How many of `diags` `errors` has counted, and how many of those are
    /// errors: diagnostics are only ever appended while checking, so each
    /// is looked at once (a count from the start per statement would make a
    /// file with a warning on every line quadratic).
    counted: std::cell::Cell<(usize, usize)>,
    /// Statements written out by `use`s so far, against the file's budget
    /// (E0121, reported once).
    expanded: usize,
    /// The statements written in the file.
    written: usize,
    budget_refused: bool,
    /// Some `use` was not expanded (E0120, E0121): which definitions are
    /// unused is then unknown, and not reported.
    expansion_cut: bool,
    used: HashSet<String>,
    lets: HashMap<String, Val>,
    /// Lets in source order, with their spans, for "defined later" and unused checks.
    let_order: Vec<(String, Span)>,
    defs: HashMap<String, &'a ast::Item>,
    /// Task-space coordinates: 2 for planar arms, 3 otherwise.
    space: usize,
    joints: Option<Vec<JointKind>>,
    invaders: HashSet<String>,
    /// The world's workpieces by name, and the phase's `grasp`s (true) and
    /// `release`s (false) so far, with their spans (issue 13 §5).
    workpieces: HashSet<String>,
    payload: Vec<(bool, String, Span)>,
    /// While checking a `def` body at a `use`: each parameter's argument span.
    params: HashMap<String, Span>,
    /// The definitions being expanded, outermost first (to refuse recursion).
    expanding: Vec<String>,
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
                ItemKind::Robot { robot, name } => self.robot(&name.name, robot, item.span),
                ItemKind::Endpoint { body } => {
                    let stmts = self.block(body, Block::Endpoint);
                    let node = self.endpoint(body, stmts);
                    self.tree.endpoint = self.tree.endpoint.take().or(node);
                }
                ItemKind::World { body } => {
                    let stmts = self.block(body, Block::World);
                    let node = self.world(body, stmts);
                    self.tree.world = self.tree.world.take().or(Some(node));
                }
                ItemKind::Def { .. } => {}
                ItemKind::Task { name, body } => self.task(&name.name, body),
            }
        }
        self.unused(file);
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

    fn robot(&mut self, name: &str, robot: &ast::Robot, span: Span) {
        let node = match robot {
            ast::Robot::Planar { body, keyword } => {
                let stmts = self.block(body, Block::Planar);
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
                self.planar(stmts)
            }
            ast::Robot::Spherical { body, keyword } => {
                let stmts = self.block(body, Block::Spherical);
                self.spherical(stmts, *keyword)
            }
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
                let errors = self.errors();
                let given = self.clauses("urdf", &pseudo, clauses, *keyword, None);
                let clean = self.errors() == errors;
                let stmts = match body {
                    Some(body) => self.block(body, Block::Urdf),
                    None => Vec::new(),
                };
                self.urdf(path, given, clean, *keyword, stmts)
            }
        };
        if self.tree.robot.is_none()
            && let Some(kind) = node
        {
            self.tree.robot = Some(crate::tree::RobotNode {
                name: name.to_string(),
                span,
                kind,
            });
        }
    }

    /// How many errors are reported so far.
    fn errors(&self) -> usize {
        let (seen, errors) = match self.counted.get() {
            (seen, errors) if seen <= self.diags.len() => (seen, errors),
            // Never while checking; counting again is always right.
            _ => (0, 0),
        };
        let errors = errors + self.diags[seen..].iter().filter(|d| d.is_error()).count();
        self.counted.set((self.diags.len(), errors));
        errors
    }

    fn task(&mut self, task: &str, body: &'a ast::Block) {
        self.task = Some(TaskNode {
            name: task.to_string(),
            body: body.span,
            primitives: Vec::new(),
            phases: Vec::new(),
            speed: Vec::new(),
            angular_speed: Vec::new(),
            force: Vec::new(),
            workspace: None,
            guards: Vec::new(),
        });
        let outer = std::mem::take(&mut self.prims);
        // Names of primitives, uses and phases are unique within a task.
        let mut names: HashMap<&'a str, Span> = HashMap::new();
        let mut check_name = |this: &mut Self, name: &'a ast::Ident| {
            if let Some(first) = names.get(name.name.as_str()) {
                this.diags.push(Diag::Duplicate {
                    name: name.name.clone(),
                    what: "primitives and phases in a task",
                    span: name.span,
                    first: *first,
                });
            } else {
                names.insert(&name.name, name.span);
            }
        };
        let task_valleys = valleys_of(&body.stmts);
        let task_valley_set: HashSet<&str> = task_valleys.iter().copied().collect();
        let phases: Vec<&ast::Phase> = body
            .stmts
            .iter()
            .filter_map(|s| match s {
                Stmt::Phase(p) => Some(&**p),
                _ => None,
            })
            .collect();
        for stmt in &body.stmts {
            match stmt {
                Stmt::Statement(s) => {
                    if let Some(n) = &s.name {
                        check_name(self, n);
                    }
                    if let Some(c) = self.statement(s, Block::Task, None) {
                        self.task_statement(c, None);
                    }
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
        let primitives = std::mem::take(&mut self.prims);
        let mut nodes = Vec::new();
        for (i, phase) in phases.iter().enumerate() {
            let valleys = Valleys {
                task: &task_valley_set,
                task_order: &task_valleys,
                own: valleys_of(&phase.body.stmts),
                hills: supervisor::hills_of(&body.stmts)
                    .chain(supervisor::hills_of(&phase.body.stmts))
                    .collect(),
            };
            nodes.push(self.phase(task, phase, &valleys, phases.get(i + 1).copied(), &phases));
        }
        self.prims = outer;
        if let Some(mut node) = self.task.take() {
            node.primitives = primitives;
            node.phases = nodes;
            self.tree.tasks.push(node);
        }
    }

    fn phase(
        &mut self,
        _task: &str,
        phase: &'a ast::Phase,
        valleys: &Valleys<'_>,
        next: Option<&ast::Phase>,
        all: &[&ast::Phase],
    ) -> PhaseNode {
        let mut duration = None;
        if let Some(d) = &phase.duration {
            let v = self.eval(d, Context::Constant);
            self.expect_kind(&v, Kind::Quantity(Dim::TIME), "for", d);
            self.positive(&v, "for", d.span, "a phase lasts a positive time");
            if let Val::Num(q) = v {
                duration = Some(q.value);
            }
        }
        let until = match &phase.until {
            Some(c) => self.condition(c, &phase.name.name, valleys),
            None => None,
        };
        // `after`, the outcomes and the reserved names (issue 13 §6).
        let outcomes = self.outcomes(phase, all, &mut duration);
        if phase.duration.is_none()
            && phase.timeout.is_none()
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
                Stmt::Statement(s) => {
                    if let Some(c) = self.statement(s, Block::Phase, None) {
                        self.task_statement(c, None);
                    }
                }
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
        // One grasp or release per phase: it happens as the phase begins.
        let mut payload = std::mem::take(&mut self.payload).into_iter();
        let first = payload.next();
        for (grasp, name, span) in payload {
            self.diags.push(Diag::PayloadSequence {
                what: format!("phase `{}`", phase.name.name),
                problem: format!(
                    "a second change of payload (`{} {name}`)",
                    if grasp { "grasp" } else { "release" }
                ),
                fix: "split the phase in two, one change each".to_string(),
                span,
            });
        }
        PhaseNode {
            payload: first,
            name: phase.name.name.clone(),
            name_span: phase.name.span,
            duration,
            until,
            outcomes,
            primitives: std::mem::take(&mut self.prims),
        }
    }

    /// Checks a block's statements. A task's or phase's (a `def` block used
    /// there) become nodes at once; the others are returned for their item
    /// to resolve.
    fn block<'s>(&mut self, block: &'s ast::Block, kind: Block) -> Vec<Checked<'s>> {
        let mut out = Vec::new();
        for stmt in &block.stmts {
            match stmt {
                Stmt::Statement(s) => {
                    if let Some(c) = self.statement(s, kind, None) {
                        if matches!(kind, Block::Task | Block::Phase) {
                            self.task_statement(c, None);
                        } else {
                            out.push(c);
                        }
                    }
                }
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
        out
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
    fn statement<'s>(
        &mut self,
        s: &'s ast::Statement,
        block: Block,
        use_name: Option<&ast::Ident>,
    ) -> Option<Checked<'s>> {
        let errors = self.errors();
        let Some(head) = block.find(&s.head.name) else {
            let elsewhere = schema::blocks_allowing(&s.head.name);
            let help = if block != Block::Phase && Block::Phase.find(&s.head.name).is_some() {
                // `grasp` and `release` (issue 13 §5) happen as a phase begins.
                format!(
                    "`{}` belongs in a phase: the payload changes as the phase begins",
                    s.head.name
                )
            } else if let Some(b) = elsewhere.first() {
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
            return None;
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
                let got = self.value(v, kind, head.name);
                given.insert(
                    "",
                    Entry {
                        span: v.span(),
                        value_span: v.span(),
                        got,
                    },
                );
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
        Some(Checked {
            s,
            head,
            written: given.names(),
            given,
            clean: self.errors() == errors,
        })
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
        // `rotational stiffness …` is one property.
        let clauses = orientation::rotational_clauses(clauses);
        for c in clauses.iter() {
            let prev = previous_value;
            previous_value = c.value.as_ref();
            let Some(prop) = head.props.iter().find(|p| p.name == c.name.name) else {
                self.unknown_property(head_name, head, c, prev);
                continue;
            };
            if let Some(first) = given.get(prop.name) {
                self.diags.push(Diag::RepeatedProperty {
                    name: prop.name.to_string(),
                    span: c.name.span,
                    first: first.span,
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
                    Got::Nothing
                }
                (None, Kind::Flag) => Got::Nothing,
                (None, kind) => {
                    self.diags.push(Diag::ValueArity {
                        what: format!("`{}` needs a value", prop.name),
                        help: format!("write {} after `{}`", kind.phrase(self.space), prop.name),
                        span: c.name.span,
                        label: "no value".to_string(),
                    });
                    Got::Nothing
                }
                (Some(v), kind) => self.value(v, kind, prop.name),
            };
            let value_span = c.value.as_ref().map_or(c.name.span, Value::span);
            given.insert(
                prop.name,
                Entry {
                    span: c.name.span,
                    value_span,
                    got: val,
                },
            );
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

/// A scalar's SI value.
fn scalar(v: &Val) -> Option<f64> {
    match v {
        Val::Num(q) => Some(q.value),
        _ => None,
    }
}
#[cfg(test)]
mod tests;
