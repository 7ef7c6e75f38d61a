//! `imp fmt`: prints a parsed file in the canonical layout, keeping comments.
//!
//! The layout: four-space indentation, one statement per line, blocks opened
//! on the line of their header, binary operators spaced except `^`, units
//! written tight after their number, at most one blank line kept where the
//! source had any. Comments stay before the statement they preceded, at the
//! end of the line they ended (a closing brace's line too), or inside the
//! vector, matrix, call or group they were written in, which is then laid out
//! one element per line. Line endings are kept: a file whose first line ends
//! in CRLF is written with CRLF. Formatting is idempotent and the output parses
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
        close: source.len(),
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
    if uses_crlf(source) {
        out = out.replace('\n', "\r\n");
    }
    out
}

/// Whether the source's lines end in CRLF (judged by its first line break).
fn uses_crlf(source: &str) -> bool {
    source
        .find('\n')
        .is_some_and(|at| source[..at].ends_with('\r'))
}

struct Writer<'a> {
    out: String,
    indent: usize,
    comments: Vec<Comment>,
    next_comment: usize,
    source: &'a str,
    /// End of the last source text accounted for (for blank-line detection).
    last_end: usize,
    /// Where the innermost block being written closes: a comment after its
    /// `}` on the same line belongs to the brace, not to the last statement.
    close: usize,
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
            .map_or(self.source.len(), |n| end + n)
            .min(self.close.max(end));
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
                self.expr(value);
                self.out.push('\n');
            }
            ItemKind::Def { name, params, body } => {
                self.out.push_str("def ");
                self.out.push_str(&name.name);
                // The parameter list runs from the name to the `)` before `=`; a
                // comment inside it lays the list out one parameter per line.
                let body_start = match body {
                    DefBody::Statement(s) => s.span.start,
                    DefBody::Block(b) => b.span.start,
                };
                let close = self.source[..body_start].rfind(')').unwrap_or(body_start);
                let list = Span {
                    start: name.span.end,
                    end: close,
                };
                if self.has_comment_in(list) {
                    let items: Vec<Element<'_>> = params.iter().map(Element::Param).collect();
                    self.list("(", &items, false, list);
                } else {
                    let params: Vec<String> = params.iter().map(param).collect();
                    self.out.push('(');
                    self.out.push_str(&params.join(", "));
                }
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
            self.trailing(block.span.end);
            return;
        }
        self.out.push_str("{\n");
        self.last_end = block.span.start + 1;
        let outer_close = std::mem::replace(&mut self.close, block.span.end.saturating_sub(1));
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
        self.close = outer_close;
        self.pad();
        self.out.push_str("}\n");
        self.last_end = block.span.end;
        self.trailing(block.span.end);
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
                self.out
                    .push_str(&format!("use {} = {}", u.name.name, u.def.name));
                // The arguments run from the definition's name to the closing `)`.
                let list = Span {
                    start: u.def.span.end,
                    end: u.span.end.saturating_sub(1),
                };
                if self.has_comment_in(list) {
                    let items: Vec<Element<'_>> = u.args.iter().map(Element::Expr).collect();
                    self.list("(", &items, false, list);
                    self.out.push_str(")\n");
                } else {
                    let args: Vec<String> = u.args.iter().map(expr).collect();
                    self.out.push_str(&format!("({})\n", args.join(", ")));
                }
                self.trailing(u.span.end);
            }
            Stmt::Phase(p) => {
                self.pad();
                self.out.push_str("phase ");
                self.out.push_str(&p.name.name);
                // Durations and conditions go through `expr`, so a comment inside
                // one of their brackets stays there instead of moving into the body.
                let then = |out: &mut String, t: &Option<Outcome>| {
                    if let Some(t) = t {
                        out.push_str(" then ");
                        out.push_str(t.as_str());
                    }
                };
                if let Some(d) = &p.duration {
                    self.out.push_str(" for ");
                    self.expr(d);
                    then(&mut self.out, &p.duration_then);
                }
                if let Some(c) = &p.until {
                    self.out.push_str(" until ");
                    self.condition(c);
                    then(&mut self.out, &p.until_then);
                }
                if let Some(d) = &p.timeout {
                    self.out.push_str(" after ");
                    self.expr(d);
                    then(&mut self.out, &p.timeout_then);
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
            self.value(v);
        }
        self.clauses(&s.clauses);
    }

    fn clauses(&mut self, clauses: &[Clause]) {
        for c in clauses {
            self.out.push_str(if c.comma { ", " } else { " " });
            self.clause(c);
        }
    }

    fn clause(&mut self, c: &Clause) {
        self.out.push_str(&c.name.name);
        if let Some(v) = &c.value {
            self.out.push(' ');
            self.value(v);
        }
    }

    /// Whether a comment not yet written starts inside `span`.
    fn has_comment_in(&self, span: Span) -> bool {
        self.comments[self.next_comment..]
            .iter()
            .take_while(|c| c.span.start < span.end)
            .any(|c| c.span.start >= span.start)
    }

    fn value(&mut self, v: &Value) {
        match v {
            Value::Expr(e) => self.expr(e),
            Value::Group(entries, span) if self.has_comment_in(*span) => {
                let items: Vec<Element<'_>> = entries.iter().map(Element::Clause).collect();
                self.list("(", &items, false, *span);
                self.out.push(')');
            }
            other => self.out.push_str(&value(other)),
        }
    }

    /// Writes an expression: on one line, unless a comment was written inside
    /// one of its brackets, which is then laid out one element per line with
    /// each comment where it was (depth is bounded by the parser's limits).
    fn expr(&mut self, e: &Expr) {
        if !self.has_comment_in(e.span) {
            self.out.push_str(&expr(e));
            return;
        }
        match &e.kind {
            ExprKind::Vector { elems, unit } => {
                let items: Vec<Element<'_>> = elems.iter().map(Element::Expr).collect();
                self.list("(", &items, elems.len() == 1, e.span);
                self.out.push(')');
                self.unit(unit);
            }
            ExprKind::Paren { inner, unit } => {
                self.list("(", &[Element::Expr(inner)], false, e.span);
                self.out.push(')');
                self.unit(unit);
            }
            ExprKind::Matrix { rows, unit } => {
                let items: Vec<Element<'_>> = rows.iter().map(|r| Element::Row(r)).collect();
                self.list("[", &items, false, e.span);
                self.out.push(']');
                self.unit(unit);
            }
            ExprKind::Call { func, args } => {
                self.out.push_str(&func.name);
                let items: Vec<Element<'_>> = args.iter().map(Element::Expr).collect();
                self.list("(", &items, false, e.span);
                self.out.push(')');
            }
            ExprKind::Unary { op, operand } => {
                self.out.push_str(match op {
                    UnaryOp::Neg => "-",
                    UnaryOp::Pos => "+",
                });
                self.expr(operand);
            }
            ExprKind::Binary { op, lhs, rhs } => {
                self.expr(lhs);
                match op {
                    BinaryOp::Pow if ends_with_unit(lhs) => self.out.push_str(" ^ "),
                    BinaryOp::Pow => self.out.push('^'),
                    _ => {
                        self.out.push(' ');
                        self.out.push_str(op.as_str());
                        self.out.push(' ');
                    }
                }
                self.expr(rhs);
            }
            ExprKind::Number { .. } | ExprKind::Name(_) => self.out.push_str(&expr(e)),
        }
    }

    /// Writes a phase condition; its quantities go through [`Writer::expr`].
    fn condition(&mut self, c: &Condition) {
        match c {
            Condition::Reached {
                target,
                within,
                dwell,
                ..
            } => {
                self.out.push_str("reached ");
                if let Some(t) = target {
                    self.out.push_str(&t.name);
                    self.out.push(' ');
                }
                self.out.push_str("within ");
                self.expr(within);
                if let Some(d) = dwell {
                    self.out.push_str(" for ");
                    self.expr(d);
                }
            }
            Condition::Compare {
                metric,
                qualifier,
                op,
                value,
                ..
            } => {
                self.out.push_str(&metric.name);
                match qualifier {
                    Some(Qualifier::Along(d)) => {
                        self.out.push_str(" along ");
                        self.expr(d);
                    }
                    Some(Qualifier::To(name)) => {
                        self.out.push_str(" to ");
                        self.out.push_str(&name.name);
                    }
                    None => {}
                }
                self.out.push_str(&format!(" {} ", op.as_str()));
                self.expr(value);
            }
            Condition::And(a, b) | Condition::Or(a, b) => {
                self.condition(a);
                self.out.push_str(if matches!(c, Condition::And(..)) {
                    " and "
                } else {
                    " or "
                });
                self.condition(b);
            }
            Condition::Paren(inner, _) => {
                self.out.push('(');
                self.condition(inner);
                self.out.push(')');
            }
        }
    }

    fn unit(&mut self, unit: &Option<Unit>) {
        if let Some(u) = unit {
            self.out.push(' ');
            self.out.push_str(&u.to_string());
        }
    }

    /// Writes `open`, then one element per line one level deeper, each
    /// preceded by the comments written before it and followed by those on
    /// its own line, then the comments before the closer on lines of their
    /// own; the caller writes the closer. `trailing_comma` keeps the comma of
    /// a one-element vector.
    fn list(&mut self, open: &str, items: &[Element<'_>], trailing_comma: bool, span: Span) {
        self.out.push_str(open);
        self.out.push('\n');
        self.indent += 1;
        for (i, item) in items.iter().enumerate() {
            let item_span = item.span();
            self.own_line_comments(item_span.start);
            self.pad();
            match item {
                Element::Expr(e) => self.expr(e),
                Element::Clause(c) => self.clause(c),
                Element::Param(p) => self.out.push_str(&param(p)),
                Element::Row(row) => {
                    let inner: Vec<Element<'_>> = row.iter().map(Element::Expr).collect();
                    let row_span = row
                        .first()
                        .zip(row.last())
                        .map_or(item_span, |(a, b)| a.span.to(b.span));
                    if self.has_comment_in(row_span) {
                        self.list("[", &inner, false, row_span);
                        self.out.push(']');
                    } else {
                        let texts: Vec<String> = row.iter().map(expr).collect();
                        self.out.push_str(&format!("[{}]", texts.join(", ")));
                    }
                }
            }
            if i + 1 < items.len() || trailing_comma {
                self.out.push(',');
            }
            // Comments on the element's own source line stay at its end.
            let next = items.get(i + 1).map_or(span.end, |n| n.span().start);
            let line_end = self.source[item_span.end..]
                .find('\n')
                .map_or(self.source.len(), |n| item_span.end + n)
                .min(next);
            let mut first = true;
            while let Some(c) = self.comments.get(self.next_comment) {
                if c.span.start >= line_end {
                    break;
                }
                let text = c.text.clone();
                self.next_comment += 1;
                self.out.push_str(if first { "  " } else { " " });
                self.out.push_str(&text);
                first = false;
            }
            self.out.push('\n');
        }
        self.own_line_comments(span.end);
        self.indent -= 1;
        self.pad();
        self.last_end = span.end;
    }

    /// Writes the comments that start before `offset`, each on its own line.
    fn own_line_comments(&mut self, offset: usize) {
        while let Some(c) = self.comments.get(self.next_comment) {
            if c.span.start >= offset {
                break;
            }
            let text = c.text.clone();
            self.next_comment += 1;
            self.pad();
            self.out.push_str(&text);
            self.out.push('\n');
        }
    }
}

