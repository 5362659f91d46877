//! Diagnose the missing effects: fit the model as it is (the baseline), then, for each
//! candidate effect it lacks, the model with that effect added; rank the candidates by the
//! Bayesian information criterion, add the best when it removes clearly more than noise, and
//! look again from the model with it (forward selection), until no candidate does or
//! [`MAX_EFFECTS`] are found.
//!
//! BIC = n_eff ln(RSS / n) + k ln(n_eff) (Schwarz 1978; Ljung section 16.4), with n_eff the
//! residuals' effective sample size n / τ: k-step prediction errors are correlated over the
//! horizon, and counting every sample as independent would make any extra parameter look
//! significant. A candidate's score is BIC_baseline - BIC_candidate; a step adds the best
//! candidate when its score exceeds [`VERDICT_SCORE`] (Kass and Raftery, 1995: a BIC
//! difference over 10 is "very strong" evidence), and stops otherwise.
//!
//! Each candidate is a nested model of its step's baseline: it starts from the baseline's fit
//! with its strength at the best of a coarse grid over its bounds and of its "off" value (the
//! cost of a hybrid effect is not convex in its strength: a dead zone smaller than the
//! excitation's step changes nothing), then Levenberg-Marquardt moves the strength, the
//! white-box parameters and the strengths found before together; in the first step it does so
//! again from the model as given with the same strength, and the better of the two fits
//! stands (the strength trades against the white-box parameters, and the cost has more than
//! one valley). A candidate never scores a lower fit than its baseline: one whose searches
//! ended above the baseline's cost is reported at the limit of its strength off
//! ([`Candidate::at_off`]). The converse holds as well: once a step's candidates are in, the
//! baseline's model at each significant candidate's point (its effect off) is predicted, and
//! where one is clearly below the baseline's fitted cost the baseline's search stopped short:
//! it is fitted again from there and the step's candidates again from it, once a step
//! ([`RebaseJob`], [`REBASE_SCORE`]).
//!
//! Once the selection has named effects, the model with them is fitted again by the true
//! prediction (the prediction-error method: the observer's noise levels on their grid, then
//! the physics, the strengths and the noise levels together, [`PREDICTION_FIT_HORIZON_SECS`]
//! ahead; [`PredictionFit`]): the segment fit ranks nested candidates robustly, but its start
//! states, fitted to each segment's own data, take up part of some effects (a pivot's
//! stick-slip most: its torque comes out 47 to 99 % low, `tests/identify.rs`), so the
//! strengths the diagnosis reports are the prediction-error fit's.

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

pub use super::diagnosis::{
    Candidate, Diagnosis, PredictionFit, RebasedBaseline, Remaining, SelectionStep, ALIKE_SCORE,
    SOMETHING_ELSE_RATIO, VERDICT_SCORE,
};

use super::candidate::CandidateFit;
use super::diagnosis::{fits_are, signature_words, summary};
use super::fit::{
    effect_free_on, white_box_free, Criterion, FitOptions, FitResult, FitSession, FittedParam,
    FreeParam,
};
use super::information::Shortfall;
use super::predict::{horizon_samples, Fits, NoiseFit, Prediction};
use super::rebase::RebaseFit;
use super::residuals::{analyse, Signatures};
use super::segment::segment_predict;
use super::starts::PREDICTION_FIT_HORIZON_SECS;
use super::work::BaselineJob;
use super::{IdentifyError, CANDIDATES};

mod jobs;
mod rebase;
mod refit;

use super::candidate::{canonical_position, step_free};
pub use super::candidate::{CandidateJob, CandidateOutcome};
pub use super::rebase::{RebaseJob, RebaseOutcome, REBASE_SCORE};
pub use super::work::{DiagnosisJob, DiagnosisOutcome, JobId};

/// The most effects a diagnosis adds: the independent cart's files hide up to three.
pub const MAX_EFFECTS: usize = 3;

