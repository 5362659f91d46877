//! Gray-box fit (chapter 6): chosen physical parameters of the nonlinear model estimated from a
//! record by Levenberg-Marquardt ([`super::least_squares`]), a piece of a prediction at a time
//! ([`FitSession`]).
//!
//! The residual is, by default, the segment fit's error ([`super::segment`]: each segment
//! restarted from a state fitted to its own data) of both outputs, each divided by the spread of
//! its measured signal, so that the cost is ||r_x||² + ||r_φ||² with ||r_y|| = 1 - fit_y / 100;
//! or the true prediction's ([`Criterion::Prediction`], the prediction-error method), which
//! [`super::starts::fit_for_prediction`] runs after a segment fit; or the replay's
//! ([`Criterion::Replay`]).
//! Bounds hold by a change of variable: p = lo + (hi - lo) σ(u) (or the same in log p for
//! parameters spanning decades), σ the logistic function, so the search over u is unbounded.
//! The Jacobian is by forward differences in u: the hybrid plant's events make the prediction
//! only piecewise smooth in the parameters, so the step (0.02 in u, about 0.5 % of the range)
//! is wider than round-off would ask.
//!
//! Standard deviations: the Gauss-Newton covariance s² (JᵀJ)⁻¹ at the optimum (s² the residual
//! variance), inflated by the residuals' correlation time τ = n / n_eff (Bartlett's effective
//! sample size), since the segments' errors are not white. Left out: the bias of the
//! covariance near a bound, and correlation between the two outputs' errors.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::measurement::Record;
use crate::params::Params;

use super::least_squares::{
    JacobianSource, LeastSquares, LeastSquaresOptions, Progress, Purpose, Request, SearchState,
};
use super::predict::{horizon_samples, Fits, Prediction, PredictionRun};
use super::residuals::correlation_time_samples;
use super::segment::SegmentRun;
use super::IdentifyError;

pub use super::free::{
    effect_free, effect_free_on, observer_noise_free, white_box_free, with_effects, FreeParam,
};

/// How a fit runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitOptions {
    /// Prediction horizon, s. Default 0.5 s: twice the unstable pole's time constant, so the
    /// dynamics show in the error while the prediction has not yet left the data.
    pub horizon_secs: f64,
    /// Most Levenberg-Marquardt iterations. Default 20.
    pub max_iterations: usize,
    /// Relative tolerance on the cost and the step. Default 1e-4 (the fits to 0.01 %).
    pub tolerance: f64,
    /// The error the fit minimizes. Default the segment fit.
    pub criterion: Criterion,
    /// Whether a search ends where its retry after a rejected step would move less than the
    /// tolerance ([`LeastSquaresOptions::short_retry_ends`]: the same point to within the
    /// tolerance, without the predictions of the retries). Default off: a fit for a model
    /// takes every retry, because on the closed loop's rough cost the point where one search
    /// stops decides where the next starts (with the rule, the replay fit of the shared real
    /// run ended at x 84.0 % and φ 30.8 %, below the 86 % and 37 % `tests/real_replay.rs`
    /// asks). A diagnosis, which compares its candidates' costs, turns it on.
    pub short_retry_ends: bool,
}

/// The error a fit minimizes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// The segment fit's ([`super::segment`]: each segment restarted from a state fitted to
    /// its own data, multiple shooting): smooth in the parameters and robust from a poor start,
    /// but it judges the dynamics only, not how well the model's observer knows the state.
    #[default]
    SegmentFit,
    /// The true prediction's ([`super::predict`]: each segment from the model's observer on the
    /// data before it), the prediction-error method (Ljung, *System Identification*, 2nd ed.,
    /// section 7.2): the physical parameters and the observer's noise levels (so its gain, as
    /// the innovations form estimates K, section 4.3) fitted for what a user of the model
    /// asks of it. One whole prediction per evaluation, in one step.
    Prediction,
    /// The replay's ([`super::replay`]: the model's closed loop under the controller the
    /// record states, from its first state, nothing measured after), the output error of the
    /// closed loop: with the controller known, the indirect approach to closed-loop
    /// identification (Ljung, *System Identification*, 2nd ed., section 13.5), fitting the
    /// physics the closed loop's free run depends on. Needs a record that states its
    /// controller; one whole replay per evaluation, in one step.
    Replay,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            horizon_secs: 0.5,
            max_iterations: 20,
            tolerance: 1e-4,
            criterion: Criterion::SegmentFit,
            short_retry_ends: false,
        }
    }
}

