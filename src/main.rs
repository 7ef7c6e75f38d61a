//! The `imp` command line: parses flags, calls the libraries, prints.
//!
//! This is the only code in the workspace that reads files, writes files or
//! prints, and it prints only through `report`, which checks every write.
//! Exit codes: 0 success, 1 the input has errors, 2 usage or IO error, 141 the
//! reader closed standard output.

// `println!` and friends panic when the write fails (a full disk, a closed pipe):
// everything goes through `report::out` and `report::err` instead.
#![deny(clippy::print_stdout, clippy::print_stderr, clippy::dbg_macro)]

mod error;
mod inspect;
mod plot;
mod report;
mod run;
mod serve;
mod study;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

use error::CliError;
use report::MessageFormat;

mod explanations {
    include!(concat!(env!("OUT_DIR"), "/explanations.rs"));
}

/// imp: robot tasks as sums of impedances (after Hogan, "Impedance Control of
/// Industrial Robots").
#[derive(Parser)]
#[command(name = "imp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check task files: syntax, names, units and structure. Exit 0 when clean
    /// (warnings allowed), 1 when errors were found, 2 on a usage or IO error.
    Check {
        /// The `.imp` files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// How to print diagnostics.
        #[arg(long, value_enum, default_value = "human")]
        message_format: MessageFormat,
    },
    /// Compile a task to a program (RON): check it, derive its gains and prove
    /// what can be proved before anything moves.
    Compile {
        /// The `.imp` file.
        file: PathBuf,
        /// Where to write the program (default: FILE with the extension `.ron`).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Print every derived value with its rule, inputs and equation, and the certificates.
        #[arg(long)]
        explain: bool,
        /// The task to compile, when the file has several.
        #[arg(long)]
        task: Option<String>,
        /// How to print diagnostics.
        #[arg(long, value_enum, default_value = "human")]
        message_format: MessageFormat,
    },
    /// Print the long explanation of a diagnostic code, e.g. `imp explain E0301`.
    Explain {
        /// The code (E0301, W0401, …); without one, list all codes.
        code: Option<String>,
    },
    /// Format task files in the canonical layout, in place; comments are kept.
    Fmt {
        /// The `.imp` files to format.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Do not write: exit 1 if any file is not formatted, naming it.
        #[arg(long)]
        check: bool,
    },
    /// Simulate a task on imp's own arm and print what happened in each phase.
    Run(run::RunArgs),
    /// Draw the paper's figures for a task: potential, trajectory, gyration, time series.
    Plot(plot::PlotArgs),
    /// Run a task's controller as a process driving an external plant (JSON lines on stdin/stdout).
    Serve(serve::ServeArgs),
    /// Print kinematics and dynamics of a robot at a joint state.
    Inspect(inspect::InspectArgs),
    /// Run a task many times under perturbations and report how each phase fares.
    Study(study::StudyArgs),
    /// Print a shell completion script, e.g. `imp completions bash > imp.bash`.
    Completions {
        /// The shell to generate completions for.
        shell: clap_complete::Shell,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage(&e),
    };
    match cli.command {
        Command::Check {
            files,
            message_format,
        } => check(&files, message_format),
        Command::Compile {
            file,
            output,
            explain,
            task,
            message_format,
        } => compile(
            &file,
            output.as_deref(),
            explain,
            task.as_deref(),
            message_format,
        ),
        Command::Explain { code } => explain(code.as_deref()),
        Command::Fmt { files, check } => fmt(&files, check),
        Command::Run(args) => run::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Study(args) => study::run(args),
        Command::Completions { shell } => {
            // Generated into memory: clap_complete panics on a failed write.
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "imp", &mut script);
            match report::out(&String::from_utf8_lossy(&script)) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
    }
}

