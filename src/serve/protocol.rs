//! The wire format of `imp serve`: protocol `imp-serve`, version 1, one JSON object
//! per line (docs/protocol.md). Parsing fills reusable buffers; writing borrows.

use std::fmt;
use std::io::{self, BufRead};

use imp_runtime::session::{Event, Session, SessionError, TickOutput};
use imp_runtime::sim::PhaseEnd;
use miette::Diagnostic;
use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

/// The protocol's name, in the hello line.
pub const PROTOCOL: &str = "imp-serve";

/// The protocol's version: bumped on any change a client could notice.
pub const VERSION: u32 = 1;

/// The longest input line read, bytes; longer lines are refused (E1101).
pub const MAX_LINE: usize = 1 << 20;

/// Why an input line was refused. Codes are never renumbered or reused.
#[derive(Debug, Error, Diagnostic)]
pub enum ProtocolError {
    /// The line is not a state message: not UTF-8, not JSON, not an object, a
    /// missing, unknown, repeated or mistyped field, or too long.
    #[error("the line is not a state message: {message}")]
    #[diagnostic(
        code(E1101),
        help(
            "send one JSON object per line with `t` (s), `q` and `qd` (one number per joint) and optionally `f_int` (N)"
        )
    )]
    Malformed { message: String },

    /// The state is well formed but the session refused it (E1102–E1199).
    #[error(transparent)]
    #[diagnostic(transparent)]
    Session(#[from] SessionError),
}

impl ProtocolError {
    /// The stable code, e.g. `E1101`.
    pub fn code(&self) -> String {
        Diagnostic::code(self).map_or_else(|| "E1101".to_string(), |c| c.to_string())
    }
}

/// One received state, in buffers reused from line to line.
#[derive(Debug, Default)]
pub struct State {
    /// Client time, s.
    pub t: f64,
    /// Joint positions (rad or m) and velocities (rad/s or m/s).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// The measured interface force, N, world frame, when `has_f_int`.
    pub f_int: Vec<f64>,
    pub has_f_int: bool,
    /// The line with bare `NaN`/`Infinity` tokens quoted.
    quoted: String,
}

impl State {
    /// Buffers sized for `n` joints and `space` task coordinates.
    pub fn with_capacity(n: usize, space: usize) -> Self {
        Self {
            q: Vec::with_capacity(n),
            qd: Vec::with_capacity(n),
            f_int: Vec::with_capacity(space),
            quoted: String::new(),
            ..Self::default()
        }
    }

    /// The measured interface force, when the line had one.
    pub fn f_int(&self) -> Option<&[f64]> {
        self.has_f_int.then_some(self.f_int.as_slice())
    }

    /// Parses `line` into the buffers.
    ///
    /// # Errors
    ///
    /// [`ProtocolError::Malformed`] for anything that is not a state message;
    /// [`SessionError::NotFinite`] for a number beyond the range of `f64`.
    pub fn parse(&mut self, line: &str) -> Result<(), ProtocolError> {
        // Writers such as Python's `json` module emit bare NaN and Infinity, which
        // JSON lacks; quoted, they reach the number parser and become E1103.
        let text = if line.contains("NaN") || line.contains("Infinity") {
            quote_non_finite(line, &mut self.quoted);
            self.quoted.as_str()
        } else {
            line
        };
        let mut fields = Fields {
            t: None,
            q: &mut self.q,
            qd: &mut self.qd,
            f_int: &mut self.f_int,
            seen: [false; 4],
            has_f_int: false,
        };
        let mut de = serde_json::Deserializer::from_str(text);
        let parsed = StateSeed(&mut fields)
            .deserialize(&mut de)
            .and_then(|()| de.end());
        if let Err(e) = parsed {
            // serde_json's position names line 1 of its input; the column is the
            // column of this line.
            let mut message = e.to_string();
            if let Some(at) = message.rfind(" at line ") {
                message.truncate(at);
                if e.column() > 0 {
                    message = format!("{message} (column {})", e.column());
                }
            }
            if message.starts_with("number out of range") {
                return Err(SessionError::NotFinite {
                    what: "a number beyond the range of f64",
                    index: None,
                }
                .into());
            }
            return Err(ProtocolError::Malformed { message });
        }
        for (seen, name) in fields.seen.iter().zip(["t", "q", "qd"]) {
            if !seen {
                return Err(ProtocolError::Malformed {
                    message: format!("missing field `{name}`"),
                });
            }
        }
        self.t = fields.t.unwrap_or(f64::NAN);
        self.has_f_int = fields.has_f_int;
        Ok(())
    }
}

