//! Parsing: runs the pest grammar and lowers its pairs at once into the owned AST.
//!
//! No pest type leaves this module; syntax errors are rewritten in user terms
//! by `syntax_error`.

use pest::Parser as _;
use pest::iterators::Pair;
use pest_derive::Parser;

use crate::ast::*;
use crate::error::{SyntaxError, syntax_error};

#[derive(Parser)]
#[grammar = "imp.pest"]
pub(crate) struct ImpParser;

/// Parses a whole file with the grammar of `imp.pest`. Syntax errors stop at
/// the first one.
pub fn parse(source: &str) -> Result<File, SyntaxError> {
    let mut pairs = ImpParser::parse(Rule::file, source).map_err(|e| syntax_error(source, e))?;
    let file = pairs.next().expect("the file rule always yields one pair");
    let items = file
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(lower_item)
        .collect();
    Ok(File { items })
}

/// Parses one expression (the whole input must be the expression).
pub fn parse_expr(source: &str) -> Result<Expr, SyntaxError> {
    // The grammar has no expression entry point with EOI, so wrap it in a let.
    let wrapped = format!("let __ = {source}");
    let file = parse(&wrapped).map_err(|mut e| {
        e.shift(-(("let __ = ").len() as isize));
        e
    })?;
    match file.items.into_iter().next().map(|i| i.kind) {
        Some(ItemKind::Let { value, .. }) => Ok(shift_expr(value, "let __ = ".len())),
        _ => unreachable!("a let was parsed"),
    }
}

fn shift_expr(expr: Expr, by: usize) -> Expr {
    // Only spans need shifting; rebuild by reparsing is wasteful, so walk.
    fn sh(span: Span, by: usize) -> Span {
        Span::new(span.start - by, span.end - by)
    }
    fn unit(u: Option<Unit>, by: usize) -> Option<Unit> {
        u.map(|u| Unit {
            span: sh(u.span, by),
            terms: u
                .terms
                .into_iter()
                .map(|t| UnitTerm {
                    span: sh(t.span, by),
                    ..t
                })
                .collect(),
        })
    }
    let kind = match expr.kind {
        ExprKind::Number {
            value,
            text,
            unit: u,
        } => ExprKind::Number {
            value,
            text,
            unit: unit(u, by),
        },
        ExprKind::Vector { elems, unit: u } => ExprKind::Vector {
            elems: elems.into_iter().map(|e| shift_expr(e, by)).collect(),
            unit: unit(u, by),
        },
        ExprKind::Paren { inner, unit: u } => ExprKind::Paren {
            inner: Box::new(shift_expr(*inner, by)),
            unit: unit(u, by),
        },
        ExprKind::Matrix { rows, unit: u } => ExprKind::Matrix {
            rows: rows
                .into_iter()
                .map(|r| r.into_iter().map(|e| shift_expr(e, by)).collect())
                .collect(),
            unit: unit(u, by),
        },
        ExprKind::Name(n) => ExprKind::Name(n),
        ExprKind::Call { func, args } => ExprKind::Call {
            func: Ident {
                name: func.name,
                span: sh(func.span, by),
            },
            args: args.into_iter().map(|e| shift_expr(e, by)).collect(),
        },
        ExprKind::Unary { op, operand } => ExprKind::Unary {
            op,
            operand: Box::new(shift_expr(*operand, by)),
        },
        ExprKind::Binary { op, lhs, rhs } => ExprKind::Binary {
            op,
            lhs: Box::new(shift_expr(*lhs, by)),
            rhs: Box::new(shift_expr(*rhs, by)),
        },
    };
    Expr {
        kind,
        span: sh(expr.span, by),
    }
}

/// The span of a pair, without the whitespace and comment that pest's
/// implicit skipping leaves at the end of a rule whose last part is optional
/// (`number ~ unit?` spans `100 // note` when the unit is absent).
fn span_of(pair: &Pair<'_, Rule>) -> Span {
    let s = pair.as_span();
    Span::new(s.start(), s.start() + trimmed_len(pair.as_str()))
}

