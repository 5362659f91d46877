//! A prediction's fit pooled over several grids of restarts. A k-step prediction restarts
//! every `horizon` samples, so a sample is predicted 1 to `horizon` samples ahead as the grid
//! places it; which moments are restarts changes the figure. On the shared real run, the
//! angle 0.5 s ahead scored from -82 % to +10 % for the same model as the grid moved by 0 to
//! 450 ms (`BENCHMARKS.md`, fifteenth session), more than the models compared differ by. The
//! pooled fit runs the prediction from [`RESTART_PHASES`] grids shifted evenly across one
//! horizon and sums their squared errors and the measured signal's spread over every sample
//! each predicted, so that every lead from 1 to `horizon` samples weighs about alike at every
//! moment. With one grid per sample of the horizon it would be exactly the k-step prediction
//! of the System Identification Toolbox's `predict` (each sample from exactly k samples
//! before) with its squared errors averaged over k = 1 ..= horizon; ten grids approximate
//! that at ten predictions' work instead of `horizon`. Every predictor compared (the model,
//! the ARX of both outputs: [`super::arx::ArxTwoOutputs::pooled_fits`], holding the last
//! value, chapter 5's black boxes of each output: [`single_output_fits`]) is pooled over the
//! same grids.

use crate::measurement::Record;

use super::predict::{hold_last_value_after, is_constant, Fits, Prediction, Predictor};

/// How many grids of restarts a pooled fit runs (fewer when the horizon is shorter).
pub const RESTART_PHASES: usize = 10;

/// The first restart of each grid, samples after the stretch's first: `phases` offsets
/// spread evenly over `0 .. horizon` (each once; all of them for a shorter horizon).
pub fn phase_offsets(horizon: usize, phases: usize) -> Vec<usize> {
    let horizon = horizon.max(1);
    let phases = phases.clamp(1, horizon);
    let mut offsets: Vec<usize> = (0..phases).map(|p| p * horizon / phases).collect();
    offsets.dedup();
    offsets
}

/// The squared errors and the measured signals' spread about the stretch's mean, summed over
/// the predictions added, per output.
#[derive(Clone, Debug)]
pub(crate) struct Pool {
    mean: [f64; 2],
    constant: [bool; 2],
    error: [f64; 2],
    spread: [f64; 2],
}

impl Pool {
    /// A pool for predictions of the stretch `x`, `phi` (the measured signals).
    pub(crate) fn new(x: &[f64], phi: &[f64]) -> Self {
        let mean = |y: &[f64]| y.iter().sum::<f64>() / y.len().max(1) as f64;
        Self {
            mean: [mean(x), mean(phi)],
            constant: [is_constant(x), is_constant(phi)],
            error: [0.0; 2],
            spread: [0.0; 2],
        }
    }

    /// Adds the prediction `predicted` of the measured `measured` (aligned, per output).
    pub(crate) fn add(&mut self, measured: [&[f64]; 2], predicted: [&[f64]; 2]) {
        for output in 0..2 {
            for (y, p) in measured[output].iter().zip(predicted[output]) {
                self.error[output] += (y - p).powi(2);
                self.spread[output] += (y - self.mean[output]).powi(2);
            }
        }
    }

    /// The fits, percent: 100 (1 - √(Σ e² / Σ (y - ȳ)²)); not a number for a constant signal.
    pub(crate) fn fits(&self) -> Fits {
        let fit = |output: usize| {
            if self.constant[output] || self.spread[output] <= 0.0 {
                f64::NAN
            } else {
                100.0 * (1.0 - (self.error[output] / self.spread[output]).sqrt())
            }
        };
        Fits {
            fit_x: fit(0),
            fit_phi: fit(1),
        }
    }
}

/// The model's true prediction of `record`'s samples from `first` on, `horizon` samples
/// ahead, pooled over [`RESTART_PHASES`] grids of restarts ([`Predictor::predict_after`]
/// from `first` plus each offset).
pub fn prediction_fits(
    predictor: &Predictor,
    record: &Record,
    first: usize,
    horizon: usize,
) -> Fits {
    pooled_prediction(predictor, record, first, horizon).0
}

/// [`prediction_fits`] with the grid from `first` itself: the prediction a residual analysis
/// reads, which the pool predicts anyway.
pub fn pooled_prediction(
    predictor: &Predictor,
    record: &Record,
    first: usize,
    horizon: usize,
) -> (Fits, Prediction) {
    let mut run = PooledRun::new(record, first, horizon);
    while !run.step(predictor, record) {}
    let fits = run.fits();
    let grid = run
        .first_grid
        .unwrap_or_else(|| predictor.predict_after(record, first, horizon));
    (fits, grid)
}

/// [`prediction_fits`] a grid at a time, for a caller that returns between grids (the app's
/// frames). Every call is given the record it was made for and the predictor of it.
#[derive(Clone, Debug)]
pub struct PooledRun {
    pool: Pool,
    /// The grids' offsets still to predict, the next last.
    offsets: Vec<usize>,
    first: usize,
    horizon: usize,
    /// The prediction of the grid from `first`, once predicted.
    first_grid: Option<Prediction>,
}

impl PooledRun {
    /// The pooled prediction of `record`'s samples from `first` on, `horizon` samples ahead,
    /// over [`RESTART_PHASES`] grids; nothing predicted yet.
    pub fn new(record: &Record, first: usize, horizon: usize) -> Self {
        Self::with_phases(record, first, horizon, RESTART_PHASES)
    }

