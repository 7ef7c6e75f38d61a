//! `imp fmt`: prints a parsed file in the canonical layout, keeping comments.
//!
//! The layout: four-space indentation, one statement per line, blocks opened
//! on the line of their header, binary operators spaced except `^`, units
//! written tight after their number, at most one blank line kept where the
//! source had any. Comments stay before the statement they preceded, or at the
//! end of the line they ended. Formatting is idempotent and the output parses
//! to the same AST (tests check both over every example).

use crate::ast::*;
use crate::comments::{Comment, comments};
use crate::{SyntaxError, parse};

/// Formats source text; a file that does not parse is returned as its error.
pub fn format_source(source: &str) -> Result<String, SyntaxError> {
    let file = parse(source)?;
    Ok(format_file(&file, source))
}

/// Formats a parsed file; `source` is the text it was parsed from (for comments
/// and blank lines).
pub fn format_file(file: &File, source: &str) -> String {
    let mut w = Writer {
        out: String::new(),
        indent: 0,
        comments: comments(source),
        next_comment: 0,
        source,
        last_end: 0,
    };
    for item in &file.items {
        w.leading(item.span.start);
        w.item(item);
        w.trailing(item.span.end);
    }
    w.leading(source.len());
    let mut out = w.out;
    while out.ends_with("\n\n") {
        out.pop();
    }
    if out.is_empty() {
        return out;
    }
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out
}

struct Writer<'a> {
    out: String,
    indent: usize,
    comments: Vec<Comment>,
    next_comment: usize,
    source: &'a str,
    /// End of the last source text accounted for (for blank-line detection).
    last_end: usize,
}