/// Copies `line` into `out` with every bare `NaN`, `Infinity` and `-Infinity`
/// outside strings put in quotes.
fn quote_non_finite(line: &str, out: &mut String) {
    out.clear();
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = line;
    while let Some(c) = rest.chars().next() {
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '"' {
            in_string = true;
        } else if let Some(token) = ["NaN", "-Infinity", "Infinity"]
            .into_iter()
            .find(|t| rest.starts_with(t))
        {
            out.push('"');
            out.push_str(token);
            out.push('"');
            rest = &rest[token.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
}

/// The fields of a state message being parsed.
struct Fields<'a> {
    t: Option<f64>,
    q: &'a mut Vec<f64>,
    qd: &'a mut Vec<f64>,
    f_int: &'a mut Vec<f64>,
    /// `t`, `q`, `qd`, `f_int` seen.
    seen: [bool; 4],
    has_f_int: bool,
}

#[derive(Deserialize)]
#[serde(field_identifier, rename_all = "snake_case")]
enum Key {
    T,
    Q,
    Qd,
    FInt,
}

struct StateSeed<'a, 'b>(&'a mut Fields<'b>);

impl<'de> DeserializeSeed<'de> for StateSeed<'_, '_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for StateSeed<'_, '_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a state object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let fields = self.0;
        while let Some(key) = map.next_key::<Key>()? {
            let (slot, name) = match key {
                Key::T => (0, "t"),
                Key::Q => (1, "q"),
                Key::Qd => (2, "qd"),
                Key::FInt => (3, "f_int"),
            };
            if std::mem::replace(&mut fields.seen[slot], true) {
                return Err(de::Error::duplicate_field(name));
            }
            match key {
                Key::T => fields.t = Some(map.next_value::<Number>()?.0),
                Key::Q => map.next_value_seed(Numbers(fields.q))?,
                Key::Qd => map.next_value_seed(Numbers(fields.qd))?,
                Key::FInt => {
                    fields.has_f_int = map.next_value_seed(OptionalNumbers(fields.f_int))?;
                }
            }
        }
        Ok(())
    }
}

/// A JSON number, or one of the quoted non-finite tokens.
struct Number(f64);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(NumberVisitor)
    }
}

struct NumberVisitor;

impl Visitor<'_> for NumberVisitor {
    type Value = Number;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
        Ok(Number(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
        Ok(Number(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
        Ok(Number(v as f64))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Number, E> {
        match v {
            "NaN" => Ok(Number(f64::NAN)),
            "Infinity" => Ok(Number(f64::INFINITY)),
            "-Infinity" => Ok(Number(f64::NEG_INFINITY)),
            _ => Err(de::Error::invalid_type(de::Unexpected::Str(v), &self)),
        }
    }
}

/// An array of numbers, into a reused buffer.
struct Numbers<'a>(&'a mut Vec<f64>);

impl<'de> DeserializeSeed<'de> for Numbers<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for Numbers<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array of numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        self.0.clear();
        while let Some(Number(x)) = seq.next_element()? {
            self.0.push(x);
        }
        Ok(())
    }
}

/// An array of numbers or `null`; `true` when there was an array.
struct OptionalNumbers<'a>(&'a mut Vec<f64>);

impl<'de> DeserializeSeed<'de> for OptionalNumbers<'_> {
    type Value = bool;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<bool, D::Error> {
        deserializer.deserialize_option(self)
    }
}

impl<'de> Visitor<'de> for OptionalNumbers<'_> {
    type Value = bool;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array of numbers or null")
    }

    fn visit_none<E: de::Error>(self) -> Result<bool, E> {
        Ok(false)
    }

    fn visit_unit<E: de::Error>(self) -> Result<bool, E> {
        Ok(false)
    }

    fn visit_some<D: Deserializer<'de>>(self, deserializer: D) -> Result<bool, D::Error> {
        Numbers(self.0).deserialize(deserializer)?;
        Ok(true)
    }
}

/// The first line imp writes.
#[derive(Serialize)]
struct Hello<'a> {
    protocol: &'static str,
    version: u32,
    task: &'a str,
    joints: &'a [String],
    dt: f64,
    space: usize,
    phases: &'a [String],
    force_sensing: bool,
}

