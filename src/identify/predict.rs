//! The model against a record: the true k-step-ahead prediction, the free run, and the fit of
//! the System Identification Toolbox (Ljung, *System Identification*, 2nd ed., section 16.4:
//! `compare`).
//!
//! The plant is unstable, so a free run driven by the measured V_c leaves the data within a
//! second. The prediction therefore restarts every `horizon` samples from the state the
//! model's observer ([`super::observer`]) estimated from the record up to that moment, and
//! runs the nonlinear plant open loop with the measured V_c (zero-order hold, the model's
//! input delay) over the horizon: each sample is predicted 1 to `horizon` samples ahead from
//! data that end before it. The runs are closed loop; the prediction uses the measured V_c, as
//! `predict` does for any model. The segment fit, whose start states look at the segment's own
//! data, is [`super::segment`].

use crate::measurement::Record;
use crate::params::Params;
use crate::plant::{Plant, PlantState};

use super::observer::{angle_offset_rad, Observer, Stepper};
use super::IdentifyError;

/// A predicted angle beyond this (rad) has fallen, in a run meant to stay upright: the rest of
/// its segment holds the value.
pub(crate) const FALLEN_ANGLE_RAD: f64 = 1.5;

/// Whether `record` is a run meant to stay upright (every measured |φ| below
/// [`FALLEN_ANGLE_RAD`]): only there does a prediction that falls over stop. A record that
/// hangs down, swings or swings up is followed through every angle with the full nonlinear
/// equations.
pub(crate) fn stays_upright(record: &Record) -> bool {
    record.angle_rad.iter().all(|a| a.abs() < FALLEN_ANGLE_RAD)
}

/// `params` at the record's sample time, checked, and its plant: what every prediction of a
/// record starts from.
pub(crate) fn model_at_rate_of(
    params: &Params,
    record: &Record,
) -> Result<(Params, Plant), IdentifyError> {
    let mut params = params.clone();
    params.interface.sample_time_secs = record.sample_time_secs;
    params.validate()?;
    let plant = Plant::new(&params);
    Ok((params, plant))
}

/// The model's outputs along a record.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Prediction {
    /// Predicted measured position (wheel encoder), m.
    pub position_m: Vec<f64>,
    /// Predicted measured angle (true angle plus the model's sensor offset), rad.
    pub angle_rad: Vec<f64>,
    /// Samples per restart (the whole record for a free run).
    pub horizon_samples: usize,
    /// Segments whose prediction fell over or could not be integrated.
    pub failed_segments: usize,
    /// The numerical sensitivities of a segment fit, for models that need them (see
    /// [`super::segment::segment_predict_reusing`]).
    pub sensitivities: Option<Sensitivities>,
}

/// Sensitivity rows (∂x̂/∂state, ∂φ̂/∂state) of each sample of a prediction to its segment's
/// restart state.
pub type Sensitivities = Vec<(nalgebra::RowVector4<f64>, nalgebra::RowVector4<f64>)>;

/// Fit of a prediction, percent, per output.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Fits {
    pub fit_x: f64,
    pub fit_phi: f64,
}

impl Fits {
    /// Mean of the two fits, percent.
    pub fn mean(&self) -> f64 {
        0.5 * (self.fit_x + self.fit_phi)
    }
}

/// Fit, percent: 100 (1 - ||y - ŷ|| / ||y - mean(y)||) (the normalized root-mean-square error
/// fit of `compare`). 100 is perfect, 0 is no better than the mean, negative is worse. Not a
/// number for a constant measured signal: there is nothing to fit, and a perfect prediction of
/// a constant is not a model's merit ([`super::information`] warns of such records).
pub fn fit_percent(measured: &[f64], predicted: &[f64]) -> f64 {
    let n = measured.len().min(predicted.len());
    if n == 0 {
        return f64::NAN;
    }
    let mean = measured[..n].iter().sum::<f64>() / n as f64;
    let error: f64 = measured[..n]
        .iter()
        .zip(predicted)
        .map(|(y, p)| (y - p).powi(2))
        .sum();
    let spread: f64 = measured[..n].iter().map(|y| (y - mean).powi(2)).sum();
    if is_constant(&measured[..n]) {
        return f64::NAN;
    }
    100.0 * (1.0 - (error / spread).sqrt())
}