/// A fitted parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedParam {
    pub path: String,
    pub value: f64,
    /// Standard deviation, same unit; `None` when the data do not determine it.
    pub std: Option<f64>,
    pub unit: String,
    pub lo: f64,
    pub hi: f64,
    /// The value sits at a bound (within 1 % of the range).
    pub at_bound: bool,
}

/// The outcome of a fit.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FitResult {
    /// The model with the fitted values.
    pub params: Params,
    pub fitted: Vec<FittedParam>,
    pub fits: Fits,
    /// ||r||², the fitted cost.
    pub cost: f64,
    /// Number of residuals (both outputs).
    pub residual_count: usize,
    /// Correlation time of the residuals, samples (1 for white residuals).
    pub correlation_time_samples: f64,
    /// Mean fit after each iteration, percent: the error falling.
    pub history: Vec<f64>,
    /// How the search ended, in words.
    pub termination: String,
    /// Whether it ended by a convergence test (not by running out of patience).
    pub converged: bool,
}

mod weighting;
pub(crate) use weighting::Weighting;

/// Work of one [`FitSession::step`] (and of a diagnosis's), sample-runs (see
/// [`SegmentRun::sample_runs`]): a quarter of a plain 20 s prediction at 100 Hz, about
/// 0.5 ms natively and 1 to 3 ms in the browser, so that a frame's budget can be kept to a few
/// milliseconds whatever the model (a step finishes its last segment, up to 4 x horizon more).
pub const STEP_SAMPLE_RUNS: usize = 500;

const JACOBIAN_STEP_U: f64 = 0.02;
/// The forward-difference step of the replay fit's search, in u: 0.1, about 2.5 % of a
/// parameter's range. The closed loop's free run through stick-slip friction changes where the
/// cart sticks with small changes of a parameter, so its cost is rough at the segment fit's
/// step; a wider step takes the slope over the roughness. Measured on the shared real run
/// (its whole record, the replay's x / φ fit %): 0.02 gave 84.4 / 34.1, 0.05 85.4 / 34.1, 0.1
/// 86.7 / 37.8, 0.2 87.1 / 36.8, 0.3 86.0 / 38.3.
const REPLAY_JACOBIAN_STEP_U: f64 = 0.1;

/// A fit in progress, [`STEP_SAMPLE_RUNS`] of work per [`FitSession::step`] (each prediction
/// of the record spans several steps), so that the app can spread the fit over frames and draw
/// the error falling while the page stays responsive.
///
/// The search is the crate's one least-squares engine ([`LeastSquares`]: Levenberg-Marquardt
/// with the Jacobian by forward differences of `JACOBIAN_STEP_U` in u), which asks for the
/// residuals at a point; the session predicts the record there, a few steps at a time, and
/// tells it. After the search, the Jacobian at the optimum for the standard deviations, a
/// column a step.
pub struct FitSession {
    base: Params,
    free: Vec<FreeParam>,
    record: Record,
    weighting: Weighting,
    horizon: usize,
    criterion: Criterion,
    search: LeastSquares,
    /// The prediction at the search's current point, once the first prediction is done (its
    /// residuals are the search's).
    current: Option<Prediction>,
    /// The prediction under way, of the point the phase is at.
    in_flight: Option<InFlight>,
    /// Standard deviations in u, once the search has ended (NaN where undetermined).
    std_u: Option<Vec<f64>>,
    /// Work of the predictions finished so far, sample-runs (see [`SegmentRun::sample_runs`]).
    sample_runs: usize,
    history: Vec<f64>,
    phase: Phase,
}

/// A prediction under way, of the kind the criterion asks for: one at a time.
enum InFlight {
    /// The segment fit's.
    Segments(SegmentRun),
    /// The true prediction's.
    True(PredictionRun),
}