impl Writer<'_> {
    fn pad(&mut self) {
        for _ in 0..self.indent {
            self.out.push_str("    ");
        }
    }

    /// Whether the source between the last emitted text and `start` holds a blank line.
    fn blank_before(&self, start: usize) -> bool {
        if self.out.is_empty() || self.out.ends_with("{\n") {
            return false;
        }
        let gap = &self.source[self.last_end.min(start)..start];
        gap.matches('\n').count() >= 2
            && gap
                .split('\n')
                .skip(1)
                .take(gap.matches('\n').count() - 1)
                .any(|l| l.trim().is_empty())
    }

    /// Emits the comments that start before `start`, each on its own line.
    fn leading(&mut self, start: usize) {
        while let Some(c) = self.comments.get(self.next_comment) {
            if c.span.start >= start {
                break;
            }
            let c = c.clone();
            self.next_comment += 1;
            if self.blank_before(c.span.start) {
                self.out.push('\n');
            }
            self.pad();
            self.out.push_str(&c.text);
            self.out.push('\n');
            self.last_end = c.span.end;
        }
        if self.blank_before(start) {
            self.out.push('\n');
        }
        self.last_end = self.last_end.max(start);
    }

    /// After a line that ended at source offset `end`: appends the comments
    /// inside it or on the rest of its source line, the first at the line's end.
    fn trailing(&mut self, end: usize) {
        let line_end = self.source[end..]
            .find('\n')
            .map_or(self.source.len(), |n| end + n);
        let mut first = true;
        while let Some(c) = self.comments.get(self.next_comment) {
            if c.span.start >= line_end {
                break;
            }
            let c = c.clone();
            self.next_comment += 1;
            if first && self.out.ends_with('\n') {
                self.out.pop();
                self.out.push_str("  ");
            } else {
                self.pad();
            }
            self.out.push_str(&c.text);
            self.out.push('\n');
            first = false;
        }
        self.last_end = self
            .last_end
            .max(end)
            .max(if first { end } else { line_end });
    }

    fn item(&mut self, item: &Item) {
        self.pad();
        match &item.kind {
            ItemKind::Robot { name, robot } => {
                self.out.push_str("robot ");
                self.out.push_str(&name.name);
                self.out.push_str(" = ");
                match robot {
                    Robot::Planar { body, .. } => {
                        self.out.push_str("planar ");
                        self.block(body);
                    }
                    Robot::Spherical { body, .. } => {
                        self.out.push_str("spherical ");
                        self.block(body);
                    }
                    Robot::Urdf {
                        path,
                        clauses,
                        body,
                        ..
                    } => {
                        self.out.push_str("urdf ");
                        self.out.push_str(&string(&path.value));
                        self.clauses(clauses);
                        match body {
                            Some(body) => {
                                self.out.push(' ');
                                self.block(body);
                            }
                            None => self.out.push('\n'),
                        }
                    }
                }
            }
            ItemKind::Endpoint { body } => {
                self.out.push_str("endpoint ");
                self.block(body);
            }
            ItemKind::World { body } => {
                self.out.push_str("world ");
                self.block(body);
            }
            ItemKind::Task { name, body } => {
                self.out.push_str("task ");
                self.out.push_str(&name.name);
                self.out.push(' ');
                self.block(body);
            }
            ItemKind::Let { name, value } => {
                self.out.push_str("let ");
                self.out.push_str(&name.name);
                self.out.push_str(" = ");
                self.out.push_str(&expr(value));
                self.out.push('\n');
            }
            ItemKind::Def { name, params, body } => {
                self.out.push_str("def ");
                self.out.push_str(&name.name);
                self.out.push('(');
                let params: Vec<String> = params
                    .iter()
                    .map(|p| match &p.unit {
                        Some(u) => format!("{}: {u}", p.name.name),
                        None => p.name.name.clone(),
                    })
                    .collect();
                self.out.push_str(&params.join(", "));
                self.out.push_str(") = ");
                match body {
                    DefBody::Statement(s) => {
                        self.statement_text(s);
                        self.out.push('\n');
                    }
                    DefBody::Block(b) => self.block(b),
                }
            }
        }
    }

    /// Writes `{`, the statements, and `}` with a line break.
    fn block(&mut self, block: &Block) {
        if block.stmts.is_empty() && !self.has_comment_before(block.span.end) {
            self.out.push_str("{}\n");
            self.last_end = block.span.end;
            return;
        }
        self.out.push_str("{\n");
        self.last_end = block.span.start + 1;
        self.indent += 1;
        for stmt in &block.stmts {
            self.leading(stmt.span().start);
            self.stmt(stmt);
        }
        // Comments before the closing brace belong inside the block.
        let close = block.span.end.saturating_sub(1);
        while let Some(c) = self.comments.get(self.next_comment) {
            if c.span.start >= close {
                break;
            }
            self.leading(c.span.start + 1);
        }
        self.indent -= 1;
        self.pad();
        self.out.push_str("}\n");
        self.last_end = block.span.end;
    }

    fn has_comment_before(&self, offset: usize) -> bool {
        self.comments
            .get(self.next_comment)
            .is_some_and(|c| c.span.start < offset)
    }

    fn stmt(&mut self, stmt: &Stmt) {
        match stmt {
            Stmt::Statement(s) => {
                self.pad();
                self.statement_text(s);
                self.out.push('\n');
                self.trailing(s.span.end);
            }
            Stmt::Use(u) => {
                self.pad();
                let args: Vec<String> = u.args.iter().map(expr).collect();
                self.out.push_str(&format!(
                    "use {} = {}({})\n",
                    u.name.name,
                    u.def.name,
                    args.join(", ")
                ));
                self.trailing(u.span.end);
            }
            Stmt::Phase(p) => {
                self.pad();
                self.out.push_str("phase ");
                self.out.push_str(&p.name.name);
                if let Some(d) = &p.duration {
                    self.out.push_str(" for ");
                    self.out.push_str(&expr(d));
                }
                if let Some(c) = &p.until {
                    self.out.push_str(" until ");
                    self.out.push_str(&condition(c));
                }
                self.out.push(' ');
                self.block(&p.body);
            }
        }
    }

    fn statement_text(&mut self, s: &Statement) {
        self.out.push_str(&s.head.name);
        if let Some(name) = &s.name {
            self.out.push(' ');
            self.out.push_str(&name.name);
        }
        if let Some(v) = &s.value {
            self.out.push(' ');
            self.out.push_str(&value(v));
        }
        self.clauses(&s.clauses);
    }

    fn clauses(&mut self, clauses: &[Clause]) {
        for c in clauses {
            self.out.push_str(if c.comma { ", " } else { " " });
            self.out.push_str(&clause(c));
        }
    }
}