/// Writes the hello line (with its newline) into `out`.
pub fn write_hello(out: &mut Vec<u8>, session: &Session) -> serde_json::Result<()> {
    serde_json::to_writer(
        &mut *out,
        &Hello {
            protocol: PROTOCOL,
            version: VERSION,
            task: session.task(),
            joints: session.joint_names(),
            dt: session.dt(),
            space: session.space(),
            phases: session.phase_names(),
            force_sensing: session.force_sensing(),
        },
    )?;
    out.push(b'\n');
    Ok(())
}

/// The answer to a good state line.
#[derive(Serialize)]
struct Reply<'a> {
    tau: &'a [f64],
    phase: &'a str,
    x: &'a [f64],
    f: &'a [f64],
    saturated: bool,
    events: Events<'a>,
    /// The passivity controller's damping β (1/s), written only at a tick where it
    /// acted (`controller::passivity`), so that a reply of an ordinary tick is as
    /// before.
    #[serde(skip_serializing_if = "Option::is_none")]
    passivity_damping: Option<f64>,
}

/// A tick's events, with phases by name.
struct Events<'a> {
    events: &'a [Event],
    phases: &'a [String],
}

/// How a phase ended, as written (and logged).
pub fn ended_by(by: PhaseEnd) -> &'static str {
    match by {
        PhaseEnd::Duration => "duration",
        PhaseEnd::Condition => "condition",
        PhaseEnd::Timeout => "timeout",
        PhaseEnd::RunEnd | PhaseEnd::NotEntered => "end",
    }
}

impl Serialize for Events<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let name = |i: usize| self.phases.get(i).map_or("", String::as_str);
        let mut seq = s.serialize_seq(Some(self.events.len()))?;
        for event in self.events {
            seq.serialize_element(&EventJson(event, &name))?;
        }
        seq.end()
    }
}

struct EventJson<'a, F: Fn(usize) -> &'a str>(&'a Event, &'a F);

impl<'a, F: Fn(usize) -> &'a str> Serialize for EventJson<'a, F> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let name = self.1;
        let mut map = s.serialize_map(Some(5))?;
        match *self.0 {
            Event::PhaseChange { from, to, by, t } => {
                map.serialize_entry("event", "phase")?;
                map.serialize_entry("from", name(from))?;
                map.serialize_entry("to", name(to))?;
                map.serialize_entry("by", ended_by(by))?;
                map.serialize_entry("t", &t)?;
            }
            Event::Done {
                phase,
                by,
                t,
                failed,
            } => {
                map.serialize_entry("event", "done")?;
                map.serialize_entry("phase", name(phase))?;
                map.serialize_entry("by", ended_by(by))?;
                map.serialize_entry("t", &t)?;
                map.serialize_entry("result", if failed { "failed" } else { "done" })?;
            }
        }
        map.end()
    }
}

/// Writes the answer to a good state line into `out`.
pub fn write_reply(
    out: &mut Vec<u8>,
    session: &Session,
    output: &TickOutput,
) -> serde_json::Result<()> {
    let phases = session.phase_names();
    serde_json::to_writer(
        &mut *out,
        &Reply {
            tau: output.tau(),
            phase: phases.get(output.phase()).map_or("", String::as_str),
            x: output.x(),
            f: output.f(),
            saturated: output.saturated(),
            events: Events {
                events: output.events(),
                phases,
            },
            passivity_damping: Some(output.passivity_damping())
                .filter(|beta| *beta > 0.0 && beta.is_finite()),
        },
    )?;
    out.push(b'\n');
    Ok(())
}

/// The answer to a refused line.
#[derive(Serialize)]
struct ErrorReply<'a> {
    error: &'a str,
    line: u64,
    message: &'a str,
    tau: &'a [f64],
}

/// Writes the error line for input line `line` (1-based), holding torque `tau`.
pub fn write_error(
    out: &mut Vec<u8>,
    line: u64,
    error: &ProtocolError,
    tau: &[f64],
) -> serde_json::Result<()> {
    serde_json::to_writer(
        &mut *out,
        &ErrorReply {
            error: &error.code(),
            line,
            message: &error.to_string(),
            tau,
        },
    )?;
    out.push(b'\n');
    Ok(())
}

/// What [`read_line`] found.
#[derive(Debug, PartialEq, Eq)]
pub enum Line {
    /// A line, in the buffer (without its end).
    Complete,
    /// A line longer than the limit: the buffer holds its start, the rest was skipped.
    TooLong,
    /// The end of the input.
    End,
}