impl InFlight {
    fn sample_runs(&self) -> usize {
        match self {
            InFlight::Segments(run) => run.sample_runs(),
            InFlight::True(run) => run.sample_runs(),
        }
    }
}

/// A prediction at a point of the search and its weighted residuals.
struct Evaluated {
    r: DVector<f64>,
    prediction: Prediction,
}

/// How far a step took the prediction of a point.
enum Evaluation {
    Running,
    Done(Evaluated),
    /// The model cannot predict there (it cannot be set up, or its prediction is not finite).
    Failed,
}

/// Where the session is: the search, or the Jacobian at the optimum of the parameters
/// `inside` their bounds.
enum Phase {
    Search,
    Covariance {
        inside: Vec<usize>,
        columns: Vec<DVector<f64>>,
    },
    Done,
}

impl FitSession {
    /// Starts fitting `free` of `params` to `record` from the values in `params`. Nothing is
    /// predicted yet: impossible parameters and a horizon too long are errors here, a starting
    /// model that cannot predict ends the search at the first steps.
    pub fn new(
        params: &Params,
        free: &[FreeParam],
        record: &Record,
        options: &FitOptions,
    ) -> Result<Self, IdentifyError> {
        let horizon = horizon_samples(record, options.horizon_secs);
        if horizon >= record.len() {
            return Err(IdentifyError::HorizonTooLong {
                horizon_samples: horizon,
            });
        }
        let u = DVector::from_iterator(
            free.len(),
            free.iter().map(|f| f.search_of(f.value(params))),
        );
        let start = match options.criterion {
            Criterion::SegmentFit => {
                Some(SegmentRun::new(&apply(params, free, &u), record, horizon)?)
            }
            Criterion::Prediction | Criterion::Replay => {
                let mut start = apply(params, free, &u);
                start.interface.sample_time_secs = record.sample_time_secs;
                start.validate()?;
                if options.criterion == Criterion::Replay && record.state_feedback.is_empty() {
                    return Err(IdentifyError::Simulation(
                        super::replay::ReplayError::NoController.to_string(),
                    ));
                }
                None
            }
        };
        let search = LeastSquares::new(
            u,
            LeastSquaresOptions {
                max_iterations: options.max_iterations,
                tolerance: options.tolerance,
                jacobian: JacobianSource::ForwardDifference {
                    step: match options.criterion {
                        Criterion::Replay => REPLAY_JACOBIAN_STEP_U,
                        _ => JACOBIAN_STEP_U,
                    },
                },
                short_retry_ends: options.short_retry_ends,
            },
        );
        Ok(Self {
            base: params.clone(),
            free: free.to_vec(),
            record: record.clone(),
            weighting: Weighting::new(record),
            horizon,
            criterion: options.criterion,
            search,
            current: None,
            in_flight: start.map(InFlight::Segments),
            std_u: None,
            sample_runs: 0,
            history: Vec::new(),
            phase: Phase::Search,
        })
    }

    /// Advances the prediction at `u` (the one in flight, or a new one) by
    /// [`STEP_SAMPLE_RUNS`] of work, reusing the current point's numerical sensitivities if
    /// `reuse` (the Jacobian's columns, see [`predict_reusing`](super::predict::predict_reusing)).
    fn evaluate(&mut self, u: &DVector<f64>, reuse: bool) -> Evaluation {
        match self.criterion {
            Criterion::Prediction => return self.evaluate_prediction(u),
            Criterion::Replay => return self.evaluate_replay(u),
            Criterion::SegmentFit => {}
        }
        let mut run = match self.in_flight.take() {
            Some(InFlight::Segments(run)) => run,
            _ => {
                match SegmentRun::new(
                    &apply(&self.base, &self.free, u),
                    &self.record,
                    self.horizon,
                ) {
                    Ok(run) => run,
                    Err(_) => return Evaluation::Failed,
                }
            }
        };
        let reused = self
            .current
            .as_ref()
            .and_then(|c| c.sensitivities.as_ref())
            .filter(|_| reuse);
        if !run.advance(&self.record, reused, STEP_SAMPLE_RUNS) {
            self.in_flight = Some(InFlight::Segments(run));
            return Evaluation::Running;
        }
        self.sample_runs += run.sample_runs();
        let prediction = run.finish();
        self.evaluated(prediction)
    }

