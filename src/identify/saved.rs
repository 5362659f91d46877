//! A fitted model saved as JSON, to be compared with another run of the same rig
//! (cross-validation: fit on one run, predict another). The file holds the rig's facts as the
//! record stated them, the model's whole configuration with the fitted values in it, each
//! fitted value with its standard deviation and bounds, the effects the model has, and which
//! record (and which stretch of it) it was fitted on.
//!
//! Loaded for a record, a model must be of the same rig: the same drive and the same
//! pendulum (length, mass, centre of mass and inertia, to 0.1 %); anything else is refused
//! with what differs, since a model of another cart predicts nothing about this one.

use serde::{Deserialize, Serialize};

use crate::effects::{EffectId, CANDIDATES};
use crate::measurement::Record;
use crate::params::Params;
use crate::rig::Rig;

use super::fit::FittedParam;
use super::IdentifyError;

/// The format's name and version, the file's `format` field.
pub const FORMAT: &str = "pendulab-model-1";

/// Which record a model was fitted on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedOn {
    /// The record's `source` fact, when it has one.
    pub source: Option<String>,
    pub samples: usize,
    pub sample_time_secs: f64,
    /// The stretch used, s from the record's first sample (the whole record when `None`).
    pub span_secs: Option<(f64, f64)>,
}

/// A saved model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedModel {
    pub format: String,
    /// The rig's facts, with where each came from.
    pub rig: Rig,
    /// The model: the rig's white-box model with the effects and the fitted values in it.
    pub params: Params,
    /// The fitted values, with their standard deviations and bounds.
    pub fitted: Vec<FittedParam>,
    /// The ids of the effects the model has beyond the interface's (in the candidates' order).
    pub effects: Vec<String>,
    pub fitted_on: FittedOn,
}

impl SavedModel {
    /// The model `params` fitted (`fitted`) on `record` (its stretch `span_secs`).
    pub fn new(
        params: &Params,
        fitted: &[FittedParam],
        record: &Record,
        span_secs: Option<(f64, f64)>,
    ) -> Self {
        Self {
            format: FORMAT.into(),
            rig: record.rig.clone(),
            params: params.clone(),
            fitted: fitted.to_vec(),
            effects: CANDIDATES
                .into_iter()
                .filter(|e| params.effects.is_enabled(*e))
                .map(|e| e.id().to_string())
                .collect(),
            fitted_on: FittedOn {
                source: record.rig.text("source").map(str::to_string),
                samples: record.len(),
                sample_time_secs: record.sample_time_secs,
                span_secs,
            },
        }
    }

    /// The file's text.
    pub fn to_json(&self) -> Result<String, IdentifyError> {
        serde_json::to_string_pretty(self).map_err(|e| IdentifyError::Model(e.to_string()))
    }

    /// Reads a saved model; its configuration must be valid and its effects known.
    pub fn from_json(text: &str) -> Result<Self, IdentifyError> {
        let saved: Self =
            serde_json::from_str(text).map_err(|e| IdentifyError::Model(e.to_string()))?;
        if saved.format != FORMAT {
            return Err(IdentifyError::Model(format!(
                "format `{}` is not `{FORMAT}`",
                saved.format
            )));
        }
        saved.params.validate()?;
        for id in &saved.effects {
            EffectId::from_id(id).map_err(|e| IdentifyError::Model(e.to_string()))?;
        }
        Ok(saved)
    }

    /// Whether a text is a saved model (rather than a plain configuration).
    pub fn is_saved_model(text: &str) -> bool {
        serde_json::from_str::<serde_json::Value>(text)
            .ok()
            .and_then(|v| {
                v.get("format")
                    .and_then(|f| f.as_str())
                    .map(|f| f == FORMAT)
            })
            .unwrap_or(false)
    }

    /// The model for `record`, at its sample time, when the record is of the same rig.
    pub fn model_for(&self, record: &Record) -> Result<Params, IdentifyError> {
        let theirs = record
            .rig
            .model()
            .map_err(|e| IdentifyError::Model(e.to_string()))?;
        let ours = &self.params;
        if theirs.motor.drive != ours.motor.drive {
            return Err(IdentifyError::Model(format!(
                "the model is of a `{}` drive, the record's rig has a `{}` drive",
                ours.motor.drive.id(),
                theirs.motor.drive.id()
            )));
        }
        let (a, b) = (&ours.stick, &theirs.stick);
        let pendulum = [
            ("stick_length_m", a.length_m, b.length_m),
            ("stick_mass_kg", a.mass_kg, b.mass_kg),
            ("stick_com_m", a.com_from_pivot_m(), b.com_from_pivot_m()),
            (
                "stick_inertia_com_kg_m2",
                a.inertia_about_com_kg_m2(),
                b.inertia_about_com_kg_m2(),
            ),
        ];
        for (key, model_value, record_value) in pendulum {
            // A fact the rig states with an uncertainty was fitted within it: a model fitted
            // on another run of the rig may sit anywhere in that range.
            let slack = 1e-3 * record_value.abs().max(1e-12);
            let uncertainty = record.rig.fact(key).and_then(|fact| fact.uncertainty);
            let (lo, hi) =
                uncertainty.map_or((record_value, record_value), |u| u.bounds(record_value));
            if model_value < lo - slack || model_value > hi + slack {
                let stated = match uncertainty {
                    Some(u) => format!("{record_value} {u}"),
                    None => record_value.to_string(),
                };
                return Err(IdentifyError::Model(format!(
                    "the model's `{key}` is {model_value}, the record's rig has {stated}: \
                     a model of another pendulum"
                )));
            }
        }
        let mut params = ours.clone();
        params.interface.sample_time_secs = record.sample_time_secs;
        params.integration = theirs.integration.clone();
        params.validate()?;
        Ok(params)
    }
}
