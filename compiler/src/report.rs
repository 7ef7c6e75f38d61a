//! Diagnostics as both front ends show them — the `imp` command line and the Python
//! package (`imp_robot`) call these, so that the two never drift apart: the record of
//! a diagnostic with the keys of `imp check --message-format json`, the closing line
//! of a check, and (feature `render`) the graphical report miette draws.
//!
//! Text in, text out: nothing here reads or writes anything.

use miette::Diagnostic;
use serde::Serialize;

use crate::{Diag, LineIndex};

/// A file's text beside its name and its line index, built once: every record and
/// report of the file's diagnostics finds its place through the one index, so that
/// rendering a file's diagnostics is linear in their number (one index per
/// diagnostic, or miette's scan from the start of the file per snippet, would make it
/// quadratic).
pub struct SourceFile<'a> {
    name: &'a str,
    text: &'a str,
    lines: LineIndex,
    /// Whether the text holds a carriage return: miette counts a lone `\r` as a line
    /// break, which the index (of `\n`) does not, so such a text is read whole.
    carriage_return: bool,
}

impl<'a> SourceFile<'a> {
    /// Indexes `text`, the contents of the file `name`: one pass over its bytes.
    pub fn new(name: &'a str, text: &'a str) -> Self {
        SourceFile {
            name,
            text,
            lines: LineIndex::new(text),
            carriage_return: text.contains('\r'),
        }
    }

    /// The file name as the user gave it.
    pub fn name(&self) -> &'a str {
        self.name
    }

    /// The file's text.
    pub fn text(&self) -> &'a str {
        self.text
    }

    /// The 1-based line of byte `offset` (clamped to the text).
    pub fn line(&self, offset: usize) -> usize {
        self.lines.line(offset)
    }

    /// The 1-based line and column (in characters) of byte `offset`.
    pub fn line_column(&self, offset: usize) -> (usize, usize) {
        self.lines.line_column(self.text, offset)
    }

    /// The record of `diag`, a diagnostic of this file.
    pub fn record(&self, diag: &Diag) -> Record {
        Record::placed(diag, self)
    }

    /// The length in bytes of the line holding byte `offset`, without its `\n`.
    fn line_len(&self, offset: usize) -> usize {
        let offset = offset.min(self.text.len());
        let line = self.lines.line(offset);
        let start = self.lines.start(line);
        let end = if line < self.lines.count() {
            self.lines.start(line + 1) - 1
        } else {
            self.text.len()
        };
        end - start
    }
}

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
    /// The record of `diag`, found in `source` (the text of `file`). This indexes
    /// the file's lines for the one diagnostic: for several, make one
    /// [`SourceFile`] and call [`SourceFile::record`].
    pub fn of(diag: &Diag, file: &str, source: &str) -> Self {
        SourceFile::new(file, source).record(diag)
    }

    /// The record of `diag`, placed by `file`'s line index.
    fn placed(diag: &Diag, file: &SourceFile) -> Self {
        let span = diag.span();
        let (line, column) = file.lines.line_column(file.text, span.start);
        Self {
            code: diag.code().map(|c| c.to_string()),
            column,
            file: file.name.to_string(),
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
    SourceFile::new("", source).touches_long_line(diag)
}

impl SourceFile<'_> {
    /// Whether any line that the span or a label of `diag` touches is longer than
    /// [`MAX_SNIPPET_LINE`].
    pub fn touches_long_line(&self, diag: &Diag) -> bool {
        let span = diag.span();
        std::iter::once((span.start, span.end))
            .chain(
                diag.labels()
                    .into_iter()
                    .flatten()
                    .map(|l| (l.offset(), l.offset() + l.len())),
            )
            .any(|(a, b)| {
                self.line_len(a) > MAX_SNIPPET_LINE || self.line_len(b) > MAX_SNIPPET_LINE
            })
    }
}

