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

/// How deep brackets and braces may nest: `(`, `[` and `{` together, counted
/// outside strings and comments. Checked by a scan before pest runs (whose
/// parser is recursive descent), so nesting never decides whether parsing
/// overflows the stack; deeper input is refused with E0105.
pub const MAX_NESTING: usize = 64;

/// How deep an expression tree (or a phase condition) may be: every operator,
/// sign, bracket and call counts one level. Sums, products, powers and signs
/// are repetitions in the grammar and are built with an explicit stack, so
/// the only recursion over user input left is in the walkers that later read
/// the tree (checker, evaluator, lowering, formatter), and this limit bounds
/// it. Deeper expressions are refused with E0106.
pub const MAX_EXPR_DEPTH: usize = 100;

type Lowered<T> = Result<T, SyntaxError>;

/// Parses a whole file with the grammar of `imp.pest`. Syntax errors stop at
/// the first one.
pub fn parse(source: &str) -> Result<File, SyntaxError> {
    PARSES.with(|n| n.set(n.get() + 1));
    check_nesting(source)?;
    let mut pairs = ImpParser::parse(Rule::file, source).map_err(|e| syntax_error(source, e))?;
    let file = pairs.next().expect("the file rule always yields one pair");
    let items = file
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(lower_item)
        .collect::<Lowered<_>>()?;
    Ok(File { items })
}

