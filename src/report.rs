//! Rendering diagnostics (miette's graphical report for people, one JSON object
//! per diagnostic for tools) and the only writes to stdout and stderr: a failed
//! write is an error, never a panic.

use std::io::{IsTerminal, Write};
use std::process::ExitCode;

use imp_compiler::Diag;
use imp_compiler::report::SourceFile;
use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme};

use crate::error::{CliError, STDOUT};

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
pub const FIXED_WIDTH: usize = imp_compiler::report::PLAIN_WIDTH;

/// The exit status of a command whose reader closed its standard output: 128 +
/// SIGPIPE, what a shell reports for a program stopped by a closed pipe.
pub const BROKEN_PIPE: u8 = 141;

/// Writes `text` to standard output and flushes it.
///
/// # Errors
///
/// The exit code to stop with: [`BROKEN_PIPE`], quietly, when the reader has gone
/// (`imp … | head -1`); 2 after reporting E1204 for any other failure (a full disk).
pub fn out(text: &str) -> Result<(), ExitCode> {
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) => Err(stdout_failed(&e)),
    }
}

/// The exit code for a failed write to standard output, reported (E1204) unless
/// the pipe was closed.
pub fn stdout_failed(error: &std::io::Error) -> ExitCode {
    if error.kind() == std::io::ErrorKind::BrokenPipe {
        ExitCode::from(BROKEN_PIPE)
    } else {
        fail(&CliError::write(STDOUT, error))
    }
}

/// Writes `text` to standard error. A failure is ignored: there is nowhere left
/// to report it, and the exit status still says how the command went.
pub fn err(text: &str) {
    let mut stderr = std::io::stderr().lock();
    let _ = stderr
        .write_all(text.as_bytes())
        .and_then(|()| stderr.flush());
}

/// Reports a CLI error on standard error; returns the exit code it ends with.
pub fn fail(error: &CliError) -> ExitCode {
    err(&render(error));
    ExitCode::from(error.exit_code())
}

/// Reports any diagnostic without source (a run, robot or program error) on
/// standard error; returns `code`.
pub fn fail_with(error: &dyn Diagnostic, code: u8) -> ExitCode {
    err(&render(error));
    ExitCode::from(code)
}

/// Reports a CLI error in the chosen format: rendered on stderr, or one JSON
/// object on stdout (naming `file` when there is one); returns its exit code.
pub fn fail_as(error: &CliError, format: MessageFormat, file: Option<&str>) -> ExitCode {
    match format {
        MessageFormat::Human => fail(error),
        MessageFormat::Json => match out(&format!("{}\n", json_plain(error, file))) {
            Ok(()) => ExitCode::from(error.exit_code()),
            Err(code) => code,
        },
    }
}

fn handler() -> GraphicalReportHandler {
    let colour = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    if !colour {
        return imp_compiler::report::plain_handler(FIXED_WIDTH);
    }
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode())
        .with_width(terminal_width().unwrap_or(FIXED_WIDTH))
        .with_links(false)
}

/// Renders a diagnostic that has no source text as a human-readable report.
pub fn render(diag: &dyn Diagnostic) -> String {
    let mut out = String::new();
    // Rendering into a String cannot fail.
    let _ = handler().render_report(&mut out, diag);
    out
}

/// Renders one diagnostic of `file` as a human-readable report
/// (`imp_compiler::report::SourceFile::render`, which the Python package shares).
pub fn human(diag: &Diag, file: &SourceFile) -> String {
    file.render(&handler(), diag)
}

fn terminal_width() -> Option<usize> {
    std::env::var("COLUMNS").ok()?.parse().ok()
}

/// Renders one diagnostic as a single-line JSON object: its
/// `imp_compiler::report::Record`, the Python package's `check` dicts.
pub fn json(diag: &Diag, file: &SourceFile) -> String {
    // Strings and whole numbers: this always serializes.
    serde_json::to_string(&file.record(diag)).unwrap_or_default()
}

/// Renders a diagnostic without source as a single-line JSON object with the
/// fields of [`json`] but `line`, `column` and `span`, which it has not (and
/// `file` when it names none).
pub fn json_plain(diag: &dyn Diagnostic, file: Option<&str>) -> String {
    let mut object = serde_json::json!({
        "code": diag.code().map_or_else(String::new, |c| c.to_string()),
        "severity": "error",
        "message": diag.to_string(),
        "help": diag.help().map_or_else(String::new, |h| h.to_string()),
        "labels": [],
    });
    if let (Some(file), Some(map)) = (file, object.as_object_mut()) {
        map.insert("file".to_string(), file.into());
    }
    object.to_string()
}