    /// Advances the true prediction at `u` (the one in flight, or a new one) by
    /// [`STEP_SAMPLE_RUNS`] of work.
    fn evaluate_prediction(&mut self, u: &DVector<f64>) -> Evaluation {
        let mut run = match self.in_flight.take() {
            Some(InFlight::True(run)) => run,
            _ => match PredictionRun::new(
                &apply(&self.base, &self.free, u),
                &self.record,
                self.horizon,
            ) {
                Ok(run) => run,
                Err(_) => return Evaluation::Failed,
            },
        };
        if !run.advance(&self.record, STEP_SAMPLE_RUNS) {
            self.in_flight = Some(InFlight::True(run));
            return Evaluation::Running;
        }
        self.sample_runs += run.sample_runs();
        let prediction = run.finish();
        self.evaluated(prediction)
    }

    /// The replay at `u` and its residuals, in one go; a replay whose run ended early counts
    /// as one failed segment (its held values still steer the search).
    fn evaluate_replay(&mut self, u: &DVector<f64>) -> Evaluation {
        let Some(prediction) = self.replayed(u) else {
            return Evaluation::Failed;
        };
        self.sample_runs += self.record.len();
        self.evaluated(prediction)
    }

    /// The replay at `u` as a prediction.
    fn replayed(&self, u: &DVector<f64>) -> Option<Prediction> {
        let replayed =
            super::replay::replay(&apply(&self.base, &self.free, u), &self.record, 0).ok()?;
        Some(Prediction {
            position_m: replayed.position_m,
            angle_rad: replayed.angle_rad,
            horizon_samples: self.record.len(),
            failed_segments: usize::from(replayed.status.ended_at_secs().is_some()),
            sensitivities: None,
        })
    }

    /// A finished prediction and its weighted residuals; failed where they are not finite.
    fn evaluated(&self, prediction: Prediction) -> Evaluation {
        let r = self.weighting.residuals_of(&prediction, &self.record);
        if r.iter().all(|v| v.is_finite()) {
            Evaluation::Done(Evaluated { r, prediction })
        } else {
            Evaluation::Failed
        }
    }

    /// Whether the search still runs (the standard deviations may still be computed after).
    pub fn is_running(&self) -> bool {
        self.search.is_running()
    }

    /// The fits at the current parameters, once the first prediction is done.
    pub fn fits(&self) -> Option<Fits> {
        self.search.residuals().map(|r| self.weighting.fits_of(r))
    }

    /// The prediction at the current parameters, once the first is done.
    pub fn prediction(&self) -> Option<&Prediction> {
        self.current.as_ref()
    }

    /// The model at the current parameters.
    pub fn current_params(&self) -> Params {
        apply(&self.base, &self.free, self.search.point())
    }

    /// Work done so far, sample-runs: samples integrated by the predictions, each run of the
    /// numerical sensitivities counted (one plain prediction of the record is its length).
    pub fn sample_runs(&self) -> usize {
        self.sample_runs + self.in_flight.as_ref().map_or(0, InFlight::sample_runs)
    }

    /// Iterations done.
    pub fn iterations(&self) -> usize {
        self.search.iterations()
    }

    /// Mean fit at the start and after each iteration, percent.
    pub fn history(&self) -> &[f64] {
        &self.history
    }

    /// One piece of work, [`STEP_SAMPLE_RUNS`] of predicting. Returns whether more remains (the
    /// search, or the standard deviations after it).
    pub fn step(&mut self) -> bool {
        let phase = std::mem::replace(&mut self.phase, Phase::Done);
        self.phase = match phase {
            Phase::Search => self.step_search(),
            Phase::Covariance { inside, columns } => self.step_covariance(inside, columns),
            Phase::Done => Phase::Done,
        };
        !matches!(self.phase, Phase::Done)
    }

