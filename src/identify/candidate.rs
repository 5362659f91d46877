//! One candidate of a diagnosis step ([`super::diagnose`]), fitted on its own: the grid over
//! its strength (and its "off" value), then the fit from the step's baseline and, in the first
//! step, from the model as given. Self-contained, so that a step's candidates can be fitted a
//! piece at a time between the app's frames, or elsewhere as a job: a [`CandidateJob`] owns
//! what its fit needs and a [`CandidateOutcome`] what the fit found (they cross to a worker
//! inside [`super::work`]'s jobs and outcomes), so a candidate fitted in a worker or on a
//! thread is the candidate stepped here.

use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;
use crate::rig::Rig;

use super::fit::{
    effect_free_on, white_box_free, FitOptions, FitResult, FitSession, FreeParam, Weighting,
    STEP_SAMPLE_RUNS,
};
use super::predict::{horizon_samples, Prediction};
use super::segment::SegmentRun;
use super::{IdentifyError, CANDIDATES};

/// Grid points over a strength parameter's bounds before the local search.
const GRID_POINTS: usize = 6;

/// A candidate's fit, and its prediction at the fitted values (for the next step's signatures).
pub(crate) type Fitted = (FitResult, Option<Prediction>);

enum Phase {
    /// Trying strengths on a grid: `point` of [`GRID_POINTS`] and the "off" value last (where
    /// a search can start from it, [`FreeParam::off_is_a_start`]), its
    /// prediction `run` under way, the `best` (cost, strength) so far.
    Grid {
        start: Box<Params>,
        point: usize,
        run: Option<Box<SegmentRun>>,
        best: (f64, f64),
    },
    /// Fitting from the baseline's fit (`first` still `None`), then, if `second_start`, from
    /// the model as given (`first` the first start's result).
    Fitting {
        session: Box<FitSession>,
        second_start: Option<Box<Params>>,
        first: Option<Box<Fitted>>,
    },
    Done(Box<Fitted>),
}

/// A candidate effect being fitted.
pub(crate) struct CandidateFit {
    pub effect: EffectId,
    /// The model as given (the strength's bounds are widened for its rig) and, when this is
    /// a first-step candidate, the second start's base.
    model: Params,
    /// What the fits move: the strength first, then the step's parameters.
    free: Vec<FreeParam>,
    second_start: bool,
    record: Record,
    options: FitOptions,
    weighting: Weighting,
    /// Where the fit is (`None` only within a step).
    phase: Option<Phase>,
    sample_runs: usize,
}

impl CandidateFit {
    /// The candidate `effect` added to `baseline` (the step's fitted model), fitting
    /// `step_free` besides its strength; `second_start` from `model` as well.
    pub fn new(
        effect: EffectId,
        baseline: &Params,
        model: &Params,
        step_free: &[FreeParam],
        second_start: bool,
        record: &Record,
        options: &FitOptions,
    ) -> Result<Self, IdentifyError> {
        let mut free = effect_free_on(effect, model)?;
        free.extend(step_free.iter().copied());
        let mut start = baseline.clone();
        start.effects.set_enabled(effect, true);
        let value = free[0].value(&start);
        Ok(Self {
            effect,
            model: model.clone(),
            free,
            second_start,
            record: record.clone(),
            options: options.clone(),
            weighting: Weighting::new(record),
            phase: Some(Phase::Grid {
                start: Box::new(start),
                point: 0,
                run: None,
                best: (f64::INFINITY, value),
            }),
            sample_runs: 0,
        })
    }

    /// Work done so far, sample-runs.
    pub fn sample_runs(&self) -> usize {
        self.sample_runs
            + match &self.phase {
                Some(Phase::Grid { run, .. }) => run.as_ref().map_or(0, |r| r.sample_runs()),
                Some(Phase::Fitting { session, .. }) => session.sample_runs(),
                Some(Phase::Done(_)) | None => 0,
            }
    }

