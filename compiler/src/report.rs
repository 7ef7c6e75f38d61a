//! Diagnostics as both front ends show them — the `imp` command line and the Python
//! package (`imp_robot`) call these, so that the two never drift apart: the record of
//! a diagnostic with the keys of `imp check --message-format json`, the closing line
//! of a check, and (feature `render`) the graphical report miette draws.
//!
//! Text in, text out: nothing here reads or writes anything.

use miette::Diagnostic;
use serde::Serialize;

use crate::{Diag, line_column};

/// One diagnostic for tools: what `imp check --message-format json` prints a line
/// of, and what `imp_robot.check` returns a dict of. Fields are in the order the
/// JSON has them (alphabetical).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Record {
    /// The stable code, e.g. `E0301`.
    pub code: Option<String>,
    /// 1-based column of the span's start, in characters.
    pub column: usize,
    /// The file name as the user gave it (`<string>` for source text).
    pub file: String,
    pub help: Option<String>,
    pub labels: Vec<Label>,
    /// 1-based line of the span's start.
    pub line: usize,
    pub message: String,
    /// `error` or `warning`.
    pub severity: &'static str,
    pub span: Span,
}

/// A labelled byte range of the source.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Label {
    pub end: usize,
    pub label: Option<String>,
    pub start: usize,
}

/// Byte offsets into the source, end exclusive.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Span {
    pub end: usize,
    pub start: usize,
}

impl Record {
    /// The record of `diag`, found in `source` (the text of `file`).
    pub fn of(diag: &Diag, file: &str, source: &str) -> Self {
        let span = diag.span();
        let (line, column) = line_column(source, span.start);
        Self {
            code: diag.code().map(|c| c.to_string()),
            column,
            file: file.to_string(),
            help: diag.help().map(|h| h.to_string()),
            labels: diag
                .labels()
                .into_iter()
                .flatten()
                .map(|l| Label {
                    end: l.offset() + l.len(),
                    label: l.label().map(str::to_string),
                    start: l.offset(),
                })
                .collect(),
            line,
            message: diag.to_string(),
            severity: if diag.is_error() { "error" } else { "warning" },
            span: Span {
                end: span.end,
                start: span.start,
            },
        }
    }
}

/// `imp check`'s closing line for a file: `task.imp: ok`, `task.imp: ok, 1 warning`,
/// `task.imp: 2 errors, 1 warning`.
pub fn summary_line(name: &str, errors: usize, warnings: usize) -> String {
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, 0) => format!("{name}: ok"),
        (0, w) => format!("{name}: ok, {}", count(w, "warning")),
        (e, 0) => format!("{name}: {}", count(e, "error")),
        (e, w) => format!("{name}: {}, {}", count(e, "error"), count(w, "warning")),
    }
}

/// The longest source line a snippet is drawn from, in bytes. miette's graphical
/// renderer panics on labels past about column 65,535 ("Formatting argument out of
/// range"), and a snippet of such a line is unreadable anyway: beyond this length
/// the report names the place instead of quoting it.
pub const MAX_SNIPPET_LINE: usize = 4096;

/// Whether any line that the span or a label of `diag` touches is longer than
/// [`MAX_SNIPPET_LINE`].
pub fn touches_long_line(diag: &Diag, source: &str) -> bool {
    let line_len = |offset: usize| {
        let offset = offset.min(source.len());
        let start = source
            .get(..offset)
            .and_then(|s| s.rfind('\n'))
            .map_or(0, |i| i + 1);
        let end = source
            .get(offset..)
            .and_then(|s| s.find('\n'))
            .map_or(source.len(), |i| offset + i);
        end - start
    };
    let span = diag.span();
    std::iter::once((span.start, span.end))
        .chain(
            diag.labels()
                .into_iter()
                .flatten()
                .map(|l| (l.offset(), l.offset() + l.len())),
        )
        .any(|(a, b)| line_len(a) > MAX_SNIPPET_LINE || line_len(b) > MAX_SNIPPET_LINE)
}

/// `diag` drawn by `handler` with the snippet of `source` it points at; on a line
/// too long to quote (see [`MAX_SNIPPET_LINE`]), the report without a snippet and a
/// line naming the place, `  --> file:line:column (the line is too long to quote)`.
#[cfg(feature = "render")]
pub fn render(
    handler: &miette::GraphicalReportHandler,
    diag: &Diag,
    file: &str,
    source: &str,
) -> String {
    let mut out = String::new();
    if touches_long_line(diag, source) {
        let (line, column) = line_column(source, diag.span().start);
        // Rendering into a String cannot fail.
        let _ = handler.render_report(&mut out, diag);
        out.push_str(&format!(
            "  --> {file}:{line}:{column} (the line is too long to quote)\n"
        ));
        return out;
    }
    let report = miette::Report::new(diag.clone())
        .with_source_code(miette::NamedSource::new(file, source.to_string()));
    let _ = handler.render_report(&mut out, report.as_ref());
    out
}

/// The width of reports drawn off a terminal, columns: golden files and Python's
/// `CompileError` text do not depend on a terminal.
pub const PLAIN_WIDTH: usize = 100;

/// The renderer `imp` uses off a terminal, and the Python package always: no
/// colour, `width` columns, no links.
#[cfg(feature = "render")]
pub fn plain_handler(width: usize) -> miette::GraphicalReportHandler {
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .with_width(width)
        .with_links(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closing_line_counts_in_words() {
        assert_eq!(summary_line("a.imp", 0, 0), "a.imp: ok");
        assert_eq!(summary_line("a.imp", 0, 1), "a.imp: ok, 1 warning");
        assert_eq!(summary_line("a.imp", 2, 0), "a.imp: 2 errors");
        assert_eq!(summary_line("a.imp", 1, 3), "a.imp: 1 error, 3 warnings");
    }

    #[test]
    fn a_record_places_the_span_by_line_and_character() {
        // Line 3, after four spaces and `link a length `.
        let source = "// a comment\nrobot r = planar {\n    link a length 1 kg mass 1 kg\n}\n";
        let diags = crate::compile(source, "t.imp", &crate::NoFiles).diags;
        let d = diags
            .iter()
            .find(|d| d.code().is_some_and(|c| c.to_string() == "E0301"))
            .expect("a unit error");
        let r = Record::of(d, "t.imp", source);
        assert_eq!(&source[r.span.start..r.span.end], "1 kg");
        assert_eq!((r.line, r.column), (3, 19));
        assert_eq!(r.severity, "error");
        assert_eq!(r.file, "t.imp");
        assert_eq!(r.code.as_deref(), Some("E0301"));
    }

    #[test]
    fn long_lines_are_named_not_quoted() {
        let source = |comment: usize| {
            format!(
                "task t {{\n    damper d 4 N/m // {}\n}}\n",
                "x".repeat(comment)
            )
        };
        let long = source(MAX_SNIPPET_LINE);
        let diags = crate::compile(&long, "t.imp", &crate::NoFiles).diags;
        let on_the_line: Vec<&Diag> = diags
            .iter()
            .filter(|d| crate::line_of(&long, d.span().start) == 2)
            .collect();
        assert!(!on_the_line.is_empty());
        assert!(on_the_line.iter().all(|d| touches_long_line(d, &long)));
        let short = source(10);
        let diags = crate::compile(&short, "t.imp", &crate::NoFiles).diags;
        assert!(!diags.is_empty());
        assert!(!diags.iter().any(|d| touches_long_line(d, &short)));
    }
}