    /// Advances the prediction the search asks for, and tells it when it is done.
    fn step_search(&mut self) -> Phase {
        let Request::Residuals { at, purpose } = self.search.request() else {
            // No damped step could be solved for: the search gave up at the current point.
            return self.end_search();
        };
        let evaluation = self.evaluate(&at, matches!(purpose, Purpose::Column(_)));
        let evaluated = match evaluation {
            Evaluation::Running => return Phase::Search,
            Evaluation::Done(evaluated) => Some(evaluated),
            Evaluation::Failed => None,
        };
        self.tell_search(evaluated)
    }

    /// Tells the search the prediction it asked for (`None` where the model could not
    /// predict), and moves on.
    fn tell_search(&mut self, evaluated: Option<Evaluated>) -> Phase {
        let (residuals, prediction) = match evaluated {
            Some(Evaluated { r, prediction }) => (Some((r, None)), Some(prediction)),
            None => (None, None),
        };
        match self.search.tell(residuals) {
            Progress::Started | Progress::Accepted => {
                if let Some(fits) = self.fits() {
                    self.history.push(fits.mean());
                }
                self.current = prediction;
            }
            Progress::Column | Progress::Rejected | Progress::Failed => {}
        }
        if self.search.is_running() {
            Phase::Search
        } else {
            self.end_search()
        }
    }

    /// The search has ended: a search that gave up (no step taken in its last iteration)
    /// counts its last iteration in the history at the point where it stopped, then the
    /// covariance follows.
    fn end_search(&mut self) -> Phase {
        if self.search.gave_up() {
            if let Some(fits) = self.fits() {
                self.history.push(fits.mean());
            }
        }
        self.after_search()
    }

    /// The phase after the search: the Jacobian at the optimum over the parameters inside their
    /// bounds (one at a bound has a flat logistic and no meaningful spread).
    fn after_search(&mut self) -> Phase {
        self.std_u = Some(vec![f64::NAN; self.free.len()]);
        let u = self.search.point();
        let inside: Vec<usize> = (0..self.free.len())
            .filter(|&i| !near_bound(&self.free[i], self.free[i].value_of(u[i])))
            .collect();
        if self.current.is_none() || inside.is_empty() {
            Phase::Done
        } else {
            Phase::Covariance {
                inside,
                columns: Vec::new(),
            }
        }
    }

    fn step_covariance(&mut self, inside: Vec<usize>, columns: Vec<DVector<f64>>) -> Phase {
        let shifted = self.covariance_point(inside[columns.len()]);
        match self.evaluate(&shifted, true) {
            Evaluation::Running => Phase::Covariance { inside, columns },
            Evaluation::Failed => Phase::Done,
            Evaluation::Done(column) => self.tell_covariance(inside, columns, column),
        }
    }

    /// The point of the covariance's column for parameter `i`.
    fn covariance_point(&self, i: usize) -> DVector<f64> {
        let mut shifted = self.search.point().clone();
        shifted[i] += JACOBIAN_STEP_U;
        shifted
    }

    /// Takes the prediction of the covariance's next column; with the last, the standard
    /// deviations.
    fn tell_covariance(
        &mut self,
        inside: Vec<usize>,
        mut columns: Vec<DVector<f64>>,
        column: Evaluated,
    ) -> Phase {
        let Some(r0) = self.search.residuals() else {
            return Phase::Done;
        };
        columns.push((column.r - r0) / JACOBIAN_STEP_U);
        if columns.len() < inside.len() {
            return Phase::Covariance { inside, columns };
        }
        let jacobian = DMatrix::from_columns(&columns);
        if let Some(inverse) = (jacobian.transpose() * &jacobian).try_inverse() {
            let n = self.record.len();
            let tau = self.correlation_time_samples(r0, n);
            let dof = (r0.len().saturating_sub(self.free.len())).max(1) as f64;
            let variance = r0.norm_squared() / dof * tau;
            let mut std_u = vec![f64::NAN; self.free.len()];
            for (row, &i) in inside.iter().enumerate() {
                std_u[i] = (inverse[(row, row)] * variance).sqrt();
            }
            self.std_u = Some(std_u);
        }
        Phase::Done
    }

