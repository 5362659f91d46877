//! The diagnosis's work as jobs that run elsewhere: natively a step's candidates on threads
//! ([`DiagnoseSession::run_on_threads`]), in the browser all of it in Web Workers (the app's
//! `workers`), so that the page's thread only draws. The session hands out each stage not
//! yet started as a [`DiagnosisJob`] ([`DiagnoseSession::jobs`]): the first step's baseline
//! fit, a job per candidate of a step, the prediction-error fit of the effects found. It
//! takes each [`DiagnosisOutcome`] back in any order: the step's ranking breaks ties in the
//! order of [`crate::identify::CANDIDATES`], the order stepping fits them, so the diagnosis
//! is the same however its work ran.

use crate::effects::{EffectId, Effects};

use super::{Away, DiagnoseSession, Stage};
use crate::identify::candidate::{CandidateJob, CandidateOutcome};
use crate::identify::predict::NoiseFit;
use crate::identify::work::{BaselineJob, DiagnosisJob, DiagnosisOutcome, JobId, RefitJob};
use crate::identify::IdentifyError;

impl DiagnoseSession {
    /// The job of candidate `effect` against the step's baseline: from it, and in the first
    /// step from the model as given too (once: after the baseline is fitted again, that fit
    /// stands among the candidate's earlier ones). A kind that differs from its other kind
    /// only with a partner effect (the play before a self-locking worm) meets a partner whose
    /// strength was fitted without it, in a valley of its own (the worm's back-drive
    /// efficiency on a bound, standing in for the play): its second start is the baseline
    /// with the partner's strength back at its default.
    pub(super) fn candidate_job(&self, effect: EffectId) -> Result<CandidateJob, IdentifyError> {
        let baseline = self
            .baseline
            .as_ref()
            .ok_or_else(|| IdentifyError::NotConverged("no baseline".into()))?;
        let first_step = self.steps.is_empty();
        let partner_strength = effect
            .spec()
            .distinct_only_with
            .and_then(|partner| partner.spec().strength)
            .filter(|_| !first_step);
        let second_base = match partner_strength {
            Some(strength) => {
                let mut base = baseline.result.params.clone();
                let default = (strength.param.read)(&Effects::default());
                (strength.param.write)(&mut base.effects, default);
                base
            }
            None => self.model.clone(),
        };
        Ok(CandidateJob {
            effect,
            step: self.steps.len(),
            baseline: baseline.result.params.clone(),
            second_base,
            second_start: (first_step && !self.rebase_tried) || partner_strength.is_some(),
            model: self.model.clone(),
            found: self.found(),
            record: self.record.clone(),
            options: self.options.clone(),
        })
    }

    /// The effects found so far, the last found first (see
    /// [`crate::identify::candidate::step_free`]).
    pub(super) fn found(&self) -> Vec<EffectId> {
        self.steps.iter().rev().map(|s| s.effect).collect()
    }

    /// The effects found so far, in the order found.
    pub(super) fn found_in_order(&self) -> Vec<EffectId> {
        self.steps.iter().map(|s| s.effect).collect()
    }

