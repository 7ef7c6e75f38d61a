//! The `imp` command line: parses flags, calls the libraries, prints.
//!
//! This is the only code in the workspace that reads files, writes files or
//! prints. Exit codes: 0 success, 1 the input has errors, 2 usage or IO error.

mod inspect;
mod plot;
mod report;
mod run;
mod serve;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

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
    /// Print a shell completion script, e.g. `imp completions bash > imp.bash`.
    Completions {
        /// The shell to generate completions for.
        shell: clap_complete::Shell,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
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
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "imp", &mut std::io::stdout());
            ExitCode::SUCCESS
        }
    }
}

/// Reads a source file, or prints why it cannot be read.
fn read_source(path: &Path) -> Option<String> {
    match std::fs::read(path) {
        Ok(bytes) => match String::from_utf8(bytes) {
            Ok(text) => Some(text),
            Err(e) => {
                eprintln!(
                    "error: `{}` is not UTF-8 text (invalid byte at offset {})",
                    path.display(),
                    e.utf8_error().valid_up_to()
                );
                None
            }
        },
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", path.display());
            None
        }
    }
}

fn check(files: &[PathBuf], format: MessageFormat) -> ExitCode {
    let mut io_error = false;
    let mut any_errors = false;
    for path in files {
        let Some(source) = read_source(path) else {
            io_error = true;
            continue;
        };
        let name = path.display().to_string();
        let diags = imp_compiler::compile(&source, &name, &FsFiles).diags;
        let errors = diags.iter().filter(|d| d.is_error()).count();
        let warnings = diags.len() - errors;
        any_errors |= errors > 0;
        for d in &diags {
            match format {
                MessageFormat::Human => eprint!("{}", report::human(d, &name, &source)),
                MessageFormat::Json => println!("{}", report::json(d, &name, &source)),
            }
        }
        if format == MessageFormat::Human {
            eprintln!("{}", summary(&name, errors, warnings));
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

fn print_diagnostics(
    diags: &[imp_compiler::Diag],
    name: &str,
    source: &str,
    format: MessageFormat,
) {
    for d in diags {
        match format {
            MessageFormat::Human => eprint!("{}", report::human(d, name, source)),
            MessageFormat::Json => println!("{}", report::json(d, name, source)),
        }
    }
}

fn compile(
    path: &Path,
    output: Option<&Path>,
    explain: bool,
    task: Option<&str>,
    format: MessageFormat,
) -> ExitCode {
    let Some(source) = read_source(path) else {
        return ExitCode::from(2);
    };
    let name = path.display().to_string();
    let compiled = imp_compiler::compile(&source, &name, &FsFiles);
    print_diagnostics(&compiled.diags, &name, &source, format);
    if compiled.has_errors() {
        let errors = compiled.diags.iter().filter(|d| d.is_error()).count();
        let warnings = compiled.diags.len() - errors;
        if format == MessageFormat::Human {
            eprintln!("{}", summary(&name, errors, warnings));
        }
        return ExitCode::from(1);
    }
    let program = match choose_task(&name, compiled.programs, task) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let out = output.map_or_else(|| path.with_extension("ron"), Path::to_path_buf);
    if let Err(e) = std::fs::write(&out, program.to_ron()) {
        eprintln!("error: cannot write `{}`: {e}", out.display());
        return ExitCode::from(2);
    }
    if explain {
        print!("{}", imp_compiler::explain::explain(&program));
    }
    eprintln!("{name}: wrote {}", out.display());
    ExitCode::SUCCESS
}

/// The program of the task asked for, or of the only task.
fn choose_task(
    name: &str,
    programs: Vec<imp_runtime::program::Program>,
    task: Option<&str>,
) -> Result<imp_runtime::program::Program, ExitCode> {
    let names: Vec<String> = programs.iter().map(|p| p.task.clone()).collect();
    match task {
        Some(t) => programs.into_iter().find(|p| p.task == t).ok_or_else(|| {
            eprintln!(
                "error: `{name}` has no task `{t}`; its tasks are: {}",
                names.join(", ")
            );
            ExitCode::from(2)
        }),
        None if programs.len() == 1 => Ok(programs.into_iter().next().expect("one program")),
        None if programs.is_empty() => {
            eprintln!("error: `{name}` has no task");
            Err(ExitCode::from(1))
        }
        None => {
            eprintln!("error: `{name}` has several tasks: {}", names.join(", "));
            eprintln!("help: choose one with `--task NAME`");
            Err(ExitCode::from(2))
        }
    }
}

fn summary(name: &str, errors: usize, warnings: usize) -> String {
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, 0) => format!("{name}: ok"),
        (0, w) => format!("{name}: ok, {}", count(w, "warning")),
        (e, 0) => format!("{name}: {}", count(e, "error")),
        (e, w) => format!("{name}: {}, {}", count(e, "error"), count(w, "warning")),
    }
}

fn explain(code: Option<&str>) -> ExitCode {
    let all = explanations::EXPLANATIONS;
    let Some(code) = code else {
        for (code, text) in all {
            let title = text.lines().next().unwrap_or("").trim_start_matches("# ");
            let title = title
                .strip_prefix(code)
                .map_or(title, |t| t.trim_start_matches(':').trim_start());
            println!("{code}  {title}");
        }
        return ExitCode::SUCCESS;
    };
    let wanted = code.trim().to_ascii_uppercase();
    match all.iter().find(|(c, _)| *c == wanted) {
        Some((_, text)) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        None => {
            eprintln!("error: no diagnostic has the code `{code}`");
            eprintln!("help: `imp explain` with no code lists every code");
            ExitCode::from(2)
        }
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
                eprintln!("{name}: not formatted (run `imp fmt {name}`)");
                status = status.max(1);
            }
            Ok(formatted) => {
                if let Err(e) = std::fs::write(path, formatted) {
                    eprintln!("error: cannot write `{name}`: {e}");
                    status = 2;
                }
            }
            Err(e) => {
                // The file is left as it is.
                let diag = imp_compiler::Diag::Syntax(e);
                eprint!("{}", report::human(&diag, &name, &source));
                status = status.max(1);
            }
        }
    }
    ExitCode::from(status)
}
