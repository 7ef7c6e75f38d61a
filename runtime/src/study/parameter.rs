//! What a study varies: the parameters by name (`model error mass`, …), their
//! ranges (`-30%..30%`), and how one drawn value changes a program.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::StudyError;
use crate::program::Program;

/// A quantity a study draws afresh for every run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// Relative error of the controller's link masses against the plant's
    /// (`world.model_error.mass`, a ratio: 0.2 is +20 %).
    ModelErrorMass,
    /// Relative error of the controller's link lengths (a ratio).
    ModelErrorLength,
    /// Relative error of the controller's joint friction (a ratio).
    ModelErrorFriction,
    /// An offset added to every start joint position, drawn per joint (rad or m).
    StartQ,
    /// The seed of the world's random force, a whole number drawn uniformly
    /// from the range (at most 2⁵³, exact as f64).
    NoiseSeed,
    /// Relative change of the time an invader takes over its motion (a ratio:
    /// +10 % is a slower invader).
    InvaderTime(String),
}

/// The largest noise seed a study draws: 2⁵³, the last whole number f64 holds
/// exactly.
const MAX_SEED: f64 = 9_007_199_254_740_992.0;

impl Parameter {
    /// The parameter a name denotes; words are separated by any whitespace.
    ///
    /// # Errors
    ///
    /// [`StudyError::UnknownParameter`] (E1301).
    pub fn parse(name: &str) -> Result<Self, StudyError> {
        let words: Vec<&str> = name.split_whitespace().collect();
        match words.as_slice() {
            ["model", "error", "mass"] => Ok(Self::ModelErrorMass),
            ["model", "error", "length"] => Ok(Self::ModelErrorLength),
            ["model", "error", "friction"] => Ok(Self::ModelErrorFriction),
            ["start", "q"] => Ok(Self::StartQ),
            ["noise", "seed"] => Ok(Self::NoiseSeed),
            ["invader", invader, "time"] => Ok(Self::InvaderTime((*invader).to_string())),
            _ => Err(StudyError::UnknownParameter {
                name: name.to_string(),
            }),
        }
    }

    /// Whether values of this parameter are ratios (written with `%` or plain).
    pub fn is_ratio(&self) -> bool {
        matches!(
            self,
            Self::ModelErrorMass
                | Self::ModelErrorLength
                | Self::ModelErrorFriction
                | Self::InvaderTime(_)
        )
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ModelErrorMass => f.write_str("model error mass"),
            Self::ModelErrorLength => f.write_str("model error length"),
            Self::ModelErrorFriction => f.write_str("model error friction"),
            Self::StartQ => f.write_str("start q"),
            Self::NoiseSeed => f.write_str("noise seed"),
            Self::InvaderTime(name) => write!(f, "invader {name} time"),
        }
    }
}

/// One varied parameter: values are drawn uniformly from `[low, high]` (SI:
/// ratios, rad or m; whole numbers for the noise seed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variation {
    pub parameter: Parameter,
    pub low: f64,
    pub high: f64,
}

impl Variation {
    /// A variation from a parameter name and a range text (`-30%..30%`,
    /// `-2deg..2deg`, `-0.01..0.01`, `0..1000` for the noise seed).
    ///
    /// # Errors
    ///
    /// E1301 for an unknown name, E1302 for a malformed range, E1303 for bounds
    /// out of range.
    pub fn parse(name: &str, range: Option<&str>) -> Result<Self, StudyError> {
        let parameter = Parameter::parse(name)?;
        let shown = parameter.to_string();
        let (low, high) = match (&parameter, range) {
            (_, None) => {
                return Err(StudyError::MalformedRange {
                    parameter: shown,
                    text: "(no range)".to_string(),
                });
            }
            (_, Some(text)) => {
                let malformed = || StudyError::MalformedRange {
                    parameter: shown.clone(),
                    text: text.to_string(),
                };
                let (a, b) = text.split_once("..").ok_or_else(malformed)?;
                let low = value(a, parameter.is_ratio()).ok_or_else(malformed)?;
                let high = value(b, parameter.is_ratio()).ok_or_else(malformed)?;
                (low, high)
            }
        };
        let out_of_bounds = |reason: String| StudyError::RangeOutOfBounds {
            parameter: parameter.to_string(),
            reason,
        };
        if !(low.is_finite() && high.is_finite()) {
            return Err(out_of_bounds("the bounds must be finite".to_string()));
        }
        if low > high {
            return Err(out_of_bounds(format!("LOW {low} is above HIGH {high}")));
        }
        let whole = |x: f64| x.fract() == 0.0 && (0.0..=MAX_SEED).contains(&x);
        if parameter == Parameter::NoiseSeed && !(whole(low) && whole(high)) {
            return Err(out_of_bounds(format!(
                "seeds are whole numbers from 0 to 2^53, got {low}..{high}"
            )));
        }
        if parameter.is_ratio() && low <= -1.0 {
            return Err(out_of_bounds(format!(
                "{} % would leave nothing of the quantity",
                low * 100.0
            )));
        }
        Ok(Self {
            parameter,
            low,
            high,
        })
    }

