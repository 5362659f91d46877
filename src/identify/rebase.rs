//! A step's baseline fitted again from where its candidates went, when they show that its
//! fit stopped short of its minimum.
//!
//! A candidate is fitted from its step's baseline and, in the first step, from the model as
//! given as well: the white-box parameters move with the candidate's strength. Where the
//! baseline's own search stopped in a poor valley, every candidate's second start can find a
//! better one, and each then scores the gain of the white-box parameters, not of its effect.
//! On a cart of `tests/independent/cart.py` with a sagging battery (0.75 m stick) the
//! baseline fitted x 91.7 %, φ 73.2 % and its eleven candidates 95.1 to 97.4 % and 82.8 to
//! 86.9 % (scores 186 to 309): a constant force was named, where the baseline's model at the
//! winner's parameters with its force off already had less than a quarter of the baseline's
//! cost.
//!
//! So once a step's candidates are in, each significant candidate's fitted parameters with
//! its own effect switched off, a point of the baseline's model, are predicted ([`RebaseFit`]).
//! Where the best of them is lower than the baseline's fitted cost by more than
//! [`REBASE_SCORE`] in the BIC's units, the baseline's search evidently ended short: the
//! baseline's model is fitted again from that point, and the step's candidates are fitted
//! again from the better baseline (`DiagnoseSession`). A nested candidate can never score below
//! a baseline it contains; this keeps the converse, a baseline never scored below what its
//! own model can reach at a point a candidate has shown.

use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

use super::candidate::step_free;
use super::fit::{FitOptions, FitResult, FitSession, Weighting, STEP_SAMPLE_RUNS};
use super::predict::{horizon_samples, Prediction};
use super::segment::SegmentRun;

/// How far, in BIC units, a point of the baseline's model must be below the baseline's fitted
/// cost for the baseline to be fitted again: 2, the least difference Kass and Raftery (1995)
/// count as positive evidence; a smaller one is within what the searches' tolerance leaves and
/// would not move a verdict (they need [`super::diagnosis::VERDICT_SCORE`], 10).
pub const REBASE_SCORE: f64 = 2.0;

/// The baseline of selection step `step` fitted again from the best of `starts`, when one is
/// clearly below the baseline's cost.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RebaseJob {
    pub(crate) step: usize,
    /// The step's baseline's fitted cost, and its effective sample size (the BIC's n_eff).
    pub(crate) baseline_cost: f64,
    pub(crate) n_eff: f64,
    /// Points of the baseline's model: each significant candidate's fit, its effect off.
    pub(crate) starts: Vec<Params>,
    /// The model as given and the effects found so far, the last found first: the step's
    /// free parameters ([`step_free`]).
    pub(crate) model: Params,
    pub(crate) found: Vec<EffectId>,
    pub(crate) record: Record,
    pub(crate) options: FitOptions,
}

/// A baseline fitted again, with its prediction at the fitted parameters.
pub(crate) type Rebased = Box<(FitResult, Prediction)>;

/// What a [`RebaseJob`] found: the baseline fitted again with its prediction (`None` where no
/// start was clearly lower, the fit could not start from it or did not end lower than the
/// old: a refinement not made, the baseline stands), and the work in sample-runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RebaseOutcome {
    pub(crate) step: usize,
    pub(crate) rebased: Option<Rebased>,
    pub(crate) sample_runs: usize,
}

enum Phase {
    /// Predicting start `index`, the `best` (cost, index) below the bar so far.
    Checking {
        index: usize,
        run: Option<Box<SegmentRun>>,
        best: Option<(f64, usize)>,
    },
    Fitting(Box<FitSession>),
    Done(Option<Rebased>),
}

/// A [`RebaseJob`] under way, a piece of work per [`RebaseFit::step`].
pub(crate) struct RebaseFit {
    job: RebaseJob,
    phase: Option<Phase>,
    sample_runs: usize,
}

impl RebaseJob {
    /// The job, ready to step.
    pub(crate) fn start(self) -> RebaseFit {
        RebaseFit {
            job: self,
            phase: Some(Phase::Checking {
                index: 0,
                run: None,
                best: None,
            }),
            sample_runs: 0,
        }
    }

    /// Does the work to its end (a worker's or a thread's whole task).
    pub fn run(&self) -> RebaseOutcome {
        let mut fit = self.clone().start();
        while fit.step() {}
        RebaseOutcome {
            step: self.step,
            rebased: fit.finish(),
            sample_runs: fit.sample_runs,
        }
    }

    /// The cost below which a start counts as clearly lower than the baseline's: BIC lower by
    /// [`REBASE_SCORE`], n_eff ln(cost / baseline) < -REBASE_SCORE.
    fn bar(&self) -> f64 {
        self.baseline_cost * (-REBASE_SCORE / self.n_eff.max(1.0)).exp()
    }

    /// The segment fit's cost of a start's finished prediction.
    fn cost_of(&self, run: SegmentRun) -> f64 {
        Weighting::new(&self.record).cost_of(&run.finish(), &self.record)
    }