fn trimmed_len(text: &str) -> usize {
    let mut t = text;
    loop {
        t = t.trim_end_matches([' ', '\t']);
        let line_start = t.rfind('\n').map_or(0, |n| n + 1);
        match comment_start(&t[line_start..]) {
            Some(at) => t = &t[..line_start + at],
            None => return t.len(),
        }
    }
}

/// Where a `//` comment starts in one line, outside string literals.
fn comment_start(line: &str) -> Option<usize> {
    let bytes = line.as_bytes();
    let mut in_string = false;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\\' if in_string => i += 1,
            b'"' => in_string = !in_string,
            b'/' if !in_string && bytes.get(i + 1) == Some(&b'/') => return Some(i),
            _ => {}
        }
        i += 1;
    }
    None
}

fn ident(pair: Pair<'_, Rule>) -> Ident {
    Ident {
        name: pair.as_str().to_string(),
        span: span_of(&pair),
    }
}

/// Whether a pair is a keyword token that carries no information of its own.
fn is_keyword_token(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::kw_robot
            | Rule::kw_planar
            | Rule::kw_spherical
            | Rule::kw_urdf
            | Rule::kw_endpoint
            | Rule::kw_world
            | Rule::kw_task
            | Rule::kw_let
            | Rule::kw_def
            | Rule::kw_phase
            | Rule::kw_for
            | Rule::kw_until
            | Rule::kw_use
            | Rule::kw_reached
            | Rule::kw_within
    )
}

fn inner(pair: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    pair.into_inner().filter(|p| !is_keyword_token(p.as_rule()))
}

fn lower_item(pair: Pair<'_, Rule>) -> Item {
    let span = span_of(&pair);
    let rule = pair.as_rule();
    let mut parts = inner(pair);
    let kind = match rule {
        Rule::robot => {
            let name = ident(parts.next().expect("robot name"));
            let robot = lower_robot(parts.next().expect("robot kind"));
            ItemKind::Robot { name, robot }
        }
        Rule::endpoint => ItemKind::Endpoint {
            body: lower_block(parts.next().expect("endpoint block")),
        },
        Rule::world => ItemKind::World {
            body: lower_block(parts.next().expect("world block")),
        },
        Rule::task => ItemKind::Task {
            name: ident(parts.next().expect("task name")),
            body: lower_block(parts.next().expect("task block")),
        },
        Rule::let_item => ItemKind::Let {
            name: ident(parts.next().expect("let name")),
            value: lower_expr(parts.next().expect("let value")),
        },
        Rule::def => {
            let name = ident(parts.next().expect("def name"));
            let mut params = Vec::new();
            let mut body = None;
            for part in parts {
                match part.as_rule() {
                    Rule::param => params.push(lower_param(part)),
                    Rule::block => body = Some(DefBody::Block(lower_block(part))),
                    Rule::def_stmt => body = Some(DefBody::Statement(lower_statement(part))),
                    other => unreachable!("unexpected {other:?} in def"),
                }
            }
            ItemKind::Def {
                name,
                params,
                body: body.expect("def body"),
            }
        }
        other => unreachable!("unexpected item {other:?}"),
    };
    Item { kind, span }
}

fn lower_robot(pair: Pair<'_, Rule>) -> Robot {
    let rule = pair.as_rule();
    let mut all = pair.into_inner();
    let keyword = span_of(&all.next().expect("robot kind keyword"));
    match rule {
        Rule::planar_robot => Robot::Planar {
            body: lower_block(all.next().expect("planar block")),
            keyword,
        },
        Rule::spherical_robot => Robot::Spherical {
            body: lower_block(all.next().expect("spherical block")),
            keyword,
        },
        Rule::urdf_robot => {
            let path = lower_string(all.next().expect("urdf path"));
            let mut rest: Vec<_> = all.collect();
            let body = match rest.last() {
                Some(p) if p.as_rule() == Rule::block => rest.pop().map(lower_block),
                _ => None,
            };
            let clauses = lower_clauses(rest.into_iter());
            Robot::Urdf {
                path,
                clauses,
                body,
                keyword,
            }
        }
        other => unreachable!("unexpected robot kind {other:?}"),
    }
}

