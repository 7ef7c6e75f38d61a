//! `imp serve`: a task's controller as a process driving an external plant, one
//! JSON line in (the measured state), one JSON line out (the torque), over
//! stdin and stdout (docs/protocol.md). Logs go to stderr; stdout carries the
//! protocol only.

mod exchange;
pub mod protocol;

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use imp_runtime::session::Session;

use exchange::{Stop, serve};

use crate::error::CliError;

/// Flags of `imp serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// A `.imp` task file (compiled first) or a `.ron` program from `imp compile`.
    pub file: PathBuf,
    /// Control step the phases are timed with, s (default: the world's `dt`, 1 ms).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// The task to serve, when the file has several.
    #[arg(long)]
    pub task: Option<String>,
    /// Fixes the protocol version (1 or 2): the hello is of that version and no
    /// client hello is read. Without it the hello is version 1 and the client's
    /// first line may ask for version 2 (docs/protocol.md).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=2))]
    pub protocol: Option<u32>,
}

/// The name a read error gives standard input.
const STDIN: &str = "standard input";

/// Runs `imp serve`: exit 0 at the end of the input, 1 when the program cannot be
/// loaded or controlled, 2 on a usage or IO error (E1202 for standard input, E1204
/// for standard output), 141 when the client closed the output.
pub fn run(args: ServeArgs) -> ExitCode {
    if let Err(e) = crate::run::check_seconds(&[("--dt", args.dt)]) {
        return crate::report::fail_with(&e, 2);
    }
    let program = match crate::run::load_program(&args.file, args.task.as_deref()) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let urdf = match crate::run::urdf_text(&program, &args.file) {
        Ok(u) => u,
        Err(code) => return code,
    };
    let mut session = match Session::new(&program, urdf.as_deref(), args.dt) {
        Ok(s) => s,
        Err(e) => return crate::report::fail_with(&e, 1),
    };
    crate::report::err(&format!(
        "imp serve: task `{}`, {}, {}, dt = {}, protocol {} {}; reading states from stdin\n",
        session.task(),
        counted(session.n_joints() as u64, "joint", "joints"),
        counted(
            session.space() as u64,
            "task coordinate",
            "task coordinates"
        ),
        imp_compiler::number::quantity(session.dt(), "s"),
        protocol::PROTOCOL,
        args.protocol.unwrap_or(1),
    ));
    let stdin = io::stdin().lock();
    let stdout = io::stdout().lock();
    let mut log = io::stderr().lock();
    match serve(&mut session, args.protocol, stdin, stdout, &mut log) {
        Ok(stats) => {
            let _ = writeln!(
                log,
                "imp serve: end of input after {} ({} refused)",
                counted(stats.lines, "line", "lines"),
                stats.errors
            );
            if stats.passivity > 0 {
                let _ = writeln!(
                    log,
                    "imp serve: the passivity controller acted in {} (near a singular configuration; see `passivity_damping`)",
                    counted(stats.passivity, "reply", "replies")
                );
            }
            ExitCode::SUCCESS
        }
        // The same ends as every other command: a closed output quietly with 141,
        // a failed write E1204 naming standard output, a failed read E1202.
        Err(Stop::Write(e)) => crate::report::stdout_failed(&e),
        Err(Stop::Read(e)) => crate::report::fail(&CliError::read(STDIN, &e)),
    }
}

/// `n` and the noun that agrees with it: `1 line`, `2 lines`, `0 lines`.
fn counted(n: u64, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}