/// The slowest rate a diagnosis fits at, s: the thesis's 10 ms, at which every candidate is
/// tested on our generator's carts (`tests/identify.rs`), with RK4 steps of 3.3 ms inside a
/// sample; an upright pendulum's unstable pole (4 to 5 rad/s) and a drive's time constants
/// (25 ms and longer) span many samples there.
pub const FIT_SAMPLE_TIME_SECS: f64 = 0.01;

/// The options of a diagnosis that ranks its candidates by the true prediction
/// [`PREDICTION_FIT_HORIZON_SECS`] ahead ([`Criterion::Prediction`], the observer at its
/// stated noise levels) instead of the segment fit: the baseline and every candidate fitted by
/// the prediction-error method (each candidate's strength still started from the segment
/// fit's grid). The segment fit's start states take up part of the frictions' effect on each
/// segment, the prediction's cannot: over our generator's carts of `tests/diagnosis_rate.rs`
/// (one to three effects at random strengths, sticks of 0.3 to 1.2 m) this ranking names the
/// set hidden exactly on 50 of 64, the segment fit's on 31, in about twice the time
/// (BENCHMARKS.md), and on the independent cart's files (`tests/independent_cart.rs`) it names
/// the weak friction and battery the segment fit misses. It is the CLI's and the app's
/// default (the library's [`FitOptions`] default stays the segment fit). Where it loses: a
/// slow sag the observer follows (the bundled sag cart of seed 20 is named tire slip, so the
/// lab's sag cart is another seed, `generate::MYSTERY_SEEDS`).
pub fn ranking_by_prediction() -> FitOptions {
    FitOptions {
        criterion: Criterion::Prediction,
        horizon_secs: PREDICTION_FIT_HORIZON_SECS,
        ..FitOptions::default()
    }
}

/// The decimation a diagnosis of `record` fits at: the largest whole factor whose coarse
/// sample time is at most [`FIT_SAMPLE_TIME_SECS`] (10 for a 1 kHz record, 1 at 10 ms and
/// slower). The fits and scores are those of the coarse record; `compare` judges the
/// resulting model at the full rate.
pub fn fit_decimation(record: &Record) -> usize {
    ((FIT_SAMPLE_TIME_SECS / record.sample_time_secs) + 1e-9)
        .floor()
        .max(1.0) as usize
}

/// BIC with `n_eff` effective samples of `count` residuals whose squares sum to `cost`.
fn bic(cost: f64, count: usize, n_eff: f64, parameters: usize) -> f64 {
    n_eff * (cost / count.max(1) as f64).max(1e-300).ln() + parameters as f64 * n_eff.ln()
}

/// Fits `model` and each candidate effect it lacks to `record`, then adds the best and looks
/// again (forward selection). `model` defaults (at the caller) to [`super::white_box_model`].
pub fn diagnose(
    model: &Params,
    record: &Record,
    options: &FitOptions,
) -> Result<Diagnosis, IdentifyError> {
    let mut session = DiagnoseSession::new(model, record, options)?;
    #[cfg(not(target_arch = "wasm32"))]
    session.run_on_threads(std::thread::available_parallelism().map_or(1, |n| n.get()))?;
    while session.step()? {}
    session
        .diagnosis()
        .cloned()
        .ok_or_else(|| IdentifyError::NotConverged("the diagnosis did not finish".into()))
}