fn lower_param(pair: Pair<'_, Rule>) -> Param {
    let span = span_of(&pair);
    let mut parts = pair.into_inner();
    let name = ident(parts.next().expect("param name"));
    let unit = parts.next().map(|p| match p.as_rule() {
        Rule::one => Unit::one(span_of(&p)),
        _ => lower_unit(p),
    });
    Param { name, unit, span }
}

fn lower_block(pair: Pair<'_, Rule>) -> Block {
    let span = span_of(&pair);
    let stmts = pair.into_inner().map(lower_stmt).collect();
    Block { stmts, span }
}

fn lower_stmt(pair: Pair<'_, Rule>) -> Stmt {
    match pair.as_rule() {
        Rule::named_stmt | Rule::plain_stmt => Stmt::Statement(lower_statement(pair)),
        Rule::phase => Stmt::Phase(lower_phase(pair)),
        Rule::use_stmt => Stmt::Use(lower_use(pair)),
        other => unreachable!("unexpected statement {other:?}"),
    }
}

/// Lowers `named_stmt`, `plain_stmt` and `def_stmt`, which share one shape.
fn lower_statement(pair: Pair<'_, Rule>) -> Statement {
    let span = span_of(&pair);
    let named = pair.as_rule() == Rule::named_stmt;
    let mut parts = pair.into_inner().peekable();
    let head = ident(parts.next().expect("statement head"));
    let name = if named {
        Some(ident(parts.next().expect("statement name")))
    } else {
        None
    };
    let value = parts
        .next_if(|p| p.as_rule() == Rule::value)
        .map(lower_value);
    let clauses = lower_clauses(parts);
    Statement {
        head,
        name,
        value,
        clauses,
        span,
    }
}

/// Lowers a run of `comma? clause` pairs.
fn lower_clauses<'a>(parts: impl Iterator<Item = Pair<'a, Rule>>) -> Vec<Clause> {
    let mut clauses = Vec::new();
    let mut comma = false;
    for part in parts {
        if part.as_rule() == Rule::comma {
            comma = true;
        } else {
            clauses.push(lower_clause(part, comma));
            comma = false;
        }
    }
    clauses
}

fn lower_clause(pair: Pair<'_, Rule>, comma: bool) -> Clause {
    let span = span_of(&pair);
    let mut parts = pair.into_inner();
    let name = ident(parts.next().expect("clause name"));
    let value = parts.next().map(lower_value);
    Clause {
        name,
        value,
        comma,
        span,
    }
}

fn lower_value(pair: Pair<'_, Rule>) -> Value {
    let inner = pair.into_inner().next().expect("value content");
    match inner.as_rule() {
        Rule::string => Value::Str(lower_string(inner)),
        Rule::boolean => Value::Bool(matches!(inner.as_str(), "on" | "true"), span_of(&inner)),
        Rule::group => {
            let span = span_of(&inner);
            let entries = inner.into_inner().map(|e| lower_clause(e, false)).collect();
            Value::Group(entries, span)
        }
        Rule::expr => Value::Expr(lower_expr(inner)),
        other => unreachable!("unexpected value {other:?}"),
    }
}

fn lower_string(pair: Pair<'_, Rule>) -> StringLit {
    let span = span_of(&pair);
    let raw = pair.into_inner().next().map(|p| p.as_str()).unwrap_or("");
    StringLit {
        value: unescape(raw),
        span,
    }
}

