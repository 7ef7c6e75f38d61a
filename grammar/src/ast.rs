//! The owned syntax tree of an imp file, with byte spans into the source.
//!
//! Nothing here knows about units or dimensions: a quantity is a number with
//! the words of its unit. The compiler gives them meaning.

use std::fmt;

/// A half-open byte range `start..end` into the source text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }

    pub fn len(self) -> usize {
        self.end - self.start
    }

    pub fn is_empty(self) -> bool {
        self.start == self.end
    }
}

impl From<Span> for miette::SourceSpan {
    fn from(span: Span) -> miette::SourceSpan {
        (span.start, span.len()).into()
    }
}

/// A name written in the source (a user name, a statement head or a property).
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A whole `.imp` file: its items in source order.
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    pub items: Vec<Item>,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub kind: ItemKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// `robot NAME = planar { … }` and its kin.
    Robot { name: Ident, robot: Robot },
    /// `endpoint { mass 2 kg }`: the commanded apparent inertia.
    Endpoint { body: Block },
    /// `let NAME = EXPR`.
    Let { name: Ident, value: Expr },
    /// `def NAME(PARAMS) = STATEMENT` or `= { STATEMENTS }`.
    Def {
        name: Ident,
        params: Vec<Param>,
        body: DefBody,
    },
    /// `task NAME { … }`.
    Task { name: Ident, body: Block },
    /// `world { … }`: the simulated environment.
    World { body: Block },
}

impl ItemKind {
    /// The keyword that starts the item.
    pub fn keyword(&self) -> &'static str {
        match self {
            ItemKind::Robot { .. } => "robot",
            ItemKind::Endpoint { .. } => "endpoint",
            ItemKind::Let { .. } => "let",
            ItemKind::Def { .. } => "def",
            ItemKind::Task { .. } => "task",
            ItemKind::World { .. } => "world",
        }
    }
}

/// The kind of a robot and its description.
#[derive(Clone, Debug, PartialEq)]
pub enum Robot {
    /// A planar chain of revolute links in the x–y plane.
    Planar { body: Block, keyword: Span },
    /// The paper's spherical-coordinate arm: base yaw, shoulder pitch, prismatic reach.
    Spherical { body: Block, keyword: Span },
    /// A serial chain read from a URDF file.
    Urdf {
        path: StringLit,
        clauses: Vec<Clause>,
        body: Option<Block>,
        keyword: Span,
    },
}

/// A parameter of a `def`, with an optional unit that fixes its dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: Ident,
    /// `None` when the parameter is unannotated; `Some(Unit::one())` for `: 1`.
    pub unit: Option<Unit>,
    pub span: Span,
}

/// What a `def` stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum DefBody {
    /// One primitive with its name left to the `use` site: `= hill at p …`.
    Statement(Statement),
    /// Several named primitives.
    Block(Block),
}

/// `{ … }`: statements in source order.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub stmts: Vec<Stmt>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    Statement(Statement),
    Phase(Box<Phase>),
    Use(Use),
}

impl Stmt {
    pub fn span(&self) -> Span {
        match self {
            Stmt::Statement(s) => s.span,
            Stmt::Phase(p) => p.span,
            Stmt::Use(u) => u.span,
        }
    }
}

/// The regular line of every block: `head [name] [value] {property [value]}`.
///
/// `valley seat at (0.5 m, 0.3 m) stiffness 200 N/m` has head `valley`, name
/// `seat` and two clauses; `gravity (0, -9.81) m/s^2` has head `gravity` and a
/// value.
#[derive(Clone, Debug, PartialEq)]
pub struct Statement {
    pub head: Ident,
    pub name: Option<Ident>,
    pub value: Option<Value>,
    pub clauses: Vec<Clause>,
    pub span: Span,
}

/// `property [value]`, e.g. `radius 80 mm` or the flag `sphere`.
#[derive(Clone, Debug, PartialEq)]
pub struct Clause {
    pub name: Ident,
    pub value: Option<Value>,
    /// Whether a comma precedes the property (kept so `imp fmt` preserves it).
    pub comma: bool,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Expr(Expr),
    Str(StringLit),
    Bool(bool, Span),
    /// `(force 10 N, position 1 mm)`: named sub-properties.
    Group(Vec<Clause>, Span),
}

impl Value {
    pub fn span(&self) -> Span {
        match self {
            Value::Expr(e) => e.span,
            Value::Str(s) => s.span,
            Value::Bool(_, span) | Value::Group(_, span) => *span,
        }
    }
}

/// A string literal with escapes resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct StringLit {
    pub value: String,
    pub span: Span,
}