/// Whether `y` is constant to the last few bits (or empty): a signal with nothing to fit. A
/// mean that round-off leaves off the constant would make its spread tiny and a fit a huge
/// negative number instead of none.
pub(crate) fn is_constant(y: &[f64]) -> bool {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    let varies = hi - lo > 1e-12 * hi.abs().max(lo.abs());
    !varies
}

/// The naive predictor over the same restarts as [`predict`]: every sample of a segment is
/// the last measurement before it (the record's first for the first segment). What any model
/// must beat to be worth its parameters.
pub fn hold_last_value(record: &Record, horizon_samples: usize) -> Prediction {
    hold_last_value_after(record, 0, horizon_samples)
}

/// [`hold_last_value`] of the record's samples from `first` on, with the samples before it
/// as the past (the first segment holds the one before `first`): the predictions of
/// [`Predictor::predict_after`]'s stretch.
pub fn hold_last_value_after(record: &Record, first: usize, horizon_samples: usize) -> Prediction {
    let n = record.len();
    let first = first.min(n);
    let horizon = horizon_samples.clamp(1, (n - first).max(1));
    // The sample before the segment's first: the last measurement a restart has.
    let held = |k: usize| (first + (k - first) / horizon * horizon).saturating_sub(1);
    Prediction {
        position_m: (first..n).map(|k| record.position_m[held(k)]).collect(),
        angle_rad: (first..n).map(|k| record.angle_rad[held(k)]).collect(),
        horizon_samples: horizon,
        failed_segments: 0,
        sensitivities: None,
    }
}

/// The true prediction of the record up to `horizon_samples` ahead: every `horizon_samples`
/// the model restarts from its observer's estimate with the data before the restart, and runs
/// open loop on the measured V_c (a horizon of the record's length or more is a free run from
/// the first measurement). The model is `params` with the record's sample time. In a record
/// that stays upright (every |φ| below 1.5 rad) a prediction that falls holds its last value;
/// in one that swings, none is cut off.
pub fn predict(
    params: &Params,
    record: &Record,
    horizon_samples: usize,
) -> Result<Prediction, IdentifyError> {
    let mut run = PredictionRun::new(params, record, horizon_samples)?;
    while !run.advance(record, usize::MAX) {}
    Ok(run.finish())
}

/// The model and its observer's states along a record: the part of [`predict`] that does not
/// depend on the horizon, run once for the predictions at several horizons.
pub struct Predictor {
    params: Params,
    plant: Plant,
    /// The observer's state at each sample, from the data up to it.
    filtered: Vec<PlantState>,
}

impl Predictor {
    /// Runs the observer of `params` (with the record's sample time) along `record`.
    pub fn new(params: &Params, record: &Record) -> Result<Self, IdentifyError> {
        let (params, plant) = model_at_rate_of(params, record)?;
        let filtered =
            Observer::new(&params, record.sample_time_secs)?.filter(&params, &plant, record)?;
        Ok(Self {
            params,
            plant,
            filtered,
        })
    }

    /// The model, at the record's sample time.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The observer's state at each sample, from the data up to it: the start states of the
    /// predictions.
    pub fn filtered(&self) -> &[PlantState] {
        &self.filtered
    }

    /// [`predict`] of the record the predictor was made for.
    pub fn predict(&self, record: &Record, horizon_samples: usize) -> Prediction {
        self.predict_after(record, 0, horizon_samples)
    }

    /// The true prediction of the record's samples from `first` on (the prediction's entries
    /// are those samples), restarted every `horizon_samples` from `first`: the observer has
    /// run along the samples before `first` too, so the first segment starts from what the
    /// data up to it show, as every later one does. What a stretch held out of a longer record
    /// is judged by: the record's earlier data are the past any predictor at that moment has.
    /// With `first` 0 it is [`Predictor::predict`].
    pub fn predict_after(
        &self,
        record: &Record,
        first: usize,
        horizon_samples: usize,
    ) -> Prediction {
        let n = record.len().min(self.filtered.len());
        let first = first.min(n);
        let horizon = horizon_samples.clamp(1, (n - first).max(1));
        let mut segments = Segments::new(record);
        segments.start = first;
        segments.advance(
            &self.params,
            &self.plant,
            &self.filtered,
            record,
            horizon,
            usize::MAX,
        );
        segments.into_prediction(horizon)
    }
}

