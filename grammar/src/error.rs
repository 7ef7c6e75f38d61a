//! Syntax errors, rewritten from pest's in user terms (never raw rule names).

use miette::Diagnostic;
use thiserror::Error;

use crate::ast::{Span, is_keyword};
use crate::parser::Rule;

/// A syntax error. Parsing stops at the first one.
#[derive(Clone, Debug, Error, Diagnostic, PartialEq)]
pub enum SyntaxError {
    #[error("expected {expected}, found {found}")]
    #[diagnostic(code(E0101), help("{help}"))]
    Unexpected {
        expected: String,
        found: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },
    #[error("`{word}` is a reserved word and cannot be used as a name")]
    #[diagnostic(
        code(E0102),
        help(
            "choose another name, for example `{word}_1`; `imp explain E0102` lists the reserved words"
        )
    )]
    ReservedWord {
        word: String,
        #[label("reserved word")]
        span: Span,
    },
    #[error("unterminated string")]
    #[diagnostic(code(E0103), help("close the string with `\"` on the same line"))]
    UnterminatedString {
        #[label("this string is never closed")]
        span: Span,
    },
    #[error("unclosed `{open}`")]
    #[diagnostic(code(E0104), help("add the matching `{close}`"))]
    Unclosed {
        open: char,
        close: char,
        #[label("this `{open}` is never closed")]
        span: Span,
    },
    #[error("brackets nested more than {limit} deep")]
    #[diagnostic(
        code(E0105),
        help(
            "`(`, `[` and `{{` may nest at most {limit} deep together; name inner values with `let` and use the names"
        )
    )]
    TooDeeplyNested {
        open: char,
        limit: usize,
        #[label("this `{open}` is nested more than {limit} deep")]
        span: Span,
    },
    #[error("expression nested more than {limit} levels deep")]
    #[diagnostic(
        code(E0106),
        help(
            "every operator, sign, bracket and call is one level, and a long sum or chain of `^` is as deep as it is long; split it into `let` bindings (`let s1 = a + b + c`, then `s1 + d + e`)"
        )
    )]
    ExpressionTooDeep {
        limit: usize,
        #[label("the expression passes {limit} levels here")]
        span: Span,
    },
}

impl SyntaxError {
    /// The primary span.
    pub fn span(&self) -> Span {
        match self {
            SyntaxError::Unexpected { span, .. }
            | SyntaxError::ReservedWord { span, .. }
            | SyntaxError::UnterminatedString { span }
            | SyntaxError::Unclosed { span, .. }
            | SyntaxError::TooDeeplyNested { span, .. }
            | SyntaxError::ExpressionTooDeep { span, .. } => *span,
        }
    }
}

/// What a rule means to a user, for "expected …" lists. `None` hides the rule.
fn describe(rule: Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match rule {
        EOI => "end of file",
        kw_robot | robot => "`robot`",
        kw_endpoint | endpoint => "`endpoint`",
        kw_let | let_item => "`let`",
        kw_def | def => "`def`",
        kw_task | task => "`task`",
        kw_world | world => "`world`",
        kw_planar | planar_robot => "`planar`",
        kw_spherical | spherical_robot => "`spherical`",
        kw_urdf | urdf_robot => "`urdf`",
        kw_phase | phase => "`phase`",
        kw_use | use_stmt => "`use`",
        kw_for => "`for`",
        kw_until => "`until`",
        kw_within => "`within`",
        kw_reached | reached => "`reached`",
        name | ident => "a name",
        named_head | named_stmt | plain_stmt => "a statement",
        clause | word => "a property",
        keyword_word | group_entry => "a property name",
        value | expr | primary | paren | paren_body | matrix | matrix_body | call
        | name_or_call => "a value",
        quantity | number => "a number",
        unit | unit_word | percent => "a unit",
        unit_power => "a power",
        string | string_inner => "a string",
        boolean => "`on` or `off`",
        block => "`{`",
        row => "`[`",
        args => "`(`",
        param => "a parameter",
        one => "`1`",
        condition | cond_paren | compare | metric => {
            "a condition (`reached within …`, `force > …`)"
        }
        cond_join => "`and` or `or`",
        cmp_op => "a comparison (`>`, `>=`, `<`, `<=`)",
        infix => "an operator",
        prefix => "a sign",
        trailing_comma => "`,`",
        _ => return None,
    })
}