/// A diagnosis in progress, a small piece of work per [`DiagnoseSession::step`]:
/// [`super::fit::STEP_SAMPLE_RUNS`] of a grid point's prediction or of a fit's.
pub struct DiagnoseSession {
    /// The model as given, before the baseline's fit: each first-step candidate's second start.
    model: Params,
    /// The parameters every fit of this step estimates: the record's rig's white-box ones
    /// ([`white_box_free`]) and the strengths of the effects found so far.
    free: Vec<FreeParam>,
    record: Record,
    options: FitOptions,
    stage: Stage,
    /// The step's baseline: the fitted model, then the model with the effects found so far.
    baseline: Option<Baseline>,
    /// The first step's baseline, for the diagnosis's report.
    first_baseline: Option<(Fits, Vec<FittedParam>, f64)>,
    /// The step's candidates not yet started, the next last.
    pending: Vec<EffectId>,
    /// The step's candidates out as jobs ([`DiagnoseSession::candidate_jobs`]), not yet
    /// delivered.
    out: Vec<EffectId>,
    /// The step's candidates so far, with their fits (for the next step's baseline).
    candidates: Vec<(Candidate, FitResult, Option<Prediction>)>,
    /// The step's candidates' fits from before its baseline was fitted again: fits of the
    /// same candidate models on the same record, each kept where it is lower than the
    /// candidate's new fit (the first step's second starts are not run again).
    earlier_fits: Vec<(EffectId, FitResult, Option<Prediction>)>,
    /// The first step's candidates, as fitted, then best first once that step is done.
    first_candidates: Vec<Candidate>,
    steps: Vec<SelectionStep>,
    diagnosis: Option<Diagnosis>,
    /// How the record as given falls short ([`super::information`]).
    shortfalls: Vec<Shortfall>,
    /// Work of the finished fits and grid points, sample-runs (see [`DiagnoseSession::sample_runs`]).
    sample_runs: usize,
    /// Whether this step's baseline has been checked against its candidates' points
    /// ([`RebaseJob`]).
    rebase_tried: bool,
    /// The steps whose baseline was fitted again.
    rebased: Vec<RebasedBaseline>,
}

struct Baseline {
    result: FitResult,
    bic: f64,
    n_eff: f64,
    signatures: Signatures,
}

enum Stage {
    Baseline(Box<FitSession>),
    /// The step's candidates: the one being fitted here, if any; the others are pending or
    /// out as jobs.
    Candidates(Option<Box<CandidateFit>>),
    /// The selection has ended with `last` (the model with every effect found): the
    /// observer's noise levels for its prediction-error fit.
    Noise {
        search: Box<NoiseFit>,
        last: Box<FitResult>,
    },
    /// Then the prediction-error fit of that model.
    Predicting {
        session: Box<FitSession>,
        last: Box<FitResult>,
    },
    /// The step's candidates are in: its baseline checked against their points, and fitted
    /// again from the best where that is clearly lower ([`super::rebase`]).
    Rebase(Box<RebaseFit>),
    /// A stage handed out whole as a job ([`DiagnoseSession::jobs`]), its outcome awaited.
    Away(Away),
    Done,
}

/// What a stage handed out waits for.
enum Away {
    /// The first step's baseline fit.
    Baseline,
    /// The prediction-error fit of `last`, the selection's last fit.
    Refit(Box<FitResult>),
    /// The step's baseline checked and fitted again (the work as it was handed out, to be
    /// done here if given back).
    Rebase(Box<RebaseFit>),
}

/// Whether adding `effect` to `model` extends it: the drive has the effect, it is not on
/// yet, switching it on switches nothing else off (a battery's PWM sag would replace its
/// linear one: a candidate that contains the baseline, not one that swaps part of it), and
/// the model can tell it from its other kind (the play before the worm only with a worm that
/// self-locks; without, it would fit exactly as the play after it).
fn extends(model: &Params, effect: EffectId) -> bool {
    if model.effects.is_enabled(effect) || !model.motor.drive.has(effect) {
        return false;
    }
    if let Some(needed) = effect.spec().distinct_only_with {
        if !model.effects.is_enabled(needed) {
            return false;
        }
    }
    let mut with = model.effects.clone();
    with.set_enabled(effect, true);
    model
        .effects
        .enabled_ids()
        .into_iter()
        .all(|on| with.is_enabled(on))
}
/// The candidates of `others` the data cannot tell from `best`: significant against the
/// baseline too, and scoring within [`ALIKE_SCORE`] of it.
fn alike<'a>(best: &Candidate, others: impl Iterator<Item = &'a Candidate>) -> Vec<EffectId> {
    others
        .filter(|c| c.score > VERDICT_SCORE && best.score - c.score < ALIKE_SCORE)
        .map(|c| c.effect)
        .collect()
}