/// The predicted outputs so far, a segment at a time: what [`Predictor::predict`] and
/// [`PredictionRun`] share.
#[derive(Clone, Debug)]
struct Segments {
    position_m: Vec<f64>,
    angle_rad: Vec<f64>,
    failed_segments: usize,
    /// The next segment's first sample.
    start: usize,
    /// Whether the record is meant to stay upright ([`stays_upright`]).
    upright_run: bool,
}

impl Segments {
    fn new(record: &Record) -> Self {
        let n = record.len();
        Self {
            position_m: Vec::with_capacity(n),
            angle_rad: Vec::with_capacity(n),
            failed_segments: 0,
            start: 0,
            upright_run: stays_upright(record),
        }
    }

    fn is_done(&self, record: &Record) -> bool {
        self.start >= record.len()
    }

    /// Predicts whole segments until at least `budget_samples` samples are predicted, the
    /// record is done or the next segment needs a filtered state beyond `filtered`. Returns
    /// the samples predicted.
    fn advance(
        &mut self,
        params: &Params,
        plant: &Plant,
        filtered: &[PlantState],
        record: &Record,
        horizon: usize,
        budget_samples: usize,
    ) -> usize {
        let n = record.len();
        let upright_run = self.upright_run;
        let stepper = Stepper::new(plant, params, record);
        let output = |state: &PlantState, k: usize| {
            (
                state.wheel_travel_m,
                state.angle_rad + angle_offset_rad(params, record.time_secs[k]),
            )
        };
        let mut done = 0;
        // A segment starts from the filtered state of the sample before it (the first from the
        // first sample's).
        while self.start < n && done < budget_samples && filtered.len() >= self.start.max(1) {
            let start = self.start;
            let end = (start + horizon).min(n);
            // The segment's first sample is predicted from the estimate one sample before (the
            // first of the record is the first measurement itself).
            let (mut state, mut k) = if start == 0 {
                let (x, phi) = output(&filtered[0], 0);
                self.position_m.push(x);
                self.angle_rad.push(phi);
                (filtered[0].clone(), 0)
            } else {
                (filtered[start - 1].clone(), start - 1)
            };
            let mut failed = false;
            while k + 1 < end {
                if !failed {
                    let fell = upright_run && state.angle_rad.abs() > FALLEN_ANGLE_RAD;
                    if stepper.advance(&mut state, k).is_err()
                        || fell
                        || !state.angle_rad.is_finite()
                    {
                        failed = true;
                        state.angle_rad =
                            state.angle_rad.clamp(-FALLEN_ANGLE_RAD, FALLEN_ANGLE_RAD);
                        if !state.wheel_travel_m.is_finite() {
                            state.wheel_travel_m = record.position_m[start];
                        }
                        if !state.angle_rad.is_finite() {
                            state.angle_rad = record.angle_rad[start];
                        }
                    }
                }
                k += 1;
                let (x, phi) = output(&state, k);
                self.position_m.push(x);
                self.angle_rad.push(phi);
            }
            if failed {
                self.failed_segments += 1;
            }
            done += end - start;
            self.start = end;
        }
        done
    }

    fn into_prediction(self, horizon: usize) -> Prediction {
        Prediction {
            position_m: self.position_m,
            angle_rad: self.angle_rad,
            horizon_samples: horizon,
            failed_segments: self.failed_segments,
            sensitivities: None,
        }
    }
}

/// [`predict`] a piece of work at a time, for a caller that must return between pieces (a
/// fit's steps, the app's frames): first the observer along the record, then the segments
/// from its states. Each sample filtered or predicted is one sample-run of work.
#[derive(Clone, Debug)]
pub struct PredictionRun {
    params: Params,
    plant: Plant,
    observer: Observer,
    horizon: usize,
    /// The observer's state at each sample filtered so far.
    filtered: Vec<PlantState>,
    segments: Segments,
    sample_runs: usize,
}

impl PredictionRun {
    /// Sets up the prediction of `record` by `params` (with the record's sample time),
    /// `horizon_samples` ahead: the observer's gains, nothing integrated yet.
    pub fn new(
        params: &Params,
        record: &Record,
        horizon_samples: usize,
    ) -> Result<Self, IdentifyError> {
        let (params, plant) = model_at_rate_of(params, record)?;
        let observer = Observer::new(&params, record.sample_time_secs)?;
        let n = record.len();
        Ok(Self {
            params,
            plant,
            observer,
            horizon: horizon_samples.clamp(1, n.max(1)),
            filtered: Vec::with_capacity(n),
            segments: Segments::new(record),
            sample_runs: 0,
        })
    }