    /// What runs now, in words, and the mean fit of the model being fitted.
    pub fn progress(&self) -> (String, Option<f64>) {
        match &self.phase {
            Some(Phase::Grid { .. }) => {
                (format!("trying strengths of {}", self.effect.label()), None)
            }
            Some(Phase::Fitting { session, first, .. }) => (
                format!(
                    "fitting with {}{}",
                    self.effect.label(),
                    if first.is_some() {
                        " (second start)"
                    } else {
                        ""
                    }
                ),
                session.fits().map(|f| f.mean()),
            ),
            Some(Phase::Done(_)) | None => (format!("{} fitted", self.effect.label()), None),
        }
    }

    /// One piece of work, [`STEP_SAMPLE_RUNS`] or so. Returns whether more remains.
    pub fn step(&mut self) -> Result<bool, IdentifyError> {
        let Some(phase) = self.phase.take() else {
            return Ok(false);
        };
        self.phase = Some(match phase {
            Phase::Grid {
                start,
                point,
                run,
                best,
            } => self.step_grid(start, point, run, best)?,
            Phase::Fitting {
                session,
                second_start,
                first,
            } => self.step_fitting(session, second_start, first)?,
            done @ Phase::Done(_) => done,
        });
        Ok(!matches!(self.phase, Some(Phase::Done(_))))
    }

    /// Runs to the end and returns the better fit and the work, sample-runs (a job's whole
    /// task, on a thread or in a worker).
    pub fn run(mut self) -> Result<(Fitted, usize), IdentifyError> {
        while self.step()? {}
        let runs = self.sample_runs;
        self.finish()
            .map(|fitted| (fitted, runs))
            .ok_or_else(|| IdentifyError::NotConverged("the candidate did not finish".into()))
    }

    /// The better of its fits, once [`CandidateFit::step`] has reported done.
    pub fn finish(self) -> Option<Fitted> {
        match self.phase {
            Some(Phase::Done(fitted)) => Some(*fitted),
            _ => None,
        }
    }

    fn step_grid(
        &mut self,
        mut start: Box<Params>,
        point: usize,
        run: Option<Box<SegmentRun>>,
        mut best: (f64, f64),
    ) -> Result<Phase, IdentifyError> {
        let main = self.free[0];
        // The off value ends the grid where a search can start from it.
        let points = GRID_POINTS + usize::from(main.off_is_a_start());
        let value = if point < GRID_POINTS {
            main.at_fraction((point as f64 + 0.5) / GRID_POINTS as f64)
        } else {
            main.off_value()
        };
        let run = match run {
            Some(run) => Some(run),
            None => {
                let mut trial = (*start).clone();
                main.set(&mut trial, value);
                let horizon = horizon_samples(&self.record, self.options.horizon_secs);
                SegmentRun::new(&trial, &self.record, horizon)
                    .ok()
                    .map(Box::new)
            }
        };
        // A point the model cannot predict is passed over; one under way goes on at the next
        // step.
        if let Some(mut run) = run {
            if !run.advance(&self.record, None, STEP_SAMPLE_RUNS) {
                return Ok(Phase::Grid {
                    start,
                    point,
                    run: Some(run),
                    best,
                });
            }
            self.sample_runs += run.sample_runs();
            let cost = self.weighting.cost_of(&run.finish(), &self.record);
            if cost.is_finite() && cost < best.0 {
                best = (cost, value);
            }
        }
        if point + 1 < points {
            return Ok(Phase::Grid {
                start,
                point: point + 1,
                run: None,
                best,
            });
        }
        main.set(&mut start, best.1);
        let second_start = self.second_start.then(|| {
            let mut second = self.model.clone();
            second.effects.set_enabled(self.effect, true);
            main.set(&mut second, best.1);
            Box::new(second)
        });
        let session = FitSession::new(&start, &self.free, &self.record, &self.options)?;
        Ok(Phase::Fitting {
            session: Box::new(session),
            second_start,
            first: None,
        })
    }

