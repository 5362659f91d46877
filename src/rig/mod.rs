//! The rig: what a lab knows of its cart, written as `key: value` facts in one vocabulary for
//! three places: the `# key: value` header lines of a measurement file, a rig file (the same
//! lines without `#`), and the built-in rigs (`thesis`, the default, and `enme403`, from
//! `assets/rigs/`). Later sources override earlier ones: built-in, rig file, file header.
//!
//! Every key is SI with its unit in the name ([`KEYS`]). A number may carry its uncertainty,
//! `motor_resistance_ohm: 0.16 ±50%` or `±0.1` (also written `+-`), or `×4` for an estimate
//! known to within a factor (a quarter to four times): the gray-box fit then
//! estimates it within that range, and takes a fact without one as known. A key not in the
//! vocabulary is kept as text with a warning naming the nearest known key; a known key with a
//! bad value is refused with its line. [`Rig::model`] turns the facts into the model's
//! [`Params`](crate::params::Params): the simulator's defaults (the thesis's cart, `src/params.rs`) for every fact the
//! rig does not state, listed by [`Rig::assumed`].

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::ParamError;
use crate::params::DriveKind;
#[cfg(test)]
use crate::{effects::EffectId, params::Params};

mod fact;
mod keys;
pub mod model;

use fact::{parse_uncertainty, split_uncertainty};
pub use fact::{Fact, FactValue, Origin, Uncertainty};
pub use keys::{key_spec, nearest_key, KeyKind, KeySpec, ESTIMABLE_KEYS, KEYS};

/// The longest RK4 step a rig's model takes, s: the thesis cart's 3 steps a 10 ms sample,
/// measured to follow the effects' switching within 7e-6 m (`IntegrationParams`).
const MAX_INTEGRATION_STEP_SECS: f64 = 0.01 / 3.0;

/// RK4 steps per sample at `sample_time_secs`: steps of at most the thesis cart's 10/3 ms.
pub fn integration_steps(sample_time_secs: f64) -> u32 {
    (sample_time_secs / MAX_INTEGRATION_STEP_SECS - 1e-9)
        .ceil()
        .clamp(1.0, 10_000.0) as u32
}

/// The built-in rigs by name, as rig files.
pub const BUILT_IN: &[(&str, &str)] = &[
    ("thesis", include_str!("../../assets/rigs/thesis.rig")),
    ("enme403", include_str!("../../assets/rigs/enme403.rig")),
];

/// Why a rig's facts were refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RigError {
    #[error("line {line}: `{key}`: {message}")]
    BadValue {
        line: usize,
        key: String,
        message: String,
    },
    #[error("line {line}: `{text}` is not `key: value`")]
    Syntax { line: usize, text: String },
    #[error("no built-in rig `{name}` (there are: {known})")]
    UnknownRig { name: String, known: String },
    #[error("the rig's facts do not make a cart: {0}")]
    Model(#[from] ParamError),
}

/// A warning about a rig's facts that does not stop it from being used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigWarning {
    pub origin: Origin,
    pub line: usize,
    pub message: String,
}

impl fmt::Display for RigWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "{}, line {}: {}", self.origin, self.line, self.message)
        } else {
            write!(f, "{}: {}", self.origin, self.message)
        }
    }
}

/// A rig: its facts by key, and the warnings reading them gave.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rig {
    facts: BTreeMap<String, Fact>,
    warnings: Vec<RigWarning>,
}