/// Rewrites a pest error into a `SyntaxError` in the language's own terms.
pub(crate) fn syntax_error(source: &str, error: pest::error::Error<Rule>) -> SyntaxError {
    let pos = match error.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let (found, span) = token_at(source, pos);

    // An unclosed delimiter shows at the end of the file: point at the opener.
    if pos >= source.trim_end().len()
        && let Some((open, at)) = unclosed_delimiter(source)
    {
        let close = match open {
            '(' => ')',
            '[' => ']',
            _ => '}',
        };
        return SyntaxError::Unclosed {
            open,
            close,
            span: Span::new(at, at + 1),
        };
    }
    // An unterminated string: a `"` with no partner on its line.
    if let Some(at) = unterminated_string(source, pos) {
        let line_end = source[at..].find('\n').map_or(source.len(), |n| at + n);
        return SyntaxError::UnterminatedString {
            span: Span::new(at, line_end),
        };
    }

    let positives: Vec<Rule> = match &error.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        pest::error::ErrorVariant::CustomError { .. } => Vec::new(),
    };
    let wants_name = positives
        .iter()
        .any(|r| matches!(r, Rule::name | Rule::ident));
    if wants_name && is_keyword(&found) {
        return SyntaxError::ReservedWord { word: found, span };
    }

    let mut expected: Vec<&str> = positives.iter().filter_map(|r| describe(*r)).collect();
    expected.sort();
    expected.dedup();
    let expected = join_alternatives(&expected);
    let found_text = if found.is_empty() {
        "end of file".to_string()
    } else if found == "\n" || found == "\r\n" {
        "end of line".to_string()
    } else {
        format!("`{found}`")
    };
    let help = help_for(&positives, &found);
    SyntaxError::Unexpected {
        label: format!("expected {expected} here"),
        expected,
        found: found_text,
        help,
        span,
    }
}

fn join_alternatives(items: &[&str]) -> String {
    match items {
        [] => "something else".to_string(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {}", init.join(", "), last),
    }
}

fn help_for(positives: &[Rule], found: &str) -> String {
    let has = |r: Rule| positives.contains(&r);
    if has(Rule::kw_robot) && has(Rule::kw_task) {
        return "a file is a list of items: `robot`, `endpoint`, `let`, `def`, `task` and `world`"
            .to_string();
    }
    if has(Rule::word) || has(Rule::clause) {
        return "after a value comes another property, such as `stiffness 100 N/m`, or the end of the line".to_string();
    }
    if has(Rule::unit) || has(Rule::unit_word) {
        return "units are written right after the number with no spaces inside, e.g. `10 N*s/m`"
            .to_string();
    }
    if has(Rule::expr) || has(Rule::value) || has(Rule::quantity) {
        return "a value is a quantity such as `0.5 m`, a vector such as `(0.4 m, 0.2 m)`, a name or an arithmetic expression".to_string();
    }
    if found.starts_with('\n') || found.is_empty() {
        return "the statement is incomplete; finish it or remove it".to_string();
    }
    "each line in a block is `head [name] [value] {property value}`; see docs/language.md"
        .to_string()
}

/// The token starting at `pos`: a word, a number, a line break or one character.
fn token_at(source: &str, pos: usize) -> (String, Span) {
    let rest = &source[pos.min(source.len())..];
    let mut chars = rest.char_indices();
    let Some((_, first)) = chars.next() else {
        return (String::new(), Span::new(source.len(), source.len()));
    };
    let len = if first.is_alphanumeric() || first == '_' {
        rest.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.'))
            .unwrap_or(rest.len())
    } else if first == '\r' && rest.starts_with("\r\n") {
        2
    } else {
        first.len_utf8()
    };
    let text = &rest[..len];
    // A line break is shown as a zero-width label at the end of the line.
    if text == "\n" || text == "\r\n" {
        return (text.to_string(), Span::new(pos, pos));
    }
    (text.to_string(), Span::new(pos, pos + len))
}

/// The innermost delimiter left open at the end of the file, ignoring
/// comments and strings.
fn unclosed_delimiter(source: &str) -> Option<(char, usize)> {
    let mut stack = Vec::new();
    let mut in_string = false;
    let mut in_comment = false;
    let mut prev = '\0';
    for (i, c) in source.char_indices() {
        if in_comment {
            if c == '\n' {
                in_comment = false;
            }
        } else if in_string {
            if (c == '"' && prev != '\\') || c == '\n' {
                in_string = false;
            }
        } else {
            match c {
                '"' => in_string = true,
                '/' if prev == '/' => in_comment = true,
                '(' | '[' | '{' => stack.push((c, i)),
                ')' | ']' | '}' => {
                    stack.pop();
                }
                _ => {}
            }
        }
        prev = if prev == '\\' && c == '\\' { '\0' } else { c };
    }
    stack.pop()
}

/// A `"` on the error's line that opens a string never closed on that line.
fn unterminated_string(source: &str, pos: usize) -> Option<usize> {
    let line_start = source[..pos.min(source.len())]
        .rfind('\n')
        .map_or(0, |n| n + 1);
    let line_end = source[line_start..]
        .find('\n')
        .map_or(source.len(), |n| line_start + n);
    let line = &source[line_start..line_end];
    let mut open = None;
    let mut prev = '\0';
    for (i, c) in line.char_indices() {
        if open.is_none() && c == '/' && prev == '/' {
            break;
        }
        if c == '"' && prev != '\\' {
            open = if open.is_some() {
                None
            } else {
                Some(line_start + i)
            };
        }
        prev = c;
    }
    open
}