    /// [`PooledRun::new`] over `phases` grids (one: the grid from `first` alone).
    pub fn with_phases(record: &Record, first: usize, horizon: usize, phases: usize) -> Self {
        let first = first.min(record.len());
        let mut offsets = phase_offsets(horizon, phases);
        offsets.reverse();
        Self {
            pool: Pool::new(&record.position_m[first..], &record.angle_rad[first..]),
            offsets,
            first,
            horizon,
            first_grid: None,
        }
    }

    /// Predicts the next grid. Returns whether every grid is done.
    pub fn step(&mut self, predictor: &Predictor, record: &Record) -> bool {
        if let Some(offset) = self.offsets.pop() {
            let start = (self.first + offset).min(record.len());
            let prediction = predictor.predict_after(record, start, self.horizon);
            self.pool.add(
                [&record.position_m[start..], &record.angle_rad[start..]],
                [&prediction.position_m, &prediction.angle_rad],
            );
            if offset == 0 {
                self.first_grid = Some(prediction);
            }
        }
        self.offsets.is_empty()
    }

    /// The fits of the grids predicted so far (all of them once [`PooledRun::step`] has
    /// reported done).
    pub fn fits(&self) -> Fits {
        self.pool.fits()
    }
}

/// The fits of a black box of each output from the command alone (chapter 5's ARX and OE),
/// restarted from the measured past every `horizon` of its samples from its sample `start`
/// on, pooled over [`RESTART_PHASES`] grids: each grid predicts the signals shifted by its
/// offset. `signals` are the model's x, φ and u (resampled as it is, in the order of
/// [`super::arx`]'s resampling); `predict(output, u, y)`
/// is its prediction of output 0 (x) or 1 (φ).
pub fn single_output_fits(
    signals: [&[f64]; 3],
    horizon: usize,
    start: usize,
    predict: impl Fn(usize, &[f64], &[f64]) -> Vec<f64>,
) -> Fits {
    let [x, phi, u] = signals;
    let n = x.len().min(phi.len()).min(u.len());
    let from = start.min(n);
    let mut pool = Pool::new(&x[from..n], &phi[from..n]);
    for offset in phase_offsets(horizon, RESTART_PHASES) {
        let first = (offset + start).min(n);
        if offset >= n {
            break;
        }
        let predicted_x = predict(0, &u[offset..n], &x[offset..n]);
        let predicted_phi = predict(1, &u[offset..n], &phi[offset..n]);
        pool.add(
            [&x[first..n], &phi[first..n]],
            [
                &predicted_x[first - offset..],
                &predicted_phi[first - offset..],
            ],
        );
    }
    pool.fits()
}

/// Holding the last measured value, pooled as [`prediction_fits`] pools the model.
pub fn hold_fits(record: &Record, first: usize, horizon: usize) -> Fits {
    let first = first.min(record.len());
    let mut pool = Pool::new(&record.position_m[first..], &record.angle_rad[first..]);
    for offset in phase_offsets(horizon, RESTART_PHASES) {
        let start = (first + offset).min(record.len());
        let held = hold_last_value_after(record, start, horizon);
        pool.add(
            [&record.position_m[start..], &record.angle_rad[start..]],
            [&held.position_m, &held.angle_rad],
        );
    }
    pool.fits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offsets_spread_over_one_horizon_once_each() {
        assert_eq!(
            phase_offsets(500, 10),
            [0, 50, 100, 150, 200, 250, 300, 350, 400, 450]
        );
        assert_eq!(phase_offsets(25, 10), [0, 2, 5, 7, 10, 12, 15, 17, 20, 22]);
        assert_eq!(phase_offsets(3, 10), [0, 1, 2]);
        assert_eq!(phase_offsets(1, 10), [0]);
        assert_eq!(phase_offsets(0, 10), [0]);
    }

    #[test]
    fn a_black_box_that_returns_what_it_is_given_scores_100_on_every_grid() {
        // Each grid hands the predictor the signals shifted by its offset: a predictor that
        // returns its measured input scores 100 % only if every grid's samples line up.
        let x: Vec<f64> = (0..200).map(|k| (k as f64 * 0.1).sin()).collect();
        let phi: Vec<f64> = (0..200).map(|k| (k as f64 * 0.07).cos()).collect();
        let u = vec![0.0; 200];
        let fits = single_output_fits([&x, &phi, &u], 30, 5, |_, _, y| y.to_vec());
        assert_eq!((fits.fit_x, fits.fit_phi), (100.0, 100.0));
        // Predicting the sample before instead: below 100 on both.
        let lagged = single_output_fits([&x, &phi, &u], 30, 5, |_, _, y| {
            std::iter::once(y[0])
                .chain(y[..y.len() - 1].iter().copied())
                .collect()
        });
        assert!(lagged.fit_x < 99.0 && lagged.fit_phi < 99.0, "{lagged:?}");
    }

    #[test]
    fn a_pool_of_one_prediction_is_its_fit_and_a_constant_has_none() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let phi = [1.0; 4];
        let predicted_x = [0.0, 1.5, 2.0, 2.0];
        let mut pool = Pool::new(&x, &phi);
        pool.add([&x, &phi], [&predicted_x, &phi]);
        let fits = pool.fits();
        let plain = super::super::predict::fit_percent(&x, &predicted_x);
        assert!(
            (fits.fit_x - plain).abs() < 1e-12,
            "{fits:?} against {plain}"
        );
        assert!(fits.fit_phi.is_nan());
    }
}
