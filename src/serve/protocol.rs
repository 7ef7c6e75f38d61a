//! The wire format of `imp serve`: protocol `imp-serve`, versions 1 and 2, one JSON
//! object per line (docs/protocol.md). Parsing fills reusable buffers; writing borrows.
//! Version 1 is written and read exactly as it always was; version 2 adds the
//! interface torque `tau_int` to a state and the orientation to the hello and replies.

use std::fmt;
use std::io::{self, BufRead};

use imp_runtime::session::{Event, Measured, Session, SessionError, TickOutput};
use imp_runtime::sim::PhaseEnd;
use miette::Diagnostic;
use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

/// The protocol's name, in the hello line.
pub const PROTOCOL: &str = "imp-serve";

/// The protocol's versions imp speaks, oldest first: a new version on any change a
/// client could notice. The hello is version 1 unless `--protocol` says otherwise or
/// the client's first line asks for another (docs/protocol.md, "Versioning").
pub const VERSIONS: [u32; 2] = [1, 2];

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
            "send one JSON object per line with `t` (s), `q` and `qd` (one number per joint) and optionally `f_int` (N) and, in protocol version 2, `tau_int` (N*m) and `energy_error` (J); a client's hello `{{\"protocol\": \"imp-serve\", \"version\": 2}}` is read as the first line only"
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
    /// The measured interface torque, N·m, world axes, when `has_tau_int` (version 2).
    pub tau_int: Vec<f64>,
    pub has_tau_int: bool,
    /// The plant's energy error over the period since the last state, J, when the
    /// line declared one (version 2).
    pub energy_error: Option<f64>,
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
            tau_int: Vec::with_capacity(3),
            quoted: String::new(),
            ..Self::default()
        }
    }

    /// The measured interface force, when the line had one.
    pub fn f_int(&self) -> Option<&[f64]> {
        self.has_f_int.then_some(self.f_int.as_slice())
    }

    /// The measured interface torque, when the line had one.
    pub fn tau_int(&self) -> Option<&[f64]> {
        self.has_tau_int.then_some(self.tau_int.as_slice())
    }

    /// The state as the session's [`Measured`].
    pub fn measured(&self) -> Measured<'_> {
        Measured {
            t: self.t,
            q: &self.q,
            qd: &self.qd,
            f_int: self.f_int(),
            tau_int: self.tau_int(),
            energy_error: self.energy_error,
        }
    }

    /// Parses `line`, a state message of protocol `version`, into the buffers.
    /// Version 1 knows `t`, `q`, `qd` and `f_int`; version 2 also `tau_int` and
    /// `energy_error`.
    ///
    /// # Errors
    ///
    /// [`ProtocolError::Malformed`] for anything that is not a state message of that
    /// version; [`SessionError::NotFinite`] for a number beyond the range of `f64`.
    pub fn parse(&mut self, line: &str, version: u32) -> Result<(), ProtocolError> {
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
            tau_int: &mut self.tau_int,
            energy_error: None,
            seen: [false; 6],
            has_f_int: false,
            has_tau_int: false,
            version,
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
        self.has_tau_int = fields.has_tau_int;
        self.energy_error = fields.energy_error;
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
    tau_int: &'a mut Vec<f64>,
    energy_error: Option<f64>,
    /// `t`, `q`, `qd`, `f_int`, `tau_int`, `energy_error` seen.
    seen: [bool; 6],
    has_f_int: bool,
    has_tau_int: bool,
    /// The protocol version whose fields are known.
    version: u32,
}

/// A state message's field names.
#[derive(Clone, Copy)]
enum Key {
    T,
    Q,
    Qd,
    FInt,
    TauInt,
    EnergyError,
}

/// The fields of a state message in version 1, in the order an unknown field's
/// message lists them (as it always has), and in version 2.
const FIELDS_1: &[&str] = &["t", "q", "qd", "f_int"];
const FIELDS_2: &[&str] = &["t", "q", "qd", "f_int", "tau_int", "energy_error"];