fn clause(c: &Clause) -> String {
    match &c.value {
        Some(v) => format!("{} {}", c.name.name, value(v)),
        None => c.name.name.clone(),
    }
}

fn value(v: &Value) -> String {
    match v {
        Value::Expr(e) => expr(e),
        Value::Str(s) => string(&s.value),
        Value::Bool(b, _) => if *b { "on" } else { "off" }.to_string(),
        Value::Group(entries, _) => {
            let entries: Vec<String> = entries.iter().map(clause).collect();
            format!("({})", entries.join(", "))
        }
    }
}

fn string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn with_unit(text: String, unit: &Option<Unit>) -> String {
    match unit {
        Some(u) => format!("{text} {u}"),
        None => text,
    }
}

/// An expression in canonical form.
pub fn expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Number { text, unit, .. } => with_unit(text.clone(), unit),
        ExprKind::Vector { elems, unit } => {
            let elems: Vec<String> = elems.iter().map(expr).collect();
            let inside = if elems.len() == 1 {
                format!("({},)", elems[0])
            } else {
                format!("({})", elems.join(", "))
            };
            with_unit(inside, unit)
        }
        ExprKind::Paren { inner, unit } => with_unit(format!("({})", expr(inner)), unit),
        ExprKind::Matrix { rows, unit } => {
            let rows: Vec<String> = rows
                .iter()
                .map(|r| {
                    let r: Vec<String> = r.iter().map(expr).collect();
                    format!("[{}]", r.join(", "))
                })
                .collect();
            with_unit(format!("[{}]", rows.join(", ")), unit)
        }
        ExprKind::Name(n) => n.clone(),
        ExprKind::Call { func, args } => {
            let args: Vec<String> = args.iter().map(expr).collect();
            format!("{}({})", func.name, args.join(", "))
        }
        ExprKind::Unary { op, operand } => {
            let sign = match op {
                UnaryOp::Neg => "-",
                UnaryOp::Pos => "+",
            };
            format!("{sign}{}", expr(operand))
        }
        ExprKind::Binary { op, lhs, rhs } => match op {
            // `2 m^2` would read as the unit m^2: a base with a unit keeps spaces.
            BinaryOp::Pow if ends_with_unit(lhs) => format!("{} ^ {}", expr(lhs), expr(rhs)),
            BinaryOp::Pow => format!("{}^{}", expr(lhs), expr(rhs)),
            _ => format!("{} {} {}", expr(lhs), op.as_str(), expr(rhs)),
        },
    }
}

fn ends_with_unit(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit, .. }
        | ExprKind::Vector { unit, .. }
        | ExprKind::Paren { unit, .. }
        | ExprKind::Matrix { unit, .. } => unit.is_some(),
        _ => false,
    }
}

/// A phase condition in canonical form.
pub fn condition(c: &Condition) -> String {
    match c {
        Condition::Reached { target, within, .. } => match target {
            Some(t) => format!("reached {} within {}", t.name, expr(within)),
            None => format!("reached within {}", expr(within)),
        },
        Condition::Compare {
            metric, op, value, ..
        } => format!("{} {} {}", metric.name, op.as_str(), expr(value)),
        Condition::And(a, b) => format!("{} and {}", condition(a), condition(b)),
        Condition::Or(a, b) => format!("{} or {}", condition(a), condition(b)),
        Condition::Paren(inner, _) => format!("({})", condition(inner)),
    }
}