    /// `best` (cost, start) with start `index` of `cost` in its place where it is below the
    /// bar and lower.
    fn better(&self, best: Option<(f64, usize)>, cost: f64, index: usize) -> Option<(f64, usize)> {
        if cost.is_finite() && cost < self.bar() && best.is_none_or(|(b, _)| cost < b) {
            Some((cost, index))
        } else {
            best
        }
    }
}

impl RebaseFit {
    /// The job as it was handed in, to go out whole to a helper before it is stepped.
    pub(crate) fn job(&self) -> Option<&RebaseJob> {
        matches!(
            self.phase,
            Some(Phase::Checking {
                index: 0,
                run: None,
                ..
            })
        )
        .then_some(&self.job)
    }

    /// Work done so far, sample-runs.
    pub(crate) fn sample_runs(&self) -> usize {
        self.sample_runs
            + match &self.phase {
                Some(Phase::Checking { run, .. }) => run.as_ref().map_or(0, |r| r.sample_runs()),
                Some(Phase::Fitting(session)) => session.sample_runs(),
                Some(Phase::Done(_)) | None => 0,
            }
    }

    /// Whether it is fitting (else still predicting the starts).
    pub(crate) fn is_fitting(&self) -> bool {
        matches!(self.phase, Some(Phase::Fitting(_)))
    }

    /// One piece of work, [`STEP_SAMPLE_RUNS`] or so. Returns whether more remains.
    pub(crate) fn step(&mut self) -> bool {
        let Some(phase) = self.phase.take() else {
            return false;
        };
        self.phase = Some(match phase {
            Phase::Checking { index, run, best } => self.step_checking(index, run, best),
            Phase::Fitting(mut session) => {
                if session.step() {
                    Phase::Fitting(session)
                } else {
                    self.sample_runs += session.sample_runs();
                    let fitted = session
                        .finished()
                        .ok()
                        .filter(|(result, _)| result.cost < self.job.baseline_cost);
                    Phase::Done(fitted.map(Box::new))
                }
            }
            done @ Phase::Done(_) => done,
        });
        !matches!(self.phase, Some(Phase::Done(_)))
    }

    fn step_checking(
        &mut self,
        index: usize,
        run: Option<Box<SegmentRun>>,
        mut best: Option<(f64, usize)>,
    ) -> Phase {
        let job = &self.job;
        let Some(start) = job.starts.get(index) else {
            return self.after_checking(best);
        };
        let horizon = horizon_samples(&job.record, job.options.horizon_secs);
        let run = match run {
            Some(run) => Some(run),
            None => SegmentRun::new(start, &job.record, horizon)
                .ok()
                .map(Box::new),
        };
        // A start the model cannot predict is passed over.
        if let Some(mut run) = run {
            if !run.advance(&job.record, None, STEP_SAMPLE_RUNS) {
                return Phase::Checking {
                    index,
                    run: Some(run),
                    best,
                };
            }
            self.sample_runs += run.sample_runs();
            best = job.better(best, job.cost_of(*run), index);
        }
        Phase::Checking {
            index: index + 1,
            run: None,
            best,
        }
    }

    /// The fit from the best start below the bar; none (the baseline stands) without one, or
    /// where the fit cannot start from it.
    fn after_checking(&self, best: Option<(f64, usize)>) -> Phase {
        let job = &self.job;
        let session = best.and_then(|(_, index)| {
            let free = step_free(&job.model, &job.record.rig, &job.found).ok()?;
            FitSession::new(&job.starts[index], &free, &job.record, &job.options).ok()
        });
        match session {
            Some(session) => Phase::Fitting(Box::new(session)),
            None => Phase::Done(None),
        }
    }

    /// Natively: the starts' predictions at once on `threads` threads, and the fit's
    /// Jacobian columns, where not begun; [`RebaseFit::step`] then ends it as stepping would.
    #[cfg(not(target_arch = "wasm32"))]
    pub(crate) fn run_on_threads(&mut self, threads: usize) {
        if self.job().is_some() {
            let job = &self.job;
            let horizon = horizon_samples(&job.record, job.options.horizon_secs);
            let runs = super::map_on_threads(job.starts.iter().collect(), threads, |start| {
                let mut run = SegmentRun::new(start, &job.record, horizon).ok()?;
                while !run.advance(&job.record, None, usize::MAX) {}
                Some((run.sample_runs(), job.cost_of(run)))
            });
            let mut best = None;
            for (index, (sample_runs, cost)) in runs
                .into_iter()
                .enumerate()
                .filter_map(|(i, r)| r.map(|r| (i, r)))
            {
                self.sample_runs += sample_runs;
                best = job.better(best, cost, index);
            }
            self.phase = Some(self.after_checking(best));
        }
        if let Some(Phase::Fitting(session)) = &mut self.phase {
            session.run_on_threads(threads);
        }
    }

    /// The baseline fitted again, once [`RebaseFit::step`] has reported done (`None` where it
    /// stands as it was).
    pub(crate) fn finish(&mut self) -> Option<Rebased> {
        match self.phase.take() {
            Some(Phase::Done(fitted)) => fitted,
            other => {
                self.phase = other;
                None
            }
        }
    }
}
