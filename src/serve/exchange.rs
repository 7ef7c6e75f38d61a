//! The exchange of `imp serve`: the hello, then one answer line per input line,
//! over any reader and writer. No file, terminal or process here, so that the
//! fuzz target (`fuzz/fuzz_targets/serve.rs`) runs this very code.

use std::io::{self, BufRead, Write};

use imp_runtime::session::{Event, Session};

use super::protocol::{self, Line, MAX_LINE, ProtocolError, State};

/// Why a session stopped before the end of its input.
#[derive(Debug)]
pub enum Stop {
    /// Reading the input failed.
    Read(io::Error),
    /// Writing an answer failed (a closed pipe, a full disk).
    Write(io::Error),
}

/// How a session went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Input lines read.
    pub lines: u64,
    /// Input lines answered with an error.
    pub errors: u64,
    /// Replies whose torque the passivity controller damped (`passivity_damping`).
    pub passivity: u64,
}

/// What an input line was.
enum Answered {
    /// A state, ticked: the session's output is the reply.
    Tick,
    /// The client's hello, asking for this protocol version.
    Hello(u32),
}

/// Serves `session`: writes the hello, then answers every input line with exactly
/// one line, until the end of `input`. Refused lines are logged to `log`.
///
/// `fixed` is the protocol version `--protocol` fixed, if any: the hello is of that
/// version and no client hello is read (a hello line is then not a state message,
/// as it was for every server of version 1). Without it the hello is version 1 and
/// the first input line may be the client's hello asking for another version, which
/// is answered with the hello of that version (docs/protocol.md, "Versioning").
///
/// # Errors
///
/// [`Stop`]: an error of reading `input` or writing `output` (the log's are ignored).
pub fn serve(
    session: &mut Session,
    fixed: Option<u32>,
    mut input: impl BufRead,
    mut output: impl Write,
    log: &mut impl Write,
) -> Result<Stats, Stop> {
    let mut version = fixed.unwrap_or(1);
    let mut out = Vec::with_capacity(1024);
    protocol::write_hello(&mut out, session, version)
        .map_err(io::Error::other)
        .map_err(Stop::Write)?;
    send(&mut output, &out)?;
    let mut state = State::with_capacity(session.n_joints(), session.space());
    let mut line = Vec::with_capacity(1024);
    let mut stats = Stats::default();
    loop {
        let read = protocol::read_line(&mut input, &mut line, MAX_LINE).map_err(Stop::Read)?;
        if read == Line::End {
            return Ok(stats);
        }
        stats.lines += 1;
        out.clear();
        let hello = fixed.is_none() && stats.lines == 1;
        match answer(session, &mut state, &line, read, version, hello) {
            Ok(Answered::Hello(asked)) => {
                version = asked;
                let _ = writeln!(
                    log,
                    "imp serve: line 1: the client asked for protocol {} {asked}",
                    protocol::PROTOCOL
                );
                protocol::write_hello(&mut out, session, version)
                    .map_err(io::Error::other)
                    .map_err(Stop::Write)?;
            }
            Ok(Answered::Tick) => {
                let output = session.output();
                if output.passivity_damping() > 0.0 {
                    stats.passivity += 1;
                }
                protocol::write_reply(&mut out, session, output, version)
                    .map_err(io::Error::other)
                    .map_err(Stop::Write)?;
                for event in output.events() {
                    log_event(log, session, event);
                }
            }
            Err(e) => {
                stats.errors += 1;
                let _ = writeln!(log, "imp serve: line {}: {}: {e}", stats.lines, e.code());
                protocol::write_error(&mut out, stats.lines, &e, session.output().tau())
                    .map_err(io::Error::other)
                    .map_err(Stop::Write)?;
            }
        }
        send(&mut output, &out)?;
    }
}

/// Writes one answer and flushes it, so that a client in lock-step sees it at once.
fn send(output: &mut impl Write, answer: &[u8]) -> Result<(), Stop> {
    output
        .write_all(answer)
        .and_then(|()| output.flush())
        .map_err(Stop::Write)
}

/// Parses one input line of protocol `version` and ticks the session with it, or,
/// when `hello` (the first line of a session whose version is not fixed), reads it
/// as the client's hello if it is one.
fn answer(
    session: &mut Session,
    state: &mut State,
    line: &[u8],
    read: Line,
    version: u32,
    hello: bool,
) -> Result<Answered, ProtocolError> {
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
    if hello && let Some(asked) = protocol::read_hello(text)? {
        return Ok(Answered::Hello(asked));
    }
    state.parse(text, version)?;
    session.tick_measured(&state.measured())?;
    Ok(Answered::Tick)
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
        Event::Done {
            phase,
            by,
            t,
            failed,
        } => writeln!(
            log,
            "imp serve: t = {t} s: phase `{}` ended by its {} and the task {}; its fields stay commanded",
            name(phase),
            protocol::ended_by(by),
            if failed { "failed" } else { "is done" }
        ),
    };
}