    /// About `budget_sample_runs` more of the prediction of `record` (the one
    /// [`PredictionRun::new`] was given; a segment, once started, is finished). Returns whether
    /// the prediction is complete.
    pub fn advance(&mut self, record: &Record, budget_sample_runs: usize) -> bool {
        let n = record.len();
        let mut budget = budget_sample_runs.max(1);
        if self.filtered.len() < n {
            let before = self.filtered.len();
            let until = before.saturating_add(budget).min(n);
            self.observer.filter_until(
                &self.params,
                &self.plant,
                record,
                &mut self.filtered,
                until,
            );
            let filtered = self.filtered.len() - before;
            self.sample_runs += filtered;
            budget = budget.saturating_sub(filtered);
            if budget == 0 && self.filtered.len() < n {
                return false;
            }
        }
        let predicted = self.segments.advance(
            &self.params,
            &self.plant,
            &self.filtered,
            record,
            self.horizon,
            budget.max(1),
        );
        self.sample_runs += predicted;
        self.segments.is_done(record)
    }

    /// Work done so far, sample-runs: samples filtered and samples predicted.
    pub fn sample_runs(&self) -> usize {
        self.sample_runs
    }

    /// The prediction (complete once [`PredictionRun::advance`] has reported done).
    pub fn finish(self) -> Prediction {
        self.segments.into_prediction(self.horizon)
    }
}

impl Prediction {
    /// The fits of this prediction to `record`.
    pub fn fits(&self, record: &Record) -> Fits {
        self.fits_after(record, 0)
    }

    /// The fits of this prediction of the samples of `record` from `first` on (as
    /// [`Predictor::predict_after`] and [`hold_last_value_after`] make it).
    pub fn fits_after(&self, record: &Record, first: usize) -> Fits {
        let first = first.min(record.len());
        Fits {
            fit_x: fit_percent(&record.position_m[first..], &self.position_m),
            fit_phi: fit_percent(&record.angle_rad[first..], &self.angle_rad),
        }
    }
}

/// The horizons of a fit-by-horizon curve, s: from two samples to beyond where the free
/// stick has left the data.
pub const CURVE_HORIZONS_SECS: [f64; 6] = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0];

/// Samples in `horizon_secs` at the record's sample time (at least one).
pub fn horizon_samples(record: &Record, horizon_secs: f64) -> usize {
    samples_in(horizon_secs, record.sample_time_secs)
}

/// Samples in `secs` at `sample_time_secs`, rounded, at least one: a horizon or a window's
/// width on a record or a resampled model.
pub fn samples_in(secs: f64, sample_time_secs: f64) -> usize {
    ((secs / sample_time_secs).round() as usize).max(1)
}

/// The horizon over which [`fit_noise`] judges a filter, s: long enough that the velocity
/// estimate decides the angle's prediction (an upright pendulum's unstable pole of 5 rad/s
/// doubles an error in 0.14 s), short enough to stay before the free stick has left the data.
pub const NOISE_FIT_HORIZON_SECS: f64 = 0.2;

/// Multiples of the stated process noise [`fit_noise`] tries, a factor √10 apart.
const NOISE_FACTORS: [f64; 13] = [
    1e-3, 3e-3, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0,
];

/// `params` with the process noise levels that predict `record` best
/// [`NOISE_FIT_HORIZON_SECS`] ahead (the mean of the x and φ fits): the force's factor, of
/// thirteen a √10 apart from 0.001 to 1000 times the stated level, with the stated torque,
/// then the torque's with that force, then the force's again with that torque. Fitted with
/// the model on the same record; a held-out record judges the result.
pub fn fit_noise(params: &Params, record: &Record) -> Result<Params, IdentifyError> {
    let mut search = NoiseFit::new(params, record);
    while search.step(record, usize::MAX)? {}
    Ok(search.params())
}

/// [`fit_noise`] a piece of work at a time, for a caller that must return between pieces
/// (the app's frames).
#[derive(Clone, Debug)]
pub struct NoiseFit {
    params: Params,
    /// The stated levels (force N, torque N m) the factors multiply.
    stated: (f64, f64),
    horizon: usize,
    /// 0: the force's factor, 1: the torque's, 2: the force's again; 3: done.
    pass: usize,
    /// The factor of [`NOISE_FACTORS`] tried next.
    index: usize,
    /// The levels the passes so far chose.
    levels: (f64, f64),
    /// This pass's best levels so far and their mean fit.
    best: Option<((f64, f64), f64)>,
    /// The prediction of the factor being tried, under way.
    running: Option<PredictionRun>,
    sample_runs: usize,
}