/// `phase NAME [for DURATION [then T]] [until CONDITION [then T]] [after TIMEOUT [then T]] { … }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    pub name: Ident,
    pub duration: Option<Expr>,
    /// Where the supervisor goes when the duration elapses (issue 13 §6).
    pub duration_then: Option<Outcome>,
    pub until: Option<Condition>,
    pub until_then: Option<Outcome>,
    /// `after TIMEOUT`: a duration that is a timeout.
    pub timeout: Option<Expr>,
    pub timeout_then: Option<Outcome>,
    pub body: Block,
    pub span: Span,
}

/// `then NAME`, `then done`, `then fail`: where the supervisor goes when a phase
/// ends one way.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    Phase(Ident),
    /// The task ended as it should.
    Done(Span),
    /// The task ended as failed.
    Fail(Span),
}

impl Outcome {
    pub fn span(&self) -> Span {
        match self {
            Outcome::Phase(name) => name.span,
            Outcome::Done(span) | Outcome::Fail(span) => *span,
        }
    }

    /// As written after `then`.
    pub fn as_str(&self) -> &str {
        match self {
            Outcome::Phase(name) => &name.name,
            Outcome::Done(_) => "done",
            Outcome::Fail(_) => "fail",
        }
    }
}

/// `use NAME = DEF(ARGS)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Use {
    pub name: Ident,
    pub def: Ident,
    pub args: Vec<Expr>,
    pub span: Span,
}

/// The condition that ends a phase.
#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    /// `reached [VALLEY] within DISTANCE [for DWELL]`.
    Reached {
        target: Option<Ident>,
        within: Expr,
        dwell: Option<Expr>,
        span: Span,
    },
    /// `force > 5 N`, `speed < 1 mm/s`, `time >= 2 s`, `distance < 1 mm`,
    /// `force.y > 5 N` (the metric `force.y`), `x < 0.2 m`,
    /// `force along (0, 1) > 5 N`, `distance to seat < 1 mm`.
    Compare {
        metric: Ident,
        qualifier: Option<Qualifier>,
        op: CmpOp,
        value: Expr,
        span: Span,
    },
    And(Box<Condition>, Box<Condition>),
    Or(Box<Condition>, Box<Condition>),
    /// `( CONDITION )`, kept so that formatting preserves grouping.
    Paren(Box<Condition>, Span),
}

impl Condition {
    pub fn span(&self) -> Span {
        match self {
            Condition::Reached { span, .. }
            | Condition::Compare { span, .. }
            | Condition::Paren(_, span) => *span,
            Condition::And(a, b) | Condition::Or(a, b) => a.span().to(b.span()),
        }
    }
}

/// What follows a condition's metric: `along DIRECTION` or `to NAME`.
#[derive(Clone, Debug, PartialEq)]
pub enum Qualifier {
    Along(Expr),
    To(Ident),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Gt,
    Ge,
    Lt,
    Le,
}

impl CmpOp {
    pub fn as_str(self) -> &'static str {
        match self {
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
        }
    }
}

/// An expression with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// `0.5 m`, `2`, `10 N*s/m`. `text` is the literal as written.
    Number {
        value: f64,
        text: String,
        unit: Option<Unit>,
    },
    /// `(a, b, c) [unit]`: a vector of two or more components.
    Vector {
        elems: Vec<Expr>,
        unit: Option<Unit>,
    },
    /// `(a) [unit]`: parentheses around one expression.
    Paren {
        inner: Box<Expr>,
        unit: Option<Unit>,
    },
    /// `[[a, b], [c, d]] [unit]`: a matrix, by rows.
    Matrix {
        rows: Vec<Vec<Expr>>,
        unit: Option<Unit>,
    },
    /// A name: a `let`, a `def` parameter or a context variable such as `x`.
    Name(String),
    /// `f(a, b)`: a built-in function or path constructor.
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    Unary {
        op: UnaryOp,
        operand: Box<Expr>,
    },
    Binary {
        op: BinaryOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnaryOp {
    Neg,
    Pos,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl BinaryOp {
    pub fn as_str(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Pow => "^",
        }
    }

    /// Binding strength: higher binds tighter.
    pub fn precedence(self) -> u8 {
        match self {
            BinaryOp::Add | BinaryOp::Sub => 1,
            BinaryOp::Mul | BinaryOp::Div => 2,
            BinaryOp::Pow => 4,
        }
    }
}

/// The precedence of unary minus and plus: between `*` and `^`, so `-x^2` is `-(x^2)`.
pub const UNARY_PRECEDENCE: u8 = 3;

/// A unit as written: `N*s/m` is `[N^1, s^1, m^-1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub terms: Vec<UnitTerm>,
    pub span: Span,
}

