//! The fast path of `parse`: a hand-written recursive-descent parser over bytes
//! that builds the same `ast::File`, spans included, as the pest grammar.
//!
//! `imp.pest` stays the specification and the only producer of syntax errors:
//! this parser mirrors it rule by rule (the rule is named above each function)
//! and, on any input it does not accept, gives up with [`Fallback`] so that
//! `parse` runs pest, which then either parses the input or reports the error.
//! Wherever pest would backtrack out of a failed alternative, this parser gives
//! up instead; each such place notes why no other alternative can succeed, so
//! giving up never loses a valid parse. `grammar/tests/differential.rs` and the
//! fuzz target check that the two parsers agree.
//!
//! Spans: pest's pairs end after the whitespace and comments skipped at their
//! end, which `parser::span_of` trims; here every node ends at `last`, the end
//! of the last token it consumed, which is the same position.

use crate::ast::*;
use crate::parser::{Operand, climb, join_conditions, unescape};

/// Why the fast parser gave up; `parse` then runs the pest grammar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// The input is not in the language, or is outside what this parser handles.
    Rejected,
    /// Brackets, phases or conditions nested deeper than [`MAX_DEPTH`].
    TooDeep,
}

/// How deeply brackets, blocks and conditions may nest before the fast parser
/// hands over to pest (which keeps its own behaviour for such inputs).
pub const MAX_DEPTH: u32 = 200;

/// Parses a whole file, or gives up. When this returns `Ok`, the pest grammar
/// accepts the input and lowers it to an equal `File`.
pub fn parse(source: &str) -> Result<File, Fallback> {
    let mut p = P {
        src: source,
        b: source.as_bytes(),
        pos: 0,
        last: 0,
        depth: 0,
        too_deep: false,
    };
    match p.file() {
        Some(file) => Ok(file),
        None if p.too_deep => Err(Fallback::TooDeep),
        None => Err(Fallback::Rejected),
    }
}

/// `None` means "give up".
type R<T> = Option<T>;

/// Heads of `named_stmt`.
const NAMED_HEADS: &[&str] = &[
    "link",
    "valley",
    "hill",
    "damper",
    "spring",
    "field",
    "force",
    "posture",
    "barrier",
    "wall",
    "invader",
    "workpiece",
];

/// The position after the spaces, tabs and `//` comments from `i` (never past a newline).
fn skip_from(b: &[u8], mut i: usize) -> usize {
    while i < b.len() {
        match b[i] {
            b' ' | b'\t' => i += 1,
            b'/' if b.get(i + 1) == Some(&b'/') => {
                i += 2;
                while i < b.len() && b[i] != b'\n' && b[i] != b'\r' {
                    i += 1;
                }
            }
            _ => break,
        }
    }
    i
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

struct P<'s> {
    src: &'s str,
    b: &'s [u8],
    /// Where parsing continues.
    pos: usize,
    /// The end of the last token consumed: where the current node's span ends.
    last: usize,
    depth: u32,
    too_deep: bool,
}

impl<'s> P<'s> {
    // ------------------------------------------------------------ lexical

    fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }

    fn at(&self, c: u8) -> bool {
        self.peek() == Some(c)
    }

    fn eof(&self) -> bool {
        self.pos >= self.b.len()
    }

    /// `WHITESPACE | COMMENT`, repeated: spaces, tabs and `//` comments, never a newline.
    fn skip(&mut self) {
        self.pos = skip_from(self.b, self.pos);
    }

    /// `bnl` with the skips around it: whitespace, comments and newlines.
    /// Returns whether a newline was crossed.
    fn skip_nl(&mut self) -> bool {
        let mut crossed = false;
        loop {
            self.skip();
            match self.peek() {
                Some(b'\n' | b'\r') => {
                    self.pos += 1;
                    crossed = true;
                }
                _ => return crossed,
            }
        }
    }

    /// `sep?` with the skips around it: newlines and `;`. Returns whether one was crossed.
    fn skip_sep(&mut self) -> bool {
        let mut crossed = false;
        loop {
            self.skip();
            match self.peek() {
                Some(b'\n' | b'\r' | b';') => {
                    self.pos += 1;
                    crossed = true;
                }
                _ => return crossed,
            }
        }
    }

    /// Consumes the single byte `c`.
    fn expect(&mut self, c: u8) -> R<()> {
        if self.at(c) {
            self.pos += 1;
            self.last = self.pos;
            Some(())
        } else {
            None
        }
    }

    /// `word` at `pos`, without consuming it: the maximal run of identifier characters.
    fn word_at(&self, pos: usize) -> Option<&'s str> {
        let b = self.b;
        if pos < b.len() && is_ident_start(b[pos]) {
            let mut end = pos + 1;
            while end < b.len() && is_ident_char(b[end]) {
                end += 1;
            }
            Some(&self.src[pos..end])
        } else {
            None
        }
    }

    fn peek_word(&self) -> Option<&'s str> {
        self.word_at(self.pos)
    }

    /// Consumes a word known to be at `pos` and returns it as an identifier.
    fn take_word(&mut self, word: &str) -> Ident {
        let start = self.pos;
        self.pos += word.len();
        self.last = self.pos;
        Ident {
            name: word.to_string(),
            span: Span::new(start, self.pos),
        }
    }

    /// `word`: any word.
    fn word(&mut self) -> R<Ident> {
        let w = self.peek_word()?;
        Some(self.take_word(w))
    }

    /// `name` / `ident`: a word that is not reserved.
    fn name(&mut self) -> R<Ident> {
        let w = self.peek_word()?;
        if is_keyword(w) {
            return None;
        }
        Some(self.take_word(w))
    }

    /// A keyword token (`kw_*`): the word `kw`, not followed by an identifier character.
    fn keyword(&mut self, kw: &str) -> R<Span> {
        if self.peek_word() == Some(kw) {
            Some(self.take_word(kw).span)
        } else {
            None
        }
    }

    fn enter(&mut self) -> R<()> {
        if self.depth >= MAX_DEPTH {
            self.too_deep = true;
            return None;
        }
        self.depth += 1;
        Some(())
    }

    fn leave(&mut self) {
        self.depth -= 1;
    }

    // ------------------------------------------------------------ items

    /// `file = SOI ~ nl* ~ (item ~ (nl+ ~ item)*)? ~ nl* ~ EOI`.
    ///
    /// After an item, anything but newlines and EOI fails the file: if the next
    /// item fails, pest backtracks to `nl* ~ EOI`, which cannot match there.
    fn file(&mut self) -> R<File> {
        let mut items = Vec::new();
        self.skip_nl();
        while !self.eof() {
            items.push(self.item()?);
            self.skip();
            if self.eof() {
                break;
            }
            if !self.skip_nl() {
                return None;
            }
        }
        Some(File { items })
    }

    /// `item = robot | endpoint | let_item | def | task | world`: each starts
    /// with its own keyword, so the keyword decides.
    fn item(&mut self) -> R<Item> {
        let start = self.pos;
        let kind = match self.peek_word()? {
            "robot" => {
                self.keyword("robot")?;
                self.skip();
                let name = self.name()?;
                self.skip();
                self.expect(b'=')?;
                self.skip();
                let robot = self.robot()?;
                ItemKind::Robot { name, robot }
            }
            "endpoint" => {
                self.keyword("endpoint")?;
                self.skip();
                ItemKind::Endpoint {
                    body: self.block()?,
                }
            }
            "world" => {
                self.keyword("world")?;
                self.skip();
                ItemKind::World {
                    body: self.block()?,
                }
            }
            "task" => {
                self.keyword("task")?;
                self.skip();
                let name = self.name()?;
                self.skip();
                ItemKind::Task {
                    name,
                    body: self.block()?,
                }
            }
            "let" => {
                self.keyword("let")?;
                self.skip();
                let name = self.name()?;
                self.skip();
                self.expect(b'=')?;
                self.skip();
                ItemKind::Let {
                    name,
                    value: self.expr()?,
                }
            }
            "def" => self.def()?,
            _ => return None,
        };
        Some(Item {
            kind,
            span: Span::new(start, self.last),
        })
    }

    /// `planar_robot | spherical_robot | urdf_robot`, by their keyword.
    fn robot(&mut self) -> R<Robot> {
        match self.peek_word()? {
            "planar" => {
                let keyword = self.keyword("planar")?;
                self.skip();
                Some(Robot::Planar {
                    body: self.block()?,
                    keyword,
                })
            }
            "spherical" => {
                let keyword = self.keyword("spherical")?;
                self.skip();
                Some(Robot::Spherical {
                    body: self.block()?,
                    keyword,
                })
            }
            "urdf" => {
                // `urdf_robot = kw_urdf ~ string ~ clauses ~ block?`. A failed
                // block fails the item too: nothing else may follow at `{`.
                let keyword = self.keyword("urdf")?;
                self.skip();
                let path = self.string()?;
                let clauses = self.clauses()?;
                self.skip();
                let body = if self.at(b'{') {
                    Some(self.block()?)
                } else {
                    None
                };
                Some(Robot::Urdf {
                    path,
                    clauses,
                    body,
                    keyword,
                })
            }
            _ => None,
        }
    }

    /// `def = kw_def ~ name ~ "(" ~ params ~ ")" ~ "=" ~ (block | def_stmt)`.
    fn def(&mut self) -> R<ItemKind> {
        self.keyword("def")?;
        self.skip();
        let name = self.name()?;
        self.skip();
        self.expect(b'(')?;
        let params = self.list(b')', true, Self::param)?;
        self.skip();
        self.expect(b'=')?;
        self.skip();
        // A block that fails cannot be a `def_stmt` either: that needs a word.
        let body = if self.at(b'{') {
            DefBody::Block(self.block()?)
        } else {
            let start = self.pos;
            let head = self.word()?;
            DefBody::Statement(self.statement_rest(start, head, None)?)
        };
        Some(ItemKind::Def { name, params, body })
    }

    /// `param = name ~ (":" ~ (unit | one))?`. A `:` not followed by a unit or
    /// `1` fails the list: only `,` or `)` may follow a parameter.
    fn param(&mut self) -> R<Param> {
        let start = self.pos;
        let name = self.name()?;
        self.skip();
        let unit = if self.at(b':') {
            self.pos += 1;
            self.skip();
            if let Some(unit) = self.unit() {
                Some(unit)
            } else if self.at(b'1') {
                let at = self.pos;
                self.expect(b'1')?;
                Some(Unit::one(Span::new(at, at + 1)))
            } else {
                return None;
            }
        } else {
            None
        };
        Some(Param {
            name,
            unit,
            span: Span::new(start, self.last),
        })
    }

    /// The bracketed, comma-separated lists of the grammar, after their opening
    /// bracket: `bnl ~ X ~ (bnl ~ "," ~ bnl ~ X)* ~ ","? ~ bnl ~ close`, with the
    /// elements optional when `may_be_empty`. Returns the elements and whether
    /// a trailing comma was written.
    ///
    /// A failed element fails the list: pest would fall back to the trailing
    /// comma, which needs `close` next, and the element started with something
    /// else. A trailing comma after a line break fails too, as in pest, where
    /// `","?` comes straight after the element.
    fn list_with_comma<T>(
        &mut self,
        close: u8,
        may_be_empty: bool,
        mut element: impl FnMut(&mut Self) -> R<T>,
    ) -> R<(Vec<T>, bool)> {
        self.enter()?;
        let mut items = Vec::new();
        let mut trailing = false;
        self.skip_nl();
        if !(may_be_empty && self.at(close)) {
            items.push(element(self)?);
            loop {
                self.skip();
                let crossed = self.skip_nl();
                if !self.at(b',') {
                    break;
                }
                self.pos += 1;
                self.skip_nl();
                if self.at(close) {
                    if crossed {
                        return None;
                    }
                    trailing = true;
                    break;
                }
                items.push(element(self)?);
            }
        }
        self.expect(close)?;
        self.leave();
        Some((items, trailing))
    }

    fn list<T>(
        &mut self,
        close: u8,
        may_be_empty: bool,
        element: impl FnMut(&mut Self) -> R<T>,
    ) -> R<Vec<T>> {
        self.list_with_comma(close, may_be_empty, element)
            .map(|(items, _)| items)
    }

    // ------------------------------------------------------------ blocks

    /// `block = "{" ~ nl* ~ (stmt ~ (sep ~ stmt)*)? ~ sep? ~ "}"`.
    ///
    /// A statement after a separator that fails fails the block: pest would
    /// fall back to `sep? ~ "}"`, and the statement did not start with `}`.
    fn block(&mut self) -> R<Block> {
        self.enter()?;
        let start = self.pos;
        self.expect(b'{')?;
        self.skip_nl();
        let mut stmts = Vec::new();
        if self.at(b'}') || self.at(b';') {
            self.skip_sep();
        } else {
            loop {
                stmts.push(self.stmt()?);
                let separated = self.skip_sep();
                if self.at(b'}') || !separated {
                    break;
                }
            }
        }
        self.expect(b'}')?;
        self.leave();
        Some(Block {
            stmts,
            span: Span::new(start, self.last),
        })
    }

    /// `stmt = phase | use_stmt | named_stmt | plain_stmt`. `phase` and `use`
    /// can only start their own rules (`plain_stmt` excludes them).
    fn stmt(&mut self) -> R<Stmt> {
        let start = self.pos;
        match self.peek_word()? {
            "phase" => Some(Stmt::Phase(self.phase()?)),
            "use" => Some(Stmt::Use(self.use_stmt()?)),
            head => {
                let head = self.take_word(head);
                // `named_stmt` fails only when no name follows its head; then
                // `plain_stmt` takes the same head as a plain word.
                let name = if NAMED_HEADS.contains(&head.name.as_str()) {
                    self.skip();
                    match self.peek_word() {
                        Some(w) if !is_keyword(w) => Some(self.take_word(w)),
                        _ => None,
                    }
                } else {
                    None
                };
                Some(Stmt::Statement(self.statement_rest(start, head, name)?))
            }
        }
    }

    /// The shared tail of `named_stmt`, `plain_stmt` and `def_stmt`: `value? ~ clauses`.
    fn statement_rest(&mut self, start: usize, head: Ident, name: Option<Ident>) -> R<Statement> {
        let value = self.value()?;
        let clauses = self.clauses()?;
        Some(Statement {
            head,
            name,
            value,
            clauses,
            span: Span::new(start, self.last),
        })
    }

    /// `clauses = (comma? ~ clause)*`, `clause = word ~ value?`. A comma with
    /// no word after it fails the statement: nothing else may follow at `,`.
    fn clauses(&mut self) -> R<Vec<Clause>> {
        let mut clauses = Vec::new();
        loop {
            self.skip();
            let comma = self.at(b',');
            if comma {
                self.pos += 1;
                self.skip();
            }
            match self.peek_word() {
                Some(w) => {
                    let start = self.pos;
                    let name = self.take_word(w);
                    let value = self.value()?;
                    clauses.push(Clause {
                        name,
                        value,
                        comma,
                        span: Span::new(start, self.last),
                    });
                }
                None if comma => return None,
                None => return Some(clauses),
            }
        }
    }

    /// `value?` where `value = string | boolean | group | expr`: `Some(None)` when
    /// no value starts here. A value that starts but fails fails the
    /// statement: no clause or separator starts with the characters a value
    /// starts with.
    fn value(&mut self) -> R<Option<Value>> {
        self.skip();
        let value = match self.peek() {
            Some(b'"') => Value::Str(self.string()?),
            Some(c) if is_ident_start(c) => {
                let w = self.peek_word()?;
                match w {
                    "on" | "off" | "true" | "false" => {
                        let span = self.take_word(w).span;
                        Value::Bool(matches!(w, "on" | "true"), span)
                    }
                    _ if is_keyword(w) => return Some(None),
                    _ => Value::Expr(self.expr()?),
                }
            }
            Some(b'(') => {
                // `group` needs a reserved word first; `paren` can never have one.
                let mut p = self.pos + 1;
                loop {
                    p = skip_from(self.b, p);
                    match self.b.get(p) {
                        Some(b'\n' | b'\r') => p += 1,
                        _ => break,
                    }
                }
                match self.word_at(p) {
                    Some(w) if is_keyword(w) => self.group()?,
                    _ => Value::Expr(self.expr()?),
                }
            }
            Some(b'0'..=b'9' | b'.' | b'[' | b'-' | b'+') => Value::Expr(self.expr()?),
            _ => return Some(None),
        };
        Some(Some(value))
    }

    /// `group = "(" ~ group_entry ~ ("," ~ group_entry)* ~ ","? ~ ")"`,
    /// `group_entry = keyword_word ~ value`.
    fn group(&mut self) -> R<Value> {
        let start = self.pos;
        self.expect(b'(')?;
        let entries = self.list(b')', false, |p| {
            let start = p.pos;
            let w = p.peek_word()?;
            if !is_keyword(w) {
                return None;
            }
            let name = p.take_word(w);
            let value = p.value()??;
            Some(Clause {
                name,
                value: Some(value),
                comma: false,
                span: Span::new(start, p.last),
            })
        })?;
        Some(Value::Group(entries, Span::new(start, self.last)))
    }

    /// `string = "\"" ~ string_inner ~ "\""`. An unknown escape, a line break
    /// or the end of input fails: nothing else starts with `"`.
    fn string(&mut self) -> R<StringLit> {
        let start = self.pos;
        self.expect(b'"')?;
        let b = self.b;
        let mut i = self.pos;
        loop {
            match b.get(i)? {
                b'"' => break,
                b'\\' => match b.get(i + 1)? {
                    b'"' | b'\\' | b'n' | b't' => i += 2,
                    _ => return None,
                },
                b'\n' | b'\r' => return None,
                _ => i += 1,
            }
        }
        let raw = &self.src[self.pos..i];
        self.pos = i;
        self.expect(b'"')?;
        Some(StringLit {
            value: unescape(raw),
            span: Span::new(start, self.last),
        })
    }

    /// `phase = kw_phase ~ name ~ (kw_for ~ expr)? ~ (kw_until ~ condition)? ~ block`.
    /// A failed duration or condition fails the phase: the block cannot start
    /// at `for` or `until`.
    fn phase(&mut self) -> R<Phase> {
        let start = self.pos;
        self.keyword("phase")?;
        self.skip();
        let name = self.name()?;
        self.skip();
        let duration = if self.peek_word() == Some("for") {
            self.keyword("for")?;
            self.skip();
            Some(self.expr()?)
        } else {
            None
        };
        self.skip();
        let until = if self.peek_word() == Some("until") {
            self.keyword("until")?;
            self.skip();
            Some(self.condition()?)
        } else {
            None
        };
        self.skip();
        let body = self.block()?;
        Some(Phase {
            name,
            duration,
            until,
            body,
            span: Span::new(start, self.last),
        })
    }

    /// `use_stmt = kw_use ~ name ~ "=" ~ call`.
    fn use_stmt(&mut self) -> R<Use> {
        let start = self.pos;
        self.keyword("use")?;
        self.skip();
        let name = self.name()?;
        self.skip();
        self.expect(b'=')?;
        self.skip();
        let def = self.name()?;
        if !self.at(b'(') {
            return None;
        }
        let args = self.args()?;
        Some(Use {
            name,
            def,
            args,
            span: Span::new(start, self.last),
        })
    }

    // ------------------------------------------------------------ conditions

    /// `condition = cond_atom ~ (cond_join ~ cond_atom)*`. A join with no
    /// condition after it fails: only `{` or `)` may follow a condition.
    fn condition(&mut self) -> R<Condition> {
        self.enter()?;
        let first = self.cond_atom()?;
        let mut rest = Vec::new();
        loop {
            self.skip();
            let and = match self.peek_word() {
                Some("and") => true,
                Some("or") => false,
                _ => break,
            };
            self.take_word(if and { "and" } else { "or" });
            self.skip();
            rest.push((and, self.cond_atom()?));
        }
        self.leave();
        Some(join_conditions(first, rest))
    }

    /// `cond_atom = reached | compare | "(" ~ condition ~ ")"`.
    fn cond_atom(&mut self) -> R<Condition> {
        let start = self.pos;
        match self.peek()? {
            b'(' => {
                self.pos += 1;
                self.skip();
                let inner_start = self.pos;
                let condition = self.condition()?;
                // As `lower_cond_atom`: the inner condition's span widened by one.
                let span = Span::new(inner_start.saturating_sub(1), self.last + 1);
                self.skip();
                self.expect(b')')?;
                Some(Condition::Paren(Box::new(condition), span))
            }
            _ => match self.peek_word()? {
                "reached" => {
                    // `reached = kw_reached ~ name? ~ kw_within ~ expr`.
                    self.keyword("reached")?;
                    self.skip();
                    let target = match self.peek_word() {
                        Some(w) if !is_keyword(w) => Some(self.take_word(w)),
                        _ => None,
                    };
                    self.skip();
                    self.keyword("within")?;
                    self.skip();
                    let within = self.expr()?;
                    Some(Condition::Reached {
                        target,
                        within,
                        span: Span::new(start, self.last),
                    })
                }
                w @ ("force" | "speed" | "time" | "distance") => {
                    // `compare = metric ~ cmp_op ~ expr`.
                    let metric = self.take_word(w);
                    self.skip();
                    let op = match (self.peek(), self.b.get(self.pos + 1)) {
                        (Some(b'>'), Some(b'=')) => CmpOp::Ge,
                        (Some(b'<'), Some(b'=')) => CmpOp::Le,
                        (Some(b'>'), _) => CmpOp::Gt,
                        (Some(b'<'), _) => CmpOp::Lt,
                        _ => return None,
                    };
                    self.pos += if matches!(op, CmpOp::Ge | CmpOp::Le) {
                        2
                    } else {
                        1
                    };
                    self.last = self.pos;
                    self.skip();
                    let value = self.expr()?;
                    Some(Condition::Compare {
                        metric,
                        op,
                        value,
                        span: Span::new(start, self.last),
                    })
                }
                _ => None,
            },
        }
    }

    // ------------------------------------------------------------ expressions

    /// `expr = prefix* ~ primary ~ (infix ~ prefix* ~ primary)*`, built into a
    /// tree by the same precedence climbing as the pest path.
    ///
    /// An operator with no operand after it fails: nothing that may follow an
    /// expression starts with `+ - * / ^` (a `//` was skipped as a comment).
    fn expr(&mut self) -> R<Expr> {
        self.enter()?;
        let mut operands = Vec::new();
        let mut ops = Vec::new();
        loop {
            let mut prefixes = Vec::new();
            loop {
                self.skip();
                let op = match self.peek() {
                    Some(b'-') => UnaryOp::Neg,
                    Some(b'+') => UnaryOp::Pos,
                    _ => break,
                };
                prefixes.push((op, Span::new(self.pos, self.pos + 1)));
                self.pos += 1;
                self.last = self.pos;
            }
            let expr = self.primary()?;
            operands.push(Operand { prefixes, expr });
            self.skip();
            let op = match self.peek() {
                Some(b'+') => BinaryOp::Add,
                Some(b'-') => BinaryOp::Sub,
                Some(b'*') => BinaryOp::Mul,
                Some(b'/') => BinaryOp::Div,
                Some(b'^') => BinaryOp::Pow,
                _ => break,
            };
            self.pos += 1;
            self.last = self.pos;
            ops.push(op);
        }
        self.leave();
        Some(climb(operands, ops))
    }

    /// `primary = quantity | matrix | call | paren | ident`, by the first character.
    fn primary(&mut self) -> R<Expr> {
        let start = self.pos;
        let kind = match self.peek()? {
            b'0'..=b'9' | b'.' => {
                // `quantity = number ~ unit?`.
                let text = self.number()?;
                self.skip();
                let unit = self.unit();
                let value = text.parse::<f64>().unwrap_or(f64::NAN);
                ExprKind::Number {
                    value,
                    text: text.to_string(),
                    unit,
                }
            }
            b'[' => {
                // `matrix = "[" ~ row ~ ("," ~ row)* ~ ","? ~ "]" ~ unit?`.
                self.pos += 1;
                let rows = self.list(b']', false, |p| {
                    p.expect(b'[')?;
                    p.list(b']', false, Self::expr)
                })?;
                let unit = self.unit_after();
                ExprKind::Matrix { rows, unit }
            }
            b'(' => {
                // `paren = "(" ~ expr ~ ("," ~ expr)* ~ trailing_comma? ~ ")" ~ unit?`.
                self.pos += 1;
                let (mut elems, trailing) = self.list_with_comma(b')', false, Self::expr)?;
                let unit = self.unit_after();
                if elems.len() == 1 && !trailing {
                    ExprKind::Paren {
                        inner: Box::new(elems.pop()?),
                        unit,
                    }
                } else {
                    ExprKind::Vector { elems, unit }
                }
            }
            _ => {
                // `call = ${ ident ~ args }` before `ident`. Failed arguments
                // fail the expression: nothing may follow one at `(`.
                let func = self.name()?;
                if self.at(b'(') {
                    let args = self.args()?;
                    ExprKind::Call { func, args }
                } else {
                    ExprKind::Name(func.name)
                }
            }
        };
        Some(Expr {
            kind,
            span: Span::new(start, self.last),
        })
    }

    /// `args = "(" ~ (expr ~ ("," ~ expr)* ~ ","?)? ~ ")"`.
    fn args(&mut self) -> R<Vec<Expr>> {
        self.expect(b'(')?;
        self.list(b')', true, Self::expr)
    }

    /// `number`: `1`, `1.`, `1.5`, `.5`, each with an optional exponent.
    fn number(&mut self) -> R<&'s str> {
        let b = self.b;
        let start = self.pos;
        let digits = |mut i: usize| {
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            i
        };
        let mut i = start;
        if b.get(i)?.is_ascii_digit() {
            i = digits(i);
            if b.get(i) == Some(&b'.') {
                i = digits(i + 1);
            }
        } else if b.get(i) == Some(&b'.') && b.get(i + 1).is_some_and(u8::is_ascii_digit) {
            i = digits(i + 1);
        } else {
            return None;
        }
        if matches!(b.get(i), Some(b'e' | b'E')) {
            let mut j = i + 1;
            if matches!(b.get(j), Some(b'+' | b'-')) {
                j += 1;
            }
            if b.get(j).is_some_and(u8::is_ascii_digit) {
                i = digits(j);
            }
        }
        self.pos = i;
        self.last = i;
        Some(&self.src[start..i])
    }

    /// `unit?` after skipping, as after `)` and `]`.
    fn unit_after(&mut self) -> Option<Unit> {
        self.skip();
        self.unit()
    }

    /// `unit = ${ unit_term ~ (unit_op ~ unit_term)* }`, with no spaces inside.
    /// `None` (consuming nothing) when no unit starts here.
    fn unit(&mut self) -> Option<Unit> {
        let start = self.pos;
        let mut terms = vec![self.unit_term(false)?];
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            let save = self.pos;
            self.pos += 1;
            match self.unit_term(op == b'/') {
                Some(term) => terms.push(term),
                None => {
                    self.pos = save;
                    break;
                }
            }
        }
        self.last = self.pos;
        Some(Unit {
            terms,
            span: Span::new(start, self.pos),
        })
    }

    /// `unit_term = percent | unit_word ~ unit_power?`.
    fn unit_term(&mut self, divide: bool) -> Option<UnitTerm> {
        let start = self.pos;
        let b = self.b;
        let (prefix, base, mut power) = if b.get(start) == Some(&b'%') {
            self.pos += 1;
            (None, "%", 1)
        } else {
            let (prefix, base) = self.unit_word()?;
            let mut power = 1i32;
            // `unit_power = "^" ~ "-"? ~ ASCII_DIGIT+`.
            if b.get(self.pos) == Some(&b'^') {
                let mut i = self.pos + 1;
                if b.get(i) == Some(&b'-') {
                    i += 1;
                }
                if b.get(i).is_some_and(u8::is_ascii_digit) {
                    while b.get(i).is_some_and(u8::is_ascii_digit) {
                        i += 1;
                    }
                    power = self.src[self.pos + 1..i].parse().unwrap_or(i32::MAX);
                    self.pos = i;
                }
            }
            (prefix, base, power)
        };
        if divide {
            power = power.wrapping_neg();
        }
        Some(UnitTerm {
            prefix: prefix.map(|p| unit_word(UNIT_PREFIXES, p)),
            base: unit_word(UNIT_BASES, base),
            power,
            span: Span::new(start, self.pos),
        })
    }

    /// `unit_word = (unit_prefix ~ unit_base | unit_base) ~ !ident_char`. The
    /// choice commits: a prefix and base followed by a letter fail outright.
    fn unit_word(&mut self) -> Option<(Option<&'s str>, &'s str)> {
        let start = self.pos;
        let (prefix, base_at) = match self.unit_prefix(start) {
            Some(len) if self.unit_base(start + len).is_some() => {
                (Some(&self.src[start..start + len]), start + len)
            }
            _ => (None, start),
        };
        let end = base_at + self.unit_base(base_at)?;
        if self.b.get(end).is_some_and(|&c| is_ident_char(c)) {
            return None;
        }
        self.pos = end;
        Some((prefix, &self.src[base_at..end]))
    }

    /// `unit_prefix`: the byte length of the SI prefix at `at`.
    fn unit_prefix(&self, at: usize) -> Option<usize> {
        match self.b.get(at)? {
            b'G' | b'M' | b'k' | b'c' | b'm' | b'u' | b'n' => Some(1),
            0xC2 if self.b.get(at + 1) == Some(&0xB5) => Some(2),
            _ => None,
        }
    }

    /// `unit_base`: the byte length of the base unit at `at`.
    fn unit_base(&self, at: usize) -> Option<usize> {
        let rest = self.b.get(at..)?;
        for base in ["rad", "deg", "Hz", "Pa", "m", "g", "s", "N", "J", "W"] {
            if rest.starts_with(base.as_bytes()) {
                return Some(base.len());
            }
        }
        None
    }
}