/// Prints what clap found: help and version on stdout (exit 0), anything else
/// as the usage error E1201 (exit 2).
fn usage(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    let text = e.render().to_string();
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        return match report::out(&text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(code) => code,
        };
    }
    // clap's text is `error: MESSAGE` and then tips and the usage: the message
    // becomes the diagnostic's, the rest its help.
    let text = text.trim();
    let (first, rest) = text.split_once('\n').unwrap_or((text, ""));
    let message = first.trim().trim_start_matches("error:").trim().to_string();
    let help: Vec<&str> = rest
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| l.trim_start_matches("tip:").trim())
        .collect();
    let help = (!help.is_empty()).then(|| help.join("\n"));
    let message = if message.is_empty() {
        "the command line is not valid".to_string()
    } else {
        message
    };
    report::fail(&CliError::Usage { message, help })
}

/// Reads a source file as UTF-8 text.
fn read_text(path: &Path) -> Result<String, CliError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| CliError::read(&name, &e))?;
    String::from_utf8(bytes).map_err(|e| CliError::NotUtf8 {
        path: name.to_string(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// Reads a source file, or reports why it cannot be read.
fn read_source(path: &Path) -> Option<String> {
    read_text(path).map_err(|e| report::fail(&e)).ok()
}

fn check(files: &[PathBuf], format: MessageFormat) -> ExitCode {
    let mut io_error = false;
    let mut any_errors = false;
    for path in files {
        let name = path.display().to_string();
        let source = match read_text(path) {
            Ok(source) => source,
            Err(e) => {
                let code = report::fail_as(&e, format, Some(&name));
                if code != ExitCode::from(2) {
                    return code;
                }
                io_error = true;
                continue;
            }
        };
        let diags = imp_compiler::compile(&source, &name, &FsFiles).diags;
        let errors = diags.iter().filter(|d| d.is_error()).count();
        let warnings = diags.len() - errors;
        any_errors |= errors > 0;
        if let Err(code) = print_diagnostics(&diags, &name, &source, format) {
            return code;
        }
        if format == MessageFormat::Human {
            report::err(&format!(
                "{}\n",
                imp_compiler::report::summary_line(&name, errors, warnings)
            ));
        }
    }
    if io_error {
        ExitCode::from(2)
    } else if any_errors {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// Files a task names, read from the file system.
struct FsFiles;

impl imp_compiler::Files for FsFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// Prints diagnostics: rendered on stderr, or one JSON object per line on stdout.
///
/// # Errors
///
/// The exit code to stop with when stdout cannot be written.
fn print_diagnostics(
    diags: &[imp_compiler::Diag],
    name: &str,
    source: &str,
    format: MessageFormat,
) -> Result<(), ExitCode> {
    let mut text = String::new();
    // One line index for the file, whatever the number of diagnostics.
    let file = imp_compiler::report::SourceFile::new(name, source);
    for d in diags {
        match format {
            MessageFormat::Human => text.push_str(&report::human(d, &file)),
            MessageFormat::Json => {
                text.push_str(&report::json(d, &file));
                text.push('\n');
            }
        }
    }
    match format {
        MessageFormat::Human => report::err(&text),
        MessageFormat::Json => report::out(&text)?,
    }
    Ok(())
}

fn compile(
    path: &Path,
    output: Option<&Path>,
    explain: bool,
    task: Option<&str>,
    format: MessageFormat,
) -> ExitCode {
    let name = path.display().to_string();
    let source = match read_text(path) {
        Ok(source) => source,
        Err(e) => return report::fail_as(&e, format, Some(&name)),
    };
    let out = output.map_or_else(|| path.with_extension("ron"), Path::to_path_buf);
    if same_file(path, &out) {
        let default = path.with_extension("ron");
        let help = if same_file(path, &default) {
            "name the program's file with `-o FILE.ron`".to_string()
        } else {
            format!(
                "name the program's file with `-o FILE.ron`, or leave `-o` out to write `{}`",
                default.display()
            )
        };
        let error = CliError::OverwriteInput {
            path: name.clone(),
            help,
        };
        return report::fail_as(&error, format, Some(&name));
    }
    let compiled = imp_compiler::compile(&source, &name, &FsFiles);
    if let Err(code) = print_diagnostics(&compiled.diags, &name, &source, format) {
        return code;
    }
    if compiled.has_errors() {
        let errors = compiled.diags.iter().filter(|d| d.is_error()).count();
        let warnings = compiled.diags.len() - errors;
        if format == MessageFormat::Human {
            report::err(&format!(
                "{}\n",
                imp_compiler::report::summary_line(&name, errors, warnings)
            ));
        }
        return ExitCode::from(1);
    }
    let program = match choose_task(&name, compiled.programs, task) {
        Ok(p) => p,
        Err(e) => return report::fail_as(&e, format, Some(&name)),
    };
    if let Err(e) = write_file(&out, program.to_ron().as_bytes()) {
        return report::fail_as(&e, format, Some(&name));
    }
    if explain && let Err(code) = report::out(&imp_compiler::explain::explain(&program)) {
        return code;
    }
    report::err(&format!("{name}: wrote {}\n", out.display()));
    ExitCode::SUCCESS
}

/// Whether two paths name one file: equal after resolving, or the same inode.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        // `b` does not exist yet, so it is not `a`.
        _ => a == b,
    }
}

/// Writes `bytes` to the file at `path`, naming it in the error.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes).map_err(|e| CliError::write(path.display(), &e))
}

/// The program of the task asked for, or of the only task.
fn choose_task(
    name: &str,
    programs: Vec<imp_runtime::program::Program>,
    task: Option<&str>,
) -> Result<imp_runtime::program::Program, CliError> {
    let names: Vec<String> = programs.iter().map(|p| format!("`{}`", p.task)).collect();
    let names = names.join(", ");
    match task {
        Some(t) => programs
            .into_iter()
            .find(|p| p.task == t)
            .ok_or_else(|| CliError::NoSuchTask {
                file: name.to_string(),
                task: t.to_string(),
                help: if names.is_empty() {
                    "the file declares no task".to_string()
                } else {
                    format!("its tasks are: {names}")
                },
            }),
        None => {
            let mut programs = programs.into_iter();
            match (programs.next(), programs.next()) {
                (Some(only), None) => Ok(only),
                (None, _) => Err(CliError::NoTask {
                    file: name.to_string(),
                }),
                (Some(_), Some(_)) => Err(CliError::SeveralTasks {
                    file: name.to_string(),
                    tasks: names,
                }),
            }
        }
    }
}

fn explain(code: Option<&str>) -> ExitCode {
    let all = explanations::EXPLANATIONS;
    let text = match code {
        None => {
            let mut list = String::new();
            for (code, text) in all {
                let title = text.lines().next().unwrap_or("").trim_start_matches("# ");
                let title = title
                    .strip_prefix(code)
                    .map_or(title, |t| t.trim_start_matches(':').trim_start());
                list.push_str(&format!("{code}  {title}\n"));
            }
            list
        }
        Some(code) => {
            let wanted = code.trim().to_ascii_uppercase();
            match all.iter().find(|(c, _)| *c == wanted) {
                Some((_, text)) => text.to_string(),
                None => {
                    return report::fail(&CliError::UnknownCode {
                        code: code.to_string(),
                    });
                }
            }
        }
    };
    match report::out(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

fn fmt(files: &[PathBuf], check_only: bool) -> ExitCode {
    let mut status = 0u8;
    for path in files {
        let Some(source) = read_source(path) else {
            status = 2;
            continue;
        };
        let name = path.display().to_string();
        match imp_grammar::format::format_source(&source) {
            Ok(formatted) if formatted == source => {}
            Ok(_) if check_only => {
                report::err(&format!("{name}: not formatted (run `imp fmt {name}`)\n"));
                status = status.max(1);
            }
            Ok(formatted) => {
                if let Err(e) = write_file(path, formatted.as_bytes()) {
                    report::fail(&e);
                    status = 2;
                }
            }
            Err(e) => {
                // The file is left as it is.
                let diag = imp_compiler::Diag::Syntax(e);
                let file = imp_compiler::report::SourceFile::new(&name, &source);
                report::err(&report::human(&diag, &file));
                status = status.max(1);
            }
        }
    }
    ExitCode::from(status)
}