    /// Hands out the work not yet started, as jobs to run elsewhere: the baseline's fit
    /// before it has been stepped, a step's candidates not yet started, the prediction-error
    /// fit before its noise levels' search has been stepped. Each [`DiagnosisJob::run`]'s
    /// outcome comes back through [`DiagnoseSession::deliver`]. Meanwhile
    /// [`DiagnoseSession::step`] does none of that work; it goes on once every outcome is in.
    /// Empty when the stage under way is being stepped here.
    pub fn jobs(&mut self) -> Result<Vec<DiagnosisJob>, IdentifyError> {
        let stage = std::mem::replace(&mut self.stage, Stage::Done);
        let (stage, jobs) = match stage {
            Stage::Baseline(session) if session.sample_runs() == 0 => (
                Stage::Away(Away::Baseline),
                vec![DiagnosisJob::Baseline(Box::new(BaselineJob {
                    model: self.model.clone(),
                    record: self.record.clone(),
                    options: self.options.clone(),
                }))],
            ),
            Stage::Noise { search, last } if search.sample_runs() == 0 => {
                let job = RefitJob {
                    model: self.model.clone(),
                    last: last.params.clone(),
                    effects: self.found_in_order(),
                    record: self.record.clone(),
                    options: self.options.clone(),
                };
                (
                    Stage::Away(Away::Refit(last)),
                    vec![DiagnosisJob::Refit(Box::new(job))],
                )
            }
            Stage::Rebase(fit) => match fit.job().cloned() {
                Some(job) => (
                    Stage::Away(Away::Rebase(fit)),
                    vec![DiagnosisJob::Rebase(Box::new(job))],
                ),
                None => (Stage::Rebase(fit), Vec::new()),
            },
            Stage::Candidates(running) => {
                self.stage = Stage::Candidates(running);
                let jobs = self.candidate_jobs()?;
                return Ok(jobs
                    .into_iter()
                    .map(|job| DiagnosisJob::Candidate(Box::new(job)))
                    .collect());
            }
            stage => (stage, Vec::new()),
        };
        self.stage = stage;
        Ok(jobs)
    }

    /// Hands out the step's candidates not yet started (see [`DiagnoseSession::jobs`]).
    fn candidate_jobs(&mut self) -> Result<Vec<CandidateJob>, IdentifyError> {
        if !matches!(self.stage, Stage::Candidates(_)) {
            return Ok(Vec::new());
        }
        let mut jobs = Vec::with_capacity(self.pending.len());
        while let Some(effect) = self.pending.last().copied() {
            jobs.push(self.candidate_job(effect)?);
            self.pending.pop();
            self.out.push(effect);
        }
        Ok(jobs)
    }

    /// Whether the session waits for jobs it handed out, with nothing to fit here: stepping
    /// it does no work until they are delivered.
    pub fn waits_for_jobs(&self) -> bool {
        match self.stage {
            Stage::Away(_) => true,
            Stage::Candidates(None) => self.pending.is_empty() && !self.out.is_empty(),
            _ => false,
        }
    }

    /// Takes in the outcome of a job this session handed out (a step's candidates in any
    /// order). An outcome it did not ask for (another stage's, another step's, one delivered
    /// twice) is refused and changes nothing.
    pub fn deliver(&mut self, outcome: DiagnosisOutcome) -> Result<(), IdentifyError> {
        let stage = std::mem::replace(&mut self.stage, Stage::Done);
        self.stage = match (outcome, stage) {
            (DiagnosisOutcome::Candidate(outcome), stage) => {
                self.stage = stage;
                return self.deliver_candidate(*outcome);
            }
            (DiagnosisOutcome::Baseline(fitted), Stage::Away(Away::Baseline)) => {
                let (fitted, sample_runs) = fitted?;
                self.sample_runs += sample_runs;
                let (result, prediction) = *fitted;
                self.start_first_step(result, &prediction)
            }
            (DiagnosisOutcome::Rebase(outcome), Stage::Away(Away::Rebase(_)))
                if outcome.step == self.steps.len() =>
            {
                self.sample_runs += outcome.sample_runs;
                self.after_rebase(outcome.rebased)?
            }
            (DiagnosisOutcome::Refit(refined), Stage::Away(Away::Refit(last))) => {
                let (refined, sample_runs) = refined?;
                self.sample_runs += sample_runs;
                self.end_refit(&last, refined)
            }
            (outcome, stage) => {
                self.stage = stage;
                let what = match outcome {
                    DiagnosisOutcome::Baseline(_) => "the baseline's fit",
                    DiagnosisOutcome::Rebase(_) => {
                        "the baseline's check against a step's candidates"
                    }
                    _ => "the prediction-error fit",
                };
                return Err(IdentifyError::Model(format!(
                    "an outcome of {what} that this diagnosis did not ask for"
                )));
            }
        };
        Ok(())
    }