thread_local! {
    /// Files [`parse`] was given on this thread.
    static PARSES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// How many files [`parse`] has been given on this thread: the compiler's test
/// that a compile parses its file once reads it (one thread-local increment per
/// file costs nothing beside the parse).
pub fn parses_on_this_thread() -> usize {
    PARSES.with(std::cell::Cell::get)
}

/// Parses one expression (the whole input must be the expression).
pub fn parse_expr(source: &str) -> Result<Expr, SyntaxError> {
    check_nesting(source)?;
    let mut pairs =
        ImpParser::parse(Rule::expr_input, source).map_err(|e| syntax_error(source, e))?;
    let input = pairs
        .next()
        .expect("the expr_input rule always yields one pair");
    let expr = input
        .into_inner()
        .find(|p| p.as_rule() == Rule::expr)
        .expect("expr_input holds an expression");
    Ok(lower_expr(expr)?.expr)
}

/// Refuses brackets and braces nested deeper than [`MAX_NESTING`], pointing
/// at the first opener past the limit. Strings and comments are skipped as
/// the grammar skips them (a string ends at `"` or at a line break).
fn check_nesting(source: &str) -> Lowered<()> {
    let bytes = source.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                i += 1;
                while i < bytes.len() && !matches!(bytes[i], b'"' | b'\n' | b'\r') {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && !matches!(bytes[i], b'\n' | b'\r') {
                    i += 1;
                }
            }
            open @ (b'(' | b'[' | b'{') => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(SyntaxError::TooDeeplyNested {
                        open: open as char,
                        limit: MAX_NESTING,
                        span: Span::new(i, i + 1),
                    });
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

/// The span of a pair whose rule ends in a token (a word, a number, a closing
/// bracket) or is compound-atomic: exact, with nothing skipped after it.
/// Rules that end in an optional part get their spans from their parts.
fn span_of(pair: &Pair<'_, Rule>) -> Span {
    let s = pair.as_span();
    Span::new(s.start(), s.end())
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

fn lower_item(pair: Pair<'_, Rule>) -> Lowered<Item> {
    let rule = pair.as_rule();
    let start = pair.as_span().start();
    let mut parts = inner(pair);
    let (kind, end) = match rule {
        Rule::robot => {
            let name = ident(parts.next().expect("robot name"));
            let (robot, end) = lower_robot(parts.next().expect("robot kind"))?;
            (ItemKind::Robot { name, robot }, end)
        }
        Rule::endpoint => {
            let body = lower_block(parts.next().expect("endpoint block"))?;
            let end = body.span.end;
            (ItemKind::Endpoint { body }, end)
        }
        Rule::world => {
            let body = lower_block(parts.next().expect("world block"))?;
            let end = body.span.end;
            (ItemKind::World { body }, end)
        }
        Rule::task => {
            let name = ident(parts.next().expect("task name"));
            let body = lower_block(parts.next().expect("task block"))?;
            let end = body.span.end;
            (ItemKind::Task { name, body }, end)
        }
        Rule::let_item => {
            let name = ident(parts.next().expect("let name"));
            let value = lower_expr(parts.next().expect("let value"))?.expr;
            let end = value.span.end;
            (ItemKind::Let { name, value }, end)
        }
        Rule::def => {
            let name = ident(parts.next().expect("def name"));
            let mut params = Vec::new();
            let mut body = None;
            for part in parts {
                match part.as_rule() {
                    Rule::param => params.push(lower_param(part)),
                    Rule::block => body = Some(DefBody::Block(lower_block(part)?)),
                    Rule::def_stmt => body = Some(DefBody::Statement(lower_statement(part)?)),
                    other => unreachable!("unexpected {other:?} in def"),
                }
            }
            let body = body.expect("def body");
            let end = match &body {
                DefBody::Block(b) => b.span.end,
                DefBody::Statement(s) => s.span.end,
            };
            (ItemKind::Def { name, params, body }, end)
        }
        other => unreachable!("unexpected item {other:?}"),
    };
    Ok(Item {
        kind,
        span: Span::new(start, end),
    })
}

/// A robot's kind and description, and where it ends.
fn lower_robot(pair: Pair<'_, Rule>) -> Lowered<(Robot, usize)> {
    let rule = pair.as_rule();
    let mut all = pair.into_inner();
    let keyword = span_of(&all.next().expect("robot kind keyword"));
    Ok(match rule {
        Rule::planar_robot => {
            let body = lower_block(all.next().expect("planar block"))?;
            let end = body.span.end;
            (Robot::Planar { body, keyword }, end)
        }
        Rule::spherical_robot => {
            let body = lower_block(all.next().expect("spherical block"))?;
            let end = body.span.end;
            (Robot::Spherical { body, keyword }, end)
        }
        Rule::urdf_robot => {
            let path = lower_string(all.next().expect("urdf path"));
            let mut rest: Vec<_> = all.collect();
            let body = match rest.last() {
                Some(p) if p.as_rule() == Rule::block => rest.pop().map(lower_block).transpose()?,
                _ => None,
            };
            let clauses = lower_clauses(rest.into_iter())?;
            let end = match (&body, clauses.last()) {
                (Some(b), _) => b.span.end,
                (None, Some(c)) => c.span.end,
                (None, None) => path.span.end,
            };
            let robot = Robot::Urdf {
                path,
                clauses,
                body,
                keyword,
            };
            (robot, end)
        }
        other => unreachable!("unexpected robot kind {other:?}"),
    })
}

fn lower_param(pair: Pair<'_, Rule>) -> Param {
    let start = pair.as_span().start();
    let mut parts = pair.into_inner();
    let name = ident(parts.next().expect("param name"));
    let unit = parts.next().map(|p| match p.as_rule() {
        Rule::one => Unit::one(span_of(&p)),
        _ => lower_unit(p),
    });
    let end = unit.as_ref().map_or(name.span.end, |u| u.span.end);
    Param {
        name,
        unit,
        span: Span::new(start, end),
    }
}

fn lower_block(pair: Pair<'_, Rule>) -> Lowered<Block> {
    let span = span_of(&pair);
    let stmts = pair.into_inner().map(lower_stmt).collect::<Lowered<_>>()?;
    Ok(Block { stmts, span })
}

fn lower_stmt(pair: Pair<'_, Rule>) -> Lowered<Stmt> {
    Ok(match pair.as_rule() {
        Rule::named_stmt | Rule::plain_stmt => Stmt::Statement(lower_statement(pair)?),
        Rule::phase => Stmt::Phase(Box::new(lower_phase(pair)?)),
        Rule::use_stmt => Stmt::Use(lower_use(pair)?),
        other => unreachable!("unexpected statement {other:?}"),
    })
}

/// Lowers `named_stmt`, `plain_stmt` and `def_stmt`, which share one shape.
fn lower_statement(pair: Pair<'_, Rule>) -> Lowered<Statement> {
    let start = pair.as_span().start();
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
        .map(lower_value)
        .transpose()?;
    let clauses = lower_clauses(parts)?;
    // The statement ends where its last part ends (pest's span would include
    // the spaces and comment skipped before the properties it did not find).
    let end = clauses
        .last()
        .map(|c| c.span.end)
        .or(value.as_ref().map(|v| v.span().end))
        .or(name.as_ref().map(|n| n.span.end))
        .unwrap_or(head.span.end);
    Ok(Statement {
        head,
        name,
        value,
        clauses,
        span: Span::new(start, end),
    })
}

/// Lowers a run of `comma? clause` pairs.
fn lower_clauses<'a>(parts: impl Iterator<Item = Pair<'a, Rule>>) -> Lowered<Vec<Clause>> {
    let mut clauses = Vec::new();
    let mut comma = false;
    for part in parts {
        if part.as_rule() == Rule::comma {
            comma = true;
        } else {
            clauses.push(lower_clause(part, comma)?);
            comma = false;
        }
    }
    Ok(clauses)
}

fn lower_clause(pair: Pair<'_, Rule>, comma: bool) -> Lowered<Clause> {
    let mut parts = pair.into_inner();
    let name = ident(parts.next().expect("clause name"));
    let value = parts.next().map(lower_value).transpose()?;
    let end = value.as_ref().map_or(name.span.end, |v| v.span().end);
    let span = Span::new(name.span.start, end);
    Ok(Clause {
        name,
        value,
        comma,
        span,
    })
}

fn lower_value(pair: Pair<'_, Rule>) -> Lowered<Value> {
    let inner = pair.into_inner().next().expect("value content");
    Ok(match inner.as_rule() {
        Rule::string => Value::Str(lower_string(inner)),
        Rule::boolean => Value::Bool(matches!(inner.as_str(), "on" | "true"), span_of(&inner)),
        Rule::group => {
            let span = span_of(&inner);
            let entries = inner
                .into_inner()
                .map(|e| lower_clause(e, false))
                .collect::<Lowered<_>>()?;
            Value::Group(entries, span)
        }
        Rule::expr => Value::Expr(lower_expr(inner)?.expr),
        other => unreachable!("unexpected value {other:?}"),
    })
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

fn lower_phase(pair: Pair<'_, Rule>) -> Lowered<Phase> {
    let span = span_of(&pair);
    let mut name = None;
    let (mut duration, mut duration_then) = (None, None);
    let (mut until, mut until_then) = (None, None);
    let (mut timeout, mut timeout_then) = (None, None);
    let mut body = None;
    for part in pair.into_inner() {
        match part.as_rule() {
            Rule::name => name = Some(ident(part)),
            Rule::phase_for | Rule::phase_after | Rule::phase_until => {
                let rule = part.as_rule();
                let mut then = None;
                for clause in part.into_inner() {
                    match clause.as_rule() {
                        Rule::expr if rule == Rule::phase_for => {
                            duration = Some(lower_expr(clause)?.expr);
                        }
                        Rule::expr => timeout = Some(lower_expr(clause)?.expr),
                        Rule::condition => until = Some(lower_condition(clause)?),
                        Rule::outcome => then = Some(lower_outcome(clause)),
                        _ => {}
                    }
                }
                match rule {
                    Rule::phase_for => duration_then = then,
                    Rule::phase_until => until_then = then,
                    _ => timeout_then = then,
                }
            }
            Rule::block => body = Some(lower_block(part)?),
            _ => {}
        }
    }
    Ok(Phase {
        name: name.expect("phase name"),
        duration,
        duration_then,
        until,
        until_then,
        timeout,
        timeout_then,
        body: body.expect("phase block"),
        span,
    })
}

/// `then NAME`, `then done`, `then fail`.
fn lower_outcome(pair: Pair<'_, Rule>) -> Outcome {
    let target = inner(pair).last().expect("outcome target");
    match (target.as_rule(), target.as_str()) {
        (Rule::outcome_end, "fail") => Outcome::Fail(span_of(&target)),
        (Rule::outcome_end, _) => Outcome::Done(span_of(&target)),
        _ => Outcome::Phase(ident(target)),
    }
}

fn lower_use(pair: Pair<'_, Rule>) -> Lowered<Use> {
    let span = span_of(&pair);
    let mut parts = inner(pair);
    let name = ident(parts.next().expect("use name"));
    let call = parts.next().expect("use call");
    let (def, args, _) = lower_call_parts(call)?;
    Ok(Use {
        name,
        def,
        args,
        span,
    })
}

/// A call's name, its arguments and the depth of the deepest argument.
fn lower_call_parts(pair: Pair<'_, Rule>) -> Lowered<(Ident, Vec<Expr>, usize)> {
    let mut parts = pair.into_inner();
    let func = ident(parts.next().expect("call name"));
    let mut args = Vec::new();
    let mut depth = 0;
    for arg in parts.next().expect("call arguments").into_inner() {
        let node = lower_expr(arg)?;
        depth = depth.max(node.depth);
        args.push(node.expr);
    }
    Ok((func, args, depth))
}

fn lower_condition(pair: Pair<'_, Rule>) -> Lowered<Condition> {
    let mut parts = pair.into_inner();
    let first = lower_cond_atom(parts.next().expect("condition"))?;
    let mut rest = Vec::new();
    while let Some(join) = parts.next() {
        let rhs = lower_cond_atom(parts.next().expect("condition after join"))?;
        // A chain of `and`/`or` becomes a tree about as deep as it is long.
        if rest.len() + 2 > MAX_EXPR_DEPTH {
            return Err(SyntaxError::ExpressionTooDeep {
                limit: MAX_EXPR_DEPTH,
                span: rhs.span(),
            });
        }
        rest.push((join.as_str() == "and", rhs));
    }
    Ok(join_conditions(first, rest))
}

/// Joins `first (and|or) c1 (and|or) c2 …` (`true` for `and`) into one tree:
/// `and` binds tighter than `or`; both are left-associative.
fn join_conditions(first: Condition, rest: Vec<(bool, Condition)>) -> Condition {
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

fn lower_cond_atom(pair: Pair<'_, Rule>) -> Lowered<Condition> {
    let start = pair.as_span().start();
    Ok(match pair.as_rule() {
        Rule::reached => {
            let mut target = None;
            let mut within = None;
            let mut dwell = None;
            for part in inner(pair) {
                match part.as_rule() {
                    Rule::name => target = Some(ident(part)),
                    Rule::expr if within.is_none() => within = Some(lower_expr(part)?.expr),
                    Rule::expr => dwell = Some(lower_expr(part)?.expr),
                    _ => {}
                }
            }
            let within: Expr = within.expect("reached distance");
            let end = dwell
                .as_ref()
                .map_or(within.span.end, |d: &Expr| d.span.end);
            let span = Span::new(start, end);
            Condition::Reached {
                target,
                within,
                dwell,
                span,
            }
        }
        Rule::compare => {
            let mut parts = pair.into_inner();
            let metric = ident(parts.next().expect("metric"));
            let mut next = parts.next().expect("comparison");
            let qualifier = match next.as_rule() {
                Rule::kw_along => {
                    let direction = lower_expr(parts.next().expect("direction"))?.expr;
                    next = parts.next().expect("comparison");
                    Some(Qualifier::Along(direction))
                }
                Rule::kw_to => {
                    let name = ident(parts.next().expect("name"));
                    next = parts.next().expect("comparison");
                    Some(Qualifier::To(name))
                }
                _ => None,
            };
            let op = match next.as_str() {
                ">" => CmpOp::Gt,
                ">=" => CmpOp::Ge,
                "<" => CmpOp::Lt,
                _ => CmpOp::Le,
            };
            let value = lower_expr(parts.next().expect("compared value"))?.expr;
            let span = Span::new(start, value.span.end);
            Condition::Compare {
                metric,
                qualifier,
                op,
                value,
                span,
            }
        }
        Rule::cond_paren => {
            let span = span_of(&pair);
            let inside = pair.into_inner().next().expect("parenthesised condition");
            Condition::Paren(Box::new(lower_condition(inside)?), span)
        }
        other => unreachable!("unexpected condition {other:?}"),
    })
}

// ---------------------------------------------------------------- expressions

/// An expression with the depth of its tree (a leaf is 1).
struct Node {
    expr: Expr,
    depth: usize,
}

impl Node {
    /// A node over children whose deepest is `child_depth` deep, refused when
    /// the tree would pass [`MAX_EXPR_DEPTH`]; the error points at `at`.
    fn new(kind: ExprKind, span: Span, child_depth: usize, at: Span) -> Lowered<Node> {
        let depth = child_depth + 1;
        if depth > MAX_EXPR_DEPTH {
            return Err(SyntaxError::ExpressionTooDeep {
                limit: MAX_EXPR_DEPTH,
                span: at,
            });
        }
        Ok(Node {
            expr: Expr { kind, span },
            depth,
        })
    }
}

/// An operator waiting on the stack of [`lower_expr`].
#[derive(Clone, Copy)]
enum Pending {
    Prefix(UnaryOp, Span),
    Infix(BinaryOp, Span),
}

impl Pending {
    fn precedence(self) -> u8 {
        match self {
            Pending::Prefix(..) => UNARY_PRECEDENCE,
            Pending::Infix(op, _) => op.precedence(),
        }
    }
}

/// Lowers the flat `prefix* primary (infix prefix* primary)*` sequence into a
/// tree by operator precedence, with explicit stacks (shunting-yard), so that
/// a chain of any length never recurses. `^` is right-associative, the other
/// binary operators left-associative; a sign binds looser than `^` and
/// tighter than `*`, so `-x^2` is `-(x^2)` and `-x*y` is `(-x)*y`.
fn lower_expr(pair: Pair<'_, Rule>) -> Lowered<Node> {
    let mut parts = pair.into_inner();
    let first = parts.next().expect("an expression has an operand");
    let Some(second) = parts.next() else {
        // Most values are one operand: no stacks to build.
        return lower_primary(first);
    };
    let mut operands: Vec<Node> = Vec::new();
    let mut pending: Vec<Pending> = Vec::new();
    for part in [first, second].into_iter().chain(parts) {
        let at = span_of(&part);
        let op = match part.as_rule() {
            Rule::prefix => {
                let sign = if part.as_str() == "-" {
                    UnaryOp::Neg
                } else {
                    UnaryOp::Pos
                };
                push_pending(&mut pending, Pending::Prefix(sign, at))?;
                continue;
            }
            Rule::infix => match part.as_str() {
                "+" => BinaryOp::Add,
                "-" => BinaryOp::Sub,
                "*" => BinaryOp::Mul,
                "/" => BinaryOp::Div,
                _ => BinaryOp::Pow,
            },
            _ => {
                operands.push(lower_primary(part)?);
                continue;
            }
        };
        // Apply what binds at least as tightly as `op` (strictly more for `^`).
        while let Some(&top) = pending.last() {
            let before = top.precedence() > op.precedence()
                || (top.precedence() == op.precedence() && op != BinaryOp::Pow);
            if !before {
                break;
            }
            pending.pop();
            reduce(top, &mut operands)?;
        }
        push_pending(&mut pending, Pending::Infix(op, at))?;
    }
    while let Some(top) = pending.pop() {
        reduce(top, &mut operands)?;
    }
    Ok(operands.pop().expect("an expression has an operand"))
}

/// Pushes an operator that waits for its right operand. Each waiting operator
/// takes the result of those above it as (part of) its right operand, so the
/// finished tree is at least as deep as this stack is high: refusing here
/// points at the operator in the source (not at the end of a long chain) and
/// keeps the stack itself bounded.
fn push_pending(pending: &mut Vec<Pending>, op: Pending) -> Lowered<()> {
    if pending.len() >= MAX_EXPR_DEPTH {
        let (Pending::Prefix(_, span) | Pending::Infix(_, span)) = op;
        return Err(SyntaxError::ExpressionTooDeep {
            limit: MAX_EXPR_DEPTH,
            span,
        });
    }
    pending.push(op);
    Ok(())
}

/// Applies one operator to the operands on top of the stack.
fn reduce(op: Pending, operands: &mut Vec<Node>) -> Lowered<()> {
    let node = match op {
        Pending::Prefix(op, at) => {
            let operand = operands.pop().expect("a sign has an operand");
            let span = at.to(operand.expr.span);
            let kind = ExprKind::Unary {
                op,
                operand: Box::new(operand.expr),
            };
            Node::new(kind, span, operand.depth, at)?
        }
        Pending::Infix(op, at) => {
            let rhs = operands.pop().expect("an operator has a right operand");
            let lhs = operands.pop().expect("an operator has a left operand");
            let span = lhs.expr.span.to(rhs.expr.span);
            let depth = lhs.depth.max(rhs.depth);
            let kind = ExprKind::Binary {
                op,
                lhs: Box::new(lhs.expr),
                rhs: Box::new(rhs.expr),
            };
            Node::new(kind, span, depth, at)?
        }
    };
    operands.push(node);
    Ok(())
}

/// The unit after a bracketed value, if any.
fn trailing_unit<'a>(parts: &mut impl Iterator<Item = Pair<'a, Rule>>) -> Option<Unit> {
    parts.next().map(lower_unit)
}

fn lower_primary(pair: Pair<'_, Rule>) -> Lowered<Node> {
    let span = span_of(&pair);
    let rule = pair.as_rule();
    match rule {
        Rule::quantity => {
            let mut parts = pair.into_inner();
            let number = parts.next().expect("number");
            let text = number.as_str().to_string();
            let value = text.parse::<f64>().unwrap_or(f64::NAN);
            let unit = trailing_unit(&mut parts);
            Node::new(ExprKind::Number { value, text, unit }, span, 0, span)
        }
        Rule::paren => {
            let mut parts = pair.into_inner();
            let body = parts.next().expect("parenthesised body");
            let unit = trailing_unit(&mut parts);
            let mut elems = Vec::new();
            let mut depth = 0;
            let mut trailing = false;
            for part in body.into_inner() {
                match part.as_rule() {
                    Rule::expr => {
                        let node = lower_expr(part)?;
                        depth = depth.max(node.depth);
                        elems.push(node.expr);
                    }
                    Rule::trailing_comma => trailing = true,
                    _ => {}
                }
            }
            let kind = if elems.len() == 1 && !trailing {
                ExprKind::Paren {
                    inner: Box::new(elems.pop().expect("one element")),
                    unit,
                }
            } else {
                ExprKind::Vector { elems, unit }
            };
            Node::new(kind, span, depth, span)
        }
        Rule::matrix => {
            let mut parts = pair.into_inner();
            let body = parts.next().expect("matrix body");
            let unit = trailing_unit(&mut parts);
            let mut rows = Vec::new();
            let mut depth = 0;
            for row in body.into_inner() {
                let mut elems = Vec::new();
                for part in row.into_inner() {
                    let node = lower_expr(part)?;
                    depth = depth.max(node.depth);
                    elems.push(node.expr);
                }
                rows.push(elems);
            }
            Node::new(ExprKind::Matrix { rows, unit }, span, depth, span)
        }
        Rule::name_or_call => {
            let mut parts = pair.into_inner();
            let name = parts.next().expect("a name");
            match parts.next() {
                Some(args) => {
                    let func = ident(name);
                    let mut elems = Vec::new();
                    let mut depth = 0;
                    for arg in args.into_inner() {
                        let node = lower_expr(arg)?;
                        depth = depth.max(node.depth);
                        elems.push(node.expr);
                    }
                    let kind = ExprKind::Call { func, args: elems };
                    Node::new(kind, span, depth, span)
                }
                None => Node::new(ExprKind::Name(name.as_str().to_string()), span, 0, span),
            }
        }
        other => unreachable!("unexpected primary {other:?}"),
    }
}

fn lower_unit(pair: Pair<'_, Rule>) -> Unit {
    let span = span_of(&pair);
    let mut terms: Vec<UnitTerm> = Vec::new();
    let mut divide = false;
    for part in pair.into_inner() {
        match part.as_rule() {
            Rule::unit_op => divide = part.as_str() == "/",
            Rule::unit_word | Rule::percent => {
                // The grammar matched a word of the vocabulary, so the split
                // always succeeds.
                let (prefix, base) = match part.as_rule() {
                    Rule::percent => (None, "%"),
                    _ => split_unit_word(part.as_str()).unwrap_or((None, "")),
                };
                terms.push(UnitTerm {
                    prefix,
                    base,
                    power: if divide { -1 } else { 1 },
                    span: span_of(&part),
                });
            }
            Rule::unit_power => {
                let power: i32 = part.as_str()[1..].parse().unwrap_or(i32::MAX);
                if let Some(term) = terms.last_mut() {
                    // Wrapping: `^-2147483648` after `/` must not overflow.
                    term.power = if divide { power.wrapping_neg() } else { power };
                    term.span.end = part.as_span().end();
                }
            }
            _ => {}
        }
    }
    Unit { terms, span }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::format_source;

    /// An expression written with every operation parenthesised.
    fn grouped(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number { text, .. } => text.clone(),
            ExprKind::Name(n) => n.clone(),
            ExprKind::Paren { inner, .. } => format!("[{}]", grouped(inner)),
            ExprKind::Unary { op, operand } => {
                let sign = if *op == UnaryOp::Neg { "-" } else { "+" };
                format!("({sign}{})", grouped(operand))
            }
            ExprKind::Binary { op, lhs, rhs } => {
                format!("({}{}{})", grouped(lhs), op.as_str(), grouped(rhs))
            }
            other => format!("{other:?}"),
        }
    }

    #[test]
    fn precedence_and_associativity() {
        let cases = [
            ("-x^2", "(-(x^2))"),
            ("-x*y", "((-x)*y)"),
            ("a-b-c", "((a-b)-c)"),
            ("a/b*c", "((a/b)*c)"),
            ("a^b^c", "(a^(b^c))"),
            ("-a^b^c", "(-(a^(b^c)))"),
            ("2^-x*3", "((2^(-x))*3)"),
            ("2^-x^2", "(2^(-(x^2)))"),
            ("a*-b+c", "((a*(-b))+c)"),
            ("--x", "(-(-x))"),
            ("-+x^2*y", "((-(+(x^2)))*y)"),
            ("a+b*c^d-e", "((a+(b*(c^d)))-e)"),
            ("-(a+b)^2", "(-([(a+b)]^2))"),
        ];
        for (source, want) in cases {
            let e = parse_expr(source).unwrap_or_else(|e| panic!("{source}: {e}"));
            assert_eq!(grouped(&e), want, "{source}");
            assert_eq!(e.span, Span::new(0, source.len()), "{source}");
        }
    }

    #[test]
    fn spans_end_at_the_last_token() {
        let src = "let a = 100 // note\ntask t {\n    damper d 4 N*s/m  // c\n    valley v at (1 m, 2 m)   \n}\n";
        let file = parse(src).unwrap();
        let ItemKind::Let { value, .. } = &file.items[0].kind else {
            panic!("not a let")
        };
        assert_eq!(
            &src[file.items[0].span.start..file.items[0].span.end],
            "let a = 100"
        );
        assert_eq!(&src[value.span.start..value.span.end], "100");
        let ItemKind::Task { body, .. } = &file.items[1].kind else {
            panic!("not a task")
        };
        let texts: Vec<&str> = body
            .stmts
            .iter()
            .map(|s| &src[s.span().start..s.span().end])
            .collect();
        assert_eq!(texts, ["damper d 4 N*s/m", "valley v at (1 m, 2 m)"]);
    }

    #[test]
    fn a_parenthesised_condition_spans_its_parentheses() {
        let src = "task t {\n    phase a until ( time > 1 s ) or force > 2 N {\n    }\n}\n";
        let file = parse(src).unwrap();
        let ItemKind::Task { body, .. } = &file.items[0].kind else {
            panic!("not a task")
        };
        let Stmt::Phase(phase) = &body.stmts[0] else {
            panic!("not a phase")
        };
        let Some(Condition::Or(lhs, _)) = &phase.until else {
            panic!("not an or")
        };
        let span = lhs.span();
        assert_eq!(&src[span.start..span.end], "( time > 1 s )");
    }

    fn code(error: &SyntaxError) -> String {
        miette::Diagnostic::code(error)
            .map(|c| c.to_string())
            .unwrap_or_default()
    }

    /// The four inputs that overflowed the stack before chains became
    /// repetitions: each is refused with a code, by `parse` and by `imp fmt`'s
    /// `format_source`, on the test thread's default stack.
    #[test]
    fn deep_and_long_expressions_are_refused_with_a_code() {
        let sum = format!("let a = {}\n", vec!["1 m"; 10_000].join("+"));
        let parens = format!("let a = {}1 m{}\n", "(".repeat(8_000), ")".repeat(8_000));
        let signs = format!("let a = {}1 m\n", "-".repeat(100_000));
        let powers = format!("let a = 2{}\n", "^2".repeat(100_000));
        for (source, want, at) in [
            (&sum, "E0106", 8 + 4 * MAX_EXPR_DEPTH - 1),
            (&parens, "E0105", 8 + MAX_NESTING),
            (&signs, "E0106", 8 + MAX_EXPR_DEPTH),
            (&powers, "E0106", 9 + 2 * MAX_EXPR_DEPTH),
        ] {
            let error = parse(source).unwrap_err();
            assert_eq!(code(&error), want, "{error}");
            assert_eq!(error.span().start, at, "{error}");
            assert_eq!(code(&format_source(source).unwrap_err()), want);
        }
    }

    /// Just inside the limits, every chain parses and formats to text that
    /// parses again.
    #[test]
    fn expressions_at_the_limit_parse_and_format() {
        let n = MAX_EXPR_DEPTH;
        let nest = MAX_NESTING - 1;
        let sources = [
            format!("let a = {}\n", vec!["1 m"; n].join(" + ")),
            format!("let a = {}1 m{}\n", "(".repeat(nest), ")".repeat(nest)),
            format!("let a = {}1 m\n", "-".repeat(n - 1)),
            format!("let a = 2{}\n", "^2".repeat(n - 1)),
            format!("let a = {}1{}\n", "sqrt(".repeat(nest), ")".repeat(nest)),
        ];
        for source in &sources {
            parse(source).unwrap_or_else(|e| panic!("{e}"));
            let formatted = format_source(source).unwrap();
            assert_eq!(format_source(&formatted).unwrap(), formatted);
        }
        // One more level is refused.
        let over = format!("let a = {}\n", vec!["1 m"; n + 1].join(" + "));
        assert_eq!(code(&parse(&over).unwrap_err()), "E0106");
        let over = format!(
            "let a = {}1 m{}\n",
            "(".repeat(nest + 2),
            ")".repeat(nest + 2)
        );
        assert_eq!(code(&parse(&over).unwrap_err()), "E0105");
    }

    #[test]
    fn long_conditions_are_refused_with_a_code() {
        let atoms = vec!["time > 1 s"; MAX_EXPR_DEPTH + 1].join(" or ");
        let src = format!("task t {{\n    phase a until {atoms} {{\n    }}\n}}\n");
        assert_eq!(code(&parse(&src).unwrap_err()), "E0106");
        let atoms = vec!["time > 1 s"; MAX_EXPR_DEPTH].join(" and ");
        let src = format!("task t {{\n    phase a until {atoms} {{\n    }}\n}}\n");
        parse(&src).unwrap();
    }

    #[test]
    fn brackets_inside_strings_and_comments_do_not_count() {
        let deep = "(".repeat(MAX_NESTING + 1);
        let src = format!("robot r = urdf \"{deep}\" tip \"a\" // {deep}\n");
        parse(&src).unwrap();
    }
}