/// Reads a field name known to protocol `version` (`tau_int` and `energy_error` from
/// version 2 on).
struct KeySeed(u32);

impl<'de> DeserializeSeed<'de> for KeySeed {
    type Value = Key;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Key, D::Error> {
        deserializer.deserialize_identifier(self)
    }
}

impl Visitor<'_> for KeySeed {
    type Value = Key;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("field identifier")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Key, E> {
        let v2 = self.0 >= 2;
        match v {
            "t" => Ok(Key::T),
            "q" => Ok(Key::Q),
            "qd" => Ok(Key::Qd),
            "f_int" => Ok(Key::FInt),
            "tau_int" if v2 => Ok(Key::TauInt),
            "energy_error" if v2 => Ok(Key::EnergyError),
            _ => Err(de::Error::unknown_field(
                v,
                if v2 { FIELDS_2 } else { FIELDS_1 },
            )),
        }
    }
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
        while let Some(key) = map.next_key_seed(KeySeed(fields.version))? {
            let (slot, name) = match key {
                Key::T => (0, "t"),
                Key::Q => (1, "q"),
                Key::Qd => (2, "qd"),
                Key::FInt => (3, "f_int"),
                Key::TauInt => (4, "tau_int"),
                Key::EnergyError => (5, "energy_error"),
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
                Key::TauInt => {
                    fields.has_tau_int = map.next_value_seed(OptionalNumbers(fields.tau_int))?;
                }
                Key::EnergyError => {
                    fields.energy_error = map.next_value::<Option<Number>>()?.map(|n| n.0);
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

/// Reads a client's hello, `{"protocol": "imp-serve", "version": N}`: `None` when
/// `line` is not a JSON object with a `protocol` field (then it is read as a state),
/// else the version asked for.
///
/// # Errors
///
/// [`ProtocolError::Malformed`] for a hello with another protocol, a version imp
/// does not speak, or any other field.
pub fn read_hello(line: &str) -> Result<Option<u32>, ProtocolError> {
    let Ok(serde_json::Value::Object(map)) = serde_json::from_str(line) else {
        return Ok(None);
    };
    let Some(protocol) = map.get("protocol") else {
        return Ok(None);
    };
    let malformed = |message: String| Err(ProtocolError::Malformed { message });
    if protocol.as_str() != Some(PROTOCOL) {
        return malformed(format!(
            "a hello for protocol {protocol}: this is \"{PROTOCOL}\""
        ));
    }
    if let Some(other) = map
        .keys()
        .find(|k| !matches!(k.as_str(), "protocol" | "version"))
    {
        return malformed(format!(
            "unknown field `{other}` in a hello, expected `protocol` and `version`"
        ));
    }
    let Some(version) = map.get("version") else {
        return malformed("missing field `version` in a hello".to_string());
    };
    match version.as_u64().and_then(|v| u32::try_from(v).ok()) {
        Some(v) if VERSIONS.contains(&v) => Ok(Some(v)),
        _ => malformed(format!(
            "version {version} is not spoken here: imp serve speaks {PROTOCOL} 1 and 2"
        )),
    }
}

/// The first line imp writes (and its answer to a client's hello).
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
    /// Version 2: the rotational task coordinates (0, 1 or 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    rotational: Option<usize>,
}

/// Writes the hello line of protocol `version` (with its newline) into `out`.
pub fn write_hello(out: &mut Vec<u8>, session: &Session, version: u32) -> serde_json::Result<()> {
    serde_json::to_writer(
        &mut *out,
        &Hello {
            protocol: PROTOCOL,
            version,
            task: session.task(),
            joints: session.joint_names(),
            dt: session.dt(),
            space: session.space(),
            phases: session.phase_names(),
            force_sensing: session.force_sensing(),
            rotational: (version >= 2).then(|| session.rotational()),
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
    /// Version 2: the commanded end-point torque (N·m, world axes), the end-point's
    /// orientation `[w, x, y, z]` and each orientation valley's angle error (rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    torque: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    orientation: Option<[f64; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    orientation_errors: Option<AngleErrors<'a>>,
    /// The passivity controller's damping β (1/s), written only at a tick where it
    /// acted (`controller::passivity`), so that a reply of an ordinary tick is as
    /// before.
    #[serde(skip_serializing_if = "Option::is_none")]
    passivity_damping: Option<f64>,
}

/// The angle errors of a tick's orientation valleys, with their names:
/// `[{"valley": "grasp", "angle": 0.0012}]`.
struct AngleErrors<'a> {
    session: &'a Session,
    output: &'a TickOutput,
}

impl Serialize for AngleErrors<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let angles = self.output.angle_errors();
        let mut seq = s.serialize_seq(Some(angles.len()))?;
        for (name, angle) in self
            .session
            .orientation_valleys(self.output.phase())
            .zip(angles)
        {
            seq.serialize_element(&AngleError {
                valley: name,
                angle: *angle,
            })?;
        }
        seq.end()
    }
}

#[derive(Serialize)]
struct AngleError<'a> {
    valley: &'a str,
    angle: f64,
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

/// Writes the answer to a good state line of protocol `version` into `out`.
pub fn write_reply(
    out: &mut Vec<u8>,
    session: &Session,
    output: &TickOutput,
    version: u32,
) -> serde_json::Result<()> {
    let phases = session.phase_names();
    let v2 = version >= 2;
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
            torque: v2.then(|| output.torque()),
            orientation: v2.then(|| output.orientation()),
            orientation_errors: v2.then_some(AngleErrors { session, output }),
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
            s.parse(r#"{"t": 0.5, "q": [1, 2.5], "qd": [0, 0]}"#, 1)
                .is_ok()
        );
        assert_eq!(
            (s.t, s.q.as_slice(), s.f_int()),
            (0.5, &[1.0, 2.5][..], None)
        );
        assert!(
            s.parse(r#"{"t": 1, "q": [], "qd": [], "f_int": [1, 2]}"#, 1)
                .is_ok()
        );
        assert_eq!(s.f_int(), Some(&[1.0, 2.0][..]));
        assert!(
            s.parse(r#"{"t": 1, "q": [], "qd": [], "f_int": null}"#, 1)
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
            let e = s.parse(bad, 1).expect_err(bad);
            assert_eq!(e.code(), "E1101", "{bad}: {e}");
        }
        let e = s
            .parse(r#"{"t": 0, "q": [1e999], "qd": [0]}"#, 1)
            .expect_err("out of range");
        assert_eq!(e.code(), "E1103");
        assert!(s.parse(r#"{"t": 0, "q": [NaN], "qd": [0]}"#, 1).is_ok());
        assert!(s.q[0].is_nan());
    }

    #[test]
    fn tau_int_is_a_field_of_version_2_and_unknown_to_version_1() {
        let mut s = State::default();
        let line = r#"{"t": 0, "q": [0], "qd": [0], "tau_int": [0.5]}"#;
        // Version 1 refuses it as it refused every unknown field, with the same words
        // (the message of main at 3e56e44, before version 2, for this line).
        let e = s.parse(line, 1).expect_err("unknown in version 1");
        assert_eq!(e.code(), "E1101");
        assert_eq!(
            e.to_string(),
            "the line is not a state message: unknown field `tau_int`, expected one of `t`, `q`, `qd`, `f_int` (column 39)"
        );
        assert!(s.parse(line, 2).is_ok());
        assert_eq!(s.tau_int(), Some(&[0.5][..]));
        assert!(s.parse(r#"{"t": 0, "q": [0], "qd": [0]}"#, 2).is_ok());
        assert_eq!(s.tau_int(), None);
        let e = s
            .parse(r#"{"t": 0, "q": [0], "qd": [0], "tau": [0]}"#, 2)
            .expect_err("unknown in version 2");
        assert!(
            e.to_string()
                .contains("expected one of `t`, `q`, `qd`, `f_int`, `tau_int`"),
            "{e}"
        );
        let e = s
            .parse(
                r#"{"t": 0, "q": [0], "qd": [0], "tau_int": [1], "tau_int": [2]}"#,
                2,
            )
            .expect_err("repeated");
        assert!(e.to_string().contains("duplicate field `tau_int`"), "{e}");
    }

    #[test]
    fn energy_error_is_a_number_of_version_2_and_unknown_to_version_1() {
        let mut s = State::default();
        let line = r#"{"t": 0, "q": [0], "qd": [0], "energy_error": 2.5e-9}"#;
        let e = s.parse(line, 1).expect_err("unknown in version 1");
        assert_eq!(e.code(), "E1101");
        assert!(s.parse(line, 2).is_ok());
        assert_eq!(s.measured().energy_error, Some(2.5e-9));
        // `null` is absent, as for `f_int`; a bare NaN reaches the session (E1103).
        assert!(
            s.parse(r#"{"t": 0, "q": [0], "qd": [0], "energy_error": null}"#, 2)
                .is_ok()
        );
        assert_eq!(s.measured().energy_error, None);
        assert!(
            s.parse(r#"{"t": 0, "q": [0], "qd": [0], "energy_error": NaN}"#, 2)
                .is_ok()
        );
        assert!(s.measured().energy_error.is_some_and(f64::is_nan));
        // The next line without it declares none: never the last one's.
        assert!(s.parse(r#"{"t": 0, "q": [0], "qd": [0]}"#, 2).is_ok());
        assert_eq!(s.measured().energy_error, None);
        for bad in [
            r#"{"t": 0, "q": [0], "qd": [0], "energy_error": [1]}"#,
            r#"{"t": 0, "q": [0], "qd": [0], "energy_error": "1"}"#,
            r#"{"t": 0, "q": [0], "qd": [0], "energy_error": 1, "energy_error": 2}"#,
        ] {
            assert_eq!(s.parse(bad, 2).expect_err(bad).code(), "E1101", "{bad}");
        }
    }

    #[test]
    fn a_hello_asks_for_a_version_and_anything_else_is_a_state() {
        assert_eq!(
            read_hello(r#"{"protocol": "imp-serve", "version": 2}"#).ok(),
            Some(Some(2))
        );
        assert_eq!(
            read_hello(r#"{"version": 1, "protocol": "imp-serve"}"#).ok(),
            Some(Some(1))
        );
        for state in [
            r#"{"t": 0, "q": [0], "qd": [0]}"#,
            "hello",
            r#"{"protocol": "#,
            "[1]",
        ] {
            assert_eq!(read_hello(state).ok(), Some(None), "{state}");
        }
        for bad in [
            r#"{"protocol": "imp-serve", "version": 3}"#,
            r#"{"protocol": "imp-serve", "version": 2.5}"#,
            r#"{"protocol": "imp-serve", "version": "2"}"#,
            r#"{"protocol": "imp-serve"}"#,
            r#"{"protocol": "other", "version": 2}"#,
            r#"{"protocol": "imp-serve", "version": 2, "t": 0}"#,
        ] {
            let e = read_hello(bad).expect_err(bad);
            assert_eq!(e.code(), "E1101", "{bad}: {e}");
        }
    }

    proptest::proptest! {
        #[test]
        fn no_line_makes_the_parser_panic(line in "\\PC*", prefix in "[{}\\[\\]\",:tq_dfin0-9.eE+-]{0,40}") {
            let mut s = State::default();
            for version in VERSIONS {
                let _ = s.parse(&line, version);
                let _ = s.parse(&format!("{prefix}{line}"), version);
            }
            let _ = read_hello(&line);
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