    fn deliver_candidate(&mut self, outcome: CandidateOutcome) -> Result<(), IdentifyError> {
        let asked = self.out.iter().position(|e| *e == outcome.effect);
        let Some(index) = asked.filter(|_| outcome.step == self.steps.len()) else {
            return Err(IdentifyError::Model(format!(
                "an outcome for {} that this diagnosis did not ask for",
                outcome.effect.label()
            )));
        };
        self.out.swap_remove(index);
        let (fitted, sample_runs) = outcome.fitted?;
        self.sample_runs += sample_runs;
        self.add_candidate(outcome.effect, fitted)
    }

    /// Takes back a job handed out that could not be done elsewhere: its work is done here,
    /// by [`DiagnoseSession::step`], as if it had never gone out.
    pub fn fit_here(&mut self, job: JobId) -> Result<(), IdentifyError> {
        let stage = std::mem::replace(&mut self.stage, Stage::Done);
        self.stage = match (job, stage) {
            (JobId::Candidate(effect), stage) => {
                if let Some(index) = self.out.iter().position(|e| *e == effect) {
                    self.out.swap_remove(index);
                    self.pending.push(effect);
                }
                stage
            }
            (JobId::Baseline, Stage::Away(Away::Baseline)) => {
                match BaselineJob::session(&self.model, &self.record, &self.options) {
                    Ok(session) => Stage::Baseline(Box::new(session)),
                    Err(error) => {
                        self.stage = Stage::Away(Away::Baseline);
                        return Err(error);
                    }
                }
            }
            (JobId::Rebase, Stage::Away(Away::Rebase(fit))) => Stage::Rebase(fit),
            (JobId::Refit, Stage::Away(Away::Refit(last))) => Stage::Noise {
                search: Box::new(NoiseFit::new(&last.params, &self.record)),
                last,
            },
            (_, stage) => stage,
        };
        Ok(())
    }

    /// Runs the session to its end, the candidates of each step as jobs on `threads` threads
    /// at once (each candidate's fit is its own), and the baseline's fit, the noise levels'
    /// search and the prediction-error fit with their independent predictions (a Jacobian's
    /// columns, a pass's grid) on as many. The diagnosis is the same as stepping through it.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn run_on_threads(&mut self, threads: usize) -> Result<(), IdentifyError> {
        loop {
            let stage = std::mem::replace(&mut self.stage, Stage::Done);
            match stage {
                Stage::Candidates(running) => {
                    self.stage = Stage::Candidates(running);
                    let jobs = self.candidate_jobs()?;
                    for outcome in crate::identify::map_on_threads(jobs, threads, |j| j.run()) {
                        self.deliver_candidate(outcome)?;
                    }
                    // The one fitted here (none unless stepping had started one), then the
                    // step's end.
                    loop {
                        let fitting_here = matches!(self.stage, Stage::Candidates(Some(_)));
                        self.step()?;
                        if !fitting_here {
                            break;
                        }
                    }
                }
                Stage::Noise { mut search, last } => {
                    search.run_on_threads(&self.record, threads)?;
                    self.sample_runs += search.sample_runs();
                    self.stage = self.prediction_fit(&search.params(), last)?;
                }
                Stage::Baseline(mut session) => {
                    session.run_on_threads(threads);
                    self.stage = Stage::Baseline(session);
                    self.step()?;
                }
                Stage::Rebase(mut fit) => {
                    fit.run_on_threads(threads);
                    self.stage = Stage::Rebase(fit);
                    while matches!(self.stage, Stage::Rebase(_)) {
                        self.step()?;
                    }
                }
                Stage::Predicting { mut session, last } => {
                    session.run_on_threads(threads);
                    self.stage = Stage::Predicting { session, last };
                    self.step()?;
                }
                // Work handed out (DiagnoseSession::jobs) is the caller's to deliver.
                stage @ Stage::Away(_) => {
                    self.stage = stage;
                    return Ok(());
                }
                Stage::Done => return Ok(()),
            }
        }
    }
}