/// The value of a string literal's inside: `\n`, `\t`, `\"` and `\\` resolved.
pub(crate) fn unescape(raw: &str) -> String {
    let mut value = String::with_capacity(raw.len());
    let mut chars = raw.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => value.push('\n'),
                Some('t') => value.push('\t'),
                Some(other) => value.push(other),
                None => {}
            }
        } else {
            value.push(c);
        }
    }
    value
}

fn lower_phase(pair: Pair<'_, Rule>) -> Phase {
    let span = span_of(&pair);
    let mut name = None;
    let mut duration = None;
    let mut until = None;
    let mut body = None;
    for part in pair.into_inner() {
        match part.as_rule() {
            Rule::name => name = Some(ident(part)),
            Rule::expr => duration = Some(lower_expr(part)),
            Rule::condition => until = Some(lower_condition(part)),
            Rule::block => body = Some(lower_block(part)),
            _ => {}
        }
    }
    Phase {
        name: name.expect("phase name"),
        duration,
        until,
        body: body.expect("phase block"),
        span,
    }
}

fn lower_use(pair: Pair<'_, Rule>) -> Use {
    let span = span_of(&pair);
    let mut parts = inner(pair);
    let name = ident(parts.next().expect("use name"));
    let call = parts.next().expect("use call");
    let (def, args) = lower_call_parts(call);
    Use {
        name,
        def,
        args,
        span,
    }
}

fn lower_call_parts(pair: Pair<'_, Rule>) -> (Ident, Vec<Expr>) {
    let mut parts = pair.into_inner();
    let func = ident(parts.next().expect("call name"));
    let args = parts
        .next()
        .expect("call arguments")
        .into_inner()
        .map(lower_expr)
        .collect();
    (func, args)
}

fn lower_condition(pair: Pair<'_, Rule>) -> Condition {
    // `and` binds tighter than `or`; both are left-associative.
    let mut parts = pair.into_inner();
    let first = lower_cond_atom(parts.next().expect("condition"));
    let mut rest = Vec::new();
    while let Some(join) = parts.next() {
        let rhs = lower_cond_atom(parts.next().expect("condition after join"));
        rest.push((join.as_str() == "and", rhs));
    }
    join_conditions(first, rest)
}

/// Joins `first (and|or) c1 (and|or) c2 …` (`true` for `and`) into one tree:
/// `and` binds tighter than `or`; both are left-associative.
pub(crate) fn join_conditions(first: Condition, rest: Vec<(bool, Condition)>) -> Condition {
    let mut ors: Vec<Condition> = Vec::new();
    let mut current = first;
    for (and, rhs) in rest {
        if and {
            current = Condition::And(Box::new(current), Box::new(rhs));
        } else {
            ors.push(current);
            current = rhs;
        }
    }
    let mut result = None;
    for c in ors.into_iter().chain(std::iter::once(current)) {
        result = Some(match result {
            None => c,
            Some(acc) => Condition::Or(Box::new(acc), Box::new(c)),
        });
    }
    result.expect("at least one condition")
}

fn lower_cond_atom(pair: Pair<'_, Rule>) -> Condition {
    let span = span_of(&pair);
    match pair.as_rule() {
        Rule::reached => {
            let mut target = None;
            let mut within = None;
            for part in inner(pair) {
                match part.as_rule() {
                    Rule::name => target = Some(ident(part)),
                    Rule::expr => within = Some(lower_expr(part)),
                    _ => {}
                }
            }
            Condition::Reached {
                target,
                within: within.expect("reached distance"),
                span,
            }
        }
        Rule::compare => {
            let mut parts = pair.into_inner();
            let metric = ident(parts.next().expect("metric"));
            let op = match parts.next().expect("comparison").as_str() {
                ">" => CmpOp::Gt,
                ">=" => CmpOp::Ge,
                "<" => CmpOp::Lt,
                _ => CmpOp::Le,
            };
            let value = lower_expr(parts.next().expect("compared value"));
            Condition::Compare {
                metric,
                op,
                value,
                span,
            }
        }
        Rule::condition => {
            // A parenthesised condition: the pair spans the inside only, so
            // widen by the parentheses around it.
            let inner_span = span_of(&pair);
            let c = lower_condition(pair);
            Condition::Paren(
                Box::new(c),
                Span::new(inner_span.start.saturating_sub(1), inner_span.end + 1),
            )
        }
        other => unreachable!("unexpected condition {other:?}"),
    }
}

