//! `imp serve`: a task's controller as a process driving an external plant, one
//! JSON line in (the measured state), one JSON line out (the torque), over
//! stdin and stdout (docs/protocol.md). Logs go to stderr; stdout carries the
//! protocol only.

pub mod protocol;

use std::io::{self, BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use imp_runtime::session::{Event, Session};

use protocol::{Line, MAX_LINE, ProtocolError, State};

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
}

/// Runs `imp serve`: exit 0 at the end of the input, 1 when the program cannot be
/// loaded or controlled, 2 on a usage or IO error.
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
        "imp serve: task `{}`, {} joints, {} task coordinates, dt = {}, protocol {} {}; reading states from stdin\n",
        session.task(),
        session.n_joints(),
        session.space(),
        crate::number::quantity(session.dt(), "s"),
        protocol::PROTOCOL,
        protocol::VERSION,
    ));
    let stdin = io::stdin().lock();
    let stdout = io::stdout().lock();
    let mut log = io::stderr().lock();
    match serve(&mut session, stdin, stdout, &mut log) {
        Ok(stats) => {
            let _ = writeln!(
                log,
                "imp serve: end of input after {} lines ({} refused)",
                stats.lines, stats.errors
            );
            ExitCode::SUCCESS
        }
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
            let _ = writeln!(log, "imp serve: the client closed the output; stopping");
            ExitCode::SUCCESS
        }
        Err(e) => {
            let _ = writeln!(log, "error: {e}");
            ExitCode::from(2)
        }
    }
}

/// How a session went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Input lines read.
    pub lines: u64,
    /// Input lines answered with an error.
    pub errors: u64,
}

/// Serves `session`: writes the hello, then answers every input line with exactly
/// one line, until the end of `input`. Refused lines are logged to `log`.
///
/// # Errors
///
/// Errors of reading `input` or writing `output` (the log's are ignored).
pub fn serve(
    session: &mut Session,
    mut input: impl BufRead,
    mut output: impl Write,
    log: &mut impl Write,
) -> io::Result<Stats> {
    let mut out = Vec::with_capacity(1024);
    protocol::write_hello(&mut out, session).map_err(io::Error::other)?;
    output.write_all(&out)?;
    output.flush()?;
    let mut state = State::with_capacity(session.n_joints(), session.space());
    let mut line = Vec::with_capacity(1024);
    let mut stats = Stats::default();
    loop {
        let read = protocol::read_line(&mut input, &mut line, MAX_LINE)?;
        if read == Line::End {
            return Ok(stats);
        }
        stats.lines += 1;
        out.clear();
        match answer(session, &mut state, &line, read) {
            Ok(()) => {
                let output = session.output();
                protocol::write_reply(&mut out, session, output).map_err(io::Error::other)?;
                for event in output.events() {
                    log_event(log, session, event);
                }
            }
            Err(e) => {
                stats.errors += 1;
                let _ = writeln!(log, "imp serve: line {}: {}: {e}", stats.lines, e.code());
                protocol::write_error(&mut out, stats.lines, &e, session.output().tau())
                    .map_err(io::Error::other)?;
            }
        }
        output.write_all(&out)?;
        output.flush()?;
    }
}

/// Parses one input line and ticks the session with it.
fn answer(
    session: &mut Session,
    state: &mut State,
    line: &[u8],
    read: Line,
) -> Result<(), ProtocolError> {
    if read == Line::TooLong {
        return Err(ProtocolError::Malformed {
            message: format!("the line is longer than {MAX_LINE} bytes"),
        });
    }
    let text = std::str::from_utf8(line).map_err(|e| ProtocolError::Malformed {
        message: format!(
            "the line is not UTF-8 (invalid byte at {})",
            e.valid_up_to()
        ),
    })?;
    state.parse(text)?;
    session.tick(state.t, &state.q, &state.qd, state.f_int())?;
    Ok(())
}

/// Logs a phase change to stderr.
fn log_event(log: &mut impl Write, session: &Session, event: &Event) {
    let name = |i: usize| session.phase_names().get(i).map_or("", String::as_str);
    let _ = match *event {
        Event::PhaseChange { from, to, by, t } => writeln!(
            log,
            "imp serve: t = {t} s: phase `{}` ended by its {}, phase `{}` began",
            name(from),
            protocol::ended_by(by),
            name(to)
        ),
        Event::Done { phase, by, t } => writeln!(
            log,
            "imp serve: t = {t} s: the last phase `{}` ended by its {}; its fields stay commanded",
            name(phase),
            protocol::ended_by(by)
        ),
    };
}
