//! The diagnosis's last stage: once the selection has named effects, the model with them
//! fitted again by the true prediction (the observer's noise levels on their grid, then the
//! physics, the strengths and the noise levels together, [`PREDICTION_FIT_HORIZON_SECS`]
//! ahead; [`crate::identify::work::refit_session`]),
//! [`crate::identify::fit::STEP_SAMPLE_RUNS`] of predicting a step; its strengths are the
//! ones the diagnosis reports ([`PredictionFit`]).
//!
//! [`PREDICTION_FIT_HORIZON_SECS`]: crate::identify::starts::PREDICTION_FIT_HORIZON_SECS

use crate::params::Params;

use super::{DiagnoseSession, PredictionFit, Stage};
use crate::identify::fit::{FitResult, FitSession, STEP_SAMPLE_RUNS};
use crate::identify::predict::NoiseFit;
use crate::identify::work::{refined, refit_session};
use crate::identify::IdentifyError;

impl DiagnoseSession {
    /// The selection has ended with `last`, the model with every effect found: with effects
    /// found, their prediction-error fit follows; without, the diagnosis is done.
    pub(super) fn end_selection(&mut self, last: FitResult) -> Stage {
        if self.steps.is_empty() {
            self.finish(&last, None);
            return Stage::Done;
        }
        Stage::Noise {
            search: Box::new(NoiseFit::new(&last.params, &self.record)),
            last: Box::new(last),
        }
    }

    /// One prediction of the noise levels' search; once done, the prediction-error fit starts
    /// from the levels found.
    pub(super) fn step_noise(
        &mut self,
        mut search: Box<NoiseFit>,
        last: Box<FitResult>,
    ) -> Result<Stage, IdentifyError> {
        if search.step(&self.record, STEP_SAMPLE_RUNS)? {
            return Ok(Stage::Noise { search, last });
        }
        self.sample_runs += search.sample_runs();
        self.prediction_fit(&search.params(), last)
    }

    /// One step of the prediction-error fit; once done, the diagnosis with it.
    pub(super) fn step_predicting(
        &mut self,
        mut session: Box<FitSession>,
        last: Box<FitResult>,
    ) -> Stage {
        if session.step() {
            return Stage::Predicting { session, last };
        }
        self.sample_runs += session.sample_runs();
        self.end_refit(&last, refined(&session))
    }

    /// The diagnosis, with the prediction-error fit of `last` where there is one.
    pub(super) fn end_refit(&mut self, last: &FitResult, refined: Option<PredictionFit>) -> Stage {
        self.finish(last, refined);
        Stage::Done
    }

    /// The prediction-error fit of `last`'s model from `start` (its noise levels fitted):
    /// the white-box parameters, every effect's strength and the noise levels.
    pub(super) fn prediction_fit(
        &mut self,
        start: &Params,
        last: Box<FitResult>,
    ) -> Result<Stage, IdentifyError> {
        let effects = self.found_in_order();
        match refit_session(&self.model, &effects, start, &self.record, &self.options)? {
            Some(session) => Ok(Stage::Predicting {
                session: Box::new(session),
                last,
            }),
            None => Ok(self.end_refit(&last, None)),
        }
    }
}