/// `diag` drawn by `handler` with the snippet of `source` it points at; on a line
/// too long to quote (see [`MAX_SNIPPET_LINE`]), the report without a snippet and a
/// line naming the place, `  --> file:line:column (the line is too long to quote)`.
/// This indexes the file's lines for the one diagnostic: for several, make one
/// [`SourceFile`] and call [`SourceFile::render`].
#[cfg(feature = "render")]
pub fn render(
    handler: &miette::GraphicalReportHandler,
    diag: &Diag,
    file: &str,
    source: &str,
) -> String {
    SourceFile::new(file, source).render(handler, diag)
}

#[cfg(feature = "render")]
impl SourceFile<'_> {
    /// `diag`, a diagnostic of this file, drawn by `handler` as [`render`] draws it.
    pub fn render(&self, handler: &miette::GraphicalReportHandler, diag: &Diag) -> String {
        let mut out = String::new();
        if self.touches_long_line(diag) {
            let (line, column) = self.lines.line_column(self.text, diag.span().start);
            // Rendering into a String cannot fail.
            let _ = handler.render_report(&mut out, diag);
            out.push_str(&format!(
                "  --> {}:{line}:{column} (the line is too long to quote)\n",
                self.name
            ));
            return out;
        }
        let _ = handler.render_report(&mut out, &WithSource { diag, file: self });
        out
    }
}

/// A diagnostic with its file as its source code, for miette's renderer (what
/// `miette::Report::with_source_code` does, without copying the text).
#[cfg(feature = "render")]
struct WithSource<'a> {
    diag: &'a Diag,
    file: &'a SourceFile<'a>,
}

#[cfg(feature = "render")]
impl std::fmt::Debug for WithSource<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self.diag, f)
    }
}

#[cfg(feature = "render")]
impl std::fmt::Display for WithSource<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self.diag, f)
    }
}

#[cfg(feature = "render")]
impl std::error::Error for WithSource<'_> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(self.diag)
    }
}

#[cfg(feature = "render")]
impl Diagnostic for WithSource<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn std::fmt::Display + 'b>> {
        self.diag.code()
    }
    fn severity(&self) -> Option<miette::Severity> {
        self.diag.severity()
    }
    fn help<'b>(&'b self) -> Option<Box<dyn std::fmt::Display + 'b>> {
        self.diag.help()
    }
    fn url<'b>(&'b self) -> Option<Box<dyn std::fmt::Display + 'b>> {
        self.diag.url()
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(self.file)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        self.diag.labels()
    }
    fn related<'b>(&'b self) -> Option<Box<dyn Iterator<Item = &'b dyn Diagnostic> + 'b>> {
        self.diag.related()
    }
    fn diagnostic_source(&self) -> Option<&dyn Diagnostic> {
        self.diag.diagnostic_source()
    }
}