/// One element of a bracketed list being laid out over several lines.
enum Element<'a> {
    Expr(&'a Expr),
    Clause(&'a Clause),
    Param(&'a Param),
    Row(&'a [Expr]),
}

impl Element<'_> {
    fn span(&self) -> Span {
        match self {
            Element::Expr(e) => e.span,
            Element::Clause(c) => c.span,
            Element::Param(p) => p.span,
            Element::Row(row) => row
                .first()
                .zip(row.last())
                .map_or(Span::default(), |(a, b)| a.span.to(b.span)),
        }
    }
}

/// A `def` parameter: `p` or `r: m`.
fn param(p: &Param) -> String {
    match &p.unit {
        Some(u) => format!("{}: {u}", p.name.name),
        None => p.name.name.clone(),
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
        Condition::Reached {
            target,
            within,
            dwell,
            ..
        } => {
            let target = target
                .as_ref()
                .map_or(String::new(), |t| format!("{} ", t.name));
            let dwell = dwell
                .as_ref()
                .map_or(String::new(), |d| format!(" for {}", expr(d)));
            format!("reached {target}within {}{dwell}", expr(within))
        }
        Condition::Compare {
            metric,
            qualifier,
            op,
            value,
            ..
        } => {
            let qualifier = match qualifier {
                Some(Qualifier::Along(d)) => format!(" along {}", expr(d)),
                Some(Qualifier::To(name)) => format!(" to {}", name.name),
                None => String::new(),
            };
            format!("{}{qualifier} {} {}", metric.name, op.as_str(), expr(value))
        }
        Condition::And(a, b) => format!("{} and {}", condition(a), condition(b)),
        Condition::Or(a, b) => format!("{} or {}", condition(a), condition(b)),
        Condition::Paren(inner, _) => format!("({})", condition(inner)),
    }
}

#[cfg(test)]
mod tests {
    use super::format_source;

    /// Formats, and checks that formatting again changes nothing and that
    /// the result parses to the same tree (spans aside).
    fn fmt(source: &str) -> String {
        let once = format_source(source).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(format_source(&once).unwrap(), once, "not idempotent");
        let strip = |s: &str| {
            let debug = format!("{:?}", crate::parse(s).unwrap());
            let mut out = String::new();
            for (i, part) in debug.split("Span { start: ").enumerate() {
                out.push_str(if i == 0 {
                    part
                } else {
                    &part[part.find('}').unwrap() + 1..]
                });
            }
            out
        };
        assert_eq!(strip(source), strip(&once), "the tree changed");
        once
    }

    #[test]
    fn a_comment_inside_a_multi_line_vector_stays_inside_it() {
        let src = "task t {\n    valley v at (\n        0.5 m,  // x\n        // then y\n        0.3 m\n        // last\n    ) stiffness 100 N/m\n}\n";
        assert_eq!(fmt(src), src);
        let messy = "task t {\n  valley v at (0.5 m, // x\n   // then y\n  0.3 m\n  // last\n  )   stiffness 100 N/m\n}\n";
        assert_eq!(fmt(messy), src);
    }

    #[test]
    fn comments_inside_matrices_calls_groups_and_lets_stay_inside() {
        let src = "let m = [\n    [1, 0],  // first row\n    [0, 1]\n] N/m\nlet d = max(\n    1 m,  // a\n    2 m\n)\ntask t {\n    valley v at (0 m, 0 m) tolerance (\n        force 10 N,  // f\n        position 1 mm\n    )\n    valley w at (\n        1 m,  // one\n    )\n}\n";
        assert_eq!(fmt(src), src);
        let nested = "let a = (\n    [\n        [1, 0],\n        [0, 1]  // inner\n    ] N/m,\n    2 N/m\n)\n";
        assert_eq!(fmt(nested), nested);
    }

    #[test]
    fn a_comment_after_a_closing_brace_stays_there() {
        let src = "endpoint { mass 2 kg } // e\ntask t {\n    phase a for 1 s {\n    } // empty\n    phase b for 1 s { damper d 1 N*s/m } // one line\n    phase c for 1 s {\n        damper d 1 N*s/m // inside\n    } // end c\n} // end\n";
        let want = "endpoint {\n    mass 2 kg\n}  // e\ntask t {\n    phase a for 1 s {}  // empty\n    phase b for 1 s {\n        damper d 1 N*s/m\n    }  // one line\n    phase c for 1 s {\n        damper d 1 N*s/m  // inside\n    }  // end c\n}  // end\n";
        assert_eq!(fmt(src), want);
    }

    #[test]
    fn comments_inside_def_parameters_stay_inside() {
        let src = "def keepout(\n    p: m,  // the centre\n    // the reach\n    r: m\n    // no more\n) = hill sphere at p radius r height 1 J\ndef pair(p: m) = {\n    valley a at p stiffness 1 N/m\n}\n";
        assert_eq!(fmt(src), src);
        let messy = "def keepout(p: m, // the centre\n  // the reach\n r : m\n // no more\n ) = hill sphere at p radius r height 1 J\ndef pair( p : m ) = {\n valley a at p stiffness 1 N/m\n}\n";
        assert_eq!(fmt(messy), src);
        // A block body: the comment is not moved into the block.
        let block = "def pair(\n    p: m  // where\n) = {\n    valley a at p stiffness 1 N/m\n}\n";
        assert_eq!(fmt(block), block);
    }

    #[test]
    fn comments_inside_use_arguments_stay_inside() {
        let src = "task t {\n    use a = keepout(\n        (0.4 m, 0.2 m),  // where\n        // how far\n        80 mm\n    )\n    use b = keepout((0 m, 0 m), 1 mm)  // after\n    damper d 1 N*s/m\n}\n";
        assert_eq!(fmt(src), src);
        let messy = "task t {\n  use a = keepout((0.4 m, 0.2 m), // where\n  // how far\n  80 mm)\n  use b = keepout( (0 m,0 m) , 1 mm ) // after\n  damper d 1 N*s/m\n}\n";
        assert_eq!(fmt(messy), src);
    }

    #[test]
    fn comments_inside_phase_durations_and_conditions_stay_inside() {
        let src = "task t {\n    phase go for (\n        1 s  // settle\n    ) {\n        damper d 1 N*s/m\n    }\n    phase hold until reached within (\n        1 mm  // tight\n    ) or force > max(\n        5 N,  // pushing\n        6 N\n    ) {\n        damper d 1 N*s/m\n    }\n}\n";
        assert_eq!(fmt(src), src);
        let messy = "task t {\nphase go for (1 s // settle\n) {\ndamper d 1 N*s/m\n}\nphase hold until reached within (1 mm // tight\n) or force > max(5 N, // pushing\n6 N) {\ndamper d 1 N*s/m\n}\n}\n";
        assert_eq!(fmt(messy), src);
    }

    #[test]
    fn line_endings_are_kept() {
        let crlf = "let a = 1 m // one\r\n\r\nlet b = (\r\n    1 m, // x\r\n    2 m\r\n)\r\n";
        let out = fmt(crlf);
        assert_eq!(
            out,
            "let a = 1 m  // one\r\n\r\nlet b = (\r\n    1 m,  // x\r\n    2 m\r\n)\r\n"
        );
        assert_eq!(
            fmt("let a = 1 m\nlet b = 2 m\n"),
            "let a = 1 m\nlet b = 2 m\n"
        );
    }
}
