//! The command line's own errors (E1201–E1229): usage and input/output. They are
//! rendered like every other diagnostic (`report`), in JSON too where a command
//! has `--message-format`. Codes are never renumbered or reused.

use miette::Diagnostic;
use thiserror::Error;

/// The name a write error gives standard output.
pub const STDOUT: &str = "standard output";

/// A usage or IO error of `imp` itself (exit status 2 unless said otherwise).
#[derive(Debug, Error, Diagnostic)]
pub enum CliError {
    /// The command line cannot be parsed: an unknown flag, a missing argument, a
    /// value of the wrong type (the message is clap's).
    #[error("{message}")]
    #[diagnostic(code(E1201))]
    Usage {
        message: String,
        #[help]
        help: Option<String>,
    },

    /// A file cannot be read.
    #[error("cannot read `{path}`: {reason}")]
    #[diagnostic(code(E1202), help("check the path and that the file is readable"))]
    Read { path: String, reason: String },

    /// A file is not UTF-8 text.
    #[error("`{path}` is not UTF-8 text (invalid byte at offset {offset})")]
    #[diagnostic(code(E1203), help("save the file as UTF-8"))]
    NotUtf8 { path: String, offset: usize },

    /// A file, or standard output, cannot be written (a missing directory, no
    /// permission, a full disk).
    #[error("cannot write `{path}`: {reason}")]
    #[diagnostic(
        code(E1204),
        help("check that the directory exists and is writable and that the disk is not full")
    )]
    Write { path: String, reason: String },

    /// `--task` names no task of the file.
    #[error("`{file}` has no task `{task}`")]
    #[diagnostic(code(E1205))]
    NoSuchTask {
        file: String,
        task: String,
        #[help]
        help: String,
    },

    /// The file has several tasks and no `--task` chose one.
    #[error("`{file}` has several tasks: {tasks}")]
    #[diagnostic(code(E1206), help("choose one with `--task NAME`"))]
    SeveralTasks { file: String, tasks: String },

    /// The file has no task at all (exit status 1: the input is at fault).
    #[error("`{file}` has no task")]
    #[diagnostic(
        code(E1207),
        help("declare one: `task NAME {{ … }}` with a `world` and at least one phase")
    )]
    NoTask { file: String },

    /// `imp explain` was given a code no diagnostic has.
    #[error("no diagnostic has the code `{code}`")]
    #[diagnostic(code(E1208), help("`imp explain` with no code lists every code"))]
    UnknownCode { code: String },

    /// `imp compile` was asked to write its program over its own source.
    #[error("`{path}` is the input: writing the program there would destroy the task")]
    #[diagnostic(code(E1209))]
    OverwriteInput {
        path: String,
        #[help]
        help: String,
    },

    /// A flag's value has the wrong shape or unit (`--gravity 1,2`, `--q 30 kg`).
    #[error("{message}")]
    #[diagnostic(code(E1210))]
    BadValue {
        message: String,
        #[help]
        help: String,
    },

    /// A computed result is not a finite number (exit status 1).
    #[error("{what} is not finite at this state")]
    #[diagnostic(
        code(E1211),
        help(
            "the joint values are too large for the model's arithmetic; give positions and velocities of a physical size"
        )
    )]
    NotFinite { what: String },

    /// `imp plot` cannot draw the figure for this task (exit status 1).
    #[error("cannot plot the task: {message}")]
    #[diagnostic(
        code(E1212),
        help("check the task runs with `imp run`, and the flags given to `imp plot`")
    )]
    Plot { message: String },
}

impl CliError {
    /// A write error on `path` (standard output is [`STDOUT`]).
    pub fn write(path: impl std::fmt::Display, error: &std::io::Error) -> Self {
        Self::Write {
            path: path.to_string(),
            reason: reason(error),
        }
    }

    /// A read error on `path`.
    pub fn read(path: impl std::fmt::Display, error: &std::io::Error) -> Self {
        Self::Read {
            path: path.to_string(),
            reason: reason(error),
        }
    }

    /// The exit status this error ends the command with.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::NoTask { .. } | Self::NotFinite { .. } | Self::Plot { .. } => 1,
            _ => 2,
        }
    }
}

/// The operating system's reason, in lower case and without the `(os error N)`.
pub fn reason(error: &dyn std::error::Error) -> String {
    let text = error.to_string();
    let text = match text.find(" (os error") {
        Some(at) => &text[..at],
        None => &text,
    };
    let mut chars = text.chars();
    match chars.next() {
        Some(first) => first.to_lowercase().chain(chars).collect(),
        None => "unknown error".to_string(),
    }
}