// ---------------------------------------------------------------- expressions

/// One operand with its prefix operators, as they appear in the flat `expr` rule.
pub(crate) struct Operand {
    pub(crate) prefixes: Vec<(UnaryOp, Span)>,
    pub(crate) expr: Expr,
}

/// Lowers the flat `prefix* primary (infix prefix* primary)*` sequence by
/// precedence climbing. `^` is right-associative, the rest left.
fn lower_expr(pair: Pair<'_, Rule>) -> Expr {
    let mut operands: Vec<Operand> = Vec::new();
    let mut ops: Vec<BinaryOp> = Vec::new();
    let mut prefixes = Vec::new();
    for part in pair.into_inner() {
        match part.as_rule() {
            Rule::neg => prefixes.push((UnaryOp::Neg, span_of(&part))),
            Rule::pos => prefixes.push((UnaryOp::Pos, span_of(&part))),
            Rule::add => ops.push(BinaryOp::Add),
            Rule::sub => ops.push(BinaryOp::Sub),
            Rule::mul => ops.push(BinaryOp::Mul),
            Rule::div => ops.push(BinaryOp::Div),
            Rule::pow => ops.push(BinaryOp::Pow),
            _ => operands.push(Operand {
                prefixes: std::mem::take(&mut prefixes),
                expr: lower_primary(part),
            }),
        }
    }
    climb(operands, ops)
}

/// Builds the tree of a flat operand/operator sequence (`ops` has one fewer
/// element than `operands`).
pub(crate) fn climb(operands: Vec<Operand>, ops: Vec<BinaryOp>) -> Expr {
    let mut climber = Climber {
        operands: operands.into_iter(),
        ops: ops.into_iter().peekable(),
    };
    climber.expr(0)
}

/// Precedence climbing over the operands and operators of one `expr` pair.
struct Climber<O: Iterator<Item = Operand>, P: Iterator<Item = BinaryOp>> {
    operands: O,
    ops: std::iter::Peekable<P>,
}

impl<O: Iterator<Item = Operand>, P: Iterator<Item = BinaryOp>> Climber<O, P> {
    /// An expression whose operators all bind at least as tightly as `min_precedence`.
    fn expr(&mut self, min_precedence: u8) -> Expr {
        let mut lhs = self.unary();
        while let Some(&op) = self.ops.peek() {
            if op.precedence() < min_precedence {
                break;
            }
            self.ops.next();
            // `^` is right-associative; the others are left-associative.
            let next_min = if op == BinaryOp::Pow {
                op.precedence()
            } else {
                op.precedence() + 1
            };
            let rhs = self.expr(next_min);
            lhs = binary(op, lhs, rhs);
        }
        lhs
    }

    /// One operand with its prefix operators. A prefix binds looser than `^`,
    /// so `-x^2` is `-(x^2)`: the `^` chain is absorbed before the prefix.
    fn unary(&mut self) -> Expr {
        let operand = self.operands.next().expect("an operator has an operand");
        let mut expr = operand.expr;
        if !operand.prefixes.is_empty() {
            while self.ops.peek() == Some(&BinaryOp::Pow) {
                self.ops.next();
                let rhs = self.expr(BinaryOp::Pow.precedence());
                expr = binary(BinaryOp::Pow, expr, rhs);
            }
        }
        for (op, span) in operand.prefixes.into_iter().rev() {
            let span = span.to(expr.span);
            expr = Expr {
                kind: ExprKind::Unary {
                    op,
                    operand: Box::new(expr),
                },
                span,
            };
        }
        expr
    }
}