impl Rig {
    /// The names of the built-in rigs.
    pub fn built_in_names() -> Vec<&'static str> {
        BUILT_IN.iter().map(|(name, _)| *name).collect()
    }

    /// A built-in rig by name.
    pub fn built_in(name: &str) -> Result<Self, RigError> {
        let Some((name, text)) = BUILT_IN.iter().find(|(known, _)| *known == name) else {
            return Err(RigError::UnknownRig {
                name: name.into(),
                known: Self::built_in_names().join(", "),
            });
        };
        Self::parse(text, Origin::BuiltIn((*name).into()))
    }

    /// The default rig, the thesis's cart.
    pub fn thesis() -> Self {
        // The built-in file is part of the program and tested to parse.
        Self::built_in("thesis").unwrap_or_default()
    }

    /// Reads a rig file: one `key: value` per line; blank lines and lines starting with `#`
    /// are comments.
    pub fn parse(text: &str, origin: Origin) -> Result<Self, RigError> {
        let mut rig = Self::default();
        for (index, raw) in text.lines().enumerate() {
            let content = raw.trim();
            if content.is_empty() || content.starts_with('#') {
                continue;
            }
            let Some((key, value)) = content.split_once(':') else {
                return Err(RigError::Syntax {
                    line: index + 1,
                    text: content.into(),
                });
            };
            rig.add(key.trim(), value.trim(), index + 1, origin.clone())?;
        }
        Ok(rig)
    }

    /// Adds one fact read from `line`, replacing an earlier one of the same key. A key not in
    /// the vocabulary is kept as text with a warning; a bad value is an error.
    pub fn add(
        &mut self,
        key: &str,
        value_text: &str,
        line: usize,
        origin: Origin,
    ) -> Result<(), RigError> {
        let bad = |message: String| RigError::BadValue {
            line,
            key: key.into(),
            message,
        };
        let Some(spec) = key_spec(key) else {
            self.warnings.push(RigWarning {
                origin: origin.clone(),
                line,
                message: format!(
                    "unknown key `{key}` (did you mean `{}`?); kept as a note",
                    nearest_key(key)
                ),
            });
            self.facts.insert(
                key.into(),
                Fact {
                    value: FactValue::Text(value_text.into()),
                    uncertainty: None,
                    origin,
                    line,
                },
            );
            return Ok(());
        };
        let (value, uncertainty) = match spec.kind {
            KeyKind::Text => (FactValue::Text(value_text.into()), None),
            KeyKind::Drive => {
                let drive = match value_text {
                    "worm_tyre" => DriveKind::WormTyre,
                    "gear" => DriveKind::Gear,
                    other => {
                        return Err(bad(format!(
                            "no drive `{other}` (there are: worm_tyre, gear)"
                        )))
                    }
                };
                (FactValue::Drive(drive), None)
            }
            KeyKind::Number {
                min,
                min_exclusive,
                max,
                unit,
                what,
            } => {
                let (number_text, uncertainty_text) = split_uncertainty(value_text);
                let number: f64 = number_text
                    .parse()
                    .map_err(|_| bad(format!("`{number_text}` is not a number")))?;
                let below = if min_exclusive {
                    number <= min
                } else {
                    number < min
                };
                if number.is_finite() && number < 0.0 && min >= 0.0 {
                    return Err(bad(format!("{number} must be positive")));
                }
                if !number.is_finite() || below || number > max {
                    let from = if min_exclusive { "above" } else { "from" };
                    return Err(bad(format!(
                        "{number} {unit} is not a {what} ({from} {min} to {max} {unit})"
                    )));
                }
                let uncertainty = uncertainty_text
                    .map(|text| parse_uncertainty(text).map_err(bad))
                    .transpose()?;
                match uncertainty {
                    // A fit searches the fact within the range: a range of no width (`0 ±10%`,
                    // `0 ×4`, `±0`) would pin it while saying it is estimated.
                    Some(uncertainty) if ESTIMABLE_KEYS.contains(&key) => {
                        let (lo, hi) = uncertainty.bounds(number);
                        if hi <= lo {
                            return Err(bad(format!(
                                "{number} {uncertainty} leaves no range to estimate in: state \
                                 the uncertainty in the fact's unit ({number} ±amount), or \
                                 leave it out for a known fact"
                            )));
                        }
                    }
                    Some(uncertainty) => self.warnings.push(RigWarning {
                        origin: origin.clone(),
                        line,
                        message: format!(
                            "`{key}` is not estimated by a fit (the interface's facts and the \
                             effects' are taken as stated): its uncertainty {uncertainty} is \
                             ignored"
                        ),
                    }),
                    None => {}
                }
                (FactValue::Number(number), uncertainty)
            }
        };
        self.facts.insert(
            key.into(),
            Fact {
                value,
                uncertainty,
                origin,
                line,
            },
        );
        Ok(())
    }

    /// This rig with `later`'s facts laid over it (and its warnings added).
    pub fn overlay(&mut self, later: &Rig) {
        for (key, fact) in &later.facts {
            self.facts.insert(key.clone(), fact.clone());
        }
        self.warnings.extend(later.warnings.iter().cloned());
    }

    /// The fact of `key`.
    pub fn fact(&self, key: &str) -> Option<&Fact> {
        self.facts.get(key)
    }

    /// The number of `key`, when stated.
    pub fn number(&self, key: &str) -> Option<f64> {
        match self.facts.get(key)?.value {
            FactValue::Number(number) => Some(number),
            _ => None,
        }
    }

    /// The text of `key`, when stated.
    pub fn text(&self, key: &str) -> Option<&str> {
        match &self.facts.get(key)?.value {
            FactValue::Text(text) => Some(text),
            _ => None,
        }
    }

    /// The drive, the thesis's worm and tyres when not stated.
    pub fn drive(&self) -> DriveKind {
        match self.facts.get("drive").map(|fact| &fact.value) {
            Some(FactValue::Drive(drive)) => *drive,
            _ => DriveKind::WormTyre,
        }
    }

    /// Every fact, by key.
    pub fn facts(&self) -> impl Iterator<Item = (&str, &Fact)> {
        self.facts.iter().map(|(key, fact)| (key.as_str(), fact))
    }

    /// The warnings reading the facts gave.
    pub fn warnings(&self) -> &[RigWarning] {
        &self.warnings
    }

    /// The facts with an uncertainty, to be estimated by a fit: key, value and bounds.
    pub fn uncertain(&self) -> Vec<(&str, f64, (f64, f64))> {
        self.facts()
            .filter_map(|(key, fact)| match (&fact.value, fact.uncertainty) {
                (FactValue::Number(value), Some(uncertainty)) => {
                    Some((key, *value, uncertainty.bounds(*value)))
                }
                _ => None,
            })
            .collect()
    }

    /// The rig as a rig file.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for (key, fact) in &self.facts {
            out.push_str(&format!("{key}: {}\n", fact.value_text()));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_rig_parses_without_warnings_and_makes_a_cart() {
        for name in Rig::built_in_names() {
            let rig = Rig::built_in(name).expect(name);
            assert!(rig.warnings().is_empty(), "{name}: {:?}", rig.warnings());
            rig.model().expect(name);
        }
    }

    #[test]
    fn the_thesis_rig_is_the_simulators_default_cart() {
        let model = Rig::thesis().model().expect("the thesis's cart");
        let mut expected = Params::default();
        expected.effects = crate::effects::Effects::none();
        expected.effects.set_enabled(EffectId::Quantization, true);
        expected.effects.set_enabled(EffectId::SensorNoise, true);
        assert_eq!(model, expected);
        assert!(Rig::thesis().assumed().contains(&"stick_mass_kg"));
    }

    #[test]
    fn later_facts_override_earlier_ones() {
        let mut rig = Rig::built_in("enme403").expect("built in");
        let header =
            Rig::parse("cart_mass_kg: 2\ndrive: worm_tyre\n", Origin::Header).expect("facts");
        rig.overlay(&header);
        assert_eq!(rig.number("cart_mass_kg"), Some(2.0));
        assert_eq!(
            rig.fact("cart_mass_kg").map(|f| &f.origin),
            Some(&Origin::Header)
        );
        assert_eq!(rig.drive(), DriveKind::WormTyre);
        assert_eq!(rig.number("gear_ratio"), Some(3.71));
        let model = rig.model().expect("a cart");
        assert_eq!(model.cart.mass_kg, 2.0);
        assert!((model.motor.gear_ratio - 1.0 / 3.71).abs() < 1e-15);
    }

    #[test]
    fn bad_values_are_refused_with_the_line() {
        for (text, words) in [
            (
                "cart_mass_kg: heavy",
                "line 1: `cart_mass_kg`: `heavy` is not a number",
            ),
            (
                "\ncart_mass_kg: -2",
                "line 2: `cart_mass_kg`: -2 must be positive",
            ),
            ("drive: hovercraft", "no drive `hovercraft`"),
            ("gear_ratio: 0.5", "at least 1"),
            ("sample_time_s: 10", "not a sample time"),
            ("motor_resistance_ohm: 1 ±lots", "not a number"),
            ("motor_inductance_h: 0 ±10%", "no range to estimate in"),
            ("motor_inductance_h: 0 ×4", "no range to estimate in"),
            ("cart_mass_kg: 1.6 ±0", "no range to estimate in"),
            ("just words", "line 1: `just words` is not `key: value`"),
        ] {
            let error = Rig::parse(text, Origin::RigFile).expect_err(text);
            assert!(
                error.to_string().contains(words),
                "`{error}` lacks `{words}`"
            );
        }
        let error = Rig::built_in("quanser").expect_err("not built in");
        assert!(error.to_string().contains("thesis, enme403"), "{error}");
    }

    #[test]
    fn an_uncertainty_is_relative_or_absolute() {
        let mut rig = Rig::default();
        rig.add("motor_resistance_ohm", "0.16 ±50%", 3, Origin::RigFile)
            .expect("relative");
        rig.add("cart_mass_kg", "1.6 +- 0.1", 4, Origin::RigFile)
            .expect("absolute");
        rig.add("driver_gain", "8 ×4", 5, Origin::RigFile)
            .expect("a factor");
        let bounds = rig.uncertain();
        assert_eq!(bounds.len(), 3);
        let range_of = |key: &str| {
            bounds
                .iter()
                .find(|(k, _, _)| *k == key)
                .map(|(_, _, range)| *range)
                .expect(key)
        };
        let close =
            |(a, b): (f64, f64), (c, d): (f64, f64)| (a - c).abs() < 1e-12 && (b - d).abs() < 1e-12;
        assert!(close(range_of("motor_resistance_ohm"), (0.08, 0.24)));
        assert!(close(range_of("cart_mass_kg"), (1.5, 1.7)));
        assert!(close(range_of("driver_gain"), (2.0, 32.0)));
        assert!(rig.warnings().is_empty(), "{:?}", rig.warnings());
    }

    #[test]
    fn an_uncertainty_no_fit_estimates_is_warned_of_with_its_line() {
        // The sample time is the interface's: a fit takes it as stated.
        let rig = Rig::parse(
            "cart_mass_kg: 1.6\nsample_time_s: 0.001 ±10%\n",
            Origin::RigFile,
        )
        .expect("parses");
        let [warning] = rig.warnings() else {
            panic!("{:?}", rig.warnings());
        };
        assert_eq!(warning.line, 2);
        assert!(warning.message.contains("`sample_time_s`"), "{warning}");
        assert!(warning.message.contains("±10%"), "{warning}");
    }

    #[test]
    fn a_misspelt_key_warns_with_the_nearest_known_one() {
        let rig = Rig::parse("cart_mas_kg: 1.2\n", Origin::RigFile).expect("a warning only");
        assert_eq!(rig.warnings().len(), 1);
        assert!(rig.warnings()[0].message.contains("`cart_mass_kg`"));
        assert_eq!(rig.warnings()[0].line, 1);
    }
}