impl DiagnoseSession {
    /// A diagnosis of `record`, fitted at the rate [`fit_decimation`] allows (every sample of
    /// a record at 10 ms or slower).
    pub fn new(
        model: &Params,
        record: &Record,
        options: &FitOptions,
    ) -> Result<Self, IdentifyError> {
        let shortfalls = super::information::shortfalls(record, model);
        let factor = fit_decimation(record);
        let (model, record) = if factor > 1 {
            let coarse = record
                .decimated(factor)
                .map_err(|e| IdentifyError::Model(format!("the record at a lower rate: {e}")))?;
            let mut coarse_model = model.clone();
            coarse_model.interface.sample_time_secs = coarse.sample_time_secs;
            coarse_model.integration.steps_per_sample =
                crate::rig::integration_steps(coarse.sample_time_secs);
            (coarse_model, coarse)
        } else {
            (model.clone(), record.clone())
        };
        let (model, record) = (&model, &record);
        // The candidates are ranked by their costs: a search may end within its tolerance
        // without the retries that could not take it further.
        let options = &FitOptions {
            short_retry_ends: true,
            ..options.clone()
        };
        let free = white_box_free(&record.rig);
        let baseline = BaselineJob::session(model, record, options)?;
        Ok(Self {
            model: model.clone(),
            free,
            record: record.clone(),
            options: options.clone(),
            stage: Stage::Baseline(Box::new(baseline)),
            baseline: None,
            first_baseline: None,
            pending: Vec::new(),
            out: Vec::new(),
            candidates: Vec::new(),
            earlier_fits: Vec::new(),
            first_candidates: Vec::new(),
            steps: Vec::new(),
            diagnosis: None,
            shortfalls,
            sample_runs: 0,
            rebase_tried: false,
            rebased: Vec::new(),
        })
    }

    /// What runs now, in words, and the mean fit of the model being fitted.
    pub fn progress(&self) -> (String, Option<f64>) {
        let step = if self.steps.is_empty() {
            String::new()
        } else {
            format!(" (step {})", self.steps.len() + 1)
        };
        match &self.stage {
            Stage::Baseline(session) => (
                "fitting the baseline".into(),
                session.fits().map(|f| f.mean()),
            ),
            Stage::Candidates(Some(fit)) => {
                let (words, fits) = fit.progress();
                (format!("{words}{step}"), fits)
            }
            Stage::Candidates(None) => (
                format!("waiting for {} candidates' fits{step}", self.out.len()),
                None,
            ),
            Stage::Noise { .. } => (
                "the observer's noise for the prediction-error fit".into(),
                None,
            ),
            Stage::Predicting { session, .. } => (
                "the prediction-error fit of the effects found".into(),
                session.fits().map(|f| f.mean()),
            ),
            Stage::Rebase(fit) if fit.is_fitting() => (
                format!("fitting the baseline again from a candidate's point{step}"),
                None,
            ),
            Stage::Rebase(_) => (
                format!("checking the baseline against the candidates' points{step}"),
                None,
            ),
            Stage::Away(Away::Baseline) => ("fitting the baseline, in a helper".into(), None),
            Stage::Away(Away::Rebase(_)) => (
                format!("checking the baseline against the candidates, in a helper{step}"),
                None,
            ),
            Stage::Away(Away::Refit(_)) => (
                "the prediction-error fit of the effects found, in a helper".into(),
                None,
            ),
            Stage::Done => ("done".into(), None),
        }
    }

