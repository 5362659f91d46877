//! Cross-validation in the workspace: the stretch of the record the model is judged on (the
//! whole run, its first half or its second), the fitted model saved as the CLI's model JSON
//! (`identify::saved`, `pendulab fit --save`), and a saved model loaded to be judged on
//! the record in use. Fit on the first half, save, take the second half, load: the fits shown
//! are then of data the model was not fitted on (Ljung 16.4, cross-validation). And the model
//! handed to the simulator, with its fitted facts marked and the record's controller, to tune
//! the cart as the lab tuned the real one.

use crate::identify::predict::Predictor;
use crate::identify::replay::{experiment, ReplayError};
use crate::identify::saved::SavedModel;
use crate::identify::IdentifyError;
use crate::measurement::Record;
use crate::rig::Origin;

use super::{LoadedModel, MeasureState, ModelForSimulator, Stretch};

impl Stretch {
    /// From and to, s after the record's first sample, of a record `duration_secs` long
    /// (`None`: the whole record).
    pub fn span_secs(self, duration_secs: f64) -> Option<(f64, f64)> {
        let half = 0.5 * duration_secs;
        match self {
            Self::Whole => None,
            Self::FirstHalf => Some((0.0, half)),
            // To a sample beyond the end, so that the last sample is in.
            Self::SecondHalf => Some((half, duration_secs + 1.0)),
        }
    }

    /// The stretch in words.
    pub fn label(self) -> &'static str {
        match self {
            Self::Whole => "the whole run",
            Self::FirstHalf => "its first half",
            Self::SecondHalf => "its second half",
        }
    }
}

/// A stretch as the saved model's file states it, in words.
pub fn span_words(span_secs: Option<(f64, f64)>) -> String {
    match span_secs {
        None => "the whole record".into(),
        Some((from, to)) => format!("{from:.2} to {to:.2} s"),
    }
}

impl MeasureState {
    /// The stretch in use, s from the loaded record's first sample (the frame a saved model's
    /// `fitted_on.span_secs` is in), to its last sample; `None` for the whole record.
    pub fn stretch_span_secs(&self) -> Option<(f64, f64)> {
        let whole = self.whole.as_ref()?;
        let duration_secs = whole.duration_secs();
        let (from, to) = self.stretch.span_secs(duration_secs)?;
        Some((from, to.min(duration_secs)))
    }

    /// The record the stretch's predictions run on and where the stretch begins in it: the
    /// loaded record up to the stretch's end, so that the stretch's first restart starts from
    /// the data before it as every later one does (`pendulab compare --span` alike).
    pub(super) fn stretch_with_past(&self) -> Option<(Record, usize)> {
        let record = self.record.as_ref()?;
        let span = self.whole.as_ref().and_then(|whole| {
            let (from, to) = self.stretch.span_secs(whole.duration_secs())?;
            whole.span_with_past(from, to).ok()
        });
        Some(span.unwrap_or_else(|| (record.clone(), 0)))
    }

    /// The model's observer along [`MeasureState::stretch_with_past`]'s record, that record,
    /// and where the stretch begins in it: what the stretch's predictions start from.
    pub(super) fn stretch_predictor(&self) -> Result<(Predictor, Record, usize), IdentifyError> {
        let (record, first) = self
            .stretch_with_past()
            .ok_or_else(|| IdentifyError::Simulation("no record loaded".into()))?;
        Ok((Predictor::new(&self.model, &record)?, record, first))
    }

    /// Judges the model on `stretch` of the loaded record; the model stays as it is.
    pub(super) fn use_stretch(&mut self, stretch: Stretch) {
        let Some(whole) = &self.whole else {
            self.message = Some("load a measurement first".into());
            return;
        };
        let record = match stretch.span_secs(whole.duration_secs()) {
            None => whole.clone(),
            Some((from, to)) => match whole.span(from, to) {
                Ok(part) => part,
                Err(error) => {
                    self.message = Some(format!("{}: {error}", stretch.label()));
                    return;
                }
            },
        };
        self.record = Some(record);
        self.stretch = stretch;
        self.forget_results();
        self.refresh();
        self.push_ledger(format!("judged on {}", stretch.label()));
    }

    /// The model as the CLI's model JSON, fitted on the stretch in use, for the shell to
    /// save (`take_model_file`).
    pub(super) fn prepare_model_file(&mut self) {
        let (Some(record), Some(whole)) = (&self.record, &self.whole) else {
            self.message = Some("load a measurement first".into());
            return;
        };
        let span = self.stretch.span_secs(whole.duration_secs());
        match SavedModel::new(&self.model, &self.fitted, record, span).to_json() {
            Ok(json) => self.model_file = Some(("pendulab-model.json".into(), json)),
            Err(error) => self.message = Some(format!("model not saved: {error}")),
        }
    }

    /// A saved model, to be judged on the record in use: refused (and nothing changed) when
    /// it does not parse or is of another rig's cart.
    pub(super) fn load_model(&mut self, name: String, text: &str) {
        let Some(record) = &self.record else {
            self.message = Some(format!("{name}: load a measurement first, then the model"));
            return;
        };
        let loaded = SavedModel::from_json(text).and_then(|saved| {
            let params = saved.model_for(record)?;
            Ok((saved, params))
        });
        match loaded {
            Ok((saved, params)) => {
                self.model = params;
                self.fitted = saved.fitted.clone();
                self.job = None;
                self.refresh();
                self.push_ledger(format!(
                    "model {name} (fitted on {})",
                    span_words(saved.fitted_on.span_secs)
                ));
                self.loaded_model = Some(LoadedModel {
                    name,
                    fitted_on: saved.fitted_on,
                    fitted_count: saved.fitted.len(),
                });
            }
            Err(error) => self.message = Some(format!("{name} not loaded: {error}")),
        }
    }

    /// The model for the simulator: its rig with every fact the model changed marked fitted,
    /// and the record's experiment (its first stated gains, its reference, its first state)
    /// when it states one, else the model for the simulator's own controller.
    pub(super) fn prepare_for_simulator(&mut self) {
        let Some(record) = &self.record else {
            self.message = Some("load a measurement first".into());
            return;
        };
        let mut rig = record.rig.clone();
        rig.follow(&self.model, Origin::Fitted);
        let (params, with_record_controller) = match experiment(&self.model, record) {
            Ok(params) => (params, true),
            Err(ReplayError::NoController) => (self.model.clone(), false),
            Err(error) => {
                self.message = Some(format!("not handed to the simulator: {error}"));
                return;
            }
        };
        let what = if self.has_fitted() {
            "fitted on"
        } else {
            "white box of"
        };
        self.for_simulator = Some(ModelForSimulator {
            name: format!("{what} {}", self.source),
            rig,
            params,
            with_record_controller,
        });
    }
}