impl Unit {
    /// The unit `1` of a dimensionless `def` parameter.
    pub fn one(span: Span) -> Unit {
        Unit {
            terms: Vec::new(),
            span,
        }
    }
}

/// One factor of a unit: an optional SI prefix, a base word and a power.
/// `kN` is prefix `k`, base `N`; `/s^2` is base `s` with power −2.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitTerm {
    /// One of [`UNIT_PREFIXES`].
    pub prefix: Option<&'static str>,
    /// One of [`UNIT_BASES`].
    pub base: &'static str,
    pub power: i32,
    pub span: Span,
}

/// The SI prefixes a unit may carry, as the grammar's `unit_prefix` rule has them.
pub const UNIT_PREFIXES: &[&str] = &["G", "M", "k", "c", "m", "u", "µ", "n"];

/// The unit words, as the grammar's `unit_base` rule has them, and the percent sign.
pub const UNIT_BASES: &[&str] = &["rad", "deg", "Hz", "Pa", "m", "g", "s", "N", "J", "W", "%"];

/// A unit word as the grammar's `unit_word` token matched it, taken apart
/// into its prefix and base: a base alone when the whole word is one (so `m`
/// is metres), else a prefix followed by a base (`mm`, `kN`, `µs`). No base
/// is also a prefix followed by a base, so the split is unique (a test in
/// this module tries every pair). `None` for a word outside the vocabulary.
pub fn split_unit_word(word: &str) -> Option<(Option<&'static str>, &'static str)> {
    if let Some(base) = UNIT_BASES.iter().find(|b| **b == word) {
        return Some((None, base));
    }
    UNIT_PREFIXES.iter().find_map(|prefix| {
        let rest = word.strip_prefix(prefix)?;
        let base = UNIT_BASES.iter().find(|b| **b == rest && **b != "%")?;
        Some((Some(*prefix), *base))
    })
}

impl fmt::Display for Unit {
    /// Writes the unit compactly, as it must be written in source: `N*s/m`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return f.write_str("1");
        }
        for (i, term) in self.terms.iter().enumerate() {
            let power = if term.power < 0 {
                if i > 0 {
                    f.write_str("/")?;
                } else {
                    // A leading divisor cannot be written as `/s`; keep its sign.
                    return write_leading_negative(self, f);
                }
                -term.power
            } else {
                if i > 0 {
                    f.write_str("*")?;
                }
                term.power
            };
            write_term(term, power, f)?;
        }
        Ok(())
    }
}

fn write_term(term: &UnitTerm, power: i32, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    if let Some(prefix) = term.prefix {
        f.write_str(prefix)?;
    }
    f.write_str(term.base)?;
    if power != 1 {
        write!(f, "^{power}")?;
    }
    Ok(())
}

fn write_leading_negative(unit: &Unit, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    for (i, term) in unit.terms.iter().enumerate() {
        if i > 0 {
            f.write_str(if term.power < 0 { "/" } else { "*" })?;
        }
        let power = if i > 0 && term.power < 0 {
            -term.power
        } else {
            term.power
        };
        write_term(term, power, f)?;
    }
    Ok(())
}

/// The statement heads that introduce a named thing (`valley seat at …`), as
/// the grammar's `named_head` rule has them; a test keeps the two equal.
pub const NAMED_HEADS: &[&str] = &[
    "barrier",
    "box",
    "damper",
    "field",
    "force",
    "guard",
    "hill",
    "invader",
    "link",
    "patch",
    "posture",
    "press",
    "spring",
    "torque",
    "valley",
    "wall",
    "workpiece",
];

/// The reserved words of the language: they cannot name a `let`, a `def` or a
/// parameter, and cannot appear inside an expression. The same list is the
/// `keyword` rule of `imp.pest`; a test keeps the two equal.
pub const KEYWORDS: &[&str] = &[
    "admittance",
    "along",
    "and",
    "angle",
    "at",
    "barrier",
    "base",
    "bound",
    "box",
    "com",
    "core",
    "damper",
    "damping",
    "def",
    "dt",
    "duration",
    "effort",
    "endpoint",
    "error",
    "false",
    "field",
    "follows",
    "for",
    "force",
    "free",
    "friction",
    "from",
    "gravity",
    "halfspace",
    "height",
    "hill",
    "inertia",
    "invader",
    "joint",
    "joints",
    "length",
    "let",
    "limit",
    "link",
    "manipulation",
    "margin",
    "mass",
    "model",
    "noise",
    "normal",
    "off",
    "offset",
    "on",
    "or",
    "orientation",
    "over",
    "path",
    "period",
    "phase",
    "planar",
    "point",
    "position",
    "posture",
    "potential",
    "power",
    "q",
    "qd",
    "radius",
    "range",
    "reached",
    "reference",
    "robot",
    "rotational",
    "seed",
    "segment",
    "sensing",
    "size",
    "smooth",
    "speed",
    "sphere",
    "spherical",
    "spring",
    "start",
    "stiffness",
    "strength",
    "task",
    "through",
    "tip",
    "to",
    "tolerance",
    "torque",
    "travel",
    "true",
    "until",
    "urdf",
    "use",
    "valley",
    "viscous",
    "wall",
    "weight",
    "within",
    "workpiece",
    "workspace",
    "world",
];