/// Reads one line into `buf` (cleared first, without the `\n` or `\r\n`), keeping
/// at most `max` bytes; a last line without a newline counts.
///
/// # Errors
///
/// Any error of `reader` but an interruption.
pub fn read_line(reader: &mut impl BufRead, buf: &mut Vec<u8>, max: usize) -> io::Result<Line> {
    buf.clear();
    let mut any = false;
    let mut too_long = false;
    loop {
        let available = match reader.fill_buf() {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if available.is_empty() {
            break;
        }
        any = true;
        let newline = available.iter().position(|b| *b == b'\n');
        let chunk = &available[..newline.unwrap_or(available.len())];
        let room = max.saturating_sub(buf.len());
        too_long |= chunk.len() > room;
        buf.extend_from_slice(&chunk[..chunk.len().min(room)]);
        let used = chunk.len() + usize::from(newline.is_some());
        reader.consume(used);
        if newline.is_some() {
            break;
        }
    }
    if !any {
        return Ok(Line::End);
    }
    if buf.last() == Some(&b'\r') {
        buf.pop();
    }
    Ok(if too_long {
        Line::TooLong
    } else {
        Line::Complete
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_non_finite_tokens_are_quoted_outside_strings_only() {
        let mut out = String::new();
        quote_non_finite(
            r#"{"t": NaN, "q": [-Infinity, Infinity], "x": "NaN"}"#,
            &mut out,
        );
        assert_eq!(
            out,
            r#"{"t": "NaN", "q": ["-Infinity", "Infinity"], "x": "NaN"}"#
        );
    }

    #[test]
    fn states_parse_into_the_buffers() {
        let mut s = State::default();
        assert!(
            s.parse(r#"{"t": 0.5, "q": [1, 2.5], "qd": [0, 0]}"#)
                .is_ok()
        );
        assert_eq!(
            (s.t, s.q.as_slice(), s.f_int()),
            (0.5, &[1.0, 2.5][..], None)
        );
        assert!(
            s.parse(r#"{"t": 1, "q": [], "qd": [], "f_int": [1, 2]}"#)
                .is_ok()
        );
        assert_eq!(s.f_int(), Some(&[1.0, 2.0][..]));
        assert!(
            s.parse(r#"{"t": 1, "q": [], "qd": [], "f_int": null}"#)
                .is_ok()
        );
        assert_eq!(s.f_int(), None);
    }

    #[test]
    fn malformed_states_are_e1101_and_non_finite_numbers_e1103() {
        let mut s = State::default();
        for bad in [
            "",
            "hello",
            "[1, 2]",
            r#"{"t": 0, "q": [0]}"#,
            r#"{"t": 0, "q": [0], "qd": [0], "qdd": [0]}"#,
            r#"{"t": 0, "t": 1, "q": [0], "qd": [0]}"#,
            r#"{"t": "soon", "q": [0], "qd": [0]}"#,
            r#"{"t": 0, "q": [null], "qd": [0]}"#,
            r#"{"t": 0, "q": [0], "qd": [0]} trailing"#,
        ] {
            let e = s.parse(bad).expect_err(bad);
            assert_eq!(e.code(), "E1101", "{bad}: {e}");
        }
        let e = s
            .parse(r#"{"t": 0, "q": [1e999], "qd": [0]}"#)
            .expect_err("out of range");
        assert_eq!(e.code(), "E1103");
        assert!(s.parse(r#"{"t": 0, "q": [NaN], "qd": [0]}"#).is_ok());
        assert!(s.q[0].is_nan());
    }

    proptest::proptest! {
        #[test]
        fn no_line_makes_the_parser_panic(line in "\\PC*", prefix in "[{}\\[\\]\",:tq_dfin0-9.eE+-]{0,40}") {
            let mut s = State::default();
            let _ = s.parse(&line);
            let _ = s.parse(&format!("{prefix}{line}"));
            let mut quoted = String::new();
            quote_non_finite(&format!("{prefix}NaN{line}Infinity"), &mut quoted);
        }
    }

    #[test]
    fn lines_are_read_whole_capped_and_without_their_end() {
        let mut input = io::Cursor::new(b"ab\r\ncdefgh\nlast".to_vec());
        let mut buf = Vec::new();
        assert_eq!(
            read_line(&mut input, &mut buf, 4).ok(),
            Some(Line::Complete)
        );
        assert_eq!(buf, b"ab");
        assert_eq!(read_line(&mut input, &mut buf, 4).ok(), Some(Line::TooLong));
        assert_eq!(buf, b"cdef");
        assert_eq!(
            read_line(&mut input, &mut buf, 4).ok(),
            Some(Line::Complete)
        );
        assert_eq!(buf, b"last");
        assert_eq!(read_line(&mut input, &mut buf, 4).ok(), Some(Line::End));
    }
}
