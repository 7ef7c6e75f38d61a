//! Names: duplicates, `use` of definitions (arity, recursion), unknown
//! properties and units, references to invaders, unused `let`s and `def`s, and
//! the evaluation of expressions with the help that a name is defined later.

use super::*;

impl<'a> Checker<'a> {
    /// Item-level structure: duplicate names, repeated single items, the
    /// robot's shape, invader names, and what a task needs to exist.
    pub(super) fn items_and_names(&mut self, file: &'a ast::File) {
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
                            && let Some(n) = &s.name
                        {
                            match s.head.name.as_str() {
                                "invader" => {
                                    self.invaders.insert(n.name.clone());
                                }
                                "workpiece" => {
                                    self.workpieces.insert(n.name.clone());
                                }
                                _ => {}
                            }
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

    /// `use NAME = DEF(ARGS)`: checks the arguments against the parameters,
    /// then the definition's body with the parameters bound.
    pub(super) fn use_def(&mut self, u: &ast::Use, block: Block) {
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
        // A chain of definitions, each using the next, nests the checker's
        // recursion as deep as the chain is long: bounded, with a code.
        if self.expanding.len() >= MAX_USE_NESTING {
            self.expansion_cut = true;
            self.diags.push(Diag::UseTooDeep {
                name: u.def.name.clone(),
                limit: MAX_USE_NESTING,
                chain: self.expanding.join(" → "),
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
        // Definitions that use others several times multiply: a few lines can
        // stand for millions of primitives. Every statement written out
        // counts against one budget per file.
        let statements = match body {
            DefBody::Statement(_) => 1,
            DefBody::Block(b) => b.stmts.len(),
        };
        let budget = MAX_EXPANDED_STATEMENTS.saturating_add(self.written);
        if self.expanded.saturating_add(statements) > budget {
            self.expansion_cut = true;
            if !self.budget_refused {
                self.budget_refused = true;
                self.diags.push(Diag::UsesExpandTooFar {
                    limit: MAX_EXPANDED_STATEMENTS,
                    written: self.written,
                    name: u.def.name.clone(),
                    span: u.def.span,
                });
            }
            return;
        }
        self.expanded += statements;
        // The arguments are evaluated before any parameter is bound, then the
        // parameters shadow the lets of the same name while the body is
        // checked (the lets are not copied per `use`).
        let mut args = Vec::with_capacity(params.len());
        for (param, arg) in params.iter().zip(&u.args) {
            let mut v = self.eval(arg, Context::Constant);
            if let (Some(unit), Some(ty)) = (&param.unit, v.ty()) {
                let (_, want) = crate::units::resolve_unit(unit);
                let dims = match &ty {
                    Ty::Scalar(d) => vec![*d],
                    Ty::Vector(ds) | Ty::Matrix(_, _, ds) => ds.clone(),
                    Ty::Path => vec![Dim::LENGTH],
                    // An orientation is a plain quaternion.
                    Ty::Rotation => vec![Dim::NONE],
                };
                if let Some(found) = dims.iter().find(|d| **d != want) {
                    let slot = format!("{}({})", u.def.name, param.name.name);
                    self.dim_error(&slot, want, *found, arg);
                    // Reported here; the body would only repeat it.
                    v = Val::Error;
                }
            }
            args.push(v);
        }
        let mut spans = HashMap::new();
        let mut shadowed = Vec::with_capacity(params.len());
        for ((param, arg), v) in params.iter().zip(&u.args).zip(args) {
            let name = &param.name.name;
            shadowed.push((name, self.lets.insert(name.clone(), v)));
            spans.insert(name.clone(), arg.span);
        }
        let saved_params = std::mem::replace(&mut self.params, spans);
        self.expanding.push(u.def.name.clone());
        match body {
            DefBody::Statement(s) => {
                if let Some(c) = self.statement(s, block, Some(&u.name)) {
                    self.task_statement(c, Some(&u.name.name));
                }
            }
            DefBody::Block(b) => {
                self.prefix.push(u.name.name.clone());
                self.block(b, block);
                self.prefix.pop();
            }
        }
        self.expanding.pop();
        // Restored in reverse, so a parameter written twice gives back the let.
        for (name, before) in shadowed.into_iter().rev() {
            match before {
                Some(v) => self.lets.insert(name.clone(), v),
                None => self.lets.remove(name),
            };
        }
        self.params = saved_params;
    }

    pub(super) fn unknown_property(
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

    pub(super) fn eval(&mut self, e: &Expr, context: Context) -> Val {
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
                    self.lines.line(span.start)
                );
            }
        }
        v
    }

    /// The span to blame for a value: a `def` parameter's argument when the
    /// expression is just that parameter.
    pub(super) fn blame(&self, e: &Expr) -> Span {
        match &e.kind {
            ExprKind::Name(n) => self.params.get(n).copied().unwrap_or(e.span),
            _ => e.span,
        }
    }

    pub(super) fn follows(&mut self, s: &ast::Statement) {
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

    pub(super) fn unused(&mut self, file: &ast::File) {
        let used = &self.used;
        // After a `use` was cut short, which definitions are used is unknown.
        let defs_known = !self.expansion_cut;
        for item in &file.items {
            let def = matches!(item.kind, ItemKind::Def { .. });
            match &item.kind {
                ItemKind::Let { name, .. } | ItemKind::Def { name, .. }
                    if !used.contains(name.name.as_str())
                        && !name.name.starts_with('_')
                        && (defs_known || !def) =>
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

/// How deep `use`s may nest through definitions (a `def` whose body uses
/// another, which uses another, …); deeper is refused with E0120.
pub const MAX_USE_NESTING: usize = 16;

/// How many statements the `use`s of a file may write out beyond the
/// statements written in it; more is refused with E0121.
pub const MAX_EXPANDED_STATEMENTS: usize = 100_000;

/// The statements written in a file (in blocks, phases and `def`s): counted
/// with an explicit stack, since phases may be written inside phases.
pub(super) fn statements_written(file: &ast::File) -> usize {
    let mut blocks: Vec<&ast::Block> = Vec::new();
    let mut count = 0usize;
    for item in &file.items {
        match &item.kind {
            ItemKind::Robot { robot, .. } => match robot {
                ast::Robot::Planar { body, .. } | ast::Robot::Spherical { body, .. } => {
                    blocks.push(body)
                }
                ast::Robot::Urdf { body, .. } => blocks.extend(body),
            },
            ItemKind::Endpoint { body }
            | ItemKind::World { body }
            | ItemKind::Task { body, .. } => blocks.push(body),
            ItemKind::Def { body, .. } => match body {
                DefBody::Block(b) => blocks.push(b),
                DefBody::Statement(_) => count += 1,
            },
            ItemKind::Let { .. } => {}
        }
    }
    while let Some(block) = blocks.pop() {
        count += block.stmts.len();
        for stmt in &block.stmts {
            if let Stmt::Phase(p) = stmt {
                blocks.push(&p.body);
            }
        }
    }
    count
}

/// The valleys named directly in these statements, in order.
pub(super) fn valleys_of(stmts: &[Stmt]) -> Vec<&str> {
    stmts
        .iter()
        .filter_map(|s| match s {
            Stmt::Statement(s) if s.head.name == "valley" => {
                s.name.as_ref().map(|n| n.name.as_str())
            }
            Stmt::Use(u) => Some(u.name.name.as_str()),
            _ => None,
        })
        .collect()
}

pub(super) fn example_name(head: &str) -> &'static str {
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
        "patch" => "ledge",
        "box" => "block",
        "invader" => "ball",
        "workpiece" => "part",
        "press" => "wipe",
        "torque" => "twist",
        _ => "name",
    }
}
