//! A diagnosis's work as jobs that run elsewhere (natively on threads, in the browser in Web
//! Workers): the first step's baseline fit, each step's candidates ([`CandidateJob`]) and,
//! once the selection has ended, the prediction-error fit of the effects found (its noise
//! levels' search first). A [`DiagnosisJob`] owns what its work needs, a
//! [`DiagnosisOutcome`] what the work found; both cross a worker's message as bytes
//! ([`postcard`]: every f64 to the bit, NaN and infinities included, which JSON cannot
//! carry), so work done in a worker is the work stepped here. The diagnosis hands them out
//! and takes them back ([`super::diagnose::DiagnoseSession::jobs`]).

use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

use super::candidate::{CandidateJob, CandidateOutcome};
use super::diagnosis::PredictionFit;
use super::fit::{
    observer_noise_free, white_box_free, with_effects, Criterion, FitOptions, FitResult, FitSession,
};
use super::predict::{NoiseFit, Prediction};
use super::rebase::{RebaseJob, RebaseOutcome};
use super::starts::PREDICTION_FIT_HORIZON_SECS;
use super::IdentifyError;

/// A piece of a diagnosis's work, with everything it needs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum DiagnosisJob {
    /// The model as given, fitted: the first step's baseline.
    Baseline(Box<BaselineJob>),
    /// One candidate of a step, fitted against the step's baseline.
    Candidate(Box<CandidateJob>),
    /// A step's baseline checked against its candidates' points, fitted again where one is
    /// clearly lower.
    Rebase(Box<RebaseJob>),
    /// The prediction-error fit of the model with every effect found.
    Refit(Box<RefitJob>),
}

/// The work a [`DiagnosisJob`] does, to tell its outcome by (and to take it back, to be done
/// where the diagnosis runs, when it cannot be done elsewhere).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobId {
    Baseline,
    Candidate(EffectId),
    Rebase,
    Refit,
}

/// The first step's baseline: `model` fitted to `record`, the rig's white-box parameters free.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BaselineJob {
    pub(crate) model: Params,
    pub(crate) record: Record,
    pub(crate) options: FitOptions,
}

/// The prediction-error fit of `last` (the model with `effects`, the selection's last fit):
/// the observer's noise levels on their grid, then the white-box parameters, the effects'
/// strengths and the noise levels together ([`refit_session`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RefitJob {
    /// The model as given: which parameters are free.
    pub(crate) model: Params,
    pub(crate) last: Params,
    pub(crate) effects: Vec<EffectId>,
    pub(crate) record: Record,
    pub(crate) options: FitOptions,
}

/// What a [`DiagnosisJob`] found, and its work in sample-runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum DiagnosisOutcome {
    /// The baseline's fit and its prediction at the fitted parameters (for the signatures).
    Baseline(Result<(Box<(FitResult, Prediction)>, usize), IdentifyError>),
    Candidate(Box<CandidateOutcome>),
    Rebase(Box<RebaseOutcome>),
    /// The prediction-error fit (`None` where it could not start or failed: the selection's
    /// own fit stands).
    Refit(Result<(Option<PredictionFit>, usize), IdentifyError>),
}

impl DiagnosisJob {
    /// Which work this is.
    pub fn id(&self) -> JobId {
        match self {
            Self::Baseline(_) => JobId::Baseline,
            Self::Candidate(job) => JobId::Candidate(job.effect()),
            Self::Rebase(_) => JobId::Rebase,
            Self::Refit(_) => JobId::Refit,
        }
    }

    /// Does the work to its end (a worker's or a thread's whole task), on this thread.
    pub fn run(&self) -> DiagnosisOutcome {
        match self {
            Self::Baseline(job) => DiagnosisOutcome::Baseline(job.run()),
            Self::Candidate(job) => DiagnosisOutcome::Candidate(Box::new(job.run())),
            Self::Rebase(job) => DiagnosisOutcome::Rebase(Box::new(job.run())),
            Self::Refit(job) => DiagnosisOutcome::Refit(job.run()),
        }
    }

    /// The job as bytes for a worker's message.
    pub fn to_bytes(&self) -> Result<Vec<u8>, IdentifyError> {
        postcard::to_allocvec(self).map_err(|e| wire_error("a diagnosis's job", e))
    }

    /// A job from [`DiagnosisJob::to_bytes`]'s bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, IdentifyError> {
        postcard::from_bytes(bytes).map_err(|e| wire_error("a diagnosis's job", e))
    }
}

impl DiagnosisOutcome {
    /// The outcome as bytes for a worker's message.
    pub fn to_bytes(&self) -> Result<Vec<u8>, IdentifyError> {
        postcard::to_allocvec(self).map_err(|e| wire_error("a diagnosis's outcome", e))
    }

    /// An outcome from [`DiagnosisOutcome::to_bytes`]'s bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, IdentifyError> {
        postcard::from_bytes(bytes).map_err(|e| wire_error("a diagnosis's outcome", e))
    }
}

fn wire_error(what: &str, error: postcard::Error) -> IdentifyError {
    IdentifyError::Model(format!("{what} could not cross to a worker: {error}"))
}

impl BaselineJob {
    /// The fit, ready to step.
    pub(crate) fn session(
        model: &Params,
        record: &Record,
        options: &FitOptions,
    ) -> Result<FitSession, IdentifyError> {
        FitSession::new(model, &white_box_free(&record.rig), record, options)
    }

    fn run(&self) -> Result<(Box<(FitResult, Prediction)>, usize), IdentifyError> {
        let mut session = Self::session(&self.model, &self.record, &self.options)?;
        while session.step() {}
        Ok((Box::new(session.finished()?), session.sample_runs()))
    }
}

impl RefitJob {
    fn run(&self) -> Result<(Option<PredictionFit>, usize), IdentifyError> {
        let mut search = NoiseFit::new(&self.last, &self.record);
        while search.step(&self.record, usize::MAX)? {}
        let mut sample_runs = search.sample_runs();
        let session = refit_session(
            &self.model,
            &self.effects,
            &search.params(),
            &self.record,
            &self.options,
        )?;
        let refined = session.and_then(|mut session| {
            while session.step() {}
            sample_runs += session.sample_runs();
            refined(&session)
        });
        Ok((refined, sample_runs))
    }
}

/// The prediction-error fit of the model with `effects` from `start` (its noise levels
/// fitted), [`PREDICTION_FIT_HORIZON_SECS`] ahead: the white-box parameters of `model`'s rig,
/// every effect's strength and the observer's noise levels. `None` where it cannot start:
/// the selection's own fit stands.
pub(crate) fn refit_session(
    model: &Params,
    effects: &[EffectId],
    start: &Params,
    record: &Record,
    options: &FitOptions,
) -> Result<Option<FitSession>, IdentifyError> {
    let (_, mut free) = with_effects(model, effects, &record.rig)?;
    free.extend(observer_noise_free(model));
    let options = FitOptions {
        criterion: Criterion::Prediction,
        horizon_secs: PREDICTION_FIT_HORIZON_SECS,
        ..options.clone()
    };
    Ok(FitSession::new(start, &free, record, &options).ok())
}

/// A finished prediction-error fit as the diagnosis reports it; `None` where it failed (a
/// refinement: the selection's own fit stands).
pub(crate) fn refined(session: &FitSession) -> Option<PredictionFit> {
    session.result().ok().map(|result| PredictionFit {
        params: result.fitted,
        fits: result.fits,
        horizon_secs: PREDICTION_FIT_HORIZON_SECS,
        converged: result.converged,
    })
}
