//! Rendering diagnostics: miette's graphical report for people, one JSON
//! object per diagnostic for tools.

use std::io::IsTerminal;

use imp_compiler::{Diag, line_column};
use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, NamedSource};

/// How diagnostics are printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MessageFormat {
    /// Rendered reports with source excerpts (no colour when not a terminal).
    Human,
    /// One JSON object per line: code, severity, message, file, line, column, span, help.
    Json,
}

/// The width reports are wrapped at when stderr is not a terminal, so that
/// golden files do not depend on the terminal.
pub const FIXED_WIDTH: usize = 100;

/// Renders one diagnostic as a human-readable report.
pub fn human(diag: &Diag, file: &str, source: &str) -> String {
    let colour = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    let theme = if colour {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let width = if colour {
        terminal_width().unwrap_or(FIXED_WIDTH)
    } else {
        FIXED_WIDTH
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(width)
        .with_links(false);
    let report = miette::Report::new(diag.clone())
        .with_source_code(NamedSource::new(file, source.to_string()));
    let mut out = String::new();
    // Rendering into a String cannot fail.
    let _ = handler.render_report(&mut out, report.as_ref());
    out
}

fn terminal_width() -> Option<usize> {
    std::env::var("COLUMNS").ok()?.parse().ok()
}

/// Renders one diagnostic as a single-line JSON object.
pub fn json(diag: &Diag, file: &str, source: &str) -> String {
    let span = diag.span();
    let (line, column) = line_column(source, span.start);
    let labels: Vec<serde_json::Value> = diag
        .labels()
        .into_iter()
        .flatten()
        .map(|l| {
            serde_json::json!({
                "label": l.label(),
                "start": l.offset(),
                "end": l.offset() + l.len(),
            })
        })
        .collect();
    let severity = if diag.is_error() { "error" } else { "warning" };
    serde_json::json!({
        "code": diag.code().map(|c| c.to_string()),
        "severity": severity,
        "message": diag.to_string(),
        "file": file,
        "line": line,
        "column": column,
        "span": { "start": span.start, "end": span.end },
        "help": diag.help().map(|h| h.to_string()),
        "labels": labels,
    })
    .to_string()
}