    /// Work done so far, sample-runs: samples integrated by the predictions, each run of the
    /// numerical sensitivities counted (one plain prediction of the record is its length).
    pub fn sample_runs(&self) -> usize {
        self.sample_runs
            + match &self.stage {
                Stage::Baseline(session) => session.sample_runs(),
                Stage::Candidates(fit) => fit.as_ref().map_or(0, |fit| fit.sample_runs()),
                Stage::Noise { search, .. } => search.sample_runs(),
                Stage::Predicting { session, .. } => session.sample_runs(),
                Stage::Rebase(fit) => fit.sample_runs(),
                Stage::Away(_) | Stage::Done => 0,
            }
    }

    /// The first step's candidates fitted so far, in the order they were fitted (best first
    /// once that step is done).
    pub fn candidates(&self) -> &[Candidate] {
        &self.first_candidates
    }

    /// The baseline's fits, once fitted.
    pub fn baseline_fits(&self) -> Option<Fits> {
        self.first_baseline.as_ref().map(|(fits, _, _)| *fits)
    }

    /// The forward selection's steps so far.
    pub fn steps(&self) -> &[SelectionStep] {
        &self.steps
    }

    /// The finished diagnosis.
    pub fn diagnosis(&self) -> Option<&Diagnosis> {
        self.diagnosis.as_ref()
    }

    /// One piece of work. Returns whether more remains.
    pub fn step(&mut self) -> Result<bool, IdentifyError> {
        let stage = std::mem::replace(&mut self.stage, Stage::Done);
        self.stage = match stage {
            Stage::Baseline(mut session) => {
                if session.step() {
                    Stage::Baseline(session)
                } else {
                    self.sample_runs += session.sample_runs();
                    let (result, prediction) = session.finished()?;
                    self.start_first_step(result, &prediction)
                }
            }
            Stage::Candidates(Some(mut fit)) => {
                if fit.step()? {
                    Stage::Candidates(Some(fit))
                } else {
                    self.sample_runs += fit.sample_runs();
                    let effect = fit.effect;
                    let fitted = fit
                        .finish()
                        .ok_or_else(|| IdentifyError::NotConverged("a candidate".into()))?;
                    self.add_candidate(effect, fitted)?;
                    Stage::Candidates(None)
                }
            }
            Stage::Candidates(None) => match self.pending.pop() {
                Some(effect) => {
                    Stage::Candidates(Some(Box::new(self.candidate_job(effect)?.start()?)))
                }
                // Waiting for the jobs out.
                None if !self.out.is_empty() => Stage::Candidates(None),
                None => self.finish_step()?,
            },
            Stage::Rebase(mut fit) => {
                if fit.step() {
                    Stage::Rebase(fit)
                } else {
                    self.sample_runs += fit.sample_runs();
                    self.after_rebase(fit.finish())?
                }
            }
            Stage::Noise { search, last } => self.step_noise(search, last)?,
            Stage::Predicting { session, last } => self.step_predicting(session, last),
            // Waiting for the job out.
            away @ Stage::Away(_) => away,
            Stage::Done => Stage::Done,
        };
        Ok(!matches!(self.stage, Stage::Done))
    }

    /// Makes the fitted model as given the first step's baseline.
    fn start_first_step(&mut self, result: FitResult, prediction: &Prediction) -> Stage {
        self.start_step(result, prediction);
        self.first_baseline = self
            .baseline
            .as_ref()
            .map(|b| (b.result.fits, b.result.fitted.clone(), b.n_eff));
        Stage::Candidates(None)
    }

    /// Makes `result` (with its `prediction`) the step's baseline and queues the candidates it
    /// lacks.
    fn start_step(&mut self, result: FitResult, prediction: &Prediction) {
        let model = &result.params;
        self.pending = CANDIDATES
            .into_iter()
            .filter(|e| extends(model, *e))
            .rev()
            .collect();
        self.candidates.clear();
        self.earlier_fits.clear();
        self.rebase_tried = false;
        self.baseline = Some(self.baseline_of(result, prediction));
    }