    fn step_fitting(
        &mut self,
        mut session: Box<FitSession>,
        second_start: Option<Box<Params>>,
        first: Option<Box<Fitted>>,
    ) -> Result<Phase, IdentifyError> {
        if session.step() {
            return Ok(Phase::Fitting {
                session,
                second_start,
                first,
            });
        }
        self.sample_runs += session.sample_runs();
        let result = session.result()?;
        let prediction = session.prediction().cloned();
        // The strength and the white-box parameters trade against each other (Coulomb against
        // viscous friction, say), and the cost has more than one valley: a first-step
        // candidate is fitted from the baseline's fit and from the model as given, and keeps
        // the better.
        if let Some(start) = second_start {
            let session = FitSession::new(&start, &self.free, &self.record, &self.options)?;
            return Ok(Phase::Fitting {
                session: Box::new(session),
                second_start: None,
                first: Some(Box::new((result, prediction))),
            });
        }
        let better = match first {
            Some(first) if first.0.cost <= result.cost => *first,
            _ => (result, prediction),
        };
        Ok(Phase::Done(Box::new(better)))
    }
}

/// One candidate's fit against its step's baseline, with everything it needs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CandidateJob {
    pub(crate) effect: EffectId,
    /// The selection step it belongs to (0 for the first), so that an outcome cannot land
    /// in another step.
    pub(crate) step: usize,
    /// The step's baseline, fitted: the first start.
    pub(crate) baseline: Params,
    /// The second start's base (see `DiagnoseSession::candidate_job`); the strength's
    /// bounds are widened for its rig.
    pub(crate) second_base: Params,
    pub(crate) second_start: bool,
    /// The model as given and the effects found so far (the last found first): the step's
    /// other free parameters ([`step_free`]).
    pub(crate) model: Params,
    pub(crate) found: Vec<EffectId>,
    pub(crate) record: Record,
    pub(crate) options: FitOptions,
}

/// What a [`CandidateJob`] found: the fit and its prediction, and its work in sample-runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CandidateOutcome {
    pub(crate) effect: EffectId,
    pub(crate) step: usize,
    pub(crate) fitted: Result<(Fitted, usize), IdentifyError>,
}

impl CandidateJob {
    /// The effect this job fits.
    pub fn effect(&self) -> EffectId {
        self.effect
    }

    /// The fit, ready to step.
    pub(crate) fn start(&self) -> Result<CandidateFit, IdentifyError> {
        let free = step_free(&self.model, &self.record.rig, &self.found)?;
        CandidateFit::new(
            self.effect,
            &self.baseline,
            &self.second_base,
            &free,
            self.second_start,
            &self.record,
            &self.options,
        )
    }

    /// Fits the candidate to the end (a worker's or a thread's whole task).
    pub fn run(&self) -> CandidateOutcome {
        let fitted = self.start().and_then(CandidateFit::run);
        CandidateOutcome {
            effect: self.effect,
            step: self.step,
            fitted,
        }
    }
}

/// What every fit of a step moves besides a candidate's strength: the strengths of the
/// effects `found` so far (the last found first), then the rig's white-box parameters.
pub(crate) fn step_free(
    model: &Params,
    rig: &Rig,
    found: &[EffectId],
) -> Result<Vec<FreeParam>, IdentifyError> {
    let mut free = Vec::new();
    for effect in found {
        free.extend(effect_free_on(*effect, model)?);
    }
    free.extend(white_box_free(rig));
    Ok(free)
}

/// Where `effect` stands in [`CANDIDATES`]: the order stepping fits a step's candidates, which
/// breaks the ranking's ties.
pub(crate) fn canonical_position(effect: EffectId) -> usize {
    CANDIDATES
        .iter()
        .position(|e| *e == effect)
        .unwrap_or(CANDIDATES.len())
}