    /// The range as written back: `-30%..30%`, `-0.0349..0.0349` (rad or m).
    pub fn range_text(&self) -> String {
        match self.parameter {
            Parameter::NoiseSeed => format!("{}..{}", self.low, self.high),
            _ if self.parameter.is_ratio() => {
                format!("{}%..{}%", self.low * 100.0, self.high * 100.0)
            }
            _ => format!("{}..{}", self.low, self.high),
        }
    }
}

/// One bound: a number with an optional unit. Ratios take `%` or nothing;
/// offsets take `deg`, `rad`, `mm`, `m` or nothing (SI).
fn value(text: &str, ratio: bool) -> Option<f64> {
    let text = text.trim();
    let units: &[(&str, f64)] = if ratio {
        &[("%", 0.01)]
    } else {
        &[
            ("deg", std::f64::consts::PI / 180.0),
            ("rad", 1.0),
            ("mm", 1e-3),
            ("m", 1.0),
        ]
    };
    let (number, scale) = units
        .iter()
        .find_map(|(unit, scale)| text.strip_suffix(unit).map(|n| (n, *scale)))
        .unwrap_or((text, 1.0));
    let number: f64 = number.trim().parse().ok()?;
    Some(number * scale)
}

/// Checks that `program` has what `variation` changes.
///
/// # Errors
///
/// [`StudyError::NotApplicable`] (E1309).
pub(super) fn applies(variation: &Variation, program: &Program) -> Result<(), StudyError> {
    let not = |reason: String| StudyError::NotApplicable {
        parameter: variation.parameter.to_string(),
        task: program.task.clone(),
        reason,
    };
    match &variation.parameter {
        Parameter::NoiseSeed if program.world.noise.is_none() => {
            Err(not("its world has no `noise`".to_string()))
        }
        Parameter::InvaderTime(name) if !program.world.invaders.iter().any(|i| &i.name == name) => {
            let names: Vec<&str> = program
                .world
                .invaders
                .iter()
                .map(|i| i.name.as_str())
                .collect();
            Err(not(if names.is_empty() {
                "its world has no invader".to_string()
            } else {
                format!(
                    "it has no invader `{name}` (its invaders: {})",
                    names.join(", ")
                )
            }))
        }
        _ => Ok(()),
    }
}

/// How many values a run draws for `variation` (one per joint for `start q`).
pub(super) fn width(variation: &Variation, program: &Program) -> usize {
    match variation.parameter {
        Parameter::StartQ => program.world.start_q.len(),
        _ => 1,
    }
}

/// Changes `program` by the values drawn for `variation`.
pub(super) fn apply(variation: &Variation, values: &[f64], program: &mut Program) {
    let world = &mut program.world;
    match &variation.parameter {
        Parameter::ModelErrorMass => world.model_error.mass = values[0],
        Parameter::ModelErrorLength => world.model_error.length = values[0],
        Parameter::ModelErrorFriction => world.model_error.friction = values[0],
        Parameter::StartQ => {
            for (q, offset) in world.start_q.iter_mut().zip(values) {
                *q += offset;
            }
        }
        Parameter::NoiseSeed => {
            if let Some(noise) = &mut world.noise {
                // Drawn whole, at most 2⁵³: exact as f64.
                noise.seed = values[0] as u64;
            }
        }
        Parameter::InvaderTime(name) => {
            for invader in world.invaders.iter_mut().filter(|i| &i.name == name) {
                invader.motion.time *= 1.0 + values[0];
            }
        }
    }
}