    /// `result` as the step's baseline: its BIC and its residuals' signatures.
    fn baseline_of(&self, result: FitResult, prediction: &Prediction) -> Baseline {
        let n_eff = (self.record.len() as f64 / result.correlation_time_samples).max(2.0);
        Baseline {
            bic: bic(result.cost, result.residual_count, n_eff, self.free.len()),
            n_eff,
            signatures: analyse(&self.record, prediction).signatures,
            result,
        }
    }

    /// Adds the fitted candidate, never worse than its baseline: a fit that ended above the
    /// baseline's cost stands as the baseline with the strength off ([`Candidate::at_off`]).
    fn add_candidate(
        &mut self,
        effect: EffectId,
        fitted: (FitResult, Option<Prediction>),
    ) -> Result<(), IdentifyError> {
        let (fitted, prediction) = self.lowest_of_earlier(effect, fitted);
        let Some(baseline) = &self.baseline else {
            return Ok(());
        };
        let strength = effect_free_on(effect, &self.model)?;
        let k = self.free.len() + strength.len();
        let improved = fitted.cost <= baseline.result.cost;
        let at_off = !improved;
        let (fitted, prediction) = if at_off {
            let mut off = baseline.result.clone();
            let main = strength[0];
            let value = main.off_value();
            off.fitted.insert(
                0,
                FittedParam {
                    path: main.path.into(),
                    value,
                    std: None,
                    unit: main.unit.into(),
                    lo: main.lo,
                    hi: main.hi,
                    at_bound: value != 0.0,
                },
            );
            (off, None)
        } else {
            (fitted, prediction)
        };
        let score = baseline.bic - bic(fitted.cost, fitted.residual_count, baseline.n_eff, k);
        let candidate = Candidate {
            effect,
            fits: fitted.fits,
            params: fitted.fitted.clone(),
            score,
            converged: fitted.converged,
            at_off,
            physics: effect.physics().to_string(),
            signature: signature_words(effect, &baseline.signatures),
        };
        if self.steps.is_empty() {
            self.first_candidates.push(candidate.clone());
        }
        self.candidates.push((candidate, fitted, prediction));
        Ok(())
    }

    /// The step's candidates are fitted: the best is added when it scores over
    /// [`VERDICT_SCORE`] in a record that can show it, and the next step looks again, up to
    /// [`MAX_EFFECTS`]; otherwise the diagnosis is done.
    fn finish_step(&mut self) -> Result<Stage, IdentifyError> {
        if !self.rebase_tried {
            self.rebase_tried = true;
            if let Some(job) = self.rebase_job() {
                return Ok(Stage::Rebase(Box::new(job.start())));
            }
        }
        let Some(baseline) = self.baseline.take() else {
            return Ok(Stage::Done);
        };
        // Best first; a tie in the order stepping fits them, however they were fitted.
        let ranked = |a: &Candidate, b: &Candidate| {
            b.score
                .total_cmp(&a.score)
                .then(canonical_position(a.effect).cmp(&canonical_position(b.effect)))
        };
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.sort_by(|a, b| ranked(&a.0, &b.0));
        if self.steps.is_empty() {
            self.first_candidates.sort_by(ranked);
        }
        let informative = self.is_informative();
        let winner = candidates
            .first()
            .filter(|(c, _, _)| informative && c.score > VERDICT_SCORE && !c.at_off);
        let Some((best, result, prediction)) = winner.cloned() else {
            return Ok(self.end_selection(baseline.result));
        };
        self.steps.push(SelectionStep {
            effect: best.effect,
            before: baseline.result.fits,
            after: best.fits,
            score: best.score,
            on_bound: best.params.first().is_some_and(|p| p.at_bound),
            runners_up: candidates
                .iter()
                .skip(1)
                .map(|(c, _, _)| c.clone())
                .collect(),
            cannot_tell_from: alike(&best, candidates.iter().skip(1).map(|(c, _, _)| c)),
            params: best.params.clone(),
        });
        let more = self.steps.len() < MAX_EFFECTS && candidates.len() > 1;
        if !more {
            return Ok(self.end_selection(result));
        }
        self.free = step_free(&self.model, &self.record.rig, &self.found())?;
        let prediction = match prediction {
            Some(prediction) => prediction,
            None => segment_predict(
                &result.params,
                &self.record,
                horizon_samples(&self.record, self.options.horizon_secs),
            )?,
        };
        self.start_step(result, &prediction);
        Ok(Stage::Candidates(None))
    }