fn binary(op: BinaryOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    Expr {
        kind: ExprKind::Binary {
            op,
            lhs: Box::new(lhs),
            rhs: Box::new(rhs),
        },
        span,
    }
}

fn lower_primary(pair: Pair<'_, Rule>) -> Expr {
    let span = span_of(&pair);
    let rule = pair.as_rule();
    let kind = match rule {
        Rule::quantity => {
            let mut parts = pair.into_inner();
            let number = parts.next().expect("number");
            let text = number.as_str().to_string();
            let value = text.parse::<f64>().unwrap_or(f64::NAN);
            let unit = parts.next().map(lower_unit);
            ExprKind::Number { value, text, unit }
        }
        Rule::paren => {
            let mut elems = Vec::new();
            let mut unit = None;
            let mut trailing = false;
            for part in pair.into_inner() {
                match part.as_rule() {
                    Rule::expr => elems.push(lower_expr(part)),
                    Rule::unit => unit = Some(lower_unit(part)),
                    Rule::trailing_comma => trailing = true,
                    _ => {}
                }
            }
            if elems.len() == 1 && !trailing {
                ExprKind::Paren {
                    inner: Box::new(elems.pop().expect("one element")),
                    unit,
                }
            } else {
                ExprKind::Vector { elems, unit }
            }
        }
        Rule::matrix => {
            let mut rows = Vec::new();
            let mut unit = None;
            for part in pair.into_inner() {
                match part.as_rule() {
                    Rule::row => rows.push(part.into_inner().map(lower_expr).collect()),
                    Rule::unit => unit = Some(lower_unit(part)),
                    _ => {}
                }
            }
            ExprKind::Matrix { rows, unit }
        }
        Rule::call => {
            let (func, args) = lower_call_parts(pair);
            ExprKind::Call { func, args }
        }
        Rule::ident => ExprKind::Name(pair.as_str().to_string()),
        other => unreachable!("unexpected primary {other:?}"),
    };
    Expr { kind, span }
}

fn lower_unit(pair: Pair<'_, Rule>) -> Unit {
    let span = span_of(&pair);
    let mut terms = Vec::new();
    let mut divide = false;
    for part in pair.into_inner() {
        match part.as_rule() {
            Rule::unit_op => divide = part.as_str() == "/",
            Rule::unit_term => {
                let term_span = span_of(&part);
                let mut prefix = None;
                let mut base = "";
                let mut power = 1i32;
                for piece in part.into_inner() {
                    match piece.as_rule() {
                        Rule::percent => base = "%",
                        Rule::unit_word => {
                            for w in piece.into_inner() {
                                match w.as_rule() {
                                    Rule::unit_prefix => {
                                        prefix = Some(unit_word(UNIT_PREFIXES, w.as_str()));
                                    }
                                    _ => base = unit_word(UNIT_BASES, w.as_str()),
                                }
                            }
                        }
                        Rule::unit_power => {
                            power = piece.as_str()[1..].parse().unwrap_or(i32::MAX);
                        }
                        _ => {}
                    }
                }
                terms.push(UnitTerm {
                    prefix,
                    base,
                    // Wrapping: `^-2147483648` after `/` must not overflow.
                    power: if divide { power.wrapping_neg() } else { power },
                    span: term_span,
                });
            }
            _ => {}
        }
    }
    Unit { terms, span }
}

#[cfg(test)]
mod tests {
    use super::trimmed_len;

    #[test]
    fn spans_exclude_trailing_space_and_comments() {
        assert_eq!(trimmed_len("100 //~ E0302"), 3);
        assert_eq!(trimmed_len("100 N  "), 5);
        assert_eq!(trimmed_len("(1,\n // c\n 2) // d"), 13);
        assert_eq!(trimmed_len("tip \"a//b\""), 10);
    }
}