impl NoiseFit {
    /// The search over the noise levels of `params` on `record`, nothing predicted yet.
    pub fn new(params: &Params, record: &Record) -> Self {
        let stated = super::observer::process_noise_levels(params);
        Self {
            params: params.clone(),
            stated,
            horizon: horizon_samples(record, NOISE_FIT_HORIZON_SECS),
            pass: 0,
            index: 0,
            levels: stated,
            best: None,
            running: None,
            sample_runs: 0,
        }
    }

    /// About `budget_sample_runs` of predicting `record` (the one [`NoiseFit::new`] was
    /// given). Returns whether more remains.
    pub fn step(
        &mut self,
        record: &Record,
        budget_sample_runs: usize,
    ) -> Result<bool, IdentifyError> {
        if self.pass >= 3 {
            return Ok(false);
        }
        let levels = self.trial_levels();
        let mut run = match self.running.take() {
            Some(run) => run,
            None => PredictionRun::new(&self.with(levels), record, self.horizon)?,
        };
        if !run.advance(record, budget_sample_runs) {
            self.running = Some(run);
            return Ok(true);
        }
        self.sample_runs += run.sample_runs();
        self.tell(run.finish().fits(record).mean());
        Ok(self.pass < 3)
    }

    /// Runs the search to its end, the predictions of each pass's factors not yet tried on
    /// `threads` threads at once; the result is [`NoiseFit::step`]'s.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn run_on_threads(&mut self, record: &Record, threads: usize) -> Result<(), IdentifyError> {
        if let Some(mut run) = self.running.take() {
            while !run.advance(record, usize::MAX) {}
            self.sample_runs += run.sample_runs();
            self.tell(run.finish().fits(record).mean());
        }
        while self.pass < 3 {
            let trials: Vec<(f64, f64)> = (self.index..NOISE_FACTORS.len())
                .map(|index| self.levels_at(index))
                .collect();
            let predicted = super::map_on_threads(trials, threads, |levels| {
                let mut run = PredictionRun::new(&self.with(levels), record, self.horizon)?;
                while !run.advance(record, usize::MAX) {}
                Ok::<_, IdentifyError>((run.sample_runs(), run.finish().fits(record).mean()))
            });
            for result in predicted {
                let (sample_runs, mean) = result?;
                self.sample_runs += sample_runs;
                self.tell(mean);
            }
        }
        Ok(())
    }

    /// Takes the mean fit of the factor tried now, and moves to the next.
    fn tell(&mut self, mean: f64) {
        let levels = self.trial_levels();
        let value = if mean.is_finite() {
            mean
        } else {
            f64::NEG_INFINITY
        };
        if self.best.is_none_or(|(_, b)| value > b) {
            self.best = Some((levels, value));
        }
        self.index += 1;
        if self.index == NOISE_FACTORS.len() {
            if let Some((best, _)) = self.best.take() {
                self.levels = best;
            }
            self.index = 0;
            self.pass += 1;
        }
    }

    /// The levels of the factor tried now.
    fn trial_levels(&self) -> (f64, f64) {
        self.levels_at(self.index)
    }

    /// The levels of factor `index` of [`NOISE_FACTORS`] in this pass.
    fn levels_at(&self, index: usize) -> (f64, f64) {
        let factor = NOISE_FACTORS[index];
        match self.pass {
            1 => (self.levels.0, factor * self.stated.1),
            _ => (factor * self.stated.0, self.levels.1),
        }
    }

    /// The parameters with the levels chosen so far (the search's result once done).
    pub fn params(&self) -> Params {
        self.with(self.levels)
    }

    /// Samples filtered and predicted so far (see [`PredictionRun::sample_runs`]).
    pub fn sample_runs(&self) -> usize {
        self.sample_runs + self.running.as_ref().map_or(0, PredictionRun::sample_runs)
    }

    fn with(&self, (force_n, torque_nm): (f64, f64)) -> Params {
        let mut trial = self.params.clone();
        trial.estimation.cart_force_noise_n = Some(force_n);
        trial.estimation.pivot_torque_noise_nm = Some(torque_nm);
        trial
    }
}