/// Whether `word` is reserved.
pub fn is_keyword(word: &str) -> bool {
    KEYWORDS.binary_search(&word).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keywords_are_sorted_and_match_the_grammar() {
        let mut sorted = KEYWORDS.to_vec();
        sorted.sort();
        assert_eq!(
            sorted, KEYWORDS,
            "KEYWORDS must stay sorted for binary search"
        );
        let grammar = include_str!("imp.pest");
        let start = grammar.find("keyword = {").expect("keyword rule");
        let end = start + grammar[start..].find('}').expect("end of keyword rule");
        let mut in_grammar: Vec<&str> = grammar[start..end].split('"').skip(1).step_by(2).collect();
        in_grammar.sort();
        assert_eq!(in_grammar, KEYWORDS);
    }

    /// The quoted words of one rule of `imp.pest`, sorted.
    fn rule_words(rule: &str, close: char) -> Vec<&'static str> {
        let grammar = include_str!("imp.pest");
        let start = grammar
            .match_indices(&format!("\n{rule} "))
            .map(|(at, _)| at)
            .find(|&at| grammar[at + rule.len() + 1..].trim_start().starts_with('='))
            .expect("rule");
        let end = start + grammar[start..].find(close).expect("end of rule");
        let mut words: Vec<&str> = grammar[start..end].split('"').skip(1).step_by(2).collect();
        words.sort();
        words
    }

    #[test]
    fn named_heads_and_unit_words_match_the_grammar() {
        assert_eq!(rule_words("named_head", '~'), NAMED_HEADS);
        let mut bases = rule_words("unit_base", '}');
        bases.push("%");
        let mut want = UNIT_BASES.to_vec();
        want.sort();
        bases.sort();
        assert_eq!(bases, want);
        let mut prefixes = UNIT_PREFIXES.to_vec();
        prefixes.sort();
        assert_eq!(rule_words("unit_prefix", '}'), prefixes);
    }

    #[test]
    fn every_unit_word_of_the_grammar_is_in_the_vocabulary() {
        for base in UNIT_BASES {
            for prefix in std::iter::once("").chain(UNIT_PREFIXES.iter().copied()) {
                if *base == "%" && !prefix.is_empty() {
                    continue;
                }
                let src = format!("let a = 1 {prefix}{base}");
                let file = crate::parse(&src).unwrap_or_else(|e| panic!("{src}: {e}"));
                let ItemKind::Let { value, .. } = &file.items[0].kind else {
                    panic!("not a let")
                };
                let ExprKind::Number { unit: Some(u), .. } = &value.kind else {
                    panic!("{src}: no unit")
                };
                assert_eq!(u.terms[0].base, *base, "{src}");
                let want = (!prefix.is_empty()).then_some(prefix);
                assert_eq!(u.terms[0].prefix, want, "{src}");
            }
        }
    }

    #[test]
    fn unit_words_split_one_way_only() {
        for base in UNIT_BASES.iter().filter(|b| **b != "%") {
            assert_eq!(split_unit_word(base), Some((None, *base)), "{base}");
            for prefix in UNIT_PREFIXES {
                let word = format!("{prefix}{base}");
                // The whole word is not also a base, so the split is unique.
                assert!(!UNIT_BASES.contains(&word.as_str()), "{word}");
                assert_eq!(split_unit_word(&word), Some((Some(*prefix), *base)));
            }
        }
        assert_eq!(split_unit_word("min"), None);
        assert_eq!(split_unit_word("k%"), None);
    }

    #[test]
    fn every_keyword_is_rejected_as_a_name() {
        for word in KEYWORDS {
            let src = format!("let {word} = 1");
            assert!(
                crate::parse(&src).is_err(),
                "`{word}` was accepted as a name"
            );
        }
        assert!(crate::parse("let forces = 1").is_ok());
        assert!(crate::parse("let format = 1").is_ok());
    }
}