    /// Whether the record can show a missing effect at all: a command that moves, and a cart
    /// or a stick that moves.
    fn is_informative(&self) -> bool {
        !self.shortfalls.iter().any(|s| {
            matches!(s, Shortfall::ConstantCommand)
                || (matches!(s, Shortfall::CartStill)
                    && self.shortfalls.contains(&Shortfall::StickStill))
        })
    }

    /// The diagnosis, once the selection has stopped with `last` (the model with every effect
    /// found) as its last baseline, and that model's prediction-error fit.
    fn finish(&mut self, last: &FitResult, prediction_fit: Option<PredictionFit>) {
        let Some((base, base_params, n_eff)) = self.first_baseline.clone() else {
            return;
        };
        let candidates = self.first_candidates.clone();
        let effects: Vec<EffectId> = self.steps.iter().map(|s| s.effect).collect();
        let verdict = effects.first().copied();
        let first = self.steps.first();
        // The strength is the candidate's first fitted parameter.
        let on_bound = first
            .filter(|s| s.on_bound)
            .and_then(|s| candidates.iter().find(|c| c.effect == s.effect))
            .and_then(|c| c.params.first())
            .cloned();
        let summary = summary(
            &self.steps,
            &candidates,
            on_bound.as_ref(),
            self.is_informative(),
            &self.shortfalls,
        );
        let remaining = (!last.fits.mean().is_nan())
            .then(|| Remaining::of(&self.record, &last.params, &last.fits));
        let summary = match &remaining {
            Some(remaining) if self.is_informative() => format!("{summary}. {}", remaining.words()),
            _ => summary,
        };
        let summary = match &prediction_fit {
            Some(refined) => format!(
                "{summary}. {}",
                refined.words(
                    &effects,
                    &last.fitted,
                    &fits_are(self.options.criterion, self.options.horizon_secs),
                )
            ),
            None => summary,
        };
        let summary = std::iter::once(summary)
            .chain(self.rebased.iter().map(RebasedBaseline::words))
            .collect::<Vec<_>>()
            .join(". ");
        self.diagnosis = Some(Diagnosis {
            baseline: base,
            baseline_params: base_params,
            candidates,
            verdict,
            effects,
            steps: self.steps.clone(),
            final_params: last.fitted.clone(),
            prediction_fit,
            effective_samples: n_eff,
            horizon_secs: self.options.horizon_secs,
            ranked_by: self.options.criterion,
            verdict_on_bound: on_bound.is_some(),
            fit_sample_time_secs: self.record.sample_time_secs,
            shortfalls: self.shortfalls.clone(),
            remaining,
            rebased: self.rebased.clone(),
            summary,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_within_two_of_the_best_and_significant_are_alike() {
        let candidate = |effect, score| Candidate {
            effect,
            fits: Fits {
                fit_x: 90.0,
                fit_phi: 80.0,
            },
            params: Vec::new(),
            score,
            converged: true,
            at_off: false,
            physics: String::new(),
            signature: String::new(),
        };
        let best = candidate(EffectId::Backlash, 40.0);
        let others = [
            candidate(EffectId::InputDelay, 38.5),
            candidate(EffectId::CoulombFriction, 37.9),
            candidate(EffectId::DeadZone, 11.0),
        ];
        assert_eq!(alike(&best, others.iter()), [EffectId::InputDelay]);
        // Two weak ones close together are not "alike verdicts": neither is significant.
        let weak = candidate(EffectId::Backlash, 9.0);
        let weaker = [candidate(EffectId::InputDelay, 8.5)];
        assert!(alike(&weak, weaker.iter()).is_empty());
    }
}