/// The snippets miette draws, read through the line index: the span is looked up in
/// a window of whole lines around it (the context miette asks for and one line
/// more on each side), which miette then reads as it would the whole text, so the
/// snippet is the same and costs the window, not the file.
impl miette::SourceCode for SourceFile<'_> {
    fn read_span<'b>(
        &'b self,
        span: &miette::SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'b> + 'b>, miette::MietteError> {
        let end = span.offset().saturating_add(span.len());
        let (first, skipped, window) = if self.carriage_return || end > self.text.len() {
            (0, 0, self.text)
        } else {
            // Lines are 1-based in the index; `skipped` lines precede the window.
            let skipped = (self.lines.line(span.offset()) - 1)
                .saturating_sub(context_lines_before.saturating_add(1));
            let first = self.lines.start(skipped + 1);
            let last_line = self
                .lines
                .line(end)
                .saturating_add(context_lines_after)
                .saturating_add(2);
            let last = if last_line <= self.lines.count() {
                self.lines.start(last_line)
            } else {
                self.text.len()
            };
            (first, skipped, &self.text[first..last])
        };
        let inner = miette::SourceSpan::new((span.offset() - first).into(), span.len());
        let contents = window.read_span(&inner, context_lines_before, context_lines_after)?;
        let data: &'b [u8] = contents.data();
        let found = contents.span();
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.name.to_string(),
            data,
            miette::SourceSpan::new((found.offset() + first).into(), found.len()),
            contents.line() + skipped,
            contents.column(),
            contents.line_count() + skipped,
        )))
    }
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

    /// A text with short and empty lines, a multi-byte character and no final
    /// newline, for the snippet tests.
    const LINES: &str = "robot r = planar {\n    link a length 1 kg mass 1 kg\n\n    link b length 0.5 m, mass 1 kg\n}\n// ç é\n\ntask t {\n    damper d 4 N/m\n}";

    #[test]
    fn the_line_index_reads_the_snippets_miette_reads_from_the_whole_text() {
        use miette::SourceCode;
        let file = SourceFile::new("t.imp", LINES);
        let ends: Vec<usize> = (0..=LINES.len())
            .filter(|i| LINES.is_char_boundary(*i))
            .collect();
        for (k, &start) in ends.iter().enumerate() {
            for &end in &ends[k..] {
                let span = miette::SourceSpan::new(start.into(), end - start);
                for context in [0, 1, 2, 3] {
                    let whole = LINES.read_span(&span, context, context);
                    let indexed = file.read_span(&span, context, context);
                    match (whole, indexed) {
                        (Ok(w), Ok(i)) => {
                            let what = format!("span {start}..{end}, context {context}");
                            assert_eq!(w.data(), i.data(), "{what}");
                            assert_eq!(w.span(), i.span(), "{what}");
                            assert_eq!(w.line(), i.line(), "{what}");
                            assert_eq!(w.column(), i.column(), "{what}");
                            assert_eq!(w.line_count(), i.line_count(), "{what}");
                            assert_eq!(i.name(), Some("t.imp"));
                        }
                        (Err(_), Err(_)) => {}
                        (w, i) => panic!(
                            "span {start}..{end}, context {context}: whole {:?}, indexed {:?}",
                            w.is_ok(),
                            i.is_ok()
                        ),
                    }
                }
            }
        }
    }

    #[test]
    fn one_file_places_every_record_as_a_record_alone_does() {
        let diags = crate::compile(LINES, "t.imp", &crate::NoFiles).diags;
        assert!(diags.len() >= 2, "{diags:?}");
        let file = SourceFile::new("t.imp", LINES);
        for d in &diags {
            let record = file.record(d);
            assert_eq!(record, Record::of(d, "t.imp", LINES));
            assert_eq!(
                (record.line, record.column),
                crate::line_column(LINES, d.span().start)
            );
        }
    }

    /// What the renderer drew before the line index: miette's own report with the
    /// whole text as its named source.
    #[cfg(feature = "render")]
    fn rendered_by_miette(diag: &Diag, file: &str, source: &str) -> String {
        let mut out = String::new();
        let report = miette::Report::new(diag.clone())
            .with_source_code(miette::NamedSource::new(file, source.to_string()));
        let _ = plain_handler(PLAIN_WIDTH).render_report(&mut out, report.as_ref());
        out
    }

    #[cfg(feature = "render")]
    #[test]
    fn reports_drawn_through_the_index_are_miettes_own() {
        let mut sources = vec![LINES.to_string(), LINES.replace('\n', "\r\n")];
        sources.push(format!("{}\n", "// filler\n".repeat(40)) + LINES);
        for source in &sources {
            let diags = crate::compile(source, "t.imp", &crate::NoFiles).diags;
            assert!(!diags.is_empty());
            let file = SourceFile::new("t.imp", source);
            for d in &diags {
                assert_eq!(
                    file.render(&plain_handler(PLAIN_WIDTH), d),
                    rendered_by_miette(d, "t.imp", source)
                );
            }
        }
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