    /// The residuals' correlation time, samples: the mean of the two outputs'.
    fn correlation_time_samples(&self, r: &DVector<f64>, n: usize) -> f64 {
        0.5 * (correlation_time_samples(&r.as_slice()[..n])
            + correlation_time_samples(&r.as_slice()[n..]))
    }

    /// A finished fit as a diagnosis reads it: the result and the session's own prediction at
    /// the fitted parameters, over the fit's horizon.
    pub(crate) fn finished(&self) -> Result<(FitResult, Prediction), IdentifyError> {
        let result = self.result()?;
        let prediction = self
            .prediction()
            .cloned()
            .ok_or_else(|| IdentifyError::NotConverged(result.termination.clone()))?;
        Ok((result, prediction))
    }

    /// Runs to the end.
    pub fn run(mut self) -> Result<FitResult, IdentifyError> {
        while self.step() {}
        self.result()
    }

    /// The outcome at the current parameters; the standard deviations once
    /// [`FitSession::step`] has reported that no work remains.
    pub fn result(&self) -> Result<FitResult, IdentifyError> {
        let (Some(_), Some(r)) = (&self.current, self.search.residuals()) else {
            let words = match self.search.state() {
                SearchState::Stopped(words) => words.clone(),
                _ => "the first prediction is not done".into(),
            };
            return Err(IdentifyError::NotConverged(words));
        };
        let free = &self.free;
        let tau = self.correlation_time_samples(r, self.record.len());
        let no_spread = vec![f64::NAN; free.len()];
        let std_u = self.std_u.as_ref().unwrap_or(&no_spread);
        let fitted = free
            .iter()
            .zip(self.search.point().iter())
            .zip(std_u.iter())
            .map(|((f, &u), &su)| {
                let value = f.value_of(u);
                let std = su * f.slope(u).abs();
                FittedParam {
                    path: f.path.into(),
                    value,
                    std: std.is_finite().then_some(std),
                    unit: f.unit.into(),
                    lo: f.lo,
                    hi: f.hi,
                    at_bound: near_bound(f, value),
                }
            })
            .collect();
        let (termination, converged) = match self.search.state() {
            SearchState::Running => ("still running".to_string(), false),
            SearchState::Converged(words) => (words.clone(), true),
            SearchState::Stopped(words) => (words.clone(), false),
        };
        Ok(FitResult {
            params: self.current_params(),
            fitted,
            fits: self.weighting.fits_of(r),
            cost: r.norm_squared(),
            residual_count: r.len(),
            correlation_time_samples: tau,
            history: self.history.clone(),
            termination,
            converged,
        })
    }
}

#[cfg(not(target_arch = "wasm32"))]
mod threads;

/// `params` with the free parameters at search coordinates `u`.
fn apply(params: &Params, free: &[FreeParam], u: &DVector<f64>) -> Params {
    let mut params = params.clone();
    for (f, &ui) in free.iter().zip(u.iter()) {
        f.set(&mut params, f.value_of(ui));
    }
    params
}

/// Whether `value` lies within 1 % of the search range from one of `free`'s bounds.
fn near_bound(free: &FreeParam, value: f64) -> bool {
    let (a, b, v) = if free.log {
        (free.lo.ln(), free.hi.ln(), value.max(free.lo).ln())
    } else {
        (free.lo, free.hi, value)
    };
    (v - a).abs() < 0.01 * (b - a) || (b - v).abs() < 0.01 * (b - a)
}

/// Fits `free` of `params` to `record`, starting from the values in `params`.
pub fn fit(
    params: &Params,
    free: &[FreeParam],
    record: &Record,
    options: &FitOptions,
) -> Result<FitResult, IdentifyError> {
    let mut session = FitSession::new(params, free, record, options)?;
    #[cfg(not(target_arch = "wasm32"))]
    session.run_on_threads(std::thread::available_parallelism().map_or(1, |n| n.get()));
    while session.step() {}
    session.result()
}
