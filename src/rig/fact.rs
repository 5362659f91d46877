//! A rig's fact: its value, how sure it is (an uncertainty), where it came from and on which
//! line, and the reading of `0.16 ±50%`, `±0.1` and `×4`.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::params::DriveKind;

/// Where a fact came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// A built-in rig, by name.
    BuiltIn(String),
    /// A rig file the user gave.
    RigFile,
    /// The measurement file's header.
    Header,
    /// Estimated by a fit.
    Fitted,
    /// Changed by hand in the app (a fact edited, a slider moved).
    Edited,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BuiltIn(name) => write!(f, "built-in rig `{name}`"),
            Self::RigFile => f.write_str("rig file"),
            Self::Header => f.write_str("measurement's header"),
            Self::Fitted => f.write_str("fit"),
            Self::Edited => f.write_str("edited"),
        }
    }
}

/// How sure a number is: ± a share of it, ± an amount in its unit, or within a factor of it
/// (`×4`: a quarter to four times, for an estimate known only to its order of magnitude).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Uncertainty {
    /// ± this fraction of the value (`±50%` is 0.5).
    Relative(f64),
    /// ± this much, in the value's unit.
    Absolute(f64),
    /// From the value divided by this to the value times it (at least 1).
    Factor(f64),
}

impl Uncertainty {
    /// The interval the value may lie in.
    pub fn bounds(&self, value: f64) -> (f64, f64) {
        let half = match *self {
            Self::Relative(share) => share * value.abs(),
            Self::Absolute(amount) => amount,
            Self::Factor(factor) => return (value / factor, value * factor),
        };
        (value - half, value + half)
    }
}

impl fmt::Display for Uncertainty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Relative(share) => write!(f, "±{}%", share * 100.0),
            Self::Absolute(amount) => write!(f, "±{amount}"),
            Self::Factor(factor) => write!(f, "×{factor}"),
        }
    }
}

/// A fact's value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FactValue {
    Number(f64),
    Text(String),
    Drive(DriveKind),
}

/// One fact: its value, how sure it is, where it came from and on which line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fact {
    pub value: FactValue,
    pub uncertainty: Option<Uncertainty>,
    pub origin: Origin,
    /// The line it was read from, counted from 1 (0 when it was not read from text).
    pub line: usize,
}

impl Fact {
    /// The value as a rig file writes it.
    pub fn value_text(&self) -> String {
        let value = match &self.value {
            FactValue::Number(number) => number.to_string(),
            FactValue::Text(text) => text.clone(),
            FactValue::Drive(drive) => drive.id().to_string(),
        };
        match self.uncertainty {
            Some(uncertainty) => format!("{value} {uncertainty}"),
            None => value,
        }
    }
}

/// Splits `0.16 ±50%` (or `8 ×4`) into the number and the uncertainty's text (with its
/// marker for a factor).
pub(super) fn split_uncertainty(text: &str) -> (&str, Option<&str>) {
    for marker in ["±", "+/-", "+-"] {
        if let Some((number, rest)) = text.split_once(marker) {
            return (number.trim(), Some(rest.trim()));
        }
    }
    for marker in ["×", " x"] {
        if let Some(at) = text.find(marker) {
            return (text[..at].trim(), Some(text[at..].trim()));
        }
    }
    (text.trim(), None)
}

pub(super) fn parse_uncertainty(text: &str) -> Result<Uncertainty, String> {
    if let Some(factor_text) = text.strip_prefix('×').or_else(|| text.strip_prefix('x')) {
        let factor: f64 = factor_text
            .trim()
            .parse()
            .map_err(|_| format!("uncertainty `{text}` is not a factor"))?;
        if !(factor.is_finite() && factor >= 1.0) {
            return Err(format!(
                "uncertainty `{text}` must be a factor of at least 1"
            ));
        }
        return Ok(Uncertainty::Factor(factor));
    }
    let (number_text, relative) = match text.strip_suffix('%') {
        Some(number) => (number.trim(), true),
        None => (text, false),
    };
    let amount: f64 = number_text
        .parse()
        .map_err(|_| format!("uncertainty `±{text}` is not a number"))?;
    if !(amount.is_finite() && amount >= 0.0) {
        return Err(format!("uncertainty `±{text}` must be positive"));
    }
    Ok(if relative {
        Uncertainty::Relative(amount / 100.0)
    } else {
        Uncertainty::Absolute(amount)
    })
}
